"""Tests of galerkin_rod.galerkin: derivatives vs finite differences, symmetry,
straight state, and the pencil vs the closed forms of section 3."""
import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from scipy.optimize import brentq

from galerkin_rod import CANONICAL, Params, critical_mode, critical_values, mu0, sigma_c
from galerkin_rod.analytic import sigma_of_omega
from galerkin_rod.rods import GalerkinRod
from strategies import examples as _examples
from strategies import params

SURFACES = ("truncated", "exact")
TRANSFORMS = ("dense", "fft")


def _state(rod, seed, scale=0.02):
    """A seeded random state with decaying spectrum (smooth, mu > 0)."""
    rng = np.random.default_rng(seed)
    k = np.tile(np.arange(1, rod.n_modes + 1), 4)
    return scale * rng.standard_normal(rod.size) / k**2


def _fd_vec(f, a, h):
    """Central differences of f along every coordinate, stacked (4th order)."""
    e = np.eye(len(a))
    return np.array([(-f(a + 2 * h * ei) + 8 * f(a + h * ei) - 8 * f(a - h * ei) + f(a - 2 * h * ei))
                     / (12 * h) for ei in e])


@pytest.mark.parametrize("surface", SURFACES)
@pytest.mark.parametrize("transform", TRANSFORMS)
def test_gradient_and_hessian_vs_finite_differences(surface, transform):
    rod = GalerkinRod(CANONICAL, 3, surface=surface, transform=transform)
    a, s = _state(rod, 7), 0.31
    g = rod.gradient(a, s)
    gfd = _fd_vec(lambda b: rod.energy(b, s), a, 1e-4)
    assert np.abs(g - gfd).max() <= 1e-7 * np.abs(g).max()
    H = rod.hessian(a, s)
    Hfd = _fd_vec(lambda b: rod.gradient(b, s), a, 1e-4)
    assert np.abs(H - Hfd).max() <= 1e-7 * np.abs(H).max()
    assert np.abs(H - H.T).max() <= 1e-14 * np.abs(H).max()
    g2, H2 = rod.gradient_hessian(a, s)
    np.testing.assert_array_equal(g2, g)
    np.testing.assert_array_equal(H2, H)


@given(n=st.integers(1, 40), T=st.integers(1, 20), seed=st.integers(0, 10**6))
@settings(max_examples=_examples(0.4), deadline=None)
def test_fft_hessians_of_any_weights_equal_the_dense_quadrature(n, T, seed):
    """The Toeplitz-plus-Hankel assembly (one state, a batch, in chunks) against the dense
    ``sum_ij B_i^T W diag(d_ij) B_j`` for arbitrary weights, not only those of a state."""
    from galerkin_rod import galerkin
    rod = GalerkinRod(CANONICAL, n)
    d = np.random.default_rng(seed).standard_normal((6, rod.basis.n_quad, T))
    ref = rod._ops.bilinear_batch(d)
    C, S = rod.basis.quad_coefficients(np.moveaxis(d, 2, 0).reshape(6 * T, -1))
    got = galerkin._fft_hessians(rod.basis, C.reshape(T, 6, -1), S.reshape(T, 6, -1))
    scale = (2 * math.pi * n) ** 2
    assert np.abs(got - ref).max() <= 1e-13 * scale
    one = galerkin._fft_hessians(rod.basis, C[:6], S[:6])
    assert np.abs(one - ref[0]).max() <= 1e-13 * scale


@pytest.mark.parametrize("n, T", [(8, 70), (24, 20), (48, 9)])
def test_hessian_batch_in_chunks_equals_the_dense_route(n, T):
    """hessian_batch's FFT route, several chunks of states (HESSIAN_CHUNK_VALUES), against the
    dense basis matrices for the same states."""
    from galerkin_rod import galerkin
    rod = GalerkinRod(CANONICAL, n)
    assert T > max(8, galerkin.HESSIAN_CHUNK_VALUES // rod.size ** 2)   # more than one chunk
    A = np.array([_state(rod, seed) for seed in range(T)])
    s = np.linspace(0.2, 0.3, T)
    H = rod.hessian_batch(A, s)
    P0, P1 = rod._batch_partials(A)
    ref = rod._ops.bilinear_batch(P0[3:] + s * P1[3:])
    assert np.abs(H - ref).max() <= 1e-12 * np.abs(ref).max()


@pytest.mark.parametrize("surface", SURFACES)
@given(n=st.integers(1, 20), seed=st.integers(0, 10**6))
@settings(max_examples=_examples(0.4))
def test_dense_and_fft_transforms_agree(surface, n, seed):
    dense = GalerkinRod(CANONICAL, n, surface=surface, transform="dense")
    fft = GalerkinRod(CANONICAL, n, surface=surface, transform="fft")
    a = _state(dense, seed)
    g, H = dense.gradient_hessian(a, 0.2)
    gf, Hf = fft.gradient_hessian(a, 0.2)
    assert np.abs(g - gf).max() <= 1e-12 * np.abs(g).max()
    assert np.abs(H - Hf).max() <= 1e-12 * np.abs(H).max()
    assert abs(dense.energy(a, 0.2) - fft.energy(a, 0.2)) <= 1e-14 * abs(dense.energy(a, 0.2))


@pytest.mark.parametrize("surface", SURFACES)
def test_sigma_derivatives_are_exact_differences(surface):
    """E is affine in sigma, so d/dsigma equals the difference quotient."""
    rod = GalerkinRod(CANONICAL, 4, surface=surface)
    a = _state(rod, 3)
    np.testing.assert_allclose(rod.gradient_sigma(a), rod.gradient(a, 1.0) - rod.gradient(a, 0.0),
                               atol=1e-13 * np.abs(rod.gradient(a, 1.0)).max())
    Hs = rod.hessian(a, 1.0) - rod.hessian(a, 0.0)
    np.testing.assert_allclose(rod.hessian_sigma(a), Hs, atol=1e-13 * np.abs(rod.hessian(a, 1.0)).max())
    H0, H1 = rod.straight_pencil()
    z = np.zeros(rod.size)
    np.testing.assert_allclose(rod.hessian(z, 0.37), H0 + 0.37 * H1, atol=1e-14 * np.abs(H0).max())


@pytest.mark.parametrize("surface", SURFACES)
def test_d3_d4_vs_finite_differences(surface):
    rod = GalerkinRod(CANONICAL, 3, surface=surface)
    a, s = _state(rod, 11), 0.28
    u, v, w = (_state(rod, k, 1.0) for k in (1, 2, 3))
    h = 1e-4
    hv = lambda t: rod.hessian(a + t * v, s) @ u
    fd3 = (-hv(2 * h) + 8 * hv(h) - 8 * hv(-h) + hv(-2 * h)) / (12 * h)
    d3 = rod.d3(a, s, u, v)
    assert np.abs(d3 - fd3).max() <= 1e-6 * np.abs(d3).max()
    g = lambda t: rod.d3(a + t * w, s, u, v) @ v
    fd4 = (-g(2 * h) + 8 * g(h) - 8 * g(-h) + g(-2 * h)) / (12 * h)
    assert rod.d4(a, s, u, v, v, w) == pytest.approx(fd4, rel=1e-6)


@given(params(), st.floats(-0.5, 0.5))
def test_straight_state_energy_and_equilibrium(p, s):
    """E(0, sigma) = w(mu0, 0, 0) by eq. (eq:7) and dE(0, sigma) = 0 (eq. (trivial))."""
    rod = GalerkinRod(p, 3)
    e, al, g = p.as_tuple()
    m = rod.mu0
    w0 = (e + g * m + e * (m**4 - (4 - 3 * al) * (m + m**3))) / m**2
    z = np.zeros(rod.size)
    assert rod.energy(z, s) == pytest.approx(w0, rel=1e-13)
    assert np.abs(rod.gradient(z, s)).max() <= 1e-12 * (1 + abs(w0))


@pytest.mark.parametrize("surface", SURFACES)
@pytest.mark.parametrize("transform", TRANSFORMS)
def test_z2_symmetry(surface, transform):
    rod = GalerkinRod(CANONICAL, 5, surface=surface, transform=transform)
    a, s = _state(rod, 5), 0.3
    Sa = rod.symmetry(a)
    assert rod.energy(Sa, s) == pytest.approx(rod.energy(a, s), rel=1e-14)
    sg = rod.symmetry_signs()
    g = rod.gradient(a, s)
    assert np.abs(rod.gradient(Sa, s) - sg * g).max() <= 1e-13 * np.abs(g).max()
    H = rod.hessian(a, s)
    assert np.abs(rod.hessian(Sa, s) - sg[:, None] * H * sg).max() <= 1e-13 * np.abs(H).max()
    # the action is the reflection of the fields
    x = np.linspace(0, 1, 9)
    f, fs = rod.fields(a, x), rod.fields(Sa, x[::-1])
    np.testing.assert_allclose(fs.mu, f.mu, atol=1e-14)
    np.testing.assert_allclose(fs.theta, -f.theta, atol=1e-14)


def test_critical_vector_amplitude_and_fields():
    rod = GalerkinRod(CANONICAL, 6)
    c = rod.critical_vector()
    cm = critical_mode(CANONICAL)
    expect = np.zeros(rod.size)
    expect[0] = 1.0                                   # xi_c = sin 2 pi x
    expect[rod.basis.dim + rod.n_modes] = cm.kappa    # theta_c = kappa (1 - cos 2 pi x), eq. (K)
    np.testing.assert_allclose(c, expect, atol=1e-12 * abs(cm.kappa))
    assert rod.amplitude(c) == pytest.approx(1.0, rel=1e-14)
    a = _state(rod, 9)
    assert rod.amplitude(3 * c + a) == pytest.approx(3 + rod.amplitude(a), rel=1e-14)
    x = np.linspace(0, 1, 7)
    f = rod.fields(c, x)
    np.testing.assert_allclose(f.mu - rod.mu0, cm.xi(x), atol=1e-13)
    np.testing.assert_allclose(f.theta, cm.theta(x), atol=1e-12)
    np.testing.assert_allclose(f.mu_x, 2 * math.pi * np.cos(2 * math.pi * x), atol=1e-12)
    # <u, u_c>/<u_c, u_c> by an independent quadrature of the fields
    xg = (np.arange(400) + 0.5) / 400
    fa, fc = rod.fields(a, xg), rod.fields(c, xg)
    eta = np.mean((fa.mu - rod.mu0) * (fc.mu - rod.mu0) + fa.theta * fc.theta) / cm.norm2
    assert rod.amplitude(a) == pytest.approx(eta, rel=1e-6, abs=1e-12)


def _stiffnesses_independent(p):
    """mu0 and eq. (CC), typed here, at a root of eq. (mu0) polished in
    extended precision (independent of galerkin_rod.analytic)."""
    e, al, g = (np.longdouble(v) for v in p.as_tuple())
    A = (4 - 3 * al) / 2
    m = np.longdouble(1) + A / 3 + np.cbrt(g / (2 * e))
    for _ in range(60):
        G = m**4 - g / (2 * e) * m - A * m * (m * m - 1) - 1
        m -= G / (4 * m**3 - g / (2 * e) - A * (3 * m * m - 1))
    C11 = 2 * (e + (3 * e + (g - (4 - 3 * al) * e) * m) / m**4)
    C13, C22, C33 = e * g / 2, e**2 / 12 * (al * e + 3 * g * m), e**3 * m**2 / 6
    return tuple(float(v) for v in (m, C11, C13, C22, C33))


def _critical_values_independent(p, n):
    """eq. (omega) and the roots of eq. (secsol), mapped by eq. (sigmac)."""
    m, C11, C13, C22, C33 = _stiffnesses_independent(p)
    r = C11 / C22
    h = lambda z: math.sin(z) * (4 * z * z + r) - z * r * math.cos(z)
    om = [(2 * math.pi * k, "2kpi") for k in range(1, n + 1)]
    om += [(2 * brentq(h, k * math.pi, (k + 0.5) * math.pi, xtol=1e-15, rtol=1e-15), "secsol")
           for k in range(1, n + 1)]
    out = sorted((math.sqrt((w * w * C22 + C11) * C33) / C13, f) for w, f in om)[:n]
    return np.array([v for v, _ in out]), tuple(f for _, f in out)


def _analytic_allowance(p):
    """Extra tolerance for comparisons with galerkin_rod.analytic: its mu0 is
    not always a root to rounding (worst ~6e-9 relative near eps = 0.3,
    gamma = 0.3; reported).  Zero once analytic.mu0 is accurate."""
    m = _stiffnesses_independent(p)[0]
    return 4 * abs(float(mu0(*p.as_tuple())) / m - 1)


@given(params(), st.integers(1, 12))
def test_sigma_c_from_pencil_equals_closed_form(p, n):
    rod = GalerkinRod(p, n)
    sc = rod.sigma_c()
    m, C11, C13, C22, C33 = _stiffnesses_independent(p)
    assert rod.mu0 == pytest.approx(m, rel=1e-14)
    assert sc == pytest.approx(_critical_values_independent(p, 1)[0][0], rel=1e-11)
    assert sc == pytest.approx(float(sigma_c(*p.as_tuple())), rel=1e-11 + _analytic_allowance(p))
    assert rod.kappa() == pytest.approx(-sc * C13 / (2 * math.pi * C33), rel=1e-10)   # eq. (K)


def test_sigma_c_canonical():
    assert GalerkinRod(CANONICAL).sigma_c() == pytest.approx(0.2706988912966845, rel=1e-13)


@given(params())
@settings(max_examples=_examples(0.6))
def test_spectrum_legendre_equals_critical_values(p):
    sp = GalerkinRod(p, 2).spectrum(4)
    assert sp.converged, sp.reason
    sig, fam = _critical_values_independent(p, 4)
    np.testing.assert_allclose(sp.sigma, sig, rtol=1e-10)
    assert sp.family == fam
    ref = critical_values(p, 4)
    np.testing.assert_allclose(sp.sigma, [c.sigma for c in ref], rtol=1e-10 + _analytic_allowance(p))
    assert sp.family == tuple(c.family for c in ref)
    np.testing.assert_allclose(np.abs(sp.parity), 1.0, atol=1e-10)


def test_spectrum_canonical_numbers():
    sp = GalerkinRod(CANONICAL).spectrum(4)
    np.testing.assert_allclose(sp.sigma, [0.27069889, 0.30571959, 0.50150734, 0.52567176], atol=6e-9)


def test_fourier_pencil_2kpi_exact_secsol_first_order():
    """Periodic modes are in the Fourier span (exact); the secsol modes are
    Z2-even with xi'(1) = -xi'(0) != 0, so their periodic extension has a kink
    in xi and the Fourier pencil converges like 1/N (docs/galerkin.md)."""
    sp = GalerkinRod(CANONICAL, 2).spectrum(4)
    b, n = sp.basis, sp.basis.dim
    for v, fam in zip(sp.modes, sp.family):
        dxi, dth = b.vandermonde([0.0, 1.0], 1) @ v[:n], b.vandermonde([0.0, 1.0], 1) @ v[n:]
        assert dth[1] == pytest.approx(dth[0], rel=1e-9, abs=1e-9)
        if fam == "secsol":
            assert dxi[1] == pytest.approx(-dxi[0], rel=1e-9) and abs(dxi[0]) > 0.1
        else:
            assert dxi[1] == pytest.approx(dxi[0], rel=1e-9)
    ref = np.array([c.sigma for c in critical_values(CANONICAL, 4)])
    err = {}
    for n in (8, 16, 32):
        sp = GalerkinRod(CANONICAL, n).spectrum(4, basis="fourier")
        assert sp.family == ("2kpi", "secsol", "2kpi", "secsol")
        err[n] = (sp.sigma - ref) / ref
        np.testing.assert_allclose(err[n][[0, 2]], 0.0, atol=1e-12)
        assert np.all(err[n][[1, 3]] > 1e-5)          # upper bounds (min-max), not exact
    for i in (1, 3):
        for n in (8, 16):
            assert err[n][i] / err[2 * n][i] == pytest.approx(2.0, rel=0.05)


def test_legendre_pencil_converges_exponentially():
    ref = np.array([c.sigma for c in critical_values(CANONICAL, 4)])
    rod = GalerkinRod(CANONICAL, 2)
    err = [np.abs(rod.spectrum(4, n_basis=L).sigma - ref).max() / ref.max() for L in (8, 12, 16)]
    assert err[0] > 1e3 * err[1] and err[1] > 1e4 * err[2]
    assert err[2] < 1e-10


def test_spectrum_flags_unconverged():
    sp = GalerkinRod(CANONICAL, 2).spectrum(4, n_basis=6)
    assert not sp.converged and "n_basis" in sp.reason


@pytest.mark.parametrize("kwargs, word", [
    (dict(transform="cuda"), "transform"),
    (dict(surface="wet"), "surface"),
    (dict(n_modes=0), "n_modes"),
    (dict(n_modes=4, n_quad=10), "n_quad"),
])
def test_bad_construction(kwargs, word):
    with pytest.raises(ValueError, match=word):
        GalerkinRod(CANONICAL, **kwargs)


def test_bad_calls():
    rod = GalerkinRod(CANONICAL, 3)
    z = np.zeros(rod.size)
    with pytest.raises(ValueError, match="shape"):
        rod.energy(np.zeros(5), 0.1)
    with pytest.raises(ValueError, match="sigma"):
        rod.gradient(z, float("nan"))
    with pytest.raises(ValueError, match="mu"):
        rod.energy(-10.0 * rod.critical_vector(), 0.1)
    with pytest.raises(ValueError, match="basis"):
        rod.spectrum(2, basis="chebyshev")
    with pytest.raises(TypeError):
        GalerkinRod((0.1, 0.2, 5.0))


def test_no_positive_critical_value_without_surface_tension():
    rod = GalerkinRod(Params(0.1, 0.2, 0.0), 3)
    for call in (rod.sigma_c, rod.critical_vector, rod.kappa, rod.pitchfork, rod.branch):
        with pytest.raises(ValueError, match="never bifurcates .sigma_c is infinite"):
            call()


# ---------------------------------------------------------------- certified null pair
def _pencil_pair(rod):
    from galerkin_rod.galerkin import pencil_spectrum
    H0, H1 = rod.straight_pencil()
    sp = pencil_spectrum(H0, H1, rod.basis, 1)
    return float(sp.sigma[0]), sp.modes[0] / sp.modes[0][0]


@settings(max_examples=_examples(1 / 3))
@given(params(), st.sampled_from(["truncated", "exact"]))
def test_certified_null_pair_equals_the_generalized_eigenproblem(p, surface):
    rod = GalerkinRod(p, 6, surface=surface)
    sc, v = _pencil_pair(rod)
    assert rod.sigma_c() == pytest.approx(sc, rel=1e-11)
    np.testing.assert_allclose(rod.critical_vector(), v, atol=1e-9)


def test_wrong_candidates_fall_back_to_the_pencil(monkeypatch):
    ref = GalerkinRod(CANONICAL, 6)
    sc, v = _pencil_pair(ref)
    # a null pair of the 4 pi mode is exact but not the smallest: the Cholesky check rejects it
    s4 = float(sigma_of_omega(CANONICAL, 4 * math.pi))
    rod = GalerkinRod(CANONICAL, 6)
    bad = np.zeros(rod.size)
    bad[1] = 1.0
    monkeypatch.setattr(GalerkinRod, "_closed_form_candidate", lambda self: (s4, bad))
    assert rod.sigma_c() == pytest.approx(sc, rel=1e-13)
    monkeypatch.setattr(GalerkinRod, "_closed_form_candidate", lambda self: None)
    rod = GalerkinRod(CANONICAL, 6)
    assert rod.sigma_c() == pytest.approx(sc, rel=1e-13)
    np.testing.assert_allclose(rod.critical_vector(), v, atol=1e-12)


def test_single_threaded_blas_limits_a_blas_loaded_during_the_call():
    """scipy.linalg (its own OpenBLAS) is imported lazily, possibly inside a decorated call:
    the next nested decorated call, or refresh(), limits it too, and the exit restores it."""
    import subprocess
    import sys
    from pathlib import Path
    code = """
import galerkin_rod._blas as b
from threadpoolctl import ThreadpoolController
import sys
assert "scipy.linalg" not in sys.modules
counts = lambda: {l.filepath: l.get_num_threads()
                  for l in ThreadpoolController().select(user_api="blas").lib_controllers}

@b.single_threaded_blas
def nested():
    return counts()

@b.single_threaded_blas
def outer():
    import scipy.linalg
    loaded = counts()
    return loaded, nested()

before_scipy = counts()
loaded, inside = outer()
new = set(loaded) - set(before_scipy)
assert new, (loaded, before_scipy)
assert set(inside.values()) == {1}, inside
after = counts()
assert all(after[f] == loaded[f] for f in new), (after, loaded)
print("ok", len(new), max(loaded.values()))
"""
    root = Path(__file__).resolve().parents[1]
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env={"PYTHONPATH": str(root), "PATH": "", "OPENBLAS_NUM_THREADS": "2"})
    assert out.returncode == 0, out.stderr
    assert out.stdout.startswith("ok")


def test_single_threaded_blas_is_reentrant_and_restores():
    from galerkin_rod._blas import _blas_libs, single_threaded_blas
    libs = _blas_libs()
    before = [lib.get_num_threads() for lib in libs]

    @single_threaded_blas
    def inner():
        return [lib.get_num_threads() for lib in libs]

    @single_threaded_blas
    def outer():
        return inner(), [lib.get_num_threads() for lib in libs]

    nested, after_inner = outer()
    assert all(n == 1 for n in nested + after_inner)
    assert [lib.get_num_threads() for lib in libs] == before


@pytest.mark.parametrize("n_modes", [4, 24, 40])
def test_pair_grams_are_the_bilinears_of_one_hot_constant_partials(n_modes):
    """galerkin._pair_grams (three Gram products placed in blocks) against the dense
    quadrature of _DenseOperators.bilinear with each constant one-hot partial."""
    from galerkin_rod.galerkin import _pair_grams
    ops = GalerkinRod(CANONICAL, n_modes)._ops
    ref = np.array([ops.bilinear(np.eye(6)[r][:, None] * np.ones(ops.M)) for r in range(6)])
    np.testing.assert_allclose(_pair_grams(ops), ref, rtol=0, atol=1e-15 * np.abs(ref).max())
