"""Tests of the modal Lyapunov-Schmidt reduction (galerkin_rod.reduction).

Independent routes: the paper's closed forms for f_eta_beta (eq. (fab)) and
d4 (eqs. (d4w), (d4E)), the strong form (d2d3) of problem (vaa) with the
coefficients Xi of appendix B built from eq. (d3w) (all typed here),
finite differences of the energy for the exact surface, and independence of
the number of modes.
"""
import math

import numpy as np
import pytest
from hypothesis import given, settings

from galerkin_rod import CANONICAL
from galerkin_rod.rods import GalerkinRod
from galerkin_rod.pitchfork import Pitchfork
from galerkin_rod.reduction import modal_pitchfork
from strategies import examples as _examples
from strategies import params


def _examples(fraction):
    """A fraction of the active hypothesis profile's max_examples (so that
    HYPOTHESIS_PROFILE=thorough scales these tests up too)."""
    return max(3, int(settings.default.max_examples * fraction))

PI = math.pi


def _paper_constants(rod, pf):
    """C's of eq. (CC), D's of eq. (d3w), B's of eq. (d4w), Xi's of appendix B."""
    e, al, g = rod.params.as_tuple()
    m, sc, k = rod.mu0, pf.sigma_c, pf.kappa
    C11 = 2 * (e + (3 * e + (g - (4 - 3 * al) * e) * m) / m**4)
    C13, C22, C33 = e * g / 2, e**2 / 12 * (al * e + 3 * g * m), e**3 * m**2 / 6
    D1 = -6 / m**5 * (e * (4 - (4 - 3 * al) * m) + g * m)
    D2, D3, D4 = e**2 * g / 4, -sc * g * e**3 * m**3 / 8, e**3 * m / 3
    B1 = 24 / m**6 * (e * (5 - (4 - 3 * al) * m) + g * m)
    B2, B3 = e**3 / 3, -3 * g * e**3 * m**2 / 8 * sc
    Xi1 = -4 * PI**2 * (D2 + 4 * k * PI * D3)
    Xi2 = D1 + 12 * PI**2 * D2 + 32 * k * PI**3 * D3 + 4 * k**2 * PI**2 * D4
    Xi3 = 8 * PI**2 * (PI * D3 - k * D4)
    return dict(C11=C11, C13=C13, C22=C22, C33=C33, B1=B1, B2=B2, B3=B3,
                Xi1=Xi1, Xi2=Xi2, Xi3=Xi3)


@given(params())
@settings(max_examples=_examples(0.6))
def test_f_eta_beta_d3ccc_and_d4_match_section_4(p):
    rod = GalerkinRod(p, 2)
    pf = rod.pitchfork()
    k = pf.kappa
    assert isinstance(pf, Pitchfork) and pf.source == "modal"
    assert pf.f_eta_beta == pytest.approx(PI * p.gamma * p.eps * k, rel=1e-11)     # eq. (fab)
    assert abs(pf.d3_ccc) <= 1e-12 * abs(pf.d3)                                     # eq. (b1)
    c = _paper_constants(rod, pf)
    d4 = 3 / 8 * c["B1"] + 9 * PI**2 * k**2 * c["B2"] + 12 * PI**3 * k * c["B3"]    # eq. (d4E)
    assert pf.d4 == pytest.approx(d4, rel=1e-9, abs=1e-11 * abs(c["B1"]))
    assert pf.beta2 == pytest.approx(-(pf.d4 + 3 * pf.d3) / (3 * pf.f_eta_beta), rel=1e-14)


@given(params())
@settings(max_examples=_examples(0.6))
def test_correction_solves_strong_form_of_vaa(p):
    """u~_etaeta = (Upsilon . (cos 2pi x, cos 4pi x, 1), Psi . (sin 2pi x, sin 4pi x))
    satisfies system (d2d3) of appendix B and gives d3 by direct integration."""
    rod = GalerkinRod(p, 3)
    pf = rod.pitchfork()
    c = _paper_constants(rod, pf)
    U1, U2, U3 = pf.Upsilon
    P1, P2 = pf.Psi
    x = np.linspace(0, 1, 23)
    s2, s4, c2, c4 = (f(w * PI * x) for f, w in ((np.sin, 2), (np.sin, 4), (np.cos, 2), (np.cos, 4)))
    xi, dxi = U1 * c2 + U2 * c4 + U3, -2 * PI * U1 * s2 - 4 * PI * U2 * s4
    ddxi = -4 * PI**2 * U1 * c2 - 16 * PI**2 * U2 * c4
    dth, ddth = 2 * PI * P1 * c2 + 4 * PI * P2 * c4, -4 * PI**2 * P1 * s2 - 16 * PI**2 * P2 * s4
    sc = pf.sigma_c
    r1 = c["C11"] * xi + sc * c["C13"] * dth - c["C22"] * ddxi + c["Xi1"] + c["Xi2"] * s2**2
    r2 = sc * c["C13"] * dxi + c["C33"] * ddth - c["Xi3"] * s4
    scale = abs(c["Xi1"]) + abs(c["Xi2"]) + abs(c["Xi3"])
    assert np.abs(r1).max() <= 1e-10 * scale and np.abs(r2).max() <= 1e-10 * scale
    d3 = c["Xi1"] * U3 + c["Xi2"] * (U3 / 2 - U2 / 4) + c["Xi3"] * P2 / 2
    assert pf.d3 == pytest.approx(d3, rel=1e-10)
    assert U1 + U2 + U3 == pytest.approx(0.0, abs=1e-12 * np.abs(pf.Upsilon).max())  # xi(0) = 0


@pytest.mark.parametrize("surface", ["truncated", "exact"])
def test_correction_orthogonal_and_in_span(surface):
    rod = GalerkinRod(CANONICAL, 5, surface=surface)
    pf = rod.pitchfork()
    ut, uc = pf.details["u_tilde"], pf.details["u_c"]
    G = rod.gram()
    assert abs(ut @ G @ uc) <= 1e-13 * math.sqrt((ut @ G @ ut) * (uc @ G @ uc))
    f = rod.fields(ut, np.array([0.0, 1.0]))
    assert np.abs(f.mu - rod.mu0).max() < 1e-12 and np.abs(f.theta).max() < 1e-12
    assert pf.details["outside_span"] <= 1e-12 * np.abs(ut).max()
    assert pf.details["null_residual"] < 1e-13
    assert pf.details["bordered_residual"] < 1e-13
    assert abs(pf.details["multiplier"]) < 1e-12
    # the Z2 symmetry: u_c is odd and the correction even
    S = rod.symmetry_signs()
    np.testing.assert_allclose(S * uc, -uc, atol=1e-14)
    np.testing.assert_allclose(S * ut, ut, atol=1e-12 * np.abs(ut).max())


@pytest.mark.parametrize("surface", ["truncated", "exact"])
@given(p=params())
@settings(max_examples=_examples(0.2))
def test_independent_of_n_modes(surface, p):
    ref = GalerkinRod(p, 2, surface=surface).pitchfork()
    for n in (3, 7, 16):
        pf = GalerkinRod(p, n, surface=surface).pitchfork()
        for name in ("beta2", "sigma_c", "kappa", "f_eta_beta", "d3", "d4"):
            assert getattr(pf, name) == pytest.approx(getattr(ref, name), rel=1e-12), name
        np.testing.assert_allclose(pf.Upsilon, ref.Upsilon, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(pf.Psi, ref.Psi, rtol=1e-12, atol=1e-12)


def test_transforms_give_same_pitchfork():
    a = GalerkinRod(CANONICAL, 6, transform="dense").pitchfork()
    b = GalerkinRod(CANONICAL, 6, transform="fft").pitchfork()
    assert a.beta2 == pytest.approx(b.beta2, rel=1e-12)


def test_exact_surface_d4_vs_finite_differences():
    """d^4E[u_c]^4 = d^4/dt^4 E(t u_c) at t = 0 (Richardson-extrapolated)."""
    rod = GalerkinRod(CANONICAL, 3, surface="exact")
    pf = rod.pitchfork()
    uc = pf.details["u_c"]
    E = lambda t: rod.energy(t * uc, pf.sigma_c)
    d4h = lambda h: (E(2 * h) - 4 * E(h) + 6 * E(0) - 4 * E(-h) + E(-2 * h)) / h**4
    h = 2e-3
    assert pf.d4 == pytest.approx((4 * d4h(h) - d4h(2 * h)) / 3, rel=1e-4)


def test_canonical_values():
    """Canonical case: subcritical with the paper's truncated surface."""
    pf = GalerkinRod(CANONICAL).pitchfork()
    assert pf.sigma_c == pytest.approx(0.2706988912966845, rel=1e-13)
    assert pf.beta2 < 0
    assert pf.details["n_modes"] == 24


def test_needs_two_modes():
    with pytest.raises(ValueError, match="n_modes"):
        modal_pitchfork(GalerkinRod(CANONICAL, 1))
