"""The continuum end of the folded branch: where strong ellipticity is lost.

Along the smooth branch the normalised Legendre margin ``m(eta)`` (the
minimum over the rod of ``det L / (|w_pp| w_qq)``, ``L`` the Legendre matrix
of w in (mu', theta'), :meth:`galerkin_rod.energy.EnergyDensity.legendre_margin`)
decreases to zero at the amplitude ``eta_e``; no smooth equilibrium exists
beyond it, so the continuum branch ends there.  In the first-integral picture
(section 2.5, eqs. (M), (C)) the orbit of the equilibrium runs into a saddle of
the level function of (C) at ``eta_e``: ``mu'`` develops a corner, which is why
any modal discretisation converges only algebraically at the end
(``docs/branch.md``, section 2) and why a fixed-N event is not the continuum's.

How :func:`ellipticity_limit` finds ``eta_e`` (``docs/continuum.md``):

1. equilibria of the continuum problem are computed by the first-integral route
   (:class:`galerkin_rod.first_integrals.FirstIntegralRod`, spectrally accurate
   while ``m > 0``), seeded from any converged equilibrium below the limit;
2. they are placed at geometrically shrinking distances from the current
   estimate of ``eta_e`` (each step halves the distance predicted by a linear
   fit of ``m^2``, prescribing sigma where it is monotone, else eta), until
   ``m < m_stop``;
3. for each of the last points the level distance ``delta = C - H*`` of the
   orbit above the saddle of the level function H of eq. (C) is computed
   (:meth:`FirstIntegralRod.level_distance`; the orbit reaches that saddle at
   the limit); near the saddle passage the branch is analytic in ``delta`` plus
   ``delta^k log delta`` terms, so ``eta(delta)`` and ``sigma(delta)`` are
   fitted with such expansions on the last points and evaluated at
   ``delta = 0`` (where a saddle search fails, expansions in the margin ``m``,
   with ``m^2 ~ delta``, serve instead);
4. the estimate is the median over the fits; the error bar is the largest
   deviation of a fit from it plus the change of the estimate between two node
   counts of the orbit quadrature.

The route shares with the Galerkin discretisation only the energy density.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from dataclasses import replace as dataclasses_replace

import numpy as np

from .first_integrals import FirstIntegralError, FirstIntegralRod

__all__ = ["EllipticityLimit", "ellipticity_limit", "end_at_continuum"]

#: The march stops once the Legendre margin is below this (the orbit's corner is then
#: resolved by 384-512 nodes, and the fits' abscissae reach y = 2e-4).
M_STOP = 0.015

#: Change of the estimate between two node counts below which the quadrature is taken as
#: resolved, and the largest node count tried.
QUADRATURE_TOL = 5e-7
MAX_NODES = 1536

#: Numbers of last marched points the expansions are fitted on.
WINDOWS = (5, 6, 7, 8)

# Expansions of eta(m) and sigma(m) near the limit.  The orbit passes a saddle of the level
# function of (C) at level distance delta ~ m^2 (1 + O(m)); integrals over such an orbit are
# analytic in delta plus delta^k log|delta| terms, so eta = eta_e + c m^2 + d m^2 log m + O(m^3, m^3 log m).
_MODELS = {
    "m2,m2L,m3": lambda m, L: [m**2, m**2 * L, m**3],
    "m2,m2L,m3,m3L": lambda m, L: [m**2, m**2 * L, m**3, m**3 * L],
    "m2,m2L,m3,m4": lambda m, L: [m**2, m**2 * L, m**3, m**4],
    "m2,m2L,m4,m4L": lambda m, L: [m**2, m**2 * L, m**4, m**4 * L],
}


# Expansions of eta(delta) and sigma(delta) in the level distance delta = C - H* of the orbit
# above the saddle it reaches at the limit (L = log delta): analytic in delta plus delta^k log
# delta terms, no odd powers of sqrt(delta) (validation/continuum_end.py, route (b)).
_DELTA_MODELS = {
    "d,dL": lambda d, L: [d, d * L],
    "d,dL,d2": lambda d, L: [d, d * L, d * d],
    "d,dL,d2,d2L": lambda d, L: [d, d * L, d * d, d * d * L],
}


@dataclass(frozen=True)
class EllipticityLimit:
    """Continuum location of the loss of strong ellipticity (end of the smooth branch).

    Attributes
    ----------
    eta, sigma : float
        Amplitude (``<u, u_c>/<u_c, u_c>``) and imbalance (eq. (wtot)) at the limit.
    eta_error, sigma_error : float
        Error bars (spread of the extrapolations plus the change with the node count).
    reason : str
        What happens there, in words.
    last_orbit_eta, last_margin : float
        The closest smooth equilibrium computed and its Legendre margin.
    n_solves : int
        First-integral equilibria computed.
    details : dict
        The marched points and every fit (for plots and audits).
    """

    eta: float
    sigma: float
    eta_error: float
    sigma_error: float
    reason: str
    last_orbit_eta: float
    last_margin: float
    n_solves: int
    details: dict = field(default_factory=dict, repr=False, compare=False)


def _level_distances(P, rod):
    """``delta = C - H*`` of each orbit (:meth:`FirstIntegralRod.level_distance` of ``rod``;
    the saddle depends on (M, sigma) only, not on the quadrature), or None.

    Each saddle search starts from the previous saddle; None if a search fails
    or a delta is not positive (then the fits fall back to the margin).
    """
    out, start = [], None
    for _, o in P:
        d = o.extra.get("delta")
        if d is None:
            try:
                d, start = rod.level_distance(o, start)
            except (FirstIntegralError, np.linalg.LinAlgError):
                return None
            o.extra["delta"] = d
        out.append(d)
    out = np.array(out)
    return out if np.all(out > 0) and np.all(np.diff(out) < 0) else None


def _fits(m, eta, sigma, windows, models=None):
    """Every model fitted on each window of the last points; values at m = 0 (or delta = 0)."""
    out = {}
    L = np.log(m)
    for name, cols in (_MODELS if models is None else models).items():
        for n in windows:
            if n > m.size or n < len(cols(m[:1], L[:1])) + 2:
                continue
            A = np.column_stack([np.ones(n)] + cols(m[-n:], L[-n:]))
            ce = np.linalg.lstsq(A, eta[-n:], rcond=None)[0]
            cs = np.linalg.lstsq(A, sigma[-n:], rcond=None)[0]
            out[f"{name}/last{n}"] = (float(ce[0]), float(cs[0]))
    return out


def _guess_of(o):
    """The solver's guess from an orbit: ``(mu_min, M, sigma)``, plus the log of the level gap
    if the orbit was solved in the saddle chart (:meth:`FirstIntegralRod._saddle_chart`)."""
    gap = o.extra.get("log_gap")
    return (o.mu_min, o.M, o.sigma) + (() if gap is None else (gap,))


def _predict(pts, target, by):
    """The guess (:func:`_guess_of`) at ``target`` by Lagrange extrapolation through the last
    points.

    ``by`` is ``"eta"`` or ``"sigma"``: the parameter the march prescribes.
    """
    last = pts[-3:]
    e = [p[0] if by == "eta" else p[1].sigma for p in last]
    z = [np.array(_guess_of(o)) for _, o in last]
    if len({zi.size for zi in z}) > 1:        # charts differ: extrapolate what they share
        z = [zi[:3] for zi in z]
    g = np.zeros(z[0].size)
    for i, zi in enumerate(z):
        w = 1.0
        for j, ej in enumerate(e):
            if j != i:
                w *= (target - ej) / (e[i] - ej)
        g += w * zi
    return tuple(g)


def _march(rod, eta0, guess, m_stop, max_solves, hi=None, by="eta"):
    """First-integral equilibria from eta0 towards the limit (see the module docstring).

    The march prescribes ``by`` (``"eta"``: the amplitude; ``"sigma"``: the
    imbalance, which passes a fold of the branch in eta).  Each target halves
    the distance to the limit predicted by a linear fit of ``m^2`` through the
    last two points (the first step goes 30 % of the way to ``hi``, a value of
    the parameter known to lie beyond the limit, or 2 % of it); a target where
    the orbit solver fails is halved towards the last point up to four times.
    """
    orb = rod.solve(eta0, guess)
    pts = [(eta0, orb)]
    par = (lambda e, o: e) if by == "eta" else (lambda e, o: o.sigma)
    while orb.legendre_margin > m_stop and len(pts) < max_solves:
        cur = par(*pts[-1])
        if len(pts) == 1:
            target = cur + 0.3 * (hi - cur) if hi is not None else cur * 1.02
        else:
            (e1, o1), (e2, o2) = pts[-2], pts[-1]
            x1, x2 = par(e1, o1), par(e2, o2)
            y1, y2 = o1.legendre_margin ** 2, o2.legendre_margin ** 2
            est = x2 + y2 * (x2 - x1) / (y1 - y2) if y1 > y2 else x2 + 2.0 * (x2 - x1)
            target = x2 + 0.5 * (est - x2)
        new = None
        for _ in range(5):
            try:
                new = _solve_at(rod, by, target, _predict(pts, target, by))
                break
            except FirstIntegralError:
                target = cur + 0.5 * (target - cur)
        if new is None or not new[1].legendre_margin > 0:
            break
        pts.append(new)
        orb = new[1]
    return pts


def _solve_at(rod, by, value, guess):
    """``(eta, orbit)``: the first-integral equilibrium at the prescribed ``eta`` or ``sigma``."""
    if by == "eta":
        return value, rod.solve(value, guess)
    orb = rod.solve(None, guess, sigma=value)
    return orb.eta, orb


def ellipticity_limit(params, eta0, guess, *, n_nodes=(512, 768), m_stop=M_STOP, windows=WINDOWS,
                      max_solves=30, surface="truncated", eta_hi=None, sigma_hi=None,
                      n_refined=3):
    """Continuum amplitude and imbalance where the smooth branch ends (loss of ellipticity).

    Parameters
    ----------
    params : Params
    eta0 : float
        An amplitude below the limit where ``guess`` is a good start (a
        Legendre margin of 0.1-0.3 there keeps the march short).
    guess : tuple or callable
        ``(mu_min, M, sigma)`` for :meth:`FirstIntegralRod.solve` at ``eta0``
        (e.g. :meth:`FirstIntegralRod.guess_from_fields` of a Galerkin
        equilibrium), or a callable ``rod -> guess``.
    n_nodes : pair of int
        Node counts of the orbit quadrature: the march runs at the first, the
        last ``n_refined`` points are solved again at the second (while that
        changes the estimate by more than ``QUADRATURE_TOL``, the fitted points
        move to the finer set and the next one has 1.5 times more nodes, up to
        ``MAX_NODES``); the last change enters the error bar.
    eta_hi, sigma_hi : float, optional
        Amplitude or imbalance beyond the limit (e.g. of the N-mode event): sets
        the first step.  With ``sigma_hi`` the march prescribes sigma (which
        passes a fold of the branch in eta), else eta.
    m_stop : float
        Legendre margin at which the march stops.
    windows : tuple of int
        Numbers of last points each expansion is fitted on.

    Returns
    -------
    EllipticityLimit

    Raises
    ------
    FirstIntegralError
        If no smooth equilibrium is found at ``eta0`` from ``guess``, or the
        march does not get close enough to the limit to extrapolate.
    """
    coarse_n, fine_n = n_nodes
    rod = FirstIntegralRod(params, surface=surface, n_nodes=coarse_n)
    g = guess(rod) if callable(guess) else guess
    by = "eta" if sigma_hi is None else "sigma"
    pts = _march(rod, eta0, g, m_stop, max_solves, eta_hi if by == "eta" else sigma_hi, by)
    need = min(windows) + 1
    if len(pts) < need or pts[-1][1].legendre_margin > 2.0 * m_stop:
        raise FirstIntegralError(
            f"the march towards the ellipticity limit stopped at eta = {pts[-1][0]:.10g} with "
            f"Legendre margin {pts[-1][1].legendre_margin:.3g} after {len(pts)} equilibria "
            f"(need a margin below {2 * m_stop:.3g} and {need} equilibria to extrapolate)")
    window = pts[-max(windows):]

    def fitted(P):
        eta = np.array([e for e, _ in P])
        sig = np.array([o.sigma for _, o in P])
        delta = _level_distances(P, rod)
        if delta is not None:
            return _fits(delta, eta, sig, windows, _DELTA_MODELS)
        return _fits(np.array([o.legendre_margin for _, o in P]), eta, sig, windows)

    def medians(fits):
        return (float(np.median([v[0] for v in fits.values()])),
                float(np.median([v[1] for v in fits.values()])))

    # the quadrature error: the last n_refined points again on a finer node set; while that
    # changes the estimate by more than QUADRATURE_TOL, the whole window moves to the finer set
    def solved_on(n, points):
        r = FirstIntegralRod(params, surface=surface, n_nodes=n)
        out = []
        for e, o in points:
            r.adopt(o, rod)                         # the same equations, another quadrature
            try:
                out.append(_solve_at(r, by, e if by == "eta" else o.sigma, _guess_of(o)))
            except FirstIntegralError as exc:
                raise FirstIntegralError(f"the {n}-node quadrature failed near the ellipticity "
                                         f"limit (at eta = {e:.10g}): {exc}") from None
        return out

    counts = [coarse_n]
    base, n = window, fine_n
    while True:
        fits_c = fitted(base)
        fine = base[:-n_refined] + solved_on(n, base[-n_refined:])
        counts.append(n)
        fits_f = fitted(fine)
        (ec, sc), (eta_e, sigma_e) = medians(fits_c), medians(fits_f)
        if max(abs(eta_e - ec), abs(sigma_e - sc)) < QUADRATURE_TOL or n >= MAX_NODES:
            break
        base = solved_on(n, base)
        n = min(MAX_NODES, (3 * n) // 2 // 2 * 2)
    ef = np.array([v[0] for v in fits_f.values()])
    sf = np.array([v[1] for v in fits_f.values()])
    eta_err = float(np.max(np.abs(ef - eta_e))) + abs(eta_e - ec)
    sig_err = float(np.max(np.abs(sf - sigma_e))) + abs(sigma_e - sc)
    last_eta, last = fine[-1]
    details = {"eta": [e for e, _ in fine], "sigma": [o.sigma for _, o in fine],
               "margin": [o.legendre_margin for _, o in fine], "n_nodes": counts,
               "marched": len(pts), "fits": fits_f, "fits_coarse": fits_c}
    reason = ("strong ellipticity is lost: the Legendre matrix of w in (mu', theta') becomes "
              f"singular (margin ~ sqrt(eta_e - eta); last smooth equilibrium at eta = {last_eta:.8f}, "
              f"margin {last.legendre_margin:.3f}); no smooth equilibrium exists beyond")
    return EllipticityLimit(eta_e, sigma_e, eta_err, sig_err, reason, float(last_eta),
                            float(last.legendre_margin), len(pts) + (len(counts) - 1) * n_refined, details)


def _march_by_sigma(branch, i, disc):
    """Whether the continuum march from branch point ``i`` prescribes sigma: where sigma is
    monotone from there to the N-mode event ``disc`` (it passes a fold of the branch in eta
    before the limit); else it prescribes eta."""
    ds = np.diff(branch.sigma[i:disc.index + 1].tolist() + [disc.sigma])
    return bool(ds.size > 0 and (np.all(ds < 0) or np.all(ds > 0)))


def _limit_from(known):
    """An :class:`EllipticityLimit` from ``metadata["continuum_end"]`` of another basis's branch."""
    return EllipticityLimit(abs(known["eta"]), known["sigma"], known["eta_error"], known["sigma_error"],
                            known["reason"], abs(known["last_smooth_eta"]), known["last_margin"], 0,
                            {"reused_from": known.get("n_modes")})


#: Legendre margins of the branch points tried, in order, as seeds of the continuum march
#: (a margin of 0.3 leaves the march enough points to fit; 0.15 is the last resort).
SEED_MARGINS = (0.3, 0.5, 0.15, 0.9)
#: A seed whose continuum error bound (``metadata["sigma_error"]``) exceeds this is tried only
#: after the last point within it: a first-integral Newton from a state 2e-4 off in sigma took
#: 17 iterations where one from a state 3e-8 off took 4 (small-gamma case of issue 10).
SEED_ERROR = 1e-6


#: ``Branch.metadata`` entries with one value per point (cut with the points).
PER_POINT_METADATA = ("sigma_error", "modal_tail")


def _seeds(branch, upto):
    """Indices of branch points to seed the continuum march from, best first.

    Where the branch folds in eta before ``upto`` (the small-gamma case of
    issue 10), only points at least two before the largest ``|eta|`` are
    candidates: at and after the fold the Galerkin states are the least
    resolved of the branch and a prescribed amplitude is a singular constraint,
    and their first-integral solves fail (at a cost of 0.3 s each).  Where the
    branch carries its points' error bounds (``metadata["sigma_error"]``) and
    the first choice by margin is not within :data:`SEED_ERROR`, the last
    point within it goes first.
    """
    margin = branch.event_values.get("ellipticity")
    if margin is None:
        return []
    last = min(upto, len(branch) - 1)
    eta = np.abs(np.asarray(branch.eta[:last + 1], dtype=float))
    if last >= 2 and not np.all(np.diff(eta[1:]) > 0):
        last = min(last, int(np.argmax(eta)) - 2)
    out = []
    for lo in SEED_MARGINS:
        idx = [i for i in range(1, last + 1) if margin[i] >= lo]
        if idx and idx[-1] not in out:
            out.append(idx[-1])
    errs = branch.metadata.get("sigma_error")
    if errs is not None and out and not errs[out[0]] <= SEED_ERROR:
        good = [i for i in range(1, last + 1) if errs[i] <= SEED_ERROR and margin[i] >= SEED_MARGINS[2]]
        if good:
            out = [good[-1]] + [i for i in out if i != good[-1]]
    return out


def end_at_continuum(d, branch, known=None):
    """End ``branch`` (traced on the discretisation ``d``) at the continuum ellipticity limit.

    If the traced branch has a discrete ``ellipticity`` event (the N-mode
    problem loses strong ellipticity), the continuum limit is located by
    :func:`ellipticity_limit` from a resolved point of the branch, and

    * the points and events beyond the continuum limit, which have no
      continuum solution behind them, are removed;
    * an ``ellipticity`` event with ``discrete=False`` and error bars
      ``eta_error``/``sigma_error`` is added, and the ``stop`` event moves
      to it;
    * the discrete event stays, with ``discrete=True`` and a message that
      says it is the N-mode problem's (``branch.metadata["continuum_end"]``
      records the continuum location and how it was found).

    If the limit cannot be located, the branch is returned with status
    ``"unresolved"`` and the reason; if the N-mode problem loses ellipticity
    before the continuum does (a basis too small), the status is
    ``"unresolved"`` as well.  ``d`` must provide ``params``, ``surface`` and
    ``fields(a)`` (with ``mu``, ``mu_x``, ``theta_x``).

    ``known`` (``metadata["continuum_end"]`` of the same branch on another
    basis) is reused instead of located again when this branch's discrete
    event lies beyond it along the branch; the continuum end is the same
    whatever basis found it (``tests/test_branch_rod.py``).

    Returns
    -------
    Branch
        A new branch (the input is not modified).
    """
    from .branch import Branch, Event
    disc = [e for e in branch.events if e.kind == "ellipticity" and e.discrete]
    if not disc:
        return branch
    disc = disc[0]
    sign = 1.0 if disc.eta >= 0 else -1.0
    n_modes = branch.metadata.get("n_modes")
    label = f"the {n_modes}-mode problem" if n_modes else "the discrete problem"
    disc_msg = (f"{label} loses strong ellipticity here (located to its bracket on the discrete "
                f"problem); not a continuum event: see the continuum 'ellipticity' event")
    lim, failures, seed, by_sigma = None, [], None, False
    seeds = _seeds(branch, disc.index)
    if known is not None and seeds and known.get("params") == list(d.params.as_tuple()):
        i = seeds[0]
        by = _march_by_sigma(branch, i, disc)
        beyond = (np.sign(disc.sigma - branch.sigma[i]) * (disc.sigma - known["sigma"]) >= 0 if by
                  else abs(disc.eta) >= abs(known["eta"]))
        if beyond:
            lim, seed, by_sigma = _limit_from(known), i, by
    for i in seeds if lim is None else ():
        f = d.fields(branch.solutions[i])
        sig = float(branch.sigma[i])
        try:
            by_sigma = _march_by_sigma(branch, i, disc)
            lim = ellipticity_limit(d.params, abs(float(branch.eta[i])),
                                    lambda fi, f=f, sig=sig: fi.guess_from_fields(
                                        f.mu, f.mu_x, f.theta_x, sig), surface=d.surface,
                                    eta_hi=None if by_sigma else abs(disc.eta),
                                    sigma_hi=disc.sigma if by_sigma else None)
            seed = i
            break
        except FirstIntegralError as exc:
            failures.append(f"seed eta = {branch.eta[i]:.6g}: {exc}")
    events = [e for e in branch.events if e.kind != "stop"]
    relabelled = dataclasses_replace(disc, message=disc_msg)
    events = [relabelled if e is disc else e for e in events]
    if lim is None:
        why = ("the continuum end of the branch (loss of strong ellipticity) could not be located"
               + (": " + "; ".join(failures) if failures else ": no resolved branch point to start from"))
        stop = dataclasses_replace([e for e in branch.events if e.kind == "stop"][-1], message=why,
                                   converged=False)
        return Branch(branch.sigma, branch.eta, branch.solutions, branch.n_negative, branch.stable,
                      branch.event_values, events + [stop], dict(branch.metadata), "unresolved", why)
    eta_e = sign * lim.eta
    cont = Event("ellipticity", eta_e, lim.sigma, lim.reason,
                 (eta_e - lim.eta_error, eta_e + lim.eta_error), True, None, -1, False,
                 lim.eta_error, lim.sigma_error)
    meta = dict(branch.metadata, continuum_end={
        "eta": eta_e, "sigma": lim.sigma, "eta_error": lim.eta_error, "sigma_error": lim.sigma_error,
        "last_smooth_eta": sign * lim.last_orbit_eta, "last_margin": lim.last_margin,
        "first_integral_solves": lim.n_solves, "reason": lim.reason,
        "params": list(d.params.as_tuple()),
        "n_modes": lim.details.get("reused_from") or n_modes,
        "method": ("continuum.ellipticity_limit" if lim.details.get("reused_from") is None else
                   f"continuum.ellipticity_limit on the {lim.details['reused_from']}-mode basis, reused")})
    # order along the branch by the parameter the march prescribed: sigma, monotone from the
    # seed to the N-mode event (the branch may fold in eta before its end), else |eta|
    if by_sigma:
        direction = np.sign(disc.sigma - branch.sigma[seed])
        par, par_end, par_disc = direction * branch.sigma, direction * lim.sigma, direction * disc.sigma
        ev_par = lambda e: direction * e.sigma
    else:
        par, par_end, par_disc = np.abs(branch.eta), lim.eta, abs(disc.eta)
        ev_par = lambda e: abs(e.eta)
    if par_disc < par_end:
        # the N-mode problem stops before the continuum does: its branch is incomplete
        why = (f"{label} loses strong ellipticity at eta = {disc.eta:.8f}, before the continuum "
               f"limit eta = {eta_e:.8f} +- {lim.eta_error:.1e}: the basis is too small to "
               "reach the end of the branch")
        stop = Event("stop", eta_e, lim.sigma, why, cont.bracket, False, None, len(branch) - 1,
                     False, lim.eta_error, lim.sigma_error)
        return Branch(branch.sigma, branch.eta, branch.solutions, branch.n_negative, branch.stable,
                      branch.event_values, events + [cont, stop], meta, "unresolved", why)
    past = np.zeros(len(branch), bool)
    past[seed:] = par[seed:] >= par_end
    k = int(np.argmax(past)) if past.any() else len(branch)   # first point at or past the limit
    events = [e for e in events if e is relabelled or (e.index < k and (e.index < seed or ev_par(e) < par_end))]
    events.insert(events.index(relabelled), cont)
    why = (f"reached the continuum end of the branch: {lim.reason}; eta = {eta_e:.9f} +- "
           f"{lim.eta_error:.1e}, sigma = {lim.sigma:.9f} +- {lim.sigma_error:.1e}")
    stop = Event("stop", eta_e, lim.sigma, why, cont.bracket, True, None, k - 1, False,
                 lim.eta_error, lim.sigma_error)
    meta = {key: (v[:k] if key in PER_POINT_METADATA else v) for key, v in meta.items()}
    return Branch(branch.sigma[:k], branch.eta[:k], branch.solutions[:k], branch.n_negative[:k],
                  branch.stable[:k], {key: v[:k] for key, v in branch.event_values.items()},
                  events + [stop], meta, branch.status, why)


#: A branch point whose top-quarter modal coefficients reach this fraction of the leading ones
#: (:meth:`GalerkinRod.modal_tail`) while strong ellipticity is far from lost (Legendre margin
#: above :data:`TAIL_MARGIN`) is not resolved by the basis: the branch stops before it.  Near
#: the singular end the tail grows like N^-2 on every branch (canonical case: 2e-2, 3e-3 and
#: 9e-4 at the N-mode event for N = 8, 16, 24, where the margin is below 0.3), which is why
#: that stretch does not count; the issue's unresolved branches pass 1e-2 at margins of 0.95
#: and more, on their way to folds that move with N.
TAIL_TOL = 1e-2
TAIL_MARGIN = 0.5


def _unresolved(tail, margin):
    """The resolution test of a branch point: a modal tail above :data:`TAIL_TOL` where
    strong ellipticity is far from lost (margin above :data:`TAIL_MARGIN`)."""
    return (np.asarray(tail) > TAIL_TOL) & (np.asarray(margin) > TAIL_MARGIN)


def resolution_monitor(d):
    """A ``monitor`` for :func:`galerkin_rod.continuation.trace_branch` that stops the trace
    at the first point the basis of ``d`` does not resolve (the test of :func:`cut_unresolved`),
    so a branch lost by its basis costs no more than its resolved part; None without
    ``d.modal_tail``."""
    tail = getattr(d, "modal_tail", None)
    if tail is None:
        return None

    def monitor(a, values):
        t = tail(a)
        if _unresolved(t, values.get("ellipticity", 1.0)):
            return f"the basis does not resolve the branch here (modal tail {t:.1e})"
        return None

    return monitor


def cut_unresolved(d, branch):
    """End ``branch`` before its first point that the basis of ``d`` does not resolve.

    Uses ``d.modal_tail`` (a discretisation without it is left alone).  The
    points from the first one with a tail above :data:`TAIL_TOL` (and a
    Legendre margin above :data:`TAIL_MARGIN`) on are dropped, with their
    events; the status becomes ``"unresolved"`` and the
    stop reason says where and what to do (more modes: ``gr.branch(params,
    tol=...)`` or a larger ``n_modes``).
    """
    from .branch import Branch, Event
    tail = getattr(d, "modal_tail", None)
    if tail is None or len(branch) < 2:
        return branch
    tails = np.array([tail(a) for a in branch.solutions])
    margin = branch.event_values.get("ellipticity", np.ones(len(branch)))
    bad = np.flatnonzero(_unresolved(tails, margin))
    if bad.size == 0:
        return branch
    k = int(bad[0])
    last = k - 1
    why = (f"the {getattr(d, 'n_modes', '?')}-mode basis does not resolve the branch beyond "
           f"eta = {branch.eta[last]:.6g} (sigma = {branch.sigma[last]:.8g}): at eta = "
           f"{branch.eta[k]:.6g} the top quarter of the modes holds {tails[k]:.1e} of the "
           f"solution (> {TAIL_TOL:g}); points past it would be answers of the discrete problem "
           "only. Use more modes (n_modes, or gr.branch(params, tol=...))")
    events = [e for e in branch.events if e.kind != "stop" and e.index < last]
    stop = Event("stop", branch.eta[last], branch.sigma[last], why,
                 (branch.eta[last], branch.eta[last]), False, branch.solutions[last], last)
    meta = dict(branch.metadata, modal_tail=[float(t) for t in tails[:k]], cut_by_basis=True)
    return Branch(branch.sigma[:k], branch.eta[:k], branch.solutions[:k], branch.n_negative[:k],
                  branch.stable[:k], {key: v[:k] for key, v in branch.event_values.items()},
                  events + [stop], meta, "unresolved", why)


def trace_to_continuum_end(d, eta_max=1.0, max_steps=200, settings=None, stop_at=("ellipticity",),
                           direction=+1, progress=None, continuum_end=None, **changes):
    """The ``branch()`` of every discretisation: trace, then end at the continuum limit.

    Pseudo-arclength continuation (:func:`galerkin_rod.continuation.trace_branch`)
    on ``d`` with ``settings`` (``eta_max``, ``max_steps`` and ``changes``
    override it); the branch stops where its basis stops resolving it
    (:func:`cut_unresolved`), and with ``"ellipticity"`` in ``stop_at`` it ends
    at the continuum limit (:func:`end_at_continuum`; ``continuum_end``: a known one, see
    there).  See :meth:`GalerkinRod.branch`.
    """
    from ._progress import continuation_progress
    from .analytic import _warn_no_bifurcation
    from .continuation import ContinuationSettings, trace_branch
    base = ContinuationSettings() if settings is None else settings
    s = base.replace(eta_max=eta_max, max_steps=max_steps, **changes)
    stop_at = (stop_at,) if isinstance(stop_at, str) else tuple(stop_at)
    _warn_no_bifurcation(d.sigma_c())
    continuum = "ellipticity" in stop_at      # else a study of the discrete problem, as traced
    with continuation_progress(progress, "branch") as report:
        br = trace_branch(d, s, direction=direction, progress=report, stop_at=stop_at,
                          monitor=resolution_monitor(d) if continuum else None)
    if not continuum:
        return br
    br = cut_unresolved(d, br)
    if hasattr(d, "embed"):          # every point and the crease: their distance to the continuum
        from .resolution import branch_errors
        br = branch_errors(d, br, None)       # first: they choose the seed of the continuum end
    if br.status != "unresolved":
        br = end_at_continuum(d, br, continuum_end)
    return br
