"""Finite-difference (midpoint-rule) discretization of the rod energy E(u, sigma).

The discrete baseline for work-precision comparisons with
:class:`galerkin_rod.rods.GalerkinRod`.  It follows the same
discretization protocol (:class:`galerkin_rod.problem.Discretization`, plus
:class:`~galerkin_rod.problem.SparseHessian`), so
:func:`~galerkin_rod.continuation.trace_branch` and
:func:`~galerkin_rod.equilibrium.solve_equilibrium` run on it unchanged.

Discretization
--------------
Uniform grid ``x_j = j h`` (``h = 1 / n_cells``, ``j = 0..n_cells``), nodal
unknowns ``xi_j = mu_j - mu0`` and ``theta_j`` at the interior nodes
(Dirichlet ends ``xi_0 = xi_n = theta_0 = theta_n = 0``), interleaved:
``a = [xi_1, theta_1, xi_2, theta_2, ..., xi_{n-1}, theta_{n-1}]``.  On cell
``c = [x_c, x_{c+1}]``

    mu_c = mu0 + (xi_c + xi_{c+1}) / 2,   p_c = (xi_{c+1} - xi_c) / h,
    q_c = (theta_{c+1} - theta_c) / h,

and (eq. (wtot), midpoint rule, second order)

    E_h(a, sigma) = sum_c h w(mu_c, p_c, q_c; sigma),

evaluated through :class:`galerkin_rod.energy.EnergyDensity` only.  The
gradient and the Hessian are exact derivatives of ``E_h``; in the interleaved
order the Hessian is block tridiagonal with 2x2 blocks (half bandwidth 3).

Exact discrete straight state
-----------------------------
The straight-state pencil has constant coefficients, and its critical mode is
exactly the sampled ``(sin 2 pi x_j, kappa_h (1 - cos 2 pi x_j))``: the
discrete critical imbalance is eq. (sigmac) with ``omega = 2 pi`` replaced by
``omega_h = (2 / h) tan(pi h)`` and ``kappa_h = -sigma_h C13 / (omega_h C33)``
(eq. (K) likewise).  Hence ``sigma_h - sigma_c = O(h^2)`` with an expansion
in even powers of ``h`` (Richardson extrapolation with orders 2, 4, ...).
The tests use this closed form as an independent route.

Linear algebra
--------------
The protocol's consumers (``newton_equilibrium``, ``trace_branch``) solve
bordered *dense* systems with ``numpy.linalg.solve`` and take dense
``eigh``/``eigvalsh`` of the Hessian, so :meth:`FiniteDifferenceRod.hessian`
returns a dense array (O(n^3) to factor or diagonalise: seconds for a few
thousand unknowns).  The banded form
(:meth:`FiniteDifferenceRod.hessian_banded`) drives the O(n) fast paths of
this module: the large-grid pencil, the Lyapunov-Schmidt reduction
(:func:`galerkin_rod.reduction.lyapunov_schmidt` takes the sparse form,
:meth:`FiniteDifferenceRod.hessian_sparse`) and
:meth:`FiniteDifferenceRod.equilibria` (bordered Newton by block
elimination with banded LU).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ._blas import single_threaded_blas
from .analytic import critical_mode
from .energy import EnergyDensity
from .galerkin import RodFields, straight_state
from .params import Params, check_array, check_scalar, check_vector

__all__ = ["FiniteDifferenceDiscretization", "CriticalPoint", "richardson", "observed_order",
           "DENSE_PENCIL_MAX", "BANDS"]

#: Pencils with at most this many unknowns are solved densely
#: (``scipy.linalg.eigh(H1, H0, subset_by_index=...)``), larger ones by
#: Lanczos on the banded pencil (O(n) per iteration): the crossover measured by
#: benchmarks/bench_fd_vs_galerkin.py (``sigma_c_rows``; timings in benchmarks/README.md).
DENSE_PENCIL_MAX = 256
#: Half bandwidth of the Hessian in the interleaved ordering.
BANDS = 3

_FIRST = ((0,), (1,), (2,))
_PAIRS = ((0, 0), (0, 1), (1, 1), (0, 2), (1, 2), (2, 2))


@dataclass(frozen=True)
class CriticalPoint:
    """Smallest positive singular point of the straight-state pencil.

    Attributes
    ----------
    sigma_c : float
        Discrete critical imbalance (eq. (sigmac) on the grid).
    vector : ndarray
        Null vector of ``hessian(0, sigma_c)``, amplitude 1.
    residual : float
        ``|H(0, sigma_c) v| / (|H0| |v|)`` (Frobenius/2-norms).
    method : str
        ``"dense"`` or ``"banded"``.
    """

    sigma_c: float
    vector: np.ndarray
    residual: float
    method: str


class FiniteDifferenceDiscretization:
    """Midpoint-rule finite-difference potential of the rod, E_h(a, sigma) and derivatives.

    The discretisation of :class:`galerkin_rod.FiniteDifferenceRod` (which adds
    the front door: ``branch``, ``equilibria``, ``equilibrium``,
    ``newton_banded``, ``pitchfork``).

    Parameters
    ----------
    params : Params
        (eps, alpha, gamma), eq. (const).
    n_cells : int
        Number of uniform cells, ``>= 4``; ``size = 2 (n_cells - 1)`` unknowns.
    surface : {"truncated", "exact"}
        Surface model of :class:`~galerkin_rod.energy.EnergyDensity`.

    Raises
    ------
    ValueError
        On an invalid ``n_cells`` or ``surface``.
    TypeError
        If ``params`` is not a :class:`Params`.

    Notes
    -----
    ``mu0`` is that of :class:`~galerkin_rod.rods.GalerkinRod` (eq. (mu0)
    polished on ``d_1 w(mu, 0, 0)``), so ``a = 0`` is an equilibrium to
    rounding.  The amplitude (decomposition (decomp)) uses the trapezoid L2
    product on the nodes, ``<u, v>_h = h sum_j (xi_j xi'_j + theta_j theta'_j)``,
    and the sampled continuum mode ``u_c = (sin 2 pi x, kappa (1 - cos 2 pi x))``
    with ``kappa`` of eq. (K) (:func:`galerkin_rod.analytic.critical_mode`).
    """

    def __init__(self, params, n_cells=64, surface="truncated"):
        if not isinstance(params, Params):
            raise TypeError(f"params must be a galerkin_rod.Params, got {type(params).__name__}")
        if isinstance(n_cells, bool) or not isinstance(n_cells, (int, np.integer)) or n_cells < 4:
            raise ValueError(f"n_cells = {n_cells!r} is outside the allowed range: an integer >= 4")
        self.params = params
        self.density = EnergyDensity(params, surface)
        self.surface = surface
        self.mu0 = straight_state(self.density)
        self.n_cells = int(n_cells)
        self.n_modes = None
        self.h = 1.0 / self.n_cells
        self.n_nodes = self.n_cells - 1
        self.size = 2 * self.n_nodes
        self.x = np.arange(1, self.n_cells) * self.h
        self._last_partials = None
        hi = 1.0 / self.h
        #: rows (mu, p, q) x local dofs (xi_L, theta_L, xi_R, theta_R) of one cell
        self._B = np.array([[0.5, 0.0, 0.5, 0.0], [-hi, 0.0, hi, 0.0], [0.0, -hi, 0.0, hi]])

    def __repr__(self):
        return (f"{type(self).__name__}({self.params!r}, n_cells={self.n_cells}, "
                f"surface={self.surface!r})")

    # -- nodal values and cell quantities ------------------------------------------
    def _check_a(self, a, name="a"):
        return check_vector(name, a, self.size, f"2 (n_cells - 1) for n_cells = {self.n_cells}")

    def nodal(self, a):
        """``(xi, theta)`` on all ``n_cells + 1`` nodes, including the Dirichlet ends."""
        a = self._check_a(a)
        xi, th = np.zeros(self.n_cells + 1), np.zeros(self.n_cells + 1)
        xi[1:-1], th[1:-1] = a[0::2], a[1::2]
        return xi, th

    def _cell_z(self, u, name="u"):
        """``(mean xi, xi', theta')`` on the cells for a vector ``u``, shape ``(3, n_cells)``."""
        xi, th = self.nodal(self._check_a(u, name))
        return np.array([0.5 * (xi[1:] + xi[:-1]), np.diff(xi) / self.h, np.diff(th) / self.h])

    def _args(self, a):
        z = self._cell_z(a, "a")
        mu = self.mu0 + z[0]
        if mu.min() <= 0.0:
            raise ValueError(f"a gives mu = mu0 + xi = {mu.min()!r} <= 0 on a cell: outside the "
                             "admissible set mu > 0 where w is defined")
        return mu, z[1], z[2]

    def _load(self, r):
        """``sum_c B_c^T r_c`` for cell densities ``r`` of shape ``(3, n_cells)`` (already times h)."""
        out = np.empty(self.size)
        out[0::2] = 0.5 * (r[0, :-1] + r[0, 1:]) + (r[1, :-1] - r[1, 1:]) / self.h
        out[1::2] = (r[2, :-1] - r[2, 1:]) / self.h
        return out

    # -- energy and derivatives ----------------------------------------------------
    def energy(self, a, sigma):
        """``E_h(a, sigma) = sum_c h w(mu_c, p_c, q_c; sigma)`` (eq. (wtot), midpoint rule)."""
        sigma = check_scalar("sigma", sigma)
        return float(self.h * np.sum(self.density(*self._args(a), sigma)))

    def _partials12(self, a, sigma, sigma_part):
        """First and second partials of w (or w_sigma) on the cells; last result cached."""
        a = self._check_a(a)
        key = (a.tobytes(), float(sigma), bool(sigma_part))
        if self._last_partials is not None and self._last_partials[0] == key:
            return self._last_partials[1]
        d = self.density.partials(*self._args(a), sigma, _FIRST + _PAIRS, sigma_part)
        out = (d[:3], d[3:])
        self._last_partials = (key, out)
        return out

    def gradient(self, a, sigma, sigma_part=False):
        """``dE_h/da`` (length ``size``); ``sigma_part=True``: gradient of ``E_sigma``."""
        sigma = check_scalar("sigma", sigma)
        return self._load(self.h * self._partials12(a, sigma, sigma_part)[0])

    def gradient_sigma(self, a):
        """``d/dsigma`` of the gradient (E is affine in sigma)."""
        return self.gradient(a, 0.0, sigma_part=True)

    def _blocks(self, a, sigma, sigma_part):
        """Diagonal (n_nodes, 2, 2) and super-diagonal (n_nodes - 1, 2, 2) Hessian blocks."""
        sigma = check_scalar("sigma", sigma)
        d2 = self._partials12(a, sigma, sigma_part)[1]
        W = np.empty((self.n_cells, 3, 3))
        for (i, j), row in zip(_PAIRS, d2):
            W[:, i, j] = W[:, j, i] = row
        K = self.h * (self._B.T @ (W @ self._B))        # B^T W_c B per cell, (n_cells, 4, 4)
        D = K[:-1, 2:, 2:] + K[1:, :2, :2]
        D = 0.5 * (D + D.transpose(0, 2, 1))           # exactly symmetric (matmul rounding)
        return D, K[1:-1, :2, 2:]

    def _entries(self, D, O):
        """Row indices, column indices and values of all stored Hessian entries."""
        m = self.n_nodes
        r, s = np.meshgrid([0, 1], [0, 1], indexing="ij")
        i = np.arange(m)[:, None, None]
        rows = [2 * i + r, 2 * i[:-1] + r, 2 * i[:-1] + 2 + s]
        cols = [2 * i + s, 2 * i[:-1] + 2 + s, 2 * i[:-1] + r]
        vals = [D, O, O]
        return (np.concatenate([x.ravel() for x in rows]),
                np.concatenate([x.ravel() for x in cols]),
                np.concatenate([x.ravel() for x in vals]))

    def hessian(self, a, sigma, sigma_part=False):
        """``d^2 E_h / da^2`` as a dense symmetric array (what the protocol's solvers need)."""
        rows, cols, vals = self._entries(*self._blocks(a, sigma, sigma_part))
        H = np.zeros((self.size, self.size))
        H[rows, cols] = vals
        return H

    def hessian_banded(self, a, sigma, sigma_part=False):
        """The Hessian in LAPACK general band storage ``ab[BANDS + i - j, j] = H[i, j]``.

        Shape ``(2 BANDS + 1, size)``, for ``scipy.linalg.solve_banded((BANDS, BANDS), ab, b)``.
        """
        rows, cols, vals = self._entries(*self._blocks(a, sigma, sigma_part))
        return _band(rows, cols, vals, self.size)

    def hessian_sparse(self, a, sigma, sigma_part=False):
        """The Hessian as a ``scipy.sparse.csr_matrix``."""
        from scipy.sparse import csr_matrix     # on first use: GalerkinRod alone does not load it
        rows, cols, vals = self._entries(*self._blocks(a, sigma, sigma_part))
        return csr_matrix((vals, (rows, cols)), shape=(self.size, self.size))

    def hessian_sigma(self, a):
        """``d/dsigma`` of the Hessian: the matrix of ``d^2 E_sigma`` (eq. (fab))."""
        return self.hessian(a, 0.0, sigma_part=True)

    def d3(self, a, sigma, u, v):
        """The vector ``d^3 E_h(a, sigma)[u, v, .]`` (eq. (d3E) on the grid)."""
        sigma = check_scalar("sigma", sigma)
        T = self.density.tensor(*self._args(a), sigma, 3)
        zu, zv = self._cell_z(u, "u"), self._cell_z(v, "v")
        return self._load(self.h * np.einsum("ijkc,ic,jc->kc", T, zu, zv))

    def d4(self, a, sigma, u, v, w, z):
        """The number ``d^4 E_h(a, sigma)[u, v, w, z]`` (eq. (d4E) on the grid)."""
        sigma = check_scalar("sigma", sigma)
        T = self.density.tensor(*self._args(a), sigma, 4)
        zs = [self._cell_z(c, n) for c, n in ((u, "u"), (v, "v"), (w, "w"), (z, "z"))]
        return float(self.h * np.einsum("ijklc,ic,jc,kc,lc->", T, *zs))

    # -- inner product, amplitude, symmetry -----------------------------------------
    def gram(self):
        """Trapezoid L2 Gram matrix ``h I`` of ``u = (xi, theta)`` on the interior nodes."""
        return self.h * np.eye(self.size)

    @cached_property
    def _uc(self):
        """Sampled ``u_c = (sin 2 pi x, kappa (1 - cos 2 pi x))`` (eq. (Nuc)), interleaved."""
        cm = critical_mode(self.params)
        u = np.empty(self.size)
        u[0::2], u[1::2] = cm.xi(self.x), cm.theta(self.x)
        return u

    def amplitude_vector(self):
        """``l`` with ``eta = l . a = <u, u_c>_h / <u_c, u_c>_h`` (decomposition (decomp))."""
        return self._uc / (self._uc @ self._uc)

    def amplitude(self, a):
        """The Lyapunov-Schmidt amplitude ``eta = <u, u_c>_h / <u_c, u_c>_h``."""
        return float(self.amplitude_vector() @ self._check_a(a))

    def symmetry(self, a):
        """Z2 image ``(xi, theta)(x) -> (xi(1 - x), -theta(1 - x))``: nodes reversed, theta negated."""
        u = self._check_a(a).reshape(self.n_nodes, 2)[::-1] * np.array([1.0, -1.0])
        return u.ravel()

    # -- straight state ----------------------------------------------------------------
    def straight_pencil(self):
        """``(H0, H1)`` with ``hessian(0, sigma) = H0 + sigma H1``, dense."""
        zero = np.zeros(self.size)
        return self.hessian(zero, 0.0), self.hessian_sigma(zero)

    @single_threaded_blas
    def critical_point(self, method="auto"):
        """Smallest positive sigma at which the straight-state pencil is singular.

        Solves ``H1 v = lambda H0 v`` (``H0`` positive definite) for its most
        negative ``lambda``, ``sigma_c = -1 / lambda``, polished by the Rayleigh
        quotient ``-v.H0 v / v.H1 v``.

        Parameters
        ----------
        method : {"auto", "dense", "banded"}
            ``"dense"``: ``scipy.linalg.eigh`` with ``subset_by_index``;
            ``"banded"``: Lanczos (ARPACK, ``M = H0`` by banded Cholesky) and one
            step of inverse iteration.  ``"auto"``: dense up to
            :data:`DENSE_PENCIL_MAX` unknowns.

        Returns
        -------
        CriticalPoint

        Raises
        ------
        ValueError
            If ``H0`` is not positive definite or the pencil has no positive
            critical value.
        """
        import scipy.linalg                     # on first use: GalerkinRod alone does not load it
        from scipy.sparse.linalg import norm as sparse_norm
        if method not in ("auto", "dense", "banded"):
            raise ValueError(f"method = {method!r} is not one of ('auto', 'dense', 'banded')")
        if method == "auto":
            method = "dense" if self.size <= DENSE_PENCIL_MAX else "banded"
        zero = np.zeros(self.size)
        if method == "dense":
            H0, H1 = self.straight_pencil()
            try:
                lam, vec = scipy.linalg.eigh(H1, H0, subset_by_index=[0, 0])
            except np.linalg.LinAlgError as exc:
                raise ValueError(f"the straight-state Hessian at sigma = 0 is not positive "
                                 f"definite ({exc})") from None
            v = vec[:, 0]
        else:
            lam, v = self._lanczos_pencil()
        if not lam[0] < 0.0:
            raise ValueError("the straight-state pencil has no positive critical value")
        H0s, H1s = self.hessian_sparse(zero, 0.0), self.hessian_sparse(zero, 0.0, sigma_part=True)
        sc = float(-(v @ (H0s @ v)) / (v @ (H1s @ v)))
        if method == "banded":
            v = self._inverse_iteration(sc, v)
            sc = float(-(v @ (H0s @ v)) / (v @ (H1s @ v)))
        v = v / self.amplitude(v)
        res = float(np.linalg.norm(H0s @ v + sc * (H1s @ v))
                    / (sparse_norm(H0s) * np.linalg.norm(v)))
        return CriticalPoint(sc, v, res, method)

    def _lanczos_pencil(self):
        import scipy.linalg
        from scipy.sparse.linalg import LinearOperator, eigsh
        zero = np.zeros(self.size)
        H0, H1 = self.hessian_sparse(zero, 0.0), self.hessian_sparse(zero, 0.0, sigma_part=True)
        ab = self.hessian_banded(zero, 0.0)
        upper = ab[:BANDS + 1]            # upper band form: u[BANDS + i - j, j] = H[i, j], i <= j
        try:
            U = scipy.linalg.cholesky_banded(upper)
        except np.linalg.LinAlgError as exc:
            raise ValueError(f"the straight-state Hessian at sigma = 0 is not positive "
                             f"definite ({exc})") from None
        Minv = LinearOperator(
            H0.shape, matvec=lambda b: scipy.linalg.cho_solve_banded((U, False), b))
        v0 = self._uc.copy()
        lam, vec = eigsh(H1, k=1, M=H0, Minv=Minv, which="SA", v0=v0, tol=0.0)
        return lam, vec[:, 0]

    def _inverse_iteration(self, sigma, v):
        """One banded solve ``H(0, sigma) w = H0 v`` (sharpens a near-null vector)."""
        import scipy.linalg
        zero = np.zeros(self.size)
        ab = self.hessian_banded(zero, 0.0) + sigma * self.hessian_banded(zero, 0.0, sigma_part=True)
        try:
            w = scipy.linalg.solve_banded((BANDS, BANDS), ab, self.hessian_sparse(zero, 0.0) @ v)
        except (np.linalg.LinAlgError, ValueError):
            return v
        return w / np.linalg.norm(w) if np.all(np.isfinite(w)) else v

    @cached_property
    def _critical(self):
        return self.critical_point()

    def sigma_c(self):
        """Discrete critical imbalance (eq. (sigmac) on the grid), ``sigma_c + O(h^2)``."""
        return self._critical.sigma_c

    def critical_vector(self):
        """Null vector of ``hessian(0, sigma_c())`` (eq. (Nuc) on the grid), amplitude 1."""
        return self._critical.vector.copy()

    def kappa(self):
        """``kappa_h``: theta/xi ratio of the discrete null vector (eq. (K) on the grid)."""
        c = self._critical.vector
        j = int(np.argmax(np.abs(c[0::2])))
        x = self.x[j]
        return float(c[2 * j + 1] / c[2 * j] * math.sin(2 * math.pi * x) / (1 - math.cos(2 * math.pi * x)))

    # -- fields and events -------------------------------------------------------------
    def fields(self, a, x=None):
        """``mu``, ``mu'``, ``theta``, ``theta'`` at ``x`` by linear interpolation.

        Nodal values are interpolated piecewise linearly; the derivatives are
        the cell slopes (exact at cell midpoints, second order there),
        interpolated linearly between midpoints and extrapolated linearly in
        the two end half-cells.

        Parameters
        ----------
        a : ndarray, shape (size,)
        x : array_like, optional
            Points in [0, 1]; default all nodes ``j h``.

        Returns
        -------
        RodFields
        """
        xi, th = self.nodal(a)
        nodes = np.arange(self.n_cells + 1) * self.h
        x = nodes if x is None else check_array("x", x, lo=0.0, hi=1.0)
        mids = np.concatenate([[0.0], nodes[:-1] + 0.5 * self.h, [1.0]])

        def slope(f):
            s = np.diff(f) / self.h
            return np.interp(x, mids, np.concatenate([[1.5 * s[0] - 0.5 * s[1]], s,
                                                      [1.5 * s[-1] - 0.5 * s[-2]]]))

        return RodFields(np.asarray(x, dtype=float), self.mu0 + np.interp(x, nodes, xi), slope(xi),
                         np.interp(x, nodes, th), slope(th))

    def crease_margin(self, a, sigma=None):
        """``min_c 1 - (eps/2) mu_c^2 |q_c|`` over the cells (det F on the faces, section 2.1)."""
        mu, _, q = self._args(a)
        return float(np.min(self.density.crease_margin(mu, q)))

    def legendre_margin(self, a, sigma):
        """``min_c det L / (|w_pp| w_qq)`` over the cells; zero where ellipticity is lost."""
        sigma = check_scalar("sigma", sigma)
        return float(np.min(self.density.legendre_margin(*self._args(a), sigma)))

    def event_functions(self):
        """Test functions of the ``crease`` and ``ellipticity`` events (continuation protocol)."""
        return {"crease": self.crease_margin, "ellipticity": self.legendre_margin}


def _band(rows, cols, vals, n):
    ab = np.zeros((2 * BANDS + 1, n))
    ab[BANDS + rows - cols, cols] = vals
    return ab


# ============================================================================ helpers
@single_threaded_blas
def richardson(values, hs, order=2, step=2):
    """Richardson extrapolation to ``h = 0`` from all given values.

    Assumes ``values[k] = v + c_1 h_k^order + c_2 h_k^(order + step) + ...``
    and eliminates ``len(values) - 1`` error terms (the midpoint rule and the
    straight-state pencil expand in even powers: ``order=2, step=2``).

    Parameters
    ----------
    values : array_like, length >= 2
    hs : array_like, same length, distinct positive mesh sizes
    order, step : float, > 0

    Returns
    -------
    float
        The extrapolated value.

    Raises
    ------
    ValueError
        On mismatched lengths, fewer than two values, or non-distinct ``hs``.
    """
    v = check_array("values", np.atleast_1d(values))
    h = check_array("hs", np.atleast_1d(hs), lo=0.0, lo_open=True)
    order = check_scalar("order", order, lo=0.0, lo_open=True)
    step = check_scalar("step", step, lo=0.0, lo_open=True)
    if v.ndim != 1 or v.shape != h.shape or len(v) < 2:
        raise ValueError(f"values (shape {v.shape}) and hs (shape {h.shape}) must be 1-d of the "
                         "same length >= 2")
    if len(np.unique(h)) != len(h):
        raise ValueError(f"hs = {h!r} must be distinct")
    scale = h.max()
    A = np.column_stack([np.ones_like(h)] + [(h / scale) ** (order + k * step)
                                             for k in range(len(h) - 1)])
    return float(np.linalg.solve(A, v)[0])


def observed_order(values, hs):
    """Observed convergence order from three values on geometrically refined meshes.

    ``p = log((v0 - v1) / (v1 - v2)) / log(h0 / h1)`` for ``h0 / h1 = h1 / h2``.

    Raises
    ------
    ValueError
        Unless exactly three values on a geometric sequence of mesh sizes are
        given, with the two differences of the same sign.
    """
    v = check_array("values", np.atleast_1d(values))
    h = check_array("hs", np.atleast_1d(hs), lo=0.0, lo_open=True)
    if v.shape != (3,) or h.shape != (3,):
        raise ValueError(f"observed_order needs exactly 3 values and 3 hs, got {v.shape}, {h.shape}")
    r = h[0] / h[1]
    if r == 1.0 or not math.isclose(r, h[1] / h[2], rel_tol=1e-12):
        raise ValueError(f"hs = {h!r} must be a geometric sequence (h0/h1 = h1/h2 != 1)")
    num, den = v[0] - v[1], v[1] - v[2]
    if den == 0.0 or num / den <= 0.0:
        raise ValueError(f"values = {v!r} do not converge monotonically (differences {num:.3g}, "
                         f"{den:.3g})")
    return float(math.log(num / den) / math.log(r))
