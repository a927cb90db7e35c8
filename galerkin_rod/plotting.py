"""Matplotlib figures: fields, shapes and bifurcation diagrams.

Matplotlib is imported lazily, and figures are built with the object API
(``matplotlib.figure.Figure``), so nothing here selects or needs a GUI
backend: everything works headless (Agg) and ``fig.savefig(...)`` renders.
Every function returns ``(fig, ax)`` (or ``(fig, axes)``) and draws into
given axes when ``ax`` / ``axes`` is passed.
"""
from __future__ import annotations

import numpy as np

from .shapes import Shape

__all__ = ["plot_fields", "plot_shapes", "plot_branch", "STABLE_STYLE", "UNSTABLE_STYLE",
           "EVENT_MARKERS"]

#: Line styles of stable and unstable parts of a branch.
STABLE_STYLE = "-"
UNSTABLE_STYLE = "--"
#: Marker per event kind (other kinds use "D").
EVENT_MARKERS = {"bifurcation": "o", "fold": "s", "stability": "^", "stop": "x",
                 "crease": "v", "ellipticity": "P"}


def _new_axes(ax, ncols=1, figsize=(6.0, 4.0)):
    if ax is not None:
        axes = np.atleast_1d(ax)
        return axes.flat[0].figure, ax
    from matplotlib.figure import Figure
    fig = Figure(figsize=figsize, layout="constrained")
    axes = fig.subplots(1, ncols)
    return fig, axes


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
    return labels


def plot_fields(solutions, labels=None, axes=None):
    """``mu(x)`` and ``theta(x)`` of several equilibria side by side (paper figs. 9-10 style).

    Parameters
    ----------
    solutions : sequence of Shape or (x, mu, theta)
    labels : sequence of str, optional
        One per solution (e.g. ``"sigma = 0.21"``).
    axes : pair of Axes, optional

    Returns
    -------
    fig : Figure
    axes : ndarray of two Axes (mu, theta)
    """
    solutions = list(solutions)
    fig, axes = _new_axes(axes, ncols=2, figsize=(9.0, 3.6))
    for item, label in zip(solutions, _labels(labels, len(solutions))):
        x, mu, theta = _as_fields(item)
        axes[0].plot(x, mu, label=label)
        axes[1].plot(x, theta, label=label)
    for a, name in zip(axes, (r"$\mu$", r"$\vartheta$")):
        a.set_xlabel("$x$")
        a.set_ylabel(name)
    if labels is not None:
        axes[1].legend()
    return fig, axes


def plot_shapes(shapes, labels=None, ax=None, spacing=0.0):
    """Midlines (solid) with apical (dashed) and basal (dotted) boundaries, equal aspect.

    Parameters
    ----------
    shapes : sequence of Shape
    labels : sequence of str, optional
    ax : Axes, optional
    spacing : float
        Vertical offset between consecutive shapes (units of ell).

    Returns
    -------
    fig, ax
    """
    shapes = list(shapes)
    fig, ax = _new_axes(ax)
    for i, (shape, label) in enumerate(zip(shapes, _labels(labels, len(shapes)))):
        dy = -i * spacing
        (line,) = ax.plot(shape.midline[0], shape.midline[1] + dy, "-", label=label, gid="midline")
        ax.plot(shape.apical[0], shape.apical[1] + dy, "--", color=line.get_color(), lw=0.8, gid="apical")
        ax.plot(shape.basal[0], shape.basal[1] + dy, ":", color=line.get_color(), lw=0.8, gid="basal")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("$r_1$")
    ax.set_ylabel("$r_2$")
    if labels is not None:
        ax.legend()
    return fig, ax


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


def plot_branch(branch, ax=None, mirror=False, events=True, sigma_on_x=True, color=None,
                label=None):
    """Bifurcation diagram of a branch: stable parts solid, unstable dashed.

    Parameters
    ----------
    branch : Branch
    ax : Axes, optional
    mirror : bool
        Also draw the Z2 image (eta -> -eta, same sigma and stability).
    events : bool
        Mark events by kind (one legend entry per kind; ``"stop"`` omitted).
    sigma_on_x : bool
        Parameter sigma on the horizontal axis and eta vertical (the usual
        bifurcation diagram, as in the paper's fig. 8); ``False`` swaps them.
    color, label : optional
        Line colour and legend label of the branch.

    Returns
    -------
    fig, ax
        Each piece of constant stability is one ``Line2D`` with ``gid``
        ``"stable"`` or ``"unstable"``; pieces meet at the located stability
        events.
    """
    fig, ax = _new_axes(ax)
    color = color or "C0"
    sign_list = (1.0, -1.0) if mirror else (1.0,)

    def xy(sig, eta):
        return (sig, eta) if sigma_on_x else (eta, sig)

    pieces = _stability_pieces(branch)
    for sgn in sign_list:
        for k, (sig, eta, st) in enumerate(pieces):
            ax.plot(*xy(sig, sgn * eta), STABLE_STYLE if st else UNSTABLE_STYLE, color=color,
                    gid="stable" if st else "unstable",
                    label=label if (label and sgn > 0 and k == 0) else None)
        if events:
            _mark_events(ax, branch.events, sgn, xy, first=sgn > 0)
    ax.set_xlabel(r"$\sigma$" if sigma_on_x else r"$\eta$")
    ax.set_ylabel(r"$\eta$" if sigma_on_x else r"$\sigma$")
    if events or label:
        ax.legend(fontsize="small")
    return fig, ax


def _mark_events(ax, events, sgn, xy, first):
    seen, notes = set(), {}
    for ev in events:
        if ev.kind == "stop" or not np.isfinite(ev.eta):
            continue
        marker = EVENT_MARKERS.get(ev.kind, "D")
        lab = ev.kind if (first and ev.kind not in seen) else None
        seen.add(ev.kind)
        ax.plot(*xy([ev.sigma], [sgn * ev.eta]), linestyle="none", marker=marker, color="k",
                mfc="k" if ev.converged else "none", ms=5, label=lab, gid=f"event:{ev.kind}")
        key = (round(ev.sigma, 6), round(sgn * ev.eta, 6))
        notes.setdefault(key, []).append(ev.kind)
    if first:  # one annotation per location, e.g. "fold, stability"
        for (sig, eta), kinds in notes.items():
            ax.annotate(", ".join(dict.fromkeys(kinds)), xy(sig, eta), textcoords="offset points",
                        xytext=(4, 4), fontsize="x-small")
