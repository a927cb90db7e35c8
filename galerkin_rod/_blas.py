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
import sys
import threading

try:  # pragma: no cover - exercised when threadpoolctl is installed
    from threadpoolctl import ThreadpoolController
except ImportError:  # pragma: no cover
    ThreadpoolController = None

_LIBS = None
_STATE = threading.local()
#: Modules that load a BLAS of their own (scipy's wheels bundle an OpenBLAS besides numpy's):
#: the controllers are looked up again when one of them has been imported since the last look,
#: since the first call of the library no longer imports scipy.linalg (its LU, under two
#: threads on two loaded cores, then ran 10-20 times slower).
BLAS_MODULES = ("scipy.linalg",)


def _blas_libs():
    """The BLAS library controllers of threadpoolctl, or ``[]``; looked up once, and again
    after a module of :data:`BLAS_MODULES` has been imported."""
    global _LIBS
    key = tuple(m in sys.modules for m in BLAS_MODULES)
    if _LIBS is None or _LIBS[0] != key:
        _LIBS = (key, [] if ThreadpoolController is None else list(
            ThreadpoolController().select(user_api="blas").lib_controllers))
    return _LIBS[1]


def _limit(saved):
    """Set every BLAS library not yet in ``saved`` (filepath -> (controller, threads)) to one
    thread, recording its count."""
    for lib in _blas_libs():
        if lib.filepath not in saved:
            n = lib.get_num_threads()
            saved[lib.filepath] = (lib, n)
            if n != 1:
                lib.set_num_threads(1)


def refresh():
    """Inside a :func:`single_threaded_blas` call: limit a BLAS loaded since it began (call
    after a lazy ``import scipy.linalg``); elsewhere nothing."""
    saved = getattr(_STATE, "saved", None)
    if saved is not None and (_LIBS is None or
                              _LIBS[0] != tuple(m in sys.modules for m in BLAS_MODULES)):
        _limit(saved)


def single_threaded_blas(func):
    """Decorator: call ``func`` with BLAS limited to one thread (re-entrant).

    Only the outermost decorated call in a thread switches the thread count
    (a direct ``set_num_threads`` on each BLAS library, about a microsecond,
    instead of a full ``threadpool_limits`` context); nested calls run as
    they are, except that a BLAS loaded since the outermost call began (a lazy
    ``import scipy.linalg``) is limited too (:func:`refresh`).  The previous
    counts are restored on exit.
    """

    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        if getattr(_STATE, "saved", None) is not None:
            refresh()
            return func(*args, **kwargs)
        saved = {}
        _limit(saved)
        _STATE.saved = saved
        try:
            return func(*args, **kwargs)
        finally:
            _STATE.saved = None
            for lib, n in saved.values():
                if n != 1:
                    lib.set_num_threads(n)

    return wrapper
