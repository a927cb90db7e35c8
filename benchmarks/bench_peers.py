"""The real peers: galerkin_rod vs AUTO-07p vs pacopy 0.1.2 on the canonical job (issue 12, item 5).

Canonical case (eps, alpha, gamma) = (0.1, 0.2, 5), truncated surface (eq. (wtot)).

Jobs
    ``branch``  trivial branch, branch point, folded half-branch to its end
                (loss of ellipticity);
    ``4``       sigma at the amplitudes eta = 0.02, 0.05, 0.08, 0.1;
    ``40``      sigma at eta = 0.0025, 0.005, ..., 0.1 (``linspace(0.0025, 0.1, 40)``).

Tools
    ``ours``        the public API only: ``GalerkinRod(p).branch()`` and
                    ``GalerkinRod(p).equilibria(etas)``, default N and
                    settings, construction included;
    ``auto``        AUTO-07p through its own Python driver
                    (``peers/auto_driver.py``, problem ``peers/auto_rod/``):
                    run 1 the trivial branch with branch-point detection, run
                    2 branch switching (ISW = -1) to the end ("MX") or, for
                    the amplitude jobs, with user points UZR at the etas and
                    UZSTOP at the last; constants NTST = 50, NCOL = 4,
                    EPSL = EPSU = 1e-7, EPSS = 1e-5 (``baseline``);
    ``auto_tight``  the same with EPSS = 1e-7 (user points located to 1e-12;
                    a finer NTST or tighter EPSL/EPSU loses or misplaces the
                    branch point, see ``auto_settings_scan`` in the JSON);
    ``auto_exe``    the baseline constants, ``rod.exe`` run by subprocess
                    (the Fortran alone plus process start), warm only;
    ``pacopy``      pacopy 0.1.2 Euler-Newton on ``GalerkinRod.gradient``,
                    ``hessian``, ``gradient_sigma``, seeded from
                    ``GalerkinRod.series()`` (``peers/pacopy_rod.py``);
                    step <= 0.02; ``pacopy_fine`` step <= 0.005 (warm only).

Timing: ``--rounds`` interleaved rounds (the order of the tools rotates
every round).  ``warm``: in a long-lived session process of that tool alone
(``--serve``), after a warm-up call, the median of 3 calls per round; ``fresh``: one new Python process per round (interpreter
start, imports and the first call: what a one-off script pays).  Reported:
the median over rounds and the min-max spread; ratios are per round (the
peer and ours measured back to back) and then the median and spread of
those.  AUTO runs with OMP_NUM_THREADS=1; ours and pacopy in the caller's
environment.

Accuracy
    amplitude jobs: max over the etas of |sigma - sigma_ref(eta)|, sigma_ref
    from ``GalerkinRod(p, 128).equilibria(etas, method="march")`` (computed
    once and cached in the JSON, cross-checked against
    ``FirstIntegralRod(p, n_nodes=1024).walk(etas)``); for AUTO also the
    error on the branch at the amplitude AUTO actually located;
    branch job: the end point against the continuum limit
    (eta_e, sigma_e) of ``validation/results/continuum_end.json`` (error
    = max(|d eta|, |d sigma|); that reference's own error bar is quoted),
    and the branch point against sigma_c.

A peer that is not installed is skipped with a message (AUTO:
``GALERKIN_ROD_AUTO_DIR``, default ``/work/scratch/auto``; pacopy: importable
as version 0.1.2).  Nothing in ``tests/`` uses the peers.

Writes ``benchmarks/results/peers.json``, ``peers.png`` and the section
"The real peers" of ``benchmarks/README.md``.  Run from the repository root::

    python benchmarks/bench_peers.py --rounds 5      # full run (about 5 minutes)
    python benchmarks/bench_peers.py --quick         # one round, a few tools, nothing committed
    python benchmarks/bench_peers.py --readme        # README section from the JSON only
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
OUT = os.path.join(HERE, "results")
README = os.path.join(HERE, "README.md")
for _p in (ROOT, HERE):
    if _p not in sys.path:
        sys.path.insert(0, _p)

CASE = dict(eps=0.1, alpha=0.2, gamma=5.0)
ETAS = {"4": [0.02, 0.05, 0.08, 0.1], "40": [round(0.0025 * k, 12) for k in range(1, 41)]}
JOBS = ("branch", "4", "40")
WARM_TOOLS = ("ours", "ours_nojit", "auto", "auto_tight", "auto_exe", "pacopy", "pacopy_fine")
FRESH_TOOLS = ("ours", "ours_nojit", "auto", "pacopy")
QUICK_WARM, QUICK_FRESH = ("ours", "auto", "pacopy"), ("ours", "auto", "pacopy")
WARM_CALLS = 3
#: AUTO constants tried once each (exe) to record where the branch point survives
AUTO_SCAN = {
    "NTST=50 EPSL=EPSU=1e-7 EPSS=1e-5": dict(NTST=50, EPSL=1e-7, EPSU=1e-7, EPSS=1e-5),
    "NTST=50 EPSL=EPSU=1e-7 EPSS=1e-7": dict(NTST=50, EPSL=1e-7, EPSU=1e-7, EPSS=1e-7),
    "NTST=50 EPSL=EPSU=1e-9 EPSS=1e-5": dict(NTST=50, EPSL=1e-9, EPSU=1e-9, EPSS=1e-5),
    "NTST=100 EPSL=EPSU=1e-9 EPSS=1e-6": dict(NTST=100, EPSL=1e-9, EPSU=1e-9, EPSS=1e-6),
    "NTST=200 EPSL=EPSU=1e-10 EPSS=1e-5": dict(NTST=200, EPSL=1e-10, EPSU=1e-10, EPSS=1e-5),
    "NTST=200 EPSL=EPSU=1e-10 EPSS=1e-8": dict(NTST=200, EPSL=1e-10, EPSU=1e-10, EPSS=1e-8),
}
BUILD = {
    "auto": ["fetch github:auto-07p/auto-07p, git clone it into /work/scratch/auto",
             "apt-get update && apt-get install -y gfortran",
             "cd /work/scratch/auto && ./configure --disable-plaut --disable-plaut04 "
             "--disable-gui && make",
             "the benchmark copies benchmarks/peers/auto_rod/ into a scratch run directory and "
             "builds rod.exe there with make -f $AUTO_DIR/cmds/cmds.make EQUATION_NAME=rod"],
    "pacopy": ["fetch github:nschloe/pacopy (sigma-py/pacopy now holds only a README), "
               "git clone it into /work/scratch/pacopy",
               "cd /work/scratch/pacopy && git checkout v0.1.2   # MIT; v0.1.3 is GPL-3",
               "/work/venv/bin/pip install --no-deps /work/scratch/pacopy"],
}


# -- the jobs (one call = one user job) ---------------------------------------------------
def _params():
    import galerkin_rod as gr
    return gr.Params(**CASE)


def run_job(tool, job, run_dir=None):
    """One job of one tool; a JSON-able dict (sigma at the etas, or the end point)."""
    etas = None if job == "branch" else ETAS[job]
    if tool in ("ours", "ours_nojit"):
        import galerkin_rod as gr
        rod = gr.GalerkinRod(_params(), **({"compiled": False} if tool == "ours_nojit" else {}))
        if etas is None:
            return _ours_branch(rod.branch())
        return dict(sigma=[float(q.sigma) for q in rod.equilibria(etas)])
    if tool.startswith("auto"):
        from peers import auto_driver as ad
        settings = "tight" if tool == "auto_tight" else "baseline"
        run = ad.run_exe if tool == "auto_exe" else ad.run_python
        r = run(run_dir, etas, settings)
        out = dict(branch_point=r["branch_point"], end=r["end"], steps=r["steps"])
        if etas is not None:
            out["eta_located"] = [p["eta"] for p in r["points"]]
            out["sigma"] = [p["sigma"] for p in r["points"]]
        return out
    if tool.startswith("pacopy"):
        from peers import pacopy_rod
        return pacopy_rod.job(_params(), job, etas, "fine" if tool == "pacopy_fine" else "baseline")
    raise ValueError(f"tool = {tool!r}: expected one of {WARM_TOOLS}")


def _ours_branch(b):
    """End point and branch point of a galerkin_rod Branch (public attributes only).

    The end point is the continuum end of the branch (the 'ellipticity' event
    with ``discrete=False``), else the event the branch stopped at.
    """
    ev = list(b.events)
    cont = [e for e in ev if e.kind == "ellipticity" and not getattr(e, "discrete", True)]
    stop = [e for e in ev if e.kind == "ellipticity"] or [e for e in ev if e.kind == "stop"]
    end = cont[-1] if cont else (stop[-1] if stop else None)
    bif = [e for e in ev if e.kind == "bifurcation"]
    pt = lambda e: None if e is None else dict(type=e.kind, eta=float(e.eta), sigma=float(e.sigma))
    return dict(end=pt(end), branch_point=pt(bif[0] if bif else None), status=b.status,
                stop_reason=b.stop_reason, steps=len(b))


def _serve(tool, run_dir):
    """``--serve``: a warm session of one tool; one job name per stdin line, one reply each."""
    for line in sys.stdin:
        job = line.strip()
        if not job:
            break
        dt, out = _warm(tool, job, run_dir)
        sys.stdout.write("\nPEERS_RESULT " + json.dumps(dict(seconds=dt, out=out)) + "\n")
        sys.stdout.flush()


class _Session:
    """A long-lived process of one tool (its warm session), so that no tool is timed inside a
    process that another tool has filled (numba, BLAS threads, a large heap for the GC)."""

    def __init__(self, tool, run_dir, env):
        self.tool = tool
        self.p = subprocess.Popen([sys.executable, os.path.abspath(__file__), "--serve", tool,
                                   "--run-dir", run_dir or ""], stdin=subprocess.PIPE,
                                  stdout=subprocess.PIPE, text=True, env=env, cwd=ROOT)

    def call(self, job):
        self.p.stdin.write(job + "\n")
        self.p.stdin.flush()
        for line in self.p.stdout:
            if line.startswith("PEERS_RESULT "):
                d = json.loads(line[len("PEERS_RESULT "):])
                return d["seconds"], d["out"]
        raise RuntimeError(f"the warm session of {self.tool} ended (exit {self.p.wait()})")

    def close(self):
        self.p.stdin.close()
        self.p.wait()


def _worker(tool, job, run_dir):
    """``--worker``: one job in this (fresh) process; prints one JSON line."""
    t = time.perf_counter()
    out = run_job(tool, job, run_dir)
    out["inner_seconds"] = time.perf_counter() - t
    sys.stdout.write("\nPEERS_RESULT " + json.dumps(out) + "\n")


# -- measurement ---------------------------------------------------------------------------
def _fresh(tool, job, run_dir, env):
    t = time.perf_counter()
    p = subprocess.run([sys.executable, os.path.abspath(__file__), "--worker", tool, job,
                        "--run-dir", run_dir or ""], capture_output=True, text=True, env=env,
                       cwd=ROOT)
    dt = time.perf_counter() - t
    if p.returncode != 0:
        raise RuntimeError(f"fresh {tool} {job} failed:\n{p.stderr[-2000:]}")
    line = [ln for ln in p.stdout.splitlines() if ln.startswith("PEERS_RESULT ")][-1]
    return dt, json.loads(line[len("PEERS_RESULT "):])


def _warm(tool, job, run_dir):
    import statistics
    ts, out = [], None
    for _ in range(WARM_CALLS):
        t = time.perf_counter()
        out = run_job(tool, job, run_dir)
        ts.append(time.perf_counter() - t)
    return statistics.median(ts), out


def _stats(xs):
    import statistics
    return dict(median=statistics.median(xs), min=min(xs), max=max(xs), n=len(xs))


def _reference(cached, recompute):
    """sigma_ref at the 40 etas (and the 4, a subset): Galerkin N = 128, cached in the JSON."""
    how = "GalerkinRod(CANONICAL, 128).equilibria(etas, method='march')"
    if cached and not recompute and cached.get("how") == how and cached.get("eta") == ETAS["40"]:
        return cached
    import numpy as np
    import galerkin_rod as gr
    t = time.perf_counter()
    sig = [float(q.sigma) for q in gr.GalerkinRod(_params(), 128).equilibria(ETAS["40"],
                                                                            method="march")]
    t_gal = time.perf_counter() - t
    fi = [float(o.sigma) for o in gr.FirstIntegralRod(_params(), n_nodes=1024).walk(ETAS["40"])]
    return dict(how=how, eta=ETAS["40"], sigma=sig, seconds=t_gal,
                cross_check=dict(how="FirstIntegralRod(CANONICAL, n_nodes=1024).walk(etas)",
                                 max_abs_diff=float(np.max(np.abs(np.array(fi) - sig)))),
                computed=time.strftime("%Y-%m-%d"))


def _sigma_ref_at(etas):
    """Galerkin N = 128 sigma at arbitrary etas (AUTO's located amplitudes)."""
    import galerkin_rod as gr
    return [float(q.sigma) for q in gr.GalerkinRod(_params(), 128).equilibria(sorted(etas),
                                                                             method="march")]


def _continuum():
    """The continuum limit of the canonical case: validation/continuum_end.py, route (b)
    (level-distance extrapolation, bars 2e-9; docs/continuum.md section 5)."""
    with open(os.path.join(ROOT, "validation", "results", "continuum_end.json")) as fh:
        c = json.load(fh)["cases"]["canonical"]["route_b"]
    return dict(eta=c["eta"], sigma=c["sigma"], eta_error=c["eta_error"],
                sigma_error=c["sigma_error"],
                source="validation/results/continuum_end.json: cases.canonical.route_b")


def _accuracy(tool, job, out, ref, cont, sigma_c, ref_at):
    acc = {}
    if job == "branch":
        end = out.get("end")
        if end:
            acc.update(end=end, end_eta_error=abs(end["eta"] - cont["eta"]),
                       end_sigma_error=abs(end["sigma"] - cont["sigma"]))
            acc["error"] = max(acc["end_eta_error"], acc["end_sigma_error"])
        bp = out.get("branch_point")
        if bp:
            acc["branch_point_sigma_error"] = abs(bp["sigma"] - sigma_c)
        acc.update({k: out[k] for k in ("status", "stop_reason", "reason", "steps") if k in out})
        return acc
    etas = ETAS[job]
    sref = [ref["sigma"][ref["eta"].index(e)] for e in etas]
    sig = out.get("sigma") or []
    if len(sig) != len(etas):
        return dict(error=None, note=f"{len(sig)} of {len(etas)} amplitudes returned")
    acc["error"] = max(abs(s - r) for s, r in zip(sig, sref))
    if "eta_located" in out:
        acc["max_eta_location_error"] = max(abs(a - e) for a, e in zip(out["eta_located"], etas))
        acc["error_on_branch"] = max(abs(s - r) for s, r in zip(sig, ref_at(out["eta_located"])))
    acc.update({k: out[k] for k in ("steps", "how") if k in out})
    return acc


def _auto_scan(run_dir, cont, sigma_c):
    from peers import auto_driver as ad
    rows = []
    for name, s in AUTO_SCAN.items():
        ad.SETTINGS["_scan"] = dict(NCOL=4, **s)
        t = time.perf_counter()
        r = ad.run_exe(run_dir, None, "_scan")
        dt = time.perf_counter() - t
        bp, end = r["branch_point"], r["end"]
        rows.append(dict(settings=name, seconds=dt, branch_point_found=bp is not None,
                         branch_point_sigma_error=abs(bp["sigma"] - sigma_c) if bp else None,
                         end_type=end["type"] if end else None,
                         end_error=(max(abs(end["eta"] - cont["eta"]),
                                        abs(end["sigma"] - cont["sigma"])) if end else None)))
        print(f"  AUTO scan {name:38s} BP {'found' if bp else 'LOST ':5s} "
              f"end {rows[-1]['end_type']} {dt * 1e3:6.0f} ms", flush=True)
    ad.SETTINGS.pop("_scan", None)
    return rows


def measure(rounds, quick, recompute_reference, old):
    import platform
    import tempfile
    import numpy as np
    import galerkin_rod as gr
    from peers import auto_driver as ad

    orig_env = dict(os.environ)
    peers, skipped = {}, {}
    ok, why = ad.available()
    run_dir = None
    if ok:
        run_dir = os.path.join(tempfile.gettempdir(), "galerkin_rod_peers", "auto")
        peers["auto"] = dict(ad.version(), build_seconds=ad.prepare(run_dir), run_dir=run_dir,
                             constants=dict(ad.SETTINGS), build=BUILD["auto"],
                             problem="benchmarks/peers/auto_rod/ (rod.f90, c.rod.1, c.rod.2)")
    else:
        skipped["auto"] = why
        print(f"skipping AUTO-07p: {why}")
    try:
        from peers import pacopy_rod
        v = pacopy_rod.version()
        if v != "0.1.2":
            raise ImportError(f"pacopy {v} is installed, the benchmark uses 0.1.2 (MIT)")
        peers["pacopy"] = dict(version=v, settings=pacopy_rod.SETTINGS, build=BUILD["pacopy"],
                               commit="0d4e2e6431fead69d2b84a7d5937b88144b3da32 (tag v0.1.2)")
    except ImportError as exc:
        skipped["pacopy"] = f"pacopy 0.1.2 not importable: {exc}"
        print(f"skipping pacopy: {skipped['pacopy']}")

    def present(tool):
        return tool.startswith("ours") or any(tool.startswith(k) for k in peers)

    warm_tools = [t for t in (QUICK_WARM if quick else WARM_TOOLS) if present(t)]
    fresh_tools = [t for t in (QUICK_FRESH if quick else FRESH_TOOLS) if present(t)]
    env_for = {t: (ad.environment() if t.startswith("auto") else orig_env) for t in WARM_TOOLS}

    ref = _reference((old or {}).get("reference"), recompute_reference)
    cont = _continuum()
    sigma_c = float(gr.critical_mode(_params()).sigma_c)

    print("warm-up ...", flush=True)
    results, sessions = {}, {}
    for tool in warm_tools:
        sessions[tool] = _Session(tool, run_dir, env_for[tool])
        for job in JOBS:
            results[(tool, job)] = sessions[tool].call(job)[1]
    times = {(m, t, j): [] for m, tools in (("warm", warm_tools), ("fresh", fresh_tools))
             for t in tools for j in JOBS}
    inner = {(t, j): [] for t in fresh_tools for j in JOBS}
    for r in range(rounds):
        for job in JOBS:
            order = warm_tools[r % len(warm_tools):] + warm_tools[:r % len(warm_tools)]
            for tool in order:
                dt, _ = sessions[tool].call(job)
                times[("warm", tool, job)].append(dt)
                if tool in fresh_tools:
                    dt, out = _fresh(tool, job, run_dir, env_for[tool])
                    times[("fresh", tool, job)].append(dt)
                    inner[(tool, job)].append(out["inner_seconds"])
        print(f"round {r + 1}/{rounds}: " + ", ".join(
            f"{t}/{j} {times[('warm', t, j)][-1] * 1e3:.0f}"
            + (f"|{times[('fresh', t, j)][-1] * 1e3:.0f}" if t in fresh_tools else "")
            for j in JOBS for t in warm_tools) + " ms (warm|fresh)", flush=True)

    for s in sessions.values():
        s.close()
    ref_cache = {}

    def ref_at(etas):
        key = tuple(etas)
        if key not in ref_cache:
            got = dict(zip(sorted(etas), _sigma_ref_at(etas)))
            ref_cache[key] = [got[e] for e in etas]
        return ref_cache[key]

    rows = []
    for (mode, tool, job), ts in times.items():
        row = dict(tool=tool, job=job, mode=mode, seconds=_stats(ts), samples=ts,
                   accuracy=_accuracy(tool, job, results[(tool, job)], ref, cont, sigma_c, ref_at))
        if mode == "fresh":
            row["inner_seconds"] = _stats(inner[(tool, job)])
        rows.append(row)
    ratios = {}
    for mode in ("warm", "fresh"):
        for tool in (warm_tools if mode == "warm" else fresh_tools):
            if tool == "ours":
                continue
            for job in JOBS:
                per_round = [a / b for a, b in zip(times[(mode, tool, job)],
                                                   times[(mode, "ours", job)])]
                ratios[f"{tool}/ours {job} {mode}"] = _stats(per_round)
    scan = _auto_scan(run_dir, cont, sigma_c) if ("auto" in peers and not quick) else None
    try:
        import numba
        numba_v = numba.__version__
    except ImportError:
        numba_v = None
    return dict(
        what="galerkin_rod vs AUTO-07p vs pacopy 0.1.2 on the canonical job (issue 12 item 5)",
        case=dict(CASE, surface="truncated"), jobs={"branch": "trivial branch, branch point, "
                                                    "folded half-branch to its end",
                                                    "4": ETAS["4"], "40": ETAS["40"]},
        rounds=rounds, quick=quick, warm_calls_per_round=WARM_CALLS,
        timing=("interleaved rounds; warm = median of %d calls in a long-lived session process "
                "of that tool alone, after a warm-up, "
                "fresh = one new Python process per round (interpreter start + imports + first "
                "call); median and min-max over rounds; ratios per round, then median and "
                "min-max" % WARM_CALLS),
        reference=ref, continuum_limit=cont, sigma_c=sigma_c,
        error_definition={"branch": "max(|eta_end - eta_e|, |sigma_end - sigma_e|) against "
                                    "the continuum limit",
                          "4": "max over the etas of |sigma - sigma_ref(eta)|",
                          "40": "max over the etas of |sigma - sigma_ref(eta)|"},
        peers=peers, skipped=skipped, rows=rows, ratios=ratios, auto_settings_scan=scan,
        ours=dict(api="GalerkinRod(p).branch(), GalerkinRod(p).equilibria(etas)",
                  library_version=getattr(gr, "__version__", None),
                  galerkin_rod_jit=orig_env.get("GALERKIN_ROD_JIT"), numba=numba_v),
        machine=dict(platform=platform.platform(), cpus=os.cpu_count(),
                     python=platform.python_version(), numpy=np.__version__,
                     date=time.strftime("%Y-%m-%d %H:%M")))


# -- outputs --------------------------------------------------------------------------------
LABELS = {"ours": "galerkin_rod", "ours_nojit": "galerkin_rod compiled=False", "auto": "AUTO-07p", "auto_tight": "AUTO-07p EPSS=1e-7",
          "auto_exe": "AUTO-07p rod.exe only", "pacopy": "pacopy", "pacopy_fine": "pacopy ds<=0.005"}
JOB_TITLES = {"branch": "branch with events to its end", "4": "4 amplitudes", "40": "40 amplitudes"}


def plot(res, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    style = {"ours": ("C0", "o"), "ours_nojit": ("C9", "h"), "auto": ("C3", "s"), "auto_tight": ("C1", "D"),
             "auto_exe": ("C3", "x"), "pacopy": ("C2", "^"), "pacopy_fine": ("C2", "v")}
    fig, axes = plt.subplots(1, 3, figsize=(17, 5.2))
    for ax, job in zip(axes, JOBS):
        for row in (r for r in res["rows"] if r["job"] == job):
            err = row["accuracy"].get("error")
            if err is None:
                continue
            c, m = style.get(row["tool"], ("k", "."))
            s = row["seconds"]
            ax.errorbar([s["median"]], [max(err, 1e-13)],
                        xerr=[[s["median"] - s["min"]], [s["max"] - s["median"]]], color=c,
                        marker=m, ms=8, mfc=c if row["mode"] == "warm" else "none", ls="none",
                        capsize=3, label=f"{LABELS.get(row['tool'], row['tool'])}, {row['mode']}")
        if job == "branch":
            ce = res["continuum_limit"]
            ax.axhline(max(ce["eta_error"], ce["sigma_error"]), color="gray", ls=":", lw=1,
                       label="error bar of the continuum limit")
            ax.set_ylabel("end point: max(|d eta|, |d sigma|) vs continuum limit")
        else:
            ax.set_ylabel("max |sigma - sigma_ref| over the amplitudes")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("wall time [s] (median, bar = min-max over rounds)")
        ax.set_title(JOB_TITLES[job], fontsize=10)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle("Canonical rod: galerkin_rod vs AUTO-07p vs pacopy 0.1.2 "
                 "(filled: warm, open: fresh process)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def _ms(s):
    v = s * 1e3
    return f"{v:.3g}" if v < 100 else f"{v:.0f}"


def _rng(st, unit="ms"):
    if unit == "x":
        f = lambda v: f"{v:.2g}" if v < 10 else f"{v:.0f}"
        return f"{f(st['median'])} ({f(st['min'])}-{f(st['max'])})"
    return f"{_ms(st['median'])} ({_ms(st['min'])}-{_ms(st['max'])})"


def readme_section(res):
    """The README section, generated from the JSON."""
    rows = {(r["tool"], r["job"], r["mode"]): r for r in res["rows"]}
    rat = res["ratios"]
    L = ["<!-- peers:begin (generated by `python benchmarks/bench_peers.py --readme` from "
         "results/peers.json; do not edit by hand) -->",
         "## The real peers: AUTO-07p and pacopy (`bench_peers.py`)", ""]
    m = res["machine"]
    L += [f"Latest run: {m['date']}, {res['rounds']} interleaved rounds, {m['platform']}, "
          f"{m['cpus']} shared cores, Python {m['python']}, numpy {m['numpy']}, "
          f"numba {res['ours'].get('numba')}. Canonical case (0.1, 0.2, 5), truncated surface. "
          "Times in ms: median over rounds (min-max); warm = median of "
          f"{res['warm_calls_per_round']} calls in a long-lived session process of that tool "
          "alone, after a warm-up; fresh = a new "
          "Python process (start, imports, first call). Ratios are peer / ours per round, "
          "then median (min-max): > 1 means galerkin_rod is faster.", ""]
    if res.get("skipped"):
        L += [f"Skipped: {'; '.join(f'{k}: {v}' for k, v in res['skipped'].items())}.", ""]
    L += ["| job | mode | galerkin_rod | AUTO-07p | AUTO / ours | pacopy | pacopy / ours |",
          "|---|---|---|---|---|---|---|"]
    for job in JOBS:
        for mode in ("warm", "fresh"):
            o = rows.get(("ours", job, mode))
            a = rows.get(("auto", job, mode))
            p = rows.get(("pacopy", job, mode))
            cell = lambda r: _rng(r["seconds"]) if r else "-"
            ratio = lambda k: _rng(rat[k], "x") if k in rat else "-"
            L.append(f"| {JOB_TITLES[job]} | {mode} | {cell(o)} | {cell(a)} | "
                     f"{ratio(f'auto/ours {job} {mode}')} | {cell(p)} | "
                     f"{ratio(f'pacopy/ours {job} {mode}')} |")
    L += ["", "Other settings (- = not measured in that mode):", "",
          "| job | mode | galerkin_rod compiled=False | / ours | AUTO-07p EPSS=1e-7 | / ours | "
          "AUTO rod.exe only | / ours | pacopy ds <= 0.005 | / ours |",
          "|---|---|---|---|---|---|---|---|---|---|"]
    for job in JOBS:
        for mode in ("warm", "fresh"):
            cells = []
            for t in ("ours_nojit", "auto_tight", "auto_exe", "pacopy_fine"):
                r = rows.get((t, job, mode))
                k = f"{t}/ours {job} {mode}"
                cells += [_rng(r["seconds"]) if r else "-", _rng(rat[k], "x") if k in rat else "-"]
            L.append(f"| {JOB_TITLES[job]} | {mode} | " + " | ".join(cells) + " |")
    ce = res["continuum_limit"]
    L += ["", "Accuracy (the same in every round). Amplitude jobs: max |sigma - sigma_ref|, "
          f"sigma_ref = `{res['reference']['how']}` (first-integral cross-check "
          f"{res['reference']['cross_check']['max_abs_diff']:.1e}). Branch job: the end point "
          f"against the continuum limit eta_e = {ce['eta']:.7f} +- {ce['eta_error']:.1e}, "
          f"sigma_e = {ce['sigma']:.7f} +- {ce['sigma_error']:.1e} (`{ce['source']}`), and "
          f"the branch point against sigma_c = {res['sigma_c']:.10f}.", "",
          "| tool | end point (eta, sigma) | end error | branch point error | how it stops | "
          "4 amplitudes | 40 amplitudes |", "|---|---|---|---|---|---|---|"]
    for tool in WARM_TOOLS:
        b = rows.get((tool, "branch", "warm"))
        if not b:
            continue
        a = b["accuracy"]
        end = a.get("end")
        e4 = rows[(tool, "4", "warm")]["accuracy"]
        e40 = rows[(tool, "40", "warm")]["accuracy"]
        fmt = lambda e: "-" if e.get("error") is None else (
            f"{e['error']:.1e}" + (f" (on branch {e['error_on_branch']:.1e}, eta located to "
                                   f"{e['max_eta_location_error']:.0e})"
                                   if "error_on_branch" in e else ""))
        stop = (end or {}).get("type") or a.get("status", "")
        if tool.startswith("auto"):
            stop = f"{stop}: no convergence at DSMIN, no reason given" if stop == "MX" else stop
        elif tool.startswith("pacopy"):
            stop = f"never by itself; our callback: {a.get('reason', '')}"
        else:
            stop = f"event '{stop}' located ({a.get('status', '')})"
        bpe = a.get("branch_point_sigma_error")
        L.append(f"| {LABELS[tool]} | " + (f"({end['eta']:.7f}, {end['sigma']:.7f})" if end else "-")
                 + f" | {a['error']:.1e} | " if end else f"| {LABELS[tool]} | - | - | ")
        L[-1] += (f"{bpe:.1e}" if bpe is not None else "seeded from `series()`" if
                  tool.startswith("pacopy") else "-") + f" | {stop} | {fmt(e4)} | {fmt(e40)} |"
    if res.get("auto_settings_scan"):
        L += ["", "AUTO-07p constants tried once each (branch job, `rod.exe`): where the branch "
              "point survives.", "", "| constants | branch point | its sigma error | end | "
              "end error | time [ms] |", "|---|---|---|---|---|---|"]
        for s in res["auto_settings_scan"]:
            bpe = s["branch_point_sigma_error"]
            L.append(f"| {s['settings']} | {'found' if s['branch_point_found'] else 'lost'} | "
                     f"{'-' if bpe is None else f'{bpe:.1e}'} | {s['end_type'] or '-'} | "
                     f"{'-' if s['end_error'] is None else format(s['end_error'], '.1e')} | "
                     f"{s['seconds'] * 1e3:.0f} |")
    pa, pp = res["peers"].get("auto", {}), res["peers"].get("pacopy", {})
    L += ["", "Peers and how they were built (also in the JSON, `peers`):", ""]
    if pa:
        L.append(f"* AUTO-07p {pa.get('describe', '')} (commit {pa.get('commit', '?')}), "
                 f"{pa.get('gfortran', '')}; OMP_NUM_THREADS=1. Build: "
                 + "; ".join(f"`{c}`" for c in pa["build"][1:3]) + ". The problem: "
                 "`benchmarks/peers/auto_rod/rod.f90` (first-order form of eq. (eq:2) with "
                 "U = (mu, mu', theta, M = w_q, x), eta through an integral condition), "
                 "`c.rod.1`, `c.rod.2`; driven by AUTO's Python driver "
                 "(`benchmarks/peers/auto_driver.py`).")
    if pp:
        L.append(f"* pacopy {pp['version']} ({pp['commit']}, MIT; the registry's 0.2.x builds are "
                 "licence-managed and do not import). Build: "
                 + "; ".join(f"`{c}`" for c in pp["build"][1:]) + ". Driver: "
                 "`benchmarks/peers/pacopy_rod.py` (gradient / Hessian / gradient_sigma of "
                 "`GalerkinRod`, seeded from `GalerkinRod.series()`; its `branch_switching` is "
                 "a stub).")
    L += ["", "Figure: `results/peers.png` (work-precision, one marker per tool and job, "
          "warm filled, fresh open).", "", "Rerun: `/work/venv/bin/python "
          "benchmarks/bench_peers.py --rounds 5` (`--quick` for one round of the main tools "
          "into a scratch file).", "<!-- peers:end -->"]
    return "\n".join(L) + "\n"


def write_readme(res):
    from _timing import replace_readme_section
    replace_readme_section(README, "<!-- peers:begin", "<!-- peers:end -->", readme_section(res))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--rounds", type=int, default=5, help="interleaved rounds (default 5)")
    ap.add_argument("--quick", action="store_true",
                    help="one round, the main tools only, output to a scratch file")
    ap.add_argument("--readme", action="store_true",
                    help="only regenerate the README section from results/peers.json")
    ap.add_argument("--recompute-reference", action="store_true")
    ap.add_argument("--out", default=None, help="JSON path (default results/peers.json)")
    ap.add_argument("--worker", nargs=2, metavar=("TOOL", "JOB"), help=argparse.SUPPRESS)
    ap.add_argument("--serve", metavar="TOOL", help=argparse.SUPPRESS)
    ap.add_argument("--run-dir", default="", help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    if a.worker:
        _worker(*a.worker, a.run_dir or None)
        return 0
    if a.serve:
        _serve(a.serve, a.run_dir or None)
        return 0
    path = a.out or os.path.join(OUT, "peers.json")
    if a.readme:
        with open(path) as fh:
            write_readme(json.load(fh))
        print(f"wrote the peers section of {README}")
        return 0
    if a.rounds < 1:
        ap.error(f"--rounds = {a.rounds}: must be >= 1")
    if a.quick:
        import tempfile
        path = a.out or os.path.join(tempfile.gettempdir(), "galerkin_rod_peers", "peers_quick.json")
    old = None
    for p in (path, os.path.join(OUT, "peers.json")):
        if os.path.exists(p):
            with open(p) as fh:
                old = json.load(fh)
            break
    t0 = time.perf_counter()
    res = measure(1 if a.quick else a.rounds, a.quick, a.recompute_reference, old)
    res["total_seconds"] = time.perf_counter() - t0
    from _timing import publish
    return publish(path, res, plot, write_readme, readme_section, quick=a.quick, indent=2)


if __name__ == "__main__":
    sys.exit(main())
