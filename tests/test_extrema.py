"""galerkin_rod.extrema: the bracketed root against scipy's brentq, the local minimum against closed forms."""
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.optimize import brentq

from galerkin_rod.extrema import bracketed_root, local_minimum


@given(root=st.floats(-3.0, 3.0), k=st.floats(0.05, 20.0), c=st.floats(-2.0, 2.0),
       left=st.floats(0.01, 5.0), right=st.floats(0.01, 5.0))
def test_bracketed_root_matches_brentq(root, k, c, left, right):
    """Monotone and non-monotone smooth functions with one root in the bracket."""
    f = lambda x: math.tanh(k * (x - root)) + c * (x - root) ** 3
    a, b = root - left, root + right
    if f(a) * f(b) > 0:
        return
    x = bracketed_root(f, a, b)
    assert abs(x - brentq(f, a, b, xtol=1e-15, rtol=1e-15)) <= 1e-12 * max(1.0, abs(root))
    assert abs(f(x)) <= 1e-12 * max(1.0, k)


def test_bracketed_root_edge_cases():
    assert bracketed_root(lambda x: x - 1.0, 1.0, 2.0) == 1.0          # a root at an end
    assert bracketed_root(lambda x: x ** 3, -1.0, 2.0) == pytest.approx(0.0, abs=1e-12)
    # a flat function that only bisection moves (regula falsi alone stalls on it)
    x = bracketed_root(lambda x: math.copysign(1.0, x - 0.3) * (x - 0.3) ** 8, 0.0, 1.0)
    assert abs(x - 0.3) < 1e-2
    with pytest.raises(ValueError, match="do not bracket"):
        bracketed_root(lambda x: x * x + 1.0, -1.0, 1.0)
    with pytest.raises(ValueError, match="do not bracket"):
        bracketed_root(lambda x: math.nan, -1.0, 1.0)


def test_local_minimum_of_a_parabola_off_grid():
    for c in (0.0012, -0.0031):
        f = lambda x, c=c: 2.0 + 5.0 * (x - c) ** 2
        assert local_minimum(f, 0.0, 0.01, float(f(0.0))) == pytest.approx(2.0, abs=1e-14)
    # vectorised: the function is called on arrays
    got = local_minimum(lambda x: np.cos(x - 0.4), 3.3, 0.5, float(np.cos(2.9)))
    assert got == pytest.approx(-1.0, abs=1e-13)
    # a minimum outside the bracket: the value at the edge, never below the function's range
    f = lambda x: np.cos(x - 0.4)
    got = local_minimum(f, 3.0, 0.5, float(f(3.0)))
    assert got == pytest.approx(float(f(3.5)), abs=1e-12) and got >= -1.0


def test_bracketed_root_that_cannot_converge_says_so():
    with pytest.raises(ValueError, match="no root to tolerance"):
        bracketed_root(lambda x: x ** 3 - 0.3, 0.0, 1.0, maxiter=2)


def test_first_integral_root_refuses_tiny_values_of_one_sign():
    """Values whose product underflows to 0 but which have one sign bracket nothing."""
    from galerkin_rod.first_integrals import FirstIntegralError, _root
    with pytest.raises(FirstIntegralError, match="do not bracket"):
        _root(lambda x: 1e-200 * (1.0 + x * x), -1.0, 1.0)
