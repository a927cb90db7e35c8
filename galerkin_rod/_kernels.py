"""Array kernels shared by the interpreted path and the optional compiled path.

Every function here is plain numpy that the interpreter runs as it is and that
numba can compile unchanged (:mod:`galerkin_rod._compiled` does so when numba
is installed): one text for both, so the compiled path cannot drift from the
interpreted one.

* :func:`monomials`, :func:`bilinear`, :func:`jet_conv`, :func:`jet_commit`
  and :func:`series_recursion` are the bodies of
  ``energy._PolySet.monomials``, ``galerkin._DenseOperators.bilinear``,
  ``energy.GradientJet`` and ``series.branch_series``; the interpreter runs
  them there.
* :func:`newton_targets` (the bordered Newton method at fixed eta, one target
  after the other) is used only compiled: interpreted, its per-target loop is
  slower than the batched numpy Newton of
  :func:`galerkin_rod.continuation.newton_equilibria`, which it mirrors
  (tests/test_compiled.py checks that both give the same equilibria).

Conventions: grid arrays are slot-major, ``(xi, xi', theta')`` stacked as
``3 M`` rows; the nine partials of ``w0`` and of ``w_sigma`` are ordered
``(mu, p, q)`` then the pairs ``(mu mu, mu p, p p, mu q, p q, q q)``.
"""
from __future__ import annotations

import numpy as np

#: status codes of :func:`newton_targets` (see ``galerkin.GalerkinRod.newton_equilibria``)
CONVERGED, MAX_ITER, NAN, DOMAIN, HALVINGS = 0, 1, 2, 3, 4
#: compiled, the bordered systems up to this size are factorised by :func:`_lu_factor` (kept for
#: chord steps), larger ones solved by LAPACK each step: the loop LU is faster below about 30
#: unknowns, LAPACK's 2-5 times faster from 50 (measured in numba 0.68: 3.1 vs 4.6 us at 21,
#: 58 vs 26 us at 65)
LU_MAX_SIZE = 32


def monomials(E, kmin, kmax, pmax, qmax, mu, p, q):
    """Matrix ``mu^E[r, 0] p^E[r, 1] q^E[r, 2]``, shape ``(len(E), mu.size)``.

    ``mu``, ``p``, ``q``: 1-D arrays of one size; ``kmin <= 0 <= kmax`` bound
    ``E[:, 0]``, ``pmax``, ``qmax`` bound ``E[:, 1]``, ``E[:, 2]``.  Power
    tables by repeated multiplication, then three gathers.
    """
    size = mu.size
    table = np.empty((kmax - kmin + 1, size))
    table[-kmin] = 1.0
    if kmax > 0:
        table[1 - kmin] = mu
        for k in range(2, kmax + 1):
            table[k - kmin] = table[k - 1 - kmin] * mu
    if kmin < 0:
        table[-1 - kmin] = 1.0 / mu
        for k in range(-2, kmin - 1, -1):
            table[k - kmin] = table[k + 1 - kmin] * table[-1 - kmin]
    B = table[E[:, 0] - kmin]
    if pmax > 0:
        B *= powers(p, pmax)[E[:, 1]]
    if qmax > 0:
        B *= powers(q, qmax)[E[:, 2]]
    return B


def powers(v, top):
    """``v^0 .. v^top`` of a 1-D array by repeated multiplication, shape ``(top + 1, v.size)``."""
    pw = np.empty((top + 1, v.size))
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


def jet_conv_loops(YL, YR, k):
    """:func:`jet_conv` as loops: what the compiled path uses instead (the array
    expression allocates a ``(k - 1, L, M)`` temporary; compiled, the loops are
    3 times faster; interpreted, far slower)."""
    nL, M = YL.shape[1], YL.shape[2]
    out = np.zeros((nL, M))
    for j in range(1, k):
        for c in range(nL):
            for m in range(M):
                out[c, m] += YL[j, c, m] * YR[k - j, c, m]
    return out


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


# ---------------------------------------------------------------- compiled Newton only
def _grid_monomials(a, mu0, B, M, E, kmin, kmax, pmax, qmax):
    """``(ok, monomials)`` of the state ``a`` on the grid (``ok`` False outside mu > 0)."""
    z = B @ a
    for m in range(3 * M):
        if not np.isfinite(z[m]):
            return False, np.empty((0, 0))
    mu = mu0 + z[:M]
    for m in range(M):
        if not mu[m] > 0.0:
            return False, np.empty((0, 0))
    return True, monomials(E, kmin, kmax, pmax, qmax, mu, z[M:2 * M], z[2 * M:])


def _maxabs(r):
    out = 0.0
    for v in r:
        if not np.isfinite(v):
            return np.inf
        out = max(out, abs(v))
    return out


def _residual(a, sigma, eta, mono, C1, Bt, W3, ell):
    """``(B^T W (w0 + sigma w_sigma)_first, l . a - eta)``; ``C1``: first-partial rows (6, nm)."""
    n = a.size
    P = C1 @ mono
    r = np.empty(n + 1)
    r[:n] = Bt @ ((P[0:3] + sigma * P[3:6]).ravel() * W3)
    r[n] = ell @ a - eta
    return r


def _lu_factor(J):
    """In-place LU with partial pivoting of a small square matrix; returns the pivots."""
    n = J.shape[0]
    piv = np.empty(n, dtype=np.int64)
    for k in range(n):
        p = k
        big = abs(J[k, k])
        for i in range(k + 1, n):
            if abs(J[i, k]) > big:
                big = abs(J[i, k])
                p = i
        if big == 0.0 or not np.isfinite(big):
            raise np.linalg.LinAlgError("singular bordered Jacobian")
        piv[k] = p
        if p != k:
            for j in range(n):
                J[k, j], J[p, j] = J[p, j], J[k, j]
        inv = 1.0 / J[k, k]
        for i in range(k + 1, n):
            f = J[i, k] * inv
            J[i, k] = f
            if f != 0.0:
                for j in range(k + 1, n):
                    J[i, j] -= f * J[k, j]
    return piv


def _lu_solve(LU, piv, b):
    n = b.size
    x = b.copy()
    for k in range(n):
        p = piv[k]
        if p != k:
            x[k], x[p] = x[p], x[k]
    for i in range(n):
        acc = x[i]
        for j in range(i):
            acc -= LU[i, j] * x[j]
        x[i] = acc
    for i in range(n - 1, -1, -1):
        acc = x[i]
        for j in range(i + 1, n):
            acc -= LU[i, j] * x[j]
        x[i] = acc / LU[i, i]
    return x


def newton_targets(A0, s0, etas, mu0, B, Bt, w, ell, E, kmin, kmax, pmax, qmax, C1, C2, V, D,
                   Yt, Dt, tol, max_iter, polish_steps):
    """Bordered Newton at fixed eta for each row of ``A0`` (Galerkin, truncated surface).

    The residual is ``(B^T W (P0 + sigma P1)[:3], l . a - eta)``; the
    Jacobian ``[[H, g_sigma], [l, 0]]`` is kept (chord steps) while the
    residual halves, refreshed otherwise; a rejected step with a fresh
    Jacobian is halved (up to 5 times); after reaching ``tol`` up to
    ``polish_steps`` steps are taken while they halve the residual, none if
    it is already ``1e-3 tol`` (the rules of
    :func:`galerkin_rod.continuation.newton_equilibria`).

    ``C1`` (6 rows: first partials of ``w0`` then ``w_sigma``) and ``C2``
    (12 rows: the pairs of ``w0`` then ``w_sigma``) are the coefficient rows
    of ``EnergyDensity.affine_polyset``.

    Returns ``(Z, res, iters, status)``: states ``(a, sigma)`` (valid where
    ``status == CONVERGED``), residuals, Newton steps, status codes.
    A singular Jacobian raises LinAlgError (from :func:`_lu_factor` or LAPACK).
    """
    T, n = A0.shape
    M = w.size
    final = 1e-3 * tol
    Z = np.zeros((T, n + 1))
    res = np.full(T, np.inf)
    iters = np.zeros(T, dtype=np.int64)
    status = np.full(T, MAX_ITER, dtype=np.int64)
    W3 = np.empty(3 * M)
    W3[:M] = w
    W3[M:2 * M] = w
    W3[2 * M:] = w
    J = np.zeros((n + 1, n + 1))
    small = n + 1 <= LU_MAX_SIZE
    LU = np.zeros((n + 1, n + 1))
    piv = np.zeros(n + 1, dtype=np.int64)
    for t in range(T):
        z = np.empty(n + 1)
        z[:n] = A0[t]
        z[n] = s0[t]
        ok, mono = _grid_monomials(z[:n], mu0, B, M, E, kmin, kmax, pmax, qmax)
        if not ok:
            status[t] = DOMAIN
            continue
        r = _residual(z[:n], z[n], etas[t], mono, C1, Bt, W3, ell)
        rn = _maxabs(r)
        has_jac = False
        fresh = False
        half = 1.0
        polish = -1
        it = 0
        why = MAX_ITER
        while True:
            if polish < 0 and rn <= tol:
                polish = 0
            if polish >= polish_steps or rn <= final:
                break
            if polish < 0 and (it >= max_iter or not np.isfinite(rn)):
                why = MAX_ITER if np.isfinite(rn) else NAN
                break
            if not has_jac:
                P2 = C2 @ mono
                d = (P2[0:6] + z[n] * P2[6:12]) * w
                J[:n, :n] = bilinear(V, D, Yt, Dt, d)
                J[:n, n] = Bt @ ((C1[3:6] @ mono).ravel() * W3)
                J[n, :n] = ell
                J[n, n] = 0.0
                if not np.isfinite(J).all():
                    why = NAN
                    break
                if small:                      # own LU: faster than LAPACK's overhead here
                    LU[:, :] = J
                    piv = _lu_factor(LU)
                has_jac = True
                fresh = True
            trial = z - half * (_lu_solve(LU, piv, r) if small else np.linalg.solve(J, r))
            okt, mt = _grid_monomials(trial[:n], mu0, B, M, E, kmin, kmax, pmax, qmax)
            pol = polish >= 0
            if not okt:
                if not fresh:                  # retry with a fresh Jacobian first
                    has_jac = False
                    continue
                half *= 0.5
                if half < 0.5 ** 5:
                    why = DOMAIN
                    break
                continue
            rt = _residual(trial[:n], trial[n], etas[t], mt, C1, Bt, W3, ell)
            rtn = _maxabs(rt)
            accept = np.isfinite(rtn) and (rtn < rn or (pol and rtn <= rn))
            halved = rtn < 0.5 * rn
            if accept:
                z, r, rn, mono = trial, rt, rtn, mt
                half = 1.0
                fresh = False
                if not pol:
                    it += 1
                    if not halved:             # slow contraction: refresh
                        has_jac = False
                elif halved:
                    polish += 1
            if pol and not (accept and halved):
                polish = polish_steps          # polishing stalled or ended
            elif not accept and not pol:
                if not fresh:                  # rejected chord step: refresh
                    has_jac = False
                else:                          # rejected Newton step: halve it
                    half *= 0.5
                    if half < 0.5 ** 5:
                        why = HALVINGS
                        break
        res[t] = rn
        iters[t] = it
        if rn <= tol:
            status[t] = CONVERGED
            Z[t] = z
        else:
            status[t] = why
    return Z, res, iters, status
