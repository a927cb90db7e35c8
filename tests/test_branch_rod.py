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


#: The continuum ellipticity limit of the canonical case by validation/continuum_end.py, route
#: (b) (cases.canonical.route_b: orbits marched at prescribed level distance on 1536 and 2048
#: nodes, 24 points, fits in delta and delta log delta; bars 2.3e-9, 2.7e-9), and its lower
#: bound (route_d: a resolved smooth orbit at eta = 0.11659357).  The older validation value
#: 0.1165927 +- 4.9e-7 is excluded by that bound (docs/continuum.md section 5).
ETA_E_VALIDATION, SIGMA_E_VALIDATION = 0.11659359, 0.24544704
ETA_E_LOWER_BOUND = 0.11659357


def _discrete(branch, kind="ellipticity"):
    return [e for e in branch.events_of(kind) if e.discrete]


def _continuum(branch, kind="ellipticity"):
    return [e for e in branch.events_of(kind) if not e.discrete]


def test_events_on_the_canonical_branch(branch):
    kinds = [e.kind for e in branch.events]
    assert kinds[0] == "bifurcation" and kinds[-1] == "stop"
    assert "crease" in kinds and "ellipticity" in kinds
    crease = branch.events_of("crease")[0]
    ell = _discrete(branch)[0]
    for ev in (crease, ell):
        assert ev.converged and ev.bracket[1] - ev.bracket[0] <= 1e-8
    # crease: spectrally accurate already at N = 24 (first-integral value 0.0493791138086)
    assert crease.eta == pytest.approx(0.0493791138086, abs=1e-11)
    assert crease.eta < ell.eta


def test_branch_ends_at_the_continuum_limit(rod, branch):
    """The branch ends at the continuum loss of ellipticity, not at the 24-mode event."""
    (cont,) = _continuum(branch)
    ell = _discrete(branch)[0]
    stop = branch.events[-1]
    assert branch.status == "completed" and "continuum end" in branch.stop_reason
    assert stop.eta == cont.eta and stop.sigma == cont.sigma and not stop.discrete
    # within 3e-6 of the validation's value (issue 10), its bars covering it (plus the
    # validation's own 3e-9), and above the lower bound
    assert abs(cont.eta - ETA_E_VALIDATION) < 3e-6 and abs(cont.sigma - SIGMA_E_VALIDATION) < 3e-6
    assert abs(cont.eta - ETA_E_VALIDATION) <= cont.eta_error + 3e-9
    assert abs(cont.sigma - SIGMA_E_VALIDATION) <= cont.sigma_error + 3e-9
    assert 0 < cont.eta_error < 1e-6 and 0 < cont.sigma_error < 1e-6
    assert cont.eta + cont.eta_error > ETA_E_LOWER_BOUND
    # the N-mode event lies beyond it (eta_N - eta_e ~ 0.27 N^-1.8, docs/branch.md section 2)
    assert cont.eta + cont.eta_error < ell.eta
    assert ell.eta - cont.eta == pytest.approx(0.268 * 24 ** -1.8, rel=0.2)
    # no point beyond the continuum limit is returned; the last smooth orbit is below it
    assert np.all(np.abs(branch.eta) < cont.eta)
    end = branch.metadata["continuum_end"]
    assert end["last_smooth_eta"] < cont.eta - cont.eta_error
    # a smooth first-integral equilibrium exists at the last marched amplitude
    fi = FirstIntegralRod(CANONICAL, n_nodes=512)
    g = fi.walk([0.05, 0.09, 0.11, 0.114, 0.1155, 0.1162])[-1]
    assert fi.walk([0.1164, end["last_smooth_eta"]], (g.mu_min, g.M, g.sigma))[-1].legendre_margin > 0


def test_continuum_end_does_not_depend_on_the_basis():
    """The same continuum end point from 16, 24 and 40 modes (within the error bars)."""
    ends = [_continuum(GalerkinRod(CANONICAL, n).branch())[0] for n in (16, 40)]
    for a in ends:
        for b in ends:
            assert abs(a.eta - b.eta) <= a.eta_error + b.eta_error
            assert abs(a.sigma - b.sigma) <= a.sigma_error + b.sigma_error


def test_test_functions_change_sign_at_the_events(rod, branch):
    ev = _discrete(branch)[0]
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
    assert _discrete(b), [e.kind for e in b.events]
    cont = _continuum(b)[0]
    assert b.events[-1].eta == cont.eta and "continuum end" in b.stop_reason


def test_fixed_n_branch_past_the_event_is_the_discrete_problem(rod):
    """stop_at=() continues the N-mode problem and adds no continuum end (a truncation study)."""
    b = rod.branch(stop_at=(), eta_max=0.1178)
    assert not _continuum(b) and _discrete(b) and b.eta[-1] == pytest.approx(0.1178, abs=1e-12)


def test_equilibrium_shape(rod):
    """Equilibrium.shape() on a Galerkin equilibrium: midline from r' = (1/mu)(cos, sin)(theta)."""
    eq = rod.equilibrium(0.05)
    sh = eq.shape(n_points=401)
    x = np.linspace(0, 1, 20001)
    f = rod.fields(eq.a, x)
    end = np.trapezoid(np.array([np.cos(f.theta), np.sin(f.theta)]) / f.mu, x, axis=1)
    assert np.allclose(sh.midline[:, -1], end, atol=1e-8)
    assert sh.apical.shape == sh.basal.shape == (2, 401)


def test_small_gamma_branch_ends_at_the_same_continuum_limit_from_any_basis():
    """Issue 10: the small-gamma branch (orbits near a uniform state, a fold in eta before the
    end) ends at the continuum loss of ellipticity, the same within the bars from 48 and 64
    modes, and before each N-mode event along the branch (sigma decreases there, so the
    discrete events, which lie beyond the limit, bound sigma_e from below)."""
    from galerkin_rod import GalerkinRod, Params
    p = Params(0.02569733323132517, 0.05425634350052422, 0.10605214782806086)
    ends = []
    for n in (48, 64):
        b = GalerkinRod(p, n).branch()
        assert b.status == "completed", b.stop_reason
        cont = [e for e in b.events_of("ellipticity") if not e.discrete]
        disc = [e for e in b.events_of("ellipticity") if e.discrete]
        assert cont and disc
        c = cont[0]
        assert c.eta_error < 3e-6 and c.sigma_error < 3e-6
        assert disc[0].sigma < c.sigma - c.sigma_error
        assert b.stop_reason.startswith("reached the continuum end")
        ends.append(c)
    a, b_ = ends
    assert abs(a.eta - b_.eta) <= a.eta_error + b_.eta_error
    assert abs(a.sigma - b_.sigma) <= a.sigma_error + b_.sigma_error


def test_gamma_1e4_branch_ends_at_the_continuum_limit_its_discrete_events_approach():
    """Issue 10, gamma = 1e4 (orbits 1e-5 of mu0 wide, M = 1019): the branch ends at the
    continuum limit, the same from 16 and 32 modes; independent route: the N-mode events
    lie beyond it and approach it as N grows (algebraically, like the canonical case)."""
    from galerkin_rod import GalerkinRod, Params
    p = Params(0.05, 0.5, 1e4)
    ends, gaps = [], []
    for n in (16, 32):
        b = GalerkinRod(p, n).branch()
        assert b.status == "completed", b.stop_reason
        c = [e for e in b.events_of("ellipticity") if not e.discrete][0]
        d = [e for e in b.events_of("ellipticity") if e.discrete][0]
        assert c.eta_error < 3e-6 * c.eta and c.sigma_error < 3e-6
        assert d.eta > c.eta + c.eta_error and d.sigma < c.sigma - c.sigma_error
        ends.append(c)
        gaps.append(d.eta - c.eta)
    a, b_ = ends
    assert abs(a.eta - b_.eta) <= a.eta_error + b_.eta_error
    assert abs(a.sigma - b_.sigma) <= a.sigma_error + b_.sigma_error
    assert gaps[1] < 0.6 * gaps[0]          # 16 -> 32 modes: N^-1.8 predicts 0.29


def test_gr_branch_reuses_a_continuum_end_only_where_the_larger_basis_agrees():
    """gr.branch climbs bases; the continuum end found on the smaller basis is reused on the
    larger one (said in metadata), and it is the end that basis finds by itself."""
    import galerkin_rod as gr
    from galerkin_rod import GalerkinRod, Params
    p = Params(0.05, 0.5, 1e4)
    b = gr.branch(p)
    end = b.metadata["continuum_end"]
    assert b.status == "completed" and b.metadata["n_modes"] > 24
    assert "reused" in end["method"] and end["n_modes"] < b.metadata["n_modes"]
    own = GalerkinRod(p, b.metadata["n_modes"]).branch().metadata["continuum_end"]
    assert "reused" not in own["method"]
    assert abs(own["eta"] - end["eta"]) <= own["eta_error"] + end["eta_error"]
    assert abs(own["sigma"] - end["sigma"]) <= own["sigma_error"] + end["sigma_error"]
    # a known end that the basis's own discrete event does not lie beyond is not reused
    rod = GalerkinRod(p, 24)
    fake = dict(end, eta=1.0, sigma=-1.0)
    got = rod.branch(continuum_end=fake).metadata["continuum_end"]
    assert "reused" not in got["method"] and abs(got["eta"] - end["eta"]) < 1e-8


def test_continuum_march_seeds_from_a_point_within_its_error_bound():
    """continuum._seeds: the first choice by Legendre margin goes first unless its error bound
    exceeds SEED_ERROR; then the last point within the bound leads (a poor seed costs the
    first-integral Newton 17 iterations instead of 4)."""
    from types import SimpleNamespace
    from galerkin_rod.continuum import SEED_ERROR, _seeds

    class Fake(SimpleNamespace):
        def __len__(self):
            return len(self.eta)

    margin = np.array([1.0, 0.98, 0.95, 0.9, 0.8, 0.6, 0.45, 0.2])
    eta = np.linspace(0.0, 0.1, 8)
    good = [0.0, 1e-12, 1e-10, 1e-9, 1e-8, 1e-8, 1e-7, 1e-6]
    br = Fake(eta=eta, event_values={"ellipticity": margin}, metadata={"sigma_error": good})
    assert _seeds(br, 7)[0] == 6                      # margin 0.45 >= 0.3: the margin rule
    bad = good[:4] + [1e-7, 3 * SEED_ERROR, 1e-4, 1e-3]
    br = Fake(eta=eta, event_values={"ellipticity": margin}, metadata={"sigma_error": bad})
    s = _seeds(br, 7)
    assert s[0] == 4 and 6 in s                       # the last point within SEED_ERROR first
    assert _seeds(Fake(eta=eta, event_values={"ellipticity": margin}, metadata={}), 7)[0] == 6
