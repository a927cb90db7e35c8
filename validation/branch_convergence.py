"""Convergence of the bifurcated branch with n_modes, and its stability (issue 4).

For two parameter sets,

* ``canonical`` (eps, alpha, gamma) = (0.1, 0.2, 5): sigma_c = 0.2707,
  beta2 = -3.42, continuum ellipticity limit eta_e ~ 0.11659;
* ``second`` (0.05, 0.6, 10): sigma_c = 0.1122, beta2 = -0.69, a flatter
  branch that creases early (eta ~ 0.030) and loses ellipticity late
  (eta_e ~ 0.1695),

this script computes

1. ``sigma(eta)`` of ``GalerkinRod(p, N).equilibrium(eta)`` for N = 4..64 at
   fixed amplitudes, against the independent first-integral route
   (``FirstIntegralRod(p, n_nodes=1024).walk``; its own error is estimated
   by ``n_nodes = 2048``) and against the largest N; the fields
   ``xi = mu - mu0`` and ``theta`` against the first-integral profile; the
   smallest N giving 1e-9 in sigma (for that N and every larger one tested);
   an exponential rate ``c`` from ``err ~ C exp(-c N)``;
2. stability: ``Branch.n_negative`` along ``GalerkinRod(p, N).branch()`` (up
   to the ellipticity event) for N = 12..64, and the lowest eigenvalues of
   the second variation in the L2 metric (``H v = lambda G v``, G the Gram
   matrix; basis independent, so they converge with N) at the same amplitudes.

``validation/convergence_modes.py`` already measured the canonical sigma(eta)
against a Galerkin N = 128 reference; this script adds the independent
reference, the fields, the second parameter set and stability, and reuses
its conclusion that convergence is spectral far from eta_e and slows near it.

Writes ``validation/results/branch_convergence.json`` and ``.png``.  Run from
the repository root (about 40 s)::

    python validation/branch_convergence.py
"""
from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import time  # noqa: E402

import numpy as np  # noqa: E402
import scipy.linalg  # noqa: E402
from _claims import claim, figure, finish, plot_only, write  # noqa: E402

from galerkin_rod import Params  # noqa: E402
from galerkin_rod.equilibrium import EquilibriumError  # noqa: E402
from galerkin_rod.first_integrals import FirstIntegralRod  # noqa: E402
from galerkin_rod.galerkin import DEFAULT_N_MODES  # noqa: E402
from galerkin_rod.rods import GalerkinRod  # noqa: E402

CASES = {"canonical": Params(0.1, 0.2, 5.0), "second": Params(0.05, 0.6, 10.0)}
# amplitudes reported; the walk of the first-integral route also passes the others
ETAS = {"canonical": [0.02, 0.05, 0.08, 0.10, 0.11, 0.115, 0.116],
        "second": [0.02, 0.05, 0.08, 0.10, 0.13, 0.16, 0.168]}
WALK = {"canonical": [0.02, 0.03, 0.04, 0.05, 0.06, 0.07, 0.08, 0.09, 0.10, 0.11, 0.113, 0.115, 0.116],
        "second": [0.02, 0.03, 0.04, 0.05, 0.06, 0.07, 0.08, 0.09, 0.10, 0.11, 0.12, 0.13, 0.14,
                   0.15, 0.16, 0.165, 0.168]}
N_LIST = [4, 6, 8, 10, 12, 14, 16, 20, 24, 28, 32, 40, 48, 64]
N_STABILITY = [12, 16, 24, 32, 48, 64]
N_EIGS = [16, 32, 64]
FI_NODES = (1024, 2048)
TARGET = 1e-9


def reference(p, name):
    """First-integral orbits at the WALK amplitudes, two node counts."""
    walks = [FirstIntegralRod(p, n_nodes=n).walk(WALK[name]) for n in FI_NODES]
    rod = FirstIntegralRod(p, n_nodes=FI_NODES[0])
    out = {}
    for eta in ETAS[name]:
        i = WALK[name].index(eta)
        o, o2 = walks[0][i], walks[1][i]
        x, xi, th = rod.profile(o)
        out[eta] = {"sigma": float(o.sigma), "sigma_error_estimate": abs(float(o.sigma - o2.sigma)),
                    "legendre_margin": float(o.legendre_margin), "crease_margin": float(o.crease_margin),
                    "profile": (x, xi, th)}
    return out


def l2_eigs(rod, a, sigma, k=3):
    """Lowest k eigenvalues of the Hessian in the L2 metric (H v = lambda G v)."""
    return scipy.linalg.eigh(rod.hessian(a, sigma), rod.gram(), eigvals_only=True,
                             subset_by_index=[0, k - 1]).tolist()


def galerkin_rows(p, name, ref):
    rows = []
    for n in N_LIST:
        rod = GalerkinRod(p, n)
        row = {"n_modes": n}
        for eta in ETAS[name]:
            try:
                eq = rod.equilibrium(eta)
            except EquilibriumError as exc:
                row[f"{eta:g}"] = {"status": exc.status, "reason": exc.reason}
                continue
            x, xi, th = ref[eta]["profile"]
            f = rod.fields(eq.a, x)
            cell = {"sigma": eq.sigma, "sigma_error_vs_first_integrals": abs(eq.sigma - ref[eta]["sigma"]),
                    "field_error_vs_first_integrals": float(max(np.abs(f.mu - rod.mu0 - xi).max(),
                                                                np.abs(f.theta - th).max())),
                    "n_negative": eq.n_negative()}
            if n in N_EIGS:
                cell["l2_eigenvalues"] = l2_eigs(rod, eq.a, eq.sigma)
            row[f"{eta:g}"] = cell
        rows.append(row)
    top = rows[-1]
    for row in rows:
        for key, cell in row.items():
            if isinstance(cell, dict) and "sigma" in cell and "sigma" in top.get(key, {}):
                cell["sigma_error_vs_largest_n"] = abs(cell["sigma"] - top[key]["sigma"])
    return rows


def needed(rows, key, field="sigma_error_vs_first_integrals", target=TARGET):
    """Smallest N with error <= target for it and every larger N tested (None if none)."""
    ok = None
    for row in reversed(rows):
        cell = row.get(key, {})
        if field in cell and cell[field] <= target:
            ok = row["n_modes"]
        else:
            break
    return ok


def rate(rows, key, floor):
    """``c`` of err ~ C exp(-c N), fitted where 10 floor < err < 1e-3."""
    pts = [(r["n_modes"], r[key]["sigma_error_vs_first_integrals"]) for r in rows
           if "sigma" in r.get(key, {}) and 10 * floor < r[key]["sigma_error_vs_first_integrals"] < 1e-3]
    if len(pts) < 3:
        return None
    n, e = np.array(pts, dtype=float).T
    return float(-np.polyfit(n, np.log(e), 1)[0])


def stability(p):
    """n_negative along branch() (steps <= 0.005 in eta) up to the ellipticity event, several N."""
    out = []
    for n in N_STABILITY:
        b = GalerkinRod(p, n).branch(ds0=0.005, ds_max=0.005)
        ell = b.events_of("ellipticity")
        inner = b.n_negative[1:]            # point 0 is the bifurcation point itself
        out.append({"n_modes": n, "points": len(b), "status": b.status, "stop_reason": b.stop_reason,
                    "ellipticity_eta": ell[0].eta if ell else None,
                    "n_negative_values": sorted(set(int(k) for k in inner)),
                    "n_negative_at_bifurcation_point": int(b.n_negative[0]),
                    "stability_events_before_stop": len(b.events_of("stability")),
                    "eta": b.eta.tolist(), "sigma": b.sigma.tolist(),
                    "n_negative": b.n_negative.tolist()})
    return out


def study(name):
    p = CASES[name]
    ref = reference(p, name)
    rows = galerkin_rows(p, name, ref)
    summary = {}
    for eta in ETAS[name]:
        key = f"{eta:g}"
        floor = ref[eta]["sigma_error_estimate"]
        d16 = next((r[key] for r in rows if r["n_modes"] == DEFAULT_N_MODES), {})
        summary[key] = {"sigma_reference": ref[eta]["sigma"], "reference_error_estimate": floor,
                        "legendre_margin": ref[eta]["legendre_margin"],
                        "crease_margin": ref[eta]["crease_margin"],
                        "n_modes_for_1e-9": needed(rows, key),
                        "n_modes_for_1e-9_fields": needed(rows, key, "field_error_vs_first_integrals"),
                        "sigma_error_default_n_modes": d16.get("sigma_error_vs_first_integrals"),
                        "exponential_rate_per_mode": rate(rows, key, floor)}
    gal = GalerkinRod(p, 2)
    return {"params": dict(zip(("eps", "alpha", "gamma"), p.as_tuple())), "sigma_c": gal.sigma_c(),
            "beta2": gal.pitchfork().beta2, "summary": summary, "rows": rows,
            "stability": stability(p), "reference_n_nodes": list(FI_NODES)}


def plot(res, claims):
    plt, path = figure("branch_convergence")
    fig, ax = plt.subplots(2, 3, figsize=(17, 9.5))
    for i, (name, r) in enumerate(res["cases"].items()):
        for key in r["summary"]:
            pts = [(row["n_modes"], row[key]["sigma_error_vs_first_integrals"],
                    row[key]["field_error_vs_first_integrals"]) for row in r["rows"] if "sigma" in row.get(key, {})]
            n, es, ef = np.array(pts).T
            ax[i, 0].semilogy(n, np.maximum(es, 1e-16), "o-", ms=3, label=rf"$\eta = {key}$")
            ax[i, 1].semilogy(n, np.maximum(ef, 1e-16), "o-", ms=3, label=rf"$\eta = {key}$")
        ax[i, 0].axhline(TARGET, color="k", lw=0.8, ls=":", label=f"target {TARGET:.0e}")
        p = r["params"]
        ax[i, 0].set_title(rf"{name} ($\varepsilon = {p['eps']:g}$, $\alpha = {p['alpha']:g}$, "
                           rf"$\gamma = {p['gamma']:g}$): $|\sigma_N - \sigma_{{FI}}|$")
        ax[i, 1].set_title(r"$\max\,|(\xi, \vartheta)_N - (\xi, \vartheta)_{FI}|$")
        marks = "osd^v<>"
        for k, st in enumerate(r["stability"]):
            eta, nn = np.array(st["eta"]), np.array(st["n_negative"])
            ax[i, 2].plot(eta, nn, marks[k % len(marks)], ms=9 - 1.5 * k, mfc="none", color=f"C{k}",
                          label=f"N = {st['n_modes']}")
            if st["ellipticity_eta"]:
                ax[i, 2].axvline(st["ellipticity_eta"], lw=0.5, color=f"C{k}", ls="--")
        ax[i, 2].plot([], [], "k--", lw=0.5, label="ellipticity event")
        ax[i, 2].set_title("negative eigenvalues of the Hessian along branch()")
        ax[i, 2].set_xlabel(r"$\eta$")
        ax[i, 2].set_ylabel("number of negative eigenvalues")
        ax[i, 2].yaxis.get_major_locator().set_params(integer=True)
        for a in ax[i, :2]:
            a.set_xlabel("N (Galerkin modes)")
        for a in ax[i]:
            a.grid(True, which="both", alpha=0.3)
            a.legend(fontsize=7)
    finish(fig, path, claims)


def make_claims(res):
    c = res["cases"]
    stab = {name: sorted({k for st in r["stability"] for k in st["n_negative_values"]}) for name, r in c.items()}
    ns = [st["n_modes"] for st in c["canonical"]["stability"]]
    s = c["canonical"]["summary"]
    top = N_LIST[-1]
    need = ", ".join(f"eta={k}: N={v['n_modes_for_1e-9'] or f'>{top}'}" for k, v in s.items())
    d16 = ", ".join(f"{k}: {v['sigma_error_default_n_modes']:.0e}" for k, v in s.items())
    src = "validation/results/branch_convergence.json"
    return [
        claim("bifurcated branches are unstable (sec. 4)", "unstable",
              f"n_negative = {stab['canonical']} (canonical), {stab['second']} (eps=0.05, alpha=0.6, "
              f"gamma=10) at every branch() point before ellipticity, N = {ns[0]}..{ns[-1]}",
              "-", "agrees (one unstable direction, N-independent)", src),
        claim("primary branch sigma(eta) by Galerkin vs first integrals (canonical)",
              "AUTO branch (fig. biforcazione_GT)", f"N for 1e-9: {need}",
              f"error at default N=16: {d16}", "explained: spectral, slowing to algebraic at eta_e",
              src),
    ]


def main():
    t0 = time.perf_counter()
    res = {"target": TARGET, "default_n_modes": DEFAULT_N_MODES,
           "cases": {name: study(name) for name in CASES}}
    res["seconds"] = time.perf_counter() - t0
    claims = make_claims(res)
    write("branch_convergence", res, claims)
    plot(res, claims)
    for name, r in res["cases"].items():
        print(name, "sigma_c", r["sigma_c"], "beta2", r["beta2"])
        for key, s in r["summary"].items():
            print(f"  eta={key:6s} sigma={s['sigma_reference']:.12f} (+-{s['reference_error_estimate']:.1e}) "
                  f"N(1e-9)={s['n_modes_for_1e-9']} N16 err={s['sigma_error_default_n_modes']} "
                  f"rate={s['exponential_rate_per_mode']}")
        for st in r["stability"]:
            print(f"  N={st['n_modes']}: n_negative before ellipticity {st['n_negative_values']}")
    print(f"{res['seconds']:.1f} s")


if __name__ == "__main__":
    if not plot_only("branch_convergence", plot):
        main()
