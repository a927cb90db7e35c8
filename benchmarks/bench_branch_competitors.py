"""Work-precision: Galerkin vs what a user would write (solve_bvp, finite differences).

The job: the canonical branch (eps, alpha, gamma) = (0.1, 0.2, 5), truncated
surface, sigma at eta = 0.02, 0.05, 0.08, 0.10.  Error = max over those four
amplitudes of |sigma - sigma_ref|.  Every timing is side by side in this
process, best of at least ``REPEAT`` (more for fast jobs, see :func:`best_of`),
construction included, BLAS on one thread.

Methods (one line each in the chart)
    * ``bvp_*``: :class:`benchmarks.competitors.solve_bvp_rod.BVPRod`, the
      Euler-Lagrange BVP for ``scipy.integrate.solve_bvp`` with natural
      continuation eta = 0.01, 0.02, ..., 0.10 (each from the previous
      solution), several ``tol``; variants: analytic ``fun_jac`` or scipy's
      finite-difference Jacobian, each solve started on the previous final
      mesh (``prev``, what the scipy docs suggest) or on a fresh uniform
      ``n_nodes`` mesh with the previous solution interpolated (``remesh``);
    * ``galerkin_equilibrium``: ``GalerkinRod(CANONICAL, N)`` and four calls
      ``rod.equilibrium(eta)`` (each marches from 0 in steps of 0.01);
    * ``galerkin_equilibria``: the same rod, one march ``rod.equilibria(etas)``;
    * ``galerkin_branch``: ``rod.branch(eta_max=0.1)`` (pseudo-arclength,
      events located); its error is the max over all traced points
      0 < eta <= 0.1 against the reference at those etas;
    * ``fd_dense``: ``FiniteDifferenceRod(CANONICAL, n_cells)`` and four
      :func:`galerkin_rod.equilibrium.solve_equilibrium` calls (the
      protocol's dense bordered Newton), small grids only;
    * ``fd_banded``: ``fd.equilibria(etas)`` (one march, banded Newton, O(n)).

Reference: ``GalerkinRod(CANONICAL, 64).equilibrium(eta).sigma`` recomputed
here to full digits; it matches the values of Galerkin N = 128 and the
first-integral route (agreeing to ~1e-11, quoted to 11 decimals in
``REFERENCE_QUOTED``).

Speed ratio at equal accuracy: t_competitor / t_galerkin (> 1: Galerkin is
faster) at 1e-4, 1e-6, 1e-8 (and 1e-10), by linear interpolation of log(time) against
log(error) on each method's Pareto front (the points that are more accurate
than every faster point).  A target above a method's coarsest error uses its
fastest time (an upper bound on its time, flagged ``"bound"``); a target
below its finest error gives ``None``.

Writes ``benchmarks/results/bench_branch_competitors.json`` and ``.png``.
Run from the repository root (about 2 minutes on 2 shared cores)::

    python benchmarks/bench_branch_competitors.py
"""
from __future__ import annotations

from _timing import best_of as _best_of  # noqa: E402
import json
import math
import os
import platform
import sys
import time

import numpy as np
import scipy

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from benchmarks.competitors.solve_bvp_rod import BVPRod  # noqa: E402
from galerkin_rod import CANONICAL, GalerkinRod  # noqa: E402
from galerkin_rod._blas import single_threaded_blas  # noqa: E402
from galerkin_rod.equilibrium import solve_equilibrium  # noqa: E402

try:
    from galerkin_rod.finite_differences import FiniteDifferenceRod
except ImportError:  # pragma: no cover - the FD module is optional here
    FiniteDifferenceRod = None

ETAS = (0.02, 0.05, 0.08, 0.10)
#: natural-continuation steps of the solve_bvp user
BVP_STEPS = tuple(round(0.01 * k, 12) for k in range(1, 11))
REFERENCE_QUOTED = {0.02: 0.27001545654, 0.05: 0.26642543914, 0.08: 0.25967732072,
                    0.10: 0.25314521438}
REPEAT = 3
BUDGET = 0.3
MAX_REPEAT = 15
TARGETS = (1e-4, 1e-6, 1e-8, 1e-10)
BVP_TOLS = (1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9)
BVP_VARIANTS = (  # (label, analytic_jacobian, remesh, n_nodes, tols)
    ("bvp_remesh_jac_n21", True, True, 21, BVP_TOLS + (1e-10,)),
    ("bvp_remesh_fdjac_n21", False, True, 21, BVP_TOLS),
    ("bvp_remesh_fdjac_n51", False, True, 51, BVP_TOLS + (1e-10,)),
    ("bvp_prev_fdjac_n21", False, False, 21, BVP_TOLS[:5]),
)
GALERKIN_NS = (6, 8, 12, 16, 24, 32, 48)
FD_DENSE_CELLS = (16, 32, 64, 128)
FD_BANDED_CELLS = (64, 128, 256, 512, 1024, 2048, 4096, 8192, 16384)
#: measured once while writing this benchmark (too slow to repeat here)
BVP_NOTE = ("Starting each solve on the previous final mesh ('prev') makes the mesh grow: "
            "solve_bvp never removes nodes, and from tol ~1e-7 the continuation steps add nodes "
            "everywhere (n21, tol 1e-8: 721 -> 19777 nodes by eta = 0.07, ~5-7 s; tol 1e-9: "
            "180033 nodes, 54-78 s; tol 1e-10: more than 200000 nodes at eta = 0.07, failure). "
            "Re-meshing onto the uniform initial mesh ('remesh') keeps <= ~9000 nodes at 1e-10. "
            "The analytic fun_jac changes the time by <~10% (the Jacobian is not the cost).")
OUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "results")


def best_of(fn, repeat=REPEAT, budget=BUDGET, max_repeat=MAX_REPEAT):
    """:func:`_timing.best_of` with this script's defaults."""
    return _best_of(fn, repeat=repeat, budget=budget, max_repeat=max_repeat)


def max_error(sigmas, ref):
    return max(abs(sigmas[e] - ref[e]) for e in ETAS)


# -- the timed jobs (construction included) -----------------------------------------
@single_threaded_blas
def job_bvp(tol, jac, remesh, n_nodes):
    br = BVPRod(CANONICAL, analytic_jacobian=jac).branch(BVP_STEPS, tol=tol, n_nodes=n_nodes,
                                                        remesh=remesh)
    return {e: br.sigma_at(e) for e in ETAS}, max(pt.n_nodes for pt in br.points)


def job_galerkin_equilibrium(n):
    rod = GalerkinRod(CANONICAL, n)
    return {e: rod.equilibrium(e).sigma for e in ETAS}


def job_galerkin_equilibria(n):
    return {e: q.sigma for e, q in zip(ETAS, GalerkinRod(CANONICAL, n).equilibria(ETAS))}


def job_galerkin_branch(n):
    return GalerkinRod(CANONICAL, n).branch(eta_max=0.1)


@single_threaded_blas
def job_fd_dense(n):
    fd = FiniteDifferenceRod(CANONICAL, n)
    return {e: solve_equilibrium(fd, e).sigma for e in ETAS}


def job_fd_banded(n):
    return {e: q.sigma for e, q in zip(ETAS, FiniteDifferenceRod(CANONICAL, n).equilibria(ETAS))}


# -- measurement ------------------------------------------------------------------------
def measure(ref, ref_rod):
    rows = []

    def add(method, settings, seconds, err, **extra):
        rows.append(dict(method=method, settings=settings, seconds=seconds, error=err, **extra))
        print(f"{method:24s} {json.dumps(settings):34s} {seconds * 1e3:9.1f} ms  err {err:.2e}",
              flush=True)

    for label, jac, remesh, n0, tols in BVP_VARIANTS:
        for tol in tols:
            t, (sig, nodes) = best_of(lambda: job_bvp(tol, jac, remesh, n0))
            add(label, dict(tol=tol, analytic_jacobian=jac, remesh=remesh, n_nodes=n0), t,
                max_error(sig, ref), max_final_nodes=nodes)
    for n in GALERKIN_NS:
        t, sig = best_of(lambda: job_galerkin_equilibrium(n))
        add("galerkin_equilibrium", dict(n_modes=n), t, max_error(sig, ref))
        t, sig = best_of(lambda: job_galerkin_equilibria(n))
        add("galerkin_equilibria", dict(n_modes=n), t, max_error(sig, ref))
        t, br = best_of(lambda: job_galerkin_branch(n))
        pts = [(e, s) for e, s in zip(br.eta, br.sigma) if 0.0 < e <= 0.1 + 1e-12]
        err = max(abs(s - ref_rod.equilibrium(e).sigma) for e, s in pts)
        add("galerkin_branch", dict(n_modes=n), t, err, points=len(pts),
            etas=[float(e) for e, _ in pts])
    if FiniteDifferenceRod is not None:
        for n in FD_DENSE_CELLS:
            t, sig = best_of(lambda: job_fd_dense(n))
            add("fd_dense", dict(n_cells=n), t, max_error(sig, ref))
        for n in FD_BANDED_CELLS:
            t, sig = best_of(lambda: job_fd_banded(n))
            add("fd_banded", dict(n_cells=n), t, max_error(sig, ref))
    return rows


# -- equal-accuracy ratios --------------------------------------------------------------
def pareto(rows, method):
    """(time, error) of ``method`` sorted by time, keeping points better than all faster ones."""
    pts = sorted((r["seconds"], max(r["error"], 1e-16)) for r in rows if r["method"] == method)
    front, best = [], math.inf
    for t, e in pts:
        if e < best:
            front.append((t, e))
            best = e
    return front


def time_at(front, target):
    """(interpolated time at error = target, flag) on a Pareto front."""
    if not front:
        return None, "no points"
    if target >= front[0][1]:
        return front[0][0], "bound"
    if target < front[-1][1]:
        return None, "not reached"
    le = [math.log(e) for _, e in front]
    lt = [math.log(t) for t, _ in front]
    for i in range(len(front) - 1):
        if le[i] >= math.log(target) >= le[i + 1]:
            w = (math.log(target) - le[i]) / (le[i + 1] - le[i])
            return math.exp(lt[i] + w * (lt[i + 1] - lt[i])), "interpolated"
    return None, "not reached"  # pragma: no cover


def ratios(rows, galerkin_methods, competitors):
    out = {}
    for comp in competitors:
        cf = pareto(rows, comp)
        out[comp] = {}
        for gal in galerkin_methods:
            gf = pareto(rows, gal)
            entry = {}
            for target in TARGETS:
                tc, fc = time_at(cf, target)
                tg, fg = time_at(gf, target)
                ratio = tc / tg if tc is not None and tg is not None else None
                entry[f"{target:.0e}"] = dict(ratio=ratio, t_competitor=tc, competitor=fc,
                                              t_galerkin=tg, galerkin=fg)
            out[comp][gal] = entry
    return out


def plot(rows, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    styles = {"galerkin_equilibria": ("C0", "o", "-"), "galerkin_equilibrium": ("C0", "s", "--"),
              "galerkin_branch": ("C0", "^", ":"), "fd_banded": ("C2", "o", "-"),
              "fd_dense": ("C2", "s", "--"), "bvp_remesh_jac_n21": ("C3", "o", "-"),
              "bvp_remesh_fdjac_n21": ("C1", "o", "-"), "bvp_remesh_fdjac_n51": ("C1", "s", "--"),
              "bvp_prev_fdjac_n21": ("C4", "x", ":")}
    fig, ax = plt.subplots(figsize=(7, 5))
    for method in dict.fromkeys(r["method"] for r in rows):
        sel = [r for r in rows if r["method"] == method]
        c, m, ls = styles.get(method, ("k", ".", "-"))
        ax.loglog([r["seconds"] for r in sel], [max(r["error"], 1e-16) for r in sel],
                  color=c, marker=m, ls=ls, label=method)
    for target in TARGETS:
        ax.axhline(target, color="gray", lw=0.5, ls=":")
    ax.set_xlabel("wall time, construction included, best of >= 3 [s]")
    ax.set_ylabel("max |sigma - sigma_ref| at eta = 0.02, 0.05, 0.08, 0.1")
    ax.set_title("Canonical branch to eta = 0.1: Galerkin vs solve_bvp vs FD")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def main():
    t_start = time.perf_counter()
    ref_rod = GalerkinRod(CANONICAL, 64)
    ref = {e: ref_rod.equilibrium(e).sigma for e in ETAS}
    quoted_diff = max(abs(ref[e] - REFERENCE_QUOTED[e]) for e in ETAS)
    print(f"reference (Galerkin N=64) vs quoted 11-digit values: max diff {quoted_diff:.1e}")
    rows = measure(ref, ref_rod)
    galerkin = ["galerkin_equilibria", "galerkin_equilibrium", "galerkin_branch"]
    comps = [v[0] for v in BVP_VARIANTS]
    if FiniteDifferenceRod is not None:
        comps += ["fd_dense", "fd_banded"]
    result = dict(
        what="work-precision of the canonical branch to eta = 0.1: sigma at eta = "
             "0.02, 0.05, 0.08, 0.10; error = max over those of |sigma - sigma_ref|",
        case=dict(eps=CANONICAL.eps, alpha=CANONICAL.alpha, gamma=CANONICAL.gamma,
                  surface="truncated"),
        reference=dict(
            how="GalerkinRod(CANONICAL, 64).equilibrium(eta).sigma recomputed in this process",
            sigma={str(e): ref[e] for e in ETAS},
            quoted={str(e): REFERENCE_QUOTED[e] for e in ETAS},
            quoted_source="Galerkin N = 128 and the first-integral route, agreeing to ~1e-11",
            max_diff_vs_quoted=quoted_diff),
        timing=f"best of >= {REPEAT} (up to {MAX_REPEAT} while under {BUDGET} s) in one process, "
               "construction included, BLAS on one thread",
        bvp_continuation=dict(steps=list(BVP_STEPS), first_guess="eta u_c, sigma_c + beta2 "
                              "eta^2/2", max_nodes=200_000, note=BVP_NOTE),
        ratio_definition="t_competitor / t_galerkin at equal error (>1: Galerkin faster); "
                         "log-time linearly interpolated against log-error on each method's "
                         "Pareto front; 'bound' = target above the method's coarsest error "
                         "(its fastest time used), None = target never reached",
        speed_ratio_at_equal_accuracy=ratios(rows, galerkin, comps),
        machine=dict(platform=platform.platform(), cpus=os.cpu_count(),
                     numpy=np.__version__, scipy=scipy.__version__,
                     python=platform.python_version()),
        rows=rows)
    os.makedirs(OUT, exist_ok=True)
    result["total_seconds"] = time.perf_counter() - t_start
    with open(os.path.join(OUT, "bench_branch_competitors.json"), "w") as fh:
        json.dump(result, fh, indent=2)
    plot(rows, os.path.join(OUT, "bench_branch_competitors.png"))
    for comp, by_gal in result["speed_ratio_at_equal_accuracy"].items():
        r = by_gal["galerkin_equilibria"]
        print(f"{comp:24s} / galerkin_equilibria: " + ", ".join(
            f"{k}: {v['ratio']:.2f} ({v['competitor'][0]}/{v['galerkin'][0]})"
            if v["ratio"] is not None else f"{k}: n/a" for k, v in r.items()))
    print(f"total {result['total_seconds']:.0f} s")


if __name__ == "__main__":
    main()
