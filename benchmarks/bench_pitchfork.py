"""Cost of the modal pitchfork: ``GalerkinRod(CANONICAL).pitchfork()`` including construction.

Target (issue 3): < 20 ms for the default ``GalerkinRod(CANONICAL)``.  Also
times n_modes = 2 (the smallest exact size) and 32, both surface models,
and the pieces (construction, sigma_c and u_c from the pencil, the
reduction).  Best of several repeats, side by side in one process.

Writes ``benchmarks/results/bench_pitchfork.json``.  Run from the repository
root (a few seconds)::

    python benchmarks/bench_pitchfork.py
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
from galerkin_rod.galerkin import DEFAULT_N_MODES  # noqa: E402
from galerkin_rod.rods import GalerkinRod  # noqa: E402

OUT = ROOT / "benchmarks" / "results"
TARGET_MS = 20.0


def best(fn, number=20, repeat=7):
    return min(timeit.repeat(fn, number=number, repeat=repeat)) / number


def main():
    OUT.mkdir(parents=True, exist_ok=True)
    rows = []
    for surface in ("truncated", "exact"):
        for n in (2, None, 32):
            kw = {} if n is None else {"n_modes": n}
            total = best(lambda: GalerkinRod(CANONICAL, surface=surface, **kw).pitchfork())
            build = best(lambda: GalerkinRod(CANONICAL, surface=surface, **kw))
            crit = best(lambda: GalerkinRod(CANONICAL, surface=surface, **kw).sigma_c())
            pf = GalerkinRod(CANONICAL, surface=surface, **kw).pitchfork()
            rows.append({
                "surface": surface,
                "n_modes": DEFAULT_N_MODES if n is None else n,
                "default": n is None,
                "total_ms": 1e3 * total,
                "construction_ms": 1e3 * build,
                "construction_plus_sigma_c_ms": 1e3 * crit,
                "beta2": pf.beta2,
            })
            r = rows[-1]
            print(f"{surface:9s} N={r['n_modes']:3d}  total {r['total_ms']:6.2f} ms  "
                  f"(build {r['construction_ms']:5.2f}, +sigma_c {r['construction_plus_sigma_c_ms']:5.2f})"
                  f"  beta2 = {pf.beta2:+.15g}")
    default = next(r for r in rows if r["default"] and r["surface"] == "truncated")
    result = {
        "what": "GalerkinRod(CANONICAL, ...).pitchfork() including construction",
        "target_ms": TARGET_MS,
        "default_total_ms": default["total_ms"],
        "meets_target": default["total_ms"] < TARGET_MS,
        "openblas_threads": os.environ.get("OPENBLAS_NUM_THREADS"),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "rows": rows,
    }
    (OUT / "bench_pitchfork.json").write_text(json.dumps(result, indent=2))
    print(f"default: {default['total_ms']:.2f} ms (target < {TARGET_MS} ms)")


if __name__ == "__main__":
    main()
