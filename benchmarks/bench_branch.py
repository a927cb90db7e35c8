"""Benchmark: the canonical branch from sigma_c to the ellipticity event.

Times ``GalerkinRod(CANONICAL, N).branch()`` (construction included; both the
crease and the ellipticity events located to 1e-8 in eta on the discrete
problem) for several N, best of ``REPEAT`` runs in this process, and measures
the accuracy of sigma along the traced branch against a reference computed
independently at every traced eta (``GalerkinRod(CANONICAL, 128)``, which agrees
with the first-integral route to ~1e-11 up to eta = 0.115; see
validation/convergence_modes.py).

Writes benchmarks/results/bench_branch.json and .png.
Run: python benchmarks/bench_branch.py
"""
import json
import os
import platform
import time

import numpy as np

from galerkin_rod import CANONICAL, GalerkinRod

NS = (12, 16, 20, 24, 32, 48)
REPEAT = 5
#: just below the continuum ellipticity limit eta_e = 0.1165927 (first-integral route)
ETA_CONTINUUM_LIMIT = 0.1165
OUT = os.path.join(os.path.dirname(__file__), "results")


def timed_branch(n):
    best, br = np.inf, None
    for _ in range(REPEAT):
        t = time.perf_counter()
        br = GalerkinRod(CANONICAL, n).branch()
        best = min(best, time.perf_counter() - t)
    return best, br


def main():
    ref_rod = GalerkinRod(CANONICAL, 128)
    rows = []
    for n in NS:
        seconds, br = timed_branch(n)
        ell = br.events_of("ellipticity")[0]
        crease = br.events_of("crease")[0]
        errs, etas = [], []
        for eta, sig in zip(br.eta[1:], br.sigma[1:]):
            if eta >= min(ell.eta - 1e-12, ETA_CONTINUUM_LIMIT):
                continue            # the continuum branch ends at ETA_CONTINUUM_LIMIT
            errs.append(abs(sig - ref_rod.equilibrium(eta).sigma))
            etas.append(eta)
        errs_a, etas_a = np.array(errs), np.array(etas)
        upto = {f"max_sigma_error_eta_le_{e:.2f}": float(errs_a[etas_a <= e + 1e-12].max(initial=0.0))
                for e in (0.05, 0.10, 0.11)}
        rows.append(dict(n_modes=n, seconds=seconds, points=len(br), steps=len(br) - 1,
                         max_sigma_error_before_ellipticity=max(errs), etas_checked=etas, **upto,
                         crease_eta=crease.eta, crease_sigma=crease.sigma,
                         crease_bracket=crease.bracket[1] - crease.bracket[0],
                         ellipticity_eta=ell.eta, ellipticity_sigma=ell.sigma,
                         ellipticity_bracket=ell.bracket[1] - ell.bracket[0]))
        print(f"N={n:3d}: {seconds * 1e3:7.1f} ms, {len(br)} points, sigma error <= "
              f"{upto['max_sigma_error_eta_le_0.10']:.1e} (eta <= 0.10), "
              f"{upto['max_sigma_error_eta_le_0.11']:.1e} (eta <= 0.11); max |sigma error| "
              f"{max(errs):.1e} (eta < {min(ell.eta, ETA_CONTINUUM_LIMIT):.4f}), crease eta {crease.eta:.12f}, "
              f"ellipticity eta {ell.eta:.8f}")
    result = dict(
        case=dict(eps=CANONICAL.eps, alpha=CANONICAL.alpha, gamma=CANONICAL.gamma),
        reference="GalerkinRod(CANONICAL, 128).equilibrium(eta) at each traced eta",
        continuum_events=("crease eta = 0.0493791138086 and ellipticity limit eta = 0.1165927 "
                          "(+-2e-7), sigma = 0.2454481 from the first-integral route "
                          "(validation/events_continuum.py)"),
        auto_for_scale="AUTO-07p (NTST 20-100, NCOL 4): 0.2-0.5 s, branch point ~4e-6, stops at "
                       "sigma = 0.2454470 (quoted in issue 4, not measured here)",
        machine=dict(platform=platform.platform(), processor=platform.processor(),
                     cpus=os.cpu_count(), numpy=np.__version__),
        rows=rows)
    os.makedirs(OUT, exist_ok=True)
    with open(os.path.join(OUT, "bench_branch.json"), "w") as fh:
        json.dump(result, fh, indent=2)
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(5.5, 4))
    t = [r["seconds"] for r in rows]
    e = [r["max_sigma_error_before_ellipticity"] for r in rows]
    ax.loglog(t, e, "o-")
    for r in rows:
        ax.annotate(f"N={r['n_modes']}", (r["seconds"], r["max_sigma_error_before_ellipticity"]),
                    textcoords="offset points", xytext=(5, 5))
    ax.axvline(0.1, color="gray", ls=":", label="0.1 s")
    ax.set_xlabel("wall time of branch() incl. construction [s]")
    ax.set_ylabel("max |sigma - sigma_ref| on the branch")
    ax.set_title("Canonical branch to the ellipticity event")
    ax.legend()
    fig.tight_layout()
    fig.savefig(os.path.join(OUT, "bench_branch.png"), dpi=120)


if __name__ == "__main__":
    main()
