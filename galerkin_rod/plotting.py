"""Matplotlib figures: fields, shapes and bifurcation diagrams.

Matplotlib is imported lazily.  Without ``ax=`` / ``axes=`` a function makes
its figure through :mod:`matplotlib.pyplot` (constrained layout), so the
figure belongs to pyplot like any other: ``plt.show()`` shows it,
``fig.show()`` works with a GUI backend, notebooks display it inline, and
with a headless backend (Agg) ``fig.savefig(...)`` renders.  Close figures
you no longer need (``plt.close(fig)``).  With ``ax=`` / ``axes=`` the
function draws into the given axes and creates nothing.

Every function returns ``(fig, ax)`` or ``(fig, axes)``.  Labels use
mathtext Greek throughout; bare parameter names in the labels you pass
(``"sigma = 0.27, eta = 0.05"``) are typeset the same way
(:func:`math_label`).
"""
from __future__ import annotations

import math
import re
import warnings

import numpy as np

from .shapes import Shape

__all__ = ["plot_fields", "plot_shapes", "plot_branch", "math_label", "STABLE_STYLE",
           "UNSTABLE_STYLE", "EVENT_MARKERS", "DISCRETE_EVENT_KINDS", "PAST_CREASE_NOTE"]

#: Line styles of stable and unstable parts of a branch.
STABLE_STYLE = "-"
UNSTABLE_STYLE = "--"
#: Marker per event kind (other kinds use "D").
EVENT_MARKERS = {"bifurcation": "o", "fold": "s", "stability": "^", "stop": "x",
                 "crease": "v", "ellipticity": "P"}
#: Event kinds whose location on a discretized branch is a property of the
#: discretization, not of the continuum problem: the ``ellipticity`` event
#: converges only algebraically in ``n_modes`` and lies beyond the continuum
#: end of the branch (``docs/branch.md``, section 2).  They are drawn open
#: and labelled "discrete, N = ..."; an event with ``discrete=False`` (the continuum
#: end located by :func:`galerkin_rod.continuum.end_at_continuum`) is drawn filled.
DISCRETE_EVENT_KINDS = frozenset({"ellipticity"})
#: The note on the panels of shapes past the crease.
PAST_CREASE_NOTE = "past crease: faces overlap"

_GREEK = {"sigma_c": r"\sigma_c", "sigma": r"\sigma", "eta": r"\eta", "theta": r"\vartheta",
          "mu": r"\mu", "mu0": r"\mu_0", "eps": r"\varepsilon", "epsilon": r"\varepsilon",
          "alpha": r"\alpha", "gamma": r"\gamma", "kappa": r"\kappa", "beta2": r"\beta''(0)",
          "xi": r"\xi"}
_NAME = "|".join(sorted(_GREEK, key=len, reverse=True))
_NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_ASSIGN = re.compile(rf"\b({_NAME})\b(?:\s*(=|<|>|<=|>=)\s*({_NUMBER}))?")


def math_label(text):
    """``text`` with bare parameter names typeset in mathtext.

    ``"sigma = 0.2705, eta = 0.010"`` becomes
    ``"$\\sigma = 0.2705$, $\\eta = 0.010$"`` (theta as ``\\vartheta``, eps as
    ``\\varepsilon``, as on the axes).  Text that already contains ``$`` is
    returned unchanged, and so is ``None``.
    """
    if text is None or "$" in text:
        return text

    def repl(m):
        name, op, num = m.group(1), m.group(2), m.group(3)
        body = _GREEK[name] + (f" {op} {num}" if op else "")
        return f"${body}$"

    return _ASSIGN.sub(repl, str(text))


# --------------------------------------------------------------------------- figures
def _pyplot():
    import matplotlib.pyplot as plt
    return plt


def _new_axes(ax, ncols=1, figsize=(6.0, 4.0)):
    """``(fig, ax)``: the given axes and their figure, or a new pyplot figure."""
    if ax is not None:
        axes = np.atleast_1d(ax)
        return axes.flat[0].figure, ax
    fig, axes = _pyplot().subplots(1, ncols, figsize=figsize, layout="constrained")
    return fig, axes


def _owns_layout(fig):
    engine = fig.get_layout_engine()
    return engine is not None and type(engine).__name__ == "ConstrainedLayoutEngine"


def _as_fields(item):
    if isinstance(item, Shape):
        return item.x, item.mu, item.theta
    x, mu, theta = item
    return np.asarray(x, float), np.asarray(mu, float), np.asarray(theta, float)


def _labels(labels, n):
    if labels is None:
        return [None] * n
    labels = list(labels)
    if len(labels) != n:
        raise ValueError(f"got {len(labels)} labels for {n} items")
    return [math_label(lab) for lab in labels]


# --------------------------------------------------------------------------- fields
def plot_fields(solutions, labels=None, axes=None):
    """``mu(x)`` and ``theta(x)`` of several equilibria side by side (paper figs. 9-10 style).

    Parameters
    ----------
    solutions : sequence of Shape or (x, mu, theta)
    labels : sequence of str, optional
        One per solution (e.g. ``"sigma = 0.21"``, typeset by :func:`math_label`).
    axes : pair of Axes, optional

    Returns
    -------
    fig : Figure
    axes : ndarray of two Axes (mu, theta)
        The legend sits outside both panels (below them in a new figure, to
        the right of the theta panel in given axes), so it covers no curve.
    """
    solutions = list(solutions)
    labels = _labels(labels, len(solutions))
    own = axes is None
    fig, axes = _new_axes(axes, ncols=2, figsize=(9.0, 3.6))
    for item, label in zip(solutions, labels):
        x, mu, theta = _as_fields(item)
        axes[0].plot(x, mu, label=label)
        axes[1].plot(x, theta, label=label)
    for a, name in zip(axes, (r"$\mu$", r"$\vartheta$")):
        a.set_xlabel("$x$")
        a.set_ylabel(name)
        a.set_xlim(0.0, 1.0)
    if any(lab is not None for lab in labels):
        if own:
            handles, texts = axes[1].get_legend_handles_labels()
            fig.legend(handles, texts, loc="outside lower center",
                       ncols=min(len(handles), 4), fontsize="small")
        else:
            axes[1].legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0,
                           fontsize="small")
    return fig, axes


# --------------------------------------------------------------------------- shapes
def _bbox(shapes):
    pts = np.concatenate([np.concatenate([s.midline, s.apical, s.basal], axis=1) for s in shapes],
                         axis=1)
    lo, hi = pts.min(axis=1), pts.max(axis=1)
    pad = 0.04 * max(hi - lo)
    return lo - pad, hi + pad


def _grid(n, wide):
    """(nrows, ncols) of the small multiples: a column of wide shapes, a row of tall ones."""
    long_side = n if n <= 4 else math.ceil(n / math.ceil(n / 4))
    short_side = math.ceil(n / long_side)
    return (long_side, short_side) if wide else (short_side, long_side)


def _figsize(nrows, ncols, width, height):
    """Figure size in inches: panels of the data aspect, about 9 x 8 in at most."""
    aspect = height / width
    panel_w = min(6.5 / ncols, 2.8 / aspect, 7.0 / (nrows * aspect))
    panel_w = max(panel_w, 0.8)
    panel_h = panel_w * aspect
    return (ncols * panel_w + 1.0, nrows * (panel_h + 0.45) + 0.75)


def _draw_shape(a, shape, color, mark_inverted):
    (mid,) = a.plot(shape.midline[0], shape.midline[1], "-", color=color, lw=1.4, gid="midline")
    a.plot(shape.apical[0], shape.apical[1], "--", color=color, lw=0.9, gid="apical")
    a.plot(shape.basal[0], shape.basal[1], ":", color=color, lw=1.1, gid="basal")
    if mark_inverted:
        for det, curve in zip(shape.face_det(), (shape.apical, shape.basal)):
            bad = det < 0
            if bad.any():
                a.plot(np.where(bad, curve[0], np.nan), np.where(bad, curve[1], np.nan), "-",
                       color="red", lw=2.6, alpha=0.55, gid="inverted", solid_capstyle="butt")
    return mid


def plot_shapes(shapes, labels=None, ax=None, spacing=None, mark_crease=True):
    """Deformed shapes: midline (solid), apical (dashed) and basal (dotted) faces, true scale.

    Lengths in units of ell, with equal aspect, the midline starting at the
    origin (``galerkin_rod.shapes``).  By default each shape gets its own
    panel (small multiples with shared, honest axes: no offsets), the panel
    title is its label, and a legend outside the panels explains the line
    styles.  Shapes past the crease (``Shape.past_crease``: ``det F < 0`` on a
    face, section 2.1) carry the red note :data:`PAST_CREASE_NOTE`, and the
    parts of a face that are folded over themselves are overlaid in red.

    Parameters
    ----------
    shapes : sequence of Shape
    labels : sequence of str, optional
        One per shape (typeset by :func:`math_label`).
    ax : Axes or sequence of Axes, optional
        One Axes: all shapes overlaid in it, at their true positions (told
        apart by colour and the legend).  One Axes per shape: small multiples
        drawn into those.  ``None``: a new pyplot figure of small multiples.
    spacing : None
        Deprecated and ignored: vertical offsets made the r2 axis meaningless.
    mark_crease : bool
        Mark the shapes past the crease (default ``True``).

    Returns
    -------
    fig : Figure
    ax : Axes (overlay) or ndarray of Axes (one per shape)
        Line ``gid``: ``"midline"``, ``"apical"``, ``"basal"``, ``"inverted"``
        (the red overlay).  The aspect is equal with ``adjustable="box"``, so
        ``set_xlim`` / ``set_ylim`` are honoured afterwards.
    """
    if spacing is not None:
        warnings.warn("plot_shapes(spacing=...) is deprecated and ignored: each shape is drawn "
                      "at its true position (in its own panel by default)", DeprecationWarning,
                      stacklevel=2)
    shapes = list(shapes)
    if not shapes:
        raise ValueError("shapes is empty; give at least one Shape")
    labels = _labels(labels, len(shapes))
    lo, hi = _bbox(shapes)
    width, height = hi - lo
    colors = [f"C{i % 10}" for i in range(len(shapes))]
    overlay = ax is not None and np.ndim(ax) == 0
    if overlay:
        fig, axes = ax.figure, [ax] * len(shapes)
    elif ax is not None:
        axes = list(np.ravel(ax))
        if len(axes) != len(shapes):
            raise ValueError(f"got {len(axes)} axes for {len(shapes)} shapes; pass one Axes "
                             "(overlay) or one per shape")
        fig = axes[0].figure
    else:
        nrows, ncols = _grid(len(shapes), width >= height)
        fig, grid = _pyplot().subplots(nrows, ncols, sharex=True, sharey=True, squeeze=False,
                                       figsize=_figsize(nrows, ncols, width, height),
                                       layout="constrained")
        axes = list(grid.flat)
        for extra in axes[len(shapes):]:
            extra.set_visible(False)
        axes = axes[:len(shapes)]
    any_past = False
    for a, shape, label, color in zip(axes, shapes, labels, colors):
        past = mark_crease and shape.past_crease
        any_past = any_past or past
        mid = _draw_shape(a, shape, color, mark_crease)
        if overlay:
            text = (label or "") + (f" ({PAST_CREASE_NOTE})" if past else "")
            mid.set_label(text or "_nolegend_")
            continue
        title = "\n".join(filter(None, [label, PAST_CREASE_NOTE if past else None]))
        if title:
            a.set_title(title, fontsize="small", color="red" if past else "black")
    for a in dict.fromkeys(axes):
        a.set_xlim(lo[0], hi[0])
        a.set_ylim(lo[1], hi[1])
        a.set_aspect("equal", adjustable="box")
    for a in dict.fromkeys(axes):
        if overlay or a.get_subplotspec() is None or a.get_subplotspec().is_last_row():
            a.set_xlabel(r"$r_1/\ell$")
        if overlay or a.get_subplotspec() is None or a.get_subplotspec().is_first_col():
            a.set_ylabel(r"$r_2/\ell$")
    handles = _shape_style_handles(any_past)
    if overlay:
        state = [ln for ln in ax.get_lines() if ln.get_gid() == "midline" and
                 not ln.get_label().startswith("_")]
        ax.legend(handles=state + handles, loc="upper left", bbox_to_anchor=(1.02, 1.0),
                  borderaxespad=0.0, fontsize="small")
        return fig, ax
    if _owns_layout(fig) and ax is None:
        fig.legend(handles=handles, loc="outside lower center", ncols=len(handles),
                   fontsize="small")
    else:
        axes[-1].legend(handles=handles, loc="upper left", bbox_to_anchor=(1.02, 1.0),
                        borderaxespad=0.0, fontsize="small")
    return fig, np.array(axes, dtype=object)


def _shape_style_handles(with_inverted):
    from matplotlib.lines import Line2D
    handles = [Line2D([], [], color="k", ls="-", lw=1.4, label="midline"),
               Line2D([], [], color="k", ls="--", lw=0.9,
                      label=r"apical face ($x_2 = -\varepsilon/2$)"),
               Line2D([], [], color="k", ls=":", lw=1.1,
                      label=r"basal face ($x_2 = +\varepsilon/2$)")]
    if with_inverted:
        handles.append(Line2D([], [], color="red", lw=2.6, alpha=0.55,
                              label=r"face folded over ($\det F < 0$)"))
    return handles


# --------------------------------------------------------------------------- branches
def _stability_pieces(branch):
    """The branch as polylines of constant stability: list of (sigma, eta, stable).

    A step whose end points differ in stability is split at the located
    ``"stability"`` event inside it; without one (e.g. the first step off
    the marginally stable bifurcation point) the whole step counts as unstable.
    """
    sig, eta, st = branch.sigma, branch.eta, np.asarray(branch.stable, bool)
    cuts = {e.index: e for e in branch.events if e.kind == "stability" and e.converged}
    pieces = []  # (sigma list, eta list, stable)

    def add(s0, e0, s1, e1, stable):
        if pieces and pieces[-1][2] == stable and pieces[-1][0][-1] == s0 and pieces[-1][1][-1] == e0:
            pieces[-1][0].append(s1)
            pieces[-1][1].append(e1)
        else:
            pieces.append(([s0, s1], [e0, e1], stable))

    for i in range(len(sig) - 1):
        if st[i] == st[i + 1]:
            add(sig[i], eta[i], sig[i + 1], eta[i + 1], bool(st[i]))
        elif i in cuts:
            ev = cuts[i]
            add(sig[i], eta[i], ev.sigma, ev.eta, bool(st[i]))
            add(ev.sigma, ev.eta, sig[i + 1], eta[i + 1], bool(st[i + 1]))
        else:
            add(sig[i], eta[i], sig[i + 1], eta[i + 1], False)
    if len(sig) == 1:
        pieces.append(([sig[0]], [eta[0]], bool(st[0])))
    return [(np.array(a), np.array(b), c) for a, b, c in pieces]


def _is_discrete(event):
    """Whether an event's location belongs to the discretization (see DISCRETE_EVENT_KINDS).

    ``Event.discrete`` is False for an event of the continuum problem (the
    continuum end of the branch, :func:`galerkin_rod.continuum.end_at_continuum`);
    among the events located on the N-mode problem, only the kinds of
    :data:`DISCRETE_EVENT_KINDS` are the discretization's own (the others
    converge spectrally to their continuum location).
    """
    return event.kind in DISCRETE_EVENT_KINDS and getattr(event, "discrete", True)


def _resolution(branch):
    """What the branch was computed with, in words (from ``Branch.metadata``)."""
    m = branch.metadata or {}
    parts = []
    p = m.get("params")
    if isinstance(p, dict) and {"eps", "alpha", "gamma"} <= set(p):
        parts.append(rf"$\varepsilon$ = {p['eps']:g}, $\alpha$ = {p['alpha']:g}, "
                     rf"$\gamma$ = {p['gamma']:g}")
    disc = m.get("discretization")
    res = []
    if m.get("n_modes") is not None:
        res.append(f"N = {m['n_modes']} modes")
    elif m.get("size") is not None:
        res.append(f"{m['size']} unknowns")
    if m.get("surface"):
        res.append(f"{m['surface']} surface")
    if disc or res:
        parts.append(" ".join(filter(None, [disc, ", ".join(res)])))
    s = m.get("settings") or {}
    tols = []
    if s.get("newton_tol") is not None:
        tols.append(f"Newton tol {s['newton_tol']:.0e}")
    if s.get("event_tol") is not None:
        tols.append(f"events to {s['event_tol']:.0e}")
    if tols:
        parts.append(", ".join(tols))
    if len(parts) > 1:               # parameters on the first line, resolution on the second
        return parts[0] + "\n" + "; ".join(parts[1:])
    return "".join(parts)


def _n_label(branch):
    n = (branch.metadata or {}).get("n_modes")
    return f"discrete, N = {n}" if n is not None else "discrete"


def plot_branch(branch, ax=None, mirror=False, events=True, sigma_on_x=True, color=None,
                label=None, continuum=None, info=True, points=None):
    """Bifurcation diagram of a branch: stable parts solid, unstable dashed.

    Parameters
    ----------
    branch : Branch
    ax : Axes, optional
    mirror : bool
        Also draw the Z2 image (eta -> -eta, same sigma and stability).
    events : bool
        Mark events by kind (one legend entry per kind).  Events whose
        location is a property of the discretization (:data:`DISCRETE_EVENT_KINDS`,
        or an event attribute ``discrete``) are drawn open and labelled
        "discrete, N = ..."; the end of the trace is marked when it is not
        at an event.
    sigma_on_x : bool
        Parameter sigma on the horizontal axis and eta vertical (the usual
        bifurcation diagram, as in the paper's fig. 8); ``False`` swaps them.
    color, label : optional
        Line colour and legend label of the branch.
    continuum : sequence of events, optional
        Continuum locations to show next to the discrete ones, e.g. the
        :class:`~galerkin_rod.first_integrals.ContinuumEvent` of
        ``locate_crease`` or ``locate_ellipticity_limit`` (anything with
        ``kind``, ``eta``, ``sigma``); drawn as red open markers labelled
        "(continuum)".
    info : bool
        Write the parameters and the resolution and tolerances the branch was
        computed with (``Branch.metadata``) as the axes title, unless the
        axes already have one.
    points : bool, optional
        Dots at the computed points; default: when the branch has fewer
        than 40 points (the lines between them are straight segments).

    Returns
    -------
    fig, ax
        Each piece of constant stability is one ``Line2D`` with ``gid``
        ``"stable"`` or ``"unstable"``; pieces meet at the located stability
        events.  The legend (outside the axes, to the right) explains the
        line styles and the markers.
    """
    fig, ax = _new_axes(ax, figsize=(7.5, 4.2))
    color = color or "C0"
    sign_list = (1.0, -1.0) if mirror else (1.0,)
    points = len(branch) < 40 if points is None else bool(points)

    def xy(sig, eta):
        return (sig, eta) if sigma_on_x else (eta, sig)

    pieces = _stability_pieces(branch)
    for sgn in sign_list:
        for k, (sig, eta, st) in enumerate(pieces):
            ax.plot(*xy(sig, sgn * eta), STABLE_STYLE if st else UNSTABLE_STYLE, color=color,
                    gid="stable" if st else "unstable",
                    label=label if (label and sgn > 0 and k == 0) else None)
        if points:
            ax.plot(*xy(branch.sigma, sgn * branch.eta), ".", color=color, ms=3, gid="points",
                    label="computed points" if sgn > 0 else None)
    present = {st for _, _, st in pieces}
    have = set(ax.get_legend_handles_labels()[1])
    for st in (True, False):
        name = "stable" if st else "unstable"
        if st in present and name not in have:
            ax.plot([], [], STABLE_STYLE if st else UNSTABLE_STYLE, color=color, label=name,
                    gid=f"legend:{name}")
    if events:
        for sgn in sign_list:
            _mark_events(ax, branch, sgn, xy, first=sgn > 0)
    for ev in continuum or ():
        for sgn in sign_list:
            if not (np.isfinite(ev.eta) and np.isfinite(ev.sigma)):
                continue
            ax.plot(*xy([ev.sigma], [sgn * ev.eta]), linestyle="none",
                    marker=EVENT_MARKERS.get(ev.kind, "D"), color="red", mfc="none", ms=9,
                    mew=1.2, gid=f"continuum:{ev.kind}",
                    label=f"{ev.kind} (continuum)" if sgn > 0 else None)
    ax.set_xlabel(r"$\sigma$" if sigma_on_x else r"$\eta$")
    ax.set_ylabel(r"$\eta$" if sigma_on_x else r"$\sigma$")
    text = _resolution(branch) if info else ""
    if text and not ax.get_title() and not ax.get_title(loc="left"):
        ax.set_title(text, fontsize="small", loc="left")
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0, fontsize="small")
    return fig, ax


def _mark_events(ax, branch, sgn, xy, first):
    seen = set()
    stops = [ev for ev in branch.events if ev.kind == "stop"]

    def at(ev, other):
        return (math.isclose(ev.sigma, other.sigma, abs_tol=1e-12)
                and math.isclose(ev.eta, other.eta, abs_tol=1e-12))

    located = [ev for ev in branch.events if ev.kind != "stop"]
    for ev in branch.events:
        if not (np.isfinite(ev.eta) and np.isfinite(ev.sigma)):
            continue
        discrete = ev.kind != "stop" and _is_discrete(ev)
        if ev.kind == "stop":
            if any(at(ev, other) for other in located):
                continue        # the trace ended at an event: that marker says it
            name = f"end of trace ({branch.status})"
        else:
            name = (f"{ev.kind} ({_n_label(branch)})" if discrete
                    else f"{ev.kind} (continuum limit)" if not getattr(ev, "discrete", True)
                    else ev.kind)
            if any(at(ev, stop) for stop in stops):
                name += ", end of trace"
        lab = name if (first and name not in seen) else None
        seen.add(name)
        filled = ev.converged and not discrete
        ax.plot(*xy([ev.sigma], [sgn * ev.eta]), linestyle="none",
                marker=EVENT_MARKERS.get(ev.kind, "D"), color="k", mfc="k" if filled else "white",
                ms=6 if discrete else 5, label=lab, gid=f"event:{ev.kind}", zorder=3)
