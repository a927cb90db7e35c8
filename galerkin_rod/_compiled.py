"""The optional compiled path: :mod:`galerkin_rod._kernels` compiled by numba.

numba is an optional extra (``pip install "galerkin_rod[fast]"``).  Nothing
here is imported until a compiled kernel is first asked for, so
``import galerkin_rod`` never imports numba.  The kernels are compiled from
the very functions the interpreter runs (``numba.extending.register_jitable``
for the helpers, ``numba.njit`` for the two entry points; only the Cauchy
sums of the jet have a loop form for the compiler, ``_kernels.jet_conv_loops``,
tested equal), with
``cache=True``: the first call in a fresh installation compiles (a few
seconds), later processes load the machine code from ``__pycache__``.

Set the environment variable ``GALERKIN_ROD_JIT=0`` to disable the compiled
path everywhere (``compiled="auto"`` then means interpreted).
"""
from __future__ import annotations

import os
import threading
import time
import warnings
from types import SimpleNamespace

__all__ = ["available", "kernels", "ENV", "CompileFailed", "CompileNotice"]

#: environment variable that disables the compiled path when set to "0"
ENV = "GALERKIN_ROD_JIT"

_lock = threading.Lock()
_state = {}


class CompileFailed(ImportError):
    """numba could not compile a kernel (e.g. an untested numba/numpy pair).

    With ``compiled="auto"`` the caller falls back to the interpreted path
    (a RuntimeWarning says so once, and the compiled path stays off for the
    process); with ``compiled=True`` it is raised.
    """


class CompileNotice(UserWarning):
    """A kernel's first call compiled it (it took more than ``NOTICE_SECONDS``); the
    machine code is cached, so later processes load it instead."""


#: a first call slower than this is announced by a :class:`CompileNotice`
NOTICE_SECONDS = 2.0


def _guarded(name, dispatcher):
    """``dispatcher`` that turns numba's compile errors into :class:`CompileFailed` and
    announces a slow first call (a compilation) by a :class:`CompileNotice`."""
    from numba.core.errors import NumbaError
    untimed = [True]           # the first call has not run yet

    def call(*args):
        if "failed" in _state:
            raise CompileFailed(_state["failed"])
        try:
            if not untimed[0]:
                return dispatcher(*args)
            untimed[0] = False
            start = time.perf_counter()
            out = dispatcher(*args)
            spent = time.perf_counter() - start
            if spent > NOTICE_SECONDS:
                warnings.warn(f"galerkin_rod compiled its numba kernel {name} in {spent:.0f} s "
                              "(once: the machine code is cached for later processes; "
                              f"{ENV}=0 disables the compiled path)", CompileNotice,
                              stacklevel=3)
            return out
        except NumbaError as exc:
            why = f"numba could not compile {name} ({type(exc).__name__}: {exc})"
            with _lock:
                first = "failed" not in _state
                _state["failed"] = why
            if first:
                warnings.warn(f"{why}; galerkin_rod uses the interpreted path", RuntimeWarning,
                              stacklevel=3)
            raise CompileFailed(why) from exc

    return call


def _load():
    from numba import njit
    from numba.extending import overload, register_jitable

    from . import _kernels as K
    for helper in (K.monomials, K.powers, K.bilinear, K.jet_commit, K._grid_monomials,
                   K._maxabs, K._residual, K._lu_factor, K._lu_solve):
        register_jitable(helper)
    overload(K.jet_conv)(lambda YL, YR, k: K.jet_conv_loops)
    return SimpleNamespace(**{name: _guarded(name, njit(cache=True, nogil=True)(getattr(K, name)))
                              for name in ("series_recursion", "newton_targets")})


def kernels(required=False):
    """The compiled kernels (``series_recursion``, ``newton_targets``), or ``None``.

    ``None`` when numba is not installed, ``GALERKIN_ROD_JIT=0``, or a kernel
    failed to compile earlier in this process; with ``required=True`` those
    raise ImportError (or :class:`CompileFailed`) instead, naming the fix.
    """
    if os.environ.get(ENV, "1").strip() == "0":
        if required:
            raise ImportError(f"compiled=True but the compiled path is disabled by {ENV}=0")
        return None
    with _lock:
        if "ns" not in _state:
            try:
                _state["ns"] = _load()
            except ImportError as exc:
                _state["ns"] = None
                _state["error"] = exc
    if _state["ns"] is None and required:
        raise ImportError("compiled=True needs numba: pip install \"galerkin_rod[fast]\" "
                          f"({_state['error']})")
    if "failed" in _state:                 # a kernel did not compile: off for this process
        if required:
            raise CompileFailed(_state["failed"])
        return None
    return _state["ns"]


def available():
    """Whether the compiled path can be used (numba importable, not disabled)."""
    return kernels() is not None
