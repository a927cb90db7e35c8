"""Symbolic re-derivation of the Lyapunov-Schmidt chain (section 4, appendix B).

Run from the repository root::

    python validation/derive_pitchfork.py

It needs ``sympy`` (a derivation tool only: neither the library nor the tests
import it).  What it does, independently of the paper's intermediate steps:

1. Differentiates eq. (wtot) symbolically and compares every non-zero third and
   fourth partial derivative at ``(mu0, 0, 0)`` with the printed
   Gamma1..4 (eq. (d3w)) and Lambda1..3 (eq. (d4w)); it also checks that the
   derivatives the paper calls zero are zero.
2. Solves problem (vaa) from scratch: it forms the weak form
   ``d^3E[u_c, u_c, v] + d^2E[u~, v]`` with the generic derivative pattern,
   takes its Euler-Lagrange (strong) form, inserts the ansatz
   ``xi = U1 cos 2 pi x + U2 cos 4 pi x + U3``,
   ``theta = P1 sin 2 pi x + P2 sin 4 pi x`` and solves the coefficient
   equations with the Dirichlet condition ``U1 + U2 + U3 = 0`` and the
   criticality relations ``sigma_c^2 C13^2 = C33 (C11 + 4 pi^2 C22)``,
   ``kappa = -sigma_c C13 / (2 pi C33)`` (eqs. (sigmac), (K)).  The ansatz
   is orthogonal to ``u_c`` term by term, so the solution is the paper's
   ``u~_etaeta``.
3. Computes ``d^3E[u_c, u_c, u~]``, ``d^4E[u_c^4]``, ``f_etabeta`` and
   ``beta''(0) = -(d4 + 3 d3) / (3 f_etabeta)`` (eqs. (bpp), (faaa)) by
   direct integration.
4. Transcribes every printed intermediate formula (Xi, (systaa), k, Phi1..5,
   (sys), the orthogonality condition, Psi1, Psi2, Upsilon1..3, the
   d3E[u_c,u_c,u~] display, (betas)) and the corrected chain used by
   :func:`galerkin_rod.pitchfork.pitchfork`, and reports for each whether it
   equals the truth identically (under the criticality relations).
5. Checks the side items of ``docs/errata.md``: the thickness integral of the
   bulk energy, the two explicit sigma_c expressions after eq. (sigmac).

Exit status 0 iff every printed item classified "right" in ``docs/errata.md``
is identically right, every "wrong" one is not, and every corrected formula
is identically right.
"""
from __future__ import annotations

import itertools
import sys

try:
    import sympy as sp
except ImportError:  # pragma: no cover - tool script
    sys.exit("validation/derive_pitchfork.py needs sympy (pip install sympy); "
             "it is a derivation tool, not a runtime dependency of galerkin_rod.")

pi = sp.pi
x = sp.symbols("x", real=True)
eps, alpha, gamma, mu0 = sp.symbols("varepsilon alpha gamma mu0", positive=True)
sig = sp.symbols("sigma", real=True)
C11, C13, C22, C33, s, kap = sp.symbols("C11 C13 C22 C33 sigma_c kappa", real=True)
G1, G2, G3, G4 = sp.symbols("Gamma1:5", real=True)
L1, L2, L3 = sp.symbols("Lambda1:4", real=True)
X1, X2, X3 = sp.symbols("Xi1:4", real=True)
U1, U2, U3, P1, P2 = sp.symbols("U1 U2 U3 P1 P2")

RESULTS = []   # (name, verdict, expected)


def record(name, diff, expected):
    """Record whether ``diff`` vanishes identically; ``expected`` in {"right", "wrong"}."""
    zero = sp.simplify(diff) == 0
    verdict = "right" if zero else "wrong"
    RESULTS.append((name, verdict, expected))
    flag = "" if verdict == expected else "   <-- UNEXPECTED"
    print(f"  {name:42s} {verdict}{flag}")
    return zero


# ---------------------------------------------------------------------------
# 1. derivatives of eq. (wtot)
# ---------------------------------------------------------------------------
mu, p, q = sp.symbols("mu p q", real=True)
A = 4 - 3 * alpha
w = (eps * (1 / mu**2 + mu**2 - A * (1 / mu + mu)) + eps**3 / 12 * (mu**2 * q**2 + alpha * p**2 / 2)
     + gamma * (1 / mu + sig * eps * mu * q / 2 + eps**2 * mu * p**2 / 8
                - sig * eps**3 * mu**3 * q * p**2 / 16))
Z = (mu, p, q)
at0 = {mu: mu0, p: 0, q: 0}


def dw(*slots):
    e = w
    for i in slots:
        e = sp.diff(e, Z[i])
    return sp.simplify(e.subs(at0))


print("1. partial derivatives of eq. (wtot) at (mu0, 0, 0)")
printed_G = {
    (0, 0, 0): -6 / mu0**5 * (eps * (4 - A * mu0) + gamma * mu0),
    (0, 1, 1): eps**2 * gamma / 4,
    (1, 1, 2): -sig * gamma * eps**3 * mu0**3 / 8,
    (0, 2, 2): eps**3 * mu0 / 3,
}
printed_L = {
    (0, 0, 0, 0): 24 / mu0**6 * (eps * (5 - A * mu0) + gamma * mu0),
    (0, 0, 2, 2): eps**3 / 3,
    (0, 1, 1, 2): -3 * gamma * eps**3 * mu0**2 / 8 * sig,
}
names = {(0, 0, 0): "Gamma1", (0, 1, 1): "Gamma2", (1, 1, 2): "Gamma3", (0, 2, 2): "Gamma4",
         (0, 0, 0, 0): "Lambda1", (0, 0, 2, 2): "Lambda2", (0, 1, 1, 2): "Lambda3"}
for order, printed in ((3, printed_G), (4, printed_L)):
    for idx in itertools.combinations_with_replacement(range(3), order):
        val = dw(*idx)
        if idx in printed:
            record(f"{names[idx]} (eq. (d3w)/(d4w))", val - printed[idx], "right")
        else:
            record(f"d_{''.join(str(i + 1) for i in idx)} w = 0", val, "right")
# second derivatives (eq. (CC)) and the sigma-part (eq. (fab))
hess_printed = {(0, 0): 2 * (eps + (3 * eps + (gamma - A * eps) * mu0) / mu0**4), (0, 2): sig * eps * gamma / 2,
                (1, 1): eps**2 / 12 * (alpha * eps + 3 * gamma * mu0), (2, 2): eps**3 * mu0**2 / 6}
for idx in itertools.combinations_with_replacement(range(3), 2):
    record(f"d_{idx[0] + 1}{idx[1] + 1} w vs eq. (CC)", dw(*idx) - hess_printed.get(idx, 0), "right")

# ---------------------------------------------------------------------------
# 2. problem (vaa) from scratch
# ---------------------------------------------------------------------------
print("2. problem (vaa) solved on the ansatz")


def full(d):
    out = {}
    for key, v in d.items():
        for perm in set(itertools.permutations(key)):
            out[perm] = v
    return out


H = full({(0, 0): C11, (0, 2): s * C13, (1, 1): C22, (2, 2): C33})
T3 = full({(0, 0, 0): G1, (0, 1, 1): G2, (1, 1, 2): G3, (0, 2, 2): G4})
T4 = full({(0, 0, 0, 0): L1, (0, 0, 2, 2): L2, (0, 1, 1, 2): L3})
Hsig = full({(0, 2): C13})          # d^2 w_sigma at the straight state, C13 = gamma eps / 2

xc, tc = sp.sin(2 * pi * x), kap * (1 - sp.cos(2 * pi * x))
xi = U1 * sp.cos(2 * pi * x) + U2 * sp.cos(4 * pi * x) + U3
th = P1 * sp.sin(2 * pi * x) + P2 * sp.sin(4 * pi * x)
xv, tv = sp.Function("xv")(x), sp.Function("tv")(x)


def jet(a, b):
    return [a, sp.diff(a, x), sp.diff(b, x)]


zc, zu, zv = jet(xc, tc), jet(xi, th), jet(xv, tv)


def form(T, *zs):
    return sum(v * sp.Mul(*[z[i] for z, i in zip(zs, key)]) for key, v in T.items())


def integral(e):
    return sp.simplify(sp.integrate(sp.expand(e), (x, 0, 1)))


weak = form(H, zu, zv) + form(T3, zc, zc, zv)
R1 = sp.diff(weak, xv) - sp.diff(sp.diff(weak, sp.diff(xv, x)), x)
R2 = sp.diff(weak, tv) - sp.diff(sp.diff(weak, sp.diff(tv, x)), x)
zsym = sp.symbols("z")


def fourier(e):
    """Coefficients of a trigonometric polynomial in x (as a polynomial in z = e^(2 pi i x))."""
    e = sp.expand(sp.expand_trig(sp.expand(e)).rewrite(sp.exp))
    e = e.replace(lambda a: a.func == sp.exp,
                  lambda a: zsym ** sp.nsimplify(sp.simplify(a.args[0] / (2 * pi * sp.I * x))))
    return sp.Poly(sp.expand(e * zsym**12), zsym).coeffs()


kappa_c = -s * C13 / (2 * pi * C33)                       # eq. (K)
crit = {C11: s**2 * C13**2 / C33 - 4 * pi**2 * C22}       # eq. (sigmac) squared


def on_crit(e):
    return sp.simplify(sp.sympify(e).subs(kap, kappa_c).subs(crit))


eqs = [on_crit(e) for e in fourier(R1) + fourier(R2)] + [U1 + U2 + U3]
sol = sp.solve(eqs, [U1, U2, U3, P1, P2], dict=True)
assert len(sol) == 1, sol
sol = sol[0]
TRUE = {"Upsilon1": sol[U1], "Upsilon2": sol[U2], "Upsilon3": sol[U3], "Psi1": sol[P1], "Psi2": sol[P2]}
for key, val in TRUE.items():
    print(f"  {key} = {sp.factor(val)}")
orth = integral(xi * xc + th * tc)
record("ansatz orthogonal to u_c", orth, "right")

# ---------------------------------------------------------------------------
# 3. d3, d4, f_etabeta, beta''(0)
# ---------------------------------------------------------------------------
print("3. d3, d4, f_etabeta, beta''(0)")
d3_true = on_crit(integral(form(T3, zc, zc, zu)).subs(sol))
d3_ccc = integral(form(T3, zc, zc, zc))
d4_true = integral(form(T4, zc, zc, zc, zc))
fab_true = integral(form(Hsig, zc, zc))
record("d3E[u_c,u_c,u_c] = 0 (eq. (b1))", d3_ccc, "right")
record("d4E = 3/8 L1 + 9 pi^2 k^2 L2 + 12 pi^3 k L3", d4_true - (L1 * 3 / 8 + 9 * pi**2 * kap**2 * L2
                                                                 + 12 * pi**3 * kap * L3), "right")
record("f_etabeta = 2 pi kappa C13 = pi gamma eps kappa", fab_true - 2 * pi * kap * C13, "right")
beta2_true = -(d4_true + 3 * d3_true) / (3 * fab_true)

# ---------------------------------------------------------------------------
# 4. the printed chain, item by item
# ---------------------------------------------------------------------------
print("4. printed intermediate formulas against the truth")
Xi_true = {}
# strong-form right-hand sides of (d2d3): d3E[u_c,u_c,v] = int (Xi1 + Xi2 sin^2) xi + Xi3 sin(4 pi x) theta
lin = form(T3, zc, zc, zv)
f_xi = sp.expand(sp.diff(lin, xv) - sp.diff(sp.diff(lin, sp.diff(xv, x)), x))
f_th = sp.expand(sp.diff(lin, tv) - sp.diff(sp.diff(lin, sp.diff(tv, x)), x))
Xi1p = -4 * pi**2 * (G2 + 4 * kap * pi * G3)
Xi2p = G1 + 12 * pi**2 * G2 + 32 * kap * pi**3 * G3 + 4 * kap**2 * pi**2 * G4
Xi3p = 8 * pi**2 * (pi * G3 - kap * G4)
record("Xi1, Xi2 (appendix B)", sp.expand_trig(f_xi - (Xi1p + Xi2p * sp.sin(2 * pi * x)**2)).rewrite(sp.exp),
       "right")
record("Xi3 (appendix B)", sp.expand_trig(f_th - Xi3p * sp.sin(4 * pi * x)).rewrite(sp.exp), "right")
XI = {X1: Xi1p, X2: Xi2p, X3: Xi3p}


def in_gamma(e):
    """Printed expression in Xi -> in Gamma, on the critical manifold."""
    return on_crit(sp.sympify(e).subs(XI))


theta_true = sol[P1] * sp.sin(2 * pi * x) + sol[P2] * sp.sin(4 * pi * x)
xi_true = sol[U1] * sp.cos(2 * pi * x) + sol[U2] * sp.cos(4 * pi * x) + sol[U3]
S4 = sp.sin(4 * pi * x)
# (d2d3) as printed
record("(d2d3)_1", in_gamma(C11 * xi_true + s * C13 * sp.diff(theta_true, x) - C22 * sp.diff(xi_true, x, 2)
                            + X1 + X2 * sp.sin(2 * pi * x)**2), "right")
record("(d2d3)_2", in_gamma(s * C13 * sp.diff(xi_true, x) + C33 * sp.diff(theta_true, x, 2) - X3 * S4), "right")
# (xaa)
xaa = -(s * C13 * sp.diff(theta_true, x) + C22 * C33 / (s * C13) * sp.diff(theta_true, x, 3) + X1
        + X2 * sp.sin(2 * pi * x)**2 - 4 * C22 * pi / (C13 * s) * X3 * sp.cos(4 * pi * x)) / C11
record("(xaa)", in_gamma(xaa - xi_true), "right")
# (systaa)_1: printed right-hand side with a + sign
rhs_coef = (C11 * X3 + 2 * pi * (8 * pi * C22 * X3 + s * C13 * X2)) / (C22 * C33)
lhs = sp.diff(theta_true, x, 4) + 4 * pi**2 * sp.diff(theta_true, x, 2)
record("(systaa)_1 as printed (+ rhs)", in_gamma(lhs - rhs_coef * S4), "wrong")
record("(systaa)_1 corrected (- rhs)", in_gamma(lhs + rhs_coef * S4), "right")
# k
k_printed = -(C11 * X3 + 2 * pi * (8 * pi * C22 * X3 + s * C13 * X2)) / (192 * pi**4 * C22 * C33)
record("k (particular solution)", in_gamma(k_printed - sol[P2]), "right")
# Phi1..Phi5 from (xaa) applied to the general solution (thaa)
b1, b2, b3, b4, kk = sp.symbols("b1:5 k")
theta_gen = b1 * sp.cos(2 * pi * x) + b2 * sp.sin(2 * pi * x) + b3 * x + b4 + kk * S4
xi_gen = -(s * C13 * sp.diff(theta_gen, x) + C22 * C33 / (s * C13) * sp.diff(theta_gen, x, 3) + X1
           + X2 * sp.sin(2 * pi * x)**2 - 4 * C22 * pi / (C13 * s) * X3 * sp.cos(4 * pi * x)) / C11
xi_gen = sp.expand(sp.expand_trig(xi_gen))
c2, c4, s2 = sp.cos(2 * pi * x), sp.cos(4 * pi * x), sp.sin(2 * pi * x)
# project on 1, cos 2pi x, cos 4pi x, sin 2pi x (exact: xi_gen is in their span)
proj = {name: sp.simplify(integral(xi_gen * f) / integral(f * f))
        for name, f in (("cos2", c2), ("cos4", c4), ("sin2", s2), ("one", sp.Integer(1)))}
Phi_printed = {
    1: -(2 * pi * s * C13 - 8 * pi**3 * C22 * C33 / (C13 * s)) / C11,
    2: -1 / (48 * pi**3 * s * C11 * C13 * C22 * C33) * (
        2 * pi * (8 * pi * C22 * X3 + C13 * X2 * s) * (4 * pi**2 * C22 * C33 - C13**2 * s**2)
        + C11 * X3 * (16 * pi**2 * C22 * C33 - C13**2 * s**2)),
    3: -2 / (C11 * C33 * s) * (4 * pi**3 * C22 * C33 - pi * C13**2 * s**2),
    4: -C13 / C11 * s,
    5: -(2 * X1 + X2) / (2 * C11),
}
Phi_true = {1: sp.diff(proj["cos2"], b2), 2: proj["cos4"].subs(kk, k_printed),
            3: sp.diff(proj["sin2"], b1), 4: sp.diff(proj["one"], b3),
            5: proj["one"].subs(b3, 0)}
record("xi from (xaa) has no other terms", sp.simplify(
    xi_gen - (proj["cos2"] * c2 + proj["cos4"] * c4 + proj["sin2"] * s2 + proj["one"])), "right")
for i in range(1, 6):
    record(f"Phi{i}", in_gamma(Phi_printed[i] - Phi_true[i]), "wrong" if i == 3 else "right")
record("Phi3 corrected = -Phi1", in_gamma(-Phi_printed[1] - Phi_true[3]), "right")
record("Phi3 as printed = 2 pi / sigma_c", in_gamma(Phi_printed[3] - 2 * pi / s), "right")
record("Phi1 = 1/kappa", in_gamma(Phi_printed[1] - 1 / kap), "right")
# (sys): the boundary conditions, b3 = 0, b4 = -b1, b2 Phi1 = -Phi2 - Phi5
xi_sys = b2 * Phi_true[1] * c2 + Phi_true[2] * c4 + b1 * Phi_true[3] * s2 + b3 * Phi_true[4] + Phi_true[5]
bc = [theta_gen.subs(x, 0), theta_gen.subs(x, 1), xi_sys.subs(x, 0), xi_sys.subs(x, 1)]
sys_printed = [b1 + b4, b1 + b3 + b4, b2 * Phi_true[1] + b3 * Phi_true[4] + Phi_true[2] + Phi_true[5]]
record("(sys): BCs at x=0,1 coalesce", sp.simplify(bc[2] - bc[3]), "right")
record("(sys)", sum(sp.simplify(bc[i] - sys_printed[i]) ** 2 for i in range(3)), "right")
orth_printed = (kap * (-b1 + b3 + 2 * b4) + b1 * Phi_true[3]) / 2
orth_true = integral(xi_sys * xc + theta_gen.subs(kk, k_printed) * tc)
record("orthogonality condition", orth_true - orth_printed, "right")
# Psi, Upsilon as printed
Psi1_printed = (1 / (96 * pi**4)) * ((C11 + 16 * pi**2 * C22) / (C22 * C33) * X3
                                     + 2 * pi * C13 * s / (C22 * C33) * X2
                                     + 12 * pi**2 * (C11 * X3 + 2 * C13 * pi * s * (2 * X1 + X2))
                                     / (4 * pi**2 * C22 * C33 - C13**2 * s**2))
Psi2_printed = k_printed
den = 48 * pi**3 * s * C11 * C13 * C22 * C33
Ups1_printed = (16 * C22 * C33 * pi**2 * (C11 + 4 * C22 * pi**2) * X3
                + 16 * pi**3 * s * C13 * C22 * C33 * (2 * X3 + 2 * X2)
                - C13**2 * s**2 * (C11 + 16 * pi**2 * C22) * X3 - 2 * pi * s**3 * C13**2 * X2) / den
# reading: "C_1" = C11, the stray comma joins the two terms by their printed signs
Ups2_printed = (C11 * X3 * (C13**2 * s**2 - 16 * pi**2 * C22 * C33)
                - 2 * pi * (8 * pi * C22 * X3 + s * C13 * X2) * (4 * pi**2 * C22 * C33 - C13**2 * s**2)) / den
Ups3_printed = (2 * X1 + X2) / (2 * C11)
PRINTED = {"Psi1": Psi1_printed, "Psi2": Psi2_printed, "Upsilon1": Ups1_printed,
           "Upsilon2": Ups2_printed, "Upsilon3": Ups3_printed}
EXPECT = {"Psi1": "right", "Psi2": "right", "Upsilon1": "wrong", "Upsilon2": "right", "Upsilon3": "wrong"}
for key in PRINTED:
    record(f"{key} (eq. (Upsi))", in_gamma(PRINTED[key] - TRUE[key]), EXPECT[key])
record("Upsilon3 corrected = Phi5 = -(2Xi1+Xi2)/(2C11)", in_gamma(-Ups3_printed - TRUE["Upsilon3"]), "right")
Ups1_fixed = (16 * C22 * C33 * pi**2 * (C11 + 4 * C22 * pi**2) * X3
              + 16 * pi**3 * s * C13 * C22 * C33 * (3 * X1 + 2 * X2)
              - C13**2 * s**2 * (C11 + 16 * pi**2 * C22) * X3 - 2 * pi * s**3 * C13**3 * X2) / den
record("Upsilon1 with (3Xi1+2Xi2) and sigma_c^3 C13^3", in_gamma(Ups1_fixed - TRUE["Upsilon1"]), "right")
record("Upsilon2 = Phi2", in_gamma(Phi_printed[2] - TRUE["Upsilon2"]), "right")
record("Upsilon1 corrected = -(Phi2+Phi5)", in_gamma(-(Phi_printed[2] + Phi_printed[5]) - TRUE["Upsilon1"]),
       "right")
record("Psi1 corrected = Upsilon1/Phi1", in_gamma(-(Phi_printed[2] + Phi_printed[5]) / Phi_printed[1]
                                                  - TRUE["Psi1"]), "right")
record("Psi1 corrected = kappa Upsilon1", in_gamma(kap * TRUE["Upsilon1"] - TRUE["Psi1"]), "right")
Yv = sp.symbols("Y1:4")
Pv = sp.symbols("Q1:3")
sub_true = {Yv[0]: TRUE["Upsilon1"], Yv[1]: TRUE["Upsilon2"], Yv[2]: TRUE["Upsilon3"],
            Pv[0]: TRUE["Psi1"], Pv[1]: TRUE["Psi2"]}
d3_printed = -G1 * (Yv[0] - 2 * Yv[2]) / 4 + pi * (G3 * Pv[1] + pi * G2 * (Yv[1] + 2 * Yv[2]))
d3_corr = (-G1 * (Yv[1] - 2 * Yv[2]) / 4 + pi**2 * G2 * (2 * Yv[2] - 3 * Yv[1])
           + pi**2 * kap**2 * G4 * (2 * Yv[2] - Yv[1]) - 8 * pi**3 * kap * G3 * Yv[1]
           + 4 * pi**2 * (pi * G3 - kap * G4) * Pv[1])
d3_xi = X1 * Yv[2] + X2 * (Yv[2] / 2 - Yv[1] / 4) + X3 * Pv[1] / 2
record("d3E[u_c,u_c,u~] display (sec. 4 / app. B)", on_crit(d3_printed.subs(sub_true)) - d3_true, "wrong")
record("d3E[u_c,u_c,u~] corrected (Gamma form)", on_crit(d3_corr.subs(sub_true)) - d3_true, "right")
record("d3E[u_c,u_c,u~] corrected (Xi form)", in_gamma(d3_xi.subs(sub_true)) - d3_true, "right")
betas_printed = -1 / (8 * pi * gamma * eps * kap) * (
    L1 - 2 * G1 * (Yv[1] - 2 * Yv[2]) + 8 * pi**2 * (
        -3 * G2 * Yv[1] + 4 * pi * kap * (L3 - 2 * G3 * Yv[1]) + 2 * G2 * Yv[2]
        + kap**2 * (3 * L2 - G4 * Yv[1] + 2 * G4 * Yv[2]) + 4 * pi * G3 * Pv[1] - 4 * G4 * Pv[1]))
betas_corr = betas_printed.subs(G4 * Pv[1], kap * G4 * Pv[1])
fab_sub = {gamma: 2 * C13 / eps}        # C13 = gamma eps / 2, eq. (CC)
record("(betas) as printed", on_crit((betas_printed.subs(sub_true) - beta2_true).subs(fab_sub)), "wrong")
record("(betas) with -4 kappa Gamma4 Psi2", on_crit((betas_corr.subs(sub_true) - beta2_true).subs(fab_sub)),
       "right")

# ---------------------------------------------------------------------------
# 5. side items
# ---------------------------------------------------------------------------
print("5. bulk energy over the thickness, sigma_c explicit forms")
x2, h, lam, mup, thp, a1, a2 = sp.symbols("x2 h lambda mu_p theta_p alpha1 alpha2", real=True)
Dm = sp.Matrix([[lam - x2 * mu * thp - 1, 0], [x2 * mup, mu - 1]])
symD = (Dm + Dm.T) / 2
Wb = a1 * sum(symD[i, j]**2 for i in range(2) for j in range(2)) + a2 * (Dm.trace())**2
wb = sp.expand(sp.integrate(Wb, (x2, -h / 2, h / 2)))
wb_printed = (h * (a1 * (lam**2 + mu**2) + a2 * (lam + mu)**2 - (a1 + 4 * a2) * (lam + mu))
              + h**3 / 12 * (a1 * (mu**2 * thp**2 + mup**2 / 2) + a2 * mu**2 * thp**2))
wb_corr = wb_printed + h * (a1 + 4 * a2) * (lam + mu) - h * (2 * a1 + 4 * a2) * (lam + mu)
const = wb.subs({lam: 0, mu: 0, mup: 0, thp: 0})
record("w_b thickness integral, printed -(a1+4a2)", sp.expand(wb - const - wb_printed), "wrong")
record("w_b thickness integral, -(2a1+4a2)", sp.expand(wb - const - wb_corr), "right")

sc_true = sp.sqrt(2 * eps / 3) * mu0 / gamma * sp.sqrt(hess_printed[(0, 0)] + 4 * pi**2 * hess_printed[(1, 1)])
sc_form1 = (sp.sqrt(2) * gamma / (sp.sqrt(3 * eps) * mu0)
            * sp.sqrt(2 * eps * (1 + 3 / mu0**4 + (gamma - A * eps) / mu0**3)
                      + 4 * pi**2 * (alpha * eps**3 / 12 + gamma * eps**2 * mu0 / 4)))
record("sigma_c check: sqrt(2eps/3) mu0/gamma sqrt(C11+4pi^2C22)",
       sc_true**2 - (4 * pi**2 * hess_printed[(1, 1)] + hess_printed[(0, 0)]) * hess_printed[(2, 2)]
       / (hess_printed[(0, 2)] / sig)**2, "right")
record("sigma_c explicit form 1 (gamma, mu0)", sc_true - sc_form1, "wrong")
gamma_of_mu0 = 2 * eps * (mu0**4 - 1 - A / 2 * mu0 * (mu0**2 - 1)) / mu0     # eq. (mu0) solved for gamma
inner2 = (2 * eps / mu0**4 * (1 - (A - 3 * mu0) * mu0**3)
          + pi**2 * eps**3 / 3 * (6 * (mu0 - 1)**3 * (mu0 + 1) + alpha * (1 - 9 * (mu0 - mu0**3))))
sc_form2 = sp.sqrt(2) * mu0**2 / (sp.sqrt(3 * eps) * (2 - A * (mu0 - mu0**3) - mu0**4)) * sp.sqrt(inner2)
sc_form2_corr = sp.sqrt(2) * mu0**2 / (sp.sqrt(3 * eps) * (2 * mu0**4 - A * (mu0**3 - mu0) - 2)) * sp.sqrt(inner2)
sc_true_mu0 = sc_true.subs(gamma, gamma_of_mu0)
record("sigma_c form 2: radicand = C11 + 4 pi^2 C22",
       (hess_printed[(0, 0)] + 4 * pi**2 * hess_printed[(1, 1)]).subs(gamma, gamma_of_mu0) - inner2, "right")
num = {eps: sp.Rational(1, 10), alpha: sp.Rational(1, 5), mu0: sp.Rational(356, 100)}
record("sigma_c explicit form 2 (mu0 only)", sp.N((sc_form2**2 - sc_true_mu0**2).subs(num)), "wrong")
record("sigma_c form 2 with 2 mu0^4", sp.simplify(sc_form2_corr**2 - sc_true_mu0**2), "right")

# ---------------------------------------------------------------------------
print()
bad = [r for r in RESULTS if r[1] != r[2]]
print(f"{len(RESULTS)} items checked, {sum(r[1] == 'wrong' for r in RESULTS)} printed items wrong, "
      f"{len(bad)} unexpected")
print("Compact corrected forms (on the critical manifold):")
print("  Psi1 =", sp.factor(TRUE["Psi1"]))
print("  beta2 =", sp.factor(on_crit(beta2_true.subs(fab_sub))))
if __name__ == "__main__":
    sys.exit(1 if bad else 0)
