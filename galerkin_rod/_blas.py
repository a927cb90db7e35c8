"""Run the library's small dense linear algebra on one BLAS thread.

The Newton, tangent and eigenvalue problems of this library are small (tens
to a few hundred unknowns).  Multithreaded OpenBLAS gains nothing on them and
loses badly when the cores are shared: the canonical branch
``GalerkinRod(CANONICAL, 24).branch()`` ran 1.4 times faster on one BLAS
thread on an otherwise idle 2-core machine (0.11 s against 0.16 s) and 3-8
times faster while other processes ran (best of 3, side by side in one
process, ``benchmarks/bench_blas_threads.py``); single 129 x 129 solves took
up to 8.7 ms instead of 0.11 ms under load.  That measured benefit
is why ``threadpoolctl`` is a core dependency; without it the decorator is a
no-op.
"""
from __future__ import annotations

import functools

try:  # pragma: no cover - exercised when threadpoolctl is installed
    from threadpoolctl import ThreadpoolController
except ImportError:  # pragma: no cover
    ThreadpoolController = None

_CONTROLLER = None


def _controller():
    global _CONTROLLER
    if _CONTROLLER is None and ThreadpoolController is not None:
        _CONTROLLER = ThreadpoolController()
    return _CONTROLLER


def single_threaded_blas(func):
    """Decorator: call ``func`` with BLAS limited to one thread (re-entrant)."""

    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        c = _controller()
        if c is None:
            return func(*args, **kwargs)
        with c.limit(limits=1, user_api="blas"):
            return func(*args, **kwargs)

    return wrapper
