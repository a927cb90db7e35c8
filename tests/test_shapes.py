"""Deformed shapes (midline, apical/basal curves) against closed forms; field and shape plots."""
import math

import numpy as np
import pytest
from hypothesis import given, settings as hsettings, strategies as st

from galerkin_rod import EnergyDensity, Params
from galerkin_rod.shapes import cumulative_integral, deformed_shape

TWO_PI = 2 * math.pi


def grid(m=2001):
    return np.linspace(0.0, 1.0, m)


@pytest.mark.parametrize("mu0", [1.0, 1.3, 2.7])
def test_constant_mu_straight_strip(mu0):
    for shape in (deformed_shape(lambda x: mu0, lambda x: 0.0, 0.1),
                  deformed_shape(np.full(101, mu0), np.zeros(101), 0.1)):
        assert np.max(np.abs(shape.midline[:, -1] - [1 / mu0, 0.0])) < 1e-12
        np.testing.assert_allclose(shape.midline[0], shape.x / mu0, atol=1e-13)
        # apical side is x2 = -h/2: below the midline for theta = 0, basal above
        np.testing.assert_allclose(shape.apical[1], -0.05 * mu0, atol=1e-15)
        np.testing.assert_allclose(shape.basal[1], 0.05 * mu0, atol=1e-15)


@pytest.mark.parametrize("c", [1.0, -2.5, TWO_PI])
def test_circle_arc(c):
    mu0, eps = 1.2, 0.1
    R = 1 / (mu0 * c)                      # signed radius, centre (0, R)
    exact = np.array([math.sin(c) / c, (1 - math.cos(c)) / c]) / mu0
    for shape in (deformed_shape(lambda x: mu0, lambda x: c * x, eps),
                  deformed_shape(np.full(2001, mu0), c * grid(), eps)):
        assert np.max(np.abs(shape.midline[:, -1] - exact)) < 1e-10
        centre = np.array([[0.0], [R]])
        for curve, radius in ((shape.midline, abs(R)),
                              (shape.apical, abs(R) + math.copysign(0.5 * eps * mu0, c)),
                              (shape.basal, abs(R) - math.copysign(0.5 * eps * mu0, c))):
            np.testing.assert_allclose(np.hypot(*(curve - centre)), radius, atol=1e-10)


def test_variable_mu_closed_form():
    b, c = 0.7, 2 * TWO_PI           # mu = 1/(1 + b x), theta = c x
    exact = np.array([(1 + b) * math.sin(c) / c + b * (math.cos(c) - 1) / c ** 2,
                      (1 - (1 + b) * math.cos(c)) / c + b * math.sin(c) / c ** 2])
    x = grid()
    fun = deformed_shape(lambda s: 1 / (1 + b * s), lambda s: c * s, 0.1)
    arr = deformed_shape(1 / (1 + b * x), c * x, 0.1, x=x)
    assert np.max(np.abs(fun.midline[:, -1] - exact)) < 1e-12
    assert np.max(np.abs(arr.midline[:, -1] - exact)) < 1e-10


def test_grid_rule_is_fourth_order():
    b, c = 0.7, 2 * TWO_PI
    exact = (1 - (1 + b) * math.cos(c)) / c + b * math.sin(c) / c ** 2
    errs = []
    for m in (101, 201, 401):
        x = grid(m)
        errs.append(abs(deformed_shape(1 / (1 + b * x), c * x, 0.1).midline[1, -1] - exact))
    rates = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(rates > 3.7), rates


def test_cumulative_integral_exact_for_cubics():
    x = np.linspace(0.0, 2.0, 9)
    f = 1 - 2 * x + 3 * x ** 2 - 0.5 * x ** 3
    F = x - x ** 2 + x ** 3 - 0.125 * x ** 4
    np.testing.assert_allclose(cumulative_integral(f, x[1] - x[0]), F, atol=1e-13)


def _fields(A, B, k):
    mu = lambda s: 1.3 + A * np.sin(k * TWO_PI * s)
    dmu = lambda s: A * k * TWO_PI * np.cos(k * TWO_PI * s)
    theta = lambda s: B * (1 - np.cos(TWO_PI * s))
    dtheta = lambda s: B * TWO_PI * np.sin(TWO_PI * s)
    return mu, dmu, theta, dtheta


@hsettings(max_examples=20)
@given(A=st.floats(-0.5, 0.5), B=st.floats(-1.5, 1.5), k=st.integers(1, 3), eps=st.floats(0.02, 0.3))
def test_boundary_stretches_match_energy_model(A, B, k, eps):
    """|d(apical)/dx| and |d(basal)/dx| equal the fibre stretches of the surface energy.

    The energy module's ``fibre_stretch`` gives ``(1/mu + eps mu theta'/2, 1/mu - eps mu theta'/2)``
    for the (apical, basal) fibres; with the shear term the fibre length rate is
    ``sqrt(stretch^2 + (eps mu'/2)^2)`` (eq. (abstretch)).  This pins the sign convention.
    """
    mu, dmu, theta, dtheta = _fields(A, B, k)
    shape = deformed_shape(mu, theta, eps, n_points=4001)
    h = shape.x[1] - shape.x[0]
    xm = shape.x[1:-1]
    stretch_a, stretch_b = EnergyDensity(Params(eps, 0.2, 5.0)).fibre_stretch(mu(xm), dtheta(xm))
    for curve, stretch in ((shape.apical, stretch_a), (shape.basal, stretch_b)):
        rate = np.hypot(*((curve[:, 2:] - curve[:, :-2]) / (2 * h)))
        np.testing.assert_allclose(rate, np.hypot(stretch, 0.5 * eps * dmu(xm)), rtol=0, atol=2e-5)
    # the director d = mu a2 spans basal - apical, orthogonal to the midline tangent
    d = shape.basal - shape.apical
    np.testing.assert_allclose(np.hypot(*d), eps * shape.mu, rtol=1e-13)
    tangent = np.array([np.cos(shape.theta), np.sin(shape.theta)])
    np.testing.assert_allclose(np.sum(d * tangent, axis=0), 0.0, atol=1e-15)
    # grid and callable routes agree
    x = grid()
    arr = deformed_shape(mu(x), theta(x), eps)
    assert np.max(np.abs(arr.midline[:, -1] - shape.midline[:, -1])) < 1e-10


def test_bad_input():
    x = grid(11)
    with pytest.raises(ValueError, match="eps"):
        deformed_shape(np.ones(11), np.zeros(11), 0.0)
    with pytest.raises(ValueError, match="mu must be finite and > 0"):
        deformed_shape(-np.ones(11), np.zeros(11), 0.1)
    with pytest.raises(ValueError, match="uniform"):
        deformed_shape(np.ones(11), np.zeros(11), 0.1, x=x ** 2)
    with pytest.raises(ValueError, match="equal length"):
        deformed_shape(np.ones(11), np.zeros(10), 0.1)
    with pytest.raises(ValueError, match="both be callables"):
        deformed_shape(lambda s: 1.0, np.zeros(11), 0.1)
    with pytest.raises(ValueError, match="n_points"):
        deformed_shape(lambda s: 1.0, lambda s: 0.0, 0.1, n_points=2)
    with pytest.raises(ValueError, match="at least 4"):
        deformed_shape(np.ones(3), np.zeros(3), 0.1)


# ---------------------------------------------------------------------- plots
def _shapes():
    out = []
    for B in (0.3, 0.9):
        mu, _, theta, _ = _fields(0.1, B, 1)
        out.append(deformed_shape(mu, theta, 0.1, n_points=201))
    return out


def test_plot_fields_and_shapes_render(tmp_path):
    import matplotlib.pyplot as plt
    from galerkin_rod.plotting import plot_fields, plot_shapes
    shapes = _shapes()
    fig, axes = plot_fields(shapes + [(shapes[0].x, shapes[0].mu, -shapes[0].theta)],
                            labels=["a", "b", "c"])
    assert len(axes) == 2 and len(axes[0].get_lines()) == 3
    np.testing.assert_array_equal(axes[1].get_lines()[1].get_ydata(), shapes[1].theta)
    fig.savefig(tmp_path / "fields.png", dpi=50)
    assert (tmp_path / "fields.png").stat().st_size > 1000
    fig, axes = plot_shapes(shapes, labels=["a", "b"])
    assert len(axes) == 2
    for a, shape in zip(axes, shapes):
        gids = [ln.get_gid() for ln in a.get_lines() if ln.get_gid() != "inverted"]
        assert gids == ["midline", "apical", "basal"] and a.get_aspect() == 1.0
        np.testing.assert_allclose(a.get_lines()[1].get_ydata(), shape.apical[1])
    fig.savefig(tmp_path / "shapes.png", dpi=50)
    assert (tmp_path / "shapes.png").stat().st_size > 1000
    with pytest.raises(ValueError, match="labels"):
        plot_shapes(shapes, labels=["only one"])
    plt.close("all")


# ---------------------------------------------------------------------- det F on the faces
@pytest.mark.parametrize("mu0, A", [(1.0, 0.3), (3.56, 0.1), (3.56, 0.5), (2.0, -0.7)])
def test_face_det_closed_form_and_geometry(mu0, A):
    """theta = A sin 2 pi x at constant mu: det F = 1 +- (eps/2) mu^2 2 pi A cos 2 pi x."""
    eps, m = 0.1, 4001
    x = grid(m)
    shape = deformed_shape(np.full(m, mu0), A * np.sin(TWO_PI * x), eps, x=x)
    apical, basal = shape.face_det()
    q = TWO_PI * A * np.cos(TWO_PI * x)
    np.testing.assert_allclose(apical, 1 + 0.5 * eps * mu0**2 * q, atol=1e-5)
    np.testing.assert_allclose(basal, 1 - 0.5 * eps * mu0**2 * q, atol=1e-5)
    margin = 1 - 0.5 * eps * mu0**2 * TWO_PI * abs(A)
    assert abs(shape.crease_margin - margin) < 1e-5
    assert shape.past_crease == (margin < 0)
    # geometry, independently: a face runs backwards (its tangent against a1) where det F < 0
    a1 = np.array([np.cos(shape.theta), np.sin(shape.theta)])
    for curve, det in ((shape.apical, apical), (shape.basal, basal)):
        along = np.sum(np.gradient(curve, x, axis=1) * a1, axis=0)
        clear = np.abs(det) > 1e-3
        np.testing.assert_array_equal(np.sign(along[clear]), np.sign(det[clear]))


def test_face_det_matches_the_galerkin_crease_margin():
    """The modal rod evaluates theta' spectrally (GalerkinRod.crease_margin)."""
    from galerkin_rod import CANONICAL, GalerkinRod
    rod = GalerkinRod(CANONICAL, 16)
    x = grid(2001)
    for eta in (0.02, 0.08):
        q = rod.equilibrium(eta)
        shape = deformed_shape(q.mu(x), q.theta(x), CANONICAL.eps, x=x)
        assert abs(shape.crease_margin - rod.crease_margin(q.a)) < 1e-5
        assert shape.past_crease == (eta > 0.0494)          # crease at eta = 0.0493791 (docs)
