"""Dimensionless parameters of the rod model, eq. (const) of the paper.

The paper [FPRT] reduces the epithelial strip to a planar rod whose energy
depends on three dimensionless material parameters and one load-like
parameter:

=========  ===========================================  ==================
symbol     definition (eq. (const))                     admissible range
=========  ===========================================  ==================
``eps``    h / ell  (thickness over length)             0 < eps <= 1
``alpha``  alpha1 / (alpha1 + alpha2)                   0 <= alpha <= 1
``gamma``  (sigma_a + sigma_b) / (ell (alpha1+alpha2))  gamma >= 0
``sigma``  (sigma_a - sigma_b) / (sigma_a + sigma_b)    -1 <= sigma <= 1
=========  ===========================================  ==================

One sigma (``docs/errata.md``, row 28): the library's sigma is the one of the
energy eq. (wtot), of sigma_c (eq. (sigmac)) and of Table 1,
``(sigma_a - sigma_b) / (sigma_a + sigma_b)``, in [-1, 1] for non-negative
tensions.  Eq. (const) prints half of it; that value is
:func:`sigma_const_eq` (``= sigma / 2``), for comparison with the paper's
text only.

``Params`` holds (eps, alpha, gamma); the imbalance ``sigma`` is the
continuation parameter and is passed separately everywhere.

References
----------
[FPRT] A. Favata, R. Paroni, F. Recrosi, G. Tomassetti, "Competition between
       epithelial tissue elasticity and surface tension in cancer
       morphogenesis" (``shared/paper.tex``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["Params", "CANONICAL", "EPS_MAX", "sigma_const_eq", "check_scalar", "check_array",
           "check_vector", "check_int", "check_flag", "check_eta", "check_etas"]

#: Largest admissible ``eps = h / ell``.  The rod energy eq. (wtot) is the expansion of
#: the strip's energy for a thin strip (terms up to ``eps^3``, section 2.3); at
#: ``eps > 1`` the "rod" is thicker than it is long, the expansion has no meaning and
#: its numbers grow without bound (eps = 1e6 gives sigma_c = 1.3e11).
EPS_MAX = 1.0


def _range_text(lo, hi, lo_open, hi_open):
    left = "(" if (lo_open or lo is None) else "["
    right = ")" if (hi_open or hi is None) else "]"
    lo_s = "-inf" if lo is None else f"{lo:g}"
    hi_s = "inf" if hi is None else f"{hi:g}"
    return f"{left}{lo_s}, {hi_s}{right}"


def check_scalar(name, value, lo=None, hi=None, lo_open=False, hi_open=False):
    """Return ``value`` as a float, or raise ``ValueError`` naming it.

    The message states the parameter, the offending value and the allowed
    interval, e.g. ``eps = -0.1 is outside the allowed range (0, inf)``.
    """
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} = {value!r} is not a real number") from None
    ok = math.isfinite(v)
    if ok and lo is not None:
        ok = v > lo if lo_open else v >= lo
    if ok and hi is not None:
        ok = v < hi if hi_open else v <= hi
    if not ok:
        raise ValueError(
            f"{name} = {value!r} is outside the allowed range "
            f"{_range_text(lo, hi, lo_open, hi_open)}"
            + ("" if math.isfinite(v) else " (it must be finite)")
        )
    return v


def check_array(name, value, lo=None, hi=None, lo_open=False, hi_open=False):
    """Array version of :func:`check_scalar`; returns a float64 ndarray.

    On failure the message names the first offending element and its index.
    """
    a = np.asarray(value, dtype=float)
    if a.size:
        # fast path: two reductions decide (NaN propagates through min and max)
        mn, mx = a.min(), a.max()
        if (math.isfinite(mn) and math.isfinite(mx)
                and (lo is None or (mn > lo if lo_open else mn >= lo))
                and (hi is None or (mx < hi if hi_open else mx <= hi))):
            return a
    ok = np.isfinite(a)
    if lo is not None:
        ok &= (a > lo) if lo_open else (a >= lo)
    if hi is not None:
        ok &= (a < hi) if hi_open else (a <= hi)
    if not ok.all():
        idx = np.unravel_index(np.argmin(ok), a.shape) if a.ndim else ()
        bad = a[idx]
        where = f"[{', '.join(map(str, idx))}]" if a.ndim else ""
        raise ValueError(
            f"{name}{where} = {bad!r} is outside the allowed range "
            f"{_range_text(lo, hi, lo_open, hi_open)}"
            + ("" if np.isfinite(bad) else " (it must be finite)")
        )
    return a


def check_int(name, value, lo=None, hi=None):
    """Return ``value`` as an int, or raise naming it.

    Integers (Python or numpy) and integral floats (``4.0``) are accepted;
    ``bool`` is not (``True`` is no count) -- ``TypeError``; non-integral
    numbers (``2.5``) and values outside ``[lo, hi]`` -- ``ValueError``.
    """
    if isinstance(value, (bool, np.bool_)):
        raise TypeError(f"{name} = {value!r} is a bool; give an integer")
    if isinstance(value, (int, np.integer)):
        v = int(value)
    else:
        f = check_scalar(name, value)
        if not f.is_integer():
            raise ValueError(f"{name} = {value!r} is not an integer")
        v = int(f)
    if (lo is not None and v < lo) or (hi is not None and v > hi):
        lo_s = "-inf" if lo is None else str(lo)
        hi_s = "inf" if hi is None else str(hi)
        raise ValueError(f"{name} = {value!r} is outside the allowed range "
                         f"[{lo_s}, {hi_s}{']' if hi is not None else ')'}")
    return v


def check_flag(name, value):
    """Return ``value`` if it is a bool (``True``/``False``, numpy bools too), else ``TypeError``.

    Strings such as ``'no'`` are truthy, so a flag that accepted them would
    silently do the opposite of what was asked.
    """
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    raise TypeError(f"{name} = {value!r} must be True or False, not {type(value).__name__}")


def _check_real(name, value):
    """A real number that is not a bool (``Params(True, ...)`` is a mistake, not eps = 1)."""
    if isinstance(value, (bool, np.bool_)):
        raise TypeError(f"{name} = {value!r} is a bool; give a real number")
    return value


def sigma_const_eq(sigma):
    """The imbalance as eq. (const) prints it: ``sigma / 2``, in [-1/2, 1/2].

    For comparison with the paper's text only (e.g. section 5's
    ``sigma^h = 0.25``): the energy eq. (wtot), sigma_c and Table 1, and so
    every sigma of this library, use ``sigma = (sigma_a - sigma_b) /
    (sigma_a + sigma_b)`` (``docs/errata.md``, row 28).
    """
    return 0.5 * np.asarray(sigma, dtype=float)[()]


def check_vector(name, value, size, meaning):
    """A finite float vector of length ``size`` (``meaning`` explains the size in the error)."""
    a = np.asarray(value, dtype=float)
    if a.shape != (size,):
        raise ValueError(f"{name} has shape {a.shape}; expected ({size},) = {meaning}")
    return check_array(name, a)


@dataclass(frozen=True)
class Params:
    """Dimensionless parameters (eps, alpha, gamma) of eq. (const).

    Parameters
    ----------
    eps : float
        Aspect ratio h / ell of the strip, ``0 < eps <= EPS_MAX = 1``: the
        model is a thin-rod expansion of the strip's energy (eq. (wtot)),
        meaningless for a strip thicker than it is long.
    alpha : float
        Bulk modulus ratio alpha1 / (alpha1 + alpha2), ``0 <= alpha <= 1``.
    gamma : float
        Surface-to-bulk ratio (sigma_a + sigma_b) / (ell (alpha1 + alpha2)),
        ``gamma >= 0``.

    Raises
    ------
    ValueError
        If a value is non-finite or outside its range; the message names the
        parameter, the value and the allowed range.
    TypeError
        If a value is a bool.

    Examples
    --------
    >>> Params(0.1, 0.2, 5.0)
    Params(eps=0.1, alpha=0.2, gamma=5.0)
    """

    eps: float
    alpha: float
    gamma: float

    def __post_init__(self):
        object.__setattr__(self, "eps", check_scalar("eps", _check_real("eps", self.eps), lo=0.0,
                                                     hi=EPS_MAX, lo_open=True))
        object.__setattr__(self, "alpha", check_scalar("alpha", _check_real("alpha", self.alpha),
                                                       lo=0.0, hi=1.0))
        object.__setattr__(self, "gamma", check_scalar("gamma", _check_real("gamma", self.gamma),
                                                       lo=0.0))

    @classmethod
    def from_dimensional(cls, h, ell, alpha1, alpha2, sigma_a, sigma_b):
        """Build ``Params`` and the imbalance ``sigma`` from dimensional data.

        Eq. (const): ``eps = h/ell``, ``alpha = alpha1/(alpha1+alpha2)``,
        ``gamma = (sigma_a + sigma_b) / (ell (alpha1 + alpha2))``, and the
        imbalance of the energy eq. (wtot) (the one of sigma_c and Table 1),
        ``sigma = (sigma_a - sigma_b) / (sigma_a + sigma_b)``.

        Parameters
        ----------
        h, ell : float
            Thickness and length of the strip (same length unit), both > 0.
        alpha1, alpha2 : float
            Bulk moduli (energy per unit area), >= 0 with alpha1 + alpha2 > 0.
        sigma_a, sigma_b : float
            Apical and basal surface tensions (energy per unit length, i.e. the
            bulk moduli times a length), >= 0 with sigma_a + sigma_b > 0.

        Returns
        -------
        params : Params
        sigma : float
            Apico-basal imbalance in the units of eq. (wtot), in [-1, 1]:
            compare it with :func:`galerkin_rod.sigma_c` directly.

        Notes
        -----
        Eq. (const) prints ``(sigma_a - sigma_b) / (2 (sigma_a + sigma_b))``,
        half of this sigma, while the dimensionless surface energy carries
        ``sigma/2`` (``docs/errata.md``, row 28); the value of eq. (const) is
        ``sigma_const_eq(sigma)`` (``= sigma / 2``).

        Examples
        --------
        >>> p, sigma = Params.from_dimensional(h=10, ell=100, alpha1=1, alpha2=4,
        ...                                    sigma_a=1600, sigma_b=900)
        >>> round(sigma, 2), round(float(sigma_const_eq(sigma)), 2)
        (0.28, 0.14)
        """
        h = check_scalar("h", _check_real("h", h), lo=0.0, lo_open=True)
        ell = check_scalar("ell", _check_real("ell", ell), lo=0.0, lo_open=True)
        alpha1 = check_scalar("alpha1", _check_real("alpha1", alpha1), lo=0.0)
        alpha2 = check_scalar("alpha2", _check_real("alpha2", alpha2), lo=0.0)
        sigma_a = check_scalar("sigma_a", _check_real("sigma_a", sigma_a), lo=0.0)
        sigma_b = check_scalar("sigma_b", _check_real("sigma_b", sigma_b), lo=0.0)
        if alpha1 + alpha2 <= 0.0:
            raise ValueError(
                f"alpha1 + alpha2 = {alpha1 + alpha2!r} is outside the allowed range (0, inf)"
            )
        if sigma_a + sigma_b <= 0.0:
            raise ValueError(
                f"sigma_a + sigma_b = {sigma_a + sigma_b!r} is outside the allowed range "
                "(0, inf): the imbalance sigma is undefined without surface tension"
            )
        s = sigma_a + sigma_b
        params = cls(h / ell, alpha1 / (alpha1 + alpha2), s / (ell * (alpha1 + alpha2)))
        return params, (sigma_a - sigma_b) / s

    def as_tuple(self):
        """``(eps, alpha, gamma)``."""
        return (self.eps, self.alpha, self.gamma)


#: The paper's worked example (section 4.1): eps = 0.1, alpha = 0.2, gamma = 5.
CANONICAL = Params(0.1, 0.2, 5.0)


def check_eta(eta):
    """``eta`` as a float; ValueError for eta = 0 (the straight state, every sigma)."""
    eta = check_scalar("eta", eta)
    if eta == 0.0:
        raise ValueError("eta = 0.0 is outside the allowed range: eta = 0 is the straight state "
                         "(a = 0) at every sigma; give eta != 0")
    return eta


def check_etas(etas):
    """``etas`` as a 1-D float array; ValueError unless non-zero, of one sign, increasing in |eta|."""
    etas = check_array("etas", np.atleast_1d(etas))
    if etas.shape == (0,):
        return etas
    v = etas.tolist() if etas.ndim == 1 else [0.0]
    sign = 1.0 if v[0] > 0.0 else -1.0 if v[0] < 0.0 else 0.0
    # strictly monotone away from 0 from a non-zero first element: one sign, non-zero, |eta| up
    if sign == 0.0 or any(sign * (b - a) <= 0.0 for a, b in zip(v, v[1:])):
        raise ValueError(f"etas = {etas!r} must be non-zero, of one sign and strictly increasing "
                         "in |eta|")
    return etas
