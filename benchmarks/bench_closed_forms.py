"""Speed of the closed forms mu0 (eq. (mu0)) and sigma_c (eq. (sigmac)).

Targets of issue 12 (item 4), measured side by side in one process, warm, in
``ROUNDS`` interleaved rounds (each round: best of several calls; the JSON keeps
the median and the spread of the per-round ratios):

* ``sigma_c`` on 10^6 random triples (eps in [0.02, 0.3], alpha in [0, 1],
  gamma in [0.3, 20]) at most 30 times ``numpy.sqrt`` on 10^6 floats;
* a scalar ``sigma_c(0.1, 0.2, 5.0)`` (Python floats) at most 10 times a scalar
  ``np.sqrt(x)`` call (``x`` a Python float; also reported against an
  ``np.float64`` argument).

The input validation of the public functions (``analytic._checked``) is timed
separately, as is the kernel alone, so the split is visible.

Run from the repository root: ``python benchmarks/bench_closed_forms.py``
(about 1 min).  Writes ``benchmarks/results/closed_forms.json`` and ``.png``.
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

ROUNDS = 7

RESULTS = Path(__file__).resolve().parent / "results"
N = 10**6


def scalar_us(fn, number=20000, repeat=5):
    """Best mean time per call, microseconds."""
    return min(timeit.repeat(fn, number=number, repeat=repeat)) / number * 1e6


def spread(xs):
    return dict(median=float(np.median(xs)), min=float(min(xs)), max=float(max(xs)), n=len(xs))


def main():
    rng = np.random.default_rng(20261213)
    eps = rng.uniform(0.02, 0.3, N)
    alpha = rng.uniform(0.0, 1.0, N)
    gamma = rng.uniform(0.3, 20.0, N)
    x = rng.uniform(0.0, 1.0, N)
    kw = dict(repeat=5, budget=1.0, max_repeat=15)
    runs = {
        "sqrt_1e6": lambda: np.sqrt(x),
        "sigma_c_1e6": lambda: sigma_c(eps, alpha, gamma),
        "mu0_1e6": lambda: mu0(eps, alpha, gamma),
        "validation_1e6": lambda: _checked(eps, alpha, gamma),
        "sigma_c_kernel_1e6": lambda: _sigma_c_unchecked(eps, alpha, gamma),
        "mu0_kernel_1e6": lambda: _mu0_unchecked(eps, alpha, gamma),
    }
    xs, x64 = 0.37, np.float64(0.37)
    scalars = {
        "sqrt_scalar": lambda: np.sqrt(xs),
        "sqrt_scalar_float64": lambda: np.sqrt(x64),
        "sigma_c_scalar": lambda: sigma_c(0.1, 0.2, 5.0),
        "mu0_scalar": lambda: mu0(0.1, 0.2, 5.0),
    }
    for fn in list(runs.values()) + list(scalars.values()):
        fn()                                           # warm
    rounds = []
    for _ in range(ROUNDS):                            # interleaved rounds
        r = {name: best_of(fn, **kw)[0] for name, fn in runs.items()}
        r.update({name: scalar_us(fn) * 1e-6 for name, fn in scalars.items()})
        rounds.append(r)
    best = {k: min(r[k] for r in rounds) for k in rounds[0]}
    ratio = {
        "sigma_c_1e6_to_sqrt_1e6": [r["sigma_c_1e6"] / r["sqrt_1e6"] for r in rounds],
        "mu0_1e6_to_sqrt_1e6": [r["mu0_1e6"] / r["sqrt_1e6"] for r in rounds],
        "validation_1e6_to_sqrt_1e6": [r["validation_1e6"] / r["sqrt_1e6"] for r in rounds],
        "sigma_c_scalar_to_sqrt_scalar": [r["sigma_c_scalar"] / r["sqrt_scalar"] for r in rounds],
        "sigma_c_scalar_to_sqrt_scalar_float64": [r["sigma_c_scalar"] / r["sqrt_scalar_float64"]
                                                  for r in rounds],
        "mu0_scalar_to_sqrt_scalar": [r["mu0_scalar"] / r["sqrt_scalar"] for r in rounds],
    }
    out = {
        **{k + "_ms": v * 1e3 for k, v in best.items() if k.endswith("1e6")},
        **{k + "_us": v * 1e6 for k, v in best.items() if not k.endswith("1e6")},
        "ratios": {k: spread(v) for k, v in ratio.items()},
        "ratio_sigma_c_to_sqrt": float(np.median(ratio["sigma_c_1e6_to_sqrt_1e6"])),
        "ratio_scalar_sigma_c_to_sqrt": float(np.median(ratio["sigma_c_scalar_to_sqrt_scalar"])),
        "scalar_sigma_c_us": best["sigma_c_scalar"] * 1e6,
        "targets": {"sigma_c_1e6_to_sqrt_1e6": 30.0, "sigma_c_scalar_to_sqrt_scalar": 10.0},
        "n": N,
        "timing": f"{ROUNDS} interleaved rounds, warm; arrays: best of >= 5 calls per round; "
                  "scalars: best mean of 5 x 20000 calls per round; ratios per round",
        "machine": {
            "platform": platform.platform(),
            "processor": platform.processor() or platform.machine(),
            "python": platform.python_version(),
            "numpy": np.__version__,
            "cpu_count": os.cpu_count(),
        },
    }
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / "closed_forms.json").write_text(json.dumps(out, indent=2) + "\n")
    plot(out, RESULTS / "closed_forms.png")
    for k, v in out["ratios"].items():
        print(f"{k:40s} median {v['median']:6.2f}  [{v['min']:.2f}, {v['max']:.2f}]")
    for k, v in out.items():
        if k.endswith(("_ms", "_us")):
            print(f"{k:40s} {v:.4g}")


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
