"""Truncated (eq. (wtot)) versus exact surface energy: the two bifurcated branches (issue 4).

Canonical parameters (eps, alpha, gamma) = (0.1, 0.2, 5).  Both models share
sigma_c, u_c and the second/third straight-state derivatives; the exact one
keeps the fourth-order surface terms dropped by the O(eps^3) truncation, which
flip beta2 from -3.42 (subcritical) to +41.69 (supercritical; docs/galerkin.md).

The script computes

1. both branches with ``GalerkinRod(p, N, surface=...).branch`` (N = 32; the
   truncated one up to its ellipticity event, the exact one until the
   continuation fails), their events and stability (``n_negative``);
2. ``|sigma_exact(eta) - sigma_trunc(eta)|`` from ``equilibrium(eta)`` and the
   amplitudes where it reaches 1e-6 and 1e-3 (Brent on log eta), compared
   with the pitchfork estimate ``|beta2_e - beta2_t| eta^2 / 2``;
3. the exact model's crease and ellipticity events for N = 16..64 and, as an
   independent check of the exact-surface Galerkin branch, sigma(eta) of
   ``FirstIntegralRod(p, "exact")`` at small amplitudes.

Writes ``validation/results/surfaces_compare.json`` and ``.png``.  Run from
the repository root (about 1 minute)::

    python validation/surfaces_compare.py
"""
from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import time  # noqa: E402

import numpy as np  # noqa: E402
from _claims import claim, figure, finish, plot_only, write  # noqa: E402
from scipy.optimize import brentq  # noqa: E402

from galerkin_rod import CANONICAL  # noqa: E402
from galerkin_rod.first_integrals import FirstIntegralError, FirstIntegralRod  # noqa: E402
from galerkin_rod.rods import GalerkinRod  # noqa: E402

P = CANONICAL
N = 32
N_EXACT_EVENTS = [16, 24, 32, 48, 64]
ETA_FI = [0.01, 0.02, 0.03, 0.035]
ETA_GRID = np.geomspace(1e-4, 0.04, 25)
LEVELS = (1e-6, 1e-3)


def branch(surface, stop_at, n=N, eta_max=0.2, max_steps=150):
    rod = GalerkinRod(P, n, surface=surface)
    b = rod.branch(eta_max=eta_max, stop_at=stop_at, max_steps=max_steps)
    upto = len(b)
    # the N-mode problem's ellipticity event; a branch ended at the continuum end (truncated
    # surface) is cut there already, so all its points count
    ell = [e for e in b.events_of("ellipticity") if e.discrete]
    if ell and not [e for e in b.events_of("ellipticity") if not e.discrete]:
        upto = ell[0].index + 1
    return {"n_modes": n, "surface": surface, "sigma_c": rod.sigma_c(), "beta2": rod.pitchfork().beta2,
            "status": b.status, "stop_reason": b.stop_reason,
            "events": [{"kind": e.kind, "eta": e.eta, "sigma": e.sigma, "converged": e.converged,
                        "discrete": e.discrete, "message": e.message} for e in b.events],
            "n_negative_before_ellipticity": sorted(set(int(k) for k in b.n_negative[1:upto])),
            "eta": b.eta.tolist(), "sigma": b.sigma.tolist(), "n_negative": b.n_negative.tolist()}


def difference():
    rods = {s: GalerkinRod(P, N, surface=s) for s in ("truncated", "exact")}

    def d(eta):
        return abs(rods["exact"].equilibrium(eta).sigma - rods["truncated"].equilibrium(eta).sigma)

    grid = [{"eta": float(e), "sigma_difference": d(e)} for e in ETA_GRID]
    b2 = {s: r.pitchfork().beta2 for s, r in rods.items()}
    coef = 0.5 * abs(b2["exact"] - b2["truncated"])
    levels = {}
    for lev in LEVELS:
        guess = np.sqrt(lev / coef)
        lo, hi = 0.5 * guess, 2.0 * guess
        eta = brentq(lambda t: np.log(d(np.exp(t)) / lev), np.log(lo), np.log(hi), xtol=1e-6)
        levels[f"{lev:g}"] = {"eta": float(np.exp(eta)), "pitchfork_estimate": float(guess)}
    return {"grid": grid, "beta2": b2, "pitchfork_coefficient": coef, "levels": levels}


def exact_events():
    rows = []
    for n in N_EXACT_EVENTS:
        b = GalerkinRod(P, n, surface="exact").branch(eta_max=0.2, stop_at=(), max_steps=150)
        row = {"n_modes": n, "status": b.status, "stop_reason": b.stop_reason,
               "last_eta": float(b.eta[-1]), "last_sigma": float(b.sigma[-1])}
        for kind in ("crease", "ellipticity"):
            ev = [e for e in b.events_of(kind) if e.discrete]
            row[kind] = ({"eta": ev[0].eta, "sigma": ev[0].sigma, "converged": ev[0].converged}
                         if ev else None)
        rows.append(row)
    ends = [(r["last_eta"], r["last_sigma"]) for r in rows]
    summary = {"last_eta_range": [min(e for e, _ in ends), max(e for e, _ in ends)],
               "last_sigma_range": [min(s for _, s in ends), max(s for _, s in ends)],
               "n_modes_with_crease_event": [r["n_modes"] for r in rows if r["crease"]],
               "all_failed": all(r["status"] != "completed" for r in rows)}
    return {"rows": rows, "summary": summary}


def exact_first_integrals():
    rod = FirstIntegralRod(P, "exact", n_nodes=256)
    gal = GalerkinRod(P, N, surface="exact")
    g = rod.guess_small_amplitude(ETA_FI[0], beta2=gal.pitchfork().beta2)
    out = []
    for eta in ETA_FI:
        try:
            o = rod.solve(eta, g)
        except FirstIntegralError as exc:
            out.append({"eta": eta, "converged": False, "reason": str(exc)})
            break
        g = (o.mu_min, o.M, o.sigma)
        s = gal.equilibrium(eta).sigma
        out.append({"eta": eta, "converged": True, "sigma_first_integrals": float(o.sigma),
                    "sigma_galerkin": s, "difference": abs(s - float(o.sigma)),
                    "crease_margin": float(o.crease_margin), "legendre_margin": float(o.legendre_margin)})
    return out


def make_claims(res):
    tr, ex = res["branches"]["truncated"], res["branches"]["exact"]
    lv = res["difference"]["levels"]
    cr = next((e for e in ex["events"] if e["kind"] == "crease"), None)
    es = res["exact_events"]["summary"]
    src = "validation/results/surfaces_compare.json"
    return [
        claim("the bifurcation is subcritical (sec. 4.1), with unstable bifurcated branches", "subcritical",
              f"truncated surface: beta2 = {tr['beta2']:.4f}, n_negative = {tr['n_negative_before_ellipticity']}; "
              f"exact surface: beta2 = {ex['beta2']:.4f}, n_negative = {ex['n_negative_before_ellipticity']}",
              f"sigma(eta) of the two models differ by 1e-6 at eta = {lv['1e-06']['eta']:.2e}, "
              f"by 1e-3 at eta = {lv['0.001']['eta']:.4f}",
              "qualified: holds for eq. (wtot) only; the exact surface energy gives a stable supercritical branch",
              src),
        claim("end of the exact-surface branch", "-",
              (f"crease at eta = {cr['eta']:.6f}, sigma = {cr['sigma']:.6f} (N = {ex['n_modes']}), "
               f"ellipticity lost just after; continuation fails at eta in "
               f"[{es['last_eta_range'][0]:.5f}, {es['last_eta_range'][1]:.5f}] for N = "
               f"{N_EXACT_EVENTS[0]}..{N_EXACT_EVENTS[-1]}") if cr else "no crease event",
              "-", "explained: the exact surface energy is not smooth at a creased face; the branch "
              "ends there (not converged in N)", src),
    ]


def plot(res, claims):
    plt, path = figure("surfaces_compare")
    fig, ax = plt.subplots(1, 2, figsize=(13, 5.2))
    for name, b in res["branches"].items():
        eta, sig = np.array(b["eta"]), np.array(b["sigma"])
        col = "C0" if name == "exact" else "C3"
        for sgn in (1, -1):
            ax[0].plot(sig, sgn * eta, "-", color=col,
                       label=rf"{name} surface ($\beta_2 = {b['beta2']:.2f}$)" if sgn == 1 else None)
        for e in b["events"]:
            if e["kind"] in ("crease", "ellipticity"):
                ax[0].plot([e["sigma"]] * 2, [e["eta"], -e["eta"]], "o" if e["kind"] == "crease" else "x",
                           color="k", ms=5)
    ax[0].plot([], [], "ko", ms=5, label="crease event")
    ax[0].plot([], [], "kx", ms=5, label="ellipticity event")
    ax[0].set_xlabel(r"$\sigma$")
    ax[0].set_ylabel(r"$\eta$")
    ax[0].set_title(f"bifurcated branches, N = {N}\n(exact surface: stable; truncated: unstable)")
    g = res["difference"]["grid"]
    e = np.array([r["eta"] for r in g])
    ax[1].loglog(e, [r["sigma_difference"] for r in g], "o-", label=r"$|\sigma_{exact} - \sigma_{trunc}|$")
    ax[1].loglog(e, res["difference"]["pitchfork_coefficient"] * e ** 2, "k:",
                 label=r"$|\beta_{2,e} - \beta_{2,t}|\,\eta^2 / 2$")
    for k, lev in enumerate(LEVELS):
        ax[1].axhline(lev, color="gray", lw=0.5, label="levels tabulated in the JSON" if k == 0 else None)
    ax[1].set_xlabel(r"$\eta$")
    ax[1].set_title("how far the truncation holds")
    for a in ax:
        a.grid(True, which="both", alpha=0.3)
        a.legend(fontsize=8)
    finish(fig, path, claims)


def main():
    t0 = time.perf_counter()
    res = {"params": dict(zip(("eps", "alpha", "gamma"), P.as_tuple())),
           "branches": {"truncated": branch("truncated", ("ellipticity",)), "exact": branch("exact", ())},
           "difference": difference(), "exact_events": exact_events(),
           "exact_first_integrals": exact_first_integrals()}
    res["seconds"] = time.perf_counter() - t0
    claims = make_claims(res)
    write("surfaces_compare", res, claims)
    plot(res, claims)
    for name, b in res["branches"].items():
        print(name, b["beta2"], b["status"], b["stop_reason"][:80], b["n_negative_before_ellipticity"])
        for e in b["events"]:
            print("   ", e["kind"], e["eta"], e["sigma"], e["converged"])
    print(res["difference"]["levels"])
    for r in res["exact_events"]["rows"]:
        print(r)
    print(res["exact_events"]["summary"])
    for r in res["exact_first_integrals"]:
        print(r)
    print(f"{res['seconds']:.1f} s")


if __name__ == "__main__":
    if not plot_only("surfaces_compare", plot):
        main()
