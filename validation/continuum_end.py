"""The continuum end of the folded branch: the library's end point against independent routes (issue 10).

Truncated surface; two cases: the canonical (eps, alpha, gamma) = (0.1, 0.2, 5)
and (0.08, 0.6, 3.0).  The continuum branch ends where the Legendre matrix of
w in (mu', theta') turns singular (``docs/continuum.md``); the library computes
that point in ``GalerkinRod(p, N).branch()`` (an ``ellipticity`` event with
``discrete=False`` and error bars, :func:`galerkin_rod.continuum.ellipticity_limit`:
first-integral orbits extrapolated in the Legendre margin ``m``).  This script
measures it for N = 16, 24, 40 (same answer within the bars? time?) and for
``gr.branch(p)``, and checks it by routes that share with it at most the
energy density and the orbit quadrature:

(a) ``first_integrals.locate_ellipticity_limit``, the older locator (bisection
    on existence, polynomial fits of ``m^2(eta)`` in a 6e-5 window);
(b) extrapolation in the level distance ``delta = C - H*``: ``H(mu, p) = w -
    p w_p - M q`` (``q`` from eq. (M)) is the level function of eq. (C); its
    saddle ``(mu*, p*)`` at the orbit's ``(M, sigma)`` (``H_mu = 0``, ``H_p =
    -p det L / w_qq = 0`` with ``p != 0``) is found by a 2-D Newton started
    from the orbit node of smallest Legendre margin, ``H* = H(mu*, p*)``.  The
    orbit passes the saddle at level distance ``delta`` and reaches it at the
    limit, so the integrals T, oint theta', eta of the orbit are analytic in
    ``delta`` plus ``delta^k log delta`` terms: ``eta = eta_e + c1 delta + d1
    delta log delta + c2 delta^2 + ...``.  Orbits are solved *at prescribed
    delta* (Newton on (mu_min, M, sigma) for T = 1, oint theta' = 0, C - H* =
    delta; the amplitude is an output), at delta = delta_0 2^(-k/2), with 1536
    and 2048 nodes; the points where both node counts agree to 1e-9 are
    fitted with several such expansions (windows of the last 6..12 points)
    and evaluated at delta = 0.  Error bar: the largest deviation of a fit
    from the median, plus the change of the median between the node counts.
    The same data fitted *without* the ``delta log delta`` term shows how
    polynomial extrapolation is biased;
(c) the N-mode problems' own ellipticity events (``discrete=True``) for N =
    24..192, extrapolated by ``eta_N = eta_inf + C N^-p`` (bar: the fit's
    standard error);
(d) bounds: the last smooth first-integral orbit (``delta > 0``, positive
    margin, residual < 1e-9, the same orbit at 4096 and 8192 nodes) is a
    lower bound on eta_e and an upper one on sigma_e (sigma decreases along
    the end of the branch); every discrete event lies beyond the continuum
    limit (they converge from above), so the smallest is an upper bound on
    eta_e and its sigma a lower bound on sigma_e.

For each route: does its bar cover the library's value, and the library's
bar the route's?  The older validation value (``events_continuum.py`` at
commit cc1751e: bisection plus polynomial fits of m^2, 0.1165927 +- 4.9e-7)
and the AUTO-07p end point (``benchmarks/results/peers.json``) are compared
as well.

Writes ``validation/results/continuum_end.json`` and ``.png``.  Run from the
repository root (about 2 minutes)::

    python validation/continuum_end.py
"""
from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import json  # noqa: E402
import math  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402
from _claims import ROOT, claim, figure, finish, plot_only, write  # noqa: E402
from scipy.optimize import curve_fit  # noqa: E402

import galerkin_rod as gr  # noqa: E402
from galerkin_rod import CANONICAL, Params  # noqa: E402
from galerkin_rod.first_integrals import (FirstIntegralError, FirstIntegralRod,  # noqa: E402
                                          locate_ellipticity_limit)
from galerkin_rod.rods import GalerkinRod  # noqa: E402

CASES = {"canonical": CANONICAL, "eps0.08_alpha0.6_gamma3": Params(0.08, 0.6, 3.0)}
N_LIBRARY = (16, 24, 40)
N_DISCRETE = (24, 32, 48, 64, 96, 128, 192)
#: Legendre margin of the Galerkin branch point seeding the first-integral routes.
SEED_MARGIN = 0.2
#: Route (b): node counts, step ratio in delta, smallest delta tried, agreement between node counts.
LEVEL_NODES = (1536, 2048)
DELTA_RATIO = 2.0 ** -0.5
DELTA_MIN = 1e-9
RESOLVED = 1e-9
WINDOWS = (6, 8, 10, 12)
#: Expansions in delta (L = log delta) fitted in route (b); the last one has a term the
#: saddle passage does not produce (delta^1.5), kept to widen the spread honestly.
MODELS = {
    "d,dL": lambda d, L: [d, d * L],
    "d,dL,d2": lambda d, L: [d, d * L, d * d],
    "d,dL,d2,d2L": lambda d, L: [d, d * L, d * d, d * d * L],
    "d,dL,d^1.5": lambda d, L: [d, d * L, d ** 1.5],
}
#: Polynomial expansions (no log term): the diagnostic of the bias of the older values.
POLY_MODELS = {"d,d2": lambda d, L: [d, d * d], "d,d2,d3": lambda d, L: [d, d * d, d ** 3]}
#: Route (d): node counts of the march and of its check; eta steps of the march.
BOUND_NODES = (4096, 8192)
BOUND_H0, BOUND_HMIN = 1e-6, 1e-8
#: The older validation value (validation/results/events_continuum.json at commit cc1751e,
#: continuum.ellipticity: bisection on existence + polynomial fits of m^2 in a 6e-5 window).
OLD_VALIDATION = {"eta": 0.11659270704183737, "eta_error": 4.893754957341345e-07,
                  "sigma": 0.2454481044092397, "sigma_error": 5.909454176760111e-07,
                  "source": "validation/results/events_continuum.json (commit cc1751e), continuum.ellipticity"}
SRC = "validation/results/continuum_end.json"


# ------------------------------------------------------------------ the library
def library(p):
    """The end of ``GalerkinRod(p, N).branch()`` for N in N_LIBRARY, and of ``gr.branch(p)``."""
    rows, branches = [], {}
    for n in N_LIBRARY:
        t = time.perf_counter()
        b = GalerkinRod(p, n).branch()
        dt = time.perf_counter() - t
        branches[n] = b
        cont = [e for e in b.events_of("ellipticity") if not e.discrete]
        disc = [e for e in b.events_of("ellipticity") if e.discrete]
        row = {"n_modes": n, "seconds": dt, "status": b.status, "stop_reason": b.stop_reason,
               "continuum_end": b.metadata.get("continuum_end")}
        if cont:
            c = cont[0]
            row.update(eta=c.eta, sigma=c.sigma, eta_error=c.eta_error, sigma_error=c.sigma_error)
        if disc:
            row["discrete_event"] = {"eta": disc[0].eta, "sigma": disc[0].sigma}
        rows.append(row)
    t = time.perf_counter()
    b = gr.branch(p)
    dt = time.perf_counter() - t
    cont = [e for e in b.events_of("ellipticity") if not e.discrete]
    front = {"seconds": dt, "status": b.status, "n_modes": b.metadata.get("n_modes")}
    if cont:
        front.update(eta=cont[0].eta, sigma=cont[0].sigma, eta_error=cont[0].eta_error,
                     sigma_error=cont[0].sigma_error)
    ok = [r for r in rows if "eta" in r]
    eta_spread = max(r["eta"] for r in ok) - min(r["eta"] for r in ok) if ok else math.nan
    sig_spread = max(r["sigma"] for r in ok) - min(r["sigma"] for r in ok) if ok else math.nan
    agree = all(abs(a["eta"] - b_["eta"]) <= a["eta_error"] + b_["eta_error"]
                and abs(a["sigma"] - b_["sigma"]) <= a["sigma_error"] + b_["sigma_error"]
                for a in ok for b_ in ok)
    return {"rows": rows, "gr_branch": front, "eta_spread_over_N": eta_spread,
            "sigma_spread_over_N": sig_spread, "same_within_bars": agree,
            "max_seconds": max(r["seconds"] for r in rows)}, branches


def seed_orbit(p, branch, n_nodes):
    """A first-integral orbit at the last branch point with Legendre margin >= SEED_MARGIN."""
    d = GalerkinRod(p, branch.metadata["n_modes"])
    margin = branch.event_values["ellipticity"]
    i = [k for k in range(1, len(branch)) if margin[k] >= SEED_MARGIN][-1]
    f = d.fields(branch.solutions[i])
    rod = FirstIntegralRod(p, n_nodes=n_nodes)
    orb = rod.solve(abs(float(branch.eta[i])),
                    rod.guess_from_fields(f.mu, f.mu_x, f.theta_x, float(branch.sigma[i])))
    return rod, orb


# ------------------------------------------------------------------ route (a)
def route_a(p, branch):
    """The older locator, bracketed between the seed point and the N-mode event."""
    t = time.perf_counter()
    rod, orb = seed_orbit(p, branch, 512)
    disc = [e for e in branch.events_of("ellipticity") if e.discrete][0]
    ev = locate_ellipticity_limit(p, float(orb.eta), abs(float(disc.eta)),
                                  guess=(orb.mu_min, orb.M, orb.sigma))
    return {"eta": float(ev.eta), "eta_error": float(ev.error), "sigma": float(ev.sigma),
            "sigma_error": float(ev.sigma_error), "bracket": [float(orb.eta), abs(float(disc.eta))],
            "message": ev.message, "seconds": time.perf_counter() - t}


# ------------------------------------------------------------------ route (b)
def saddle(rod, M, sigma, start):
    """The saddle of the level function H of eq. (C) and its level (the library's
    :meth:`FirstIntegralRod.saddle`, which continuum.ellipticity_limit uses as well; this
    route differs in its march at prescribed delta, its node counts and its fits)."""
    return rod.saddle(M, sigma, start)


def min_margin_nodes(rod, orb):
    """The orbit nodes of smallest Legendre margin on the upper (p > 0) and lower (p < 0) halves."""
    lm = rod.w.legendre_margin(orb.mu, orb.p, orb.q, orb.sigma)
    out = []
    for half in (orb.p > 0, orb.p < 0):
        j = np.flatnonzero(half)[int(np.argmin(lm[half]))]
        out.append((float(lm[j]), (orb.mu[j], orb.p[j])))
    return sorted(out)


class LevelDistance:
    """Orbits of the first integrals at a prescribed level distance ``delta = C - H*``."""

    def __init__(self, rod):
        self.rod, self.z_saddle = rod, None

    def delta(self, orb):
        if self.z_saddle is None:
            self.z_saddle = min_margin_nodes(self.rod, orb)[0][1]
        self.z_saddle, h = saddle(self.rod, orb.M, orb.sigma, self.z_saddle)
        return orb.C - h

    def other_saddle(self, orb):
        """delta to the saddle on the other half of the orbit (None if Newton finds none)."""
        try:
            z, h = saddle(self.rod, orb.M, orb.sigma, min_margin_nodes(self.rod, orb)[1][1])
        except (FirstIntegralError, np.linalg.LinAlgError):
            return None
        return {"mu": float(z[0]), "p": float(z[1]), "delta": float(orb.C - h)}

    def _res(self, z, target):
        r, orb = self.rod._residual(z, 0.0)        # T - 1, oint theta' dx, (eta: output)
        d = self.delta(orb)
        return np.array([r[0], r[1], d - target]), orb, d

    def solve(self, target, z0, max_iter=40):
        """Newton (Broyden updates of a forward-difference Jacobian) for T = 1, rotation 0, delta."""
        z = np.array(z0, float)
        r, orb, d = self._res(z, target)
        J = np.empty((3, 3))
        for k in range(3):
            h = 1e-7 * max(abs(z[k]), 1e-3)
            zp = z.copy()
            zp[k] += h
            J[:, k] = (self._res(zp, target)[0] - r) / h
        for it in range(max_iter):
            dz = np.linalg.solve(J, -r)
            zn = z + dz
            rn, on, dn = self._res(zn, target)
            J = J + np.outer((rn - r) - J @ dz, dz) / float(dz @ dz)
            z, r, orb, d = zn, rn, on, dn
            step = float(np.max(np.abs(dz) / np.maximum(np.abs(z), 1e-3)))
            if max(abs(r[0]), abs(r[1])) < 1e-10 and abs(r[2]) < 1e-13 and step < 1e-9:
                self.rod.add_margins(orb)
                orb.extra.update(delta=d, iterations=it + 1, level_residual=r)
                return z, orb
        raise FirstIntegralError(f"no orbit at level distance {target:.3e} (residual {r})")


def march_in_delta(p, branch, n_nodes):
    rod, orb = seed_orbit(p, branch, n_nodes)
    L = LevelDistance(rod)
    d0 = L.delta(orb)
    other = L.other_saddle(orb)
    z = np.array([orb.mu_min, orb.M, orb.sigma])
    rows, why = [], "reached delta_min"
    k = 1
    while d0 * DELTA_RATIO ** k >= DELTA_MIN:
        target = d0 * DELTA_RATIO ** k
        try:
            z, o = L.solve(target, z)
        except (FirstIntegralError, np.linalg.LinAlgError) as exc:
            why = f"stopped at delta = {target:.3e}: {str(exc)[:120]}"
            break
        rows.append({"k": k, "delta": float(target), "eta": float(o.eta), "sigma": float(o.sigma),
                     "margin": float(o.legendre_margin), "mu_min": float(z[0]), "M": float(z[1]),
                     "saddle": [float(v) for v in L.z_saddle]})
        k += 1
    return {"n_nodes": n_nodes, "seed_eta": float(orb.eta), "seed_margin": float(orb.legendre_margin),
            "seed_delta": float(d0), "other_saddle_at_seed": other, "rows": rows, "end": why}


def fit_models(delta, eta, sigma, models, windows=WINDOWS):
    out = {}
    L = np.log(delta)
    for name, cols in models.items():
        for w in windows:
            if w > delta.size or w < len(cols(delta[:1], L[:1])) + 3:
                continue
            A = np.column_stack([np.ones(w)] + cols(delta[-w:], L[-w:]))
            ce = np.linalg.lstsq(A, eta[-w:], rcond=None)[0]
            cs = np.linalg.lstsq(A, sigma[-w:], rcond=None)[0]
            out[f"{name}/last{w}"] = {"eta": float(ce[0]), "sigma": float(cs[0]),
                                      "eta_coefficients": ce.tolist(),
                                      "rms_eta": float(np.sqrt(np.mean((A @ ce - eta[-w:]) ** 2)))}
    return out


def _median(fits, key):
    return float(np.median([f[key] for f in fits.values()]))


def route_b(p, branch):
    t = time.perf_counter()
    runs = [march_in_delta(p, branch, n) for n in LEVEL_NODES]
    coarse, fine = ({r["k"]: r for r in run["rows"]} for run in runs)     # delta_0 2^(-k/2)
    common = [d for d in fine if d in coarse]
    ok = [abs(fine[d]["eta"] - coarse[d]["eta"]) <= RESOLVED and abs(fine[d]["sigma"] - coarse[d]["sigma"]) <= RESOLVED
          for d in common]
    n_ok = ok.index(False) if False in ok else len(ok)      # resolved prefix (delta decreasing)
    used = common[:n_ok]
    arr = lambda run, key: np.array([run[k][key] for k in used])
    D = arr(fine, "delta")
    fits_f = fit_models(D, arr(fine, "eta"), arr(fine, "sigma"), MODELS)
    fits_c = fit_models(D, arr(coarse, "eta"), arr(coarse, "sigma"), MODELS)
    poly = fit_models(D, arr(fine, "eta"), arr(fine, "sigma"), POLY_MODELS, windows=(6, 8, 12, 16))
    eta_e, sig_e = _median(fits_f, "eta"), _median(fits_f, "sigma")
    quad_e, quad_s = abs(eta_e - _median(fits_c, "eta")), abs(sig_e - _median(fits_c, "sigma"))
    eta_err = max(abs(f["eta"] - eta_e) for f in fits_f.values()) + quad_e
    sig_err = max(abs(f["sigma"] - sig_e) for f in fits_f.values()) + quad_s
    last = fine[used[-1]]
    return {"eta": eta_e, "eta_error": eta_err, "sigma": sig_e, "sigma_error": sig_err,
            "quadrature_change": {"eta": quad_e, "sigma": quad_s},
            "resolved_points": len(used), "delta_range": [float(D[0]), float(D[-1])],
            "closest_resolved": {"delta": last["delta"], "eta": last["eta"], "margin": last["margin"]},
            "margin2_over_delta": [fine[k]["margin"] ** 2 / fine[k]["delta"] for k in used],
            "fits": fits_f, "fits_coarse_nodes": fits_c,
            "polynomial_fits_without_log_term": poly,
            "polynomial_fit_range": {"eta": [min(f["eta"] for f in poly.values()), max(f["eta"] for f in poly.values())],
                                     "sigma": [min(f["sigma"] for f in poly.values()),
                                               max(f["sigma"] for f in poly.values())]},
            "runs": runs, "seconds": time.perf_counter() - t}


# ------------------------------------------------------------------ route (c)
def route_c(p, branches):
    rows = []
    for n in N_DISCRETE:
        t = time.perf_counter()
        b = branches.get(n) or GalerkinRod(p, n).branch()
        dt = time.perf_counter() - t
        disc = [e for e in b.events_of("ellipticity") if e.discrete][0]
        cont = [e for e in b.events_of("ellipticity") if not e.discrete]
        rows.append({"n_modes": n, "eta": disc.eta, "sigma": disc.sigma,
                     "bracket_width": disc.bracket[1] - disc.bracket[0], "seconds": dt,
                     "library_continuum_end": ({"eta": cont[0].eta, "sigma": cont[0].sigma,
                                                "eta_error": cont[0].eta_error,
                                                "sigma_error": cont[0].sigma_error} if cont else None)})
    n = np.array([r["n_modes"] for r in rows], dtype=float)
    out = {"rows": rows}
    for key in ("eta", "sigma"):
        y = np.array([r[key] for r in rows])
        p0 = (y[-1], (y[0] - y[-1]) * n[0] ** 1.8, 1.8)
        popt, pcov = curve_fit(lambda n, a, c, q: a + c * n ** (-q), n, y, p0=p0, maxfev=20000)
        se = np.sqrt(np.diag(pcov))
        out[f"power_fit_{key}"] = {"inf": float(popt[0]), "C": float(popt[1]), "p": float(popt[2]),
                                   "stderr": se.tolist()}
    return out


# ------------------------------------------------------------------ route (d)
def _bound_solve(rod, L, eta, z):
    o = rod.solve(eta, tuple(z))
    d = L.delta(o)
    ok = (o.legendre_margin > 0 and d > 0 and np.max(np.abs(o.extra["residual"])) < 1e-9)
    return ok, o, d


def route_d(p, b_result, c_result):
    """The last smooth orbit (march at BOUND_NODES[0], checked at BOUND_NODES[1]); discrete events."""
    t = time.perf_counter()
    run = b_result["runs"][-1]
    r0 = run["rows"][b_result["resolved_points"] - 1]
    rods = [FirstIntegralRod(p, n_nodes=n) for n in BOUND_NODES]
    Ls = [LevelDistance(r) for r in rods]
    for L in Ls:
        L.z_saddle = np.array(r0["saddle"])
    # the march: eta steps halved on failure, every accepted orbit smooth (delta > 0, margin > 0)
    ok, o, d = _bound_solve(rods[0], Ls[0], r0["eta"], (r0["mu_min"], r0["M"], r0["sigma"]))
    accepted = [(r0["eta"], o, d)] if ok else []
    h, solves = BOUND_H0, 1
    while accepted and h >= BOUND_HMIN:
        eta0, o0, _ = accepted[-1]
        try:
            ok, o, d = _bound_solve(rods[0], Ls[0], eta0 + h, (o0.mu_min, o0.M, o0.sigma))
        except FirstIntegralError:
            ok = False
        solves += 1
        if ok:
            accepted.append((eta0 + h, o, d))
        else:
            h *= 0.5
    # the check on the finer quadrature: the same smooth orbit, delta > 0 on both
    check = None
    for eta, o, d in reversed(accepted):
        try:
            ok2, o2, d2 = _bound_solve(rods[1], Ls[1], eta, (o.mu_min, o.M, o.sigma))
        except FirstIntegralError:
            continue
        dz = max(abs(o.mu_min - o2.mu_min), abs(o.M - o2.M), abs(o.sigma - o2.sigma))
        if ok2 and dz < 1e-8 and abs(d - d2) < 0.5 * d2:
            check = {"eta": eta, "sigma": float(o2.sigma), "delta": float(d2), "delta_coarse": float(d),
                     "margin": float(o2.legendre_margin), "residual": float(np.max(np.abs(o2.extra["residual"]))),
                     "z_change_between_node_counts": dz, "n_nodes": list(BOUND_NODES)}
            break
    rows = c_result["rows"]
    k = int(np.argmin([r["eta"] for r in rows]))
    return {"lower": check, "march_solves": solves, "march_last_eta": accepted[-1][0] if accepted else None,
            "upper": {"eta": rows[k]["eta"], "sigma": rows[k]["sigma"], "n_modes": rows[k]["n_modes"]},
            "seconds": time.perf_counter() - t}


# ------------------------------------------------------------------ comparison
def coverage(lib, routes, lower, upper):
    """Per route: value, bar, difference to the library's, who covers whom, and the bounds' verdict.

    ``route_covers_library``: ``|route - library| <= route bar`` (eta and sigma separately);
    ``library_covers_route``: the same with the library's bar; ``excluded_by_bounds``: the
    route's whole interval ``value +- bar`` in eta lies outside ``[lower, upper]``.
    """
    table = []
    for name, r in routes.items():
        de, ds = r["eta"] - lib["eta"], r["sigma"] - lib["sigma"]
        table.append({
            "route": name, "eta": r["eta"], "eta_error": r["eta_error"], "sigma": r["sigma"],
            "sigma_error": r["sigma_error"], "d_eta": de, "d_sigma": ds,
            "route_covers_library": {"eta": bool(abs(de) <= r["eta_error"]),
                                     "sigma": bool(abs(ds) <= r["sigma_error"])},
            "library_covers_route": {"eta": bool(abs(de) <= lib["eta_error"]),
                                     "sigma": bool(abs(ds) <= lib["sigma_error"])},
            "excluded_by_bounds": bool(r["eta"] + r["eta_error"] < lower or r["eta"] - r["eta_error"] > upper)})
    return table


def case(name, p):
    lib, branches = library(p)
    ref = [r for r in lib["rows"] if r["n_modes"] == 24][0]
    a = route_a(p, branches[24])
    b = route_b(p, branches[24])
    c = route_c(p, branches)
    d = route_d(p, b, c)
    fc = c["power_fit_eta"], c["power_fit_sigma"]
    routes = {"(a) locate_ellipticity_limit (bisection + polynomial m^2 fits)": a,
              "(b) level-distance extrapolation, delta = C - H*": b,
              "(c) discrete events N = 24..192, eta_N = eta_inf + C N^-p": {
                  "eta": fc[0]["inf"], "eta_error": fc[0]["stderr"][0],
                  "sigma": fc[1]["inf"], "sigma_error": fc[1]["stderr"][0]}}
    if name == "canonical":
        routes["older validation value (events_continuum.py at cc1751e)"] = OLD_VALIDATION
    lo, up = d["lower"], d["upper"]
    table = coverage(ref, routes, lo["eta"] if lo else -math.inf, up["eta"])
    bounds = {"eta": [lo["eta"] if lo else None, up["eta"]], "sigma": [up["sigma"], lo["sigma"] if lo else None]}
    inside = lambda v, iv: (iv[0] is None or v >= iv[0]) and (iv[1] is None or v <= iv[1])
    bounds["library_inside"] = {n: bool(inside(r["eta"], bounds["eta"]) and inside(r["sigma"], bounds["sigma"]))
                                for n, r in [(f"N={r['n_modes']}", r) for r in lib["rows"] if "eta" in r]}
    bounds["route_b_inside"] = bool(inside(b["eta"], bounds["eta"]) and inside(b["sigma"], bounds["sigma"]))
    bounds["discrete_events_all_above_route_b"] = all(r["eta"] > b["eta"] for r in c["rows"])
    return {"params": dict(zip(("eps", "alpha", "gamma"), p.as_tuple())), "library": lib,
            "library_reference_n_modes": 24, "route_a": a, "route_b": b, "route_c": c, "route_d": d,
            "bounds": bounds, "coverage": table}


def auto_end():
    """AUTO-07p's end point of the canonical branch (the MX label: 'failed to converge')."""
    data = json.loads((ROOT / "benchmarks" / "results" / "peers.json").read_text())
    row = next(r for r in data["rows"] if r["tool"] == "auto" and r["job"] == "branch")
    return {"eta": row["accuracy"]["end"]["eta"], "sigma": row["accuracy"]["end"]["sigma"],
            "type": row["accuracy"]["end"]["type"], "source": "benchmarks/results/peers.json rows[auto, branch]"}


# ------------------------------------------------------------------ claims and figure
def _verdict(c):
    """The verdict of one case's row, from the coverage table and the bounds."""
    cov = {row["route"][:3]: row for row in c["coverage"]}
    both = lambda f: f["eta"] and f["sigma"]
    good = both(cov["(b)"]["library_covers_route"]) and all(c["bounds"]["library_inside"].values())
    words = [("agrees: the library's bars cover the level extrapolation (b) and its end point lies within "
              "the bounds (d)") if good else "disagrees: the library's bars miss route (b) or the bounds"]
    if cov["(a)"]["excluded_by_bounds"]:
        words.append("(a) is excluded by the lower bound (biased low)")
    c_ok = both(cov["(c)"]["route_covers_library"])
    words.append("(c) covers it" if c_ok else "(c)'s fit bar is too small (the pure power law in N is biased)")
    return "; ".join(words)


def make_claims(res):
    out = []
    for name, c in res["cases"].items():
        lib, b, d = c["library"], c["route_b"], c["route_d"]
        ref = [r for r in lib["rows"] if r["n_modes"] == 24][0]
        cov = {row["route"][:3]: row for row in c["coverage"]}
        ns = ", ".join(f"{r['eta']:.7f}" for r in lib["rows"])
        p = c["params"]
        out.append(claim(
            f"continuum end of the branch at ({p['eps']:g}, {p['alpha']:g}, {p['gamma']:g}): "
            "branch() vs independent routes (issue 10)",
            "AUTO end point sigma = 0.2454471 (MX, peers.json)" if name == "canonical" else "-",
            f"branch(): eta_e = {ref['eta']:.7f} +- {ref['eta_error']:.1e}, sigma_e = {ref['sigma']:.7f} +- "
            f"{ref['sigma_error']:.1e} (N = 16, 24, 40: eta {ns}, "
            f"{'the same within the bars' if lib['same_within_bars'] else 'NOT the same within the bars'}; "
            f"<= {lib['max_seconds']:.1f} s each)",
            f"(b) level extrapolation {b['eta']:.9f} +- {b['eta_error']:.0e}, sigma {b['sigma']:.9f} +- "
            f"{b['sigma_error']:.0e}: library - (b) = {-cov['(b)']['d_eta']:+.1e}, {-cov['(b)']['d_sigma']:+.1e}; "
            f"(a) {cov['(a)']['eta']:.7f}, (c) {cov['(c)']['eta']:.7f}; (d) eta_e in "
            f"[{d['lower']['eta']:.8f}, {d['upper']['eta']:.6f}]",
            _verdict(c), SRC))
    c = res["cases"]["canonical"]
    b, lo = c["route_b"], c["route_d"]["lower"]
    old = OLD_VALIDATION
    pf = b["polynomial_fit_range"]
    out.append(claim(
        "older continuum ellipticity limit (events_continuum.py before issue 10)", "-",
        f"eta_e = {old['eta']:.7f} +- {old['eta_error']:.1e}, sigma_e = {old['sigma']:.7f} +- "
        f"{old['sigma_error']:.1e} is excluded: a smooth resolved orbit exists at eta = {lo['eta']:.8f} "
        f"(delta = {lo['delta']:.1e} > 0, {lo['n_nodes'][0]}/{lo['n_nodes'][1]} nodes agree to "
        f"{lo['z_change_between_node_counts']:.0e})",
        f"{old['eta'] - b['eta']:+.1e} in eta ({abs(old['eta'] - b['eta']) / old['eta_error']:.1f} bars), "
        f"{old['sigma'] - b['sigma']:+.1e} in sigma; the same level data fitted without the delta log delta "
        f"term give eta_e in [{pf['eta'][0]:.7f}, {pf['eta'][1]:.7f}]",
        "disagrees (superseded): polynomial fits of m^2(eta) miss the delta log delta term of the saddle "
        "passage and extrapolate short; their spread shares the bias", SRC))
    au = res["auto_end"]
    out.append(claim(
        "AUTO-07p 'failed to converge' at the end point (sec. 4.1)",
        f"AUTO stops (MX) at eta = {au['eta']:.7f}, sigma = {au['sigma']:.7f} (peers.json)",
        f"continuum limit eta_e = {b['eta']:.8f}, sigma_e = {b['sigma']:.8f} (level extrapolation)",
        f"eta_e - eta_AUTO = {b['eta'] - au['eta']:.1e}, sigma_AUTO - sigma_e = {au['sigma'] - b['sigma']:.1e}",
        "explained: AUTO's last point is a smooth solution just before the loss of ellipticity", SRC))
    return out


def _case_label(name):
    """``eps0.08_alpha0.6_gamma3`` -> mathtext ``(eps, alpha, gamma)``; ``canonical`` as it is."""
    if name == "canonical":
        return r"canonical $(\varepsilon, \alpha, \gamma) = (0.1, 0.2, 5)$"
    import re
    m = re.fullmatch(r"eps([\d.]+)_alpha([\d.]+)_gamma([\d.]+)", name)
    return rf"$(\varepsilon, \alpha, \gamma) = ({m[1]}, {m[2]}, {m[3]})$" if m else name


def plot(res, claims):
    plt, path = figure("continuum_end")
    fig, ax = plt.subplots(2, 2, figsize=(13, 9))
    for k, (name, c) in enumerate(res["cases"].items()):
        b = c["route_b"]
        for run, mk in zip(b["runs"], ("o", ".")):
            D = np.array([r["delta"] for r in run["rows"]])
            E = np.array([r["eta"] for r in run["rows"]])
            ax[0, 0].loglog(D, np.abs(b["eta"] - E), mk, color=f"C{k}", ms=4,
                            label=f"{_case_label(name)}, {run['n_nodes']} nodes")
        best = b["fits"]["d,dL,d2/last10"] if "d,dL,d2/last10" in b["fits"] else next(iter(b["fits"].values()))
        dd = np.geomspace(1e-10, b["delta_range"][0], 200)
        ce = best["eta_coefficients"]
        fit = ce[0] + ce[1] * dd + ce[2] * dd * np.log(dd) + ce[3] * dd * dd
        ax[0, 0].loglog(dd, np.abs(b["eta"] - fit), "-", color=f"C{k}", lw=0.8)
        ax[0, 0].axvline(b["delta_range"][1], color=f"C{k}", lw=0.5, ls=":")
        cr = c["route_c"]
        n = np.array([r["n_modes"] for r in cr["rows"]], dtype=float)
        ax[0, 1].loglog(n, [r["eta"] - b["eta"] for r in cr["rows"]], "o-", color=f"C{k}",
                        label=rf"{_case_label(name)}: $\eta_N - \eta_e^{{(b)}}$")
        f = cr["power_fit_eta"]
        ax[0, 1].loglog(n, f["C"] * n ** -f["p"], ":", color=f"C{k}", label=rf"fit ${f['C']:.3f}\,N^{{-{f['p']:.2f}}}$")
        rows = [(f"branch() N={r['n_modes']}", r["eta"], r["eta_error"]) for r in c["library"]["rows"]]
        rows += [(r["route"].split(" (")[0].split(",")[0][:40], r["eta"], r["eta_error"]) for r in c["coverage"]]
        a = ax[1, k]
        for j, (lab, e, er) in enumerate(rows):
            a.errorbar([(e - b["eta"]) * 1e7], [j], xerr=[er * 1e7], fmt="o", capsize=3)
        lo, up = c["route_d"]["lower"], c["route_d"]["upper"]
        if lo:
            a.axvline((lo["eta"] - b["eta"]) * 1e7, color="g", lw=1, label="lower bound (last smooth orbit)")
        a.axvspan(-b["eta_error"] * 1e7, b["eta_error"] * 1e7, color="gray", alpha=0.3)
        a.set_yticks(range(len(rows)))
        a.set_yticklabels([r[0] for r in rows], fontsize=7)
        a.set_xlabel(r"$(\eta_e - \eta_e^{(b)}) \times 10^7$")
        a.set_title(f"{_case_label(name)}: end point by route (upper bound, $N$ = {up['n_modes']}: "
                    f"+{(up['eta'] - b['eta']) * 1e7:.0f})", fontsize=9)
        a.legend(fontsize=7)
        a.grid(True, alpha=0.3)
    ax[0, 0].set_xlabel(r"level distance $\delta = C - H^*$")
    ax[0, 0].set_ylabel(r"$|\eta_e - \eta(\delta)|$")
    ax[0, 0].set_title(r"route (b): orbits at prescribed $\delta$; line: fit in $\delta$, $\delta\log\delta$, $\delta^2$")
    ax[0, 1].set_xlabel(r"$N$ (Galerkin modes)")
    ax[0, 1].set_title("route (c): discrete ellipticity events converge from above")
    for a in ax[0]:
        a.grid(True, which="both", alpha=0.3)
        a.legend(fontsize=7)
    finish(fig, path, claims)


def main():
    t0 = time.perf_counter()
    res = {"cases": {name: case(name, p) for name, p in CASES.items()}, "auto_end": auto_end(),
           "old_validation": OLD_VALIDATION}
    res["seconds"] = time.perf_counter() - t0
    claims = make_claims(res)
    write("continuum_end", res, claims)
    plot(res, claims)
    for name, c in res["cases"].items():
        print(name)
        for r in c["library"]["rows"]:
            print(f"  branch() N={r['n_modes']}: eta {r['eta']:.9f} +- {r['eta_error']:.1e} sigma {r['sigma']:.9f}"
                  f" +- {r['sigma_error']:.1e} ({r['seconds']:.2f} s)")
        g = c["library"]["gr_branch"]
        print(f"  gr.branch: eta {g.get('eta')} sigma {g.get('sigma')} N={g['n_modes']} ({g['seconds']:.2f} s)")
        for r in c["coverage"]:
            print(f"  {r['route'][:60]:60s} eta {r['eta']:.9f} +- {r['eta_error']:.1e} sigma {r['sigma']:.9f} +- "
                  f"{r['sigma_error']:.1e} covers lib: {r['route_covers_library']} lib covers: "
                  f"{r['library_covers_route']} excluded: {r['excluded_by_bounds']}")
        print("  bounds", c["bounds"])
        print("  lower", c["route_d"]["lower"])
        print("  seconds: a %.1f b %.1f d %.1f" % (c["route_a"]["seconds"], c["route_b"]["seconds"],
                                                  c["route_d"]["seconds"]))
    print(f"{res['seconds']:.1f} s")


if __name__ == "__main__":
    if not plot_only("continuum_end", plot):
        main()
