"""Tests of galerkin_rod.finite_differences (the midpoint-rule FD baseline).

Independent routes: central differences of the discrete energy (gradient,
Hessian, d3, d4, sigma-derivatives); the closed form of the discrete
straight-state pencil (eq. (sigmac) with omega_h = (2/h) tan(pi h), derived
by hand in the module doc, evaluated by ``analytic.sigma_of_omega``) and the
continuum sigma_c of eq. (sigmac); the corrected closed-form beta2 of
section 4; a least-squares fit of sigma(eta) on small-eta equilibria; the
a dense bordered solve of eq. (vaa) built in the test; the modal (Galerkin)
reduction for Psi and Upsilon; the reference
branch values (Galerkin N=128 and first integrals, agreeing to ~1e-11) and
the continuum crease location; convergence orders observed between grids.
"""
import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from galerkin_rod import CANONICAL, ContinuationSettings, sigma_c, sigma_of_omega, stiffnesses
from galerkin_rod.equilibrium import EquilibriumError, solve_equilibrium
from galerkin_rod.continuation import trace_branch
from galerkin_rod.equilibrium import march_equilibria  # noqa: E402
from galerkin_rod.finite_differences import observed_order, richardson
from galerkin_rod.pitchfork import pitchfork
from galerkin_rod.rods import FiniteDifferenceRod, GalerkinRod
from strategies import examples as _examples
from strategies import params

#: Reference branch sigma(eta) at the canonical parameters (docs: Galerkin N=128
#: and the first-integral route agree to ~1e-11) and the continuum crease.
REF_SIGMA = {0.02: 0.27001545654, 0.05: 0.26642543914, 0.08: 0.25967732072, 0.10: 0.25314521438}
CREASE_ETA = 0.0493791138086
BETA2 = -3.417628504553227
SC = float(sigma_c(*CANONICAL.as_tuple()))


def _state(rod, seed, scale=0.02):
    """A smooth seeded state (a few sine modes sampled on the nodes)."""
    rng = np.random.default_rng(seed)
    c = rng.standard_normal((2, 3)) * scale / np.arange(1, 4)
    k = np.arange(1, 4)[:, None] * math.pi * rod.x
    u = np.empty(rod.size)
    u[0::2], u[1::2] = c[0] @ np.sin(k), c[1] @ np.sin(k)
    return u + 1e-3 * scale * rng.standard_normal(rod.size)


def _central(f, a, h=1e-4):
    """4th-order central differences of f along every coordinate, stacked."""
    e = np.eye(len(a))
    return np.array([(-f(a + 2 * h * ei) + 8 * f(a + h * ei) - 8 * f(a - h * ei) + f(a - 2 * h * ei))
                     / (12 * h) for ei in e])


def _closed_form_sigma_h(p, n):
    h = 1.0 / n
    return float(sigma_of_omega(p, 2.0 / h * math.tan(math.pi * h)))


# ------------------------------------------------------------------ derivatives
@pytest.mark.parametrize("surface", ["truncated", "exact"])
def test_gradient_and_hessian_vs_finite_differences_of_energy(surface):
    rod = FiniteDifferenceRod(CANONICAL, 7, surface=surface)
    a, s = _state(rod, 3), 0.31
    g = rod.gradient(a, s)
    assert np.abs(g - _central(lambda b: rod.energy(b, s), a)).max() <= 1e-8 * np.abs(g).max()
    H = rod.hessian(a, s)
    assert np.abs(H - _central(lambda b: rod.gradient(b, s), a)).max() <= 1e-8 * np.abs(H).max()
    assert np.array_equal(H, H.T)
    # banded and sparse storage hold the same matrix
    ab = rod.hessian_banded(a, s)
    i, j = np.nonzero(H)
    assert np.all(np.abs(i - j) <= 3)
    np.testing.assert_array_equal(ab[3 + i - j, j], H[i, j])
    np.testing.assert_array_equal(rod.hessian_sparse(a, s).toarray(), H)


def test_sigma_derivatives_vs_finite_differences():
    rod = FiniteDifferenceRod(CANONICAL, 9)
    a, s, ds = _state(rod, 5), 0.2, 1e-3
    gs = (rod.gradient(a, s + ds) - rod.gradient(a, s - ds)) / (2 * ds)
    np.testing.assert_allclose(rod.gradient_sigma(a), gs, rtol=0, atol=1e-10 * np.abs(gs).max())
    Hs = (rod.hessian(a, s + ds) - rod.hessian(a, s - ds)) / (2 * ds)
    np.testing.assert_allclose(rod.hessian_sigma(a), Hs, rtol=0, atol=1e-10 * np.abs(Hs).max())


def test_d3_and_d4_vs_finite_differences_of_the_hessian():
    rod = FiniteDifferenceRod(CANONICAL, 6)
    a, s = _state(rod, 11), 0.27
    u, v, w = _state(rod, 1, 1.0), _state(rod, 2, 1.0), _state(rod, 4, 1.0)
    t = 1e-4
    dH = lambda b: rod.hessian(b, s) @ u
    d3_fd = (-dH(a + 2 * t * v) + 8 * dH(a + t * v) - 8 * dH(a - t * v) + dH(a - 2 * t * v)) / (12 * t)
    d3 = rod.d3(a, s, u, v)
    assert np.abs(d3 - d3_fd).max() <= 1e-6 * np.abs(d3).max()
    d3w = lambda b: rod.d3(b, s, u, v) @ w
    d4_fd = (-d3w(a + 2 * t * u) + 8 * d3w(a + t * u) - 8 * d3w(a - t * u) + d3w(a - 2 * t * u)) / (12 * t)
    assert rod.d4(a, s, u, v, w, u) == pytest.approx(d4_fd, rel=1e-6)


# ------------------------------------------------------------------ symmetry
@given(seed=st.integers(0, 10**6), n=st.integers(4, 40), s=st.floats(-0.5, 0.5))
@settings(max_examples=_examples(0.6))
def test_z2_symmetry(seed, n, s):
    rod = FiniteDifferenceRod(CANONICAL, n)
    a = _state(rod, seed)
    Sa = rod.symmetry(a)
    np.testing.assert_array_equal(rod.symmetry(Sa), a)
    assert rod.energy(Sa, s) == pytest.approx(rod.energy(a, s), rel=1e-13)
    np.testing.assert_allclose(rod.gradient(Sa, s), rod.symmetry(rod.gradient(a, s)),
                               rtol=0, atol=1e-12 * (1 + np.abs(rod.gradient(a, s)).max()))
    assert rod.amplitude(Sa) == pytest.approx(-rod.amplitude(a), abs=1e-14)
    assert rod.crease_margin(Sa) == pytest.approx(rod.crease_margin(a), abs=1e-14)


# ------------------------------------------------------------------ straight state
@pytest.mark.parametrize("n", [4, 5, 16, 33, 100])
def test_discrete_sigma_c_is_the_closed_form_with_omega_h(n):
    rod = FiniteDifferenceRod(CANONICAL, n)
    assert rod.sigma_c() == pytest.approx(_closed_form_sigma_h(CANONICAL, n), rel=1e-13)


@given(p=params(), n=st.integers(16, 60))
@settings(max_examples=_examples(0.6))
def test_discrete_sigma_c_is_the_closed_form_with_omega_h_over_parameters(p, n):
    rod = FiniteDifferenceRod(p, n)
    assert rod.sigma_c() == pytest.approx(_closed_form_sigma_h(p, n), rel=1e-11)


def test_critical_vector_is_the_sampled_mode_with_kappa_h():
    n = 40
    rod = FiniteDifferenceRod(CANONICAL, n)
    S = stiffnesses(*CANONICAL.as_tuple())
    sh, omega_h = rod.sigma_c(), 2 * n * math.tan(math.pi / n)
    kappa_h = -sh * S.C13 / (omega_h * S.C33)        # eq. (K) with omega_h
    c = rod.critical_vector()
    shape = np.empty(rod.size)
    shape[0::2], shape[1::2] = np.sin(2 * math.pi * rod.x), kappa_h * (1 - np.cos(2 * math.pi * rod.x))
    np.testing.assert_allclose(c, shape * (c[0] / shape[0]), rtol=0, atol=1e-12)
    assert rod.kappa() == pytest.approx(kappa_h, rel=1e-11)
    assert rod.amplitude(c) == pytest.approx(1.0, rel=1e-14)
    H = rod.hessian(np.zeros(rod.size), sh)
    assert np.linalg.norm(H @ c) <= 1e-12 * np.linalg.norm(H) * np.linalg.norm(c)


def test_dense_and_banded_pencils_agree():
    rod = FiniteDifferenceRod(CANONICAL, 150)
    d, b = rod.critical_point("dense"), rod.critical_point("banded")
    assert (d.method, b.method) == ("dense", "banded")
    assert b.sigma_c == pytest.approx(d.sigma_c, rel=1e-13)
    assert np.abs(b.vector - d.vector).max() <= 1e-10
    assert b.residual <= 1e-14


def test_sigma_c_second_order_and_richardson():
    ns = (16, 32, 64, 128)
    hs = [1.0 / n for n in ns]
    vals = [FiniteDifferenceRod(CANONICAL, n).sigma_c() for n in ns]
    assert all(v > SC for v in vals)                      # omega_h > 2 pi
    assert observed_order(vals[1:], hs[1:]) == pytest.approx(2.0, abs=0.01)
    errs = [v - SC for v in vals]
    assert errs[2] / errs[3] == pytest.approx(4.0, rel=0.002)
    assert abs(richardson(vals[:3], hs[:3], order=2) - SC) <= 1e-7
    assert abs(richardson(vals[:2], hs[:2], order=2) - SC) <= 2e-5
    assert abs(richardson(vals, hs, order=2) - SC) <= 1e-10


# ------------------------------------------------------------------ pitchfork
def test_correction_matches_a_dense_bordered_solve_orthogonal_to_the_null_vector():
    """u~ of eq. (vaa) from the sparse route against a dense bordered system built here, with
    the discrete null vector c as border (another complement: equal up to a multiple of c)."""
    rod = FiniteDifferenceRod(CANONICAL, 24)
    pf = rod.pitchfork()
    c, zero = pf.details["u_c"], np.zeros(rod.size)
    H = rod.hessian(zero, pf.sigma_c)
    r = rod.d3(zero, pf.sigma_c, c, c)
    K = np.block([[H, c[:, None]], [c[None, :], np.zeros((1, 1))]])
    u_dense = np.linalg.solve(K, np.concatenate([-r, [0.0]]))[:-1]
    u = pf.details["u_tilde"]
    u_perp = u - (c @ u) / (c @ c) * c
    assert np.abs(u_perp - u_dense).max() <= 1e-9 * np.abs(u_dense).max()
    assert pf.d3 == pytest.approx(float(r @ u_dense), rel=1e-10)
    assert pf.details["bordered_residual"] <= 1e-12
    assert abs(pf.details["orthogonality"]) <= 1e-12 * np.abs(u).max()
    assert abs(pf.d3_ccc) <= 1e-10 * np.linalg.norm(r)            # eq. (b1), by symmetry
    assert pf.details["null_residual"] <= 1e-12
    assert pf.details["discretization"] == "FiniteDifferenceRod" and pf.details["n_cells"] == 24


def test_psi_and_upsilon_converge_to_the_galerkin_values():
    """Psi, Upsilon (eq. (Upsi)) of the discrete branch: second order to the modal reduction's
    (exact for any N >= 2).  Like u_c, the discrete correction is exactly the sampled span of
    eq. (Upsi) (constant-coefficient straight state), with grid-dependent coefficients."""
    ref = GalerkinRod(CANONICAL, 8).pitchfork()
    ns = (32, 64, 128)
    hs = [1.0 / n for n in ns]
    pfs = [FiniteDifferenceRod(CANONICAL, n).pitchfork() for n in ns]
    coef = lambda pf: np.concatenate([pf.Upsilon, pf.Psi])
    want = coef(ref)
    errs = [np.abs(coef(pf) - want).max() for pf in pfs]
    assert errs[0] / errs[1] == pytest.approx(4.0, rel=0.05)
    assert errs[1] / errs[2] == pytest.approx(4.0, rel=0.05)
    assert errs[2] <= 2e-3 * np.abs(want).max()
    for k in range(5):                   # Richardson on every coefficient
        ext = richardson([coef(pf)[k] for pf in pfs], hs)
        assert ext == pytest.approx(want[k], abs=1e-6 * np.abs(want).max())
    assert max(pf.details["outside_span"] for pf in pfs) <= 1e-10 * np.abs(want).max()
    b = richardson([pf.beta2 for pf in pfs], hs)
    assert b == pytest.approx(ref.beta2, rel=1e-6)
    assert ref.beta2 == pytest.approx(BETA2, rel=1e-12)


def test_discrete_beta2_converges_to_the_corrected_closed_form():
    ns = (32, 64, 128)
    hs = [1.0 / n for n in ns]
    b = [FiniteDifferenceRod(CANONICAL, n).pitchfork().beta2 for n in ns]
    assert pitchfork(CANONICAL).beta2 == pytest.approx(BETA2, rel=1e-12)
    assert observed_order(b, hs) == pytest.approx(2.0, abs=0.05)
    assert abs(b[-1] - BETA2) <= 1e-3
    assert abs(richardson(b, hs) - BETA2) <= 1e-6


def test_discrete_beta2_matches_a_fit_of_small_eta_equilibria():
    rod = FiniteDifferenceRod(CANONICAL, 32)
    etas = np.array([0.002, 0.004, 0.006, 0.008])
    eqs = rod.equilibria(etas, step=0.002, tol=1e-13)
    sig = np.array([e.sigma for e in eqs])
    # sigma = sigma_c + beta2 eta^2 / 2 + c4 eta^4 (+ O(eta^6)), sigma_c of the grid
    A = np.column_stack([0.5 * etas**2, etas**4])
    coef = np.linalg.lstsq(A, sig - rod.sigma_c(), rcond=None)[0]
    assert coef[0] == pytest.approx(rod.pitchfork().beta2, rel=1e-4)


# ------------------------------------------------------------------ equilibria
def test_equilibrium_second_order_to_the_reference_branch():
    ns = (32, 64, 128)
    hs = [1.0 / n for n in ns]
    vals = [FiniteDifferenceRod(CANONICAL, n).equilibria([0.05])[0].sigma for n in ns]
    errs = [v - REF_SIGMA[0.05] for v in vals]
    assert errs[0] / errs[1] == pytest.approx(4.0, rel=0.02)
    assert errs[1] / errs[2] == pytest.approx(4.0, rel=0.02)
    assert observed_order(vals, hs) == pytest.approx(2.0, abs=0.02)
    assert abs(richardson(vals, hs) - REF_SIGMA[0.05]) <= 2e-8


def test_banded_and_dense_newton_agree_and_solve_equilibrium_works():
    rod = FiniteDifferenceRod(CANONICAL, 40)
    etas = [0.02, 0.05, 0.08, 0.10]
    banded, dense = rod.equilibria(etas), rod.equilibria(etas, solver="dense")
    for b, d, e in zip(banded, dense, etas):
        assert (b.eta, d.eta) == (e, e)
        assert b.sigma == pytest.approx(d.sigma, abs=1e-12)
        assert np.abs(b.a - d.a).max() <= 1e-10
        assert np.abs(rod.gradient(b.a, b.sigma)).max() <= 1e-10
        assert rod.amplitude(b.a) == pytest.approx(e, abs=1e-12)
    one = solve_equilibrium(rod, 0.05)
    assert one.sigma == pytest.approx(banded[1].sigma, abs=1e-12)
    mirror = solve_equilibrium(rod, -0.05)
    assert mirror.sigma == pytest.approx(one.sigma, abs=1e-12)
    np.testing.assert_allclose(mirror.a, rod.symmetry(one.a), atol=1e-10)


def test_march_fails_explicitly_and_rejects_bad_etas():
    rod = FiniteDifferenceRod(CANONICAL, 16)
    with pytest.raises(EquilibriumError) as info:
        rod.equilibria([0.05], max_iter=1)
    assert info.value.status == "max_iter"
    for bad in ([0.0], [0.05, 0.02], [0.02, -0.05]):
        with pytest.raises(ValueError, match="etas"):
            march_equilibria(rod, bad)


# ------------------------------------------------------------------ protocol
def test_trace_branch_runs_and_finds_the_crease():
    rod = FiniteDifferenceRod(CANONICAL, 64)
    br = trace_branch(rod, ContinuationSettings(eta_max=0.2), stop_at=("crease",))
    assert br.status == "completed" and "crease" in br.stop_reason
    start = br.events_of("bifurcation")[0]
    assert start.sigma == pytest.approx(rod.sigma_c(), abs=1e-12)
    crease = br.events_of("crease")[0]
    assert crease.converged
    assert abs(crease.eta - CREASE_ETA) <= 1e-4                  # O(h^2): 4.2e-5 at n = 64
    assert rod.crease_margin(crease.a) == pytest.approx(0.0, abs=1e-9)
    assert br.metadata["discretization"] == "FiniteDifferenceRod"
    mirrored = br.mirrored(rod.symmetry, rod.amplitude)
    assert mirrored.eta[-1] == pytest.approx(-br.eta[-1])


# ------------------------------------------------------------------ fields, events
def test_fields_interpolate_nodes_and_cell_slopes():
    rod = FiniteDifferenceRod(CANONICAL, 10)
    a = _state(rod, 9)
    xi, th = rod.nodal(a)
    f = rod.fields(a)
    np.testing.assert_allclose(f.mu, rod.mu0 + xi, rtol=1e-15, atol=0)
    np.testing.assert_array_equal(f.theta, th)
    mids = (np.arange(10) + 0.5) / 10
    g = rod.fields(a, mids)
    np.testing.assert_allclose(g.mu_x, np.diff(xi) * 10, rtol=0, atol=1e-13)
    np.testing.assert_allclose(g.theta_x, np.diff(th) * 10, rtol=0, atol=1e-13)
    # sampled smooth fields: second-order accurate everywhere, incl. the end half-cells
    fine = FiniteDifferenceRod(CANONICAL, 200)
    u = np.empty(fine.size)
    u[0::2], u[1::2] = np.sin(math.pi * fine.x), 0.1 * np.sin(2 * math.pi * fine.x)
    x = np.linspace(0, 1, 37)
    r = fine.fields(u, x)
    assert np.abs(r.mu_x - math.pi * np.cos(math.pi * x)).max() <= 2 * math.pi**3 / 200**2
    assert np.abs(r.theta - 0.1 * np.sin(2 * math.pi * x)).max() <= 0.1 * (2 * math.pi)**2 / 200**2


def test_event_functions_are_cell_minima():
    rod = FiniteDifferenceRod(CANONICAL, 12)
    a, s = _state(rod, 8, 0.5), 0.26
    ev = rod.event_functions()
    assert set(ev) == {"crease", "ellipticity"}
    xi, th = rod.nodal(a)
    mu, q = rod.mu0 + 0.5 * (xi[1:] + xi[:-1]), np.diff(th) * 12
    assert ev["crease"](a, s) == pytest.approx(np.min(1 - 0.5 * CANONICAL.eps * mu**2 * np.abs(q)), rel=1e-14)
    p = np.diff(xi) * 12
    assert ev["ellipticity"](a, s) == pytest.approx(
        np.min(rod.density.legendre_margin(mu, p, q, s)), rel=1e-14)
    assert ev["crease"](np.zeros(rod.size), s) == 1.0


# ------------------------------------------------------------------ helpers and bad input
def test_richardson_and_observed_order_on_constructed_sequences():
    hs = np.array([0.1, 0.05, 0.025, 0.0125])
    vals = 2.0 + 3 * hs**2 - 5 * hs**4 + 7 * hs**6
    assert richardson(vals, hs) == pytest.approx(2.0, abs=1e-13)
    assert richardson(3.0 + hs[:2], hs[:2], order=1) == pytest.approx(3.0, abs=1e-14)
    assert observed_order(1.0 + 0.3 * hs[:3]**3, hs[:3]) == pytest.approx(3.0, abs=1e-10)
    with pytest.raises(ValueError, match="geometric"):
        observed_order([1.0, 2.0, 3.0], [0.1, 0.05, 0.01])
    with pytest.raises(ValueError, match="distinct"):
        richardson([1.0, 2.0], [0.1, 0.1])
    with pytest.raises(ValueError, match="hs"):
        richardson([1.0, 2.0], [0.1, -0.1])
    with pytest.raises(ValueError, match="same length"):
        richardson([1.0, 2.0, 3.0], [0.1, 0.05])


def test_bad_input():
    for n in (3, 2.5, True, "8"):
        with pytest.raises(ValueError, match="n_cells"):
            FiniteDifferenceRod(CANONICAL, n)
    with pytest.raises(ValueError, match="surface"):
        FiniteDifferenceRod(CANONICAL, 8, surface="thin")
    with pytest.raises(TypeError):
        FiniteDifferenceRod((0.1, 0.2, 5.0), 8)
    rod = FiniteDifferenceRod(CANONICAL, 8)
    with pytest.raises(ValueError, match="shape"):
        rod.energy(np.zeros(7), 0.1)
    with pytest.raises(ValueError, match="sigma"):
        rod.gradient(np.zeros(rod.size), math.nan)
    with pytest.raises(ValueError, match="mu"):
        rod.energy(np.full(rod.size, -10.0), 0.1)
    with pytest.raises(ValueError, match="method"):
        rod.critical_point("lu")
    with pytest.raises(ValueError, match="solver"):
        rod.equilibria([0.05], solver="sparse")
    with pytest.raises(ValueError, match="x"):
        rod.fields(np.zeros(rod.size), [1.5])
