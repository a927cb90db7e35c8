"""Pitchfork (Lyapunov-Schmidt) coefficients of section 4 and appendix B.

The result type :class:`Pitchfork` is shared by the closed forms (this
module) and the modal reduction (:mod:`galerkin_rod.reduction`).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["Pitchfork"]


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
