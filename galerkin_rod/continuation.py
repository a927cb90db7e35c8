"""Pseudo-arclength continuation of the bifurcated branch, with event location.

The continuation depends on a *protocol*, not on a class (as in pacopy),
written down with docstrings as :class:`galerkin_rod.problem.Discretization`
(batched Newton: :class:`~galerkin_rod.problem.BatchedDiscretization`): a
discretization ``d`` of the energy ``E(a, sigma)`` with ``n = d.size``
unknowns provides

* ``d.size``; ``d.energy(a, sigma)``; ``d.gradient(a, sigma)`` (n,);
  ``d.hessian(a, sigma)`` (n, n) symmetric; ``d.gradient_sigma(a)`` (n,),
  the sigma-derivative of the gradient (the energy is affine in sigma);
* ``d.amplitude(a)`` -> eta and ``d.amplitude_vector`` (n,) (an array
  attribute or a zero-argument method returning it), with
  ``eta = amplitude_vector . a``;
* optionally ``d.sigma_c()`` (a guess for the critical value, eq. (sigmac);
  it is refined on the discrete problem), ``d.critical_vector()`` (null
  vector at the bifurcation, any scale; it is rescaled to amplitude 1),
  ``d.pitchfork()`` (an object with ``.beta2``, eq. (bpp): sigma ~ sigma_c +
  beta2 eta^2 / 2), ``d.symmetry(a)`` (the Z2 map, used by
  :meth:`~galerkin_rod.branch.Branch.mirrored`), ``d.event_functions()``
  (dict kind -> callable (a, sigma) -> float whose sign change marks an
  event, e.g. ``{"crease": ..., "ellipticity": ...}``), and ``d.params``,
  ``d.n_modes``, ``d.surface`` (copied into the branch metadata).

The trivial configuration ``a = 0`` must be an equilibrium for every sigma
(eq. (trivial)).

Algorithm (Keller's pseudo-arclength method, as in AUTO-07p)
-----------------------------------------------------------
1. *Start*: sigma_c is refined as the zero of the Hessian eigenvalue of
   ``H(0, sigma)`` belonging to the critical mode: by Newton on the null pair
   ``H(0, sigma) v = 0``, ``c . v = c . c`` when ``d.critical_vector()`` gives
   ``c``, else by a secant iteration on the eigenvalue nearest zero (whose
   eigenvector is then ``c``); ``c`` is rescaled to amplitude 1.
2. *Branch switching*: the first point is solved at fixed ``eta1 = +-ds0``
   (:func:`newton_equilibrium`) from the branch series
   (:func:`galerkin_rod.series.branch_series`, for a
   :class:`~galerkin_rod.problem.SeriesDiscretization`; its ``beta2`` is
   reported) or else the pitchfork predictor ``a = eta1 c``,
   ``sigma = sigma_c + beta2 eta1^2 / 2``.
3. *Steps*: tangent ``t = (t_a, t_sigma)`` from the bordered system
   ``[[H, g_sigma], [t_prev^T M]] t = [0, 1]`` (whose LU factorisation also
   gives the sign of ``det [[H, g_sigma], [t^T]]``), predictor: the
   branch series where it meets the arclength hyperplane while the trace is
   within the series' reach (:meth:`_Tracer.predict`), else ``z + ds t`` (or
   the secant); corrector Newton on ``gradient = 0`` plus the arclength
   equation ``<z - z_prev, t>_M = ds``.  The predictor changes only the
   Newton iterations, not the point (the solution on the hyperplane).
4. *Metric*: ``<(a, s), (b, r)>_M = a.b / |c|^2 + sigma_weight * s r``,
   so near the bifurcation (``a ~ eta c``) a step of length ``ds`` changes
   the amplitude by about ``ds``, and ``sigma_weight`` sets how much a pure
   change of sigma counts.  ``ds`` is therefore measured in units of eta.
5. *Step control*: ``ds`` grows by ``grow_factor`` after a corrector that
   converged in at most ``fast_newton_iter`` iterations, shrinks after one
   needing more than twice that, and is halved (retrying) after a failed
   corrector (damped Newton, or with ``fail_fast`` one that gives up at the
   first step not decreasing a residual far from tol; a
   ValueError/ArithmeticError from ``d``, e.g. mu <= 0, counts as a
   failure) or a tangent that turned by more than
   ``max_tangent_angle``; the branch stops with status ``"step_too_small"``
   when ``ds < ds_min``.  A step holding several singular points is bisected
   until they are separated (or closer than ``ds_resolve``).
6. *Stops*: ``|eta| = eta_max`` (solved at exactly that eta) and ``sigma`` on
   a bound of ``sigma_bounds`` (located to event_tol) end the branch on the
   boundary; ``max_steps`` ends it early (status ``"max_steps"``).

Events (test function whose sign change between two accepted points marks it)
--------------------------------------------------------------------------
``fold``
    ``d sigma / ds`` changes sign while ``det [[H, g_sigma], [t^T]]`` does
    not (a limit point: a Hessian eigenvalue crosses zero there, so a
    ``stability`` event accompanies it); stored in ``event_values["fold"]``
    and located on ``d sigma / ds`` (equivalently ``d sigma / d eta = 0``).
``stability``
    ``n_negative`` (the Hessian's negative eigenvalues, :func:`_n_negative`)
    changes; located as the zero of the Hessian eigenvalue ``lambda_k``
    (ascending order, ``k = min`` of the two Morse indices).
``bifurcation``
    the starting branch point (with the refined sigma_c) and any later
    simple branch point, detected by a sign change of
    ``det [[H, g_sigma], [t^T]]`` (its sign is ``event_values["bifurcation"]``;
    it changes at simple branch points but not at folds).  If ``d sigma / ds``
    changes sign too, it is a pitchfork passed along its bifurcated branch
    (sigma turns, the critical eigenvalue touches zero without crossing),
    e.g. a symmetric configuration or the branch returning through a branch
    point; this is reported as ``bifurcation``, not ``fold``.  Located on
    the crossing eigenvalue or on the determinant.
user kinds
    ``d.event_functions()``; located on the test function itself.
``stop``
    the last event, with the stop reason.

Every location is an Illinois (modified regula falsi) iteration, safeguarded
by bisection, in the secant parameter of the step: each trial point is
re-solved by the arclength corrector on the secant hyperplane (this is
``newton_equilibrium`` at fixed eta where eta is monotone, and also works
through turning points of eta).  The test functions that are smooth along
the branch (user kinds, sigma bounds) take inverse quadratic interpolation
steps and chord re-solves; those of singular points keep Illinois and fresh
Jacobians (their re-solves are ill-conditioned).  An event is ``converged``
when the two bracketing equilibria differ by ``<= event_tol`` in eta and in
the metric.
Near branch points the equilibria are ill-conditioned (two branches cross):
the achievable accuracy is then about the square root of the rounding
error (typically 1e-7 to 1e-9), and such events are reported with
``converged = False`` and a message saying how far apart the bracketing
solutions remained; the bracket of an unconverged event is indicative only.

References
----------
H. B. Keller, "Numerical solution of bifurcation and nonlinear eigenvalue
problems", in Applications of Bifurcation Theory, Academic Press (1977).
E. J. Doedel et al., AUTO-07p (2007).  BifurcationKit.jl (ContinuationPar,
ContResult, SpecialPoint).
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
import numpy as np

from ._blas import single_threaded_blas
from .branch import EVENT_KINDS, Branch, Event, jsonable
from .newton import (DENSE, LU, POLISHED, SMALL_SYSTEM, NewtonResult, amplitude_vector,
                     batch_targets, bordered_matrix, bordered_newton, bordered_newton_batch,
                     equilibrium_result, newton, residual_scale)
from .params import check_scalar
from .problem import SeriesDiscretization

__all__ = ["ContinuationSettings", "NewtonResult", "newton_equilibrium", "trace_branch"]

#: A trial point of an event location is rejected (as lying on another
#: branch) when the corrector moved it farther than the bracket's arclength
#: from its predictor, or than this floor (metric units, i.e. about eta):
#: near a branch point the corrector is ill-conditioned and legitimately
#: moves by more than the (tiny) bracket.
_JUMP_FLOOR = 1e-6

#: The pseudo-arclength corrector of ``ContinuationSettings(fail_fast=True)`` (the trace to
#: the first loss of ellipticity): :data:`~galerkin_rod.newton.POLISHED` that fails at a Newton
#: step not decreasing a residual above ``1e3 tol`` and at a stall, and polishes with the
#: Jacobian of the last Newton step.  (:data:`~galerkin_rod.newton.POLISHED` itself keeps
#: fresh Jacobians: near branch points, which a trace past the loss of ellipticity meets,
#: chord polishing stalls earlier and moves the points and events there by up to ~1e-8.)
_FAIL_FAST = dataclasses.replace(POLISHED, accept_stalled=False, polish_chord=True,
                                 damp_within=1e3)

#: The re-solves of a smooth event location (:meth:`_Tracer.locate`): chord steps from the
#: LU factors of the first Jacobian, damped, polished to roundoff, not at all from a predictor
#: already there (``1e-5 newton_tol``; the trial points close in on each other).  The tests
#: of singular points keep :data:`~galerkin_rod.newton.POLISHED`: there chord polishing
#: stalls earlier and moves the located branch point by up to ~1e-8.
_RESOLVE = dataclasses.replace(POLISHED, chord=True, settled=1e-5)

#: Relative threshold below which the critical eigenvalue at the starting
#: bifurcation point is treated as zero when counting negative eigenvalues.
_ZERO_EIG_REL = 1e-8


# ============================================================================ settings
@dataclass(frozen=True)
class ContinuationSettings:
    """All continuation parameters, validated once (cf. BifurcationKit's ContinuationPar).

    Parameters
    ----------
    ds0 : float
        First step (eta units, see the module doc), ``ds_min <= ds0 <= ds_max``.
    ds_min, ds_max : float
        Step bounds, ``0 < ds_min <= ds_max``; the branch stops (failed) when
        the step must drop below ``ds_min``.
    newton_tol : float
        Newton stops when ``max |gradient|`` (and the constraint residual) is
        ``<= newton_tol`` (units of ``d.gradient``), ``> 0``.
    newton_max_iter : int
        Maximum Newton iterations per solve, ``>= 1``.
    max_steps : int
        Maximum accepted continuation steps, ``>= 1``.
    eta_max : float
        Stop at ``|eta| = eta_max`` (located exactly), ``> 0``.
    sigma_bounds : (float, float)
        Stop when sigma reaches a bound (located exactly), ``lo < hi``.
        Default: ``(-1, 1)``, the physical range of the imbalance in the units
        of eq. (wtot) used throughout the library (docs/errata.md, row 28).
    event_tol : float
        Width of the final eta bracket of every located event,
        ``0 < event_tol <= 1e-8``.
    event_max_iter : int
        Maximum re-solves per event location, ``>= 1``.
    grow_factor : float
        Step growth after a fast corrector, ``>= 1``.
    shrink_factor : float
        Step reduction after a failure, ``0 < shrink_factor < 1``.
    fast_newton_iter : int
        A corrector converging in at most this many iterations is "fast", ``>= 1``.
    max_tangent_angle : float
        A step whose tangent turns by more (radians, in the metric) is
        rejected and retried smaller, ``0 < max_tangent_angle <= pi``.
    sigma_weight : float
        Weight of sigma in the arclength metric, ``> 0``.
    predictor : {"tangent", "secant"}
        Predictor of each continuation step.
    ds_resolve : float
        A step holding several singular points (a fold and a branch point,
        two eigenvalue crossings, ...) is bisected until they are separated
        or closer than this (then reported as one branch point),
        ``>= ds_min``.
    fail_fast : bool
        ``False``: the corrector halves a Newton step that does not decrease
        the residual (up to 5 times, then takes the longest evaluable step)
        and may take all ``newton_max_iter`` steps to fail.  ``True``: a step
        that does not decrease a residual above ``1e3 newton_tol`` (the
        predictor is outside Newton's basin), or still does not after 5
        halvings, ends the corrector at once and the continuation step is
        retried shorter (as in AUTO-07p), so that an overshooting predictor
        costs one Newton step.  Accepted points reached without damping are
        the same either way; where damping was needed (past the loss of
        ellipticity, where the discrete branch twists), the trace takes
        shorter steps there.

    Raises
    ------
    ValueError
        Naming the parameter, its value, the allowed range and what to change.
    """

    ds0: float = 1e-2
    ds_min: float = 1e-8
    ds_max: float = 0.1
    newton_tol: float = 1e-10
    newton_max_iter: int = 15
    max_steps: int = 1000
    eta_max: float = 1.0
    sigma_bounds: tuple = (-1.0, 1.0)
    event_tol: float = 1e-10
    event_max_iter: int = 100
    grow_factor: float = 1.5
    shrink_factor: float = 0.5
    fast_newton_iter: int = 3
    max_tangent_angle: float = 0.3
    sigma_weight: float = 1.0
    predictor: str = "tangent"
    ds_resolve: float = 1e-6
    fail_fast: bool = False

    def __post_init__(self):
        pos = dict(lo=0.0, lo_open=True)
        for name in ("ds_min", "ds_max", "newton_tol", "eta_max", "sigma_weight", "ds_resolve"):
            self._set(name, _checked(name, getattr(self, name), "use a positive finite value", **pos))
        for name in ("newton_max_iter", "max_steps", "event_max_iter", "fast_newton_iter"):
            self._set(name, _checked_int(name, getattr(self, name)))
        if self.ds_min > self.ds_max:
            raise ValueError(f"ds_min = {self.ds_min!r} exceeds ds_max = {self.ds_max!r}: "
                             "lower ds_min or raise ds_max")
        if self.ds_resolve < self.ds_min:
            raise ValueError(f"ds_resolve = {self.ds_resolve!r} is below ds_min = {self.ds_min!r}: "
                             "raise ds_resolve or lower ds_min")
        self._set("ds0", _checked("ds0", self.ds0, "choose ds0 between ds_min and ds_max",
                                  lo=self.ds_min, hi=self.ds_max))
        self._set("event_tol", _checked("event_tol", self.event_tol,
                                        "events must be located to at least 1e-8 in eta",
                                        lo=0.0, hi=1e-8, lo_open=True))
        self._set("grow_factor", _checked("grow_factor", self.grow_factor,
                                          "use >= 1 (1 disables growth)", lo=1.0))
        self._set("shrink_factor", _checked("shrink_factor", self.shrink_factor,
                                            "use a factor strictly between 0 and 1",
                                            lo=0.0, hi=1.0, lo_open=True, hi_open=True))
        self._set("max_tangent_angle", _checked("max_tangent_angle", self.max_tangent_angle,
                                                "give an angle in radians in (0, pi]",
                                                lo=0.0, hi=math.pi, lo_open=True))
        self._set("sigma_bounds", self._checked_bounds())
        if self.predictor not in ("tangent", "secant"):
            raise ValueError(f"predictor = {self.predictor!r} is not one of 'tangent', 'secant'")
        if not isinstance(self.fail_fast, (bool, np.bool_)):
            raise ValueError(f"fail_fast = {self.fail_fast!r} must be True or False")
        self._set("fail_fast", bool(self.fail_fast))

    def _set(self, name, value):
        object.__setattr__(self, name, value)

    def _checked_bounds(self):
        try:
            lo, hi = (float(v) for v in self.sigma_bounds)
        except (TypeError, ValueError):
            raise ValueError(f"sigma_bounds = {self.sigma_bounds!r} must be a pair (lo, hi) "
                             "of numbers") from None
        if math.isnan(lo) or math.isnan(hi) or not lo < hi:
            raise ValueError(f"sigma_bounds = {self.sigma_bounds!r} must satisfy lo < hi "
                             "(infinite bounds are allowed): swap or widen the bounds")
        return (lo, hi)

    def replace(self, **changes):
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)


def _checked(name, value, hint, **rng):
    try:
        return check_scalar(name, value, **rng)
    except ValueError as exc:
        raise ValueError(f"ContinuationSettings: {exc}; {hint}") from None


def _checked_int(name, value):
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise ValueError(f"ContinuationSettings: {name} = {value!r} must be an integer >= 1")
    return int(value)


# ============================================================================ Newton
# :func:`newton_equilibria` keeps the bordered Jacobians and solves each step's systems as one
# stack (``numpy.linalg.solve``, one LAPACK loop): on the canonical 4- and 40-amplitude jobs
# (N = 24 and the 2N error check, n = 97 and 193) within 5 % of LU factors reused by chord
# steps, and it does not import scipy.linalg (165 ms of a fresh process; 2026-12-16).


@single_threaded_blas
def newton_equilibrium(d, a0, sigma0, eta=None, *, tol=1e-10, max_iter=15, polish=False):
    """Solve ``gradient(a, sigma) = 0`` at fixed amplitude ``eta`` (or fixed sigma).

    With ``eta`` given the unknowns are ``(a, sigma)`` and the equations
    ``gradient(a, sigma) = 0``, ``amplitude_vector . a = eta``; the Newton
    matrix is the bordered system ``[[H, g_sigma], [l^T, 0]]`` (``H`` the
    Hessian, ``g_sigma = d.gradient_sigma(a)``, ``l = d.amplitude_vector``).
    It is regular at the pitchfork for ``eta != 0`` and through folds in sigma.
    With ``eta=None`` sigma is fixed at ``sigma0`` and only ``a`` is solved for.

    Parameters
    ----------
    d : discretization (see module doc)
    a0 : array_like, shape (n,)
        Initial guess (not modified).
    sigma0 : float
        Initial guess for sigma (fixed value if ``eta is None``).
    eta : float, optional
        Prescribed amplitude.
    tol : float
        Convergence when ``max |residual| <= tol``.
    max_iter : int
        Maximum Newton iterations.
    polish : bool
        Take one more Newton step after convergence (kept if it does not
        increase the residual); used when locating events.

    Returns
    -------
    NewtonResult
        ``a``, ``sigma``, ``eta`` are ``None`` unless it converged.

    Raises
    ------
    ValueError
        If ``a0`` does not have shape ``(d.size,)`` or a guess is not finite.
    """
    n = int(d.size)
    a0 = np.array(a0, dtype=float)
    if a0.shape != (n,):
        raise ValueError(f"a0 has shape {a0.shape}; expected ({n},) = (d.size,)")
    sigma0 = check_scalar("sigma0", sigma0)
    if not np.all(np.isfinite(a0)):
        raise ValueError("a0 contains non-finite values; give a finite initial guess")
    if eta is None:
        z, status, reason, it, res = newton(lambda a: np.asarray(d.gradient(a, sigma0), float),
                                            lambda a: np.asarray(d.hessian(a, sigma0), float),
                                            a0, tol * residual_scale(d), max_iter, polish)
        if z is None:
            return NewtonResult(False, status, reason, it, res)
        return NewtonResult(True, status, reason, it, res, z, sigma0, float(d.amplitude(z)))
    eta = check_scalar("eta", eta)
    ell = amplitude_vector(d)
    out = bordered_newton(d, np.append(a0, sigma0), np.append(ell, 0.0),
                          lambda z: ell @ z[:n] - eta, tol=tol, max_iter=max_iter, polish=polish)
    return equilibrium_result(out, n, eta)


@single_threaded_blas
def newton_equilibria(d, A0, sigma0, etas, *, tol=1e-10, max_iter=15, polish_steps=1):
    """:func:`newton_equilibrium` for several amplitudes at once, vectorised over the targets.

    The residuals of all targets still iterating are evaluated as one batch
    (``d.gradient_batch``: one grid evaluation), their bordered Jacobians
    likewise (``d.hessian_batch``, ``d.gradient_sigma_batch``), only for the
    targets that need one.  Each target's Jacobian is kept and *reused* (a
    chord step; the systems of a step are solved as one stack) while its
    residual at least halves; a slower or rejected chord
    step refreshes it, and a rejected step with a fresh Jacobian is halved
    (up to 5 times).
    After reaching ``tol`` a target takes up to ``polish_steps`` extra
    steps, kept while they halve the residual, unless its residual is already
    1000 times below ``tol`` (then, as for an initial guess that good, it is
    returned as it is).  Targets are independent:
    the result for one does not depend on the others.

    Parameters
    ----------
    d : discretization with the batch methods above and ``amplitude_vector``
    A0 : array_like, shape (T, n)
    sigma0, etas : array_like, shape (T,)
    tol : float
        Convergence when ``max |residual| <= tol`` (gradient and amplitude).
    max_iter : int
        Maximum steps (chord or Newton) per target.
    polish_steps : int

    Returns
    -------
    list of NewtonResult
        One per target; unconverged targets carry no state.
    """
    A0, sigma0, etas = batch_targets(d, A0, sigma0, etas)
    n = A0.shape[1]
    ell = amplitude_vector(d)
    out = bordered_newton_batch(d, np.column_stack([A0, sigma0]), np.append(ell, 0.0),
                                lambda idx, Zi: Zi[:, :n] @ ell - etas[idx], tol=tol,
                                max_iter=max_iter, polish_steps=polish_steps, solver=DENSE)
    return [equilibrium_result(o, n, float(e)) for o, e in zip(out, etas)]


# ============================================================================ points
@dataclass
class _Point:
    """An accepted equilibrium with everything the event tests need."""

    a: np.ndarray
    sigma: float
    eta: float
    tau: np.ndarray | None          # unit tangent (metric M), shape (n+1,)
    n_negative: int                 # negative eigenvalues of the Hessian
    values: dict = field(default_factory=dict)  # user test functions
    fold: float = math.nan          # d sigma / ds
    det_sign: float = math.nan      # sign det [[H, g_sigma], [tau^T]]
    newton_iter: int = 0

    @property
    def z(self):
        return np.append(self.a, self.sigma)


@dataclass(frozen=True)
class _Located:
    """Result of an event location (theta: secant parameter of the event on its step)."""

    eta: float
    sigma: float
    a: np.ndarray | None
    bracket: tuple
    converged: bool
    message: str
    theta: float


def _sorted(x, y):
    return (min(x, y), max(x, y))


def _hermite(theta, lo, hi, dz_dtheta):
    """Cubic Hermite interpolation of z between ``lo = (theta0, point0)`` and ``hi``.

    ``dz_dtheta(tau)`` converts a point's tangent to ``dz/dtheta``; a point
    without a tangent falls back to linear interpolation.
    """
    (t0, p0), (t1, p1) = lo, hi
    h = t1 - t0
    if h == 0.0:
        return p0.z.copy()
    w = (theta - t0) / h
    if p0.tau is None or p1.tau is None:
        return (1 - w) * p0.z + w * p1.z
    h00, h10 = 2 * w ** 3 - 3 * w ** 2 + 1, w ** 3 - 2 * w ** 2 + w
    h01, h11 = -2 * w ** 3 + 3 * w ** 2, w ** 3 - w ** 2
    return (h00 * p0.z + h10 * h * dz_dtheta(p0.tau) + h01 * p1.z + h11 * h * dz_dtheta(p1.tau))


def _n_negative(H, rel=0.0):
    """Number of eigenvalues of the symmetric ``H`` below ``-rel * max(1, max |eig|)``.

    ``rel > 0``: a Cholesky factorisation of ``H + rel * max(1, max |H_kk|) I``
    (``max |H_kk| <= max |eig|``) proves there is none; otherwise the
    eigenvalues decide.  ``rel = 0``: for ``H`` up to
    :data:`galerkin_rod.newton.SMALL_SYSTEM` rows the same with numpy's Cholesky
    and eigenvalues, for larger ones the inertia of the Bunch-Kaufman
    factorisation ``H = L D L^T`` (LAPACK ``dsytrf``, scipy's; Sylvester's law:
    the negative eigenvalues of the 1x1 and 2x2 blocks of ``D``).
    """
    if rel or H.shape[0] <= SMALL_SYSTEM:
        shift = rel * max(1.0, float(np.abs(np.diagonal(H)).max())) if rel else 0.0
        try:
            np.linalg.cholesky(H + shift * np.eye(H.shape[0]) if shift else H)
            return 0
        except np.linalg.LinAlgError:
            eigs = np.linalg.eigvalsh(H)
            return int(np.sum(eigs < -rel * max(1.0, float(np.abs(eigs).max()))))
    from scipy.linalg.lapack import dsytrf
    ldl, ipiv, info = dsytrf(H, lower=1)
    if info < 0 or not np.isfinite(ldl).all():
        return int(np.sum(np.linalg.eigvalsh(H) < 0.0))
    d = np.diagonal(ldl)
    pairs = np.flatnonzero(ipiv < 0)
    neg = int(np.count_nonzero(d[ipiv > 0] < 0.0))
    k = 0
    while k < pairs.size:                     # 2x2 blocks: consecutive negative pivots
        j = pairs[k]
        det = d[j] * d[j + 1] - ldl[j + 1, j] ** 2
        neg += 1 if det < 0.0 else 2 if d[j] + d[j + 1] < 0.0 else 0
        k += 2
    return neg


def _inverse_quadratic(points):
    """Zero of the quadratic ``t(f)`` through three ``(t, f)`` (NaN if two ``f`` coincide)."""
    (t0, f0), (t1, f1), (t2, f2) = points
    if f0 == f1 or f1 == f2 or f0 == f2:
        return math.nan
    return (t0 * f1 * f2 / ((f0 - f1) * (f0 - f2)) + t1 * f0 * f2 / ((f1 - f0) * (f1 - f2))
            + t2 * f0 * f1 / ((f2 - f0) * (f2 - f1)))


def _flips(f, g):
    """Sign change between two finite test values (a zero at the end counts)."""
    return bool(np.isfinite(f) and np.isfinite(g) and f != 0.0 and (g == 0.0 or np.sign(f) != np.sign(g)))


class _Tracer:
    """State of one continuation run (kept small; the loop is in trace_branch)."""

    def __init__(self, d, settings, direction, progress):
        self.d, self.s, self.direction, self.progress = d, settings, direction, progress
        self.n = int(d.size)
        self.ell = amplitude_vector(d)
        if self.ell.shape != (self.n,):
            raise ValueError(f"d.amplitude_vector has shape {self.ell.shape}; expected ({self.n},)")
        funcs = d.event_functions() if hasattr(d, "event_functions") else {}
        clash = sorted(set(funcs) & set(EVENT_KINDS))
        if clash:
            raise ValueError(f"d.event_functions() uses reserved kinds {clash}; rename them "
                             f"(reserved: {list(EVENT_KINDS)})")
        self.funcs = dict(funcs)
        self.points, self.events = [], []
        self.weights = None   # metric weights, shape (n+1,), set at the start
        self.monitor = None   # callable(a, values) -> reason or None (trace_branch)
        self.series, self.reach = None, 0.0   # BranchSeries predictor and its reach in |eta|

    # ---------------------------------------------------------------- metric
    def dot(self, x, y):
        return float(np.sum(self.weights * x * y))

    def unit(self, t):
        return t / math.sqrt(self.dot(t, t))

    # --------------------------------------------------------------- helpers
    def newton(self, a0, sigma0, eta):
        return newton_equilibrium(self.d, a0, sigma0, eta, tol=self.s.newton_tol,
                                  max_iter=self.s.newton_max_iter, polish=True)

    def hess(self, a, sigma):
        return np.asarray(self.d.hessian(a, sigma), dtype=float)

    def gsig(self, a):
        return np.asarray(self.d.gradient_sigma(a), dtype=float)

    def bordered(self, a, sigma, row):
        """``[[H, g_sigma], [row]]`` at ``(a, sigma)`` (the Newton matrix of the corrector)."""
        return DENSE.bordered(self.d, a, sigma, row)

    def frame(self, a, sigma, row):
        """``(H, tau, det_sign)`` at ``(a, sigma)``: the Hessian, the unit tangent solving
        ``[[H, g_sigma], [row]] t = (0, 1)`` (None if singular) and the sign of
        ``det [[H, g_sigma], [tau^T]]`` (NaN without a tangent).

        The LU factorisation of ``K = [[H, g_sigma], [row]]`` gives both (scipy's, once;
        up to :data:`galerkin_rod.newton.SMALL_SYSTEM` rows numpy's ``slogdet`` and
        ``solve``): by Cramer's rule ``K^{-1} e_last`` is the cofactor vector ``w`` of
        the last row over ``det K``, so ``det [[H, g_sigma], [v^T]] = v . w = det K (v . t)``
        and, with ``tau`` along ``t``, the sign is that of ``det K``.
        """
        H = self.hess(a, sigma)
        K = bordered_matrix(H, self.gsig(a), row)
        if not np.isfinite(K).all():
            return H, None, math.nan
        rhs = np.zeros(self.n + 1)
        rhs[-1] = 1.0
        if K.shape[0] <= SMALL_SYSTEM:
            # numpy's LU twice (slogdet, solve): no scipy.linalg import (newton.SMALL_SYSTEM)
            sign = float(np.linalg.slogdet(K)[0])
            if sign == 0.0:                 # an exactly zero pivot: singular
                return H, None, math.nan
            try:
                t = np.linalg.solve(K, rhs)
            except np.linalg.LinAlgError:
                return H, None, math.nan
        else:
            from scipy.linalg.lapack import dgetrf, dgetrs
            lu, piv, info = dgetrf(K, overwrite_a=1)
            if info != 0:                   # an exactly zero pivot: singular
                return H, None, math.nan
            t, _ = dgetrs(lu, piv, rhs)
            diag = np.diagonal(lu)
            swaps = int(np.count_nonzero(piv != np.arange(piv.size)))
            sign = (-1.0) ** (swaps + int(np.count_nonzero(diag < 0.0)))
        if not np.isfinite(t).all():
            return H, None, math.nan
        return H, self.unit(t), sign

    def tangent(self, a, sigma, row):
        """Unit tangent solving ``[[H, g_sigma], [row]] t = (0, 1)`` (None if singular)."""
        return self.frame(a, sigma, row)[1]

    def predict(self, p, t, ds):
        """Predictor of the corrector on the hyperplane ``<z - z_p, t>_M = ds``.

        The branch series (:class:`galerkin_rod.series.BranchSeries`) where it
        meets the hyperplane, while that lies within its reach (``|eta| <=``
        ``validity(REACH_DELTA)``) and no accepted point has left the reach (a
        return to it, past a fold, is on another sheet): ``row . z(eta)`` is a
        polynomial in eta, whose root Newton finds from the tangent predictor's
        eta.  Otherwise, or if that fails, the tangent predictor ``z_p + ds t``.
        """
        z = p.z + ds * t
        ser, n = self.series, self.n
        eta = float(self.ell @ z[:n])
        if ser is None or not abs(eta) <= self.reach:
            return z
        row = t * self.weights
        coef = ser.a_coefficients @ row[:n]
        coef[:ser.sigma_coefficients.size] += row[n] * ser.sigma_coefficients
        coef[0] -= float(row @ p.z) + ds
        coef, dcoef = coef[::-1], (coef[1:] * np.arange(1, coef.size))[::-1]   # np.polyval order
        for _ in range(20):
            step = float(np.polyval(coef, eta) / np.polyval(dcoef, eta))
            eta -= step
            if not abs(step) > 1e-15 * max(1.0, abs(eta)):
                break
        if not abs(eta) <= self.reach:      # NaN, or the root beyond the reach
            return z
        return np.append(ser.a(eta), ser.sigma(eta))

    def make_point(self, a, sigma, eta, frame=None, newton_iter=0, n_negative=None):
        """The point at ``(a, sigma)``; ``frame`` from :meth:`frame` (None: no tangent)."""
        H, tau, det_sign = frame if frame is not None else (None, None, math.nan)
        if n_negative is None:
            n_negative = _n_negative(self.hess(a, sigma) if H is None else H)
        p = _Point(np.array(a, dtype=float), float(sigma), float(eta), tau, n_negative,
                   {k: float(f(a, sigma)) for k, f in self.funcs.items()}, newton_iter=newton_iter)
        if tau is not None:
            p.fold, p.det_sign = float(tau[-1]), det_sign
        return p

    def point(self, a, sigma, eta, row, newton_iter=0):
        """:meth:`make_point` with the tangent oriented by ``row``."""
        return self.make_point(a, sigma, eta, self.frame(a, sigma, row), newton_iter)

    # ------------------------------------------------------------ location
    def secant_solve(self, p, q, theta, lo, hi, policy=POLISHED):
        """:meth:`_secant_solve`, retried from the nearer bracket solution on failure."""
        m, reason = self._secant_solve(p, q, theta, lo, hi, policy)
        if m is None:
            near = lo if theta - lo[0] <= hi[0] - theta else hi
            m, reason = self._secant_solve(p, q, theta, near, near, policy)
        return m, reason

    def _secant_solve(self, p, q, theta, lo, hi, policy=POLISHED):
        """Equilibrium on the step p -> q at secant parameter ``theta`` in [0, 1].

        Solves ``gradient = 0`` with ``<z - z_p, t>_M = theta L`` where ``t`` is
        the unit secant and ``L = |z_q - z_p|_M`` (the arclength corrector on
        the secant, regular through folds and turning points of eta).  The
        predictor interpolates the bracketing solutions ``lo = (theta, point)``
        and ``hi``: cubic Hermite with the tangents of the accepted end points
        while the bracket is the whole step, linear afterwards.  Linear
        interpolation inside a shrinking bracket is what keeps the corrector
        on this branch near a branch point: its error decreases like the
        square of the bracket width, the distance to the crossing branch only
        linearly.  Returns ``(point or None, reason)``.
        """
        n, chord = self.n, q.z - p.z
        length = math.sqrt(self.dot(chord, chord))
        row = chord * self.weights / length
        z0 = p.z
        guess = _hermite(theta, lo, hi, lambda t: length * t / float(row @ t))
        z, _, reason, _, _ = bordered_newton(self.d, guess, row, lambda z: row @ (z - z0) - theta * length,
                                             tol=self.s.newton_tol, max_iter=2 * self.s.newton_max_iter,
                                             policy=policy, solver=LU if policy.chord else DENSE)
        if z is None:
            return None, reason
        jump = math.sqrt(self.dot(z - guess, z - guess))
        if jump > max((hi[0] - lo[0]) * length, _JUMP_FLOOR):
            return None, f"the corrector left the branch (moved {jump:.2e} from the predictor)"
        # no tangent for trial points: near a branch point it is ill-conditioned, and a
        # bad Hermite slope could send the next corrector onto the crossing branch
        return _Point(z[:n], float(z[n]), float(self.d.amplitude(z[:n])), None, 0), reason

    def fold_test(self, p, q):
        """``d sigma / ds`` with the tangent oriented along the secant p -> q."""
        row = (q.z - p.z) * self.weights

        def test(a, sigma):
            t = self.tangent(a, sigma, row)
            return math.nan if t is None else float(t[-1])
        return test

    def det_test(self, p, q):
        """``det [[H, g_sigma], [r^T]]`` with the fixed secant row ``r`` of the step p -> q.

        Its sign equals that of ``det [[H, g_sigma], [t^T]]`` (``r . t > 0``
        on the step) and it vanishes linearly at a simple branch point; the
        LU determinant is backward stable, unlike the tangent, whose system
        is ill-conditioned there.  Scaled by its value at p to avoid overflow.
        """
        row = (q.z - p.z) * self.weights

        def logdet(a, sigma):
            return np.linalg.slogdet(self.bordered(a, sigma, row))

        sign0, ref = logdet(p.a, p.sigma)

        def test(a, sigma):
            sign, val = logdet(a, sigma)
            return float(sign * sign0 * math.exp(min(val - ref, 700.0)))
        return test

    def locate(self, test, p, q, smooth=False, ends=None):
        """Zero of ``test(a, sigma)`` on the step p -> q (Illinois in the secant parameter).

        Each trial point is re-solved by :meth:`secant_solve`; the iteration
        stops when the bracketing solutions differ by ``<= event_tol`` both in
        eta and in the metric ``M``.  ``smooth``: a test function that is smooth
        along the branch (the user kinds, a sigma bound; not the tests of
        singular points, whose re-solves are ill-conditioned): each trial is the
        inverse quadratic interpolant through the last three values when it lies
        in the bracket (order 1.8 instead of Illinois' 1.4: about 4 re-solves
        instead of 5 to 8 on the canonical branch), and bisection only after
        three trials that did not halve the bracket.  ``ends``: the test values
        at p and q when known (those of the user kinds are stored on the points).
        """
        tol, side = self.s.event_tol, 0
        lo, hi = (0.0, p), (1.0, q)
        flo, fhi = ends if ends is not None else (test(p.a, p.sigma), test(q.a, q.sigma))
        if flo == 0.0 or fhi == 0.0:
            at = p if flo == 0.0 else q
            return _Located(at.eta, at.sigma, at.a, (at.eta, at.eta), True,
                            "test function vanishes at a continuation point", 0.0 if flo == 0.0 else 1.0)
        if not (np.isfinite(flo) and np.isfinite(fhi)) or np.sign(flo) == np.sign(fhi):
            return _Located(math.nan, math.nan, None, _sorted(p.eta, q.eta), False,
                            "not located: the test function does not change sign on this step",
                            math.nan)
        length = math.sqrt(self.dot(q.z - p.z, q.z - p.z))
        widths, message = [1.0], f"not located to {tol:g} in {self.s.event_max_iter} iterations"
        recent, lag = [(0.0, flo), (1.0, fhi)], 3 if smooth else 2
        for _ in range(self.s.event_max_iter):
            dz = hi[1].z - lo[1].z
            if abs(hi[1].eta - lo[1].eta) <= tol and math.sqrt(self.dot(dz, dz)) <= tol:
                message = "located"
                break
            width = hi[0] - lo[0]
            if width * length < 1e-3 * tol:
                message = (f"stalled: the bracketing solutions still differ by "
                           f"{math.sqrt(self.dot(dz, dz)):.1e} (ill-conditioned, e.g. at a branch point)")
                break
            if len(widths) > lag and width > 0.5 * widths[-1 - lag]:
                t = 0.5 * (lo[0] + hi[0])              # too slow: bisect
            else:
                t = (lo[0] * fhi - hi[0] * flo) / (fhi - flo)
                if smooth and len(recent) >= 3:
                    iqi = _inverse_quadratic(recent[-3:])
                    t = iqi if lo[0] < iqi < hi[0] else t
            margin = min(0.5 * tol / length, 0.25 * width)
            t = min(max(t, lo[0] + margin), hi[0] - margin)
            m, reason = self.secant_solve(p, q, t, lo, hi, _RESOLVE if smooth else POLISHED)
            if m is None:
                message = f"not located: Newton failed on the step ({reason})"
                break
            fm = test(m.a, m.sigma)
            if fm == 0.0:
                return _Located(m.eta, m.sigma, m.a, (m.eta, m.eta), True,
                                "test function vanishes exactly", t)
            if not np.isfinite(fm):
                message = "not located: non-finite test function on the step"
                break
            recent.append((t, fm))
            if np.sign(fm) == np.sign(flo):
                lo, flo = (t, m), fm
                fhi = 0.5 * fhi if side == -1 else fhi
                side = -1
            else:
                hi, fhi = (t, m), fm
                flo = 0.5 * flo if side == 1 else flo
                side = 1
            widths.append(hi[0] - lo[0])
        best = lo if abs(flo) <= abs(fhi) else hi
        return _Located(best[1].eta, best[1].sigma, best[1].a, _sorted(lo[1].eta, hi[1].eta),
                        message == "located", message, best[0])

    def add_event(self, kind, located, message, index):
        self.events.append(Event(kind, located.eta, located.sigma, f"{message}; {located.message}",
                                 located.bracket, located.converged, located.a, index))

    # --------------------------------------------------------- event tests
    def eig_test(self, k):
        return lambda a, s: float(np.linalg.eigvalsh(self.hess(a, s))[k])

    def detect(self, p, q):
        """Locate the events between consecutive accepted points p -> q.

        Classification of the singular points (``dn`` = change of n_negative):
        fold flag without det flag -> ``fold`` (and ``stability`` if dn != 0);
        det flag without fold flag -> ``bifurcation`` (and ``stability``);
        both flags -> ``bifurcation`` at which sigma turns (a pitchfork passed
        along its bifurcated branch, e.g. the branch returning through a
        branch point; the critical eigenvalue touches zero).  Branch points
        are located on :meth:`det_test`, folds on d sigma / ds, stability
        changes on the crossing eigenvalue.
        """
        index, found = len(self.points) - 1, []
        for kind, f in self.funcs.items():
            if _flips(p.values[kind], q.values[kind]):
                found.append((kind, self.locate(f, p, q, True, (p.values[kind], q.values[kind])),
                              f"test function {kind!r} changes sign"))
        fold, det = _flips(p.fold, q.fold), _flips(p.det_sign, q.det_sign)
        dn, k = q.n_negative - p.n_negative, min(p.n_negative, q.n_negative)
        stab = None
        if dn != 0 and index > 0:
            stab = self.locate(self.eig_test(k), p, q)
            found.append(("stability", stab, f"n_negative changes {p.n_negative} -> {q.n_negative} "
                                             f"(Hessian eigenvalue lambda_{k} crosses zero)"))
        if fold and not det:
            found.append(("fold", self.locate(self.fold_test(p, q), p, q),
                          "fold: d sigma / ds changes sign"))
        elif fold and det:
            located = self.locate(self.det_test(p, q), p, q)
            if not located.converged:    # d sigma / ds is ill-conditioned here: flag it
                rough = self.locate(self.fold_test(p, q), p, q)
                if rough.a is not None:
                    located = dataclasses.replace(rough, converged=False, message=(
                        f"{located.message}; fallback on d sigma / ds, whose tangent is "
                        "ill-conditioned at a branch point (error typically ~1e-6)"))
            found.append(("bifurcation", located,
                          "branch point at which sigma turns (det [[H, g_sigma], [t^T]] and "
                          "d sigma / ds change sign; the critical eigenvalue touches zero)"))
        elif det:
            located = stab
            if located is None or not located.converged:
                other = self.locate(self.det_test(p, q), p, q)
                located = other if located is None or other.converged else located
            found.append(("bifurcation", located,
                          "simple branch point: det [[H, g_sigma], [t^T]] changes sign"))
        found.sort(key=lambda item: item[1].theta if np.isfinite(item[1].theta) else 1.0)
        for kind, located, msg in found:
            self.add_event(kind, located, msg, index)

    def ambiguous(self, p, q):
        """Whether the step p -> q mixes singular points (retry it with a smaller step)."""
        if not self.points or p is self.points[0]:
            return False
        fold, det = _flips(p.fold, q.fold), _flips(p.det_sign, q.det_sign)
        dn = abs(q.n_negative - p.n_negative)
        # consistent: nothing, or one fold (dn = 1), or one crossing branch point (dn = 1);
        # fold + det with dn = 0 is either a branch point at which sigma turns or a fold and
        # a branch point in one step: bisected down to ds_resolve to tell them apart
        return not ((dn == 0 and not (fold or det)) or (dn == 1 and fold != det))

    def flagged(self, p, q):
        """Whether the step p -> q contains a singular point (fold, branch point, index change)."""
        return (_flips(p.fold, q.fold) or _flips(p.det_sign, q.det_sign)
                or q.n_negative != p.n_negative)

    # --------------------------------------------------------------- accept
    def accept(self, p):
        if self.points:
            self.detect(self.points[-1], p)
        self.points.append(p)
        if self.series is not None and not abs(p.eta) <= self.reach:
            self.series = None      # off its sheet for good: a return to |eta| <= reach is another
        if self.progress is not None:
            self.progress(len(self.points) - 1, p.eta, p.sigma)

    def boundary(self, p, q):
        """If q leaves the eta/sigma box, the exact boundary point and the stop reason."""
        s, cands = self.s, []
        if abs(q.eta) >= s.eta_max > abs(p.eta):
            target = math.copysign(s.eta_max, q.eta)
            w = (target - p.eta) / (q.eta - p.eta)
            res = self.newton((1 - w) * p.a + w * q.a, (1 - w) * p.sigma + w * q.sigma, target)
            if res.converged:
                cands.append((w, res.a, res.sigma, target,
                              f"reached |eta| = eta_max = {s.eta_max:g}"))
        for bound in s.sigma_bounds:
            if math.isfinite(bound) and (p.sigma - bound) * (q.sigma - bound) <= 0 and q.sigma != p.sigma:
                loc = self.locate(lambda a, sg, b=bound: sg - b, p, q, smooth=True)
                if loc.a is not None:
                    cands.append((loc.theta, loc.a, loc.sigma, loc.eta,
                                  f"sigma reached the bound {bound:g} of sigma_bounds"))
        if not cands:
            if abs(q.eta) >= s.eta_max or not s.sigma_bounds[0] <= q.sigma <= s.sigma_bounds[1]:
                return p, "left the eta/sigma box and the boundary point could not be solved"
            return None, None
        _, a, sigma, eta, reason = min(cands, key=lambda c: c[0])
        return self.point(a, sigma, eta, q.tau * self.weights), reason


# ============================================================================ driver
def _start(tr, sigma_c):
    """Refine sigma_c and the critical vector; returns (point0, c, beta2, message, ok)."""
    d, n = tr.d, tr.n
    zero = np.zeros(n)
    if sigma_c is None:
        if not hasattr(d, "sigma_c"):
            raise ValueError("trace_branch needs a guess for sigma_c: give d.sigma_c() or "
                             "pass sigma_c=...")
        sigma_c = d.sigma_c()
    sigma_c = check_scalar("sigma_c", sigma_c)
    lo, hi = tr.s.sigma_bounds
    if not lo < sigma_c < hi:
        raise ValueError(f"sigma_c = {sigma_c!r} is outside sigma_bounds = {tr.s.sigma_bounds!r}: "
                         "there is no branch to trace in that range (widen sigma_bounds)")
    c_given = np.asarray(d.critical_vector(), float) if hasattr(d, "critical_vector") else None

    if c_given is not None:          # the given vector, refined only to find sigma_c
        (sigma_c, _, lam, ok), c = _null_pair(tr, sigma_c, c_given), c_given
    else:
        sigma_c, c, lam, ok = _critical_eigenvalue_zero(tr, sigma_c)
    amp = float(tr.ell @ c)
    if abs(amp) <= 1e-12 * np.linalg.norm(c) * np.linalg.norm(tr.ell):
        raise ValueError("the critical vector has zero amplitude (amplitude_vector . c = 0): "
                         "eta cannot parametrise the bifurcated branch")
    c = c / amp
    g0 = float(np.max(np.abs(np.asarray(d.gradient(zero, sigma_c), float))))
    if not g0 <= tr.s.newton_tol * residual_scale(d):
        raise ValueError(f"a = 0 is not an equilibrium at sigma_c = {sigma_c!r} "
                         f"(max |gradient| = {g0:.3g}); trace_branch starts on the trivial branch")
    if ok and isinstance(d, SeriesDiscretization):   # predictor and beta2 (eq. (bpp))
        from .series import REACH_DELTA, branch_series
        tr.series = branch_series(d)
        tr.reach, beta2 = tr.series.validity(REACH_DELTA), tr.series.beta2
        predictor = f"series predictor to |eta| = {tr.reach:.3g}, beta2 = {beta2:.6g}"
    else:
        beta2 = float(d.pitchfork().beta2) if hasattr(d, "pitchfork") else 0.0
        predictor = f"pitchfork predictor beta2 = {beta2:.6g}"
    tr.weights = np.append(np.full(n, 1.0 / float(c @ c)), tr.s.sigma_weight)
    p0 = tr.make_point(zero, sigma_c, 0.0, None,
                       n_negative=_n_negative(tr.hess(zero, sigma_c), _ZERO_EIG_REL))
    p0.fold = math.nan
    msg = (f"branch point on the trivial branch at sigma_c = {sigma_c:.12g} "
           f"({'refined on the discrete problem' if ok else 'NOT refined: iteration failed'}, "
           f"critical eigenvalue {lam:.2e}); {predictor}")
    return p0, c, beta2, msg, ok


def _critical_eigenvalue_zero(tr, sigma_c):
    """Secant iteration on the Hessian eigenvalue of ``H(0, sigma)`` nearest zero.

    Returns ``(sigma_c, eigenvector, eigenvalue, converged)``.
    """
    zero = np.zeros(tr.n)

    def crit_eig(s):
        lam, vec = np.linalg.eigh(tr.hess(zero, s))
        k = int(np.argmin(np.abs(lam)))
        return lam[k], vec[:, k]

    s0, s1 = sigma_c, sigma_c + 1e-6 * max(1.0, abs(sigma_c))
    l0, l1 = crit_eig(s0)[0], crit_eig(s1)[0]
    ok = False
    for _ in range(60):
        if l1 == l0:
            ok = l1 == 0.0
            break
        s0, s1, l0 = s1, s1 - l1 * (s1 - s0) / (l1 - l0), l1
        l1 = crit_eig(s1)[0]
        if abs(s1 - s0) <= 1e-14 * (1.0 + abs(s1)):
            ok = True
            break
    sigma_c = s1 if ok and math.isfinite(s1) else sigma_c
    lam, vec = crit_eig(sigma_c)
    return sigma_c, vec, lam, ok


def _null_pair(tr, sigma_c, c):
    """Newton (:func:`galerkin_rod.newton.newton`, polished) on ``H(0, sigma) v = 0``,
    ``c . v = c . c`` for ``z = (v, sigma)`` from ``(c, sigma_c)``.

    The zero of the critical Hessian eigenvalue of the secant route, as the singular
    point of the pencil ``H(0, sigma) = H_0 + sigma H_1`` (the energy is affine in
    sigma, eq. (wtot)): ``H_1 v`` in the bordered Jacobian is a difference of two
    Hessians, the residual ``H(0, sigma) v`` is evaluated exactly (tolerance 1e-13
    of ``max |H| max |c|``, then polished).  Returns ``(sigma_c, v, Rayleigh quotient
    of v, converged)``; unconverged, the guesses.
    """
    zero, n = np.zeros(tr.n), tr.n
    c = np.array(c, dtype=float)
    last = [sigma_c, tr.hess(zero, sigma_c)]
    H1 = tr.hess(zero, sigma_c + 1.0) - last[1]

    def hess(s):                          # H(0, s), the last one kept
        if s != last[0]:
            last[:] = [s, tr.hess(zero, s)]
        return last[1]

    row = np.append(c, 0.0)
    tol = 1e-13 * float(np.abs(last[1]).max()) * float(np.abs(c).max())
    z, *_ = newton(lambda z: np.append(hess(z[n]) @ z[:n], c @ z[:n] - c @ c),
                   lambda z: bordered_matrix(hess(z[n]), H1 @ z[:n], row),
                   np.append(c, sigma_c), tol, 20, polish=True)
    if z is None:
        return sigma_c, c, math.nan, False
    v, s = z[:n], float(z[n])
    return s, v, float(v @ hess(s) @ v / (v @ v)), True


def _switch(tr, p0, c, beta2):
    """First point off the trivial branch at eta = +-ds0 (halved on failure)."""
    eta, last = tr.direction * tr.s.ds0, None
    while abs(eta) >= tr.s.ds_min:
        if tr.series is not None and abs(eta) <= tr.reach:
            res = tr.newton(tr.series.a(eta), tr.series.sigma(eta), eta)
        else:
            res = tr.newton(eta * c, p0.sigma + 0.5 * beta2 * eta ** 2, eta)
        if res.converged:
            frame = tr.frame(res.a, res.sigma, np.append(tr.direction * tr.ell, 0.0))
            if frame[1] is not None:
                return tr.make_point(res.a, res.sigma, eta, frame, res.iterations), None
            last = "singular tangent system"
        else:
            last = res.reason
        eta *= tr.s.shrink_factor
    return None, f"branch switching failed: no equilibrium at |eta| >= ds_min ({last})"


def _correct(tr, p, prev, ds):
    """One corrector solve at arclength ``ds`` from p; returns (point or None, reason)."""
    s, n = tr.s, tr.n
    t = tr.unit(p.z - prev.z) if s.predictor == "secant" and prev is not None else p.tau
    row, z0 = t * tr.weights, p.z
    z, _, reason, it, _ = bordered_newton(tr.d, tr.predict(p, t, ds), row,
                                          lambda z: row @ (z - z0) - ds,
                                          tol=s.newton_tol, max_iter=s.newton_max_iter,
                                          policy=_FAIL_FAST if s.fail_fast else POLISHED,
                                          solver=LU if s.fail_fast else DENSE)
    if z is None:
        return None, reason
    frame = tr.frame(z[:n], z[n], p.tau * tr.weights)
    tau = frame[1]
    if tau is None:
        return None, "singular tangent"
    if tr.dot(tau, p.tau) < math.cos(s.max_tangent_angle):
        return None, "tangent turned by more than max_tangent_angle"
    return tr.make_point(z[:n], z[n], tr.d.amplitude(z[:n]), frame, it), reason


def _step(tr, p, prev, ds):
    """One pseudo-arclength step from p.

    The step is halved after a failure.  A step that mixes singular points
    (:meth:`_Tracer.ambiguous`) is bisected in ``ds`` until a sub-step holds
    exactly one, or until the singular points are closer than ``ds_resolve``.

    Returns ``(point or None, ds used, (next ds, resume ds) or None, reason)``.
    """
    s, last = tr.s, ""
    while ds >= s.ds_min:
        q, last = _correct(tr, p, prev, ds)
        if q is not None:
            break
        ds *= s.shrink_factor
    else:
        return None, ds, None, (f"step size fell below ds_min = {s.ds_min:g} at eta = {p.eta:.10g}, "
                                f"sigma = {p.sigma:.10g} (last failure: {last})")
    res = min(s.ds_resolve, s.ds_max)
    if ds <= 2 * res or not tr.ambiguous(p, q):
        return q, ds, None, None
    lo, hi, lo_q, hi_q = 0.0, ds, None, q
    while hi - lo > res:
        mid = 0.5 * (lo + hi)
        qm, _ = _correct(tr, p, prev, mid)
        if qm is None:
            break
        if tr.ambiguous(p, qm):
            hi, hi_q = mid, qm
        elif tr.flagged(p, qm):
            return qm, mid, (ds, None), None        # exactly one singular point: keep going
        else:
            lo, lo_q = mid, qm
    if lo_q is None:
        return hi_q, hi, (ds, None), None
    return lo_q, lo, (2.0 * (hi - lo), ds), None   # next: a short step across, then resume


@single_threaded_blas
def trace_branch(d, settings=None, direction=+1, progress=None, sigma_c=None, stop_at=(),
                 monitor=None):
    """Trace the branch bifurcating from the trivial solution at sigma_c.

    Parameters
    ----------
    d : galerkin_rod.problem.Discretization
        A discretization following the protocol of the module doc.
    settings : ContinuationSettings, optional
    direction : {+1, -1}
        Sign of eta on the traced half-branch.
    progress : callable(step, eta, sigma), optional
        Called after each accepted point (e.g. for a CLI progress bar).
    sigma_c : float, optional
        Guess for sigma_c overriding ``d.sigma_c()``.
    stop_at : iterable of str
        Event kinds that end the branch once located (e.g. ``("ellipticity",)``:
        past it the continuum problem is ill-posed).  The branch then ends at
        the located event point, with status ``"completed"``.  A single
        string is one kind.
    monitor : callable(a, values) -> str or None, optional
        Called with each accepted point's state and event-function values; a
        returned reason ends the trace there with status ``"unresolved"``
        (e.g. :func:`galerkin_rod.continuum.resolution_monitor`: the basis no
        longer resolves the branch, so tracing on would only follow the
        discrete problem).

    Returns
    -------
    Branch
        Accepted (converged) points only, with ``stop_reason`` and a final
        ``"stop"`` event.  ``status`` (:data:`galerkin_rod.branch.STATUSES`) is
        ``"completed"`` only when the branch reached its requested end
        (``|eta| = eta_max``, a bound of ``sigma_bounds`` or a ``stop_at``
        event); a branch cut short says why: ``"max_steps"``,
        ``"step_too_small"`` (the step fell below ``ds_min``) or
        ``"corrector_failed"`` (no equilibrium at the first step off the
        straight state, or at the eta/sigma boundary).

    Raises
    ------
    ValueError
        For bad arguments or a discretization violating the protocol.
    """
    settings = ContinuationSettings() if settings is None else settings
    if not isinstance(settings, ContinuationSettings):
        raise ValueError(f"settings must be a ContinuationSettings, not {type(settings).__name__}")
    if direction not in (1, -1):
        raise ValueError(f"direction = {direction!r} must be +1 or -1")
    if progress is not None and (isinstance(progress, bool) or not callable(progress)):
        raise TypeError(f"progress = {progress!r} must be None or a callable(step, eta, sigma) "
                        "(GalerkinRod.branch(progress=True) draws a progress bar)")
    stop_at = (stop_at,) if isinstance(stop_at, str) else tuple(stop_at)
    tr = _Tracer(d, settings, int(direction), progress)
    unknown = [k for k in stop_at if k not in tr.funcs and k not in EVENT_KINDS]
    if unknown:
        raise ValueError(f"stop_at = {stop_at!r} names unknown event kinds {unknown}; "
                         f"known: {sorted(set(tr.funcs) | set(EVENT_KINDS))}")
    p0, c, beta2, msg, ok = _start(tr, sigma_c)
    tr.accept(p0)
    tr.events.append(Event("bifurcation", 0.0, p0.sigma, msg, (0.0, 0.0), ok, p0.a, 0))
    tr.monitor = monitor
    status, reason = _run(tr, p0, c, beta2, stop_at)
    return _to_branch(tr, status, reason, p0.sigma, beta2, c)


def _stop_event(tr, n_before, stop_at):
    """If a stop_at event was located on the last step: end the branch on it."""
    for i, ev in enumerate(tr.events[n_before:], start=n_before):
        if ev.kind in stop_at and ev.a is not None and np.isfinite(ev.eta):
            last = tr.points.pop()
            del tr.events[i + 1:]            # events past the stop point are not on the branch
            tr.points.append(tr.point(ev.a, ev.sigma, ev.eta, last.tau * tr.weights))
            return (f"stopped at the {ev.kind!r} event (stop_at) at eta = {ev.eta:.12g}, "
                    f"sigma = {ev.sigma:.12g}")
    return None


def _run(tr, p0, c, beta2, stop_at=()):
    p, reason = _switch(tr, p0, c, beta2)
    if p is None:
        return "corrector_failed", reason
    prev, ds, steps = None, min(abs(p.eta), tr.s.ds_max), 0
    hint = resume = None
    while True:
        stop, why = tr.boundary(tr.points[-1], p)
        if stop is not None:
            if stop is not tr.points[-1]:
                n_before = len(tr.events)
                tr.accept(stop)
                event_stop = _stop_event(tr, n_before, stop_at) if stop_at else None
                if event_stop is not None:       # the stop_at event comes before the boundary
                    return "completed", event_stop
            done = why.startswith(("reached", "sigma reached"))
            return ("completed" if done else "corrector_failed"), why
        n_before = len(tr.events)
        tr.accept(p)
        if stop_at:
            why = _stop_event(tr, n_before, stop_at)
            if why is not None:
                return "completed", why
        if tr.monitor is not None:
            why = tr.monitor(p.a, p.values)
            if why is not None:
                return "unresolved", why
        steps += 1
        if steps >= tr.s.max_steps:
            return "max_steps", f"reached max_steps = {tr.s.max_steps} before the requested end"
        if hint is not None:
            ds = hint[0]
            if hint[1] is not None:
                resume = max(resume or 0.0, hint[1])
        elif resume is not None:
            ds, resume = resume, None
        elif p.newton_iter <= tr.s.fast_newton_iter:
            ds = min(ds * tr.s.grow_factor, tr.s.ds_max)
        elif p.newton_iter > 2 * tr.s.fast_newton_iter:
            ds = max(ds * tr.s.shrink_factor, tr.s.ds_min)
        q, ds, hint, reason = _step(tr, p, prev, ds)
        if q is None:
            return "step_too_small", reason
        prev, p = p, q


def _to_branch(tr, status, reason, sigma_c, beta2, c):
    pts, d = tr.points, tr.d
    last = pts[-1]
    tr.events.append(Event("stop", last.eta, last.sigma, reason, (last.eta, last.eta),
                           status in ("completed", "max_steps"), last.a, len(pts) - 1))
    values = {k: np.array([p.values[k] for p in pts], dtype=float) for k in tr.funcs}
    values["fold"] = np.array([p.fold for p in pts], dtype=float)
    values["bifurcation"] = np.array([p.det_sign for p in pts], dtype=float)
    n_neg = np.array([p.n_negative for p in pts], dtype=np.int64)
    from ._version import __version__
    meta = {"params": getattr(d, "params", None), "n_modes": getattr(d, "n_modes", None),
            "surface": getattr(d, "surface", None), "size": tr.n,
            "discretization": type(d).__name__, "direction": tr.direction,
            "sigma_c": sigma_c, "beta2": beta2, "critical_vector": c,
            "settings": dataclasses.asdict(tr.s), "library_version": __version__}
    meta = {k: _jsonable_or_repr(v) for k, v in meta.items()}
    return Branch(np.array([p.sigma for p in pts]), np.array([p.eta for p in pts]),
                  np.array([p.a for p in pts]).reshape(len(pts), tr.n), n_neg, n_neg == 0,
                  values, tr.events, meta, status, reason)


def _jsonable_or_repr(value):
    try:
        return jsonable(value)
    except TypeError:
        return repr(value)
