"""The solve_bvp competitor of benchmarks/bench_branch_competitors.py is right.

Independent checks: its analytic Jacobian against central differences of its
right-hand side; its branch against the quoted reference values (Galerkin
N = 128 and the first-integral route); the pitchfork parabola of the closed
form beta2; the first integrals of the Euler-Lagrange equations, (w_q)' = 0
and the conserved ``p w_p + q w_q - w`` (eqs. (M), (C)), on its solution; and
the amplitude eta recomputed by quadrature.
"""
import os
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import simpson
from scipy.interpolate import CubicSpline

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from benchmarks.competitors.solve_bvp_rod import BVPError, BVPRod  # noqa: E402
from galerkin_rod import CANONICAL, Params, pitchfork  # noqa: E402
from galerkin_rod.analytic import critical_mode  # noqa: E402

#: Galerkin N = 128 and the first-integral route (agree to ~1e-11), COMMON.md
REFERENCE = {0.02: 0.27001545654, 0.05: 0.26642543914}


@pytest.fixture(scope="module")
def canonical_branch():
    return BVPRod(CANONICAL).branch([0.01, 0.02, 0.03, 0.04, 0.05], tol=1e-7, n_nodes=21,
                                    remesh=True)


def _central_jacobian(rod, x, y, sig, h=1e-6):
    J = np.zeros((5, 5, x.size))
    for k in range(5):
        dy = np.zeros_like(y)
        dy[k] = h
        J[:, k] = (rod.fun(x, y + dy, [sig]) - rod.fun(x, y - dy, [sig])) / (2 * h)
    Js = ((rod.fun(x, y, [sig + h]) - rod.fun(x, y, [sig - h])) / (2 * h))[:, None, :]
    return J, Js


@settings(max_examples=10, deadline=None)
@given(eps=st.floats(0.05, 0.3), alpha=st.floats(0.0, 1.0), gamma=st.floats(1.0, 20.0),
       eta=st.floats(0.005, 0.05), dsig=st.floats(-0.01, 0.01))
def test_analytic_jacobian_matches_central_differences(eps, alpha, gamma, eta, dsig):
    rod = BVPRod(Params(eps, alpha, gamma))
    x, y, p = rod.critical_guess(eta, 17)
    y = y * (1.0 + 0.1 * np.cos(3.0 * x))          # not the exact mode shape
    J, Js = rod.fun_jac(x, y, p + dsig)
    Jn, Jsn = _central_jacobian(rod, x, y, p[0] + dsig)
    scale = 1.0 + np.abs(Jn).max()
    assert np.abs(J - Jn).max() < 1e-6 * scale
    assert np.abs(Js - Jsn).max() < 1e-6 * (1.0 + np.abs(Jsn).max())


def test_straight_state_is_a_fixed_point():
    rod = BVPRod(CANONICAL)
    x = np.linspace(0.0, 1.0, 7)
    y = np.vstack([np.full_like(x, rod.mu0), 0 * x, 0 * x, 0 * x, 0 * x])
    f = rod.fun(x, y, [0.3])
    assert np.abs(f).max() < 1e-12            # d_1 w(mu0, 0, 0) = 0, eq. (mu0)


def test_branch_matches_reference_values(canonical_branch):
    for eta, sigma in REFERENCE.items():
        assert canonical_branch.sigma_at(eta) == pytest.approx(sigma, abs=2e-10)


def test_pitchfork_parabola_gives_closed_form_beta2():
    rod = BVPRod(CANONICAL)
    pf = pitchfork(CANONICAL)
    br = rod.branch([0.002, 0.004], tol=1e-8, n_nodes=21, remesh=True)
    # sigma = sigma_c + beta2 eta^2 / 2 + O(eta^4): Richardson on eta, 2 eta
    b1, b2 = [2.0 * (pt.sigma - pf.sigma_c) / pt.eta**2 for pt in br.points]
    assert (4.0 * b1 - b2) / 3.0 == pytest.approx(pf.beta2, rel=1e-4)


def test_first_integrals_and_amplitude_on_the_solution(canonical_branch):
    rod = BVPRod(CANONICAL)
    pt = canonical_branch.points[-1]                 # eta = 0.05
    mu, p, th, q, _ = pt.y
    d = rod.density
    w_p, w_q = (d.partial(mu, p, q, pt.sigma, (k,)) for k in (1, 2))
    hamiltonian = p * w_p + q * w_q - d(mu, p, q, pt.sigma)
    assert np.ptp(w_q) < 1e-7 * np.abs(w_q).max()
    assert np.ptp(hamiltonian) < 1e-7 * np.abs(hamiltonian).max()
    cm = critical_mode(CANONICAL)
    xs = np.linspace(0.0, 1.0, 4001)
    mu_f, th_f = CubicSpline(pt.x, mu)(xs), CubicSpline(pt.x, th)(xs)
    integrand = (mu_f - cm.mu0) * cm.xi(xs) + th_f * cm.theta(xs)
    assert simpson(integrand, x=xs) / cm.norm2 == pytest.approx(0.05, abs=1e-9)


def test_failure_is_reported_not_returned():
    rod = BVPRod(CANONICAL)
    with pytest.raises(BVPError) as info:
        rod.branch([0.05], tol=1e-8, n_nodes=11, max_nodes=20)
    assert info.value.status == 1 and info.value.eta == 0.05


@pytest.mark.parametrize("tol", [0.0, -1e-6, float("nan")])
def test_bad_tolerance_names_the_parameter(tol):
    rod = BVPRod(CANONICAL)
    x, y, p = rod.critical_guess(0.01, 11)
    with pytest.raises(ValueError, match="tol"):
        rod.solve(0.01, x, y, p, tol=tol)
