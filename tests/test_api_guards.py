"""Issue 11, items 1-3 and 6: honest statuses, one sigma, no silent failures, resource guards.

One test per reproducer of the issue; expected values come from the definitions
(hand arithmetic on the tensions, the printed Table 1), never from the code under test.
"""
import math
import warnings

import numpy as np
import pytest

import galerkin_rod as gr
from galerkin_rod import CANONICAL, FirstIntegralRod, GalerkinRod, Params
from galerkin_rod import galerkin as galerkin_module
from galerkin_rod.branch import STATUSES


@pytest.fixture(scope="module")
def rod():
    return GalerkinRod(CANONICAL, 8)


@pytest.fixture(scope="module")
def eq(rod):
    return rod.equilibrium(0.05)


# ------------------------------------------------------------------ 1. statuses
def test_max_steps_is_not_completed(rod):
    br = rod.branch(max_steps=3)
    assert br.status == "max_steps" and br.status in STATUSES
    assert "max_steps = 3" in br.stop_reason and len(br) == 4


def test_requested_end_is_completed(rod):
    assert rod.branch(eta_max=0.03).status == "completed"          # eta_max
    br = rod.branch()                                               # the ellipticity event
    assert br.status == "completed" and "ellipticity" in br.stop_reason


def test_step_below_ds_min_says_so(rod):
    s = gr.ContinuationSettings(newton_max_iter=1, ds0=0.05, ds_min=0.02, ds_max=0.1,
                                ds_resolve=0.02)
    br = rod.branch(settings=s)
    assert br.status in ("step_too_small", "corrector_failed") and br.status != "completed"


# ------------------------------------------------------------------ 2. one sigma
def test_from_dimensional_returns_the_energy_sigma():
    p, sigma = Params.from_dimensional(h=10, ell=100, alpha1=1, alpha2=4, sigma_a=1600,
                                       sigma_b=900)
    assert sigma == pytest.approx(700 / 2500, rel=1e-15)            # (sa - sb)/(sa + sb) = 0.28
    assert gr.sigma_const_eq(sigma) == pytest.approx(0.14, rel=1e-15)   # eq. (const), half
    # directly comparable with sigma_c: the canonical Table 1 cell is 0.2707 (printed)
    q, s2 = Params.from_dimensional(h=10, ell=100, alpha1=1, alpha2=4, sigma_a=1500, sigma_b=1000)
    assert q.as_tuple() == pytest.approx((0.1, 0.2, 5.0)) and s2 == pytest.approx(0.2)
    assert round(float(gr.sigma_c(q)), 4) == 0.2707 > s2


def test_no_bifurcation_said_in_words():
    # README's dimensional example: gamma = 40 / (100 * 5) = 0.08, sigma_c = 1.91 > 1
    p, sigma = Params.from_dimensional(h=10, ell=100, alpha1=1, alpha2=4, sigma_a=30, sigma_b=10)
    assert sigma == 0.5
    with pytest.warns(gr.NoBifurcationWarning, match="no bifurcation for non-negative tensions"):
        cm = gr.critical_mode(p)
    assert cm.sigma_c > 1
    with pytest.warns(gr.NoBifurcationWarning):                    # the formula's branch,
        GalerkinRod(p, 4).branch(eta_max=0.01, sigma_bounds=(-5.0, 5.0))   # past |sigma| = 1
    with pytest.warns(gr.NoBifurcationWarning), pytest.raises(ValueError, match="sigma_bounds"):
        GalerkinRod(p, 4).branch(eta_max=0.01)                     # default bounds [-1, 1]
    with warnings.catch_warnings():
        warnings.simplefilter("error", gr.NoBifurcationWarning)
        gr.critical_mode(CANONICAL)                                 # sigma_c = 0.27: silent


# ----------------------------------------------------------- 3. no silent failures
def test_flags_must_be_bools():
    with pytest.raises(TypeError, match="printed = 'no'"):
        gr.pitchfork(CANONICAL, printed="no")
    with pytest.raises(TypeError, match="printed"):
        gr.pitchfork(CANONICAL, printed=1)
    assert gr.pitchfork(CANONICAL, printed=np.bool_(True)).source == "closed form, as printed"


def test_equilibrium_fields_follow_numpy(eq):
    m = eq.mu(0.5)
    assert np.ndim(m) == 0 and isinstance(float(m), float)
    assert np.ndim(eq.theta(0.25)) == 0
    x = np.linspace(0.0, 1.0, 12).reshape(3, 4)
    f = eq.fields(x)
    for v in (f.x, f.mu, f.mu_x, f.theta, f.theta_x):
        assert v.shape == (3, 4)
    np.testing.assert_array_equal(f.mu.ravel(), eq.mu(x.ravel()))
    assert eq.mu([0.1, 0.2]).shape == (2,)
    for bad in (1.5, -0.01, [0.2, 1.01], math.nan):
        with pytest.raises(ValueError, match=r"x.* is outside the allowed range \[0, 1\]"):
            eq.mu(bad)


def test_stop_at_single_string(rod):
    br = rod.branch(stop_at="crease")
    assert br.status == "completed" and "'crease' event" in br.stop_reason
    with pytest.raises(ValueError, match="unknown event kinds.*known"):
        rod.branch(stop_at="creese")


def test_branch_progress_true(rod, capsys):
    pytest.importorskip("tqdm")
    br = rod.branch(eta_max=0.05, progress=True)
    assert br.status == "completed"
    err = capsys.readouterr().err
    assert "step" in err and "eta =" in err
    with pytest.raises(TypeError, match="progress = 'yes'"):
        rod.branch(progress="yes")
    with pytest.raises(TypeError, match="progress = True must be None or a callable"):
        gr.trace_branch(rod, progress=True)


def test_counts_and_reals_reject_bools_and_fractions():
    with pytest.raises(ValueError, match="n = 2.5 is not an integer"):
        gr.critical_values(CANONICAL, 2.5)
    with pytest.raises(TypeError, match="n = True is a bool"):
        gr.critical_values(CANONICAL, True)
    assert len(gr.critical_values(CANONICAL, 3.0)) == 3 == len(gr.critical_values(CANONICAL,
                                                                                 np.int64(3)))
    with pytest.raises(TypeError, match="eps = True is a bool"):
        Params(True, 0.2, 5)
    assert Params(1, 0, 5).as_tuple() == (1.0, 0.0, 5.0)            # ints are fine
    with pytest.raises(TypeError, match="n_modes = True"):
        GalerkinRod(CANONICAL, True)


def test_eps_upper_bound():
    with pytest.raises(ValueError, match=r"eps = 1000000.0 is outside the allowed range \(0, 1\]"):
        Params(1e6, 0.2, 5.0)
    assert Params(1.0, 0.2, 5.0).eps == gr.EPS_MAX == 1.0


def test_sigma_c_takes_params():
    assert gr.sigma_c(CANONICAL) == gr.sigma_c(0.1, 0.2, 5.0)
    assert round(float(gr.sigma_c(CANONICAL)), 4) == 0.2707        # Table 1, printed
    with pytest.raises(TypeError):
        gr.sigma_c(CANONICAL, 0.2)
    with pytest.raises(TypeError, match="needs"):
        gr.sigma_c(0.1)


def test_gamma_zero_says_no_bifurcation():
    rod = GalerkinRod(Params(0.1, 0.2, 0.0), 4)
    with pytest.raises(ValueError, match="never bifurcates"):
        rod.sigma_c()
    with pytest.raises(ValueError, match="sigma_c is infinite"):
        gr.critical_mode(Params(0.1, 0.2, 0.0))


def test_first_integral_walk_bad_amplitudes():
    fi = FirstIntegralRod(CANONICAL)
    with pytest.raises(ValueError, match="non-empty"):
        fi.walk([])
    with pytest.raises(ValueError, match=r"etas\[0\] = -0.05 is outside the allowed range"):
        fi.walk([-0.05])
    with pytest.raises(ValueError, match=r"etas\[1\] = nan"):
        fi.walk([0.03, math.nan])


# --------------------------------------------------------------- 6. resource guards
def test_huge_rod_refused_with_the_memory_it_needs():
    # 374 doubles per N^2 measured (benchmarks/bench_size_guard.py): 8 * 374e12 B = 2.66 PiB
    with pytest.raises(ValueError, match=r"n_modes = 1000000 is too large: .* about 2.6\d* PiB"):
        GalerkinRod(CANONICAL, 10**6)
    with pytest.raises(ValueError, match="n_modes = 10000 is too large"):
        GalerkinRod(CANONICAL, 10**4)


def test_memory_estimate_against_the_allocated_tables():
    """The estimate covers what the tables hold (independently: nbytes of the arrays)."""
    r = GalerkinRod(CANONICAL, 16)
    ops = r._ops
    held = sum(a.nbytes for a in (ops.V, ops.D, ops.B, ops._Y, ops.Yt, ops.Dt, ops.Bt, r._gram,
                                  r._pair_grams))
    est = galerkin_module.memory_estimate(16, r.basis.n_quad)
    assert held <= est <= 2 * held
    for n in (1, 24, 100):       # the guard sizes the grid the basis will pick
        assert galerkin_module._default_n_quad(n) == gr.FourierDirichletBasis(n).n_quad


def test_memory_limit_and_large_warning(monkeypatch):
    monkeypatch.setattr(galerkin_module, "MEMORY_LIMIT", 10**6)
    with pytest.raises(ValueError, match="more than the 977 KiB of MEMORY_LIMIT"):
        GalerkinRod(CANONICAL, 24)
    monkeypatch.setattr(galerkin_module, "MEMORY_LIMIT", None)
    monkeypatch.setattr(galerkin_module, "LARGE_N_MODES", 4)
    with pytest.warns(gr.LargeProblemWarning, match="n_modes = 5 > 4"):
        GalerkinRod(CANONICAL, 5)
