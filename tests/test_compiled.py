"""Tests of the optional compiled path (galerkin_rod._kernels compiled by numba).

The compiled and the interpreted path must give the same numbers: the
interpreted path is the reference (it is the same kernel text run by the
interpreter for the series, and the batched numpy Newton of
``continuation.newton_equilibria`` for the corrector).  Tests that need numba
are skipped without it; ``pip install ".[test]"`` installs it.
"""
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from galerkin_rod import CANONICAL, GalerkinRod, _compiled, _kernels
from galerkin_rod.continuation import newton_equilibria
from galerkin_rod.series import branch_series

from strategies import examples as _examples
from strategies import params

needs_numba = pytest.mark.skipif(not _compiled.available(), reason="numba not installed")
BRANCH = tuple(round(0.0025 * k, 12) for k in range(1, 41))


# ------------------------------------------------------------------ interpreted kernels
@given(st.integers(1, 12), st.integers(0, 2 ** 31 - 1))
def test_lu_kernels_solve_like_lapack(n, seed):
    rng = np.random.default_rng(seed)
    J = rng.standard_normal((n, n)) + 0.1 * np.eye(n)
    b = rng.standard_normal(n)
    LU = J.copy()
    piv = _kernels._lu_factor(LU)
    np.testing.assert_allclose(J @ _kernels._lu_solve(LU, piv, b), b, atol=1e-9 * np.linalg.cond(J))


def test_lu_kernel_rejects_a_singular_matrix():
    with pytest.raises(np.linalg.LinAlgError, match="singular"):
        _kernels._lu_factor(np.zeros((3, 3)))


def test_jet_conv_loops_equal_the_array_expression():
    rng = np.random.default_rng(1)
    YL, YR = rng.standard_normal((6, 3, 5)), rng.standard_normal((6, 3, 5))
    for k in range(1, 6):
        np.testing.assert_allclose(_kernels.jet_conv_loops(YL, YR, k), _kernels.jet_conv(YL, YR, k),
                                   rtol=1e-14, atol=1e-14)


def test_monomials_kernel_matches_powers():
    E = np.array([[-2, 0, 0], [1, 2, 0], [3, 2, 1], [0, 0, 2]], dtype=np.int64)
    mu, p, q = np.array([0.5, 2.0]), np.array([0.3, -1.0]), np.array([2.0, 0.1])
    B = _kernels.monomials(E, -2, 3, 2, 2, mu, p, q)
    expect = np.array([mu ** e0 * p ** e1 * q ** e2 for e0, e1, e2 in E])
    np.testing.assert_allclose(B, expect, rtol=1e-15)


# ------------------------------------------------------------------ options and errors
def test_compiled_option_is_validated():
    with pytest.raises(ValueError, match="compiled = 'yes'"):
        GalerkinRod(CANONICAL, 6, compiled="yes")
    assert GalerkinRod(CANONICAL, 6, compiled=False).compiled_kernels() is None


def test_disabled_by_environment(monkeypatch):
    monkeypatch.setenv(_compiled.ENV, "0")
    assert _compiled.kernels() is None
    assert GalerkinRod(CANONICAL, 6).compiled_kernels() is None
    with pytest.raises(ImportError, match="GALERKIN_ROD_JIT=0"):
        GalerkinRod(CANONICAL, 6, compiled=True).compiled_kernels()


def test_compiled_true_without_numba_names_the_extra(monkeypatch):
    monkeypatch.delenv(_compiled.ENV, raising=False)
    monkeypatch.setattr(_compiled, "_state", {"ns": None, "error": ImportError("no numba")})
    assert GalerkinRod(CANONICAL, 6).compiled_kernels() is None          # "auto": interpreted
    with pytest.raises(ImportError, match=r"galerkin_rod\[fast\]"):
        GalerkinRod(CANONICAL, 6, compiled=True).compiled_kernels()


# ------------------------------------------------------------------ compiled == interpreted
@needs_numba
@pytest.mark.parametrize("surface", ["truncated", "exact"])
@pytest.mark.parametrize("n_modes", [4, 8, 30])
def test_compiled_series_equals_interpreted(surface, n_modes):
    a = branch_series(GalerkinRod(CANONICAL, n_modes, surface=surface, compiled=False), 12)
    b = branch_series(GalerkinRod(CANONICAL, n_modes, surface=surface, compiled=True), 12)
    np.testing.assert_allclose(b.sigma_coefficients, a.sigma_coefficients, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(b.a_coefficients, a.a_coefficients, rtol=1e-10, atol=1e-10)


@needs_numba
@pytest.mark.parametrize("n_modes", [4, 5, 8, 16])
def test_compiled_equilibria_equal_interpreted_on_the_branch(n_modes):
    a = GalerkinRod(CANONICAL, n_modes, compiled=False).equilibria(BRANCH)
    b = GalerkinRod(CANONICAL, n_modes, compiled=True).equilibria(BRANCH)
    for qa, qb in zip(a, b):
        assert qa.eta == qb.eta
        assert abs(qa.sigma - qb.sigma) < 1e-12
        assert np.linalg.norm(qa.a - qb.a) < 1e-10
        assert qb.residual <= 1e-10


@needs_numba
@settings(max_examples=_examples(0.6))
@given(params(gamma=st.floats(1.0, 20.0)), st.integers(3, 10), st.booleans())
def test_compiled_equilibria_equal_interpreted_over_parameters(p, n_modes, negative):
    interp = GalerkinRod(p, n_modes, compiled=False)
    reach = interp.series().validity()
    etas = np.array([0.3, 0.8]) * reach * (-1.0 if negative else 1.0)
    a = interp.equilibria(etas)
    b = GalerkinRod(p, n_modes, compiled=True).equilibria(etas)
    for qa, qb in zip(a, b):
        assert abs(qa.sigma - qb.sigma) <= 1e-10 * max(1.0, abs(qa.sigma))


@needs_numba
def test_compiled_newton_reports_failures_like_the_interpreted_one():
    rod = GalerkinRod(CANONICAL, 6, compiled=True)
    ser = rod.series()
    etas = np.array([0.05, 0.1])
    A0, s0 = ser.a(etas), ser.sigma(etas)
    bad = A0.copy()
    bad[1] *= 1.5                                      # far from the branch: 1 step is not enough
    res = rod.newton_equilibria(bad, s0, etas, max_iter=1)
    ref = newton_equilibria(rod, bad, s0, etas, max_iter=1)
    assert [r.converged for r in res] == [r.converged for r in ref]
    failed = [r for r in res if not r.converged]
    assert failed and all(r.status == "max_iter" and r.a is None and r.sigma is None
                          for r in failed)
    assert "no convergence in 1 iterations" in failed[0].reason
    outside = A0.copy()
    outside[0, 0] = -10.0 * rod.mu0                    # mu = mu0 + xi < 0 on the grid
    res = rod.newton_equilibria(outside, s0, etas)
    assert res[0].status == "domain" and res[0].a is None
    assert res[1].converged


@needs_numba
def test_singular_jacobian_reruns_the_interpreted_newton(monkeypatch):
    rod = GalerkinRod(CANONICAL, 6, compiled=True)
    kern = rod.compiled_kernels()

    class Raising:
        series_recursion = kern.series_recursion

        @staticmethod
        def newton_targets(*args):
            raise np.linalg.LinAlgError("singular bordered Jacobian")

    monkeypatch.setattr(rod, "compiled_kernels", lambda: Raising)
    etas = [0.05, 0.08]
    got = rod.equilibria(etas)
    ref = GalerkinRod(CANONICAL, 6, compiled=False).equilibria(etas)
    assert [abs(a.sigma - b.sigma) < 1e-12 for a, b in zip(got, ref)] == [True, True]


@needs_numba
def test_large_bases_and_the_exact_surface_use_the_interpreted_newton(monkeypatch):
    import galerkin_rod.continuation as cont
    from galerkin_rod import galerkin
    seen = []
    monkeypatch.setattr(cont, "newton_equilibria",
                        lambda d, *a, **k: seen.append(d) or newton_equilibria(d, *a, **k))
    big = GalerkinRod(CANONICAL, galerkin.COMPILED_NEWTON_MAX_N + 1, compiled=True)
    exact = GalerkinRod(CANONICAL, 6, surface="exact", compiled=True)
    small = GalerkinRod(CANONICAL, 6, compiled=True)
    for rod in (big, exact, small):
        rod.equilibria([0.01, 0.02])
    assert seen == [big, exact]


@needs_numba
def test_a_kernel_numba_cannot_compile_falls_back_with_a_warning(monkeypatch):
    from numba.core.errors import TypingError
    monkeypatch.setattr(_compiled, "_state", dict(_compiled._state))   # isolate "failed"

    def untypable(*args):
        raise TypingError("no implementation for this numba")

    broken = type("Broken", (), {
        "series_recursion": staticmethod(_compiled._guarded("series_recursion", untypable)),
        "newton_targets": staticmethod(_compiled._guarded("newton_targets", untypable))})
    etas = [0.05, 0.08]
    ref = GalerkinRod(CANONICAL, 6, compiled=False).equilibria(etas)
    auto = GalerkinRod(CANONICAL, 6)
    monkeypatch.setattr(auto, "compiled_kernels", lambda: broken)
    with pytest.warns(RuntimeWarning, match="could not compile series_recursion"):
        got = auto.equilibria(etas)
    assert [abs(a.sigma - b.sigma) < 1e-12 for a, b in zip(got, ref)] == [True, True]
    strict = GalerkinRod(CANONICAL, 6, compiled=True)
    monkeypatch.setattr(strict, "compiled_kernels", lambda: broken)
    with pytest.raises(_compiled.CompileFailed, match="series_recursion"):
        strict.equilibria(etas)
    assert _compiled.kernels() is None                  # off for the rest of the process
    with pytest.raises(_compiled.CompileFailed):
        _compiled.kernels(required=True)


@pytest.mark.parametrize("compiled", [False, "auto"])
def test_batched_newton_rejects_bad_guesses_on_both_paths(compiled):
    rod = GalerkinRod(CANONICAL, 6, compiled=compiled)
    good = np.zeros((2, rod.size))
    with pytest.raises(ValueError, match=r"A0 has shape \(2, 5\); expected \(T, 24\)"):
        rod.newton_equilibria(np.zeros((2, 5)), 0.27, [0.01, 0.02])
    bad = good.copy()
    bad[1, 3] = np.nan
    with pytest.raises(ValueError, match="non-finite"):
        rod.newton_equilibria(bad, 0.27, [0.01, 0.02])
    with pytest.raises(ValueError, match="non-finite"):
        rod.newton_equilibria(good, [0.27, np.inf], [0.01, 0.02])


@needs_numba
def test_a_slow_first_call_is_announced_once(monkeypatch):
    monkeypatch.setattr(_compiled, "NOTICE_SECONDS", -1.0)        # every first call is "slow"
    calls = []
    kernel = _compiled._guarded("series_recursion", lambda *args: calls.append(args) or 7)
    with pytest.warns(_compiled.CompileNotice, match="compiled its numba kernel series_recursion"):
        assert kernel(1, 2) == 7
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert kernel(3) == 7                                     # later calls: silent
    assert calls == [(1, 2), (3,)]
