"""The bifurcated branch as a Taylor series in the amplitude eta (high-order Lyapunov-Schmidt).

At the pitchfork ``(a, sigma) = (0, sigma_c)`` the branch of the modal
potential is analytic in the Lyapunov-Schmidt amplitude ``eta`` (eq.
(decomp)):

    a(eta) = sum_{k>=1} a_k eta^k,      sigma(eta) = sum_{k>=0} s_k eta^k,

with ``a_1 = u_c`` (eq. (Nuc)), ``s_0 = sigma_c`` (eq. (sigmac)) and
``s_2 = beta''(0) / 2`` (eq. (bpp)); by the Z2 symmetry ``s_k = 0`` for odd
``k``.  Substituting into ``gradient(a, sigma) = 0`` and
``l . a = eta`` and collecting ``eta^k`` gives, for every ``k >= 2``, one
linear system with the *same* matrix

    [ H_c      H_sigma u_c ] [ a_k     ]   [ -T_k ]
    [ l^T      0           ] [ s_{k-1} ] = [  0   ],

``H_c = hessian(0, sigma_c)``, ``H_sigma = hessian_sigma(0)``, ``l`` the
amplitude functional, and ``T_k`` the ``eta^k`` coefficient of the gradient
computed from the orders below ``k`` (a Taylor-mode evaluation of the
energy density: the jet plan of :class:`galerkin_rod.energy.GradientJet`,
run by :func:`galerkin_rod._kernels.series_recursion`).  The matrix is
regular because the crossing is transversal (``u_c . H_sigma u_c != 0``,
eq. (fab)).  One factorisation therefore gives the branch to any order;
this is the asymptotic numerical method (ANM) of Cochelin, Damil and
Potier-Ferry started at a simple pitchfork.

The series is a *predictor*: :func:`galerkin_rod.equilibrium.series_equilibria`
corrects it by
Newton at every requested amplitude, so reported equilibria are converged
solutions of the discrete problem, exactly as from the amplitude march.

References
----------
B. Cochelin, "A path-following technique via an asymptotic-numerical
method", Computers & Structures 53 (1994) 1181-1192.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ._blas import single_threaded_blas
from . import _kernels
from .estimates import estimate_error
from .params import check_scalar

__all__ = ["BranchSeries", "branch_series", "DEFAULT_ORDER", "REACH_DELTA"]

#: Default order of :func:`branch_series`.  At the canonical parameters it
#: predicts sigma to 1.1e-10 at eta = 0.05, 2.7e-7 at 0.08 and 1.5e-5 at 0.10
#: for n_modes = 8..24, and reaches eta = 0.104 (``validity(1e-4)``); Newton
#: corrects the rest in 0-3 steps (validation/branch_series.py, docs/branch.md).
DEFAULT_ORDER = 16
#: :func:`galerkin_rod.equilibrium.series_equilibria` corrects series predictions only for ``|eta|`` within
#: ``BranchSeries.validity(REACH_DELTA)`` and marches beyond.
REACH_DELTA = 1e-4


@dataclass(frozen=True, eq=False)
class BranchSeries:
    """Taylor coefficients of the branch ``a(eta)``, ``sigma(eta)`` at the pitchfork.

    Attributes
    ----------
    sigma_coefficients : ndarray, shape (order,)
        ``s_0 .. s_{order-1}`` (``s_0 = sigma_c``, ``s_2 = beta''(0)/2``;
        odd ones vanish to rounding by symmetry).
    a_coefficients : ndarray, shape (order + 1, size)
        ``a_0 = 0, a_1 = u_c, ..., a_order`` (coefficient vectors of the
        discretization).
    order : int
    model : discretization the series belongs to
    null_residual : float
        ``|H_c u_c| / |H_c|`` (0 to rounding at an exact pitchfork).
    """

    sigma_coefficients: np.ndarray
    a_coefficients: np.ndarray = field(repr=False)
    order: int
    model: object = field(repr=False)
    null_residual: float = 0.0

    @property
    def sigma_coefficient_errors(self):
        """Bounds on the distance of each ``s_k`` from its continuum value.

        From the series of the basis twice as large (:func:`galerkin_rod.
        resolution.estimate_error` of each pair of coefficients), computed on
        first access; NaN for a model without nested modes.
        """
        cached = getattr(self, "_coefficient_errors", None)
        if cached is None:
            d = self.model
            if not hasattr(d, "embed"):
                cached = np.full(self.sigma_coefficients.size, np.nan)
            else:
                fine = branch_series(d.with_modes(2 * d.n_modes), self.order)
                scale = fine.model.residual_scale
                cached = np.array([estimate_error((d.n_modes, 2 * d.n_modes), (a, b), scale)
                                   for a, b in zip(self.sigma_coefficients, fine.sigma_coefficients)])
            object.__setattr__(self, "_coefficient_errors", cached)
        return cached

    @property
    def beta2(self):
        """``beta''(0) = 2 s_2`` (eq. (bpp))."""
        return 2.0 * float(self.sigma_coefficients[2])

    def sigma(self, eta):
        """``sigma(eta)`` from the truncated series (broadcasts over ``eta``)."""
        eta = np.asarray(eta, dtype=float)
        return (eta[..., None] ** np.arange(self.sigma_coefficients.size)) @ self.sigma_coefficients

    def a(self, eta):
        """Coefficient vector ``a(eta)`` from the truncated series.

        A scalar ``eta`` gives shape ``(size,)``; a 1-D array gives ``(len(eta), size)``.
        """
        eta = np.asarray(eta, dtype=float)
        powers = eta[..., None] ** np.arange(self.a_coefficients.shape[0])
        return powers @ self.a_coefficients

    def radius(self):
        """Estimated radius of convergence in eta from the last even sigma coefficients.

        ``sqrt(|s_{2m-2} / s_{2m}|)`` for the largest available ``2m``
        (Cauchy-Hadamard / ratio estimate; a rough guide, not a bound).
        """
        s = self.sigma_coefficients
        m = (len(s) - 1) // 2 * 2
        if m < 4 or s[m] == 0.0:
            return math.inf
        return float(math.sqrt(abs(s[m - 2] / s[m])))

    def validity(self, delta=1e-6):
        """Cochelin's validity range ``(delta |a_1| / |a_order|)^(1/(order-1))``.

        Within it the last term of ``a(eta)`` is below ``delta`` times the
        first; beyond it the truncated series should not be trusted.
        """
        delta = check_scalar("delta", delta, lo=0.0, lo_open=True)
        n1 = np.linalg.norm(self.a_coefficients[1])
        nK = np.linalg.norm(self.a_coefficients[-1])
        if nK == 0.0:
            return math.inf
        return float((delta * n1 / nK) ** (1.0 / (self.order - 1)))


@single_threaded_blas
def branch_series(d, order=DEFAULT_ORDER):
    """Taylor series of the bifurcated branch at the pitchfork, to ``order``.

    Parameters
    ----------
    d : GalerkinRod
        (any discretization with ``density``, ``mu0``, ``field_matrix()``,
        ``straight_pencil()``, ``sigma_c``, ``critical_vector`` and
        ``amplitude_vector``).
    order : int
        Highest power of eta in ``a(eta)``, >= 3 (``s_2`` needs order 3).

    Returns
    -------
    BranchSeries

    Raises
    ------
    ValueError
        On a bad ``order``, or if the bordered matrix is singular
        (non-transversal crossing, eq. (fab)).

    Notes
    -----
    Cost: one inverse of the ``(size + 1)``-square bordered matrix and, per
    order, one batched Cauchy product on the quadrature grid, one load
    ``B^T W`` and one matrix-vector product.
    """
    order = int(check_scalar("order", order, lo=3))
    n = int(d.size)
    sc = float(d.sigma_c())
    c = np.asarray(d.critical_vector(), dtype=float)
    ell = d.amplitude_vector
    ell = np.asarray(ell() if callable(ell) else ell, dtype=float)
    c = c / float(ell @ c)
    H0, H1 = d.straight_pencil()
    Hc = H0 + sc * H1
    H1c = H1 @ c
    K = np.empty((n + 1, n + 1))
    K[:n, :n], K[:n, n], K[n, :n], K[n, n] = Hc, H1c, ell, 0.0
    try:
        Kinv = np.linalg.inv(K)[:, :n]
    except np.linalg.LinAlgError:
        raise ValueError("the bordered matrix [[H_c, H_sigma u_c], [l, 0]] is singular: the "
                         "crossing at sigma_c is not transversal (eq. (fab))") from None
    null_res = float(np.linalg.norm(Hc @ c) / max(np.linalg.norm(Hc), np.finfo(float).tiny))
    B, w = d.field_matrix()               # z = (B a).reshape(3, M); load(r) = B^T (w r)
    BtW = B.T * np.tile(-w, 3)            # minus the load: -B^T W
    if n <= 48:                           # fold the load into the solve (one product per use)
        KL, KR = Kinv @ BtW, np.empty((0, 0))
    else:                                 # large bases: two cheaper products
        KL, KR = np.ascontiguousarray(Kinv), BtW
    plan = d.density._jet_plan(d.mu0)
    A, s = _kernels.series_recursion(order, sc, c, np.ascontiguousarray(B), KL, KR, plan.y0,
                                     plan.Tconv, plan.G, plan.L, plan.R, plan.n_nodes)
    return BranchSeries(s, A, order, d, null_res)
