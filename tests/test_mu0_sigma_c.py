"""Accuracy of the closed forms mu0 (eq. (mu0)) and sigma_c (eq. (sigmac)).

Independent routes used as references:

* mu0: bisection of eq. (mu0) in extended precision (``np.longdouble``), in the
  variable ``t = mu0 - 1`` after an exact (rational-arithmetic) check that the
  shifted quartic is eq. (mu0); and, where mpmath is importable, the root of
  eq. (mu0) as printed (in ``mu``) at 40 digits.
* sigma_c: the smallest positive sigma at which the 4x4 determinant of
  eq. (ai) vanishes (not omega = 0), found by scanning and brentq, with the
  stiffnesses taken from :class:`galerkin_rod.energy.EnergyDensity`;
  and the printed Table 1 of the paper.
"""
import math
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from scipy.optimize import brentq

from galerkin_rod import mu0, sigma_c
from galerkin_rod.energy import EnergyDensity

from strategies import box_params, params

LD = np.longdouble
EPS_ALL = st.floats(1e-4, 10.0)
ALPHA_ALL = st.floats(0.0, 1.0)
#: gamma = 0 exactly, tiny gamma and the rest of [1e-12, 1e4]
GAMMA_ALL = st.one_of(st.just(0.0), st.just(1e-12), st.floats(1e-12, 1e4))
ULPS = 4


def g_terms(eps, alpha, gamma, m):
    """The four terms of eq. (mu0) as printed, g = m^4 - c m - A m (m^2 - 1) - 1."""
    return m**4, gamma / (2 * eps) * m, (4 - 3 * alpha) / 2 * m * (m * m - 1), 1.0


def mu0_longdouble(eps, alpha, gamma, iters=400):
    """Positive root by bisection in long double, in t = mu0 - 1 (see test below)."""
    b = LD(3) * LD(alpha) / LD(2)
    c = LD(gamma) / (LD(2) * LD(eps))
    h = lambda t: t * (2 + t) * (t * t + b * (1 + t)) - c * (1 + t)
    lo, hi = LD(0), LD(1)
    while h(hi) <= 0:
        hi *= 2
    for _ in range(iters):
        mid = (lo + hi) / 2
        if mid in (lo, hi):
            break
        lo, hi = (lo, mid) if h(mid) > 0 else (mid, hi)
    return LD(1) + (lo + hi) / 2


def assert_ulps(x, ref, n=ULPS):
    ref64 = float(ref)
    assert abs(float(x) - ref64) <= n * np.spacing(ref64), (float(x), ref64)


def test_shifted_quartic_is_eq_mu0_exactly():
    """t(2+t)(t^2 + b t + b) - c(1+t) == g(1+t), in exact rational arithmetic."""
    rng = np.random.default_rng(0)
    for _ in range(50):
        alpha, c, t = (Fraction(float(x)) for x in rng.uniform(0, 3, 3))
        b, A, m = 3 * alpha / 2, (4 - 3 * alpha) / 2, 1 + t
        g = m**4 - c * m - A * m * (m * m - 1) - 1
        assert t * (2 + t) * (t * t + b * t + b) - c * (1 + t) == g


@given(EPS_ALL, ALPHA_ALL, GAMMA_ALL)
def test_mu0_residual_and_bound(eps, alpha, gamma):
    m = float(mu0(eps, alpha, gamma))
    terms = g_terms(eps, alpha, gamma, m)
    residual = terms[0] - terms[1] - terms[2] - terms[3]
    assert abs(residual) <= 1e-13 * sum(abs(x) for x in terms)
    if gamma == 0:
        assert m == 1.0
    else:
        assert m > 1.0


@given(EPS_ALL, ALPHA_ALL, GAMMA_ALL)
def test_mu0_matches_long_double_root(eps, alpha, gamma):
    assert_ulps(mu0(eps, alpha, gamma), mu0_longdouble(eps, alpha, gamma))


@pytest.mark.parametrize("alpha", [0.0, 1e-9, 0.5, 1.0])
@pytest.mark.parametrize("c", [2.0**-60, 2.0**-41, 1e-12, 1e-3, 1.0, 1e3, 2.0**51, 1e30, 2.0**201])
def test_mu0_every_regime(alpha, c):
    """Near triple root (alpha = 0, small c), both precisions' ranges and the asymptote."""
    eps = 0.5
    assert_ulps(mu0(eps, alpha, 2 * eps * c), mu0_longdouble(eps, alpha, 2 * eps * c))


def test_mu0_mpmath_root_of_printed_equation():
    mpmath = pytest.importorskip("mpmath")
    mpmath.mp.dps = 40
    rng = np.random.default_rng(1)
    for eps, alpha, gamma in zip(10 ** rng.uniform(-4, 1, 40), rng.uniform(0, 1, 40),
                                 10 ** rng.uniform(-12, 4, 40)):
        e, a, g = (mpmath.mpf(float(x)) for x in (eps, alpha, gamma))
        f = lambda m: m**4 - g / (2 * e) * m - (4 - 3 * a) / 2 * m * (m * m - 1) - 1
        hi = mpmath.mpf(2)
        while f(hi) <= 0:
            hi *= 2
        root = mpmath.findroot(f, (mpmath.mpf(1), hi), solver="anderson")
        assert_ulps(mu0(eps, alpha, gamma), float(root))


def sigma_c_from_determinant(prm):
    """Smallest sigma > sqrt(C11 C33)/C13 with det(eq. (ai)) = 0, C's from w's Hessian.

    sigma is scanned upward (omega from 0.05 to 9 in steps of 0.01, far below
    the distance between neighbouring roots for these parameters) and the
    first sign change of the determinant is refined with brentq.
    """
    w = EnergyDensity(prm)
    m = float(mu0(*prm.as_tuple()))
    H = w.hessian(m, 0.0, 0.0, 0.0)
    C11, C22, C33 = H[0, 0], H[1, 1], H[2, 2]
    C13 = w.hessian(m, 0.0, 0.0, 0.0, sigma_part=True)[0, 2]

    def det(sigma):
        sigma = np.atleast_1d(sigma)
        s2 = sigma**2 * C13**2
        om = np.sqrt((s2 - C11 * C33) / (C22 * C33))
        k = C11 * C33 * om
        z, o = np.zeros_like(om), np.ones_like(om)
        M = np.array([[o, z, z, o],
                      [np.cos(om), np.sin(om), o, o],
                      [z, k, s2, z],
                      [-k * np.sin(om), k * np.cos(om), s2, z]])
        d = np.linalg.det(np.moveaxis(M, -1, 0))
        return d if d.size > 1 else float(d[0])

    s0 = math.sqrt(C11 * C33) / C13
    grid = s0 * np.sqrt(1 + np.arange(0.05, 9.0, 0.01) ** 2 * C22 / C11)
    vals = det(grid)
    k = np.flatnonzero(vals[1:] * vals[:-1] < 0)[0] + 1
    return brentq(det, grid[k - 1], grid[k], xtol=1e-300, rtol=4 * np.finfo(float).eps)


@settings(max_examples=15)
@given(params())
def test_sigma_c_matches_determinant_of_eq_ai(prm):
    ref = sigma_c_from_determinant(prm)
    assert float(sigma_c(*prm.as_tuple())) == pytest.approx(ref, rel=1e-12)


@given(params())
def test_sigma_c_matches_long_double_evaluation_of_eq_CC(prm):
    """Eq. (sigmac) with eq. (CC) as printed, in long double at the long-double root."""
    e, a, g = (LD(x) for x in prm.as_tuple())
    m = mu0_longdouble(*prm.as_tuple())
    C11 = 2 * (e + (3 * e + (g - (4 - 3 * a) * e) * m) / m**4)
    C13, C22, C33 = e * g / 2, e**2 / 12 * (a * e + 3 * g * m), e**3 * m**2 / 6
    ref = np.sqrt((LD(2 * math.pi) ** 2 * C22 + C11) * C33) / C13
    assert_ulps(sigma_c(*prm.as_tuple()), ref, n=8)


def sigma_c_mpmath(eps, alpha, gamma, dps=50):
    """Eq. (sigmac) with eq. (CC) as printed at the root of eq. (mu0) as printed, all in mpmath.

    The root by bisection in mu (no float64 step anywhere); an independent route from
    the library's quartic in ``t = mu0 - 1`` and its rearranged sigma formula.
    """
    mpmath = pytest.importorskip("mpmath")
    with mpmath.workdps(dps):
        e, a, g = (mpmath.mpf(float(x)) for x in (eps, alpha, gamma))
        f = lambda m: m**4 - g / (2 * e) * m - (4 - 3 * a) / 2 * m * (m * m - 1) - 1
        lo, hi = mpmath.mpf(1), mpmath.mpf(2)
        while f(hi) <= 0:
            lo, hi = hi, 2 * hi
        for _ in range(4 * dps):
            mid = (lo + hi) / 2
            lo, hi = (lo, mid) if f(mid) > 0 else (mid, hi)
        m = (lo + hi) / 2
        C11 = 2 * (e + (3 * e + (g - (4 - 3 * a) * e) * m) / m**4)
        C13, C22, C33 = e * g / 2, e**2 / 12 * (a * e + 3 * g * m), e**3 * m**2 / 6
        return float(mpmath.sqrt((4 * mpmath.pi**2 * C22 + C11) * C33) / C13)


@given(box_params())
def test_sigma_c_scalar_and_array_match_mpmath_over_the_whole_box(prm):
    """Both routes of sigma_c (the Python-float fast path and the chunked array kernel)
    within 8 ulps of a 50-digit evaluation, over eps 0.005-1, alpha 0-1, gamma 0.01-1000;
    the fast path returns an ``np.float64``."""
    eps, alpha, gamma = prm.as_tuple()
    ref = sigma_c_mpmath(eps, alpha, gamma)
    scalar = sigma_c(eps, alpha, gamma)
    assert type(scalar) is np.float64
    array = sigma_c(np.array([eps, eps]), alpha, np.array([gamma, gamma]))
    assert_ulps(scalar, ref, n=8)
    assert_ulps(array[0], ref, n=8)
    assert array[0] == array[1]
    assert_close_ulps(scalar, array[0])


TABLE1_GAMMA = [0.3, 0.5, 1, 2, 3, 4, 5, 6]
TABLE1 = {
    0.0: [0.8973, 0.6743, 0.4794, 0.3649, 0.3219, 0.2988, 0.2841, 0.2738],
    0.2: [0.8478, 0.6385, 0.4542, 0.3460, 0.3056, 0.2842, 0.2707, 0.2613],
    0.4: [0.8299, 0.6180, 0.4355, 0.3301, 0.2915, 0.2713, 0.2587, 0.2500],
    0.6: [0.8365, 0.6102, 0.4225, 0.3171, 0.2793, 0.2598, 0.2479, 0.2398],
    0.8: [0.8590, 0.6121, 0.4143, 0.3066, 0.2689, 0.2498, 0.2383, 0.2306],
    1.0: [0.8905, 0.6208, 0.4100, 0.2983, 0.2601, 0.2411, 0.2297, 0.2222],
}


@pytest.mark.parametrize("alpha", sorted(TABLE1))
def test_sigma_c_reproduces_table_1(alpha):
    got = sigma_c(0.1, alpha, np.array(TABLE1_GAMMA))
    assert [round(float(x), 4) for x in got] == TABLE1[alpha]


def test_sigma_c_gamma_zero_is_inf():
    assert sigma_c(0.1, 0.0, 0.0) == math.inf
    assert np.all(sigma_c([0.1, 1.0], [0.0, 0.5], 0.0) == math.inf)


@st.composite
def broadcast_case(draw):
    """Three arrays of different, broadcastable shapes over the full admissible space."""
    r, k = draw(st.integers(1, 3)), draw(st.integers(1, 3))
    out = []
    for elems in (EPS_ALL, ALPHA_ALL, GAMMA_ALL):
        shape = draw(st.sampled_from([(), (k,), (r, 1), (1, k), (r, k)]))
        size = int(np.prod(shape, dtype=int))
        out.append(np.array(draw(st.lists(elems, min_size=size, max_size=size))).reshape(shape))
    return out


#: Scalars (``analytic._scalar``: float64, ``math`` module) and arrays (the chunked kernel,
#: whose first two steps run in float32) take different roundings to the same root: they
#: agree to within this many ulps, not bitwise; each is within ULPS of the mpmath root.
SCALAR_ARRAY_ULPS = 4


def assert_close_ulps(got, want, n=SCALAR_ARRAY_ULPS):
    got, want = np.asarray(got, float), np.asarray(want, float)
    same = (got == want) | (np.isnan(got) & np.isnan(want))
    finite = np.isfinite(want) & np.isfinite(got)
    tol = n * np.spacing(np.abs(np.where(finite, want, 0.0)))
    diff = np.abs(np.where(finite, got, 0.0) - np.where(finite, want, 0.0))
    assert np.all(same | (finite & (diff <= tol))), (got, want)


@given(broadcast_case())
def test_broadcasting_gives_the_scalar_numbers_to_a_few_ulps(case):
    eps, alpha, gamma = case
    shape = np.broadcast_shapes(eps.shape, alpha.shape, gamma.shape)
    E, A, G = np.broadcast_arrays(eps, alpha, gamma)
    for f in (mu0, sigma_c):
        got = f(eps, alpha, gamma)
        assert got.shape == shape
        want = np.array([f(float(x), float(y), float(z)) for x, y, z in
                         zip(E.ravel(), A.ravel(), G.ravel())]).reshape(shape)
        assert_close_ulps(got, want)


def mu0_mpmath(eps, alpha, gamma):
    """The root of eq. (mu0) as printed (in mu) by bisection at 60 digits (mpmath), as a float.

    Bisection, not findroot: for alpha = 0 and small gamma the root is a near triple
    root at mu = 1, where secant-type solvers stop short of the tolerance.
    """
    mpmath = pytest.importorskip("mpmath")
    with mpmath.workdps(60):
        e, a, g = (mpmath.mpf(float(x)) for x in (eps, alpha, gamma))
        if g == 0:
            return 1.0
        f = lambda m: m**4 - g / (2 * e) * m - (4 - 3 * a) / 2 * m * (m * m - 1) - 1
        lo, hi = mpmath.mpf(1), mpmath.mpf(2)
        while f(hi) <= 0:
            lo, hi = hi, 2 * hi
        for _ in range(210):
            mid = (lo + hi) / 2
            lo, hi = (lo, mid) if f(mid) > 0 else (mid, hi)
        return float((lo + hi) / 2)


@given(EPS_ALL, ALPHA_ALL, GAMMA_ALL)
def test_scalar_and_array_paths_are_both_within_4_ulps_of_mpmath(eps, alpha, gamma):
    """Why scalar and array results may differ in their last bits, and that neither is wrong."""
    ref = mu0_mpmath(eps, alpha, gamma)
    scalar, array = mu0(eps, alpha, gamma), mu0(np.array([eps]), alpha, gamma)[0]
    assert_ulps(scalar, ref)
    assert_ulps(array, ref)
    assert_close_ulps(sigma_c(eps, alpha, gamma), sigma_c(np.array([eps]), alpha, gamma)[0])


def test_long_arrays_give_the_scalar_numbers_to_a_few_ulps():
    """Several chunks, with elements of every code path (fast, float64, asymptote, 0)."""
    rng = np.random.default_rng(2)
    n = 70000
    eps = 10 ** rng.uniform(-4, 1, n)
    alpha = rng.uniform(0, 1, n)
    gamma = 10 ** rng.uniform(-12, 4, n)
    gamma[::997] = 0.0
    eps[::1009], gamma[::1009] = 1e-150, 1e150
    alpha[::1013] = 0.0
    m, s = mu0(eps, alpha, gamma), sigma_c(eps, alpha, gamma)
    assert np.isfinite(m).all() and not np.isnan(s).any()
    for k in list(rng.choice(n, 300, replace=False)) + list(range(0, n, 997)) + [1009, 2018]:
        args = (float(eps[k]), float(alpha[k]), float(gamma[k]))
        assert_close_ulps(m[k], mu0(*args))
        assert_close_ulps(s[k], sigma_c(*args))


@pytest.mark.parametrize("f", [mu0, sigma_c])
@pytest.mark.parametrize("name, args, value, rng_text", [
    ("eps", (0.0, 0.2, 1.0), "0.0", "(0, inf)"),
    ("eps", (-1.0, 0.2, 1.0), "-1.0", "(0, inf)"),
    ("eps", (math.inf, 0.2, 1.0), "inf", "(0, inf)"),
    ("eps", (math.nan, 0.2, 1.0), "nan", "(0, inf)"),
    ("alpha", (0.1, -0.5, 1.0), "-0.5", "[0, 1]"),
    ("alpha", (0.1, 1.5, 1.0), "1.5", "[0, 1]"),
    ("alpha", (0.1, math.nan, 1.0), "nan", "[0, 1]"),
    ("gamma", (0.1, 0.2, -2.0), "-2.0", "[0, inf)"),
    ("gamma", (0.1, 0.2, math.inf), "inf", "[0, inf)"),
    ("gamma", (0.1, 0.2, math.nan), "nan", "[0, inf)"),
])
@pytest.mark.parametrize("as_array", [False, True])
def test_bad_input_raises_naming_parameter_value_range(f, name, args, value, rng_text, as_array):
    if as_array:
        pos = ("eps", "alpha", "gamma").index(name)
        args = tuple(np.array([0.1 if i == 0 else 0.5, x]) if i == pos else x
                     for i, x in enumerate(args))
    with pytest.raises(ValueError) as err:
        f(*args)
    msg = str(err.value)
    assert name in msg and value in msg and rng_text in msg


def test_not_a_number_raises():
    with pytest.raises(ValueError, match="eps"):
        mu0("thin", 0.2, 1.0)


# ------------------------------------------------------------------ the scalar fast path
def test_python_floats_skip_the_validation_and_the_array_machinery(monkeypatch):
    from galerkin_rod import analytic

    def no(*args, **kwargs):
        raise AssertionError("the fast path was not taken")

    monkeypatch.setattr(analytic, "_checked", no)
    monkeypatch.setattr(analytic, "_mu0_unchecked", no)
    assert analytic.sigma_c(0.1, 0.2, 5.0) == pytest.approx(0.2707, abs=5e-5)
    assert analytic.mu0(0.1, 0.2, 5.0) == pytest.approx(3.560308, abs=1e-6)
    with pytest.raises(AssertionError):                 # other scalar types are validated
        analytic.sigma_c(np.float64(0.1), 0.2, 5.0)


@given(EPS_ALL, ALPHA_ALL, GAMMA_ALL)
def test_fast_path_equals_numpy_scalars_ints_and_params(eps, alpha, gamma):
    """Every scalar route (Python floats, numpy scalars, 0-d arrays) gives the same bits."""
    for f in (mu0, sigma_c):
        fast = f(eps, alpha, gamma)
        assert type(fast) is np.float64
        for args in ((np.float64(eps), np.float64(alpha), np.float64(gamma)),
                     (np.array(eps), alpha, gamma), (eps, np.float32(alpha), gamma)
                     if float(np.float32(alpha)) == alpha else (eps, alpha, gamma)):
            other = f(*args)
            assert other == fast or (math.isnan(other) and math.isnan(fast))
    assert sigma_c(0.1, 0, 5) == sigma_c(0.1, 0.0, 5.0)


def test_sigma_c_of_params_is_the_scalar_value():
    from galerkin_rod import CANONICAL, Params
    assert sigma_c(CANONICAL) == sigma_c(*CANONICAL.as_tuple())
    p = Params(0.05, 1.0, 0.3)
    assert sigma_c(p) == sigma_c(0.05, 1.0, 0.3)


@pytest.mark.parametrize("args", [(0.0, 0.2, 1.0), (-1e-300, 0.2, 1.0), (math.inf, 0.2, 1.0),
                                  (math.nan, 0.2, 1.0), (0.1, -1e-300, 1.0),
                                  (0.1, 1.0000000001, 1.0), (0.1, math.nan, 1.0),
                                  (0.1, 0.2, -1e-300), (0.1, 0.2, math.inf),
                                  (0.1, 0.2, math.nan), (-0.1, 0.2, -1.0), (5e-324, 1.0, 0.0),
                                  (1e300, 0.0, 5e-324), (1e-300, 0.5, 1e300), (0.1, 1.0, 1e-12)])
def test_fast_path_accepts_exactly_what_the_validation_accepts(args):
    """Boundary values: Python floats (fast path) and numpy scalars (validated path) agree on
    acceptance and on the value."""
    for f in (mu0, sigma_c):
        try:
            want = f(*(np.float64(x) for x in args))
        except ValueError as exc:
            with pytest.raises(ValueError, match=str(exc).split(" = ")[0]):
                f(*args)
        else:
            got = f(*args)
            assert got == want or (math.isnan(got) and math.isnan(want))


@pytest.mark.parametrize("c", [2.0 ** -601, 2.0 ** -600, 2.0 ** -599, 2.0 ** 199, 2.0 ** 200])
@pytest.mark.parametrize("alpha", [0.0, 0.5])
def test_hand_over_between_scalar_and_array_paths(c, alpha):
    """Around the bounds of the scalar path (c = 2^-600, 2^200) results stay accurate."""
    eps = 0.5
    assert_ulps(mu0(eps, alpha, 2 * eps * c), mu0_longdouble(eps, alpha, 2 * eps * c))
    assert math.isfinite(sigma_c(eps, alpha, 2 * eps * c))


@pytest.mark.parametrize("f", [mu0, sigma_c])
@pytest.mark.parametrize("pos", [0, 1, 2])
def test_bools_are_refused(f, pos):
    args = [0.1, 0.2, 5.0]
    args[pos] = True
    name = ("eps", "alpha", "gamma")[pos]
    with pytest.raises(TypeError, match=f"{name} = True is a bool"):
        f(*args)
    args[pos] = np.bool_(False)
    with pytest.raises(TypeError, match=f"{name} = (np.)?False_? is a bool"):
        f(*args)
