"""Dense basis matrices vs FFT for the Fourier-Galerkin rod: where is the crossover?

For N = 2..256 modes per field, times side by side in one process (best of
several repeats):

* ``values``    -- (xi, xi', theta') on the quadrature grid from the coefficients
                   (dense: one matrix-vector product; fft: one inverse real FFT);
* ``gradient``  -- assembly of sum_i B_i^T W dw_i from weights on the grid;
* ``hessian``   -- assembly of sum_ij B_i^T W diag(d2w_ij) B_j from weights;
* ``pair``      -- the full ``GalerkinRod.gradient_hessian(a, sigma)`` call;
* ``density``   -- the EnergyDensity partials that ``pair`` needs (same for both);
* ``batch``     -- ``GalerkinRod.hessian_batch`` for T = 4 and 35 states, dense
                   basis matrices against FFT moments (sets ``BATCH_FFT_WORK``).

Writes ``benchmarks/results/bench_transforms.json`` and ``.png``; the JSON
records the measured crossover (smallest N from which FFT stays faster for
``pair``), which sets ``galerkin_rod.galerkin.FFT_CROSSOVER_N``.

OpenBLAS threading is pinned to one thread (unless OPENBLAS_NUM_THREADS is
set) because small matrix products on a shared 2-core machine are slower and
noisier with threads.

Run from the repository root (about a minute)::

    python benchmarks/bench_transforms.py
"""
from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import json  # noqa: E402
import pathlib  # noqa: E402
import platform  # noqa: E402
import sys  # noqa: E402
import timeit  # noqa: E402

import numpy as np  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from galerkin_rod import CANONICAL  # noqa: E402
from galerkin_rod.basis import fft_backend  # noqa: E402
from galerkin_rod import galerkin as _galerkin  # noqa: E402
from galerkin_rod.galerkin import BATCH_FFT_WORK, FFT_CROSSOVER_N  # noqa: E402
from galerkin_rod.rods import GalerkinRod  # noqa: E402

OUT = ROOT / "benchmarks" / "results"
NS = [2, 3, 4, 6, 8, 12, 16, 24, 32, 48, 64, 96, 128, 192, 256]
SIGMA = 0.3


def best(fn, budget=0.2, repeat=5):
    """Best-of-``repeat`` seconds per call, each repeat about ``budget`` long."""
    t = timeit.timeit(fn, number=1)
    number = max(1, int(budget / max(t, 1e-7)))
    return min(timeit.repeat(fn, number=number, repeat=repeat)) / number


def state(rod, seed=0):
    rng = np.random.default_rng(seed)
    k = np.tile(np.arange(1, rod.n_modes + 1), 4)
    return 0.02 * rng.standard_normal(rod.size) / k**2


def measure(n):
    rods = {t: GalerkinRod(CANONICAL, n, transform=t) for t in ("dense", "fft")}
    a = state(rods["dense"])
    args = rods["dense"]._args(a)
    d1, d2 = rods["dense"]._partials12(a, SIGMA, False)
    indices = ((0,), (1,), (2,), (0, 0), (0, 1), (1, 1), (0, 2), (1, 2), (2, 2))
    row = {"n_modes": n, "n_quad": rods["dense"].basis.n_quad}
    for t, rod in rods.items():
        row[f"values_{t}"] = best(lambda: rod._grid(a))
        row[f"gradient_{t}"] = best(lambda: rod._load(d1))
        row[f"hessian_{t}"] = best(lambda: rod._bilinear(d2))
        row[f"pair_{t}"] = best(lambda: rod.gradient_hessian(a, SIGMA))
    row["density"] = best(lambda: rods["dense"].density.partials(*args, SIGMA, indices))
    g, H = rods["dense"].gradient_hessian(a, SIGMA)
    gf, Hf = rods["fft"].gradient_hessian(a, SIGMA)
    row["max_rel_difference"] = float(max(np.abs(g - gf).max() / np.abs(g).max(),
                                          np.abs(H - Hf).max() / np.abs(H).max()))
    return row


def crossover(rows, key):
    """Smallest N from which the FFT route is faster at every larger N."""
    faster = [r[f"{key}_fft"] < r[f"{key}_dense"] for r in rows]
    for i in range(len(rows)):
        if all(faster[i:]):
            return rows[i]["n_modes"]
    return None


def plot(rows, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    N = [r["n_modes"] for r in rows]
    fig, axes = plt.subplots(1, 4, figsize=(16, 4), sharex=True)
    for ax, key in zip(axes, ("values", "gradient", "hessian", "pair")):
        for t, style in (("dense", "o-"), ("fft", "s-")):
            ax.loglog(N, [1e6 * r[f"{key}_{t}"] for r in rows], style, label=t)
        if key == "pair":
            ax.loglog(N, [1e6 * r["density"] for r in rows], "k:", label="EnergyDensity partials")
        ax.set_title(key)
        ax.set_xlabel("n_modes N")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_ylabel("time per call [us]")
    axes[-1].legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def measure_batch(n, T):
    """Seconds of ``hessian_batch`` for T states, dense and FFT (the threshold forced)."""
    rod = GalerkinRod(CANONICAL, n)
    rng = np.random.default_rng(1)
    A = 1e-3 * rng.normal(size=(T, rod.size))
    s = np.full(T, SIGMA)
    out = {}
    saved = _galerkin._batch_fft
    try:
        for how, use_fft in (("dense", False), ("fft", True)):
            _galerkin._batch_fft = lambda n_modes, T, use_fft=use_fft: use_fft
            rod.hessian_batch(A, s)
            out[how] = best(lambda: rod.hessian_batch(A, s))
    finally:
        _galerkin._batch_fft = saved
    return dict(n_modes=n, T=T, dense=out["dense"], fft=out["fft"])


def main():
    OUT.mkdir(parents=True, exist_ok=True)
    rows = []
    for n in NS:
        rows.append(measure(n))
        r = rows[-1]
        print(f"N={n:4d}  pair dense {1e6 * r['pair_dense']:9.1f} us  fft {1e6 * r['pair_fft']:9.1f} us"
              f"  (density {1e6 * r['density']:7.1f} us)", flush=True)
    cross = {k: crossover(rows, k) for k in ("values", "gradient", "hessian", "pair")}
    batch = [measure_batch(n, T) for n in (4, 8, 16, 24, 32, 48) for T in (4, 35)]
    for b in batch:
        print(f"hessian_batch N={b['n_modes']:3d} T={b['T']:3d}  dense {1e6 * b['dense']:9.1f} us  "
              f"fft {1e6 * b['fft']:9.1f} us", flush=True)
    n16 = next(r for r in rows if r["n_modes"] == 16)
    result = {
        "what": "dense vs FFT transforms of GalerkinRod (truncated surface, canonical params)",
        "fft_backend": fft_backend(),
        "openblas_threads": os.environ.get("OPENBLAS_NUM_THREADS"),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "rows": rows,
        "crossover_n_modes": cross,
        "FFT_CROSSOVER_N_in_code": FFT_CROSSOVER_N,
        "batch_hessian": batch,
        "BATCH_FFT_WORK_in_code": BATCH_FFT_WORK,
        "n16_pair_us": {"dense": 1e6 * n16["pair_dense"], "fft": 1e6 * n16["pair_fft"],
                        "density_share_of_dense": n16["density"] / n16["pair_dense"]},
    }
    (OUT / "bench_transforms.json").write_text(json.dumps(result, indent=2))
    plot(rows, OUT / "bench_transforms.png")
    print("crossover:", cross, "| in code:", FFT_CROSSOVER_N)


if __name__ == "__main__":
    main()
