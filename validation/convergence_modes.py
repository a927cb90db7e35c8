"""How many Fourier modes does the Galerkin rod need, and for what?

Three studies at the canonical parameters (eps, alpha, gamma) = (0.1, 0.2, 5):

1. Straight state: ``sigma_c`` (pencil, eq. (sigmac)) and ``beta''(0)``
   (modal reduction, eq. (bpp)) against n_modes; references are the closed
   form ``galerkin_rod.sigma_c`` and, when available, the corrected closed
   form ``galerkin_rod.pitchfork.pitchfork`` (else the modal value at the
   largest n_modes, flagged in the JSON).
2. The first two ``secsol`` critical values (eq. (secsol)): Fourier pencil
   vs n_modes (algebraic, the modes are not periodic) and Shen-Legendre
   pencil vs its size (spectral); reference ``galerkin_rod.critical_values``.
3. The primary branch: equilibria at fixed amplitude eta (Newton on
   ``gradient(a, sigma) = 0``, ``l . a = eta``, started from the pitchfork
   predictor and continued in eta) for several n_modes; error of
   ``sigma(eta)`` and of the state against n_modes = 128.  The branch of the
   truncated model ends where ellipticity is lost (``w_pp w_qq - w_pq^2 ->
   0``) near eta = 0.1165; the margin is reported.

Writes ``validation/results/convergence_modes.json`` and ``.png``.  Run from
the repository root (about half a minute)::

    python validation/convergence_modes.py
"""
from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import json  # noqa: E402
import pathlib  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from galerkin_rod import CANONICAL, critical_values, sigma_c  # noqa: E402
from galerkin_rod.rods import GalerkinRod  # noqa: E402

OUT = ROOT / "validation" / "results"
P = CANONICAL
N_STRAIGHT = [1, 2, 3, 4, 6, 8, 12, 16, 24, 32, 48, 64]
N_SECSOL = [2, 4, 8, 16, 32, 64, 128, 256]
L_SECSOL = [4, 6, 8, 10, 12, 14, 16, 20, 24, 32, 40]
N_BRANCH = [4, 6, 8, 12, 16, 24, 32, 48, 64]
N_BRANCH_REF = 128
ETAS = [0.02, 0.05, 0.08, 0.10, 0.11, 0.115]
ETA_STEP = 0.005


def rel(x, ref):
    return float(abs(x - ref) / abs(ref))


def straight_state():
    ref_sc = float(sigma_c(*P.as_tuple()))
    try:
        from galerkin_rod.pitchfork import pitchfork
        ref_b2, src = float(pitchfork(P).beta2), "closed form galerkin_rod.pitchfork.pitchfork"
    except (ImportError, AttributeError):
        ref_b2, src = GalerkinRod(P, N_STRAIGHT[-1]).pitchfork().beta2, f"modal n_modes={N_STRAIGHT[-1]}"
    rows = []
    for n in N_STRAIGHT:
        rod = GalerkinRod(P, n)
        row = {"n_modes": n, "sigma_c": rod.sigma_c(), "sigma_c_rel_error": rel(rod.sigma_c(), ref_sc)}
        if n >= 2:
            b2 = rod.pitchfork().beta2
            row.update(beta2=b2, beta2_rel_error=rel(b2, ref_b2))
        rows.append(row)
    return {"reference_sigma_c": ref_sc, "reference_beta2": ref_b2, "beta2_reference_source": src,
            "rows": rows}


def secsol():
    ref = [c for c in critical_values(P, 4) if c.family == "secsol"]
    ref_s = np.array([c.sigma for c in ref])
    four, leg = [], []
    for n in N_SECSOL:
        sp = GalerkinRod(P, n).spectrum(4, basis="fourier")
        s = sp.sigma[[i for i, f in enumerate(sp.family) if f == "secsol"]]
        four.append({"n_modes": n, "sigma": s.tolist(), "rel_error": (np.abs(s - ref_s) / ref_s).tolist()})
    rod = GalerkinRod(P, 2)
    for L in L_SECSOL:
        sp = rod.spectrum(4, n_basis=L)
        s = sp.sigma[[i for i, f in enumerate(sp.family) if f == "secsol"]]
        k = [i for i, f in enumerate(sp.family) if f == "2kpi"]
        two = sp.sigma[k]
        ref2 = np.array([c.sigma for c in critical_values(P, 4) if c.family == "2kpi"])
        leg.append({"n_basis": L, "secsol_rel_error": (np.abs(s - ref_s) / ref_s).tolist(),
                    "2kpi_rel_error": (np.abs(two - ref2) / ref2).tolist()})
    # fitted algebraic order of the Fourier pencil on the first secsol value
    e = np.array([r["rel_error"][0] for r in four])
    order = float(-np.polyfit(np.log(N_SECSOL[2:]), np.log(e[2:]), 1)[0])
    return {"reference_secsol_sigma": ref_s.tolist(), "reference_omega": [c.omega for c in ref],
            "fourier": four, "fourier_order": order,
            "fourier_constant": float(np.mean(e[2:] * np.array(N_SECSOL[2:]) ** order)),
            "legendre": leg}


def solve_at_eta(rod, eta, a, s, tol=1e-12, maxit=30):
    """Newton on (gradient(a, sigma), l.a - eta) = 0; returns (a, sigma, info)."""
    l = rod.amplitude_vector()
    for it in range(1, maxit + 1):
        g, H = rod.gradient_hessian(a, s)
        F = np.concatenate([g, [l @ a - eta]])
        J = np.block([[H, rod.gradient_sigma(a)[:, None]], [l[None, :], np.zeros((1, 1))]])
        d = np.linalg.solve(J, -F)
        a, s = a + d[:-1], s + d[-1]
        if np.linalg.norm(d) <= tol * (1.0 + np.linalg.norm(a)):
            return a, s, {"converged": True, "iterations": it,
                          "residual": float(np.linalg.norm(rod.gradient(a, s)))}
    return a, s, {"converged": False, "iterations": maxit,
                  "residual": float(np.linalg.norm(rod.gradient(a, s)))}


def branch(n):
    """sigma(eta) and states at ETAS, continued in eta from the predictor."""
    rod = GalerkinRod(P, n)
    pf = rod.pitchfork()
    uc, ut = pf.details["u_c"], pf.details["u_tilde"]
    eta0 = ETA_STEP
    a = eta0 * uc + 0.5 * eta0**2 * ut
    s = pf.sigma_c + 0.5 * pf.beta2 * eta0**2
    out = {}
    for eta in np.arange(eta0, max(ETAS) + 1e-12, ETA_STEP):
        try:
            a, s, info = solve_at_eta(rod, eta, a, s)
        except ValueError as exc:          # left the admissible set mu > 0
            info = {"converged": False, "reason": str(exc)}
        if not info["converged"]:
            out["failed_at_eta"] = float(eta)
            out["failure"] = info
            break
        key = min(ETAS, key=lambda e: abs(e - eta))
        if abs(key - eta) < 1e-9:
            f = rod.fields(a)
            det = rod.density.legendre_determinant(f.mu, f.mu_x, f.theta_x, s)
            out[f"{key:.3f}"] = {"sigma": float(s), "a": a.tolist(), "info": info,
                                 "legendre_det_min": float(det.min())}
    return rod, out


def branch_study():
    ref_rod, ref = branch(N_BRANCH_REF)
    x = np.linspace(0, 1, 257)
    rows = []
    for n in N_BRANCH:
        rod, res = branch(n)
        row = {"n_modes": n, "failed_at_eta": res.get("failed_at_eta")}
        for key, r in res.items():
            if key in ref and isinstance(r, dict) and "sigma" in r:
                fa, fr = rod.fields(np.array(r["a"]), x), ref_rod.fields(np.array(ref[key]["a"]), x)
                err_u = max(np.abs(fa.mu - fr.mu).max(), np.abs(fa.theta - fr.theta).max())
                row[key] = {"sigma_abs_error": abs(r["sigma"] - ref[key]["sigma"]),
                            "state_max_error": float(err_u)}
        rows.append(row)
    summary = {k: {"sigma": v["sigma"], "legendre_det_min": v["legendre_det_min"],
                   "newton_iterations": v["info"]["iterations"]}
               for k, v in ref.items() if isinstance(v, dict) and "sigma" in v}
    return {"reference_n_modes": N_BRANCH_REF, "reference": summary,
            "reference_failed_at_eta": ref.get("failed_at_eta"), "rows": rows}


def plot(res, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    floor = 1e-17
    fig, ax = plt.subplots(1, 3, figsize=(16, 4.5))
    st = res["straight_state"]["rows"]
    ax[0].semilogy([r["n_modes"] for r in st], [max(r["sigma_c_rel_error"], floor) for r in st],
                   "o-", label=r"$\sigma_c$ (pencil)")
    ax[0].semilogy([r["n_modes"] for r in st if "beta2" in r],
                   [max(r["beta2_rel_error"], floor) for r in st if "beta2" in r], "s-",
                   label=r"$\beta''(0)$ (reduction)")
    ax[0].set_title(r"straight state: exact for $N \geq 1$ / $N \geq 2$")
    four = res["secsol"]["fourier"]
    leg = res["secsol"]["legendre"]
    ax[1].loglog([r["n_modes"] for r in four], [r["rel_error"][0] for r in four], "o-",
                 label="secsol #1, Fourier pencil (x = N)")
    ax[1].loglog([r["n_modes"] for r in four], [r["rel_error"][1] for r in four], "o--",
                 label="secsol #2, Fourier pencil")
    ax[1].loglog([r["n_basis"] for r in leg], [max(max(r["secsol_rel_error"]), floor) for r in leg],
                 "s-", label="secsol #1-2, Legendre pencil (x = n_basis)")
    ax[1].loglog([r["n_basis"] for r in leg], [max(max(r["2kpi_rel_error"]), floor) for r in leg],
                 "^-", label=r"$2k\pi$ #1-2, Legendre pencil")
    ax[1].set_title("straight-state spectrum")
    br = res["branch"]["rows"]
    for key in (f"{e:.3f}" for e in ETAS):
        pts = [(r["n_modes"], max(r[key]["sigma_abs_error"], floor)) for r in br if key in r]
        if pts:
            ax[2].semilogy(*zip(*pts), "o-", label=rf"$\eta = {key}$")
    ax[2].set_title(rf"primary branch: error of $\sigma(\eta)$ vs N = {N_BRANCH_REF}")
    for a in ax:
        a.set_xlabel("N (Galerkin modes) or n_basis")
        a.grid(True, which="both", alpha=0.3)
        a.legend(fontsize=8)
    ax[1].legend(fontsize=7.5, loc="center left", bbox_to_anchor=(0.42, 0.42))
    ax[0].set_ylabel("relative error (panels 1-2), absolute (panel 3)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def main():
    t0 = time.perf_counter()
    OUT.mkdir(parents=True, exist_ok=True)
    res = {"params": dict(zip(("eps", "alpha", "gamma"), P.as_tuple())),
           "straight_state": straight_state(), "secsol": secsol(), "branch": branch_study()}
    res["seconds"] = time.perf_counter() - t0
    st, sec = res["straight_state"]["rows"], res["secsol"]
    worst_sc = max(r["sigma_c_rel_error"] for r in st)
    worst_b2 = max(r["beta2_rel_error"] for r in st if "beta2_rel_error" in r)
    res["claims"] = [
        dict(claim="sigma_c from the modal Hessian pencil (closed form eq. (sigmac))",
             paper="closed form", ours=f"exact for every n_modes >= 1 (max rel. error {worst_sc:.0e})",
             difference=f"{worst_sc:.0e}", verdict="agrees", source="validation/results/convergence_modes.json"),
        dict(claim="beta''(0) from the modal Lyapunov-Schmidt reduction", paper="eq. (betas) (printed)",
             ours=f"exact for every n_modes >= 2 (max rel. error {worst_b2:.0e} vs corrected closed form)",
             difference="printed formula wrong (errata)", verdict="agrees with the corrected formula",
             source="validation/results/convergence_modes.json"),
        dict(claim="secsol critical values on the periodic Fourier basis",
             paper="roots of eq. (secsol)",
             ours=f"converge like {sec['fourier_constant']:.3f}/N^{sec['fourier_order']:.2f} (modes not periodic); "
                  "Legendre pencil spectrally", difference="-",
             verdict="explained (docs/galerkin.md)", source="validation/results/convergence_modes.json"),
    ]
    (OUT / "convergence_modes.json").write_text(json.dumps(res, indent=2))
    plot(res, OUT / "convergence_modes.png")
    s = res["secsol"]
    print(f"secsol Fourier order {s['fourier_order']:.3f}, constant {s['fourier_constant']:.4f}")
    for r in res["branch"]["rows"]:
        print(r["n_modes"], {k: f"{v['sigma_abs_error']:.1e}" for k, v in r.items() if isinstance(v, dict)},
              "failed at", r["failed_at_eta"])
    print("reference:", res["branch"]["reference"], "failed at", res["branch"]["reference_failed_at_eta"])
    print(f"{res['seconds']:.1f} s")


if __name__ == "__main__":
    from _claims import plot_only
    if not plot_only("convergence_modes", lambda res, claims: plot(res, OUT / "convergence_modes.png")):
        main()
