"""How honest the library's continuum error bars are, and where they stop being estimates (issue 10).

The numbers behind ``docs/continuum.md``.  Canonical case (0.1, 0.2, 5),
truncated surface; the reference is the independent first-integral route
(``FirstIntegralRod``, 1024 nodes, its own error measured against 2048).

1. ``gr.equilibria(p, etas, tol)`` (:func:`galerkin_rod.api.resolved_equilibria`,
   bound :func:`~galerkin_rod.resolution.estimate_error`) for tol = 1e-8 and
   1e-10: the basis chosen, the bound, the true error, their ratio;
2. fixed bases (``GalerkinRod(p, N).equilibria``, bound
   :func:`~galerkin_rod.resolution.fixed_n_error`, the 2N check) for N = 12,
   16, 24;
3. the branch points' bounds of ``gr.branch(p, n_modes=16)``
   (``metadata["sigma_error"]``) and its crease event (``eta_error``) against
   the first-integral route (``locate_crease``);
4. where the estimate itself fails: :func:`estimate_error` on small bases
   (pre-asymptotic) and near the singular end (algebraic convergence), and
   ``resolved_equilibria`` past the continuum end (status ``"unresolved"``);
5. the hard ends of issue 10 through ``gr.branch(p)`` (the small-gamma case,
   whose orbits pass a uniform state, and gamma = 1e4): status, and the
   continuum end where it is located, or the reason where it is not;
6. the refusal of discrete states without a continuum solution (the
   reproducers of issue 10).

Writes ``validation/results/continuum_errors.json`` and ``.png``.  Run from
the repository root (about 1 minute)::

    python validation/continuum_errors.py
"""
from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import math  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402
from _claims import claim, figure, finish, plot_only, publish  # noqa: E402

import galerkin_rod as gr  # noqa: E402
from galerkin_rod import CANONICAL, Params  # noqa: E402
from galerkin_rod.equilibrium import EquilibriumError  # noqa: E402
from galerkin_rod.first_integrals import FirstIntegralRod, locate_crease  # noqa: E402
from galerkin_rod.rods import GalerkinRod  # noqa: E402
from galerkin_rod.resolution import estimate_error  # noqa: E402

P = CANONICAL
ETAS = [0.02, 0.05, 0.08, 0.10, 0.11, 0.113]
WALK = [0.01, 0.02, 0.03, 0.04, 0.05, 0.06, 0.07, 0.08, 0.09, 0.10, 0.105, 0.11, 0.113]
TOLS = (1e-8, 1e-10)
N_FIXED = (12, 16, 24)
SMALL_TRIPLES = [(4, 6, 8), (6, 8, 12), (8, 12, 16)]
NEAR_END = [0.115, 0.116, 0.1165]
NEAR_END_NS = (32, 48, 64, 96, 128, 192, 256)
UNLOCATED = {"small_gamma": Params(0.02569733323132517, 0.05425634350052422, 0.10605214782806086),
             "gamma_1e4": Params(0.05, 0.5, 1e4)}
#: The spurious states of issue 10 (a fixed basis; the library must refuse them).
REPRODUCERS = {
    "eps0.273_alpha0_N8_eta0.03": (Params(0.2732122566197932, 0.0, 11.271519385766954), 8, [0.01, 0.03]),
    "eps0.062_gamma92_N64": (Params(0.06239507659745761, 0.964930208280478, 92.2731556890727), 64,
                             [0.020257774794445793]),
    "canonical_N24_eta0.117": (CANONICAL, 24, [0.117]),
}
SRC = "validation/results/continuum_errors.json"


def reference():
    """sigma(eta) by the first integrals at 1024 nodes, and its change at 2048."""
    out = {}
    for n in (1024, 2048):
        orbs = FirstIntegralRod(P, n_nodes=n).walk(WALK)
        out[n] = {e: float(o.sigma) for e, o in zip(WALK, orbs)}
    return {f"{e:g}": {"sigma": out[1024][e], "error": abs(out[1024][e] - out[2048][e])} for e in WALK}


#: A difference to the reference tests a bound only if it exceeds the reference's own error
#: (1024 against 2048 nodes) this many times; below, ``covers`` is None (not testable).
TESTABLE = 10.0


def _covers(bound, err, ref_err):
    return None if err <= TESTABLE * ref_err else bool(bound + ref_err >= err)


def _row(eta, q, ref):
    err, ref_err = abs(q.sigma - ref[f"{eta:g}"]["sigma"]), ref[f"{eta:g}"]["error"]
    return {"eta": eta, "sigma": q.sigma, "n_modes": q.n_modes, "sigma_error": q.sigma_error,
            "true_error": err, "reference_error": ref_err, "covers": _covers(q.sigma_error, err, ref_err),
            "overstatement": q.sigma_error / max(err, 1e-16)}


def tolerance_driven(ref):
    out = {}
    for tol in TOLS:
        t = time.perf_counter()
        qs = gr.equilibria(P, ETAS, tol=tol)
        out[f"{tol:g}"] = {"seconds": time.perf_counter() - t,
                           "rows": [_row(e, q, ref) for e, q in zip(ETAS, qs)]}
    return out


def fixed_bases(ref):
    out = {}
    for n in N_FIXED:
        qs = GalerkinRod(P, n).equilibria(ETAS)
        out[str(n)] = [_row(e, q, ref) for e, q in zip(ETAS, qs)]
    return out


def branch_points():
    b = gr.branch(P, n_modes=16)
    errs = np.asarray(b.metadata["sigma_error"], dtype=float)
    margin = b.event_values["ellipticity"]
    idx = [i for i in range(1, len(b)) if margin[i] >= 0.1 and abs(float(b.eta[i])) >= 0.02]
    etas = [abs(float(b.eta[i])) for i in idx]
    ref = [[o.sigma for o in FirstIntegralRod(P, n_nodes=n).walk(sorted(set(WALK[:2] + etas)))]
           for n in (1024, 2048)]
    grid = sorted(set(WALK[:2] + etas))
    rows = []
    for i, eta in zip(idx, etas):
        k = grid.index(eta)
        err, ref_err = abs(float(b.sigma[i]) - ref[0][k]), abs(ref[0][k] - ref[1][k])
        rows.append({"eta": eta, "margin": float(margin[i]), "sigma_error": float(errs[i]), "true_error": err,
                     "reference_error": ref_err, "covers": _covers(float(errs[i]), err, ref_err),
                     "overstatement": float(errs[i]) / max(err, 1e-16)})
    cr = [e for e in b.events if e.kind == "crease"][0]
    ref = locate_crease(P, 0.04, 0.06)
    crease = {"eta": cr.eta, "eta_error": cr.eta_error, "sigma": cr.sigma, "sigma_error": cr.sigma_error,
              "continuum_eta": ref.eta, "continuum_sigma": ref.sigma,
              "true_eta_error": abs(abs(cr.eta) - ref.eta), "true_sigma_error": abs(cr.sigma - ref.sigma),
              "reference_eta_error": ref.error, "reference_sigma_error": ref.sigma_error}
    # covered within the reference's own bar (locate_crease: the difference of two node counts)
    crease["covers"] = bool(crease["eta_error"] + ref.error >= crease["true_eta_error"]
                            and crease["sigma_error"] + ref.sigma_error >= crease["true_sigma_error"])
    return {"n_modes": 16, "status": b.status, "points": rows, "crease": crease,
            "all_cover": all(r["covers"] is not False for r in rows),
            "max_overstatement": max(r["overstatement"] for r in rows if "overstatement" in r)}


def estimate_failures(ref):
    """estimate_error on small bases and near the singular end, against the reference."""
    small = []
    for ns in SMALL_TRIPLES:
        for eta in (0.05, 0.10, 0.11):
            try:
                s = [GalerkinRod(P, n).equilibrium(eta, check=False).sigma for n in ns]
            except EquilibriumError as exc:
                small.append({"n_modes": list(ns), "eta": eta, "failed": exc.status})
                continue
            bound = estimate_error(ns, s)
            err = abs(s[1] - ref[f"{eta:g}"]["sigma"])
            small.append({"n_modes": list(ns), "eta": eta, "bound": bound, "true_error": err,
                          "covers": _covers(bound, err, ref[f"{eta:g}"]["error"])})
    rod = FirstIntegralRod(P, n_nodes=2048)
    orbs = rod.walk(WALK + NEAR_END)[-len(NEAR_END):]
    near = []
    for eta, o in zip(NEAR_END, orbs):
        s = []
        for n in NEAR_END_NS:
            try:
                s.append(GalerkinRod(P, n).equilibrium(eta, check=False).sigma)
            except EquilibriumError:
                s.append(math.nan)
        s = np.array(s)
        errs = np.abs(s - o.sigma)
        bounds = [estimate_error(NEAR_END_NS[k - 2:k + 1], s[k - 2:k + 1]) for k in range(2, len(s))]
        rho = [abs(s[k] - s[k - 1]) / abs(s[k - 1] - s[k - 2]) for k in range(2, len(s))]
        order = float(-np.polyfit(np.log(NEAR_END_NS), np.log(errs), 1)[0])
        near.append({"eta": eta, "margin": float(o.legendre_margin), "n_modes": list(NEAR_END_NS),
                     "true_error": errs.tolist(), "bound_of_middle": bounds, "rho": rho,
                     "covers": [bool(b >= e) for b, e in zip(bounds, errs[1:-1])], "algebraic_order": order})
    past = {}
    for eta in (0.1166, 0.117):
        try:
            gr.equilibria(P, [eta])
            past[f"{eta:g}"] = {"raised": False}
        except EquilibriumError as exc:
            past[f"{eta:g}"] = {"raised": True, "status": exc.status, "reason": str(exc)[:400]}
    return {"small_bases": small, "near_end": near, "past_the_end": past}


def unlocated():
    out = {}
    for name, p in UNLOCATED.items():
        t = time.perf_counter()
        b = gr.branch(p)
        disc = [e for e in b.events_of("ellipticity") if e.discrete]
        cont = [e for e in b.events_of("ellipticity") if not e.discrete]
        out[name] = {"params": list(p.as_tuple()), "status": b.status, "stop_reason": b.stop_reason,
                     "seconds": time.perf_counter() - t, "n_modes": b.metadata.get("n_modes"),
                     "discrete_event": {"eta": disc[0].eta, "sigma": disc[0].sigma} if disc else None,
                     "continuum_event": ({"eta": cont[0].eta, "sigma": cont[0].sigma,
                                          "eta_error": cont[0].eta_error,
                                          "sigma_error": cont[0].sigma_error} if cont else None)}
    return out


def refusals():
    out = {}
    for name, (p, n, etas) in REPRODUCERS.items():
        rod = GalerkinRod(p, n)
        try:
            qs = rod.equilibria(etas)
            out[name] = {"raised": False, "sigma": [q.sigma for q in qs],
                         "sigma_error": [q.sigma_error for q in qs]}
        except EquilibriumError as exc:
            out[name] = {"raised": True, "status": exc.status, "reason": str(exc)[:300]}
        try:
            q = rod.equilibria(etas, check=False)[-1]
            out[name]["unchecked"] = {"sigma": q.sigma, "margin": float(rod.legendre_margin(q.a, q.sigma))}
        except EquilibriumError as exc:
            out[name]["unchecked"] = {"failed": exc.status}
    return out


def make_claims(res):
    td, fx, bp = res["tolerance_driven"], res["fixed_bases"], res["branch_points"]
    rows = [r for v in td.values() for r in v["rows"]]
    over = [r["overstatement"] for r in rows if r["covers"] is not None]
    fxr = [r for v in fx.values() for r in v]
    tested = lambda rs: [r for r in rs if r["covers"] is not None]
    ok = lambda rs: sum(bool(r["covers"]) for r in rs)
    ne = res["estimate_failures"]["near_end"]
    sm = res["estimate_failures"]["small_bases"]
    un, rf = res["unlocated"], res["refusals"]
    return [
        claim("continuum error bars of sigma (issue 10: cover the true error, overstate by <~100x)", "-",
              f"gr.equilibria tol 1e-8/1e-10: {ok(rows)}/{len(tested(rows))} testable bounds cover, overstatement "
              f"{min(over):.1f}..{max(over):.2g}; fixed N = {N_FIXED}: {ok(fxr)}/{len(tested(fxr))} "
              f"cover; branch points (N = 16): {'all' if bp['all_cover'] else 'NOT all'} cover, crease event "
              f"{'covers' if bp['crease']['covers'] else 'does NOT cover'}",
              f"reference: first integrals (own error <= {max(r['reference_error'] for r in rows):.0e}); "
              f"{len(rows) + len(fxr) - len(tested(rows + fxr))} differences below {TESTABLE:g} x that not testable",
              "agrees" if all(r["covers"] is not False for r in rows + fxr) and bp["all_cover"]
              else "qualified: see json",
              SRC),
        claim("where the a posteriori estimate fails", "-",
              f"small bases: {sum(r.get('covers') is False for r in sm)}/{len(sm)} triples under-estimate; "
              f"near the end (eta = {ne[-1]['eta']}, margin {ne[-1]['margin']:.3f}): rho up to "
              f"{max(ne[-1]['rho']):.2f}, {sum(ne[-1]['covers'])}/{len(ne[-1]['covers'])} bounds cover",
              "past the end: " + ", ".join(f"{k}: {v.get('status')}" for k, v in
                                          res["estimate_failures"]["past_the_end"].items()),
              "explained: the geometric tail factor assumes monotone convergence", SRC),
        claim("the hard ends of issue 10 (gr.branch)", "-",
              "; ".join(f"{k}: status {v['status']}" + (
                  f", end eta = {v['continuum_event']['eta']:.7f} +- {v['continuum_event']['eta_error']:.0e}"
                  if v["continuum_event"] else ", no continuum end") for k, v in un.items()),
              "-", ("agrees: both ends located (checks: continuum_end_small_gamma.py, tests/test_branch_rod.py)"
                    if all(v["continuum_event"] for v in un.values()) else
                    "explained: where the first-integral route cannot converge the branch ends "
                    "'unresolved' and says so (gamma = 1e4: docs/continuum.md section 3)"), SRC),
        claim("states without a continuum solution are refused", "-",
              "; ".join(f"{k}: {v.get('status') if v['raised'] else 'returned with sigma_error ' + format(v['sigma_error'][-1], '.2g')}"
                        for k, v in rf.items()),
              "-", "agrees" if all(v["raised"] for v in rf.values()) else
              "qualified: a fixed-N state past the continuum end (N-mode problem still elliptic) is returned; "
              "its 2N bound says it is not resolved",
              SRC),
    ]


def plot(res, claims):
    plt, path = figure("continuum_errors")
    fig, ax = plt.subplots(1, 2, figsize=(12, 4.6))
    for tol, v in res["tolerance_driven"].items():
        r = v["rows"]
        ax[0].semilogy([x["eta"] for x in r], [x["sigma_error"] for x in r], "o-", label=f"bound, tol {tol}")
        ax[0].semilogy([x["eta"] for x in r], [max(x["true_error"], 1e-16) for x in r], "x:",
                       label=f"true error, tol {tol}")
    pts = res["branch_points"]["points"]
    ax[0].semilogy([x["eta"] for x in pts if "covers" in x], [x["sigma_error"] for x in pts if "covers" in x],
                   "s", mfc="none", label="branch points N = 16: bound")
    ax[0].semilogy([x["eta"] for x in pts if "covers" in x],
                   [max(x["true_error"], 1e-16) for x in pts if "covers" in x], "+", label="... true error")
    ax[0].set_xlabel(r"$\eta$")
    ax[0].set_title(r"continuum error bounds of $\sigma$ vs first integrals")
    for r in res["estimate_failures"]["near_end"]:
        ax[1].loglog(r["n_modes"], r["true_error"], "o-", label=rf"$\eta = {r['eta']}$: $|\sigma_N - \sigma|$")
        ax[1].loglog(r["n_modes"][1:-1], r["bound_of_middle"], "k+", ms=8)
    ax[1].set_xlabel("N (Galerkin modes)")
    ax[1].set_title("near the singular end: algebraic convergence (+: bounds)")
    for a in ax:
        a.grid(True, which="both", alpha=0.3)
        a.legend(fontsize=7)
    finish(fig, path, claims)


def main():
    t0 = time.perf_counter()
    ref = reference()
    res = {"params": dict(zip(("eps", "alpha", "gamma"), P.as_tuple())), "reference": ref,
           "tolerance_driven": tolerance_driven(ref), "fixed_bases": fixed_bases(ref),
           "branch_points": branch_points(), "estimate_failures": estimate_failures(ref),
           "unlocated": unlocated(), "refusals": refusals()}
    publish("continuum_errors", res, t0, make_claims, plot)


if __name__ == "__main__":
    if not plot_only("continuum_errors", plot):
        main()
