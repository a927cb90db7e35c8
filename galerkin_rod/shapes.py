"""Deformed shapes of the strip: midline, apical and basal boundary curves.

Kinematics of section 2.1 (eqs. (a), (eq:6), (lm1)), in the dimensionless
variables of section 2.4 (lengths in units of ell, ``x in [0, 1]``):

* deformation ``f(x, x2) = r(x) + x2 d(x)`` with ``x2 in [-eps/2, eps/2]``;
* tangent and normal ``a1 = (cos theta, sin theta)``,
  ``a2 = (-sin theta, cos theta)``;
* incompressibility ``lambda mu = 1`` gives ``r' = (1/mu) a1``, and
  ``d = mu a2``.

Hence the midline is ``r(x) = int_0^x (1/mu)(cos theta, sin theta) ds`` and,
since the apical side is ``x2 = -h/2`` (section 2.2: the apical tension
sigma_a multiplies the stretch of the fibre at ``x2 = -h/2``, whose axial
stretch is ``1/mu + (eps/2) mu theta'``),

    apical(x) = r(x) - (eps/2) mu(x) a2(x),    basal(x) = r(x) + (eps/2) mu(x) a2(x).

So where ``theta' > 0`` the apical side is the outer (longer) one, and where
``theta' < 0`` (favoured by sigma > 0, i.e. sigma_a > sigma_b) it is the inner one.
The midline starts at ``r(0) = (0, 0)``.

Quadrature
----------
Callables are integrated panel by panel with 8-point Gauss-Legendre on a
uniform grid (error at roundoff level for smooth fields); grid values (on a
uniform grid) with the fourth-order cumulative rule obtained by integrating
the cubic interpolant of four neighbouring values over each cell.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .params import check_scalar

__all__ = ["Shape", "deformed_shape", "cumulative_integral"]

_GL_NODES, _GL_WEIGHTS = np.polynomial.legendre.leggauss(8)


@dataclass(frozen=True, eq=False)
class Shape:
    """A deformed configuration sampled at ``M`` points.

    Attributes
    ----------
    x : ndarray, shape (M,)
        Reference coordinate (units of ell).
    mu, theta : ndarray, shape (M,)
        Transverse stretch and rotation at ``x``.
    eps : float
        Aspect ratio h / ell.
    midline, apical, basal : ndarray, shape (2, M)
        ``r(x)`` and ``r(x) -+ (eps/2) mu(x) a2(x)`` (units of ell).
    """

    x: np.ndarray
    mu: np.ndarray
    theta: np.ndarray
    eps: float
    midline: np.ndarray
    apical: np.ndarray
    basal: np.ndarray

    def face_det(self):
        """``det F`` on the apical and basal faces at the samples: ``1 +- (eps/2) mu^2 theta'``.

        Section 2.1 with ``lambda mu = 1`` (the ``det F`` of
        :meth:`galerkin_rod.energy.EnergyDensity.crease_margin`); a face is
        folded over itself (the deformation is not injective there) where its
        value is negative.  ``theta'`` is the second-order finite difference of
        the sampled ``theta`` (``numpy.gradient``), so values within
        ``O(dx^2)`` of 0 are not resolved.

        Returns
        -------
        apical, basal : ndarray, shape (M,)
        """
        q = np.gradient(self.theta, self.x, edge_order=2)
        half = 0.5 * self.eps * self.mu**2 * q
        return 1.0 + half, 1.0 - half

    @property
    def crease_margin(self):
        """``min_x 1 - (eps/2) mu^2 |theta'|`` over the samples: negative past the crease."""
        apical, basal = self.face_det()
        return float(min(apical.min(), basal.min()))

    @property
    def past_crease(self):
        """Whether a face fibre has reversed somewhere (``crease_margin < 0``)."""
        return self.crease_margin < 0.0


def cumulative_integral(values, h):
    """``F_j = int_{x_0}^{x_j} f`` on a uniform grid of spacing ``h`` (fourth order).

    Each cell ``[x_i, x_{i+1}]`` is integrated exactly for the cubic through
    four neighbouring values (one-sided at the ends): interior weights
    ``h/24 (-1, 13, 13, -1)``, end cells ``h/24 (9, 19, -5, 1)``.

    Parameters
    ----------
    values : ndarray, shape (M, ...)
        Samples, ``M >= 4``; trailing axes are integrated independently.
    h : float
        Grid spacing.

    Returns
    -------
    ndarray, shape (M, ...), with ``F_0 = 0``.
    """
    f = np.asarray(values, dtype=float)
    m = f.shape[0]
    if m < 4:
        raise ValueError(f"need at least 4 grid values for the fourth-order rule, got {m}")
    cells = np.empty((m - 1,) + f.shape[1:])
    cells[1:-1] = (-f[:-3] + 13 * f[1:-2] + 13 * f[2:-1] - f[3:]) * (h / 24)
    cells[0] = (9 * f[0] + 19 * f[1] - 5 * f[2] + f[3]) * (h / 24)
    cells[-1] = (9 * f[-1] + 19 * f[-2] - 5 * f[-3] + f[-4]) * (h / 24)
    out = np.zeros_like(f)
    np.cumsum(cells, axis=0, out=out[1:])
    return out


def _integrand(mu, theta):
    return np.array([np.cos(theta), np.sin(theta)]) / mu


def _sample(fun, x):
    """``fun(x)`` as a float array of the shape of ``x`` (constants broadcast).

    ``fun`` is called on the flattened points, so callables that accept only
    1-D arrays (e.g. ``Equilibrium.mu``) work.
    """
    flat = np.ravel(x)
    vals = np.broadcast_to(np.asarray(fun(flat), dtype=float), flat.shape)
    return vals.reshape(np.shape(x)).copy()


def _midline_callables(mu, theta, x):
    h = x[1] - x[0]
    nodes = x[:-1, None] + 0.5 * h * (1.0 + _GL_NODES[None, :])
    vals = _integrand(_sample(mu, nodes), _sample(theta, nodes))
    cells = 0.5 * h * vals @ _GL_WEIGHTS
    return np.concatenate([np.zeros((2, 1)), np.cumsum(cells, axis=1)], axis=1)


def deformed_shape(mu, theta, eps, x=None, n_points=2001):
    """Midline and apical/basal boundaries of the equilibrium ``(mu, theta)``.

    Parameters
    ----------
    mu, theta : callable or array_like
        Transverse stretch (``> 0``) and rotation of the director, either
        vectorised callables of ``x in [0, 1]`` or values on the uniform grid
        ``x``.
    eps : float
        Aspect ratio h / ell, ``> 0`` (eq. (const)).
    x : array_like, optional
        Uniform increasing grid of the given values (default
        ``linspace(0, 1, len(mu))``); for callables the default is
        ``linspace(0, 1, n_points)``.
    n_points : int
        Number of samples for callables, ``>= 4``.

    Returns
    -------
    Shape

    Raises
    ------
    ValueError
        For ``eps <= 0``, non-positive or non-finite mu, a non-uniform or too
        short grid, or mismatched lengths.
    """
    eps = check_scalar("eps", eps, lo=0.0, lo_open=True)
    is_fun = callable(mu) and callable(theta)
    if callable(mu) != callable(theta):
        raise ValueError("mu and theta must both be callables or both be grid values")
    if is_fun:
        if not (isinstance(n_points, (int, np.integer)) and n_points >= 4):
            raise ValueError(f"n_points = {n_points!r} must be an integer >= 4")
        x = np.linspace(0.0, 1.0, int(n_points)) if x is None else np.asarray(x, float)
    else:
        mu, theta = np.asarray(mu, float), np.asarray(theta, float)
        if mu.ndim != 1 or mu.shape != theta.shape:
            raise ValueError(f"mu and theta must be 1-D of equal length, got shapes "
                             f"{mu.shape} and {theta.shape}")
        x = np.linspace(0.0, 1.0, mu.size) if x is None else np.asarray(x, float)
        if x.shape != mu.shape:
            raise ValueError(f"x has shape {x.shape}, but mu and theta have {mu.shape}")
    _check_grid(x)
    mu_x = _sample(mu, x) if is_fun else mu
    th_x = _sample(theta, x) if is_fun else theta
    if not np.all(np.isfinite(mu_x) & (mu_x > 0)) or not np.all(np.isfinite(th_x)):
        raise ValueError("mu must be finite and > 0 and theta finite on the grid "
                         f"(min mu = {np.nanmin(mu_x):g})")
    if is_fun:
        r = _midline_callables(mu, theta, x)
    else:
        r = cumulative_integral(_integrand(mu_x, th_x).T, x[1] - x[0]).T
    offset = 0.5 * eps * mu_x * np.array([-np.sin(th_x), np.cos(th_x)])
    return Shape(x, mu_x, th_x, eps, r, r - offset, r + offset)


def _check_grid(x):
    if x.ndim != 1 or x.size < 4:
        raise ValueError(f"the grid x must be 1-D with at least 4 points, got shape {x.shape}")
    dx = np.diff(x)
    if not np.all(np.isfinite(x)) or np.any(dx <= 0) or np.ptp(dx) > 1e-9 * dx.mean():
        raise ValueError("the grid x must be finite, increasing and uniform "
                         "(pass callables for other sampling)")
