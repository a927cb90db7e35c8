"""The three sigma_c contour maps of the paper's fig. sigmac (alpha = 0.2).

sigma_c over (gamma, mu0), (eps, mu0) and (eps, gamma); on the first two the
third parameter follows from eq. (mu0), which is linear in gamma (and hence
in 1/eps).  The admissible region is marked both as the paper has it
(sigma_c < 1/2) and as the factor-2 correction of docs/errata.md row 28 has
it (sigma_c < 1).  Run: python validation/sigma_c_maps.py
"""
import numpy as np

from _claims import claim, figure, finish, write

import galerkin_rod as gr
from galerkin_rod.analytic import gamma_for_mu0

ALPHA = 0.2
A_HAT = (4 - 3 * ALPHA) / 2


def eps_for(mu0, gamma):
    """eps with mu0(eps, ALPHA, gamma) = mu0, from eq. (mu0); NaN where none exists."""
    den = mu0**4 - 1 - A_HAT * mu0 * (mu0**2 - 1)
    with np.errstate(divide="ignore", invalid="ignore"):
        e = gamma * mu0 / (2 * den)
    return np.where(den > 0, e, np.nan)


def main():
    g1, m1 = np.meshgrid(np.linspace(0.3, 20, 200), np.linspace(1.05, 8, 200))
    e1 = eps_for(m1, g1)
    ok1 = np.isfinite(e1) & (e1 > 0)
    s1 = np.full(g1.shape, np.nan)
    s1[ok1] = gr.sigma_c(e1[ok1], ALPHA, g1[ok1])
    e2, m2 = np.meshgrid(np.linspace(0.02, 0.3, 200), np.linspace(1.05, 8, 200))
    g2 = gamma_for_mu0(e2, ALPHA, m2)
    ok2 = g2 > 0
    s2 = np.full(e2.shape, np.nan)
    s2[ok2] = gr.sigma_c(e2[ok2], ALPHA, g2[ok2])
    e3, g3 = np.meshgrid(np.linspace(0.02, 0.3, 200), np.linspace(0.3, 20, 200))
    s3 = gr.sigma_c(e3, ALPHA, g3)
    # consistency of the parametrisations: mu0 recomputed from (eps, gamma) equals the axis
    back = float(np.nanmax(np.abs(gr.mu0(e1[ok1], ALPHA, g1[ok1]) - m1[ok1]) / m1[ok1]))
    frac_half = float(np.mean(s3 < 0.5))
    frac_one = float(np.mean(s3 < 1.0))
    claims = [
        claim("sigma_c contour maps (fig. sigmac), alpha = 0.2", "three maps",
              "recomputed: validation/results/sigma_c_maps.png",
              f"axis round trip mu0(eps(mu0, gamma), gamma) = mu0 to {back:.0e}", "reproduced",
              "validation/results/sigma_c_maps.json"),
        claim("admissible region of the (eps, gamma) map", "sigma_c < 1/2",
              f"{100 * frac_half:.0f}% of eps in [0.02,0.3] x gamma in [0.3,20] has sigma_c < 1/2; "
              f"{100 * frac_one:.0f}% has sigma_c < 1", "bound is 1, not 1/2 (errata row 28)",
              "disagrees (bound)", "docs/errata.md row 28"),
    ]
    write("sigma_c_maps", dict(alpha=ALPHA, frac_below_half=frac_half, frac_below_one=frac_one,
                               axis_round_trip=back), claims)
    plt, path = figure("sigma_c_maps")
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.3))
    for ax, (X, Y, S, xl, yl) in zip(axes, [(g1, m1, s1, "gamma", "mu0"), (e2, m2, s2, "eps", "mu0"),
                                            (e3, g3, s3, "eps", "gamma")]):
        cs = ax.contourf(X, Y, np.clip(S, 0, 1.5), levels=np.linspace(0, 1.5, 16), cmap="viridis")
        c = ax.contour(X, Y, S, levels=[0.5, 1.0], colors=["w", "r"], linewidths=1.5)
        ax.clabel(c, fmt={0.5: "1/2 (paper)", 1.0: "1 (errata)"}, fontsize=8)
        ax.set_xlabel(xl)
        ax.set_ylabel(yl)
        fig.colorbar(cs, ax=ax, label="sigma_c (clipped at 1.5)")
    fig.suptitle("sigma_c, alpha = 0.2: admissible where below the white (paper) / red (errata) line")
    finish(fig, path, claims)


if __name__ == "__main__":
    main()
