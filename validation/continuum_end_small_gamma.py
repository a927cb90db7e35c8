"""The continuum end of the small-gamma branch of issue 10: library against independent routes.

Case (eps, alpha, gamma) = (0.02569733323132517, 0.05425634350052422,
0.10605214782806086), truncated surface.  Its orbits pass a uniform state (a
saddle of the level function C(m) of eq. (C) along p = 0, at mu ~ 2.107) at
level gaps of 1e-13..1e-8: the solutions dwell on a plateau, the branch folds
in eta before its end, and the library solves the first integrals there in the
saddle chart (unknown: the log of the level gap; levels in extended precision;
``docs/continuum.md`` section 3).  This script checks what the library reports:

* **the library**: the continuum end of ``GalerkinRod(p, N).branch()`` for
  N = N_LIBRARY and of ``gr.branch(p)``: the same within the bars whatever N
  it starts from?  And the time;
* **(c) the discrete events**: the N-mode problems' own ellipticity events for
  N = N_DISCRETE (Galerkin only: nothing shared with the first-integral route
  but the energy density).  Along the branch they lie beyond the continuum end
  (sigma_N < sigma_e: sigma decreases along this stretch), which makes their
  largest sigma a *lower bound* on sigma_e; they are also fitted by
  ``sigma_N = sigma_inf + C N^-q`` (three-parameter fit; its bar is the fit's
  standard error, and the pre-asymptotic rate makes it a weak check);
* **(e) resolved Galerkin states on the smooth part**: ``gr.equilibria`` at
  tol 1e-9 at amplitudes before the fold against the library's first-integral
  orbits (saddle chart) at the same amplitudes: the chart's orbits are the
  continuum's (difference within the Galerkin bar plus the orbit residual);

Writes ``validation/results/continuum_end_small_gamma.json`` and ``.png``.  Run
from the repository root (about 3 minutes; ``--plot-only`` redraws the figure)::

    python validation/continuum_end_small_gamma.py
"""
from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import time  # noqa: E402

import numpy as np  # noqa: E402
from _claims import claim, figure, finish, plot_only, publish  # noqa: E402
from scipy.optimize import curve_fit  # noqa: E402

import galerkin_rod as gr  # noqa: E402
from galerkin_rod import Params  # noqa: E402
from galerkin_rod.first_integrals import FirstIntegralRod  # noqa: E402
from galerkin_rod.rods import GalerkinRod  # noqa: E402

P = Params(0.02569733323132517, 0.05425634350052422, 0.10605214782806086)
N_LIBRARY = (48, 64, 96, 128)
N_DISCRETE = (64, 96, 128, 192, 256)
#: Amplitudes before the fold in eta (the branch passes eta ~ 0.0908 at sigma ~ 0.538).
ETAS_SMOOTH = (0.05, 0.07, 0.08, 0.0845)
SRC = "validation/results/continuum_end_small_gamma.json"


def _ends(b):
    cont = [e for e in b.events_of("ellipticity") if not e.discrete]
    disc = [e for e in b.events_of("ellipticity") if e.discrete]
    row = {"status": b.status, "n_modes": b.metadata.get("n_modes"), "stop_reason": b.stop_reason}
    if cont:
        c = cont[0]
        row.update(eta=c.eta, sigma=c.sigma, eta_error=c.eta_error, sigma_error=c.sigma_error,
                   last_smooth=b.metadata["continuum_end"]["last_smooth_eta"],
                   solves=b.metadata["continuum_end"]["first_integral_solves"])
    if disc:
        row["discrete_event"] = {"eta": disc[0].eta, "sigma": disc[0].sigma}
    return row


def library():
    rows, branches = [], {}
    for n in sorted(set(N_LIBRARY) | set(N_DISCRETE)):
        t = time.perf_counter()
        b = GalerkinRod(P, n).branch()
        row = dict(_ends(b), n_modes=n, seconds=time.perf_counter() - t)
        branches[n] = b
        rows.append(row)
        print(f"N = {n}: {row.get('eta')} +- {row.get('eta_error')}, sigma {row.get('sigma')}; "
              f"discrete {row.get('discrete_event')} ({row['seconds']:.1f} s)", flush=True)
    t = time.perf_counter()
    front = dict(_ends(gr.branch(P)), seconds=time.perf_counter() - t)
    ok = [r for r in rows if r["n_modes"] in N_LIBRARY and "eta" in r]
    agree = len(ok) == len(N_LIBRARY) and all(
        abs(a["eta"] - b["eta"]) <= a["eta_error"] + b["eta_error"]
        and abs(a["sigma"] - b["sigma"]) <= a["sigma_error"] + b["sigma_error"] for a in ok for b in ok)
    return {"rows": rows, "gr_branch": front, "same_within_bars": agree,
            "eta_spread_over_N": max(r["eta"] for r in ok) - min(r["eta"] for r in ok),
            "sigma_spread_over_N": max(r["sigma"] for r in ok) - min(r["sigma"] for r in ok)}


def route_c(lib):
    rows = [r for r in lib["rows"] if r["n_modes"] in N_DISCRETE and "discrete_event" in r]
    n = np.array([r["n_modes"] for r in rows], float)
    out = {"rows": [{"n_modes": r["n_modes"], **r["discrete_event"]} for r in rows]}
    for key in ("eta", "sigma"):
        y = np.array([r["discrete_event"][key] for r in rows])
        p0 = (y[-1], (y[0] - y[-1]) * n[0], 1.0)
        try:
            popt, pcov = curve_fit(lambda n, a, c, q: a + c * n ** (-q), n, y, p0=p0, maxfev=20000)
            out[f"power_fit_{key}"] = {"inf": float(popt[0]), "C": float(popt[1]), "q": float(popt[2]),
                                       "stderr": np.sqrt(np.diag(pcov)).tolist()}
        except (RuntimeError, ValueError) as exc:
            out[f"power_fit_{key}"] = {"failed": str(exc)}
    return out


def route_e():
    """gr.equilibria (resolved, tol 1e-9) against first-integral orbits at the same amplitudes.

    The orbits are solved on 1024 and 2048 nodes; their bar is the change between the two
    (the quadrature) plus twice the Newton floor (the sigma entry of the step still to go,
    ``J^-1 r``: in the saddle chart the residual floors at 1e-9..1e-8)."""
    eqs = gr.equilibria(P, list(ETAS_SMOOTH), tol=1e-9)
    rods = [FirstIntegralRod(P, n_nodes=n) for n in (1024, 2048)]
    rows = []
    for eta, q in zip(ETAS_SMOOTH, eqs):
        f = GalerkinRod(P, q.n_modes).fields(q.a)
        orbs = [r.solve(eta, r.guess_from_fields(f.mu, f.mu_x, f.theta_x, q.sigma)) for r in rods]
        o = orbs[-1]
        res = float(np.max(np.abs(o.extra["residual"])))
        floor = max(orb.extra["sigma_floor"] for orb in orbs)
        bar = abs(orbs[1].sigma - orbs[0].sigma) + 2 * floor
        diff = o.sigma - q.sigma
        rows.append({"eta": eta, "galerkin_sigma": q.sigma, "galerkin_sigma_error": q.sigma_error,
                     "galerkin_n_modes": q.n_modes, "orbit_sigma": o.sigma, "orbit_bar": bar,
                     "orbit_residual": res, "orbit_newton_floor": floor,
                     "orbit_node_change": abs(orbs[1].sigma - orbs[0].sigma),
                     "saddle_chart": "log_gap" in o.extra, "log_gap": o.extra.get("log_gap"),
                     "difference": diff,
                     "covers": abs(diff) <= q.sigma_error + bar,
                     "galerkin_bar_covers_alone": abs(diff) <= q.sigma_error + abs(orbs[1].sigma - orbs[0].sigma),
                     "understatement": abs(diff) / q.sigma_error if q.sigma_error > 0 else None})
    return {"rows": rows}


def make_claims(res):
    lib, c, e = res["library"], res["route_c"], res["route_e"]
    ref = [r for r in lib["rows"] if r["n_modes"] == 64][0]
    disc = [r["sigma"] for r in c["rows"]]
    lower = max(disc)
    inside = max(disc) < ref["sigma"]
    fit = c["power_fit_sigma"]
    fit_txt = (f"fit sigma_N = {fit['inf']:.5f} + C N^-{fit['q']:.2f} (stderr {fit['stderr'][0]:.0e})"
               if "inf" in fit else "power fit failed")
    e_ok = all(r["covers"] for r in e["rows"])
    n_cov = sum(r["covers"] for r in e["rows"])
    dmax = max(abs(r["difference"]) for r in e["rows"])
    return [claim(
        "continuum end of the small-gamma branch of issue 10 (orbits near a uniform state)", "-",
        f"branch(): eta_e = {ref['eta']:.7f} +- {ref['eta_error']:.1e}, sigma_e = {ref['sigma']:.7f} +- "
        f"{ref['sigma_error']:.1e}; N = {', '.join(map(str, N_LIBRARY))}: "
        f"{'the same within the bars' if lib['same_within_bars'] else 'NOT the same within the bars'} "
        f"(spread {lib['eta_spread_over_N']:.0e} in eta); gr.branch: {lib['gr_branch'].get('status')}",
        f"discrete events N = {N_DISCRETE[0]}..{N_DISCRETE[-1]}: sigma_N up to {lower:.6f} "
        f"({'below' if inside else 'NOT below'} sigma_e, as a lower bound must be); {fit_txt}; "
        f"resolved gr.equilibria vs the chart's orbits before the fold: max |diff| {dmax:.0e}, "
        f"{n_cov}/{len(e['rows'])} within the two bars",
        ("agrees" if e_ok else f"end point agrees (bars {ref['eta_error']:.0e}); qualified: the orbits' "
         f"Newton-floor bars under-state their {dmax:.0e} bias near the plateau")
        if lib["same_within_bars"] and inside else "qualified: see json", SRC)]


def plot(res, claims):
    plt, path = figure("continuum_end_small_gamma")
    fig, ax = plt.subplots(1, 2, figsize=(12, 4.5), layout="constrained")
    lib, c = res["library"], res["route_c"]
    ref = [r for r in lib["rows"] if r["n_modes"] == 64][0]
    n = np.array([r["n_modes"] for r in c["rows"]], float)
    s = np.array([r["sigma"] for r in c["rows"]])
    ax[0].loglog(n, ref["sigma"] - s, "o-", label=r"$\sigma_e - \sigma_N$ (discrete events)")
    fit = c["power_fit_sigma"]
    if "inf" in fit:
        nn = np.geomspace(n[0], n[-1], 100)
        ax[0].loglog(nn, ref["sigma"] - (fit["inf"] + fit["C"] * nn ** -fit["q"]), ":",
                     label=rf"fit $\sigma_N = \sigma_\infty + C N^{{-q}}$: $\sigma_\infty = {fit['inf']:.5f}$, "
                           rf"$q = {fit['q']:.2f}$")
    ax[0].set_xlabel(r"$N$ (Galerkin modes)")
    ax[0].set_ylabel(r"$\sigma_e - \sigma_N$")
    ax[0].set_title(r"route (c): discrete events approach the continuum end from beyond")
    ax[0].grid(True, which="both", alpha=0.3)
    ax[0].legend(fontsize=8)
    rows = [r for r in lib["rows"] if "eta" in r]
    for j, r in enumerate(rows):
        ax[1].errorbar([(r["eta"] - ref["eta"]) * 1e7], [j], xerr=[r["eta_error"] * 1e7], fmt="o", capsize=3)
    ax[1].set_yticks(range(len(rows)))
    ax[1].set_yticklabels([f"branch() from N = {r['n_modes']}" for r in rows], fontsize=8)
    ax[1].set_xlabel(r"$(\eta_e - \eta_e^{N=64}) \times 10^7$")
    ax[1].set_title(r"library: the same end whatever $N$ it starts from")
    ax[1].grid(True, alpha=0.3)
    fig.suptitle(r"small-gamma case $(\varepsilon, \alpha, \gamma) = (0.0257, 0.0543, 0.106)$: "
                 r"continuum end of the branch")
    finish(fig, path, claims)


def main():
    t0 = time.perf_counter()
    lib = library()
    res = {"params": list(P.as_tuple()), "library": lib}
    res["route_c"] = route_c(lib)
    res["route_e"] = route_e()
    publish("continuum_end_small_gamma", res, t0, make_claims, plot)


if __name__ == "__main__":
    if not plot_only("continuum_end_small_gamma", plot):
        main()
