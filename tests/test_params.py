"""Params and eq. (const): values, immutability, every ValueError path."""
import math

import pytest
from hypothesis import given, strategies as st

from galerkin_rod import CANONICAL, Params


def test_canonical():
    assert CANONICAL.as_tuple() == (0.1, 0.2, 5.0)


def test_frozen():
    with pytest.raises(Exception):
        CANONICAL.eps = 0.2


@pytest.mark.parametrize(
    "args, name, shown",
    [
        ((0.0, 0.2, 5.0), "eps", "(0, inf)"),
        ((-0.1, 0.2, 5.0), "eps", "(0, inf)"),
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
    assert sigma == 0.5 * (sa - sb) / (sa + sb)


@given(
    st.floats(1e-3, 1e3), st.floats(1e-3, 1e3), st.floats(0, 1e3), st.floats(1e-3, 1e3),
    st.floats(0, 1e3), st.floats(1e-3, 1e3),
)
def test_from_dimensional_ranges(h, ell, a1, a2, sa, sb):
    p, sigma = Params.from_dimensional(h, ell, a1, a2, sa, sb)
    assert p.eps > 0 and 0 <= p.alpha <= 1 and p.gamma >= 0
    assert -0.5 <= sigma <= 0.5


@pytest.mark.parametrize(
    "kwargs, name",
    [
        (dict(h=0.0), "h"), (dict(h=-1.0), "h"), (dict(ell=0.0), "ell"),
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
