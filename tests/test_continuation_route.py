"""The fast route of the tracer (issue 12, item 1), each piece against an independent route.

* the inertia of the Hessian (LDL^T) against its eigenvalues;
* tangent and det sign from one LU against ``numpy.linalg.solve`` and ``slogdet``;
* sigma_c by Newton on the null pair against the secant on the eigenvalues;
* the inverse quadratic interpolation of a smooth event location against Illinois;
* the series predictor and the fail-fast corrector against the plain tangent trace
  (same hyperplanes, so the same points to rounding and the same events);
* the vectorised orbit minimum of the event functions against Brent's method;
* the two Newton policies the tracer adds (``polish_chord``, ``damp_within``).
"""
import math

import numpy as np
import pytest
from hypothesis import given, strategies as st
from scipy.optimize import minimize_scalar

from galerkin_rod import CANONICAL, ContinuationSettings, Params
from galerkin_rod import continuation as cont
from galerkin_rod import newton as nw
from galerkin_rod.continuation import trace_branch
from galerkin_rod.continuum import resolution_monitor
from galerkin_rod.rods import GalerkinRod
from galerkin_rod.problem import SeriesDiscretization

from test_continuation import SETTINGS, Toy, events

TO_ELLIPTICITY = ContinuationSettings(eta_max=1.0, max_steps=200)


def _orthogonal(n, rng):
    q, r = np.linalg.qr(rng.standard_normal((n, n)))
    return q * np.sign(np.diag(r))


# ------------------------------------------------------------------------ inertia
@given(lam=st.lists(st.floats(-1e3, 1e3).filter(lambda x: abs(x) > 1e-6), min_size=1, max_size=9),
       seed=st.integers(0, 2 ** 16))
def test_inertia_counts_the_negative_eigenvalues(lam, seed):
    lam = np.array(lam)
    q = _orthogonal(lam.size, np.random.default_rng(seed))
    H = (q * lam) @ q.T
    H = 0.5 * (H + H.T)
    assert cont._n_negative(H) == int(np.sum(np.linalg.eigvalsh(H) < 0.0)) == int(np.sum(lam < 0))


@pytest.mark.parametrize("H, neg", [
    (np.array([[0.0, 1.0], [1.0, 0.0]]), 1),                        # a 2x2 pivot of mixed sign
    (np.array([[1e-9, 2.0], [2.0, -1e-9]]), 1),
    (np.kron(np.eye(3), [[0.0, 1.0], [1.0, 0.0]]) - 3.0 * np.eye(6), 6),
    (np.kron(np.eye(2), [[0.0, 1.0], [1.0, 0.0]]) + 2.0 * np.eye(4), 0),
    (np.diag([2.0, -1.0, 0.0, 3.0]), 1)])                           # an exact zero pivot
def test_inertia_through_two_by_two_pivots(H, neg):
    assert cont._n_negative(H) == neg == int(np.sum(np.linalg.eigvalsh(H) < 0.0))


def test_inertia_with_a_threshold_matches_the_eigenvalue_count():
    rng = np.random.default_rng(3)
    q = _orthogonal(6, rng)
    for lam in ([0.0, 1.0, 2.0, 3.0, 4.0, 5.0], [-1e-10, 1.0, 2.0, 3.0, 4.0, 5.0],
                [-1e-3, 1.0, 2.0, 3.0, 4.0, 5.0], [-2.0, -1e-12, 1.0, 2.0, 3.0, 4.0]):
        H = (q * np.array(lam)) @ q.T
        eigs = np.linalg.eigvalsh(H)
        thr = cont._ZERO_EIG_REL * max(1.0, float(np.abs(eigs).max()))
        assert cont._n_negative(H, cont._ZERO_EIG_REL) == int(np.sum(eigs < -thr))


# ------------------------------------------------------------------ tangent frame
@given(seed=st.integers(0, 2 ** 16), extra=st.integers(-3, 6), neg=st.integers(0, 4))
def test_inertia_on_both_sides_of_the_numpy_scipy_switch(seed, extra, neg):
    """Up to newton.SMALL_SYSTEM rows numpy's Cholesky/eigenvalues decide, above it scipy's
    LDL^T: the same count as the eigenvalues either way."""
    n = nw.SMALL_SYSTEM + extra
    rng = np.random.default_rng(seed)
    lam = rng.uniform(0.1, 10.0, n) * np.where(np.arange(n) < neg, -1.0, 1.0)
    q = _orthogonal(n, rng)
    H = (q * lam) @ q.T
    assert cont._n_negative(0.5 * (H + H.T)) == neg


def test_chord_factors_on_both_sides_of_the_numpy_scipy_switch():
    """newton.LU: the inverse up to SMALL_SYSTEM unknowns, scipy's LU factors above; both solve
    the system (against numpy.linalg.solve)."""
    rng = np.random.default_rng(7)
    for n in (nw.SMALL_SYSTEM - 1, nw.SMALL_SYSTEM, nw.SMALL_SYSTEM + 1, 2 * nw.SMALL_SYSTEM):
        J = rng.standard_normal((n, n)) + n * np.eye(n)
        r = rng.standard_normal(n)
        f = nw.LU.factor(J)
        assert isinstance(f, np.ndarray) == (n <= nw.SMALL_SYSTEM)
        np.testing.assert_allclose(nw.LU.solve([f], r[None])[0], np.linalg.solve(J, r), rtol=1e-12)


@pytest.fixture(scope="module", params=[8, 40])          # 33 and 161 unknowns: both frames
def rod(request):
    return GalerkinRod(CANONICAL, request.param)


def test_frame_matches_solve_and_slogdet(rod):
    tr = cont._Tracer(rod, SETTINGS, 1, None)
    n = rod.size
    tr.weights = np.append(np.full(n, 0.7), 1.0)
    rng = np.random.default_rng(5)
    q = rod.equilibrium(0.05, check=False)
    for a, sigma in ((q.a, q.sigma), (0.01 * rng.standard_normal(n), 0.2)):
        row = np.append(rod.amplitude_vector(), 0.0) + 0.1 * rng.standard_normal(n + 1)
        H, tau, sign = tr.frame(a, sigma, row)
        g = rod.gradient_sigma(a)
        K = np.block([[rod.hessian(a, sigma), g[:, None]], [row[None]]])
        t = np.linalg.solve(K, np.eye(n + 1)[-1])
        np.testing.assert_allclose(tau, t / math.sqrt(tr.dot(t, t)), rtol=1e-10, atol=1e-13)
        ref, _ = np.linalg.slogdet(np.block([[rod.hessian(a, sigma), g[:, None]], [tau[None]]]))
        assert sign == ref != 0.0


def test_frame_of_a_singular_system_has_no_tangent(rod):
    tr = cont._Tracer(rod, SETTINGS, 1, None)
    tr.weights = np.ones(rod.size + 1)
    _, tau, sign = tr.frame(np.zeros(rod.size), 0.2, np.zeros(rod.size + 1))
    assert tau is None and math.isnan(sign)


# ------------------------------------------------------------------------ sigma_c
@pytest.mark.parametrize("p", [CANONICAL, Params(0.08, 0.6, 3.0), Params(0.05, 0.5, 1e4)])
def test_null_pair_finds_the_zero_of_the_critical_eigenvalue(p):
    d = GalerkinRod(p, 8)
    tr = cont._Tracer(d, SETTINGS, 1, None)
    guess = d.sigma_c() * (1.0 + 1e-6)                    # off, so that both have work to do
    s_null, _, lam, ok = cont._null_pair(tr, guess, d.critical_vector())
    s_eig, _, _, ok_eig = cont._critical_eigenvalue_zero(tr, guess)
    assert ok and ok_eig
    assert abs(s_null - s_eig) <= 1e-13 * abs(s_eig)
    scale = float(np.abs(np.linalg.eigvalsh(d.hessian(np.zeros(d.size), s_null))).max())
    assert abs(lam) <= 1e-12 * scale


def test_null_pair_follows_the_critical_mode_past_a_close_eigenvalue():
    """gamma = 1e4: a second critical value 2.3e-6 above sigma_c; from 1e-4 off, the secant
    on the eigenvalue nearest zero lands on it, Newton on the null pair of u_c does not."""
    d = GalerkinRod(Params(0.05, 0.5, 1e4), 8)
    tr = cont._Tracer(d, SETTINGS, 1, None)
    guess = d.sigma_c() * (1.0 + 1e-4)
    assert abs(cont._null_pair(tr, guess, d.critical_vector())[0] - d.sigma_c()) <= 1e-15
    assert abs(cont._critical_eigenvalue_zero(tr, guess)[0] - d.sigma_c()) > 1e-6


# --------------------------------------------------------------- event location
def test_inverse_quadratic_is_exact_for_a_quadratic_inverse():
    t = lambda f: 0.3 + 0.8 * f - 0.5 * f * f                     # noqa: E731
    fs = (-0.4, 0.7, 0.1)
    assert cont._inverse_quadratic([(t(f), f) for f in fs]) == pytest.approx(0.3, abs=1e-15)
    assert math.isnan(cont._inverse_quadratic([(0.0, 1.0), (1.0, 1.0), (0.5, -1.0)]))


def test_smooth_location_agrees_with_illinois_in_fewer_resolves(monkeypatch):
    locate, solve, calls, out = cont._Tracer.locate, cont._Tracer.secant_solve, [], {}
    monkeypatch.setattr(cont._Tracer, "secant_solve",
                        lambda self, *a, **k: calls.append(1) or solve(self, *a, **k))
    for smooth in (False, True):          # False: every location by Illinois, as before
        monkeypatch.setattr(cont._Tracer, "locate", lambda self, test, p, q, s=False, ends=None:
                            locate(self, test, p, q, smooth and s, ends))
        calls.clear()
        br = trace_branch(Toy(xb=0.4), SETTINGS)
        out[smooth] = (events(br, "crease") + events(br, "ellipticity"), len(calls))
    (slow, n_slow), (fast, n_fast) = out[False], out[True]
    assert len(slow) == len(fast) == 3 and all(e.converged for e in slow + fast)
    for e, f in zip(slow, fast):
        assert abs(e.eta - f.eta) <= 1e-10 and abs(e.sigma - f.sigma) <= 1e-10
    assert n_fast < n_slow


# ------------------------------------------------- series predictor, fail-fast corrector
class NoSeries:
    """The rod without the capabilities of the branch series (so: the tangent predictor)."""

    def __init__(self, rod):
        self._rod = rod

    def __getattr__(self, name):
        if name in ("density", "field_matrix", "straight_pencil"):
            raise AttributeError(name)
        return getattr(self._rod, name)


def _trace(d, **changes):
    return trace_branch(d, TO_ELLIPTICITY.replace(**changes), stop_at=("ellipticity",),
                        monitor=resolution_monitor(d))


@pytest.mark.parametrize("p", [CANONICAL, Params(0.08, 0.6, 3.0)])
def test_series_predictor_and_fail_fast_give_the_tangent_trace(p):
    d = GalerkinRod(p, 16)
    assert isinstance(d, SeriesDiscretization) and not isinstance(NoSeries(d), SeriesDiscretization)
    ref = _trace(NoSeries(d))                          # tangent predictor, damped corrector
    for br in (_trace(d), _trace(d, fail_fast=True)):
        assert br.status == ref.status and br.stop_reason == ref.stop_reason
        np.testing.assert_allclose(br.eta, ref.eta, rtol=0, atol=1e-12)
        np.testing.assert_allclose(br.sigma, ref.sigma, rtol=0, atol=1e-12)
        assert [e.kind for e in br.events] == [e.kind for e in ref.events]
        for e, f in zip(br.events, ref.events):
            assert abs(e.eta - f.eta) <= 1e-10 and abs(e.sigma - f.sigma) <= 1e-10
            assert e.converged == f.converged
    assert "series predictor" in _trace(d).events[0].message
    beta2 = d.pitchfork().beta2                      # the Lyapunov-Schmidt reduction's
    assert abs(_trace(d).metadata["beta2"] - beta2) <= 1e-12 * abs(beta2)


def test_fail_fast_rejects_overshooting_steps_in_fewer_evaluations():
    counts = {}
    for fail_fast in (False, True):
        d = GalerkinRod(CANONICAL, 16)
        n = [0]
        grad = d.gradient
        d.gradient = lambda *a, _g=grad, **k: n.__setitem__(0, n[0] + 1) or _g(*a, **k)
        _trace(d, fail_fast=fail_fast)
        counts[fail_fast] = n[0]
    assert counts[True] < 0.6 * counts[False]


def test_branch_to_the_continuum_end_fails_fast_and_a_discrete_study_does_not():
    d = GalerkinRod(CANONICAL, 8)
    assert d.branch(eta_max=0.05).metadata["settings"]["fail_fast"] is True
    assert d.branch(eta_max=0.05, stop_at=()).metadata["settings"]["fail_fast"] is False
    assert d.branch(eta_max=0.05, fail_fast=False).metadata["settings"]["fail_fast"] is False


def test_fail_fast_setting_is_checked():
    with pytest.raises(ValueError, match="fail_fast"):
        ContinuationSettings(fail_fast="yes")


# ----------------------------------------------------------------- orbit minimum
@pytest.mark.parametrize("eta", [0.05, 0.1, 0.117])
def test_orbit_minimum_matches_brent(eta):
    """Against Brent's method (xatol 1e-12) from the minimum of a 4001-point grid: within 1e-13
    (at eta = 0.05 the quadrature grid's minimum lies in the other of two minima 3.5e-14
    apart, as with the Brent refinement the vectorised search replaces)."""
    d = GalerkinRod(CANONICAL)
    q = d.equilibrium(eta, check=False)
    for fn, value in ((lambda mu, p, th: d.density.legendre_margin(mu, p, th, q.sigma),
                       d.legendre_margin(q.a, q.sigma)),
                      (lambda mu, p, th: d.density.crease_margin(mu, th), d.crease_margin(q.a))):
        g = d._point_fields_fn(q.a, fn)
        x = np.linspace(0.0, 1.0, 4001)
        j = int(np.argmin(g(x)))
        ref = minimize_scalar(lambda s: float(g(np.array([s]))[0]), bounds=(x[j - 1], x[j + 1]),
                              method="bounded", options={"xatol": 1e-12}).fun
        assert abs(value - ref) <= 1e-13


# ------------------------------------------------------------------ Newton policies
def _arctan(policy):
    """Newton on arctan(z) = 0 from z0 = 2: full steps diverge, damped ones converge."""
    return nw.solve(lambda idx, Z: np.arctan(Z),
                    lambda idx, Z: [np.array([[1.0 / (1.0 + Z[0, 0] ** 2)]])],
                    np.array([[2.0]]), tol=1e-12, max_iter=30, policy=policy)[0]


def test_damp_within_fails_far_from_tol_and_damps_near_it():
    assert _arctan(nw.SCALAR)[1] == "converged"
    z, status, reason, it, _ = _arctan(nw.Policy(damp_within=1e3))
    assert z is None and status == "max_iter" and it == 0 and "no damping above" in reason
    assert _arctan(nw.Policy(damp_within=1e15))[1] == "converged"    # 2 is "near" 1e-12 here


def test_polish_chord_keeps_the_newton_steps_and_saves_jacobians():
    def run(policy):
        jac = [0]

        def jacobian(idx, Z):
            jac[0] += 1
            return [np.array([[3.0 * Z[0, 0] ** 2 + 1.0]])]

        out = nw.solve(lambda idx, Z: Z ** 3 + Z - 2.0, jacobian, np.array([[3.0]]), tol=1e-8,
                       max_iter=30, policy=policy)[0]
        return out, jac[0]

    (z1, _, _, it1, r1), j1 = run(nw.POLISHED)
    (z2, _, _, it2, r2), j2 = run(nw.Policy(polish_steps=6, polish_chord=True))
    assert it1 == it2 and j2 < j1
    assert abs(z1[0] - 1.0) <= 1e-15 and abs(z2[0] - 1.0) <= 1e-15 and r2 <= 1e-15
