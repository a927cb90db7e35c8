"""Continuum answers on demand (issue 10): the error bounds, the refusal of non-continuum
states, batch independence, and the reproducers of the issue.

Independent routes: closed-form convergent sequences for the estimator, the first-integral
route (eqs. (M), (C)) and much finer fixed bases for the equilibria.
"""
import math
import warnings

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

import galerkin_rod as gr
from galerkin_rod import CANONICAL, EquilibriumError, GalerkinRod, Params
from galerkin_rod.first_integrals import FirstIntegralRod
from galerkin_rod.api import resolved_equilibria
from galerkin_rod.resolution import FIXED_SAFETY, estimate_error, fixed_n_error, sigma_floor

from strategies import box_params, examples


# --------------------------------------------------------------------------- the estimator
@pytest.mark.parametrize("rate", [0.3, 0.8, 1.6])
def test_estimate_covers_exponential_convergence_without_overstating(rate):
    ns = [12, 16, 24, 32]
    exact = 0.27
    s = [exact + 3.0 * math.exp(-rate * n) for n in ns]
    for k in range(2, len(ns) + 1):
        bound = estimate_error(ns[:k], s[:k])
        err = abs(s[k - 2] - exact)           # the bound is for the next-to-last answer
        assert err <= bound <= 100 * err + sigma_floor(exact)


@pytest.mark.parametrize("p", [1.5, 1.8, 2.5])
def test_estimate_covers_algebraic_convergence(p):
    ns = [24, 32, 48, 64, 96]
    exact = 0.2454
    s = [exact + 0.27 * n ** -p for n in ns]
    for k in range(3, len(ns) + 1):
        assert abs(s[k - 2] - exact) <= estimate_error(ns[:k], s[:k])


def test_estimate_refuses_non_converging_sequences():
    assert estimate_error([12], [0.3]) == math.inf
    assert estimate_error([12, 16, 24], [0.3, 0.31, 0.33]) == math.inf      # growing differences
    # differences at the rounding floor: the floor (plus the tiny difference) bounds the error
    assert estimate_error([12, 16, 24], [0.3, 0.3 + 1e-15, 0.3]) == pytest.approx(sigma_floor(0.3), rel=1e-2)
    two = estimate_error([16, 32], [0.3, 0.3 + 1e-6])
    assert two == pytest.approx(FIXED_SAFETY * 1e-6 + sigma_floor(0.3), rel=1e-9)


# ------------------------------------------------------------------ resolved equilibria
@pytest.fixture(scope="module")
def first_integral_reference():
    etas = [0.02, 0.05, 0.08, 0.1, 0.11]
    orbs = FirstIntegralRod(CANONICAL, n_nodes=1024).walk(etas)
    return etas, [o.sigma for o in orbs]


@pytest.mark.parametrize("tol", [1e-6, 1e-8, 1e-10])
def test_resolved_equilibria_cover_the_first_integral_route(first_integral_reference, tol):
    """Every bound covers the distance to an independent route and stays below tol; on the
    smooth interior it overstates the true error by at most about 100 times."""
    etas, ref = first_integral_reference
    eqs = gr.equilibria(CANONICAL, etas, tol=tol)
    for q, s in zip(eqs, ref):
        err = abs(q.sigma - s)
        assert q.sigma_error <= tol
        # the reference's own error: the Newton floor of the first-integral route, up to 4e-11
        # (docs/branch.md section 1: its difference from 2048 nodes)
        assert err <= q.sigma_error + 5e-11
        if err > 1e-10:
            assert q.sigma_error <= 100 * err
    # more modes towards the singular end, and recorded
    ns = [q.n_modes for q in eqs]
    assert ns == sorted(ns) and ns[-1] > ns[0]


def test_fixed_basis_answers_carry_their_distance_to_the_continuum(first_integral_reference):
    etas, ref = first_integral_reference
    eqs = GalerkinRod(CANONICAL, 16).equilibria(etas)
    for q, s in zip(eqs, ref):
        err = abs(q.sigma - s)
        assert err <= q.sigma_error + 5e-11          # the reference's own floor, as above
        if err > 1e-10:
            assert q.sigma_error <= 100 * err
    assert eqs[-1].sigma_error > 1e-7           # 16 modes at eta = 0.11: 5e-7 off


def test_unresolvable_amplitudes_raise_instead_of_returning_a_discrete_answer():
    """Past the continuum end (eta_e = 0.11659) no basis resolves sigma."""
    with pytest.raises(EquilibriumError) as info:
        gr.equilibria(CANONICAL, [0.05, 0.117], tol=1e-8)
    assert info.value.status == "unresolved" and info.value.eta == 0.117


def test_tol_and_n_modes_are_exclusive_and_tol_is_checked():
    with pytest.raises(ValueError, match="exclusive"):
        gr.equilibria(CANONICAL, [0.05], tol=1e-8, n_modes=16)
    with pytest.raises(ValueError, match="tol"):
        gr.equilibria(CANONICAL, [0.05], tol=-1.0)
    with pytest.raises(TypeError, match="check"):
        GalerkinRod(CANONICAL, 8).equilibria([0.05], check="no")


# ------------------------------------------------------------------------- reproducers
def test_spurious_states_of_small_bases_are_refused():
    """The issue's reproducers: Newton solutions with residual 1e-15 and Legendre margins
    of -2.6e8 and -8.9e8 (5 negative Hessian eigenvalues) are not continuum states."""
    rod = GalerkinRod(Params(0.2732122566197932, 0.0, 11.271519385766954), 8)
    with pytest.raises(EquilibriumError) as info:
        rod.equilibria([0.01, 0.03])
    assert info.value.status == "not_elliptic" and info.value.eta == 0.03
    rod = GalerkinRod(Params(0.06239507659745761, 0.964930208280478, 92.2731556890727), 64)
    with pytest.raises(EquilibriumError) as info:
        rod.equilibrium(0.020257774794445793)
    # whether Newton reaches the spurious state (then refused) depends on rounding: either way
    # no state is returned
    assert info.value.status in ("not_elliptic", "max_iter")


def test_batch_and_single_agree_within_their_bounds():
    """At N = 8 the batch and the single solve find different discrete solutions (0.3766 and
    0.4201; finite differences: 0.41607); both bounds cover the continuum value, and the
    resolved answers agree with each other, with a 64-mode basis and with the issue's finite
    differences."""
    p = Params(0.015102439644211957, 0.5657310510258305, 0.10358159435228491)
    etas = [0.005, 0.01, 0.02, 0.03, 0.04, 0.05]
    batch = GalerkinRod(p, 8).equilibria(etas)[-1]
    single = GalerkinRod(p, 8).equilibrium(0.05)
    good = resolved_equilibria(p, etas)[-1]
    alone = resolved_equilibria(p, [0.05])[0]
    assert abs(good.sigma - alone.sigma) <= good.sigma_error + alone.sigma_error
    assert good.sigma_error <= 1e-8
    for q in (batch, single):
        assert abs(q.sigma - good.sigma) <= q.sigma_error
    fine = GalerkinRod(p, 64).equilibrium(0.05)            # a finer basis
    assert abs(fine.sigma - good.sigma) <= good.sigma_error + 1e-11
    assert abs(good.sigma - 0.41607) < 1e-4     # finite differences (issue 10): 0.41607


def test_large_gamma_branch_runs():
    """gamma = 1e4: the gradient tolerance is relative to the problem's scale."""
    br = GalerkinRod(Params(0.05, 0.5, 1e4)).branch()
    assert len(br) > 3 and br.status in ("completed", "unresolved")
    assert br.events[0].kind == "bifurcation"


# --------------------------------------------------------------- the whole parameter box
def _branch_amplitudes(p):
    sc = float(gr.sigma_c(p))
    assume(sc < 0.98)
    rod = GalerkinRod(p, 12)
    try:
        reach = rod.series().validity()
    except (ValueError, np.linalg.LinAlgError):
        assume(False)
    assume(np.isfinite(reach) and reach > 1e-6)
    return rod, np.array([0.3, 0.7]) * reach


@given(box_params())
@settings(max_examples=examples(0.4))
def test_resolved_answers_over_the_box(p):
    """(a) bounds cover the distance to a 128-mode answer, (b) returned states are strongly
    elliptic, (c) batch and single answers agree within their bounds."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        rod, etas = _branch_amplitudes(p)
        try:
            eqs = resolved_equilibria(p, etas, tol=1e-8)
        except EquilibriumError as exc:
            assert exc.status in ("unresolved", "not_elliptic", "max_iter", "domain", "singular"), exc
            return
        try:
            fine = GalerkinRod(p, 128).equilibria(etas, check=False)
        except EquilibriumError:
            assume(False)
        for q, f in zip(eqs, fine):       # the reference's own rounding: sigma_floor at its scale
            assert abs(q.sigma - f.sigma) <= q.sigma_error + sigma_floor(f.sigma, f.model.residual_scale)
            assert q.model.legendre_margin(q.a, q.sigma) > 0
        alone = resolved_equilibria(p, etas[-1:], tol=1e-8)[0]
        assert abs(alone.sigma - eqs[-1].sigma) <= alone.sigma_error + eqs[-1].sigma_error


@given(box_params())
@settings(max_examples=examples(0.4))
def test_fixed_basis_never_returns_a_non_elliptic_state(p):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        rod, etas = _branch_amplitudes(p)
        for n in (6, 8):
            r = GalerkinRod(p, n)
            try:
                eqs = r.equilibria(np.concatenate([etas, [2.0 * etas[-1]]]))
            except EquilibriumError:
                continue
            for q in eqs:
                assert r.legendre_margin(q.a, q.sigma) > 0


@given(box_params(), st.sampled_from([8, 12, 16, 24]), st.floats(0.1, 1.0))
@settings(max_examples=examples(2.0))
def test_fixed_n_bounds_equal_those_of_a_fully_polished_2n_solve(p, n, frac):
    """The 2N answers behind fixed_n_error (one batched Newton solve from the embedded states,
    the library's tolerance and one polish step) give the bounds of a 2N solve polished to
    roundoff (8 polish steps) to 1 % (measured: identical over 450 amplitudes; without the
    polish step 68 % at eps = 0.005, gamma = 0.03, where the residual barely fixes sigma)."""
    from galerkin_rod.continuation import newton_equilibria
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        rod, reach = GalerkinRod(p, n), None
        assume(float(gr.sigma_c(p)) < 0.98)
        try:
            reach = rod.series().validity()
        except (ValueError, np.linalg.LinAlgError):
            assume(False)
        assume(np.isfinite(reach) and reach > 1e-6)
        etas = np.array([0.3, 0.7, 1.0]) * frac * reach
        try:
            eqs = rod.equilibria(etas, check=False)
        except EquilibriumError:
            assume(False)
        A, s = np.array([q.a for q in eqs]), np.array([q.sigma for q in eqs])
        bounds = fixed_n_error(rod, etas, s, A, own_route=False)
        fine = GalerkinRod(p, 2 * n)
        full = newton_equilibria(fine, np.array([rod.embed(a, 2 * n) for a in A]), s, etas,
                                 polish_steps=8)
        scale = max(rod.residual_scale, fine.residual_scale)
        for b, r, si in zip(bounds, full, s):
            if not (r.converged and fine.legendre_margin(r.a, r.sigma) > 0):
                assert b == math.inf
                continue
            ref = estimate_error((n, 2 * n), (si, r.sigma), scale)
            assert abs(b - ref) <= 0.01 * ref, (b, ref)


def test_the_2n_rods_are_reused_per_thread_without_their_grids():
    import threading

    from galerkin_rod import resolution
    rod = GalerkinRod(CANONICAL, 8)
    q = rod.equilibria([0.03, 0.06])
    assert q[0].sigma_error < 1e-6
    fine = resolution._fine_rod(rod)
    assert fine is resolution._fine_rod(GalerkinRod(CANONICAL, 8)) and fine.n_modes == 16
    assert fine._last_batch is None and fine._last_partials is None      # forgotten after use
    for n in range(4, 4 + 2 * resolution.FINE_RODS):                     # bounded
        resolution._fine_rod(GalerkinRod(CANONICAL, n))
    assert len(resolution._FINE.rods) == resolution.FINE_RODS
    other = []                          # another thread starts without this thread's rods
    t = threading.Thread(target=lambda: other.append(getattr(resolution._FINE, "rods", None)))
    t.start()
    t.join()
    assert other == [None]


# ------------------------------------------------------------- branches the basis loses
@pytest.mark.parametrize("P", [(0.015102439644211957, 0.5657310510258305, 0.10358159435228491),
                               (0.002, 0.2, 0.05)])
def test_unresolved_branches_stop_and_say_where(P):
    """The issue's branches that run to eta = 1 as "completed" while their fold moves with N
    (sigma_fold 0.2453 at N = 24, 0.2147 at N = 48) now stop where the basis loses them; a
    larger basis resolves further, and the 48-mode sigma agrees with the 24-mode one on the
    stretch that both call resolved."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        b24 = GalerkinRod(Params(*P), 24).branch()
        b48 = GalerkinRod(Params(*P), 48).branch()
    for b in (b24, b48):
        assert b.status == "unresolved" and "does not resolve the branch beyond" in b.stop_reason
        assert not b.events_of("fold")
        assert b.events[-1].kind == "stop" and not b.events[-1].converged
    assert abs(b48.eta[-1]) > abs(b24.eta[-1])
    s48 = np.interp(b24.eta[1:], b48.eta, b48.sigma)
    assert np.max(np.abs(s48 - b24.sigma[1:])) < 1e-3 * abs(b24.sigma[0])


def test_resolved_branch_to_eta_max_is_completed():
    b = GalerkinRod(Params(0.001, 0.2, 5.0), 24).branch()
    assert b.status == "completed" and b.eta[-1] == pytest.approx(1.0)


def test_series_coefficients_carry_their_continuum_error():
    """beta2 = 2 s_2 against the corrected closed form (an independent route), for a basis
    that resolves it (16 modes) and one that barely does (4 modes)."""
    from galerkin_rod.pitchfork import pitchfork
    b2 = pitchfork(CANONICAL).beta2
    for n in (4, 16):
        ser = GalerkinRod(CANONICAL, n).series()
        err = ser.sigma_coefficient_errors
        assert abs(ser.beta2 - b2) <= 2.0 * err[2] + 1e-12
        assert err[0] < 1e-11                  # s_0 = sigma_c: exact for any basis
    assert GalerkinRod(CANONICAL, 4).series().sigma_coefficient_errors[6] > 1.0


def test_spectrum_to_a_tolerance():
    sp = GalerkinRod(CANONICAL, 8).spectrum(4, tol=1e-13)
    assert sp.converged and np.all(sp.error_estimate <= 1e-13)
    assert sp.sigma[0] == pytest.approx(float(gr.sigma_c(CANONICAL)), abs=1e-13)
    with pytest.raises(ValueError, match="tol"):
        GalerkinRod(CANONICAL, 8).spectrum(4, tol=0.0)


def test_fixed_basis_state_past_the_continuum_end_is_refused():
    """At eta = 0.117 the 24-mode problem is still elliptic (its own event is at 0.11748) but
    the continuum branch ended at 0.1165936: no 48-mode elliptic equilibrium stands next to
    it, so it is refused; just below the end the state is returned with its bound."""
    rod = GalerkinRod(CANONICAL, 24)
    with pytest.raises(EquilibriumError) as info:
        rod.equilibrium(0.117)
    assert info.value.status == "no_continuum"
    q = rod.equilibrium(0.1165)
    assert 0 < q.sigma_error < 1e-3
    assert rod.equilibrium(0.117, check=False).sigma_error == math.inf


def test_tolerance_below_the_rounding_floor_is_refused():
    with pytest.raises(ValueError, match="rounding floor"):
        gr.equilibria(CANONICAL, [0.05], tol=1e-12)


def test_a_branch_lost_by_its_basis_costs_only_its_resolved_part():
    """(0.005, 0, 0.0133): the 24-mode trace used to run 200 steps through folds of the discrete
    problem (minutes with gr.branch); the resolution monitor ends it where the basis loses it."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        b = GalerkinRod(Params(0.005, 0.0, 0.0133), 24).branch()
    assert b.status == "unresolved" and len(b) < 30
    assert "does not resolve the branch beyond" in b.stop_reason


# ----------------------------------------------------- a climb that cannot succeed stops
def test_a_climb_whose_differences_do_not_shrink_is_refused_at_once():
    """eps = 0.005, gamma = 0.0133 at eta = 0.0174 (a corner of bench_tolerance): sigma moves by
    2e-2 per basis and the crease margin turns negative as N grows.  The climb used to go on to
    64 modes (and, where Newton recovered, to 256: minutes) and to call the answer a discrete
    artefact; it now stops at 32 modes, 'unresolved', saying why and where."""
    p = Params(0.005, 0.0, 0.0133)
    with pytest.raises(EquilibriumError) as info:
        gr.equilibria(p, [0.0174], tol=1e-4)
    e = info.value
    assert e.status == "unresolved" and e.eta == 0.0174
    assert "up to 32 modes" in str(e) and "did not shrink" in e.reason
    # independent evidence that the refusal is the truth: 24 and 48 modes are 5e-2 apart,
    # 500 times the tol asked for
    s = [GalerkinRod(p, n).equilibria([0.0043, 0.0087, 0.0174], check=False)[-1].sigma
         for n in (24, 48)]
    assert abs(s[0] - s[1]) > 1e-2


def test_the_stopping_rule_on_model_sequences():
    """_hopeless on closed-form sequences: not converging (sigma ~ -0.1 log N) or too slow for
    tol by 256 modes: a reason; exponential at the rates of the branch interior (0.15 per mode
    and faster, docs/branch.md section 1; 3 exp(-0.15 N) reaches 2e-12 at N = 187) or a tol
    within reach: None."""
    from galerkin_rod.resolution import LEVELS, _hopeless
    def why(f, k, tol):
        ns = list(LEVELS[:k])
        s = [f(n) for n in ns]
        return _hopeless(ns, s, estimate_error(ns, s), tol, 256)
    assert "did not shrink" in why(lambda n: 0.8 - 0.1 * math.log(n), 4, 1e-4)
    assert why(lambda n: 0.8 - 0.1 * math.log(n), 3, 1e-4) is None         # one stall only
    slow = lambda n: 0.27 + 3.0 * math.exp(-0.1 * n)       # |error| <= 2e-12 from N = 283 on
    assert "would need about" in why(slow, 4, 2e-12)
    assert why(slow, 4, 1e-6) is None                        # from N = 149 on: within reach
    for rate in (0.15, 0.3, 0.8, 1.6):
        for k in (3, 4, 5):
            assert why(lambda n: 0.27 + 3.0 * math.exp(-rate * n), k, 2e-12) is None


def test_reference_bar_includes_the_newton_floor_of_the_first_integral_route():
    """The 512/1024-node difference does not see the Newton floor of the solves (both follow
    the same Newton path); continuum_sigma adds the 1024-node one (2 x its last relative step,
    at least 1e-11, times |sigma|)."""
    from galerkin_rod.study import FIRST_INTEGRAL_NEWTON_TOL, continuum_sigma, newton_floor
    vals, bars, method = continuum_sigma(CANONICAL, [0.05])
    # the same walk as continuum_sigma's (from 0.01 to 0.05 in 5 equal steps)
    orb = FirstIntegralRod(CANONICAL, n_nodes=1024).walk(np.linspace(0.01, 0.05, 6),
                                                         min_step=1e-5)[-1]
    assert newton_floor(orb) >= 2 * FIRST_INTEGRAL_NEWTON_TOL * abs(orb.sigma)
    assert bars[0] >= newton_floor(orb) and "Newton floor" in method
    assert vals[0] == orb.sigma


def test_a_tol_below_the_rounding_floor_of_a_large_gamma_problem_is_refused_at_once():
    """(0.423, 0, 1000): residual scale 1.1e4, so sigma_floor is 1.1e-10 and tol = 1e-10 cannot
    be met; the climb used to go on to 128 modes and call the rounding noise of sigma (2e-11
    between bases) a failure to converge."""
    p = Params(0.423, 0.0, 1000.0)
    with pytest.raises(EquilibriumError) as info:
        gr.equilibria(p, [6.08543e-05], tol=1e-10)
    assert info.value.status == "unresolved" and "rounding floor" in info.value.reason
    assert "up to 12 modes" in str(info.value)            # the first basis decides
    q = gr.equilibria(p, [6.08543e-05], tol=1e-8)[0]        # a tol above the floor: resolved
    assert 1e-10 < q.sigma_error <= 1e-8                     # the floor is part of the bound


def test_predicted_errors_extrapolate_the_measured_geometric_rate():
    """_predicted_errors against the closed form of geometric convergence e(N) = c rho^N: the
    rate measured between two bases (interpolated in the Legendre margin) predicts the third."""
    from galerkin_rod.resolution import _predicted_errors
    margins = np.linspace(0.99, 0.6, 9)
    rho = np.exp(-np.linspace(0.5, 0.2, 9))               # slower convergence towards the end
    e24, e48 = 3.0 * rho ** 24, 3.0 * rho ** 48
    # the earlier basis's points sit at other margins: interpolate (log-linear in the margin)
    fine_m = np.linspace(0.99, 0.6, 33)
    prev = (24, fine_m, 3.0 * np.exp(-np.interp(fine_m, margins[::-1], -np.log(rho)[::-1])) ** 24)
    pred = _predicted_errors(prev, margins, e48, 48, 64)
    np.testing.assert_allclose(pred, 3.0 * rho ** 64, rtol=0.05)
    # unknown where the earlier basis has no point at that margin, or did not converge there
    out = _predicted_errors((24, fine_m[:10], prev[2][:10]), margins, e48, 48, 64)
    assert np.all(np.isinf(out[margins < fine_m[9]])) and np.all(np.isfinite(out[margins >= fine_m[9]]))
    flat = (24, margins, 0.1 * e48)                       # the larger basis is no better
    assert np.all(np.isinf(_predicted_errors(flat, margins, e48, 48, 64)))
    assert np.all(np.isinf(_predicted_errors(None, margins, e48, 48, 64)))


def test_the_climb_stops_where_a_larger_basis_cannot_reach_tol():
    """Small-gamma case of issue 10: the 24-mode branch stops before the end (its basis does
    not resolve it), so the climb goes on with at least 1.5 times as many modes; the 40-mode
    branch reaches the end, and the rate measured between 24 and 40 modes says 48 would not
    resolve the last stretch to tol either, so the climb stops at 40, its end the same as the
    64-mode branch's (within the bars), the unresolved points listed."""
    p = gr.Params(0.02569733323132517, 0.05425634350052422, 0.10605214782806086)
    assert gr.GalerkinRod(p, 24).branch().metadata.get("cut_by_basis")
    br = gr.branch(p)
    assert br.status == "completed" and br.metadata["n_modes"] == 40
    errs = np.asarray(br.metadata["sigma_error"])
    assert len(errs) == len(br) and br.metadata["unresolved_points"]
    assert all(not errs[i] <= br.metadata["tol"] for i in br.metadata["unresolved_points"])
    ref = GalerkinRod(p, 64).branch().metadata["continuum_end"]
    end = br.metadata["continuum_end"]
    assert abs(end["eta"] - ref["eta"]) <= end["eta_error"] + ref["eta_error"]
    assert abs(end["sigma"] - ref["sigma"]) <= end["sigma_error"] + ref["sigma_error"]
