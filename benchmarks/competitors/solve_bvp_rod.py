"""Competitor: the branch a user would compute with ``scipy.integrate.solve_bvp``.

Not library API.  This is what a user without ``galerkin_rod``'s Galerkin and
continuation layers would write: the strong form of the equilibrium
equations, solved by scipy's 4th-order collocation with natural-parameter
continuation in the amplitude eta.  It evaluates the model only through
:class:`galerkin_rod.energy.EnergyDensity` (no re-typed copy of w).

The boundary-value problem
--------------------------
Stationarity of ``E = int_0^1 w(mu, mu', theta') dx`` (eq. (2), w free of
theta) gives ``(w_p)' = w_mu`` and ``(w_q)' = 0``; expanding the derivatives,

    [[w_pp, w_pq], [w_qp, w_qq]] (p', q') = (w_mu - w_pmu p,  -w_qmu p),

with ``p = mu'`` and ``q = theta'``; the matrix is the Legendre matrix
(invertible while the problem is elliptic).  First-order system for
``y = (mu, p, theta, q, z)``:

    mu' = p,  theta' = q,  (p', q') as above,
    z'  = (mu - mu0) sin(2 pi x) + theta kappa (1 - cos 2 pi x),

with the unknown parameter sigma and six conditions

    mu(0) = mu(1) = mu0,  theta(0) = theta(1) = 0,  z(0) = 0,
    z(1) = eta <u_c, u_c>,   <u_c, u_c> = 1/2 + 3 kappa^2 / 2,

the last fixing the Lyapunov-Schmidt amplitude
``eta = <u, u_c> / <u_c, u_c>`` (decomposition (decomp), mode (Nuc)).

Continuation
------------
Natural parameter in eta (``etas`` in increasing order), each solve started
from the previous solution (mesh, states and sigma); the first from the
critical mode ``eta u_c`` with ``sigma = sigma_c + beta2 eta^2 / 2``
(eq. (bpp); ``beta2`` from :func:`galerkin_rod.pitchfork.pitchfork`).
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import solve_bvp

from galerkin_rod.analytic import critical_mode
from galerkin_rod.energy import EnergyDensity
from galerkin_rod.params import check_scalar
from galerkin_rod.pitchfork import pitchfork

__all__ = ["BVPRod", "BVPPoint", "BVPBranch", "BVPError"]

_TWO_PI = 2.0 * math.pi
# Multi-indices (slots 0 = mu, 1 = p, 2 = q) evaluated in one batched call.
_RHS_IX = ((0,), (1, 1), (1, 2), (2, 2), (0, 1), (0, 2))
_THIRD_IX = ((0, 0, 1), (0, 0, 2), (0, 1, 1), (0, 1, 2), (0, 2, 2),
             (1, 1, 1), (1, 1, 2), (1, 2, 2), (2, 2, 2))
_JAC_IX = _RHS_IX + ((0, 0),) + _THIRD_IX


class BVPError(RuntimeError):
    """solve_bvp did not converge at ``eta``; ``status`` and ``message`` are scipy's."""

    def __init__(self, eta, status, message):
        super().__init__(f"solve_bvp failed at eta = {eta:.6g}: status {status} ({message})")
        self.eta, self.status, self.message = eta, status, message


@dataclass(frozen=True)
class BVPPoint:
    """One converged point of the branch: ``sigma`` at amplitude ``eta``.

    Attributes
    ----------
    eta, sigma : float
    n_nodes : int
        Final collocation mesh size.
    max_rms_residual : float
        scipy's relative collocation residual (``< tol`` when converged).
    x, y : ndarray
        Final mesh and states ``(mu, p, theta, q, z)`` on it.
    """

    eta: float
    sigma: float
    n_nodes: int
    max_rms_residual: float
    x: np.ndarray = field(repr=False)
    y: np.ndarray = field(repr=False)


@dataclass(frozen=True)
class BVPBranch:
    """Points of a natural-parameter continuation and its wall time [s]."""

    points: tuple
    seconds: float

    def sigma_at(self, eta):
        """sigma at a computed eta (exact match to 1e-12)."""
        for pt in self.points:
            if abs(pt.eta - eta) < 1e-12:
                return pt.sigma
        raise KeyError(f"eta = {eta} was not one of the continuation steps")


class BVPRod:
    """The rod's Euler-Lagrange BVP for ``scipy.integrate.solve_bvp``.

    Parameters
    ----------
    params : galerkin_rod.Params
    surface : {"truncated", "exact"}
        Energy model (:class:`~galerkin_rod.energy.EnergyDensity`).
    analytic_jacobian : bool
        Pass ``fun_jac`` and ``bc_jac`` (third derivatives of w) to
        solve_bvp; otherwise scipy differences ``fun`` itself.
    """

    def __init__(self, params, surface="truncated", analytic_jacobian=True):
        self.density = EnergyDensity(params, surface)
        cm = critical_mode(params)
        self.params, self.mu0, self.kappa = params, cm.mu0, cm.kappa
        self.sigma_c, self.norm2 = cm.sigma_c, cm.norm2
        self.beta2 = float(pitchfork(params).beta2)
        self.analytic_jacobian = bool(analytic_jacobian)

    # -- the ODE ------------------------------------------------------------
    def _weights(self, x):
        return np.sin(_TWO_PI * x), self.kappa * (1.0 - np.cos(_TWO_PI * x))

    def fun(self, x, y, p):
        """Right-hand side ``y' = f(x, y, sigma)``, shape (5, m)."""
        mu, mp, th, q = y[0], y[1], y[2], y[3]
        w_m, w_pp, w_pq, w_qq, w_mp, w_mq = self.density.partials(mu, mp, q, p[0], _RHS_IX)
        r1, r2 = w_m - w_mp * mp, -w_mq * mp
        det = w_pp * w_qq - w_pq * w_pq
        s, c = self._weights(x)
        return np.vstack((mp, (w_qq * r1 - w_pq * r2) / det, q, (w_pp * r2 - w_pq * r1) / det,
                          (mu - self.mu0) * s + th * c))

    def fun_jac(self, x, y, p):
        """``(df/dy, df/dsigma)``, shapes (5, 5, m) and (5, 1, m)."""
        mu, mp, q, sig = y[0], y[1], y[3], p[0]
        d = dict(zip(_JAC_IX, self.density.partials(mu, mp, q, sig, _JAC_IX)))
        d1 = dict(zip(_RHS_IX, self.density.partials(mu, mp, q, sig, _RHS_IX, sigma_part=True)))
        det = d[(1, 1)] * d[(2, 2)] - d[(1, 2)] ** 2
        Li = np.array([[d[(2, 2)], -d[(1, 2)]], [-d[(1, 2)], d[(1, 1)]]]) / det
        r = np.array([d[(0,)] - d[(0, 1)] * mp, -d[(0, 2)] * mp])
        f = np.einsum("ijm,jm->im", Li, r)

        def dL(s):  # derivative of the Legendre matrix along slot s
            ix = lambda a, b: tuple(sorted((s, a, b)))
            return np.array([[d[ix(1, 1)], d[ix(1, 2)]], [d[ix(1, 2)], d[ix(2, 2)]]])

        dr = {0: np.array([d[(0, 0)] - d[(0, 0, 1)] * mp, -d[(0, 0, 2)] * mp]),
              1: np.array([-d[(0, 1, 1)] * mp, -d[(0, 1, 2)] * mp - d[(0, 2)]]),
              2: np.array([d[(0, 2)] - d[(0, 1, 2)] * mp, -d[(0, 2, 2)] * mp])}
        m = x.size
        J = np.zeros((5, 5, m))
        J[0, 1] = J[2, 3] = 1.0
        for slot, col in ((0, 0), (1, 1), (2, 3)):
            rhs = dr[slot] - np.einsum("ijm,jm->im", dL(slot), f)
            J[1:4:2, col] = np.einsum("ijm,jm->im", Li, rhs)
        J[4, 0], J[4, 2] = self._weights(x)
        L1 = np.array([[d1[(1, 1)], d1[(1, 2)]], [d1[(1, 2)], d1[(2, 2)]]])
        r1 = np.array([d1[(0,)] - d1[(0, 1)] * mp, -d1[(0, 2)] * mp])
        Js = np.zeros((5, 1, m))
        Js[1:4:2, 0] = np.einsum("ijm,jm->im", Li, r1 - np.einsum("ijm,jm->im", L1, f))
        return J, Js

    def bc(self, ya, yb, p, eta):
        """The six boundary conditions (Dirichlet ends and the amplitude)."""
        return np.array([ya[0] - self.mu0, yb[0] - self.mu0, ya[2], yb[2], ya[4],
                         yb[4] - eta * self.norm2])

    @staticmethod
    def bc_jac(ya, yb, p):
        """``(dbc/dya, dbc/dyb, dbc/dsigma)`` (constant)."""
        A, B = np.zeros((6, 5)), np.zeros((6, 5))
        A[0, 0] = B[1, 0] = A[2, 2] = B[3, 2] = A[4, 4] = B[5, 4] = 1.0
        return A, B, np.zeros((6, 1))

    # -- guesses and continuation ------------------------------------------
    def critical_guess(self, eta, n_nodes):
        """``eta u_c`` on a uniform mesh, sigma from eq. (bpp); returns (x, y, [sigma])."""
        x = np.linspace(0.0, 1.0, int(n_nodes))
        s, c = self._weights(x)
        k, w = self.kappa, _TWO_PI
        # z(x) = eta int_0^x (sin^2 + kappa^2 (1 - cos)^2), in closed form
        z = eta * (x / 2 - np.sin(2 * w * x) / (4 * w)
                   + k * k * (1.5 * x - 2 * np.sin(w * x) / w + np.sin(2 * w * x) / (4 * w)))
        y = np.vstack((self.mu0 + eta * s, eta * w * np.cos(w * x), eta * c,
                       eta * k * w * np.sin(w * x), z))
        return x, y, np.array([self.sigma_c + 0.5 * self.beta2 * eta * eta])

    def solve(self, eta, x, y, p, tol=1e-6, max_nodes=200_000):
        """One solve_bvp call at amplitude ``eta`` from the guess ``(x, y, p)``.

        Raises
        ------
        BVPError
            If scipy reports failure (never returns an unconverged point).
        """
        eta = check_scalar("eta", eta)
        tol = check_scalar("tol", tol, lo=0.0, lo_open=True)
        kw = dict(fun_jac=self.fun_jac, bc_jac=self.bc_jac) if self.analytic_jacobian else {}
        sol = solve_bvp(self.fun, lambda ya, yb, pp: self.bc(ya, yb, pp, eta), x, y, p=p,
                        tol=tol, max_nodes=max_nodes, **kw)
        if not sol.success:
            raise BVPError(eta, sol.status, sol.message)
        return sol

    def branch(self, etas, tol=1e-6, n_nodes=21, max_nodes=200_000, remesh=False):
        """Natural-parameter continuation through increasing ``etas``.

        Parameters
        ----------
        etas : sequence of float
            Amplitudes, each solve started from the previous solution.
        tol : float
            solve_bvp's relative residual tolerance (``bc_tol`` = tol too).
        n_nodes : int
            Uniform initial mesh of the first solve.
        remesh : bool
            False: start each solve on the previous final mesh (solve_bvp
            only ever adds nodes, so the mesh keeps growing); True: start on
            the uniform ``n_nodes`` mesh, the previous solution interpolated
            onto it (``sol.sol``).

        Returns
        -------
        BVPBranch
            With the wall time of the whole continuation (incl. the guess).
        """
        t0 = time.perf_counter()
        etas = [float(e) for e in etas]
        x, y, p = self.critical_guess(etas[0], n_nodes)
        pts = []
        for eta in etas:
            sol = self.solve(eta, x, y, p, tol=tol, max_nodes=max_nodes)
            x, y, p = sol.x, sol.y, sol.p
            pts.append(BVPPoint(eta, float(p[0]), x.size, float(np.max(sol.rms_residuals)), x, y))
            if remesh:
                x = np.linspace(0.0, 1.0, int(n_nodes))
                y = sol.sol(x)
        return BVPBranch(tuple(pts), time.perf_counter() - t0)
