"""The front door: continuum answers for a tolerance, the library choosing the resolution.

Each function takes the tissue parameters and a tolerance ``tol`` on sigma
(absolute, units of eq. (wtot)) and returns continuum quantities with their
error bars; the number of modes is chosen per amplitude
(:mod:`galerkin_rod.resolution`) and recorded (``Equilibrium.n_modes``).
Passing ``n_modes`` fixes the basis instead (a modal truncation study); the
distance to the continuum is reported all the same.
"""
from __future__ import annotations

from .params import Params, check_eta

__all__ = ["equilibria", "equilibrium", "branch", "resolved_equilibria"]


def _params(params):
    if not isinstance(params, Params):
        raise TypeError(f"params must be a galerkin_rod.Params, got {type(params).__name__}")
    return params


def equilibria(params, etas, tol=None, *, n_modes=None, surface="truncated"):
    """Continuum equilibria of the folded branch at the amplitudes ``etas``.

    Parameters
    ----------
    params : Params
        (eps, alpha, gamma), eq. (const).
    etas : array_like
        Non-zero Lyapunov-Schmidt amplitudes ``<u, u_c>/<u_c, u_c>`` (eq.
        (decomp)), one sign, increasing in ``|eta|``.
    tol : float, optional
        Tolerance on sigma (default :data:`galerkin_rod.resolution.DEFAULT_TOL`,
        1e-8); every returned ``sigma_error`` is below it.
    n_modes : int, optional
        Fix the basis instead (``tol`` is then not allowed): the answers of
        that N-mode problem, each with its ``sigma_error``.
    surface : {"truncated", "exact"}

    Returns
    -------
    list of Equilibrium

    Raises
    ------
    EquilibriumError
        ``"unresolved"`` where no basis up to
        :data:`galerkin_rod.resolution.MAX_N` resolves sigma to ``tol`` (at or
        past the continuum end of the branch), ``"not_elliptic"`` for a
        fixed-basis solution without a continuum solution behind it, or the
        Newton failure.
    """
    from .resolution import DEFAULT_TOL
    params = _params(params)
    if n_modes is not None:
        if tol is not None:
            raise ValueError(f"tol = {tol!r} and n_modes = {n_modes!r} are exclusive: a tolerance "
                             "chooses the basis, n_modes fixes it")
        from .rods import GalerkinRod
        return GalerkinRod(params, n_modes, surface=surface).equilibria(etas)
    return resolved_equilibria(params, etas, DEFAULT_TOL if tol is None else tol, surface=surface)


def resolved_equilibria(params, etas, tol=None, *, surface="truncated", max_n=None):
    """Continuum equilibria at amplitudes ``etas``, each resolved to ``tol`` in sigma.

    :func:`galerkin_rod.resolution.equilibria_to_tol` on the Galerkin bases
    of ``params`` (:class:`~galerkin_rod.GalerkinRod`, :data:`~galerkin_rod.
    resolution.LEVELS` up to ``max_n``, default
    :data:`~galerkin_rod.resolution.MAX_N`); ``tol`` defaults to
    :data:`~galerkin_rod.resolution.DEFAULT_TOL`.  See :func:`equilibria`.
    """
    from .resolution import DEFAULT_TOL, LEVELS, MAX_N, equilibria_to_tol
    from .rods import GalerkinRod
    rod = GalerkinRod(_params(params), LEVELS[0], surface=surface)
    return equilibria_to_tol(rod, etas, DEFAULT_TOL if tol is None else tol,
                             max_n=MAX_N if max_n is None else max_n)


def equilibrium(params, eta, tol=None, *, n_modes=None, surface="truncated"):
    """One continuum equilibrium at amplitude ``eta``; see :func:`equilibria`."""
    return equilibria(params, [check_eta(eta)], tol, n_modes=n_modes, surface=surface)[0]


def branch(params, tol=None, *, n_modes=None, surface="truncated", **kwargs):
    """The folded branch from sigma_c to its continuum end (loss of strong ellipticity).

    Traced by pseudo-arclength continuation on a Galerkin basis
    (:meth:`galerkin_rod.GalerkinRod.branch`, keywords ``kwargs``),
    ended at the continuum ellipticity limit with its error bars
    (:func:`galerkin_rod.continuum.end_at_continuum`).  With ``tol`` the basis
    is the smallest of :data:`galerkin_rod.resolution.LEVELS` whose branch
    points are resolved to ``tol`` (checked at the points' amplitudes on the
    next basis: ``branch.metadata["sigma_error"]`` holds the bound per point,
    ``branch.metadata["n_modes"]`` the basis); points closer to the singular
    end than any basis resolves carry their (larger) bound.  ``n_modes`` fixes
    the basis instead.

    Returns
    -------
    Branch
    """
    from .resolution import BRANCH_LEVELS, DEFAULT_TOL, branch_errors
    from .rods import GalerkinRod
    params = _params(params)
    if n_modes is not None:
        if tol is not None:
            raise ValueError(f"tol = {tol!r} and n_modes = {n_modes!r} are exclusive: a tolerance "
                             "chooses the basis, n_modes fixes it")
        return GalerkinRod(params, n_modes, surface=surface).branch(**kwargs)
    # the first basis of the climb; branch_errors reaches the others by with_modes
    rod = GalerkinRod(params, BRANCH_LEVELS[0], surface=surface)
    return branch_errors(rod, None, DEFAULT_TOL if tol is None else tol, branch_kwargs=kwargs)
