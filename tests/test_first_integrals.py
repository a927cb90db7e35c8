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


# -- orbits that pass close to a uniform state (issue 10, small-gamma case) ------------------
#: Small-gamma case of issue 10: its orbits pass within a level gap of 1e-11..1e-8 of a
#: saddle of the level function of (C) on p = 0 (a uniform state at mu ~ 2.107, just above
#: mu0 = 2.066); (mu_min, M, sigma) near the 64-mode equilibrium at eta = 0.0845 (level gap 2e-7).
SMALL_GAMMA = Params(0.02569733323132517, 0.05425634350052422, 0.10605214782806086)
NEAR_SADDLE = (1.7691424373311788, 0.0016112194205461724, 0.5755704281617052)


def _scan_C(rod, mu_min, M, sigma, hi, n=4000):
    """Independent route: C(m) - C(mu_min) and dC/dm on a dense grid, their sign changes."""
    m = np.linspace(mu_min, hi, n)[1:]
    vals = np.array([rod._turning_q_and_partials(x, M, sigma)[1:3] for x in m])
    C0 = rod.turning_value(mu_min, M, sigma)
    gap, slope = vals[:, 0] - C0, vals[:, 1]
    crossings = m[1:][np.diff(np.sign(gap)) != 0]
    extrema = m[1:][np.diff(np.sign(slope)) != 0]
    return crossings, extrema


def test_partner_is_the_first_return_not_beyond_a_saddle():
    rod = FirstIntegralRod(SMALL_GAMMA, n_nodes=256)
    mu_min, M, sigma = NEAR_SADDLE
    crossings, extrema = _scan_C(rod, mu_min, M, sigma, 2.13)
    # the scan sees: centre, first return, the saddle, a second crossing beyond it
    assert len(extrema) >= 2 and len(crossings) >= 2
    centre, partner = rod._first_return(mu_min, M, sigma)
    assert abs(centre - extrema[0]) < 2e-3 and centre < rod.mu0
    assert extrema[0] < partner < extrema[1]            # below the saddle
    assert abs(partner - crossings[0]) < 2e-3
    assert rod.turning_value(partner, M, sigma) == pytest.approx(
        rod.turning_value(mu_min, M, sigma), abs=1e-15)
    assert rod.partner(mu_min, M, sigma) == pytest.approx(partner, abs=1e-13)
    assert rod.center(M, sigma, mu_min) == pytest.approx(centre, abs=1e-13)


def test_a_level_past_the_saddle_does_not_close():
    rod = FirstIntegralRod(SMALL_GAMMA, n_nodes=256)
    mu_min, M, sigma = NEAR_SADDLE
    crossings, extrema = _scan_C(rod, mu_min - 1e-4, M, sigma, 2.13)
    # independent check that this level has no return between centre and saddle
    assert not np.any((crossings > extrema[0]) & (crossings < extrema[1]))
    with pytest.raises(FirstIntegralError, match="saddle"):
        rod.partner(mu_min - 1e-4, M, sigma)


def test_guess_from_fields_takes_the_level_not_the_sampled_minimum():
    rod = FirstIntegralRod(CANONICAL, n_nodes=256)
    orb = rod.walk([0.05])[-1]
    x, xi, theta = rod.profile(orb)
    # a coarse sample that misses the turning point
    k = np.arange(0, orb.mu.size, 7)
    mu_min, M, sigma = rod.guess_from_fields(orb.mu[k], orb.p[k], orb.q[k], orb.sigma)
    assert np.min(orb.mu[k]) - orb.mu_min > 1e-6          # the sampled minimum is off
    assert mu_min == pytest.approx(orb.mu_min, abs=1e-10)  # the level's turning point is not
    assert M == pytest.approx(orb.M, rel=1e-10)


def test_one_table_partials_match_the_generic_route():
    """The q = 0 Taylor route of a density quadratic in theta' (truncated surface) against
    Newton on eq. (M) and a second table (the route of the exact surface)."""
    fast = FirstIntegralRod(CANONICAL, n_nodes=64)
    slow = FirstIntegralRod(CANONICAL, n_nodes=64)
    slow._quadratic_q = False
    assert fast._quadratic_q
    rng = np.random.default_rng(3)
    mu = fast.mu0 * (0.8 + 0.4 * rng.random(50))
    p = rng.normal(size=50)
    M, sigma = 0.04, 0.26
    for a, b in zip(fast._orbit_partials(mu, p, M, sigma), slow._orbit_partials(mu, p, M, sigma)):
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-13)
    for m in mu[:5]:
        np.testing.assert_allclose(fast._turning_q_and_partials(m, M, sigma),
                                   slow._turning_q_and_partials(m, M, sigma), rtol=1e-11, atol=1e-14)
    o1, o2 = fast.walk([0.05])[-1], slow.walk([0.05])[-1]
    assert abs(o1.sigma - o2.sigma) < 1e-11 and abs(o1.mu_min - o2.mu_min) < 1e-11


def test_local_minimum_against_a_closed_form():
    from galerkin_rod.extrema import local_minimum
    # f = cosh(x - c) + k (x - c)^3: minimum value 1 at x = c for k = 0; with k the exact
    # minimum from the derivative's root (sinh t + 3 k t^2 = 0 near t = 0: t = 0)
    for c in (0.01, -0.0042, 0.0077):
        f = lambda x, c=c: np.cosh(x - c) + 0.5 * (x - c) ** 3
        got = local_minimum(f, 0.0, 0.0123, float(f(0.0)))
        assert abs(got - 1.0) < 1e-14


def test_saddle_chart_orbit_is_the_resolved_galerkin_state():
    """Independent route: a resolved Galerkin equilibrium (gr.equilibria, tol 1e-9) before the
    fold of the small-gamma branch and the first-integral orbit at the same amplitude, which
    passes the uniform state at a level gap ~1e-11 and is solved in the saddle chart."""
    import galerkin_rod as gr
    eta = 0.0845
    q = gr.equilibria(SMALL_GAMMA, [eta], tol=1e-9)[0]
    f = gr.GalerkinRod(SMALL_GAMMA, q.n_modes).fields(q.a)
    rod = FirstIntegralRod(SMALL_GAMMA, n_nodes=1024)
    guess = rod.guess_from_fields(f.mu, f.mu_x, f.theta_x, q.sigma)
    assert rod._saddle_chart(guess) is not None            # the case the chart exists for
    o = rod.solve(eta, guess)
    assert "log_gap" in o.extra and o.extra["log_gap"] < -20      # level gap below 2e-9
    res = float(np.max(np.abs(o.extra["residual"])))
    assert abs(o.sigma - q.sigma) <= q.sigma_error + 10 * res + 1e-9
    assert o.legendre_margin > 0.5
