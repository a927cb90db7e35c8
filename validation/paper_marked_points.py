"""The two points marked on the paper's branch figure: what can they be? (issue 4)

Fig. biforcazione_GT (sec. 4.1, eps = 0.1, alpha = 0.2, gamma = 5) marks two
points "on the upper side" with coordinates (0.21, 0.58) and (0.20, 1.21);
the caption calls the bifurcation point (0, sigma_c).  The figure itself is
not available, so this script tests readings of the two coordinates:

* sigma in the units of eq. (wtot) (the library's) or of eq. (const)
  (``sigma / 2``, docs/errata.md row 28), or the amplitude eta;
* paired, in either order, with an amplitude measure of the equilibrium:
  max|theta|, |theta(1/2)|, ||theta||_L2, max|xi|, ||xi||_L2, ||u||_L2,
  max|theta'|, max|xi'|, the L2 norm of the first-order state
  (xi, xi', theta, theta') or (mu, mu', theta, theta') (what AUTO plots by
  default), the end-to-end distance of the midline, and the largest distance
  of the midline from its chord.

A reading "puts a point on a branch" if some equilibrium of the branch has
both coordinates within 0.005 (the printed 2 decimals) of it.  Branches
tested: the smooth truncated-surface branch (GalerkinRod N = 64, cut at the
continuum end of ``branch()``, eta_e = 0.1165938 +- 2.7e-7, validation/continuum_end.py), the
exact-surface branch (N = 32, up to its crease), and the spurious discrete
continuations past ellipticity for N = 12 and 16 (validation/beyond_ellipticity.py).
All measures are Z2 invariant (the image branch has eta < 0; |eta| is used).

Writes ``validation/results/paper_marked_points.json`` and ``.png``.  Run
from the repository root (about 30 s)::

    python validation/paper_marked_points.py
"""
from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import itertools  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402
from _claims import claim, figure, finish, plot_only, write  # noqa: E402

from galerkin_rod import CANONICAL  # noqa: E402
from galerkin_rod.rods import GalerkinRod  # noqa: E402
from galerkin_rod.shapes import deformed_shape  # noqa: E402

P = CANONICAL
POINTS = {"A": (0.21, 0.58), "B": (0.20, 1.21)}
TOL = 0.005
X = np.linspace(0.0, 1.0, 2001)
SIGMA_READINGS = ("sigma", "sigma_const", "eta")


def measures(rod, a, sigma):
    """All candidate coordinates of one equilibrium."""
    f = rod.fields(a, X)
    xi, th = f.mu - rod.mu0, f.theta
    l2 = lambda y: float(np.sqrt(np.trapezoid(y * y, X)))
    sh = deformed_shape(f.mu, th, P.eps)
    r = sh.midline
    chord = r[:, -1] - r[:, 0]
    normal = np.array([-chord[1], chord[0]]) / np.linalg.norm(chord)
    return {"sigma": float(sigma), "sigma_const": 0.5 * float(sigma), "eta": abs(rod.amplitude(a)),
            "max_abs_theta": float(np.abs(th).max()), "abs_theta_half": float(abs(rod.fields(a, [0.5]).theta[0])),
            "L2_theta": l2(th), "max_abs_xi": float(np.abs(xi).max()), "L2_xi": l2(xi),
            "L2_u": float(np.hypot(l2(xi), l2(th))), "max_abs_theta_x": float(np.abs(f.theta_x).max()),
            "max_abs_xi_x": float(np.abs(f.mu_x).max()),
            "auto_L2_xi_state": float(np.sqrt(l2(xi) ** 2 + l2(f.mu_x) ** 2 + l2(th) ** 2 + l2(f.theta_x) ** 2)),
            "auto_L2_mu_state": float(np.sqrt(l2(f.mu) ** 2 + l2(f.mu_x) ** 2 + l2(th) ** 2 + l2(f.theta_x) ** 2)),
            "end_to_end": float(np.linalg.norm(chord)),
            "max_deflection": float(np.abs(normal @ (r - r[:, :1])).max())}


def table(rod, branch, upto=None):
    """Measures at the branch points with |eta| <= upto, plus the equilibrium at eta = upto."""
    rows = [measures(rod, a, s) for a, s, e in zip(branch.solutions, branch.sigma, branch.eta)
            if upto is None or abs(e) < upto]
    if upto is not None:
        eq = rod.equilibrium(upto, step=0.005)
        rows.append(measures(rod, eq.a, eq.sigma))
    return {k: np.array([r[k] for r in rows]) for k in rows[0]}


def refine(tab, n=4000):
    """Linear interpolation along the branch (in its traced order) onto n points."""
    t = np.linspace(0, len(tab["sigma"]) - 1, n)
    i = np.arange(len(tab["sigma"]))
    return {k: np.interp(t, i, v) for k, v in tab.items()}


def readings(tab):
    """For every ordered pair of measures: does some equilibrium match A, B (within TOL)?"""
    fine = refine(tab)
    out, names = [], list(fine)
    for xk, yk in itertools.permutations(names, 2):
        hit = {}
        for label, (px, py) in POINTS.items():
            m = (np.abs(fine[xk] - px) <= TOL) & (np.abs(fine[yk] - py) <= TOL)
            hit[label] = bool(m.any())
        if hit["A"] or hit["B"]:
            out.append({"x": xk, "y": yk, **hit})
    return out


def crossings(tab, values=(0.20, 0.21, 0.58, 1.21)):
    """Where each measure takes each printed value on the branch, with sigma there."""
    fine = refine(tab)
    out = {}
    for k, v in fine.items():
        hits = {}
        for c in values:
            j = np.flatnonzero(np.diff(np.sign(v - c)) != 0)
            if j.size:
                hits[f"{c:g}"] = [{"sigma": float(fine["sigma"][i]), "eta": float(fine["eta"][i])} for i in j[:3]]
        out[k] = {"min": float(v.min()), "max": float(v.max()), "takes_value": hits}
    return out


def study(rod, branch, upto=None):
    tab = table(rod, branch, upto)
    end = {k: float(v[np.argmax(tab["eta"])]) for k, v in tab.items()}
    return {"n_modes": rod.n_modes, "surface": rod.surface, "points": int(tab["sigma"].size),
            "measures_at_largest_eta": end, "ranges_and_values": crossings(tab),
            "matching_readings": readings(tab), "curves": {k: v.tolist() for k, v in tab.items()}}


def make_claims(res):
    sm = res["branches"]["smooth_truncated"]
    both = {k: sum(r["A"] and r["B"] for r in b["matching_readings"]) for k, b in res["branches"].items()}
    one = [f"{k}: {'A' if r['A'] else 'B'} as ({r['x']}, {r['y']})" for k, b in res["branches"].items()
           for r in b["matching_readings"] if r["A"] != r["B"]]
    s, th = sm["ranges_and_values"]["sigma"], sm["ranges_and_values"]["max_abs_theta"]
    end = sm["measures_at_largest_eta"]
    src = "validation/results/paper_marked_points.json"
    return [
        claim("points (0.21, 0.58) and (0.20, 1.21) marked on the branch (fig. biforcazione_GT)",
              "on the branch at eps=0.1, alpha=0.2, gamma=5",
              f"smooth branch: sigma in [{s['min']:.5f}, {s['max']:.5f}], max|theta| up to {th['max']:.3f} "
              f"(sigma = {end['sigma']:.4f} there); readings matching both points: "
              + ", ".join(f"{k} {v}" for k, v in both.items()),
              "single-point matches: " + ("; ".join(one) if one else "none"),
              "disagrees: no reading puts the points on this model's branch", src),
    ]


_BRANCH_WORDS = {"smooth_truncated": "truncated surface, N = 64 (to the continuum end)",
                 "exact_surface": "exact surface, N = 32 (to the crease)",
                 "spurious_past_ellipticity_N12": "truncated, N = 12, past ellipticity (spurious)",
                 "spurious_past_ellipticity_N16": "truncated, N = 16, past ellipticity (spurious)"}
_MEASURE_WORDS = {"max_abs_theta": r"$\max\,|\vartheta|$",
                  "L2_u": r"$\|u\|_{L^2} = \|(\xi, \vartheta)\|_{L^2}$",
                  "auto_L2_xi_state": r"$\|(\xi, \xi', \vartheta, \vartheta')\|_{L^2}$ (AUTO's norm)"}


def plot(res, claims):
    plt, path = figure("paper_marked_points")
    fig, ax = plt.subplots(1, 3, figsize=(17, 4.8))
    for j, yk in enumerate(("max_abs_theta", "L2_u", "auto_L2_xi_state")):
        for name, b in res["branches"].items():
            c = b["curves"]
            ax[j].plot(c["sigma"], c[yk], ".-", ms=2, lw=0.8, label=_BRANCH_WORDS.get(name, name))
        for k, (label, (px, py)) in enumerate(res["paper_points"].items()):
            ax[j].plot([px], [py], "r*", ms=10, label="paper's marked points" if k == 0 else None)
            ax[j].annotate(label, (px, py), xytext=(6, 4), textcoords="offset points", color="r",
                           fontweight="bold")
        ax[j].set_xlabel(r"$\sigma$ (eq. (wtot) units)")
        ax[j].set_ylabel(_MEASURE_WORDS[yk])
        ax[j].set_title(r"paper's points A, B read as $\sigma$ against " + _MEASURE_WORDS[yk].split(" (")[0])
        ax[j].grid(True, alpha=0.3)
        ax[j].legend(fontsize=7)
    finish(fig, path, claims)


def main():
    t0 = time.perf_counter()
    branches = {}
    rod = GalerkinRod(P, 64)
    smooth = rod.branch(ds0=0.002, ds_max=0.002)           # ends at the continuum end point
    eta_e = abs(smooth.metadata["continuum_end"]["eta"])
    branches["smooth_truncated"] = study(rod, smooth, upto=eta_e)
    ex = GalerkinRod(P, 32, surface="exact")
    branches["exact_surface"] = study(ex, ex.branch(ds0=0.002, ds_max=0.002, eta_max=0.2, stop_at=("crease",)))
    for n in (12, 16):
        r = GalerkinRod(P, n)
        branches[f"spurious_past_ellipticity_N{n}"] = study(r, r.branch(eta_max=0.14, stop_at=(), max_steps=90))
    res = {"params": dict(zip(("eps", "alpha", "gamma"), P.as_tuple())), "paper_points": POINTS,
           "tolerance": TOL, "continuum_eta_e": eta_e, "branches": branches}
    res["seconds"] = time.perf_counter() - t0
    claims = make_claims(res)
    write("paper_marked_points", res, claims)
    plot(res, claims)
    for name, b in branches.items():
        print(name, b["points"], {k: round(v, 4) for k, v in b["measures_at_largest_eta"].items()})
        print("   matches:", b["matching_readings"])
        for k in ("sigma", "max_abs_theta", "L2_u", "auto_L2_xi_state", "end_to_end"):
            print("  ", k, b["ranges_and_values"][k])
    print(f"{res['seconds']:.1f} s")


if __name__ == "__main__":
    if not plot_only("paper_marked_points", plot):
        main()
