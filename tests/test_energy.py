"""The energy module: derivatives against finite differences and series.

Expected values come from independent routes: central finite differences of
``w`` itself, the closed forms of eqs. (CC), (d3w), (d4w) that are right, and
the Taylor expansion of the exact surface energy (the truncated model is its
O(eps^3) truncation).
"""
import itertools

import numpy as np
import pytest
from hypothesis import given, strategies as st

from galerkin_rod import EnergyDensity, Params, stiffnesses
from galerkin_rod.energy import _partitions

from strategies import params as params_st

SURF = ["truncated", "exact"]


def _states(rng, n, mu0):
    mu = mu0 * (1 + 0.2 * rng.uniform(-1, 1, n))
    p = 0.5 * rng.uniform(-1, 1, n)
    q = 0.5 * rng.uniform(-1, 1, n)
    return mu, p, q


def _fd(f, z, slot, h):
    zp, zm = list(z), list(z)
    zp[slot] = z[slot] + h
    zm[slot] = z[slot] - h
    return (f(*zp) - f(*zm)) / (2 * h)


@pytest.mark.parametrize("surface", SURF)
@pytest.mark.parametrize("order", [1, 2, 3, 4])
def test_partials_vs_finite_differences(surface, order):
    rng = np.random.default_rng(order)
    prm = Params(0.1, 0.2, 5.0)
    w = EnergyDensity(prm, surface)
    sigma = 0.27
    z = _states(rng, 50, 3.56)
    h = 1e-5
    for index in itertools.combinations_with_replacement(range(3), order):
        lower, last = index[:-1], index[-1]
        f = lambda mu, p, q: w.partial(mu, p, q, sigma, lower)
        expect = _fd(f, z, last, h)
        got = w.partial(*z, sigma, index)
        scale = np.abs(got).max() + np.abs(w.partial(*z, sigma, lower)).max()
        assert np.abs(got - expect).max() <= 1e-7 * scale, index


@pytest.mark.parametrize("surface", SURF)
def test_sigma_part_is_derivative_in_sigma(surface):
    rng = np.random.default_rng(1)
    w = EnergyDensity(Params(0.12, 0.5, 3.0), surface)
    z = _states(rng, 20, 2.5)
    for index in [(), (0,), (2,), (0, 2), (1, 1, 2)]:
        d = (w.partial(*z, 0.4, index) - w.partial(*z, 0.1, index)) / 0.3
        assert np.allclose(w.partial(*z, 0.0, index, sigma_part=True), d, rtol=1e-9, atol=1e-14)


def test_tensor_symmetric_and_shapes():
    w = EnergyDensity(Params(0.1, 0.2, 5.0), "exact")
    mu = np.linspace(3, 4, 7)
    T = w.tensor(mu, 0.1, -0.2, 0.3, 3)
    assert T.shape == (3, 3, 3, 7)
    for perm in itertools.permutations(range(3)):
        assert np.array_equal(T, T.transpose(perm + (3,)))


@given(params_st(), st.floats(-0.5, 0.5))
def test_straight_state_hessian_is_CC(prm, sigma):
    """Eq. (CC): d2 w at (mu0, 0, 0); only d11, d13 (= sigma C13), d22, d33 are nonzero."""
    S = stiffnesses(*prm.as_tuple())
    for surface in SURF:
        H = EnergyDensity(prm, surface).hessian(float(S.mu0), 0.0, 0.0, sigma)
        expect = np.zeros((3, 3))
        expect[0, 0], expect[1, 1], expect[2, 2] = S.C11, S.C22, S.C33
        expect[0, 2] = expect[2, 0] = sigma * S.C13
        assert np.allclose(H, expect, rtol=1e-12, atol=1e-12 * np.abs(expect).max())


@given(params_st())
def test_straight_state_is_stationary(prm):
    """eq. (mu00): d1 w(mu0, 0, 0) = 0 for every sigma (both surface models)."""
    m = float(stiffnesses(*prm.as_tuple()).mu0)
    for surface in SURF:
        w = EnergyDensity(prm, surface)
        for sigma in (0.0, 0.3):
            g = w.gradient(m, 0.0, 0.0, sigma)
            e, A = prm.eps, 4 - 3 * prm.alpha
            scale = e * (2 / m**3 + 2 * m + A / m**2 + A) + prm.gamma / m**2
            assert abs(g[0]) <= 1e-13 * scale
            assert g[1] == 0.0


def test_exact_minus_truncated_is_higher_order_in_eps():
    """The truncated surface is the exact one to O(eps^3): the gap scales like eps^4."""
    rng = np.random.default_rng(3)
    mu, p, q = 2.0 + rng.uniform(0, 1, 30), rng.uniform(-1, 1, 30), rng.uniform(-1, 1, 30)
    gaps = []
    for eps in (0.02, 0.01):
        prm = Params(eps, 0.3, 2.0)
        d = EnergyDensity(prm, "exact")(mu, p, q, 0.2) - EnergyDensity(prm, "truncated")(mu, p, q, 0.2)
        gaps.append(np.abs(d).max())
    assert 2**4 * 0.8 < gaps[0] / gaps[1] < 2**4 * 1.25


def test_fibre_stretch_and_det_F():
    prm = Params(0.1, 0.2, 5.0)
    w = EnergyDensity(prm)
    mu, q = 3.0, 0.5
    ap, ba = w.fibre_stretch(mu, q)
    # det F = mu * (axial stretch) at x2 = -+ h/2 (section 2.1, lambda mu = 1)
    assert np.isclose(mu * ap, 1 + 0.05 * mu**2 * q)
    assert np.isclose(mu * ba, 1 - 0.05 * mu**2 * q)


def test_legendre_determinant_is_minor():
    w = EnergyDensity(Params(0.1, 0.2, 5.0))
    z = (3.5, 0.3, 2.0)
    H = w.hessian(*z, 0.27)
    assert np.isclose(w.legendre_determinant(*z, 0.27), np.linalg.det(H[1:, 1:]), rtol=1e-12)


def test_set_partitions_are_bell_numbers():
    assert [len(_partitions(n)) for n in range(5)] == [1, 1, 2, 5, 15]


def test_bad_arguments():
    with pytest.raises(ValueError, match="surface = 'curved'"):
        EnergyDensity(Params(0.1, 0.2, 5.0), "curved")
    with pytest.raises(TypeError):
        EnergyDensity((0.1, 0.2, 5.0))


@pytest.mark.parametrize("surface", SURF)
def test_batched_partials_equal_single(surface):
    """The shared-monomial fast path gives the same numbers as one partial at a time."""
    rng = np.random.default_rng(7)
    w = EnergyDensity(Params(0.1, 0.2, 5.0), surface)
    z = _states(rng, 40, 3.56)
    idx = [(0,), (1,), (2,), (0, 0), (0, 1), (1, 1), (0, 2), (1, 2), (2, 2), (1, 1, 2), (0, 0, 0, 0)]
    for sp in (False, True):
        got = w.partials(*z, 0.27, idx, sp)
        for g, ix in zip(got, idx):
            ref = w.partial(*z, 0.27, ix, sp)
            assert np.allclose(g, ref, rtol=1e-13, atol=1e-13 * np.abs(ref).max())
