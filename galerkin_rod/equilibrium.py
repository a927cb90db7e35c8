"""Equilibria on the bifurcated branch at a prescribed amplitude eta.

Works on any discretization of the protocol
:class:`galerkin_rod.problem.Discretization` (:mod:`galerkin_rod.continuation`),
which includes ``fields(a, x)``
(returning ``mu``, ``mu_x``, ``theta``, ``theta_x`` on points ``x``), e.g.
:class:`galerkin_rod.rods.GalerkinRod`.

The amplitude is the paper's Lyapunov-Schmidt coordinate (decomposition
(decomp)): ``eta = <u, u_c> / <u_c, u_c>`` with ``u = (mu - mu0, theta)`` and
``u_c = (sin 2 pi x, kappa (1 - cos 2 pi x))`` (eq. (Nuc)).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .continuation import newton_equilibria, newton_equilibrium
from .params import check_array, check_eta, check_etas, check_scalar
from .series import DEFAULT_ORDER, REACH_DELTA, branch_series

__all__ = ["Equilibrium", "EquilibriumError", "solve_equilibrium", "march_equilibria",
           "series_equilibria", "check_eta", "check_etas"]


class EquilibriumError(RuntimeError):
    """Newton could not reach the requested equilibrium; ``status`` and ``reason`` say why."""

    def __init__(self, message, status, reason, eta):
        super().__init__(message)
        self.status, self.reason, self.eta = status, reason, eta


@dataclass(frozen=True, eq=False)
class Equilibrium:
    """A converged equilibrium ``(a, sigma)`` of a discretization.

    Attributes
    ----------
    sigma : float
        Apico-basal imbalance (units of eq. (wtot)).
    eta : float
        Lyapunov-Schmidt amplitude.
    a : ndarray
        Coefficient vector of the discretization.
    iterations : int
        Newton iterations of the final solve.
    residual : float
        ``max |gradient|`` at the solution.
    sigma_error : float
        Bound on the distance of ``sigma`` from the continuum value (property).
    n_modes : int or None
        Basis size of the solution (property).
    """

    sigma: float
    eta: float
    a: np.ndarray
    iterations: int
    residual: float
    model: object = field(repr=False)
    error: object = field(default=None, repr=False, compare=False)

    @property
    def sigma_error(self):
        """Bound on ``|sigma - sigma_continuum|`` (units of eq. (wtot)).

        Set by :func:`galerkin_rod.resolution.resolved_equilibria` (a tolerance
        chose the basis); for an equilibrium of a fixed basis it is computed on
        first access from the basis twice as large
        (:func:`galerkin_rod.resolution.fixed_n_error`).  NaN if the model
        cannot estimate it.
        """
        e = self.error
        if callable(e):
            e = float(e(self.eta))
            object.__setattr__(self, "error", e)
        return math.nan if e is None else float(e)

    @property
    def n_modes(self):
        """Number of modes of the basis this equilibrium was solved on (None if not modal)."""
        return getattr(self.model, "n_modes", None)

    def with_error(self, error):
        """The same equilibrium with ``sigma_error = error`` (a float or a lazy callable)."""
        return Equilibrium(self.sigma, self.eta, self.a, self.iterations, self.residual,
                           self.model, error)

    def fields(self, x):
        """``RodFields(x, mu, mu_x, theta, theta_x)`` at points ``x`` in [0, 1].

        Like a numpy ufunc: a scalar ``x`` gives scalars, an array of any shape
        gives arrays of that shape.

        Raises
        ------
        ValueError
            If some ``x`` lies outside [0, 1] (the rod's reference interval;
            the modal fields are periodic outside it, the rod is not) or is
            not finite.
        """
        x = check_array("x", x, lo=0.0, hi=1.0)
        f = self.model.fields(self.a, x.ravel())
        return type(f)(*(np.reshape(v, x.shape)[()] for v in f))

    def mu(self, x):
        """Transverse stretch ``mu(x) = mu0 + xi(x)`` (``x`` in [0, 1], see :meth:`fields`)."""
        return self.fields(x).mu

    def theta(self, x):
        """Rotation ``theta(x)`` (``x`` in [0, 1], see :meth:`fields`)."""
        return self.fields(x).theta

    def hessian_eigenvalues(self):
        """Ascending eigenvalues of the Hessian (Morse index = number < 0)."""
        return np.linalg.eigvalsh(self.model.hessian(self.a, self.sigma))

    def n_negative(self):
        """Number of negative Hessian eigenvalues (0 means stable)."""
        lam = self.hessian_eigenvalues()
        return int(np.sum(lam < -1e-10 * np.abs(lam).max()))

    def shape(self, n_points=2001):
        """Midline and apical/basal curves (:func:`galerkin_rod.shapes.deformed_shape`)."""
        from .shapes import deformed_shape
        return deformed_shape(self.mu, self.theta, self.model.params.eps, n_points=n_points)


def solve_equilibrium(d, eta, *, step=0.03, tol=1e-10, max_iter=25):
    """Equilibrium of ``d`` on the bifurcated branch at amplitude ``eta``.

    Starts from the pitchfork predictor ``a = eta u_c``,
    ``sigma = sigma_c + beta2 eta^2 / 2`` (eq. (bpp)) and, for larger
    ``|eta|``, marches in amplitude steps of at most ``step`` with a secant
    predictor, solving the bordered system at fixed eta at every step
    (:func:`march_equilibria` with one amplitude).

    Parameters
    ----------
    d : discretization (continuation protocol with ``critical_vector``,
        ``sigma_c`` and ``pitchfork``)
    eta : float
        Amplitude, ``eta != 0``; the sign selects the half-branch (Z2 symmetry).
    step : float
        Largest amplitude increment of the march, > 0.
    tol : float
        Newton tolerance on ``max |gradient|``.

    Returns
    -------
    Equilibrium

    Raises
    ------
    EquilibriumError
        When Newton fails at some step (e.g. past the end of the smooth
        branch); its ``status``, ``reason`` and ``eta`` say where and why.
        No unconverged state is ever returned.
    """
    return march_equilibria(d, [check_eta(eta)], step=step, tol=tol, max_iter=max_iter)[0]


def march_equilibria(d, etas, *, step=0.03, tol=1e-10, max_iter=25, newton=None, history=()):
    """Equilibria at the amplitudes ``etas`` (same sign, increasing |eta|) from one march.

    Marches from the pitchfork predictor ``a = eta u_c``,
    ``sigma = sigma_c + beta2 eta^2 / 2`` (eq. (bpp)) in amplitude steps of at
    most ``step``, through every requested eta, with a secant predictor --
    each Newton solve is the bordered system at fixed eta
    (:func:`galerkin_rod.continuation.newton_equilibrium` by default).  Works
    on any discretization of the continuation protocol.

    Parameters
    ----------
    d : galerkin_rod.problem.Discretization
    etas : array_like
        Non-zero amplitudes of one sign, strictly increasing in ``|eta|``.
    step : float
        Largest amplitude increment, > 0.
    tol, max_iter : Newton tolerance and iteration limit.
    newton : callable(d, a0, sigma0, eta, tol, max_iter) -> NewtonResult, optional
        Default :func:`galerkin_rod.continuation.newton_equilibrium` (dense).
    history : sequence of (eta, a, sigma), optional
        Up to two converged equilibria (increasing ``|eta|``, same sign, below
        the first requested one) to start the march from instead of the
        pitchfork (their secant is the first predictor).

    Returns
    -------
    list of Equilibrium
        One per requested eta.

    Raises
    ------
    ValueError
        On bad ``etas`` or ``step``.
    EquilibriumError
        If Newton fails at some step (no unconverged state is returned).
    """
    etas = check_etas(etas)
    step = check_scalar("step", step, lo=0.0, lo_open=True)
    if newton is None:
        newton = lambda d_, a0, s0, e, tol, max_iter: newton_equilibrium(
            d_, a0, s0, e, tol=tol, max_iter=max_iter, polish=True)
    hist = [(float(h[0]), np.asarray(h[1], dtype=float), float(h[2])) for h in history][-2:]
    if hist and not (abs(hist[-1][0]) < abs(etas[0]) and hist[-1][0] * etas[0] > 0):
        raise ValueError(f"history ends at eta = {hist[-1][0]!r}; it must lie below the first "
                         f"requested eta = {etas[0]!r} on the same side")
    if len(hist) < 2:
        c = np.asarray(d.critical_vector(), dtype=float)
        ell = d.amplitude_vector
        ell = np.asarray(ell() if callable(ell) else ell, dtype=float)
        c = c / float(ell @ c)
        sc, beta2 = float(d.sigma_c()), float(d.pitchfork().beta2)
    path, prev = [], hist[-1][0] if hist else 0.0
    for e in etas:
        n = max(1, int(math.ceil(abs(e - prev) / step - 1e-9)))
        path.extend((prev + (e - prev) * k / n, k == n) for k in range(1, n + 1))
        prev = e
    out = []
    for e, wanted in path:
        if len(hist) >= 2:
            (e1, a1, s1), (e2, a2, s2) = hist[-2], hist[-1]
            w = (e - e2) / (e2 - e1)
            a0, s0 = a2 + w * (a2 - a1), s2 + w * (s2 - s1)
        elif hist:                         # one history point: step along the pitchfork shape
            e2, a2, s2 = hist[-1]
            a0, s0 = a2 + (e - e2) * c, s2 + 0.5 * beta2 * (e * e - e2 * e2)
        else:
            a0, s0 = e * c, sc + 0.5 * beta2 * e * e
        res = newton(d, a0, s0, e, tol, max_iter)
        if not res.converged:
            raise EquilibriumError(f"no equilibrium found at eta = {e:.10g}: Newton {res.status} "
                                   f"({res.reason})", res.status, res.reason, float(e))
        hist.append((float(e), res.a, res.sigma))
        if wanted:
            out.append(Equilibrium(float(res.sigma), float(res.eta), res.a, int(res.iterations),
                                   float(res.residual), d))
    return out


def series_equilibria(d, etas, *, order=DEFAULT_ORDER, tol=1e-10, max_iter=25, polish_steps=1,
                      series=None, reach_delta=REACH_DELTA, step=0.03):
    """Equilibria at amplitudes ``etas``: series predictor, Newton corrector.

    The branch series (:func:`galerkin_rod.series.branch_series`) predicts ``a(eta)``,
    ``sigma(eta)`` at every requested amplitude within its reach
    (:meth:`~galerkin_rod.series.BranchSeries.validity` with ``reach_delta``); those are corrected
    together by the batched bordered Newton method at fixed eta
    (:func:`galerkin_rod.continuation.newton_equilibria`), converged to
    ``max |residual| <= tol``.  A correction larger than a tenth of the
    predicted state is rejected (the prediction was not close to the
    branch).  Amplitudes beyond the reach, or whose correction failed, are
    marched (:func:`march_equilibria`) from the
    last two converged ones (in steps at most twice their spacing), and if
    that fails by the plain march through all of ``etas``, so this route
    fails only where the march fails.

    Parameters
    ----------
    d : GalerkinRod
    etas : array_like
        Non-zero amplitudes of one sign, strictly increasing in ``|eta|``.
    order : int
        Series order (ignored if ``series`` is given).
    tol, max_iter : Newton tolerance and iteration limit.
    polish_steps : int
        Extra Newton steps after convergence (kept while they halve the
        residual); a prediction already 1000 times below ``tol`` is returned
        as it is.
    series : BranchSeries, optional
        Reuse a computed series.
    reach_delta : float
        Relative size of the last series term that bounds the reach.
    step : float
        Largest amplitude step of the march beyond the reach (as in
        :func:`galerkin_rod.equilibrium.march_equilibria`).

    Returns
    -------
    list of Equilibrium
        ``iterations`` counts the Newton steps from the series prediction
        (from the march predictor for marched amplitudes).

    Raises
    ------
    EquilibriumError
        If the march fails at some amplitude.
    """
    etas = check_etas(etas)
    max_iter = int(check_scalar("max_iter", max_iter, lo=1))
    polish_steps = int(check_scalar("polish_steps", polish_steps, lo=0))
    step = check_scalar("step", step, lo=0.0, lo_open=True)
    ser = branch_series(d, order) if series is None else series
    reach = ser.validity(reach_delta)
    inside = np.abs(etas) <= reach
    targets = etas[inside]
    if not inside.all() and targets.size < 2:
        # seed the march with two series points at the edge of the reach
        sign = 1.0 if etas[0] > 0 else -1.0
        seeds = sign * reach * np.array([0.9, 1.0])
        targets = np.concatenate([targets, seeds[np.abs(seeds) > np.abs(targets[-1:]).max(initial=0)]])
    A0 = ser.a(targets)
    results = newton_equilibria(d, A0, ser.sigma(targets), targets, tol=tol, max_iter=max_iter,
                                polish_steps=polish_steps) if targets.size else []
    found = {}
    ok = [i for i, res in enumerate(results) if res.converged]
    if ok:                                        # corrections must be small against the state
        corr = np.linalg.norm(np.array([results[i].a for i in ok]) - A0[ok], axis=1)
        ok = [i for i, c in zip(ok, corr <= 0.1 * np.linalg.norm(A0[ok], axis=1)) if c]
    for i in ok:
        res = results[i]
        found[float(targets[i])] = Equilibrium(res.sigma, res.eta, res.a, res.iterations,
                                               res.residual, d)
    out = [found.get(float(e)) for e in etas]
    missing = [i for i, q in enumerate(out) if q is None]
    if missing:
        first = etas[missing[0]]
        hist = [(q.eta, q.a, q.sigma) for q in sorted(found.values(), key=lambda q: abs(q.eta))
                if abs(q.eta) < abs(first)][-2:]
        # march on from the converged ones in steps no longer than twice their spacing; if that
        # fails, the plain march from the pitchfork (so this is never less robust than it)
        near = step if len(hist) < 2 else min(step, 2.0 * abs(hist[1][0] - hist[0][0]))
        try:
            marched = march_equilibria(d, etas[missing], step=near, tol=tol, max_iter=max_iter,
                                       history=hist)
        except EquilibriumError:          # the plain march through all requested amplitudes
            full = march_equilibria(d, etas, step=step, tol=tol, max_iter=max_iter)
            marched = [full[i] for i in missing]
        for i, q in zip(missing, marched):
            out[i] = q
    return out
