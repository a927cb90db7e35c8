"""Work-precision: finite differences vs Fourier-Galerkin on the canonical branch.

Canonical case (eps, alpha, gamma) = (0.1, 0.2, 5), truncated surface.  All
timings side by side in this process, best of ``REPEAT`` (construction of
the discretization, its sigma_c, critical vector and pitchfork predictor
included), BLAS on one thread.

Branch (sigma at eta = 0.02, 0.05, 0.08, 0.10)
    * ``galerkin``: ``GalerkinRod(CANONICAL, N).equilibria(etas)``, the
      library default: the branch series at the pitchfork predicts the four
      amplitudes and one batched Newton corrects them
      (:func:`galerkin_rod.equilibrium.series_equilibria`);
    * ``fd_dense``: ``FiniteDifferenceRod(CANONICAL, n)`` and
      :func:`galerkin_rod.equilibrium.march_equilibria` (pitchfork predictor,
      steps of <= 0.03 in eta, the protocol's dense bordered Newton: what the
      protocol gives any discretization);
    * ``fd_banded``: same march with the banded bordered Newton
      (``FiniteDifferenceRod.equilibria``, O(n) per iteration);
    * ``fd_richardson``: Richardson extrapolation (orders 2, 4) of the
      ``fd_banded`` sigmas on grids n, 2n, 4n; its time is the sum of the
      three runs;
    * ``trace_galerkin`` / ``trace_fd``: ``trace_branch(d, eta_max=0.1)``
      (events located, dense linear algebra incl. an ``eigvalsh`` per point);
      error of sigma at its last point, eta = 0.1 exactly.
    Error = max over the four amplitudes of |sigma - reference|, reference
    values from Galerkin N = 128 and the first-integral route, which agree
    to ~1e-11 (``REFERENCE``).
sigma_c
    closed form (eq. (sigmac), scalar and vectorised per point), Galerkin
    pencil (exact for any N), FD pencil (dense / banded) and its Richardson
    extrapolation on n, 2n, 4n.

Writes ``benchmarks/results/bench_fd_vs_galerkin.json`` and ``.png``; the
JSON holds the speed ratio FD / Galerkin at equal accuracy (1e-4, 1e-6,
1e-8): the smallest measured time of each method whose error is below the
target.

Run from the repository root (about 5 minutes on 2 cores)::

    python benchmarks/bench_fd_vs_galerkin.py
"""
from __future__ import annotations

from _timing import best_of as _best_of  # noqa: E402
import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import json  # noqa: E402
import pathlib  # noqa: E402
import platform  # noqa: E402
import sys  # noqa: E402

import numpy as np  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from galerkin_rod import CANONICAL, ContinuationSettings, GalerkinRod, sigma_c, trace_branch  # noqa: E402
from galerkin_rod.finite_differences import richardson  # noqa: E402
from galerkin_rod.rods import FiniteDifferenceRod  # noqa: E402

OUT = ROOT / "benchmarks" / "results"
REPEAT = 3
ETAS = (0.02, 0.05, 0.08, 0.10)
#: sigma(eta) on the canonical branch: Galerkin N = 128 and first integrals agree to ~1e-11
REFERENCE = {0.02: 0.27001545654, 0.05: 0.26642543914, 0.08: 0.25967732072, 0.10: 0.25314521438}
REF_NOTE = ("Galerkin N=128 and the first-integral route (eqs. (M), (C)) agreeing to ~1e-11; "
            "given to 11 decimals, so errors below ~1e-11 are not resolved")
SIGMA_C_REF = 0.2706988912966845
GALERKIN_N = (2, 3, 4, 6, 8, 12, 16, 24, 32, 48)
FD_DENSE_N = (16, 32, 64, 128, 256, 512, 1024)
FD_BANDED_N = (16, 32, 64, 128, 256, 512, 1024, 2048, 4096, 8192, 16384)
TRACE_GALERKIN_N = (8, 12, 16, 24, 32)
TRACE_FD_N = (32, 64, 128, 256)
PENCIL_FD_DENSE_N = (16, 32, 64, 128, 256, 512, 1024)
PENCIL_FD_BANDED_N = (16, 32, 64, 128, 256, 512, 1024, 2048, 4096, 8192, 16384)
TARGETS = (1e-4, 1e-6, 1e-8)


def best_of(fn, repeat=REPEAT, budget=1.0, max_repeat=10):
    """:func:`_timing.best_of` with this script's defaults."""
    return _best_of(fn, repeat=repeat, budget=budget, max_repeat=max_repeat)


def branch_error(sigmas):
    return float(max(abs(s - REFERENCE[e]) for e, s in zip(ETAS, sigmas)))


def run_galerkin(n):
    t, eqs = best_of(lambda: GalerkinRod(CANONICAL, n).equilibria(ETAS))
    sig = [e.sigma for e in eqs]
    return dict(method="galerkin", n_modes=n, size=4 * n, seconds=t, sigma=sig, error=branch_error(sig))


def run_fd(n, solver):
    t, eqs = best_of(lambda: FiniteDifferenceRod(CANONICAL, n).equilibria(ETAS, solver=solver))
    sig = [e.sigma for e in eqs]
    return dict(method=f"fd_{solver}", n_cells=n, size=2 * (n - 1), seconds=t, sigma=sig,
                error=branch_error(sig))


def richardson_rows(rows, key="sigma", ref=None):
    """Richardson on consecutive triples (n, 2n, 4n) of FD rows; time = sum of the three."""
    out = []
    by_n = {r["n_cells"]: r for r in rows}
    for n in sorted(by_n):
        trio = [by_n.get(n * k) for k in (1, 2, 4)]
        if None in trio:
            continue
        hs = [1.0 / r["n_cells"] for r in trio]
        if key == "sigma":
            vals = [richardson([r["sigma"][i] for r in trio], hs) for i in range(len(ETAS))]
            err = branch_error(vals)
        else:
            vals = richardson([r[key] for r in trio], hs)
            err = abs(vals - ref)
        out.append(dict(method="fd_richardson", n_cells=[r["n_cells"] for r in trio],
                        seconds=sum(r["seconds"] for r in trio), value=vals, error=float(err)))
    return out


def run_trace(d_factory, label, n):
    settings = ContinuationSettings(eta_max=0.1)
    t, br = best_of(lambda: trace_branch(d_factory(), settings))
    assert br.status == "completed" and abs(br.eta[-1] - 0.1) < 1e-14, br.stop_reason
    crease = br.events_of("crease")
    return dict(method=label, n=n, seconds=t, points=len(br), sigma_at_0p1=float(br.sigma[-1]),
                error=abs(float(br.sigma[-1]) - REFERENCE[0.10]),
                crease_eta=crease[0].eta if crease else None)


def sigma_c_rows():
    rows = []
    p = CANONICAL.as_tuple()
    t, v = best_of(lambda: float(sigma_c(*p)), repeat=200, max_repeat=200)
    rows.append(dict(method="closed_form_scalar", seconds=t, value=v, error=abs(v - SIGMA_C_REF)))
    rng = np.random.default_rng(0)
    m = 100_000
    E, A, G = rng.uniform(0.02, 0.3, m), rng.uniform(0, 1, m), rng.uniform(0.3, 20, m)
    t, _ = best_of(lambda: sigma_c(E, A, G), repeat=5)
    rows.append(dict(method="closed_form_vectorised", points=m, seconds=t / m, seconds_total=t,
                     note="time per parameter point"))
    for n in (1, 2, 4, 16):
        t, v = best_of(lambda: GalerkinRod(CANONICAL, n).sigma_c())
        rows.append(dict(method="galerkin_pencil", n_modes=n, seconds=t, value=v, error=abs(v - SIGMA_C_REF)))
    for method, ns in (("dense", PENCIL_FD_DENSE_N), ("banded", PENCIL_FD_BANDED_N)):
        fd = []
        for n in ns:
            t, v = best_of(lambda: FiniteDifferenceRod(CANONICAL, n).critical_point(method).sigma_c)
            fd.append(dict(method=f"fd_pencil_{method}", n_cells=n, seconds=t, value=v,
                           error=abs(v - SIGMA_C_REF)))
        rows += fd
        if method == "banded":
            rows += [dict(r, method="fd_pencil_richardson") for r in
                     richardson_rows(fd, key="value", ref=SIGMA_C_REF)]
    return rows


def frontier_time(rows, method, target):
    ok = [r["seconds"] for r in rows if r["method"] == method and r["error"] <= target]
    return min(ok) if ok else None


def ratios(rows, base, others):
    out = {}
    for target in TARGETS:
        tb = frontier_time(rows, base, target)
        entry = {base + "_seconds": tb}
        for m in others:
            t = frontier_time(rows, m, target)
            entry[m + "_seconds"] = t
            entry[m + "_over_" + base] = (t / tb) if (t is not None and tb is not None) else None
        out[f"{target:g}"] = entry
    return out


def plot(branch, pencil, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 2, figsize=(13, 5))
    floor = 1e-13
    styles = {"galerkin": ("o-", "Galerkin (dense Newton), N"), "fd_dense": ("s-", "FD, dense Newton"),
              "fd_banded": ("^-", "FD, banded Newton"), "fd_richardson": ("v--", "FD banded + Richardson (n,2n,4n)"),
              "trace_galerkin": ("o:", "trace_branch Galerkin (err at 0.1)"),
              "trace_fd": ("s:", "trace_branch FD (err at 0.1)")}
    ax = axes[0]
    for m, (st, label) in styles.items():
        rs = [r for r in branch if r["method"] == m]
        if rs:
            ax.loglog([r["seconds"] for r in rs], [max(r["error"], floor) for r in rs], st, label=label)
    for target in TARGETS:
        ax.axhline(target, color="gray", lw=0.5)
    ax.set_xlabel("wall time [s] (best of >= %d, incl. set-up)" % REPEAT)
    ax.set_ylabel("max |sigma - ref| at eta = 0.02, 0.05, 0.08, 0.1")
    ax.set_title("canonical branch to eta = 0.1")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    ax = axes[1]
    for m, st in (("galerkin_pencil", "o"), ("fd_pencil_dense", "s-"), ("fd_pencil_banded", "^-"),
                  ("fd_pencil_richardson", "v--"), ("closed_form_scalar", "*")):
        rs = [r for r in pencil if r["method"] == m]
        ax.loglog([r["seconds"] for r in rs], [max(r["error"], floor) for r in rs], st, label=m, ms=8)
    ax.set_xlabel("wall time [s]")
    ax.set_ylabel("|sigma_c - 0.2706988912966845| (floored at 1e-13)")
    ax.set_title("sigma_c")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def main():
    OUT.mkdir(parents=True, exist_ok=True)
    branch = []
    for n in GALERKIN_N:
        branch.append(run_galerkin(n))
        print(f"galerkin N={n:3d}: {branch[-1]['seconds']:.3f} s  err {branch[-1]['error']:.2e}", flush=True)
    banded = []
    for n in FD_BANDED_N:
        banded.append(run_fd(n, "banded"))
        print(f"fd banded n={n:6d}: {banded[-1]['seconds']:.3f} s  err {banded[-1]['error']:.2e}", flush=True)
    branch += banded
    for n in FD_DENSE_N:
        branch.append(run_fd(n, "dense"))
        print(f"fd dense  n={n:6d}: {branch[-1]['seconds']:.3f} s  err {branch[-1]['error']:.2e}", flush=True)
    branch += richardson_rows(banded)
    for n in TRACE_GALERKIN_N:
        branch.append(run_trace(lambda: GalerkinRod(CANONICAL, n), "trace_galerkin", n))
        print(f"trace galerkin N={n}: {branch[-1]['seconds']:.3f} s err {branch[-1]['error']:.2e}", flush=True)
    for n in TRACE_FD_N:
        branch.append(run_trace(lambda: FiniteDifferenceRod(CANONICAL, n), "trace_fd", n))
        print(f"trace fd n={n}: {branch[-1]['seconds']:.3f} s err {branch[-1]['error']:.2e}", flush=True)
    pencil = sigma_c_rows()
    for r in pencil:
        size = str(r.get("n_modes", r.get("n_cells", "")))
        print(f"sigma_c {r['method']:24s} {size:>20} {r['seconds']:.2e} s  "
              f"err {r.get('error', float('nan')):.2e}", flush=True)
    result = {
        "what": "work-precision of FiniteDifferenceRod vs GalerkinRod on the canonical branch and sigma_c",
        "case": {"eps": CANONICAL.eps, "alpha": CANONICAL.alpha, "gamma": CANONICAL.gamma,
                 "surface": "truncated"},
        "reference": {"sigma": {str(k): v for k, v in REFERENCE.items()}, "source": REF_NOTE,
                      "sigma_c": SIGMA_C_REF,
                      "sigma_c_source": "eq. (sigmac); the Galerkin pencil reproduces it to rounding"},
        "timing": f"best of >= {REPEAT} (up to 10 for runs under 1 s in total) in one process, wall clock, OPENBLAS_NUM_THREADS="
                  f"{os.environ.get('OPENBLAS_NUM_THREADS')}, set-up (sigma_c, critical vector, "
                  "pitchfork predictor) included",
        "march": "FD: march_equilibria, pitchfork predictor, then steps of <= 0.03 in eta with a "
                 "secant predictor through eta = 0.02, 0.05, 0.08, 0.1; Newton tol 1e-10 + polish. "
                 "Galerkin: series_equilibria (branch series predictor, batched Newton, tol 1e-10 "
                 "+ polish)",
        "machine": {"platform": platform.platform(), "cpus": os.cpu_count(),
                    "python": platform.python_version(), "numpy": np.__version__},
        "branch_rows": branch,
        "sigma_c_rows": pencil,
        "speed_ratio_branch_at_equal_accuracy": ratios(
            branch, "galerkin", ["fd_dense", "fd_banded", "fd_richardson"]),
        "speed_ratio_trace_branch_at_equal_accuracy": ratios(branch, "trace_galerkin", ["trace_fd"]),
        "speed_ratio_sigma_c_at_equal_accuracy": ratios(
            pencil, "galerkin_pencil", ["fd_pencil_dense", "fd_pencil_banded", "fd_pencil_richardson"]),
        "ratio_definition": "smallest measured time of each method with error <= target, divided by "
                            "the Galerkin one; None where a method never reached the target",
    }
    (OUT / "bench_fd_vs_galerkin.json").write_text(json.dumps(result, indent=2))
    plot(branch, pencil, OUT / "bench_fd_vs_galerkin.png")
    print(json.dumps(result["speed_ratio_branch_at_equal_accuracy"], indent=1))
    print(json.dumps(result["speed_ratio_trace_branch_at_equal_accuracy"], indent=1))
    print(json.dumps(result["speed_ratio_sigma_c_at_equal_accuracy"], indent=1))


if __name__ == "__main__":
    main()
