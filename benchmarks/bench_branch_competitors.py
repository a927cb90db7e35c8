"""Work-precision: Galerkin vs what a user would write (solve_bvp, finite differences).

Two jobs on the canonical branch (eps, alpha, gamma) = (0.1, 0.2, 5), truncated
surface; the error of a run is the max over the job's amplitudes of
``|sigma - sigma_ref|``:

``points``  sigma at the four amplitudes eta = 0.02, 0.05, 0.08, 0.10;
``steps``   sigma at eta = 0.01, 0.02, ..., 0.1 (10 amplitudes: a coarse
            branch);
``branch``  sigma on the resolved branch eta = 0.0025, 0.005, ..., 0.1
            (40 amplitudes: what a bifurcation diagram or a shape sequence
            needs).

Every timing is side by side in this process, best of at least ``REPEAT``
(more for fast jobs, up to ``MAX_REPEAT`` while under ``BUDGET`` seconds per
row, see :func:`best_of`), construction included, BLAS on one thread, after
a warm-up (:func:`warm_up`: every Galerkin configuration once, then a
second of spinning, so that first-call costs and the CPU clock do not land
on the first rows).

Methods (one line each in the chart)
    * ``galerkin``: ``GalerkinRod(CANONICAL, N).equilibria(etas)``,
      the core install (numpy only): the branch series at the pitchfork
      (:mod:`galerkin_rod.series`) predicts every amplitude, one batched
      Newton corrects them all;
    * ``galerkin_march``: the same rod with ``method="march"`` (one bordered
      Newton solve per amplitude-march step) -- the ablation that shows what
      the series buys;
    * ``galerkin_branch`` (points job): ``rod.branch(eta_max=0.1)``
      (pseudo-arclength, events located); its error is the max over all
      traced points 0 < eta <= 0.1;
    * ``bvp_*``: :class:`benchmarks.competitors.solve_bvp_rod.BVPRod`, the
      Euler-Lagrange BVP for ``scipy.integrate.solve_bvp``, natural
      continuation through the job's amplitudes (each solve from the previous
      solution re-meshed onto a uniform ``n_nodes`` mesh), several ``tol``;
      ``bvp_fine_*`` (points job) continues in steps of 0.01 instead;
      variants with the analytic ``fun_jac`` or scipy's finite-difference
      Jacobian;
    * ``fd_banded``: ``FiniteDifferenceRod(CANONICAL, n_cells).equilibria(etas)``
      (one march, banded Newton, O(n) per solve);
    * ``fd_dense`` (points job): the FD rod through the protocol's dense
      bordered Newton, small grids only.

Reference: ``GalerkinRod(CANONICAL, 64).equilibria(etas, method="march")``
recomputed here to full digits (the march, not the series path being
timed); at the four points it matches Galerkin N = 128 and the first-integral
route (agreeing to ~1e-11, quoted to 11 decimals in ``REFERENCE_QUOTED``).

Speed ratio at equal accuracy: t_competitor / t_galerkin (> 1: Galerkin is
faster) at 1e-4, 1e-6, 1e-8 and 1e-10, by linear interpolation of log(time)
against log(error) on each method's Pareto front (the points that are more
accurate than every faster point).  A target above a method's coarsest
error uses its fastest time (an upper bound on its time, flagged
``"bound"``); a target below its finest error gives ``None``.

Writes ``benchmarks/results/bench_branch_competitors.json`` and ``.png``.
Run from the repository root (about 3 minutes on 2 shared cores)::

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
    from galerkin_rod.rods import FiniteDifferenceRod
except ImportError:  # pragma: no cover - the FD module is optional here
    FiniteDifferenceRod = None

JOBS = {
    "points": (0.02, 0.05, 0.08, 0.10),
    "steps": tuple(round(0.01 * k, 12) for k in range(1, 11)),
    "branch": tuple(round(0.0025 * k, 12) for k in range(1, 41)),
}
#: natural-continuation steps of the solve_bvp user who steps by 0.01 (points job)
BVP_FINE_STEPS = tuple(round(0.01 * k, 12) for k in range(1, 11))
REFERENCE_QUOTED = {0.02: 0.27001545654, 0.05: 0.26642543914, 0.08: 0.25967732072,
                    0.10: 0.25314521438}
REPEAT = 3
BUDGET = 0.6
MAX_REPEAT = 200
TARGETS = (1e-4, 1e-6, 1e-8, 1e-10)
BVP_TOLS = (1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9)
BVP_VARIANTS = {  # job -> (label, analytic_jacobian, n_nodes, steps, tols); steps None = the job's
    "points": (("bvp_jac_n51", True, 51, None, BVP_TOLS + (1e-10,)),
               ("bvp_jac_n21", True, 21, None, BVP_TOLS),
               ("bvp_fdjac_n51", False, 51, None, BVP_TOLS),
               ("bvp_fine_jac_n51", True, 51, BVP_FINE_STEPS, BVP_TOLS)),
    "steps": (("bvp_jac_n51", True, 51, None, BVP_TOLS),
              ("bvp_jac_n21", True, 21, None, BVP_TOLS[:6])),
    "branch": (("bvp_jac_n51", True, 51, None, BVP_TOLS[:7]),
               ("bvp_jac_n21", True, 21, None, BVP_TOLS[:5])),
}
GALERKIN_NS = (4, 5, 6, 7, 8, 10, 12, 16, 20, 24, 32, 40, 48)
GALERKIN_MARCH_NS = (6, 8, 16, 24, 32, 48)
FD_DENSE_CELLS = (16, 32, 64, 128)
FD_BANDED_CELLS = {"points": (64, 128, 256, 512, 1024, 2048, 4096, 8192, 16384),
                   "steps": (64, 128, 256, 512, 1024, 2048, 4096, 8192, 16384),
                   "branch": (64, 128, 256, 512, 1024, 2048, 4096, 8192, 16384)}
OUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "results")


def best_of(fn, repeat=REPEAT, budget=BUDGET, max_repeat=MAX_REPEAT):
    """:func:`_timing.best_of` with this script's defaults."""
    return _best_of(fn, repeat=repeat, budget=budget, max_repeat=max_repeat)


# -- the timed jobs (construction included) -----------------------------------------
@single_threaded_blas
def job_bvp(etas, steps, tol, jac, n_nodes):
    br = BVPRod(CANONICAL, analytic_jacobian=jac).branch(steps or etas, tol=tol, n_nodes=n_nodes,
                                                        remesh=True)
    return np.array([br.sigma_at(e) for e in etas]), max(pt.n_nodes for pt in br.points)


def job_galerkin(etas, n, method="series"):
    rod = GalerkinRod(CANONICAL, n)
    return np.array([q.sigma for q in rod.equilibria(etas, method=method)])


def job_galerkin_branch(n):
    return GalerkinRod(CANONICAL, n).branch(eta_max=0.1)


@single_threaded_blas
def job_fd_dense(etas, n):
    fd = FiniteDifferenceRod(CANONICAL, n)
    return np.array([solve_equilibrium(fd, e).sigma for e in etas])


def job_fd_banded(etas, n):
    return np.array([q.sigma for q in FiniteDifferenceRod(CANONICAL, n).equilibria(etas)])


# -- measurement ------------------------------------------------------------------------
def measure(job, etas, ref, ref_rod):
    rows = []

    def add(method, settings, seconds, err, **extra):
        rows.append(dict(job=job, method=method, settings=settings, seconds=seconds, error=err,
                         **extra))
        print(f"{job:6s} {method:18s} {json.dumps(settings):52s} {seconds * 1e3:9.2f} ms  "
              f"err {err:.2e}", flush=True)

    def error(sig):
        return float(np.max(np.abs(sig - ref)))

    for n in GALERKIN_NS:
        t, sig = best_of(lambda: job_galerkin(etas, n))
        add("galerkin", dict(n_modes=n), t, error(sig))
    for n in GALERKIN_MARCH_NS:
        t, sig = best_of(lambda: job_galerkin(etas, n, "march"))
        add("galerkin_march", dict(n_modes=n), t, error(sig))
    if job == "points":
        for n in GALERKIN_MARCH_NS:
            t, br = best_of(lambda: job_galerkin_branch(n))
            pts = [(e, s) for e, s in zip(br.eta, br.sigma) if 0.0 < e <= 0.1 + 1e-12]
            err = max(abs(s - ref_rod.equilibrium(e, method="march").sigma) for e, s in pts)
            add("galerkin_branch", dict(n_modes=n), t, err, points=len(pts))
    for label, jac, n0, steps, tols in BVP_VARIANTS[job]:
        for tol in tols:
            t, (sig, nodes) = best_of(lambda: job_bvp(etas, steps, tol, jac, n0))
            add(label, dict(tol=tol, analytic_jacobian=jac, n_nodes=n0,
                            steps=len(steps or etas)), t, error(sig), max_final_nodes=nodes)
    if FiniteDifferenceRod is not None:
        if job == "points":
            for n in FD_DENSE_CELLS:
                t, sig = best_of(lambda: job_fd_dense(etas, n))
                add("fd_dense", dict(n_cells=n), t, error(sig))
        for n in FD_BANDED_CELLS[job]:
            t, sig = best_of(lambda: job_fd_banded(etas, n))
            add("fd_banded", dict(n_cells=n), t, error(sig))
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
    styles = {"galerkin": ("C0", "o", "-"),
              "galerkin_march": ("C0", "s", "--"),
              "galerkin_branch": ("C0", "^", ":"), "fd_banded": ("C2", "o", "-"),
              "fd_dense": ("C2", "s", "--"), "bvp_jac_n51": ("C3", "o", "-"),
              "bvp_jac_n21": ("C3", "s", "--"), "bvp_fdjac_n51": ("C1", "o", "-"),
              "bvp_fine_jac_n51": ("C4", "x", ":")}
    titles = {"points": "sigma at eta = 0.02, 0.05, 0.08, 0.1",
              "steps": "branch in steps d eta = 0.01 (10 amplitudes)",
              "branch": "branch resolved to d eta = 0.0025 (40 amplitudes)"}
    fig, axes = plt.subplots(1, 3, figsize=(19, 5.6))
    for ax, job in zip(axes, JOBS):
        sel_job = [r for r in rows if r["job"] == job]
        for method in dict.fromkeys(r["method"] for r in sel_job):
            sel = [r for r in sel_job if r["method"] == method]
            c, m, ls = styles.get(method, ("k", ".", "-"))
            ax.loglog([r["seconds"] for r in sel], [max(r["error"], 1e-16) for r in sel],
                      color=c, marker=m, ls=ls, label=method, ms=4)
        for target in TARGETS:
            ax.axhline(target, color="gray", lw=0.5, ls=":")
        ratio = RATIOS.get(job, {})
        lines = []
        for comp in ("bvp_jac_n51", "fd_banded"):
            for gal in ("galerkin",):
                r = ratio.get(comp, {}).get(gal, {})
                if not r:
                    continue
                txt = ", ".join(f"{k}: {v['ratio']:.0f}x" if v["ratio"] else f"{k}: -"
                                for k, v in r.items())
                lines.append(f"{comp} / {gal}: {txt}")
        ax.text(0.02, 0.02, "\n".join(lines), transform=ax.transAxes, fontsize=7,
                va="bottom")
        ax.set_xlabel("wall time, construction included, best of >= 3 [s]")
        ax.set_ylabel("max |sigma - sigma_ref| over the job's amplitudes")
        ax.set_title(f"{titles[job]}\nreference: Galerkin N = 64 (march)", fontsize=9)
        ax.legend(fontsize=7, loc="upper right")
    fig.suptitle("Canonical branch to eta = 0.1: Galerkin vs solve_bvp vs finite differences")
    fig.tight_layout()
    fig.savefig(path, dpi=120)


RATIOS = {}


def warm_up(seconds=1.0):
    """Run the Galerkin jobs once per configuration (first-call costs: basis tables) and spin for ``seconds`` so that the CPU clock is up before the first timing."""
    for etas in JOBS.values():
        for n in GALERKIN_NS:
            job_galerkin(etas, n)
    end = time.perf_counter() + seconds
    while time.perf_counter() < end:
        job_galerkin(JOBS["points"], 8)


def main():
    t_start = time.perf_counter()
    warm_up()
    ref_rod = GalerkinRod(CANONICAL, 64)
    rows, refs = [], {}
    for job, etas in JOBS.items():
        ref = np.array([q.sigma for q in ref_rod.equilibria(etas, method="march")])
        refs[job] = ref
        if job == "points":
            quoted_diff = max(abs(s - REFERENCE_QUOTED[e]) for e, s in zip(etas, ref))
            print(f"reference (Galerkin N=64) vs quoted 11-digit values: max diff {quoted_diff:.1e}")
        rows += measure(job, etas, ref, ref_rod)
    for job in JOBS:
        sel = [r for r in rows if r["job"] == job]
        comps = [v[0] for v in BVP_VARIANTS[job]] + ["galerkin_march"]
        if FiniteDifferenceRod is not None:
            comps += ["fd_dense", "fd_banded"] if job == "points" else ["fd_banded"]
        gals = ["galerkin"]
        RATIOS[job] = ratios(sel, gals, comps)
    result = dict(
        what="work-precision of the canonical branch to eta = 0.1; jobs: 'points' = sigma at "
             "eta = 0.02, 0.05, 0.08, 0.10, 'steps' = sigma at eta = 0.01 k, k = 1..10, "
             "'branch' = sigma at eta = 0.0025 k, k = 1..40; "
             "error = max over the job's amplitudes of |sigma - sigma_ref|",
        jobs={k: list(v) for k, v in JOBS.items()},
        case=dict(eps=CANONICAL.eps, alpha=CANONICAL.alpha, gamma=CANONICAL.gamma,
                  surface="truncated"),
        reference=dict(
            how="GalerkinRod(CANONICAL, 64).equilibria(etas, method='march') recomputed here",
            sigma={job: {str(e): float(s) for e, s in zip(JOBS[job], refs[job])} for job in JOBS},
            quoted={str(e): REFERENCE_QUOTED[e] for e in JOBS["points"]},
            quoted_source="Galerkin N = 128 and the first-integral route, agreeing to ~1e-11",
            max_diff_vs_quoted=quoted_diff),
        timing=f"best of >= {REPEAT} (up to {MAX_REPEAT} while under {BUDGET} s) in one process, "
               "construction included, BLAS on one thread",
        bvp_continuation=dict(first_guess="eta u_c, sigma_c + beta2 eta^2/2", remesh=True,
                              fine_steps=list(BVP_FINE_STEPS)),
        ratio_definition="t_competitor / t_galerkin at equal error (>1: Galerkin faster); "
                         "log-time linearly interpolated against log-error on each method's "
                         "Pareto front; 'bound' = target above the method's coarsest error "
                         "(its fastest time used), None = target never reached",
        speed_ratio_at_equal_accuracy=RATIOS,
        machine=dict(platform=platform.platform(), cpus=os.cpu_count(),
                     numpy=np.__version__, scipy=scipy.__version__,
                     python=platform.python_version()),
        rows=rows)
    os.makedirs(OUT, exist_ok=True)
    result["total_seconds"] = time.perf_counter() - t_start
    with open(os.path.join(OUT, "bench_branch_competitors.json"), "w") as fh:
        json.dump(result, fh, indent=2)
    plot(rows, os.path.join(OUT, "bench_branch_competitors.png"))
    for job, by_comp in RATIOS.items():
        for comp, by_gal in by_comp.items():
            for gal, r in by_gal.items():
                print(f"{job:6s} {comp:18s} / {gal:13s}: " + ", ".join(
                    f"{k}: {v['ratio']:.1f} ({v['competitor'][0]}/{v['galerkin'][0]})"
                    if v["ratio"] is not None else f"{k}: n/a" for k, v in r.items()))
    print(f"total {result['total_seconds']:.0f} s")


if __name__ == "__main__":
    main()
