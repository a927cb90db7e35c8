"""Does the paper's conclusion beta''(0) < 0 (subcritical pitchfork) survive?

Scans the corrected closed form of :func:`galerkin_rod.pitchfork.beta2` (and,
for comparison, eq. (betas) as printed) over

* the box of the issue: eps in [0.02, 0.3], alpha in [0, 1], gamma in [0.3, 20];
* a wider box: eps in [1e-3, 1] (all that Params accepts), alpha in [0, 1], gamma in [1e-3, 1e4];

refines the largest beta2 with a bounded optimiser, and writes

* ``validation/results/beta2_scan.json`` -- sign, max and argmax of beta2 on
  each box (also restricted to the admissible imbalances sigma_c <= 1 and
  sigma_c <= 1/2, see docs/errata.md), where the printed formula is
  positive, and every intermediate quantity at the canonical case, printed
  and corrected;
* ``validation/results/beta2_scan.png`` -- the paper's fig. (betas):
  beta2 against gamma for several eps at alpha = 0.2, corrected vs printed.

Run from the repository root (about 10 s)::

    python validation/beta2_scan.py
"""
from __future__ import annotations

import json
import math
import pathlib
import sys
import time

import numpy as np
from scipy.optimize import minimize

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from galerkin_rod import CANONICAL, Params  # noqa: E402
from galerkin_rod.pitchfork import pitchfork, pitchfork_coefficients  # noqa: E402

OUT = ROOT / "validation" / "results"

BOXES = {
    "issue": dict(eps=np.linspace(0.02, 0.3, 57), alpha=np.linspace(0.0, 1.0, 51),
                  gamma=np.geomspace(0.3, 20.0, 200)),
    "wide": dict(eps=np.geomspace(1e-3, 1.0, 100), alpha=np.linspace(0.0, 1.0, 26),   # Params: eps <= 1
                 gamma=np.geomspace(1e-3, 1e4, 300)),
}


def _point(E, A, G, idx):
    return {"eps": float(E[idx]), "alpha": float(A[idx]), "gamma": float(G[idx])}


def _stats(b, E, A, G, mask=None):
    """Sign, max and argmax of b (optionally on mask)."""
    if mask is not None:
        if not mask.any():
            return {"n": 0}
        b = np.where(mask, b, -np.inf)
    n = int(mask.sum()) if mask is not None else int(b.size)
    i = np.unravel_index(np.argmax(b), b.shape)
    finite = np.isfinite(b) if mask is None else (np.isfinite(b) | ~mask)
    return {"n": n, "all_negative": bool(np.all(b[np.isfinite(b)] < 0)),
            "n_nonfinite": int((~finite).sum()), "max": float(b[i]), "argmax": _point(E, A, G, i)}


def _refine(bounds, starts):
    """Maximise the corrected beta2 over the box from the best grid points (L-BFGS-B, log gamma)."""
    lo = np.array([bounds["eps"][0], bounds["alpha"][0], math.log(bounds["gamma"][0])])
    hi = np.array([bounds["eps"][-1], bounds["alpha"][-1], math.log(bounds["gamma"][-1])])
    scale = hi - lo

    def f(y):
        e, a, lg = lo + y * scale
        return -float(pitchfork_coefficients(e, a, math.exp(lg))["beta2"])

    best = None
    for s in starts:
        y0 = (np.array([s["eps"], s["alpha"], math.log(s["gamma"])]) - lo) / scale
        r = minimize(f, np.clip(y0, 0, 1), method="L-BFGS-B", bounds=[(0, 1)] * 3)
        if best is None or r.fun < best.fun:
            best = r
    e, a, lg = lo + best.x * scale
    return {"max": -float(best.fun), "argmax": {"eps": float(e), "alpha": float(a), "gamma": math.exp(lg)},
            "optimizer_success": bool(best.success), "optimizer_message": str(best.message)}


def scan_box(name, axes):
    E, A, G = np.meshgrid(axes["eps"], axes["alpha"], axes["gamma"], indexing="ij")
    c = pitchfork_coefficients(E, A, G)
    pr = pitchfork_coefficients(E, A, G, printed=True)
    b, bp = c["beta2"], pr["beta2"]
    sc = c["sigma_c"]
    order = np.argsort(b, axis=None)[::-1][:4]
    starts = [_point(E, A, G, np.unravel_index(k, b.shape)) for k in order]
    pos = bp > 0
    res = {
        "grid": {k: [float(v[0]), float(v[-1]), int(v.size)] for k, v in axes.items()},
        "corrected": _stats(b, E, A, G),
        "corrected_refined": _refine(axes, starts),
        "corrected_sigma_c_le_1": _stats(b, E, A, G, sc <= 1.0),
        "corrected_sigma_c_le_half": _stats(b, E, A, G, sc <= 0.5),
        "printed_betas": _stats(bp, E, A, G),
        "printed_betas_fraction_positive": float(pos.mean()),
        "printed_betas_positive_region": ({k: [float(v[pos].min()), float(v[pos].max())]
                                           for k, v in (("eps", E), ("alpha", A), ("gamma", G))}
                                          if pos.any() else None),
        "printed_bpp_fraction_positive": float((pr["beta2_bpp"] > 0).mean()),
        "min_beta2": float(np.min(b)),
        "sigma_c_range": [float(np.min(sc)), float(np.max(sc))],
    }
    # spot check: the vectorised chain equals the scalar API
    rng = np.random.default_rng(0)
    worst = 0.0
    for _ in range(20):
        idx = tuple(rng.integers(0, n) for n in b.shape)
        s = pitchfork(Params(float(E[idx]), float(A[idx]), float(G[idx]))).beta2
        worst = max(worst, abs(s - b[idx]) / abs(s))
    res["scalar_vs_vectorised_max_rel"] = worst
    print(f"[{name}] corrected beta2: all < 0 = {res['corrected']['all_negative']}, "
          f"max = {res['corrected_refined']['max']:.6g} at {res['corrected_refined']['argmax']}")
    print(f"[{name}] printed (betas) > 0 on {100 * res['printed_betas_fraction_positive']:.2f}% of the grid, "
          f"max {res['printed_betas']['max']:.4g} at {res['printed_betas']['argmax']}")
    return res


def canonical_table():
    out = {}
    for printed in (False, True):
        pf = pitchfork(CANONICAL, printed=printed)
        d = {k: v for k, v in pf.details.items() if k != "readings"}
        d.update(beta2=pf.beta2, d3=pf.d3, d4=pf.d4, f_eta_beta=pf.f_eta_beta, sigma_c=pf.sigma_c,
                 kappa=pf.kappa)
        out["printed" if printed else "corrected"] = d
    return out


def figure(path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    gam = np.geomspace(0.3, 20.0, 300)
    alpha = 0.2
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.5))
    for i, eps in enumerate((0.02, 0.05, 0.1, 0.15, 0.2, 0.3)):
        col = f"C{i}"
        bc = pitchfork_coefficients(eps, alpha, gam)["beta2"]
        bp = pitchfork_coefficients(eps, alpha, gam, printed=True)["beta2"]
        ax1.plot(gam, -bc, color=col, label=f"eps = {eps:g}")
        ax1.plot(gam, np.where(bp < 0, -bp, np.nan), color=col, ls="--")
        ax2.plot(gam, bp / bc, color=col, label=f"eps = {eps:g}")
    ax1.set(xscale="log", yscale="log", xlabel="gamma", ylabel="-beta''(0)",
            title="alpha = 0.2: corrected (solid), eq. (betas) as printed (dashed)")
    ax1.legend(fontsize=8)
    ax2.axhline(1.0, color="k", lw=0.5)
    ax2.set(xscale="log", xlabel="gamma", ylabel="printed / corrected",
            title="ratio of eq. (betas) as printed to the corrected beta''(0)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main():
    t0 = time.perf_counter()
    OUT.mkdir(parents=True, exist_ok=True)
    result = {"boxes": {name: scan_box(name, axes) for name, axes in BOXES.items()},
              "canonical": canonical_table()}
    surv = all(r["corrected"]["all_negative"] and r["corrected_refined"]["max"] < 0
               for r in result["boxes"].values())
    result["conclusion"] = (
        "beta''(0) < 0 at every scanned point of both boxes (corrected closed form): the bifurcation is "
        "subcritical, as the paper concludes" if surv else "beta''(0) >= 0 somewhere: see the boxes")
    result["beta2_negative_everywhere"] = surv
    box, can = result["boxes"]["issue"], result["canonical"]
    result["claims"] = [
        dict(claim="beta''(0) < 0 everywhere (fig. betas): subcritical", paper="beta''(0) < 0",
             ours=f"max over eps in [0.02,0.3] x alpha x gamma in [0.3,20]: "
                  f"{box['corrected_refined']['max']:.4f} (corrected closed form)",
             difference=f"printed eq. (betas) is positive on {100 * box['printed_betas_fraction_positive']:.1f}% "
                        "of the box", verdict="agrees (conclusion survives; printed formula does not support it)",
             source="validation/results/beta2_scan.json"),
        dict(claim="beta''(0) at the canonical case, eq. (betas)",
             paper=f"{can['printed']['beta2_betas']:.6f} (formula as printed)",
             ours=f"{can['corrected']['beta2_betas']:.6f} (corrected; = modal reduction)",
             difference=f"{can['printed']['beta2_betas'] - can['corrected']['beta2_betas']:+.4f}",
             verdict="disagrees: eq. (betas) and appendix B have errors (docs/errata.md)",
             source="validation/results/beta2_scan.json"),
    ]
    figure(OUT / "beta2_scan.png")
    result["seconds"] = time.perf_counter() - t0
    (OUT / "beta2_scan.json").write_text(json.dumps(result, indent=2) + "\n")
    print(result["conclusion"])
    print(f"wrote {OUT / 'beta2_scan.json'} and beta2_scan.png in {result['seconds']:.1f} s")
    return 0 if surv else 1


if __name__ == "__main__":
    sys.exit(main())
