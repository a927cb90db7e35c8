"""Speed of the closed forms mu0 (eq. (mu0)) and sigma_c (eq. (sigmac)).

Targets of the issue, measured side by side in one process (best of N):

* ``sigma_c`` on 10^6 random triples (eps in [0.02, 0.3], alpha in [0, 1],
  gamma in [0.3, 20]) within 30x of ``numpy.sqrt`` on 10^6 floats;
* a scalar ``sigma_c(0.1, 0.2, 5.0)`` below 20 microseconds.

The input validation of the public functions (``analytic._checked``) is timed
separately, as is the kernel alone, so the split is visible.

Run from the repository root: ``python benchmarks/bench_closed_forms.py``
(about 20 s).  Writes ``benchmarks/results/closed_forms.json`` and ``.png``.
"""
import json
import os
import platform
import sys
import timeit
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from _timing import best_of  # noqa: E402

from galerkin_rod.analytic import _checked, _mu0_unchecked, _sigma_c_unchecked, mu0, sigma_c  # noqa: E402

RESULTS = Path(__file__).resolve().parent / "results"
N = 10**6


def scalar_us(fn, number=20000, repeat=7):
    """Best mean time per call, microseconds."""
    return min(timeit.repeat(fn, number=number, repeat=repeat)) / number * 1e6


def main():
    rng = np.random.default_rng(20261213)
    eps = rng.uniform(0.02, 0.3, N)
    alpha = rng.uniform(0.0, 1.0, N)
    gamma = rng.uniform(0.3, 20.0, N)
    x = rng.uniform(0.0, 1.0, N)
    kw = dict(repeat=15, budget=4.0, max_repeat=40)
    runs = {
        "sqrt_1e6": lambda: np.sqrt(x),
        "sigma_c_1e6": lambda: sigma_c(eps, alpha, gamma),
        "mu0_1e6": lambda: mu0(eps, alpha, gamma),
        "validation_1e6": lambda: _checked(eps, alpha, gamma),
        "sigma_c_kernel_1e6": lambda: _sigma_c_unchecked(eps, alpha, gamma),
        "mu0_kernel_1e6": lambda: _mu0_unchecked(eps, alpha, gamma),
    }
    t = {}
    for _ in range(2):                      # two interleaved passes, keep the best
        for name, fn in runs.items():
            t[name] = min(t.get(name, np.inf), best_of(fn, **kw)[0])
    ms = {k + "_ms": v * 1e3 for k, v in t.items()}
    sq = t["sqrt_1e6"]
    out = {
        **ms,
        "ratio_sigma_c_to_sqrt": t["sigma_c_1e6"] / sq,
        "ratio_mu0_to_sqrt": t["mu0_1e6"] / sq,
        "ratio_validation_to_sqrt": t["validation_1e6"] / sq,
        "ratio_sigma_c_kernel_to_sqrt": t["sigma_c_kernel_1e6"] / sq,
        "target_ratio_sigma_c": 30.0,
        "scalar_sigma_c_us": scalar_us(lambda: sigma_c(0.1, 0.2, 5.0)),
        "scalar_mu0_us": scalar_us(lambda: mu0(0.1, 0.2, 5.0)),
        "target_scalar_sigma_c_us": 20.0,
        "n": N,
        "timing": "best of >= 15 wall-clock runs per function, two interleaved passes",
        "machine": {
            "platform": platform.platform(),
            "processor": platform.processor() or platform.machine(),
            "python": platform.python_version(),
            "numpy": np.__version__,
            "cpu_count": os.cpu_count(),
            "OPENBLAS_CORETYPE": os.environ.get("OPENBLAS_CORETYPE"),
            "OPENBLAS_CORETYPE_note": "recorded only; these ufuncs do not use BLAS",
        },
    }
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / "closed_forms.json").write_text(json.dumps(out, indent=2) + "\n")
    plot(out, RESULTS / "closed_forms.png")
    for k, v in out.items():
        if k != "machine":
            print(f"{k:32s} {v:.4g}" if isinstance(v, float) else f"{k:32s} {v}")


def plot(out, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = ["sqrt_1e6", "validation_1e6", "mu0_kernel_1e6", "mu0_1e6",
             "sigma_c_kernel_1e6", "sigma_c_1e6"]
    labels = ["np.sqrt", "validation\n(_checked)", "mu0\nkernel", "mu0", "sigma_c\nkernel",
              "sigma_c"]
    vals = [out[n + "_ms"] for n in names]
    fig, ax = plt.subplots(figsize=(7, 3.8))
    bars = ax.bar(labels, vals, color=["0.6", "0.8", "C0", "C0", "C1", "C1"])
    for b, v in zip(bars, vals):
        ax.text(b.get_x() + b.get_width() / 2, v, f"{v:.1f} ms\n{v / vals[0]:.1f}x",
                ha="center", va="bottom", fontsize=8)
    ax.axhline(30 * vals[0], color="C3", ls="--", lw=1, label="target: 30 x np.sqrt")
    ax.set_ylabel(f"best wall time for {out['n']:.0e} elements [ms]")
    ax.set_ylim(0, max(vals + [30 * vals[0]]) * 1.25)
    ax.set_title(f"closed forms, scalar sigma_c = {out['scalar_sigma_c_us']:.1f} us")
    ax.legend(loc="upper left", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


if __name__ == "__main__":
    main()
