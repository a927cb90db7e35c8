"""Pseudo-arclength continuation of the bifurcated branch, with event location.

The continuation depends on a *protocol*, not on a class (as in pacopy): a
discretization ``d`` of the energy ``E(a, sigma)`` with ``n = d.size``
unknowns provides

* ``d.size``; ``d.energy(a, sigma)``; ``d.gradient(a, sigma)`` (n,);
  ``d.hessian(a, sigma)`` (n, n) symmetric; ``d.gradient_sigma(a)`` (n,),
  the sigma-derivative of the gradient (the energy is affine in sigma);
* ``d.amplitude(a)`` -> eta and ``d.amplitude_vector`` (n,), with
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
1. *Start*: sigma_c is refined by a secant iteration on the Hessian
   eigenvalue of ``H(0, sigma)`` belonging to the critical mode; the critical
   vector ``c`` (amplitude 1) is ``d.critical_vector()`` or that eigenvector.
2. *Branch switching*: the first point is solved at fixed ``eta1 = +-ds0``
   (:func:`newton_equilibrium`) from the pitchfork predictor
   ``a = eta1 c``, ``sigma = sigma_c + beta2 eta1^2 / 2``.
3. *Steps*: tangent ``t = (t_a, t_sigma)`` from the bordered system
   ``[[H, g_sigma], [t_prev^T M]] t = [0, 1]``, predictor ``z + ds t`` (or the
   secant), corrector Newton on ``gradient = 0`` plus the arclength equation
   ``<z - z_prev, t>_M = ds``.
4. *Metric*: ``<(a, s), (b, r)>_M = a.b / |c|^2 + sigma_weight * s r``,
   so near the bifurcation (``a ~ eta c``) a step of length ``ds`` changes
   the amplitude by about ``ds``, and ``sigma_weight`` sets how much a pure
   change of sigma counts.  ``ds`` is therefore measured in units of eta.
5. *Step control*: ``ds`` grows by ``grow_factor`` after a corrector that
   converged in at most ``fast_newton_iter`` iterations and shrinks by
   ``shrink_factor`` (retrying) after a failed corrector or a tangent that
   turned by more than ``max_tangent_angle``; the branch stops with status
   ``"failed"`` when ``ds < ds_min``.
6. *Stops*: ``|eta| = eta_max`` and ``sigma`` on a bound of ``sigma_bounds``
   are located exactly (the last point lies on the boundary); ``max_steps``.

Events (test function whose sign change between two accepted points marks it)
--------------------------------------------------------------------------
``fold``
    ``d sigma / ds`` (stored in ``event_values["fold"]``); located as the zero
    of ``d sigma / d eta`` from ``[[H, g_sigma], [l^T, 0]] (v, s) = (0, 1)``.
``stability``
    ``n_negative`` changes; located as the zero of the Hessian eigenvalue
    ``lambda_k`` (ascending order, ``k = min`` of the two Morse indices).
``bifurcation``
    the starting branch point (with sigma_c) and any later simple branch
    point, detected by the sign of ``det [[H, g_sigma], [t^T]]`` (stored in
    ``event_values["bifurcation"]``; it changes sign at simple branch points
    but not at folds) and located like a stability change.
user kinds
    ``d.event_functions()``; located on the test function itself.
``stop``
    the last event, with the stop reason.

Every location is an Illinois (modified regula falsi) iteration in eta,
safeguarded by bisection, each trial point re-solved by
:func:`newton_equilibrium`; the returned bracket has width ``<= event_tol``.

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

from .branch import EVENT_KINDS, Branch, Event, jsonable
from .params import check_scalar

__all__ = ["ContinuationSettings", "NewtonResult", "newton_equilibrium", "trace_branch"]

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
        Default: the admissible range [-1/2, 1/2] of eq. (const).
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
    sigma_bounds: tuple = (-0.5, 0.5)
    event_tol: float = 1e-10
    event_max_iter: int = 100
    grow_factor: float = 1.5
    shrink_factor: float = 0.5
    fast_newton_iter: int = 3
    max_tangent_angle: float = 0.6
    sigma_weight: float = 1.0
    predictor: str = "tangent"

    def __post_init__(self):
        pos = dict(lo=0.0, lo_open=True)
        for name in ("ds_min", "ds_max", "newton_tol", "eta_max", "sigma_weight"):
            self._set(name, _checked(name, getattr(self, name), "use a positive finite value", **pos))
        for name in ("newton_max_iter", "max_steps", "event_max_iter", "fast_newton_iter"):
            self._set(name, _checked_int(name, getattr(self, name)))
        if self.ds_min > self.ds_max:
            raise ValueError(f"ds_min = {self.ds_min!r} exceeds ds_max = {self.ds_max!r}: "
                             "lower ds_min or raise ds_max")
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
@dataclass(frozen=True)
class NewtonResult:
    """Outcome of :func:`newton_equilibrium`.

    Attributes
    ----------
    converged : bool
    status : str
        ``"converged"``, ``"max_iter"``, ``"nan"`` (non-finite residual or
        Jacobian) or ``"singular"`` (the linear system could not be solved).
    reason : str
        Human-readable explanation.
    iterations : int
        Linear solves performed.
    residual : float
        Last residual ``max(|gradient|, |constraint|)``.
    a, sigma, eta : ndarray / float or None
        The equilibrium; ``None`` unless ``converged`` (no unconverged numbers).
    """

    converged: bool
    status: str
    reason: str
    iterations: int
    residual: float
    a: np.ndarray | None = None
    sigma: float | None = None
    eta: float | None = None


def _newton(residual, jacobian, z0, tol, max_iter, polish=False):
    """Plain Newton on ``residual(z) = 0``; returns (z or None, status, reason, iters, res).

    With ``polish`` one extra step is taken after convergence and kept if it
    does not increase the residual (quadratic convergence makes it nearly free
    accuracy, used where events are located).
    """
    z = np.array(z0, dtype=float)
    res = math.inf
    for it in range(max_iter + 1):
        r = residual(z)
        res = float(np.max(np.abs(r))) if r.size else 0.0
        if not math.isfinite(res):
            return None, "nan", f"non-finite residual after {it} iterations", it, res
        if res <= tol:
            if polish and res > 0.0:
                z, res = _polish(residual, jacobian, z, res)
            return z, "converged", f"converged in {it} iterations (residual {res:.2e})", it, res
        if it == max_iter:
            break
        J = jacobian(z)
        if not np.all(np.isfinite(J)):
            return None, "nan", f"non-finite Jacobian after {it} iterations", it, res
        try:
            step = np.linalg.solve(J, r)
        except np.linalg.LinAlgError:
            return None, "singular", f"singular Jacobian after {it} iterations", it, res
        if not np.all(np.isfinite(step)):
            return None, "singular", f"ill-conditioned Jacobian after {it} iterations", it, res
        z = z - step
    return None, "max_iter", (f"no convergence in {max_iter} iterations "
                              f"(residual {res:.2e} > tol {tol:.1e})"), max_iter, res


def _polish(residual, jacobian, z, res):
    try:
        z1 = z - np.linalg.solve(jacobian(z), residual(z))
    except np.linalg.LinAlgError:
        return z, res
    r1 = residual(z1)
    res1 = float(np.max(np.abs(r1)))
    return (z1, res1) if np.all(np.isfinite(z1)) and res1 <= res else (z, res)


def _bordered(H, col, row, corner):
    n = H.shape[0]
    J = np.empty((n + 1, n + 1))
    J[:n, :n], J[:n, n], J[n, :n], J[n, n] = H, col, row, corner
    return J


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
        z, status, reason, it, res = _newton(lambda a: np.asarray(d.gradient(a, sigma0), float),
                                             lambda a: np.asarray(d.hessian(a, sigma0), float),
                                             a0, tol, max_iter, polish)
        if z is None:
            return NewtonResult(False, status, reason, it, res)
        return NewtonResult(True, status, reason, it, res, z, sigma0, float(d.amplitude(z)))
    eta = check_scalar("eta", eta)
    ell = np.asarray(d.amplitude_vector, dtype=float)

    def residual(z):
        return np.append(np.asarray(d.gradient(z[:n], z[n]), float), ell @ z[:n] - eta)

    def jacobian(z):
        return _bordered(np.asarray(d.hessian(z[:n], z[n]), float),
                         np.asarray(d.gradient_sigma(z[:n]), float), ell, 0.0)

    z, status, reason, it, res = _newton(residual, jacobian, np.append(a0, sigma0), tol, max_iter, polish)
    if z is None:
        return NewtonResult(False, status, reason, it, res)
    return NewtonResult(True, status, reason, it, res, z[:n], float(z[n]), eta)


# ============================================================================ points
@dataclass
class _Point:
    """An accepted equilibrium with everything the event tests need."""

    a: np.ndarray
    sigma: float
    eta: float
    tau: np.ndarray | None          # unit tangent (metric M), shape (n+1,)
    eigs: np.ndarray                # ascending Hessian eigenvalues
    n_negative: int
    values: dict = field(default_factory=dict)  # user test functions
    fold: float = math.nan          # d sigma / ds
    det_sign: float = math.nan      # sign det [[H, g_sigma], [tau^T]]
    newton_iter: int = 0

    @property
    def z(self):
        return np.append(self.a, self.sigma)


class _Tracer:
    """State of one continuation run (kept small; the loop is in trace_branch)."""

    def __init__(self, d, settings, direction, progress):
        self.d, self.s, self.direction, self.progress = d, settings, direction, progress
        self.n = int(d.size)
        self.ell = np.asarray(d.amplitude_vector, dtype=float)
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

    def tangent(self, a, sigma, row):
        """Unit tangent solving ``[[H, g_sigma], [row]] t = (0, 1)`` (None if singular)."""
        J = np.vstack([np.column_stack([self.hess(a, sigma), self.gsig(a)]), row])
        rhs = np.zeros(self.n + 1)
        rhs[-1] = 1.0
        try:
            t = np.linalg.solve(J, rhs)
        except np.linalg.LinAlgError:
            return None
        return self.unit(t) if np.all(np.isfinite(t)) else None

    def dsigma_deta(self, a, sigma):
        """``d sigma / d eta`` along the branch at fixed-eta parametrisation."""
        J = _bordered(self.hess(a, sigma), self.gsig(a), self.ell, 0.0)
        rhs = np.zeros(self.n + 1)
        rhs[-1] = 1.0
        try:
            return float(np.linalg.solve(J, rhs)[-1])
        except np.linalg.LinAlgError:
            return math.nan

    def make_point(self, a, sigma, eta, tau, newton_iter=0, n_negative=None):
        H = self.hess(a, sigma)
        eigs = np.linalg.eigvalsh(H)
        if n_negative is None:
            n_negative = int(np.sum(eigs < 0.0))
        p = _Point(np.array(a, dtype=float), float(sigma), float(eta), tau, eigs, n_negative,
                   {k: float(f(a, sigma)) for k, f in self.funcs.items()}, newton_iter=newton_iter)
        if tau is not None:
            p.fold = float(tau[-1])
            J = np.vstack([np.column_stack([H, self.gsig(a)]), tau])
            sign, _ = np.linalg.slogdet(J)
            p.det_sign = float(sign) if sign != 0 else math.nan
        return p

    # ------------------------------------------------------------ location
    def locate(self, test, p, q):
        """Illinois iteration in eta for a sign change of ``test(a, sigma)`` between p and q.

        Returns (eta, sigma, a, bracket, converged, message); ``a`` is None
        when no converged equilibrium could be produced.
        """
        if p.eta == q.eta:
            return (math.nan, math.nan, None, (p.eta, q.eta), False,
                    "not located: eta does not change along this step")
        lo, hi = (p, q) if p.eta < q.eta else (q, p)
        flo, fhi = test(lo.a, lo.sigma), test(hi.a, hi.sigma)
        if flo == 0.0 or fhi == 0.0:
            at = lo if flo == 0.0 else hi
            return at.eta, at.sigma, at.a, (at.eta, at.eta), True, "test function vanishes at a point"
        if not (np.isfinite(flo) and np.isfinite(fhi)) or np.sign(flo) == np.sign(fhi):
            return (math.nan, math.nan, None, (lo.eta, hi.eta), False,
                    "not located: the test function does not change sign in eta on this step "
                    "(eta not monotone, or several crossings)")
        tol, side, widths = self.s.event_tol, 0, [hi.eta - lo.eta]
        for _ in range(self.s.event_max_iter):
            width = hi.eta - lo.eta
            if width <= tol:
                break
            if len(widths) >= 3 and width > 0.5 * widths[-3]:
                t = 0.5 * (lo.eta + hi.eta)          # Illinois too slow: bisect
            else:
                t = (lo.eta * fhi - hi.eta * flo) / (fhi - flo)
            margin = min(0.5 * tol, 0.25 * width)
            t = min(max(t, lo.eta + margin), hi.eta - margin)
            w = (t - lo.eta) / width
            res = self.newton((1 - w) * lo.a + w * hi.a, (1 - w) * lo.sigma + w * hi.sigma, t)
            if not res.converged:
                best = lo if abs(flo) <= abs(fhi) else hi
                return (best.eta, best.sigma, best.a, (lo.eta, hi.eta), False,
                        f"not located: Newton failed at eta = {t!r} ({res.reason})")
            m = _Point(res.a, res.sigma, t, None, np.empty(0), 0)
            fm = test(m.a, m.sigma)
            if fm == 0.0:
                return t, m.sigma, m.a, (t, t), True, "test function vanishes exactly"
            if not np.isfinite(fm):
                return (t, m.sigma, m.a, (lo.eta, hi.eta), False,
                        f"not located: non-finite test function at eta = {t!r}")
            if np.sign(fm) == np.sign(flo):
                lo, flo = m, fm
                fhi = 0.5 * fhi if side == -1 else fhi
                side = -1
            else:
                hi, fhi = m, fm
                flo = 0.5 * flo if side == 1 else flo
                side = 1
            widths.append(hi.eta - lo.eta)
        converged = hi.eta - lo.eta <= tol
        best = lo if abs(flo) <= abs(fhi) else hi
        msg = "located" if converged else f"not located to {tol:g} in {self.s.event_max_iter} iterations"
        return best.eta, best.sigma, best.a, (lo.eta, hi.eta), converged, msg

    def add_event(self, kind, located, message, index):
        eta, sigma, a, bracket, converged, how = located
        self.events.append(Event(kind, eta, sigma, f"{message}; {how}", bracket, converged, a, index))

    # --------------------------------------------------------- event tests
    def eig_test(self, k):
        return lambda a, s: float(np.linalg.eigvalsh(self.hess(a, s))[k])

    def detect(self, p, q):
        """Locate the events between consecutive accepted points p -> q."""
        index, found = len(self.points) - 1, []
        for kind, f in self.funcs.items():
            fp, fq = p.values[kind], q.values[kind]
            if np.isfinite(fp) and np.isfinite(fq) and fp != 0.0 and (fq == 0.0 or np.sign(fp) != np.sign(fq)):
                found.append((kind, self.locate(f, p, q), f"test function {kind!r} changes sign"))
        if np.isfinite(p.fold) and np.isfinite(q.fold) and np.sign(p.fold) != np.sign(q.fold):
            found.append(("fold", self.locate(self.dsigma_deta, p, q),
                          "fold: d sigma / ds changes sign"))
        stab = None
        if p.n_negative != q.n_negative and index > 0:
            k = min(p.n_negative, q.n_negative)
            stab = self.locate(self.eig_test(k), p, q)
            found.append(("stability", stab, f"n_negative changes {p.n_negative} -> {q.n_negative} "
                                             f"(Hessian eigenvalue lambda_{k} crosses zero)"))
        if np.isfinite(p.det_sign) and np.isfinite(q.det_sign) and p.det_sign != q.det_sign:
            msg = "simple branch point: det [[H, g_sigma], [t^T]] changes sign"
            if stab is None:
                stab = (math.nan, math.nan, None, (p.eta, q.eta), False,
                        "not located: n_negative did not change on this step")
            found.append(("bifurcation", stab, msg))
        order = 1.0 if q.eta >= p.eta else -1.0
        found.sort(key=lambda item: order * (item[1][0] if np.isfinite(item[1][0]) else q.eta))
        for kind, located, msg in found:
            self.add_event(kind, located, msg, index)

    # --------------------------------------------------------------- accept
    def accept(self, p):
        if self.points:
            self.detect(self.points[-1], p)
        self.points.append(p)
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
                cands.append((abs(target - p.eta), res.a, res.sigma, target,
                              f"reached |eta| = eta_max = {s.eta_max:g}"))
        for bound in s.sigma_bounds:
            if math.isfinite(bound) and (p.sigma - bound) * (q.sigma - bound) <= 0 and q.sigma != p.sigma:
                eta, sigma, a, _, ok, _ = self.locate(lambda a, sg, b=bound: sg - b, p, q)
                if a is not None:
                    cands.append((abs(eta - p.eta), a, sigma, eta,
                                  f"sigma reached the bound {bound:g} of sigma_bounds"))
        if not cands:
            if abs(q.eta) >= s.eta_max or not s.sigma_bounds[0] <= q.sigma <= s.sigma_bounds[1]:
                return p, "left the eta/sigma box and the boundary point could not be solved"
            return None, None
        _, a, sigma, eta, reason = min(cands, key=lambda c: c[0])
        tau = self.tangent(a, sigma, q.tau * self.weights)
        return self.make_point(a, sigma, eta, tau), reason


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
    c_given = np.asarray(d.critical_vector(), float) if hasattr(d, "critical_vector") else None

    def crit_eig(s):
        lam, vec = np.linalg.eigh(tr.hess(zero, s))
        k = int(np.argmax(np.abs(c_given @ vec))) if c_given is not None else int(np.argmin(np.abs(lam)))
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
    c = c_given if c_given is not None else vec
    amp = float(tr.ell @ c)
    if abs(amp) <= 1e-12 * np.linalg.norm(c) * np.linalg.norm(tr.ell):
        raise ValueError("the critical vector has zero amplitude (amplitude_vector . c = 0): "
                         "eta cannot parametrise the bifurcated branch")
    c = c / amp
    g0 = float(np.max(np.abs(np.asarray(d.gradient(zero, sigma_c), float))))
    if not g0 <= tr.s.newton_tol:
        raise ValueError(f"a = 0 is not an equilibrium at sigma_c = {sigma_c!r} "
                         f"(max |gradient| = {g0:.3g}); trace_branch starts on the trivial branch")
    beta2 = float(d.pitchfork().beta2) if hasattr(d, "pitchfork") else 0.0
    tr.weights = np.append(np.full(n, 1.0 / float(c @ c)), tr.s.sigma_weight)
    eigs = np.linalg.eigvalsh(tr.hess(zero, sigma_c))
    thr = _ZERO_EIG_REL * max(1.0, float(np.max(np.abs(eigs))))
    p0 = tr.make_point(zero, sigma_c, 0.0, None, n_negative=int(np.sum(eigs < -thr)))
    p0.fold = math.nan
    msg = (f"branch point on the trivial branch at sigma_c = {sigma_c:.12g} "
           f"({'refined on the discrete problem' if ok else 'NOT refined: secant failed'}, "
           f"critical eigenvalue {lam:.2e}); pitchfork predictor beta2 = {beta2:.6g}")
    return p0, c, beta2, msg, ok


def _switch(tr, p0, c, beta2):
    """First point off the trivial branch at eta = +-ds0 (halved on failure)."""
    eta, last = tr.direction * tr.s.ds0, None
    while abs(eta) >= tr.s.ds_min:
        res = tr.newton(eta * c, p0.sigma + 0.5 * beta2 * eta ** 2, eta)
        if res.converged:
            tau = tr.tangent(res.a, res.sigma, np.append(tr.direction * tr.ell, 0.0))
            if tau is not None:
                return tr.make_point(res.a, res.sigma, eta, tau, res.iterations), None
            last = "singular tangent system"
        else:
            last = res.reason
        eta *= tr.s.shrink_factor
    return None, f"branch switching failed: no equilibrium at |eta| >= ds_min ({last})"


def _step(tr, p, prev, ds):
    """One pseudo-arclength step from p; returns (point or None, ds used, reason)."""
    s, n = tr.s, tr.n
    cos_max = math.cos(s.max_tangent_angle)
    last = ""
    while ds >= s.ds_min:
        t = p.tau
        if s.predictor == "secant" and prev is not None:
            t = tr.unit(p.z - prev.z)
        row = t * tr.weights
        z0 = p.z

        def residual(z, row=row, z0=z0, ds=ds):
            return np.append(np.asarray(tr.d.gradient(z[:n], z[n]), float), row @ (z - z0) - ds)

        def jacobian(z, row=row):
            return np.vstack([np.column_stack([tr.hess(z[:n], z[n]), tr.gsig(z[:n])]), row])

        z, status, reason, it, _ = _newton(residual, jacobian, z0 + ds * t, s.newton_tol, s.newton_max_iter,
                                        polish=True)
        if z is not None:
            tau = tr.tangent(z[:n], z[n], p.tau * tr.weights)
            if tau is not None and tr.dot(tau, p.tau) >= cos_max:
                return tr.make_point(z[:n], z[n], tr.d.amplitude(z[:n]), tau, it), ds, None
            last = "tangent turned by more than max_tangent_angle" if tau is not None else "singular tangent"
        else:
            last = reason
        ds *= s.shrink_factor
    return None, ds, (f"step size fell below ds_min = {s.ds_min:g} at eta = {p.eta:.10g}, "
                      f"sigma = {p.sigma:.10g} (last failure: {last})")


def trace_branch(d, settings=None, direction=+1, progress=None, sigma_c=None):
    """Trace the branch bifurcating from the trivial solution at sigma_c.

    Parameters
    ----------
    d : discretization following the protocol of the module doc
    settings : ContinuationSettings, optional
    direction : {+1, -1}
        Sign of eta on the traced half-branch.
    progress : callable(step, eta, sigma), optional
        Called after each accepted point (e.g. for a CLI progress bar).
    sigma_c : float, optional
        Guess for sigma_c overriding ``d.sigma_c()``.

    Returns
    -------
    Branch
        Accepted (converged) points only; ``status`` is ``"completed"`` when
        eta_max, a sigma bound or max_steps was reached and ``"failed"`` on
        numerical failure, with ``stop_reason`` and a final ``"stop"`` event.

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
    tr = _Tracer(d, settings, int(direction), progress)
    p0, c, beta2, msg, ok = _start(tr, sigma_c)
    tr.accept(p0)
    tr.events.append(Event("bifurcation", 0.0, p0.sigma, msg, (0.0, 0.0), ok, p0.a, 0))
    status, reason = _run(tr, p0, c, beta2)
    return _to_branch(tr, status, reason, p0.sigma, beta2, c)


def _run(tr, p0, c, beta2):
    p, reason = _switch(tr, p0, c, beta2)
    if p is None:
        return "failed", reason
    prev, ds, steps = None, min(abs(p.eta), tr.s.ds_max), 0
    while True:
        stop, why = tr.boundary(tr.points[-1], p)
        if stop is not None:
            if stop is not tr.points[-1]:
                tr.accept(stop)
            return ("completed" if why.startswith(("reached", "sigma reached")) else "failed"), why
        tr.accept(p)
        steps += 1
        if steps >= tr.s.max_steps:
            return "completed", f"reached max_steps = {tr.s.max_steps}"
        if p.newton_iter <= tr.s.fast_newton_iter:
            ds = min(ds * tr.s.grow_factor, tr.s.ds_max)
        q, ds, reason = _step(tr, p, prev, ds)
        if q is None:
            return "failed", reason
        prev, p = p, q


def _to_branch(tr, status, reason, sigma_c, beta2, c):
    pts, d = tr.points, tr.d
    last = pts[-1]
    tr.events.append(Event("stop", last.eta, last.sigma, reason, (last.eta, last.eta),
                           status == "completed", last.a, len(pts) - 1))
    values = {k: np.array([p.values[k] for p in pts], dtype=float) for k in tr.funcs}
    values["fold"] = np.array([p.fold for p in pts], dtype=float)
    values["bifurcation"] = np.array([p.det_sign for p in pts], dtype=float)
    n_neg = np.array([p.n_negative for p in pts], dtype=np.int64)
    from . import __version__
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
