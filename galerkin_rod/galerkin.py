"""Spectral Galerkin discretisation of the rod energy E(u, sigma).

The unknown is ``u = (xi, theta)`` with ``mu = mu0 + xi`` (section 2.7),
both fields vanishing at x = 0 and x = 1, and

    E(a, sigma) = int_0^1 w(mu0 + xi, xi', theta'; sigma) dx      (eq. (wtot))

evaluated through :class:`galerkin_rod.energy.EnergyDensity` only.  Each
field is expanded in :class:`~galerkin_rod.basis.FourierDirichletBasis`
(``2 N`` coefficients), and the coefficient vector is
``a = [xi coefficients (2N), theta coefficients (2N)]``.

With ``z = (xi, xi', theta') = (B_0 a, B_1 a, B_2 a)`` on the quadrature grid
(weights ``W``), the gradient and Hessian are exact derivatives of the
discrete energy:

    grad  = sum_i B_i^T W dw_i,      hess = sum_ij B_i^T W diag(d2w_ij) B_j,

with ``dw_i``, ``d2w_ij`` the partials of w (slots mu, p, q).  Two
equivalent implementations ("transforms") are provided: dense basis matrices
(fast for small N) and FFTs of the weight functions combined with the
Toeplitz-plus-Hankel structure of trigonometric products (O(N^2 + M log M),
fast for large N).  ``benchmarks/bench_transforms.py`` measures the
crossover that ``transform="auto"`` uses.

The straight state ``a = 0`` gives the pencil ``hessian(0, sigma) = H0 +
sigma H1`` whose singular points are the critical imbalances of section 3:
:meth:`GalerkinDiscretization.sigma_c` (eq. (sigmac)) and
:meth:`GalerkinDiscretization.spectrum` (eqs. (omega) and (secsol)).  See
``docs/galerkin.md``.

This module is the discretisation only (layer "discretisations" of
:mod:`galerkin_rod._layers`): the user-facing :class:`galerkin_rod.GalerkinRod`
(:mod:`galerkin_rod.rods`) is :class:`GalerkinDiscretization` plus the front
door (``branch``, ``equilibria``, ``series``, ``pitchfork``), which calls the
solvers above this layer.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property, lru_cache
from typing import NamedTuple

import math

import numpy as np

from . import _kernels
from ._blas import single_threaded_blas
from .analytic import _critical_mode, mu0 as _mu0
from .basis import FourierDirichletBasis, LegendreDirichletBasis
from .energy import EnergyDensity
from .extrema import local_minimum
from .params import Params, check_int, check_scalar, check_vector
from .basis import next_fast_len

__all__ = [
    "GalerkinDiscretization",
    "RodFields",
    "straight_state",
    "PencilSpectrum",
    "straight_pencil",
    "pencil_spectrum",
    "DEFAULT_N_MODES",
    "FFT_CROSSOVER_N",
    "BATCH_FFT_WORK",
    "TRANSFORMS",
    "LARGE_N_MODES",
    "MEMORY_LIMIT",
    "LargeProblemWarning",
    "memory_estimate",
]

#: Default number of Fourier modes per field.  The straight-state quantities
#: (sigma_c, u_c, the pitchfork coefficients) are exact for any
#: ``n_modes >= 2``; 24 resolves sigma(eta) on the canonical primary branch to
#: 1e-9 for eta <= 0.10 (86 % of the way to the ellipticity limit at 0.1166),
#: where 16 reaches 1e-9 only up to eta = 0.08.  Closer to the limit the
#: continuum solution loses smoothness and 1e-9 needs N = 40 (eta = 0.11) and
#: 64 (eta = 0.115) (validation/branch_convergence.py, docs/branch.md).
DEFAULT_N_MODES = 24
#: ``max diag (|H0| + |H1|) / (2 pi N)^2`` of the straight-state Hessian in the canonical case
#: (eps, alpha, gamma) = (0.1, 0.2, 5) (the same for every N to 2 %):
#: the unit of :attr:`GalerkinRod.residual_scale`.
CANONICAL_DIAG = 0.0223
#: ``transform="auto"`` uses the FFT route for ``n_modes >= FFT_CROSSOVER_N``
#: (measured by benchmarks/bench_transforms.py; see docs/galerkin.md).
FFT_CROSSOVER_N = 48
#: :meth:`GalerkinRod.hessian_batch` uses the FFT moments for ``n_modes >= 8`` and
#: ``n_modes * T >= BATCH_FFT_WORK`` (benchmarks/bench_transforms.py, ``batch_hessian``:
#: dense wins at N = 4 for any T and at N = 8, T = 4; even at N = 8, T = 35 and
#: N = 16, T = 4; FFT 1.2-1.8 times faster at N = 24-48, T = 4 and 1.5-2.6 times at
#: N = 16-48, T = 35).
BATCH_FFT_WORK = 96
#: :meth:`GalerkinRod.hessian_batch` assembles FFT Hessians in chunks of
#: ``max(8, HESSIAN_CHUNK_VALUES // (4 N)^2)`` states: at N = 16-48 and T = 40 chunks of 8
#: were 1.3-2 times faster than one pass over the batch (the temporaries of a whole batch
#: leave the cache) and no slower than 1-4, while at N = 4-8 each chunk's fixed cost
#: (about 80 us) dominates, so small Hessians go in larger chunks (2026-12-16).
HESSIAN_CHUNK_VALUES = 2 ** 16


TRANSFORMS = ("auto", "dense", "fft")

#: Above this many modes :class:`GalerkinRod` warns (:class:`LargeProblemWarning`) before
#: building its tables: their cost grows 6-8 times per doubling of ``n_modes``
#: (O(N^2 M) products; ``benchmarks/bench_size_guard.py``, timings in
#: ``benchmarks/README.md``), and every branch step costs O(N^3) on top.
LARGE_N_MODES = 512
#: Largest memory (bytes) a :class:`GalerkinRod` may need (:func:`memory_estimate`);
#: ``None``: the machine's physical memory (``os.sysconf``).  Larger sizes are refused
#: with a ValueError before anything is allocated.
MEMORY_LIMIT = None


#: Passes and abscissae of the orbit-minimum search of :meth:`GalerkinRod._orbit_min` (the
#: bracket shrinks 32-fold a pass, to a spacing of h / 32768).  Measured against Brent's
#: method to ``xatol = 1e-12`` on the canonical branch (eta = 0.05, 0.1, 0.117, the Legendre
#: margin): within 3e-16 (17 abscissae: 3 passes err by up to 2.3e-12, 5 by 4e-16); 200 us
#: against 300 us for the scalar Brent search with ``xatol = 1e-9`` it replaces.
_ORBIT_PASSES, _ORBIT_POINTS = 3, 65


class LargeProblemWarning(UserWarning):
    """A :class:`GalerkinRod` so large that building it and tracing its branch take long."""


def memory_estimate(n_modes, n_quad):
    """Peak bytes of a :class:`GalerkinRod` of ``n_modes`` modes on ``n_quad`` nodes.

    From the arrays it allocates: the dense operator tables (``B`` and its
    transpose, ``V``, ``D``, ``[V; D]`` and transposes: ``38 M N`` doubles),
    the Gram and six pair-Gram matrices (``7 (4N)^2``) and the temporaries of
    the straight-state Hessians and their eigenproblem (about ``104 N^2``).
    Measured peak (tracemalloc) at N = 64-512: 374-375 doubles per N^2; this
    formula gives 376 at the default ``n_quad``.
    """
    N, M = int(n_modes), int(n_quad)
    return 8 * (38 * M * N + 216 * N * N)


def _physical_memory():
    import os
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        return None


def _guard_size(n_modes, n_quad):
    """ValueError if the rod cannot fit in memory; LargeProblemWarning if it will take long."""
    need = memory_estimate(n_modes, n_quad)
    limit = MEMORY_LIMIT if MEMORY_LIMIT is not None else _physical_memory()
    if limit is not None and need > limit:
        raise ValueError(f"n_modes = {n_modes} is too large: its dense matrices need about "
                         f"{_bytes_text(need)}, more than the {_bytes_text(limit)} of "
                         f"{'MEMORY_LIMIT' if MEMORY_LIMIT is not None else 'physical memory'}"
                         " (the default 24 modes resolve the canonical branch to 1e-9)")
    if n_modes > LARGE_N_MODES:
        import warnings
        warnings.warn(f"n_modes = {n_modes} > {LARGE_N_MODES}: building this rod needs about "
                      f"{_bytes_text(need)} and its cost grows 6-8 times per doubling of "
                      "n_modes (benchmarks/README.md, 'Size guard')",
                      LargeProblemWarning, stacklevel=3)


def _default_n_quad(n_modes):
    """The quadrature size :class:`FourierDirichletBasis` picks by default (checked in the tests)."""
    return next_fast_len(4 * n_modes + 1)


def _bytes_text(n):
    for unit in ("B", "KiB", "MiB", "GiB", "TiB", "PiB"):
        if n < 1024 or unit == "PiB":
            return f"{n:.3g} {unit}"
        n /= 1024.0

def _batch_fft(n_modes, T):
    """Whether :meth:`GalerkinRod.hessian_batch` takes the FFT route for T states."""
    return n_modes >= 8 and n_modes * T >= BATCH_FFT_WORK


# slots of w: 0 = mu, 1 = p = mu', 2 = q = theta'
_PAIRS = ((0, 0), (0, 1), (1, 1), (0, 2), (1, 2), (2, 2))
_FIRST = ((0,), (1,), (2,))


class RodFields(NamedTuple):
    """Fields of a state on points ``x``: ``mu = mu0 + xi``, ``theta`` and derivatives."""

    x: np.ndarray
    mu: np.ndarray
    mu_x: np.ndarray
    theta: np.ndarray
    theta_x: np.ndarray


class _DenseOperators:
    """Basis matrices on a quadrature rule for the fields ``(xi, xi', theta')``.

    Works for any basis with ``quadrature()``, ``vandermonde(x, deriv)`` and
    ``dim``; the unknown is ``[xi coefficients, theta coefficients]``.
    """

    def __init__(self, basis):
        x, w = basis.quadrature()
        self.w = w
        self.V = basis.vandermonde(x, 0)
        self.D = basis.vandermonde(x, 1)
        n, M = basis.dim, len(x)
        self.n, self.M = n, M
        B = np.zeros((3, M, 2 * n))
        B[0, :, :n], B[1, :, :n], B[2, :, n:] = self.V, self.D, self.D
        self.B = B.reshape(3 * M, 2 * n)
        self._Y = np.concatenate([self.V, self.D], axis=0)
        self.Yt, self.Dt = np.ascontiguousarray(self._Y.T), np.ascontiguousarray(self.D.T)
        self.Bt = np.ascontiguousarray(self.B.T)

    def fields(self, a):
        """``(xi, xi', theta')`` at the nodes, shape ``(3, M)``."""
        return (self.B @ a).reshape(3, self.M)

    def load(self, r):
        """``sum_i B_i^T W r_i`` for ``r`` of shape ``(3, M)``."""
        return self.B.T @ (r * self.w).ravel()

    def bilinear(self, d):
        """``sum_ij B_i^T W diag(d_ij) B_j`` from the six unique ``d`` rows
        ordered as ``_PAIRS`` (shape ``(6, M)``); :func:`galerkin_rod._kernels.bilinear`."""
        return _kernels.bilinear(self.V, self.D, self.Yt, self.Dt, d * self.w)

    # -- batches of states: a trailing axis of length T on every grid array ----------
    def fields_batch(self, A):
        """``(xi, xi', theta')`` of the states ``A`` (shape ``(T, 2 dim)``), shape ``(3, M, T)``."""
        return (self.B @ A.T).reshape(3, self.M, -1)

    def load_batch(self, r):
        """:meth:`load` of every column of ``r`` (shape ``(3, M, T)``); returns ``(T, 2 dim)``."""
        return (self.B.T @ (r * self.w[:, None]).reshape(3 * self.M, -1)).T

    def bilinear_batch(self, d):
        """:meth:`bilinear` of every column of ``d`` (shape ``(6, M, T)``); ``(T, 2 dim, 2 dim)``."""
        V, D, n, M = self.V, self.D, self.n, self.M
        d = np.ascontiguousarray(np.moveaxis(d * self.w[:, None], 2, 0))[..., None]  # (T, 6, M, 1)
        T = d.shape[0]
        left = np.empty((T, 2 * M, 2 * n))
        np.multiply(d[:, 0], V, out=left[:, :M, :n])
        left[:, :M, :n] += d[:, 1] * D
        np.multiply(d[:, 3], D, out=left[:, :M, n:])
        np.multiply(d[:, 1], V, out=left[:, M:, :n])
        left[:, M:, :n] += d[:, 2] * D
        np.multiply(d[:, 4], D, out=left[:, M:, n:])
        top = self._Y.T @ left                                     # (T, n, 2n)
        H = np.empty((T, 2 * n, 2 * n))
        H[:, :n, :] = top
        H[:, n:, :n] = np.swapaxes(top[:, :, n:], 1, 2)
        H[:, n:, n:] = D.T @ (d[:, 5] * D)
        return H


def _fft_hessians(basis, C, S, out=None):
    """Hessians from the moments ``C``, ``S`` (shape ``(..., 6, M//2 + 1)``, rows as _PAIRS).

    The Toeplitz-plus-Hankel route of the ``"fft"`` transform; leading axes
    are batch axes (one state or a batch of states); written into ``out`` if given.  With ``vv``, ``vd``,
    ``dd`` the weighted Gram matrices of the values and derivatives of the
    basis (:meth:`FourierDirichletBasis.weighted_gram`, weight ``d_r`` of
    pair ``r``)::

        H_xx = vv(d_0) + vd(d_1) + vd(d_1)^T + dd(d_2),
        H_xt = vd(d_3) + dd(d_4),      H_tt = dd(d_5),

    assembled block by block from Toeplitz and Hankel *views* of combined
    moment sequences (:meth:`FourierDirichletBasis.toeplitz_hankel`), without
    forming the Gram matrices: a product ``w_k w_l`` of wavenumbers stays an
    elementwise factor, while the pair ``X w_l + X^T w_k`` of the symmetric
    blocks folds into the sequences (``w_k + w_l`` and ``w_k - w_l`` are
    ``2 pi`` times ``k + l`` and ``k - l``: a Hankel and a Toeplitz index).
    The same numbers as the Gram route to rounding (``tests/test_galerkin.py``
    checks both against the dense quadrature), 2-4 times faster.
    """
    N, n = basis.n_modes, basis.dim
    w = basis.omega
    ww = np.multiply.outer(w, w)
    k = slice(1, N + 1)
    pm = np.pi * np.arange(C.shape[-1])
    # combined sequences: 0, 1 for H_xx (sine rows), 2, 3 for H_xx (mixed), 4-9 = d_3..d_5 / 2
    E = np.empty(C.shape[:-2] + (10, C.shape[-1]))
    E[..., 0, :] = 0.5 * C[..., 0, :] - pm * S[..., 1, :]
    E[..., 1, :] = 0.5 * C[..., 2, :]
    E[..., 2, :] = 0.5 * S[..., 0, :] + pm * C[..., 1, :]
    E[..., 3, :] = 0.5 * S[..., 2, :]
    E[..., 4:10:2, :] = 0.5 * C[..., 3:6, :]
    E[..., 5:10:2, :] = 0.5 * S[..., 3:6, :]
    Te, To, Hk = basis.toeplitz_hankel(E)
    te, to, hk = (lambda r, V=V: V[..., r, :, :] for V in (Te, To, Hk))
    H = np.empty(C.shape[:-2] + (2 * n, 2 * n)) if out is None else out
    xs, xc, ts, tc = slice(0, N), slice(N, n), slice(n, n + N), slice(n + N, 2 * n)
    # H_xx: sine-sine, sine-cosine, cosine-cosine (symmetric)
    out = H[..., xs, xs]
    np.subtract(te(0), hk(0), out=out)
    t = te(1) + hk(1)
    t *= ww
    out += t
    out = H[..., xs, xc]
    np.add(hk(2), to(2), out=out)
    np.negative(out, out=out)
    out += (S[..., 0, k] + C[..., 1, k] * w)[..., :, None]
    t = hk(3) - to(3)
    t *= ww
    out += t
    out = H[..., xc, xc]
    np.add(te(0), hk(0), out=out)
    vec = S[..., 1, k] * w - C[..., 0, k]
    out += vec[..., :, None] + (vec + C[..., 0, :1])[..., None, :]
    t = te(1) - hk(1)
    t *= ww
    out += t
    H[..., xc, xs] = np.swapaxes(H[..., xs, xc], -1, -2)
    # H_xt, block by block: (p3 + vec_l) w_l + p4 w_k w_l
    for out, p3, p4, vec in ((H[..., xs, ts], hk(5) + to(5), te(6) + hk(6), None),
                             (H[..., xs, tc], te(4) - hk(4), hk(7) - to(7), None),
                             (H[..., xc, ts], -(te(4) + hk(4)), hk(7) + to(7), C[..., 3, k]),
                             (H[..., xc, tc], to(5) - hk(5), te(6) - hk(6), S[..., 3, k])):
        np.multiply(p4, ww, out=out)
        if vec is not None:
            p3 += vec[..., None, :]
        p3 *= w
        out += p3
    H[..., n:, :n] = np.swapaxes(H[..., :n, n:], -1, -2)
    # H_tt
    for out, op, a, b in ((H[..., ts, ts], np.add, te(8), hk(8)),
                          (H[..., ts, tc], np.subtract, hk(9), to(9)),
                          (H[..., tc, tc], np.subtract, te(8), hk(8))):
        op(a, b, out=out)
        out *= ww
    H[..., tc, ts] = np.swapaxes(H[..., ts, tc], -1, -2)
    return H


def _check_sigma(sigma):
    return check_scalar("sigma", sigma)


@dataclass(frozen=True)
class PencilSpectrum:
    """Critical imbalances of the straight state from a discrete pencil.

    Attributes
    ----------
    sigma : ndarray
        The smallest positive ``sigma`` at which ``H0 + sigma H1`` is
        singular, increasing.
    family : tuple of str
        ``"2kpi"`` for modes odd under the Z2 symmetry
        ``(xi, theta)(x) -> (xi(1-x), -theta(1-x))`` (eq. (omega): u_c maps
        to -u_c) and ``"secsol"`` for even modes (roots of eq. (secsol)).
    parity : ndarray
        ``<S v, v> / <v, v>`` of each null vector (+-1 to rounding).
    modes : ndarray, shape ``(len(sigma), 2 dim)``
        Null vectors (coefficients in ``basis``), L2-normalised.
    basis : object
        The basis of the pencil.
    error_estimate : ndarray or None
        ``|sigma(n) - sigma(n')|`` against a finer basis, if computed.
    converged : bool
    reason : str
    """

    sigma: np.ndarray
    family: tuple
    parity: np.ndarray
    modes: np.ndarray = field(repr=False)
    basis: object = None
    error_estimate: np.ndarray | None = None
    converged: bool = True
    reason: str = ""


def straight_pencil(density, mu0, basis):
    """The straight-state Hessian pencil ``hessian(0, sigma) = H0 + sigma H1``.

    Parameters
    ----------
    density : EnergyDensity
    mu0 : float
        Straight state, eq. (mu0).
    basis : FourierDirichletBasis or LegendreDirichletBasis
        Basis for both fields.

    Returns
    -------
    H0, H1 : ndarray, shape ``(2 dim, 2 dim)``
        Second variation of E at u = 0 (eq. (d2E)) at sigma = 0 and its
        sigma-derivative ``d^2 E_sigma`` (affine in sigma).  Exact by
        quadrature: the straight-state derivatives of w are constants.
    """
    ops = _DenseOperators(basis)
    d0, d1 = _straight_partials(density, mu0)
    ones = np.ones(ops.M)
    return ops.bilinear(d0[:, None] * ones), ops.bilinear(d1[:, None] * ones)


def _straight_partials(density, mu0):
    """Second partials of w0 and w_sigma at the straight state (constants), ``_PAIRS`` order."""
    if density.surface == "truncated":      # the hot path's partial set, already built
        P0, P1 = density.partials_affine(mu0, 0.0, 0.0, _FIRST + _PAIRS)
        return P0[3:], P1[3:]
    return density.partials_affine(mu0, 0.0, 0.0, _PAIRS)


def _block_gram(basis):
    G = basis.gram()
    n = G.shape[0]
    out = np.zeros((2 * n, 2 * n))
    out[:n, :n] = out[n:, n:] = G
    return out


@lru_cache(maxsize=64)
def _fourier_tables(n_modes, n_quad):
    """Parameter-independent tables of a Fourier rod: operators, Gram matrix, signs.

    Shared (read-only) by every rod with the same ``(n_modes, n_quad)``; the
    basis object itself (which owns FFT plans, not thread-safe) is not shared.
    """
    basis = FourierDirichletBasis(n_modes, n_quad)
    ops = _DenseOperators(basis)
    gram, signs = _block_gram(basis), _symmetry_signs(basis)
    # Hessian of a uniform state: sum_r d_r pair_grams[r] for constant partials d (_PAIRS order)
    pair_grams = _pair_grams(ops)
    for arr in (ops.w, ops.V, ops.D, ops.B, ops._Y, ops.Yt, ops.Dt, ops.Bt, gram, signs, pair_grams):
        arr.flags.writeable = False
    return ops, gram, signs, pair_grams


def _pair_grams(ops):
    """``ops.bilinear`` of each one-hot constant partial (``_PAIRS`` order), from the three
    weighted Gram products ``A = V^T W V``, ``B = V^T W D``, ``C = D^T W D`` (the one-hot
    bilinears are blocks of them; six full bilinears cost a 2 x 80-mode first call 0.15 s)."""
    n = ops.n
    WV, WD = ops.w[:, None] * ops.V, ops.w[:, None] * ops.D
    A, B, C = ops.V.T @ WV, ops.V.T @ WD, ops.D.T @ WD
    out = np.zeros((6, 2 * n, 2 * n))
    out[0, :n, :n] = A
    out[1, :n, :n] = B + B.T
    out[2, :n, :n] = C
    out[3, :n, n:], out[3, n:, :n] = B, B.T
    out[4, :n, n:], out[4, n:, :n] = C, C.T
    out[5, n:, n:] = C
    return out


def _symmetry_signs(basis):
    r = basis.reflection_signs()
    return np.concatenate([r, -r])


def pencil_spectrum(H0, H1, basis, n):
    """The ``n`` smallest positive singular points of ``H0 + sigma H1``.

    Solves the symmetric-definite problem ``H1 v = lambda H0 v`` (``H0``
    positive definite: the straight state is stable at sigma = 0), so that
    ``sigma = -1/lambda``; each value is polished by the Rayleigh quotient
    ``sigma = -v.H0 v / v.H1 v`` (stationary at eigenvectors).  Galerkin
    values are upper bounds of the exact ones (min-max principle).

    Raises
    ------
    ValueError
        If ``H0`` is not positive definite, or the pencil has fewer than
        ``n`` positive critical values.
    """
    import scipy.linalg                 # the fallback of _critical only: not on the first call
    n = int(check_scalar("n", n, lo=1))
    try:
        lam, vec = scipy.linalg.eigh(H1, H0)
    except np.linalg.LinAlgError as exc:
        raise ValueError("the straight-state Hessian at sigma = 0 is not positive definite; "
                         f"the pencil cannot be solved ({exc})") from None
    neg = np.flatnonzero(lam < 0.0)
    if len(neg) < n:
        raise ValueError(f"n = {n} is outside the allowed range [1, {len(neg)}]: the pencil "
                         f"has only {len(neg)} positive critical values in this basis")
    V = vec[:, neg[:n]]
    sig = -np.einsum("ai,ab,bi->i", V, H0, V) / np.einsum("ai,ab,bi->i", V, H1, V)
    G = _block_gram(basis)
    S = _symmetry_signs(basis)
    norm2 = np.einsum("ai,ab,bi->i", V, G, V)
    parity = np.einsum("ai,ab,bi->i", S[:, None] * V, G, V) / norm2
    V = V / np.sqrt(norm2)
    order = np.argsort(sig)
    fam = tuple("2kpi" if p < 0 else "secsol" for p in parity[order])
    return PencilSpectrum(sig[order], fam, parity[order], V[:, order].T, basis)


def _certified_null_pair(H0, H1, candidate, shrink=1e-7, max_steps=6):
    """Null pair ``(sigma, v, residual)`` of ``H0 + sigma H1`` near ``candidate``, or None.

    Newton on ``(H0 + sigma H1) v = 0``, ``v[0] = 1``, continued while the
    steps shrink (at least one step: the residual alone does not see an error
    along the softest modes, and the pair feeds the Lyapunov-Schmidt
    coefficients, which amplify it); accepted only if the relative null
    residual is below 1e-12 and ``H0 + sigma (1 - shrink) H1`` has a Cholesky
    factorisation (no smaller positive critical value).
    """
    if candidate is None:
        return None
    sigma, v = candidate
    n = H0.shape[0]
    J = np.zeros((n + 1, n + 1))
    J[n, 0] = 1.0
    scale = np.linalg.norm(H0)
    last = np.inf
    rhs = np.zeros(n + 1)
    for _ in range(max_steps):
        H = H0 + sigma * H1
        rhs[:n] = H @ v
        J[:n, :n], J[:n, n] = H, H1 @ v
        try:
            step = np.linalg.solve(J, rhs)
        except np.linalg.LinAlgError:
            return None
        size = float(np.abs(step).max())
        if not np.isfinite(size):
            return None
        if size >= 0.5 * last:                  # no longer converging: rounding reached
            break
        v, sigma, last = v - step[:n], sigma - step[n], size
        if size <= 1e-15 * max(1.0, float(np.abs(v).max())):
            break
    res = float(np.linalg.norm((H0 + sigma * H1) @ v) / (scale * np.linalg.norm(v)))
    if not (res <= 1e-12 and sigma > 0.0):
        return None
    try:                                    # Cholesky: positive definite, or not
        np.linalg.cholesky(H0 + sigma * (1.0 - shrink) * H1)
    except np.linalg.LinAlgError:
        return None
    return float(sigma), v, res


def straight_state(density):
    """``mu0``: root of ``d_1 w(mu, 0, 0) = 0`` (eq. (mu00)) for this density.

    Starts from :func:`galerkin_rod.mu0` (eq. (mu0)) and takes Newton steps
    on ``d_1 w`` evaluated through the density itself, so that ``a = 0`` is
    an equilibrium of the discrete energy to rounding (``d_11 w > 0`` at the
    root: the straight state minimises ``w(mu, 0, 0)``).
    """
    m = float(_mu0(*density.params.as_tuple()))
    # truncated: the partial set of the Galerkin hot path (one polynomial set per density)
    ix, rows = ((_FIRST + _PAIRS, [0, 3]) if density.surface == "truncated"
                else (((0,), (0, 0)), [0, 1]))
    for _ in range(3):
        d1, d2 = density.partials_affine(m, 0.0, 0.0, ix)[0][rows]
        step = float(d1 / d2)
        m -= step
        if abs(step) <= 4 * np.finfo(float).eps * m:
            break
    return m


def _legendre_size(n):
    """Legendre pencil size for the first n critical values (docs/galerkin.md)."""
    return 24 + 8 * n


class GalerkinDiscretization:
    """Modal (Fourier-Galerkin) potential of the rod, E(a, sigma) and derivatives.

    The discretisation of :class:`galerkin_rod.GalerkinRod` (which adds the
    front door: ``branch``, ``equilibria``, ``equilibrium``, ``series``,
    ``pitchfork``); it satisfies :class:`galerkin_rod.problem.Discretization`
    but for ``pitchfork`` (a solver: :func:`galerkin_rod.reduction.modal_pitchfork`).

    Parameters
    ----------
    params : Params
        (eps, alpha, gamma), eq. (const).
    n_modes : int, optional
        Fourier modes per field (``N``; ``4 N`` unknowns).  Default
        :data:`DEFAULT_N_MODES`.
    surface : {"truncated", "exact"}
        Surface energy model of :class:`~galerkin_rod.energy.EnergyDensity`.
    transform : {"auto", "dense", "fft"}
        How grid values and gradient/Hessian integrals are computed; both
        give the same numbers to rounding.  ``"auto"``: FFT for
        ``n_modes >= FFT_CROSSOVER_N``.
    n_quad : int, optional
        Quadrature points (default: the smallest FFT-friendly ``M > 4 N``).
    compiled : optional
        Deprecated and ignored (a DeprecationWarning when given): the
        numba path was removed (docs/galerkin.md, section 3b); the
        argument goes in the next release.

    Raises
    ------
    ValueError
        On an invalid ``n_modes``, ``surface``, ``transform`` or ``n_quad``; for an ``n_modes`` whose matrices cannot fit in memory
        (:func:`memory_estimate` against :data:`MEMORY_LIMIT`), naming the
        memory needed.

    Warns
    -----
    LargeProblemWarning
        For ``n_modes > LARGE_N_MODES`` (512): the work takes long.
    galerkin_rod.analytic.NoBifurcationWarning
        From ``GalerkinRod.branch`` when ``sigma_c >= 1``.

    Notes
    -----
    ``mu0`` is the root of eq. (mu0) (:func:`galerkin_rod.mu0`), polished by
    Newton steps on ``d_1 w(mu, 0, 0)`` of this density; it is the same for
    both surface models (the surface terms agree at p = q = 0).
    """

    def __init__(self, params, n_modes=None, surface="truncated", transform="auto", n_quad=None,
                 compiled=None):
        if not isinstance(params, Params):
            raise TypeError(f"params must be a galerkin_rod.Params, got {type(params).__name__}")
        if transform not in TRANSFORMS:
            raise ValueError(f"transform = {transform!r} is not one of {TRANSFORMS}")
        if compiled is not None:
            import warnings
            warnings.warn("GalerkinRod(compiled=...) is ignored and will be removed: the numba "
                          "path was removed (docs/galerkin.md, section 3b)", DeprecationWarning,
                          stacklevel=2)
        self.params = params
        self.density = EnergyDensity(params, surface)
        self.surface = surface
        self.mu0 = straight_state(self.density)
        N = DEFAULT_N_MODES if n_modes is None else check_int("n_modes", n_modes, lo=1)
        _guard_size(N, _default_n_quad(N) if n_quad is None else check_int("n_quad", n_quad, lo=1))
        self.basis = FourierDirichletBasis(N, n_quad)
        self._ops, self._gram, self._signs, self._pair_grams = _fourier_tables(self.basis.n_modes,
                                                                               self.basis.n_quad)
        self.n_modes = self.basis.n_modes
        self.size = 2 * self.basis.dim
        if transform == "auto":
            transform = "fft" if self.n_modes >= FFT_CROSSOVER_N else "dense"
        self.transform = transform
        self._last_partials = None
        self._last_fields = None
        self._last_batch = None

    def __repr__(self):
        return (f"{type(self).__name__}({self.params!r}, n_modes={self.n_modes}, "
                f"surface={self.surface!r}, transform={self.transform!r})")

    # -- fields --------------------------------------------------------------
    def _check_a(self, a, name="a"):
        return check_vector(name, a, self.size, f"4 n_modes for n_modes = {self.n_modes}")

    def _grid(self, a, name="a"):
        """``(xi, xi', theta')`` on the quadrature grid."""
        a = self._check_a(a, name)
        if self.transform == "fft":
            n = self.basis.dim
            return self.basis.grid_values([a[:n], a[:n], a[n:]], [0, 1, 1])
        return self._ops.fields(a)

    def _args(self, a):
        z = self._grid(a)
        mu = self.mu0 + z[0]
        if mu.min() <= 0.0:
            raise ValueError(f"a gives mu = mu0 + xi = {mu.min()!r} <= 0 on the grid: outside the "
                             "admissible set mu > 0 where w is defined")
        return mu, z[1], z[2]

    def fields(self, a, x=None):
        """``mu = mu0 + xi``, ``mu'``, ``theta``, ``theta'`` at ``x`` (default grid).

        Returns
        -------
        RodFields
        """
        a = self._check_a(a)
        if x is None:
            x = self.basis.quadrature()[0]
        V, D = self.basis.vandermonde(x, 0), self.basis.vandermonde(x, 1)
        n = self.basis.dim
        ax, at = a[:n], a[n:]
        return RodFields(np.asarray(x, dtype=float), self.mu0 + V @ ax, D @ ax, V @ at, D @ at)

    def field_matrix(self):
        """``(B, w)``: grid fields ``(xi, xi', theta') = (B a).reshape(3, M)`` and weights.

        The discrete energy is ``sum_m w_m w(mu0 + xi_m, xi'_m, theta'_m)``; the
        gradient is ``B^T (w * dw)`` with ``dw`` the first partials on the grid
        (slot-major).  Read-only views (used by :mod:`galerkin_rod.series`).
        """
        B, w = self._ops.B.view(), self._ops.w.view()
        B.flags.writeable = w.flags.writeable = False
        return B, w

    # -- energy and derivatives -------------------------------------------------
    def energy(self, a, sigma):
        """``E(a, sigma) = int_0^1 w(mu0 + xi, xi', theta') dx`` (trapezoid rule)."""
        sigma = _check_sigma(sigma)
        mu, p, q = self._args(a)
        return float(self._ops.w @ self.density(mu, p, q, sigma))

    def _partials12(self, a, sigma, sigma_part):
        """First and second partials of w on the grid for state ``a``.

        w is affine in sigma, so one evaluation per state serves every sigma
        and the sigma-derivatives; the last state is cached (continuation asks
        for the gradient, the Hessian and ``gradient_sigma`` at the same point).
        """
        a = self._check_a(a)
        key = a.tobytes()
        if self._last_partials is None or self._last_partials[0] != key:
            self._last_partials = (key, self.density.partials_affine(*self._args(a), _FIRST + _PAIRS))
        P0, P1 = self._last_partials[1]
        d = P1 if sigma_part else P0 + sigma * P1
        return d[:3], d[3:]

    def _load(self, r):
        if self.transform == "fft":
            b = self.basis
            C, S = b.quad_coefficients(r)
            gx = b.load_vectors(C[0], S[0], 0) + b.load_vectors(C[1], S[1], 1)
            return np.concatenate([gx, b.load_vectors(C[2], S[2], 1)])
        return self._ops.load(r)

    def _bilinear(self, d):
        if self.transform == "dense":
            return self._ops.bilinear(d)
        return _fft_hessians(self.basis, *self.basis.quad_coefficients(d))

    def gradient(self, a, sigma, sigma_part=False):
        """``dE/da`` (length ``4 N``): ``sum_i B_i^T W dw_i``.

        ``sigma_part=True`` gives the gradient of ``E_sigma = dE/dsigma``.
        """
        sigma = _check_sigma(sigma)
        return self._load(self._partials12(a, sigma, sigma_part)[0])

    def hessian(self, a, sigma, sigma_part=False):
        """``d^2E/da^2`` (``4N x 4N``, symmetric): ``sum_ij B_i^T W diag(d2w_ij) B_j``."""
        sigma = _check_sigma(sigma)
        return self._bilinear(self._partials12(a, sigma, sigma_part)[1])

    def gradient_hessian(self, a, sigma):
        """``(gradient(a, sigma), hessian(a, sigma))`` sharing one field evaluation."""
        sigma = _check_sigma(sigma)
        d1, d2 = self._partials12(a, sigma, False)
        return self._load(d1), self._bilinear(d2)

    def gradient_sigma(self, a):
        """``d/dsigma`` of the gradient (E is affine in sigma)."""
        return self.gradient(a, 0.0, sigma_part=True)

    # -- batches of states (used by the batched Newton of the series predictor) -------
    def forget_states(self):
        """Drop the cached grid evaluations of the last state and the last batch (memory: a
        batch of T states holds ``18 M T`` numbers); the next evaluation recomputes them."""
        self._last_partials = self._last_fields = self._last_batch = None

    def _batch_partials(self, A):
        """``(P0, P1)``, shape ``(9, M, T)`` each, for the states ``A``.

        The last batch is cached row by row: a batch made of its rows (the
        Jacobians of states whose residuals were just evaluated) reuses it.
        """
        A = np.asarray(A, dtype=float)
        if A.ndim != 2 or A.shape[1] != self.size:
            raise ValueError(f"A has shape {A.shape}; expected (T, {self.size}) = (T, size)")
        keys = [row.tobytes() for row in A]
        last = self._last_batch
        if last is not None:
            cols = [last[0].get(k) for k in keys]
            if None not in cols:
                P0, P1 = last[1]
                if cols == list(range(P0.shape[2])):
                    return P0, P1
                return P0[:, :, cols], P1[:, :, cols]
        z = self._ops.fields_batch(A)
        mu = self.mu0 + z[0]
        if not np.all(np.isfinite(z)):
            raise ValueError("A gives non-finite fields on the grid")
        if mu.min() <= 0.0:
            raise ValueError(f"A gives mu = mu0 + xi = {mu.min()!r} <= 0 on the grid: outside "
                             "the admissible set mu > 0 where w is defined")
        self._last_batch = ({k: t for t, k in enumerate(keys)},
                            self.density.partials_affine(mu, z[1], z[2], _FIRST + _PAIRS))
        return self._last_batch[1]

    def gradient_batch(self, A, sigmas):
        """:meth:`gradient` of each row of ``A`` (``(T, size)``) at ``sigmas`` (``(T,)``): ``(T, size)``."""
        P0, P1 = self._batch_partials(A)
        return self._ops.load_batch(P0[:3] + np.asarray(sigmas, dtype=float) * P1[:3])

    def gradient_sigma_batch(self, A):
        """:meth:`gradient_sigma` of each row of ``A``: ``(T, size)``."""
        return self._ops.load_batch(self._batch_partials(A)[1][:3])

    def hessian_batch(self, A, sigmas):
        """:meth:`hessian` of each row of ``A`` at ``sigmas``: ``(T, size, size)``.

        Dense basis matrices for small batches, the FFT moments (Toeplitz-plus-
        Hankel products, O(N^2) per state) for larger ones (see
        :data:`BATCH_FFT_WORK`); the same numbers to rounding.
        """
        P0, P1 = self._batch_partials(A)
        d = P0[3:] + np.asarray(sigmas, dtype=float) * P1[3:]
        if not _batch_fft(self.n_modes, d.shape[2]):
            return self._ops.bilinear_batch(d)
        _, M, T = d.shape
        C, S = self.basis.quad_coefficients(np.moveaxis(d, 2, 0).reshape(6 * T, M))
        C, S = C.reshape(T, 6, -1), S.reshape(T, 6, -1)
        chunk = max(8, HESSIAN_CHUNK_VALUES // self.size ** 2)
        if T <= chunk:
            return _fft_hessians(self.basis, C, S)
        H = np.empty((T, self.size, self.size))
        for t in range(0, T, chunk):                # temporaries of a few states stay in cache
            _fft_hessians(self.basis, C[t:t + chunk], S[t:t + chunk], out=H[t:t + chunk])
        return H

    def hessian_sigma(self, a):
        """``d/dsigma`` of the Hessian: the matrix of ``d^2 E_sigma`` (eq. (fab))."""
        return self.hessian(a, 0.0, sigma_part=True)

    def d3(self, a, sigma, u, v):
        """The vector ``d^3 E(a, sigma)[u, v, .]`` (eq. (d3E) at a = 0).

        ``sum_k B_k^T W (sum_ij d3w_ijk z(u)_i z(v)_j)``.
        """
        sigma = _check_sigma(sigma)
        T = self.density.tensor(*self._args(a), sigma, 3)
        zu, zv = self._grid(u, "u"), self._grid(v, "v")
        return self._load(np.einsum("ijkm,im,jm->km", T, zu, zv))

    def d4(self, a, sigma, u, v, w, z):
        """The number ``d^4 E(a, sigma)[u, v, w, z]`` (eq. (d4E) at a = 0)."""
        sigma = _check_sigma(sigma)
        T = self.density.tensor(*self._args(a), sigma, 4)
        zs = [self._grid(c, n) for c, n in ((u, "u"), (v, "v"), (w, "w"), (z, "z"))]
        return float(np.einsum("ijklm,im,jm,km,lm,m->", T, *zs, self._ops.w))

    # -- inner products, amplitude, symmetry ------------------------------------
    def gram(self):
        """L2 Gram matrix of ``u = (xi, theta)``: ``<u, v> = a_u . G a_v``."""
        return self._gram.copy()

    def amplitude_vector(self):
        """``l`` with ``eta = l . a = <u, u_c> / <u_c, u_c>`` (decomposition (decomp))."""
        c = self.critical_vector()
        Gc = self._gram @ c
        return Gc / (c @ Gc)

    def amplitude(self, a):
        """The Lyapunov-Schmidt amplitude ``eta = <u, u_c> / <u_c, u_c>``."""
        return float(self.amplitude_vector() @ self._check_a(a))

    def symmetry_signs(self):
        """Signs of the Z2 action ``(xi, theta)(x) -> (xi(1-x), -theta(1-x))``."""
        return self._signs.copy()

    def symmetry(self, a):
        """Image of ``a`` under the Z2 symmetry of E (w is even in mu')."""
        return self._signs * self._check_a(a)

    # -- straight state ------------------------------------------------------------
    def straight_pencil(self):
        """``(H0, H1)`` with ``hessian(0, sigma) = H0 + sigma H1``."""
        H0, H1 = self._straight_hessians
        return H0.copy(), H1.copy()

    @cached_property
    @single_threaded_blas
    def _critical(self):
        """``(sigma_c, u_c, null residual)`` of the straight-state pencil.

        Fast route: the closed forms (eqs. (sigmac), (K)) give a candidate
        null pair ``(sigma, u_c = (sin 2 pi x, kappa (1 - cos 2 pi x)))`` that
        is corrected by Newton on ``(H0 + sigma H1) v = 0`` in this basis and
        then *certified* from the modal pencil alone: the null residual must
        be at rounding level and ``H0 + sigma (1 - 1e-7) H1`` must be positive
        definite (Cholesky), which proves that no critical value of the
        discrete pencil lies in ``(0, sigma (1 - 1e-7)]`` (the inertia of the
        definite pencil is monotone in sigma).  If any check fails -- or for
        parameters without a closed-form candidate -- the generalized
        eigenproblem of :func:`pencil_spectrum` decides.
        """
        if self.params.gamma == 0.0:
            raise ValueError("gamma = 0.0: without surface tension the straight state never "
                             "bifurcates (sigma_c is infinite), so there is no sigma_c, critical "
                             "vector, pitchfork or branch")
        H0, H1 = self._straight_hessians
        pair = _certified_null_pair(H0, H1, self._closed_form_candidate())
        if pair is not None:
            return pair
        sp = pencil_spectrum(H0, H1, self.basis, 1)
        sc, v = float(sp.sigma[0]), sp.modes[0]
        v = v / v[0]          # paper normalisation: xi_c = sin(2 pi x)
        res = np.linalg.norm((H0 + sc * H1) @ v) / np.linalg.norm(H0)
        return sc, v, res

    @cached_property
    def _straight_hessians(self):
        """``(H0, H1)``: at the straight state the partials of w are constants, so the
        Hessian is ``sum_ij d_ij G_ij`` with the basis tables ``G_ij = B_i^T W B_j``."""
        P0, P1 = _straight_partials(self.density, self.mu0)
        G = self._pair_grams
        H = (np.stack([P0, P1]) @ G.reshape(6, -1)).reshape(2, *G.shape[1:])
        return H[0], H[1]

    @cached_property
    def residual_scale(self):
        """Scale of the gradient of this problem relative to the canonical case (item: scale-aware tolerances).

        ``max_k (|H0_kk| + |H1_kk|) / ((2 pi N)^2 CANONICAL_DIAG)``: the largest
        diagonal entry of the straight-state Hessian (``H0 + sigma H1``), per
        ``(2 pi N)^2`` (it grows like the square of the highest wavenumber),
        relative to its canonical value :data:`CANONICAL_DIAG`.  Newton
        tolerances on the gradient (``newton_tol``, ``tol`` of the correctors)
        are multiplied by it, so they mean the same at gamma = 1e4 (scale ~
        7e3) or eps = 1e-3 (scale ~ 4e-4) as in the canonical case (scale 1).
        """
        H0, H1 = self._straight_hessians
        diag = float(np.max(np.abs(np.diag(H0)) + np.abs(np.diag(H1))))
        return diag / ((2.0 * math.pi * self.n_modes) ** 2 * CANONICAL_DIAG)

    def _closed_form_candidate(self):
        """``(sigma, v)`` from eqs. (sigmac) and (K), or None (gamma = 0)."""
        if self.params.gamma == 0.0:
            return None
        cm = _critical_mode(self.params)          # branch() says if sigma_c >= 1
        v = np.zeros(self.size)
        v[0] = 1.0                                     # xi: sin(2 pi x)
        v[self.basis.dim + self.n_modes] = cm.kappa    # theta: kappa (1 - cos 2 pi x)
        return float(cm.sigma_c), v

    def sigma_c(self):
        """Smallest positive sigma at which ``H0 + sigma H1`` is singular, eq. (sigmac).

        Exact up to rounding for every ``n_modes >= 1`` (the 2 pi mode lies in
        the basis).

        Raises
        ------
        ValueError
            If ``gamma = 0``: there is no bifurcation (sigma_c is infinite).
        """
        return self._critical[0]

    def critical_vector(self):
        """Coefficients of the null vector ``u_c`` of ``H(sigma_c)``, eq. (Nuc).

        Normalised as in the paper, ``u_c = (sin 2 pi x, kappa (1 - cos 2 pi x))``:
        the ``sin 2 pi x`` coefficient of ``xi`` is 1.
        """
        return self._critical[1].copy()

    def kappa(self):
        """``kappa`` of eq. (K) read off the modal null vector."""
        return float(self._critical[1][self.basis.dim + self.n_modes])

    @single_threaded_blas
    def spectrum(self, n=4, basis="legendre", n_basis=None, tol=None):
        """The ``n`` smallest positive critical imbalances of the straight state.

        Parameters
        ----------
        n : int
        basis : {"legendre", "fourier"}
            ``"fourier"`` uses this rod's pencil: exact on the 2k*pi family
            (eq. (omega)) but only algebraically convergent on the secsol
            family (eq. (secsol)), whose modes are not periodic.
            ``"legendre"`` uses a Shen-Legendre pencil, spectrally convergent
            on both; its size defaults to ``24 + 8 n`` and the result carries
            the difference against a pencil 16 functions larger as
            ``error_estimate`` (``converged`` if below 1e-12 relative).
        n_basis : int, optional
            Legendre functions per field.
        tol : float, optional
            Absolute tolerance on the critical values (Legendre basis): the
            pencil grows by 16 functions until ``error_estimate <= tol``, up to
            512 (then ``converged`` is False and ``reason`` says so).

        Returns
        -------
        PencilSpectrum
        """
        n = int(check_scalar("n", n, lo=1))
        if basis == "fourier":
            return pencil_spectrum(*self.straight_pencil(), self.basis, n)
        if basis != "legendre":
            raise ValueError(f"basis = {basis!r} is not one of ('legendre', 'fourier')")
        L = _legendre_size(n) if n_basis is None else int(check_scalar("n_basis", n_basis, lo=2))
        if tol is not None:
            tol = check_scalar("tol", tol, lo=0.0, lo_open=True)

        def pencil(size):
            b = LegendreDirichletBasis(size)
            return pencil_spectrum(*straight_pencil(self.density, self.mu0, b), b, n)

        out = [pencil(L), pencil(L + 16)]
        err = np.abs(out[0].sigma - out[1].sigma)
        while tol is not None and not np.all(err <= tol) and L + 32 <= 512:
            L += 16
            out = [out[1], pencil(L + 16)]
            err = np.abs(out[0].sigma - out[1].sigma)
        limit = 1e-12 * out[1].sigma if tol is None else tol
        ok = bool(np.all(err <= limit)) and out[0].family == out[1].family
        reason = "" if ok else (f"Legendre pencil of size {L} and {L + 16} differ by "
                                f"{err.max():.3g}; increase n_basis")
        sp = out[0]
        return PencilSpectrum(sp.sigma, sp.family, sp.parity, sp.modes, sp.basis, err, ok, reason)

    # -- events --------------------------------------------------------------------------
    def _grid_fields(self, a):
        """``fields(a)`` on the quadrature grid, cached for the last state (the basis
        matrices of the quadrature operators: no Vandermonde matrix is formed per call)."""
        a = self._check_a(a)
        key = a.tobytes()
        if self._last_fields is None or self._last_fields[0] != key:
            ops, n = self._ops, self.basis.dim
            ax, at = a[:n], a[n:]
            self._last_fields = (key, RodFields(self.basis.quadrature()[0], self.mu0 + ops.V @ ax,
                                                ops.D @ ax, ops.V @ at, ops.D @ at))
        return self._last_fields[1]

    def _orbit_min(self, a, fn):
        """Minimum over x in [0, 1] of ``fn(mu, mu', theta')`` for the state ``a``.

        Grid minimum on the quadrature grid, refined on the trigonometric
        interpolant (the modal fields are exact there) in the two neighbouring
        cells by the vectorised search of the orbit minima
        (:func:`galerkin_rod.extrema.local_minimum`: :data:`_ORBIT_PASSES`
        passes of :data:`_ORBIT_POINTS` abscissae and a parabola through the last three);
        a function constant on the grid (the straight state) is that constant.
        """
        f = self._grid_fields(a)
        vals = fn(f.mu, f.mu_x, f.theta_x)
        j = int(np.argmin(vals))
        if vals[j] == vals.max():              # constant (the straight state): nothing to refine
            return float(vals[j])
        return float(local_minimum(self._point_fields_fn(a, fn), f.x[j], 1.0 / vals.size,
                                    float(vals[j]), passes=_ORBIT_PASSES,
                                    points=_ORBIT_POINTS))

    def _point_fields_fn(self, a, fn):
        """``x -> fn(mu(x), mu'(x), theta'(x))`` at an array of abscissae (the orbit-minimum
        refinement): direct trigonometric sums, cheaper than :meth:`fields` for a few x."""
        a = self._check_a(a)
        n, N, om = self.basis.dim, self.n_modes, self.basis.omega
        xs, xc, ts, tc = a[:N], a[N:n], a[n:n + N], a[n + N:]
        cx, ct = np.concatenate([om * xc, om * xs]), np.concatenate([om * tc, om * ts])
        mu0 = self.mu0

        def g(x):
            arg = np.multiply.outer(np.asarray(x, dtype=float), om)
            s, c = np.sin(arg), np.cos(arg)
            sc = np.concatenate([s, c], axis=-1)
            mu = mu0 + s @ xs + (1.0 - c) @ xc
            return fn(mu, sc @ cx, sc @ ct)

        return g

    def crease_margin(self, a, sigma=None):
        """``min_x 1 - (eps/2) mu^2 |theta'|``: zero when a face fibre reaches zero length.

        ``det F`` on the apical/basal face (section 2.1); see
        :meth:`galerkin_rod.energy.EnergyDensity.crease_margin`.
        """
        return self._orbit_min(a, lambda mu, p, q: self.density.crease_margin(mu, q))

    def legendre_margin(self, a, sigma):
        """``min_x det L / (|w_pp| w_qq)``: zero where ellipticity is lost.

        ``L`` is the Legendre matrix of w in (mu', theta'); past its first
        zero the continuum problem is ill-posed (see ``docs/branch.md``).
        """
        return self._orbit_min(a, lambda mu, p, q: self.density.legendre_margin(mu, p, q, sigma))

    def with_modes(self, n_modes):
        """The same discretisation with ``n_modes`` modes (:class:`~galerkin_rod.problem.NestedDiscretization`).

        Same class, ``params`` and ``surface``, default ``transform`` and
        ``n_quad``; this rod itself when ``n_modes == self.n_modes``.  How the
        solvers reach the basis twice as large (the 2N error checks) and climb
        the levels of a tolerance without naming a class: a
        :class:`galerkin_rod.GalerkinRod` yields a ``GalerkinRod``.
        """
        if int(n_modes) == self.n_modes:
            return self
        return type(self)(self.params, n_modes, surface=self.surface)

    def embed(self, a, n_modes):
        """The state ``a`` in the basis of ``n_modes >= self.n_modes`` modes (the modes are nested).

        Zero-pads each of the four coefficient blocks (``xi`` and ``theta``,
        sine and ``1 - cos`` modes): the same fields, exactly.
        """
        a = self._check_a(a)
        N = self.n_modes
        if int(n_modes) < N:
            raise ValueError(f"n_modes = {n_modes!r} is outside the allowed range [{N}, inf): "
                             "embedding cannot drop modes")
        out = np.zeros(8 * int(n_modes) // 2)
        M = int(n_modes)
        for j in range(4):
            out[j * M:j * M + N] = a[j * N:(j + 1) * N]
        return out

    def modal_tail(self, a):
        """Resolution test of a state: the largest top-quarter coefficient over the largest one.

        For each of the four coefficient blocks (``xi`` sine and cosine modes,
        ``theta`` sine and cosine modes) the ratio of the largest ``|a_k|``
        among the top quarter of the modes to the largest ``|a_k|`` of the block;
        the maximum over the blocks.  A resolved smooth profile has a tail near
        rounding; a tail of 1e-3 or more means that the basis does not hold the
        profile (Chebfun's chopping idea applied to a fixed basis).
        """
        a = self._check_a(a)
        n, N = self.basis.dim, self.n_modes
        k = max(1, N // 4)
        out = 0.0
        for blk in (a[:N], a[N:n], a[n:n + N], a[n + N:]):
            top = float(np.max(np.abs(blk)))
            if top > 0.0:
                out = max(out, float(np.max(np.abs(blk[-k:]))) / top)
        return out

    def legendre_margins(self, A, sigmas, refine_below=0.05):
        """:meth:`legendre_margin` of each row of ``A`` at ``sigmas``, batched.

        The margin is taken on the quadrature grid for all states at once; a
        state whose grid minimum is below ``refine_below`` gets the continuous
        minimum of :meth:`legendre_margin` (the grid minimum overstates the true
        one by at most ``|m''| h^2 / 8``, far below 0.05 on these grids).
        """
        A = np.atleast_2d(np.asarray(A, dtype=float))
        sigmas = np.atleast_1d(np.asarray(sigmas, dtype=float))
        P0, P1 = self._batch_partials(A)
        pp, pq, qq = (P0[k] + sigmas * P1[k] for k in (5, 7, 8))
        m = ((pp * qq - pq * pq) / (np.abs(pp) * qq)).min(axis=0)
        for t in np.flatnonzero(~(m >= refine_below)):
            m[t] = self.legendre_margin(A[t], sigmas[t])
        return m

    def event_functions(self):
        """Test functions of the ``crease`` and ``ellipticity`` events (continuation protocol)."""
        return {"crease": self.crease_margin, "ellipticity": self.legendre_margin}
