"""Spectral bases on [0, 1] with the Dirichlet conditions built in.

Two bases, both objects in the style of shenfun's ``FunctionSpace``: the
boundary conditions live in the basis, so every coefficient vector is an
admissible field (``xi`` or ``theta`` vanishing at x = 0 and x = 1, section
2.7 of the paper).

:class:`FourierDirichletBasis`
    ``s_k = sin(2 pi k x)`` and ``c_k = 1 - cos(2 pi k x)``, ``k = 1..N``:
    the 1-periodic trigonometric polynomials of degree ``N`` that vanish at
    ``x = 0`` (hence at ``x = 1``).  It holds the critical mode ``u_c`` of
    eq. (Nuc) and the second-order correction ``u~_etaeta`` of eq. (Upsi)
    exactly, and it converges spectrally on the primary branch, whose
    equilibria are 1-periodic (``docs/galerkin.md``).  Quadrature: the
    uniform periodic trapezoid rule, exact for trigonometric polynomials of
    degree < M; products are evaluated by FFT or by dense matrices.

:class:`LegendreDirichletBasis`
    Shen's ``phi_k = L_k(2x - 1) - L_{k+2}(2x - 1)``, ``k = 0..n-1``:
    polynomials of degree <= n + 1 vanishing at both ends.  It is used for
    the spectrum of the straight state (the ``secsol`` modes of eq. (secsol)
    are not periodic, so the Fourier basis converges on them only
    algebraically).  Quadrature: Gauss-Legendre.

Both bases expose the same interface used by :mod:`galerkin_rod.galerkin`:
``dim``, ``quadrature()``, ``vandermonde(x, deriv)``, ``evaluate``,
``gram()``, ``project`` and ``reflection_signs()``.

References
----------
J. Shen, "Efficient spectral-Galerkin method I. Direct solvers of second- and
fourth-order equations using Legendre polynomials", SIAM J. Sci. Comput. 15
(1994) 1489-1505.
"""
from __future__ import annotations

import math

import numpy as np
from numpy.lib.stride_tricks import as_strided
from numpy.polynomial import legendre as npleg

from .params import check_array, check_scalar

__all__ = [
    "FourierDirichletBasis",
    "LegendreDirichletBasis",
    "RealFFT",
    "fft_backend",
]

_TWO_PI = 2.0 * math.pi


#: pyfftw's scipy.fft backend module (``pyfftw.interfaces.scipy_fft``), ``False`` without
#: pyfftw, ``None`` until the first FFT asks for it: importing pyfftw imports dask.array when
#: dask is installed, so it happens only where an FFT runs, never in ``import galerkin_rod``
_FFTW = None


def _fftw():
    """``pyfftw.interfaces.scipy_fft`` (with its plan cache on), or ``None`` without pyfftw."""
    global _FFTW
    if _FFTW is None:
        try:
            from pyfftw.interfaces import cache, scipy_fft
        except ImportError:  # pragma: no cover - exercised only without pyfftw
            _FFTW = False
        else:
            cache.enable()
            _FFTW = scipy_fft
    return _FFTW or None


#: Transforms of fewer values (``rows * n``) than this run on numpy.fft's pocketfft:
#: there pyfftw is no faster (10 x 200: 8.5 us pocketfft, 11 us pyfftw; 60 x 256: 27 us both),
#: and importing it costs 0.27 s (it imports dask.array), more than a whole default call.
#: From 200 x 512 on pyfftw is 7-30 % faster (measured on this machine, 2026-12-16).
#: ``numpy.fft`` and ``scipy.fft`` run the same pocketfft (bit-identical, equally fast at
#: 1-240 x 100-400 values, 2026-12-16); numpy's is loaded with numpy, scipy.fft costs a
#: fresh process 60-100 ms of imports (scipy.special among them).
PYFFTW_MIN_VALUES = 100_000


def fft_backend(values=None):
    """Name of the FFT library a transform of ``values`` numbers uses: ``"pyfftw"`` or
    ``"numpy"`` (below :data:`PYFFTW_MIN_VALUES`, or without pyfftw)."""
    if values is not None and values < PYFFTW_MIN_VALUES:
        return "numpy"
    return "pyfftw" if _fftw() is not None else "numpy"


def next_fast_len(target):
    """The smallest ``2^a 3^b 5^c >= target``: ``scipy.fft.next_fast_len(target, real=True)``
    (the same numbers, checked in the tests) without importing scipy.fft."""
    target = int(target)
    if target <= 6:
        return max(target, 1)
    best = 1 << (target - 1).bit_length()          # a power of two is always a candidate
    p5 = 1
    while p5 < best:
        p35 = p5
        while p35 < best:
            # the smallest power of two that lifts p35 to the target
            q = -(-target // p35)
            cand = p35 << (q - 1).bit_length()
            best = min(best, cand)
            p35 *= 3
        p5 *= 5
    return best


class RealFFT:
    """Real FFTs of arrays of shape ``(rows, M)`` along the last axis.

    ``forward(f)`` returns ``F_m = (1/M) sum_j f_j exp(-2 pi i m j / M)``,
    ``m = 0..M//2`` (so ``Re F_m`` and ``-Im F_m`` are the trapezoid
    quadratures of ``f cos(2 pi m x)`` and ``f sin(2 pi m x)``);
    ``backward(F)`` is its inverse for Hermitian data,
    ``f_j = sum_m F_m exp(2 pi i m j / M)`` over all ``m`` (no scaling).

    The transforms are pyfftw's ``rfft``/``irfft`` (its scipy.fft interface,
    ``pyfftw.interfaces.scipy_fft``, FFTW plans cached) when pyfftw is
    installed and the transform holds at least :data:`PYFFTW_MIN_VALUES`
    numbers, ``numpy.fft``'s otherwise; both give the same numbers to
    rounding.  pyfftw is imported by the first such ``RealFFT``.
    """

    def __init__(self, n, rows):
        self.n = int(check_scalar("n", n, lo=1))
        self.rows = int(check_scalar("rows", rows, lo=1))
        fftw = _fftw() if fft_backend(self.n * self.rows) == "pyfftw" else None
        self.backend = "numpy" if fftw is None else "pyfftw"
        self._rfft, self._irfft = (np.fft.rfft, np.fft.irfft) if fftw is None else (
            fftw.rfft, fftw.irfft)

    def forward(self, f):
        """Normalised real DFT of ``f`` (shape ``(rows, M)``)."""
        out = self._rfft(f, axis=-1)
        out *= 1.0 / self.n
        return out

    def backward(self, F):
        """Inverse of :meth:`forward` (shape ``(rows, M//2 + 1)`` in)."""
        out = self._irfft(F, n=self.n, axis=-1)
        out *= self.n
        return out


def _check_modes(name, n):
    v = check_scalar(name, n, lo=1)
    if v != int(v):
        raise ValueError(f"{name} = {n!r} is not an integer >= 1")
    return int(v)


def _points(x):
    return check_array("x", np.atleast_1d(np.asarray(x, dtype=float)))


class FourierDirichletBasis:
    """Full-period Fourier basis with ``u(0) = u(1) = 0``.

    Coefficient layout (length ``dim = 2 N``): ``[a_1..a_N, b_1..b_N]`` with
    ``u(x) = sum_k a_k sin(2 pi k x) + b_k (1 - cos(2 pi k x))``.

    Parameters
    ----------
    n_modes : int
        Highest wavenumber ``N >= 1``.
    n_quad : int, optional
        Number of trapezoid points ``M``.  Default: the smallest FFT-friendly
        size (:func:`next_fast_len`) with ``M > 4 N``, so that products
        of up to four basis functions (degree <= 4 N) are integrated exactly.
        Larger values de-alias non-polynomial integrands further.

    Raises
    ------
    ValueError
        If ``n_modes < 1`` or ``n_quad <= 4 n_modes``.
    """

    family = "fourier"

    def __init__(self, n_modes, n_quad=None):
        self.n_modes = _check_modes("n_modes", n_modes)
        N = self.n_modes
        if n_quad is None:
            n_quad = next_fast_len(4 * N + 1)
        M = _check_modes("n_quad", n_quad)
        if M <= 4 * N:
            raise ValueError(f"n_quad = {n_quad!r} is outside the allowed range "
                             f"[{4 * N + 1}, inf) for n_modes = {N} (products of four "
                             "basis functions must be integrated exactly)")
        self.n_quad = M
        self.dim = 2 * N
        self.k = np.arange(1, N + 1)
        self.omega = _TWO_PI * self.k
        self._fft = {}

    def __repr__(self):
        return f"FourierDirichletBasis(n_modes={self.n_modes}, n_quad={self.n_quad})"

    # -- grid and quadrature ------------------------------------------------
    def quadrature(self):
        """Trapezoid nodes ``x_j = j / M`` and weights ``1 / M``, ``j = 0..M-1``."""
        M = self.n_quad
        return np.arange(M) / M, np.full(M, 1.0 / M)

    def _transform(self, rows):
        fft = self._fft.get(rows)
        if fft is None:
            fft = self._fft[rows] = RealFFT(self.n_quad, rows)
        return fft

    # -- evaluation ---------------------------------------------------------
    def vandermonde(self, x, deriv=0):
        """Values (``deriv=0``) or first derivatives (``deriv=1``) of the basis.

        Returns an array of shape ``(len(x), 2 N)``.
        """
        x = _points(x)
        arg = np.multiply.outer(x, self.omega)
        if deriv == 0:
            return np.hstack([np.sin(arg), 1.0 - np.cos(arg)])
        if deriv == 1:
            return np.hstack([np.cos(arg), np.sin(arg)]) * np.tile(self.omega, 2)
        raise ValueError(f"deriv = {deriv!r} is not one of (0, 1)")

    def trig_coefficients(self, coef, deriv=0):
        """``(A, B)`` with ``u^(deriv) = sum_m A_m cos(2 pi m x) + B_m sin(2 pi m x)``.

        ``A`` has entries ``m = 0..N`` and ``B`` entries ``m = 1..N``; ``coef``
        may carry leading batch axes.
        """
        coef = np.asarray(coef, dtype=float)
        N = self.n_modes
        a, b = coef[..., :N], coef[..., N:]
        A = np.zeros(coef.shape[:-1] + (N + 1,))
        if deriv == 0:
            A[..., 0] = b.sum(axis=-1)
            A[..., 1:] = -b
            return A, a.copy()
        if deriv == 1:
            A[..., 1:] = self.omega * a
            return A, self.omega * b
        raise ValueError(f"deriv = {deriv!r} is not one of (0, 1)")

    def grid_values(self, coefs, derivs):
        """Fields on the quadrature grid by one inverse FFT.

        Parameters
        ----------
        coefs : sequence of ndarray, each of length ``2 N``
        derivs : sequence of int (0 or 1), same length

        Returns
        -------
        ndarray, shape ``(len(coefs), M)``
        """
        rows = len(coefs)
        N = self.n_modes
        F = np.zeros((rows, self.n_quad // 2 + 1), dtype=complex)
        for r, (c, d) in enumerate(zip(coefs, derivs)):
            A, B = self.trig_coefficients(c, d)
            F[r, 0] = A[0]
            F[r, 1:N + 1] = 0.5 * (A[1:] - 1j * B)
        return self._transform(rows).backward(F)

    def evaluate(self, coef, x=None, deriv=0):
        """``u(x)`` (or ``u'(x)``) for coefficients ``coef`` of length ``2 N``.

        ``x=None`` evaluates on the quadrature grid by FFT; otherwise by the
        closed-form basis functions at the given points.
        """
        coef = self._check_coef(coef)
        if x is None:
            return self.grid_values([coef], [deriv])[0]
        return self.vandermonde(x, deriv) @ coef

    def _check_coef(self, coef):
        coef = np.asarray(coef, dtype=float)
        if coef.shape != (self.dim,):
            raise ValueError(f"coef has shape {coef.shape}; expected ({self.dim},) "
                             f"for n_modes = {self.n_modes}")
        return check_array("coef", coef)

    # -- inner products -----------------------------------------------------
    def gram(self):
        """Exact L2 Gram matrix ``int_0^1 phi_i phi_j dx`` (closed form).

        ``<s_j, s_k> = delta_jk / 2``, ``<s_j, c_k> = 0``,
        ``<c_j, c_k> = 1 + delta_jk / 2``.
        """
        N = self.n_modes
        G = np.zeros((2 * N, 2 * N))
        G[:N, :N] = 0.5 * np.eye(N)
        G[N:, N:] = 1.0 + 0.5 * np.eye(N)
        return G

    def quad_coefficients(self, w):
        """Trapezoid cosine/sine moments of grid functions, by one real FFT.

        Parameters
        ----------
        w : ndarray, shape ``(rows, M)``

        Returns
        -------
        C, S : ndarray, shape ``(rows, M//2 + 1)``
            ``C_m = sum_j w_j cos(2 pi m x_j) / M``,
            ``S_m = sum_j w_j sin(2 pi m x_j) / M``.
        """
        w = np.asarray(w, dtype=float)
        F = self._transform(w.shape[0]).forward(w)
        return F.real, -F.imag

    def load_vectors(self, C, S, deriv):
        """``int w phi_a^(deriv) dx`` for all basis functions, from moments.

        ``C``, ``S`` as returned by :meth:`quad_coefficients` (leading axes
        are batch axes).  Exact identities: ``int w s_k = S_k``,
        ``int w c_k = C_0 - C_k``, ``int w s_k' = 2 pi k C_k``,
        ``int w c_k' = 2 pi k S_k``.
        """
        N = self.n_modes
        if deriv == 0:
            return np.concatenate([S[..., 1:N + 1], C[..., :1] - C[..., 1:N + 1]], axis=-1)
        if deriv == 1:
            return np.concatenate([C[..., 1:N + 1], S[..., 1:N + 1]], axis=-1) * np.tile(self.omega, 2)
        raise ValueError(f"deriv = {deriv!r} is not one of (0, 1)")

    def toeplitz_hankel(self, X):
        """Views ``(Te, To, Hk)`` of moment sequences ``X`` (shape ``(..., L)``, ``L > 2 N``).

        For ``j, k = 1..N``: ``Te[..., j, k] = X_|j-k|`` (even Toeplitz),
        ``To[..., j, k] = sgn(j - k) X_|j-k|`` (odd Toeplitz, for sine moments,
        ``S_-m = -S_m``) and ``Hk[..., j, k] = X_{j+k}`` (Hankel), each of shape
        ``(..., N, N)``: strided views of a copy of ``4 N`` numbers per sequence,
        so that the weighted products below cost no gather of ``N^2`` indices.
        Read-only.
        """
        N = self.n_modes
        X = np.asarray(X, dtype=float)
        ext = np.empty(X.shape[:-1] + (2, 2 * N - 1))   # X_|m| and sgn(m) X_|m|, m = 1-N..N-1
        head = X[..., N - 1:0:-1]
        ext[..., 0, :N - 1] = head
        np.negative(head, out=ext[..., 1, :N - 1])
        ext[..., 0, N - 1:] = ext[..., 1, N - 1:] = X[..., :N]
        ext[..., 1, N - 1] = 0.0
        st = ext.strides
        # T[j, k] = ext[N - 1 + j - k]: rows step +1, columns -1 from the centre
        T = as_strided(ext[..., N - 1:], ext.shape[:-1] + (N, N), st + (-st[-1],),
                       writeable=False)
        Xh = np.ascontiguousarray(X[..., 2:2 * N + 1])
        sh = Xh.strides
        Hk = as_strided(Xh, Xh.shape[:-1] + (N, N), sh + (sh[-1],), writeable=False)
        return T[..., 0, :, :], T[..., 1, :, :], Hk

    def _products(self, C, S):
        """Weighted products of sines and cosines of wavenumbers 1..N.

        Product-to-sum formulas (exact for the discrete sums too):
        ``SS = int w sin_j sin_k = (C_|j-k| - C_{j+k}) / 2``,
        ``CC = int w cos_j cos_k = (C_|j-k| + C_{j+k}) / 2``,
        ``SC = int w sin_j cos_k = (S_{j+k} + sgn(j-k) S_|j-k|) / 2``.
        Needs moments up to ``2 N`` (guaranteed by ``M > 4 N``).
        """
        Tc, _, Hc = self.toeplitz_hankel(C)
        _, Ts, Hs = self.toeplitz_hankel(S)
        return 0.5 * (Tc - Hc), 0.5 * (Tc + Hc), 0.5 * (Hs + Ts)

    def weighted_gram(self, C, S, deriv_left, deriv_right):
        """``int w phi_a^(dl) phi_b^(dr) dx`` for all pairs, from moments of w.

        Parameters
        ----------
        C, S : ndarray
            Moments from :meth:`quad_coefficients` (leading axes are batch
            axes, e.g. several weight functions at once).
        deriv_left, deriv_right : {0, 1}
            Derivative order on the left/right basis function.

        Returns
        -------
        ndarray, shape ``batch + (2N, 2N)``
            Equal to the dense quadrature ``B_l^T diag(w / M) B_r`` to
            rounding, at cost O(N^2) after the FFT.  With ``s_k = sin_k``,
            ``c_k = 1 - cos_k``, ``s_k' = w_k cos_k``, ``c_k' = w_k sin_k``
            (``w_k = 2 pi k``) every block is a combination of ``SS``, ``CC``,
            ``SC`` and the single moments ``C_k``, ``S_k``, ``C_0``.
        """
        N = self.n_modes
        if (deriv_left, deriv_right) == (1, 0):
            return np.swapaxes(self.weighted_gram(C, S, 0, 1), -1, -2)
        SS, CC, SC = self._products(C, S)
        SCt = np.swapaxes(SC, -1, -2)
        Cv, Sv = C[..., 1:N + 1, None], S[..., 1:N + 1, None]
        Cr, Sr = np.swapaxes(Cv, -1, -2), np.swapaxes(Sv, -1, -2)
        out = np.empty(C.shape[:-1] + (2 * N, 2 * N))
        if (deriv_left, deriv_right) == (0, 0):
            sc = Sv - SC
            out[..., :N, :N] = SS
            out[..., :N, N:] = sc
            out[..., N:, :N] = np.swapaxes(sc, -1, -2)
            out[..., N:, N:] = C[..., :1, None] - Cv - Cr + CC
            return out
        w = self.omega
        if (deriv_left, deriv_right) == (0, 1):
            out[..., :N, :N] = SC * w
            out[..., :N, N:] = SS * w
            out[..., N:, :N] = (Cr - CC) * w
            out[..., N:, N:] = (Sr - SCt) * w
            return out
        if (deriv_left, deriv_right) == (1, 1):
            ww = np.multiply.outer(w, w)
            out[..., :N, :N] = CC * ww
            out[..., :N, N:] = SCt * ww
            out[..., N:, :N] = SC * ww
            out[..., N:, N:] = SS * ww
            return out
        raise ValueError(f"(deriv_left, deriv_right) = {(deriv_left, deriv_right)!r}: "
                         "each must be 0 or 1")

    def project(self, f, x=None):
        """L2 projection onto the span of the basis.

        Parameters
        ----------
        f : array_like
            Function values on the quadrature grid (``x=None``) or on the
            points ``x`` of a quadrature rule given as ``x = (points, weights)``.

        Returns
        -------
        coef : ndarray, shape ``(2 N,)``
            Exact for functions in the span (and for ``f`` whose products with
            the basis are integrated exactly by the rule).
        """
        if x is None:
            f = check_array("f", f)
            if f.shape != (self.n_quad,):
                raise ValueError(f"f has shape {f.shape}; expected ({self.n_quad},) "
                                 "(values on the quadrature grid)")
            C, S = self.quad_coefficients(f[None, :])
            rhs = self.load_vectors(C, S, 0)[0]
        else:
            pts, wts = x
            rhs = self.vandermonde(pts, 0).T @ (np.asarray(wts) * check_array("f", f))
        return np.linalg.solve(self.gram(), rhs)

    # -- symmetry -----------------------------------------------------------
    def reflection_signs(self):
        """Signs ``r`` with ``u(1 - x) = sum_a r_a coef_a phi_a(x)``.

        ``s_k(1 - x) = -s_k(x)``, ``c_k(1 - x) = c_k(x)``.
        """
        N = self.n_modes
        return np.concatenate([-np.ones(N), np.ones(N)])


class LegendreDirichletBasis:
    """Shen's Legendre-Dirichlet basis on [0, 1].

    ``phi_k(x) = L_k(t) - L_{k+2}(t)``, ``t = 2 x - 1``, ``k = 0..n-1``;
    ``phi_k(0) = phi_k(1) = 0`` and ``phi_k'(x) = -2 (2k + 3) L_{k+1}(t)``.

    Parameters
    ----------
    n : int
        Number of basis functions (polynomial degree ``n + 1``), ``n >= 1``.
    n_quad : int, optional
        Gauss-Legendre points; default ``2 n + 3`` (exact for products of
        four basis functions, degree ``4 n + 4``).
    """

    family = "legendre"

    def __init__(self, n, n_quad=None):
        self.n = _check_modes("n", n)
        self.dim = self.n
        nq = 2 * self.n + 3 if n_quad is None else _check_modes("n_quad", n_quad)
        self.n_quad = nq
        t, w = npleg.leggauss(nq)
        self._x, self._w = 0.5 * (t + 1.0), 0.5 * w

    def __repr__(self):
        return f"LegendreDirichletBasis(n={self.n}, n_quad={self.n_quad})"

    def quadrature(self):
        """Gauss-Legendre nodes and weights mapped to [0, 1]."""
        return self._x.copy(), self._w.copy()

    def vandermonde(self, x, deriv=0):
        """Values or first derivatives, shape ``(len(x), n)``."""
        t = 2.0 * _points(x) - 1.0
        L = npleg.legvander(t, self.n + 1)
        k = np.arange(self.n)
        if deriv == 0:
            return L[:, :-2] - L[:, 2:]
        if deriv == 1:
            return -2.0 * (2 * k + 3) * L[:, 1:-1]
        raise ValueError(f"deriv = {deriv!r} is not one of (0, 1)")

    def evaluate(self, coef, x=None, deriv=0):
        """``u(x)`` or ``u'(x)``; ``x=None`` means the quadrature nodes."""
        coef = check_array("coef", coef)
        if coef.shape != (self.dim,):
            raise ValueError(f"coef has shape {coef.shape}; expected ({self.dim},)")
        return self.vandermonde(self._x if x is None else x, deriv) @ coef

    def gram(self):
        """Exact L2 Gram matrix on [0, 1] (pentadiagonal, closed form).

        ``<phi_k, phi_k> = 1/(2k+1) + 1/(2k+5)``,
        ``<phi_k, phi_{k+2}> = -1/(2k+5)``.
        """
        k = np.arange(self.n)
        G = np.diag(1.0 / (2 * k + 1) + 1.0 / (2 * k + 5))
        off = -1.0 / (2 * k[:-2] + 5)
        G[k[:-2], k[:-2] + 2] = off
        G[k[:-2] + 2, k[:-2]] = off
        return G

    def project(self, f, x=None):
        """L2 projection of values ``f`` at the quadrature nodes (``x=None``)
        or at ``x = (points, weights)``."""
        pts, wts = (self._x, self._w) if x is None else x
        rhs = self.vandermonde(pts, 0).T @ (np.asarray(wts) * check_array("f", f))
        return np.linalg.solve(self.gram(), rhs)

    def reflection_signs(self):
        """``phi_k(1 - x) = (-1)^k phi_k(x)``."""
        return (-1.0) ** np.arange(self.n)
