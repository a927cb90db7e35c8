"""Params and eq. (const): values, immutability, every ValueError path."""
import math

import numpy as np

import pytest
from hypothesis import assume, given, strategies as st

from galerkin_rod import CANONICAL, Params, sigma_const_eq
from galerkin_rod.params import check_flag, check_int


def test_canonical():
    assert CANONICAL.as_tuple() == (0.1, 0.2, 5.0)


def test_frozen():
    with pytest.raises(Exception):
        CANONICAL.eps = 0.2


@pytest.mark.parametrize(
    "args, name, shown",
    [
        ((0.0, 0.2, 5.0), "eps", "(0, 1]"),
        ((-0.1, 0.2, 5.0), "eps", "(0, 1]"),
        ((1.5, 0.2, 5.0), "eps", "(0, 1]"),
        ((math.nan, 0.2, 5.0), "eps", "finite"),
        ((math.inf, 0.2, 5.0), "eps", "finite"),
        ((0.1, -0.01, 5.0), "alpha", "[0, 1]"),
        ((0.1, 1.01, 5.0), "alpha", "[0, 1]"),
        ((0.1, math.nan, 5.0), "alpha", "finite"),
        ((0.1, 0.2, -1e-9), "gamma", "[0, inf)"),
        ((0.1, 0.2, math.inf), "gamma", "finite"),
        ((0.1, 0.2, "five"), "gamma", "not a real number"),
    ],
)
def test_invalid_params(args, name, shown):
    with pytest.raises(ValueError) as exc:
        Params(*args)
    msg = str(exc.value)
    assert msg.startswith(f"{name} = ")
    assert shown in msg


def test_from_dimensional_matches_const():
    h, ell, a1, a2, sa, sb = 10.0, 100.0, 1.0, 4.0, 30.0, 10.0
    p, sigma = Params.from_dimensional(h, ell, a1, a2, sa, sb)
    assert p.eps == h / ell
    assert p.alpha == a1 / (a1 + a2)
    assert p.gamma == (sa + sb) / (ell * (a1 + a2))
    assert sigma == (sa - sb) / (sa + sb) == 0.5          # the sigma of eq. (wtot) and sigma_c
    assert sigma_const_eq(sigma) == 0.5 * (sa - sb) / (sa + sb)   # eq. (const) as printed


@given(
    st.floats(1e-3, 1e3), st.floats(1e-3, 1e3), st.floats(0, 1e3), st.floats(1e-3, 1e3),
    st.floats(0, 1e3), st.floats(1e-3, 1e3),
)
def test_from_dimensional_ranges(h, ell, a1, a2, sa, sb):
    assume(h <= ell)                                     # a thin strip: eps = h / ell <= 1
    p, sigma = Params.from_dimensional(h, ell, a1, a2, sa, sb)
    assert p.eps > 0 and 0 <= p.alpha <= 1 and p.gamma >= 0
    assert -1.0 <= sigma <= 1.0
    assert sigma == pytest.approx((sa - sb) / (sa + sb), rel=1e-15)


@pytest.mark.parametrize(
    "kwargs, name",
    [
        (dict(h=0.0), "h"), (dict(h=-1.0), "h"), (dict(ell=0.0), "ell"), (dict(h=200.0), "eps"),
        (dict(alpha1=-1.0), "alpha1"), (dict(alpha2=-1.0), "alpha2"),
        (dict(sigma_a=-1.0), "sigma_a"), (dict(sigma_b=-0.5), "sigma_b"),
        (dict(sigma_a=math.nan), "sigma_a"), (dict(h=math.inf), "h"),
        (dict(alpha1=0.0, alpha2=0.0), "alpha1 + alpha2"),
        (dict(sigma_a=0.0, sigma_b=0.0), "sigma_a + sigma_b"),
    ],
)
def test_from_dimensional_invalid(kwargs, name):
    base = dict(h=10.0, ell=100.0, alpha1=1.0, alpha2=4.0, sigma_a=30.0, sigma_b=10.0)
    base.update(kwargs)
    with pytest.raises(ValueError) as exc:
        Params.from_dimensional(**base)
    assert str(exc.value).startswith(f"{name} = ")
    assert "allowed range" in str(exc.value)


@pytest.mark.parametrize("args, name", [((True, 0.2, 5.0), "eps"), ((0.1, False, 5.0), "alpha"),
                                        ((0.1, 0.2, True), "gamma")])
def test_bools_are_not_parameters(args, name):
    with pytest.raises(TypeError, match=f"{name} = (True|False) is a bool"):
        Params(*args)
    with pytest.raises(TypeError, match="sigma_a = True"):
        Params.from_dimensional(10, 100, 1, 4, True, 1)


def test_check_int_and_check_flag():
    assert check_int("n", 4) == 4 and check_int("n", 4.0) == 4 and check_int("n", np.int32(4)) == 4
    for bad, kind, text in ((2.5, ValueError, "n = 2.5 is not an integer"),
                            (True, TypeError, "n = True is a bool"),
                            (0, ValueError, "n = 0 is outside the allowed range [1, inf)"),
                            ("x", ValueError, "not a real number")):
        with pytest.raises(kind) as exc:
            check_int("n", bad, lo=1)
        assert text in str(exc.value)
    assert check_flag("f", True) is True and check_flag("f", np.bool_(False)) is False
    for bad in ("no", 0, 1, None):
        with pytest.raises(TypeError, match="f = .* must be True or False"):
            check_flag("f", bad)


@given(st.floats(0.0, 1e3), st.floats(1e-3, 1e3))
def test_sigma_const_eq_is_half(sa, sb):
    """eq. (const) printed value = (sa - sb)/(2 (sa + sb)) = half the library's sigma."""
    _, sigma = Params.from_dimensional(10.0, 100.0, 1.0, 4.0, sa, sb)
    assert float(sigma_const_eq(sigma)) == pytest.approx((sa - sb) / (2 * (sa + sb)), rel=1e-13,
                                                         abs=1e-300)
