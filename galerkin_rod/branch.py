"""Branches of equilibria as data: :class:`Event`, :class:`Branch` and their file format.

A :class:`Branch` is what :func:`galerkin_rod.continuation.trace_branch`
returns: one row per accepted continuation point, in traced order, plus the
special points (:class:`Event`) found along it.

File format ``galerkin_rod.branch``, version 1
----------------------------------------------
:meth:`Branch.save` writes a NumPy ``.npz`` archive (a zip of ``.npy``
files) with ``allow_pickle=False``, so it can be read by any ``.npy``
reader without executing code.  Entries:

================== ============== ==========================================
key                dtype, shape   content
================== ============== ==========================================
``header``         str, ()        JSON document, see below
``sigma``          float64, (N,)  apico-basal imbalance sigma of each point
``eta``            float64, (N,)  amplitude eta of each point
``solutions``      float64, (N,n) discrete unknowns a of each point
``n_negative``     int64, (N,)    number of negative Hessian eigenvalues
``stable``         bool, (N,)     ``n_negative == 0``
``event_value_K``  float64, (N,)  values of the K-th event test function
                                  (K = position in ``header.event_value_kinds``)
``event_solutions`` float64, (E,n) solutions a of the events that have one
================== ============== ==========================================

``header`` is a JSON object with keys ``format`` (``"galerkin_rod.branch"``),
``version`` (``1``), ``status``, ``stop_reason``, ``metadata`` (free-form
JSON), ``event_value_kinds`` (list of str) and ``events`` (list of objects
with ``kind, eta, sigma, message, bracket, converged, index``,
``solution_row`` (the row of ``event_solutions`` or ``null``), ``discrete``,
``eta_error`` and ``sigma_error``; files without the last three read as
discrete events without error bars).  Non-finite
floats, which strict JSON cannot hold, are written as ``{"$float": "inf"}``
(also ``"-inf"``, ``"nan"``).  Tuples in the metadata come back as lists.
"""
from __future__ import annotations

import dataclasses
import json
import math
import os
import tempfile
import zipfile
from dataclasses import dataclass, field

import numpy as np

__all__ = ["Event", "Branch", "FORMAT_NAME", "FORMAT_VERSION", "EVENT_KINDS", "STATUSES"]

#: Name and version written into every branch file.
FORMAT_NAME = "galerkin_rod.branch"
FORMAT_VERSION = 1
#: Event kinds produced by the continuation itself; discretizations may add
#: their own (``"crease"``, ``"ellipticity"``, ...).
EVENT_KINDS = ("bifurcation", "fold", "stability", "stop")
#: ``Branch.status`` values: ``"completed"`` (the requested end was reached: ``eta_max``, a
#: sigma bound or a ``stop_at`` event) and the ways a branch is cut short (``stop_reason``
#: says where): the step limit, a step below ``ds_min``, a corrector that found no
#: equilibrium; and ``"unresolved"``: the branch has no continuum meaning beyond its last point
#: (the basis does not resolve it, :func:`galerkin_rod.continuum.cut_unresolved`, or the
#: continuum end could not be located, :func:`galerkin_rod.continuum.end_at_continuum`).
#: Files written before version 0.1.0 may hold ``"failed"``.
STATUSES = ("completed", "max_steps", "step_too_small", "corrector_failed", "unresolved")

_ARRAY_KEYS = ("sigma", "eta", "solutions", "n_negative", "stable")


def _same_float(x, y):
    return (x == y) or (math.isnan(x) and math.isnan(y))


@dataclass(eq=False)
class Event:
    """A special point on a branch.

    Attributes
    ----------
    kind : str
        ``"bifurcation"``, ``"fold"``, ``"stability"``, ``"stop"`` or the name
        of a discretization's test function (``"crease"``, ...).
    eta : float
        Amplitude at the event (NaN if it could not be located).
    sigma : float
        Apico-basal imbalance at the event (NaN if unknown).
    message : str
        What happened, in words (for ``"stop"``: the stop reason).
    bracket : tuple of float
        ``(eta_lo, eta_hi)`` interval known to contain the event; its width is
        the location error bound (``<= event_tol`` when ``converged``).
    converged : bool
        Whether the location converged to the requested tolerance.
    a : ndarray or None
        The equilibrium at the event (a converged solution), if any.
    index : int
        Index of the branch point preceding the event (-1 if not applicable).
    discrete : bool
        True for an event of the discrete (N-mode) problem, located on it to
        ``bracket``; False for an event of the continuum problem.
    eta_error, sigma_error : float
        Bounds on the distance of ``eta`` and ``sigma`` from the continuum
        event (NaN where no estimate was made; a discrete event that has no
        continuum counterpart, such as the N-mode loss of ellipticity, has
        none).
    """

    kind: str
    eta: float
    sigma: float
    message: str = ""
    bracket: tuple = (math.nan, math.nan)
    converged: bool = False
    a: np.ndarray | None = None
    index: int = -1
    discrete: bool = True
    eta_error: float = math.nan
    sigma_error: float = math.nan

    def __post_init__(self):
        self.eta = float(self.eta)
        self.sigma = float(self.sigma)
        self.bracket = (float(self.bracket[0]), float(self.bracket[1]))
        self.converged = bool(self.converged)
        self.index = int(self.index)
        self.discrete = bool(self.discrete)
        self.eta_error = float(self.eta_error)
        self.sigma_error = float(self.sigma_error)
        if self.a is not None:
            self.a = np.array(self.a, dtype=float)

    def __eq__(self, other):
        if not isinstance(other, Event):
            return NotImplemented
        same_a = (self.a is None and other.a is None) or (
            self.a is not None and other.a is not None and np.array_equal(self.a, other.a))
        return (self.kind == other.kind and _same_float(self.eta, other.eta)
                and _same_float(self.sigma, other.sigma) and self.message == other.message
                and all(map(_same_float, self.bracket, other.bracket))
                and self.converged == other.converged and self.index == other.index and same_a
                and self.discrete == other.discrete and _same_float(self.eta_error, other.eta_error)
                and _same_float(self.sigma_error, other.sigma_error))

    def mirrored(self, symmetry):
        """The event on the mirrored (-eta) branch; see :meth:`Branch.mirrored`."""
        a = None if self.a is None else np.asarray(symmetry(self.a), dtype=float)
        return Event(self.kind, -self.eta, self.sigma, self.message,
                     (-self.bracket[1], -self.bracket[0]), self.converged, a, self.index,
                     self.discrete, self.eta_error, self.sigma_error)


@dataclass(eq=False)
class Branch:
    """A traced branch of equilibria (a table with one row per point).

    Attributes
    ----------
    sigma, eta : ndarray, shape (N,)
        Apico-basal imbalance and amplitude ``eta = amplitude(a)``, traced order.
    solutions : ndarray, shape (N, n)
        Discrete unknowns ``a`` (converged equilibria only).
    n_negative : ndarray of int, shape (N,)
        Number of negative eigenvalues of the Hessian ``d^2 E`` (Morse index).
    stable : ndarray of bool, shape (N,)
        ``n_negative == 0``.
    event_values : dict of str -> ndarray, shape (N,)
        Values of each event test function at each point (NaN where undefined).
    events : list of Event
        Special points in traced order (the last one is the ``"stop"`` event).
    metadata : dict
        JSON-serialisable description (params, n_modes, surface, settings,
        library version, ...).
    status : str
        One of :data:`STATUSES`: ``"completed"`` (the requested end was
        reached) or why the branch was cut short (``"max_steps"``,
        ``"step_too_small"``, ``"corrector_failed"``; see ``stop_reason``).
    stop_reason : str
        Why the continuation stopped.

    Raises
    ------
    ValueError
        If the array shapes are inconsistent.
    """

    sigma: np.ndarray
    eta: np.ndarray
    solutions: np.ndarray
    n_negative: np.ndarray
    stable: np.ndarray
    event_values: dict = field(default_factory=dict)
    events: list = field(default_factory=list)
    metadata: dict = field(default_factory=dict)
    status: str = "completed"
    stop_reason: str = ""

    def __post_init__(self):
        self.sigma = np.asarray(self.sigma)
        self.eta = np.asarray(self.eta)
        self.solutions = np.asarray(self.solutions)
        self.n_negative = np.asarray(self.n_negative)
        self.stable = np.asarray(self.stable)
        npts = self.sigma.shape[0] if self.sigma.ndim == 1 else -1
        checks = [("sigma", self.sigma, 1), ("eta", self.eta, 1), ("solutions", self.solutions, 2),
                  ("n_negative", self.n_negative, 1), ("stable", self.stable, 1)]
        checks += [(f"event_values[{k!r}]", np.asarray(v), 1) for k, v in self.event_values.items()]
        for name, arr, ndim in checks:
            if arr.ndim != ndim or arr.shape[0] != npts:
                raise ValueError(
                    f"Branch.{name} has shape {arr.shape}; expected {ndim}-D with "
                    f"{max(npts, 0)} rows (the length of Branch.sigma)")
        self.event_values = {str(k): np.asarray(v) for k, v in self.event_values.items()}
        self.events = list(self.events)
        self.metadata = dict(self.metadata)

    def __len__(self):
        return int(self.sigma.shape[0])

    @property
    def size(self):
        """Number of unknowns ``n`` per point."""
        return int(self.solutions.shape[1])

    def events_of(self, kind):
        """The events of one kind, in traced order."""
        return [e for e in self.events if e.kind == kind]

    # ------------------------------------------------------------------ symmetry
    def mirrored(self, symmetry, amplitude=None):
        """The branch obtained by the Z2 symmetry sending eta to -eta.

        Parameters
        ----------
        symmetry : callable
            ``a -> S a``, e.g. ``d.symmetry`` of the discretization.
        amplitude : callable, optional
            ``a -> eta``; if given, it is used to check that ``S`` really maps
            each point's eta to -eta (to 1e-10 relative).

        Returns
        -------
        Branch
            Solutions ``S a``, ``eta -> -eta``, same sigma and stability;
            events mirrored likewise.  Event test values are copied, which
            assumes the test functions are Z2 invariant (true for physical
            criteria such as creasing or loss of ellipticity).

        Raises
        ------
        ValueError
            If ``amplitude`` is given and the map does not negate eta.
        """
        sol = np.array([np.asarray(symmetry(a), dtype=float) for a in self.solutions])
        sol = sol.reshape(self.solutions.shape)
        if amplitude is not None and len(self):
            new_eta = np.array([float(amplitude(a)) for a in sol])
            scale = max(1.0, float(np.max(np.abs(self.eta))))
            err = float(np.max(np.abs(new_eta + self.eta)))
            if err > 1e-10 * scale:
                raise ValueError(
                    f"symmetry does not map eta to -eta: max |amplitude(S a) + eta| = {err:.3g} "
                    f"(allowed 1e-10 * {scale:g}); pass the Z2 map of this discretization")
        return Branch(self.sigma.copy(), -self.eta, sol, self.n_negative.copy(), self.stable.copy(),
                      {k: v.copy() for k, v in self.event_values.items()},
                      [e.mirrored(symmetry) for e in self.events],
                      dict(self.metadata, mirrored=True), self.status, self.stop_reason)

    # ------------------------------------------------------------- interpolation
    def at(self, eta):
        """Linear interpolation ``(sigma, a)`` at amplitude ``eta``.

        Uses the first step of the branch whose eta interval contains ``eta``
        (the branch need not be monotone in eta; the first crossing wins).

        Raises
        ------
        ValueError
            If ``eta`` lies outside the traced range.
        """
        eta = float(eta)
        e = self.eta
        for i in range(len(self) - 1):
            lo, hi = sorted((e[i], e[i + 1]))
            if lo <= eta <= hi and hi > lo:
                t = (eta - e[i]) / (e[i + 1] - e[i])
                return ((1 - t) * self.sigma[i] + t * self.sigma[i + 1],
                        (1 - t) * self.solutions[i] + t * self.solutions[i + 1])
            if lo == hi == eta:
                return float(self.sigma[i]), self.solutions[i].copy()
        rng = (float(e.min()), float(e.max())) if len(self) else (math.nan, math.nan)
        raise ValueError(f"eta = {eta!r} is outside the traced range [{rng[0]:g}, {rng[1]:g}]")

    # ----------------------------------------------------------------------- I/O
    def save(self, path):
        """Write the branch to ``path`` (format ``galerkin_rod.branch`` v1, see module doc).

        The file is written exactly at ``path`` (no ``.npz`` is appended), and
        atomically: into a temporary file in the same directory, then renamed
        over ``path`` (:func:`os.replace`), so an interrupted save never leaves
        a truncated branch file and never destroys an older file at ``path``.

        Raises
        ------
        ValueError
            If the metadata is not JSON serialisable.
        OSError
            If the directory of ``path`` is missing or not writable.
        """
        kinds = list(self.event_values)
        arrays = {k: getattr(self, k) for k in _ARRAY_KEYS}
        arrays.update({f"event_value_{i}": self.event_values[k] for i, k in enumerate(kinds)})
        rows, events = [], []
        for e in self.events:
            row = None
            if e.a is not None:
                row = len(rows)
                rows.append(e.a)
            events.append({"kind": e.kind, "eta": e.eta, "sigma": e.sigma, "message": e.message,
                           "bracket": list(e.bracket), "converged": e.converged,
                           "index": e.index, "solution_row": row, "discrete": e.discrete,
                           "eta_error": e.eta_error, "sigma_error": e.sigma_error})
        n = self.solutions.shape[1]
        arrays["event_solutions"] = (np.array(rows, dtype=float).reshape(len(rows), n)
                                     if rows else np.zeros((0, n)))
        header = {"format": FORMAT_NAME, "version": FORMAT_VERSION, "status": self.status,
                  "stop_reason": self.stop_reason, "metadata": self.metadata,
                  "event_value_kinds": kinds, "events": events}
        try:
            text = json.dumps(_encode(header), allow_nan=False)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"Branch.metadata cannot be saved as JSON: {exc}") from None
        _atomic_write(path, lambda fh: np.savez_compressed(fh, header=np.array(text), **arrays))

    @classmethod
    def load(cls, path):
        """Read a branch written by :meth:`save` (``allow_pickle=False``).

        Raises
        ------
        FileNotFoundError
            If there is no file at ``path``.
        ValueError
            Naming the file and the problem: ``"not a branch file"`` if it is
            not a zip archive (text, random bytes, a pickle), or it is
            truncated, a foreign ``.npz``, has an unsupported format version
            or lacks entries.
        """
        where = os.fspath(path)
        if not os.path.exists(where):
            raise FileNotFoundError(2, "no branch file", where)
        if os.path.isfile(where) and not zipfile.is_zipfile(where):
            with open(where, "rb") as fh:
                npy = fh.read(6) == b"\x93NUMPY"
            what = "a single .npy array" if npy else "not a zip archive"
            raise ValueError(f"{where}: not a branch file ({what}; a galerkin_rod branch is the "
                             ".npz zip archive that Branch.save writes)")
        try:
            z = np.load(path, allow_pickle=False)
        except Exception as exc:  # zipfile/zlib/EOF/pickle errors all mean "unreadable"
            raise ValueError(f"{where}: not a readable galerkin_rod branch file "
                             f"(.npz expected; {type(exc).__name__}: {exc})") from None
        if not isinstance(z, np.lib.npyio.NpzFile):
            raise ValueError(f"{where}: a single .npy array, not a galerkin_rod branch .npz")
        try:
            with z:
                data = {k: z[k] for k in z.files}
        except Exception as exc:  # a member is truncated or corrupt
            raise ValueError(f"{where}: corrupt or truncated branch file "
                             f"({type(exc).__name__}: {exc})") from None
        if "header" not in data:
            raise ValueError(f"{where}: not a galerkin_rod branch file (no 'header' entry; "
                             f"entries found: {sorted(data)})")
        try:
            header = _decode(json.loads(str(data["header"][()])))
            fmt, version = header.get("format"), header.get("version")
        except (ValueError, TypeError, AttributeError) as exc:
            raise ValueError(f"{where}: 'header' is not valid branch JSON ({exc})") from None
        if fmt != FORMAT_NAME:
            raise ValueError(f"{where}: foreign file format {fmt!r} (expected {FORMAT_NAME!r})")
        if version != FORMAT_VERSION:
            raise ValueError(f"{where}: format version {version!r} is not supported "
                             f"(this library reads version {FORMAT_VERSION})")
        kinds = header.get("event_value_kinds", [])
        need = list(_ARRAY_KEYS) + [f"event_value_{i}" for i in range(len(kinds))] + ["event_solutions"]
        missing = [k for k in need if k not in data]
        missing += [f"header.{k}" for k in ("status", "stop_reason", "metadata", "events") if k not in header]
        if missing:
            raise ValueError(f"{where}: branch file is missing entries {missing}")
        try:
            rows = data["event_solutions"]
            events = [Event(e["kind"], e["eta"], e["sigma"], e["message"], tuple(e["bracket"]),
                            e["converged"], None if e["solution_row"] is None else rows[e["solution_row"]],
                            e["index"], e.get("discrete", True), e.get("eta_error", math.nan),
                            e.get("sigma_error", math.nan)) for e in header["events"]]
            return cls(*(data[k] for k in _ARRAY_KEYS),
                       event_values={k: data[f"event_value_{i}"] for i, k in enumerate(kinds)},
                       events=events, metadata=header["metadata"], status=header["status"],
                       stop_reason=header["stop_reason"])
        except (KeyError, IndexError, TypeError, ValueError) as exc:
            raise ValueError(f"{where}: inconsistent branch file ({type(exc).__name__}: {exc})") from None


def _atomic_write(path, write):
    """Call ``write(binary file)`` on a temporary file next to ``path``, then rename it to ``path``."""
    path = os.fspath(path)
    folder = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(prefix=f".{os.path.basename(path)}.", suffix=".tmp", dir=folder)
    try:
        with os.fdopen(fd, "wb") as fh:
            write(fh)
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise


def _umask():
    """The process umask, read without changing it (``os.umask`` would, for every thread)."""
    try:
        with open("/proc/self/status") as fh:
            for line in fh:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError):
        pass
    return 0o022


# ---------------------------------------------------------------------- JSON
def _encode(obj):
    """Make ``obj`` strict-JSON serialisable (tagged non-finite floats)."""
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return _encode({f.name: getattr(obj, f.name) for f in dataclasses.fields(obj)})
    if isinstance(obj, dict):
        return {str(k): _encode(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_encode(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _encode(obj.tolist())
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        v = float(obj)
        return v if math.isfinite(v) else {"$float": repr(v)}
    if obj is None or isinstance(obj, str):
        return obj
    if isinstance(obj, os.PathLike):
        return os.fspath(obj)
    raise TypeError(f"value {obj!r} of type {type(obj).__name__} is not JSON serialisable")


def _decode(obj):
    if isinstance(obj, dict):
        if set(obj) == {"$float"}:
            return float(obj["$float"])
        return {k: _decode(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_decode(v) for v in obj]
    return obj


def jsonable(obj):
    """``obj`` as it will come back from a saved branch's metadata."""
    return _decode(_encode(obj))
