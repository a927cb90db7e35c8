"""Tests of the shared array kernels (galerkin_rod._kernels) against direct formulas.

The numba path that used to compile these kernels was removed (docs/galerkin.md, section
3b); these tests check the kernels themselves, each against a route written out here.
"""
import warnings

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from galerkin_rod import CANONICAL, GalerkinRod, _kernels


def test_monomials_kernel_matches_powers():
    E = np.array([[-2, 0, 0], [1, 2, 0], [3, 2, 1], [0, 0, 2]], dtype=np.int64)
    mu, p, q = np.array([0.5, 2.0]), np.array([0.3, -1.0]), np.array([2.0, 0.1])
    B = _kernels.monomials(E, -2, 3, 2, 2, mu, p, q)
    expect = np.array([mu ** e0 * p ** e1 * q ** e2 for e0, e1, e2 in E])
    np.testing.assert_allclose(B, expect, rtol=1e-15)


@pytest.mark.parametrize("size", [3, _kernels.MONOMIAL_ROWS_FROM - 1, _kernels.MONOMIAL_ROWS_FROM,
                                  5000])
@pytest.mark.parametrize("dtype", [np.float64, np.longdouble])
def test_monomials_small_and_large_arrays_match_powers(size, dtype):
    """Both evaluation orders (gathers below MONOMIAL_ROWS_FROM values, row by row above),
    keeping the dtype (long double for the first integrals)."""
    E = np.array([[-3, 0, 0], [1, 2, 0], [3, 2, 1], [0, 0, 2], [0, 0, 0], [2, 1, 1], [-1, 0, 1]],
                 dtype=np.int64)
    rng = np.random.default_rng(size)
    mu, p, q = (np.asarray(v, dtype=dtype) for v in
                (rng.uniform(0.5, 2.0, size), rng.normal(size=size), rng.normal(size=size)))
    B = _kernels.monomials(E, -3, 3, 2, 2, mu, p, q)
    assert B.dtype == dtype and B.shape == (len(E), size)
    expect = np.array([mu ** e0 * p ** e1 * q ** e2 for e0, e1, e2 in E])
    assert np.all(np.abs(B - expect) <= 8 * np.finfo(dtype).eps * np.abs(expect))


@given(st.integers(1, 7), st.integers(0, 2 ** 31 - 1))
def test_jet_conv_is_the_cauchy_sum(k, seed):
    rng = np.random.default_rng(seed)
    YL, YR = rng.standard_normal((8, 3, 5)), rng.standard_normal((8, 3, 5))
    expect = np.zeros((3, 5))
    for j in range(1, k):
        expect += YL[j] * YR[k - j]
    np.testing.assert_allclose(_kernels.jet_conv(YL, YR, k), expect, rtol=1e-13, atol=1e-13)


def test_bilinear_is_the_sum_of_weighted_products():
    rng = np.random.default_rng(3)
    M, n = 9, 4
    V, D = rng.standard_normal((M, n)), rng.standard_normal((M, n))
    dw = rng.standard_normal((6, M))
    B = [np.hstack([V, np.zeros((M, n))]), np.hstack([D, np.zeros((M, n))]),
         np.hstack([np.zeros((M, n)), D])]          # xi, xi', theta' of [xi coeffs, theta coeffs]
    pairs = ((0, 0), (0, 1), (1, 1), (0, 2), (1, 2), (2, 2))
    expect = np.zeros((2 * n, 2 * n))
    for row, (i, j) in zip(dw, pairs):
        term = B[i].T @ (row[:, None] * B[j])
        expect += term if i == j else term + term.T
    Yt = np.ascontiguousarray(np.vstack([V, D]).T)
    H = _kernels.bilinear(V, D, Yt, np.ascontiguousarray(D.T), dw)
    np.testing.assert_allclose(H, expect, rtol=1e-12, atol=1e-12)


def test_the_compiled_argument_is_deprecated_and_ignored():
    with pytest.warns(DeprecationWarning, match="compiled=.*ignored"):
        old = GalerkinRod(CANONICAL, 6, compiled=True)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        new = GalerkinRod(CANONICAL, 6)                        # no argument: no warning
    assert not hasattr(new, "compiled_kernels")
    etas = [0.02, 0.05]
    a, b = old.equilibria(etas), new.equilibria(etas)
    assert [q.sigma for q in a] == [q.sigma for q in b]


def test_no_module_of_the_package_mentions_numba():
    import pathlib

    import galerkin_rod
    for path in pathlib.Path(galerkin_rod.__file__).parent.glob("*.py"):
        assert "import numba" not in path.read_text(), path
