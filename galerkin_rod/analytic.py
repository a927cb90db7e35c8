"""Closed forms of sections 2.6, 3 and 5: straight state, stiffnesses, sigma_c.

Everything here broadcasts like a numpy ufunc over ``eps``, ``alpha`` and
``gamma`` (arrays of any shapes that broadcast together).  Scalars in give
Python-float-like numpy scalars out.  These functions evaluate the formulas
for any ``eps > 0``; :class:`~galerkin_rod.Params`, the model's parameters,
bounds ``eps <= 1`` (the rod is a thin-strip expansion).

sigma is everywhere the imbalance of the energy eq. (wtot),
``(sigma_a - sigma_b) / (sigma_a + sigma_b)`` (``docs/errata.md``, row 28):
non-negative tensions give ``|sigma| <= 1``, so ``sigma_c >= 1`` means that no
tissue with non-negative tensions reaches the bifurcation
(:class:`NoBifurcationWarning`).

The stiffnesses are the second derivatives of the energy density at the
straight state; :func:`stiffnesses` evaluates them by the closed forms of
eq. (CC), and ``tests/test_analytic.py`` checks them against
:mod:`galerkin_rod.energy`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from .params import Params, check_array, check_int, check_scalar, sigma_const_eq

__all__ = [
    "mu0",
    "mu0_approx",
    "Stiffnesses",
    "stiffnesses",
    "sigma_c",
    "sigma_of_omega",
    "CriticalMode",
    "critical_mode",
    "CriticalValue",
    "critical_values",
    "KrasEstimate",
    "kras_softening",
    "MESSAL_PMLC2",
    "NoBifurcationWarning",
    "no_bifurcation_message",
]


class NoBifurcationWarning(UserWarning):
    """sigma_c >= 1: the straight state bifurcates only at tensions of opposite signs.

    With non-negative tensions ``sigma = (sigma_a - sigma_b)/(sigma_a + sigma_b)``
    lies in [-1, 1]; at ``sigma_c >= 1`` no such tissue reaches the bifurcation
    (the computation is still valid for the energy eq. (wtot) as a formula).
    """


def no_bifurcation_message(sigma_c):
    """The words for ``sigma_c >= 1`` (``None`` when ``sigma_c < 1``)."""
    if not sigma_c >= 1.0:
        return None
    return (f"sigma_c = {sigma_c:.6g} >= 1: no bifurcation for non-negative tensions "
            "(|sigma| = |sigma_a - sigma_b|/(sigma_a + sigma_b) <= 1); the straight state "
            "buckles only if one tension is negative (docs/errata.md, row 28)")


def _warn_no_bifurcation(sigma_c, stacklevel=3):
    # one text for every sigma_c, so that a parameter scan warns once per call site
    if sigma_c >= 1.0:
        import warnings
        warnings.warn("sigma_c >= 1: no bifurcation for non-negative tensions (|sigma| = "
                      "|sigma_a - sigma_b|/(sigma_a + sigma_b) <= 1); the straight state buckles "
                      "only if one tension is negative (docs/errata.md, row 28)",
                      NoBifurcationWarning, stacklevel=stacklevel)


_TWO_PI = 2.0 * math.pi


#: scalar types that :func:`_checked` converts with ``float`` directly (no bools)
_REAL = frozenset({float, int, np.float64, np.float32, np.float16, np.longdouble, np.int64,
                   np.int32, np.int16, np.int8, np.uint64, np.uint32, np.uint16, np.uint8})


def _checked(eps, alpha, gamma):
    """Validate (eps, alpha, gamma) and return float arrays/scalars.

    Bools are refused (``TypeError``, as by :class:`Params`): ``True`` is no
    aspect ratio.
    Real scalars of the common types (Python and numpy floats and ints) in
    range take a short route (three ``float`` calls and the comparisons).
    """
    if type(eps) in _REAL and type(alpha) in _REAL and type(gamma) in _REAL:
        e, a, g = float(eps), float(alpha), float(gamma)
        if 0.0 < e < math.inf and 0.0 <= a <= 1.0 and 0.0 <= g < math.inf:
            return e, a, g                      # (otherwise: the messages below)
    if np.ndim(eps) == 0 and np.ndim(alpha) == 0 and np.ndim(gamma) == 0:
        for name, v in (("eps", eps), ("alpha", alpha), ("gamma", gamma)):
            if isinstance(v, (bool, np.bool_)):
                raise TypeError(f"{name} = {v!r} is a bool; give a real number")
        return (
            check_scalar("eps", eps, lo=0.0, lo_open=True),
            check_scalar("alpha", alpha, lo=0.0, hi=1.0),
            check_scalar("gamma", gamma, lo=0.0),
        )
    return (
        check_array("eps", eps, lo=0.0, lo_open=True),
        check_array("alpha", alpha, lo=0.0, hi=1.0),
        check_array("gamma", gamma, lo=0.0),
    )


#: Bounds of the scalar path in ``c = gamma / (2 eps)``: below ``2^-600`` the squares of
#: ``h'(t)`` underflow (Python floats raise ZeroDivisionError where numpy gives a number),
#: from ``2^200`` the asymptote takes over; both ends go through the array path.
_C_TINY, _C_ASYM = 2.0 ** -600, 2.0 ** 200
#: ``omega^2 / 72`` at ``omega = 2 pi`` (eq. (sigmac))
_K_2PI = _TWO_PI * _TWO_PI / 72.0
#: ``np.float64(1.0)``: ``x * _ONE`` (``x + _ONE``) turns a Python float into the
#: ``np.float64`` that the scalar paths return, exactly and 20 ns faster than ``np.float64(x)``
_ONE = np.float64(1.0)
#: elements per chunk of the array kernel: its 18 work arrays (1.7 MB) stay in L2; on 10^6
#: elements (benchmarks/bench_closed_forms.py) 4096: 33 ms, 8192: 30, 16384: 29, 32768: 32,
#: 65536: 35
_CHUNK = 16384
_sqrt, _cbrt, _hypot = math.sqrt, math.cbrt, math.hypot


def _scalar(a, c, e, k):
    """``t = mu0 - 1`` (``k is None``) or sigma(omega) with ``k = omega^2/72``, for Python floats.

    ``alpha = a``, ``eps = e``, ``c = gamma / (2 eps)`` with ``2^-600 <= c < 2^200``
    (eq. (mu0), eq. (sigmac)).  The scalar twin in arithmetic of the array
    kernel (:func:`_mu0_unchecked` and the epilogue of
    :func:`_sigma_c_unchecked`): the same guess, the same Laguerre and
    Halley steps on the same quartic ``h(t)``, the same sigma formula, but
    all in float64 with the ``math`` module and no numpy object, so that a
    scalar call costs about 1 us instead of 8 us.  The array kernel takes
    its first two steps in float32 (twice the SIMD width), so a scalar and
    the same array element may differ by a few ulps; both are within 4 ulps
    of the 40-digit mpmath root (``tests/test_mu0_sigma_c.py``).  Guess:
    relative error <= 3.9 %; after Laguerre <= 2.3e-6; after Halley about
    one ulp.  One function for both results (a second call would cost 5 %).
    """
    q3 = a * 1.5 + 2.0; q2 = a * 4.5; q1 = a * 3.0 - c
    beta = a * 1.5 / c                                               # guess
    s = _cbrt(c)
    t = 1.0 / _hypot((s + 2.33189008) / ((s + 1.78030269) * s), _sqrt((beta + 1.0) * beta) + beta)
    P = t + q3; D = t + P; P = P * t + q2                            # Laguerre (n = 4)
    E = D + t; D = D * t + P; P = P * t + q1
    E = E * t + D; D = D * t + P; P = P * t - c
    W = D * 3.0
    t -= P * 4.0 / (_sqrt(W * W - E * P * 24.0) + D)
    P = t + q3; D = t + P; P = P * t + q2                            # Halley
    E = D + t; D = D * t + P; P = P * t + q1
    E = E * t + D; D = D * t + P; P = P * t - c
    t -= P * D / (D * D - E * P)
    if k is None:
        return t
    m = t + 1.0                                                      # eq. (sigmac)
    cm = c * m
    y = ((((cm * 6.0 + a) * e) * e * k) * m + a) * m * m * m + (((t + 8.0 / 3.0) * t + 2.0) * t) * t
    return _sqrt(y) / cm


def _mu0_unchecked(eps, alpha, gamma, *, _epilogue=None,
                   _k32=tuple(np.float32(x) for x in (1, 3, 4, 24, 1 / 3, 1.78030269, 2.33189008))):
    """Positive root of g, eq. (mu0), to about one ulp; scalars or broadcast arrays.

    With ``b = 3 alpha / 2`` (in [0, 3/2]), ``c = gamma / (2 eps)`` and
    ``t = mu0 - 1``, eq. (mu0) reads ``h(t) = t (2 + t) (t^2 + b t + b) - c (1 + t)
    = t^4 + (b + 2) t^3 + 3 b t^2 + (2 b - c) t - c = 0``.  Every term of
    ``t (2 + t) (t^2 + b t + b)`` is positive, so the root ``t >= 0`` is well
    conditioned in ``t`` for all (b, c) -- in ``mu`` it is not: for
    ``alpha = 0`` and small ``c`` the quartic has a near triple root at 1.

    Method (arrays; scalars run the same steps in float64, :func:`_scalar`):

    1. float32 guess ``t0 = (t_lin^-2 + t_cub^-2)^(-1/2)``, a blend of the exact
       root of the linear regime ``b t (2 + t) = c`` and a rational fit
       ``s (s + a)/(s + a')``, ``s = c^(1/3)``, of the ``b = 0`` root; relative
       error <= 3.9 %.
    2. One float32 Laguerre step (n = 4) on ``h``: relative error <= 3e-6.
    3. One float64 Halley step on ``h``: error <= 1 ulp of ``mu0``
       (``tests/test_mu0_sigma_c.py`` checks 4 ulps against a long-double root).

    Arrays are processed in chunks of 16384 with in-place ufuncs, so the
    temporaries stay in cache.  Outside ``2^-40 <= c <= 2^50`` (float32 range
    of step 1-2) a float64 version of the same steps plus a second Halley step
    is used; ``c = 0`` gives ``mu0 = 1`` exactly and ``c >= 2^200`` the
    asymptote ``mu0 = s + (2 - b)/3`` (relative error ``< s^-2``).

    Scalars (Python or numpy) with ``2^-600 <= c < 2^200`` take
    :func:`_scalar` (Python floats, no array machinery: about 0.7 us); a
    scalar and an array element then agree to within a few ulps, not
    bitwise (both are within 4 ulps of the mpmath root).  Other scalars run
    as one-element arrays.

    ``_epilogue`` (internal, for :func:`_sigma_c_unchecked`) receives ``t``
    instead of ``mu0 = 1 + t`` (t carries the digits that ``1 + t`` rounds
    away); see there for its signature.  ``_k32`` is not an argument: it binds
    the float32 constants once, at definition.
    """
    f32 = np.float32
    ONE, THREE, FOUR, TF, THIRD, KA, KAP = _k32
    C_LO, C_HI, C_ASYM = 2.0 ** -40, 2.0 ** 50, 2.0 ** 200
    KA64, KAP64 = float(KA), float(KAP)

    def halley(T, q3, q2, q1, c):
        """One Halley step on h = (((T + q3) T + q2) T + q1) T - c (arrays)."""
        P = T + q3; D = T + P; P = P * T + q2
        E = D + T; D = D * T + P; P = P * T + q1
        E = E * T + D; D = D * T + P; P = P * T - c
        return T - P * D / (D * D - E * P)

    def slow(a, c, e, g):
        """Float64 t of the array elements whose c is outside the float32 range.

        Same steps as the fast path in float64, plus a second Halley step; the
        asymptote for c >= 2^200 and t = 0 for c = 0.
        """
        s = np.cbrt(0.5 * g) / np.cbrt(e)
        t_asym = s - (1.0 + a * 1.5) / 3.0
        q3 = a * 1.5 + 2.0; q2 = a * 4.5; q1 = a * 3.0 - c
        beta = q2 / c * (1.0 / 3.0)
        iL = np.sqrt((beta + 1.0) * beta) + beta
        s = np.cbrt(c)
        iK = (s + KAP64) / ((s + KA64) * s)
        t = 1.0 / np.sqrt(iK * iK + iL * iL)
        P = t + q3; D = t + P; P = P * t + q2
        E = D + t; D = D * t + P; P = P * t + q1
        E = E * t + D; D = D * t + P; P = P * t - c
        W = D * 3.0
        t = t - P * 4.0 / (np.sqrt(W * W - E * P * 24.0) + D)
        t = halley(halley(t, q3, q2, q1, c), q3, q2, q1, c)
        return np.where(c == 0.0, 0.0, np.where(c >= C_ASYM, t_asym, t))

    if (type(eps) is float and type(alpha) is float and type(gamma) is float) or (
            np.ndim(eps) == 0 and np.ndim(alpha) == 0 and np.ndim(gamma) == 0):
        e, a, g = float(eps), float(alpha), float(gamma)
        c = g / (e * 2.0)
        if _epilogue is not None or not _C_TINY <= c < _C_ASYM:
            # c = 0, underflow, asymptote (and sigma: its scalars come here only then)
            return _mu0_unchecked(np.array([e]), a, g, _epilogue=_epilogue)[0]
        return _scalar(a, c, e, None) + _ONE

    e, a, g = (x.ravel() for x in np.broadcast_arrays(
        np.asarray(eps, float), np.asarray(alpha, float), np.asarray(gamma, float)))
    shape = np.broadcast_shapes(np.shape(eps), np.shape(alpha), np.shape(gamma))
    n = e.size
    out = np.empty(n)
    chunk = min(_CHUNK, n)
    R = [np.empty(chunk, f32) for _ in range(9)]
    Q = [np.empty(chunk) for _ in range(9)]
    k = [np.array(x, f32) for x in _k32]
    ONE, THREE, FOUR, TF, THIRD, KA, KAP = k
    D2, D15, D45, D3 = (np.array(x) for x in (2.0, 1.5, 4.5, 3.0))
    add, sub, mul, div, sqrt, cast = np.add, np.subtract, np.multiply, np.divide, np.sqrt, np.copyto
    minimum, maximum = np.minimum.reduce, np.maximum.reduce
    with np.errstate(all="ignore"):
        for i in range(0, n, chunk):
            j = min(i + chunk, n)
            if j - i < chunk:
                R = [x[:j - i] for x in R]
                Q = [x[:j - i] for x in Q]
            c32, t, p3, p2, p1, R1, R2, R3, R4 = R
            c, T, q3, q2, q1, P, D, E, W = Q
            e_, a_, g_ = e[i:j], a[i:j], g[i:j]
            mul(e_, D2, c); div(g_, c, c)
            mul(a_, D15, q3); add(q3, D2, q3); mul(a_, D45, q2); mul(a_, D3, q1); sub(q1, c, q1)
            cast(c32, c, casting="unsafe"); cast(p3, q3, casting="unsafe")
            cast(p2, q2, casting="unsafe"); cast(p1, q1, casting="unsafe")
            fast = minimum(c32) >= C_LO and maximum(c32) <= C_HI
            div(p2, c32, R1); mul(R1, THIRD, R1)                     # step 1
            add(R1, ONE, R2); mul(R2, R1, R2); sqrt(R2, R2); add(R2, R1, R2)
            np.cbrt(c32, R3); add(R3, KA, R4); mul(R4, R3, R4)
            add(R3, KAP, R3); div(R3, R4, R3)
            mul(R3, R3, R3); mul(R2, R2, R2); add(R3, R2, R3); sqrt(R3, R3)
            div(ONE, R3, t)
            add(t, p3, R1); add(t, R1, R2); mul(R1, t, R1); add(R1, p2, R1)   # step 2
            add(R2, t, R3); mul(R2, t, R2); add(R2, R1, R2); mul(R1, t, R1); add(R1, p1, R1)
            mul(R3, t, R3); add(R3, R2, R3); mul(R2, t, R2); add(R2, R1, R2)
            mul(R1, t, R1); sub(R1, c32, R1)
            mul(R2, THREE, R4); mul(R4, R4, R4); mul(R3, R1, R3); mul(R3, TF, R3)
            sub(R4, R3, R4); sqrt(R4, R4); add(R4, R2, R4)
            mul(R1, FOUR, R1); div(R1, R4, R1); sub(t, R1, t)
            cast(T, t)                                                # step 3
            add(T, q3, P); add(T, P, D); mul(P, T, P); add(P, q2, P)
            add(D, T, E); mul(D, T, D); add(D, P, D); mul(P, T, P); add(P, q1, P)
            mul(E, T, E); add(E, D, E); mul(D, T, D); add(D, P, D); mul(P, T, P); sub(P, c, P)
            mul(E, P, E); mul(D, D, W); sub(W, E, W); mul(P, D, P); div(P, W, P); sub(T, P, T)
            bad = None
            if not fast:
                bad = np.flatnonzero((c32 < C_LO) | (c32 > C_HI))
                T[bad] = slow(a_[bad], c[bad], e_[bad], g_[bad])
            if _epilogue is None:
                add(T, 1.0, out[i:j])
            else:
                _epilogue(T, c, e_, a_, g_, out[i:j], (q3, q2, q1, P, D), bad, i, j)
    return out.reshape(shape)


def mu0(eps, alpha, gamma):
    """Transverse stretch of the straight state, the positive root of eq. (mu0).

    ``g(mu) = mu^4 - gamma/(2 eps) mu - (4 - 3 alpha)/2 mu (mu^2 - 1) - 1``.

    Parameters
    ----------
    eps : array_like
        Aspect ratio, > 0.
    alpha : array_like
        Modulus ratio, in [0, 1].
    gamma : array_like
        Surface-to-bulk ratio, >= 0.

    Returns
    -------
    mu0 : ndarray or float
        ``mu0 >= 1``, with equality iff ``gamma = 0`` (eq. (mu0>1)).
        Broadcast shape of the inputs.

    Examples
    --------
    >>> round(float(mu0(0.1, 0.2, 5.0)), 6)
    3.560308
    """
    if (type(eps) is float and type(alpha) is float and type(gamma) is float   # fast path
            and eps > 0.0 and 0.0 <= alpha <= 1.0):
        c = gamma / (eps * 2.0)     # NaN, inf, gamma < 0: outside the range, validated below
        if _C_TINY <= c < _C_ASYM:
            return _scalar(alpha, c, eps, None) + _ONE
    return _mu0_unchecked(*_checked(eps, alpha, gamma))


def mu0_approx(eps, alpha, gamma):
    """Cube-root approximation of eq. (approx_mu0), valid for ``mu0^3 >> 1``.

    ``mu0 ~ (4 - 3 alpha)/6 + (gamma / (2 eps))^(1/3)``.  Compare with
    :func:`mu0` to see its error (``validation/mu0_root.py`` tabulates it).
    """
    eps, alpha, gamma = _checked(eps, alpha, gamma)
    return (4.0 - 3.0 * alpha) / 6.0 + np.cbrt(gamma / (2.0 * eps))


class Stiffnesses(NamedTuple):
    """Second derivatives of w at the straight state, eq. (CC).

    ``C11 = d_11 w``, ``C13 = d_13 w / sigma``, ``C22 = d_22 w``,
    ``C33 = d_33 w``, all at ``(mu0, 0, 0)``; ``mu0`` is included.
    """

    mu0: np.ndarray
    C11: np.ndarray
    C13: np.ndarray
    C22: np.ndarray
    C33: np.ndarray


def _stiffnesses_unchecked(eps, alpha, gamma, m):
    C11 = 2.0 * (eps + (3.0 * eps + (gamma - (4.0 - 3.0 * alpha) * eps) * m) / m**4)
    C13 = 0.5 * eps * gamma
    C22 = eps**2 / 12.0 * (alpha * eps + 3.0 * gamma * m)
    C33 = eps**3 * m**2 / 6.0
    return Stiffnesses(m, C11, C13 + 0.0 * m, C22, C33)


def stiffnesses(eps, alpha, gamma):
    """Stiffnesses C11, C13, C22, C33 of eq. (CC) (and mu0), broadcasting."""
    eps, alpha, gamma = _checked(eps, alpha, gamma)
    return _stiffnesses_unchecked(eps, alpha, gamma, _mu0_unchecked(eps, alpha, gamma))


def _sigma_c_unchecked(eps, alpha, gamma, omega=_TWO_PI):
    """sigma(omega) = sqrt((omega^2 C22 + C11) C33) / C13 at the root of eq. (mu0).

    With ``t = mu0 - 1``, ``m = mu0``, ``c = gamma / (2 eps)``, eq. (CC) and the
    root relation ``c m = t (2 + t) (t^2 + b m)`` give ``C11 = 2 eps
    (3 alpha m^3 + t^2 (6 + 8 t + 3 t^2)) / m^4`` (every term positive; the
    printed form cancels for small ``gamma`` and ``alpha``), and with
    ``C33 / C13^2 = 2 eps m^2 / (3 gamma^2)``::

        sigma = sqrt(N) / (c m),
        N = alpha m^3 + t^2 (2 + 8 t/3 + t^2) + (omega eps)^2/72 (alpha + 6 c m) m^4.

    ``t`` comes from :func:`_mu0_unchecked` (its chunks, so everything stays
    in cache), the formula is evaluated in the same order for scalars
    (:func:`_scalar`) and arrays; ``gamma = 0`` gives ``inf``; for ``c >= 2^200`` a rescaled form of
    ``N / (c m)^2`` avoids overflow.  ``omega`` broadcasts with the parameters.
    """
    if type(eps) is float and type(alpha) is float and type(gamma) is float and \
            type(omega) is float:                  # scalars: no closures, no numpy
        c = gamma / (eps * 2.0)
        if _C_TINY <= c < _C_ASYM:
            return _scalar(alpha, c, eps, omega * omega / 72.0) * _ONE
    C_ASYM = 2.0 ** 200

    def asym(t, a, e, g, k):
        """sigma for c >= 2^200: N / (c m)^2 rescaled by s = c^(1/3) (c may overflow)."""
        s = np.cbrt(0.5 * g) / np.cbrt(e)
        m = t + 1.0
        i_s = 1.0 / s
        i_s2 = i_s * i_s
        r = m * i_s
        u = t * i_s2 * i_s * (t / m)
        y = (a * r * (i_s2 * i_s2) + u * u * ((8.0 / 3.0) / t + 2.0 / (t * t) + 1.0)
             + e * e * k * (a * (r * i_s2) * (r * i_s2) + 6.0 * r * r * r))
        return np.sqrt(y)

    def epilogue(t, c, e, a, g, out, work, bad, i, j):
        k = e72 if type(e72) is float else e72[i:j]
        M, CM, Y, S = work[:4]
        np.add(t, 1.0, M); np.multiply(c, M, CM)
        np.multiply(CM, 6.0, Y); np.add(Y, a, Y)
        np.multiply(Y, e, Y); np.multiply(Y, e, Y); np.multiply(Y, k, Y)
        np.multiply(Y, M, Y); np.add(Y, a, Y); np.multiply(Y, M, Y)
        np.multiply(Y, M, Y); np.multiply(Y, M, Y)
        np.add(t, 8.0 / 3.0, S); np.multiply(S, t, S); np.add(S, 2.0, S)
        np.multiply(S, t, S); np.multiply(S, t, S); np.add(Y, S, Y)
        np.sqrt(Y, Y); np.divide(Y, CM, out)
        if bad is not None:
            cb = c[bad]
            big = bad[cb >= C_ASYM]
            if big.size:
                out[big] = asym(t[big], a[big], e[big], g[big],
                                k if type(k) is float else k[big])
            out[bad[cb == 0.0]] = math.inf

    if type(omega) is float or np.ndim(omega) == 0:
        w = float(omega)
        e72 = w * w / 72.0
        if np.ndim(eps) == 0 and np.ndim(alpha) == 0 and np.ndim(gamma) == 0:
            e, a, g = float(eps), float(alpha), float(gamma)
            c = g / (e * 2.0)
            if _C_TINY <= c < _C_ASYM:
                return _scalar(a, c, e, e72) * _ONE
        return _mu0_unchecked(eps, alpha, gamma, _epilogue=epilogue)
    eps, alpha, gamma, omega = np.broadcast_arrays(
        np.asarray(eps, float), np.asarray(alpha, float), np.asarray(gamma, float),
        np.asarray(omega, float))
    e72 = (omega * omega / 72.0).ravel()
    return _mu0_unchecked(eps, alpha, gamma, _epilogue=epilogue)


def sigma_c(eps, alpha=None, gamma=None):
    """Critical apico-basal imbalance, eq. (sigmac) with omega = 2 pi.

    ``sigma_c = sqrt((4 pi^2 C22 + C11) C33) / C13`` with the stiffnesses of
    eq. (CC) at the straight state ``mu0`` (eq. (mu0)).  The positive root is
    returned (``-sigma_c`` is its mirror image, ``theta -> -theta``).

    Parameters
    ----------
    eps, alpha, gamma : array_like
        Dimensionless parameters (see :class:`galerkin_rod.Params`), broadcast
        together; or a single :class:`~galerkin_rod.Params` as ``eps`` (like
        :func:`critical_mode`).

    Returns
    -------
    sigma_c : ndarray or float
        ``inf`` where ``gamma = 0`` (no surface tension, no bifurcation).
        The paper greys the cells of Table 1 with ``sigma_c > 1/2``; in the
        units of eq. (wtot) the physical imbalance ranges over [-1, 1], so the
        bound is ``sigma_c <= 1`` (``docs/errata.md``, row 28).

    Examples
    --------
    >>> round(float(sigma_c(0.1, 0.2, 5.0)), 4)   # Table 1
    0.2707
    >>> from galerkin_rod import CANONICAL
    >>> round(float(sigma_c(CANONICAL)), 4)
    0.2707
    """
    if (type(eps) is float and type(alpha) is float and type(gamma) is float   # fast path
            and eps > 0.0 and 0.0 <= alpha <= 1.0):
        c = gamma / (eps * 2.0)     # NaN, inf, gamma < 0: outside the range, validated below
        if 2.0 ** -600 <= c < 2.0 ** 200:     # _C_TINY <= c < _C_ASYM, folded to constants
            return _scalar(alpha, c, eps, _K_2PI) * _ONE
    if isinstance(eps, Params):
        if alpha is not None or gamma is not None:
            raise TypeError("sigma_c(params) takes no alpha or gamma: they are in the Params")
        return _sigma_c_unchecked(*eps.as_tuple())
    if alpha is None or gamma is None:
        raise TypeError("sigma_c needs (eps, alpha, gamma) or one galerkin_rod.Params, "
                        f"got eps = {eps!r}, alpha = {alpha!r}, gamma = {gamma!r}")
    return _sigma_c_unchecked(*_checked(eps, alpha, gamma))


def sigma_of_omega(params, omega):
    """Imbalance at which a straight-state mode of wavenumber omega is neutral.

    From the definition of omega in section 3:
    ``sigma = sqrt((omega^2 C22 + C11) C33) / C13`` (broadcasts over omega).
    """
    eps, alpha, gamma = params.as_tuple()
    omega = np.asarray(omega, dtype=float)
    return _sigma_c_unchecked(eps, alpha, gamma, omega)


@dataclass(frozen=True)
class CriticalMode:
    """The critical mode u_c of eq. (Nuc) and the data that define it.

    Attributes
    ----------
    params : Params
    sigma_c : float
        eq. (sigmac).
    mu0 : float
        eq. (mu0).
    kappa : float
        ``-sigma_c C13 / (2 pi C33)``, eq. (K).
    C11, C13, C22, C33 : float
        eq. (CC).
    omega : float
        ``2 pi``.
    """

    params: Params
    sigma_c: float
    mu0: float
    kappa: float
    C11: float
    C13: float
    C22: float
    C33: float
    omega: float = _TWO_PI

    def xi(self, x):
        """``xi_c(x) = sin(2 pi x)`` (transverse stretch perturbation)."""
        return np.sin(_TWO_PI * np.asarray(x, dtype=float))

    def theta(self, x):
        """``theta_c(x) = kappa (1 - cos(2 pi x))`` (rotation)."""
        return self.kappa * (1.0 - np.cos(_TWO_PI * np.asarray(x, dtype=float)))

    def __call__(self, x):
        """``(xi_c(x), theta_c(x))`` stacked, shape ``(2,) + x.shape``."""
        return np.array([self.xi(x), self.theta(x)])

    @property
    def norm2(self):
        """``<u_c, u_c> = int_0^1 xi_c^2 + theta_c^2 dx = 1/2 + 3 kappa^2 / 2``."""
        return 0.5 + 1.5 * self.kappa**2


def critical_mode(params):
    """The critical imbalance and mode of section 3 for ``params``.

    Returns
    -------
    CriticalMode
        With ``sigma_c``, ``mu0``, ``kappa`` (eq. (K)), the stiffnesses and the
        mode ``xi(x)``, ``theta(x)`` as callables.

    Raises
    ------
    ValueError
        If ``params.gamma == 0``: without surface tension there is no
        bifurcation (``C13 = 0``, sigma_c is infinite).

    Warns
    -----
    NoBifurcationWarning
        If ``sigma_c >= 1``: non-negative tensions never reach it.
    """
    cm = _critical_mode(params)
    _warn_no_bifurcation(cm.sigma_c)
    return cm


def _critical_mode(params):
    """:func:`critical_mode` without the warning (for callers that say it themselves)."""
    if not isinstance(params, Params):
        raise TypeError(f"params must be a galerkin_rod.Params, got {type(params).__name__}")
    if params.gamma == 0.0:
        raise ValueError("gamma = 0.0 is outside the allowed range (0, inf) for a critical mode: "
                         "without surface tension the straight state never bifurcates "
                         "(sigma_c is infinite)")
    eps, alpha, gamma = params.as_tuple()
    S = _stiffnesses_unchecked(eps, alpha, gamma, float(_mu0_unchecked(eps, alpha, gamma)))
    sc = math.sqrt((4.0 * math.pi**2 * S.C22 + S.C11) * S.C33) / S.C13
    kappa = -sc * S.C13 / (_TWO_PI * S.C33)
    return CriticalMode(params, sc, float(S.mu0), kappa, float(S.C11), float(S.C13),
                        float(S.C22), float(S.C33))


@dataclass(frozen=True)
class CriticalValue:
    """One imbalance at which the straight state has a neutral mode.

    ``family`` is ``"2kpi"`` (eq. (omega), mode periodic on [0, 1]) or
    ``"secsol"`` (a root of eq. (secsol), mode not periodic); ``k`` counts
    within the family from 1.
    """

    sigma: float
    omega: float
    family: str
    k: int


def _secsol_root(r, k):
    """k-th positive root z of tan z = z r / (4 z^2 + r), z in (k pi, k pi + pi/2)."""
    # multiply through by cos z (> 0 on the bracket) to avoid the poles of tan
    h = lambda z: math.sin(z) * (4.0 * z * z + r) - z * r * math.cos(z)
    from scipy.optimize import brentq       # only here: import galerkin_rod stays light

    lo, hi = k * math.pi, k * math.pi + 0.5 * math.pi
    return brentq(h, lo, hi, xtol=1e-15, rtol=4 * np.finfo(float).eps, maxiter=200)


def critical_values(params, n=4):
    """The ``n`` smallest positive imbalances at which the straight state is neutral.

    Two families solve the characteristic equation of system (ai),
    ``2 sigma^2 C13^2 (1 - cos omega) = C11 C33 omega sin omega``:
    ``omega = 2 k pi`` (eq. (omega)) and the roots ``omega_k`` of eq. (secsol),
    one in each interval ``(2 k pi, 2 k pi + pi)``.  Each omega gives
    ``sigma = sqrt((omega^2 C22 + C11) C33) / C13`` (eq. (sigmac)).

    Parameters
    ----------
    params : Params
    n : int
        How many, ``>= 1`` (an integer; ``2.5`` and ``True`` are refused).

    Returns
    -------
    list of CriticalValue
        Sorted by ``sigma``; the first is ``sigma_c``.
    """
    n = check_int("n", n, lo=1)
    cm = critical_mode(params)
    r = cm.C11 / cm.C22
    vals = []
    for k in range(1, n + 1):
        vals.append(CriticalValue(0.0, _TWO_PI * k, "2kpi", k))
        vals.append(CriticalValue(0.0, 2.0 * _secsol_root(r, k), "secsol", k))
    out = []
    for v in vals:
        s = float(sigma_of_omega(params, v.omega))
        out.append(CriticalValue(s, v.omega, v.family, v.k))
    out.sort(key=lambda v: v.sigma)
    return out[:n]


# ---------------------------------------------------------------------------
# Section 5: the Kras softening estimate
# ---------------------------------------------------------------------------

#: pMLC2 intensities of eq. (pmlc2) (healthy h / transformed t, apical a / basal b)
#: and the thickness ratio chi of [Messal, Fig. 2l], as used in section 5.
MESSAL_PMLC2 = {"a_h": 5.34, "b_h": 1.80, "a_t": 2.96, "b_t": 2.96, "chi": 1.3}


@dataclass(frozen=True)
class KrasEstimate:
    """Softening ratio (alpha1 + alpha2)^h / (alpha1 + alpha2)^t of section 5.

    Attributes
    ----------
    ratio_paper_formula : float
        ``chi^3 (sigma_a^h + sigma_b^h) / (sigma_a^t + sigma_b^t)`` evaluated
        (the paper's approximation ``chi^3 = gamma^t / gamma^h``).
    ratio_printed : float
        The number printed in the paper (2.62), for comparison only.
    ratio_exact : float or None
        Same ratio with ``gamma^t / gamma^h`` from the quartic (mu0) itself:
        ``mu0^t = chi mu0^h`` and ``gamma^t`` solved exactly from g = 0
        (g is linear in gamma).  ``None`` unless healthy parameters are given.
    gamma_ratio_exact : float or None
        ``gamma^t / gamma^h`` from the quartic.
    sigma_h, sigma_t : float
        Imbalances of the two tissues in the library's (eq. (wtot)) units,
        ``(a - b)/(a + b)``: compare them with sigma_c directly.
    sigma_h_const_eq, sigma_t_const_eq : float
        The same as eq. (const) prints them (half; paper: 0.25 and 0).
    """

    chi: float
    tension_ratio: float
    ratio_paper_formula: float
    ratio_printed: float
    sigma_h: float
    sigma_t: float
    sigma_h_const_eq: float
    sigma_t_const_eq: float
    ratio_exact: float | None = None
    gamma_ratio_exact: float | None = None
    healthy: Params | None = None
    mu0_h: float | None = None
    mu0_t: float | None = None


def gamma_for_mu0(eps, alpha, m):
    """Invert eq. (mu0): the gamma for which ``mu0 = m`` (``m >= 1``).

    ``gamma = 2 eps (m^4 - 1 - (4 - 3 alpha)/2 m (m^2 - 1)) / m``; returns a
    negative number when no admissible gamma gives that ``m``.
    """
    A = 2.0 - 1.5 * alpha
    return 2.0 * eps * (m**4 - 1.0 - A * m * (m * m - 1.0)) / m


def kras_softening(healthy=None, chi=None, tensions=None):
    """Section 5: how much softer transformed cells are than healthy ones.

    Parameters
    ----------
    healthy : Params, optional
        Healthy-tissue (eps, alpha, gamma); needed for the exact version.
        The transformed tissue has the same eps and alpha.
    chi : float, optional
        Thickness ratio mu^t / mu^h (default 1.3, [Messal Fig. 2l]).
    tensions : dict, optional
        pMLC2 tensions with keys a_h, b_h, a_t, b_t (default eq. (pmlc2)).

    Returns
    -------
    KrasEstimate
    """
    data = dict(MESSAL_PMLC2)
    if tensions:
        data.update(tensions)
    chi = check_scalar("chi", data["chi"] if chi is None else chi, lo=0.0, lo_open=True)
    for key in ("a_h", "b_h", "a_t", "b_t"):
        check_scalar(f"tensions[{key!r}]", data[key], lo=0.0)
    sum_h = data["a_h"] + data["b_h"]
    sum_t = data["a_t"] + data["b_t"]
    if sum_h <= 0 or sum_t <= 0:
        raise ValueError("the apical plus basal tension must be > 0 for both tissues")
    tension_ratio = sum_h / sum_t
    est = dict(
        chi=chi,
        tension_ratio=tension_ratio,
        ratio_paper_formula=chi**3 * tension_ratio,
        ratio_printed=2.62,
        sigma_h=(data["a_h"] - data["b_h"]) / sum_h,
        sigma_t=(data["a_t"] - data["b_t"]) / sum_t,
    )
    est.update(sigma_h_const_eq=float(sigma_const_eq(est["sigma_h"])),
               sigma_t_const_eq=float(sigma_const_eq(est["sigma_t"])))
    if healthy is not None:
        if not isinstance(healthy, Params):
            raise TypeError("healthy must be a galerkin_rod.Params")
        if healthy.gamma <= 0:
            raise ValueError(f"healthy.gamma = {healthy.gamma!r} is outside the allowed range (0, inf)")
        m_h = float(mu0(*healthy.as_tuple()))
        m_t = chi * m_h
        g_t = gamma_for_mu0(healthy.eps, healthy.alpha, m_t)
        if g_t < 0:
            raise ValueError(f"chi = {chi!r} asks for mu0 = {m_t!r}, which no gamma >= 0 gives")
        est.update(
            healthy=healthy,
            mu0_h=m_h,
            mu0_t=m_t,
            gamma_ratio_exact=g_t / healthy.gamma,
            ratio_exact=g_t / healthy.gamma * tension_ratio,
        )
    return KrasEstimate(**est)
