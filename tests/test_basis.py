"""Tests of galerkin_rod.basis: closed forms vs quadrature, FFT vs dense, BCs."""
import math

import numpy as np
import pytest
from hypothesis import given, strategies as st
from numpy.polynomial import legendre as npleg

from galerkin_rod import basis as basis_mod
from galerkin_rod.basis import FourierDirichletBasis, LegendreDirichletBasis, RealFFT

MODES = st.integers(1, 12)


def _gauss(n=200):
    """High-order Gauss-Legendre rule on [0, 1]: an independent quadrature."""
    t, w = npleg.leggauss(n)
    return 0.5 * (t + 1.0), 0.5 * w


def _fd(f, x, h=1e-5):
    """Fourth-order central difference."""
    return (-f(x + 2 * h) + 8 * f(x + h) - 8 * f(x - h) + f(x - 2 * h)) / (12 * h)


@given(MODES)
def test_fourier_gram_closed_form_vs_gauss(n):
    b = FourierDirichletBasis(n)
    x, w = _gauss()
    V = b.vandermonde(x)
    np.testing.assert_allclose(b.gram(), V.T @ (w[:, None] * V), atol=1e-13)


@given(st.integers(1, 20))
def test_legendre_gram_closed_form_vs_gauss(n):
    b = LegendreDirichletBasis(n)
    x, w = _gauss()
    V = b.vandermonde(x)
    np.testing.assert_allclose(b.gram(), V.T @ (w[:, None] * V), atol=1e-13)


@pytest.mark.parametrize("make", [lambda: FourierDirichletBasis(5), lambda: LegendreDirichletBasis(7)])
def test_dirichlet_and_derivative(make):
    b = make()
    assert np.abs(b.vandermonde([0.0, 1.0])).max() < 1e-13
    x = np.linspace(0.03, 0.97, 11)
    np.testing.assert_allclose(b.vandermonde(x, 1), _fd(b.vandermonde, x), atol=1e-7)


@pytest.mark.parametrize("make", [lambda: FourierDirichletBasis(6), lambda: LegendreDirichletBasis(9)])
def test_reflection_signs(make):
    b = make()
    x = np.random.default_rng(1).random(9)
    np.testing.assert_allclose(b.vandermonde(1.0 - x), b.vandermonde(x) * b.reflection_signs(),
                               atol=1e-13)


@given(MODES)
def test_quadrature_exact_for_four_products(n):
    """The trapezoid grid integrates any product of four basis functions (or
    derivatives) exactly: compare with a 200-point Gauss rule."""
    b = FourierDirichletBasis(n)
    rng = np.random.default_rng(n)
    c = rng.standard_normal((4, b.dim))
    d = rng.integers(0, 2, size=4)
    xq, wq = b.quadrature()
    xg, wg = _gauss()
    f = lambda x: np.prod([b.vandermonde(x, int(d[i])) @ c[i] for i in range(4)], axis=0)
    assert abs(wq @ f(xq) - wg @ f(xg)) <= 1e-12 * (wg @ np.abs(f(xg)))
    assert b.n_quad > 4 * n


def test_quadrature_size_fft_friendly():
    import scipy.fft
    for n in (2, 16, 33, 256):
        M = FourierDirichletBasis(n).n_quad
        assert M == scipy.fft.next_fast_len(4 * n + 1, real=True)


@given(MODES, st.integers(0, 1))
def test_fft_grid_values_equal_dense(n, deriv):
    b = FourierDirichletBasis(n)
    c = np.random.default_rng(n + 10 * deriv).standard_normal(b.dim)
    x, _ = b.quadrature()
    ref = b.vandermonde(x, deriv) @ c
    assert np.abs(b.evaluate(c, deriv=deriv) - ref).max() <= 1e-13 * (1 + np.abs(ref).max())


@given(MODES)
def test_weighted_gram_and_load_vectors_equal_dense_quadrature(n):
    b = FourierDirichletBasis(n)
    x, wq = b.quadrature()
    w = np.random.default_rng(n).standard_normal((3, b.n_quad))
    C, S = b.quad_coefficients(w)
    B = [b.vandermonde(x, 0), b.vandermonde(x, 1)]
    for dl in (0, 1):
        ref = np.einsum("rm,ma->ra", w * wq, B[dl])
        np.testing.assert_allclose(b.load_vectors(C, S, dl), ref, atol=1e-12 * (1 + np.abs(ref).max()))
        for dr in (0, 1):
            ref = np.einsum("rm,ma,mb->rab", w * wq, B[dl], B[dr])
            got = b.weighted_gram(C, S, dl, dr)
            assert np.abs(got - ref).max() <= 1e-12 * (1 + np.abs(ref).max())


def test_span_contains_critical_mode_and_correction():
    """u_c of eq. (Nuc) and the wavenumber-2 terms of eq. (Upsi) are in the span."""
    b = FourierDirichletBasis(2)
    x, _ = b.quadrature()
    xo = np.linspace(0, 1, 17)
    tp = 2 * math.pi
    for f in (lambda x: np.sin(tp * x), lambda x: 1 - np.cos(tp * x),
              lambda x: 0.3 * np.cos(tp * x) - 1.1 * np.cos(2 * tp * x) + 0.8,
              lambda x: 0.7 * np.sin(tp * x) - 2.0 * np.sin(2 * tp * x)):
        c = b.project(f(x))
        np.testing.assert_allclose(b.vandermonde(xo) @ c, f(xo), atol=1e-14)


def test_legendre_projection_exact_for_polynomials():
    b = LegendreDirichletBasis(6)
    f = lambda x: x * (1 - x) * (2 - 3 * x + x**4)        # degree 6 <= n + 1
    c = b.project(f(b.quadrature()[0]))
    xo = np.linspace(0, 1, 13)
    np.testing.assert_allclose(b.vandermonde(xo) @ c, f(xo), atol=1e-14)


def test_next_fast_len_is_scipys():
    """The quadrature sizes do not depend on whether scipy.fft is imported."""
    import scipy.fft
    from galerkin_rod.basis import next_fast_len
    for n in range(1, 5001):
        assert next_fast_len(n) == scipy.fft.next_fast_len(n, real=True), n
    for n in (8191, 10**5 + 1, 2**20 + 1, 3**13 + 1):
        assert next_fast_len(n) == scipy.fft.next_fast_len(n, real=True), n


@given(MODES, st.integers(0, 10**6))
def test_toeplitz_hankel_views_are_the_index_formulas(n, seed):
    b = FourierDirichletBasis(n)
    X = np.random.default_rng(seed).standard_normal((2, 3, 2 * n + 3))
    Te, To, Hk = b.toeplitz_hankel(X)
    j = np.arange(1, n + 1)
    d, s = j[:, None] - j[None, :], j[:, None] + j[None, :]
    np.testing.assert_array_equal(Te, X[..., np.abs(d)])
    np.testing.assert_array_equal(To, np.sign(d) * X[..., np.abs(d)])
    np.testing.assert_array_equal(Hk, X[..., s])
    assert not (Te.flags.writeable or To.flags.writeable or Hk.flags.writeable)


def test_realfft_backends_agree(monkeypatch):
    """Small transforms run on numpy.fft (pyfftw is not faster there and costs 0.27 s to import),
    large ones on pyfftw when installed; both agree with numpy."""
    rng = np.random.default_rng(3)
    assert RealFFT(40, 2).backend == "numpy"
    rows, n = 4, basis_mod.PYFFTW_MIN_VALUES // 4
    f = rng.standard_normal((rows, n))
    out = {}
    for name in ("pyfftw", "numpy"):
        if name == "pyfftw" and basis_mod.fft_backend(rows * n) != "pyfftw":
            continue
        if name == "numpy":
            monkeypatch.setattr(basis_mod, "_FFTW", False)
        t = RealFFT(n, rows)
        assert t.backend == name
        F = t.forward(f)
        out[name] = F
        np.testing.assert_allclose(t.backward(F), f, atol=1e-12)
        np.testing.assert_allclose(F, np.fft.rfft(f, axis=-1) / n, atol=1e-14)
    if len(out) == 2:
        np.testing.assert_allclose(out["pyfftw"], out["numpy"], atol=1e-14)


@pytest.mark.parametrize("kwargs, word", [
    (dict(n_modes=0), "n_modes"),
    (dict(n_modes=2.5), "n_modes"),
    (dict(n_modes=4, n_quad=16), "n_quad"),
])
def test_bad_input(kwargs, word):
    with pytest.raises(ValueError, match=word):
        FourierDirichletBasis(**kwargs)


def test_bad_deriv_and_coef():
    b = FourierDirichletBasis(3)
    with pytest.raises(ValueError, match="deriv"):
        b.vandermonde([0.5], 2)
    with pytest.raises(ValueError, match="coef"):
        b.evaluate(np.zeros(5))
    with pytest.raises(ValueError, match="x"):
        b.vandermonde([np.nan])
    with pytest.raises(ValueError, match="n"):
        LegendreDirichletBasis(0)
