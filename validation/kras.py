"""Section 5: the Kras softening estimate.

Claims: sigma^h = 0.25, sigma^t = 0 from eq. (pmlc2); the softening ratio
(alpha1 + alpha2)^h / (alpha1 + alpha2)^t = 2.62; and the approximation
chi^3 = gamma^t / gamma^h from eq. (approx_mu0).  Ours: the same formula
evaluated, and the exact version from the quartic (mu0) over a range of
healthy tissues.  Run: python validation/kras.py
"""
import numpy as np

from _claims import claim, figure, finish, write

import galerkin_rod as gr


def main():
    k = gr.kras_softening(healthy=gr.CANONICAL)
    gam = np.logspace(-1, 2.5, 60)
    exact = {}
    for eps in (0.02, 0.1, 0.3):
        exact[f"eps={eps}"] = [gr.kras_softening(healthy=gr.Params(eps, 0.2, g)).ratio_exact for g in gam]
    claims = [
        claim("imbalances from pMLC2, eq. (pmlc2)", "sigma^h = 0.25, sigma^t = 0",
              f"sigma^h = {k.sigma_h_const_eq:.4f}, sigma^t = {k.sigma_t_const_eq:.4f} (eq. (const) "
              f"units; {k.sigma_h:.4f} and {k.sigma_t:.4f} in the units of sigma_c)",
              f"{abs(k.sigma_h_const_eq - 0.25):.1e}", "agrees (to the printed 2 digits)",
              "validation/results/kras.json"),
        claim("softening ratio chi^3 (7.14 / 5.92)", "2.62", f"{k.ratio_paper_formula:.4f}",
              f"{k.ratio_paper_formula - 2.62:+.3f}", "disagrees: arithmetic slip (2.65)",
              "docs/errata.md"),
        claim("softening ratio from the exact quartic (canonical healthy tissue)",
              "2.62 (via chi^3 ~ gamma^t/gamma^h)", f"{k.ratio_exact:.4f}",
              f"gamma^t/gamma^h = {k.gamma_ratio_exact:.3f} vs chi^3 = {k.chi**3:.3f}",
              "qualified: the cube-root step underestimates the softening", "validation/results/kras.json"),
        claim("transformed cells are softer", "ratio > 1", f"exact ratio > 1 for all scanned tissues: "
              f"{bool(np.all(np.array(list(exact.values())) > 1))}", "-", "agrees",
              "validation/results/kras.json"),
    ]
    write("kras", dict(sigma_h=k.sigma_h, sigma_t=k.sigma_t, sigma_h_const_eq=k.sigma_h_const_eq,
                       sigma_t_const_eq=k.sigma_t_const_eq, ratio_formula=k.ratio_paper_formula,
                       ratio_exact_canonical=k.ratio_exact, gamma=gam, ratio_exact=exact), claims)
    plt, path = figure("kras")
    from galerkin_rod.plotting import math_label
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    for ax in axes:
        for key, r in exact.items():
            ax.semilogx(gam, r, label=f"exact, {math_label(key.replace('=', ' = '))}, $\\alpha = 0.2$")
        ax.axhline(k.ratio_paper_formula, color="k", ls="--",
                   label=rf"$\chi^3\ 7.14/5.92 = {k.ratio_paper_formula:.3f}$")
        ax.axhline(2.62, color="m", ls=":", lw=1.5, label="printed 2.62")
        ax.plot([gr.CANONICAL.gamma], [k.ratio_exact], "k*", ms=9,
                label=rf"canonical healthy tissue (exact {k.ratio_exact:.3f})")
        ax.set_xlabel(r"$\gamma$ of the healthy tissue")
        ax.set_ylabel(r"$(\alpha_1+\alpha_2)^h / (\alpha_1+\alpha_2)^t$")
        ax.grid(True, which="both", alpha=0.3)
    axes[1].set_ylim(2.55, 2.75)
    axes[1].set_title("zoom: the 2.65 and 2.62 lines")
    axes[0].legend(fontsize="small")
    finish(fig, path, claims)


if __name__ == "__main__":
    main()
