"""The user-facing rods: a discretisation plus the front door (layer "front door").

:class:`GalerkinRod` is :class:`~galerkin_rod.galerkin.GalerkinDiscretization`
and :class:`FiniteDifferenceRod` is
:class:`~galerkin_rod.finite_differences.FiniteDifferenceDiscretization`, each
with the methods that run the solvers on it: ``branch`` (written once, in
:class:`FrontDoor`, for both), ``equilibria``, ``equilibrium``, ``pitchfork``
and, for the Galerkin rod, ``series``.  The discretisation modules import no
solver; the solvers import no rod: a solver that needs the same
discretisation with another number of modes asks ``d.with_modes(n)``, which
returns the class of ``d``, so a ``GalerkinRod`` yields a ``GalerkinRod``
(:mod:`galerkin_rod._layers`, ``docs/architecture.md``).

The solvers (and :mod:`galerkin_rod.newton`) are imported on first call
(``gr.GalerkinRod(p).sigma_c()`` loads none of them).
"""
from __future__ import annotations

import math

import numpy as np

from ._blas import single_threaded_blas
from .finite_differences import BANDS, FiniteDifferenceDiscretization
from .galerkin import GalerkinDiscretization
from .params import check_eta, check_scalar

__all__ = ["FrontDoor", "GalerkinRod", "FiniteDifferenceRod"]


class FrontDoor:
    """The front door every rod shares: :meth:`branch` on the rod's discretisation.

    A mixin over a discretisation of :class:`galerkin_rod.problem.Discretization`.
    ``FAIL_FAST`` (class attribute): whether a trace that stops at
    ``"ellipticity"`` without explicit settings rejects an overshooting step at
    once (``fail_fast=True``).
    """

    FAIL_FAST = False

    def branch(self, eta_max=1.0, max_steps=200, settings=None, stop_at=("ellipticity",),
               direction=+1, progress=None, *, continuum_end=None, **changes):
        """Trace the bifurcated branch from sigma_c by pseudo-arclength continuation.

        Parameters
        ----------
        eta_max : float
            Stop at ``|eta| = eta_max`` (located exactly).
        max_steps : int
            Maximum number of continuation steps.
        settings : ContinuationSettings, optional
            Full settings; ``eta_max``, ``max_steps`` and any ``changes``
            (field names of :class:`~galerkin_rod.continuation.ContinuationSettings`)
            override it.
        stop_at : str or tuple of str
            Event kinds that end the branch (default: the ``ellipticity``
            event, past which the continuum problem is ill-posed); a single
            string is one kind.  With ``"ellipticity"`` the branch ends at the
            *continuum* limit, located by
            :func:`galerkin_rod.continuum.end_at_continuum` (an event with
            ``discrete=False`` and error bars); the discrete problem's own event
            is kept with ``discrete=True``.  Use ``()`` to continue the
            discrete problem beyond it.  For a :class:`GalerkinRod` without
            ``settings``, a trace that stops at ``"ellipticity"`` rejects an
            overshooting step at once (``fail_fast=True``; a ``changes`` entry
            overrides it).
        direction : {+1, -1}
            Half-branch (sign of eta).
        progress : bool or callable(step, eta, sigma), optional
            ``True``: a tqdm step counter on stderr (optional extra
            ``progress``); a callable is called after each accepted point.
        continuum_end : dict, optional
            ``metadata["continuum_end"]`` of this branch traced on another basis
            (the continuum end does not depend on the basis): reused, not located
            again, when this basis's own ellipticity event lies beyond it along
            the branch (``gr.branch`` passes it from basis to basis as it climbs).

        Returns
        -------
        Branch
            Events ``bifurcation``, ``crease``, ``ellipticity``, ``fold``,
            ``stability``, ``stop``; ``status`` ``"completed"`` or why it was
            cut short; see :func:`galerkin_rod.continuum.trace_to_continuum_end`
            and :func:`galerkin_rod.continuation.trace_branch`.

        Warns
        -----
        galerkin_rod.analytic.NoBifurcationWarning
            If ``sigma_c >= 1``: no tissue with non-negative tensions reaches
            this branch.
        """
        from .continuum import trace_to_continuum_end
        stops = (stop_at,) if isinstance(stop_at, str) else tuple(stop_at)
        if self.FAIL_FAST and settings is None and "ellipticity" in stops:
            # the trace ends at the first loss of ellipticity, before the discrete branch
            # twists: an overshooting step is rejected at once
            changes.setdefault("fail_fast", True)
        return trace_to_continuum_end(self, eta_max, max_steps, settings, stop_at, direction,
                                      progress, continuum_end=continuum_end, **changes)


class GalerkinRod(FrontDoor, GalerkinDiscretization):
    """The Fourier-Galerkin rod: :class:`~galerkin_rod.galerkin.GalerkinDiscretization`
    (parameters, attributes and errors as there) with the front door.

    ``GalerkinRod(params, n_modes=None, surface="truncated", transform="auto",
    n_quad=None)``; :meth:`branch`, :meth:`equilibria`, :meth:`equilibrium`,
    :meth:`series` and :meth:`pitchfork` run the solvers on it.

    Warns
    -----
    LargeProblemWarning
        For ``n_modes > LARGE_N_MODES`` (512): the work takes long.
    galerkin_rod.analytic.NoBifurcationWarning
        From :meth:`branch` when ``sigma_c >= 1``.
    """

    FAIL_FAST = True

    @single_threaded_blas
    def pitchfork(self):
        """Lyapunov-Schmidt coefficients at sigma_c; see
        :func:`galerkin_rod.reduction.modal_pitchfork`."""
        from .reduction import modal_pitchfork
        return modal_pitchfork(self)

    def series(self, order=None):
        """Taylor series of the bifurcated branch at the pitchfork (cached per order).

        See :func:`galerkin_rod.series.branch_series`; ``order`` defaults to
        :data:`galerkin_rod.series.DEFAULT_ORDER`.

        Returns
        -------
        BranchSeries
        """
        from .series import DEFAULT_ORDER, branch_series
        order = DEFAULT_ORDER if order is None else int(check_scalar("order", order, lo=3))
        cache = self.__dict__.setdefault("_series", {})      # order -> BranchSeries
        ser = cache.get(order)
        if ser is None:
            ser = cache[order] = branch_series(self, order)
        return ser

    @single_threaded_blas
    def equilibrium(self, eta, method="series", check=True, **kwargs):
        """Equilibrium on the bifurcated branch at the Lyapunov-Schmidt amplitude ``eta``.

        ``eta = <u, u_c> / <u_c, u_c>`` with ``u = (mu - mu0, theta)`` and
        ``u_c = (sin 2 pi x, kappa (1 - cos 2 pi x))``.  See :meth:`equilibria`.

        Returns
        -------
        Equilibrium
            ``sigma``, ``eta``, ``a`` and ``mu(x)``, ``theta(x)`` on any grid;
            ``sigma_error`` (computed on first access) bounds its distance
            from the continuum answer.

        Raises
        ------
        EquilibriumError
            If Newton fails, or (``check=True``) the solution is not a
            continuum state (status and reason attached).
        """
        return self.equilibria([check_eta(eta)], method=method, check=check, **kwargs)[0]

    def _equilibrium(self, eta, verify=True, **kwargs):
        """:meth:`equilibrium` with ``check=True``; ``verify`` as in :meth:`_equilibria`."""
        return self._equilibria([check_eta(eta)], "series", True, verify, **kwargs)[0]

    @single_threaded_blas
    def equilibria(self, etas, method="series", check=True, **kwargs):
        """Equilibria of this N-mode problem at several amplitudes (one sign, increasing |eta|).

        These are answers of the discrete problem; each carries
        ``sigma_error``, its distance from the continuum answer, computed on
        first access from a basis twice as large
        (:func:`galerkin_rod.resolution.fixed_n_error`).  For continuum answers
        to a tolerance, with the basis chosen per amplitude, use
        :func:`galerkin_rod.equilibria` (``tol=...``).

        Parameters
        ----------
        etas : array_like
        method : {"series", "march"}
            ``"series"`` (default): Newton corrections of the branch series
            (:meth:`series`), all amplitudes in one batch, marching only
            beyond the reach of the series
            (:func:`galerkin_rod.equilibrium.series_equilibria`; keywords
            ``order``, ``tol``, ``max_iter``, ``polish_steps``, ``step``).
            ``"march"``: one amplitude march from the pitchfork
            (:func:`galerkin_rod.equilibrium.march_equilibria`; keywords
            ``step``, ``tol``, ``max_iter``).  Both return converged
            solutions of the same discrete problem.  ``tol`` here is the
            Newton tolerance on the gradient of this problem.
        check : bool
            Refuse (raise :class:`EquilibriumError`) a solution with no
            continuum solution behind it: status ``"not_elliptic"`` where
            strong ellipticity fails somewhere on the rod
            (:func:`galerkin_rod.resolution.check_continuum`), ``"no_continuum"``
            where the basis twice as large has no strongly elliptic equilibrium
            next to it (past the continuum end of the branch, where the N-mode
            problem can still be elliptic).  ``False`` keeps such discrete
            solutions (studies of the discrete problem).

        Returns
        -------
        list of Equilibrium
        """
        if not isinstance(check, bool):
            raise TypeError(f"check = {check!r} must be a bool")
        return self._equilibria(etas, method, check, check, **kwargs)

    def _equilibria(self, etas, method, check, verify, **kwargs):
        """:meth:`equilibria`; ``verify`` adds the existence check on the basis twice as large."""
        from .equilibrium import EquilibriumError, march_equilibria, series_equilibria
        from .resolution import _FixedNErrors, check_continuum
        if method == "series":
            order = kwargs.pop("order", None)
            out = series_equilibria(self, etas, series=self.series(order), **kwargs)
        elif method == "march":
            out = march_equilibria(self, etas, **kwargs)
        else:
            raise ValueError(f"method = {method!r} is not one of ('series', 'march')")
        if check:
            check_continuum(self, out)
        errors = _FixedNErrors(self, [q.eta for q in out], [q.sigma for q in out],
                               np.array([q.a for q in out]))
        if verify and out:
            # a state of this basis with no strongly elliptic equilibrium of the basis twice as
            # large next to it has no continuum solution behind it (e.g. past the continuum end,
            # where the N-mode problem is still elliptic): refuse it
            bad = [q for q in out if not math.isfinite(errors(q.eta))]
            if bad:
                q = bad[0]
                why = (f"the {2 * self.n_modes}-mode problem has no strongly elliptic equilibrium "
                       f"next to this state")
                raise EquilibriumError(
                    f"the {self.n_modes}-mode equilibrium at eta = {q.eta:.10g} (sigma = "
                    f"{q.sigma:.10g}) has no continuum solution behind it: {why} (past the "
                    "continuum end of the branch, or a basis too small to resolve it)",
                    "no_continuum", why, q.eta)
        return [q.with_error(errors) for q in out]


class FiniteDifferenceRod(FrontDoor, FiniteDifferenceDiscretization):
    """The finite-difference rod: :class:`~galerkin_rod.finite_differences.FiniteDifferenceDiscretization`
    (parameters, attributes and errors as there) with the front door.

    ``FiniteDifferenceRod(params, n_cells=64, surface="truncated")``;
    :meth:`branch`, :meth:`equilibria`, :meth:`equilibrium`,
    :meth:`newton_banded` and :meth:`pitchfork` run the solvers on it.
    """

    @single_threaded_blas
    def pitchfork(self):
        """Lyapunov-Schmidt reduction of ``E_h`` at its own sigma_c (section 4).

        :func:`galerkin_rod.reduction.lyapunov_schmidt` on the grid (sparse
        Hessians, one sparse LU of the bordered eq. (vaa), O(n)): ``beta2``,
        ``Psi``, ``Upsilon`` are those of the discrete branch, the continuum
        values ``+ O(h^2)`` (``tests/test_finite_differences.py``), with
        ``u_c`` the discrete null vector at amplitude 1.

        Returns
        -------
        Pitchfork
            ``source = "finite differences (discrete Lyapunov-Schmidt)"``;
            ``details`` as there (``n_cells``, ``u_c``, ``u_tilde``, residuals).

        Raises
        ------
        ValueError
            If ``f_eta_beta = 0`` (no transversal crossing).
        """
        from .reduction import lyapunov_schmidt
        return lyapunov_schmidt(self, "finite differences (discrete Lyapunov-Schmidt)")

    @single_threaded_blas
    def equilibrium(self, eta, **kwargs):
        """Equilibrium at amplitude ``eta`` by the protocol's dense solver.

        See :func:`galerkin_rod.equilibrium.solve_equilibrium`; for large grids
        :meth:`equilibria` (banded) is much faster.
        """
        from .equilibrium import solve_equilibrium
        return solve_equilibrium(self, eta, **kwargs)

    def newton_banded(self, a0, sigma0, eta, *, tol=1e-10, max_iter=25):
        """Solve ``gradient = 0``, ``amplitude = eta`` by Newton with banded bordered solves.

        The bordered system ``[[H, g_sigma], [l^T, 0]]`` is solved by block
        elimination (Keller's bordering algorithm) with one banded LU of ``H``
        per iteration, O(n); it is regular for ``eta != 0`` away from folds.
        Same equations, tolerance, damping and result type as
        :func:`galerkin_rod.continuation.newton_equilibrium` (one Newton,
        :func:`galerkin_rod.newton.solve`, with the :class:`~galerkin_rod.newton.Banded`
        strategy), plus one polishing step kept if it does not increase the residual.

        Returns
        -------
        NewtonResult
            ``a``, ``sigma`` are ``None`` unless it converged.
        """
        from .newton import Banded, Policy, bordered_newton, equilibrium_result
        eta = check_scalar("eta", eta)
        ell = self.amplitude_vector()
        z0 = np.append(self._check_a(a0, "a0"), check_scalar("sigma0", sigma0))
        out = bordered_newton(self, z0, np.append(ell, 0.0), lambda z: ell @ z[:-1] - eta, tol=tol,
                              max_iter=max_iter, policy=Policy(polish_steps=1),
                              solver=Banded(BANDS))   # Keller bordering on the band, one polish
        return equilibrium_result(out, self.size, eta)

    @single_threaded_blas
    def equilibria(self, etas, *, step=0.03, tol=1e-10, max_iter=25, solver="banded"):
        """Equilibria at several amplitudes from one march
        (:func:`galerkin_rod.equilibrium.march_equilibria`).

        ``solver="banded"`` uses :meth:`newton_banded` (O(n) per iteration),
        ``"dense"`` the protocol's :func:`~galerkin_rod.continuation.newton_equilibrium`.
        """
        from .equilibrium import march_equilibria
        if solver not in ("banded", "dense"):
            raise ValueError(f"solver = {solver!r} is not one of ('banded', 'dense')")
        newton = None
        if solver == "banded":
            newton = lambda d, a0, s0, e, tol, max_iter: d.newton_banded(a0, s0, e, tol=tol,
                                                                         max_iter=max_iter)
        return march_equilibria(self, etas, step=step, tol=tol, max_iter=max_iter, newton=newton)
