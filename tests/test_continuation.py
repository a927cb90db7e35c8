"""Pseudo-arclength continuation on toy gradient systems with closed-form branches.

The toy energy (in coordinates u = (x, y, z), rotated by a fixed random
orthogonal Q so that a = Q u has no special structure):

    E = (sigma_c - sigma) x^2/2 - b x^4/4 + c x^6/6 + k (y - x^2)^2/2 + z-part,
    z-part = z^2/2                                  (no secondary bifurcation)
           = (xb^2 - x^2) z^2/2 + z^4/4              (branch point at x = xb)

with eta = x.  On the bifurcated branch y = x^2, z = 0 and

    sigma(eta) = sigma_c - b eta^2 + c eta^4,   beta2 = -2 b (subcritical),
    fold at eta_f^2 = b / (2c) (sigma_f = sigma_c - b^2/(4c)),
    det H_xy = k (-2b x^2 + 4c x^4): one negative eigenvalue for 0 < x < eta_f,
    H_zz = xb^2 - x^2 changes sign at the simple branch point x = xb.

Event test functions: crease = y - y0 (at eta = sqrt(y0)), ellipticity =
sigma - sigma_e (at the two roots of sigma(eta) = sigma_e).  The Z2 map is
x -> -x.  All expected values are these closed forms.
"""
import math
from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import given, settings as hsettings, strategies as st

from galerkin_rod.continuation import (ContinuationSettings, newton_equilibrium,
                                       trace_branch)


def rotation(n=3, seed=7):
    q, r = np.linalg.qr(np.random.default_rng(seed).standard_normal((n, n)))
    return q * np.sign(np.diag(r))


class Toy:
    """The toy discretization (follows the continuation protocol)."""

    def __init__(self, sigma_c=0.3, b=1.0, c=1.0, k=2.0, xb=None, rotate=True,
                 nan_beyond=None, y0=0.36, sigma_e=0.24140625, with_pitchfork=True,
                 with_critical_vector=True):
        self.sc, self.b, self.c, self.k, self.xb = sigma_c, b, c, k, xb
        self.Q = rotation() if rotate else np.eye(3)
        self.nan_beyond, self.y0, self.sigma_e = nan_beyond, y0, sigma_e
        self.size = 3
        self.amplitude_vector = self.Q[:, 0].copy()
        if with_pitchfork:
            self.pitchfork = lambda: SimpleNamespace(beta2=-2.0 * self.b)
        if with_critical_vector:
            self.critical_vector = lambda: 3.0 * self.Q[:, 0]   # not amplitude-normalised

    def u(self, a):
        return self.Q.T @ np.asarray(a, float)

    def energy(self, a, s):
        x, y, z = self.u(a)
        zpart = (0.5 * (self.xb ** 2 - x ** 2) * z ** 2 + 0.25 * z ** 4 if self.xb is not None
                 else 0.5 * z ** 2)
        return (0.5 * (self.sc - s) * x ** 2 - 0.25 * self.b * x ** 4 + self.c * x ** 6 / 6
                + 0.5 * self.k * (y - x ** 2) ** 2 + zpart)

    def gradient(self, a, s):
        x, y, z = self.u(a)
        if self.nan_beyond is not None and abs(x) > self.nan_beyond:
            return np.full(3, np.nan)
        if self.xb is not None:
            gz, extra = (self.xb ** 2 - x ** 2) * z + z ** 3, -x * z ** 2
        else:
            gz, extra = z, 0.0
        gx = ((self.sc - s) * x - self.b * x ** 3 + self.c * x ** 5
              - 2 * self.k * x * (y - x ** 2) + extra)
        return self.Q @ np.array([gx, self.k * (y - x ** 2), gz])

    def hessian(self, a, s):
        x, y, z = self.u(a)
        hxx = ((self.sc - s) - 3 * self.b * x ** 2 + 5 * self.c * x ** 4
               - 2 * self.k * (y - x ** 2) + 4 * self.k * x ** 2)
        if self.xb is not None:
            hxx -= z ** 2
            hzz, hxz = self.xb ** 2 - x ** 2 + 3 * z ** 2, -2 * x * z
        else:
            hzz, hxz = 1.0, 0.0
        hu = np.array([[hxx, -2 * self.k * x, hxz], [-2 * self.k * x, self.k, 0.0], [hxz, 0.0, hzz]])
        return self.Q @ hu @ self.Q.T

    def gradient_sigma(self, a):
        return self.Q @ np.array([-self.u(a)[0], 0.0, 0.0])

    def amplitude(self, a):
        return float(self.amplitude_vector @ a)

    def symmetry(self, a):
        return self.Q @ (np.array([-1.0, 1.0, 1.0]) * self.u(a))

    def sigma_c(self):
        return self.sc + 0.01   # only a guess: the continuation refines it

    def event_functions(self):
        return {"crease": lambda a, s: self.u(a)[1] - self.y0,
                "ellipticity": lambda a, s: s - self.sigma_e}

    # closed forms
    def sigma_exact(self, eta):
        return self.sc - self.b * eta ** 2 + self.c * eta ** 4

    def a_exact(self, eta):
        return self.Q @ np.array([eta, eta ** 2, 0.0])

    @property
    def eta_fold(self):
        return math.sqrt(self.b / (2 * self.c))


class Loop:
    """A closed branch through the bifurcation point (2 dof, eta = x, Z2 map x -> -x).

    E = k h^2/2 + (s(y) - sigma) x^2/2 + psi(y), h = x^2 + (y - r)^2 - r^2,
    s(y) = sigma_c - beta y, psi' = beta (2 r y - y^2)/2.  The bifurcated branch
    is the circle h = 0 with sigma = s(y) (beta2 = -beta/r); it passes
    through the symmetric point (0, 2r) at sigma = sigma_c - 2 beta r, a
    pitchfork off the symmetric branch x = 0, y = 2r (sigma turns there), and
    returns to the starting branch point.  It also crosses the branch
    y = r + beta/(4k) (where dE/dy = 0 for all x) transversally at
    x^2 = r^2 - (beta/(4k))^2.
    """

    def __init__(self, sigma_c=0.3, beta=0.5, r=0.4, k=1.0):
        self.sc, self.beta, self.r, self.k = sigma_c, beta, r, k
        self.size = 2
        self.amplitude_vector = np.array([1.0, 0.0])

    def h(self, x, y):
        return x * x + (y - self.r) ** 2 - self.r ** 2

    def energy(self, a, s):
        x, y = a
        return (0.5 * self.k * self.h(x, y) ** 2 + 0.5 * (self.sc - self.beta * y - s) * x * x
                + 0.5 * self.beta * (self.r * y * y - y ** 3 / 3))

    def gradient(self, a, s):
        x, y = a
        h, b, r = self.h(x, y), self.beta, self.r
        return np.array([2 * self.k * h * x + (self.sc - b * y - s) * x,
                         2 * self.k * h * (y - r) - 0.5 * b * x * x + 0.5 * b * (2 * r * y - y * y)])

    def hessian(self, a, s):
        x, y = a
        h, k, r, b = self.h(x, y), self.k, self.r, self.beta
        hxy = 4 * k * x * (y - r) - b * x
        return np.array([[2 * k * h + 4 * k * x * x + self.sc - b * y - s, hxy],
                         [hxy, 2 * k * h + 4 * k * (y - r) ** 2 + b * (r - y)]])

    def gradient_sigma(self, a):
        return np.array([-a[0], 0.0])

    def amplitude(self, a):
        return float(a[0])

    def symmetry(self, a):
        return np.array([-a[0], a[1]])

    def sigma_c(self):
        return self.sc

    def pitchfork(self):
        return SimpleNamespace(beta2=-self.beta / self.r)


SETTINGS = ContinuationSettings(eta_max=1.1, sigma_bounds=(-1.0, 1.0))
ETA_ELL = (0.25, math.sqrt(0.9375))   # sigma(eta) = 0.24140625 for b = c = 1, sigma_c = 0.3


@pytest.fixture(scope="module")
def toy():
    return Toy(xb=0.4)


@pytest.fixture(scope="module")
def branch(toy):
    return trace_branch(toy, SETTINGS)


def events(br, kind):
    return [e for e in br.events if e.kind == kind]


# ---------------------------------------------------------------- the toy itself
@pytest.mark.parametrize("problem", [Toy(xb=0.4), Toy(), Loop()], ids=["toy-xb", "toy", "loop"])
def test_toy_derivatives_match_finite_differences(problem):
    toy, n = problem, problem.size
    rng = np.random.default_rng(1)
    for _ in range(5):
        a, s, h = 0.5 * rng.standard_normal(n), rng.uniform(-0.5, 0.5), 1e-6
        eye = np.eye(n)
        g_fd = [(toy.energy(a + h * e, s) - toy.energy(a - h * e, s)) / (2 * h) for e in eye]
        H_fd = np.array([(toy.gradient(a + h * e, s) - toy.gradient(a - h * e, s)) / (2 * h) for e in eye])
        gs_fd = (toy.gradient(a, s + h) - toy.gradient(a, s - h)) / (2 * h)
        np.testing.assert_allclose(toy.gradient(a, s), g_fd, atol=1e-8)
        np.testing.assert_allclose(toy.hessian(a, s), H_fd, atol=1e-7)
        np.testing.assert_allclose(toy.gradient_sigma(a), gs_fd, atol=1e-8)


# ------------------------------------------------------------- the traced branch
def test_branch_reproduces_closed_form(toy, branch):
    assert branch.status == "completed", branch.stop_reason
    np.testing.assert_allclose(branch.sigma, toy.sigma_exact(branch.eta), atol=1e-12, rtol=0)
    exact = np.array([toy.a_exact(e) for e in branch.eta])
    np.testing.assert_allclose(branch.solutions, exact, atol=1e-12, rtol=0)
    etas = np.array([toy.amplitude(a) for a in branch.solutions])
    np.testing.assert_allclose(branch.eta, etas, atol=1e-14)
    assert np.all(np.diff(branch.eta) > 0)          # direction +1, no back-tracking
    assert branch.eta[-1] == SETTINGS.eta_max        # stops exactly at eta_max


def test_stored_stability_matches_recomputed_hessians(toy, branch):
    for a, s, nneg, stable in zip(branch.solutions[1:], branch.sigma[1:],
                                  branch.n_negative[1:], branch.stable[1:]):
        assert np.max(np.abs(toy.gradient(a, s))) <= SETTINGS.newton_tol
        assert nneg == np.sum(np.linalg.eigvalsh(toy.hessian(a, s)) < 0)
        assert stable == (nneg == 0)
    # closed form Morse index: 1 on (0, xb), 2 on (xb, eta_f), 1 beyond
    eta = branch.eta[1:]
    expected = np.where(eta < 0.4, 1, np.where(eta < toy.eta_fold, 2, 1))
    np.testing.assert_array_equal(branch.n_negative[1:], expected)


def test_small_eta_branch_follows_pitchfork(toy, branch):
    small = (branch.eta > 0) & (branch.eta < 0.15)
    assert small.sum() >= 3
    eta, sig = branch.eta[small], branch.sigma[small]
    beta2 = -2.0 * toy.b
    # sigma - (sigma_c + beta2 eta^2/2) = c eta^4 exactly for the toy
    np.testing.assert_allclose(sig - (toy.sc + 0.5 * beta2 * eta ** 2), toy.c * eta ** 4, atol=1e-13)


def test_starting_bifurcation_event_refines_sigma_c(toy, branch):
    first = branch.events[0]
    assert first.kind == "bifurcation" and first.converged
    assert first.eta == 0.0 and abs(first.sigma - toy.sc) < 1e-13   # guess was sigma_c + 0.01
    assert branch.eta[0] == 0.0 and np.all(branch.solutions[0] == 0.0)
    assert abs(branch.metadata["sigma_c"] - toy.sc) < 1e-13


@pytest.mark.parametrize("kind, exact", [
    ("crease", [0.6]), ("ellipticity", list(ETA_ELL)), ("fold", [math.sqrt(0.5)]),
    ("stability", [0.4, math.sqrt(0.5)]), ("bifurcation", [0.0, 0.4])])
def test_events_located_to_1e8(toy, branch, kind, exact):
    found = events(branch, kind)
    assert [round(e.eta, 6) for e in found] == [round(x, 6) for x in exact]
    for e, x in zip(found, exact):
        assert e.converged, e.message
        assert abs(e.eta - x) < 1e-8
        lo, hi = e.bracket
        assert hi - lo <= SETTINGS.event_tol
        assert lo - 1e-11 <= x <= hi + 1e-11                      # bracket contains the event
        assert abs(e.sigma - toy.sigma_exact(x)) < 1e-8
        assert np.max(np.abs(toy.gradient(e.a, e.sigma))) <= SETTINGS.newton_tol


def test_fold_sigma_and_events_in_traced_order(toy, branch):
    fold = events(branch, "fold")[0]
    assert abs(fold.sigma - (toy.sc - toy.b ** 2 / (4 * toy.c))) < 1e-12
    located = [e.eta for e in branch.events[1:-1]]
    assert located == sorted(located)
    assert branch.events[-1].kind == "stop" and branch.events[-1].converged
    assert "eta_max" in branch.stop_reason
    np.testing.assert_array_equal(branch.event_values["crease"],
                                  [toy.u(a)[1] - 0.36 for a in branch.solutions])


@hsettings(max_examples=15)
@given(b=st.floats(0.5, 2.0), c=st.floats(0.5, 2.0), sc=st.floats(-0.2, 0.4), k=st.floats(0.5, 4.0))
def test_fold_location_property(b, c, sc, k):
    toy = Toy(sigma_c=sc, b=b, c=c, k=k, y0=-1.0, sigma_e=-10.0)
    s = SETTINGS.replace(eta_max=1.2 * toy.eta_fold, sigma_bounds=(-5.0, 5.0))
    br = trace_branch(toy, s)
    assert br.status == "completed", br.stop_reason
    (fold,) = events(br, "fold")
    (stab,) = events(br, "stability")
    for e in (fold, stab):          # the Hessian eigenvalue crosses zero at the fold
        assert e.converged and abs(e.eta - toy.eta_fold) < 1e-8
    np.testing.assert_allclose(br.sigma, toy.sigma_exact(br.eta), atol=1e-11)


def test_without_pitchfork_or_critical_vector():
    toy = Toy(with_pitchfork=False, with_critical_vector=False, xb=0.4)
    br = trace_branch(toy, SETTINGS)
    assert br.status == "completed"
    np.testing.assert_allclose(br.sigma, toy.sigma_exact(br.eta), atol=1e-12)
    assert abs(events(br, "fold")[0].eta - math.sqrt(0.5)) < 1e-8


def test_secant_predictor_same_branch(toy):
    br = trace_branch(toy, SETTINGS.replace(predictor="secant"))
    assert br.status == "completed"
    np.testing.assert_allclose(br.sigma, toy.sigma_exact(br.eta), atol=1e-12)
    assert abs(events(br, "bifurcation")[1].eta - 0.4) < 1e-8


def test_progress_callback(toy):
    calls = []
    br = trace_branch(toy, SETTINGS.replace(eta_max=0.3), progress=lambda *a: calls.append(a))
    assert [c[0] for c in calls] == list(range(len(br)))
    np.testing.assert_array_equal([c[1] for c in calls], br.eta)
    np.testing.assert_array_equal([c[2] for c in calls], br.sigma)


def test_fold_next_to_branch_point_is_resolved():
    """Fold at 1/sqrt(2) and branch point at 0.70 fall in one default step; bisection separates them."""
    toy = Toy(xb=0.70)
    br = trace_branch(toy, SETTINGS)
    assert br.status == "completed"
    bif, fold = events(br, "bifurcation")[1:], events(br, "fold")
    assert len(bif) == 1 and len(fold) == 1 and len(events(br, "stability")) == 2
    assert bif[0].converged and abs(bif[0].eta - 0.70) < 1e-8
    assert fold[0].converged and abs(fold[0].eta - math.sqrt(0.5)) < 1e-8
    np.testing.assert_allclose(br.sigma, toy.sigma_exact(br.eta), atol=1e-12)


def test_closed_loop_through_symmetric_branch_point():
    loop = Loop()
    br = trace_branch(loop, SETTINGS.replace(max_steps=60))
    x, y = br.solutions.T
    np.testing.assert_allclose(loop.h(x, y), 0.0, atol=1e-13)          # on the circle
    np.testing.assert_allclose(br.sigma, loop.sc - loop.beta * y, atol=1e-13)
    assert not events(br, "fold")                 # sigma turns only at branch points here
    bifs = events(br, "bifurcation")[1:]
    apex = [e for e in bifs if abs(e.eta) < 0.1]
    # the symmetric point (0, 2r) and the return through (0, 0): exact
    assert [round(e.sigma, 6) for e in apex][:3] == [-0.1, 0.3, -0.1]
    for e in apex:
        assert e.converged and abs(e.eta) < 1e-10
        expected = loop.sc if abs(e.sigma - loop.sc) < 0.01 else loop.sc - 2 * loop.beta * loop.r
        assert abs(e.sigma - expected) < 1e-10
    # the transversal crossing with y = r + beta/(4k): found; located only to the conditioning limit
    xb = math.sqrt(loop.r ** 2 - (loop.beta / (4 * loop.k)) ** 2)
    cross = [e for e in bifs if abs(e.eta) > 0.1]
    assert len(cross) >= 3
    for e in cross:
        assert abs(abs(e.eta) - xb) < 1e-5
        assert e.converged or "ill-conditioned" in e.message or "Newton failed" in e.message


# ------------------------------------------------------------------------ stops
def test_sigma_bound_located_exactly(toy):
    br = trace_branch(toy, SETTINGS.replace(sigma_bounds=(0.1, 0.35)))
    assert br.status == "completed" and "sigma" in br.stop_reason
    assert abs(br.sigma[-1] - 0.1) < 1e-9
    assert abs(br.eta[-1] - math.sqrt((1 - math.sqrt(1 - 0.8)) / 2)) < 1e-8   # sigma(eta) = 0.1
    assert np.all((br.sigma >= 0.1 - 1e-9) & (br.sigma <= 0.35))


def test_max_steps(toy):
    br = trace_branch(toy, SETTINGS.replace(max_steps=4))
    assert len(br) == 5 and br.status == "max_steps" and "max_steps" in br.stop_reason
    assert br.events[-1].converged                 # the last point is a converged equilibrium


def test_nan_gradient_ends_branch_with_stop_event():
    toy = Toy(nan_beyond=0.5)
    br = trace_branch(toy, SETTINGS)
    assert br.status == "step_too_small" and "ds_min" in br.stop_reason
    stop = br.events[-1]
    assert stop.kind == "stop" and not stop.converged and stop.message == br.stop_reason
    for arr in (br.sigma, br.eta, br.solutions):
        assert np.all(np.isfinite(arr))
    assert np.all(np.abs(br.eta) <= 0.5) and br.eta[-1] > 0.5 - 1e-6
    for a, s in zip(br.solutions, br.sigma):
        assert np.max(np.abs(toy.gradient(a, s))) <= SETTINGS.newton_tol
    np.testing.assert_allclose(br.sigma, toy.sigma_exact(br.eta), atol=1e-12)


class DomainToy(Toy):
    """Raises ValueError outside |x| <= 0.5, like a discretization outside mu > 0."""

    def gradient(self, a, s):
        if abs(self.u(a)[0]) > 0.5:
            raise ValueError("mu <= 0 on the grid")
        return super().gradient(a, s)


def test_domain_errors_end_branch_cleanly():
    toy = DomainToy()
    res = newton_equilibrium(toy, toy.a_exact(0.6), 0.0, eta=0.6)
    assert res.status == "domain" and "mu <= 0" in res.reason and res.a is None
    br = trace_branch(toy, SETTINGS)
    assert br.status == "step_too_small" and "could not be evaluated" in br.stop_reason
    assert np.all(np.abs(br.eta) <= 0.5) and br.eta[-1] > 0.5 - 1e-6
    np.testing.assert_allclose(br.sigma, toy.sigma_exact(br.eta), atol=1e-12)


def test_impossible_newton_tolerance_fails_cleanly(toy):
    br = trace_branch(toy, SETTINGS.replace(newton_tol=1e-300))
    assert br.status == "corrector_failed" and "branch switching failed" in br.stop_reason
    assert len(br) == 1                       # only the exact bifurcation point
    assert [e.kind for e in br.events] == ["bifurcation", "stop"]


# --------------------------------------------------------------------- symmetry
def test_z2_mirrored_branch_matches_negative_direction(toy, branch):
    minus = trace_branch(toy, SETTINGS, direction=-1)
    mirrored = branch.mirrored(toy.symmetry, amplitude=toy.amplitude)
    assert minus.status == "completed"
    np.testing.assert_allclose(mirrored.eta, -branch.eta)
    for a, s, e in zip(mirrored.solutions, mirrored.sigma, mirrored.eta):
        assert np.max(np.abs(toy.gradient(a, s))) < 1e-12
        assert abs(toy.amplitude(a) - e) < 1e-14
    np.testing.assert_allclose(minus.sigma, toy.sigma_exact(minus.eta), atol=1e-12)
    assert np.all(minus.eta <= 0)
    kinds = lambda br: [(e.kind, round(e.eta, 7)) for e in br.events]
    assert kinds(minus) == kinds(mirrored)
    for e_minus, e_mir in zip(minus.events, mirrored.events):
        assert abs(e_minus.eta - e_mir.eta) < 1e-8
    with pytest.raises(ValueError, match="does not map eta"):
        branch.mirrored(lambda a: a, amplitude=toy.amplitude)


# --------------------------------------------------------------------- Newton
def test_newton_at_fixed_eta_and_fixed_sigma(toy):
    res = newton_equilibrium(toy, toy.a_exact(0.5) + 0.01, 0.2, eta=0.5)
    assert res.converged and res.status == "converged"
    np.testing.assert_allclose(res.a, toy.a_exact(0.5), atol=1e-12)
    assert abs(res.sigma - toy.sigma_exact(0.5)) < 1e-12 and res.eta == 0.5
    # fixed sigma: the same point, sigma given
    res2 = newton_equilibrium(toy, toy.a_exact(0.5) + 0.001, toy.sigma_exact(0.5))
    assert res2.converged and abs(res2.eta - 0.5) < 1e-10


def test_newton_failures_give_no_numbers(toy):
    res = newton_equilibrium(toy, toy.a_exact(0.5) + 0.3, 0.0, eta=0.5, max_iter=1)
    assert not res.converged and res.status == "max_iter"
    assert res.a is None and res.sigma is None and res.eta is None
    res = newton_equilibrium(Toy(nan_beyond=0.1), toy.a_exact(0.5), 0.0, eta=0.5)
    assert res.status == "nan" and res.a is None
    res = newton_equilibrium(toy, np.zeros(3), 0.0, eta=0.5)   # g_sigma(0) = 0: bordered matrix singular
    assert res.status == "singular" and res.a is None
    with pytest.raises(ValueError, match="shape"):
        newton_equilibrium(toy, np.zeros(2), 0.0, eta=0.5)


# -------------------------------------------------------------------- settings
@pytest.mark.parametrize("changes, name", [
    (dict(ds0=0.5), "ds0"), (dict(ds_min=0.0), "ds_min"), (dict(ds_min=1.0, ds0=1.0), "ds_min"),
    (dict(event_tol=1e-7), "event_tol"), (dict(event_tol=0.0), "event_tol"),
    (dict(newton_max_iter=0), "newton_max_iter"), (dict(newton_max_iter=2.5), "newton_max_iter"),
    (dict(max_steps=True), "max_steps"), (dict(sigma_bounds=(1.0, 0.0)), "sigma_bounds"),
    (dict(sigma_bounds=(0.0,)), "sigma_bounds"), (dict(shrink_factor=1.0), "shrink_factor"),
    (dict(grow_factor=0.9), "grow_factor"), (dict(newton_tol=float("nan")), "newton_tol"),
    (dict(eta_max=-1.0), "eta_max"), (dict(max_tangent_angle=4.0), "max_tangent_angle"),
    (dict(predictor="euler"), "predictor"), (dict(sigma_weight=0.0), "sigma_weight"),
    (dict(ds_resolve=1e-9), "ds_resolve")])
def test_bad_settings_raise(changes, name):
    with pytest.raises(ValueError, match=name):
        ContinuationSettings(**changes)


def test_settings_frozen_and_hints():
    s = ContinuationSettings()
    with pytest.raises(Exception):
        s.ds0 = 1.0
    with pytest.raises(ValueError, match="between ds_min and ds_max"):
        s.replace(ds0=1.0)
    assert s.replace(ds0=0.05).ds0 == 0.05 and s.sigma_bounds == (-1.0, 1.0)


def test_bad_arguments(toy):
    with pytest.raises(ValueError, match="direction"):
        trace_branch(toy, SETTINGS, direction=0)
    bad = Toy()
    bad.event_functions = lambda: {"fold": lambda a, s: 1.0}
    with pytest.raises(ValueError, match="reserved"):
        trace_branch(bad, SETTINGS)
