"""Lyapunov-Schmidt reduction of the modal potential at sigma_c (section 4).

Everything here is computed from the discrete energy of a
:class:`~galerkin_rod.galerkin.GalerkinRod` alone -- its Hessian pencil, its
third and fourth directional derivatives and its L2 Gram matrix -- with no
use of the closed forms of section 4 or appendix B.  It is therefore an
independent route to ``beta''(0)`` (eq. (bpp)) and to ``Upsilon``, ``Psi``
(eq. (Upsi)).

Exactness: at the straight state the derivatives of w are constants, so the
integrands of eqs. (d3E), (d4E), (vaa) are trigonometric polynomials of
degree <= 4 and the trapezoid rule (``M > 4 N``) integrates them exactly;
``u_c`` (degree 1) and ``u~_etaeta`` (degree 2) lie in the Fourier basis for
``n_modes >= 2``.  The reduction is therefore exact up to rounding for every
``n_modes >= 2`` (checked by ``tests/test_reduction.py``).
"""
from __future__ import annotations

import numpy as np
import scipy.linalg

from .pitchfork import Pitchfork

__all__ = ["modal_pitchfork", "second_order_correction"]


def second_order_correction(rod, sigma_c, u_c):
    """Solve eq. (vaa) for ``u~_etaeta`` by a bordered (Lagrange) system.

    ``d^3E[u_c, u_c, v] + d^2E[u~, v] = 0`` for all ``v`` with
    ``<v, u_c> = 0`` and ``<u~, u_c> = 0`` (L2), i.e.

        [ H        G u_c ] [u~]   [-r]
        [ u_c^T G  0     ] [lm] = [ 0],   r = d^3E[u_c, u_c, .].

    The border makes the system regular although ``H = d^2E(0, sigma_c)``
    is singular (its null space is span{u_c}, and ``G u_c`` is not in its
    range).

    Returns
    -------
    u_tilde : ndarray
        Coefficients of ``u~_etaeta``.
    r : ndarray
        ``d^3E(0, sigma_c)[u_c, u_c, .]``.
    info : dict
        ``multiplier`` (``lm = -d3_ccc / <u_c, u_c>``, zero by eq. (b1)) and
        ``residual`` (relative residual of the bordered solve).
    """
    zero = np.zeros(rod.size)
    H = rod.hessian(zero, sigma_c)
    r = rod.d3(zero, sigma_c, u_c, u_c)
    Gc = rod.gram() @ u_c
    K = np.block([[H, Gc[:, None]], [Gc[None, :], np.zeros((1, 1))]])
    rhs = np.concatenate([-r, [0.0]])
    sol = scipy.linalg.solve(K, rhs, assume_a="sym")
    res = np.linalg.norm(K @ sol - rhs) / max(np.linalg.norm(rhs), np.finfo(float).tiny)
    return sol[:-1], r, {"multiplier": float(sol[-1]), "residual": float(res)}


def _paper_coefficients(rod, u_tilde):
    """``Upsilon``, ``Psi`` of eq. (Upsi) from Fourier-Dirichlet coefficients.

    A field ``sum_k a_k sin(2 pi k x) + b_k (1 - cos(2 pi k x))`` has
    ``cos(2 pi k x)`` coefficient ``-b_k``, constant ``sum_k b_k`` and
    ``sin(2 pi k x)`` coefficient ``a_k``.  Returns also the largest
    coefficient outside the span of eq. (Upsi) (zero in exact arithmetic).
    """
    N, n = rod.n_modes, rod.basis.dim
    ax, bx = u_tilde[:N], u_tilde[N:n]
    at, bt = u_tilde[n:n + N], u_tilde[n + N:]
    pad = lambda c: np.concatenate([c, np.zeros(max(0, 2 - len(c)))])
    bx2, at2 = pad(bx), pad(at)
    Upsilon = np.array([-bx2[0], -bx2[1], bx.sum()])
    Psi = np.array([at2[0], at2[1]])
    outside = np.concatenate([ax, bx[2:], at[2:], bt])
    return Upsilon, Psi, float(np.abs(outside).max(initial=0.0))


def modal_pitchfork(rod):
    """Pitchfork coefficients at sigma_c from the modal potential alone.

    Steps (section 4 and appendix A of the paper, in the discrete setting):

    1. ``sigma_c`` and ``u_c``: smallest positive singular point and null
       vector of the pencil ``H0 + sigma H1`` (eqs. (uc), (sigmac), (Nuc)),
       normalised to ``u_c = (sin 2 pi x, kappa (1 - cos 2 pi x))``.
    2. ``f_eta_beta = d^2E_sigma[u_c, u_c]`` (eq. (fab)).
    3. ``d3_ccc = d^3E[u_c, u_c, u_c]`` (zero by eq. (b1)).
    4. ``u~_etaeta`` from eq. (vaa) (:func:`second_order_correction`).
       The paper defines ``u~_etaeta = d^2 u~ / deta dbeta``; the derivation
       (differentiating eq. (eqb3) twice in eta) shows it is
       ``d^2 u~ / deta^2``, which is what is computed.
    5. ``d3 = d^3E[u_c, u_c, u~_etaeta]``, ``d4 = d^4E[u_c, u_c, u_c, u_c]``
       (eq. (d4E)).
    6. ``beta2 = beta''(0) = -(1/3) (d4 + 3 d3) / f_eta_beta`` (eqs. (bpp),
       (faaa)).

    Parameters
    ----------
    rod : GalerkinRod
        ``n_modes >= 2`` (``u~_etaeta`` has wavenumber 2).

    Returns
    -------
    Pitchfork
        With ``source="modal"``; ``details`` holds ``n_modes``, ``surface``,
        ``mu0``, the coefficient vectors ``u_c`` and ``u_tilde``, the null
        residual, the bordered-solve residual and multiplier, ``<u~, u_c>``
        and the largest coefficient of ``u~_etaeta`` outside eq. (Upsi).

    Raises
    ------
    ValueError
        If ``rod.n_modes < 2``, if there is no positive critical value, or if
        ``f_eta_beta = 0`` (no transversal crossing, eq. (fab)).
    """
    if rod.n_modes < 2:
        raise ValueError(f"rod.n_modes = {rod.n_modes} is outside the allowed range [2, inf) "
                         "for the reduction: u~_etaeta has wavenumber 2")
    sigma_c = rod.sigma_c()
    if not np.isfinite(sigma_c):
        raise ValueError("the straight state has no positive critical imbalance")
    u_c = rod.critical_vector()
    zero = np.zeros(rod.size)
    f_eta_beta = float(u_c @ rod.hessian_sigma(zero) @ u_c)
    if f_eta_beta == 0.0:
        raise ValueError("f_eta_beta = d^2E_sigma[u_c, u_c] = 0: the crossing at sigma_c is "
                         "not transversal, eq. (fab) fails")
    u_tilde, r, info = second_order_correction(rod, sigma_c, u_c)
    d3_ccc = float(r @ u_c)
    d3 = float(r @ u_tilde)
    d4 = rod.d4(zero, sigma_c, u_c, u_c, u_c, u_c)
    beta2 = -(d4 + 3.0 * d3) / (3.0 * f_eta_beta)
    Upsilon, Psi, outside = _paper_coefficients(rod, u_tilde)
    G = rod.gram()
    H = rod.hessian(zero, sigma_c)
    details = {
        "n_modes": rod.n_modes,
        "surface": rod.surface,
        "mu0": rod.mu0,
        "u_c": u_c,
        "u_tilde": u_tilde,
        "null_residual": float(np.linalg.norm(H @ u_c) / np.linalg.norm(H)),
        "bordered_residual": info["residual"],
        "multiplier": info["multiplier"],
        "orthogonality": float(u_tilde @ G @ u_c),
        "outside_span": outside,
    }
    return Pitchfork(beta2=float(beta2), Psi=Psi, Upsilon=Upsilon, sigma_c=sigma_c,
                     kappa=rod.kappa(), f_eta_beta=f_eta_beta, d3=d3, d4=d4, d3_ccc=d3_ccc,
                     source="modal", details=details)
