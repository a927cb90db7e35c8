"""What the truncated model's Galerkin branch does past the ellipticity limit (issue 4).

Canonical parameters (eps, alpha, gamma) = (0.1, 0.2, 5), truncated surface.
The continuum branch ends at eta_e = 0.11659359 (validation/continuum_end.py):
smooth orbits of the first integrals (M), (C) exist below it and not above.
The discrete problem does not know this.  This script measures

1. along ``GalerkinRod(p, N).branch(stop_at=())`` for N = 12..128: the
   discrete ellipticity event eta_ell(N), the first ``stability`` event past
   it (a second negative Hessian eigenvalue), and the largest amplitude the
   discrete branch reaches, eta_f(N) (a fold in eta: the branch turns back
   there and continues as a spurious, N-dependent curve); n_negative and
   sigma along the first steps of the return leg;
2. equilibria at fixed amplitudes past eta_e (``equilibrium(eta)``) for the
   same N: whether Newton converges, sigma, n_negative, the Legendre margin
   and the field differences between successive N (do they converge?);
3. why a collocation code (AUTO-07p) stops exactly at eta_e: on first-integral
   orbits approaching the limit, the amplification ``1 / margin`` of the
   inverse Legendre matrix (the first-order system solves for
   ``(mu'', theta'') = L^-1 (...)``) and the Jacobian of that vector field
   grow like ``(eta_e - eta)^(-1/2)``, while the second derivatives themselves
   stay bounded (the right-hand side tends to the range of L: a 0/0 singular
   point of the first-order system, like a sonic point);
4. the same first-order system solved by collocation (scipy's solve_bvp, the
   competitor in benchmarks/competitors/solve_bvp_rod.py), continued in eta:
   the last amplitude at which it converges and how it fails beyond.

Writes ``validation/results/beyond_ellipticity.json`` and ``.png``.  Run from
the repository root (about 1 minute)::

    python validation/beyond_ellipticity.py
"""
from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import time  # noqa: E402

import numpy as np  # noqa: E402
from _claims import claim, figure, finish, plot_only, write  # noqa: E402

from galerkin_rod import CANONICAL  # noqa: E402
from galerkin_rod.equilibrium import EquilibriumError  # noqa: E402
from galerkin_rod.first_integrals import FirstIntegralRod  # noqa: E402
from galerkin_rod.rods import GalerkinRod  # noqa: E402

P = CANONICAL
#: continuum ellipticity limit, validation/results/continuum_end.json:
#: cases.canonical.route_b.{eta,sigma} (level-distance extrapolation, +- 3e-9)
ETA_E, SIGMA_E = 0.11659359, 0.24544704
N_LIST = [12, 16, 24, 32, 48, 64, 96, 128]
STEPS = {12: 90, 16: 90, 24: 60}        # longer traces for the spurious legs of small N
DEFAULT_STEPS = 30
ETA_FIXED = [0.1160, 0.1168, 0.1175, 0.1190]
ETA_WALK = [0.09, 0.10, 0.11, 0.113, 0.115, 0.116, 0.1163, 0.1165, 0.11655, 0.11657]
X = np.linspace(0.0, 1.0, 2001)
COLLOCATION_TOL, COLLOCATION_MAX_NODES, COLLOCATION_MESH = 1e-6, 20000, 401


def eta_fold(b, start):
    """First local maximum of eta after point ``start``, refined by a parabola through its neighbours."""
    turn = [j for j in range(start, len(b) - 1) if b.eta[j + 1] < b.eta[j]]
    i = turn[0] if turn else len(b) - 1
    if 0 < i < len(b) - 1:
        s = np.arange(-1, 2)
        c = np.polyfit(s, b.eta[i - 1:i + 2], 2)
        cs = np.polyfit(s, b.sigma[i - 1:i + 2], 2)
        t = -c[1] / (2 * c[0])
        if abs(t) <= 1:
            return float(np.polyval(c, t)), float(np.polyval(cs, t)), i
    return float(b.eta[i]), float(b.sigma[i]), i


def trace(n):
    rod = GalerkinRod(P, n)
    b = rod.branch(eta_max=0.14, stop_at=(), max_steps=STEPS.get(n, DEFAULT_STEPS))
    ell = [e for e in b.events_of("ellipticity") if e.discrete][0]     # the N-mode problem's event
    stab = [e for e in b.events_of("stability") if e.eta > 0 and e.index >= ell.index]
    ef, sf, i = eta_fold(b, ell.index)
    return {"n_modes": n, "status": b.status, "stop_reason": b.stop_reason, "points": len(b),
            "ellipticity_eta": ell.eta, "ellipticity_sigma": ell.sigma,
            "first_stability_event_after_ellipticity": ({"eta": stab[0].eta, "sigma": stab[0].sigma}
                                                        if stab else None),
            "eta_fold": ef, "sigma_at_eta_fold": sf, "n_negative_at_eta_fold": int(b.n_negative[i]),
            "max_n_negative_on_trace": int(b.n_negative.max()),
            "min_sigma_on_trace": float(b.sigma.min()),
            "eta": b.eta.tolist(), "sigma": b.sigma.tolist(), "n_negative": b.n_negative.tolist()}


def fixed_eta():
    out, prev = {f"{e:g}": [] for e in ETA_FIXED}, {}
    for n in N_LIST:
        rod = GalerkinRod(P, n)
        for eta in ETA_FIXED:
            key = f"{eta:g}"
            try:
                eq = rod.equilibrium(eta, check=False)     # the discrete problem, refused or not
            except EquilibriumError as exc:
                out[key].append({"n_modes": n, "converged": False, "status": exc.status,
                                 "reason": exc.reason, "failed_at_eta": exc.eta})
                continue
            f = rod.fields(eq.a, X)
            margin = rod.legendre_margin(eq.a, eq.sigma)
            row = {"n_modes": n, "converged": True, "sigma": eq.sigma, "n_negative": eq.n_negative(),
                   "legendre_margin": margin, "refused_by_check": bool(not margin > 0),
                   "max_abs_theta_x": float(np.abs(f.theta_x).max())}
            if key in prev:
                pf = prev[key]
                row["field_change_from_previous_n"] = float(max(np.abs(f.mu - pf.mu).max(),
                                                                np.abs(f.theta - pf.theta).max()))
                row["sigma_change_from_previous_n"] = abs(eq.sigma - out[key][-1]["sigma"])
            prev[key] = f
            out[key].append(row)
        for key in out:   # differences only between consecutive converged N
            if out[key] and not out[key][-1]["converged"]:
                prev.pop(key, None)
    return out


def first_order_field(w, mu, p, q, sigma):
    """``(mu'', theta'') = L^-1 (w_mu - w_pmu p, -w_qmu p)``: the Euler-Lagrange system
    (w_p)' = w_mu, (w_q)' = 0 solved for the second derivatives, i.e. the vector field
    of the first-order form (mu, mu', theta, theta')' that a collocation code integrates."""
    L = w.legendre(mu, p, q, sigma)
    r1 = w.partial(mu, p, q, sigma, (0,)) - w.partial(mu, p, q, sigma, (0, 1)) * p
    r2 = -w.partial(mu, p, q, sigma, (0, 2)) * p
    det = L[0, 0] * L[1, 1] - L[0, 1] ** 2
    return np.array([L[1, 1] * r1 - L[0, 1] * r2, -L[0, 1] * r1 + L[0, 0] * r2]) / det


def field_and_jacobian(w, o):
    """max |f| and max_x ||df/d(mu, mu', theta')||_F on an orbit (forward differences)."""
    z = [o.mu, o.p, o.q]
    f0 = first_order_field(w, *z, o.sigma)
    jac = []
    for k in range(3):
        h = 1e-6 * max(1.0, float(np.abs(z[k]).max()))
        zk = [zz + (h if i == k else 0.0) for i, zz in enumerate(z)]
        jac.append((first_order_field(w, *zk, o.sigma) - f0) / h)
    return float(np.abs(f0).max()), float(np.sqrt((np.array(jac) ** 2).sum(axis=(0, 1))).max())


def singular_growth():
    """Legendre margin, the first-order vector field and its Jacobian on orbits approaching eta_e."""
    rod = FirstIntegralRod(P, n_nodes=1024)
    rows = []
    for eta, o in zip(ETA_WALK, rod.walk(ETA_WALK)):
        fmax, jmax = field_and_jacobian(rod.w, o)
        rows.append({"eta": eta, "sigma": float(o.sigma), "inverse_margin": 1.0 / o.legendre_margin,
                     "max_abs_second_derivatives": fmax, "max_jacobian_norm": jmax})
    d = np.array([ETA_E - r["eta"] for r in rows])
    near = d < 2e-3
    fit = lambda key: float(np.polyfit(np.log(d[near]), np.log([r[key] for r, m in zip(rows, near) if m]), 1)[0])
    return {"rows": rows, "inverse_margin_exponent": fit("inverse_margin"),
            "jacobian_exponent": fit("max_jacobian_norm"),
            "second_derivatives_exponent": fit("max_abs_second_derivatives")}


def collocation():
    """AUTO-style collocation: scipy's solve_bvp on the first-order system, continued in eta.

    Uses the solve_bvp competitor of benchmarks/competitors/solve_bvp_rod.py (the strong form
    y = (mu, mu', theta, theta', z) with (mu'', theta'') = L^-1 (...), 4th-order Lobatto
    collocation, adaptive mesh).  Natural continuation to eta = 0.1165 (each solve restarted on a
    uniform mesh of COLLOCATION_MESH nodes), then bisection on convergence up to eta_e + 2e-5.
    """
    from benchmarks.competitors.solve_bvp_rod import BVPError, BVPRod
    rod = BVPRod(P)
    etas = [0.02, 0.04, 0.06, 0.08, 0.09, 0.10, 0.11, 0.113, 0.115, 0.116, 0.1163, 0.1165]
    x, y, p = rod.critical_guess(etas[0], COLLOCATION_MESH)
    kw = dict(tol=COLLOCATION_TOL, max_nodes=COLLOCATION_MAX_NODES)
    path = []
    for eta in etas:
        sol = rod.solve(eta, x, y, p, **kw)
        path.append({"eta": eta, "sigma": float(sol.p[0]), "nodes": int(sol.x.size)})
        x = np.linspace(0.0, 1.0, COLLOCATION_MESH)
        y, p = sol.sol(x), sol.p
    lo, hi, last, failure = etas[-1], ETA_E + 2e-5, sol, None
    while hi - lo > 1e-8:
        mid = 0.5 * (lo + hi)
        xs = np.linspace(0.0, 1.0, COLLOCATION_MESH)
        try:
            s = rod.solve(mid, xs, last.sol(xs), last.p, **kw)
            lo, last = mid, s
        except BVPError as exc:
            hi, failure = mid, {"eta": mid, "status": int(exc.status), "message": exc.message}
    ym = last.y
    margin = rod.density.legendre_margin(ym[0], ym[1], ym[3], float(last.p[0]))
    return {"tol": COLLOCATION_TOL, "max_nodes": COLLOCATION_MAX_NODES, "restart_mesh": COLLOCATION_MESH,
            "path": path, "last_converged_eta": lo, "first_failed_eta": hi,
            "sigma_at_last_converged": float(last.p[0]), "nodes_at_last_converged": int(last.x.size),
            "min_legendre_margin_on_mesh": float(margin.min()), "failure": failure,
            "source": "benchmarks/competitors/solve_bvp_rod.py (BVPRod)"}


def fold_convergence(traces):
    """Power law of eta_f(N) - eta_e and of the first stability event past ellipticity (N >= 24)."""
    sel = [t for t in traces if t["n_modes"] >= 24]
    n = np.log([t["n_modes"] for t in sel])
    out = {}
    for key, vals in (("eta_fold", [t["eta_fold"] for t in sel]),
                      ("stability_event", [t["first_stability_event_after_ellipticity"]["eta"] for t in sel]),
                      ("ellipticity_event", [t["ellipticity_eta"] for t in sel])):
        d = np.array(vals) - ETA_E
        c = np.polyfit(n, np.log(d), 1)
        out[key] = {"excess_over_eta_e": d.tolist(), "order": float(-c[0]), "constant": float(np.exp(c[1]))}
    return out


def make_claims(res):
    tr, fx, g, co = res["traces"], res["fixed_eta"], res["singular_growth"], res["collocation"]
    fail = {k: [r["n_modes"] for r in v if not r["converged"]] for k, v in fx.items()}
    k = "0.1168"
    ok = [r for r in fx[k] if r["converged"]]
    spread = (max(r["sigma"] for r in ok) - min(r["sigma"] for r in ok)) if ok else float("nan")
    src = "validation/results/beyond_ellipticity.json"
    return [
        claim("branch cannot be continued past its end points (AUTO failed to converge)",
              "AUTO stops", f"Galerkin: discrete branch folds back at eta_f(N) = "
              f"{tr[0]['eta_fold']:.5f} (N={tr[0]['n_modes']}) .. {tr[-1]['eta_fold']:.6f} "
              f"(N={tr[-1]['n_modes']}) -> eta_e = {ETA_E}; at eta = {k} Newton fails for N = {fail[k]}",
              f"converged N at eta = {k} spread {spread:.1e} in sigma (no convergence)",
              "explained: no smooth equilibria past eta_e; discrete ones are spurious", src),
        claim("first-order (AUTO) form of the Euler-Lagrange system near the end point", "-",
              f"1/margin ~ (eta_e - eta)^{g['inverse_margin_exponent']:.2f}; (mu'', theta'') = L^-1(...) "
              f"stays bounded (max {g['rows'][-1]['max_abs_second_derivatives']:.1f}) but its Jacobian "
              f"grows like (eta_e - eta)^{g['jacobian_exponent']:.2f}",
              "-", "explained: the vector field L^-1(...) is singular at det L = 0", src),
        claim("collocation (AUTO-like) continuation stops at the ellipticity limit",
              "AUTO end point sigma = 0.2454470 (as reported in issue 4)",
              f"solve_bvp (tol {co['tol']:g}): last converged eta = {co['last_converged_eta']:.7f}, "
              f"sigma = {co['sigma_at_last_converged']:.7f}; then '{(co['failure'] or {}).get('message', '')}'",
              f"eta_e - eta_last = {ETA_E - co['last_converged_eta']:.1e}",
              "explained: collocation fails where det L -> 0 (continuum limit eta_e)", src),
    ]


def plot(res, claims):
    plt, path = figure("beyond_ellipticity")
    fig, ax = plt.subplots(1, 3, figsize=(17, 4.8))
    for t in res["traces"]:
        ax[0].plot(t["sigma"], t["eta"], ".-", ms=2, lw=0.8, label=f"N = {t['n_modes']}")
    ax[0].plot([SIGMA_E], [ETA_E], "k*", ms=10, label="continuum limit")
    ax[0].set_xlabel(r"$\sigma$")
    ax[0].set_ylabel(r"$\eta$")
    ax[0].set_title("branch(stop_at=()): spurious continuation past ellipticity")
    for t in res["traces"]:
        if t["n_modes"] >= 32:
            ax[1].plot((np.array(t["sigma"]) - SIGMA_E) * 1e3, (np.array(t["eta"]) - ETA_E) * 1e3, ".-", ms=3,
                       lw=0.8, label=f"N = {t['n_modes']}")
            ax[1].plot([(t["ellipticity_sigma"] - SIGMA_E) * 1e3], [(t["ellipticity_eta"] - ETA_E) * 1e3], "kx")
    ax[1].plot([], [], "kx", label="discrete ellipticity event")
    ax[1].plot([0], [0], "k*", ms=10, label="continuum limit")
    co = res["collocation"]
    ax[1].plot([(co["sigma_at_last_converged"] - SIGMA_E) * 1e3], [(co["last_converged_eta"] - ETA_E) * 1e3],
               "bs", mfc="none", ms=8, label="last solve_bvp solution")
    ax[1].set_ylim((0.1160 - ETA_E) * 1e3, (0.1180 - ETA_E) * 1e3)
    ax[1].set_xlim((0.2435 - SIGMA_E) * 1e3, (0.2465 - SIGMA_E) * 1e3)
    ax[1].set_xlabel(r"$(\sigma - \sigma_e) \times 10^{3}$")
    ax[1].set_ylabel(r"$(\eta - \eta_e) \times 10^{3}$")
    ax[1].set_title(rf"zoom at the continuum limit ($\sigma_e = {SIGMA_E:.5f}$, $\eta_e = {ETA_E:.5f}$)")
    g = res["singular_growth"]["rows"]
    d = [ETA_E - r["eta"] for r in g]
    ax[2].loglog(d, [r["inverse_margin"] for r in g], "o-", label="1 / Legendre margin (first integrals)")
    ax[2].loglog(d, [r["max_jacobian_norm"] for r in g], "s-",
                 label=r"$\max\,\|\partial(\mu'', \vartheta'')/\partial(\mu, \mu', \vartheta')\|$")
    ax[2].loglog(d, [r["max_abs_second_derivatives"] for r in g], "^-", label=r"$\max\,|(\mu'', \vartheta'')|$")
    ax[2].loglog(d, 20 * np.array(d) ** -0.5, "k:", label=r"$(\eta_e - \eta)^{-1/2}$")
    ax[2].set_xlabel(r"$\eta_e - \eta$")
    ax[2].set_title("first-order system at the end point (first integrals)")
    for a in ax:
        a.grid(True, which="both", alpha=0.3)
        a.legend(fontsize=7)
    finish(fig, path, claims)


def main():
    t0 = time.perf_counter()
    res = {"params": dict(zip(("eps", "alpha", "gamma"), P.as_tuple())),
           "continuum_limit": {"eta": ETA_E, "sigma": SIGMA_E,
                               "source": "validation/results/continuum_end.json: cases.canonical.route_b"},
           "traces": [trace(n) for n in N_LIST], "fixed_eta": fixed_eta(),
           "singular_growth": singular_growth(), "collocation": collocation()}
    res["fold_convergence"] = fold_convergence(res["traces"])
    res["seconds"] = time.perf_counter() - t0
    claims = make_claims(res)
    write("beyond_ellipticity", res, claims)
    plot(res, claims)
    for t in res["traces"]:
        print(t["n_modes"], t["ellipticity_eta"], t["first_stability_event_after_ellipticity"],
              t["eta_fold"], t["sigma_at_eta_fold"], t["n_negative_at_eta_fold"], t["max_n_negative_on_trace"],
              t["min_sigma_on_trace"], t["status"], t["stop_reason"][:50])
    for k, v in res["fixed_eta"].items():
        for r in v:
            print(k, {a: b for a, b in r.items() if a != "reason"})
    print({k: v for k, v in res["singular_growth"].items() if k != "rows"})
    print(res["fold_convergence"])
    print({k: v for k, v in res["collocation"].items() if k != "path"})
    print(f"{res['seconds']:.1f} s")


if __name__ == "__main__":
    if not plot_only("beyond_ellipticity", plot):
        main()
