"""The one Newton (galerkin_rod.newton): strategies against each other and the closed form,
statuses, damping, chord and Broyden policies.

The toy is a chain with a closed-form bifurcated branch (unknowns u = (x, y, z_1..z_m), no
rotation, so the Hessian is tridiagonal):

    E = (sigma_c - sigma) x^2/2 - b x^4/4 + c x^6/6 + k (y - x^2)^2/2
        + sum_j z_j^2/2 + g sum_j (z_j - z_{j+1})^2/2,

with eta = x; on the branch y = eta^2, z = 0, sigma = sigma_c - b eta^2 + c eta^4.
"""
import math

import numpy as np
import pytest

from galerkin_rod import newton as nw
from galerkin_rod.continuation import newton_equilibria, newton_equilibrium
from galerkin_rod.rods import FiniteDifferenceRod, GalerkinRod
from galerkin_rod.params import Params

CANONICAL = Params(0.1, 0.2, 5.0)


class Chain:
    def __init__(self, m=5, sigma_c=0.3, b=1.0, c=1.0, k=2.0, g=0.3, domain=None, nan_beyond=None):
        self.sc, self.b, self.c, self.k, self.g, self.m = sigma_c, b, c, k, g, m
        self.size = m + 2
        self.amplitude_vector = np.eye(self.size)[0]
        self.domain, self.nan_beyond = domain, nan_beyond
        self.gradient_calls = self.hessian_calls = 0

    def gradient(self, a, s):
        self.gradient_calls += 1
        x, y, z = a[0], a[1], a[2:]
        if self.domain is not None and abs(x) > self.domain:
            raise ValueError(f"x = {x} outside the domain")
        if self.nan_beyond is not None and abs(x) > self.nan_beyond:
            return np.full(self.size, np.nan)
        gz = z + self.g * (np.append(z[:-1] - z[1:], 0.0) - np.append(0.0, z[:-1] - z[1:]))
        gx = (self.sc - s) * x - self.b * x ** 3 + self.c * x ** 5 - 2 * self.k * x * (y - x ** 2)
        return np.concatenate([[gx, self.k * (y - x ** 2)], gz])

    def hessian(self, a, s):
        self.hessian_calls += 1
        x, y = a[0], a[1]
        H = np.zeros((self.size, self.size))
        H[0, 0] = ((self.sc - s) - 3 * self.b * x ** 2 + 5 * self.c * x ** 4
                   - 2 * self.k * (y - x ** 2) + 4 * self.k * x ** 2)
        H[0, 1] = H[1, 0] = -2 * self.k * x
        H[1, 1] = self.k
        m = self.m
        Hz = np.eye(m) + self.g * (2 * np.eye(m) - np.eye(m, k=1) - np.eye(m, k=-1))
        Hz[0, 0] -= self.g
        Hz[-1, -1] -= self.g
        H[2:, 2:] = Hz
        return H

    def hessian_banded(self, a, s):
        H, n = self.hessian(a, s), self.size
        ab = np.zeros((3, n))
        for i in range(n):
            for j in range(max(0, i - 1), min(n, i + 2)):
                ab[1 + i - j, j] = H[i, j]
        return ab

    def gradient_sigma(self, a):
        return np.concatenate([[-a[0]], np.zeros(self.size - 1)])

    # batch methods (rows of A), for the batched Newton
    def gradient_batch(self, A, s):
        return np.array([self.gradient(a, x) for a, x in zip(A, s)])

    def hessian_batch(self, A, s):
        return np.array([self.hessian(a, x) for a, x in zip(A, s)])

    def gradient_sigma_batch(self, A):
        return np.array([self.gradient_sigma(a) for a in A])

    def amplitude(self, a):
        return float(a[0])

    def sigma_exact(self, eta):
        return self.sc - self.b * eta ** 2 + self.c * eta ** 4

    def a_exact(self, eta):
        return np.concatenate([[eta, eta ** 2], np.zeros(self.m)])

    def guess(self, eta):
        return self.a_exact(eta) + 0.02 * np.cos(np.arange(self.size)), self.sigma_exact(eta) + 0.01


def _bordered(d, z0, eta, solver, **kw):
    ell = nw.amplitude_vector(d)
    return nw.bordered_newton(d, z0, np.append(ell, 0.0), lambda z: ell @ z[:-1] - eta,
                              tol=1e-12, max_iter=20, solver=solver, **kw)


# ------------------------------------------------------- strategies give one solution
@pytest.mark.parametrize("eta", [0.15, 0.4, 0.65])
def test_dense_banded_batched_and_lu_agree_with_the_closed_form(eta):
    d = Chain()
    a0, s0 = d.guess(eta)
    z0 = np.append(a0, s0)
    dense = newton_equilibrium(d, a0, s0, eta, tol=1e-12, polish=True)
    banded = nw.equilibrium_result(_bordered(d, z0, eta, nw.Banded(1), polish=True), d.size, eta)
    stacked = newton_equilibria(d, [a0, a0], [s0, s0], [eta, eta], tol=1e-12)
    ell = np.append(d.amplitude_vector, 0.0)
    lu = nw.bordered_newton_batch(d, [z0], ell, lambda idx, Z: Z[:, :-1] @ d.amplitude_vector - eta,
                                  tol=1e-12, max_iter=20, solver=nw.LU)[0]
    results = [dense, banded, *stacked, nw.equilibrium_result(lu, d.size, eta)]
    for r in results:
        assert r.converged and r.status == "converged" and r.eta == eta
        np.testing.assert_allclose(r.a, d.a_exact(eta), rtol=0, atol=1e-12)
        assert abs(r.sigma - d.sigma_exact(eta)) < 1e-12
    for r in results[1:]:
        np.testing.assert_allclose(r.a, dense.a, rtol=0, atol=1e-12)


def test_finite_differences_banded_equals_dense_bordered_newton():
    rod = FiniteDifferenceRod(CANONICAL, 16)
    eta = 0.05
    c = rod.critical_vector()
    a0, s0 = eta * c, rod.sigma_c() + 0.5 * rod.pitchfork().beta2 * eta ** 2
    banded = rod.newton_banded(a0, s0, eta, tol=1e-12)
    dense = newton_equilibrium(rod, a0, s0, eta, tol=1e-12, polish=True)
    assert banded.converged and dense.converged
    assert abs(banded.sigma - dense.sigma) < 1e-12
    np.testing.assert_allclose(banded.a, dense.a, rtol=0, atol=1e-12)
    assert np.max(np.abs(rod.gradient(banded.a, banded.sigma))) < 1e-11


def test_galerkin_batched_equals_scalar():
    rod = GalerkinRod(CANONICAL, 6)
    ser = rod.series(8)
    etas = np.array([0.02, 0.05, 0.08])
    batch = newton_equilibria(rod, ser.a(etas), ser.sigma(etas), etas, tol=1e-12)
    for e, r in zip(etas, batch):
        one = newton_equilibrium(rod, ser.a(e), float(ser.sigma(e)), float(e), tol=1e-12, polish=True)
        assert r.converged and one.converged
        assert abs(r.sigma - one.sigma) < 1e-12
        np.testing.assert_allclose(r.a, one.a, rtol=0, atol=1e-12)


# ------------------------------------------------------------------------ statuses
@pytest.mark.filterwarnings("ignore:Diagonal number")
def test_singular_jacobian_in_every_strategy():
    d = Chain()
    zero = np.zeros(d.size)
    # at a = 0, sigma = sigma_c the x-column of H and g_sigma vanish: the bordered matrix
    # (dense) and H (banded) are exactly singular
    for solver in (nw.DENSE, nw.LU, nw.Banded(1)):
        z, status, reason, it, res = _bordered(d, np.append(zero, d.sc), 0.3, solver)
        assert status == "singular" and "singular Jacobian after 0" in reason
        assert z is None and it == 0


def test_a_failing_target_does_not_change_the_others():
    d = Chain(domain=0.8)
    a0, s0 = d.guess(0.4)
    alone = newton_equilibria(d, [a0], [s0], [0.4], tol=1e-12)[0]
    bad = np.zeros(d.size)
    far = d.a_exact(0.9)                                 # outside the domain at the start
    out = newton_equilibria(d, [a0, bad, far, a0], [s0, d.sc, 0.0, s0], [0.4, 0.3, 0.9, 0.4],
                            tol=1e-12)
    assert [r.status for r in out] == ["converged", "singular", "domain", "converged"]
    assert "outside the domain" in out[2].reason and out[2].a is None and out[1].a is None
    for r in (out[0], out[3]):
        assert r.sigma == alone.sigma and r.iterations == alone.iterations
        np.testing.assert_array_equal(r.a, alone.a)


def test_domain_max_iter_and_nan():
    d = Chain(domain=0.5)
    res = newton_equilibrium(d, d.a_exact(0.6), 0.0, eta=0.6)
    assert res.status == "domain" and "outside the domain" in res.reason and res.a is None
    res = newton_equilibrium(Chain(), *Chain().guess(0.4), 0.4, max_iter=1, tol=1e-14)
    assert res.status == "max_iter" and res.iterations == 1 and res.a is None
    assert "no convergence in 1 iterations" in res.reason
    res = newton_equilibrium(Chain(nan_beyond=0.1), *Chain().guess(0.4), 0.4)
    assert res.status == "nan" and res.a is None and res.sigma is None


# ------------------------------------------------------------------ the iteration
def test_damping_converges_where_the_full_newton_step_diverges():
    # arctan(x) = 0: the undamped Newton step from |x0| > 1.39 overshoots and diverges
    residual, jacobian = (lambda z: np.arctan(z)), (lambda z: np.array([[1.0 / (1.0 + z[0] ** 2)]]))
    z, status, reason, it, res = nw.newton(residual, jacobian, [3.0], 1e-14, 30)
    assert status == "converged" and abs(z[0]) < 1e-14
    x = 3.0
    for _ in range(5):                                   # the undamped iteration, for contrast
        x -= math.atan(x) * (1 + x * x)
    assert abs(x) > 1e6


def test_chord_policy_forms_fewer_jacobians_with_the_same_solution():
    etas = [0.2, 0.35, 0.5]
    fresh, chord = Chain(), Chain()
    for e in etas:
        newton_equilibrium(fresh, *fresh.guess(e), e, tol=1e-12)
    out = newton_equilibria(chord, [chord.guess(e)[0] for e in etas],
                            [chord.guess(e)[1] for e in etas], etas, tol=1e-12, polish_steps=0)
    assert all(r.converged for r in out)
    assert chord.hessian_calls < fresh.hessian_calls
    for e, r in zip(etas, out):
        assert abs(r.sigma - Chain().sigma_exact(e)) < 1e-11        # residual <= 1e-12


def test_broyden_with_a_finite_difference_jacobian_solves_a_callback_system():
    # x^2 + y^2 = 4, x y = 1 (first quadrant root, closed form)
    residual = lambda z: np.array([z[0] ** 2 + z[1] ** 2 - 4.0, z[0] * z[1] - 1.0])
    calls = []

    def fd_jacobian(z, h=1e-7):
        calls.append(1)
        r = residual(z)
        return np.column_stack([(residual(z + h * e) - r) / h for e in np.eye(2)])

    z, status, _, it, res = nw.newton(residual, fd_jacobian, [2.0, 0.4], 1e-13, 40,
                                      policy=nw.Policy(chord=True), solver=nw.BROYDEN)
    x = math.sqrt((4 + math.sqrt(12)) / 2)
    assert status == "converged" and res <= 1e-13
    np.testing.assert_allclose(z, [x, 1 / x], rtol=0, atol=1e-12)
    assert len(calls) < it                               # Broyden steps between Jacobians


def test_polish_drives_the_residual_below_tol():
    d = Chain()
    a0, s0 = d.guess(0.4)
    plain = newton_equilibrium(d, a0, s0, 0.4, tol=1e-2)
    polished = newton_equilibrium(d, a0, s0, 0.4, tol=1e-2, polish=True)
    assert plain.iterations == polished.iterations
    assert plain.residual > 1e-6 and polished.residual < 1e-14
