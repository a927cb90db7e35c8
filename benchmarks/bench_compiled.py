"""The compiled path (numba, extra ``fast``) against the interpreted one, side by side.

For the canonical case and n_modes N = 4..32, times in one process (best of
several repeats, BLAS on one thread):

* ``series``   -- ``branch_series(rod, 16)`` on a rod whose pitchfork is known
                  (the recursion: ``_kernels.series_recursion`` interpreted
                  vs compiled);
* ``newton``   -- the corrector of ``rod.equilibria`` on the series
                  predictions of T = 4 and T = 40 amplitudes (batched numpy
                  ``continuation.newton_equilibria`` vs the compiled
                  ``_kernels.newton_targets``, forced for every N here);
                  this sets ``galerkin.COMPILED_NEWTON_MAX_N``;
* ``equilibria`` -- the whole ``GalerkinRod(CANONICAL, N, compiled=...)
                  .equilibria(etas)`` call, construction included
                  (``compiled=False`` vs ``"auto"``).

It also measures, each in a fresh subprocess with an empty numba cache
(``NUMBA_CACHE_DIR`` in a temporary directory), the cost of the first call
(compiling both kernels) and of the first call when the cache is warm.

Writes ``benchmarks/results/bench_compiled.json`` and ``.png``.  Needs numba
(``pip install ".[fast]"``).  Run from the repository root (about 2 min)::

    python benchmarks/bench_compiled.py
"""
from __future__ import annotations

import json
import os
import pathlib
import platform
import subprocess
import sys
import tempfile

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from _timing import best_of  # noqa: E402
from galerkin_rod import CANONICAL, GalerkinRod, _compiled  # noqa: E402
from galerkin_rod import galerkin as _galerkin  # noqa: E402
from galerkin_rod._blas import single_threaded_blas  # noqa: E402
from galerkin_rod.continuation import newton_equilibria  # noqa: E402
from galerkin_rod.series import branch_series  # noqa: E402

OUT = ROOT / "benchmarks" / "results"
NS = (4, 5, 8, 12, 16, 20, 24, 32, 40, 48, 64)
JOBS = {"points": (0.02, 0.05, 0.08, 0.10),
        "branch": tuple(round(0.0025 * k, 12) for k in range(1, 41))}
FIRST_CALL = """
import time, numpy as np
t = time.perf_counter()
from galerkin_rod import CANONICAL, GalerkinRod
rod = GalerkinRod(CANONICAL, 8, compiled=True)
rod.equilibria([0.02, 0.05, 0.08, 0.1])
print(time.perf_counter() - t)
"""


def timed(fn):
    return best_of(fn, repeat=5, budget=0.5, max_repeat=200)[0]


def first_call_seconds():
    """(cold, warm) wall time of a fresh process's first compiled equilibria call."""
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache, PYTHONPATH=str(ROOT))
        runs = [float(subprocess.run([sys.executable, "-c", FIRST_CALL], env=env, check=True,
                                     capture_output=True, text=True).stdout.split()[-1])
                for _ in range(2)]
    baseline = float(subprocess.run(
        [sys.executable, "-c", FIRST_CALL.replace("compiled=True", "compiled=False")],
        env=dict(os.environ, PYTHONPATH=str(ROOT)), check=True, capture_output=True,
        text=True).stdout.split()[-1])
    return dict(cold=runs[0], warm_cache=runs[1], interpreted=baseline)


@single_threaded_blas
def main():
    if not _compiled.available():
        sys.exit("bench_compiled.py needs numba: pip install '.[fast]'")
    rows = []
    for n in NS:
        interp = GalerkinRod(CANONICAL, n, compiled=False)
        fast = GalerkinRod(CANONICAL, n, compiled=True)
        for rod in (interp, fast):
            rod.sigma_c()
        row = dict(n_modes=n,
                   series_interpreted=timed(lambda: branch_series(interp, 16)),
                   series_compiled=timed(lambda: branch_series(fast, 16)))
        ser = interp.series(16)
        saved = _galerkin.COMPILED_NEWTON_MAX_N
        _galerkin.COMPILED_NEWTON_MAX_N = max(NS)          # force the kernel for every N
        try:
            for job, etas in JOBS.items():
                etas = np.asarray(etas)
                A0, s0 = ser.a(etas), ser.sigma(etas)
                a = newton_equilibria(interp, A0, s0, etas)
                b = fast.newton_equilibria(A0, s0, etas)
                row[f"newton_max_sigma_diff_{job}"] = max(abs(x.sigma - y.sigma)
                                                         for x, y in zip(a, b))
                row[f"newton_interpreted_{job}"] = timed(
                    lambda: newton_equilibria(interp, A0, s0, etas))
                row[f"newton_compiled_{job}"] = timed(lambda: fast.newton_equilibria(A0, s0, etas))
        finally:
            _galerkin.COMPILED_NEWTON_MAX_N = saved
        for job, etas in JOBS.items():
            row[f"equilibria_interpreted_{job}"] = timed(
                lambda: GalerkinRod(CANONICAL, n, compiled=False).equilibria(etas))
            row[f"equilibria_auto_{job}"] = timed(
                lambda: GalerkinRod(CANONICAL, n).equilibria(etas))
        rows.append(row)
        print(f"N={n:3d}  series {row['series_interpreted'] * 1e6:7.0f} -> "
              f"{row['series_compiled'] * 1e6:6.0f} us   newton(40) "
              f"{row['newton_interpreted_branch'] * 1e6:7.0f} -> "
              f"{row['newton_compiled_branch'] * 1e6:6.0f} us   equilibria(40) "
              f"{row['equilibria_interpreted_branch'] * 1e3:6.2f} -> "
              f"{row['equilibria_auto_branch'] * 1e3:6.2f} ms", flush=True)
    faster = [r["n_modes"] for r in rows
              if min(r["newton_interpreted_points"] / r["newton_compiled_points"],
                     r["newton_interpreted_branch"] / r["newton_compiled_branch"]) > 1.0]
    crossover = max((n for n in NS if all(m in faster for m in NS if m <= n)), default=None)
    first = first_call_seconds()
    print(f"first compiled call in a fresh process: {first['cold']:.1f} s (empty cache), "
          f"{first['warm_cache']:.2f} s (cache warm); interpreted {first['interpreted']:.2f} s")
    print(f"compiled Newton faster for both jobs up to N = {crossover} "
          f"(COMPILED_NEWTON_MAX_N = {_galerkin.COMPILED_NEWTON_MAX_N})")
    import numba
    result = dict(
        what="compiled (numba) vs interpreted: branch series (order 16), Newton corrector of "
             "series predictions (forced compiled for every N), whole equilibria call",
        case=dict(eps=CANONICAL.eps, alpha=CANONICAL.alpha, gamma=CANONICAL.gamma),
        jobs={k: list(v) for k, v in JOBS.items()},
        timing="best of >= 5 in one process, BLAS on one thread, seconds",
        compiled_newton_faster_up_to=crossover,
        COMPILED_NEWTON_MAX_N=_galerkin.COMPILED_NEWTON_MAX_N,
        first_call_seconds=first,
        machine=dict(platform=platform.platform(), cpus=os.cpu_count(), numpy=np.__version__,
                     numba=numba.__version__, python=platform.python_version()),
        rows=rows)
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "bench_compiled.json").write_text(json.dumps(result, indent=2))
    plot(rows)


def plot(rows):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    ns = [r["n_modes"] for r in rows]
    fig, axes = plt.subplots(1, 3, figsize=(14, 4.2))
    panels = (("series", ("series",), "branch series, order 16"),
              ("newton", ("newton_{}_points", "newton_{}_branch"), "Newton corrector"),
              ("equilibria", ("equilibria_{}_points", "equilibria_{}_branch"),
               "equilibria(etas), construction included"))
    for ax, (name, keys, title) in zip(axes, panels):
        for key, ls in zip(keys, ("-", "--")):
            for mode, colour in (("interpreted", "C0"), ("compiled", "C3")):
                col = (f"{key}_{mode}" if name == "series"
                       else key.format(mode if name == "newton" or mode == "interpreted"
                                       else "auto"))
                label = f"{mode}" + ("" if name == "series" else f", {col.split('_')[-1]}")
                ax.loglog(ns, [r[col] * 1e3 for r in rows], color=colour, ls=ls, marker="o",
                          ms=3, label=label)
        if name == "newton":
            ax.axvline(_galerkin.COMPILED_NEWTON_MAX_N, color="gray", lw=0.6, ls=":")
        ax.set_xlabel("n_modes N")
        ax.set_ylabel("wall time [ms]")
        ax.set_title(title, fontsize=9)
        ax.legend(fontsize=7)
    fig.suptitle("galerkin_rod: compiled (numba) vs interpreted (numpy), canonical case; "
                 "points = 4 amplitudes, branch = 40")
    fig.tight_layout()
    fig.savefig(OUT / "bench_compiled.png", dpi=120)


if __name__ == "__main__":
    main()
