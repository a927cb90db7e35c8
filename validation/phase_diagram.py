"""Phase diagram of the rod over (eps, gamma) for several alpha, run through ``sweep``.

For alpha in ``ALPHAS`` the script maps, over eps in [0.02, 0.3] and gamma in
[0.3, 20] (the box of ``tests/strategies.py``):

* ``sigma_c`` of eq. (sigmac), in the units of eq. (wtot), and where it is
  below 1/2 (the paper's grey cells of Table 1) and below 1 (the physical
  bound in those units, ``docs/errata.md`` row 28);
* ``beta''(0)``, the corrected closed form of eq. (bpp), its sign and size;
* on a coarser grid, which limit the primary branch meets first: a crease
  (the apical or basal fibre stretch reaches zero) or the loss of
  ellipticity, from ``GalerkinRod(p, 16).branch()`` at every point
  (:class:`galerkin_rod.sweep.BranchSummary`, continuation ``sigma_bounds =
  (-1, 1)`` so that branches with 1/2 < sigma_c <= 1 are traced too); the
  cells on the boundary between the two classes are traced again with 32
  modes, because the discrete ellipticity event converges only
  algebraically in the number of modes (``docs/galerkin.md``).

Everything goes through :func:`galerkin_rod.sweep.sweep` on a
``ProcessPoolExecutor``; the closed-form sweeps are checked against the
vectorised closed forms (:func:`galerkin_rod.analytic.sigma_c`,
:func:`galerkin_rod.pitchfork.beta2`).  Writes

* ``validation/results/phase_diagram.json`` -- grids, maps, counts, every
  point where the branch could not be classified (with the reason), timings;
* ``validation/results/phase_diagram.png`` -- one row per alpha: sigma_c,
  beta''(0), and the crease-first / ellipticity-first map (dots: boundary
  cells re-checked with ``--n-check`` modes, crosses: class changed there,
  circled when that re-check could only bracket its events; "?" marks cells
  whose own events were only bracketed).

Run from the repository root (about 13 min on 2 cores with the defaults, 12 x 12
branches per alpha; ``wall_s`` in the JSON: 775 s in the last run)::

    python validation/phase_diagram.py [--workers 2] [--n-branch 12] [--n-modes 16] [--n-check 32]

``--plot-only`` redraws the PNG from the saved JSON: the branch map, its
``located`` flags and the boundary re-check are read back, the closed-form
maps (not stored) are recomputed by the same :func:`closed_form_maps`.  The
full run draws through the same route, after writing the JSON.
"""
from __future__ import annotations

import argparse
import concurrent.futures as cf
import json
import time

import numpy as np

from _claims import claim, figure, finish, load_results, write

from galerkin_rod.analytic import sigma_c
from galerkin_rod.pitchfork import beta2 as beta2_closed_form
from galerkin_rod.sweep import (BRANCH_SUMMARY_FIELDS, FIRST_CREASE, FIRST_ELLIPTICITY,
                                FIRST_NONE, BranchSummary, beta2_of, sigma_c_of, sweep)

ALPHAS = (0.0, 0.5, 1.0)
EPS_RANGE = (0.02, 0.3)
GAMMA_RANGE = (0.3, 20.0)
#: Categories of the branch map (the first three are BranchSummary's codes).
CATEGORIES = {"neither": FIRST_NONE, "crease first": FIRST_CREASE,
              "ellipticity first": FIRST_ELLIPTICITY, "sigma_c out of range": 3.0,
              "branch failed": 4.0}


def grid(n_eps, n_gamma):
    return (np.linspace(*EPS_RANGE, n_eps), np.geomspace(*GAMMA_RANGE, n_gamma))


def closed_form_maps(ex, eps, gamma):
    """sigma_c and beta2 over the fine grid via sweep, checked against the vectorised forms."""
    g = {"eps": eps, "alpha": np.array(ALPHAS), "gamma": gamma}
    t0 = time.perf_counter()
    sc = sweep(sigma_c_of, g, executor=ex, progress=True)
    b2 = sweep(beta2_of, g, executor=ex, progress=True)
    wall = time.perf_counter() - t0
    E, A, G = np.meshgrid(eps, ALPHAS, gamma, indexing="ij")
    check = {"sigma_c_max_rel": float(np.max(np.abs(sc.values / sigma_c(E, A, G) - 1))),
             "beta2_max_rel": float(np.max(np.abs(b2.values / beta2_closed_form(E, A, G) - 1))),
             "errors": len(sc.errors) + len(b2.errors)}
    return sc, b2, {"wall_s": wall, "points": 2 * sc.values.size, "vs_vectorised": check}


def branch_map(ex, eps, gamma, n_modes):
    """Classify the primary branch at every point of the coarse grid."""
    fn = BranchSummary(n_modes, branch_kwargs={"sigma_bounds": (-1.0, 1.0)})
    g = {"eps": eps, "alpha": np.array(ALPHAS), "gamma": gamma}
    t0 = time.perf_counter()
    r = sweep(fn, g, executor=ex, progress=True, chunksize=1)
    wall = time.perf_counter() - t0
    cat = r.values[..., 0].copy()
    for e in r.errors:
        out = "outside sigma_bounds" in e.message
        cat[e.index] = CATEGORIES["sigma_c out of range" if out else "branch failed"]
    return r, cat, {"wall_s": wall, "points": int(cat.size), "n_modes": n_modes,
                    "per_point_s": wall * ex._max_workers / cat.size}


def boundary_mask(cat):
    """Crease-first / ellipticity-first cells with a 4-neighbour of the other kind."""
    cls = np.where(np.isin(cat, (FIRST_CREASE, FIRST_ELLIPTICITY)), cat, np.nan)
    mask = np.zeros(cat.shape, dtype=bool)
    for axis in (0, 2):                      # eps and gamma axes, within each alpha
        d = np.diff(cls, axis=axis) != 0
        d &= np.isfinite(np.diff(cls, axis=axis))
        lo = [slice(None)] * 3
        hi = [slice(None)] * 3
        lo[axis], hi[axis] = slice(0, -1), slice(1, None)
        mask[tuple(lo)] |= d
        mask[tuple(hi)] |= d
    return mask


def boundary_check(ex, br, cat, n_modes):
    """Re-classify the cells on the crease/ellipticity boundary with more modes.

    The discrete ellipticity event converges only algebraically in n_modes
    (docs/galerkin.md), so cells next to the boundary may change class.
    """
    fn = BranchSummary(n_modes, branch_kwargs={"sigma_bounds": (-1.0, 1.0)})
    idx = [tuple(int(i) for i in k) for k in np.argwhere(boundary_mask(cat))]
    t0 = time.perf_counter()
    futures = [ex.submit(fn, br.params_at(k)) for k in idx]
    rows = []
    for k, fut in zip(idx, futures):
        p = br.params_at(k)
        row = {"index": list(k), "params": dict(zip(("eps", "alpha", "gamma"), p.as_tuple())),
               "first_coarse": float(cat[k])}
        try:
            v = fut.result()
            row.update(first_fine=float(v[0]), eta_crease_fine=float(v[1]),
                       eta_ellipticity_fine=float(v[3]), located_fine=bool(v[5] == 1.0))
        except Exception as exc:   # recorded, not hidden
            row.update(first_fine=None, error=f"{type(exc).__name__}: {exc}")
        rows.append(row)
    changed = [r for r in rows if r["first_fine"] != r["first_coarse"]]
    return {"n_modes": n_modes, "checked": len(rows), "changed": len(changed),
            "changed_with_events_located": sum(bool(r.get("located_fine")) for r in changed),
            "wall_s": time.perf_counter() - t0, "points": rows}


def counts(cat):
    return {name: int(np.sum(cat == code)) for name, code in CATEGORIES.items()}


def summarise(sc, b2, br, cat):
    per_alpha = {}
    for k, a in enumerate(ALPHAS):
        s, b, c = sc.values[:, k, :], b2.values[:, k, :], cat[:, k, :]
        per_alpha[str(a)] = {
            "fraction_sigma_c_below_half": float(np.mean(s < 0.5)),
            "fraction_sigma_c_below_one": float(np.mean(s < 1.0)),
            "sigma_c_range": [float(s.min()), float(s.max())],
            "beta2_all_negative": bool(np.all(b < 0)),
            "beta2_range": [float(b.min()), float(b.max())],
            "beta2_range_sigma_c_below_one": [float(b[s < 1].min()), float(b[s < 1].max())]
            if np.any(s < 1) else None,
            "branch_counts": counts(c),
            "branch_first": c.tolist(),
            "eta_crease": br.values[:, k, :, 1].tolist(),
            "eta_ellipticity": br.values[:, k, :, 3].tolist(),
            "located": br.values[:, k, :, 5].tolist(),   # 1: events located, 0: bracketed
        }
    return per_alpha


#: Display labels (mathtext) of the branch-map categories; the keys stay the JSON's names.
CATEGORY_LABELS = {"neither": "neither (branch completed)", "crease first": "crease first",
                   "ellipticity first": "ellipticity first",
                   "sigma_c out of range": r"$\sigma_c \notin (-1, 1)$: no branch traced",
                   "branch failed": "branch failed"}
CATEGORY_COLORS = ["#bbbbbb", "#d95f02", "#1b9e77", "#ffffff", "#000000"]


def plot_inputs(res):
    """What :func:`plot` draws, rebuilt from a results dict (``phase_diagram.json``).

    The branch map, its ``located`` flags and the boundary re-check come from
    ``res``; the closed-form maps, which the JSON does not store, are
    recomputed by :func:`closed_form_maps` (serially, about 1 s) on the stored
    fine grid.  ``unlocated`` marks the classified cells whose own events were
    only bracketed ("?" in the figure); results written before the ``located``
    flags were stored give ``None`` there unless they record that no such cell
    exists.
    """
    if [float(a) for a in res["alphas"]] != list(ALPHAS):
        raise ValueError(f"results alphas = {res['alphas']} do not match ALPHAS = {list(ALPHAS)}")
    eps, gamma = (np.array(res["closed_form_grid"][k], dtype=float) for k in ("eps", "gamma"))
    beps, bgam = (np.array(res["branch_grid"][k], dtype=float) for k in ("eps", "gamma"))
    sc, b2, _ = closed_form_maps(None, eps, gamma)
    pa = [res["per_alpha"][str(a)] for a in res["alphas"]]
    cat = np.stack([np.array(v["branch_first"], dtype=float) for v in pa], axis=1)
    if cat.shape != (beps.size, len(ALPHAS), bgam.size):
        raise ValueError(f"branch_first has shape {cat.shape}, expected "
                         f"{(beps.size, len(ALPHAS), bgam.size)} (eps, alpha, gamma)")
    unknown = set(np.unique(cat)) - set(CATEGORIES.values())
    if unknown:
        raise ValueError(f"branch_first holds codes {sorted(unknown)} outside CATEGORIES {CATEGORIES}")
    classified = np.isin(cat, (FIRST_CREASE, FIRST_ELLIPTICITY))
    if all("located" in v for v in pa):     # null (NaN) where the branch raised
        located = np.stack([np.array(v["located"], dtype=float) for v in pa], axis=1)
        unlocated = classified & (located != 1)
    elif res.get("branch_classified_with_unlocated_events") == 0:
        unlocated = np.zeros(cat.shape, dtype=bool)
    else:
        unlocated = None
    return {"eps": eps, "gamma": gamma, "sigma_c": sc.values, "beta2": b2.values,
            "branch_eps": beps, "branch_gamma": bgam, "first": cat, "unlocated": unlocated,
            "n_modes": res["branches"]["n_modes"], "check": res["boundary_check"]}


def plot(res, claims):
    """Draw ``results/phase_diagram.png`` from the results dict (the full run and
    ``--plot-only`` both come here, so they draw the same figure)."""
    from matplotlib.colors import BoundaryNorm, ListedColormap, LogNorm, SymLogNorm
    from matplotlib.lines import Line2D
    d = plot_inputs(res)
    plt, path = figure("phase_diagram")

    eps, gamma, beps, bgam = d["eps"], d["gamma"], d["branch_eps"], d["branch_gamma"]
    check, cat, unlocated = d["check"], d["first"], d["unlocated"]
    fig, axes = plt.subplots(len(ALPHAS), 3, figsize=(15, 4.1 * len(ALPHAS) + 1.0),
                             layout="constrained")
    bmax = float(np.nanmax(np.abs(d["beta2"])))
    bmin = float(np.nanmin(np.abs(d["beta2"])))
    cmap = ListedColormap(CATEGORY_COLORS)
    norm = BoundaryNorm(np.arange(-0.5, len(CATEGORY_COLORS)), cmap.N)
    marks = {"same": False, "changed": False, "bracketed": False, "unlocated": False}
    for k, a in enumerate(ALPHAS):
        s, b = d["sigma_c"][:, k, :], d["beta2"][:, k, :]
        ax = axes[k, 0]
        m = ax.pcolormesh(gamma, eps, np.minimum(s, 2.0), shading="auto", cmap="viridis")
        ax.contour(gamma, eps, s, levels=[0.5, 1.0], colors=["w", "r"], linewidths=1.5)
        fig.colorbar(m, ax=ax, label=r"$\sigma_c$ (eq. (wtot) units; clipped at 2)")
        ax.set_title(rf"$\alpha = {a:g}$: $\sigma_c$, eq. (sigmac) (white: 1/2, red: 1)")
        ax = axes[k, 1]
        if np.all(b < 0):   # subcritical everywhere: show the size on a log scale
            m = ax.pcolormesh(gamma, eps, -b, shading="auto", cmap="Blues",
                              norm=LogNorm(vmin=bmin, vmax=bmax))
            label = r"$-\beta''(0)$"
        else:
            m = ax.pcolormesh(gamma, eps, b, shading="auto", cmap="coolwarm",
                              norm=SymLogNorm(linthresh=1.0, vmin=-bmax, vmax=bmax))
            ax.contour(gamma, eps, b, levels=[0.0], colors="k")
            label = r"$\beta''(0)$"
        ax.contour(gamma, eps, s, levels=[0.5, 1.0], colors=["k", "k"], linestyles=[":", "--"])
        fig.colorbar(m, ax=ax, label=label + ", corrected eq. (bpp)")
        ax.set_title(rf"$\alpha = {a:g}$: $\beta''(0)$ "
                     + ("(negative everywhere)" if np.all(b < 0) else "(sign changes)"))
        ax = axes[k, 2]
        ax.pcolormesh(bgam, beps, cat[:, k, :], shading="nearest", cmap=cmap, norm=norm,
                      edgecolors="0.7", linewidth=0.3)
        ax.contour(gamma, eps, s, levels=[0.5, 1.0], colors=["k", "k"], linestyles=[":", "--"])
        for row in check["points"]:
            if row["index"][1] == k:
                e_, g_ = row["params"]["eps"], row["params"]["gamma"]
                same = row["first_fine"] == row["first_coarse"]
                ax.plot(g_, e_, "k." if same else "kx", ms=4 if same else 8)
                marks["same" if same else "changed"] = True
                if not same and not row.get("located_fine"):
                    ax.plot(g_, e_, "o", mfc="none", mec="k", ms=11)
                    marks["bracketed"] = True
        if unlocated is not None:
            for i, j in np.argwhere(unlocated[:, k, :]):
                ax.text(bgam[j], beps[i], "?", ha="center", va="center", fontsize=9)
                marks["unlocated"] = True
        ax.set_title(rf"$\alpha = {a:g}$: first limit on the branch, $N = {d['n_modes']}$")
        for ax in axes[k]:
            ax.set_xscale("log")
            ax.set_xlabel(r"$\gamma$")
            ax.set_ylabel(r"$\varepsilon$")
    n_fine = check["n_modes"]
    x_mark = Line2D([], [], ls="", marker="x", color="k", ms=8)
    groups = [   # legend columns: categories, contours, re-check marks (only those drawn)
        [(plt.Rectangle((0, 0), 1, 1, fc=c, ec="0.5"), CATEGORY_LABELS[name])
         for c, name in zip(CATEGORY_COLORS, CATEGORIES)],
        [(Line2D([], [], color="k", ls=":"), r"$\sigma_c = 1/2$"),
         (Line2D([], [], color="k", ls="--"), r"$\sigma_c = 1$")],
        [(h, lab) for key, h, lab in (
            ("same", Line2D([], [], ls="", marker=".", color="k", ms=4),
             f"boundary cell re-traced at $N = {n_fine}$: same class"),
            ("changed", x_mark, f"class differs at $N = {n_fine}$"),
            ("bracketed", (x_mark, Line2D([], [], ls="", marker="o", mfc="none", mec="k", ms=11)),
             f"class differs, $N = {n_fine}$ events only bracketed"),
            ("unlocated", Line2D([], [], ls="", marker="$?$", color="k", ms=7),
             f"events only bracketed at $N = {d['n_modes']}$")) if marks[key]]]
    groups = [groups[0][:3], groups[0][3:]] + groups[1:]
    rows = max(len(g) for g in groups)
    blank = (plt.Rectangle((0, 0), 1, 1, fc="none", ec="none"), "")
    entries = [e for g in groups if g for e in g + [blank] * (rows - len(g))]
    fig.legend([h for h, _ in entries], [lab for _, lab in entries], loc="outside lower center",
               ncol=len(entries) // rows, fontsize=9, frameon=False)  # a tuple handle: its markers overlaid
    title = (rf"Phase diagram over $(\varepsilon, \gamma)$ for $\alpha = "
             rf"{', '.join(f'{a:g}' for a in ALPHAS)}$; branch map (right) at $N = {d['n_modes']}$ "
             r"modes (docs/errata.md row 28)")
    if unlocated is None:
        title += '\n"?" marks unavailable: these results predate the stored located flags'
    fig.suptitle(title)
    finish(fig, path, claims)
    plt.close(fig)


def finite_or_none(x):
    """Strict JSON: NaN and infinities become null."""
    if isinstance(x, dict):
        return {k: finite_or_none(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [finite_or_none(v) for v in x]
    if isinstance(x, float) and not np.isfinite(x):
        return None
    return x


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--n-branch", type=int, default=12, help="eps and gamma points of the branch map")
    ap.add_argument("--n-modes", type=int, default=16)
    ap.add_argument("--n-check", type=int, default=32,
                    help="modes for re-classifying the cells on the crease/ellipticity boundary")
    ap.add_argument("--plot-only", action="store_true",
                    help="redraw the PNG from the saved JSON (recomputes only the closed forms, ~1 s)")
    args = ap.parse_args(argv)
    if args.plot_only:
        res = load_results("phase_diagram")
        plot(res, res.get("claims", []))
        return
    eps_f, gam_f = grid(57, 80)
    eps_b, gam_b = grid(args.n_branch, args.n_branch)
    t0 = time.perf_counter()
    with cf.ProcessPoolExecutor(args.workers) as ex:
        sc, b2, cf_info = closed_form_maps(ex, eps_f, gam_f)
        br, cat, br_info = branch_map(ex, eps_b, gam_b, args.n_modes)
        check = boundary_check(ex, br, cat, args.n_check)
    sc_b = sigma_c(*np.meshgrid(eps_b, ALPHAS, gam_b, indexing="ij"))
    result = {
        "alphas": list(ALPHAS),
        "closed_form_grid": {"eps": eps_f.tolist(), "gamma": gam_f.tolist()},
        "branch_grid": {"eps": eps_b.tolist(), "gamma": gam_b.tolist()},
        "branch_summary_fields": list(BRANCH_SUMMARY_FIELDS),
        "categories": dict(CATEGORIES),
        "closed_forms": cf_info,
        "branches": br_info,
        "boundary_check": check,
        "branch_counts_all": counts(cat),
        "branch_classified_with_unlocated_events": int(np.sum(
            np.isin(cat, (FIRST_CREASE, FIRST_ELLIPTICITY)) & (br.values[..., 5] != 1))),
        "branch_vs_sigma_c": {name: [float(np.min(sc_b[cat == code], initial=np.inf)),
                                     float(np.max(sc_b[cat == code], initial=-np.inf))]
                              for name, code in CATEGORIES.items() if np.any(cat == code)},
        "per_alpha": summarise(sc, b2, br, cat),
        "branch_errors": [{"params": dict(zip(("eps", "alpha", "gamma"), e.params.as_tuple())),
                           "message": e.message} for e in br.errors],
        "wall_s": time.perf_counter() - t0,
    }
    claims = make_claims(result, sc, b2, cat, sc_b, check)
    write("phase_diagram", finite_or_none(result), claims)
    plot(load_results("phase_diagram"), claims)   # what --plot-only draws, by construction
    print(json.dumps({"counts": result["branch_counts_all"], "closed_forms": cf_info,
                      "branches": br_info, "boundary_checked": check["checked"],
                      "boundary_changed": check["changed"],
                      "boundary_changed_located": check["changed_with_events_located"],
                      "not_located": result["branch_classified_with_unlocated_events"],
                      "boundary_wall_s": check["wall_s"],
                      "branch_vs_sigma_c": result["branch_vs_sigma_c"],
                      "wall_s": result["wall_s"]}, indent=1))


def make_claims(result, sc, b2, cat, sc_b, check):
    """Claim rows: admissible region, sign of beta''(0), crease vs ellipticity first."""
    src = "validation/results/phase_diagram.json"
    box = f"eps in {list(EPS_RANGE)} x gamma in {list(GAMMA_RANGE)}"
    pa = result["per_alpha"]
    half = ", ".join(f"{a}: {100 * v['fraction_sigma_c_below_half']:.0f}%/"
                     f"{100 * v['fraction_sigma_c_below_one']:.0f}%" for a, v in pa.items())
    bmax = ", ".join(f"{a}: {v['beta2_range'][1]:.3g}" for a, v in pa.items())
    ell = cat == FIRST_ELLIPTICITY
    fine_ell = [r for r in check["points"] if r.get("first_fine") == FIRST_ELLIPTICITY]
    sc_ell = [float(sc_b[tuple(r["index"])]) for r in fine_ell] + list(sc_b[ell])
    n_cls = int(np.sum(np.isin(cat, (FIRST_CREASE, FIRST_ELLIPTICITY))))
    below = np.isin(cat, (FIRST_CREASE, FIRST_ELLIPTICITY)) & (sc_b < 0.5)
    n_crease_below = int(np.sum(cat[below] == FIRST_CREASE))
    holds = n_crease_below == int(below.sum()) and min(sc_ell, default=1.0) >= 0.5
    return [
        claim(f"admissible (eps, gamma) region for alpha = {', '.join(map(str, ALPHAS))}",
              "sigma_c < 1/2", f"share of {box} with sigma_c < 1/2 / < 1: {half}",
              "bound is 1, not 1/2 (errata row 28)", "disagrees (bound)", "docs/errata.md row 28"),
        claim(f"beta''(0) < 0 for alpha = {', '.join(map(str, ALPHAS))} (sec. 4.1)", "beta''(0) < 0",
              f"max beta''(0) over {box} (corrected closed form, via sweep): {bmax}",
              f"sweep == vectorised closed form to "
              f"{result['closed_forms']['vs_vectorised']['beta2_max_rel']:.0e}", "agrees", src),
        claim("creases form on the bifurcated branch (sec. 4.1, inferred)", "creases form",
              f"crease before the ellipticity limit on {n_crease_below}/{int(below.sum())} "
              f"classified points with sigma_c < 1/2; ellipticity lost first on {int(ell.sum())}/{n_cls} points, "
              f"all with sigma_c in [{min(sc_ell):.2f}, {max(sc_ell):.2f}] (Galerkin N = 16)",
              f"{check['changed']}/{check['checked']} boundary cells change class at "
              f"N = {check['n_modes']} ({check['changed_with_events_located']} with located events)",
              "qualified: holds where sigma_c < 1/2, not always above" if holds else
              "qualified: ellipticity can be lost first even where sigma_c < 1/2", src),
    ]


if __name__ == "__main__":
    main()
