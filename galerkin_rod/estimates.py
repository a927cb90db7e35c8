"""A posteriori error estimates between nested bases (the measuring stick of every sigma_error).

The answer of a basis is bounded by its difference to the next larger basis,
times the larger tail factor of an exponential and an algebraic convergence
model fitted to the last two differences (:func:`estimate_error`), plus the
rounding floor :func:`sigma_floor`.  A leaf (numpy only): the series'
coefficient errors (:mod:`galerkin_rod.series`) and the tolerance-driven
resolution (:mod:`galerkin_rod.resolution`, which re-exports these names) use
it.
"""
from __future__ import annotations

import math

import numpy as np

__all__ = ["estimate_error", "sigma_floor", "FIXED_SAFETY", "RHO_MAX"]

#: Ratio of successive differences at or above which a sequence is not converging.
RHO_MAX = 0.8
#: Factor on ``|sigma_N - sigma_2N|`` for a fixed basis (covers the algebraic regime at the
#: branch end, where the 2N answer still carries a third of the N error).
FIXED_SAFETY = 1.5


def sigma_floor(sigma, scale=1.0):
    """Rounding level of sigma on the branch: ``1e-12 + 256 eps |sigma| + 1e-14 scale``.

    Newton converges the gradient to ``1e-10 scale`` (``scale`` the problem's
    :attr:`~galerkin_rod.rods.GalerkinRod.residual_scale`); sigma follows
    to about 1e-13 in the canonical case (scale 1), and to 3e-11 at scale 9e3
    (eps = 0.375, gamma = 1000), where answers of different bases scatter by
    that much once resolved.
    """
    return 1e-12 + 256.0 * np.finfo(float).eps * abs(float(sigma)) + 1e-14 * float(scale)


def _algebraic_order(n0, n1, n2, ratio):
    """``p`` with ``(n0^-p - n1^-p) / (n1^-p - n2^-p) = ratio`` (bisection; inf if none)."""
    f = lambda q: (n0 ** -q - n1 ** -q) / (n1 ** -q - n2 ** -q) - ratio
    lo, hi = 1e-3, 60.0
    if f(lo) > 0 or f(hi) < 0:
        return math.inf if f(hi) < 0 else lo
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if f(mid) < 0 else (lo, mid)
    return 0.5 * (lo + hi)


def estimate_error(ns, sigmas, scale=1.0):
    """A posteriori bound of ``|sigmas[-2] - sigma_continuum|`` from answers at sizes ``ns``.

    The answer of the next-to-last basis is the one bounded: the last basis is
    the refinement that measures it.  With ``d2 = s_k - s_{k-1}`` the bound is
    ``F |d2| + floor``, the tail factor ``F`` being the largest of
    :data:`FIXED_SAFETY` and the tails of two convergence models fitted to the
    last two differences (``d1 = s_{k-1} - s_{k-2}``, from three sizes):

    * exponential, ``e(N) ~ exp(-c N)``: ``F = 1 / (1 - exp(-c (N_k - N_{k-1})))``;
    * algebraic, ``e(N) ~ N^-p`` (the end of the branch): ``F = 1 / (1 - (N_{k-1} /
      N_k)^p)``.

    Fast exponential convergence gives ``F`` near 1 (``|d2|`` is nearly the
    error itself); the algebraic model covers the slow convergence near the
    singular end.  If the differences do not shrink (``|d2| >= RHO_MAX |d1|``),
    ``inf``: not resolved.  ``scale`` enters the rounding floor (:func:`sigma_floor`).
    """
    s = [float(v) for v in sigmas]
    ns = [float(n) for n in ns]
    if len(s) < 2:
        return math.inf
    floor = sigma_floor(s[-2], scale)
    d2 = abs(s[-1] - s[-2])
    factor = FIXED_SAFETY
    if len(s) >= 3 and d2 > floor:
        d1 = abs(s[-2] - s[-3])
        if not d2 < RHO_MAX * d1:
            return math.inf
        n0, n1, n2 = ns[-3:]
        c = math.log(d1 / d2) / (n1 - n0)
        p = _algebraic_order(n0, n1, n2, d1 / d2)
        factor = max(factor, 1.0 / -math.expm1(-c * (n2 - n1)),
                     1.0 / -math.expm1(-p * math.log(n2 / n1)))
    return factor * d2 + floor
