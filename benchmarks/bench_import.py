"""Fixed costs of a fresh process: ``import galerkin_rod`` and ``galerkin-rod sigma-c``.

Targets (issue 12, item 4), each against ``import numpy`` in a fresh process:

* ``import galerkin_rod`` at most 3 times ``import numpy``;
* ``galerkin-rod sigma-c --eps 0.1 --alpha 0.2 --gamma 5`` at most 5 times.

Also measured (no target of its own; issue 12, item 6 times it against AUTO-07p in
``bench_peers.py``): ``first_call``, a one-off script's amplitude job
``GalerkinRod(CANONICAL).equilibria([0.02, 0.05, 0.08, 0.1])`` (with its 2N error bars),
and the heavy modules it loads (``loaded_by_first_call``: none of scipy, pyfftw,
matplotlib, dask).

Two measures, interleaved over ``ROUNDS`` rounds (every sample a new interpreter):

* ``wall``: wall time of ``python -c "import X"`` (interpreter start included, as a user
  sees it) and of ``python -m galerkin_rod.cli sigma-c ...``; median and spread;
* ``importtime``: the cumulative self-reported time of ``python -X importtime`` for the
  top-level import (interpreter start excluded); median.

Ratios are medians over medians.  Run from the repository root (about 30 s)::

    python benchmarks/bench_import.py

Writes ``benchmarks/results/bench_import.json``.
"""
from __future__ import annotations

import json
import os
import platform
import re
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "benchmarks" / "results"
ROUNDS = 15
ENV = {**os.environ, "PYTHONPATH": str(ROOT)}
CLI = ["-m", "galerkin_rod.cli", "sigma-c", "--eps", "0.1", "--alpha", "0.2", "--gamma", "5"]
FIRST_CALL = ("import galerkin_rod as gr\n"
              "gr.GalerkinRod(gr.CANONICAL).equilibria([0.02, 0.05, 0.08, 0.1])")
JOBS = {
    "python": ["-c", "pass"],
    "numpy": ["-c", "import numpy"],
    "galerkin_rod": ["-c", "import galerkin_rod"],
    "cli_sigma_c": CLI,
    "first_call": ["-c", FIRST_CALL],
}
HEAVY = ("scipy", "scipy.linalg", "scipy.fft", "scipy.optimize", "scipy.sparse", "pyfftw", "dask",
         "matplotlib")


def loaded_by_first_call():
    """The HEAVY modules in ``sys.modules`` after :data:`FIRST_CALL` (a fresh interpreter)."""
    code = f"{FIRST_CALL}\nimport sys\nprint(json.dumps([m for m in {HEAVY!r} if m in sys.modules]))"
    out = subprocess.run([sys.executable, "-c", "import json\n" + code], env=ENV, check=True,
                         capture_output=True, text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def wall(args):
    t = time.perf_counter()
    subprocess.run([sys.executable, *args], env=ENV, check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - t


def importtime(module):
    """Cumulative microseconds of ``import module`` reported by ``-X importtime``."""
    err = subprocess.run([sys.executable, "-X", "importtime", "-c", f"import {module}"], env=ENV,
                         check=True, capture_output=True, text=True).stderr
    for line in err.splitlines():
        m = re.match(r"import time:\s*(\d+)\s*\|\s*(\d+)\s*\|\s*(\S+)$", line)
        if m and m.group(3) == module:
            return int(m.group(2)) * 1e-6
    raise RuntimeError(f"no importtime line for {module}")


def summary(xs):
    return dict(median=statistics.median(xs), min=min(xs), max=max(xs), n=len(xs))


def main():
    for job in JOBS.values():                      # warm the file cache and __pycache__
        wall(job)
    samples = {k: [] for k in JOBS}
    itime = {"numpy": [], "galerkin_rod": []}
    for _ in range(ROUNDS):
        for name, job in JOBS.items():
            samples[name].append(wall(job))
        for mod in itime:
            itime[mod].append(importtime(mod))
    med = {k: statistics.median(v) for k, v in samples.items()}
    imed = {k: statistics.median(v) for k, v in itime.items()}
    result = dict(
        what="fresh-process fixed costs vs import numpy (issue 12, item 4)",
        wall_seconds={k: summary(v) for k, v in samples.items()},
        importtime_seconds={k: summary(v) for k, v in itime.items()},
        ratio_wall_import_to_numpy=med["galerkin_rod"] / med["numpy"],
        ratio_wall_cli_sigma_c_to_numpy=med["cli_sigma_c"] / med["numpy"],
        ratio_importtime_import_to_numpy=imed["galerkin_rod"] / imed["numpy"],
        ratio_wall_minus_startup_import_to_numpy=(med["galerkin_rod"] - med["python"])
        / (med["numpy"] - med["python"]),
        ratio_wall_minus_startup_cli_to_numpy=(med["cli_sigma_c"] - med["python"])
        / (med["numpy"] - med["python"]),
        ratio_wall_first_call_to_numpy=med["first_call"] / med["numpy"],
        loaded_by_first_call=loaded_by_first_call(),
        targets=dict(import_to_numpy=3.0, cli_sigma_c_to_numpy=5.0),
        rounds=ROUNDS,
        machine=dict(platform=platform.platform(), python=platform.python_version(),
                     cpus=os.cpu_count()),
    )
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "bench_import.json").write_text(json.dumps(result, indent=2) + "\n")
    for k, v in result.items():
        if k.startswith("ratio"):
            print(f"{k:44s} {v:.2f}")
    print(f"loaded by the first call: {result['loaded_by_first_call'] or 'none of ' + ', '.join(HEAVY)}")
    for k, v in med.items():
        print(f"wall median {k:14s} {v * 1e3:7.1f} ms")
    for k, v in imed.items():
        print(f"importtime median {k:8s} {v * 1e3:7.1f} ms")


if __name__ == "__main__":
    main()
