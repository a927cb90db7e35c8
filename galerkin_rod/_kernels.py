"""Array kernels of the Galerkin hot path, shared by energy, galerkin and series.

* :func:`monomials` and :func:`powers`: the power tables of
  ``energy._PolySet.monomials``;
* :func:`bilinear`: the Hessian assembly of ``galerkin._DenseOperators.bilinear``;
* :func:`jet_conv`, :func:`jet_commit`: the Taylor-mode steps of
  ``energy.GradientJet``;
* :func:`series_recursion`: the loop of ``series.branch_series``.

Conventions: grid arrays are slot-major, ``(xi, xi', theta')`` stacked as
``3 M`` rows; the nine partials of ``w0`` and of ``w_sigma`` are ordered
``(mu, p, q)`` then the pairs ``(mu mu, mu p, p p, mu q, p q, q q)``.
"""
from __future__ import annotations

import numpy as np


#: :func:`monomials` of at least this many values fills its matrix row by row (one pass per
#: monomial, no temporaries); below, three vectorised gathers.  Measured on the 22 monomials of
#: the Galerkin partials (2026-12-16): 100 values 15 us gathered against 23 us row by row, 800
#: equal, 4000 and 8000 (a batch of 40 states) 490 and 1350 us against 86 and 152 us.
MONOMIAL_ROWS_FROM = 512
_ROW_PLANS = {}


def monomials(E, kmin, kmax, pmax, qmax, mu, p, q):
    """Matrix ``mu^E[r, 0] p^E[r, 1] q^E[r, 2]``, shape ``(len(E), mu.size)``.

    ``mu``, ``p``, ``q``: 1-D arrays of one size and dtype (float64, or long double for
    the extended-precision levels of the first integrals); ``kmin <= 0 <= kmax`` bound
    ``E[:, 0]``, ``pmax``, ``qmax`` bound ``E[:, 1]``, ``E[:, 2]`` (``q`` is not read
    when ``qmax`` is 0).  Power tables by repeated multiplication, then each row the
    product of a power of ``mu`` and one of the distinct ``p^i q^j`` (large arrays,
    :data:`MONOMIAL_ROWS_FROM`) or three gathers (small ones).
    """
    size = mu.size
    table = np.empty((kmax - kmin + 1, size), dtype=mu.dtype)
    table[-kmin] = 1.0
    if kmax > 0:
        table[1 - kmin] = mu
        for k in range(2, kmax + 1):
            np.multiply(table[k - 1 - kmin], mu, out=table[k - kmin])
    if kmin < 0:
        np.divide(1.0, mu, out=table[-1 - kmin])
        for k in range(-2, kmin - 1, -1):
            np.multiply(table[k + 1 - kmin], table[-1 - kmin], out=table[k - kmin])
    P = powers(p, pmax) if pmax > 0 else None
    Q = powers(q, qmax) if qmax > 0 else None
    if size < MONOMIAL_ROWS_FROM:
        B = table[E[:, 0] - kmin]
        if P is not None:
            B *= P[E[:, 1]]
        if Q is not None:
            B *= Q[E[:, 2]]
        return B
    key = (E.tobytes(), kmin)
    plan = _ROW_PLANS.get(key)
    if plan is None:                      # (row, mu power row, p power, q power); few sets
        plan = _ROW_PLANS[key] = [(r, k - kmin, i, j) for r, (k, i, j) in enumerate(E.tolist())]
    B = np.empty((len(E), size), dtype=mu.dtype)
    pq = {}
    for r, k, i, j in plan:
        if i == j == 0:
            B[r] = table[k]
            continue
        f = pq.get((i, j))
        if f is None:
            f = pq[(i, j)] = P[i] * Q[j] if i and j else P[i] if i else Q[j]
        np.multiply(table[k], f, out=B[r])
    return B


def powers(v, top):
    """``v^0 .. v^top`` of a 1-D array by repeated multiplication, shape ``(top + 1, v.size)``."""
    pw = np.empty((top + 1, v.size), dtype=v.dtype)
    pw[0] = 1.0
    for i in range(1, top + 1):
        pw[i] = pw[i - 1] * v
    return pw


def bilinear(V, D, Yt, Dt, dw):
    """``sum_ij B_i^T diag(dw_ij) B_j`` (the Hessian of a Galerkin state).

    ``V``, ``D``: basis values and derivatives on the grid, ``(M, n)``;
    ``Yt = [V; D]^T`` (``(n, 2M)``) and ``Dt = D^T``, contiguous;
    ``dw``: the six weighted second partials ``w_m d2w_ij(x_m)``, ``(6, M)``
    (rows as the pairs above).  Returns the symmetric ``(2n, 2n)`` matrix
    of the unknown ``[xi coefficients, theta coefficients]``.
    """
    M, n = V.shape
    left = np.empty((2 * M, 2 * n))
    d00, d01, d11 = dw[0][:, None], dw[1][:, None], dw[2][:, None]
    d02, d12, d22 = dw[3][:, None], dw[4][:, None], dw[5][:, None]
    left[:M, :n] = d00 * V + d01 * D
    left[:M, n:] = d02 * D
    left[M:, :n] = d01 * V + d11 * D
    left[M:, n:] = d12 * D
    top = Yt @ left
    H = np.empty((2 * n, 2 * n))
    H[:n, :] = top
    H[n:, :n] = top[:, n:].T
    H[n:, n:] = Dt @ (d22 * D)
    return H


def jet_conv(YL, YR, k):
    """Cauchy sums ``sum_{j=1}^{k-1} YL[j] YR[k-j]`` of the jet operands, ``(L, M)``."""
    return (YL[1:k] * YR[k - 1:0:-1]).sum(axis=0)


def jet_commit(Y, YL, YR, G, Lrows, Rrows, k, zk, rest):
    """Store jet order ``k``: ``Y[k] = G zk + rest`` and its convolution operands."""
    y = G @ zk
    y += rest
    Y[k] = y
    YL[k] = y[Lrows]
    YR[k] = y[Rrows]
    return y


def series_recursion(order, sc, c, B, KL, KR, y0, Tconv, G, Lrows, Rrows, n_nodes):
    """Taylor coefficients of the branch (the loop of ``series.branch_series``).

    Parameters
    ----------
    order : int
        Highest power of eta.
    sc : float
        ``sigma_c``.
    c : ndarray, shape (n,)
        Critical vector with ``l . c = 1``.
    B : ndarray, shape (3 M, n)
        Grid fields of a coefficient vector.
    KL, KR : ndarray
        The bordered inverse applied to minus the load: ``KL @ v`` if ``KR``
        is empty (``(n + 1, 3 M)``), else ``KL @ (KR @ v)``.
    y0, Tconv, G, Lrows, Rrows, n_nodes :
        The jet plan of the density at ``mu0`` (``energy._JetPlan``).

    Returns
    -------
    A : ndarray, shape (order + 1, n)
        ``a_0 = 0, a_1 = c, ..., a_order``.
    s : ndarray, shape (order,)
        ``s_0 = sigma_c, ..., s_{order-1}``.
    """
    n = c.size
    M = B.shape[0] // 3
    nrows = y0.size
    nL = Lrows.size
    fused = KR.shape[0] == 0
    Y = np.zeros((order + 1, nrows, M))
    for r in range(nrows):
        Y[0, r] = y0[r]
    YL = np.zeros((order + 1, nL, M))
    YR = np.zeros((order + 1, nL, M))
    A = np.zeros((order + 1, n))
    s = np.zeros(order + 1)
    Q = np.zeros((order + 1, n + 1))
    A[1] = c
    s[0] = sc
    # (a_k, s_{k-1}) = K dw_k with dw_k = P0_k + sum_{j <= k-2} s_j P1_{k-j}: s_{k-1} P1_1 is
    # the H_sigma u_c column of the bordered matrix, s_k P1_0 has zero load, and the
    # history enters through Q[m] = K P1_m
    y = jet_commit(Y, YL, YR, G, Lrows, Rrows, 1, (B @ c).reshape(3, M), np.zeros((nrows, M)))
    v = y[n_nodes + 3:].ravel()
    Q[1] = KL @ v if fused else KL @ (KR @ v)
    for k in range(2, order + 1):
        rest = Tconv @ jet_conv(YL, YR, k)
        v = (rest[n_nodes:n_nodes + 3] + sc * rest[n_nodes + 3:]).ravel()
        sol = KL @ v if fused else KL @ (KR @ v)
        for j in range(1, k - 1):
            sol += s[j] * Q[k - j]
        A[k] = sol[:n]
        s[k - 1] = sol[n]
        y = jet_commit(Y, YL, YR, G, Lrows, Rrows, k, (B @ A[k]).reshape(3, M), rest)
        v = y[n_nodes + 3:].ravel()
        Q[k] = KL @ v if fused else KL @ (KR @ v)
    return A, s[:order].copy()
