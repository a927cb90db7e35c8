"""Work-precision of beta''(0) at the canonical case: three routes side by side.

* the corrected closed form (galerkin_rod.pitchfork, docs/errata.md);
* the modal Lyapunov-Schmidt reduction ``GalerkinRod(CANONICAL, N).pitchfork()``
  for several N (construction included);
* finite differences: the discrete reduction ``FiniteDifferenceRod(CANONICAL,
  n).pitchfork()`` at several grid sizes, and Richardson extrapolation over
  the grids n/4, n/2, n (time = sum of the three).

Reference: the corrected closed form, which the modal reduction matches to
~1e-15 (tests/test_pitchfork_cross.py).  Timings: best of several runs in one
process (benchmarks/_timing.py).  Writes benchmarks/results/bench_beta2.json
and .png.  Run: python benchmarks/bench_beta2.py
"""
import json
import os
import platform

import numpy as np

from _timing import best_of

from galerkin_rod import CANONICAL, GalerkinRod, pitchfork
from galerkin_rod.finite_differences import richardson
from galerkin_rod.rods import FiniteDifferenceRod

OUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "results")


def main():
    ref = pitchfork(CANONICAL).beta2
    rows = []
    t, pf = best_of(lambda: pitchfork(CANONICAL), repeat=20, budget=0.5, max_repeat=200)
    rows.append(dict(method="closed form (corrected)", seconds=t, beta2=pf.beta2, error=0.0))
    for n in (2, 4, 8, 16, 24):
        t, pf = best_of(lambda: GalerkinRod(CANONICAL, n).pitchfork(), repeat=5)
        rows.append(dict(method="modal Galerkin", n_modes=n, seconds=t, beta2=pf.beta2,
                         error=abs(pf.beta2 - ref)))
    fd = {}
    for n in (32, 64, 128, 256, 512, 1024, 2048):
        t, pf = best_of(lambda: FiniteDifferenceRod(CANONICAL, n).pitchfork(), repeat=3)
        fd[n] = (t, pf.beta2)
        rows.append(dict(method="finite differences", n_cells=n, seconds=t, beta2=pf.beta2,
                         error=abs(pf.beta2 - ref)))
    ns = sorted(fd)
    for k in range(2, len(ns)):
        trio = ns[k - 2:k + 1]
        value = richardson([fd[m][1] for m in trio], [1.0 / m for m in trio], order=2, step=2)
        rows.append(dict(method="FD + Richardson", n_cells=trio, seconds=sum(fd[m][0] for m in trio),
                         beta2=value, error=abs(value - ref)))
    for r in rows:
        print(f"{r['method']:26s} {str(r.get('n_modes', r.get('n_cells', ''))):>18s} "
              f"{r['seconds'] * 1e3:9.3f} ms  error {r['error']:.2e}")
    os.makedirs(OUT, exist_ok=True)
    with open(os.path.join(OUT, "bench_beta2.json"), "w") as fh:
        json.dump(dict(reference=ref, reference_source="corrected closed form (= modal reduction to 1e-15)",
                       rows=rows, machine=dict(platform=platform.platform(), cpus=os.cpu_count(),
                                               numpy=np.__version__)), fh, indent=2)
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6, 4))
    floor = 1e-16 * abs(ref)
    for method, style in (("modal Galerkin", "o-"), ("finite differences", "s-"), ("FD + Richardson", "^-")):
        pts = [(r["seconds"], max(r["error"], floor)) for r in rows if r["method"] == method]
        ax.loglog(*zip(*pts), style, label=method)
    cf = rows[0]
    ax.loglog([cf["seconds"]], [floor], "k*", ms=10, label="closed form (error at rounding)")
    ax.set_xlabel("wall time [s] (construction included, best of several)")
    ax.set_ylabel("|beta''(0) - reference|")
    ax.set_title("beta''(0), canonical case")
    ax.legend(fontsize="small")
    fig.tight_layout()
    fig.savefig(os.path.join(OUT, "bench_beta2.png"), dpi=120)


if __name__ == "__main__":
    main()
