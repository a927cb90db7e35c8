"""Resolution on demand: a tolerance chooses the number of modes, every sigma carries its error.

A Newton solution of the N-mode problem is an answer of that problem only.  This
module turns such answers into continuum answers, in the way Chebfun does for
functions (the tolerance is the question; ``docs/continuum.md``):

* :func:`equilibria_to_tol` solves at an increasing sequence of basis sizes
  :data:`LEVELS` (all amplitudes in one batch per size) until the a posteriori
  estimate of ``|sigma_N - sigma_continuum|`` is below ``tol`` for each amplitude;
  amplitudes near the singular end of the branch simply go on to larger bases;
* :func:`estimate_error` is that estimate: the answer of a basis is bounded by
  its difference to the next larger basis, times the larger tail factor of an
  exponential and an algebraic convergence model fitted to the last two
  differences (at least :data:`FIXED_SAFETY`),
  plus the rounding floor :func:`sigma_floor`; the answer returned is the one
  of the next-to-last basis, the last one being its measuring stick;
* :func:`fixed_n_error` gives the same distance for an answer of a fixed
  basis (a truncation study): the difference to the basis twice as large, times
  :data:`FIXED_SAFETY`;
* :func:`check_continuum` refuses a discrete state that has no continuum
  solution behind it: strong ellipticity must hold along the whole rod.

Each basis after the first starts Newton from the previous basis's answer
(embedded: the modes are nested), its own series-and-march route deciding only
where that start fails.

Where the estimate itself fails: where the convergence in N is not yet
monotone (a basis too small to see the profile), the ratio of differences is
not a rate; the estimate then waits for the next size, and a state that is not
resolved by :data:`MAX_N` modes raises :class:`EquilibriumError` with status
``"unresolved"``.  The climb stops early, with the same status and the basis
reached in the message, when it cannot succeed (:func:`_hopeless`): the
differences between bases did not shrink at :data:`STALLED_LEVELS` levels in a
row (e.g. eps = 0.005, gamma = 0.0133 at eta = 0.0174, where sigma moves by
2e-2 per basis and the crease margin turns negative as N grows), or, at the
exponential rate they do shrink at, ``tol`` would need more than ``max_n``
modes; or a basis has no equilibrium where the smaller one had one.
"""
from __future__ import annotations

import math
import threading

import numpy as np

from .equilibrium import Equilibrium, EquilibriumError
from .estimates import FIXED_SAFETY, RHO_MAX, estimate_error, sigma_floor
from .params import check_etas, check_scalar

__all__ = ["DEFAULT_TOL", "LEVELS", "MAX_N", "equilibria_to_tol", "estimate_error",
           "fixed_n_error", "check_continuum", "sigma_floor", "FIXED_SAFETY", "RHO_MAX",
           "STALLED_LEVELS"]

#: Default tolerance in sigma (absolute): quick at the default calls and 100 times above
#: the rounding floor of sigma on the branch.
DEFAULT_TOL = 1e-8
#: Basis sizes tried in turn (ratio about 1.5: each size costs about twice the previous one).
LEVELS = (12, 16, 24, 32, 48, 64, 96, 128, 192, 256)
#: The largest basis tried by :func:`equilibria_to_tol`.
MAX_N = LEVELS[-1]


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

    def __init__(self, d, etas, sigmas, A=None):
        self.d, self.etas, self.sigmas = d, np.asarray(etas, dtype=float), np.asarray(sigmas)
        self.A = A
        self.values = None

    def __call__(self, eta):
        if self.values is None:
            self.values = fixed_n_error(self.d, self.etas, self.sigmas, self.A)
        return float(self.values[int(np.argmin(np.abs(self.etas - eta)))])


#: Bases twice as large kept per thread for :func:`fixed_n_error` (the most recent ones): a
#: rod's straight-state pencil and its certified critical pair cost 2.5 ms at 48 modes, a
#: quarter of a 4-amplitude ``equilibria`` call, and repeated calls ask for the same one.
FINE_RODS = 4
_FINE = threading.local()


def _fine_rod(d):
    """The basis twice as large as ``d``'s (same parameters and surface), reused per thread
    (a rod caches its last evaluations, so it is not shared between threads; the caller
    drops them after use, :meth:`GalerkinRod.forget_states`)."""
    n = 2 * d.n_modes
    key = (type(d), d.params, n, d.surface)
    cache = getattr(_FINE, "rods", None)
    if cache is None:
        cache = _FINE.rods = {}
    rod = cache.pop(key, None)
    if rod is None:
        rod = d.with_modes(n)
        while len(cache) >= FINE_RODS:
            cache.pop(next(iter(cache)))
    cache[key] = rod                    # most recent last
    return rod


def fixed_n_error(d, etas, sigmas, A=None, own_route=True):
    """Continuum error bounds of sigma answers of the fixed basis ``d`` at ``etas``.

    :func:`estimate_error` of the pair ``(sigma_N, sigma_2N)``, i.e.
    ``FIXED_SAFETY |sigma_N - sigma_2N| + floor``, the 2N answers on a basis
    twice as large.  With the N-mode states ``A`` (rows) and a basis that can
    ``embed`` them (its modes are nested), the 2N answers come from one batched
    Newton solve started from the embedded states; where that gives none, from
    the 2N basis's own route at that amplitude (unless ``own_route`` is false: the branch
    points, whose route from small amplitudes would find the other state at a folded
    amplitude, and cost a march at 2N modes per point).  ``inf`` where the larger basis has no
    continuum state at that amplitude (Newton fails or ellipticity is lost).

    The batched solve is the library's (:func:`~galerkin_rod.continuation.newton_equilibria`,
    one polish step): from a start this close Newton converges quadratically (one step takes
    the canonical 2N residuals from 2e-6 to 2e-12), and the polish step is not optional: a
    start already within the Newton tolerance can still carry a sigma error above
    :func:`sigma_floor` where sigma is weakly determined by the gradient (eps = 0.005,
    gamma = 0.03: residual 8e-18, tolerance 7e-15, polishing moves sigma by 1.4e-12, the
    bound by 68 %).  ``tests/test_resolution.py`` checks the bounds against those of a fully
    polished 2N solve over the parameter box.
    """
    from .continuation import newton_equilibria
    etas, sigmas = np.atleast_1d(np.asarray(etas, dtype=float)), np.atleast_1d(sigmas)
    fine = _fine_rod(d)
    ref = np.full(etas.size, math.nan)
    if A is not None and hasattr(d, "embed") and etas.size:
        A0 = np.array([d.embed(a, fine.n_modes) for a in np.atleast_2d(A)])
        res = newton_equilibria(fine, A0, sigmas, etas)
        ok = [t for t, r in enumerate(res) if r.converged]
        if ok:
            margins = fine.legendre_margins(np.array([res[t].a for t in ok]),
                                            np.array([res[t].sigma for t in ok]))
            for t, m in zip(ok, margins):
                if m > 0.0:
                    ref[t] = res[t].sigma
    # where no embedded start led to an elliptic equilibrium (no states given, or a state far
    # from the 2N one), the 2N basis's own route decides whether one exists at that amplitude
    for t in np.flatnonzero(~np.isfinite(ref)) if own_route or A is None else ():
        try:
            ref[t] = fine._equilibrium(float(etas[t]), verify=False).sigma
        except EquilibriumError:
            pass
    fine.forget_states()                # kept for the next call: without this batch's grids
    scale = max(getattr(d, "residual_scale", 1.0), fine.residual_scale)
    err = np.array([estimate_error((d.n_modes, fine.n_modes), (s, r), scale)
                    for s, r in zip(sigmas, ref)])
    return np.where(np.isfinite(err), err, math.inf)


def _solve_level(rod, etas):
    """Equilibria of ``rod`` at ``etas``: one batch, or one by one if the batch fails.

    Returns a list with an Equilibrium or the EquilibriumError per amplitude.
    """
    # the level sequence itself is the existence check: no 2N verification here
    try:
        return rod._equilibria(etas, "series", True, False)
    except EquilibriumError:
        out = []
        for e in etas:
            try:
                out.append(rod._equilibrium(float(e), verify=False))
            except EquilibriumError as exc:
                out.append(exc)
        return out


#: Newton steps allowed from an answer of the previous basis (chord steps are cheap; a start
#: that needs more goes to the basis's own route).
REFINE_MAX_ITER = 40


def _refine_level(rod, etas, starts, own_route=None):
    """Equilibria of ``rod`` at ``etas`` from the answers ``starts`` of the previous basis.

    One batched Newton solve (:func:`~galerkin_rod.continuation.newton_equilibria`,
    targets independent of each other) from the previous answers embedded in
    this basis (the modes are nested, :meth:`GalerkinRod.embed`): one Newton
    solve per amplitude instead of a series and march per basis.  A strongly
    elliptic converged state is kept; where the embedded start gives none,
    :func:`_solve_level` (the basis's own route) decides, for the targets
    with ``own_route`` true (default all; the others get the Newton failure).
    Returns a list as :func:`_solve_level` does.
    """
    from .continuation import newton_equilibria
    out = [None] * len(etas)
    own_route = [True] * len(etas) if own_route is None else list(own_route)
    A0 = np.array([q.model.embed(q.a, rod.n_modes) for q in starts])
    res = newton_equilibria(rod, A0, [q.sigma for q in starts], etas, max_iter=REFINE_MAX_ITER)
    ok = [t for t, r in enumerate(res) if r.converged]
    margins = (rod.legendre_margins(np.array([res[t].a for t in ok]),
                                    np.array([res[t].sigma for t in ok])) if ok else [])
    for t, m in zip(ok, margins):
        if m > 0.0:
            r = res[t]
            out[t] = Equilibrium(r.sigma, float(etas[t]), r.a, r.iterations, r.residual, rod)
    for t, r in enumerate(res):
        if out[t] is None and not own_route[t]:
            why = (f"Newton {r.status} ({r.reason})" if not r.converged else
                   "Newton reached a state that is not strongly elliptic")
            out[t] = EquilibriumError(
                f"no {rod.n_modes}-mode equilibrium found at eta = {etas[t]:.10g} from the "
                f"{starts[t].model.n_modes}-mode one: {why}", r.status, why, float(etas[t]))
    rest = [t for t, q in enumerate(out) if q is None]
    if rest:
        for t, q in zip(rest, _solve_level(rod, np.asarray(etas)[rest])):
            out[t] = q
    return out


def _stalls(ns, sigmas, scale=1.0):
    """Number of last levels at which the difference of sigma per unit ``log N``,
    ``delta_j = |s_j - s_{j-1}| / log(N_j / N_{j-1})``, did not shrink by :data:`RHO_MAX`
    (differences at the rounding floor :func:`sigma_floor` at ``scale`` count as shrinking);
    with the differences."""
    ns = [float(n) for n in ns]
    s = [float(v) for v in sigmas]
    delta = [abs(s[j] - s[j - 1]) / math.log(ns[j] / ns[j - 1]) for j in range(1, len(s))]
    floor = sigma_floor(s[-1], scale) if s else 0.0
    stalled = 0
    for j in range(1, len(delta)):
        stalled = stalled + 1 if (delta[j] > floor and not delta[j] < RHO_MAX * delta[j - 1]) else 0
    return stalled, delta


def _differences(ns, sigmas):
    return ", ".join(f"{abs(sigmas[j] - sigmas[j - 1]):.2g} ({int(ns[j - 1])} -> {int(ns[j])})"
                     for j in range(1, len(sigmas)))


#: Successive bases whose differences of sigma (per unit ``log N``) did not shrink by
#: :data:`RHO_MAX` at this many levels in a row: the climb stops (:func:`_hopeless`).
STALLED_LEVELS = 2


def _below_floor(sigma, tol, scale):
    """Why ``tol`` cannot be met at this problem's scale (:func:`sigma_floor` >= tol), or None."""
    floor = sigma_floor(sigma, scale)
    if floor < tol:
        return None
    return (f"tol = {tol:.3g} is not above the rounding floor of sigma at this problem's scale, "
            f"{floor:.3g} (sigma_floor at residual scale {scale:.3g}): no basis can resolve it")


def _hopeless(ns, sigmas, err, tol, max_n, scale=1.0):
    """Why climbing further cannot resolve this amplitude to ``tol`` by ``max_n`` modes, or None.

    ``ns``, ``sigmas``: the answers so far (at least three), ``err`` their
    :func:`estimate_error`.  Two tests, both on the differences per unit
    ``log N`` (:func:`_stalls`; the levels alternate ratios 4/3 and 3/2),
    after :func:`_below_floor` (``tol`` not above the rounding floor at
    ``scale``, the problem's residual scale):

    * stalled: the differences did not shrink by :data:`RHO_MAX` at the last
      :data:`STALLED_LEVELS` levels (no convergence measured at all);
    * out of reach: at the exponential rate measured by the last two
      differences per mode (the optimistic model: an algebraic tail needs
      more modes) the bound falls below ``tol`` only beyond ``max_n`` modes.

    Limitation: a sequence converging exponentially but slower than about
    ``exp(-0.06 N)`` over N = 12..32 looks stalled in ``log N`` and is
    refused, although ``tol`` might be reached by ``max_n`` modes.
    """
    why = _below_floor(sigmas[-1], tol, scale)
    if why is not None:
        return why
    stalled, delta = _stalls(ns, sigmas, scale)
    if stalled >= STALLED_LEVELS:
        return (f"sigma does not converge with the basis up to {int(ns[-1])} modes: the "
                f"differences between successive bases, {_differences(ns, sigmas)}, did not "
                f"shrink at the last {stalled} levels, so no basis up to {max_n} modes can be "
                "shown to resolve it")
    # the exponential model's rate: differences per mode, between the midpoints of their spans
    n = [float(v) for v in ns[-3:]]
    d = [abs(float(sigmas[-2]) - float(sigmas[-3])) / (n[1] - n[0]),
         abs(float(sigmas[-1]) - float(sigmas[-2])) / (n[2] - n[1])]
    moving = d[1] * (n[2] - n[1]) > sigma_floor(sigmas[-1], scale)
    if math.isfinite(err) and err > tol and moving and d[1] < d[0]:
        c = math.log(d[0] / d[1]) / (0.5 * (n[2] - n[0]))
        need = n[1] + math.log(err / tol) / c
        if need > max_n:
            return (f"the error estimate is {err:.3g} with {int(ns[-1])} modes and shrinks like "
                    f"exp(-{c:.3g} N) (differences {_differences(ns, sigmas)}): tol = {tol:.3g} "
                    f"would need about {need:.0f} modes, beyond the largest basis, {max_n}")
    return None


def equilibria_to_tol(model, etas, tol=DEFAULT_TOL, *, max_n=MAX_N):
    """Continuum equilibria at amplitudes ``etas``, each resolved to ``tol`` in sigma.

    The bases are ``model.with_modes(n)`` for ``n`` in :data:`LEVELS`
    (:class:`~galerkin_rod.problem.NestedDiscretization`; the front door,
    :func:`galerkin_rod.api.resolved_equilibria`, passes a
    :class:`~galerkin_rod.GalerkinRod` of the parameters).

    Parameters
    ----------
    model : NestedDiscretization
        Any basis of the family (its ``params`` and ``surface`` are kept).
    etas : array_like
        Non-zero amplitudes ``<u, u_c>/<u_c, u_c>`` of one sign, increasing in |eta|.
    tol : float
        Absolute tolerance on sigma (units of eq. (wtot)); the library picks the
        number of modes, per amplitude, from :data:`LEVELS`.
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
    if not callable(getattr(model, "with_modes", None)):
        raise TypeError(f"model must be a discretisation with nested bases (with_modes), got "
                        f"{type(model).__name__}; for Params use galerkin_rod.equilibria")
    tol = check_scalar("tol", tol, lo=0.0, lo_open=True)
    if not tol > sigma_floor(0.0):
        raise ValueError(f"tol = {tol!r} is outside the allowed range ({sigma_floor(0.0):.3g}, inf): "
                         "no bound can fall below the rounding floor of sigma (sigma_floor)")
    etas = check_etas(etas)
    levels = [n for n in LEVELS if n <= max_n]
    if len(levels) < 3:
        raise ValueError(f"max_n = {max_n!r} is outside the allowed range [{LEVELS[2]}, inf): "
                         "the error estimate needs three basis sizes")
    hist = [[] for _ in etas]        # (N, sigma, Equilibrium) of each amplitude
    out = [None] * etas.size
    last = [None] * etas.size
    gone, hopeless = {}, {}
    pending = list(range(etas.size))
    n_reached = levels[0]
    for n in levels:
        if not pending:
            break
        n_reached = n
        rod = model.with_modes(n)
        fresh = [i for i in pending if not hist[i]]
        warm = [i for i in pending if hist[i]]
        got = dict(zip(fresh, _solve_level(rod, etas[fresh]))) if fresh else {}
        if warm:
            # an amplitude whose answers already stopped converging does not get the (costly)
            # own route of this basis when the start from the previous answer fails
            own = [_stalls([h[0] for h in hist[i]], [h[1] for h in hist[i]], rod.residual_scale)[0]
                   == 0 for i in warm]
            got.update(zip(warm, _refine_level(rod, etas[warm], [hist[i][-1][2] for i in warm],
                                               own)))
        for i in pending:
            q = got[i]
            if isinstance(q, EquilibriumError):
                if hist[i]:
                    # the smaller basis has a state here, this one (from that state and from
                    # its own route) none: past the continuum end (no continuum solution) or a
                    # basis still too small to hold the profile; neither is resolved, and the
                    # next basis is not asked (it costs more and decides nothing)
                    gone[i] = (f"the {hist[i][-1][0]}-mode problem has an equilibrium there "
                               f"(sigma = {hist[i][-1][1]:.10g}) but the {n}-mode problem has "
                               f"none ({q.reason}): either there is no continuum solution there "
                               "(past the end of the branch) or the bases up to "
                               f"{hist[i][-1][0]} modes do not resolve it")
                last[i] = q
                continue
            last[i] = q
            hist[i].append((n, q.sigma, q))
            ns_i, s_i = [h[0] for h in hist[i]], [h[1] for h in hist[i]]
            err = estimate_error(ns_i, s_i, rod.residual_scale)
            if err <= tol:
                out[i] = hist[i][-2][2].with_error(err)
            elif n < levels[-1]:
                why = (_below_floor(s_i[-1], tol, rod.residual_scale) if len(hist[i]) < 3 else
                       _hopeless(ns_i, s_i, err, tol, levels[-1], rod.residual_scale))
                if why is not None:
                    hopeless[i] = why
        pending = [i for i in pending if out[i] is None and i not in gone and i not in hopeless]
        if gone or hopeless:
            break
    pending = [i for i in range(etas.size) if out[i] is None]
    if pending:
        stopped = sorted(set(gone) | set(hopeless))
        i = stopped[0] if stopped else pending[0]
        q = last[i]
        if i in gone:
            why = gone[i]
        elif i in hopeless:
            why = hopeless[i]
        elif isinstance(q, EquilibriumError):
            why = f"the {levels[-1]}-mode problem has no continuum state there ({q})"
        else:
            err = estimate_error([h[0] for h in hist[i]], [h[1] for h in hist[i]], rod.residual_scale)
            why = (f"the error estimate is {err:.3g} with {hist[i][-1][0] if hist[i] else '?'} modes "
                   f"(sigma = {q.sigma:.10g}); near the end of the branch the modal series "
                   "converges only algebraically, and past it there is no continuum solution")
        raise EquilibriumError(
            f"sigma at eta = {etas[i]:.10g} is not resolved to tol = {tol:.3g} (bases tried up to "
            f"{n_reached} modes): {why}", "unresolved", why, float(etas[i]))
    return out


#: Branch points with a Legendre margin below this are the last stretch before the singular
#: end, where the modal series converges only algebraically: their bounds are reported but do
#: not decide the basis of :func:`branch_errors` with a tolerance.
SINGULAR_END_MARGIN = 0.5
#: Bases :func:`branch_errors` may trace a branch on when it chooses one for a tolerance.
BRANCH_LEVELS = (24, 32, 40, 48, 64)


def _point_errors(rod, br):
    """Bounds of ``|sigma - sigma_continuum|`` of the branch points (2N check, one batch)."""
    errs = np.full(len(br), math.nan)
    idx = [i for i in range(len(br)) if br.eta[i] != 0.0]
    if not idx:
        return errs
    sign = 1.0 if br.eta[idx[-1]] > 0 else -1.0
    order = sorted(idx, key=lambda i: abs(br.eta[i]))
    etas = np.array([br.eta[i] for i in order])
    keep = np.concatenate([[True], np.abs(np.diff(np.abs(etas))) > 0])   # strictly increasing
    order, etas = [i for i, k in zip(order, keep) if k], etas[keep]
    # a point whose embedded 2N Newton fails gets inf, not the 2N route from small amplitudes:
    # near a fold in eta (the small-gamma branch) a prescribed amplitude is a singular constraint
    # and that route would find the state on the other side of the fold
    errs[order] = fixed_n_error(rod, sign * np.abs(etas), br.sigma[order], br.solutions[order],
                                own_route=False)
    errs[[i for i in range(len(br)) if br.eta[i] == 0.0]] = 0.0     # the pitchfork: exact
    return errs


def _crease_error(rod, br, fine):
    """Distance of the crease event from the continuum's: the crease located again on ``fine``.

    Secant iteration on the crease margin of ``fine``'s equilibria from the
    event's amplitude (the crease converges spectrally, so the 2N crease is
    within rounding of a few secant steps), each a bordered Newton solve
    started from the last state (the event's state embedded in ``fine``
    first, :meth:`GalerkinRod.embed`).
    """
    from .continuation import newton_equilibrium
    ev = [e for e in br.events if e.kind == "crease" and e.a is not None]
    if not ev:
        return None
    ev = ev[0]
    state = [rod.embed(ev.a, fine.n_modes), ev.sigma]

    def margin(eta):
        res = newton_equilibrium(fine, state[0], state[1], eta)
        if not res.converged:
            raise EquilibriumError(f"no {fine.n_modes}-mode equilibrium at eta = {eta!r}",
                                   res.status, res.reason, eta)
        state[:] = [res.a, res.sigma]
        return fine.crease_margin(res.a)

    try:
        e0, e1 = ev.eta, ev.eta + 1e-7 * max(abs(ev.eta), 1e-3)
        m0 = margin(e0)
        s0 = state[1]
        m1 = margin(e1)
        s1 = state[1]
        slope = (s1 - s0) / (e1 - e0)                  # d sigma / d eta on the branch
        for _ in range(20):
            if m1 == m0:
                break
            e0, e1 = e1, e1 - m1 * (e1 - e0) / (m1 - m0)
            m0, m1 = m1, margin(e1)
            if abs(e1 - e0) <= 1e-14 * max(abs(e1), 1e-3):
                break
        else:
            raise ValueError("the secant iteration on the crease margin did not converge")
        eta2, sig2 = e1, state[1]
    except (EquilibriumError, ValueError):
        return ev, math.inf, math.inf
    scale = fine.residual_scale
    eta_err = estimate_error((rod.n_modes, fine.n_modes), (ev.eta, eta2), scale)
    # sigma at the event moves with its location: add the slope times the location's bound
    sig_err = (estimate_error((rod.n_modes, fine.n_modes), (ev.sigma, sig2), scale)
               + abs(slope) * eta_err)
    return ev, eta_err, sig_err


def _predicted_errors(prev, margin, errs, n, n_next):
    """Errors expected on the basis ``n_next`` at the points ``(margin, errs)`` of the basis
    ``n``, from the geometric rate between ``prev = (n_prev, margins, errors)`` (an earlier
    basis's branch, interpolated in the Legendre margin, which decreases along the branch to
    its end) and this one: ``e_next = e (e / e_prev)^((n_next - n)/(n - n_prev))``.  ``inf``
    where the rate is unknown (outside the earlier branch's margins, or no convergence seen)."""
    out = np.full(len(errs), math.inf)
    if prev is None:
        return out
    n_prev, m_prev, e_prev = prev
    ok = np.isfinite(m_prev) & np.isfinite(e_prev) & (e_prev > 0)
    if ok.sum() < 2:
        return out
    m_prev, e_prev = np.asarray(m_prev)[ok], np.asarray(e_prev)[ok]
    order = np.argsort(m_prev)
    m_prev, log_prev = m_prev[order], np.log(e_prev[order])
    for i, (m, e) in enumerate(zip(margin, errs)):
        if not (np.isfinite(e) and e > 0 and m_prev[0] <= m <= m_prev[-1]):
            continue
        ratio = e / math.exp(float(np.interp(m, m_prev, log_prev)))
        if ratio < 1.0:
            out[i] = e * ratio ** ((n_next - n) / (n - n_prev))
    return out


def branch_errors(rod, br, tol, *, branch_kwargs=None):
    """A branch with the continuum error of every point and of the crease event.

    With ``tol is None``: ``br`` traced on ``rod`` gets
    ``metadata["sigma_error"]`` (one bound per point, :func:`fixed_n_error`)
    and the crease event its ``eta_error``/``sigma_error`` (located again on
    the basis twice as large).  With a ``tol``: the branch of ``rod``'s model
    (``br`` is not used) is traced on the bases :data:`BRANCH_LEVELS` in turn
    (``rod.with_modes(n)``, keywords ``branch_kwargs`` to ``branch()``) until every point with a
    Legendre margin above :data:`SINGULAR_END_MARGIN` is resolved to ``tol``;
    ``metadata["tol"]`` records it and ``metadata["unresolved_points"]`` the
    points (near the singular end) whose bound exceeds it.

    The climb skips what cannot pay: a basis whose branch stops before the
    end because the basis does not resolve it (:func:`continuum.cut_unresolved`)
    is followed by one at least 1.5 times as large (or the largest), and once two bases have been
    traced, the next one is traced only if the convergence rate measured
    between them (:func:`_predicted_errors`, point by point at equal Legendre
    margin) says it resolves every deciding point; otherwise the branch of
    the last basis is returned with its bounds (the points above ``tol`` listed
    in ``metadata["unresolved_points"]``; near the singular end the modal
    series converges slowly: in the small-gamma case of issue 10 the climb
    used to go on to 64 modes, a second more for bounds that still exceeded
    ``tol``).
    """
    if tol is None:
        return _with_errors(rod, br, None)
    tol = check_scalar("tol", tol, lo=0.0, lo_open=True)
    known, prev, floor, out = None, None, 0, None
    for k, n in enumerate(BRANCH_LEVELS):
        if n < floor:
            continue
        rod = rod.with_modes(n)
        # carries its errors already; the continuum end found on a smaller basis is reused
        br = rod.branch(**(branch_kwargs or {}), continuum_end=known)
        known = br.metadata.get("continuum_end") or known
        out = _with_errors(rod, br, tol)
        margin = np.asarray(out.event_values.get("ellipticity", np.ones(len(out))), dtype=float)
        errs = np.asarray(out.metadata["sigma_error"], dtype=float)
        deciding = (margin > SINGULAR_END_MARGIN) & np.isfinite(margin)
        if np.all(errs[deciding] <= tol):
            return out
        nxt = [m for m in BRANCH_LEVELS[k + 1:] if m >= floor]
        if br.metadata.get("cut_by_basis"):
            floor = min(3 * n // 2, BRANCH_LEVELS[-1])    # it did not reach the end: 1.5 times
        elif prev is not None and nxt:
            todo = deciding & ~(errs <= tol)
            if not np.all(_predicted_errors(prev, margin[todo], errs[todo], n, nxt[0]) <= tol):
                return out
        prev = (n, margin, errs)
    return out


def _with_errors(rod, br, tol):
    """``br`` with its point and crease errors (kept if ``br`` already carries them: every
    ``branch()`` computes them) and, with a ``tol``, the points above it."""
    import dataclasses
    if "sigma_error" in br.metadata:
        errs = np.asarray(br.metadata["sigma_error"], dtype=float)
        meta, events = dict(br.metadata), list(br.events)
    else:
        errs = _point_errors(rod, br)
        meta = dict(br.metadata, sigma_error=[float(e) for e in errs])
        events = list(br.events)
        fine = rod.with_modes(2 * rod.n_modes)
        got = _crease_error(rod, br, fine)
        if got is not None:
            ev, ee, se = got
            events[events.index(ev)] = dataclasses.replace(ev, eta_error=ee, sigma_error=se)
    if tol is not None:
        meta["tol"] = tol
        meta["unresolved_points"] = [i for i, e in enumerate(errs) if not e <= tol]
    return dataclasses.replace(br, events=events, metadata=meta)
