"""Figures of galerkin_rod.plotting (issue 11, item 4): pyplot figures, legends, honest axes."""
import math
import warnings

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from galerkin_rod import CANONICAL, GalerkinRod  # noqa: E402
from galerkin_rod.first_integrals import ContinuumEvent  # noqa: E402
from galerkin_rod.plotting import (PAST_CREASE_NOTE, math_label, plot_branch,  # noqa: E402
                                   plot_fields, plot_shapes)
from galerkin_rod.shapes import deformed_shape  # noqa: E402

EPS, MU = 0.1, 3.56                      # about the canonical straight state, mu0 = 3.5604
#: theta = A (1 - cos 2 pi x): the crease margin 1 - (eps/2) mu^2 |theta'| has its minimum
#: 1 - (eps/2) mu^2 2 pi A, zero at A_crease:
A_CREASE = 1.0 / (0.5 * EPS * MU**2 * 2 * math.pi)


@pytest.fixture(autouse=True)
def _close_figures():
    plt.close("all")
    yield
    plt.close("all")


@pytest.fixture(scope="module")
def branch():
    return GalerkinRod(CANONICAL, 8).branch()


def _shape(A, m=801):
    x = np.linspace(0.0, 1.0, m)
    return deformed_shape(np.full(m, MU), A * (1 - np.cos(2 * math.pi * x)), EPS, x=x)


def _shapes():
    """One shape before the crease, two past it (A = 0.4, 1.6 A_crease)."""
    return [_shape(f * A_CREASE) for f in (0.4, 1.6, 3.0)]


def _extent(artist, fig):
    fig.canvas.draw()
    return artist.get_window_extent(fig.canvas.get_renderer())


# ------------------------------------------------------------------ pyplot figures
@pytest.mark.parametrize("make", [
    lambda br: plot_branch(br),
    lambda br: plot_fields(_shapes(), ["a", "b", "c"]),
    lambda br: plot_shapes(_shapes()),
])
def test_figures_without_ax_are_pyplot_figures(branch, make):
    """Issue 11: ``fig, ax = plot_branch(br); plt.show()`` showed nothing (no manager)."""
    before = set(plt.get_fignums())
    fig, _ = make(branch)
    assert set(plt.get_fignums()) - before == {fig.number}
    assert plt.gcf() is fig
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")        # Agg: "non-interactive, cannot be shown"
        fig.show()                             # raised AttributeError for a bare Figure


def test_given_axes_make_no_new_figure(branch):
    fig, (a, b) = plt.subplots(1, 2)
    n = len(plt.get_fignums())
    assert plot_branch(branch, ax=a) == (fig, a)
    f2, axes = plot_shapes(_shapes(), ax=b)
    assert f2 is fig and axes is b and len(plt.get_fignums()) == n


# ------------------------------------------------------------------ bifurcation diagram
def _legend_entries(ax):
    leg = ax.get_legend()
    return {t.get_text(): h for t, h in zip(leg.get_texts(), leg.legend_handles)}


def test_branch_legend_explains_styles_resolution_and_discrete_events(branch):
    fig, ax = plot_branch(branch, mirror=True)
    entries = _legend_entries(ax)
    assert entries["unstable"].get_linestyle() == "--"       # the canonical branch: all unstable
    assert "stable" not in entries                           # no style shown that is not drawn
    assert {"bifurcation", "crease"} <= set(entries)
    ell = "ellipticity (discrete, N = 8)"             # the 8-mode problem's own event
    assert ell in entries and entries[ell].get_markerfacecolor() == "white"   # open marker
    end = "ellipticity (continuum limit), end of trace"   # the continuum end of the branch
    assert end in entries and entries[end].get_markerfacecolor() == "k"
    assert entries["crease"].get_markerfacecolor() == "k"
    title = ax.get_title(loc="left")
    assert "N = 8 modes" in title and "Newton tol 1e-10" in title and "events to 1e-10" in title
    assert r"$\varepsilon$ = 0.1" in title
    leg, frame = _extent(ax.get_legend(), fig), _extent(ax, fig)
    assert leg.x0 >= frame.x1                                 # outside the axes


def test_branch_continuum_events_and_the_discrete_flag(branch):
    """Event.discrete decides: the continuum end is drawn filled, the N-mode event open;
    first-integral events passed as ``continuum=`` are drawn in red."""
    cont = [ContinuumEvent("ellipticity", 0.1165927, 0.2454481, 5e-7, "docs/branch.md")]
    kinds = {e.discrete for e in branch.events_of("ellipticity")}
    assert kinds == {True, False}
    fig, ax = plot_branch(branch, continuum=cont)
    entries = _legend_entries(ax)
    assert "ellipticity (continuum limit), end of trace" in entries
    assert "ellipticity (discrete, N = 8)" in entries
    assert "crease (discrete, N = 8)" not in entries     # the crease converges spectrally
    assert entries["ellipticity (continuum)"].get_markeredgecolor() == "red"
    (line,) = [ln for ln in ax.get_lines() if ln.get_gid() == "continuum:ellipticity"]
    assert line.get_xdata()[0] == 0.2454481 and line.get_ydata()[0] == 0.1165927


def test_branch_end_not_at_an_event_is_marked():
    br = GalerkinRod(CANONICAL, 8).branch(max_steps=3)
    fig, ax = plot_branch(br)
    texts = set(_legend_entries(ax))
    assert any(t.startswith("end of trace (") for t in texts)
    assert "computed points" in texts                         # 4 points: the dots are shown
    (stop,) = [ln for ln in ax.get_lines() if ln.get_gid() == "event:stop"]
    assert stop.get_ydata()[0] == br.eta[-1]


def test_branch_keeps_a_title_the_caller_set(branch):
    fig, ax = plt.subplots()
    ax.set_title("mine")
    plot_branch(branch, ax=ax)
    assert ax.get_title() == "mine" and ax.get_title(loc="left") == ""


# ------------------------------------------------------------------ fields
def test_fields_legend_is_outside_and_labels_are_greek():
    shapes = _shapes()
    fig, axes = plot_fields(shapes, ["sigma = 0.2705, eta = 0.010", "b", "c"])
    assert axes[1].get_legend() is None and len(fig.legends) == 1
    texts = [t.get_text() for t in fig.legends[0].get_texts()]
    assert texts[0] == r"$\sigma = 0.2705$, $\eta = 0.010$"
    leg = _extent(fig.legends[0], fig)
    for a in axes:
        assert not leg.overlaps(_extent(a, fig))
    assert [a.get_ylabel() for a in axes] == [r"$\mu$", r"$\vartheta$"]
    # into given axes: the legend goes to the right of the theta panel
    fig2, ax2 = plt.subplots(1, 2, figsize=(10, 3), layout="constrained")
    plot_fields(shapes, ["a", "b", "c"], axes=ax2)
    assert not _extent(ax2[1].get_legend(), fig2).overlaps(_extent(ax2[1], fig2))


@pytest.mark.parametrize("text, expected", [
    ("sigma = 0.2705, eta = 0.010", r"$\sigma = 0.2705$, $\eta = 0.010$"),
    ("theta at eps = 1e-3", r"$\vartheta$ at $\varepsilon = 1e-3$"),
    ("sigma_c < 1", r"$\sigma_c < 1$"),
    ("metadata of the beta2 scan", r"metadata of the $\beta''(0)$ scan"),
    (r"$\eta$ = 0.1, sigma", r"$\eta$ = 0.1, sigma"),           # already mathtext: untouched
    ("N = 24", "N = 24"),
])
def test_math_label(text, expected):
    assert math_label(text) == expected


# ------------------------------------------------------------------ shapes
def test_shapes_small_multiples_with_honest_axes():
    shapes = _shapes()
    fig, axes = plot_shapes(shapes, ["eta = 0.01", "eta = 0.05", "eta = 0.09"])
    assert len(axes) == 3
    for a, s in zip(axes, shapes):
        lines = {ln.get_gid(): ln for ln in a.get_lines()}
        # no vertical offsets: every curve at its computed position
        np.testing.assert_array_equal(lines["midline"].get_ydata(), s.midline[1])
        np.testing.assert_array_equal(lines["apical"].get_ydata(), s.apical[1])
        np.testing.assert_array_equal(lines["basal"].get_xdata(), s.basal[0])
        assert a.get_aspect() == 1.0 and a.get_adjustable() == "box"
        assert a.get_ylim() == axes[0].get_ylim() and a.get_xlim() == axes[0].get_xlim()
    # the shapes fill their panels: the union of the curves spans at least 85 % of each axis
    pts = np.concatenate([np.concatenate([s.midline, s.apical, s.basal], axis=1) for s in shapes], 1)
    xlim, ylim = axes[0].get_xlim(), axes[0].get_ylim()
    assert np.ptp(pts[0]) >= 0.85 * (xlim[1] - xlim[0])
    assert np.ptp(pts[1]) >= 0.85 * (ylim[1] - ylim[0])
    # and the panels fill the figure: axes cover at least a third of it
    fig.canvas.draw()
    area = sum(_extent(a, fig).width * _extent(a, fig).height for a in axes)
    assert area >= fig.bbox.width * fig.bbox.height / 3


def test_shapes_legend_explains_line_styles_and_is_outside_the_shapes():
    fig, axes = plot_shapes(_shapes())
    (leg,) = fig.legends
    styles = {t.get_text(): h.get_linestyle() for t, h in zip(leg.get_texts(), leg.legend_handles)}
    assert styles["midline"] == "-"
    assert styles[r"apical face ($x_2 = -\varepsilon/2$)"] == "--"
    assert styles[r"basal face ($x_2 = +\varepsilon/2$)"] == ":"
    assert r"face folded over ($\det F < 0$)" in styles
    box = _extent(leg, fig)
    assert not any(box.overlaps(_extent(a, fig)) for a in axes)


def test_shapes_past_the_crease_are_marked():
    shapes = _shapes()
    assert [s.past_crease for s in shapes] == [False, True, True]
    fig, axes = plot_shapes(shapes, ["a", "b", "c"])
    titles = [a.title for a in axes]
    assert titles[0].get_text() == "a" and PAST_CREASE_NOTE not in titles[0].get_text()
    for t in titles[1:]:
        assert t.get_text().endswith("\n" + PAST_CREASE_NOTE)
        assert matplotlib.colors.same_color(t.get_color(), "red")
    assert not [ln for ln in axes[0].get_lines() if ln.get_gid() == "inverted"]
    red = [ln for ln in axes[2].get_lines() if ln.get_gid() == "inverted"]
    apical, basal = shapes[2].face_det()
    assert len(red) == 2                                       # both faces fold somewhere
    np.testing.assert_array_equal(np.isfinite(red[0].get_xdata()), apical < 0)
    np.testing.assert_array_equal(np.isfinite(red[1].get_xdata()), basal < 0)


def test_shapes_overlay_in_one_axes_and_set_xlim_is_honoured():
    shapes = _shapes()
    fig, ax = plt.subplots()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        out = plot_shapes(shapes, ["a", "b", "c"], ax=ax)
        ax.set_xlim(-0.2, 0.5)
        ax.set_ylim(-0.6, 0.4)
        fig.canvas.draw()
    assert out == (fig, ax)
    assert ax.get_xlim() == (-0.2, 0.5) and ax.get_ylim() == (-0.6, 0.4)
    mids = [ln for ln in ax.get_lines() if ln.get_gid() == "midline"]
    for ln, s in zip(mids, shapes):
        np.testing.assert_array_equal(ln.get_ydata(), s.midline[1])   # no offsets
    texts = [t.get_text() for t in ax.get_legend().get_texts()]
    assert texts[:3] == ["a", f"b ({PAST_CREASE_NOTE})", f"c ({PAST_CREASE_NOTE})"]
    # small multiples too
    fig, axes = plot_shapes(shapes)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        axes[0].set_xlim(0.0, 0.1)
        fig.canvas.draw()
    assert axes[1].get_xlim() == (0.0, 0.1)                  # shared x


def test_shapes_bad_arguments():
    shapes = _shapes()
    with pytest.raises(ValueError, match="labels"):
        plot_shapes(shapes, labels=["only one"])
    with pytest.raises(ValueError, match="got 2 axes for 3 shapes"):
        plot_shapes(shapes, ax=plt.subplots(1, 2)[1])
    with pytest.raises(ValueError, match="shapes is empty"):
        plot_shapes([])
    with pytest.warns(DeprecationWarning, match="spacing"):
        plot_shapes(shapes, spacing=0.5)
