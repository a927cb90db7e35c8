"""How the cost and memory of GalerkinRod grow with n_modes: the basis of its size guard.

Measures, for N = 32 .. 512 (GALERKIN_ROD_JIT=0, one BLAS thread), the seconds of
``GalerkinRod(CANONICAL, N)`` (the dense tables: O(N^2 M) products), of ``sigma_c()``
and of ``pitchfork()``, and the peak traced memory (tracemalloc) against
``galerkin.memory_estimate``.  Each N runs in a fresh process so the table cache
(``_fourier_tables``) does not hide the construction.  Writes
``results/bench_size_guard.json``.  Run: python benchmarks/bench_size_guard.py
"""
import json
import os
import pathlib
import subprocess
import sys

HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parent
NS = (32, 64, 128, 256, 512)

CHILD = r"""
import json, sys, time, tracemalloc
import galerkin_rod as gr
from galerkin_rod import galerkin
N = int(sys.argv[1])
tracemalloc.start()
t = time.perf_counter(); rod = gr.GalerkinRod(gr.CANONICAL, N); t_init = time.perf_counter() - t
t = time.perf_counter(); rod.sigma_c(); t_sc = time.perf_counter() - t
t = time.perf_counter(); rod.pitchfork(); t_pf = time.perf_counter() - t
peak = tracemalloc.get_traced_memory()[1]
print(json.dumps(dict(n_modes=N, n_quad=rod.basis.n_quad, seconds_init=t_init,
                      seconds_sigma_c=t_sc, seconds_pitchfork=t_pf, peak_bytes=peak,
                      estimate_bytes=galerkin.memory_estimate(N, rod.basis.n_quad))))
"""


def main():
    env = dict(os.environ, GALERKIN_ROD_JIT="0", OPENBLAS_NUM_THREADS="1",
               PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    rows = []
    for n in NS:
        done = subprocess.run([sys.executable, "-c", CHILD, str(n)], capture_output=True,
                              text=True, env=env, check=True)
        rows.append(json.loads(done.stdout))
        r = rows[-1]
        print(f"N = {n:4d}: init {r['seconds_init']:.3f} s, sigma_c {r['seconds_sigma_c']:.3f} s, "
              f"pitchfork {r['seconds_pitchfork']:.3f} s, peak {r['peak_bytes'] / 2**20:.1f} MiB "
              f"(estimate {r['estimate_bytes'] / 2**20:.1f} MiB)", flush=True)
    growth = [b["seconds_init"] / a["seconds_init"] for a, b in zip(rows, rows[1:])]
    out = HERE / "results" / "bench_size_guard.json"
    out.parent.mkdir(exist_ok=True)
    out.write_text(json.dumps({"rows": rows, "init_growth_per_doubling": growth,
                               "machine": os.uname()._asdict() if hasattr(os.uname(), "_asdict")
                               else list(os.uname())}, indent=1))
    print("init growth per doubling:", ", ".join(f"{g:.1f}" for g in growth))


if __name__ == "__main__":
    main()
