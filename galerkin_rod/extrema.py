"""Extrema and roots of smooth scalar functions: the refinement of a sampled minimum (the
margins of an orbit or a modal state) and a bracketed root (the turning points of the orbits).

One text for the refinement of a grid minimum, used by the first-integral orbits
(:meth:`galerkin_rod.first_integrals.FirstIntegralRod._orbit_min`) and the Galerkin fields
(:meth:`galerkin_rod.galerkin.GalerkinDiscretization._orbit_min`).
"""
from __future__ import annotations

import math

import numpy as np

__all__ = ["local_minimum", "bracketed_root"]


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
    # the vertex only where it lies between the outer samples (a minimum at the bracket's
    # edge is not extrapolated past it)
    if curv > 0 and abs(y0 - y2) <= 2.0 * curv:
        vertex = y1 - (y2 - y0) ** 2 / (8.0 * curv)
        if math.isfinite(vertex):
            best = min(best, vertex)
    return best


def bracketed_root(f, a, b, xtol=1e-15, rtol=1e-15, maxiter=400):
    """Root of a continuous ``f`` in ``[a, b]`` with ``f(a) f(b) <= 0``.

    The Illinois variant of regula falsi (the value at a retained end is
    halved, which makes it converge superlinearly, order ~1.44), with a
    bisection step whenever the bracket has not halved in three steps (so at
    least one halving every four steps).  Stops when the bracket is below ``2 (xtol + rtol |x|)`` or
    ``f`` is exactly 0.  Used instead of ``scipy.optimize.brentq`` on the hot
    path of the first integrals: importing ``scipy.optimize`` costs a fresh
    process about 90 ms, a tenth of a one-off ``branch()`` (issue 12, fixed
    costs); ``tests/test_extrema.py`` checks it against ``brentq``.

    Raises
    ------
    ValueError
        If ``f(a)`` and ``f(b)`` have the same sign or are not finite, or the
        bracket is not below the tolerance after ``maxiter`` steps.
    """
    fa, fb = float(f(a)), float(f(b))
    if fa == 0.0:
        return float(a)
    if fb == 0.0:
        return float(b)
    # signs compared, not products: a product of two tiny values underflows to zero
    if not (math.isfinite(fa) and math.isfinite(fb)) or (fa > 0) == (fb > 0):
        raise ValueError(f"f(a) = {fa!r} and f(b) = {fb!r} do not bracket a root in [{a!r}, {b!r}]")
    a, b = float(a), float(b)
    width, slow = abs(b - a), 0
    for _ in range(maxiter):
        if slow >= 3:
            c, slow = 0.5 * (a + b), 0
        else:
            c = (a * fb - b * fa) / (fb - fa)
            if not min(a, b) < c < max(a, b):
                c = 0.5 * (a + b)
        fc = float(f(c))
        if fc == 0.0:
            return c
        if (fc < 0) != (fb < 0):         # the root lies between b and c: b becomes the far end
            a, fa = b, fb
        else:                            # the far end is kept: Illinois halves its value
            fa *= 0.5
        b, fb = c, fc
        new = abs(b - a)
        slow = slow + 1 if new > 0.5 * width else 0
        width = min(width, new)
        if new <= 2.0 * (xtol + rtol * abs(b)):
            return b
    raise ValueError(f"no root to tolerance in [{a!r}, {b!r}] after {maxiter} steps")
