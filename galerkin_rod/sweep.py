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

Failures
--------
Nothing is lost silently.  A point where the function raises (including
``SystemExit``), returns a non-real value or a value of another shape than
the majority is recorded in :attr:`SweepResult.errors` with NaN in the array.
A point whose worker process died (``os._exit``, a signal, a dask
``KilledWorker``) is resubmitted alone (to a fresh process pool when the
given ``ProcessPoolExecutor`` broke) and, if it dies again, recorded as an
error of kind ``"lost"``; every finished point is kept.  If some points
failed :func:`sweep` warns (:class:`SweepWarning`) with their count;
``errors="raise"`` raises :class:`SweepFailure` instead, and so does a sweep
in which every point failed (unless ``errors="ignore"``); the result is
attached to the exception.  A ``ProcessPoolExecutor`` whose worker died is
left broken, as :mod:`concurrent.futures` leaves it; pass a new one to the
next sweep.

Results as labelled arrays: :meth:`SweepResult.to_xarray`,
:meth:`SweepResult.to_pandas` (the ``xarray`` extra); JSON:
:meth:`SweepResult.to_json_dict` (NaN written as in branch files).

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

import collections
import concurrent.futures as cf
import itertools
import math
import os
import pickle
import sys
import warnings
from dataclasses import dataclass, field

import numpy as np

from .branch import _decode, _encode
from .params import CANONICAL, Params

__all__ = ["PARAM_NAMES", "sweep", "SweepResult", "SweepError", "SweepWarning", "SweepFailure",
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
    kind : {"raised", "invalid", "lost"}
        ``"raised"``: the function raised (``SystemExit`` included);
        ``"invalid"``: it returned a non-real value or a value of another
        shape than the majority of the points; ``"lost"``: the worker process
        running the point died, also when the point was resubmitted alone.
    """

    index: tuple
    params: Params
    message: str
    kind: str = "raised"


class SweepWarning(RuntimeWarning):
    """Some points of a sweep failed (their count is in the message)."""


class SweepFailure(RuntimeError):
    """Every point of a sweep failed, or some did with ``errors="raise"``.

    Attributes
    ----------
    result : SweepResult
        The full result (finished points included), so that nothing is lost.
    """

    def __init__(self, message, result):
        super().__init__(message)
        self.result = result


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
        """A strict-JSON-serialisable dict; :meth:`from_json_dict` reads it back.

        Non-finite floats are written as ``{"$float": "nan"}`` (also ``"inf"``,
        ``"-inf"``), the convention of the branch files
        (:mod:`galerkin_rod.branch`), by the same encoder.
        """
        return _encode({
            "dims": list(self.dims),
            "coords": {d: self.coords[d] for d in self.dims},
            "fixed": dict(self.fixed),
            "result_shape": list(self.result_shape),
            "values": np.asarray(self.values, dtype=float),
            "errors": [{"index": list(e.index), "params": dict(zip(PARAM_NAMES, e.params.as_tuple())),
                        "message": e.message, "kind": e.kind} for e in self.errors]})

    @classmethod
    def from_json_dict(cls, data):
        """The :class:`SweepResult` written by :meth:`to_json_dict` (NaN, inf restored)."""
        d = _decode(data)
        dims = tuple(d["dims"])
        coords = {k: np.asarray(d["coords"][k], dtype=float) for k in dims}
        result_shape = tuple(d["result_shape"])
        shape = tuple(len(coords[k]) for k in dims) + result_shape
        values = np.asarray(d["values"], dtype=float).reshape(shape)
        errors = [SweepError(tuple(e["index"]), Params(**e["params"]), e["message"],
                             e.get("kind", "raised")) for e in d["errors"]]
        return cls(values, dims, coords, {k: float(v) for k, v in d["fixed"].items()},
                   result_shape, errors)

    def _result_dims(self, result_dims):
        if result_dims is None:
            return tuple(f"dim_{k}" for k in range(len(self.result_shape)))
        result_dims = tuple(result_dims)
        if len(result_dims) != len(self.result_shape):
            raise ValueError(f"result_dims = {result_dims!r} must have {len(self.result_shape)} "
                             f"names, one per axis of the result shape {self.result_shape}")
        return result_dims

    def to_xarray(self, name="value", result_dims=None, result_coords=None):
        """The values as an :class:`xarray.DataArray` (needs the ``xarray`` extra).

        Parameters
        ----------
        name : str
            Name of the DataArray.
        result_dims : sequence of str, optional
            Names of the axes of one function value (default ``dim_0, ...``).
        result_coords : mapping, optional
            Coordinates of those axes, e.g.
            ``{"field": BRANCH_SUMMARY_FIELDS}`` with ``result_dims=("field",)``.

        Returns
        -------
        xarray.DataArray
            Dims ``dims + result_dims``; the swept coordinates, the fixed
            parameters as scalar coordinates, a boolean coordinate ``ok``
            over the grid (``False`` at the errors, where the value is NaN)
            and ``attrs["n_errors"]``.

        Raises
        ------
        ImportError
            If xarray is not installed (``pip install "galerkin_rod[xarray]"``).
        """
        xr = _optional_import("xarray", "SweepResult.to_xarray")
        rdims = self._result_dims(result_dims)
        coords = {d: self.coords[d] for d in self.dims}
        coords.update(self.fixed)
        coords.update({k: list(v) for k, v in (result_coords or {}).items()})
        da = xr.DataArray(self.values, dims=self.dims + rdims, coords=coords, name=name,
                          attrs={"n_errors": len(self.errors)})
        return da.assign_coords(ok=(self.dims, self.ok))

    def to_pandas(self, columns=None):
        """The values as a pandas object indexed by the swept coordinates.

        Parameters
        ----------
        columns : sequence of str, optional
            Column names for a 1-D result (e.g. :data:`BRANCH_SUMMARY_FIELDS`);
            default ``0, 1, ...``.

        Returns
        -------
        pandas.Series or pandas.DataFrame
            A ``Series`` named ``"value"`` for a scalar result, a ``DataFrame``
            with one column per component for a 1-D result; the index is a
            ``MultiIndex`` over :attr:`dims` in C order (a plain index for one
            swept axis); NaN at the errors; ``attrs["fixed"]`` holds the fixed
            parameters.

        Raises
        ------
        ImportError
            If pandas is not installed (``pip install "galerkin_rod[xarray]"``).
        ValueError
            For results with more than one axis (use :meth:`to_xarray`), a sweep
            without a swept axis, or a wrong number of column names.
        """
        pd = _optional_import("pandas", "SweepResult.to_pandas")
        if len(self.result_shape) > 1:
            raise ValueError(f"to_pandas needs a scalar or 1-D result, this sweep has result shape "
                             f"{self.result_shape}; use to_xarray()")
        if not self.dims:
            raise ValueError("to_pandas needs at least one swept axis (every parameter of this "
                             "sweep is fixed); use values or to_xarray()")
        if len(self.dims) == 1:
            index = pd.Index(self.coords[self.dims[0]], name=self.dims[0])
        else:
            index = pd.MultiIndex.from_product([self.coords[d] for d in self.dims], names=self.dims)
        n = int(np.prod(self.grid_shape))
        if not self.result_shape:
            out = pd.Series(self.values.reshape(n), index=index, name="value")
        else:
            k = self.result_shape[0]
            columns = list(range(k)) if columns is None else list(columns)
            if len(columns) != k:
                raise ValueError(f"got {len(columns)} column names for results of length {k}")
            out = pd.DataFrame(self.values.reshape(n, k), index=index, columns=columns)
        out.attrs["fixed"] = dict(self.fixed)
        return out


def _optional_import(module, what):
    import importlib
    try:
        return importlib.import_module(module)
    except ImportError:
        raise ImportError(f"{what} needs {module}, which is not installed; install the extra: "
                          f'pip install "galerkin_rod[xarray]"') from None


# --------------------------------------------------------------------------- progress
class _Progress:
    """Points done, reported to a tqdm bar or a ``callable(done, total)``."""

    def __init__(self, progress, total):
        self.total, self.done, self.callback, self.bar = total, 0, None, None
        if progress is None or progress is False:
            return
        if progress is True:
            try:
                from tqdm import tqdm
            except ImportError:          # tqdm is optional: no bar without it
                return
            # disable=None: quiet when stderr is not a terminal
            self.bar = tqdm(total=total, desc="sweep", unit="point", file=sys.stderr,
                            disable=None, leave=True)
        elif callable(progress):
            self.callback = progress
            progress(0, total)
        else:
            raise ValueError(f"progress = {progress!r} must be None, True/False or a "
                             "callable(done, total)")

    def update(self, n):
        self.done += n
        if self.bar is not None:
            self.bar.update(n)
        if self.callback is not None:
            self.callback(self.done, self.total)

    def close(self):
        if self.bar is not None:
            self.bar.close()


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
    """Call ``function(params)``: ``(True, float array)`` or ``(kind, message)``.

    ``kind`` is ``"raised"`` or ``"invalid"`` (see :class:`SweepError`).
    ``SystemExit`` (``sys.exit`` in the function) is recorded like any
    exception; ``KeyboardInterrupt`` stops the sweep.
    """
    try:
        value = function(params)
    except SystemExit as exc:
        return "raised", f"SystemExit: the function called sys.exit({exc.code!r})"
    except Exception as exc:   # recorded per point, never silently
        return "raised", f"{type(exc).__name__}: {exc}"
    try:
        arr = np.asarray(value)
        ok = arr.dtype != object and (np.issubdtype(arr.dtype, np.floating)
                                      or np.issubdtype(arr.dtype, np.integer) or arr.dtype == bool)
        if ok:
            return True, np.array(arr, dtype=float)
        why = f"the function returned {type(value).__name__} (dtype {arr.dtype})"
    except Exception as exc:
        why = f"the function returned {type(value).__name__} ({type(exc).__name__}: {exc})"
    return "invalid", f"TypeError: {why}; sweep needs a real number or a fixed-shape real array"


def _run_chunk(function, params, attempt=0):
    """Worker task: evaluate a list of Params (module level, hence picklable).

    ``attempt`` is unused by the evaluation; it makes a resubmitted task differ
    from the one that was lost (dask names tasks by their arguments and would
    otherwise hand back the failed one).
    """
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


def _reason(exc):
    if isinstance(exc, cf.BrokenExecutor):
        return f"{type(exc).__name__}: a worker process died (os._exit, a signal, out of memory)"
    text = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
    if len(text) > 200 and ". " in text:    # e.g. dask's KilledWorker: its first sentence
        text = text[:text.index(". ") + 1]
    return f"{type(exc).__name__}: {text}"


#: Marks an outcome whose point was lost with its worker (see :func:`_run`).
_LOST = "lost"


def _fresh_pool(template, n_workers):
    """A new ProcessPoolExecutor configured like ``template`` (which broke)."""
    kwargs = {}
    if getattr(template, "_max_tasks_per_child", None) is not None:
        kwargs["max_tasks_per_child"] = template._max_tasks_per_child
    return cf.ProcessPoolExecutor(max_workers=n_workers,
                                  mp_context=getattr(template, "_mp_context", None),
                                  initializer=getattr(template, "_initializer", None),
                                  initargs=getattr(template, "_initargs", ()), **kwargs)


def _windowed_pass(function, params, ks, make_executor, width, outcomes, progress, attempt):
    """Run the points ``ks`` one per task, at most ``width`` in flight at a time.

    Finished points go into ``outcomes``.  The points whose task failed (at
    most ``width`` per failure, one of them the culprit) are returned as
    suspects ``{k: reason}``.  ``make_executor()`` returns ``(executor, own)``:
    an executor of our own (a fresh process pool) is replaced when it breaks
    and shut down; a borrowed one (e.g. dask, which restarts dead workers
    itself) is used throughout.
    """
    pending, suspects = collections.deque(ks), {}
    while pending:
        ex, own = make_executor()
        inflight, broken = {}, False
        try:
            while (pending or inflight) and not broken:
                while pending and len(inflight) < width and not broken:
                    k = pending.popleft()
                    try:
                        inflight[ex.submit(_run_chunk, function, [params[k]], attempt)] = k
                    except Exception as exc:
                        suspects[k] = _reason(exc)
                        broken = isinstance(exc, cf.BrokenExecutor)
                if not inflight:
                    continue
                done, _ = cf.wait(inflight, return_when=cf.FIRST_COMPLETED)
                for fut in done:
                    k = inflight.pop(fut)
                    try:
                        outcomes[k] = fut.result()[0]
                        progress.update(1)
                    except Exception as exc:   # worker died (BrokenProcessPool, KilledWorker)
                        suspects[k] = _reason(exc)
                        broken = broken or isinstance(exc, cf.BrokenExecutor)
            for fut, k in inflight.items():    # the pool broke under them
                exc = fut.exception()          # waits until the pool has said
                if exc is None:
                    outcomes[k] = fut.result()[0]
                    progress.update(1)
                else:
                    suspects[k] = _reason(exc)
        finally:
            if own:
                ex.shutdown(wait=True, cancel_futures=True)
        if broken and not own:                 # a borrowed executor that broke: give up
            suspects.update({k: "the executor broke before this point could be resubmitted"
                             for k in pending})
            break
    return suspects


def _resubmit(function, params, lost, executor, outcomes, progress):
    """Rerun the lost points one per task; return those lost again ``{k: reason}``.

    First with as many points in flight as there are workers (in fresh pools of
    the same size when the executor is a ``ProcessPoolExecutor``, which is
    unusable once a worker died; on the executor itself otherwise, e.g. dask),
    then the points that failed there once more each alone, so that the points
    that happened to share a dying pool or worker with the culprit are kept and
    only the culprit is recorded.
    """
    n = _worker_count(executor)
    if isinstance(executor, cf.ProcessPoolExecutor):
        def pool_of(size):
            return lambda: (_fresh_pool(executor, size), True)
        wide, alone = pool_of(n), pool_of(1)
    else:
        wide = alone = lambda: (executor, False)
    suspects = _windowed_pass(function, params, sorted(lost), wide, n, outcomes, progress, 1)
    if suspects and n > 1:
        suspects = _windowed_pass(function, params, sorted(suspects), alone, 1, outcomes,
                                  progress, 2)
    return suspects


def _run(function, params, executor, chunksize, progress, resubmit):
    """Outcomes of ``function`` at every Params, in input order.

    An outcome is ``(True, array)`` or ``(kind, message)`` with ``kind`` one
    of ``"raised"``, ``"invalid"`` and, for a point whose worker died, ``_LOST``.
    """
    total = len(params)
    outcomes = [None] * total
    if executor is None:
        for k, p in enumerate(params):
            outcomes[k] = _evaluate(function, p)
            progress.update(1)
        return outcomes
    lost, futures = {}, {}
    try:
        for s in range(0, total, chunksize):
            n = len(params[s:s + chunksize])
            try:
                futures[executor.submit(_run_chunk, function, params[s:s + chunksize])] = (s, n)
            except Exception as exc:          # e.g. BrokenProcessPool: a worker already died
                lost.update({k: _reason(exc) for k in range(s, s + n)})
        for fut in cf.as_completed(futures):
            s, n = futures[fut]
            try:
                chunk = fut.result()
            except Exception as exc:          # the worker died, or the chunk did not travel
                lost.update({k: _reason(exc) for k in range(s, s + n)})
                continue
            outcomes[s:s + n] = chunk
            progress.update(n)
    finally:
        for fut in futures:
            fut.cancel()
    if lost and resubmit:
        first = lost
        again = _resubmit(function, params, lost, executor, outcomes, progress)
        lost = {k: f"{first[k]}; resubmitted alone, lost again"
                   + ("" if why == first[k] else f" ({why})") for k, why in again.items()}
    for k, why in lost.items():
        outcomes[k] = (_LOST, why)
    return outcomes


def _assemble(outcomes, shape, indices, params, dims):
    """Stack outcomes into the result array; inconsistent shapes become errors.

    The result shape is the one most of the successful points returned (the
    first of them on a tie), so one odd point cannot condemn the others.
    """
    counts = collections.Counter(o[1].shape for o in outcomes if o[0] is True)
    result_shape = max(counts, key=counts.get) if counts else ()
    n_good = counts.get(result_shape, 0)
    values = np.full(shape + result_shape, np.nan)
    errors = []
    for idx, p, (ok, out) in zip(indices, params, outcomes):
        if ok is True and out.shape != result_shape:
            ok, out = "invalid", (
                f"ValueError: the function returned shape {out.shape}, but {result_shape} at "
                f"{n_good} of {sum(counts.values())} successful grid points")
        if ok is True:
            values[idx] = out
        else:
            errors.append(SweepError(tuple(idx), p, out, ok))
    return values, tuple(result_shape), errors


_ERRORS = ("warn", "raise", "ignore")


def _failure_summary(errors, total):
    first = errors[0]
    where = ", ".join(f"{k}={v:g}" for k, v in zip(PARAM_NAMES, first.params.as_tuple()))
    kinds = collections.Counter(e.kind for e in errors)
    what = ", ".join(f"{n} {k}" for k, n in sorted(kinds.items()))
    return (f"{len(errors)} of {total} sweep points failed ({what}; NaN there, details in "
            f"SweepResult.errors); first at ({where}): {first.message}")


def sweep(function, grid, executor=None, progress=None, chunksize=None, errors="warn",
          resubmit=True):
    """Evaluate ``function(Params)`` over the outer product of a parameter grid.

    Parameters
    ----------
    function : callable(Params) -> float or array_like
        Returns a real number or a real array of the same shape at every point.
        With a process-based executor it must be picklable (a module-level
        function or an instance of a module-level class; see the module
        docstring).  Exceptions it raises (``SystemExit`` included) are
        recorded per point in :attr:`SweepResult.errors`, with the value NaN
        there.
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
        ``True``: a tqdm bar on stderr, quiet when stderr is not a terminal
        (needs the ``progress`` extra, ``pip install tqdm``; without tqdm
        there is no bar); a callable is called in the calling process with
        the number of points done.
    chunksize : int, optional
        Points per executor task.  Default: ``ceil(n_points / (4 n_workers))``
        (``n_workers`` from the executor).  Ignored in-process.
    errors : {"warn", "raise", "ignore"}
        What to do when some points failed: warn with their count
        (:class:`SweepWarning`), raise :class:`SweepFailure`, or only record
        them.  When every point failed, ``"warn"`` and ``"raise"`` raise
        :class:`SweepFailure`.
    resubmit : bool
        Rerun, once and each alone, the points whose worker died (their
        chunk is lost with it), in fresh pools if the ``ProcessPoolExecutor``
        broke.  Safe for functions without side effects (all the ready-made
        ones); pass ``False`` to record such points as lost right away.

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
        the range); if ``chunksize`` < 1, ``progress`` or ``errors`` is not valid.
    TypeError
        If ``executor`` is a ``ProcessPoolExecutor`` and ``function`` cannot
        be pickled.
    SweepFailure
        If every point failed (unless ``errors="ignore"``), or any point with
        ``errors="raise"``; ``exc.result`` holds the :class:`SweepResult`.

    Warns
    -----
    SweepWarning
        With ``errors="warn"``, if some (not all) points failed.
    """
    if not callable(function):
        raise ValueError(f"function = {function!r} is not callable")
    if errors not in _ERRORS:
        raise ValueError(f"errors = {errors!r} is not one of {', '.join(map(repr, _ERRORS))}")
    dims, coords, fixed = _parse_grid(grid)
    shape, indices, params = _points(dims, coords, fixed)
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
    bar = _Progress(progress, len(params))
    try:
        outcomes = _run(function, params, executor, chunksize, bar, bool(resubmit))
    finally:
        bar.close()
    values, result_shape, errs = _assemble(outcomes, shape, indices, params, dims)
    result = SweepResult(values, dims, coords, fixed, result_shape, errs)
    if errs and errors != "ignore":
        message = _failure_summary(errs, len(params))
        if errors == "raise" or len(errs) == len(params):
            raise SweepFailure(message + ("" if errors == "raise" else
                                          "; nothing succeeded"), result)
        warnings.warn(message + "; pass errors='raise' to raise or errors='ignore' to only "
                      "record them", SweepWarning, stacklevel=2)
    return result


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
        from .rods import GalerkinRod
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
