"""The folded branch of the rod (issue 4) on the modal Galerkin discretization.

Independent routes: the pitchfork coefficients (small eta), the first-integral
solver of eqs. (M), (C) (a different discretization of the same equilibria),
and the Z2 symmetry of the energy.
"""
import numpy as np
import pytest

from galerkin_rod import CANONICAL, Branch, ContinuationSettings, EquilibriumError, GalerkinRod
from galerkin_rod.first_integrals import FirstIntegralRod


@pytest.fixture(scope="module")
def rod():
    return GalerkinRod(CANONICAL, 24)


@pytest.fixture(scope="module")
def branch(rod):
    return rod.branch()


def test_small_eta_matches_pitchfork(rod):
    """sigma = sigma_c + beta2 eta^2 / 2 + O(eta^4) (eq. (bpp))."""
    sc, b2 = rod.sigma_c(), rod.pitchfork().beta2
    rem = []
    for eta in (4e-3, 2e-3, 1e-3):
        s = rod.equilibrium(eta).sigma
        rem.append(s - sc - 0.5 * b2 * eta**2)
    assert abs(rem[0]) < 1e-8
    # the remainder is O(eta^4): halving eta divides it by ~16
    assert 12 < rem[0] / rem[1] < 20 and 12 < rem[1] / rem[2] < 20


def test_galerkin_agrees_with_first_integrals(rod):
    """Two independent routes to the same equilibria (eta = 0.05, 0.08)."""
    fi = FirstIntegralRod(CANONICAL, n_nodes=128)
    for orb in fi.walk([0.05, 0.08]):
        assert rod.equilibrium(orb.eta).sigma == pytest.approx(orb.sigma, abs=1e-10)


def test_equilibrium_object(rod):
    eq = rod.equilibrium(0.05)
    x = np.linspace(0, 1, 7)
    assert np.allclose(eq.mu(np.array([0.0, 1.0])), rod.mu0)
    assert np.allclose(eq.theta(np.array([0.0, 1.0])), 0.0, atol=1e-14)
    assert eq.mu(x).shape == (7,)
    assert rod.amplitude(eq.a) == pytest.approx(0.05, abs=1e-14)
    assert np.abs(rod.gradient(eq.a, eq.sigma)).max() <= 1e-10


def test_equilibrium_errors(rod):
    with pytest.raises(ValueError, match="eta = 0.0"):
        rod.equilibrium(0.0)
    with pytest.raises(EquilibriumError) as exc:
        rod.equilibrium(0.3)
    assert exc.value.status and exc.value.eta > 0.1


def test_events_on_the_canonical_branch(branch):
    kinds = [e.kind for e in branch.events]
    assert kinds[0] == "bifurcation" and kinds[-1] == "stop"
    assert "crease" in kinds and "ellipticity" in kinds
    crease = branch.events_of("crease")[0]
    ell = branch.events_of("ellipticity")[0]
    for ev in (crease, ell):
        assert ev.converged and ev.bracket[1] - ev.bracket[0] <= 1e-8
    # crease: spectrally accurate already at N = 24 (first-integral value 0.0493791138086)
    assert crease.eta == pytest.approx(0.0493791138086, abs=1e-11)
    # the branch ends on the located ellipticity event
    assert branch.status == "completed" and branch.eta[-1] == ell.eta
    assert crease.eta < ell.eta


def test_test_functions_change_sign_at_the_events(rod, branch):
    ev = branch.events_of("ellipticity")[0]
    assert abs(rod.legendre_margin(ev.a, ev.sigma)) < 1e-6
    cr = branch.events_of("crease")[0]
    assert abs(rod.crease_margin(cr.a)) < 1e-9


def test_branch_is_unstable(rod, branch):
    """The paper's claim: the bifurcated branch is unstable (one negative direction)."""
    assert branch.n_negative[0] == 0          # the straight state at sigma_c (critical, not < 0)
    assert np.all(branch.n_negative[1:] == 1)
    for a, s in zip(branch.solutions[1:], branch.sigma[1:]):
        lam = np.linalg.eigvalsh(rod.hessian(a, s))
        assert lam[0] < 0 < lam[1]


def test_z2_symmetry_maps_eta_to_minus_eta(rod, branch):
    neg = rod.branch(direction=-1)
    mirror = branch.mirrored(rod.symmetry)
    assert np.allclose(neg.eta, mirror.eta, atol=1e-12)
    assert np.allclose(neg.sigma, mirror.sigma, atol=1e-12)
    assert np.allclose(neg.solutions, mirror.solutions, atol=1e-10)
    a = rod.equilibrium(0.07).a
    assert rod.energy(rod.symmetry(a), 0.26) == pytest.approx(rod.energy(a, 0.26), rel=1e-14)


def test_failing_newton_ends_with_stop_event(rod):
    s = ContinuationSettings(newton_max_iter=1, ds0=0.05, ds_min=0.02, ds_max=0.1, ds_resolve=0.02)
    b = rod.branch(settings=s)
    assert b.status in ("step_too_small", "corrector_failed") and b.events[-1].kind == "stop"
    assert "ds_min" in b.stop_reason or "branch switching failed" in b.stop_reason
    for a, sig in zip(b.solutions, b.sigma):   # every returned point is converged
        assert np.abs(rod.gradient(a, sig)).max() <= s.newton_tol


def test_rod_branch_round_trip(branch, tmp_path):
    path = tmp_path / "canonical.npz"
    branch.save(path)
    back = Branch.load(path)
    assert np.array_equal(back.sigma, branch.sigma) and np.array_equal(back.solutions, branch.solutions)
    assert [e.kind for e in back.events] == [e.kind for e in branch.events]


def test_stop_at_event_on_the_step_that_reaches_eta_max(rod):
    """A stop_at event inside the last step (the one reaching eta_max) still ends the branch."""
    b = rod.branch(eta_max=0.1175)     # the step from 0.1159 crosses eta_max and the event (0.11748)
    assert b.events_of("ellipticity"), [e.kind for e in b.events]
    ell = b.events_of("ellipticity")[0]
    assert b.eta[-1] == ell.eta and "stop_at" in b.stop_reason


def test_equilibrium_shape(rod):
    """Equilibrium.shape() on a Galerkin equilibrium: midline from r' = (1/mu)(cos, sin)(theta)."""
    eq = rod.equilibrium(0.05)
    sh = eq.shape(n_points=401)
    x = np.linspace(0, 1, 20001)
    f = rod.fields(eq.a, x)
    end = np.trapezoid(np.array([np.cos(f.theta), np.sin(f.theta)]) / f.mu, x, axis=1)
    assert np.allclose(sh.midline[:, -1], end, atol=1e-8)
    assert sh.apical.shape == sh.basal.shape == (2, 401)
