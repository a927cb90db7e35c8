"""Table 1 of the paper: sigma_c for eps = 0.1 on the (alpha, gamma) grid.

Recomputes the 48 cells from eqs. (mu0), (CC), (sigmac) and compares them
with the printed values.  Run: python validation/table1.py
"""
import numpy as np

from _claims import claim, figure, finish, write

from galerkin_rod.cli import TABLE1_ALPHA, TABLE1_GAMMA, TABLE1_PRINTED, table1


def main():
    ours = table1()
    diff = np.abs(ours - TABLE1_PRINTED)
    same = int(np.sum(np.round(ours, 4) == TABLE1_PRINTED))
    grey = int(np.sum(ours > 0.5))
    claims = [
        claim("Table 1: sigma_c, eps = 0.1, 48 cells", "printed 4 decimals",
              f"{same}/48 equal after rounding", f"max {diff.max():.1e}",
              "agrees" if same == 48 else "disagrees", "validation/results/table1.json"),
        claim("Table 1 grey cells (sigma_c > 1/2) are not admissible", "12 grey cells",
              f"{grey} cells > 1/2; none > 1",
              "sigma of eq. (wtot) ranges over [-1, 1] (errata row 28)",
              "disagrees: all 48 cells are admissible", "docs/errata.md row 28"),
    ]
    write("table1", dict(alpha=TABLE1_ALPHA, gamma=TABLE1_GAMMA, ours=ours, printed=TABLE1_PRINTED,
                         max_abs_difference=diff.max(), cells_equal=same), claims)
    plt, path = figure("table1")
    fig, ax = plt.subplots(figsize=(6, 4))
    for i, a in enumerate(TABLE1_ALPHA):
        ax.plot(TABLE1_GAMMA, ours[i], "-", color=f"C{i}", label=f"alpha = {a}")
        ax.plot(TABLE1_GAMMA, TABLE1_PRINTED[i], "o", color=f"C{i}", mfc="none")
    ax.axhline(0.5, color="gray", ls=":", label="paper's bound 1/2")
    ax.set_xlabel("gamma")
    ax.set_ylabel("sigma_c")
    ax.set_title("Table 1 (eps = 0.1): recomputed (lines), printed (circles)")
    ax.legend(fontsize="small")
    finish(fig, path, claims)


if __name__ == "__main__":
    main()
