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
import math
from functools import lru_cache

import numpy as np

from . import _kernels
from .params import Params

__all__ = ["EnergyDensity", "GradientJet", "energy_density", "SURFACES", "SLOTS"]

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
    The monomial structure (``exps``) does not depend on the parameters; it
    is built once per surface model and set of partials
    (:func:`_union_template`) and shared by every density.
    """

    __slots__ = ("exps", "C", "_E", "_krange", "_pqmax", "indices")

    def __init__(self, exps, C):
        self.exps, self.C, self.indices = exps, C, None
        self._E = np.array(exps, dtype=np.int64).reshape(-1, 3)
        k = self._E[:, 0]
        self._krange = (min(0, int(k.min(initial=0))), max(0, int(k.max(initial=0))))
        self._pqmax = (int(self._E[:, 1].max(initial=0)), int(self._E[:, 2].max(initial=0)))

    def with_coefficients(self, C):
        """The same monomials with another coefficient matrix (no recomputation)."""
        out = _PolySet.__new__(_PolySet)
        out.exps, out.C, out._E, out._krange, out._pqmax = (self.exps, C, self._E, self._krange,
                                                             self._pqmax)
        out.indices = None
        return out

    def monomials(self, mu, p, q):
        """Matrix of the union monomials, shape ``(n_monomials, size)``.

        Power tables of mu (by repeated multiplication), p and q are built
        once and the monomials gathered from them (:func:`galerkin_rod._kernels.monomials`).
        """
        if not (isinstance(mu, np.ndarray) and isinstance(p, np.ndarray) and isinstance(q, np.ndarray)
                and mu.shape == p.shape == q.shape and mu.dtype == p.dtype == q.dtype == float):
            if (isinstance(mu, np.ndarray) and mu.dtype == float and mu.ndim
                    and all(type(v) is float or (isinstance(v, np.ndarray) and v.shape == mu.shape
                                                 and v.dtype == float) for v in (p, q))):
                # a grid and Python-float slots (the first integrals' p = 0 or q = 0): filled,
                # not broadcast (np.broadcast_arrays costs more than these monomials)
                p, q = (v if isinstance(v, np.ndarray) else np.full(mu.shape, v) for v in (p, q))
            else:
                mu, p, q = (np.asarray(v, dtype=float) for v in np.broadcast_arrays(mu, p, q))
        return _kernels.monomials(self._E, *self._krange, *self._pqmax,
                                  mu.ravel(), p.ravel(), q.ravel())


def _bulk_terms(params):
    e, a = params.eps, params.alpha
    A = 4.0 - 3.0 * a
    # eps (mu^-2 + mu^2 - A (mu^-1 + mu)) + eps^3/12 (mu^2 q^2 + alpha p^2/2)
    return (
        [e, e, -A * e, -A * e, e**3 / 12.0, a * e**3 / 24.0],
        [(-2, 0, 0), (2, 0, 0), (-1, 0, 0), (1, 0, 0), (2, 0, 2), (0, 2, 0)],
    )


@lru_cache(maxsize=None)
def _union_template(exps0, exps1, indices):
    """Parameter-independent structure of the partials ``indices`` of ``w0`` and ``w_sigma``.

    ``exps0``, ``exps1``: the exponent triples of every term of ``w0`` and
    ``w_sigma`` (zero coefficients included, so the structure is the same for
    all parameters).  Returns ``(polyset, rows, cols, base, factor)``: the
    coefficient matrix of a density with full coefficient vector ``c`` is
    ``C[rows, cols] += factor * c[base]``.
    """
    union, rows, cols, base, fac = {}, [], [], [], []
    for w, exps in enumerate((exps0, exps1)):
        offset = 0 if w == 0 else len(exps0)
        for r, ix in enumerate(indices):
            for b, e in enumerate(exps):
                f, e = 1.0, list(e)
                for slot in ix:
                    f *= e[slot]
                    e[slot] -= 1
                if f == 0.0:
                    continue
                rows.append(w * len(indices) + r)
                cols.append(union.setdefault(tuple(e), len(union)))
                base.append(offset + b)
                fac.append(f)
    struct = _PolySet(list(union), None)
    return (struct, np.array(rows, dtype=np.int64), np.array(cols, dtype=np.int64),
            np.array(base, dtype=np.int64), np.array(fac))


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
            c0, e0 = bc + [g, g * e**2 / 8.0], be + [(-1, 0, 0), (1, 2, 0)]
            c1, e1 = [g * e / 2.0, -g * e**3 / 16.0], [(1, 0, 1), (3, 2, 1)]
            self._w0, self._w1 = _Poly(c0, e0), _Poly(c1, e1)
            # all terms, zeros included: the parameter-independent structure
            self._terms = (tuple(e0), tuple(e1), np.array(c0 + c1, dtype=float))
        else:
            self._w0 = _Poly(bc, be)
            # squared fibre lengths Q_+ (apical, x2 = -h/2) and Q_- (basal)
            qc = [1.0, e**2 / 4.0, e**2 / 4.0]
            qe = [(-2, 0, 0), (2, 0, 2), (0, 2, 0), (0, 0, 1)]
            self._Qp = _Poly(qc + [e], qe)
            self._Qm = _Poly(qc + [-e], qe)
            self._terms = (tuple(be), tuple(qe), np.array(bc + qc + [e] + qc + [-e] + [0.25 * g]))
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

    def _jet_plan(self, mu0):
        """The :class:`_JetPlan` of this density at the uniform state ``(mu0, 0, 0)`` (cached)."""
        key = ("jet", float(mu0))
        plan = self._cache.get(key)
        if plan is None:
            nodes, out0, out1 = _jet_template(self.surface, *self._terms[:2])
            plan = self._cache[key] = _JetPlan(nodes, out0, out1, self._terms[2], float(mu0))
        return plan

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

    def affine_polyset(self, indices):
        """Truncated surface: the monomials and coefficients of the partials ``indices``.

        Returns a ``_PolySet`` whose ``C @ monomials(mu, p, q)`` stacks the
        partials of ``w0`` (first ``len(indices)`` rows) over those of
        ``w_sigma``; cached per density (also under the caller's spelling of
        ``indices``).  The structure comes from a parameter-independent
        template (:func:`_union_template`).
        """
        if self.surface != "truncated":
            raise ValueError(f"surface = {self.surface!r}: only the truncated surface is a "
                             "polynomial (use partials_affine)")
        try:
            raw = indices
            both = self._cache.get(("union", raw))
        except TypeError:                 # unhashable (lists): use the tuple form
            raw = tuple(tuple(ix) for ix in indices)
            both = self._cache.get(("union", raw))
        if both is None:
            indices = tuple(tuple(sorted(ix)) for ix in indices)
            both = self._cache.get(("union", indices))
            if both is None:
                n = len(indices)
                e0, e1, coeffs = self._terms
                struct, rows, cols, base, fac = _union_template(e0, e1, indices)
                m = len(struct.exps)
                C = np.bincount(np.asarray(rows) * m + np.asarray(cols),
                                weights=fac * coeffs[base], minlength=2 * n * m).reshape(2 * n, m)
                both = self._cache[("union", indices)] = struct.with_coefficients(C)
                both.indices = indices
            self._cache[("union", raw)] = both
        return both

    def partials_affine(self, mu, p, q, indices):
        """``(P0, P1)`` with ``partials(..., sigma, indices) = P0 + sigma * P1``.

        ``P1`` holds the derivatives of ``w_sigma``.  One shared table of
        monomials serves both (the hot path of the Galerkin gradient and
        Hessian, which are affine in sigma too); each array has shape
        ``(len(indices),) + shape``.
        """
        if isinstance(mu, np.ndarray) and mu.shape == np.shape(p) == np.shape(q):
            shape = mu.shape
        else:
            shape = np.broadcast(np.asarray(mu), np.asarray(p), np.asarray(q)).shape
        if self.surface == "truncated":
            both = self.affine_polyset(indices)
            n = len(both.indices)
            V = (both.C @ both.monomials(mu, p, q)).reshape((2 * n,) + shape)
            return V[:n], V[n:]
        indices = tuple(tuple(sorted(ix)) for ix in indices)
        n = len(indices)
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


class _JetGraph:
    """Builder of the expression graph of :class:`GradientJet` (memoised nodes).

    Symbolic in the parameters: a coefficient is ``factor * coeffs[index]``
    with ``coeffs`` the full term vector of a density (``EnergyDensity._terms``),
    so one graph serves every parameter set.
    """

    def __init__(self):
        self.nodes, self._memo = [], {}
        self.base = [self._add(("base", s)) for s in range(3)]
        self.one = self._add(("const",))

    def _add(self, node):
        if node not in self._memo:
            self._memo[node] = len(self.nodes)
            self.nodes.append(node)
        return self._memo[node]

    def mul(self, i, j):
        return self._add(("mul", min(i, j), max(i, j)))

    def recip(self, i):
        return self._add(("recip", i))

    def sqrt(self, i):
        return self._add(("sqrt", i))

    def div(self, i, j):
        return self._add(("div", i, j))

    def lin(self, terms):
        return self._add(("lin", tuple(terms)))

    def power(self, slot, k):
        if k == 0:
            return self.one
        if k == 1:
            return self.base[slot]
        if k == -1:
            return self.recip(self.base[0])
        step = self.base[slot] if k > 0 else self.power(0, -1)
        return self.mul(self.power(slot, k - 1 if k > 0 else k + 1), step)

    def monomial(self, k, i, j):
        node = self.power(0, int(k))
        for slot, e in ((1, int(i)), (2, int(j))):
            if e:
                node = self.power(slot, e) if node == self.one else self.mul(node, self.power(slot, e))
        return node

    def poly(self, exps, offset, index):
        """``d_index sum_b coeffs[offset + b] m_b`` as ``(factor, node, coefficient index)`` terms."""
        out = []
        for b, e in enumerate(exps):
            f, e = 1.0, list(e)
            for slot in index:
                f *= e[slot]
                e[slot] -= 1
            if f != 0.0:
                out.append((f, self.monomial(*e), offset + b))
        return out


@lru_cache(maxsize=None)
def _jet_template(surface, exps_a, exps_b):
    """Symbolic graph ``(nodes, out0, out1)`` of the first partials (see :class:`GradientJet`).

    ``truncated``: ``exps_a``, ``exps_b`` are the terms of ``w0`` and
    ``w_sigma``.  ``exact``: the bulk terms and the terms of ``Q_+-``
    (coefficients ``Q_+``, then ``Q_-``, then ``gamma / 4``).
    """
    g = _JetGraph()
    first = ((0,), (1,), (2,))
    out0 = [g.poly(exps_a, 0, ix) for ix in first]
    if surface == "truncated":
        out1 = [g.poly(exps_b, len(exps_a), ix) for ix in first]
        return tuple(g.nodes), out0, out1
    # d_i sqrt(Q) = d_i Q / (2 sqrt Q); w = w0 + gamma (S_+ + S_-)/2 + sigma gamma (S_+ - S_-)/2
    off = {"+": len(exps_a), "-": len(exps_a) + len(exps_b)}
    quarter_gamma = len(exps_a) + 2 * len(exps_b)
    root = {s: g.sqrt(g.lin(g.poly(exps_b, off[s], ()))) for s in "+-"}
    out1 = []
    for r, ix in enumerate(first):
        dp, dm = (g.div(g.lin(g.poly(exps_b, off[s], ix)), root[s]) for s in "+-")
        out0[r] = out0[r] + [(1.0, dp, quarter_gamma), (1.0, dm, quarter_gamma)]
        out1.append([(1.0, dp, quarter_gamma), (-1.0, dm, quarter_gamma)])
    return tuple(g.nodes), out0, out1


# ============================================================================ Taylor jets
class GradientJet:
    """Taylor coefficients of the first partials of ``w`` along a curve of states.

    For a curve ``z(eta) = (mu(eta), p(eta), q(eta))`` through a *uniform*
    state ``z_0 = (mu0, 0, 0)`` (the straight state of section 2.6), given
    point-wise by its Taylor coefficients ``z_k`` (each of shape ``(3, M)``),
    the jet returns the coefficients of ``eta^k`` of the first partials
    ``(d_mu w, d_p w, d_q w)`` of ``w0`` and of ``w_sigma`` (``w = w0 + sigma
    w_sigma``), order by order.  This is the Taylor-mode differentiation of
    the same polynomials (and, for the exact surface, square roots) that
    :meth:`EnergyDensity.partials_affine` evaluates: one source of truth.

    How: the partials are compiled into a small expression graph of
    products, reciprocals, square roots, quotients and linear combinations
    of ``mu``, ``p``, ``q``.  At order ``k`` every node's coefficient is
    ``scale * conv_k + (linear terms in the order-k coefficients of its
    arguments)`` where ``conv_k`` is a Cauchy sum over orders 1..k-1 only;
    because the base state is uniform the linear terms have constant
    coefficients, so every node follows from the convolutions by one constant
    matrix, and the dependence on ``z_k`` is a second constant matrix: one
    batched convolution and two small matrix products per order.

    Use :meth:`rest` for the order-k coefficients with ``z_k = 0`` (the
    known right-hand side of an order-k problem) and :meth:`commit` to store
    order k once ``z_k`` is known.

    Parameters
    ----------
    density : EnergyDensity
    mu0 : float
        Uniform base stretch (``p = q = 0`` there), > 0.
    n_points : int
        Number of points ``M`` of each coefficient array.
    order : int
        Highest order that will be committed.
    """

    def __init__(self, density, mu0, n_points, order):
        self.order = int(order)
        self.n_points = int(n_points)
        if not mu0 > 0.0:
            raise ValueError(f"mu0 = {mu0!r} is outside the allowed range (0, inf)")
        self._plan = plan = density._jet_plan(mu0)
        # rows: graph nodes, then P0 (3 slots), then P1 (3 slots)
        self._Y = np.zeros((self.order + 1, plan.n_rows, self.n_points))
        self._Y[0] = plan.y0[:, None]
        # operand copies of the convolutions, so that conv_k is an einsum over plain slices
        self._YL = np.zeros((self.order + 1, plan.L.size, self.n_points))
        self._YR = np.zeros((self.order + 1, plan.L.size, self.n_points))
        self.committed = 0
        self._pending = None

    @property
    def P0(self):
        """Coefficients of ``(d_mu w0, d_p w0, d_q w0)``, shape ``(order + 1, 3, M)``."""
        n = self._plan.n_nodes
        return self._Y[:, n:n + 3]

    @property
    def P1(self):
        """Coefficients of the first partials of ``w_sigma``, shape ``(order + 1, 3, M)``."""
        n = self._plan.n_nodes
        return self._Y[:, n + 3:]

    def _conv(self, k):
        return _kernels.jet_conv(self._YL, self._YR, k)

    def rest(self, k):
        """``(P0_k, P1_k)`` at order ``k`` with ``z_k = 0`` (orders < k committed).

        Each has shape ``(3, M)`` (slots mu, p, q).
        """
        if k != self.committed + 1 or k > self.order:
            raise ValueError(f"k = {k} is outside the allowed range: the next order is "
                             f"{self.committed + 1} (at most order = {self.order})")
        plan = self._plan
        y = plan.Tconv @ self._conv(k)
        self._pending = (k, y)
        n = plan.n_nodes
        return y[n:n + 3], y[n + 3:]

    def commit(self, k, zk):
        """Store order ``k`` for the curve coefficient ``zk`` (shape ``(3, M)``).

        Returns the final ``(P0_k, P1_k)``.  :meth:`rest` must have been
        called for this ``k`` first.
        """
        if self._pending is None or self._pending[0] != k:
            raise ValueError(f"k = {k}: call rest({k}) before commit({k})")
        plan = self._plan
        y = _kernels.jet_commit(self._Y, self._YL, self._YR, plan.G, plan.L, plan.R, k,
                                np.asarray(zk, dtype=float), self._pending[1])
        self.committed = k
        self._pending = None
        n = plan.n_nodes
        return y[n:n + 3], y[n + 3:]


class _JetPlan:
    """Constant matrices of :class:`GradientJet` for one density and base state.

    ``Tconv`` maps the Cauchy convolutions of order k to every row (graph
    nodes, then the six outputs) at ``z_k = 0``; ``G`` adds the dependence
    on ``z_k``; ``L``, ``R`` are the operand rows of the convolutions.
    """

    def __init__(self, nodes, out0, out1, coeffs, mu0):
        n = len(nodes)
        cf = coeffs.tolist()
        v0 = [0.0] * n                      # node values at the base state (Python floats)
        ents = []                           # (row, col, value) of the linear part A
        E = np.zeros((n, 3))
        pairs, scales, rows = [], [], []
        for t, node in enumerate(nodes):     # topological order: arguments come first
            kind = node[0]
            if kind == "base":
                v0[t] = mu0 if node[1] == 0 else 0.0
                E[t, node[1]] = 1.0
            elif kind == "const":            # no order >= 1 terms
                v0[t] = 1.0
            elif kind == "lin":
                acc = 0.0
                for f, i, b in node[1]:
                    ents.append((t, i, f * cf[b]))
                    acc += f * cf[b] * v0[i]
                v0[t] = acc
            elif kind == "mul":              # (LR)_k = conv + L_0 R_k + R_0 L_k
                i, j = node[1], node[2]
                v0[t] = v0[i] * v0[j]
                ents += [(t, i, v0[j]), (t, j, v0[i])]
                pairs.append((i, j)); scales.append(1.0); rows.append(t)
            elif kind == "recip":            # r x = 1
                i = node[1]
                v0[t] = 1.0 / v0[i]
                ents.append((t, i, -v0[t] / v0[i]))
                pairs.append((t, i)); scales.append(-1.0 / v0[i]); rows.append(t)
            elif kind == "sqrt":             # s^2 = x
                i = node[1]
                v0[t] = math.sqrt(v0[i])
                ents.append((t, i, 0.5 / v0[t]))
                pairs.append((t, t)); scales.append(-0.5 / v0[t]); rows.append(t)
            elif kind == "div":              # d y = x
                i, j = node[1], node[2]
                v0[t] = v0[i] / v0[j]
                ents += [(t, i, 1.0 / v0[j]), (t, j, -v0[t] / v0[j])]
                pairs.append((t, j)); scales.append(-1.0 / v0[j]); rows.append(t)
        I_A = np.eye(n)                      # I - A, A strictly lower triangular
        if ents:
            r_, c_, v_ = zip(*ents)
            I_A -= np.bincount(np.array(r_) * n + np.array(c_), weights=v_,
                               minlength=n * n).reshape(n, n)
        # the inverse of the unit lower triangular I - A by forward substitution, row by row
        # (T = I + A T; exact zeros above the diagonal; n is the graph size, about 20)
        T = np.eye(n)
        A = np.eye(n) - I_A
        for i in range(1, n):
            T[i, :i] = A[i, :i] @ T[:i, :i]
        C = np.zeros((6, n))
        for r, terms in enumerate(list(out0) + list(out1)):
            for f, i, b in terms:
                C[r, i] += f * cf[b]
        TS = T[:, rows] * np.asarray(scales)     # T @ S, S[rows[c], c] = scales[c]
        TE = T @ E
        self.Tconv = np.concatenate([TS, C @ TS])     # rows: nodes, P0, P1
        self.G = np.concatenate([TE, C @ TE])
        self.n_nodes, self.n_rows = n, n + 6
        v0 = np.asarray(v0)
        self.y0 = np.concatenate([v0, C @ v0])
        p = np.array(pairs, dtype=np.int64).reshape(-1, 2)
        self.L, self.R = p[:, 0], p[:, 1]
