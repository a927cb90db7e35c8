"""Does a tolerance deliver what it promises?  gr.equilibria and gr.branch for tol = 1e-4 .. 1e-10.

Issue 10 ("What must be shown", last item).  For the canonical case
(eps, alpha, gamma) = (0.1, 0.2, 5) and one case at each corner of the
parameter box (eps in {0.005, 1}, alpha in {0, 1}, gamma in {0.01, 1000}),
truncated surface:

* a corner with ``sigma_c > SIGMA_C_MAX`` (0.9; the branch would start at or
  beyond the physical bound sigma <= 1) has no branch: that is recorded, and
  the case is moved to the nearest point with ``sigma_c <= SIGMA_C_MAX``
  (nearest on an 81^3 grid of the box in the coordinates
  (log eps, alpha, log gamma), each scaled to [0, 1]; the move is recorded);
* the amplitudes: ``ETA_FRACTIONS`` (0.25, 0.5, 0.75) of the end of that
  case's primary branch (:func:`branch_end`: the continuum end of the pilot
  ``GalerkinRod(p, 24).branch()``, else its first fold, secondary bifurcation
  or stability change), i.e. well inside it;
* every call is stopped after ``JOB_TIMEOUT`` (40 s) and recorded as a
  timeout (a tighter tol of the same call is then not tried: it costs at
  least as much); a call slower than 15 s is timed once;
* for each ``tol``: ``gr.equilibria(p, etas, tol=tol)`` and
  ``gr.branch(p, tol=tol)``; recorded: the chosen ``n_modes``, the reported
  bounds (``sigma_error``), the achieved error against an independent route
  (:func:`galerkin_rod.study.continuum_sigma`: the first-integral route at
  1024 nodes, its bar the difference from 512 nodes plus the Newton floor of
  the 1024-node solve, or where it fails ``resolved_equilibria`` at tol 2e-12
  on up to 256 modes, a Galerkin fallback that is not independent of the
  library's basis and that itself refuses near the end of the branch, leaving
  those amplitudes without a reference: each JSON row says which,
  ``reference.kind`` and ``reference.method``), whether the bounds cover the achieved error (``error <= bound +
  reference bar``), whether they meet ``tol``, and the time: warm (best of
  3 in this process after a warm-up call) and fresh (one new Python process:
  interpreter start, ``import galerkin_rod`` and the call, once);
* for the branch the achieved error is taken at its points up to the first
  turn in eta (the continuum sigma at the points' eta), the reported bound is ``metadata["sigma_error"]``,
  and the continuum end (eta, eta_error) is recorded with the status.

A failure (``EquilibriumError`` "unresolved", no branch, a reference that
cannot be computed) is a recorded result, not a crash.

Writes ``benchmarks/results/tolerance.json``, ``tolerance.png`` and the
section "Tolerance in, accuracy out" of ``benchmarks/README.md``.  Run from the
repository root::

    python benchmarks/bench_tolerance.py            # full run (about 20-30 minutes)
    python benchmarks/bench_tolerance.py --quick    # canonical only, 2 tols, warm only, scratch output
    python benchmarks/bench_tolerance.py --readme   # README section and figure from the JSON only
"""
from __future__ import annotations

import argparse
import itertools
import json
import math
import os
import platform
import subprocess
import sys
import tempfile
import time
import warnings

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
OUT = os.path.join(HERE, "results")
README = os.path.join(HERE, "README.md")
for _p in (ROOT, HERE):
    if _p not in sys.path:
        sys.path.insert(0, _p)

import numpy as np  # noqa: E402

TOLS = (1e-4, 1e-6, 1e-8, 1e-10)
QUICK_TOLS = (1e-4, 1e-8)
CANONICAL = (0.1, 0.2, 5.0)
CORNERS = tuple(itertools.product((0.005, 1.0), (0.0, 1.0), (0.01, 1000.0)))
SIGMA_C_MAX = 0.9
ETA_FRACTIONS = (0.25, 0.5, 0.75)
#: (sigma_floor makes every estimate >= 1e-12: a tol of 1e-12 is never reached)
REFERENCE_TOL, REFERENCE_MAX_N = 2e-12, 256
REPEATS = 3
#: A call that takes longer is stopped and recorded as a timeout (SIGALRM); a call longer than
#: SLOW_CALL is timed once (no repeats).
JOB_TIMEOUT, SLOW_CALL = 40.0, 15.0
#: Basis of the pilot branch that places the amplitudes.
PILOT_N = 24
GRID = 81
BEGIN = "<!-- tolerance:begin"
END = "<!-- tolerance:end -->"


def _jsonable(obj):
    """Strict JSON in the library's one convention for non-finite floats (``{"$float": "nan"}``,
    :mod:`galerkin_rod.branch`; read back with :func:`_from_json`)."""
    from galerkin_rod.branch import _encode
    return _encode(obj)


def _from_json(obj):
    from galerkin_rod.branch import _decode
    return _decode(obj)


def _num(v):
    return float(v) if not isinstance(v, str) else float(v)


# -- the cases -------------------------------------------------------------------------------
def _coords(eps, alpha, gamma):
    lo = math.log10(0.005)
    return ((math.log10(eps) - lo) / -lo, alpha, (math.log10(gamma) + 2.0) / 5.0)


def nearest_with_branch(corner):
    """The grid point nearest to ``corner`` with sigma_c <= SIGMA_C_MAX, rounded to 3 digits."""
    import galerkin_rod as gr
    u = np.linspace(0.0, 1.0, GRID)
    E, A, G = 10 ** (math.log10(0.005) * (1 - u)), u, 10 ** (-2.0 + 5.0 * u)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sc = np.asarray(gr.sigma_c(E[:, None, None], A[None, :, None], G[None, None, :]))
    ce, ca, cg = _coords(*corner)
    d = np.sqrt((u[:, None, None] - ce) ** 2 + (u[None, :, None] - ca) ** 2
                + (u[None, None, :] - cg) ** 2)
    for k in np.argsort(np.where(sc <= SIGMA_C_MAX, d, np.inf), axis=None):
        i, j, m = np.unravel_index(k, d.shape)
        p = tuple(float(f"{v:.3g}") for v in (E[i], A[j], G[m]))
        if float(gr.sigma_c(*p)) <= SIGMA_C_MAX:
            return p, float(d[i, j, m])
    raise RuntimeError(f"no point with sigma_c <= {SIGMA_C_MAX} in the box")


def cases(quick):
    """The cases: canonical, then one per corner (moved inside where the corner has no branch)."""
    import galerkin_rod as gr
    out = [dict(name="canonical", corner=None, params=CANONICAL, note="the paper's case")]
    if quick:
        return out
    for c in CORNERS:
        sc = float(gr.sigma_c(*c))
        if sc <= SIGMA_C_MAX:
            out.append(dict(name=f"corner {c}", corner=c, params=c, corner_sigma_c=sc,
                            note=f"the corner itself (sigma_c = {sc:.4g})"))
            continue
        p, dist = nearest_with_branch(c)
        out.append(dict(name=f"corner {c}", corner=c, params=p, corner_sigma_c=sc,
                        note=(f"the corner has sigma_c = {sc:.4g} > {SIGMA_C_MAX}: no branch in "
                              f"sigma <= 1; nearest point with sigma_c <= {SIGMA_C_MAX} "
                              f"(distance {dist:.3f} in the unit box), sigma_c = "
                              f"{float(gr.sigma_c(*p)):.4g}")))
    return out


def _failure(exc):
    return dict(ok=False, error=type(exc).__name__, status=getattr(exc, "status", None),
                message=str(exc)[:600])


class JobTimeout(Exception):
    """A call ran longer than JOB_TIMEOUT."""


def _alarm(signum, frame):
    raise JobTimeout(f"stopped after {JOB_TIMEOUT:g} s")


def _limited(fn):
    """``fn()`` stopped by SIGALRM after JOB_TIMEOUT seconds (JobTimeout)."""
    import signal
    old = signal.signal(signal.SIGALRM, _alarm)
    signal.setitimer(signal.ITIMER_REAL, JOB_TIMEOUT)
    try:
        return fn()
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0.0)
        signal.signal(signal.SIGALRM, old)


def branch_end(p):
    """Amplitude where the primary branch of ``p`` ends, and how that was found.

    From the pilot ``GalerkinRod(p, PILOT_N).branch()`` (ended at the continuum
    limit of ellipticity where the N-mode problem loses it): the continuum end;
    else the first fold, secondary bifurcation or stability change off the
    pitchfork (beyond it the branch is no longer the primary one); else its last point.
    """
    import galerkin_rod as gr
    br = _limited(lambda: gr.GalerkinRod(gr.Params(*p), PILOT_N).branch())
    cont = [e for e in br.events if e.kind == "ellipticity" and not e.discrete]
    if cont:
        return abs(cont[0].eta), "continuum end (loss of ellipticity) of the pilot branch", br.status
    k = primary_prefix(br.eta)           # events on the way out from the pitchfork only
    special = [e for e in br.events if e.kind in ("fold", "bifurcation", "stability", "ellipticity")
               and 0 <= e.index < k and abs(e.eta) > 1e-9 and np.isfinite(e.eta)]
    if special:
        e = min(special, key=lambda e: abs(e.eta))
        return abs(e.eta), f"first {e.kind} event of the pilot branch ({br.status})", br.status
    return float(np.max(np.abs(br.eta))), f"last point of the pilot branch ({br.status})", br.status


# -- the jobs ---------------------------------------------------------------------------------
def job_equilibria(p, etas, tol):
    import galerkin_rod as gr
    qs = gr.equilibria(gr.Params(*p), etas, tol=tol)
    return dict(ok=True, sigma=[q.sigma for q in qs], sigma_error=[q.sigma_error for q in qs],
                n_modes=[q.n_modes for q in qs])


def job_branch(p, tol):
    import galerkin_rod as gr
    br = gr.branch(gr.Params(*p), tol=tol)
    cont = [e for e in br.events if e.kind == "ellipticity" and not e.discrete]
    end = cont[0] if cont else None
    return dict(ok=True, status=br.status, stop_reason=br.stop_reason[:400],
                n_modes=br.metadata.get("n_modes"), eta=list(map(float, br.eta)),
                sigma=list(map(float, br.sigma)),
                sigma_error=[float(e) for e in br.metadata.get("sigma_error", [])],
                unresolved_points=list(br.metadata.get("unresolved_points", [])),
                end_eta=end.eta if end else math.nan, end_sigma=end.sigma if end else math.nan,
                end_eta_error=end.eta_error if end else math.nan,
                end_sigma_error=end.sigma_error if end else math.nan)


def run_job(kind, p, tol, etas):
    from galerkin_rod.equilibrium import EquilibriumError
    try:
        return _limited(lambda: job_equilibria(p, etas, tol) if kind == "equilibria"
                        else job_branch(p, tol))
    except (EquilibriumError, ValueError, RuntimeError, JobTimeout) as exc:
        return _failure(exc)


def _warm(kind, p, tol, etas):
    """(best warm seconds, result, number of timed calls); a slow or timed-out call is timed once."""
    from _timing import best_of
    t = time.perf_counter()
    res = run_job(kind, p, tol, etas)                 # warm-up
    first = time.perf_counter() - t
    if first > SLOW_CALL or res.get("error") == "JobTimeout":
        return first, res, 1
    best, res = best_of(lambda: run_job(kind, p, tol, etas), repeat=REPEATS, budget=0.0,
                        max_repeat=REPEATS)
    return best, res, REPEATS


def _fresh(kind, p, tol, etas):
    """Wall time of one new process doing the job (interpreter, import, call)."""
    arg = json.dumps(dict(kind=kind, p=p, tol=tol, etas=list(etas)))
    t = time.perf_counter()
    try:
        r = subprocess.run([sys.executable, os.path.abspath(__file__), "--worker", arg],
                           capture_output=True, text=True, cwd=ROOT,
                           env=dict(os.environ, PYTHONPATH=ROOT), timeout=JOB_TIMEOUT + 60.0)
    except subprocess.TimeoutExpired:
        return dict(seconds=time.perf_counter() - t, ok=False, message="timed out")
    dt = time.perf_counter() - t
    if r.returncode != 0:
        return dict(seconds=dt, ok=False, message=r.stderr[-600:])
    line = [ln for ln in r.stdout.splitlines() if ln.startswith("TOL_RESULT ")][-1]
    inner = json.loads(line[len("TOL_RESULT "):])
    return dict(seconds=dt, inner_seconds=inner["inner_seconds"], ok=True)


def _worker(arg):
    a = json.loads(arg)
    t = time.perf_counter()
    run_job(a["kind"], tuple(a["p"]), a["tol"], a["etas"])
    sys.stdout.write("\nTOL_RESULT " + json.dumps({"inner_seconds": time.perf_counter() - t}) + "\n")


# -- accuracy ---------------------------------------------------------------------------------
def reference(p, etas):
    """Continuum sigma at ``etas`` (independent route), with bars and the route's name."""
    import galerkin_rod as gr
    from galerkin_rod.study import continuum_sigma
    etas = np.asarray(etas, dtype=float)
    keep = etas != 0.0
    vals, bars = np.full(etas.size, math.nan), np.full(etas.size, math.nan)
    if not keep.any():
        return vals, bars, "no amplitudes"
    u = np.unique(np.abs(etas[keep]))
    try:
        v, b, method = _limited(lambda: continuum_sigma(gr.Params(*p), u, tol=REFERENCE_TOL,
                                                        max_n=REFERENCE_MAX_N))
    except JobTimeout as exc:
        return vals, bars, f"reference timed out ({exc})"
    idx = np.searchsorted(u, np.abs(etas[keep]))
    vals[keep], bars[keep] = v[idx], b[idx]
    return vals, bars, method


REFERENCE_KINDS = {
    "first-integral": "independent: the first-integral route (eqs. (M), (C))",
    "galerkin-fallback": ("fallback: the first-integral route failed here (it does at "
                          "eps = 0.005, small gamma), so the reference is "
                          f"resolved_equilibria at tol {REFERENCE_TOL:g} on up to "
                          f"{REFERENCE_MAX_N} modes: the library's own Galerkin route at a much "
                          "finer tolerance, not an independent one"),
    "none": ("none: the first-integral route failed and the Galerkin fallback refused "
             "(unresolved near the end of the branch), so these amplitudes have no reference "
             "and their coverage is n/a"),
}


def reference_kind(method):
    """Which route a reference ``method`` string names: a key of :data:`REFERENCE_KINDS`."""
    if method.startswith("first-integral route at"):
        return "first-integral"
    if "resolved_equilibria at tol" in method:
        return "galerkin-fallback"
    return "none"


def primary_prefix(eta):
    """Number of leading branch points with |eta| strictly increasing (the reference is a
    function of eta: beyond the first turn in eta the branch is not the one it follows)."""
    a = np.abs(np.asarray(eta, float))
    k = 1
    while k < a.size and a[k] > a[k - 1]:
        k += 1
    return k


def _max(v):
    v = np.asarray(v, float)
    v = v[np.isfinite(v)]
    return float(v.max()) if v.size else math.nan


def accuracy(res, ref, bars, tol):
    """Achieved error, reported bound, coverage of the answers in ``res`` (a job result).

    For a branch, ``*_within_tol`` restrict to the points the library reports as
    resolved to ``tol`` (not in ``unresolved_points``: the last stretch before the
    singular end carries its larger bound instead).
    """
    if not res.get("ok"):
        return {}
    s = np.asarray(res["sigma"], float)
    bound = np.asarray(res["sigma_error"], float)
    err = np.abs(s - ref)
    with np.errstate(invalid="ignore"):
        covered = err <= bound + bars
    fin = np.isfinite(err)
    out = dict(achieved_error=err, achieved_max=_max(err), bound_max=_max(bound),
               covered=covered, all_covered=bool(fin.any() and np.all(covered[fin])),
               reference_bar_max=_max(bars))
    claimed = np.ones(s.size, bool)
    claimed[list(res.get("unresolved_points") or [])] = False
    out.update(achieved_max_within_tol=_max(err[claimed]), bound_max_within_tol=_max(bound[claimed]),
               bounds_meet_tol=bool(np.all(bound[claimed] <= tol)),
               achieved_meets_tol=bool(np.all(err[claimed & fin] <= tol)))
    return out


# -- measurement ------------------------------------------------------------------------------
def measure(quick):
    import galerkin_rod as gr
    tols = QUICK_TOLS if quick else TOLS
    out = []
    for case in cases(quick):
        p = tuple(case["params"])
        row = dict(case, params=p, sigma_c=float(gr.sigma_c(*p)), runs=[])
        print(f"{case['name']}: params {p}", flush=True)
        try:
            eta_end, how, status = branch_end(p)
        except (gr.EquilibriumError, ValueError, RuntimeError, JobTimeout) as exc:
            row["branch_failure"] = _failure(exc)
            print(f"  no branch: {exc}", flush=True)
            out.append(row)
            continue
        etas = [float(f"{f * eta_end:.6g}") for f in ETA_FRACTIONS]
        row.update(eta_end=eta_end, eta_end_from=how, pilot_status=status, etas=etas)
        t = time.perf_counter()
        ref, bars, method = reference(p, etas)
        row.update(reference=dict(sigma=ref, bar=bars, method=method, kind=reference_kind(method),
                                  kind_text=REFERENCE_KINDS[reference_kind(method)],
                                  seconds=time.perf_counter() - t))
        print(f"  etas {etas}; reference: {method}", flush=True)
        timed_out = set()
        for tol in tols:
            run = dict(tol=tol)
            for kind in ("equilibria", "branch"):
                if kind in timed_out:
                    run[kind] = dict(ok=False, error="JobTimeout", status="skipped",
                                     message="not tried: a looser tol timed out",
                                     warm_seconds=math.nan)
                    continue
                warm, res, calls = _warm(kind, p, tol, etas)
                if res.get("error") == "JobTimeout":
                    timed_out.add(kind)
                entry = dict(res, warm_seconds=warm, warm_calls=calls)
                if kind == "equilibria":
                    entry.update(accuracy(res, ref, bars, tol))
                elif res.get("ok"):
                    k = primary_prefix(res["eta"])
                    bref, bbars, bmethod = reference(p, res["eta"][:k])
                    pad = np.full(len(res["eta"]) - k, math.nan)
                    entry.update(accuracy(res, np.concatenate([bref, pad]),
                                          np.concatenate([bbars, pad]), tol),
                                 reference_method=bmethod, reference_kind=reference_kind(bmethod),
                                 points_compared=k)
                if not quick and res.get("error") != "JobTimeout":
                    entry["fresh"] = _fresh(kind, p, tol, etas)
                run[kind] = entry
                print(f"  tol {tol:g} {kind}: " + _line(entry), flush=True)
            row["runs"].append(run)
        out.append(row)
    import galerkin_rod
    return dict(
        issue="10: a tolerance chooses the resolution", tols=list(tols), quick=quick,
        sigma_c_max=SIGMA_C_MAX, eta_fractions=list(ETA_FRACTIONS), repeats=REPEATS,
        reference_fallback=dict(tol=REFERENCE_TOL, max_n=REFERENCE_MAX_N),
        date=time.strftime("%Y-%m-%d"), version=galerkin_rod.__version__,
        machine=dict(platform=platform.platform(), cpus=os.cpu_count(),
                     python=platform.python_version(), numpy=np.__version__),
        cases=out)


def _line(e):
    if not e.get("ok"):
        return f"FAILED ({e.get('error')}, {e.get('status')}): {e.get('message', '')[:120]}"
    return (f"N = {e.get('n_modes')}, achieved {e.get('achieved_max', math.nan):.2e} "
            f"({e.get('achieved_max_within_tol', math.nan):.2e} where claimed), "
            f"bound {e.get('bound_max', math.nan):.2e}, covered {e.get('all_covered')}, "
            f"warm {e['warm_seconds']:.3f} s")


# -- figure and README ------------------------------------------------------------------------
def plot(res, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.6), layout="constrained")
    tols = np.array(res["tols"], float)
    for k, case in enumerate(res["cases"]):
        runs = case.get("runs") or []
        if not runs:
            continue
        color = f"C{k % 10}"
        for kind, style in (("equilibria", "o-"), ("branch", "s--")):
            t = np.array([r["tol"] for r in runs], float)
            ok = [r[kind].get("ok", False) for r in runs]
            key = "achieved_max" if kind == "equilibria" else "achieved_max_within_tol"
            err = np.array([_num(r[kind].get(key, math.nan)) if o else math.nan
                            for r, o in zip(runs, ok)])
            sec = np.array([_num(r[kind]["warm_seconds"]) for r in runs])
            lab = f"{case['name']} {tuple(case['params'])}" if kind == "equilibria" else None
            a.loglog(t, np.maximum(err, 1e-16), style, color=color, mfc="none" if kind == "branch"
                     else color, label=lab, lw=1.0)
            b.loglog(t, sec, style, color=color, mfc="none" if kind == "branch" else color, lw=1.0)
            bad = ~np.array(ok)
            if bad.any():
                b.loglog(t[bad], sec[bad], "x", color="red", ms=9, mew=2)
    a.loglog(tols, tols, ":", color="k", label="achieved = requested")
    a.set_xlabel("requested tol (in $\\sigma$)")
    a.set_ylabel("achieved max $|\\sigma - \\sigma_{\\mathrm{continuum}}|$")
    a.set_title("accuracy (filled: gr.equilibria at 3 amplitudes; open: gr.branch points it "
                "reports resolved to tol)",
                fontsize="small", loc="left")
    b.set_xlabel("requested tol (in $\\sigma$)")
    b.set_ylabel("warm time per call / s (best of 3)")
    b.set_title("cost (red x: the call failed, the time is that of the failure)",
                fontsize="small", loc="left")
    for ax in (a, b):
        ax.invert_xaxis()
    fig.legend(loc="outside lower center", ncols=2, fontsize="x-small")
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _fmt(v, spec=".1e"):
    try:
        v = _num(v)
    except (TypeError, ValueError):
        return str(v)
    return "nan" if not math.isfinite(v) else format(v, spec)


def readme_section(res):
    L = [f"{BEGIN} (generated by `python benchmarks/bench_tolerance.py --readme` from "
         "results/tolerance.json; do not edit by hand) -->",
         "## Tolerance in, accuracy out (`bench_tolerance.py`)", "",
         "Issue 10: `gr.equilibria(p, etas, tol=tol)` at three amplitudes well inside the branch "
         f"({', '.join(f'{f:g}' for f in res['eta_fractions'])} of its end) and "
         "`gr.branch(p, tol=tol)`, for the canonical case and one case per corner of the box "
         "(eps in {0.005, 1}, alpha in {0, 1}, gamma in {0.01, 1000}). *Achieved*: max over the "
         "amplitudes of |sigma - continuum sigma|; for the branch `a / b`: a over the points it "
         "reports resolved to tol, b over all its points up to its first turn in eta (the last stretch before the singular "
         "end carries a larger bound, `metadata['unresolved_points']`); the continuum sigma "
         "from the route named per case (`galerkin_rod.study.continuum_sigma`: the first-integral "
         "route at 1024 nodes; its bar: the difference from 512 nodes plus the Newton floor of "
         "the 1024-node solve, `study.newton_floor`). Where the first-integral route fails (at "
         "eps = 0.005 with small gamma, where the Galerkin guess's level lies past the uniform "
         "state its orbits pass: `docs/continuum.md` section 3), the reference is the Galerkin "
         "fallback `resolved_equilibria` at tol "
         f"{res['reference_fallback']['tol']:g} on up to {res['reference_fallback']['max_n']} "
         "modes: not independent of the library's basis, and it refuses near the end of the "
         "branch, where the rows then have no reference (coverage *n/a*). Each case says which "
         "(`reference.kind` in the JSON). *Bound*: the largest reported `sigma_error`; "
         "*covered*: every achieved error <= its bound + the reference's bar. *N*: the modes "
         "chosen (per amplitude). Times: warm = best of 3 in one process after a warm-up; "
         "fresh = one new process (interpreter, import, call). "
         f"Run {res['date']}, {res['machine']['platform']}, {res['machine']['cpus']} shared cores.",
         ""]
    for case in res["cases"]:
        p = case["params"]
        L.append(f"**{case['name']}** -> (eps, alpha, gamma) = {tuple(p)}, sigma_c = "
                 f"{_fmt(case['sigma_c'], '.4g')}: {case['note']}.")
        if case.get("branch_failure"):
            f = case["branch_failure"]
            L += ["", f"No branch: {f['error']}: {f['message'][:300]}", ""]
            continue
        ref = case["reference"]
        kind = ref.get("kind") or reference_kind(ref["method"])
        L.append(f"Amplitudes {case['etas']} (end of the branch {_fmt(case['eta_end'], '.6g')}, "
                 f"{case['eta_end_from']}); reference ({REFERENCE_KINDS[kind]}): "
                 f"{ref['method'][:400]} (bar <= {_fmt(_max(ref['bar']) if ref['bar'] else math.nan)}).")
        bkinds = sorted({r["branch"].get("reference_kind") for r in case["runs"]
                         if r["branch"].get("reference_kind")} - {kind})
        if bkinds:
            L.append("Branch points: reference " + "; ".join(REFERENCE_KINDS[k] for k in bkinds)
                     + " (at some tolerances).")
        L += ["", "| tol | equilibria: achieved | bound | covered | N | warm | fresh "
              "| branch: achieved a / b | bound a / b | covered | N | status, end eta +- err "
              "| warm | fresh |",
              "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
        for r in case["runs"]:
            cells = [f"{r['tol']:.0e}"]
            for kind in ("equilibria", "branch"):
                e = r[kind]
                fresh = _fmt(e["fresh"]["seconds"], ".2f") + " s" if "fresh" in e else "-"
                if not e.get("ok"):
                    what = f"{e.get('error')} ({e.get('status')})"
                    cells += [f"failed: {what}", "-", "-", "-", _fmt(e["warm_seconds"], ".3f") + " s",
                              fresh] if kind == "equilibria" else \
                             [f"failed: {what}", "-", "-", "-", "-",
                              _fmt(e["warm_seconds"], ".3f") + " s", fresh]
                    continue
                n = e["n_modes"]
                n = ", ".join(map(str, sorted(set(n)))) if isinstance(n, list) else str(n)
                if kind == "branch":
                    cells += [f"{_fmt(e.get('achieved_max_within_tol'))} / "
                              f"{_fmt(e.get('achieved_max'))}",
                              f"{_fmt(e.get('bound_max_within_tol'))} / {_fmt(e.get('bound_max'))}"]
                else:
                    cells += [_fmt(e.get("achieved_max")), _fmt(e.get("bound_max"))]
                if not math.isfinite(_num(e.get("achieved_max", math.nan))):
                    verdict = "n/a: no reference"
                else:
                    verdict = "yes" if e.get("all_covered") else "**no**"
                cells += [verdict, n]
                if kind == "branch":
                    end = (f"{e['status']}, {_fmt(e['end_eta'], '.7f')} +- "
                           f"{_fmt(e['end_eta_error'])}")
                    unres = len(e.get("unresolved_points") or [])
                    cells.append(end + (f"; {unres} point{'s' if unres > 1 else ''} above tol"
                                        if unres else ""))
                cells += [_fmt(e["warm_seconds"], ".3f") + " s"
                          + (" (1 call)" if e.get("warm_calls") == 1 else ""), fresh]
            L.append("| " + " | ".join(cells) + " |")
        L.append("")
    L.append(END)
    return "\n".join(L) + "\n"


def write_readme(res):
    from _timing import replace_readme_section
    replace_readme_section(README, BEGIN, END, readme_section(res))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true",
                    help="canonical case, tol 1e-4 and 1e-8, warm only, output to a scratch file")
    ap.add_argument("--readme", action="store_true",
                    help="only regenerate the README section and the figure from results/tolerance.json")
    ap.add_argument("--out", default=None, help="JSON path (default results/tolerance.json)")
    ap.add_argument("--worker", help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    if a.worker:
        _worker(a.worker)
        return 0
    path = a.out or os.path.join(OUT, "tolerance.json")
    if a.readme:
        with open(path) as fh:
            res = _from_json(json.load(fh))
        write_readme(res)
        plot(res, os.path.splitext(path)[0] + ".png")
        print(f"wrote the tolerance section of {README} and the figure")
        return 0
    if a.quick and a.out is None:
        path = os.path.join(tempfile.gettempdir(), "galerkin_rod_tolerance", "tolerance_quick.json")
    t0 = time.perf_counter()
    res = measure(a.quick)
    res["total_seconds"] = time.perf_counter() - t0
    res = _jsonable(res)
    from _timing import publish
    # the figure and the README read floats, not {"$float": ...}
    return publish(path, res, plot, write_readme, readme_section, quick=a.quick,
                   for_figures=_from_json, indent=1, allow_nan=False)


if __name__ == "__main__":
    sys.exit(main())
