"""gr.truncation_study (issue 10, item 6): value, continuum error, estimate and time against N.

Every expected value comes from a route the study does not use for that number: the closed
forms evaluated here, a finer Galerkin basis marched (not the series), the continuum events of
``validation/results/events_continuum.json`` (the slow first-integral route of
``locate_ellipticity_limit``), and the crease located on a 48-mode branch.
"""
import json
import math
import subprocess
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from hypothesis import given, settings  # noqa: E402

import galerkin_rod as gr  # noqa: E402
from galerkin_rod import CANONICAL, GalerkinRod, Params  # noqa: E402
from galerkin_rod.analytic import critical_mode, sigma_c  # noqa: E402
from galerkin_rod.pitchfork import pitchfork  # noqa: E402
from galerkin_rod.study import CLOSED_FORM_ULPS, TruncationStudy, truncation_study  # noqa: E402

from strategies import examples, params as params_st  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
ULP = np.finfo(float).eps


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


@pytest.fixture(scope="module")
def sigma_study():
    return truncation_study(CANONICAL, ("sigma", 0.05), (4, 8, 16, 24), repeats=1)


# ------------------------------------------------------------------ the closed-form quantities
@settings(max_examples=examples(0.4))
@given(params_st())
def test_sigma_c_error_is_at_rounding_for_every_n(prm):
    """The 2 pi mode lies in every basis: the pencil's sigma_c is eq. (sigmac) to rounding."""
    st = truncation_study(prm, "sigma_c", (1, 2, 3, 5, 8), repeats=1)
    ref = float(sigma_c(prm))
    assert st.reference == ref
    assert np.all(st.error <= CLOSED_FORM_ULPS * ULP * ref), st.table()
    assert np.all(st.covered) and st.status == ("ok",) * 5
    assert np.all(st.time > 0)


def test_kappa_matches_eq_k():
    st = truncation_study(CANONICAL, "kappa", (1, 4), repeats=1)
    k = critical_mode(CANONICAL).kappa
    assert st.reference == k
    assert np.all(np.abs(st.value - k) <= CLOSED_FORM_ULPS * ULP * abs(k))


@settings(max_examples=examples(0.2))
@given(params_st())
def test_beta2_is_converged_for_every_n_from_2(prm):
    """u~_etaeta has wavenumbers 0, 2 pi, 4 pi: the modal reduction is exact from N = 2."""
    st = truncation_study(prm, "beta2", (2, 3, 4, 8), repeats=1)
    b = float(pitchfork(prm).beta2)
    assert st.reference == b
    assert np.all(np.abs(st.value - b) <= 1e-11 * max(1.0, abs(b))), st.table()


# ------------------------------------------------------------------ sigma(eta)
def test_sigma_error_decreases_with_n_and_the_estimate_covers(sigma_study):
    st = sigma_study
    eta = 0.05
    # an independent reference: a finer basis, marched from the pitchfork (not the series, not
    # the first-integral route the study uses)
    ref = GalerkinRod(CANONICAL, 64).equilibria([eta], method="march")[0].sigma
    assert st.reference == pytest.approx(ref, abs=1e-11)
    assert st.reference_error < 1e-10
    true = np.abs(st.value - ref)
    assert np.all(np.diff(true) < 0), true                        # converging in N
    assert true[0] > 1e3 * true[-1]
    assert np.all(st.estimate + 1e-11 >= true), (st.estimate, true)  # the estimate covers
    # and does not overstate by more than 100 times where resolved
    assert np.all(st.estimate[true > 1e-10] <= 100 * true[true > 1e-10])
    # the values are the N-mode answers of the public call
    for n, v in zip(st.n_modes, st.value):
        assert v == GalerkinRod(CANONICAL, int(n)).equilibrium(eta).sigma


def test_sigma_study_result_serialises_and_tabulates(sigma_study):
    d = sigma_study.to_dict()
    text = json.dumps(d, allow_nan=False)
    back = json.loads(text)
    assert back["n_modes"] == [4, 8, 16, 24] and back["quantity"] == ["sigma", 0.05]
    assert back["covered"] == [bool(c) for c in sigma_study.covered]
    assert len(sigma_study.table().splitlines()) == 2 + 4


def test_past_the_continuum_end_failures_are_recorded_not_raised(monkeypatch):
    """eta = 0.125 is past the canonical ellipticity limit (0.11659): the 4-mode problem is still
    elliptic there but the 8-mode one has no elliptic state next to it (refused, no_continuum),
    the 8-mode state is not elliptic, and no continuum reference exists; the study says so and
    does not crash."""
    from galerkin_rod import study
    monkeypatch.setattr(study, "REFERENCE_NODES", (128, 256))    # both routes fail, quickly
    monkeypatch.setattr(study, "REFERENCE_MAX_N", 24)
    st = truncation_study(CANONICAL, ("sigma", 0.125), (4, 8), repeats=1)
    assert "no continuum solution behind it" in st.status[0] and math.isnan(st.value[0])
    assert "not a continuum state" in st.status[1] and math.isnan(st.value[1])
    assert math.isnan(st.reference)
    assert "first-integral route failed" in st.reference_method
    assert "resolved_equilibria failed" in st.reference_method
    assert not st.covered.any()


# ------------------------------------------------------------------ events
def test_crease_converges_to_the_continuum_crease():
    st = truncation_study(CANONICAL, ("event", "crease"), (4, 8, 16), repeats=1)
    fine = [e for e in GalerkinRod(CANONICAL, 48).branch(stop_at=("crease",)).events
            if e.kind == "crease"][0]
    assert st.reference == pytest.approx(fine.eta, abs=1e-10)
    assert np.all(np.diff(st.error) < 0) and st.error[-1] < 1e-10
    assert np.all(st.covered)


def test_discrete_ellipticity_event_converges_algebraically_to_the_continuum_limit():
    """eta_N - eta_e ~ N^-1.8 (issue 10); the reference is the continuum end of gr.branch."""
    st = truncation_study(CANONICAL, ("event", "ellipticity"), (8, 16), repeats=1)
    with open(ROOT / "validation" / "results" / "events_continuum.json") as fh:
        old = json.load(fh)["continuum"]["ellipticity"]
    assert st.reference == pytest.approx(old["eta"], abs=3e-6)
    assert np.all(st.value > st.reference)       # the discrete problem loses ellipticity later
    ratio = st.error[0] / st.error[1]
    assert 2.0 < ratio < 4.0                     # an algebraic rate of 1-2 in N
    assert np.array_equal(st.covered, st.estimate + st.reference_error >= st.error)
    fig, axes = st.plot()
    marked = [ln for ln in axes[1].get_lines() if ln.get_gid() == "not_covered"]
    assert len(marked) == (0 if st.covered.all() else 1)


# ------------------------------------------------------------------ the figure
def test_plot_draws_work_precision_and_error_against_n(sigma_study):
    fig, axes = sigma_study.plot()
    assert len(axes) == 2 and fig in map(plt.figure, plt.get_fignums())
    wp = [ln for ln in axes[0].get_lines() if ln.get_gid() == "work_precision"][0]
    assert np.allclose(wp.get_xdata(), sigma_study.time)
    assert np.allclose(wp.get_ydata(), sigma_study.error)
    assert [p for p in axes[0].patches if p.get_gid() == "reference_bar"]
    assert axes[0].get_xscale() == "log" and axes[0].get_yscale() == "log"
    assert {ln.get_gid() for ln in axes[1].get_lines()} >= {"error", "estimate"}
    assert len(axes[0].texts) == 4                      # every point labelled by its N
    assert "$" in axes[0].get_ylabel()                  # mathtext
    assert fig.legends and not axes[0].get_legend()     # the legend is outside the data


def test_plot_into_one_given_axes_draws_only_work_precision():
    st = truncation_study(CANONICAL, "sigma_c", (1, 2), repeats=1)
    fig, ax = plt.subplots()
    out_fig, out_ax = st.plot(ax=ax)
    assert out_fig is fig and out_ax is ax
    y = [ln for ln in ax.get_lines() if ln.get_gid() == "work_precision"][0].get_ydata()
    assert np.all(np.isfinite(y)) and np.all(y > 0)     # zero errors drawn on the floor
    assert ax.get_legend() is not None


# ------------------------------------------------------------------ bad input
@pytest.mark.parametrize("quantity, match", [
    ("sigma_cc", "quantity = 'sigma_cc' is not one of"),
    ("sigma", r"needs an amplitude"),
    (("sigma", 0.0), "eta = 0.0 is outside the allowed range"),
    (("event", "fold"), "event kind = 'fold' is not one of"),
    (("event", "crease", "mu"), "event coordinate = 'mu'"),
    (("sigma", 0.1, 2), "is not one of"),
    (3, "quantity = 3 is not one of"),
])
def test_unknown_quantities_are_refused(quantity, match):
    with pytest.raises(ValueError, match=match):
        truncation_study(CANONICAL, quantity, (4,))


@pytest.mark.parametrize("n_modes, exc, match", [
    ((), ValueError, "empty"),
    ((8, 4), ValueError, "strictly increasing"),
    ((4, 4), ValueError, "strictly increasing"),
    ((0, 4), ValueError, r"n_modes\[0\] = 0 is outside the allowed range \[1, inf\)"),
    ((2.5,), ValueError, "not an integer"),
    ((True,), TypeError, "bool"),
    (8, TypeError, "sequence of basis sizes"),
])
def test_bad_n_modes_are_refused(n_modes, exc, match):
    with pytest.raises(exc, match=match):
        truncation_study(CANONICAL, "sigma_c", n_modes)


def test_beta2_needs_two_modes_and_the_truncated_surface():
    with pytest.raises(ValueError, match=r"n_modes\[0\] = 1 is outside the allowed range \[2"):
        truncation_study(CANONICAL, "beta2", (1, 2))
    with pytest.raises(ValueError, match="surface = 'exact'.*truncated"):
        truncation_study(CANONICAL, "beta2", (2,), surface="exact")


def test_other_bad_arguments():
    with pytest.raises(ValueError, match="repeats = 0 is outside"):
        truncation_study(CANONICAL, "sigma_c", (1,), repeats=0)
    with pytest.raises(ValueError, match="surface = 'flat'"):
        truncation_study(CANONICAL, "sigma_c", (1,), surface="flat")
    with pytest.raises(TypeError, match="params must be a galerkin_rod.Params"):
        truncation_study((0.1, 0.2, 5.0), "sigma_c", (1,))
    with pytest.raises(TypeError, match="estimate"):
        truncation_study(CANONICAL, "sigma_c", (1,), estimate="no")


def test_without_estimates():
    st = truncation_study(Params(0.2, 0.5, 3.0), "sigma_c", (1, 2), repeats=1, estimate=False)
    assert np.all(np.isnan(st.estimate)) and st.estimate_method == "not computed"


# ------------------------------------------------------------------ the package door
def test_exported_lazily():
    assert gr.truncation_study is truncation_study
    assert gr.study.TruncationStudy is TruncationStudy
    probe = ("import galerkin_rod, sys; import galerkin_rod.study\n"
             "print([m for m in ('scipy.optimize', 'scipy.linalg', 'matplotlib', 'pyfftw') "
             "if m in sys.modules])")
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, cwd=ROOT,
                         check=True, env={"PYTHONPATH": str(ROOT), "PATH": ""})
    assert out.stdout.strip() == "[]"
