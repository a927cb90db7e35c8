"""Closed-form pitchfork (section 4, appendix B) against an independent numeric route.

The independent route (``numeric_route``) never uses the paper's Gamma/Lambda/
Xi/Phi formulas: it takes the second, third and fourth derivatives of w at the
straight state from :meth:`EnergyDensity.tensor`, integrates the weak forms
``d^2E``, ``d^3E``, ``d^4E`` by Gauss-Legendre quadrature, and solves problem
(vaa) by Galerkin on the ansatz
``xi = U1 (cos 2pi x - 1) + U2 (cos 4pi x - 1)``,
``theta = P1 sin 2pi x + P2 sin 4pi x`` (so ``U3 = -U1 - U2``), whose span is
L2-orthogonal to u_c.  That the exact solution lies in this span is checked by
the weak residual against test functions outside it.

Each errata row of ``docs/errata.md`` that has numeric content is backed by a
test here: "printed formula is right" rows assert agreement with the numeric
route, "printed formula is wrong" rows assert a difference larger than a
stated margin.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given

from galerkin_rod import CANONICAL, EnergyDensity, Params, critical_mode, kras_softening
from galerkin_rod.analytic import MESSAL_PMLC2, stiffnesses
from galerkin_rod.analytic import sigma_c as sigma_c_closed
from galerkin_rod.pitchfork import (
    PRINTED_READINGS,
    Pitchfork,
    beta2,
    gamma_lambda,
    pitchfork,
    pitchfork_coefficients,
    xi_coefficients,
)

from strategies import params

PI = math.pi
RTOL = 1e-9

# ---------------------------------------------------------------------------
# the independent numeric route
# ---------------------------------------------------------------------------
_XQ, _WQ = np.polynomial.legendre.leggauss(96)
XQ, WQ = 0.5 * (_XQ + 1.0), 0.5 * _WQ          # Gauss-Legendre on [0, 1]


def integrate(f):
    return float(np.sum(WQ * f))


def jet(xi, dxi, dth):
    """(xi, xi', theta') on the quadrature nodes, shape (3, n)."""
    n = XQ.shape
    return np.array([np.broadcast_to(xi, n), np.broadcast_to(dxi, n), np.broadcast_to(dth, n)], dtype=float)


def mode_jet(kappa):
    """u_c = (sin 2pi x, kappa (1 - cos 2pi x)), eq. (Nuc)."""
    return jet(np.sin(2 * PI * XQ), 2 * PI * np.cos(2 * PI * XQ), 2 * PI * kappa * np.sin(2 * PI * XQ))


def trial_jets():
    """Ansatz basis: (cos 2pi x - 1, 0), (cos 4pi x - 1, 0), (0, sin 2pi x), (0, sin 4pi x)."""
    c, s = np.cos, np.sin
    z = np.zeros_like(XQ)
    return [jet(c(2 * PI * XQ) - 1, -2 * PI * s(2 * PI * XQ), z),
            jet(c(4 * PI * XQ) - 1, -4 * PI * s(4 * PI * XQ), z),
            jet(z, z, 2 * PI * c(2 * PI * XQ)),
            jet(z, z, 4 * PI * c(4 * PI * XQ))]


def extra_test_jets(nmax=9):
    """Test functions vanishing at 0, 1 outside the ansatz: (sin n pi x, 0), (0, sin n pi x)."""
    out = []
    z = np.zeros_like(XQ)
    for n in range(1, nmax + 1):
        s, dc = np.sin(n * PI * XQ), n * PI * np.cos(n * PI * XQ)
        out += [jet(s, dc, z), jet(z, z, dc)]
    return out


def form(T, *jets):
    """int T[z1, ..., zk] dx for a derivative tensor T of order k (constant in x)."""
    letters = "abcd"[: len(jets)]
    return integrate(np.einsum(f"{letters},{','.join(l + 'n' for l in letters)}->n", T, *jets))


class NumericRoute:
    """Every quantity of the chain from EnergyDensity derivatives and quadrature."""

    def __init__(self, p: Params):
        cm = critical_mode(p)
        self.cm = cm
        ed = EnergyDensity(p)
        at = (cm.mu0, 0.0, 0.0, cm.sigma_c)
        self.H = ed.tensor(*at, 2)
        self.T3 = ed.tensor(*at, 3)
        self.T4 = ed.tensor(*at, 4)
        self.Hs = ed.tensor(*at, 2, sigma_part=True)
        self.zc = mode_jet(cm.kappa)
        basis = trial_jets()
        K = np.array([[form(self.H, bj, bi) for bj in basis] for bi in basis])
        rhs = -np.array([form(self.T3, self.zc, self.zc, bi) for bi in basis])
        U1, U2, P1, P2 = np.linalg.solve(K, rhs)
        self.Upsilon = np.array([U1, U2, -U1 - U2])
        self.Psi = np.array([P1, P2])
        self.zu = sum(c * b for c, b in zip((U1, U2, P1, P2), basis))
        self.d3 = form(self.T3, self.zc, self.zc, self.zu)
        self.d3_ccc = form(self.T3, self.zc, self.zc, self.zc)
        self.d4 = form(self.T4, self.zc, self.zc, self.zc, self.zc)
        self.f_eta_beta = form(self.Hs, self.zc, self.zc)
        self.beta2 = -(self.d4 + 3.0 * self.d3) / (3.0 * self.f_eta_beta)

    def residuals(self):
        """Weak residual of (vaa) on test functions outside the ansatz, and its scale."""
        r, scale = [], []
        for v in extra_test_jets():
            a, b = form(self.H, self.zu, v), form(self.T3, self.zc, self.zc, v)
            r.append(a + b)
            scale.append(abs(a) + abs(b))
        return np.array(r), max(scale)

    def null_residual(self, zeta):
        """max_v |d^2E[zeta, v]| over the extra test functions, relative."""
        vals = [form(self.H, zeta, v) for v in extra_test_jets()]
        return max(abs(v) for v in vals)


_ROUTES = {}


def route(p):
    if p not in _ROUTES:
        _ROUTES[p] = NumericRoute(p)
    return _ROUTES[p]


def close(a, b, rtol=RTOL):
    """Relative agreement of vectors, measured against the larger norm."""
    a, b = np.atleast_1d(a), np.atleast_1d(b)
    return np.max(np.abs(a - b)) <= rtol * max(np.max(np.abs(a)), np.max(np.abs(b)))


def rel_diff(a, b):
    a, b = np.atleast_1d(a), np.atleast_1d(b)
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(a)), np.max(np.abs(b))))


# ---------------------------------------------------------------------------
# the numeric route itself
# ---------------------------------------------------------------------------
@given(params())
def test_numeric_route_solves_vaa_exactly_on_the_ansatz(p):
    """The exact solution of (vaa) lies in span{cos 2pix, cos 4pix, 1} x span{sin 2pix, sin 4pix}."""
    r, scale = route(p).residuals()
    assert np.max(np.abs(r)) <= 1e-10 * scale


@given(params())
def test_critical_mode_is_null_for_the_energy_hessian(p):
    """u_c of eq. (Nuc) with sigma_c, kappa spans the kernel of d^2E at sigma_c (eq. (uc))."""
    R = route(p)
    scale = max(abs(form(R.H, R.zc, v)) + abs(form(R.H, jet(R.zc[0], R.zc[1], 0 * R.zc[2]), v))
                for v in extra_test_jets())
    assert R.null_residual(R.zc) <= 1e-11 * scale


# ---------------------------------------------------------------------------
# corrected closed form == numeric route
# ---------------------------------------------------------------------------
@given(params())
def test_corrected_closed_form_matches_numeric_route(p):
    pf, R = pitchfork(p), route(p)
    assert close(pf.beta2, R.beta2)
    assert close(pf.Psi, R.Psi)
    assert close(pf.Upsilon, R.Upsilon)
    assert close(pf.d3, R.d3)
    assert close(pf.d4, R.d4)
    assert close(pf.f_eta_beta, R.f_eta_beta)
    assert abs(R.d3_ccc) <= 1e-12 * (abs(R.d3) + abs(R.d4))      # eq. (b1)
    assert pf.d3_ccc == 0.0


@given(params())
def test_corrected_betas_equals_bpp(p):
    """(betas) with -4 kappa Gamma4 Psi2 is eq. (bpp) written out; Upsilon1 closed form = -(U2 + U3)."""
    d = pitchfork(p).details
    assert close(d["beta2_betas"], d["beta2_bpp"])
    assert close(d["Upsilon1_closed"], d["Upsilon1"])


def test_canonical_values():
    """Numbers quoted in docs/errata.md (eps = 0.1, alpha = 0.2, gamma = 5)."""
    pf, R = pitchfork(CANONICAL), route(CANONICAL)
    assert pf.beta2 == pytest.approx(-3.4176285, rel=1e-7)
    assert R.beta2 == pytest.approx(-3.4176285, rel=1e-7)
    assert pf.Psi == pytest.approx([6.8743533, -3.9549811], rel=1e-7)
    assert pf.Upsilon == pytest.approx([-1.3483700, 3.2168128, -1.8684428], rel=1e-7)
    assert isinstance(pf, Pitchfork) and pf.source == "closed form, corrected"


def test_vectorised_equals_scalar():
    eps = np.array([0.05, 0.1, 0.25])
    gam = np.array([[0.7], [5.0], [19.0]])
    b = beta2(eps, 0.3, gam)
    assert b.shape == (3, 3)
    for i in range(3):
        for j in range(3):
            assert b[i, j] == pytest.approx(pitchfork(Params(eps[j], 0.3, gam[i, 0])).beta2, rel=1e-12)
    bp = beta2(eps, 0.3, gam, printed=True)
    assert bp[1, 1] == pytest.approx(pitchfork(Params(0.1, 0.3, 5.0), printed=True).beta2, rel=1e-12)


@pytest.mark.parametrize("kw, name", [(dict(eps=0.0), "eps"), (dict(alpha=1.5), "alpha"),
                                      (dict(gamma=0.0), "gamma"), (dict(gamma=-1.0), "gamma")])
def test_bad_input_names_the_parameter(kw, name):
    args = dict(eps=0.1, alpha=0.2, gamma=5.0)
    args.update(kw)
    with pytest.raises(ValueError, match=name):
        pitchfork_coefficients(**args)


def test_gamma_zero_scalar_raises():
    with pytest.raises(ValueError, match="gamma"):
        pitchfork(Params(0.1, 0.2, 0.0))


# ---------------------------------------------------------------------------
# printed formulas that are right
# ---------------------------------------------------------------------------
_D3_INDEX = {"Gamma1": (0, 0, 0), "Gamma2": (1, 1, 0), "Gamma3": (1, 1, 2), "Gamma4": (2, 2, 0)}
_D4_INDEX = {"Lambda1": (0, 0, 0, 0), "Lambda2": (0, 0, 2, 2), "Lambda3": (1, 1, 0, 2)}


@given(params())
def test_printed_gamma_lambda_equal_energy_partials(p):
    """eqs. (d3w), (d4w) against EnergyDensity.partial; all other 3rd/4th partials vanish."""
    cm = critical_mode(p)
    ed = EnergyDensity(p)
    GL = gamma_lambda(*p.as_tuple(), cm.mu0, cm.sigma_c)
    at = (cm.mu0, 0.0, 0.0, cm.sigma_c)
    for key, idx in {**_D3_INDEX, **_D4_INDEX}.items():
        assert close(GL[key], ed.partial(*at, idx)), key
    for order, named in ((3, _D3_INDEX), (4, _D4_INDEX)):
        T = ed.tensor(*at, order)
        scale = np.max(np.abs(T))
        for idx in np.ndindex(T.shape):
            if tuple(sorted(idx)) not in {tuple(sorted(v)) for v in named.values()}:
                assert abs(T[idx]) <= 1e-14 * scale, idx


@given(params())
def test_printed_d3E_and_xi_forms_are_right(p):
    """(d3E) as a trilinear form and the Xi1..3 representation of appendix B."""
    R, cm = route(p), critical_mode(p)
    G = gamma_lambda(*p.as_tuple(), cm.mu0, cm.sigma_c)
    X = xi_coefficients(G, cm.kappa)
    xc, dxc, dtc = R.zc
    s2, s4 = np.sin(2 * PI * XQ) ** 2, np.sin(4 * PI * XQ)
    for v in extra_test_jets(5):
        xv, dxv, dtv = v
        terms = [G["Gamma1"] * xc**2 * xv, G["Gamma2"] * (dxc**2 * xv + 2 * xc * dxc * dxv),
                 G["Gamma3"] * (dxc**2 * dtv + 2 * dxc * dtc * dxv),
                 G["Gamma4"] * (dtc**2 * xv + 2 * xc * dtc * dtv)]
        printed = integrate(sum(terms))
        exact = form(R.T3, R.zc, R.zc, v)
        assert abs(printed - exact) <= 1e-12 * sum(integrate(np.abs(f)) for f in terms)
    for n in range(1, 7):
        s = np.sin(n * PI * XQ)
        xv_only = jet(s, n * PI * np.cos(n * PI * XQ), 0 * XQ)
        th_only = jet(0 * XQ, 0 * XQ, n * PI * np.cos(n * PI * XQ))
        for v, weight in ((xv_only, (X["Xi1"] + X["Xi2"] * s2) * s), (th_only, X["Xi3"] * s4 * s)):
            exact, closed = form(R.T3, R.zc, R.zc, v), integrate(weight)
            assert abs(exact - closed) <= 1e-10 * (abs(X["Xi1"]) + abs(X["Xi2"]) + abs(X["Xi3"]))


@given(params())
def test_printed_d4E_fab_psi_upsilon2_agree(p):
    """Right as printed: eq. (d4E), eq. (fab), k = Psi2, Psi1, Phi2 = Upsilon2, Phi5 = -Upsilon3."""
    R = route(p)
    pr = pitchfork(p, printed=True)
    d = pr.details
    assert close(pr.d4, R.d4)
    assert close(pr.f_eta_beta, R.f_eta_beta)
    assert close(d["k"], R.Psi[1])
    assert close(pr.Psi, R.Psi)                       # Psi1 and Psi2 are right as printed
    assert close(d["Upsilon2"], R.Upsilon[1])         # with the reading of PRINTED_READINGS
    assert close(d["Phi2"], R.Upsilon[1])
    assert close(d["Phi5"], R.Upsilon[2])             # Phi5 is right, Upsilon3 = +... is not
    assert close(d["b2"], R.Psi[0])                   # (sys) + orthogonality give Psi1


def _strong_residual(R, xi, dxi, d2xi, dth, d2th):
    """Strong form of d^2E (eq. (sysc) operator) with coefficients from the energy Hessian."""
    H = R.H
    r1 = H[0, 0] * xi + H[0, 2] * dth - H[1, 1] * d2xi
    r2 = H[0, 2] * dxi + H[2, 2] * d2th
    return r1, r2


@given(params())
def test_phi1_phi4_and_phi3(p):
    """Phi1, Phi4 solve the homogeneous (d2d3); Phi3 as printed does not, -Phi1 does."""
    R, d = route(p), pitchfork(p).details
    dp = pitchfork(p, printed=True).details
    c2, s2 = np.cos(2 * PI * XQ), np.sin(2 * PI * XQ)
    w = 2 * PI
    # theta = sin 2pi x -> xi = Phi1 cos 2pi x
    r1, r2 = _strong_residual(R, d["Phi1"] * c2, -w * d["Phi1"] * s2, -w * w * d["Phi1"] * c2,
                              w * c2, -w * w * s2)
    scale = abs(R.H[0, 2]) * w
    assert np.max(np.abs(r1)) <= 1e-10 * scale and np.max(np.abs(r2)) <= 1e-10 * scale
    # theta = x -> xi = Phi4
    r1, r2 = _strong_residual(R, d["Phi4"] + 0 * XQ, 0 * XQ, 0 * XQ, 1 + 0 * XQ, 0 * XQ)
    assert np.max(np.abs(r1)) <= 1e-12 * abs(R.H[0, 2]) and np.max(np.abs(r2)) == 0.0
    # theta = cos 2pi x - 1 (b1 = -b4) -> xi = Phi3 sin 2pi x: must be in the kernel (a multiple of u_c)
    for Phi3, ok in ((d["Phi3"], True), (dp["Phi3"], False)):
        zeta = jet(Phi3 * s2, w * Phi3 * c2, -w * s2)
        res = R.null_residual(zeta)
        base = R.null_residual(jet(Phi3 * s2, w * Phi3 * c2, 0 * XQ))
        assert (res <= 1e-10 * base) if ok else (res >= 0.5 * base)
    assert close(d["Phi3"], -1.0 / R.cm.kappa)        # corrected Phi3 = -Phi1 = -1/kappa
    assert close(dp["Phi3"], 2 * PI / R.cm.sigma_c, 1e-8)   # what the printed Phi3 reduces to
    assert rel_diff(dp["Phi3"], d["Phi3"]) > 0.5           # grid minimum over the box: 0.72


@given(params())
def test_orthogonality_condition_as_printed(p):
    """int xi xi_c + theta theta_c = (kappa(-b1 + b3 + 2 b4) + b1 Phi3)/2 with the true Phi3."""
    R, d = route(p), pitchfork(p).details
    rng = np.random.default_rng(1)
    b1, b2, b3, b4, k = rng.normal(size=5)
    c2, s2 = np.cos(2 * PI * XQ), np.sin(2 * PI * XQ)
    kap = R.cm.kappa
    theta = b1 * c2 + b2 * s2 + b3 * XQ + b4 + k * np.sin(4 * PI * XQ)
    xi = b2 * d["Phi1"] * c2 + d["Phi2"] * np.cos(4 * PI * XQ) + b1 * d["Phi3"] * s2 + b3 * d["Phi4"] + d["Phi5"]
    lhs = integrate(xi * s2 + theta * kap * (1 - c2))
    rhs = 0.5 * (kap * (-b1 + b3 + 2 * b4) + b1 * d["Phi3"])
    assert lhs == pytest.approx(rhs, rel=1e-10, abs=1e-12 * (abs(kap) + abs(d["Phi3"])))


# ---------------------------------------------------------------------------
# printed formulas that are wrong
# ---------------------------------------------------------------------------
@given(params())
def test_printed_upsilon1_upsilon3_are_wrong(p):
    R, pr = route(p), pitchfork(p, printed=True)
    # Upsilon3 printed with the wrong sign: relative difference exactly 2
    assert close(pr.Upsilon[2], -R.Upsilon[2])
    assert rel_diff(pr.Upsilon[2], R.Upsilon[2]) > 1.9
    # Upsilon1 with (3 Xi1 + 2 Xi2) and sigma_c^3 C13^3 is right
    assert close(pitchfork(p).details["Upsilon1_closed"], R.Upsilon[0], 1e-8)


def test_printed_upsilon1_canonical_margin():
    """Upsilon1 as printed is off by a factor ~13 at the canonical case (it coincides with the
    truth only on a surface through the box, so the margin is stated here, not over the strategy)."""
    R, pr = route(CANONICAL), pitchfork(CANONICAL, printed=True)
    assert pr.Upsilon[0] == pytest.approx(-17.222675, rel=1e-6)
    assert R.Upsilon[0] == pytest.approx(-1.3483700, rel=1e-6)
    assert rel_diff(pr.Upsilon[0], R.Upsilon[0]) > 0.9
    # the printed triple violates the Dirichlet condition xi_etaeta(0) = Upsilon1 + Upsilon2 + Upsilon3 = 0
    assert abs(pr.Upsilon.sum()) > 0.5 * np.max(np.abs(pr.Upsilon))


@given(params())
def test_printed_systaa_rhs_has_the_wrong_sign(p):
    """theta'''' + 4 pi^2 theta'' = -(C11 Xi3 + 2 pi (8 pi C22 Xi3 + sigma_c C13 Xi2))/(C22 C33) sin 4 pi x."""
    R, d = route(p), pitchfork(p).details
    rhs_printed = (d["C11"] * d["Xi3"] + 2 * PI * (8 * PI * d["C22"] * d["Xi3"] + R.cm.sigma_c * d["C13"]
                                                    * d["Xi2"])) / (d["C22"] * d["C33"])
    lhs = (256 - 64) * PI**4 * R.Psi[1]        # on theta = P1 sin 2pi x + P2 sin 4pi x
    assert close(lhs, -rhs_printed, 1e-8)
    assert abs(lhs - rhs_printed) >= 1.9 * abs(rhs_printed)


@given(params())
def test_printed_d3_display_is_wrong(p):
    """-(1/4) Gamma1 (Upsilon1 - 2 Upsilon3) + pi (Gamma3 Psi2 + pi Gamma2 (Upsilon2 + 2 Upsilon3))."""
    R, cm = route(p), critical_mode(p)
    G = gamma_lambda(*p.as_tuple(), cm.mu0, cm.sigma_c)
    Y1, Y2, Y3 = R.Upsilon
    printed_on_truth = -0.25 * G["Gamma1"] * (Y1 - 2 * Y3) + PI * (G["Gamma3"] * R.Psi[1]
                                                                    + PI * G["Gamma2"] * (Y2 + 2 * Y3))
    assert rel_diff(printed_on_truth, R.d3) > 0.5          # grid minimum over the box: 0.62


def test_printed_d3_display_canonical():
    """End to end (printed Upsilon, Psi in the printed display): 0.019 instead of -31.72."""
    pr, R = pitchfork(CANONICAL, printed=True), route(CANONICAL)
    assert pr.d3 == pytest.approx(0.0189434, rel=1e-5)
    assert R.d3 == pytest.approx(-31.719383, rel=1e-7)
    assert rel_diff(pr.d3, R.d3) > 0.99
    cm = R.cm
    G = gamma_lambda(*CANONICAL.as_tuple(), cm.mu0, cm.sigma_c)
    Y1, Y2, Y3 = R.Upsilon
    on_truth = -0.25 * G["Gamma1"] * (Y1 - 2 * Y3) + PI * (G["Gamma3"] * R.Psi[1] + PI * G["Gamma2"] * (Y2 + 2 * Y3))
    assert on_truth == pytest.approx(0.1371220, rel=1e-6)


def betas_formula(p, Upsilon, Psi, with_kappa):
    """eq. (betas) transcribed; with_kappa=False is the print (last term -4 Gamma4 Psi2)."""
    cm = critical_mode(p)
    GL = gamma_lambda(*p.as_tuple(), cm.mu0, cm.sigma_c)
    G1, G2, G3, G4 = (GL[f"Gamma{i}"] for i in range(1, 5))
    L1, L2, L3 = (GL[f"Lambda{i}"] for i in range(1, 4))
    _, Y2, Y3 = Upsilon
    Q2, kap = Psi[1], cm.kappa
    last = 4 * kap * G4 * Q2 if with_kappa else 4 * G4 * Q2
    inner = (-3 * G2 * Y2 + 4 * PI * kap * (L3 - 2 * G3 * Y2) + 2 * G2 * Y3
             + kap**2 * (3 * L2 - G4 * Y2 + 2 * G4 * Y3) + 4 * PI * G3 * Q2 - last)
    return -1 / (8 * PI * p.gamma * p.eps * kap) * (L1 - 2 * G1 * (Y2 - 2 * Y3) + 8 * PI**2 * inner)


@given(params())
def test_printed_betas_is_wrong_and_missing_kappa_is_the_only_typo(p):
    R = route(p)
    # fed with the TRUE Upsilon, Psi: with -4 kappa Gamma4 Psi2 it is beta''(0), as printed it is not
    assert close(betas_formula(p, R.Upsilon, R.Psi, True), R.beta2, 1e-8)
    assert rel_diff(betas_formula(p, R.Upsilon, R.Psi, False), R.beta2) > 1e-6
    # end to end as printed (also with the wrong sign of Upsilon3) it is far from beta''(0)
    pr = pitchfork(p, printed=True)
    assert close(pr.beta2, betas_formula(p, pr.Upsilon, pr.Psi, False), 1e-12)
    assert rel_diff(pr.beta2, R.beta2) > 5e-3              # grid minimum over the box: 0.0105


def test_printed_beta2_canonical():
    R, pr = route(CANONICAL), pitchfork(CANONICAL, printed=True)
    assert pr.beta2 == pytest.approx(-2.9188454, rel=1e-6)          # eq. (betas) as printed
    assert pr.details["beta2_bpp"] == pytest.approx(0.5455294, rel=1e-6)   # (bpp) with printed d3
    assert rel_diff(pr.beta2, R.beta2) > 0.1


def test_printed_beta2_changes_sign_in_the_box():
    """As printed, (betas) is positive near eps = 0.165, alpha = 1, gamma = 0.3; corrected it is not."""
    p = Params(0.165, 1.0, 0.3)
    assert pitchfork(p, printed=True).beta2 > 1.0
    assert pitchfork(p).beta2 < 0
    assert route(p).beta2 < 0


@given(params())
def test_corrected_beta2_is_negative(p):
    """The paper's conclusion beta''(0) < 0 (subcritical) survives (see validation/beta2_scan.py)."""
    assert route(p).beta2 < 0
    assert pitchfork(p).beta2 < 0


def test_printed_readings_are_documented():
    pr = pitchfork(CANONICAL, printed=True)
    assert pr.details["readings"] == PRINTED_READINGS
    assert pr.source == "closed form, as printed"
    assert "C11" in PRINTED_READINGS["Upsilon2"]


# ---------------------------------------------------------------------------
# section 3: the two explicit sigma_c expressions after eq. (sigmac)
# ---------------------------------------------------------------------------
def sigma_c_from_energy(p):
    """sigma_c = sqrt((4 pi^2 w_22 + w_11) w_33) / w_13,sigma from EnergyDensity (eq. (sigmac))."""
    m = critical_mode(p).mu0
    ed = EnergyDensity(p)
    H = ed.hessian(m, 0.0, 0.0, 0.0)
    C13 = ed.partial(m, 0.0, 0.0, 0.0, (0, 2), sigma_part=True)
    return math.sqrt((4 * PI**2 * H[1, 1] + H[0, 0]) * H[2, 2]) / C13


def sigma_c_printed_form1(p, m):
    e, a, g = p.as_tuple()
    return (math.sqrt(2) * g / (math.sqrt(3 * e) * m)
            * math.sqrt(2 * e * (1 + 3 / m**4 + (g - (4 - 3 * a) * e) / m**3)
                        + 4 * PI**2 * (a * e**3 / 12 + g * e**2 * m / 4)))


def sigma_c_corrected_form1(p, m):
    """Form 1 with the prefactor sqrt(2 eps) mu0 / (sqrt(3) gamma) and 2 (gamma - A eps)/mu0^3."""
    e, a, g = p.as_tuple()
    return (math.sqrt(2 * e) * m / (math.sqrt(3) * g)
            * math.sqrt(2 * e * (1 + 3 / m**4) + 2 * (g - (4 - 3 * a) * e) / m**3
                        + 4 * PI**2 * (a * e**3 / 12 + g * e**2 * m / 4)))


def sigma_c_printed_form2(p, m, mu4=1.0):
    """As printed (mu4 = 1); mu4 = 2 is the corrected denominator 2 mu0^4."""
    e, a, _ = p.as_tuple()
    A = 4 - 3 * a
    inner = (2 * e / m**4 * (1 - (A - 3 * m) * m**3)
             + PI**2 * e**3 / 3 * (6 * (m - 1)**3 * (m + 1) + a * (1 - 9 * (m - m**3))))
    return abs(math.sqrt(2) * m**2 / (math.sqrt(3 * e) * (2 - A * (m - m**3) - mu4 * m**4))) * math.sqrt(inner)


@given(params())
def test_printed_explicit_sigma_c_forms_are_wrong(p):
    m = critical_mode(p).mu0
    truth = sigma_c_from_energy(p)
    assert truth == pytest.approx(float(sigma_c_closed(*p.as_tuple())), rel=1e-12)
    assert sigma_c_corrected_form1(p, m) == pytest.approx(truth, rel=1e-12)
    # form 2 eliminates gamma through eq. (mu0): 2 mu0^4 - A (mu0^3 - mu0) - 2 = gamma mu0 / eps is a
    # difference of O(mu0^4) terms, so the ulp-level error of mu0 is amplified near mu0 = 1
    assert sigma_c_printed_form2(p, m, mu4=2.0) == pytest.approx(truth, rel=1e-7)


def test_printed_sigma_c_forms_canonical():
    m = critical_mode(CANONICAL).mu0
    assert sigma_c_from_energy(CANONICAL) == pytest.approx(0.2707, abs=5e-5)      # Table 1
    assert sigma_c_printed_form1(CANONICAL, m) == pytest.approx(5.1049, abs=1e-4)
    assert sigma_c_printed_form2(CANONICAL, m) == pytest.approx(2.7791, abs=1e-4)
    # both coincide with the truth only on surfaces through the box: margins stated here
    assert rel_diff(sigma_c_printed_form1(CANONICAL, m), 0.2707) > 0.9
    assert rel_diff(sigma_c_printed_form2(CANONICAL, m), 0.2707) > 0.9


@given(params())
def test_omega_uses_sigma_c_squared(p):
    """omega^2 = (sigma_c^2 C13^2 - C11 C33)/(C22 C33) = 4 pi^2; "sigma_c C13^2" is off by (sigma_c - sigma_c^2) C13^2."""
    S = stiffnesses(*p.as_tuple())
    sc = critical_mode(p).sigma_c
    om2 = (sc**2 * S.C13**2 - S.C11 * S.C33) / (S.C22 * S.C33)
    om2_printed = (sc * S.C13**2 - S.C11 * S.C33) / (S.C22 * S.C33)
    assert om2 == pytest.approx(4 * PI**2, rel=1e-10)
    assert om2_printed - om2 == pytest.approx((sc - sc**2) * S.C13**2 / (S.C22 * S.C33), rel=1e-8, abs=1e-9)
    if abs(sc - 1.0) > 0.05:
        assert abs(om2_printed - om2) > 1e-3 * om2


@given(params())
def test_d2E_display_last_term(p):
    """With C33 theta-hat theta-bar' (as printed) u_c is no longer a null vector of d^2E."""
    R = route(p)
    theta_c = R.cm.kappa * (1 - np.cos(2 * PI * XQ))
    worst, base = 0.0, 0.0
    for n in range(1, 6):
        v = jet(0 * XQ, 0 * XQ, n * PI * np.cos(n * PI * XQ))
        right = form(R.H, R.zc, v)
        printed = right - R.H[2, 2] * integrate(R.zc[2] * v[2]) + R.H[2, 2] * integrate(theta_c * v[2])
        worst = max(worst, abs(printed))
        base = max(base, abs(R.H[2, 2] * integrate(R.zc[2] * v[2])))
        assert abs(right) <= 1e-10 * base + 1e-300
    assert worst > 1e-3 * base


# ---------------------------------------------------------------------------
# section 2: bulk coefficient, surface energy, and what sigma means
# ---------------------------------------------------------------------------
def bulk_over_thickness(h, lam, mu, mup, thp, a1, a2, n=3):
    """int_{-h/2}^{h/2} alpha1 |sym(D - I)|^2 + alpha2 tr(D - I)^2 dx2 (3-point Gauss: exact)."""
    t, wt = np.polynomial.legendre.leggauss(n)
    x2, wt = 0.5 * h * t, 0.5 * h * wt
    D11, D21, D22 = lam - x2 * mu * thp - 1, x2 * mup, mu - 1
    sym2 = D11**2 + D22**2 + 2 * (0.5 * D21) ** 2
    return float(np.sum(wt * (a1 * sym2 + a2 * (D11 + D22) ** 2)))


def wb_formula(h, lam, mu, mup, thp, a1, a2, lin):
    """The printed w_b with linear coefficient -lin (lambda + mu), plus the dropped constant."""
    return (h * (a1 * (lam**2 + mu**2) + a2 * (lam + mu)**2 - lin * (lam + mu))
            + h**3 / 12 * (a1 * (mu**2 * thp**2 + mup**2 / 2) + a2 * mu**2 * thp**2)
            + h * (2 * a1 + 4 * a2))


def test_bulk_linear_coefficient():
    """-(2 alpha1 + 4 alpha2)(lambda + mu), not -(alpha1 + 4 alpha2): 4 - 2 alpha, not 4 - 3 alpha."""
    rng = np.random.default_rng(7)
    for _ in range(20):
        h, lam, mu, mup, thp = rng.uniform(0.05, 2.0, 5)
        a1, a2 = rng.uniform(0.1, 3.0, 2)
        exact = bulk_over_thickness(h, lam, mu, mup, thp, a1, a2)
        right = wb_formula(h, lam, mu, mup, thp, a1, a2, 2 * a1 + 4 * a2)
        wrong = wb_formula(h, lam, mu, mup, thp, a1, a2, a1 + 4 * a2)
        assert exact == pytest.approx(right, rel=1e-12)
        assert abs(wrong - exact) > 1e-3 * abs(exact)
        assert (2 * a1 + 4 * a2) / (a1 + a2) == pytest.approx(4 - 2 * a1 / (a1 + a2), rel=1e-14)


def test_library_follows_wtot_bulk_coefficient():
    """EnergyDensity uses 4 - 3 alpha (eq. (wtot) as specified)."""
    p = Params(0.1, 0.2, 0.0)
    ed = EnergyDensity(p)
    m1, m2 = 1.3, 2.1
    # eps (m^-2 + m^2 - A (m^-1 + m)) at two stretches -> A
    f = lambda m: ed(m, 0.0, 0.0, 0.0) / p.eps - (m**-2 + m**2)
    A = -(f(m1) - f(m2)) / ((1 / m1 + m1) - (1 / m2 + m2))
    assert A == pytest.approx(4 - 3 * 0.2, rel=1e-12)


def corrected_bulk_sigma_c(eps, alpha, gamma):
    """sigma_c of eq. (sigmac) for the model with 4 - 2 alpha in place of 4 - 3 alpha.

    The bulk linear coefficient enters only through A = 4 - 3 alpha_lib, so
    mu0 and C11 are the library's at alpha_lib = 2 alpha / 3; C22 keeps the
    true alpha in its bending part (eq. (CC)).
    """
    S = stiffnesses(eps, 2 * alpha / 3, gamma)
    C22 = eps**2 / 12 * (alpha * eps + 3 * gamma * S.mu0)
    return float(np.sqrt((4 * PI**2 * C22 + S.C11) * S.C33) / S.C13)


def test_corrected_bulk_coefficient_consequence():
    """Table 1 is unchanged at alpha = 0; elsewhere sigma_c moves (numbers in docs/errata.md)."""
    assert corrected_bulk_sigma_c(0.1, 0.0, 5.0) == pytest.approx(float(sigma_c_closed(0.1, 0.0, 5.0)), rel=1e-12)
    assert corrected_bulk_sigma_c(0.1, 0.2, 5.0) == pytest.approx(0.2750, abs=5e-5)   # Table 1: 0.2707
    assert corrected_bulk_sigma_c(0.1, 1.0, 5.0) == pytest.approx(0.2446, abs=5e-5)   # Table 1: 0.2297


def _fibres(mu, p, q, eps):
    """Dimensionless apical/basal fibre lengths S_+, S_- (section 2.4)."""
    Sp = np.sqrt((1 / mu + eps * mu * q / 2) ** 2 + eps**2 * p**2 / 4)
    Sm = np.sqrt((1 / mu - eps * mu * q / 2) ** 2 + eps**2 * p**2 / 4)
    return Sp, Sm


def test_surface_energy_factor_of_sigma():
    """sigma_a S+ + sigma_b S- = (sigma_a + sigma_b)[(S+ + S-)/2 + sigma (S+ - S-)], sigma of eq. (const)."""
    rng = np.random.default_rng(3)
    for _ in range(20):
        sa, sb = rng.uniform(0.0, 5.0, 2)
        a1, a2, h, ell = rng.uniform(0.2, 2.0, 4)
        h, ell = min(h, ell), max(h, ell)                              # a thin strip, eps <= 1
        p, sig_wtot = Params.from_dimensional(h, ell, a1, a2, sa, sb)
        sig_const = sig_wtot / 2                                       # eq. (const) as printed
        mu, mup, q = rng.uniform(0.5, 3.0), rng.uniform(-1, 1), rng.uniform(-1, 1)
        Sp, Sm = _fibres(mu, mup, q, p.eps)
        dimensional = (sa * Sp + sb * Sm) / (ell * (a1 + a2))          # w_s / (ell (alpha1 + alpha2))
        right = p.gamma * ((Sp + Sm) / 2 + sig_const * (Sp - Sm))
        printed = p.gamma * ((Sp + Sm) / 2 + sig_const / 2 * (Sp - Sm))
        assert dimensional == pytest.approx(right, rel=1e-12)
        if abs(sig_const * (Sp - Sm)) > 1e-3 * dimensional:
            assert abs(printed - dimensional) > 1e-4 * dimensional
        # the library's exact surface (eq. before (wtot)) reproduces it at sigma_wtot = 2 sigma_const
        ed = EnergyDensity(p, surface="exact")
        surf = ed(mu, mup, q, 2 * sig_const) - ed(mu, mup, q, 0.0) + p.gamma * (Sp + Sm) / 2
        assert float(surf) == pytest.approx(dimensional, rel=1e-10)
        assert abs(2 * sig_const) <= 1.0 + 1e-15
        assert sig_wtot == pytest.approx((sa - sb) / (sa + sb), rel=1e-14)


TABLE1_GRAY = {(0.0, 0.3): 0.8973, (0.0, 0.5): 0.6743, (0.2, 0.3): 0.8478, (0.2, 0.5): 0.6385,
               (0.4, 0.3): 0.8299, (0.4, 0.5): 0.618, (0.6, 0.3): 0.8365, (0.6, 0.5): 0.6102,
               (0.8, 0.3): 0.8590, (0.8, 0.5): 0.6121, (1.0, 0.3): 0.8905, (1.0, 0.5): 0.6208}


def test_table1_gray_cells_are_admissible_with_the_consistent_bound():
    """sigma of eq. (wtot) is 2 sigma_const, so |sigma_wtot| <= 1: every gray cell (0.5 < sigma_c < 1) is admissible."""
    for (a, g), printed in TABLE1_GRAY.items():
        sc = float(sigma_c_closed(0.1, a, g))
        assert sc == pytest.approx(printed, abs=1e-4)
        assert 0.5 < sc < 1.0


def test_kras_numbers():
    """Section 5: 7.14 * 1.3^3 / 5.92 = 2.65 (printed 2.62); sigma^h = 0.248 in eq. (const) units."""
    k = kras_softening()
    assert 7.14 * 1.3**3 / 5.92 == pytest.approx(2.6498, abs=1e-4)
    assert k.ratio_paper_formula == pytest.approx(2.6498, abs=1e-4)
    assert abs(k.ratio_paper_formula - 2.62) > 0.02
    assert k.sigma_h_const_eq == pytest.approx(0.2479, abs=1e-4)
    assert k.sigma_h == pytest.approx((5.34 - 1.80) / (5.34 + 1.80), rel=1e-14)   # units of sigma_c
    # printed intensities 5.3, 1.8, 2.9 vs eq. (pmlc2) 5.34, 1.80, 2.96: same sigma^h to 2 digits
    assert 0.5 * (5.3 - 1.8) / (5.3 + 1.8) == pytest.approx(0.25, abs=5e-3)
    assert MESSAL_PMLC2["a_h"] + MESSAL_PMLC2["b_h"] == pytest.approx(7.14)
    # in the units of eq. (wtot) / Table 1 the healthy imbalance is 2 sigma_const = 0.496 > sigma_c(canonical)
    assert k.sigma_h > critical_mode(CANONICAL).sigma_c
