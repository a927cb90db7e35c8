"""Closed forms of sections 2.6, 3 and 5: straight state, stiffnesses, sigma_c.

Everything here broadcasts like a numpy ufunc over ``eps``, ``alpha`` and
``gamma`` (arrays of any shapes that broadcast together).  Scalars in give
Python-float-like numpy scalars out.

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

from .params import Params, check_array, check_scalar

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
]

_TWO_PI = 2.0 * math.pi


def _checked(eps, alpha, gamma):
    """Validate (eps, alpha, gamma) and return float arrays/scalars."""
    if np.ndim(eps) == 0 and np.ndim(alpha) == 0 and np.ndim(gamma) == 0:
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


#: rational fit ``s (s + KA) / (s + KAP)``, ``s = c^(1/3)``, of the alpha = 0 root (guess of
#: :func:`_root_t`)
_KA, _KAP = 1.78030269, 2.33189008
#: from here on ``gamma / (2 eps)`` takes the asymptote (its powers would overflow)
_C_ASYM = 2.0 ** 200
#: below this ``c`` the scalar path hands over to the array path (underflow: Python floats
#: would raise where numpy gives inf or nan)
_C_TINY = 2.0 ** -600
#: array elements per chunk of the array path (the temporaries stay in cache)
_CHUNK = 8192
_INF = math.inf
#: ``omega^2 / 72`` at omega = 2 pi (sigma_c)
_K_2PI = _TWO_PI ** 2 / 72.0


def _horner(t, q3, q2, q1, c):
    """``(h, h', h''/2)`` of ``h(t) = (((t + q3) t + q2) t + q1) t - c`` by Horner."""
    P = t + q3; D = t + P; P *= t; P += q2
    E = D + t; D *= t; D += P; P *= t; P += q1
    E *= t; E += D; D *= t; D += P; P *= t; P -= c
    return P, D, E


def _root_t(a, c, sqrt, cbrt):
    """``t = mu0 - 1``, the positive root of eq. (mu0), for ``0 < c = gamma/(2 eps) < 2^200``.

    With ``b = 3 alpha / 2`` and ``t = mu - 1`` eq. (mu0) reads ``h(t) = t (2 + t)
    (t^2 + b t + b) - c (1 + t) = t^4 + (b + 2) t^3 + 3 b t^2 + (2 b - c) t - c``;
    every term of ``t (2 + t) (t^2 + b t + b)`` is positive, so the root is well
    conditioned in ``t`` (in ``mu`` it is not: alpha = 0 and small c give a near
    triple root at mu = 1).

    1. Guess ``t0 = (t_lin^-2 + t_cub^-2)^(-1/2)``: the root of the linear regime
       ``b t (2 + t) = c`` blended with the rational fit ``s (s + KA)/(s + KAP)``,
       ``s = c^(1/3)``, of the ``b = 0`` root; relative error <= 3.9 %.
    2. One Laguerre step (n = 4): relative error <= 2.5e-6.
    3. One Halley step: error ~ 1 ulp (``tests/test_mu0_sigma_c.py``: <= 4 ulps
       against long-double and mpmath roots).

    One text for Python floats (``math.sqrt``) and numpy chunks (``np.sqrt``):
    the same IEEE operations in the same order, so a scalar and an array
    element give the same bits (``cbrt`` is ``np.cbrt`` in both).
    """
    q3 = a * 1.5; q3 += 2.0
    q2 = a * 4.5
    q1 = a * 3.0; q1 -= c
    beta = q2 / c; beta *= 1.0 / 3.0                               # 1. guess
    iL = beta + 1.0; iL *= beta; iL = sqrt(iL); iL += beta
    s = cbrt(c)
    iK = s + _KA; iK *= s; iK = (s + _KAP) / iK
    iK *= iK; iL *= iL; iK += iL
    t = 1.0 / sqrt(iK)
    P, D, E = _horner(t, q3, q2, q1, c)                            # 2. Laguerre
    W = D * 3.0; W *= W; E *= P; E *= 24.0; W -= E; W = sqrt(W); W += D
    P *= 4.0; P /= W; t -= P
    P, D, E = _horner(t, q3, q2, q1, c)                            # 3. Halley
    E *= P; W = D * D; W -= E; P *= D; P /= W; t -= P
    return t


def _sigma_of_t(t, c, e, a, k, sqrt):
    """sigma(omega) of eq. (sigmac) from ``t = mu0 - 1`` (``k = omega^2 / 72``; floats or arrays).

    With ``m = mu0``, eq. (CC) and the root relation ``c m = t (2 + t) (t^2 + b m)``
    give ``C11 = 2 eps (3 alpha m^3 + t^2 (6 + 8 t + 3 t^2)) / m^4`` (every term
    positive; the printed form cancels for small gamma and alpha), and with
    ``C33 / C13^2 = 2 eps m^2 / (3 gamma^2)``::

        sigma = sqrt(N) / (c m),
        N = alpha m^3 + t^2 (2 + 8 t/3 + t^2) + (omega eps)^2/72 (alpha + 6 c m) m^4.
    """
    m = t + 1.0; cm = c * m
    y = cm * 6.0; y += a; y *= e; y *= e; y *= k; y *= m; y += a; y *= m; y *= m; y *= m
    z = t + 8.0 / 3.0; z *= t; z += 2.0; z *= t; z *= t; y += z
    y = sqrt(y); y /= cm
    return y


def _cbrt(x):
    return float(np.cbrt(x))


def _t_asym(a, e, g):
    """``t`` for ``c >= 2^200``: ``mu0 = s + (2 - b)/3``, ``s = c^(1/3)`` (relative error < s^-2)."""
    return np.cbrt(0.5 * g) / np.cbrt(e) - (1.0 + a * 1.5) / 3.0


def _sigma_asym(t, a, e, g, k):
    """sigma for ``c >= 2^200``: ``N / (c m)^2`` rescaled by ``s = c^(1/3)`` (c may overflow)."""
    s = np.cbrt(0.5 * g) / np.cbrt(e)
    m = t + 1.0
    i_s = 1.0 / s
    i_s2 = i_s * i_s
    r = m * i_s
    u = t * i_s2 * i_s * (t / m)
    y = (a * r * (i_s2 * i_s2) + u * u * ((8.0 / 3.0) / t + 2.0 / (t * t) + 1.0)
         + e * e * k * (a * (r * i_s2) * (r * i_s2) + 6.0 * r * r * r))
    return np.sqrt(y)


def _closed_form(eps, alpha, gamma, k=None):
    """mu0 (``k is None``) or sigma(omega) with ``k = omega^2/72``, for validated inputs.

    Scalars with ``2^-600 <= c < 2^200`` run :func:`_root_t` and
    :func:`_sigma_of_t` on Python floats; everything else runs the same
    functions on numpy arrays, chunk by chunk (``c = 0``: ``mu0 = 1``,
    ``sigma = inf``; ``c >= 2^200``: the asymptote).
    """
    if np.ndim(eps) == 0 and np.ndim(alpha) == 0 and np.ndim(gamma) == 0 and np.ndim(k) == 0:
        e, a, g = float(eps), float(alpha), float(gamma)
        c = g / (e * 2.0)
        if _C_TINY <= c < _C_ASYM:
            t = _root_t(a, c, math.sqrt, _cbrt)
            return np.float64(t + 1.0 if k is None else _sigma_of_t(t, c, e, a, float(k),
                                                                    math.sqrt))
        return _closed_form(np.array([e]), a, g, k)[0]
    arrays = [np.asarray(x, float) for x in (eps, alpha, gamma, 0.0 if k is None else k)]
    shape = np.broadcast_shapes(*(x.shape for x in arrays))
    e, a, g, kk = (np.broadcast_to(x, shape).ravel() for x in arrays)
    out = np.empty(e.size)
    with np.errstate(all="ignore"):              # c = 0 and c >= 2^200 are replaced below
        for i in range(0, e.size, _CHUNK):
            j = min(i + _CHUNK, e.size)
            e_, a_, g_ = e[i:j], a[i:j], g[i:j]
            c = e_ * 2.0; c = g_ / c
            t = _root_t(a_, c, np.sqrt, np.cbrt)
            if k is None:
                t += 1.0
                out[i:j] = t
            else:
                out[i:j] = _sigma_of_t(t, c, e_, a_, kk[i:j], np.sqrt)
        c = g / (e * 2.0)
        big = np.flatnonzero(c >= _C_ASYM)
        if big.size:
            t = _t_asym(a[big], e[big], g[big])
            out[big] = t + 1.0 if k is None else _sigma_asym(t, a[big], e[big], g[big], kk[big])
        out[c == 0.0] = 1.0 if k is None else _INF
        tiny = np.flatnonzero(~np.isfinite(out) & (c > 0.0) & (c < _C_TINY))
        if tiny.size:       # alpha ~ 0, c < 2^-600: h'(t)^2 underflows; t^3 = c/2 to O(t)
            t = np.cbrt(0.5 * c[tiny])
            out[tiny] = t + 1.0 if k is None else _sigma_of_t(t, c[tiny], e[tiny], a[tiny],
                                                             kk[tiny], np.sqrt)
    return out.reshape(shape)


def _mu0_unchecked(eps, alpha, gamma):
    """Positive root of eq. (mu0) for validated inputs (:func:`_closed_form`)."""
    return _closed_form(eps, alpha, gamma)


def _sigma_c_unchecked(eps, alpha, gamma, omega=_TWO_PI):
    """sigma(omega) of eq. (sigmac) for validated inputs; ``gamma = 0`` gives ``inf``."""
    if np.ndim(omega) == 0:
        return _closed_form(eps, alpha, gamma, float(omega) ** 2 / 72.0)
    omega = np.asarray(omega, float)
    return _closed_form(eps, alpha, gamma, omega * omega / 72.0)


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
    if (type(eps) is float and type(alpha) is float and type(gamma) is float  # fast path
            and 0.0 < eps < _INF and 0.0 <= alpha <= 1.0 and 0.0 <= gamma < _INF):
        c = gamma / (eps * 2.0)
        if _C_TINY <= c < _C_ASYM:
            return np.float64(_root_t(alpha, c, math.sqrt, _cbrt) + 1.0)
    return _mu0_unchecked(*_checked(eps, alpha, gamma))


def mu0_approx(eps, alpha, gamma):
    """Cube-root approximation of eq. (approx_mu0), valid for ``mu0^3 >> 1``.

    ``mu0 ~ (4 - 3 alpha)/6 + (gamma / (2 eps))^(1/3)``.  Compare with
    :func:`mu0` to see its error (``validation/mu0_approx.py``).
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


def sigma_c(eps, alpha, gamma):
    """Critical apico-basal imbalance, eq. (sigmac) with omega = 2 pi.

    ``sigma_c = sqrt((4 pi^2 C22 + C11) C33) / C13`` with the stiffnesses of
    eq. (CC) at the straight state ``mu0`` (eq. (mu0)).  The positive root is
    returned (``-sigma_c`` is its mirror image, ``theta -> -theta``).

    Parameters
    ----------
    eps, alpha, gamma : array_like
        Dimensionless parameters (see :class:`galerkin_rod.Params`), broadcast
        together.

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
    """
    if (type(eps) is float and type(alpha) is float and type(gamma) is float  # fast path
            and 0.0 < eps < _INF and 0.0 <= alpha <= 1.0 and 0.0 <= gamma < _INF):
        c = gamma / (eps * 2.0)
        if _C_TINY <= c < _C_ASYM:
            return np.float64(_sigma_of_t(_root_t(alpha, c, math.sqrt, _cbrt), c, eps, alpha,
                                          _K_2PI, math.sqrt))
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
        bifurcation (``C13 = 0``).
    """
    if not isinstance(params, Params):
        raise TypeError(f"params must be a galerkin_rod.Params, got {type(params).__name__}")
    if params.gamma == 0.0:
        raise ValueError("gamma = 0.0 is outside the allowed range (0, inf) for a critical mode: "
                         "without surface tension the straight state never bifurcates")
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

    Returns
    -------
    list of CriticalValue
        Sorted by ``sigma``; the first is ``sigma_c``.
    """
    n = int(check_scalar("n", n, lo=1))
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
        Imbalances of eq. (const) for the two tissues (paper: 0.25 and 0).
    """

    chi: float
    tension_ratio: float
    ratio_paper_formula: float
    ratio_printed: float
    sigma_h: float
    sigma_t: float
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
        sigma_h=0.5 * (data["a_h"] - data["b_h"]) / sum_h,
        sigma_t=0.5 * (data["a_t"] - data["b_t"]) / sum_t,
    )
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
