"""Parameter sweeps over (eps, alpha, gamma) that run in-process or on any executor.

:func:`sweep` maps a function of :class:`~galerkin_rod.Params` over the outer
product of a grid of the dimensionless parameters of eq. (const) and returns a
:class:`SweepResult`: a NumPy array shaped by the grid with its coordinates
attached, plus an explicit record of the points where the function raised.

The same call runs

* in-process (``executor=None``, the default),
* on any :class:`concurrent.futures.Executor`
  (:class:`~concurrent.futures.ThreadPoolExecutor`,
  :class:`~concurrent.futures.ProcessPoolExecutor`), and
* on a dask cluster through ``distributed.Client(...).get_executor()``
  (install the ``dask`` extra: ``pip install "galerkin_rod[dask]"``),

and gives the same array: results are placed by grid index, never by
completion order.  Points are sent to the executor in chunks (``chunksize``)
so that tiny tasks such as :func:`sigma_c_of` are not dominated by the
per-task overhead of the executor.

Picklability
------------
With a process-based executor (``ProcessPoolExecutor``, or dask workers in
other processes) the function and its results travel between processes by
pickling.  Use a module-level function, or an instance of a module-level
class (like :class:`BranchSummary`); lambdas and functions defined inside
other functions cannot be pickled by ``ProcessPoolExecutor`` (dask's
cloudpickle can pickle them, but the module they live in must be importable
on the workers).  :func:`sweep` checks this up front for a
``ProcessPoolExecutor`` and raises ``TypeError``.  Ready-made picklable
functions: :func:`sigma_c_of`, :func:`beta2_of`, :data:`branch_summary_of`.

Examples
--------
>>> import numpy as np
>>> from galerkin_rod.sweep import sweep, sigma_c_of
>>> r = sweep(sigma_c_of, {"eps": [0.05, 0.1], "alpha": 0.2, "gamma": np.linspace(1, 5, 3)})
>>> r.dims, r.values.shape
(('eps', 'gamma'), (2, 3))
>>> round(float(r.sel(eps=0.1, gamma=5.0)), 4)    # Table 1
0.2707
"""
from __future__ import annotations

import concurrent.futures as cf
import itertools
import math
import os
import pickle
import sys
import time
from dataclasses import dataclass, field

import numpy as np

from .params import CANONICAL, Params

__all__ = ["PARAM_NAMES", "sweep", "SweepResult", "SweepError", "TextProgress",
           "sigma_c_of", "beta2_of", "BranchSummary", "branch_summary_of",
           "BRANCH_SUMMARY_FIELDS", "FIRST_NONE", "FIRST_CREASE", "FIRST_ELLIPTICITY"]

#: The sweepable parameters, in the order of the axes of :attr:`SweepResult.values`.
PARAM_NAMES = ("eps", "alpha", "gamma")

#: Target number of chunks per worker when ``chunksize`` is not given
#: (several per worker, so that uneven task costs still balance).
_CHUNKS_PER_WORKER = 4


# --------------------------------------------------------------------------- results
@dataclass(frozen=True)
class SweepError:
    """A grid point at which the swept function raised (or returned a bad value).

    Attributes
    ----------
    index : tuple of int
        Position in the swept axes (:attr:`SweepResult.dims` order).
    params : Params
        The parameters the function was called with.
    message : str
        ``"ExceptionType: message"``.
    """

    index: tuple
    params: Params
    message: str


@dataclass(eq=False)
class SweepResult:
    """The values of a function over a parameter grid, with their coordinates.

    Attributes
    ----------
    values : ndarray of float
        Shape ``tuple(len(coords[d]) for d in dims) + result_shape``; NaN at
        the points listed in :attr:`errors`.
    dims : tuple of str
        Names of the swept axes, a subsequence of ``("eps", "alpha", "gamma")``.
    coords : dict of str -> ndarray
        The 1-D coordinate array of each swept axis.
    fixed : dict of str -> float
        Parameters given as scalars (held fixed, no axis).
    result_shape : tuple of int
        Shape of one function value (``()`` for a number).
    errors : list of SweepError
        Every point at which the function raised, in grid order.
    """

    values: np.ndarray
    dims: tuple
    coords: dict
    fixed: dict = field(default_factory=dict)
    result_shape: tuple = ()
    errors: list = field(default_factory=list)

    @property
    def grid_shape(self):
        """Shape of the swept axes, ``values.shape[:len(dims)]``."""
        return tuple(len(self.coords[d]) for d in self.dims)

    @property
    def ok(self):
        """Boolean array of :attr:`grid_shape`: ``False`` where the function raised."""
        mask = np.ones(self.grid_shape, dtype=bool)
        for e in self.errors:
            mask[e.index] = False
        return mask

    def params_at(self, index):
        """The :class:`Params` at a grid index (tuple over :attr:`dims`)."""
        index = tuple(index)
        if len(index) != len(self.dims):
            raise ValueError(f"index = {index!r} must have {len(self.dims)} entries, one per "
                             f"swept axis {self.dims}")
        values = dict(self.fixed)
        values.update({d: float(self.coords[d][i]) for d, i in zip(self.dims, index)})
        return Params(**values)

    def sel(self, method=None, **selection):
        """Values at given coordinate values, e.g. ``r.sel(eps=0.1, gamma=5.0)``.

        Parameters
        ----------
        method : {None, "nearest"}
            ``None``: each value must be on the grid (to a relative tolerance
            of 1e-12); ``"nearest"``: the closest grid value is taken.
        **selection : float
            Coordinate value for some of ``eps``, ``alpha``, ``gamma``.  A
            fixed (scalar) parameter may be named with its own value.

        Returns
        -------
        ndarray or float
            ``values`` with the selected axes removed (a float when nothing
            is left).

        Raises
        ------
        ValueError
            For an unknown name, or a value that is not on the grid.
        """
        if method not in (None, "nearest"):
            raise ValueError(f"method = {method!r} is not one of None, 'nearest'")
        index = [slice(None)] * len(self.dims)
        for name, value in selection.items():
            if name in self.fixed:
                if not math.isclose(float(value), self.fixed[name], rel_tol=1e-12, abs_tol=0.0):
                    raise ValueError(f"{name} = {value!r} is not the fixed value "
                                     f"{self.fixed[name]!r} of this sweep")
                continue
            if name not in self.dims:
                raise ValueError(f"{name!r} is not a parameter of this sweep; allowed names: "
                                 f"{', '.join(self.dims + tuple(self.fixed))}")
            index[self.dims.index(name)] = self._position(name, float(value), method)
        out = self.values[tuple(index)]
        return float(out) if np.ndim(out) == 0 else out

    def _position(self, name, value, method):
        c = self.coords[name]
        dist = np.abs(c - value)
        i = int(np.argmin(dist))
        if method is None and dist[i] > 1e-12 * max(abs(value), abs(c[i])):
            shown = np.array2string(c, precision=6, threshold=12)
            raise ValueError(f"{name} = {value!r} is not on the grid {shown}; "
                             "pass method='nearest' to take the closest value")
        return i

    def to_json_dict(self):
        """A JSON-serialisable dict (NaN and infinities as ``None``)."""
        def nan_to_none(x):
            if isinstance(x, list):
                return [nan_to_none(v) for v in x]
            return x if math.isfinite(x) else None

        return {"dims": list(self.dims),
                "coords": {d: self.coords[d].tolist() for d in self.dims},
                "fixed": dict(self.fixed),
                "result_shape": list(self.result_shape),
                "values": nan_to_none(np.asarray(self.values, dtype=float).tolist()),
                "errors": [{"index": list(e.index), "params": dict(zip(PARAM_NAMES,
                            e.params.as_tuple())), "message": e.message} for e in self.errors]}


# --------------------------------------------------------------------------- progress
class TextProgress:
    """A text progress bar on a stream (default ``sys.stderr``); callable(done, total).

    Redraws at most every ``interval`` seconds, and always at the end (where
    it writes a newline).
    """

    def __init__(self, stream=None, width=30, interval=0.2, label="sweep"):
        self.stream = stream
        self.width = int(width)
        self.interval = float(interval)
        self.label = label
        self._t0 = None
        self._last = -math.inf

    def __call__(self, done, total):
        now = time.perf_counter()
        if self._t0 is None:
            self._t0 = now
        if done < total and now - self._last < self.interval:
            return
        self._last = now
        frac = done / total if total else 1.0
        n = int(round(self.width * frac))
        stream = sys.stderr if self.stream is None else self.stream
        stream.write(f"\r{self.label} [{'#' * n}{'.' * (self.width - n)}] {done}/{total} "
                     f"({100 * frac:3.0f}%) {now - self._t0:.1f} s")
        if done >= total:
            stream.write("\n")
        stream.flush()


def _progress_callable(progress):
    if progress is None or progress is False:
        return None
    if progress is True:
        return TextProgress()
    if callable(progress):
        return progress
    raise ValueError(f"progress = {progress!r} must be None, True/False or a callable(done, total)")


# --------------------------------------------------------------------------- grid
def _axis(name, value):
    """Validate one grid entry: a float (fixed) or a 1-D float array (an axis)."""
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"grid[{name!r}] = {value!r} is not a number or a 1-D array of numbers") \
            from None
    if a.ndim > 1:
        raise ValueError(f"grid[{name!r}] has shape {a.shape}; expected a scalar (fixed value) "
                         "or a 1-D array")
    if a.ndim == 1 and a.size == 0:
        raise ValueError(f"grid[{name!r}] is empty; give at least one value")
    base = dict(zip(PARAM_NAMES, CANONICAL.as_tuple()))
    for i, v in enumerate(np.atleast_1d(a)):
        try:
            Params(**{**base, name: float(v)})   # the one definition of the admissible ranges
        except ValueError as exc:
            where = f"grid[{name!r}][{i}]" if a.ndim else f"grid[{name!r}]"
            raise ValueError(f"{where}: {exc}") from None
    return a


def _parse_grid(grid):
    if not hasattr(grid, "keys"):
        raise ValueError(f"grid must be a mapping of {', '.join(PARAM_NAMES)} to values, "
                         f"not {type(grid).__name__}")
    unknown = [k for k in grid if k not in PARAM_NAMES]
    missing = [k for k in PARAM_NAMES if k not in grid]
    if unknown or missing:
        what = []
        if unknown:
            what.append(f"unknown {', '.join(map(repr, unknown))}")
        if missing:
            what.append(f"missing {', '.join(map(repr, missing))}")
        raise ValueError(f"grid: {'; '.join(what)}; allowed names (all required, a scalar "
                         f"holds one fixed): {', '.join(PARAM_NAMES)}")
    axes = {name: _axis(name, grid[name]) for name in PARAM_NAMES}
    dims = tuple(n for n in PARAM_NAMES if axes[n].ndim == 1)
    coords = {n: axes[n].copy() for n in dims}
    fixed = {n: float(axes[n]) for n in PARAM_NAMES if axes[n].ndim == 0}
    return dims, coords, fixed


def _points(dims, coords, fixed):
    """Grid indices and Params of the outer product, C order over ``dims``."""
    shape = tuple(len(coords[d]) for d in dims)
    indices = list(itertools.product(*(range(s) for s in shape)))
    params = []
    for idx in indices:
        values = dict(fixed)
        values.update({d: float(coords[d][i]) for d, i in zip(dims, idx)})
        params.append(Params(**values))
    return shape, indices, params


# --------------------------------------------------------------------------- execution
def _evaluate(function, params):
    """Call ``function(params)``; return ``(True, float array)`` or ``(False, message)``."""
    try:
        value = function(params)
        arr = np.asarray(value)
        if arr.dtype == object or not (np.issubdtype(arr.dtype, np.floating)
                                       or np.issubdtype(arr.dtype, np.integer)
                                       or arr.dtype == bool):
            raise TypeError(f"the function returned {type(value).__name__} (dtype {arr.dtype}); "
                            "sweep needs a real number or a fixed-shape real array")
        return True, np.array(arr, dtype=float)
    except Exception as exc:   # recorded per point, never silently
        return False, f"{type(exc).__name__}: {exc}"


def _run_chunk(function, params):
    """Worker task: evaluate a list of Params (module level, hence picklable)."""
    return [_evaluate(function, p) for p in params]


def _worker_count(executor):
    n = getattr(executor, "_max_workers", None)          # concurrent.futures pools
    if n is None and hasattr(executor, "_client"):         # distributed.ClientExecutor
        try:
            n = sum(executor._client.nthreads().values())
        except Exception:                                  # pragma: no cover
            n = None
    return max(1, int(n or os.cpu_count() or 1))


def _check_picklable(function, executor):
    if isinstance(executor, cf.ProcessPoolExecutor):
        try:
            pickle.dumps(function)
        except Exception as exc:
            raise TypeError(
                f"function {function!r} cannot be pickled ({type(exc).__name__}: {exc}); a "
                "ProcessPoolExecutor needs a module-level function or an instance of a "
                "module-level class (see galerkin_rod.sweep: sigma_c_of, beta2_of, "
                "BranchSummary)") from None


def _run(function, params, executor, chunksize, report):
    """Outcomes of ``function`` at every Params, in input order."""
    total = len(params)
    outcomes = [None] * total
    done = 0
    if report:
        report(0, total)
    if executor is None:
        for k, p in enumerate(params):
            outcomes[k] = _evaluate(function, p)
            done += 1
            if report:
                report(done, total)
        return outcomes
    starts = range(0, total, chunksize)
    futures = {executor.submit(_run_chunk, function, params[s:s + chunksize]): s for s in starts}
    try:
        for fut in cf.as_completed(futures):
            s = futures[fut]
            try:
                chunk = fut.result()
            except Exception as exc:
                raise RuntimeError(
                    f"the executor failed on the chunk of points {s}..{s + chunksize - 1} "
                    f"({type(exc).__name__}: {exc}); with process-based executors the function "
                    "must be picklable and importable on the workers") from exc
            outcomes[s:s + len(chunk)] = chunk
            done += len(chunk)
            if report:
                report(done, total)
    finally:
        for fut in futures:
            fut.cancel()
    return outcomes


def _assemble(outcomes, shape, indices, params, dims):
    """Stack outcomes into the result array; inconsistent shapes become errors."""
    good = [o[1] for o in outcomes if o[0]]
    result_shape = good[0].shape if good else ()
    values = np.full(shape + result_shape, np.nan)
    errors = []
    for idx, p, (ok, out) in zip(indices, params, outcomes):
        if ok and out.shape != result_shape:
            ok, out = False, (f"ValueError: the function returned shape {out.shape}, but "
                              f"{result_shape} at the first successful grid point")
        if ok:
            values[idx] = out
        else:
            errors.append(SweepError(tuple(idx), p, out))
    return values, tuple(result_shape), errors


def sweep(function, grid, executor=None, progress=None, chunksize=None):
    """Evaluate ``function(Params)`` over the outer product of a parameter grid.

    Parameters
    ----------
    function : callable(Params) -> float or array_like
        Returns a real number or a real array of the same shape at every point.
        With a process-based executor it must be picklable (a module-level
        function or an instance of a module-level class; see the module
        docstring).  Exceptions it raises are recorded per point in
        :attr:`SweepResult.errors`, with the value NaN there.
    grid : mapping
        ``{"eps": ..., "alpha": ..., "gamma": ...}``, all three required
        (dimensionless, eq. (const)).  A 1-D array makes an axis (order
        eps, alpha, gamma); a scalar holds that parameter fixed and makes no
        axis (it is kept in :attr:`SweepResult.fixed`).  Use a one-element
        array for an axis of length 1.
    executor : concurrent.futures.Executor, optional
        ``None``: in-process, point by point.  Otherwise anything with
        ``submit`` returning :class:`concurrent.futures.Future`:
        ``ThreadPoolExecutor``, ``ProcessPoolExecutor``, or a dask
        ``Client.get_executor()``.  The executor is not shut down.
    progress : None, bool or callable(done, total)
        ``True``: a text bar on stderr (:class:`TextProgress`); a callable is
        called in the calling process with the number of points done.
    chunksize : int, optional
        Points per executor task.  Default: ``ceil(n_points / (4 n_workers))``
        (``n_workers`` from the executor).  Ignored in-process.

    Returns
    -------
    SweepResult
        ``values`` of shape ``grid shape + result shape`` in the axis order
        eps, alpha, gamma, with ``dims``, ``coords``, ``fixed`` and ``errors``.
        The array does not depend on the executor or the chunking.

    Raises
    ------
    ValueError
        If the grid has unknown or missing names, an entry that is not a
        scalar or a non-empty 1-D array, or a value outside the parameter's
        admissible range (the message names the parameter, the value and
        the range); if ``chunksize`` < 1 or ``progress`` is not valid.
    TypeError
        If ``executor`` is a ``ProcessPoolExecutor`` and ``function`` cannot
        be pickled.
    RuntimeError
        If the executor itself fails (e.g. a worker process died); this is
        not a failure of ``function`` and is not recorded per point.
    """
    if not callable(function):
        raise ValueError(f"function = {function!r} is not callable")
    dims, coords, fixed = _parse_grid(grid)
    shape, indices, params = _points(dims, coords, fixed)
    report = _progress_callable(progress)
    if executor is not None:
        if not callable(getattr(executor, "submit", None)):
            raise ValueError(f"executor = {executor!r} has no submit(); pass a "
                             "concurrent.futures.Executor or Client.get_executor()")
        _check_picklable(function, executor)
        if chunksize is None:
            chunksize = math.ceil(len(params) / (_CHUNKS_PER_WORKER * _worker_count(executor)))
        elif int(chunksize) != chunksize or chunksize < 1:
            raise ValueError(f"chunksize = {chunksize!r} is outside the allowed range: "
                             "an integer >= 1")
        chunksize = max(1, int(chunksize))
    outcomes = _run(function, params, executor, chunksize, report)
    values, result_shape, errors = _assemble(outcomes, shape, indices, params, dims)
    return SweepResult(values, dims, coords, fixed, result_shape, errors)


# --------------------------------------------------------------------------- ready-made functions
def sigma_c_of(params):
    """Critical imbalance sigma_c of eq. (sigmac) at ``params`` (picklable).

    In the units of eq. (wtot), whose physical range is [-1, 1]
    (``docs/errata.md``, row 28); ``inf`` where ``gamma = 0``.
    """
    from .analytic import sigma_c
    return float(sigma_c(params.eps, params.alpha, params.gamma))


def beta2_of(params):
    """``beta''(0)`` of the corrected closed form, eq. (bpp) (picklable).

    ``galerkin_rod.pitchfork(params).beta2``; raises ``ValueError``
    at ``gamma = 0`` (no bifurcation), which :func:`sweep` records.
    """
    from .pitchfork import pitchfork
    return pitchfork(params).beta2


#: Codes of the first field of :class:`BranchSummary` results.
FIRST_NONE, FIRST_CREASE, FIRST_ELLIPTICITY = 0.0, 1.0, 2.0
#: Fields of the array returned by :class:`BranchSummary`.
BRANCH_SUMMARY_FIELDS = ("first", "eta_crease", "sigma_crease", "eta_ellipticity",
                         "sigma_ellipticity", "located", "completed")


@dataclass(frozen=True)
class BranchSummary:
    """Picklable callable: which limit the primary branch meets first.

    ``BranchSummary(n_modes)(params)`` traces ``GalerkinRod(params,
    n_modes, surface).branch(**branch_kwargs)`` (which stops at the
    ellipticity event by default) and returns an array with the fields of
    :data:`BRANCH_SUMMARY_FIELDS`:

    ``first``
        :data:`FIRST_CREASE` (1) if the crease event (apical or basal fibre
        stretch reaching zero) comes before the ellipticity event along the
        branch from sigma_c, :data:`FIRST_ELLIPTICITY` (2) if the continuum
        ellipticity limit (:func:`galerkin_rod.continuum.end_at_continuum`) comes first, :data:`FIRST_NONE` (0) if the branch completed
        (``eta_max`` or ``max_steps``) without meeting either.
    ``eta_crease``, ``sigma_crease``, ``eta_ellipticity``, ``sigma_ellipticity``
        The located events (NaN if absent or not converged).
    ``located``
        1 if every crease/ellipticity event on the branch was located to the
        continuation's ``event_tol``, 0 if one was only bracketed (its order
        along the branch, hence ``first``, comes from the brackets; treat
        such a classification as uncertain).
    ``completed``
        1 if the branch status is ``"completed"``, 0 if it failed after an
        event had been located.

    Parameters
    ----------
    n_modes : int
        Galerkin modes (the discrete ellipticity event converges only
        algebraically in ``n_modes``; see ``docs/galerkin.md``).
    surface : {"truncated", "exact"}
    branch_kwargs : dict
        Keyword arguments of :meth:`GalerkinRod.branch`, e.g.
        ``{"sigma_bounds": (-0.5, 0.5)}`` to restrict the imbalance to the
        paper's bound (the default is the physical range (-1, 1) of eq. (wtot),
        ``docs/errata.md``, row 28).

    Raises
    ------
    RuntimeError
        (recorded by :func:`sweep`) if the branch failed before either event,
        with the continuation's stop reason; ``ValueError`` if sigma_c lies
        outside the continuation's ``sigma_bounds``.
    """

    n_modes: int = 16
    surface: str = "truncated"
    branch_kwargs: dict = field(default_factory=dict)

    def __hash__(self):
        return hash((self.n_modes, self.surface, tuple(sorted(self.branch_kwargs.items()))))

    def __call__(self, params):
        from .continuation import ContinuationSettings
        from .galerkin import GalerkinRod
        bounds = self.branch_kwargs.get("sigma_bounds", ContinuationSettings().sigma_bounds)
        sc = sigma_c_of(params)
        if not bounds[0] < sc < bounds[1]:
            raise ValueError(f"sigma_c = {sc!r} is outside sigma_bounds = {tuple(bounds)!r}: "
                             "no branch to trace in that range")
        b = GalerkinRod(params, self.n_modes, surface=self.surface).branch(**self.branch_kwargs)
        # the continuum end of the branch, not the N-mode problem's ellipticity event
        events = [e for e in b.events if e.kind == "crease"
                  or (e.kind == "ellipticity" and not e.discrete)]
        if not events and b.status != "completed":
            raise RuntimeError(f"branch failed before any crease/ellipticity event: "
                               f"{b.stop_reason}")
        first = {"crease": FIRST_CREASE, "ellipticity": FIRST_ELLIPTICITY}[events[0].kind] \
            if events else FIRST_NONE
        out = [first]
        for kind in ("crease", "ellipticity"):
            ev = [e for e in events if e.kind == kind and e.converged]
            out += [ev[0].eta, ev[0].sigma] if ev else [math.nan, math.nan]
        out.append(1.0 if all(e.converged for e in events) else 0.0)
        out.append(1.0 if b.status == "completed" else 0.0)
        return np.array(out, dtype=float)


#: ``BranchSummary(n_modes=16)`` with the default continuation settings.
branch_summary_of = BranchSummary()
