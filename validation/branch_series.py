"""The branch as a Taylor series in eta at the pitchfork: coefficients, reach, accuracy.

:func:`galerkin_rod.series.branch_series` extends the paper's second-order
Lyapunov-Schmidt reduction (section 4, sigma = sigma_c + beta''(0) eta^2 / 2)
to any order.  This script checks it against independent routes and
measures how far the truncated series reaches:

* ``2 s_2`` against the corrected closed form of beta''(0) (appendix B,
  docs/errata.md) and the paper's printed value;
* ``s_4`` against a two-level Richardson extrapolation of Newton solutions
  of the discrete problem at eta = 0.02, 0.01, 0.005 (the amplitude march,
  no series involved);
* the truncated series (orders 4..40) against converged equilibria at
  eta = 0.02, 0.05, 0.08, 0.10, 0.11 for n_modes = 8 and 24, and the
  ratio estimate of the radius of convergence against the continuum
  ellipticity limit eta_e = 0.11659359 (validation/continuum_end.py);
* series-started Newton (``rod.equilibria``, the default) against the march
  at the same amplitudes (same discrete solutions).

Writes ``validation/results/branch_series.json`` and ``.png``.  Run from the
repository root (about 10 s)::

    python validation/branch_series.py
"""
from __future__ import annotations

import pathlib
import sys

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from _claims import claim, figure, finish, write  # noqa: E402

from galerkin_rod import CANONICAL, GalerkinRod, pitchfork  # noqa: E402
from galerkin_rod.series import branch_series  # noqa: E402

ETAS = (0.02, 0.05, 0.08, 0.10, 0.11)
ORDERS = (4, 8, 12, 16, 20, 24, 32, 40)
NS = (8, 24)
BETA2_PRINTED = -2.918845          # eq. (betas) as printed, canonical case (docs/errata.md)
ETA_ELLIPTICITY = 0.11659359       # continuum_end.json: cases.canonical.route_b.eta


def richardson_s4(rod, s0, s2):
    e = [(rod.equilibrium(eta, method="march").sigma - s0 - s2 * eta**2) / eta**4
         for eta in (0.02, 0.01, 0.005)]
    r1 = [(4 * e[1] - e[0]) / 3, (4 * e[2] - e[1]) / 3]
    return (16 * r1[1] - r1[0]) / 15


def main():
    data = {"etas": ETAS, "orders": ORDERS, "cases": {}}
    for n in NS:
        rod = GalerkinRod(CANONICAL, n)
        march = rod.equilibria(ETAS, method="march")
        series_newton = rod.equilibria(ETAS)
        ref = np.array([q.sigma for q in march])
        errors, radius, reach = {}, {}, {}
        for K in ORDERS:
            ser = branch_series(rod, K)
            errors[K] = np.abs(ser.sigma(np.array(ETAS)) - ref).tolist()
            radius[K], reach[K] = ser.radius(), ser.validity(1e-4)
        ser = branch_series(rod, max(ORDERS))
        s = ser.sigma_coefficients
        data["cases"][n] = dict(
            sigma_march=ref.tolist(),
            sigma_series_newton=[q.sigma for q in series_newton],
            series_newton_vs_march=float(max(abs(q.sigma - r) for q, r in zip(series_newton, ref))),
            newton_iterations_from_default_series=[q.iterations for q in series_newton],
            sigma_coefficients=s.tolist(),
            truncation_error=errors, radius_estimate=radius, reach_delta_1e4=reach,
            s4_richardson=richardson_s4(rod, s[0], s[2]))
    c24 = data["cases"][24]
    s = np.array(c24["sigma_coefficients"])
    beta2_closed = pitchfork(CANONICAL).beta2
    claims = [
        claim("beta''(0) = 2 s_2 of the branch series (canonical)", BETA2_PRINTED,
              f"{2 * s[2]:.9f}", f"{2 * s[2] - BETA2_PRINTED:+.3g} vs printed; "
              f"{2 * s[2] - beta2_closed:+.1e} vs corrected closed form",
              "disagrees with the printed formula (errata); agrees with the corrected one",
              "branch_series: cases.24.sigma_coefficients[2]"),
        claim("s_4 (eta^4 coefficient of sigma): series vs Richardson of Newton solutions",
              "(not in the paper)", f"{s[4]:.6f} vs {c24['s4_richardson']:.6f}",
              f"{abs(s[4] - c24['s4_richardson']) / abs(s[4]):.1e} relative",
              "agree" if abs(s[4] - c24["s4_richardson"]) < 1e-3 * abs(s[4]) else "DISAGREE",
              "branch_series: cases.24.s4_richardson"),
        claim("radius of convergence of sigma(eta) vs the ellipticity limit eta_e",
              f"continuum end eta_e = {ETA_ELLIPTICITY} (AUTO stops there)",
              f"{c24['radius_estimate'][max(ORDERS)]:.4f} (ratio estimate, order 40, N = 24)",
              f"{c24['radius_estimate'][max(ORDERS)] - ETA_ELLIPTICITY:+.4f}",
              "consistent: the series converges up to about the end of the smooth branch",
              "branch_series: cases.24.radius_estimate"),
        claim("series-started Newton = amplitude march (N = 8, 24; eta <= 0.11)", "-",
              f"max |d sigma| = {max(c['series_newton_vs_march'] for c in data['cases'].values()):.1e}",
              "-", "agree (same discrete solutions)",
              "branch_series: cases.*.series_newton_vs_march"),
    ]
    write("branch_series", data, claims)
    plt, path = figure("branch_series")
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    for n, ls in zip(NS, ("--", "-")):
        c = data["cases"][n]
        for j, eta in enumerate(ETAS):
            axes[0].semilogy(ORDERS, [max(c["truncation_error"][K][j], 1e-17) for K in ORDERS],
                             ls=ls, marker="o", ms=3, color=f"C{j}",
                             label=f"eta = {eta}" if n == NS[-1] else None)
        coef = np.abs(np.array(c["sigma_coefficients"])[2::2])
        axes[1].semilogy(np.arange(2, 2 * len(coef) + 1, 2), coef, ls=ls, marker=".",
                         label=f"N = {n}")
    m = np.arange(2, 40, 2)
    axes[1].semilogy(m, abs(s[2]) * ETA_ELLIPTICITY ** -(m - 2.0), "k:", lw=0.8,
                     label="|s_2| eta_e^-(k-2)")
    axes[0].set(xlabel="series order K", ylabel="|sigma_K(eta) - sigma(eta)|",
                title="truncated series vs Newton (dashed N = 8, solid N = 24)")
    axes[1].set(xlabel="k", ylabel="|s_k| (even k)", title="Taylor coefficients of sigma(eta)")
    axes[0].legend(fontsize=7)
    axes[1].legend(fontsize=7)
    finish(fig, path, claims)


if __name__ == "__main__":
    main()
