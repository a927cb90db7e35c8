"""The one Newton of the library: damped, chord-reusing, batched, with a pluggable linear solver.

Every equilibrium solve at a fixed constraint goes through :func:`solve`:
the scalar :func:`galerkin_rod.continuation.newton_equilibrium`, the batched
:func:`galerkin_rod.continuation.newton_equilibria`, the tracer's
pseudo-arclength corrector and event re-solves, and
:meth:`galerkin_rod.finite_differences.FiniteDifferenceRod.newton_banded`.
A *target* is one system ``F(z) = 0``; a call solves ``T`` independent
targets, evaluating the residuals (and the Jacobians of the targets that need
one) of all targets still iterating as one batch.  The result for a target
never depends on the others: an evaluation error or a singular matrix in a
batch is traced back to its target by re-evaluating the rows one by one.

The bordered systems
--------------------
At fixed amplitude (eq. (bpp) parametrised by ``eta``), on the
pseudo-arclength hyperplane and on the secant of an event location the
unknowns are ``z = (a, sigma)`` and the equations ``gradient(a, sigma) = 0``
plus one linear constraint ``row . z = c``; the Newton matrix is the bordered
``[[H, g_sigma], [row]]`` (``H`` the Hessian, ``g_sigma`` the sigma-derivative
of the gradient; regular at the pitchfork for ``eta != 0`` and through folds
in sigma).  :func:`bordered_newton` (one target) and
:func:`bordered_newton_batch` (``d.gradient_batch`` ...) assemble it; the
tolerance is in units of ``d.gradient`` and multiplied by
:func:`residual_scale`.

The iteration (one text for every caller)
-----------------------------------------
* convergence: ``max |F| <= tol``; a non-finite residual ends the target with
  status ``"nan"``, ``max_iter`` steps without convergence with ``"max_iter"``;
* step ``dz = J^{-1} F`` with the Jacobian formed at the current state; with
  the *chord* policy (:class:`Policy`) it is kept for the next steps while
  each step at least halves the residual, and refreshed after a slower or a
  rejected step;
* damping: a step that does not decrease ``max |F|`` (or whose residual
  cannot be evaluated) is halved, up to 5 times (only while the residual is
  within ``damp_within`` times tol; farther it fails); a stalled target either
  takes the longest evaluable step (``accept_stalled``) or fails;
* polish: after reaching ``tol`` up to ``polish_steps`` extra steps, kept
  while each does not increase the residual and continued while it halves it
  (near a branch point Newton converges linearly; driving the residual to
  roundoff is what makes event locations there accurate), unless the
  residual is below ``settled * tol``;
* statuses of :class:`NewtonResult`: ``"converged"``, ``"max_iter"``,
  ``"nan"`` (non-finite residual or Jacobian), ``"singular"`` (the linear
  system could not be solved) and ``"domain"`` (the residual or Jacobian
  raised ValueError or ArithmeticError, e.g. an iterate with mu <= 0).

Linear algebra strategies
-------------------------
:data:`DENSE` (``numpy.linalg.solve``; the steps of a batch as one stacked
solve), :data:`LU` (one factorisation per Jacobian, reused by
chord steps), :data:`BROYDEN` (dense, the chord Jacobian corrected by
Broyden's rank-one update after each accepted step) and :class:`Banded` (Keller's bordering algorithm: the bordered
system by block elimination on one banded solve of ``H`` with two right-hand
sides, O(n), for finite differences).  A strategy provides ``finite(J)``,
``factor(J)``, ``solve(factors, R)``, ``updates`` (and then
``update(J, dz, dr)``) and, for the bordered drivers,
``bordered(d, a, sigma, row)``.

Using it from another solver
----------------------------
:func:`newton` takes callbacks ``residual(z) -> (m,)`` and
``jacobian(z) -> (m, m)`` (any object the strategy can solve) and returns
``(z or None, status, reason, iterations, residual)`` with the semantics
above.  A solver with an expensive Jacobian, e.g. the orbit solver of
:mod:`galerkin_rod.first_integrals` (finite-difference Jacobian, Broyden
updates while the residual halves), is ``newton(residual, fd_jacobian, z0,
tol, max_iter, policy=Policy(chord=True), solver=BROYDEN)``; its domain
error (an exception outside ``EVAL_ERRORS``) can be mapped to status
``"domain"`` by raising ValueError from the residual.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import NamedTuple

import numpy as np

from . import _blas

__all__ = ["NewtonResult", "Policy", "SCALAR", "POLISHED", "BATCHED", "DENSE", "LU", "BROYDEN",
           "Banded",
           "solve", "newton", "bordered_newton", "bordered_newton_batch", "residual_scale",
           "amplitude_vector", "batch_targets", "equilibrium_result"]


class NewtonResult(NamedTuple):
    """Outcome of an equilibrium solve (an immutable record; a named tuple, because the
    batched correctors create one per target and a frozen dataclass costs 3 times more).

    Attributes
    ----------
    converged : bool
    status : str
        ``"converged"``, ``"max_iter"``, ``"nan"`` (non-finite residual or
        Jacobian), ``"singular"`` (the linear system could not be solved) or
        ``"domain"`` (``d.gradient``/``d.hessian`` raised ValueError or
        ArithmeticError, e.g. an iterate with mu <= 0).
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


#: Exceptions from a residual or a Jacobian that mean "this iterate is outside the domain of
#: the energy" (e.g. mu <= 0): the target fails with status ``"domain"`` instead of aborting.
EVAL_ERRORS = (ValueError, ArithmeticError)

#: A rejected step with a fresh Jacobian is halved at most this many times.
MAX_HALVINGS = 5


@dataclass(frozen=True)
class Policy:
    """How :func:`solve` iterates (see the module doc).

    chord : reuse a Jacobian while each step at least halves the residual.
    max_halvings : a rejected step with a fresh Jacobian is halved at most this many times.
    stall_iter : a target whose residual has not halved its best value in this many
        iterations (above tol) fails (``"max_iter"``): plain Newton steps
        (``monotone=False``) far from a root wander instead of failing.
    monotone : a step with a fresh Jacobian must decrease the residual (else it is halved);
        ``False``: it is taken whenever its residual can be evaluated (plain Newton: for
        residuals with a noise floor, such as the orbit quadratures of the first integrals,
        where a decrease near the floor is a matter of rounding), and with ``chord`` its
        Jacobian is kept for the next step whether or not the residual halved; a chord step
        must still halve the residual, and an evaluation error still halves the step.
    polish_steps : extra steps after reaching tol (kept while not increasing the residual).
    settled : a residual below ``settled * tol`` is not polished.
    accept_stalled : after ``MAX_HALVINGS`` rejected halvings take the longest evaluable
        step (True) or fail with ``"max_iter"`` (False).
    polish_chord : the polish steps reuse the Jacobian of the step that reached tol (while
        they halve the residual) also without ``chord``; the Newton steps and their count
        are those of the fresh-Jacobian iteration.
    damp_within : a rejected step is halved only while the residual is below
        ``damp_within * tol``; farther, it ends the target (a continuation corrector: the
        predictor lies outside Newton's basin, a shorter continuation step is cheaper than
        damped steps; near tol, where rounding makes full steps non-monotone, it damps).
    """

    chord: bool = False
    monotone: bool = True
    max_halvings: int = MAX_HALVINGS
    stall_iter: int = 10 ** 9
    polish_steps: int = 0
    settled: float = 0.0
    accept_stalled: bool = True
    polish_chord: bool = False
    damp_within: float = math.inf


#: One target, a fresh Jacobian every step (the tracer, :func:`newton_equilibrium`).
SCALAR = Policy()
#: :data:`SCALAR` polishing down to roundoff (event locations, branch points).
POLISHED = Policy(polish_steps=6)
#: Many targets from good guesses (the series predictor): chord steps, one polish.
BATCHED = Policy(chord=True, polish_steps=1, settled=1e-3, accept_stalled=False)


# ============================================================================ strategies
class Dense:
    """``numpy.linalg.solve``; the steps of several targets as one stacked solve."""

    #: whether a kept (chord) Jacobian is corrected after each accepted step (:meth:`update`)
    updates = False

    @staticmethod
    def finite(J):
        return bool(np.isfinite(J).all())

    @staticmethod
    def factor(J):
        return J

    @staticmethod
    def solve(factors, R):
        if len(factors) == 1:
            return np.linalg.solve(factors[0], R[0])[None]
        return np.linalg.solve(np.stack(factors), R[:, :, None])[:, :, 0]

    @staticmethod
    def bordered(d, a, sigma, row):
        """``[[H, g_sigma], [row]]`` as a dense ``(n + 1, n + 1)`` array."""
        return bordered_matrix(np.asarray(d.hessian(a, sigma), float),
                               np.asarray(d.gradient_sigma(a), float), row)


#: Linear systems up to this size are factorised by numpy (LAPACK through ``numpy.linalg``),
#: larger ones by ``scipy.linalg``.  numpy has no reusable LU, so a chord factorisation there is
#: the inverse (4-5 times an LU: 0.17 ms more at n = 97, 0.6 ms at n = 161), and the tracer's
#: tangent and inertia take two factorisations; below this size that costs a branch about 10 ms,
#: against the 165 ms that importing scipy.linalg costs a fresh process (the default 24-mode
#: basis has 96 unknowns, its bordered systems 97); above it scipy's LU pays for its import
#: within one trace (the small-gamma branch on 40 modes, 161 unknowns: 0.09 s).  (2026-12-16,
#: one BLAS thread.)
SMALL_SYSTEM = 100


class _LU(Dense):
    """Each Jacobian factorised once and reused by chord steps: ``scipy.linalg.lu_factor``,
    or for systems up to :data:`SMALL_SYSTEM` unknowns the inverse (``numpy.linalg.inv``,
    LAPACK ``dgetrf``/``dgetri``; a chord step is then one matrix-vector product, a Newton
    step with a relative error of cond(J) * eps as from the LU factors)."""

    @staticmethod
    def factor(J):
        if J.shape[0] <= SMALL_SYSTEM:
            return np.linalg.inv(J)
        import scipy.linalg
        _blas.refresh()                 # scipy's own BLAS, if this import loaded it: one thread
        return scipy.linalg.lu_factor(J, check_finite=False)

    @staticmethod
    def solve(factors, R):
        if isinstance(factors[0], np.ndarray):
            return np.array([f @ r for f, r in zip(factors, R)])
        import scipy.linalg
        return np.array([scipy.linalg.lu_solve(f, r, check_finite=False) for f, r in zip(factors, R)])


class _Broyden(Dense):
    """:data:`DENSE` whose chord Jacobian gets Broyden's rank-one update after each step."""

    updates = True

    @staticmethod
    def update(J, dz, dr):
        return J + np.outer(dr - J @ dz, dz) / float(dz @ dz)


class Banded:
    """Keller's bordering algorithm on a banded ``H`` (LAPACK band storage, ``bands`` each side).

    The Jacobian is ``(ab, g_sigma, row)``, standing for ``[[H, g_sigma], [row]]``; the
    step solves ``H [y, w] = [r, g_sigma]`` (one banded LU, two right-hand sides), then
    ``s = (r_c - row_a . y) / (row_s - row_a . w)``, ``x = y - s w``.  Needs ``H`` regular
    (for the rod: ``eta != 0`` away from folds) and ``d.hessian_banded``.
    """

    updates = False

    def __init__(self, bands):
        self.bands = (int(bands), int(bands))

    @staticmethod
    def finite(J):
        return all(bool(np.isfinite(x).all()) for x in J)

    @staticmethod
    def factor(J):
        return J

    def solve(self, factors, R):
        import scipy.linalg
        _blas.refresh()
        out = np.empty_like(R)
        for k, ((ab, col, row), r) in enumerate(zip(factors, R)):
            x = scipy.linalg.solve_banded(self.bands, ab, np.column_stack([r[:-1], col]),
                                          check_finite=False)
            s = (r[-1] - row[:-1] @ x[:, 0]) / (row[-1] - row[:-1] @ x[:, 1])
            out[k, :-1], out[k, -1] = x[:, 0] - s * x[:, 1], s
        return out

    @staticmethod
    def bordered(d, a, sigma, row):
        return (d.hessian_banded(a, sigma), np.asarray(d.gradient_sigma(a), float), row)


DENSE = Dense()
LU = _LU()
#: for Jacobians by finite differences (e.g. the orbit solver of first_integrals): with the
#: chord policy a Jacobian is formed only when the updated one stops halving the residual
BROYDEN = _Broyden()


def bordered_matrix(H, col, row):
    """``[[H, col], [row]]`` (``row`` of length ``n + 1``) as one array."""
    n = H.shape[0]
    J = np.empty((n + 1, n + 1))
    J[:n, :n], J[:n, n], J[n] = H, col, row
    return J


# ============================================================================ the iteration
def _maxabs(r):
    return float(np.abs(r).max()) if r.size else 0.0


def _maxabs_rows(V):
    """``max |V[k]|`` of each row of an array, as a list."""
    return np.abs(V).max(axis=1).tolist() if V.shape[1] else [0.0] * len(V)


def _domain_reason(exc, it):
    return (f"the discretization could not be evaluated after {it} iterations "
            f"({type(exc).__name__}: {exc})")


def _rows(X, idx):
    """``X[idx]`` (a view for one row)."""
    return X[idx[0]:idx[0] + 1] if len(idx) == 1 else X[idx]


def _evaluate(fn, idx, Zi):
    """``(values, errors)`` of ``fn(idx, Zi)``; on an evaluation error row by row, so that
    only the failing targets carry an error (``errors`` is None when there is none)."""
    try:
        return fn(idx, Zi), None
    except EVAL_ERRORS as exc:
        if len(idx) == 1:
            return None, [exc]
    vals, errs = [None] * len(idx), [None] * len(idx)
    for k in range(len(idx)):
        try:
            vals[k] = fn(idx[k:k + 1], Zi[k:k + 1])[0]
        except EVAL_ERRORS as exc:
            errs[k] = exc
    return vals, errs


class _Target:
    """The iteration state of one target."""

    __slots__ = ("it", "jac", "fresh", "step", "half", "polish", "fallback", "error", "status",
                 "reason", "best", "since_best")

    def __init__(self):
        self.it, self.jac, self.fresh, self.step, self.half = 0, None, False, None, 1.0
        self.polish, self.fallback, self.error, self.status, self.reason = -1, None, None, None, ""
        self.best, self.since_best = math.inf, 0

    def new_state(self, chord_kept):
        self.step, self.half, self.fallback, self.error, self.fresh = None, 1.0, None, None, False
        if not chord_kept:
            self.jac = None


def solve(residual, jacobian, Z0, *, tol, max_iter, policy=SCALAR, solver=DENSE, on_step=None):
    """Newton on ``T`` independent targets ``F_t(z) = 0`` (rows of ``Z0``), see the module doc.

    Parameters
    ----------
    residual : callable(idx, Z) -> (k, m) array
        Residuals of the targets ``idx`` (a list of row numbers) at the states ``Z`` (k, m).
    jacobian : callable(idx, Z) -> sequence of k Jacobians
        In the form ``solver`` takes (an ``(m, m)`` array for :data:`DENSE` / :data:`LU`).
    Z0 : array_like, shape (T, m)
        Initial guesses.
    tol : float
        Convergence when ``max |F_t| <= tol`` (already scaled).
    max_iter : int
        Maximum (non-polishing) steps per target.
    policy : Policy
    solver : strategy (:data:`DENSE`, :data:`LU`, :class:`Banded`)
    on_step : callable(t, dz), optional
        Called with each accepted step of target ``t``.

    Returns
    -------
    list of (z or None, status, reason, iterations, residual)
        ``z`` is None unless the target converged.
    """
    Z = np.array(Z0, dtype=float, ndmin=2)
    T = Z.shape[0]
    R, res = np.empty_like(Z), [math.inf] * T
    tg = [_Target() for _ in range(T)]
    final = policy.settled * tol
    vals, errs = _evaluate(residual, list(range(T)), Z)
    if errs is None:
        R[:], res = vals, _maxabs_rows(vals)
    for t in range(T) if errs else ():
        if errs[t] is not None:
            tg[t].status, tg[t].reason = "domain", _domain_reason(errs[t], 0)
        else:
            R[t] = vals[t]
            res[t] = _maxabs(R[t])

    failed = [0]                           # targets ended by fail() so far

    def fail(t, status, reason, it=None):
        g = tg[t]
        failed[0] += 1
        if g.polish >= 0:                  # a polishing target keeps its converged state
            g.status = "converged"
        else:
            g.status, g.reason = status, reason
            g.it = g.it if it is None else it

    def alive(targets, before):
        return targets if failed[0] == before else [t for t in targets if tg[t].status is None]

    todo = [t for t in range(T) if tg[t].status is None]
    while todo:
        active, todo, need = todo, [], []
        for t in active:
            g, r = tg[t], res[t]
            if g.polish < 0:
                if not math.isfinite(r):
                    fail(t, "nan", f"non-finite residual after {g.it} iterations")
                    continue
                if r < 0.5 * g.best:
                    g.best, g.since_best = r, 0
                else:
                    g.since_best += 1
                if r <= tol:
                    g.polish = 0
                elif g.since_best > policy.stall_iter:
                    fail(t, "max_iter", f"the residual {r:.2e} has not halved its best "
                                        f"{g.best:.2e} in {policy.stall_iter} iterations")
                    continue
                elif g.it >= max_iter:
                    fail(t, "max_iter", f"no convergence in {g.it} iterations (residual {r:.2e} "
                                        f"> tol {tol:.1e})")
                    continue
            if g.polish >= 0 and (g.polish >= policy.polish_steps or r <= final):
                g.status = "converged"
                continue
            todo.append(t)
            if g.jac is None:
                need.append(t)
        before = failed[0]
        if need:
            Js, errs = _evaluate(jacobian, need, _rows(Z, need))
            finite = (np.isfinite(Js).reshape(len(need), -1).all(axis=1).tolist()
                      if isinstance(Js, np.ndarray) else
                      [J is not None and solver.finite(J) for J in Js] if Js is not None else ())
            for k, t in enumerate(need):
                g = tg[t]
                if errs and errs[k] is not None:
                    fail(t, "domain", _domain_reason(errs[k], g.it))
                elif not finite[k]:
                    fail(t, "nan", f"non-finite Jacobian after {g.it} iterations")
                else:
                    try:
                        g.jac, g.fresh, g.step = solver.factor(Js[k]), True, None
                    except np.linalg.LinAlgError:
                        fail(t, "singular", f"singular Jacobian after {g.it} iterations")
        unsolved = [t for t in alive(todo, before) if tg[t].step is None]
        if unsolved:
            try:
                steps = solver.solve([tg[t].jac for t in unsolved], _rows(R, unsolved))
            except np.linalg.LinAlgError:
                steps = []
                for t in unsolved:
                    try:
                        steps.append(solver.solve([tg[t].jac], R[[t]])[0])
                    except np.linalg.LinAlgError:
                        steps.append(None)
            finite = (np.isfinite(steps).all(axis=1).tolist() if isinstance(steps, np.ndarray)
                      else [s is not None and bool(np.isfinite(s).all()) for s in steps])
            for t, s, fin in zip(unsolved, steps, finite):
                g = tg[t]
                if s is None:
                    fail(t, "singular", f"singular Jacobian after {g.it} iterations")
                elif not fin:
                    fail(t, "singular", f"ill-conditioned Jacobian after {g.it} iterations")
                else:
                    g.step = s
        todo = alive(todo, before)
        if not todo:
            break
        if len(todo) == 1:
            g = tg[todo[0]]
            trial = (Z[todo[0]] - g.half * g.step)[None]
        else:
            trial = Z[todo] - np.array([tg[t].half for t in todo])[:, None] * np.array(
                [tg[t].step for t in todo])
        before = failed[0]
        vals, errs = _evaluate(residual, todo, trial)
        news = _maxabs_rows(vals) if errs is None else None
        for k, t in enumerate(todo):
            g, old = tg[t], res[t]
            pol = g.polish >= 0
            exc = errs[k] if errs else None
            if exc is None:
                rt = vals[k]
                new = news[k] if news is not None else _maxabs(rt)
                ok = math.isfinite(new) and (new < old or (pol and new <= old)
                                             or (not policy.monotone and g.fresh and not pol))
            else:
                ok = False
            if ok:
                halved = new < 0.5 * old
                keep = ((halved or (not policy.monotone and g.fresh))
                        and (policy.chord or (policy.polish_chord and new <= tol)))
                if keep and solver.updates:
                    g.jac = solver.update(g.jac, trial[k] - Z[t], rt - R[t])
                if on_step is not None:
                    on_step(t, trial[k] - Z[t])
                Z[t], R[t], res[t] = trial[k], rt, new
                if pol:
                    g.polish = g.polish + 1 if halved else policy.polish_steps
                else:
                    g.it += 1
                g.new_state(keep)
            elif pol:
                g.polish = policy.polish_steps          # polishing stalled: keep the state
            elif not g.fresh:
                g.jac = g.step = None                   # rejected chord step: refresh
            elif old > policy.damp_within * tol:        # rejected far from tol: no damping
                if exc is not None:
                    fail(t, "domain", _domain_reason(exc, g.it))
                else:
                    fail(t, "max_iter", f"the Newton step did not decrease the residual "
                                        f"{old:.2e} (no damping above {policy.damp_within:g} tol)")
            else:                                       # rejected Newton step: halve it
                if exc is not None:
                    g.error = g.error or exc
                elif g.fallback is None and (g.half == 1.0 or math.isfinite(new)):
                    g.fallback = (trial[k].copy(), rt, new)
                g.half *= 0.5
                if g.half < 0.5 ** policy.max_halvings:
                    if policy.accept_stalled and g.fallback is not None:
                        Z[t], R[t], res[t] = g.fallback
                        g.it += 1
                        g.new_state(False)
                    elif g.error is not None and g.fallback is None:
                        fail(t, "domain", _domain_reason(g.error, g.it + 1), g.it + 1)
                    else:
                        fail(t, "max_iter", f"no decrease of the residual after "
                                            f"{policy.max_halvings} step halvings")
        todo = alive(todo, before)
    out = []
    for t, g in enumerate(tg):
        if g.status == "converged":
            out.append((Z[t].copy(), "converged",
                        f"converged in {g.it} iterations (residual {res[t]:.2e})", g.it, res[t]))
        else:
            out.append((None, g.status, g.reason, g.it, res[t]))
    return out


def newton(residual, jacobian, z0, tol, max_iter, polish=False, *, policy=None, solver=DENSE,
           on_step=None):
    """:func:`solve` for one target with callbacks ``residual(z)`` and ``jacobian(z)``.

    ``polish`` selects :data:`POLISHED` over :data:`SCALAR` (unless ``policy`` is given);
    ``on_step(dz)`` is called with each accepted step.
    Returns ``(z or None, status, reason, iterations, residual)``.
    """
    policy = policy if policy is not None else POLISHED if polish else SCALAR
    return solve(lambda idx, Z: np.asarray(residual(Z[0]), float)[None],
                 lambda idx, Z: (jacobian(Z[0]),), z0, tol=tol, max_iter=max_iter,
                 policy=policy, solver=solver,
                 on_step=None if on_step is None else lambda t, dz: on_step(dz))[0]


def residual_scale(d):
    """``d.residual_scale`` (the scale of its gradient; 1 if it has none): tolerances on the
    gradient are multiplied by it (see :attr:`galerkin_rod.galerkin.GalerkinRod.residual_scale`)."""
    return float(getattr(d, "residual_scale", 1.0))


def amplitude_vector(d):
    """``d.amplitude_vector`` as an array (an attribute or a zero-argument method)."""
    ell = d.amplitude_vector
    return np.asarray(ell() if callable(ell) else ell, dtype=float)


def bordered_newton(d, z0, row, constraint, *, tol, max_iter, polish=False, policy=None,
                    solver=DENSE):
    """``gradient(a, sigma) = 0``, ``constraint(z) = 0`` for ``z = (a, sigma)``, one target.

    ``row`` (length ``n + 1``) is the gradient of the linear ``constraint``, the last row of
    the bordered Jacobian ``[[H, g_sigma], [row]]``; ``tol`` is in units of ``d.gradient``
    (times :func:`residual_scale`).  Returns ``(z or None, status, reason, iterations, residual)``.
    """
    n = int(d.size)

    def residual(z):
        return np.append(np.asarray(d.gradient(z[:n], z[n]), float), constraint(z))

    return newton(residual, lambda z: solver.bordered(d, z[:n], z[n], row), z0,
                  tol * residual_scale(d), max_iter, polish, policy=policy, solver=solver)


def bordered_newton_batch(d, Z0, row, constraint, *, tol, max_iter, polish_steps=1, solver=DENSE):
    """:func:`bordered_newton` for the rows of ``Z0`` with the batch methods of ``d``.

    ``constraint(idx, Z) -> (k,)`` for the targets ``idx``; ``d.gradient_batch``,
    ``d.hessian_batch`` and ``d.gradient_sigma_batch`` evaluate each step's residuals and
    Jacobians as one batch; :data:`BATCHED` policy with ``polish_steps``.
    """
    n = int(d.size)

    def residual(idx, Zi):
        Ri = np.empty((len(idx), n + 1))
        Ri[:, :n] = d.gradient_batch(Zi[:, :n], Zi[:, n])
        Ri[:, n] = constraint(idx, Zi)
        return Ri

    def jacobian(idx, Zi):
        # the grid evaluation of the last residual is reused (the batch methods cache it row
        # by row), so a Jacobian costs only its assembly
        J = np.empty((len(idx), n + 1, n + 1))
        J[:, :n, :n] = d.hessian_batch(Zi[:, :n], Zi[:, n])
        J[:, :n, n] = d.gradient_sigma_batch(Zi[:, :n])
        J[:, n] = row
        return J

    return solve(residual, jacobian, Z0, tol=tol * residual_scale(d), max_iter=max_iter,
                 policy=replace(BATCHED, polish_steps=int(polish_steps)), solver=solver)


def batch_targets(d, A0, sigma0, etas):
    """``(A0, sigma0, etas)`` of a batched Newton call as float arrays ``(T, n), (T,), (T,)``.

    Raises ValueError unless ``A0`` has ``d.size`` columns and every guess is finite
    (``sigma0`` and ``etas`` broadcast to the ``T`` targets).
    """
    A0 = np.array(A0, dtype=float, ndmin=2)
    T, n = A0.shape
    if n != int(d.size):
        raise ValueError(f"A0 has shape {A0.shape}; expected (T, {int(d.size)}) = (T, d.size)")
    sigma0 = np.asarray(sigma0, dtype=float)
    sigma0 = sigma0 if sigma0.shape == (T,) else np.array(np.broadcast_to(sigma0, (T,)))
    etas = np.asarray(etas, dtype=float)
    etas = etas if etas.shape == (T,) else np.array(np.broadcast_to(etas, (T,)))
    if not math.isfinite(float(A0.sum()) + float(sigma0.sum())):
        raise ValueError("A0 or sigma0 contains non-finite values; give finite initial guesses")
    return A0, sigma0, etas


def equilibrium_result(outcome, n, eta):
    """The :class:`NewtonResult` of a :func:`solve` outcome for ``z = (a, sigma)`` (``n`` = len(a))."""
    z, status, reason, it, res = outcome
    if z is None:
        return NewtonResult(False, status, reason, int(it), float(res))
    return NewtonResult(True, status, reason, int(it), float(res), z[:n], float(z[n]), eta)
