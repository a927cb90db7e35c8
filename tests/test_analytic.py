"""Closed forms of section 3 and 5 (mu0/sigma_c accuracy: test_mu0_sigma_c.py)."""
import math

import numpy as np
import pytest
from hypothesis import given, strategies as st

from galerkin_rod import (CANONICAL, EnergyDensity, Params, critical_mode, critical_values,
                          kras_softening, mu0, mu0_approx, sigma_c, sigma_of_omega, stiffnesses)

from strategies import params as params_st


def _det_ai(sigma, C11, C13, C22, C33):
    """Determinant of the 4x4 matrix of eq. (ai) at imbalance sigma."""
    w = math.sqrt((sigma**2 * C13**2 - C11 * C33) / (C22 * C33))
    s2 = sigma**2 * C13**2
    M = np.array([
        [1, 0, 0, 1],
        [math.cos(w), math.sin(w), 1, 1],
        [0, C11 * C33 * w, s2, 0],
        [-C11 * C33 * w * math.sin(w), C11 * C33 * w * math.cos(w), s2, 0],
    ])
    return np.linalg.det(M) / (C11 * C33 * max(w, 1.0)) ** 2


@given(params_st())
def test_critical_mode_solves_sysc(prm):
    """u_c = (sin 2pi x, kappa (1 - cos 2pi x)) solves system (sysc) at sigma_c."""
    cm = critical_mode(prm)
    x = np.linspace(0, 1, 11)
    k = 2 * np.pi
    xi, dxi, ddxi = np.sin(k * x), k * np.cos(k * x), -k * k * np.sin(k * x)
    dth, ddth = cm.kappa * k * np.sin(k * x), cm.kappa * k * k * np.cos(k * x)
    r1 = cm.C11 * xi + cm.sigma_c * cm.C13 * dth - cm.C22 * ddxi
    r2 = cm.sigma_c * cm.C13 * dxi + cm.C33 * ddth
    s1 = cm.C11 + abs(cm.sigma_c * cm.C13 * cm.kappa * k) + cm.C22 * k * k
    s2 = abs(cm.sigma_c * cm.C13 * k) + abs(cm.C33 * cm.kappa) * k * k
    assert np.abs(r1).max() <= 1e-12 * s1
    assert np.abs(r2).max() <= 1e-12 * s2
    assert cm.theta(0.0) == 0.0 and abs(cm.xi(1.0)) < 1e-15


@given(params_st())
def test_critical_values_are_roots_of_det_ai(prm):
    """Each critical value makes system (ai) singular; none is missed below the 4th.

    Independent route: scan sigma upward from sqrt(C11 C33)/C13 for sign changes of
    the determinant, with the stiffnesses from the energy Hessian (not eq. (CC)).
    """
    m = float(mu0(*prm.as_tuple()))
    H = EnergyDensity(prm).hessian(m, 0.0, 0.0, 1.0)
    C11, C13, C22, C33 = H[0, 0], H[0, 2], H[1, 1], H[2, 2]
    vals = critical_values(prm, 4)
    assert vals[0].family == "2kpi" and vals[0].k == 1
    assert vals[0].sigma == pytest.approx(float(sigma_c(*prm.as_tuple())), rel=1e-14)
    s_min = math.sqrt(C11 * C33) / C13
    grid = np.linspace(s_min * (1 + 1e-9), vals[-1].sigma * 1.0000001, 4000)
    d = np.array([_det_ai(s, C11, C13, C22, C33) for s in grid])
    sign_changes = np.flatnonzero(np.sign(d[1:]) != np.sign(d[:-1]))
    roots = []
    from scipy.optimize import brentq
    for i in sign_changes:
        roots.append(brentq(_det_ai, grid[i], grid[i + 1], args=(C11, C13, C22, C33), xtol=1e-15))
    assert len(roots) == 4
    assert np.allclose(roots, [v.sigma for v in vals], rtol=1e-9)


def test_critical_values_canonical_order():
    fam = [(v.family, v.k) for v in critical_values(CANONICAL, 6)]
    assert fam == [("2kpi", 1), ("secsol", 1), ("2kpi", 2), ("secsol", 2), ("2kpi", 3), ("secsol", 3)]
    for v in critical_values(CANONICAL, 6):
        assert 2 * math.pi * v.k <= v.omega < 2 * math.pi * v.k + math.pi


def test_kappa_and_norm():
    cm = critical_mode(CANONICAL)
    assert cm.kappa == pytest.approx(-cm.sigma_c * cm.C13 / (2 * math.pi * cm.C33), rel=1e-15)
    x = np.linspace(0, 1, 2001)[:-1]
    u = cm(x)
    assert cm.norm2 == pytest.approx(np.mean(u[0] ** 2 + u[1] ** 2), rel=1e-12)


def test_sigma_of_omega_reduces_to_sigma_c():
    assert sigma_of_omega(CANONICAL, 2 * math.pi) == pytest.approx(critical_mode(CANONICAL).sigma_c, rel=1e-15)
    assert np.all(np.diff(sigma_of_omega(CANONICAL, np.linspace(1, 30, 50))) > 0)


def test_gamma_zero():
    assert mu0(0.1, 0.3, 0.0) == 1.0
    assert sigma_c(0.1, 0.3, 0.0) == math.inf
    with pytest.raises(ValueError, match="gamma = 0.0"):
        critical_mode(Params(0.1, 0.3, 0.0))


def test_stiffnesses_broadcast():
    S = stiffnesses(0.1, np.array([0.0, 0.5, 1.0])[:, None], np.array([1.0, 5.0]))
    assert S.C11.shape == S.C13.shape == S.C22.shape == S.C33.shape == (3, 2)


@given(st.floats(0.02, 0.3), st.floats(0, 1))
def test_mu0_approx_improves_with_gamma(eps, alpha):
    """eq. (approx_mu0) is an asymptotic formula for mu0^3 >> 1: its error decays."""
    g = np.array([1.0, 10.0, 100.0, 1e4])
    err = np.abs(mu0_approx(eps, alpha, g) / mu0(eps, alpha, g) - 1)
    assert np.all(np.diff(err) < 0)
    assert err[-1] < 1e-3


def test_kras_paper_numbers():
    k = kras_softening()
    assert round(k.sigma_h_const_eq, 2) == 0.25 and k.sigma_t_const_eq == 0.0   # eq. (const)
    assert round(k.sigma_h, 2) == 0.50 and k.sigma_t == 0.0                      # units of sigma_c
    # the paper's own formula chi^3 * 7.14 / 5.92 evaluates to 2.65, not the printed 2.62
    assert k.ratio_paper_formula == pytest.approx(1.3**3 * 7.14 / 5.92, rel=1e-14)
    assert round(k.ratio_paper_formula, 2) == 2.65 != k.ratio_printed


@given(params_st(gamma=st.floats(0.3, 20)), st.floats(1.01, 2.0))
def test_kras_exact_inverts_the_quartic(prm, chi):
    """The exact version: gamma^t makes mu0 equal chi * mu0^h (checked with mu0 itself)."""
    k = kras_softening(healthy=prm, chi=chi)
    gamma_t = k.gamma_ratio_exact * prm.gamma
    assert float(mu0(prm.eps, prm.alpha, gamma_t)) == pytest.approx(chi * k.mu0_h, rel=1e-12)
    assert k.ratio_exact == pytest.approx(k.gamma_ratio_exact * k.tension_ratio, rel=1e-15)


def test_kras_approximation_tends_to_exact_for_thick_states():
    """chi^3 ~ gamma^t/gamma^h is the large-mu0 limit of the exact ratio."""
    k = kras_softening(healthy=Params(0.001, 0.2, 50.0))
    assert k.gamma_ratio_exact == pytest.approx(k.chi**3, rel=0.02)


def test_kras_errors():
    with pytest.raises(ValueError, match="chi = -1"):
        kras_softening(chi=-1)
    with pytest.raises(ValueError, match="tensions\\['a_h'\\]"):
        kras_softening(tensions={"a_h": -1.0})
    with pytest.raises(ValueError, match="healthy.gamma"):
        kras_softening(healthy=Params(0.1, 0.2, 0.0))
    with pytest.raises(ValueError, match="chi = 0.3"):
        kras_softening(healthy=Params(0.1, 0.2, 1.0), chi=0.3)
    with pytest.raises(ValueError, match="n = 0"):
        critical_values(CANONICAL, 0)
