"""The first-integral route (eqs. (M), (C)) to equilibria of the rod."""
import numpy as np
import pytest

from galerkin_rod import CANONICAL, EnergyDensity, Params
from galerkin_rod.first_integrals import FirstIntegralError, FirstIntegralRod


@pytest.fixture(scope="module")
def orbits():
    rod = FirstIntegralRod(CANONICAL, n_nodes=128)
    return rod, rod.walk([0.03, 0.05, 0.08])


def test_equilibrium_conditions(orbits):
    rod, orbs = orbits
    for o, eta in zip(orbs, [0.03, 0.05, 0.08]):
        assert abs(o.period - 1) < 1e-10 and abs(o.rotation) < 1e-10
        assert o.eta == pytest.approx(eta, abs=1e-10)
        # subcritical: sigma decreases along the branch
        assert o.sigma < rod.mode.sigma_c


def test_first_integrals_hold_pointwise(orbits):
    """On the orbit nodes d_3 w = M (eq. (M)) and w - mu' d_2 w - M theta' = C (eq. (C))."""
    rod, orbs = orbits
    w = EnergyDensity(CANONICAL)
    for o in orbs:
        M = w.partial(o.mu, o.p, o.q, o.sigma, (2,))
        C = w(o.mu, o.p, o.q, o.sigma) - o.p * w.partial(o.mu, o.p, o.q, o.sigma, (1,)) - o.M * o.q
        assert np.abs(M - o.M).max() < 1e-12
        assert np.abs(C - o.C).max() < 1e-12


def test_euler_lagrange_residual_of_profile(orbits):
    """Independent check: the profile satisfies eq. (eq:2) along x.

    (d_2 w)' = d_1 w is tested with the x-derivative taken along the orbit,
    d/dx = (1/x'(phi)) d/dphi, by spectral differentiation in phi.
    """
    rod, orbs = orbits
    w = EnergyDensity(CANONICAL)
    o = orbs[1]
    n = o.phi.size
    d2 = w.partial(o.mu, o.p, o.q, o.sigma, (1,))
    k = np.fft.rfftfreq(n, d=1.0 / n)
    dd2 = np.fft.irfft(1j * k * np.fft.rfft(d2), n) / o.dxdphi
    res = dd2 - w.partial(o.mu, o.p, o.q, o.sigma, (0,))
    assert np.abs(res).max() < 1e-9 * np.abs(w.partial(o.mu, o.p, o.q, o.sigma, (0,))).max()


def test_spectral_convergence_in_nodes(orbits):
    rod, orbs = orbits
    fine = FirstIntegralRod(CANONICAL, n_nodes=256)
    o = orbs[-1]
    f = fine.solve(0.08, (o.mu_min, o.M, o.sigma))
    assert abs(f.sigma - o.sigma) < 1e-10
    assert abs(f.crease_margin - o.crease_margin) < 1e-9


def test_profile_boundary_values(orbits):
    rod, orbs = orbits
    x, xi, theta = rod.profile(orbs[0])
    i0 = np.argmin(np.minimum(x, 1 - x))
    # the nodes nearest x = 0 carry xi ~ 0 and theta ~ 0 to the grid resolution
    assert abs(xi[i0]) < 0.05 and abs(theta[i0]) < 0.2


def test_no_orbit_past_the_ellipticity_limit(orbits):
    rod, orbs = orbits
    o = orbs[-1]
    with pytest.raises(FirstIntegralError):
        rod.solve(0.13, (o.mu_min - 0.1, o.M, o.sigma - 0.03))


def test_bad_node_counts():
    with pytest.raises(ValueError, match="n_nodes = 3"):
        FirstIntegralRod(CANONICAL, n_nodes=3)
    with pytest.raises(ValueError, match="must be even"):
        FirstIntegralRod(CANONICAL, n_nodes=65)


def test_walk_halves_its_step_near_the_limit():
    """A march straight to eta = 0.1165 fails from 0.03; walk() inserts smaller steps."""
    rod = FirstIntegralRod(CANONICAL, n_nodes=128)
    o = rod.walk([0.03, 0.1165])[-1]
    assert o.eta == pytest.approx(0.1165, abs=1e-10) and 0 < o.legendre_margin < 0.1


def test_sigma_c_outside_bounds_is_a_clear_error():
    from galerkin_rod import GalerkinRod
    with pytest.raises(ValueError, match="outside sigma_bounds"):
        GalerkinRod(Params(0.3, 1.0, 0.3), 8).branch()


def test_guess_from_galerkin_fields():
    """A Galerkin equilibrium seeds the first-integral solver, which lands on the same sigma."""
    from galerkin_rod import GalerkinRod
    eq = GalerkinRod(CANONICAL, 24).equilibrium(0.06)
    f = eq.fields(np.linspace(0, 1, 401))
    rod = FirstIntegralRod(CANONICAL, n_nodes=128)
    orb = rod.solve(0.06, rod.guess_from_fields(f.mu, f.mu_x, f.theta_x, eq.sigma))
    assert orb.sigma == pytest.approx(eq.sigma, abs=1e-10)
