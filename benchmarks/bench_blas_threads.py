"""Why threadpoolctl is a core dependency: small dense solves vs BLAS threads.

Times ``numpy.linalg.solve`` on n x n systems of the sizes the continuation
uses (4 n_modes + 1 unknowns), with the default OpenBLAS threads and limited
to one thread, side by side in this process (best of 50), and the whole
canonical branch ``GalerkinRod(CANONICAL, 24).branch()`` both ways.

Writes benchmarks/results/bench_blas_threads.json.
Run: python benchmarks/bench_blas_threads.py
"""
import json
import os
import platform
import time

import numpy as np
from threadpoolctl import ThreadpoolController, threadpool_info

OUT = os.path.join(os.path.dirname(__file__), "results")


def timings(f, n):
    ts = []
    for _ in range(n):
        t = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t)
    return np.array(ts)


def best_of(f, n):
    return float(timings(f, n).min())


def main():
    ctl = ThreadpoolController()
    rng = np.random.default_rng(0)
    rows = []
    for n in (65, 97, 129, 193, 257):
        A = rng.random((n, n)) + n * np.eye(n)
        b = rng.random(n)
        d = timings(lambda: np.linalg.solve(A, b), 200)
        with ctl.limit(limits=1, user_api="blas"):
            o = timings(lambda: np.linalg.solve(A, b), 200)
        rows.append(dict(n=n, default_best_ms=d.min() * 1e3, default_median_ms=np.median(d) * 1e3,
                         one_thread_best_ms=o.min() * 1e3, one_thread_median_ms=np.median(o) * 1e3))
        print(f"n = {n:4d}: default best {d.min() * 1e3:7.3f} / median {np.median(d) * 1e3:7.3f} ms; "
              f"one thread best {o.min() * 1e3:7.3f} / median {np.median(o) * 1e3:7.3f} ms")
    from galerkin_rod import CANONICAL, GalerkinRod
    from galerkin_rod import _blas
    with_limit = best_of(lambda: GalerkinRod(CANONICAL, 24).branch(), 3)
    saved = _blas.ThreadpoolController
    _blas.ThreadpoolController, _blas._CONTROLLER = None, None
    try:
        without = best_of(lambda: GalerkinRod(CANONICAL, 24).branch(), 3)
    finally:
        _blas.ThreadpoolController = saved
    print(f"canonical branch (N = 24): one BLAS thread {with_limit:.3f} s, default threads {without:.3f} s")
    os.makedirs(OUT, exist_ok=True)
    with open(os.path.join(OUT, "bench_blas_threads.json"), "w") as fh:
        json.dump(dict(solves=rows, branch_seconds_one_thread=with_limit,
                       branch_seconds_default_threads=without,
                       blas=[{k: v for k, v in d.items() if k in ("internal_api", "num_threads", "version")}
                             for d in threadpool_info()],
                       machine=dict(platform=platform.platform(), cpus=os.cpu_count(),
                                    numpy=np.__version__)), fh, indent=2)


if __name__ == "__main__":
    main()
