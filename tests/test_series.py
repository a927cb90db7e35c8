"""Tests of the branch series (galerkin_rod.series) and its Taylor-mode jet (energy.GradientJet).

Independent routes:
* the jet's Taylor coefficients against Cauchy integrals of the energy
  partials evaluated on a circle in the complex eta plane (the polynomials
  and square roots of ``EnergyDensity.partial``, not the jet graph);
* ``2 s_2`` against the corrected closed form of beta''(0) (pitchfork.py,
  appendix B) and the modal reduction (reduction.py);
* ``s_4`` against a Richardson extrapolation of Newton solutions of the
  discrete problem, ``(sigma(eta) - sigma_c - s_2 eta^2) / eta^4``;
* the truncated series against converged equilibria (error O(eta^K));
* series-started Newton against the amplitude march (same discrete
  solutions), for both surfaces, both signs, and past the series' reach.
"""
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from galerkin_rod import CANONICAL, GalerkinRod, Params, pitchfork
from galerkin_rod.continuation import newton_equilibria, newton_equilibrium
from galerkin_rod.energy import EnergyDensity, GradientJet
from galerkin_rod.equilibrium import EquilibriumError, march_equilibria
from galerkin_rod.equilibrium import series_equilibria
from galerkin_rod.series import BranchSeries, branch_series
from strategies import examples as _examples
from strategies import params

ETAS = (0.02, 0.05, 0.08, 0.10)


# ------------------------------------------------------------------ GradientJet
def _cauchy_coefficients(density, mu0, Z, order, sigma_part, radius=0.4, n=256):
    """Taylor coefficients of the first partials along z(eta) by the trapezoid rule on a circle."""
    eta = radius * np.exp(2j * np.pi * np.arange(n) / n)
    zc = np.einsum("kim,kj->jim", Z, eta[None, :] ** np.arange(order + 1)[:, None])
    vals = np.array([[density.partial(mu0 + z[0], z[1], z[2], 0.0, (s,), sigma_part=sigma_part)
                      for s in range(3)] for z in zc])
    coef = np.fft.fft(vals, axis=0) / n
    return (coef[:order + 1] / radius ** np.arange(order + 1)[:, None, None]).real


@settings(max_examples=_examples(0.2))
@given(params(), st.sampled_from(["truncated", "exact"]), st.floats(1.5, 3.5),
       st.integers(0, 2**16))
def test_jet_matches_cauchy_integrals(p, surface, mu0, seed):
    rng = np.random.default_rng(seed)
    density = EnergyDensity(p, surface)
    M, K = 5, 8
    Z = 0.05 * rng.normal(size=(K + 1, 3, M))
    Z[0] = 0.0
    jet = GradientJet(density, mu0, M, K)
    for k in range(1, K + 1):
        jet.rest(k)
        jet.commit(k, Z[k])
    for sigma_part, P in ((False, jet.P0), (True, jet.P1)):
        ref = _cauchy_coefficients(density, mu0, Z, K, sigma_part)
        scale = np.abs(ref).max(axis=(1, 2), keepdims=True) + 1e-300
        assert np.all(np.abs(P - ref) <= 1e-11 * scale + 1e-13)


def test_jet_rest_is_the_zero_order_k_part():
    rng = np.random.default_rng(2)
    density = EnergyDensity(CANONICAL)
    jet = GradientJet(density, 3.5, 4, 5)
    for k in range(1, 4):
        jet.rest(k)
        jet.commit(k, rng.normal(size=(3, 4)))
    r0, r1 = jet.rest(4)
    r0, r1 = r0.copy(), r1.copy()
    f0, f1 = jet.commit(4, np.zeros((3, 4)))
    assert np.array_equal(r0, f0) and np.array_equal(r1, f1)


def test_jet_order_errors():
    jet = GradientJet(EnergyDensity(CANONICAL), 3.5, 4, 3)
    with pytest.raises(ValueError, match="k = 2"):
        jet.rest(2)
    with pytest.raises(ValueError, match="call rest"):
        jet.commit(1, np.zeros((3, 4)))
    for k in (1, 2, 3):
        jet.rest(k)
        jet.commit(k, np.zeros((3, 4)))
    with pytest.raises(ValueError, match="at most order = 3"):
        jet.rest(4)
    with pytest.raises(ValueError, match="mu0"):
        GradientJet(EnergyDensity(CANONICAL), -1.0, 4, 3)


# ------------------------------------------------------------------ the series
@settings(max_examples=_examples(0.4))
@given(params())
def test_s2_is_half_beta2_of_the_corrected_closed_form(p):
    ser = GalerkinRod(p, 4).series(order=6)
    closed = pitchfork(p).beta2
    assert ser.beta2 == pytest.approx(closed, rel=1e-9, abs=1e-9)
    assert np.all(np.abs(ser.sigma_coefficients[1::2]) <= 1e-10 * max(1.0, abs(closed)))


def test_series_low_orders_equal_the_modal_reduction():
    rod = GalerkinRod(CANONICAL, 8)
    ser = rod.series()
    pf = rod.pitchfork()
    assert ser.sigma_coefficients[0] == rod.sigma_c()
    assert ser.beta2 == pytest.approx(pf.beta2, rel=1e-12)
    c = rod.critical_vector()
    np.testing.assert_allclose(ser.a_coefficients[1], c / rod.amplitude(c), rtol=0, atol=1e-14)
    # a_2 = u~_etaeta / 2 (eq. (vaa)), L2-orthogonal to u_c
    np.testing.assert_allclose(ser.a_coefficients[2], pf.details["u_tilde"] / 2, atol=1e-12)


def test_s4_against_richardson_of_newton_solutions():
    rod = GalerkinRod(CANONICAL, 12)
    ser = rod.series()
    s0, s2, s4 = ser.sigma_coefficients[[0, 2, 4]]
    # e(eta) = (sigma - s0 - s2 eta^2) / eta^4 = s4 + s6 eta^2 + s8 eta^4 + ...; two Richardson
    # levels remove the eta^2 and eta^4 terms (the Newton solutions are independent of the series)
    e = [(rod.equilibrium(eta, method="march").sigma - s0 - s2 * eta**2) / eta**4
         for eta in (0.02, 0.01, 0.005)]
    r1 = [(4 * e[1] - e[0]) / 3, (4 * e[2] - e[1]) / 3]
    richardson = (16 * r1[1] - r1[0]) / 15
    assert richardson == pytest.approx(s4, rel=1e-3)
    assert abs(e[0] - s4) > 0.1 * abs(s4)          # the test is not trivially satisfied


@pytest.mark.parametrize("n_modes", [6, 24])
def test_truncated_series_error_decays_with_order(n_modes):
    rod = GalerkinRod(CANONICAL, n_modes)
    eqs = rod.equilibria(ETAS, method="march")
    errs = []
    for order in (8, 16, 24):
        ser = branch_series(rod, order)
        errs.append(max(abs(ser.sigma(q.eta) - q.sigma) for q in eqs))
    assert errs[0] > 5 * errs[1] > 25 * errs[2]
    ser = branch_series(rod, 16)
    assert abs(ser.sigma(0.02) - eqs[0].sigma) < 1e-13
    assert np.linalg.norm(ser.a(0.02) - eqs[0].a) < 1e-12
    np.testing.assert_allclose(ser.a(np.array([0.02, 0.05])), [ser.a(0.02), ser.a(0.05)],
                               rtol=0, atol=1e-15)


def test_reach_and_radius_are_sensible():
    ser = GalerkinRod(CANONICAL, 24).series()
    # the continuum branch is singular at the ellipticity limit eta ~ 0.1166
    assert 0.1 < ser.radius() < 0.2
    assert 0.08 < ser.validity(1e-4) < ser.validity(1e-2) < 0.2
    with pytest.raises(ValueError, match="delta"):
        ser.validity(0.0)
    with pytest.raises(ValueError, match="order"):
        branch_series(GalerkinRod(CANONICAL, 6), 2)


def test_series_is_cached_per_order():
    rod = GalerkinRod(CANONICAL, 6)
    assert rod.series() is rod.series()
    assert rod.series(10) is not rod.series(12)
    assert isinstance(rod.series(10), BranchSeries)


# ------------------------------------------------------------------ equilibria from the series
@pytest.mark.parametrize("surface, etas", [("truncated", (0.01, 0.04, 0.07, 0.1, 0.11)),
                                           ("exact", (0.01, 0.02, 0.03, 0.04))])
def test_series_equilibria_equal_the_march(surface, etas):
    rod = GalerkinRod(CANONICAL, 16, surface=surface)
    a = rod.equilibria(etas)
    b = rod.equilibria(etas, method="march")
    for qa, qb in zip(a, b):
        assert qa.eta == qb.eta
        assert abs(qa.sigma - qb.sigma) < 1e-12
        assert np.linalg.norm(qa.a - qb.a) < 1e-10
        assert qa.residual <= 1e-10
    neg = rod.equilibria([-e for e in etas])
    for qa, qn in zip(a, neg):
        assert abs(qa.sigma - qn.sigma) < 1e-12            # Z2 symmetry
        np.testing.assert_allclose(rod.symmetry(qa.a), qn.a, atol=1e-10)


@settings(max_examples=_examples(0.2))
@given(params(gamma=st.floats(1.0, 20.0)))
def test_series_equilibria_equal_the_march_over_parameters(p):
    rod = GalerkinRod(p, 8)
    reach = rod.series().validity()
    etas = [0.3 * reach, 0.8 * reach]                  # where the series is trusted
    try:
        b = rod.equilibria(etas, method="march", step=0.1 * reach)
    except EquilibriumError:
        return                                             # no smooth branch there
    a = rod.equilibria(etas)
    for qa, qb in zip(a, b):
        assert abs(qa.sigma - qb.sigma) <= 1e-10 * max(1.0, abs(qb.sigma))


def test_fallback_is_never_less_robust_than_the_march():
    # beta2 = -394 and a second critical value 3 % above sigma_c: the series reaches only
    # eta = 0.017 and marching on from its edge fails; the plain march jumps to eta = 0.03
    p = Params(eps=0.2732122566197932, alpha=0.0, gamma=11.271519385766954)
    rod = GalerkinRod(p, 8)
    assert rod.series().validity() < 0.02
    # the point at 0.03 is past the loss of ellipticity (Legendre margin -2.6e8): a solution of
    # the 8-mode problem only, kept with check=False for this study of the discrete problem
    a = rod.equilibria([0.01, 0.03], check=False)
    b = rod.equilibria([0.01, 0.03], method="march", check=False)
    assert [abs(x.sigma - y.sigma) < 1e-10 for x, y in zip(a, b)] == [True, True]
    with pytest.raises(EquilibriumError) as info:      # and is refused as a continuum answer
        rod.equilibria([0.01, 0.03])
    assert info.value.status == "not_elliptic" and info.value.eta == 0.03


def test_beyond_the_reach_the_remaining_amplitudes_are_marched():
    rod = GalerkinRod(CANONICAL, 8)
    ser = branch_series(rod, 6)                           # short series, small reach
    reach = ser.validity()
    etas = [0.5 * reach, 1.5 * reach, 0.11]
    a = series_equilibria(rod, etas, series=ser)
    b = rod.equilibria(etas, method="march")
    assert [abs(x.sigma - y.sigma) < 1e-12 for x, y in zip(a, b)] == [True] * 3
    only_far = series_equilibria(rod, [0.11], series=ser)   # seeded at the edge of the reach
    assert abs(only_far[0].sigma - b[-1].sigma) < 1e-12


def test_series_equilibria_fail_loudly_past_the_branch():
    rod = GalerkinRod(Params(0.2, 0.1, 2.0), 16)
    with pytest.raises(EquilibriumError) as info:
        rod.equilibria([0.02, 0.09])
    assert info.value.status == "max_iter" and info.value.eta == pytest.approx(0.09)


def test_equilibria_bad_arguments():
    rod = GalerkinRod(CANONICAL, 6)
    with pytest.raises(ValueError, match="method"):
        rod.equilibria([0.01], method="arclength")
    with pytest.raises(ValueError, match="eta = 0.0"):
        rod.equilibrium(0.0)
    with pytest.raises(ValueError, match="etas"):
        rod.equilibria([0.02, 0.01])
    with pytest.raises(ValueError, match="polish_steps"):
        rod.equilibria([0.01], polish_steps=-1)


# ------------------------------------------------------------------ batched Newton
def test_batched_newton_equals_one_target_newton():
    rod = GalerkinRod(CANONICAL, 8)
    ser = rod.series(10)
    etas = np.array([0.03, 0.06, 0.09])
    batch = newton_equilibria(rod, ser.a(etas), ser.sigma(etas), etas, tol=1e-12, polish_steps=0)
    for e, r in zip(etas, batch):
        single = newton_equilibrium(rod, ser.a(e), float(ser.sigma(e)), float(e), tol=1e-12)
        assert r.converged and single.converged
        assert abs(r.sigma - single.sigma) < 1e-12
        assert r.eta == e


def test_batched_newton_large_systems_use_lu():
    rod = GalerkinRod(CANONICAL, 20)                      # 81 unknowns: LU factors
    ser = rod.series()
    etas = np.array([0.04, 0.1])
    batch = newton_equilibria(rod, ser.a(etas), ser.sigma(etas), etas)
    ref = rod.equilibria(etas, method="march")
    assert all(abs(r.sigma - q.sigma) < 1e-12 for r, q in zip(batch, ref))


def test_batched_newton_reports_failure_without_a_state():
    rod = GalerkinRod(CANONICAL, 6)
    guess = np.zeros((2, rod.size))
    guess[:, 0] = [0.05, 3.0]                             # the second one leaves mu > 0
    out = newton_equilibria(rod, guess, [0.27, 0.27], [0.05, 3.0], max_iter=3)
    assert out[1].converged is False and out[1].a is None and out[1].sigma is None
    assert out[1].status in ("domain", "max_iter", "singular") and out[1].reason
    with pytest.raises(ValueError, match="shape"):
        newton_equilibria(rod, np.zeros((2, 3)), [0.2, 0.2], [0.1, 0.2])
    with pytest.raises(ValueError, match="non-finite"):
        newton_equilibria(rod, np.full((1, rod.size), np.nan), [0.2], [0.1])


def test_batch_methods_equal_single_state_methods():
    rod = GalerkinRod(CANONICAL, 8)
    rng = np.random.default_rng(3)
    A = 0.05 * rng.normal(size=(3, rod.size))
    s = np.array([0.2, 0.25, 0.3])
    G, H, Gs = rod.gradient_batch(A, s), rod.hessian_batch(A, s), rod.gradient_sigma_batch(A)
    for t in range(3):
        np.testing.assert_allclose(G[t], rod.gradient(A[t], s[t]), atol=1e-14)
        np.testing.assert_allclose(H[t], rod.hessian(A[t], s[t]), atol=1e-12)
        np.testing.assert_allclose(Gs[t], rod.gradient_sigma(A[t]), atol=1e-14)
    # rows of the last batch are reused, in any order
    np.testing.assert_allclose(rod.hessian_batch(A[[2, 0]], s[[2, 0]]), H[[2, 0]], atol=0)
    with pytest.raises(ValueError, match="shape"):
        rod.gradient_batch(A[:, :-1], s)
    B, w = rod.field_matrix()
    assert not B.flags.writeable and not w.flags.writeable


def test_march_history_validation():
    rod = GalerkinRod(CANONICAL, 6)
    q = rod.equilibrium(0.05, method="march")
    with pytest.raises(ValueError, match="history"):
        march_equilibria(rod, [0.04], history=[(q.eta, q.a, q.sigma)])
    out = march_equilibria(rod, [0.08], history=[(q.eta, q.a, q.sigma)])
    assert abs(out[0].sigma - rod.equilibrium(0.08, method="march").sigma) < 1e-12


def test_batched_hessians_fft_route_equals_dense():
    from galerkin_rod import galerkin
    rod = GalerkinRod(CANONICAL, 8)
    rng = np.random.default_rng(4)
    A = 0.03 * rng.normal(size=(20, rod.size))          # 8 * 20 >= BATCH_FFT_WORK: FFT moments
    s = np.linspace(0.2, 0.3, 20)
    assert rod.n_modes * len(A) >= galerkin.BATCH_FFT_WORK
    H = rod.hessian_batch(A, s)
    for t in (0, 7, 19):
        np.testing.assert_allclose(H[t], rod.hessian(A[t], s[t]), rtol=0, atol=1e-12)
