"""Extrema of smooth functions sampled on a grid (the margins of an orbit or a modal state).

One text for the refinement of a grid minimum, used by the first-integral orbits
(:meth:`galerkin_rod.first_integrals.FirstIntegralRod._orbit_min`) and the Galerkin fields
(:meth:`galerkin_rod.galerkin.GalerkinRod._orbit_min`).
"""
from __future__ import annotations

import math

import numpy as np

__all__ = ["local_minimum"]


def local_minimum(f, x0, h, f0, passes=3, points=17):
    """Minimum of a smooth ``f`` (vectorised over x) in ``[x0 - h, x0 + h]``, ``f(x0) = f0``.

    Each pass samples the bracket at ``points`` abscissae and keeps the two
    cells around the best one (the bracket shrinks 8-fold); the last three
    samples around the best give a parabola whose vertex is the answer.
    Three passes leave a spacing of ``h / 4096``; the vertex's error is then
    of the order of the third derivative times ``(h / 4096)^3``, at rounding
    for the orbit's margins.  Replaces a scalar Brent search (25-30
    single-point evaluations) by three vectorised ones.
    """
    lo, hi, best = x0 - h, x0 + h, f0
    for _ in range(passes):
        x = np.linspace(lo, hi, points)
        y = np.asarray(f(x), dtype=float)
        k = int(np.argmin(y))
        best = min(best, float(y[k]))
        k = min(max(k, 1), points - 2)
        lo, hi = x[k - 1], x[k + 1]
    y0, y1, y2 = y[k - 1], y[k], y[k + 1]
    curv = y0 - 2.0 * y1 + y2
    if curv > 0:
        vertex = y1 - (y2 - y0) ** 2 / (8.0 * curv)
        if math.isfinite(vertex):
            best = min(best, vertex)
    return best
