"""Modal truncation studies: value, continuum error and time of one quantity against N.

:func:`truncation_study` answers, for one quantity of the continuum problem
and a list of basis sizes ``N``, the three questions of a truncation study
(issue 10, item 6):

* what the N-mode problem gives (``value``) and what that costs (``time``:
  the best of ``repeats`` warm calls, construction of ``GalerkinRod(p, N)``
  included);
* how far it is from the continuum (``error = |value - reference|``), the
  reference coming from a route independent of the Galerkin basis, with its
  own error bar (``reference_error``: errors below it are not resolved);
* what the N-mode answer says about itself (``estimate``: the library's a
  posteriori bound of that error, the 2N check of
  :func:`galerkin_rod.resolution.estimate_error`), so the study shows whether
  the estimate covers the true error (``covered``).

Quantities and their references
-------------------------------
``"sigma_c"``
    ``GalerkinRod(p, N).sigma_c()`` against the closed form eq. (sigmac)
    (:func:`galerkin_rod.analytic.sigma_c`); exact for every ``N >= 1``.
``"kappa"``
    ``GalerkinRod(p, N).kappa()`` against eq. (K)
    (:func:`galerkin_rod.analytic.critical_mode`).
``"beta2"``
    ``GalerkinRod(p, N).pitchfork().beta2`` (the modal Lyapunov-Schmidt
    reduction, ``N >= 2``) against the corrected closed form of eq. (bpp)
    (:func:`galerkin_rod.pitchfork.pitchfork`; truncated surface only).
``("sigma", eta)``
    ``GalerkinRod(p, N).equilibrium(eta).sigma`` against the first-integral
    route (:class:`galerkin_rod.first_integrals.FirstIntegralRod` at 512 and
    1024 nodes; bar: :func:`~galerkin_rod.resolution.estimate_error` of the
    two plus the Newton floor of the finer solve, :func:`newton_floor`), or, where that route fails, against
    :func:`galerkin_rod.resolution.resolved_equilibria` at ``tol = 1e-11``;
    the estimate is ``Equilibrium.sigma_error``.
``("event", "crease")`` and ``("event", "ellipticity")``, optionally with a third element ``"eta"`` (default) or ``"sigma"``
    The event located on the N-mode branch (pseudo-arclength continuation,
    :func:`galerkin_rod.continuation.trace_branch`, stopped at the event:
    the discrete problem's own event, without the continuum end that
    :meth:`GalerkinRod.branch` adds).  The crease against
    :func:`galerkin_rod.first_integrals.locate_crease`; the loss of
    ellipticity against the continuum end event of
    :func:`galerkin_rod.branch` (:func:`galerkin_rod.continuum.ellipticity_limit`,
    its ``eta_error``).  The crease estimate is the library's own (the crease
    located again on the basis twice as large); the discrete ellipticity event
    converges only algebraically (``eta_N - eta_e ~ N^-1.8``), and its 2N
    estimate covers only just (``FIXED_SAFETY``).

A failure at some N (Newton fails, the state is not elliptic, no event on the
N-mode branch) is recorded in ``status`` with NaN values; it does not end the
study.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from .params import Params, check_int

__all__ = ["TruncationStudy", "truncation_study", "continuum_sigma", "DEFAULT_STUDY_N_MODES", "QUANTITY_NAMES",
           "CLOSED_FORM_ULPS", "REFERENCE_NODES", "newton_floor"]

#: Basis sizes of a study by default.
DEFAULT_STUDY_N_MODES = (4, 6, 8, 12, 16, 24, 32, 48, 64)
#: The quantities :func:`truncation_study` knows (``("sigma", eta)`` and ``("event", kind)``
#: take an argument).
QUANTITY_NAMES = ("sigma_c", "kappa", "beta2", ("sigma", "eta"), ("event", "crease"),
                  ("event", "ellipticity"))
#: Error bar of a closed-form reference, in units in the last place of its value (the
#: closed forms are evaluated in a few dozen floating-point operations; tests/test_study.py
#: checks the Galerkin values against them at this level).
CLOSED_FORM_ULPS = 64
#: Node counts of the first-integral reference of sigma(eta) (bar: their difference).
REFERENCE_NODES = (512, 1024)
#: Tolerance and largest basis of the fallback reference of sigma(eta)
#: (:func:`resolved_equilibria`, used where the first-integral route fails).
REFERENCE_TOL = 1e-11
REFERENCE_MAX_N = 128
_EVENT_KINDS = ("crease", "ellipticity")
_COORDS = ("eta", "sigma")


@dataclass(frozen=True, eq=False)
class TruncationStudy:
    """Value, continuum error, a posteriori estimate and time of one quantity against N.

    Attributes
    ----------
    params : Params
    quantity : tuple
        Normalised quantity: ``("sigma_c",)``, ``("kappa",)``, ``("beta2",)``,
        ``("sigma", eta)`` or ``("event", kind, coordinate)``.
    label : str
        The quantity in words (``"sigma(eta = 0.1)"``, ``"eta of crease"``).
    n_modes : ndarray of int
    value : ndarray
        The N-mode answers (NaN where the N-mode problem failed, see ``status``).
    time : ndarray
        Seconds, best of ``repeats`` warm calls (``GalerkinRod(p, N)`` built in
        each call).
    error : ndarray
        ``|value - reference|``: the distance to the continuum, known to
        ``reference_error``.
    estimate : ndarray
        The N-mode answer's own a posteriori bound of ``error`` (NaN where it
        failed or was not asked for).
    status : tuple of str
        ``"ok"`` or why there is no value at that N.
    reference, reference_error : float
        The continuum value and its own error bar (NaN if the reference route
        failed: ``reference_method`` says why).
    reference_method : str
    reference_time : float
        Seconds of one call of the reference route.
    estimate_method : str
    surface : str
    repeats : int
    """

    params: Params
    quantity: tuple
    label: str
    n_modes: np.ndarray
    value: np.ndarray
    time: np.ndarray
    error: np.ndarray
    estimate: np.ndarray
    status: tuple
    reference: float
    reference_error: float
    reference_method: str
    reference_time: float
    estimate_method: str
    surface: str = "truncated"
    repeats: int = 3
    details: dict = field(default_factory=dict, repr=False)

    @property
    def covered(self):
        """Whether each estimate bounds the true error, given the reference's own bar.

        ``estimate + reference_error >= error`` (an error at the level of the
        reference's bar cannot be told from zero); False where either is NaN.
        """
        with np.errstate(invalid="ignore"):
            return np.asarray(self.estimate + self.reference_error >= self.error, dtype=bool)

    @property
    def resolved(self):
        """Whether the true error is above the reference's bar (else only bounded by it)."""
        with np.errstate(invalid="ignore"):
            return np.asarray(self.error > self.reference_error, dtype=bool)

    def to_dict(self):
        """A strict-JSON-serialisable dict (non-finite floats as in the branch files)."""
        from .branch import _encode
        return _encode({
            "params": dict(zip(("eps", "alpha", "gamma"), self.params.as_tuple())),
            "quantity": list(self.quantity), "label": self.label, "surface": self.surface,
            "repeats": self.repeats, "n_modes": self.n_modes, "value": self.value,
            "time": self.time, "error": self.error, "estimate": self.estimate,
            "covered": self.covered, "status": list(self.status), "reference": self.reference,
            "reference_error": self.reference_error, "reference_method": self.reference_method,
            "reference_time": self.reference_time, "estimate_method": self.estimate_method})

    def table(self):
        """The study as a plain-text table (one row per N)."""
        rows = [f"{self.label}: reference {self.reference:.15g} +- {self.reference_error:.1e} "
                f"({self.reference_method})",
                f"{'N':>4} {'value':>22} {'error':>9} {'estimate':>9} {'covered':>7} {'time/s':>9}"
                "  status"]
        for k, n in enumerate(self.n_modes):
            rows.append(f"{n:>4} {self.value[k]:>22.15g} {self.error[k]:>9.2e} "
                        f"{self.estimate[k]:>9.2e} {str(bool(self.covered[k])):>7} "
                        f"{self.time[k]:>9.2e}  {self.status[k]}")
        return "\n".join(rows)

    def plot(self, ax=None):
        """Work-precision figure: continuum error against time, and error against N.

        Left: each N a point (labelled by N) at its time and its continuum
        error; right: the error and the a posteriori estimate against N.  The
        band at the bottom is the reference's own error bar: an error inside
        it is not resolved by the reference (errors of exactly zero are drawn
        on the band's lower edge).

        Parameters
        ----------
        ax : Axes or pair of Axes, optional
            One Axes: only the work-precision panel; two: both panels;
            ``None``: a new pyplot figure with both.

        Returns
        -------
        fig, axes
            ``axes`` is the given Axes, or an array of the two panels.
        """
        from .plotting import _new_axes, math_label
        own = ax is None
        fig, axes = _new_axes(ax, ncols=2, figsize=(10.0, 4.2))
        panels = list(np.atleast_1d(axes).ravel())
        t, n = self.time, self.n_modes
        err, est = self.error, self.estimate
        positive = [v for v in (*err, *est, self.reference_error) if np.isfinite(v) and v > 0]
        bottom = (min(positive) if positive else 1e-16) / 5.0
        bar = self.reference_error if np.isfinite(self.reference_error) else math.nan
        name = math_label(self.label)

        def floor_band(a):
            if np.isfinite(bar) and bar > 0:
                a.axhspan(bottom, bar, color="0.85", zorder=0, gid="reference_bar",
                          label=f"reference's own error bar ({bar:.1e})")

        def drawn(v):
            return np.where(np.isfinite(v), np.maximum(v, bottom), np.nan)

        a = panels[0]
        ok = np.isfinite(err) & np.isfinite(t)
        a.loglog(t[ok], drawn(err)[ok], "o-", color="C0", lw=0.8, gid="work_precision",
                 label="continuum error (against the reference)")
        for tk, ek, nk in zip(t[ok], drawn(err)[ok], n[ok]):
            a.annotate(f"N = {nk}", (tk, ek), textcoords="offset points", xytext=(4, 4),
                       fontsize="x-small")
        floor_band(a)
        a.margins(x=0.15)
        from matplotlib import ticker
        a.xaxis.set_major_locator(ticker.LogLocator(base=10.0, subs=(1.0, 2.0, 5.0), numticks=15))
        a.xaxis.set_major_formatter(ticker.LogFormatterSciNotation(labelOnlyBase=False))
        a.xaxis.set_minor_formatter(ticker.NullFormatter())
        a.set_xlabel("time per call / s (best of %d, warm)" % self.repeats)
        a.set_ylabel(f"|{name} - continuum|")
        a.set_title("work-precision", fontsize="small", loc="left")
        if len(panels) > 1:
            b = panels[1]
            okn = np.isfinite(err)
            b.semilogy(n[okn], drawn(err)[okn], "o-", color="C0", lw=0.8, gid="error",
                       label="continuum error (against the reference)")
            oke = np.isfinite(est)
            b.semilogy(n[oke], drawn(est)[oke], "s--", color="C1", mfc="none", gid="estimate",
                       label=f"a posteriori estimate ({self.estimate_method})")
            miss = oke & np.isfinite(err) & ~self.covered
            if miss.any():
                b.semilogy(n[miss], drawn(est)[miss], "x", color="red", ms=9, mew=1.6,
                           linestyle="none", gid="not_covered",
                           label="estimate below the true error (does not cover)")
            floor_band(b)
            b.set_xlabel("$N$ (modes per field)")
            b.set_ylabel(f"|{name} - continuum|")
            b.set_title("error against N", fontsize="small", loc="left")
        for a in panels:
            a.set_ylim(bottom=bottom / 2.0)
        p = self.params
        title = (rf"{name}: $\varepsilon$ = {p.eps:g}, $\alpha$ = {p.alpha:g}, "
                 rf"$\gamma$ = {p.gamma:g}; reference: {self.reference_method}")
        handles, labels = [], []
        for a in panels:
            for h, lab in zip(*a.get_legend_handles_labels()):
                if lab not in labels:
                    handles.append(h)
                    labels.append(lab)
        if own:
            fig.suptitle(title, fontsize="small")
            fig.legend(handles, labels, loc="outside lower center", ncols=min(len(labels), 2),
                       fontsize="small")
        else:
            panels[-1].legend(handles, labels, loc="upper left", bbox_to_anchor=(1.02, 1.0),
                              borderaxespad=0.0, fontsize="small")
        return fig, axes


# --------------------------------------------------------------------------- quantities
def _quantity(quantity):
    """The normalised quantity tuple, or ValueError listing what is known."""
    from .params import check_eta
    known = ("'sigma_c', 'kappa', 'beta2', ('sigma', eta), ('event', 'crease'), "
             "('event', 'ellipticity') (events optionally with a third element 'eta' or 'sigma')")
    if isinstance(quantity, str):
        if quantity in ("sigma_c", "kappa", "beta2"):
            return (quantity,)
        if quantity == "sigma":
            raise ValueError("quantity = 'sigma' needs an amplitude: give ('sigma', eta)")
        raise ValueError(f"quantity = {quantity!r} is not one of {known}")
    if isinstance(quantity, (tuple, list)) and quantity:
        head = quantity[0]
        if head == "sigma" and len(quantity) == 2:
            return ("sigma", check_eta(quantity[1]))
        if head == "event" and len(quantity) in (2, 3):
            kind = quantity[1]
            coord = quantity[2] if len(quantity) == 3 else "eta"
            if kind not in _EVENT_KINDS:
                raise ValueError(f"event kind = {kind!r} is not one of {_EVENT_KINDS}")
            if coord not in _COORDS:
                raise ValueError(f"event coordinate = {coord!r} is not one of {_COORDS}")
            return ("event", kind, coord)
    raise ValueError(f"quantity = {quantity!r} is not one of {known}")


def _label(q):
    if q[0] == "sigma":
        return f"sigma(eta = {q[1]:g})"
    if q[0] == "event":
        return f"{q[2]} of {q[1]}"
    return q[0]


def _min_n(q):
    return 1 if q[0] in ("sigma_c", "kappa") else 2


def _n_modes(n_modes, q):
    """``n_modes`` as a strictly increasing int array, or an error naming it."""
    if isinstance(n_modes, (str, bytes)) or not np.iterable(n_modes):
        raise TypeError(f"n_modes = {n_modes!r} must be a sequence of basis sizes")
    lo = _min_n(q)
    ns = [check_int(f"n_modes[{k}]", v, lo=lo) for k, v in enumerate(n_modes)]
    if not ns:
        raise ValueError("n_modes = () is empty; give at least one basis size")
    if any(b <= a for a, b in zip(ns, ns[1:])):
        raise ValueError(f"n_modes = {tuple(ns)!r} must be strictly increasing")
    return np.array(ns, dtype=int)


def _failure_types():
    from .equilibrium import EquilibriumError
    from .first_integrals import FirstIntegralError
    return (EquilibriumError, FirstIntegralError)


def _trace_event(rod, kind):
    """The ``kind`` event of the N-mode branch (continuation stopped there), or RuntimeError.

    The crease is looked for before the loss of ellipticity only: past the
    latter the N-mode states have no continuum counterpart.
    """
    from .continuation import ContinuationSettings, trace_branch
    from .equilibrium import EquilibriumError
    stop_at = ("crease", "ellipticity") if kind == "crease" else ("ellipticity",)
    br = trace_branch(rod, ContinuationSettings().replace(eta_max=1.0, max_steps=200),
                      stop_at=stop_at)
    ev = [e for e in br.events if e.kind == kind and e.converged]
    if not ev:
        others = [e.kind for e in br.events if e.kind in stop_at]
        why = (f"the {rod.n_modes}-mode branch ({br.status}: {br.stop_reason}) has no {kind} event"
               + (" before it loses ellipticity" if others and kind == "crease" else ""))
        raise EquilibriumError(why, "no_event", why, math.nan)
    return br, ev[0]


class _Spec:
    """How to compute, estimate and reference one quantity (one text per route)."""

    def __init__(self, params, q, surface):
        self.p, self.q, self.surface = params, q, surface
        self._cache = {}          # N -> value (NaN on failure), for the 2N checks
        self.events = []          # the N-mode events found, increasing N

    def rod(self, n):
        from .rods import GalerkinRod
        return GalerkinRod(self.p, int(n), surface=self.surface)

    # the timed call: everything a user pays for the N-mode answer
    def call(self, n):
        q = self.q
        rod = self.rod(n)
        if q[0] == "sigma_c":
            return rod.sigma_c()
        if q[0] == "kappa":
            return rod.kappa()
        if q[0] == "beta2":
            return rod.pitchfork().beta2
        if q[0] == "sigma":
            return rod.equilibrium(q[1])
        return (rod, *_trace_event(rod, q[1]))

    def value(self, out):
        q = self.q
        if q[0] == "sigma":
            return float(out.sigma)
        if q[0] == "event":
            return float(getattr(out[2], q[2]))
        return float(out)

    def value_at(self, n):
        """The value at ``n`` (cached; an untimed call, for the 2N checks)."""
        if n not in self._cache:
            try:
                self._cache[n] = self.value(self.call(n))
            except _failure_types():
                self._cache[n] = math.nan
        return self._cache[n]

    @property
    def estimate_method(self):
        q = self.q
        if q[0] == "sigma":
            return "Equilibrium.sigma_error (2N check)"
        if q[0] == "event" and q[1] == "crease":
            return "crease located again on 2N modes"
        return "2N check"

    def estimate(self, n, out):
        """The N-mode answer's own a posteriori bound (the library's 2N rule)."""
        from .resolution import _crease_error, estimate_error
        q = self.q
        if q[0] == "sigma":
            return float(out.sigma_error)
        if q[0] == "event" and q[1] == "crease":
            rod, br, _ = out
            got = _crease_error(rod, br, self.rod(2 * n))
            if got is None:
                return math.nan
            return float(got[1] if q[2] == "eta" else got[2])
        v2 = self.value_at(2 * n)
        if not np.isfinite(v2):
            return math.inf
        return float(estimate_error((n, 2 * n), (self.value(out), v2)))

    def reference(self):
        """``(value, bar, method)`` of the independent route (NaN, NaN, why on failure)."""
        q = self.q
        if q[0] in ("sigma_c", "kappa", "beta2"):
            from .analytic import critical_mode, sigma_c
            if q[0] == "sigma_c":
                v, what = float(sigma_c(self.p)), "closed form eq. (sigmac)"
            elif q[0] == "kappa":
                v, what = float(critical_mode(self.p).kappa), "closed form eq. (K)"
            else:
                from .pitchfork import pitchfork
                v, what = float(pitchfork(self.p).beta2), "corrected closed form eq. (bpp)"
            return v, CLOSED_FORM_ULPS * np.finfo(float).eps * abs(v), \
                f"{what}, bar {CLOSED_FORM_ULPS} ulp"
        if q[0] == "sigma":
            return self._sigma_reference(abs(q[1]))
        if q[1] == "crease":
            return self._crease_reference()
        return self._ellipticity_reference()

    def _sigma_reference(self, eta):
        v, bar, method = continuum_sigma(self.p, [eta], surface=self.surface)
        return float(v[0]), float(bar[0]), method

    def _crease_reference(self):
        from .first_integrals import locate_crease
        if not self.events:
            return math.nan, math.nan, "no N-mode crease to bracket the continuum crease from"
        last = [e.eta for e in self.events[-2:]]     # the largest bases with a crease
        e0 = last[-1]
        h = max(1e-3 * abs(e0), 10.0 * abs(last[-1] - last[0]))
        why = ""
        for _ in range(3):
            try:
                ev = locate_crease(self.p, e0 - h, e0 + h, surface=self.surface)
                v, bar = (ev.eta, ev.error) if self.q[2] == "eta" else (ev.sigma, ev.sigma_error)
                return float(v), float(bar), "first_integrals.locate_crease"
            except (ValueError, *_failure_types()) as exc:
                why = str(exc)
                h *= 4.0
        return math.nan, math.nan, f"first_integrals.locate_crease failed ({why})"

    def _ellipticity_reference(self):
        from .api import branch
        try:
            br = branch(self.p, surface=self.surface)
        except _failure_types() as exc:
            return math.nan, math.nan, f"gr.branch failed ({exc})"
        ev = [e for e in br.events if e.kind == "ellipticity" and not e.discrete]
        if not ev:
            return math.nan, math.nan, (f"gr.branch has no continuum ellipticity event "
                                        f"({br.status}: {br.stop_reason})")
        ev = ev[0]
        v, bar = (ev.eta, ev.eta_error) if self.q[2] == "eta" else (ev.sigma, ev.sigma_error)
        return float(v), float(bar), "continuum end of gr.branch (continuum.ellipticity_limit)"


#: Step tolerance of :meth:`FirstIntegralRod.solve` (relative to the unknowns' scales): the
#: least Newton floor of a first-integral answer.
FIRST_INTEGRAL_NEWTON_TOL = 1e-11


def newton_floor(orbit):
    """The residual-level error of sigma of a first-integral orbit: ``2 max(step, tol) max(|sigma|, 1e-3)``.

    :meth:`FirstIntegralRod.solve` stops at the noise floor of its
    quadratures (its residual converged there and polished while the steps
    halve it); the root of its equations is then within about one last step,
    relative to the scales of the unknowns (``max(|sigma|, 1e-3)`` for sigma),
    and its quadrature noise moves that root by as much (recorded as
    ``orbit.extra["last_step"]``; :data:`FIRST_INTEGRAL_NEWTON_TOL` at least).  Where the
    orbit records them, the sigma parts of the last step and of the step still to go
    (``last_sigma_step``, ``sigma_floor``) are used instead of the largest component.
    The difference of two node counts does not see this floor: both solves
    follow the same Newton path.
    """
    scale = max(abs(float(orbit.sigma)), 1e-3)
    if "last_sigma_step" in orbit.extra:
        # the sigma part of the last step and of the step still to go (J^-1 r): at a noise
        # floor the steps wander along directions that barely move sigma (thin orbits, whose
        # rotation condition is nearly degenerate), so the largest component overstates
        step = max(float(orbit.extra["last_sigma_step"]), float(orbit.extra["sigma_floor"])) / scale
    else:
        step = float(orbit.extra.get("last_step", FIRST_INTEGRAL_NEWTON_TOL))
    step = max(step if math.isfinite(step) else 1e-8, FIRST_INTEGRAL_NEWTON_TOL)
    return 2.0 * step * scale


def continuum_sigma(params, etas, *, surface="truncated", tol=REFERENCE_TOL,
                    max_n=REFERENCE_MAX_N):
    """Continuum sigma at amplitudes ``etas`` from a route independent of the Galerkin basis.

    The first-integral route (:meth:`FirstIntegralRod.walk` from eta = 0.01 in
    steps of at most 0.01, at :data:`REFERENCE_NODES` node counts; the answer
    of the finer one, its bar :func:`~galerkin_rod.resolution.estimate_error`
    of the two plus the finer one's Newton floor, :func:`newton_floor`).
    Where that route fails, :func:`resolved_equilibria` at ``tol`` with up
    to ``max_n`` modes (a Galerkin route, said so in the method).  sigma is even in eta (Z2 symmetry), so ``|eta|`` is used.

    Returns
    -------
    values, bars : ndarray
        NaN where both routes fail.
    method : str
        The route used, or why both failed.
    """
    from .first_integrals import FirstIntegralRod
    from .api import resolved_equilibria
    from .resolution import estimate_error
    fails = _failure_types()
    want = np.abs(np.atleast_1d(np.asarray(etas, dtype=float)))
    order = np.argsort(want)
    top = float(want.max())
    grid = np.union1d(np.linspace(min(0.01, float(want.min())), top,
                                  max(2, int(math.ceil(top / 0.01)) + 1)), want)
    at = np.searchsorted(grid, want)
    try:
        # steps down to 1e-5 only: a walk that needs smaller ones is at the end of the branch
        walks = [FirstIntegralRod(params, surface=surface, n_nodes=m).walk(grid, min_step=1e-5)
                 for m in REFERENCE_NODES]
        orbs = [[w[k] for k in at] for w in walks]
        s = [np.array([o.sigma for o in row]) for row in orbs]
        floors = np.array([newton_floor(o) for o in orbs[-1]])
        bars = np.array([estimate_error(REFERENCE_NODES, pair) for pair in zip(*s)]) + floors
        return (s[-1], bars, f"first-integral route at {REFERENCE_NODES[1]} nodes (bar: against "
                f"{REFERENCE_NODES[0]}, plus the Newton floor of the {REFERENCE_NODES[1]}-node "
                f"solve, {floors.min():.1g}-{floors.max():.1g})")
    except fails as exc:
        why = f"first-integral route failed ({exc}); "
    try:
        r = resolved_equilibria(params, want[order], tol=tol, surface=surface, max_n=max_n)
        vals, bars = np.empty(want.size), np.empty(want.size)
        vals[order] = [q.sigma for q in r]
        bars[order] = [q.sigma_error for q in r]
        return (vals, bars, why + f"resolved_equilibria at tol {tol:g} "
                f"(N = {sorted({q.n_modes for q in r})})")
    except fails as exc:
        nan = np.full(want.size, math.nan)
        return nan, nan.copy(), why + f"resolved_equilibria failed ({exc})"


def _best_of(fn, repeats):
    """``(best seconds of repeats calls after one warm-up call, last result)``."""
    out = fn()
    best = math.inf
    for _ in range(repeats):
        t = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t)
    return best, out


def truncation_study(params, quantity, n_modes=DEFAULT_STUDY_N_MODES, *, surface="truncated",
                     repeats=3, estimate=True):
    """A modal truncation study: value, continuum error, estimate and time of ``quantity`` against N.

    Parameters
    ----------
    params : Params
        (eps, alpha, gamma), eq. (const).
    quantity : str or tuple
        ``"sigma_c"`` (eq. (sigmac)), ``"kappa"`` (eq. (K)), ``"beta2"``
        (eq. (bpp)), ``("sigma", eta)`` (the N-mode equilibrium at amplitude
        ``eta``), ``("event", "crease")`` or ``("event", "ellipticity")``
        (their amplitude; ``("event", kind, "sigma")`` for their sigma).  See
        the module docstring for the routes and references.
    n_modes : sequence of int
        Strictly increasing basis sizes (``>= 2`` except for sigma_c and kappa).
    surface : {"truncated", "exact"}
    repeats : int
        Timed calls per N after one warm-up call; the best is reported.
    estimate : bool
        Also compute each N's own a posteriori estimate (costs a solve at 2N).

    Returns
    -------
    TruncationStudy
        Arrays against N, ``.to_dict()``, ``.table()`` and ``.plot()``.

    Raises
    ------
    ValueError, TypeError
        For an unknown quantity, bad ``n_modes`` or ``repeats``, or a
        quantity without a reference for this surface.

    Examples
    --------
    >>> import galerkin_rod as gr
    >>> st = gr.truncation_study(gr.CANONICAL, "beta2", n_modes=(2, 4), repeats=1)
    >>> bool(st.error.max() < 1e-12)
    True
    """
    from .params import check_flag
    if not isinstance(params, Params):
        raise TypeError(f"params must be a galerkin_rod.Params, got {type(params).__name__}")
    q = _quantity(quantity)
    ns = _n_modes(n_modes, q)
    repeats = check_int("repeats", repeats, lo=1)
    estimate = check_flag("estimate", estimate)
    if surface not in ("truncated", "exact"):
        raise ValueError(f"surface = {surface!r} is not one of ('truncated', 'exact')")
    if q[0] == "beta2" and surface != "truncated":
        raise ValueError(f"surface = {surface!r}: the closed form of beta2 (eq. (bpp), "
                         "appendix B) is for the 'truncated' surface, so there is no independent "
                         "reference; use surface='truncated'")
    spec = _Spec(params, q, surface)
    fails = _failure_types()
    m = ns.size
    value, times, est = np.full(m, math.nan), np.full(m, math.nan), np.full(m, math.nan)
    status = ["ok"] * m
    for k, n in enumerate(ns):
        try:
            times[k], out = _best_of(lambda n=n: spec.call(n), repeats)
        except fails as exc:
            status[k] = f"{type(exc).__name__}: {exc}"
            spec._cache[int(n)] = math.nan
            continue
        value[k] = spec._cache[int(n)] = spec.value(out)
        if q[0] == "event":
            spec.events.append(out[2])
        if estimate:
            try:
                est[k] = spec.estimate(int(n), out)
            except fails:
                est[k] = math.inf
    t = time.perf_counter()
    ref, bar, method = spec.reference()
    ref_time = time.perf_counter() - t
    with np.errstate(invalid="ignore"):
        error = np.abs(value - ref)
    return TruncationStudy(params, q, _label(q), ns, value, times, error, est, tuple(status),
                           float(ref), float(bar), method, ref_time,
                           spec.estimate_method if estimate else "not computed", surface, repeats)
