"""Crease and ellipticity events: continuum locations and their Galerkin approximations (issue 4).

Canonical parameters (eps, alpha, gamma) = (0.1, 0.2, 5), truncated surface.

Continuum (n_modes -> infinity), from the first-integral route only:

* crease (a face fibre reaches zero length): ``locate_crease`` (Brent on the
  crease margin of exact orbits, two node counts);
* ellipticity limit (the Legendre matrix of w in (mu', theta') becomes
  singular on the orbit; smooth orbits exist below it and not above):
  (a) this script's own procedure on ``FirstIntegralRod.solve``: walk up in
  eta with step halving to the last solvable amplitude (to 1e-8), then solve
  on a uniform grid of the last 6e-5 and extrapolate the squared Legendre
  margin ``m^2``, which vanishes linearly at the limit (``m ~ sqrt(eta_e - eta)``),
  by polynomial fits of degree 1-3; the estimate is the quadratic fit at
  1024 nodes and its error the spread over fits and node counts (512, 1024);
  (b) the library's ``locate_ellipticity_limit`` for two brackets, reported
  for comparison (its result depends on the bracket; see docs/branch.md).
  Both fit polynomials in eta and miss the ``delta log delta`` term of the
  saddle passage: extrapolating from 1e-5 below the limit they were biased
  low by about 9e-7 in eta (``validation/continuum_end.py``, which settles
  the limit).  With the faster first-integral Newton of issue 10, (a)'s
  "last solvable" test no longer stops at the limit: at 512-1024 nodes it
  converges to under-resolved orbits slightly past it (margin near or below
  zero), so (a) is no longer an existence test either.  Since issue 10
  the reference of this script is the library's continuum end point,
  ``GalerkinRod(P, 24).branch()``'s ``ellipticity`` event with
  ``discrete=False`` (checked in ``continuum_end.py``); (a) and (b) are kept
  as a record of the older values.

Discrete (Galerkin, N = 12..256): the ``crease`` and ``ellipticity`` events of
``GalerkinRod(p, N).branch()``, each located to ``event_tol = 1e-10`` in eta
on the discrete problem (bracket widths are reported).  Their errors against
the continuum values: spectral for the crease, algebraic for ellipticity; the
fit ``eta_N = eta_inf + C N^-p`` gives the rate and an independent
extrapolated ``eta_inf``.

Writes ``validation/results/events_continuum.json`` and ``.png``.  Run from
the repository root (about 2 minutes)::

    python validation/events_continuum.py
"""
from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import time  # noqa: E402

import numpy as np  # noqa: E402
from _claims import claim, figure, finish, plot_only, write  # noqa: E402
from scipy.optimize import curve_fit  # noqa: E402

from galerkin_rod import CANONICAL  # noqa: E402
from galerkin_rod.first_integrals import (FirstIntegralError, FirstIntegralRod,  # noqa: E402
                                          locate_crease, locate_ellipticity_limit)
from galerkin_rod.rods import GalerkinRod  # noqa: E402

P = CANONICAL
N_LIST = [12, 16, 20, 24, 32, 40, 48, 64, 96, 128, 192]
N_MARGIN_PLOT = [16, 32, 64, 128]
FI_NODES = (512, 1024)
WINDOW, N_GRID = 6e-5, 13          # uniform grid of the last WINDOW in eta
LIBRARY_BRACKETS = [(0.11, 0.12), (0.116, 0.117)]


# ------------------------------------------------------------------ continuum
def _try(rod, eta, guess):
    try:
        return rod.solve(eta, guess)
    except FirstIntegralError:
        return None


def last_solvable(rod, eta0=0.02, h0=0.01, tol=1e-8):
    """Walk up from eta0 (step h0, halved on failure) to the last solvable eta, to tol.

    Returns ``(eta, orbit, final step, number of solves, [(eta, orbit), ...])``.
    """
    orb = rod.solve(eta0, rod.guess_small_amplitude(eta0))
    eta, h, solves, path = eta0, h0, 1, [(eta0, orb)]
    while h > tol:
        nxt = _try(rod, eta + h, (orb.mu_min, orb.M, orb.sigma))
        solves += 1
        if nxt is None:
            h *= 0.5
        else:
            eta, orb = eta + h, nxt
            path.append((eta, orb))
    return eta, orb, h, solves, path


def _root_of_fit(e, m2, deg, c):
    r = np.roots(np.polyfit(e - c, m2, deg))
    r = r[np.isreal(r)].real
    return c + float(r[np.argmin(np.abs(r))])


def ellipticity_by_extrapolation(n_nodes):
    rod = FirstIntegralRod(P, n_nodes=n_nodes)
    eta_f, orb, h, solves, path = last_solvable(rod)
    grid = np.linspace(eta_f - WINDOW, eta_f, N_GRID)
    # march up the grid from the last walked orbit below it
    g = [o for e, o in path if e < grid[0]][-1]
    pts = []
    for eta in grid[:-1]:
        g = _try(rod, float(eta), (g.mu_min, g.M, g.sigma))
        if g is None:           # Newton from the previous grid point fails this close
            break
        pts.append((eta, g.legendre_margin ** 2, g.sigma))
    pts.append((eta_f, orb.legendre_margin ** 2, orb.sigma))
    e, m2, s = np.array(pts).T
    c = e[-1]
    fits = {"deg1_last4": _root_of_fit(e[-4:], m2[-4:], 1, c),
            "deg2": _root_of_fit(e, m2, 2, c), "deg3": _root_of_fit(e, m2, 3, c)}
    est = fits["deg2"]
    sig = {d: float(np.polyval(np.polyfit(e - c, s, d), est - c)) for d in (2, 3)}
    return {"n_nodes": n_nodes, "last_solvable_eta": eta_f, "bisection_width": 2 * h,
            "margin_at_last_solvable": float(orb.legendre_margin), "solves": solves,
            "grid_eta": e.tolist(), "grid_margin2": m2.tolist(), "grid_sigma": s.tolist(),
            "slope_of_margin2": float(np.polyfit(e - c, m2, 1)[0]),
            "eta_fits": fits, "eta": est, "sigma": sig[2], "sigma_deg3": sig[3],
            "fit_spread": max(abs(v - est) for v in fits.values())}


def library_continuum_end():
    """The library's continuum end point (issue 10): the non-discrete ellipticity event of branch()."""
    t = time.perf_counter()
    b = GalerkinRod(P, 24).branch()
    e = [e for e in b.events_of("ellipticity") if not e.discrete][0]
    return {"eta": e.eta, "eta_error": e.eta_error, "sigma": e.sigma, "sigma_error": e.sigma_error,
            "seconds": time.perf_counter() - t, "method": b.metadata["continuum_end"]["method"],
            "checked_in": "validation/results/continuum_end.json"}


def continuum_ellipticity():
    """The older procedure (polynomial fits of m^2 in eta): biased low, kept as a record."""
    runs = [ellipticity_by_extrapolation(n) for n in FI_NODES]
    lo, hi = runs
    eta_err = hi["fit_spread"] + abs(hi["eta"] - lo["eta"]) + hi["bisection_width"]
    slope = float(np.polyfit(hi["grid_eta"][-4:], hi["grid_sigma"][-4:], 1)[0])
    sig_err = abs(hi["sigma"] - hi["sigma_deg3"]) + abs(hi["sigma"] - lo["sigma"]) + abs(slope) * eta_err
    return {"eta": hi["eta"], "eta_error": eta_err, "sigma": hi["sigma"], "sigma_error": sig_err,
            "dsigma_deta_at_limit": slope, "runs": runs}


def library_ellipticity():
    out = []
    for lo, hi in LIBRARY_BRACKETS:
        t = time.perf_counter()
        guess = None
        if lo > 0.11:     # the locator's own walk from 0.03 fails this close to the limit
            rod = FirstIntegralRod(P, n_nodes=512)
            o = rod.walk([0.03, 0.06, 0.09, 0.11, 0.113, 0.115, lo])[-1]
            guess = (o.mu_min, o.M, o.sigma)
        ev = locate_ellipticity_limit(P, lo, hi, guess=guess)
        out.append({"bracket": [lo, hi], "guess_from_walk": guess is not None, "eta": float(ev.eta),
                    "sigma": float(ev.sigma), "error": float(ev.error), "message": ev.message,
                    "seconds": time.perf_counter() - t})
    return out


# ------------------------------------------------------------------ discrete
def discrete_events():
    rows, margins = [], {}
    for n in N_LIST:
        t = time.perf_counter()
        b = GalerkinRod(P, n).branch()
        row = {"n_modes": n, "status": b.status, "stop_reason": b.stop_reason}
        for kind in ("crease", "ellipticity"):
            # the N-mode problem's own events (the continuum end is an event with discrete=False)
            ev = [e for e in b.events_of(kind) if e.discrete]
            if ev:
                e = ev[0]
                row[kind] = {"eta": e.eta, "sigma": e.sigma, "converged": e.converged,
                             "bracket_width": e.bracket[1] - e.bracket[0]}
        row["seconds"] = time.perf_counter() - t
        rows.append(row)
        if n in N_MARGIN_PLOT:
            margins[n] = {"eta": b.eta.tolist(), "margin": b.event_values["ellipticity"].tolist()}
    return rows, margins


def power_fit(n, y):
    """``y = y_inf + C n^-p``: returns (y_inf, C, p) and their standard errors."""
    p0 = (y[-1], (y[0] - y[-1]) * n[0] ** 1.5, 1.5)
    popt, pcov = curve_fit(lambda n, a, c, q: a + c * n ** (-q), n, y, p0=p0, maxfev=20000)
    return popt.tolist(), np.sqrt(np.diag(pcov)).tolist()


def convergence(rows, crease, ell):
    n = np.array([r["n_modes"] for r in rows], dtype=float)
    ce = np.array([r["crease"]["eta"] for r in rows])
    cs = np.array([r["crease"]["sigma"] for r in rows])
    ee = np.array([r["ellipticity"]["eta"] for r in rows])
    es = np.array([r["ellipticity"]["sigma"] for r in rows])
    err_ce, err_ee = np.abs(ce - crease["eta"]), ee - ell["eta"]
    big = err_ce > 1e-12
    crease_rate = (float(-np.polyfit(n[big], np.log(err_ce[big]), 1)[0]) if big.sum() >= 2 else None)
    local = np.log(err_ee[:-1] / err_ee[1:]) / np.log(n[1:] / n[:-1])
    fit_e, se_e = power_fit(n[3:], ee[3:])           # N >= 24
    fit_s, se_s = power_fit(n[3:], es[3:])
    return {"crease_eta_error": err_ce.tolist(), "crease_sigma_error": np.abs(cs - crease["sigma"]).tolist(),
            "crease_exponential_rate_per_mode": crease_rate,
            "ellipticity_eta_error": err_ee.tolist(), "ellipticity_sigma_error": (es - ell["sigma"]).tolist(),
            "ellipticity_local_orders": local.tolist(),
            "ellipticity_order_loglog_fit": float(-np.polyfit(np.log(n[3:]), np.log(err_ee[3:]), 1)[0]),
            "power_fit_eta_N>=24": {"eta_inf": fit_e[0], "C": fit_e[1], "p": fit_e[2], "stderr": se_e},
            "power_fit_sigma_N>=24": {"sigma_inf": fit_s[0], "C": fit_s[1], "p": fit_s[2], "stderr": se_s},
            "n_modes_for_1e-6_in_eta_by_fit": float((fit_e[1] / 1e-6) ** (1.0 / fit_e[2]))}


def plot(res, claims):
    from matplotlib.ticker import NullFormatter, ScalarFormatter
    plt, path = figure("events_continuum")
    fig, ax = plt.subplots(1, 3, figsize=(17, 4.8))
    n = np.array([r["n_modes"] for r in res["discrete"]], dtype=float)
    cv = res["convergence"]
    ax[0].loglog(n, np.abs(cv["ellipticity_eta_error"]), "o-", label=r"ellipticity: $\eta_N - \eta_e$")
    ax[0].loglog(n, np.abs(cv["ellipticity_sigma_error"]), "s-", label=r"ellipticity: $|\sigma_N - \sigma_e|$")
    f = cv["power_fit_eta_N>=24"]
    ax[0].loglog(n, f["C"] * n ** (-f["p"]), "k:", label=rf"fit $C\,N^{{-{f['p']:.2f}}}$")
    ax[0].loglog(n, np.maximum(cv["crease_eta_error"], 1e-16), "^-",
                 label=r"crease: $|\eta_N - \eta_{crease}|$")
    ax[0].set_xlabel("N (Galerkin modes)")
    ax[0].set_xticks([16, 32, 64, 128])
    ax[0].xaxis.set_major_formatter(ScalarFormatter())
    ax[0].xaxis.set_minor_formatter(NullFormatter())
    ax[0].set_title("discrete events vs continuum (first integrals)")
    e_lib = res["continuum"]["library_end"]["eta"]
    runs = res["continuum"]["ellipticity"]["runs"]
    for r in runs:
        ax[1].plot((e_lib - np.array(r["grid_eta"])) * 1e6, r["grid_margin2"], "o", ms=3,
                   label=f"first integrals, {r['n_nodes']} nodes")
    e = res["continuum"]["ellipticity"]["eta"]
    r = runs[-1]
    c = r["grid_eta"][-1]
    t = np.linspace(r["grid_eta"][0], e, 50)
    ax[1].plot((e_lib - t) * 1e6, np.polyval(np.polyfit(np.array(r["grid_eta"]) - c, r["grid_margin2"], 2), t - c),
               "k:", lw=0.8, label="quadratic fit (1024 nodes)")
    ax[1].axvline((e_lib - e) * 1e6, color="gray", lw=1.2, ls="--", label=rf"older polynomial fit $\eta = {e:.7f}$")
    ax[1].axvline(0, color="k", lw=0.8, label=rf"$\eta_e = {e_lib:.7f}$ (branch())")
    ax[1].axhline(0, color="gray", lw=0.5)
    ax[1].set_xlabel(r"$(\eta_e - \eta) \times 10^{6}$")
    ax[1].set_ylabel(r"$m^2$ (squared Legendre margin)")
    ax[1].set_title(r"$m^2$ vanishes at the continuum limit (with a $\delta \log \delta$ bend)")
    for k, m in res["margins"].items():
        ax[2].plot(m["eta"], m["margin"], ".-", label=f"Galerkin N = {k}")
    ax[2].axvline(e_lib, color="k", lw=0.8, label=r"continuum $\eta_e$")
    ax[2].axhline(0, color="gray", lw=0.5)
    ax[2].set_xlabel(r"$\eta$")
    ax[2].set_ylabel("Legendre margin")
    ax[2].set_xlim(0.10, 0.12)
    ax[2].set_title("N-mode Legendre margin along branch()\n(cut at the continuum end)")
    for a in ax:
        a.grid(True, which="both", alpha=0.3)
        a.legend(fontsize=7)
    finish(fig, path, claims)


def make_claims(res):
    ell, cr = res["continuum"]["library_end"], res["continuum"]["crease"]
    old = res["continuum"]["ellipticity"]
    last = max(old["runs"], key=lambda r: r["last_solvable_eta"])
    spurious = (f": its 'last solvable' orbit at eta = {last['last_solvable_eta']:.7f} ({last['n_nodes']} "
                f"nodes, margin {last['margin_at_last_solvable']:.1e}) lies past the limit, an under-resolved "
                "orbit" if last["last_solvable_eta"] > ell["eta"] else "")
    cv, src = res["convergence"], "validation/results/events_continuum.json"
    f = cv["power_fit_eta_N>=24"]
    return [
        claim("AUTO-07p 'failed to converge' at the end points of the branch (sec. 4.1)",
              "end point sigma = 0.2454470 (AUTO, as reported in issue 4)",
              f"continuum ellipticity limit eta_e = {ell['eta']:.7f} +- {ell['eta_error']:.0e}, "
              f"sigma_e = {ell['sigma']:.7f} +- {ell['sigma_error']:.0e} (branch(), first integrals; "
              f"the older polynomial fit gives {old['eta']:.7f}, superseded{spurious})",
              f"{0.2454470 - ell['sigma']:+.1e}",
              "explained: the Legendre matrix of w in (mu', theta') becomes singular there", src),
        claim("Galerkin ellipticity event converges to the continuum limit", "-",
              f"eta_N - eta_e = {f['C']:.3f} N^-{f['p']:.2f} (N = 24..{res['discrete'][-1]['n_modes']}); "
              f"crease event spectral (eta_crease = {cr['eta']:.10f})",
              f"extrapolated eta_inf - eta_e = {f['eta_inf'] - ell['eta']:+.1e}",
              "explained: the limiting profile is not smooth (algebraic rate)", src),
    ]


def main():
    t0 = time.perf_counter()
    c = locate_crease(P, 0.04, 0.06)
    crease = {"eta": c.eta, "sigma": float(c.sigma), "eta_error": c.error, "message": c.message}
    ell = continuum_ellipticity()
    end = library_continuum_end()
    rows, margins = discrete_events()
    res = {"params": dict(zip(("eps", "alpha", "gamma"), P.as_tuple())),
           "continuum": {"crease": crease, "ellipticity": ell, "library_end": end,
                         "library_locate_ellipticity_limit": library_ellipticity()},
           "discrete": rows, "margins": {str(k): v for k, v in margins.items()},
           "convergence": convergence(rows, crease, end)}
    res["seconds"] = time.perf_counter() - t0
    claims = make_claims(res)
    write("events_continuum", res, claims)
    plot(res, claims)
    print("crease", crease)
    print("ellipticity", {k: v for k, v in ell.items() if k != "runs"})
    for r in ell["runs"]:
        print("  ", r["n_nodes"], r["last_solvable_eta"], r["margin_at_last_solvable"], r["eta_fits"], r["sigma"])
    for r in res["continuum"]["library_locate_ellipticity_limit"]:
        print("library", r["bracket"], r["eta"], r["sigma"], r["error"])
    for r in rows:
        print(r["n_modes"], r["ellipticity"]["eta"], r["ellipticity"]["sigma"], r["crease"]["eta"])
    cv = res["convergence"]
    print({k: v for k, v in cv.items() if not isinstance(v, list)})
    print(f"{res['seconds']:.1f} s")


if __name__ == "__main__":
    if not plot_only("events_continuum", plot):
        main()
