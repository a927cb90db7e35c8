"""Resolution on demand: a tolerance chooses the number of modes, every sigma carries its error.

A Newton solution of the N-mode problem is an answer of that problem only.  This
module turns such answers into continuum answers, in the way Chebfun does for
functions (the tolerance is the question; ``docs/continuum.md``):

* :func:`resolved_equilibria` solves at an increasing sequence of basis sizes
  :data:`LEVELS` (all amplitudes in one batch per size) until the a posteriori
  estimate of ``|sigma_N - sigma_continuum|`` is below ``tol`` for each amplitude;
  amplitudes near the singular end of the branch simply go on to larger bases;
* :func:`estimate_error` is that estimate: the answer of a basis is bounded by
  its difference to the next larger basis, times the tail factor of the
  measured ratio of successive differences (at least :data:`FIXED_SAFETY`),
  plus the rounding floor :func:`sigma_floor`; the answer returned is the one
  of the next-to-last basis, the last one being its measuring stick;
* :func:`fixed_n_error` gives the same distance for an answer of a fixed
  basis (a truncation study): the difference to the basis twice as large, times
  :data:`FIXED_SAFETY`;
* :func:`check_continuum` refuses a discrete state that has no continuum
  solution behind it: strong ellipticity must hold along the whole rod.

Where the estimate itself fails: where the convergence in N is not yet
monotone (a basis too small to see the profile), the ratio of differences is
not a rate; the estimate then waits for the next size, and a state that is not
resolved by :data:`MAX_N` modes raises :class:`EquilibriumError` with status
``"unresolved"``.
"""
from __future__ import annotations

import math

import numpy as np

from .equilibrium import Equilibrium, EquilibriumError, check_etas
from .params import Params, check_scalar

__all__ = ["DEFAULT_TOL", "LEVELS", "MAX_N", "resolved_equilibria", "estimate_error",
           "fixed_n_error", "check_continuum", "sigma_floor", "FIXED_SAFETY", "RHO_MAX"]

#: Default tolerance in sigma (absolute): quick at the default calls and 100 times above
#: the rounding floor of sigma on the branch.
DEFAULT_TOL = 1e-8
#: Basis sizes tried in turn (ratio about 1.5: each size costs about twice the previous one).
LEVELS = (12, 16, 24, 32, 48, 64, 96, 128, 192, 256)
#: The largest basis tried by :func:`resolved_equilibria`.
MAX_N = LEVELS[-1]
#: Ratio of successive differences at or above which a sequence is not converging.
RHO_MAX = 0.8
#: Factor on ``|sigma_N - sigma_2N|`` for a fixed basis (covers the algebraic regime at the
#: branch end, where the 2N answer still carries a third of the N error).
FIXED_SAFETY = 1.5


def sigma_floor(sigma):
    """Rounding level of sigma on the branch: ``1e-12 + 256 eps |sigma|``.

    Newton converges the gradient to 1e-10 relative to its scale; sigma follows
    to about 1e-13 (differences between bases are at that level once resolved).
    """
    return 1e-12 + 256.0 * np.finfo(float).eps * abs(float(sigma))


def estimate_error(ns, sigmas):
    """A posteriori bound of ``|sigmas[-2] - sigma_continuum|`` from answers at sizes ``ns``.

    The answer of the next-to-last basis is the one bounded: the last basis is
    the refinement that measures it.  With ``d2 = s_k - s_{k-1}`` and, from
    three sizes, ``rho = |d2| / |d1|`` (``d1 = s_{k-1} - s_{k-2}``), the bound is
    ``max(FIXED_SAFETY, 1 / (1 - rho)) |d2| + floor``: the tail of a geometric
    series of differences, which holds for exponential convergence (``rho``
    small: ``|d2|`` is nearly the error itself) and for the algebraic
    convergence at the end of the branch (``rho`` of 0.4-0.6).  If the
    differences do not shrink (``rho >= RHO_MAX``), ``inf``: not resolved.
    """
    s = [float(v) for v in sigmas]
    if len(s) < 2:
        return math.inf
    floor = sigma_floor(s[-2])
    d2 = abs(s[-1] - s[-2])
    factor = FIXED_SAFETY
    if len(s) >= 3:
        d1 = abs(s[-2] - s[-3])
        if d2 > floor:
            rho = d2 / d1 if d1 > 0 else math.inf
            if rho >= RHO_MAX:
                return math.inf
            factor = max(factor, 1.0 / (1.0 - rho))
    return factor * d2 + floor


def check_continuum(d, eqs):
    """Raise :class:`EquilibriumError` unless strong ellipticity holds along the whole rod.

    For each equilibrium of ``eqs`` (one or a list, solutions of ``d``) the
    Legendre matrix of w in (mu', theta') must be positive definite at every x
    (``d.legendre_margins`` or ``d.legendre_margin`` > 0); past its first zero
    the continuum problem has no smooth solution, while the discrete one still
    has solutions (``docs/branch.md``, section 2).  Returns the margins.
    """
    eqs = [eqs] if isinstance(eqs, Equilibrium) else list(eqs)
    if not eqs:
        return np.zeros(0)
    batch = getattr(d, "legendre_margins", None)
    if batch is not None:
        margins = batch(np.array([q.a for q in eqs]), np.array([q.sigma for q in eqs]))
    else:
        margins = np.array([float(d.legendre_margin(q.a, q.sigma)) for q in eqs])
    for q, margin in zip(eqs, margins):
        if not margin > 0.0:
            raise EquilibriumError(
                f"the {getattr(d, 'n_modes', '?')}-mode equilibrium at eta = {q.eta:.10g} (sigma = "
                f"{q.sigma:.10g}) is not a continuum state: strong ellipticity fails (Legendre "
                f"margin {margin:.3g} <= 0), so no smooth solution of the continuum problem stands "
                "behind it", "not_elliptic", f"Legendre margin {margin:.3g} <= 0", q.eta)
    return margins


class _FixedNErrors:
    """Lazy continuum errors of one batch of fixed-N equilibria (computed on first access)."""

    def __init__(self, d, etas, sigmas):
        self.d, self.etas, self.sigmas = d, np.asarray(etas, dtype=float), np.asarray(sigmas)
        self.values = None

    def __call__(self, eta):
        if self.values is None:
            self.values = fixed_n_error(self.d, self.etas, self.sigmas)
        return float(self.values[int(np.argmin(np.abs(self.etas - eta)))])


def fixed_n_error(d, etas, sigmas):
    """Continuum error bounds of sigma answers of the fixed basis ``d`` at ``etas``.

    :func:`estimate_error` of the pair ``(sigma_N, sigma_2N)``, i.e.
    ``FIXED_SAFETY |sigma_N - sigma_2N| + floor``, the 2N answers from one
    batch on a basis twice as large; ``inf`` where the larger basis has no continuum
    state at that amplitude (Newton fails or ellipticity is lost).
    """
    from .galerkin import GalerkinRod
    etas, sigmas = np.atleast_1d(np.asarray(etas, dtype=float)), np.atleast_1d(sigmas)
    fine = GalerkinRod(d.params, 2 * d.n_modes, surface=d.surface)
    try:
        ref = [q.sigma for q in fine.equilibria(etas, check=True)]
    except EquilibriumError:
        ref = []
        for e in etas:
            try:
                ref.append(fine.equilibrium(float(e), check=True).sigma)
            except EquilibriumError:
                ref.append(math.nan)
    ref = np.asarray(ref, dtype=float)
    err = np.array([estimate_error((d.n_modes, fine.n_modes), (s, r)) for s, r in zip(sigmas, ref)])
    return np.where(np.isfinite(err), err, math.inf)


def _solve_level(rod, etas):
    """Equilibria of ``rod`` at ``etas``: one batch, or one by one if the batch fails.

    Returns a list with an Equilibrium or the EquilibriumError per amplitude.
    """
    try:
        return rod.equilibria(etas, check=True)
    except EquilibriumError:
        out = []
        for e in etas:
            try:
                out.append(rod.equilibrium(float(e), check=True))
            except EquilibriumError as exc:
                out.append(exc)
        return out


def resolved_equilibria(params, etas, tol=DEFAULT_TOL, *, surface="truncated", max_n=MAX_N):
    """Continuum equilibria at amplitudes ``etas``, each resolved to ``tol`` in sigma.

    Parameters
    ----------
    params : Params
    etas : array_like
        Non-zero amplitudes ``<u, u_c>/<u_c, u_c>`` of one sign, increasing in |eta|.
    tol : float
        Absolute tolerance on sigma (units of eq. (wtot)); the library picks the
        number of modes, per amplitude, from :data:`LEVELS`.
    surface : {"truncated", "exact"}
    max_n : int
        Largest basis tried.

    Returns
    -------
    list of Equilibrium
        ``sigma_error`` is the a posteriori bound (:func:`estimate_error`),
        ``n_modes`` the basis of the answer (the next larger basis measured it).

    Raises
    ------
    EquilibriumError
        ``status="unresolved"`` if an amplitude is not resolved to ``tol`` by
        ``max_n`` modes (typically: at or past the continuum end of the branch,
        where the convergence in N is algebraic or there is no solution), with
        the estimate reached and the reason.
    """
    from .galerkin import GalerkinRod
    if not isinstance(params, Params):
        raise TypeError(f"params must be a galerkin_rod.Params, got {type(params).__name__}")
    tol = check_scalar("tol", tol, lo=0.0, lo_open=True)
    etas = check_etas(etas)
    levels = [n for n in LEVELS if n <= max_n]
    if len(levels) < 3:
        raise ValueError(f"max_n = {max_n!r} is outside the allowed range [{LEVELS[2]}, inf): "
                         "the error estimate needs three basis sizes")
    hist = [[] for _ in etas]        # (N, sigma, Equilibrium) of each amplitude
    out = [None] * etas.size
    last = [None] * etas.size
    pending = list(range(etas.size))
    for n in levels:
        if not pending:
            break
        rod = GalerkinRod(params, n, surface=surface)
        for i, q in zip(pending, _solve_level(rod, etas[pending])):
            last[i] = q
            if isinstance(q, EquilibriumError):
                hist[i].clear()           # no answer at this size: the sequence restarts
                continue
            hist[i].append((n, q.sigma, q))
            err = estimate_error([h[0] for h in hist[i]], [h[1] for h in hist[i]])
            if err <= tol:
                out[i] = hist[i][-2][2].with_error(err)
        pending = [i for i in pending if out[i] is None]
    if pending:
        i = pending[0]
        q = last[i]
        if isinstance(q, EquilibriumError):
            why = f"the {levels[-1]}-mode problem has no continuum state there ({q})"
        else:
            err = estimate_error([h[0] for h in hist[i]], [h[1] for h in hist[i]])
            why = (f"the error estimate is {err:.3g} with {hist[i][-1][0] if hist[i] else '?'} modes "
                   f"(sigma = {q.sigma:.10g}); near the end of the branch the modal series "
                   "converges only algebraically, and past it there is no continuum solution")
        raise EquilibriumError(
            f"sigma at eta = {etas[i]:.10g} is not resolved to tol = {tol:.3g} by {levels[-1]} "
            f"modes: {why}", "unresolved", why, float(etas[i]))
    return out
