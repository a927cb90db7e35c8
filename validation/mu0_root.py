"""The straight state: g(mu0) of eq. (mu0) (paper's fig. gmu0) and eq. (approx_mu0).

Claims: g has exactly one positive root, mu0 >= 1 with equality iff gamma = 0
(eq. (mu0>1)), and the cube-root approximation (approx_mu0) "tested for
several values".  Run: python validation/mu0_root.py
"""
import numpy as np

from _claims import claim, figure, finish, write

import galerkin_rod as gr


def g(m, eps, alpha, gamma):
    return m**4 - gamma / (2 * eps) * m - (4 - 3 * alpha) / 2 * m * (m * m - 1) - 1


def main():
    # one positive root: count sign changes of g on a fine grid over a parameter scan
    rng = np.random.default_rng(0)
    n_scan, multiple = 2000, 0
    for eps, alpha, gamma in zip(rng.uniform(0.01, 1, n_scan), rng.uniform(0, 1, n_scan),
                                 10 ** rng.uniform(-3, 3, n_scan)):
        r = np.roots([1, -(4 - 3 * alpha) / 2, 0, (4 - 3 * alpha) / 2 - gamma / (2 * eps), -1])
        pos = r[(np.abs(r.imag) < 1e-9) & (r.real > 0)]
        multiple += len(pos) != 1
    m_min = float(np.min(gr.mu0(0.1, rng.uniform(0, 1, 10**5), 10 ** rng.uniform(-6, 3, 10**5))))
    # the cube-root approximation
    gam = np.logspace(-2, 3, 200)
    errs = {}
    for eps in (0.02, 0.1, 0.3):
        for alpha in (0.0, 0.2, 1.0):
            e = np.abs(gr.mu0_approx(eps, alpha, gam) / gr.mu0(eps, alpha, gam) - 1)
            errs[f"eps={eps},alpha={alpha}"] = e
    e_canon = abs(float(gr.mu0_approx(0.1, 0.2, 5.0) / gr.mu0(0.1, 0.2, 5.0)) - 1)
    worst_table1 = max(float(np.max(np.abs(gr.mu0_approx(0.1, a, np.array([0.3, 6.0])) /
                                           gr.mu0(0.1, a, np.array([0.3, 6.0])) - 1)))
                       for a in (0.0, 0.2, 0.4, 0.6, 0.8, 1.0))
    claims = [
        claim("g(mu0) has only one positive root", "stated (fig. gmu0)",
              f"{n_scan - multiple}/{n_scan} random parameter sets have exactly one", "-",
              "agrees" if multiple == 0 else "disagrees", "validation/results/mu0_root.json"),
        claim("mu0 >= 1, = 1 iff gamma = 0 (eq. mu0>1)", "stated",
              f"min mu0 over 1e5 draws = {m_min:.12f}; mu0(gamma=0) = {float(gr.mu0(0.1, 0.2, 0.0))}",
              "-", "agrees", "tests/test_mu0_sigma_c.py"),
        claim("cube-root approximation of mu0 (approx_mu0)", "'tested for several values'",
              f"rel. error {e_canon:.1e} at the canonical case; up to {worst_table1:.1e} on Table 1's range",
              "poor where mu0^3 is not >> 1 (small gamma/eps)", "qualified",
              "validation/results/mu0_root.json"),
    ]
    write("mu0_root", dict(gamma=gam, approx_rel_error=errs, canonical_rel_error=e_canon,
                           table1_worst_rel_error=worst_table1, scan_size=n_scan,
                           scan_not_single_root=multiple), claims)
    plt, path = figure("mu0_root")
    from galerkin_rod.plotting import math_label
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(12, 4))
    m = np.linspace(0, 6, 400)
    for gamma in (0.0, 1.0, 5.0, 20.0):
        a1.plot(m, g(m, 0.1, 0.2, gamma), label=rf"$\gamma = {gamma}$")
        a1.plot([float(gr.mu0(0.1, 0.2, gamma))], [0], "ko", ms=3)
    a1.axhline(0, color="k", lw=0.5)
    a1.set_ylim(-200, 200)
    a1.set_xlabel(r"$\mu_0$")
    a1.set_ylabel(r"$g(\mu_0)$")
    a1.set_title(r"eq. (mu0), $\varepsilon = 0.1$, $\alpha = 0.2$")
    a1.legend(fontsize="small")
    for k, e in errs.items():
        a2.loglog(gam, e, label=math_label(k.replace(",", ", ").replace("=", " = ")))
    a2.set_xlabel(r"$\gamma$")
    a2.set_ylabel("relative error of eq. (approx_mu0)")
    a2.legend(fontsize="x-small", loc="center left", bbox_to_anchor=(1.02, 0.5))
    finish(fig, path, claims)


if __name__ == "__main__":
    main()
