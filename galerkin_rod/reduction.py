"""Lyapunov-Schmidt reduction at sigma_c (section 4), for every discretisation.

Everything here is computed from the discrete energy of a rod that follows
the discretisation protocol (:class:`galerkin_rod.problem.Discretization`:
:class:`~galerkin_rod.rods.GalerkinRod`,
:class:`~galerkin_rod.rods.FiniteDifferenceRod`) alone -- its
Hessian pencil, its third and fourth directional derivatives, its amplitude
functional and its fields -- with no use of the closed forms of section 4 or
appendix B.  It is therefore an independent route to ``beta''(0)``
(eq. (bpp)) and to ``Upsilon``, ``Psi`` (eq. (Upsi)).

Linear algebra: a rod that offers ``hessian_sparse`` (finite differences,
banded) is reduced with sparse matrices and one sparse LU of the bordered
system (O(n)); otherwise the dense ``hessian`` and ``hessian_sigma`` are used.

Exactness (Galerkin): at the straight state the derivatives of w are
constants, so the integrands of eqs. (d3E), (d4E), (vaa) are trigonometric
polynomials of degree <= 4 and the trapezoid rule (``M > 4 N``) integrates
them exactly; ``u_c`` (degree 1) and ``u~_etaeta`` (degree 2) lie in the
Fourier basis for ``n_modes >= 2``.  The reduction is therefore exact up to
rounding for every ``n_modes >= 2`` (checked by ``tests/test_reduction.py``).
Finite differences give the discrete branch's coefficients, ``O(h^2)`` from
the continuum ones (``tests/test_finite_differences.py``).
"""
from __future__ import annotations

import numpy as np
import scipy.linalg

from .pitchfork import Pitchfork

__all__ = ["lyapunov_schmidt", "modal_pitchfork", "second_order_correction"]

_TWO_PI = 2.0 * np.pi


def _hessian(rod, a, sigma, sigma_part=False):
    """``d^2E`` (or ``d^2E_sigma``), sparse if the rod offers it, else dense."""
    sparse = getattr(rod, "hessian_sparse", None)
    if sparse is not None:
        return sparse(a, sigma, sigma_part=sigma_part)
    return rod.hessian_sigma(a) if sigma_part else rod.hessian(a, sigma)


def _norm(H):
    if isinstance(H, np.ndarray):
        return float(np.linalg.norm(H))
    from scipy.sparse.linalg import norm
    return float(norm(H))


def second_order_correction(rod, sigma_c, u_c):
    """Solve eq. (vaa) for ``u~_etaeta``: a singular symmetric system with a side condition.

    ``d^3E[u_c, u_c, v] + d^2E[u~, v] = 0`` for all ``v`` with zero amplitude,
    and ``u~`` of zero amplitude, ``l . u~ = 0`` with ``l = rod.amplitude_vector()``
    (``<u~, u_c> = 0`` of eq. (vaa): ``eta = <u, u_c>/<u_c, u_c>``, decomposition
    (decomp)); as a bordered (Lagrange) system

        [ H    l ] [u~]   [-r]
        [ l^T  0 ] [lm] = [ 0],   r = d^3E[u_c, u_c, .],

    regular although ``H = d^2E(0, sigma_c)`` is singular (null space
    span{u_c}, ``l . u_c = 1``).  It is solved by deflation, which keeps the
    band of a banded ``H``: ``lm = -(u_c . r) / (l . u_c)`` (``= -d3_ccc``,
    zero by eq. (b1)); ``H u = -(r + lm l)``, consistent since ``H`` is
    symmetric, is solved with the row and column of the largest entry of
    ``u_c`` deleted (regular for a simple null vector: dense
    ``scipy.linalg.solve``, or one sparse LU for a rod with
    ``hessian_sparse``, O(n) for finite differences); finally ``u~ = u -
    (l . u) u_c / (l . u_c)``.

    Returns
    -------
    u_tilde : ndarray
        Coefficients of ``u~_etaeta``.
    r : ndarray
        ``d^3E(0, sigma_c)[u_c, u_c, .]``.
    info : dict
        ``multiplier`` ``lm``, ``residual`` (relative residual of the
        bordered system above) and ``null_residual`` ``|H u_c| / |H|``.
    """
    zero = np.zeros(rod.size)
    H = _hessian(rod, zero, sigma_c)
    r = rod.d3(zero, sigma_c, u_c, u_c)
    ell = rod.amplitude_vector()
    lc = float(ell @ u_c)
    lm = -float(u_c @ r) / lc
    rhs = -(r + lm * ell)
    k = int(np.argmax(np.abs(u_c)))
    keep = np.flatnonzero(np.arange(rod.size) != k)
    u = np.zeros(rod.size)
    if isinstance(H, np.ndarray):
        u[keep] = scipy.linalg.solve(H[np.ix_(keep, keep)], rhs[keep], assume_a="sym")
    else:
        from scipy.sparse.linalg import spsolve
        Hk = H.tocsr()[keep][:, keep].tocsc()
        u[keep] = spsolve(Hk, rhs[keep])
    u -= (ell @ u) / lc * u_c
    res = np.concatenate([H @ u + lm * ell + r, [ell @ u]])
    res = float(np.linalg.norm(res) / max(np.linalg.norm(r), np.finfo(float).tiny))
    null = float(np.linalg.norm(H @ u_c) / _norm(H))
    return u, r, {"multiplier": lm, "residual": res, "null_residual": null}


def _paper_coefficients(rod, u_tilde):
    """``Upsilon``, ``Psi`` of eq. (Upsi) from the fields of ``u~_etaeta``.

    ``xi = mu - mu0`` and ``theta`` of ``rod.fields(u_tilde)`` (the rod's own
    points: quadrature grid, nodes) are fitted by least squares with
    ``Upsilon . (cos 2 pi x, cos 4 pi x, 1)`` and ``Psi . (sin 2 pi x,
    sin 4 pi x)``.  Returns also the largest deviation of the fields from
    that span (rounding for Galerkin, where the span is exact; the
    discretisation error for finite differences).
    """
    f = rod.fields(u_tilde)
    x = f.x
    xi, th = f.mu - rod.mu0, f.theta
    c2, c4, s2, s4 = (np.cos(_TWO_PI * x), np.cos(2 * _TWO_PI * x), np.sin(_TWO_PI * x),
                      np.sin(2 * _TWO_PI * x))
    Ax = np.column_stack([c2, c4, np.ones_like(x)])
    At = np.column_stack([s2, s4])
    Upsilon = np.linalg.lstsq(Ax, xi, rcond=None)[0]
    Psi = np.linalg.lstsq(At, th, rcond=None)[0]
    outside = max(float(np.abs(Ax @ Upsilon - xi).max(initial=0.0)),
                  float(np.abs(At @ Psi - th).max(initial=0.0)))
    return Upsilon, Psi, outside


def lyapunov_schmidt(rod, source="modal"):
    """Pitchfork coefficients at sigma_c of any discretised rod, from its energy alone.

    Steps (section 4 and appendix A of the paper, in the discrete setting):

    1. ``sigma_c`` and ``u_c``: ``rod.sigma_c()`` and ``rod.critical_vector()``,
       the smallest positive singular point and null vector of the pencil
       ``H0 + sigma H1`` (eqs. (uc), (sigmac), (Nuc)), scaled to amplitude 1
       (``rod.amplitude(u_c) = 1``, decomposition (decomp)).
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
    7. ``Upsilon``, ``Psi`` (eq. (Upsi)) fitted to the fields of
       ``u~_etaeta``.

    ``beta2`` and ``d3`` do not depend on the complement chosen for
    ``u~_etaeta`` (another one adds a multiple of ``u_c``, and ``r . u_c =
    d3_ccc = 0``), so the amplitude functional of each discretisation serves.

    Parameters
    ----------
    rod : galerkin_rod.problem.Discretization
        Uses ``size``, ``sigma_c``, ``critical_vector``, ``hessian`` (or
        ``hessian_sparse``), ``hessian_sigma``, ``d3``, ``d4``,
        ``amplitude_vector``, ``fields``, ``mu0``, ``kappa``, ``surface``.
    source : str
        The ``Pitchfork.source`` label.

    Returns
    -------
    Pitchfork
        ``details`` holds ``discretization`` (the class name), ``n_modes``
        and ``n_cells`` (None where they do not apply), ``surface``, ``mu0``,
        ``u_c``, ``u_tilde``, the null residual ``|H u_c| / |H|``, the
        bordered-solve residual and multiplier, ``orthogonality`` (the
        amplitude of ``u~_etaeta``, zero) and ``outside_span`` (the largest
        deviation of the fields of ``u~_etaeta`` from the span of eq. (Upsi)).

    Raises
    ------
    ValueError
        If there is no positive critical value, or if ``f_eta_beta = 0``
        (no transversal crossing, eq. (fab)).
    """
    sigma_c = rod.sigma_c()
    if not np.isfinite(sigma_c):
        raise ValueError("the straight state has no positive critical imbalance")
    u_c = rod.critical_vector()
    zero = np.zeros(rod.size)
    f_eta_beta = float(u_c @ (_hessian(rod, zero, 0.0, sigma_part=True) @ u_c))
    if f_eta_beta == 0.0:
        raise ValueError("f_eta_beta = d^2E_sigma[u_c, u_c] = 0: the crossing at sigma_c is "
                         "not transversal, eq. (fab) fails")
    u_tilde, r, info = second_order_correction(rod, sigma_c, u_c)
    d3_ccc = float(r @ u_c)
    d3 = float(r @ u_tilde)
    d4 = rod.d4(zero, sigma_c, u_c, u_c, u_c, u_c)
    beta2 = -(d4 + 3.0 * d3) / (3.0 * f_eta_beta)
    Upsilon, Psi, outside = _paper_coefficients(rod, u_tilde)
    details = {
        "discretization": type(rod).__name__,
        "n_modes": getattr(rod, "n_modes", None),
        "n_cells": getattr(rod, "n_cells", None),
        "surface": rod.surface,
        "mu0": rod.mu0,
        "u_c": u_c,
        "u_tilde": u_tilde,
        "null_residual": info["null_residual"],
        "bordered_residual": info["residual"],
        "multiplier": info["multiplier"],
        "orthogonality": float(rod.amplitude_vector() @ u_tilde),
        "outside_span": outside,
    }
    return Pitchfork(beta2=float(beta2), Psi=Psi, Upsilon=Upsilon, sigma_c=sigma_c,
                     kappa=rod.kappa(), f_eta_beta=f_eta_beta, d3=d3, d4=d4, d3_ccc=d3_ccc,
                     source=source, details=details)


def modal_pitchfork(rod):
    """:func:`lyapunov_schmidt` of a :class:`~galerkin_rod.rods.GalerkinRod` (``source="modal"``).

    Exact up to rounding for every ``n_modes >= 2`` (module doc).

    Raises
    ------
    ValueError
        If ``rod.n_modes < 2`` (``u~_etaeta`` has wavenumber 2), and as
        :func:`lyapunov_schmidt`.
    """
    if rod.n_modes < 2:
        raise ValueError(f"rod.n_modes = {rod.n_modes} is outside the allowed range [2, inf) "
                         "for the reduction: u~_etaeta has wavenumber 2")
    return lyapunov_schmidt(rod, "modal")
