"""Run the library's small dense linear algebra on one BLAS thread.

The Newton, tangent and eigenvalue problems of this library are small (tens
to a few hundred unknowns).  Multithreaded OpenBLAS gains nothing on them and
loses badly when the cores are shared: the canonical branch
``GalerkinRod(CANONICAL, 24).branch()`` ran 3-8 times faster on one BLAS
thread while other processes ran, and single 129 x 129 solves took up to
8.7 ms instead of 0.11 ms under load (best of 3, side by side in one process,
``benchmarks/bench_blas_threads.py``); on an idle machine the difference
ranges from 1.4 x (0.11 s against 0.16 s) to nothing (0.12 s both ways, the
latest run).  That measured benefit
is why ``threadpoolctl`` is a core dependency; without it the decorator is a
no-op.
"""
from __future__ import annotations

import functools
import threading

try:  # pragma: no cover - exercised when threadpoolctl is installed
    from threadpoolctl import ThreadpoolController
except ImportError:  # pragma: no cover
    ThreadpoolController = None

_LIBS = None
_STATE = threading.local()


def _blas_libs():
    """The BLAS library controllers of threadpoolctl (found once), or ``[]``."""
    global _LIBS
    if _LIBS is None:
        _LIBS = [] if ThreadpoolController is None else list(
            ThreadpoolController().select(user_api="blas").lib_controllers)
    return _LIBS


def single_threaded_blas(func):
    """Decorator: call ``func`` with BLAS limited to one thread (re-entrant).

    Only the outermost decorated call in a thread switches the thread count
    (a direct ``set_num_threads`` on each BLAS library, about a microsecond,
    instead of a full ``threadpool_limits`` context); nested calls run as
    they are.  The previous counts are restored on exit.
    """

    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        if getattr(_STATE, "depth", 0):
            return func(*args, **kwargs)
        libs = _blas_libs()
        saved = [lib.get_num_threads() for lib in libs]
        for lib, n in zip(libs, saved):
            if n != 1:
                lib.set_num_threads(1)
        _STATE.depth = 1
        try:
            return func(*args, **kwargs)
        finally:
            _STATE.depth = 0
            for lib, n in zip(libs, saved):
                if n != 1:
                    lib.set_num_threads(n)

    return wrapper
