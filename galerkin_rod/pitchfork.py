"""Pitchfork (Lyapunov-Schmidt) coefficients of section 4 and appendix B.

The result type :class:`Pitchfork` is shared by the closed forms (this
module) and the modal reduction (:mod:`galerkin_rod.reduction`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .analytic import critical_mode, sigma_c, stiffnesses
from .params import check_array, check_flag

__all__ = ["Pitchfork", "pitchfork", "pitchfork_coefficients", "beta2", "gamma_lambda",
           "xi_coefficients", "upsilon1_closed_form", "PRINTED_READINGS"]


@dataclass(frozen=True)
class Pitchfork:
    """Coefficients of the reduced equation f(eta, beta) = 0 at sigma_c.

    Normalisation of the paper: ``u_c = (sin 2 pi x, kappa (1 - cos 2 pi x))``
    and ``u~_etaeta`` L2-orthogonal to ``u_c``.

    Attributes
    ----------
    beta2 : float
        ``beta''(0)`` of eq. (bpp): ``sigma ~ sigma_c + beta2 eta^2 / 2``.
    Psi : ndarray, shape (2,)
        ``theta_etaeta = Psi[0] sin 2 pi x + Psi[1] sin 4 pi x`` (eq. (Upsi)).
    Upsilon : ndarray, shape (3,)
        ``xi_etaeta = Upsilon[0] cos 2 pi x + Upsilon[1] cos 4 pi x + Upsilon[2]``.
    sigma_c, kappa : float
        eqs. (sigmac), (K).
    f_eta_beta : float
        ``d^2 E_sigma[u_c, u_c]``, eq. (fab).
    d3 : float
        ``d^3 E[u_c, u_c, u~_etaeta]``.
    d4 : float
        ``d^4 E[u_c, u_c, u_c, u_c]``, eq. (d4E).
    d3_ccc : float
        ``d^3 E[u_c, u_c, u_c]`` (zero by eq. (b1)).
    source : str
        Which route produced the numbers.
    details : dict
        Intermediate quantities (Gamma, Lambda, Xi, ... where applicable).
    """

    beta2: float
    Psi: np.ndarray
    Upsilon: np.ndarray
    sigma_c: float
    kappa: float
    f_eta_beta: float
    d3: float
    d4: float
    d3_ccc: float = 0.0
    source: str = ""
    details: dict = field(default_factory=dict, repr=False)


# ---------------------------------------------------------------------------
# The analytic Lyapunov-Schmidt chain of section 4 and appendix B
# ---------------------------------------------------------------------------
#
# Every function below broadcasts over numpy arrays, so the same code serves
# the scalar API ``pitchfork(params)`` and the parameter scans
# (``pitchfork_coefficients`` / ``beta2``).  ``printed=True`` evaluates each
# formula exactly as printed in the paper; ``printed=False`` uses the
# corrected formulas.  What is wrong in print, and how it was found, is in
# ``docs/errata.md`` (derivation: ``validation/derive_pitchfork.py``; checks:
# ``tests/test_pitchfork_closed_form.py``).

_PI = math.pi

#: Readings chosen where a printed formula is ill-formed (``printed=True``).
PRINTED_READINGS = {
    "Upsilon2": 'the symbol "C_1" is read as C11 and the stray comma after the first '
                "product is dropped, so the two printed terms are added with their printed signs",
    "Upsilon1": "evaluated literally, including 16 pi^3 sigma_c C13 C22 C33 (2 Xi3 + 2 Xi2) "
                "and -2 pi sigma_c^3 C13^2 Xi2",
    "betas": "evaluated literally, including the last term -4 Gamma4 Psi2 (no kappa)",
    "d3": "the display before (betas) (repeated at the end of appendix B), evaluated literally",
    "sigma_c": "the empty \\frac{}{} in the second explicit sigma_c expression is ignored",
}


def gamma_lambda(eps, alpha, gamma, mu0, sigma_c):
    """Third and fourth derivatives of w at the straight state, eqs. (d3w), (d4w).

    Parameters
    ----------
    eps, alpha, gamma : array_like
        Dimensionless parameters (eq. (const)).
    mu0 : array_like
        Straight-state stretch, eq. (mu0).
    sigma_c : array_like
        Imbalance at which Gamma3 and Lambda3 are evaluated.

    Returns
    -------
    dict
        ``Gamma1 = w_111``, ``Gamma2 = w_221``, ``Gamma3 = w_223``,
        ``Gamma4 = w_331``, ``Lambda1 = w_1111``, ``Lambda2 = w_1133``,
        ``Lambda3 = w_2213`` at ``(mu0, 0, 0)`` (slots 1 = mu, 2 = mu',
        3 = theta').  The printed formulas are right (checked against
        :meth:`galerkin_rod.EnergyDensity.partial` in the tests).
    """
    A = 4.0 - 3.0 * alpha
    return {
        "Gamma1": -6.0 / mu0**5 * (eps * (4.0 - A * mu0) + gamma * mu0),
        "Gamma2": eps**2 * gamma / 4.0 + 0.0 * mu0,
        "Gamma3": -sigma_c * gamma * eps**3 * mu0**3 / 8.0,
        "Gamma4": eps**3 * mu0 / 3.0,
        "Lambda1": 24.0 / mu0**6 * (eps * (5.0 - A * mu0) + gamma * mu0),
        "Lambda2": eps**3 / 3.0 + 0.0 * mu0,
        "Lambda3": -3.0 * gamma * eps**3 * mu0**2 / 8.0 * sigma_c,
    }


def xi_coefficients(G, kappa):
    """Xi1..Xi3 of appendix B: ``d^3E[u_c,u_c,v] = int (Xi1 + Xi2 sin^2 2pi x) xi + Xi3 sin(4 pi x) theta``.

    Parameters
    ----------
    G : dict
        ``Gamma1..Gamma4`` from :func:`gamma_lambda`.
    kappa : array_like
        eq. (K).
    """
    p = _PI
    return {
        "Xi1": -4.0 * p**2 * (G["Gamma2"] + 4.0 * kappa * p * G["Gamma3"]),
        "Xi2": (G["Gamma1"] + 12.0 * p**2 * G["Gamma2"] + 32.0 * kappa * p**3 * G["Gamma3"]
                + 4.0 * kappa**2 * p**2 * G["Gamma4"]),
        "Xi3": 8.0 * p**2 * (p * G["Gamma3"] - kappa * G["Gamma4"]),
    }


def _phi(C11, C13, C22, C33, sc, X, printed):
    """k and Phi1..Phi5 of appendix B (Phi3 corrected unless ``printed``)."""
    p = _PI
    X1, X2, X3 = X["Xi1"], X["Xi2"], X["Xi3"]
    k = -(C11 * X3 + 2.0 * p * (8.0 * p * C22 * X3 + sc * C13 * X2)) / (192.0 * p**4 * C22 * C33)
    Phi1 = -(2.0 * p * sc * C13 - 8.0 * p**3 * C22 * C33 / (C13 * sc)) / C11
    Phi2 = -1.0 / (48.0 * p**3 * sc * C11 * C13 * C22 * C33) * (
        2.0 * p * (8.0 * p * C22 * X3 + C13 * X2 * sc) * (4.0 * p**2 * C22 * C33 - C13**2 * sc**2)
        + C11 * X3 * (16.0 * p**2 * C22 * C33 - C13**2 * sc**2))
    if printed:
        Phi3 = -2.0 / (C11 * C33 * sc) * (4.0 * p**3 * C22 * C33 - p * C13**2 * sc**2)
    else:
        Phi3 = -Phi1      # the C33 of the printed denominator is C13
    Phi4 = -C13 / C11 * sc
    Phi5 = -(2.0 * X1 + X2) / (2.0 * C11)
    return {"k": k, "Phi1": Phi1, "Phi2": Phi2, "Phi3": Phi3, "Phi4": Phi4, "Phi5": Phi5}


def _solve_sys(P, kappa):
    """Solve (sys) with the orthogonality condition for b1..b4.

    ``b1 + b4 = 0`` and ``b1 + b3 + b4 = 0`` give ``b3 = 0``, ``b4 = -b1``;
    orthogonality then reads ``b1 (Phi3 - 3 kappa) / 2 = 0``, so ``b1 = 0``:
    corrected, ``Phi3 = -1/kappa`` and ``-1/kappa = 3 kappa`` has no real
    solution; as printed, ``Phi3 = 2 pi / sigma_c > 0 > 3 kappa``.  Finally
    ``b2 = -(Phi2 + Phi5) / Phi1``.
    """
    zero = np.zeros(np.shape(kappa))
    return {"b1": zero, "b2": -(P["Phi2"] + P["Phi5"]) / P["Phi1"], "b3": zero, "b4": zero}


def _upsilon_psi_printed(C11, C13, C22, C33, sc, X, P):
    """Psi1, Psi2, Upsilon1..3 exactly as printed in eq. (Upsi) (see PRINTED_READINGS)."""
    p = _PI
    X1, X2, X3 = X["Xi1"], X["Xi2"], X["Xi3"]
    D = 4.0 * p**2 * C22 * C33 - C13**2 * sc**2
    Psi1 = (1.0 / (96.0 * p**4)) * ((C11 + 16.0 * p**2 * C22) / (C22 * C33) * X3
                                    + 2.0 * p * C13 * sc / (C22 * C33) * X2
                                    + 12.0 * p**2 * (C11 * X3 + 2.0 * C13 * p * sc * (2.0 * X1 + X2)) / D)
    den = 48.0 * p**3 * sc * C11 * C13 * C22 * C33
    Ups1 = (16.0 * C22 * C33 * p**2 * (C11 + 4.0 * C22 * p**2) * X3
            + 16.0 * p**3 * sc * C13 * C22 * C33 * (2.0 * X3 + 2.0 * X2)
            - C13**2 * sc**2 * (C11 + 16.0 * p**2 * C22) * X3 - 2.0 * p * sc**3 * C13**2 * X2) / den
    Ups2 = (C11 * X3 * (C13**2 * sc**2 - 16.0 * p**2 * C22 * C33)
            - 2.0 * p * (8.0 * p * C22 * X3 + sc * C13 * X2) * D) / den
    Ups3 = (2.0 * X1 + X2) / (2.0 * C11)
    return {"Psi1": Psi1, "Psi2": P["k"], "Upsilon1": Ups1, "Upsilon2": Ups2, "Upsilon3": Ups3}


def _upsilon_psi_corrected(P, b):
    """Psi, Upsilon from the solution of (sys): eq. (Upsi) corrected."""
    Ups2 = P["Phi2"]
    Ups3 = P["Phi5"]                # printed with the opposite sign
    Ups1 = b["b2"] * P["Phi1"]      # = -(Phi2 + Phi5): xi_etaeta(0) = 0
    return {"Psi1": b["b2"], "Psi2": P["k"], "Upsilon1": Ups1, "Upsilon2": Ups2, "Upsilon3": Ups3}


def upsilon1_closed_form(C11, C13, C22, C33, sigma_c, X):
    """Corrected closed form of Upsilon1 in eq. (Upsi).

    As printed, but with ``(3 Xi1 + 2 Xi2)`` for ``(2 Xi3 + 2 Xi2)`` and
    ``sigma_c^3 C13^3`` for ``sigma_c^3 C13^2``; equals ``-(Upsilon2 + Upsilon3)``.
    """
    p, sc = _PI, sigma_c
    X1, X2, X3 = X["Xi1"], X["Xi2"], X["Xi3"]
    den = 48.0 * p**3 * sc * C11 * C13 * C22 * C33
    return (16.0 * C22 * C33 * p**2 * (C11 + 4.0 * C22 * p**2) * X3
            + 16.0 * p**3 * sc * C13 * C22 * C33 * (3.0 * X1 + 2.0 * X2)
            - C13**2 * sc**2 * (C11 + 16.0 * p**2 * C22) * X3 - 2.0 * p * sc**3 * C13**3 * X2) / den


def _d3(G, X, U, kappa, printed):
    """``d^3E[u_c, u_c, u~_etaeta]`` (display before eq. (betas))."""
    p = _PI
    Y1, Y2, Y3, Q2 = U["Upsilon1"], U["Upsilon2"], U["Upsilon3"], U["Psi2"]
    if printed:
        return -0.25 * G["Gamma1"] * (Y1 - 2.0 * Y3) + p * (G["Gamma3"] * Q2 + p * G["Gamma2"] * (Y2 + 2.0 * Y3))
    # int (Xi1 + Xi2 sin^2) xi + Xi3 sin(4 pi x) theta dx on the ansatz
    return X["Xi1"] * Y3 + X["Xi2"] * (0.5 * Y3 - 0.25 * Y2) + 0.5 * X["Xi3"] * Q2


def _betas(G, L, U, kappa, eps, gamma, printed):
    """eq. (betas); corrected: the last term is ``-4 kappa Gamma4 Psi2``."""
    p = _PI
    Y2, Y3, Q2 = U["Upsilon2"], U["Upsilon3"], U["Psi2"]
    G1, G2, G3, G4 = G["Gamma1"], G["Gamma2"], G["Gamma3"], G["Gamma4"]
    last = 4.0 * G4 * Q2 if printed else 4.0 * kappa * G4 * Q2
    inner = (-3.0 * G2 * Y2 + 4.0 * p * kappa * (L["Lambda3"] - 2.0 * G3 * Y2) + 2.0 * G2 * Y3
             + kappa**2 * (3.0 * L["Lambda2"] - G4 * Y2 + 2.0 * G4 * Y3) + 4.0 * p * G3 * Q2 - last)
    return -1.0 / (8.0 * p * gamma * eps * kappa) * (L["Lambda1"] - 2.0 * G1 * (Y2 - 2.0 * Y3)
                                                      + 8.0 * p**2 * inner)


def _chain(eps, alpha, gamma, mu0, C11, C13, C22, C33, sigma_c, kappa, printed):
    """The whole chain on (broadcast) arrays; returns a dict of every quantity."""
    p = _PI
    G_L = gamma_lambda(eps, alpha, gamma, mu0, sigma_c)
    G = {key: G_L[key] for key in ("Gamma1", "Gamma2", "Gamma3", "Gamma4")}
    L = {key: G_L[key] for key in ("Lambda1", "Lambda2", "Lambda3")}
    X = xi_coefficients(G, kappa)
    P = _phi(C11, C13, C22, C33, sigma_c, X, printed)
    b = _solve_sys(P, kappa)
    if printed:
        U = _upsilon_psi_printed(C11, C13, C22, C33, sigma_c, X, P)
    else:
        U = _upsilon_psi_corrected(P, b)
    f_eta_beta = p * gamma * eps * kappa                          # eq. (fab)
    d4 = 0.375 * L["Lambda1"] + 9.0 * p**2 * kappa**2 * L["Lambda2"] + 12.0 * p**3 * kappa * L["Lambda3"]
    d3 = _d3(G, X, U, kappa, printed)
    beta2_bpp = -(d4 + 3.0 * d3) / (3.0 * f_eta_beta)           # eqs. (bpp), (faaa)
    beta2_betas = _betas(G, L, U, kappa, eps, gamma, printed)
    out = dict(G_L, **X, **P, **b, **U)
    out.update(mu0=mu0, C11=C11, C13=C13, C22=C22, C33=C33, sigma_c=sigma_c, kappa=kappa,
               f_eta_beta=f_eta_beta, d3=d3, d4=d4, d3_ccc=np.zeros(np.shape(kappa)),
               beta2_bpp=beta2_bpp, beta2_betas=beta2_betas,
               beta2=beta2_betas if printed else beta2_bpp)
    if not printed:
        out["Upsilon1_closed"] = upsilon1_closed_form(C11, C13, C22, C33, sigma_c, X)
    return out


def pitchfork_coefficients(eps, alpha, gamma, printed=False):
    """Every quantity of the Lyapunov-Schmidt chain, broadcasting over parameters.

    Parameters
    ----------
    eps : array_like
        Aspect ratio, > 0.
    alpha : array_like
        Modulus ratio, in [0, 1].
    gamma : array_like
        Surface-to-bulk ratio, > 0 (no bifurcation at gamma = 0).
    printed : bool
        ``True``: every formula as printed in the paper; ``False``: corrected.

    Returns
    -------
    dict of ndarray
        Keys as in :attr:`Pitchfork.details` plus ``beta2``, ``d3``, ``d4``,
        ``f_eta_beta``, ``sigma_c``, ``kappa``.  As printed, ``beta2`` is
        eq. (betas) and ``beta2_bpp`` is eq. (bpp) fed with the printed
        ``d^3E[u_c,u_c,u~]`` display; corrected, both are the same number.

    Raises
    ------
    ValueError
        If a parameter is outside its range (gamma must be > 0).
    """
    eps = check_array("eps", eps, lo=0.0, lo_open=True)
    alpha = check_array("alpha", alpha, lo=0.0, hi=1.0)
    gamma = check_array("gamma", gamma, lo=0.0, lo_open=True)
    S = stiffnesses(eps, alpha, gamma)
    sc = np.asarray(sigma_c(eps, alpha, gamma), dtype=float)
    kappa = -sc * S.C13 / (2.0 * _PI * S.C33)                     # eq. (K)
    return _chain(eps, alpha, gamma, S.mu0, S.C11, S.C13, S.C22, S.C33, sc, kappa,
                  check_flag("printed", printed))


def beta2(eps, alpha, gamma, printed=False):
    """``beta''(0)`` of eq. (bpp) (corrected) or eq. (betas) as printed, broadcasting.

    ``sigma ~ sigma_c + beta2 eta^2 / 2`` along the bifurcated branch, with
    the paper's normalisation of ``u_c`` (eq. (Nuc)).  See
    :func:`pitchfork_coefficients` for the parameters.
    """
    return pitchfork_coefficients(eps, alpha, gamma, printed)["beta2"]


_DETAIL_KEYS = ("Gamma1", "Gamma2", "Gamma3", "Gamma4", "Lambda1", "Lambda2", "Lambda3",
                "Xi1", "Xi2", "Xi3", "k", "Phi1", "Phi2", "Phi3", "Phi4", "Phi5",
                "b1", "b2", "b3", "b4", "Psi1", "Psi2", "Upsilon1", "Upsilon2", "Upsilon3",
                "mu0", "C11", "C13", "C22", "C33", "beta2_bpp", "beta2_betas", "Upsilon1_closed")


def pitchfork(params, printed=False):
    """Closed-form pitchfork coefficients of section 4 and appendix B.

    Parameters
    ----------
    params : Params
        (eps, alpha, gamma) with gamma > 0.
    printed : bool
        ``False`` (default): the corrected formulas of ``docs/errata.md``.
        ``True``: every formula exactly as printed, including its typos;
        ill-formed ones are read as in :data:`PRINTED_READINGS`.

    Returns
    -------
    Pitchfork
        ``beta2`` (eq. (bpp); as printed, eq. (betas)), ``Psi = (Psi1, Psi2)``,
        ``Upsilon = (Upsilon1, Upsilon2, Upsilon3)`` (eq. (Upsi)),
        ``sigma_c`` (eq. (sigmac)), ``kappa`` (eq. (K)),
        ``f_eta_beta = pi gamma eps kappa`` (eq. (fab)),
        ``d3 = d^3E[u_c, u_c, u~_etaeta]``, ``d4`` (eq. (d4E)),
        ``d3_ccc = 0`` (eq. (b1)), and ``details`` with Gamma1..4 (eq. (d3w)),
        Lambda1..3 (eq. (d4w)), Xi1..3, k, Phi1..5, b1..b4, Psi1..2,
        Upsilon1..3, the stiffnesses, and both ``beta2_bpp`` and
        ``beta2_betas``.  Normalisation: ``u_c = (sin 2 pi x,
        kappa (1 - cos 2 pi x))``, ``u~_etaeta`` L2-orthogonal to ``u_c``.

    Raises
    ------
    ValueError
        If ``params.gamma == 0`` (no bifurcation).
    TypeError
        If ``params`` is not a :class:`Params`, or ``printed`` is not a bool.

    References
    ----------
    Section 4, eqs. (fab), (bpp), (faaa), (d4E), (vaa), (betas); appendix B,
    eqs. (d2d3), (xaa), (systaa), (sys), (Upsi).
    """
    printed = check_flag("printed", printed)
    cm = critical_mode(params)
    eps, alpha, gamma = params.as_tuple()
    out = _chain(eps, alpha, gamma, cm.mu0, cm.C11, cm.C13, cm.C22, cm.C33, cm.sigma_c, cm.kappa,
                 bool(printed))
    details = {key: float(out[key]) for key in _DETAIL_KEYS if key in out}
    details["printed"] = bool(printed)
    if printed:
        details["readings"] = dict(PRINTED_READINGS)
    return Pitchfork(
        beta2=float(out["beta2"]),
        Psi=np.array([out["Psi1"], out["Psi2"]], dtype=float),
        Upsilon=np.array([out["Upsilon1"], out["Upsilon2"], out["Upsilon3"]], dtype=float),
        sigma_c=cm.sigma_c,
        kappa=cm.kappa,
        f_eta_beta=float(out["f_eta_beta"]),
        d3=float(out["d3"]),
        d4=float(out["d4"]),
        d3_ccc=0.0,
        source="closed form, as printed" if printed else "closed form, corrected",
        details=details,
    )
