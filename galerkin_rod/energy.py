"""The energy density w(mu, mu', theta') and all its partial derivatives.

This module is the single source of truth for the model: the closed forms,
the modal Galerkin discretisation, finite differences and continuation all
evaluate the energy through it.

Two surface models are provided:

``"truncated"``  (the paper's model, eq. (wtot))
    w = eps (mu^-2 + mu^2 - (4 - 3 alpha)(mu^-1 + mu))
        + eps^3/12 (mu^2 q^2 + alpha p^2 / 2)
        + gamma (mu^-1 + sigma eps mu q / 2 + eps^2 mu p^2 / 8
                 - sigma eps^3 mu^3 q p^2 / 16),

    with ``p = mu'`` and ``q = theta'``.  It is a finite sum of monomials
    ``c mu^k p^i q^j``, so derivatives of every order are exact.

``"exact"``  (the untruncated dimensionless surface energy of section 2.4)
    the surface term ``gamma (mu^-1 + ...)`` is replaced by
    ``gamma [ (1 + sigma)/2 S_+ + (1 - sigma)/2 S_- ]`` with
    ``S_pm = sqrt((1/mu -+ ... )``, precisely
    ``S_pm^2 = Q_pm = mu^-2 pm eps q + eps^2 mu^2 q^2 / 4 + eps^2 p^2 / 4``
    (the squared lengths of the apical (+) and basal (-) fibres).
    The truncated model is its Taylor expansion to O(eps^3).

Both models are affine in ``sigma``: ``w = w0 + sigma * w1``.  The derivative
with respect to ``sigma`` (``w_sigma`` of section 4) is ``w1``.

Arguments are named after the paper's slots: ``mu`` (slot 1), ``p = mu'``
(slot 2), ``q = theta'`` (slot 3).  Derivative tensors are returned with the
slot axes first, e.g. ``hessian(...)[i, j]`` is ``d^2 w / d z_i d z_j`` with
``z = (mu, p, q)``; partial derivative multi-indices use 0-based slots, so
the paper's ``partial_13 w`` is ``partial(..., (0, 2))``.

Notes
-----
The bulk coefficient ``4 - 3 alpha`` is eq. (wtot) as printed.  Expanding
``alpha1 |sym(D - I)|^2 + alpha2 tr(D - I)^2`` by hand gives
``-(2 alpha1 + 4 alpha2)(lambda + mu)``, i.e. ``4 - 2 alpha`` after
non-dimensionalisation; see ``docs/errata.md``.  The library implements the
model as the paper specifies it (eq. (wtot)), which is what Table 1 uses.
"""
from __future__ import annotations

import itertools
from functools import lru_cache

import numpy as np

from .params import Params

__all__ = ["EnergyDensity", "energy_density", "SURFACES", "SLOTS"]

#: The names of the three arguments of w, in the paper's slot order.
SLOTS = ("mu", "p", "q")
#: Available surface models.
SURFACES = ("truncated", "exact")


class _Poly:
    """A finite sum  sum_t c_t mu^k_t p^i_t q^j_t  with exact derivatives."""

    __slots__ = ("c", "e")

    def __init__(self, coeffs, exps):
        c = np.asarray(coeffs, dtype=float)
        e = np.asarray(exps, dtype=np.int64).reshape(-1, 3)
        keep = c != 0.0
        self.c, self.e = c[keep], e[keep]

    def derivative(self, index):
        """Partial derivative along the slots listed in ``index``."""
        c, e = self.c.copy(), self.e.copy()
        for slot in index:
            c = c * e[:, slot]
            e[:, slot] -= 1
        return _Poly(c, e)

    def __call__(self, mu, p, q):
        out = np.zeros(np.broadcast(mu, p, q).shape)
        for c, (k, i, j) in zip(self.c, self.e):
            term = c * mu**k if k else np.full(out.shape, c)
            if i:
                term = term * p**i
            if j:
                term = term * q**j
            out = out + term
        return out


class _PolySet:
    """Several polynomials evaluated together on one table of shared monomials.

    ``rows[r] = sum_t C[r, t] mu^k_t p^i_t q^j_t`` for the union of the
    monomials of all polynomials: one power table, one matrix product.
    """

    __slots__ = ("exps", "C", "_E", "_krange")

    def __init__(self, polys):
        exps = sorted({tuple(e) for poly in polys for e in poly.e})
        col = {e: t for t, e in enumerate(exps)}
        C = np.zeros((len(polys), len(exps)))
        for r, poly in enumerate(polys):
            for c, e in zip(poly.c, poly.e):
                C[r, col[tuple(e)]] += c
        self.exps, self.C = exps, C
        self._E = np.array(exps, dtype=np.int64).reshape(-1, 3)
        k = self._E[:, 0]
        self._krange = (min(0, int(k.min(initial=0))), max(0, int(k.max(initial=0))))

    def monomials(self, mu, p, q):
        """Matrix of the union monomials, shape ``(n_monomials, size)``.

        Power tables of mu (by repeated multiplication), p and q are built
        once and the monomials gathered from them in three vectorised steps.
        """
        mu, p, q = (np.asarray(v, dtype=float).ravel() for v in np.broadcast_arrays(mu, p, q))
        E = self._E
        kmin, kmax = self._krange
        table = np.empty((kmax - kmin + 1, mu.size))
        table[-kmin] = 1.0
        if kmax > 0:
            table[1 - kmin] = mu
            for k in range(2, kmax + 1):
                np.multiply(table[k - 1 - kmin], mu, out=table[k - kmin])
        if kmin < 0:
            np.divide(1.0, mu, out=table[-1 - kmin])
            for k in range(-2, kmin - 1, -1):
                np.multiply(table[k + 1 - kmin], table[-1 - kmin], out=table[k - kmin])
        B = table[E[:, 0] - kmin]
        for slot, v in ((1, p), (2, q)):
            imax = int(E[:, slot].max(initial=0))
            if imax:
                pw = np.empty((imax + 1, mu.size))
                pw[0] = 1.0
                for i in range(1, imax + 1):
                    pw[i] = pw[i - 1] * v
                B *= pw[E[:, slot]]
        return B


def _bulk_terms(params):
    e, a = params.eps, params.alpha
    A = 4.0 - 3.0 * a
    # eps (mu^-2 + mu^2 - A (mu^-1 + mu)) + eps^3/12 (mu^2 q^2 + alpha p^2/2)
    return (
        [e, e, -A * e, -A * e, e**3 / 12.0, a * e**3 / 24.0],
        [(-2, 0, 0), (2, 0, 0), (-1, 0, 0), (1, 0, 0), (2, 0, 2), (0, 2, 0)],
    )


@lru_cache(maxsize=None)
def _partitions(n):
    """All set partitions of range(n), as tuples of tuples (n <= 4)."""
    if n == 0:
        return ((),)
    out = []
    for part in _partitions(n - 1):
        # put element n-1 in a new block or in one of the existing blocks
        out.append(part + ((n - 1,),))
        for b in range(len(part)):
            out.append(part[:b] + (part[b] + (n - 1,),) + part[b + 1:])
    return tuple(out)


def _sqrt_derivative(m, s):
    """m-th derivative of sqrt at Q, expressed through s = sqrt(Q)."""
    # d^m/dQ^m Q^(1/2) = c_m Q^(1/2 - m)
    c = 1.0
    for r in range(m):
        c *= 0.5 - r
    return c * s ** (1 - 2 * m)


class EnergyDensity:
    """The dimensionless energy density ``w(mu, p, q; sigma)`` of one model.

    Parameters
    ----------
    params : Params
        Dimensionless parameters (eps, alpha, gamma).
    surface : {"truncated", "exact"}
        ``"truncated"`` is eq. (wtot) (the paper's model); ``"exact"`` keeps
        the square roots of the dimensionless surface energy ``w_s``.

    Notes
    -----
    All methods broadcast over ``mu``, ``p``, ``q`` and take the imbalance
    ``sigma`` as a scalar.  ``partial(mu, p, q, sigma, index)`` is the basic
    operation; ``gradient``, ``hessian`` and ``tensor`` assemble it.  The
    ``sigma_part=True`` flag returns the derivatives of ``w_sigma = dw/dsigma``
    instead (used for d^2 E_sigma in eq. (fab) and for continuation).
    """

    def __init__(self, params, surface="truncated"):
        if not isinstance(params, Params):
            raise TypeError(f"params must be a galerkin_rod.Params, got {type(params).__name__}")
        if surface not in SURFACES:
            raise ValueError(f"surface = {surface!r} is not one of {SURFACES}")
        self.params = params
        self.surface = surface
        e, g = params.eps, params.gamma
        bc, be = _bulk_terms(params)
        if surface == "truncated":
            # gamma (mu^-1 + eps^2 mu p^2 / 8)   and   gamma (eps mu q/2 - eps^3 mu^3 q p^2/16)
            self._w0 = _Poly(bc + [g, g * e**2 / 8.0], be + [(-1, 0, 0), (1, 2, 0)])
            self._w1 = _Poly([g * e / 2.0, -g * e**3 / 16.0], [(1, 0, 1), (3, 2, 1)])
        else:
            self._w0 = _Poly(bc, be)
            # squared fibre lengths Q_+ (apical, x2 = -h/2) and Q_- (basal)
            qc = [1.0, e**2 / 4.0, e**2 / 4.0]
            qe = [(-2, 0, 0), (2, 0, 2), (0, 2, 0)]
            self._Qp = _Poly(qc + [e], qe + [(0, 0, 1)])
            self._Qm = _Poly(qc + [-e], qe + [(0, 0, 1)])
        self._cache = {}

    def __repr__(self):
        return f"EnergyDensity({self.params!r}, surface={self.surface!r})"

    # -- polynomial pieces -------------------------------------------------
    def _dpoly(self, which, index):
        key = (which, index)
        poly = self._cache.get(key)
        if poly is None:
            poly = getattr(self, which).derivative(index)
            self._cache[key] = poly
        return poly

    def _sqrt_partial(self, which, mu, p, q, index):
        """Partial derivative of sqrt(Q) by Faa di Bruno over set partitions."""
        s = np.sqrt(self._dpoly(which, ())(mu, p, q))
        n = len(index)
        if n == 0:
            return s
        out = 0.0
        for part in _partitions(n):
            term = _sqrt_derivative(len(part), s)
            for block in part:
                term = term * self._dpoly(which, tuple(sorted(index[b] for b in block)))(mu, p, q)
            out = out + term
        return out

    # -- public API ---------------------------------------------------------
    def partial(self, mu, p, q, sigma, index=(), sigma_part=False):
        """One partial derivative of ``w`` (or of ``w_sigma``).

        Parameters
        ----------
        mu, p, q : array_like
            Transverse stretch mu, its derivative p = mu', and curvature
            q = theta' (broadcast together).
        sigma : float
            Apico-basal imbalance.
        index : tuple of int
            Slots to differentiate along (0 = mu, 1 = p, 2 = q), any order;
            ``()`` returns ``w`` itself.
        sigma_part : bool
            If true, differentiate ``w_sigma = dw/dsigma`` instead of ``w``.
        """
        index = tuple(sorted(index))
        if self.surface == "truncated":
            if sigma_part:
                return self._dpoly("_w1", index)(mu, p, q)
            return self._dpoly("_w0", index)(mu, p, q) + sigma * self._dpoly("_w1", index)(mu, p, q)
        w0, w1 = self._exact_pair(mu, p, q, index)
        return w1 if sigma_part else w0 + sigma * w1

    def _exact_pair(self, mu, p, q, index):
        """Exact surface: ``(w0, w1)`` parts of one partial, ``w = w0 + sigma w1``.

        ``gamma [(1 + sigma)/2 S_+ + (1 - sigma)/2 S_-]`` splits into
        ``gamma (S_+ + S_-)/2 + sigma gamma (S_+ - S_-)/2``; both square roots
        are differentiated once.
        """
        g = self.params.gamma
        sp = self._sqrt_partial("_Qp", mu, p, q, index)
        sm = self._sqrt_partial("_Qm", mu, p, q, index)
        return self._dpoly("_w0", index)(mu, p, q) + 0.5 * g * (sp + sm), 0.5 * g * (sp - sm)

    def partials_affine(self, mu, p, q, indices):
        """``(P0, P1)`` with ``partials(..., sigma, indices) = P0 + sigma * P1``.

        ``P1`` holds the derivatives of ``w_sigma``.  One shared table of
        monomials serves both (the hot path of the Galerkin gradient and
        Hessian, which are affine in sigma too); each array has shape
        ``(len(indices),) + shape``.
        """
        indices = tuple(tuple(sorted(ix)) for ix in indices)
        n = len(indices)
        shape = np.broadcast(np.asarray(mu), np.asarray(p), np.asarray(q)).shape
        if self.surface == "truncated":
            key = ("union", indices)
            both = self._cache.get(key)
            if both is None:
                both = _PolySet([self._dpoly(w_, ix) for w_ in ("_w0", "_w1") for ix in indices])
                self._cache[key] = both
            V = (both.C @ both.monomials(mu, p, q)).reshape((2 * n,) + shape)
            return V[:n], V[n:]
        pairs = [self._exact_pair(mu, p, q, ix) for ix in indices]
        P0 = np.array([w0 for w0, _ in pairs]).reshape((n,) + shape)
        P1 = np.array([w1 for _, w1 in pairs]).reshape((n,) + shape)
        return P0, P1

    def partials(self, mu, p, q, sigma, indices, sigma_part=False):
        """Several partial derivatives at once, stacked: shape ``(len(indices),) + shape``.

        Same values as :meth:`partial` for each multi-index (see
        :meth:`partials_affine`).
        """
        P0, P1 = self.partials_affine(mu, p, q, indices)
        return P1 if sigma_part else P0 + sigma * P1

    def __call__(self, mu, p, q, sigma):
        """``w(mu, p, q; sigma)``."""
        return self.partial(mu, p, q, sigma, ())

    def tensor(self, mu, p, q, sigma, order, sigma_part=False):
        """All partial derivatives of one order as a symmetric array.

        Returns an array of shape ``(3,) * order + broadcast_shape``.
        """
        shape = np.broadcast(np.asarray(mu), np.asarray(p), np.asarray(q)).shape
        out = np.empty((3,) * order + shape)
        indices = tuple(itertools.combinations_with_replacement(range(3), order))
        vals = self.partials(mu, p, q, sigma, indices, sigma_part)
        for index, val in zip(indices, vals):
            for perm in set(itertools.permutations(index)):
                out[perm] = val
        return out

    def gradient(self, mu, p, q, sigma, sigma_part=False):
        """``(d_mu w, d_p w, d_q w)``, shape ``(3,) + shape``."""
        return self.tensor(mu, p, q, sigma, 1, sigma_part)

    def hessian(self, mu, p, q, sigma, sigma_part=False):
        """Second derivatives ``d^2 w / dz_i dz_j``, shape ``(3, 3) + shape``."""
        return self.tensor(mu, p, q, sigma, 2, sigma_part)

    def legendre(self, mu, p, q, sigma):
        """Legendre matrix ``[[w_pp, w_pq], [w_pq, w_qq]]`` (ellipticity test).

        The Euler-Lagrange system is elliptic where this 2x2 matrix is
        positive definite.
        """
        pp, pq, qq = self.partials(mu, p, q, sigma, ((1, 1), (1, 2), (2, 2)))
        return np.array([[pp, pq], [pq, qq]])

    def legendre_determinant(self, mu, p, q, sigma):
        """``w_pp w_qq - w_pq^2``; its sign change marks loss of ellipticity."""
        L = self.legendre(mu, p, q, sigma)
        return L[0, 0] * L[1, 1] - L[0, 1] ** 2

    def legendre_margin(self, mu, p, q, sigma):
        """Normalised Legendre test ``det L / (|w_pp| w_qq)``; <= 0 where ellipticity fails.

        Equals ``1 - w_pq^2 / (w_pp w_qq)`` while ``w_pp > 0``; negative as soon
        as the 2x2 Legendre matrix of w in (mu', theta') is not positive
        definite (``w_qq > 0`` in both surface models away from creases).
        """
        L = self.legendre(mu, p, q, sigma)
        return (L[0, 0] * L[1, 1] - L[0, 1] ** 2) / (np.abs(L[0, 0]) * L[1, 1])

    def crease_margin(self, mu, q):
        """``1 - (eps/2) mu^2 |q|``: the smaller of det F on the apical and basal faces.

        ``det F = 1 -+ x2 mu^2 theta'`` at ``x2 = -+ h/2`` (section 2.1 with
        ``lambda mu = 1``); a face fibre reaches zero length where this is 0.
        """
        return 1.0 - 0.5 * self.params.eps * mu**2 * np.abs(q)

    def fibre_stretch(self, mu, q):
        """Axial stretches of the apical and basal fibres (reduced by mu').

        ``(1/mu + eps mu q / 2, 1/mu - eps mu q / 2)``; the deformation stops
        being locally injective (``det F = 0`` on a face) where one of them
        vanishes, i.e. ``1 -+ (eps/2) mu^2 q = 0``.
        """
        e = self.params.eps
        return 1.0 / mu + 0.5 * e * mu * q, 1.0 / mu - 0.5 * e * mu * q


def energy_density(params, surface="truncated"):
    """Convenience constructor for :class:`EnergyDensity`."""
    return EnergyDensity(params, surface)
