"""Command line interface: ``galerkin-rod``.

Subcommands
-----------
``sigma-c``  critical imbalance for dimensionless or dimensional parameters
``table1``   the paper's Table 1 (eps = 0.1), recomputed, with the printed values
``branch``   trace the folded branch, save it (npz + JSON) and draw it
``paper``    everything the library computes for the paper's canonical case
``validate`` run the paper reproductions in ``validation/`` and tabulate the verdicts

Bad arguments print one line ``galerkin-rod: error: ...`` and exit with status 2.
"""
from __future__ import annotations

import argparse
import sys

import numpy as np

from . import analytic
from .params import CANONICAL, Params

__all__ = ["main", "table1", "collect_claims", "claims_markdown", "TABLE1_ALPHA", "TABLE1_GAMMA",
           "TABLE1_PRINTED"]

#: Rows (alpha) and columns (gamma) of Table 1 of the paper, eps = 0.1.
TABLE1_ALPHA = (0.0, 0.2, 0.4, 0.6, 0.8, 1.0)
TABLE1_GAMMA = (0.3, 0.5, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0)
#: The values printed in Table 1 -- for comparison only, never used as results.
TABLE1_PRINTED = np.array([
    [0.8973, 0.6743, 0.4794, 0.3649, 0.3219, 0.2988, 0.2841, 0.2738],
    [0.8478, 0.6385, 0.4542, 0.3460, 0.3056, 0.2842, 0.2707, 0.2613],
    [0.8299, 0.6180, 0.4355, 0.3301, 0.2915, 0.2713, 0.2587, 0.2500],
    [0.8365, 0.6102, 0.4225, 0.3171, 0.2793, 0.2598, 0.2479, 0.2398],
    [0.8590, 0.6121, 0.4143, 0.3066, 0.2689, 0.2498, 0.2383, 0.2306],
    [0.8905, 0.6208, 0.4100, 0.2983, 0.2601, 0.2411, 0.2297, 0.2222],
])


class _Parser(argparse.ArgumentParser):
    """ArgumentParser whose errors are a single line and exit status 2."""

    def error(self, message):
        self.exit(2, f"galerkin-rod: error: {message}\n")


def table1(eps=0.1):
    """Recompute Table 1: sigma_c on the (alpha, gamma) grid, shape (6, 8)."""
    a, g = np.meshgrid(TABLE1_ALPHA, TABLE1_GAMMA, indexing="ij")
    return analytic.sigma_c(eps, a, g)


def _format_table(values, printed=None):
    lines = ["alpha \\ gamma " + "".join(f"{g:>9g}" for g in TABLE1_GAMMA)]
    for i, a in enumerate(TABLE1_ALPHA):
        row = "".join(f"{v:9.4f}" for v in values[i])
        lines.append(f"{a:13.1f} " + row)
    if printed is not None:
        same = np.round(values, 4) == printed
        lines.append(f"cells equal to the printed Table 1 after rounding to 4 decimals: "
                     f"{int(same.sum())}/{same.size}")
        lines.append("cells with sigma_c > 1/2 (the paper's grey, 'non-admissible' cells): "
                     f"{int((values > 0.5).sum())}; with the imbalance of eq. (wtot) ranging over "
                     f"[-1, 1] (docs/errata.md, row 28) cells above 1: {int((values > 1).sum())}")
    return "\n".join(lines)


def _params_from_args(args):
    dim = [args.h, args.ell, args.alpha1, args.alpha2, args.sigma_a, args.sigma_b]
    if any(v is not None for v in dim):
        if any(v is None for v in dim):
            raise ValueError("dimensional input needs all of --h --ell --alpha1 --alpha2 "
                             "--sigma-a --sigma-b")
        return Params.from_dimensional(*dim)
    return Params(args.eps, args.alpha, args.gamma), None


def _cmd_sigma_c(args, out):
    params, sigma = _params_from_args(args)
    cm = analytic.critical_mode(params)
    print(f"eps = {params.eps:.10g}, alpha = {params.alpha:.10g}, gamma = {params.gamma:.10g}", file=out)
    print(f"mu0     = {cm.mu0:.15g}", file=out)
    print(f"sigma_c = {cm.sigma_c:.15g}", file=out)
    print(f"kappa   = {cm.kappa:.15g}", file=out)
    if sigma is not None:
        side = "above" if abs(2 * sigma) > cm.sigma_c else "below"
        print(f"sigma   = {sigma:.15g} (from the tensions, eq. (const)); in the units of eq. (wtot) "
              f"and sigma_c it is 2 sigma = {2 * sigma:.15g}, {side} sigma_c (docs/errata.md, row 28)",
              file=out)
    return 0


def _cmd_table1(args, out):
    values = table1()
    print("Table 1: sigma_c for eps = 0.1 (recomputed from eqs. (mu0), (CC), (sigmac))", file=out)
    print(_format_table(values, TABLE1_PRINTED), file=out)
    return 0


def _section(title, out):
    print(f"\n== {title} ==", file=out)


def _cmd_paper(args, out):
    p = CANONICAL
    print("galerkin_rod: the paper's canonical case (section 4.1)", file=out)
    print(f"eps = {p.eps}, alpha = {p.alpha}, gamma = {p.gamma}", file=out)

    _section("Straight state (eqs. (mu0), (approx_mu0))", out)
    m = float(analytic.mu0(*p.as_tuple()))
    ma = float(analytic.mu0_approx(*p.as_tuple()))
    print(f"mu0 = {m:.15g}; cube-root approximation {ma:.6g} (relative error {abs(ma - m) / m:.2e})",
          file=out)

    _section("Stiffnesses and critical imbalance (eqs. (CC), (sigmac), (K))", out)
    cm = analytic.critical_mode(p)
    print(f"C11 = {cm.C11:.10g}, C13 = {cm.C13:.10g}, C22 = {cm.C22:.10g}, C33 = {cm.C33:.10g}",
          file=out)
    print(f"sigma_c = {cm.sigma_c:.15g}, kappa = {cm.kappa:.15g}", file=out)
    print("critical values of the straight state (eqs. (omega), (secsol)):", file=out)
    for v in analytic.critical_values(p, 4):
        print(f"  sigma = {v.sigma:.12g}  omega = {v.omega:.10g}  ({v.family}, k = {v.k})", file=out)

    _section("Table 1", out)
    print(_format_table(table1(), TABLE1_PRINTED), file=out)

    _section("Kras softening (section 5)", out)
    k = analytic.kras_softening(healthy=p)
    print(f"sigma_h = {k.sigma_h:.4f}, sigma_t = {k.sigma_t:.4f} (eq. (const); paper: 0.25 and 0); "
          f"in the units of sigma_c: {2 * k.sigma_h:.4f} and {2 * k.sigma_t:.4f}", file=out)
    print(f"softening ratio chi^3 (sa+sb)^h/(sa+sb)^t = {k.ratio_paper_formula:.4f} "
          f"(paper prints {k.ratio_printed})", file=out)
    print(f"same ratio with the exact quartic for mu0 at the canonical healthy tissue: "
          f"{k.ratio_exact:.4f} (gamma^t/gamma^h = {k.gamma_ratio_exact:.4f}, chi^3 = {k.chi**3:.4f})",
          file=out)

    _section("Pitchfork coefficients (section 4, appendix B; docs/errata.md)", out)
    from .galerkin import GalerkinRod
    from .pitchfork import pitchfork
    rod = GalerkinRod(p)
    rows = [("modal Galerkin (n_modes = %d)" % rod.n_modes, rod.pitchfork()),
            ("closed form, corrected", pitchfork(p)),
            ("closed form, as printed", pitchfork(p, printed=True))]
    for name, pf in rows:
        print(f"{name:32s} beta''(0) = {pf.beta2:+.10f}  Psi = {np.array2string(pf.Psi, precision=6)}"
              f"  Upsilon = {np.array2string(pf.Upsilon, precision=6)}", file=out)
    print("beta''(0) < 0: the bifurcation is subcritical (truncated surface energy, eq. (wtot))",
          file=out)
    ex = GalerkinRod(p, surface="exact").pitchfork()
    print(f"untruncated surface energy: beta''(0) = {ex.beta2:+.6f} "
          f"({'subcritical' if ex.beta2 < 0 else 'SUPERcritical'})", file=out)

    _section("Folded branch (pseudo-arclength continuation, n_modes = 24)", out)
    rod, br = _trace(p, 24, "truncated", 1.0, 200, ("ellipticity",))
    print(f"{len(br)} points from sigma_c to the ellipticity event; unstable everywhere: "
          f"{bool(np.all(br.n_negative[1:] >= 1))} (negative Hessian eigenvalues: "
          f"{sorted(set(br.n_negative[1:].tolist()))})", file=out)
    _print_events(br, out)
    from .first_integrals import locate_crease
    cr = br.events_of("crease")[0]
    fi = locate_crease(p, 0.9 * cr.eta, 1.1 * cr.eta)
    print(f"crease from the first integrals (M), (C) (continuum): eta = {fi.eta:.12f} "
          f"+- {fi.error:.0e}, sigma = {fi.sigma:.12f}", file=out)
    print("the discrete ellipticity event converges only algebraically in n_modes; its "
          "continuum location comes from the first-integral route (docs/branch.md)", file=out)
    if getattr(args, "figures", None):
        for path in _save_figures(rod, br, args.figures, "paper"):
            print(f"wrote {path}", file=out)
    return 0


class _ProgressBar:
    """A one-line text progress bar on stderr, driven by the continuation callback."""

    def __init__(self, eta_max, stream=None, width=30):
        self.eta_max, self.width = eta_max, width
        self.stream = sys.stderr if stream is None else stream

    def __call__(self, step, eta, sigma):
        frac = min(1.0, abs(eta) / self.eta_max) if self.eta_max > 0 else 0.0
        n = int(round(frac * self.width))
        self.stream.write(f"\r[{'#' * n}{'.' * (self.width - n)}] step {step:4d}  "
                          f"eta = {eta:+.6f}  sigma = {sigma:.8f}")
        self.stream.flush()

    def close(self):
        self.stream.write("\n")
        self.stream.flush()


def _trace(params, n_modes, surface, eta_max, max_steps, stop, progress_stream=None, ds_max=0.01):
    from .galerkin import GalerkinRod
    rod = GalerkinRod(params, n_modes, surface=surface)
    bar = _ProgressBar(eta_max, progress_stream) if progress_stream is not None else None
    try:
        br = rod.branch(eta_max=eta_max, max_steps=max_steps, stop_at=stop, progress=bar,
                        ds_max=ds_max)
    finally:
        if bar is not None:
            bar.close()
    return rod, br


def _print_events(br, out):
    for ev in br.events:
        where = f"eta = {ev.eta:.10f}, sigma = {ev.sigma:.10f}"
        flag = "" if ev.converged else "  [not converged]"
        print(f"  {ev.kind:12s} {where}  (bracket {ev.bracket[1] - ev.bracket[0]:.1e}){flag}", file=out)
        if ev.kind == "stop":
            print(f"  {'':12s} {ev.message}", file=out)


def _save_figures(rod, br, outdir, stem):
    """Bifurcation diagram, fields and shapes of a branch; returns the written paths."""
    import os
    from .plotting import plot_branch, plot_fields, plot_shapes
    from .shapes import deformed_shape
    os.makedirs(outdir, exist_ok=True)
    paths = []
    fig, _ = plot_branch(br, mirror=True)
    paths.append(os.path.join(outdir, f"{stem}_branch.png"))
    fig.savefig(paths[-1], dpi=120)
    picks = np.unique(np.linspace(1, len(br) - 1, min(4, len(br) - 1)).round().astype(int))
    x = np.linspace(0.0, 1.0, 801)
    shapes, labels = [], []
    for i in picks:
        f = rod.fields(br.solutions[i], x)
        shapes.append(deformed_shape(f.mu, f.theta, rod.params.eps, x=x))
        labels.append(f"sigma = {br.sigma[i]:.4f}, eta = {br.eta[i]:.3f}")
    fig, _ = plot_fields(shapes, labels)
    paths.append(os.path.join(outdir, f"{stem}_fields.png"))
    fig.savefig(paths[-1], dpi=120)
    fig, _ = plot_shapes(shapes, labels, spacing=0.5)
    paths.append(os.path.join(outdir, f"{stem}_shapes.png"))
    fig.savefig(paths[-1], dpi=120)
    return paths


def _cmd_branch(args, out):
    params, _ = _params_from_args(args)
    stop = () if args.no_stop else ("ellipticity",)
    rod, br = _trace(params, args.n_modes, args.surface, args.eta_max, args.max_steps, stop,
                     None if args.quiet else sys.stderr, args.ds_max)
    print(f"branch of {rod!r}: {len(br)} points, status {br.status}", file=out)
    _print_events(br, out)
    if args.output:
        br.save(args.output)
        print(f"saved the branch to {args.output}", file=out)
    if args.figures:
        for path in _save_figures(rod, br, args.figures, "branch"):
            print(f"wrote {path}", file=out)
    return 0 if br.status == "completed" else 1


def _validation_scripts(folder):
    import pathlib
    folder = pathlib.Path(folder)
    if not (folder / "_claims.py").exists():
        raise ValueError(f"--dir = {str(folder)!r} holds no validation scripts (validation/_claims.py); "
                         "run from a source checkout or pass --dir")
    return sorted(p for p in folder.glob("*.py") if not p.name.startswith(("_", "derive_")))


def collect_claims(folder):
    """The claim rows of every ``validation/results/*.json``, in script order."""
    import json
    import pathlib
    rows = []
    for script in _validation_scripts(folder):
        path = pathlib.Path(folder) / "results" / f"{script.stem}.json"
        if path.exists():
            for row in json.loads(path.read_text()).get("claims", []):
                rows.append(dict(row, script=script.name))
    return rows


def claims_markdown(rows):
    """The validation table as Markdown."""
    esc = lambda t: str(t).replace("|", "\\|")
    lines = ["| claim | paper | ours | difference | verdict | source |", "|---|---|---|---|---|---|"]
    for r in rows:
        lines.append("| " + " | ".join(esc(r[k]) for k in
                                      ("claim", "paper", "ours", "difference", "verdict", "source")) + " |")
    return "\n".join(lines)


def _cmd_validate(args, out):
    import pathlib
    import subprocess
    folder = pathlib.Path(args.dir)
    scripts = _validation_scripts(folder)
    if args.only:
        wanted = set(args.only)
        unknown = wanted - {p.stem for p in scripts}
        if unknown:
            raise ValueError(f"--only names unknown scripts {sorted(unknown)}; "
                             f"available: {[p.stem for p in scripts]}")
        scripts = [p for p in scripts if p.stem in wanted]
    failed = []
    if not args.no_run:
        for script in scripts:
            print(f"running {script.name} ...", file=sys.stderr)
            done = subprocess.run([sys.executable, str(script)], cwd=str(folder.parent),
                                  capture_output=True, text=True)
            if done.returncode != 0:
                failed.append(script.name)
                print(f"  {script.name} FAILED (exit {done.returncode}):\n{done.stderr[-2000:]}",
                      file=sys.stderr)
    rows = collect_claims(folder)
    table = claims_markdown(rows)
    print(table, file=out)
    readme = folder / "README.md"
    head = readme.read_text().split("<!-- table -->")[0] if readme.exists() else "# Validation\n\n"
    readme.write_text(head.rstrip() + "\n\n<!-- table -->\n" + table + "\n")
    print(f"\n{len(rows)} claims from {len(scripts)} scripts; table written to {readme}", file=out)
    if failed:
        print(f"galerkin-rod: error: validation scripts failed: {', '.join(failed)}", file=sys.stderr)
        return 1
    return 0


def _add_param_args(sp):
    g = sp.add_argument_group("dimensionless parameters (eq. (const))")
    g.add_argument("--eps", type=float, default=CANONICAL.eps, help="h / ell (default 0.1)")
    g.add_argument("--alpha", type=float, default=CANONICAL.alpha, help="alpha1/(alpha1+alpha2) (default 0.2)")
    g.add_argument("--gamma", type=float, default=CANONICAL.gamma, help="surface/bulk ratio (default 5)")
    d = sp.add_argument_group("dimensional parameters (all six, instead of the above)")
    for name in ("h", "ell", "alpha1", "alpha2", "sigma-a", "sigma-b"):
        d.add_argument(f"--{name}", type=float, default=None)


def build_parser():
    parser = _Parser(prog="galerkin-rod", description=__doc__.split("\n\n")[0])
    sub = parser.add_subparsers(dest="command", parser_class=_Parser)
    sub.required = True
    sp = sub.add_parser("sigma-c", help="critical imbalance sigma_c for given parameters")
    _add_param_args(sp)
    sp.set_defaults(func=_cmd_sigma_c)
    sp = sub.add_parser("table1", help="recompute the paper's Table 1")
    sp.set_defaults(func=_cmd_table1)
    sp = sub.add_parser("branch", help="trace the folded branch, save it and draw it")
    _add_param_args(sp)
    sp.add_argument("--n-modes", type=int, default=24, help="Fourier modes per field (default 24)")
    sp.add_argument("--surface", choices=("truncated", "exact"), default="truncated")
    sp.add_argument("--eta-max", type=float, default=1.0, help="stop at |eta| = eta_max")
    sp.add_argument("--max-steps", type=int, default=200)
    sp.add_argument("--ds-max", type=float, default=0.01,
                    help="largest continuation step in eta (default 0.01: smooth diagrams)")
    sp.add_argument("--no-stop", action="store_true",
                    help="continue the discrete problem past the ellipticity event")
    sp.add_argument("--output", "-o", help="save the branch (.npz with JSON metadata)")
    sp.add_argument("--figures", help="directory for the PNG figures")
    sp.add_argument("--quiet", "-q", action="store_true", help="no progress bar")
    sp.set_defaults(func=_cmd_branch)
    sp = sub.add_parser("validate", help="run validation/ and tabulate claim, paper, ours, verdict")
    sp.add_argument("--dir", default="validation", help="the validation folder (default ./validation)")
    sp.add_argument("--only", nargs="+", help="run only these scripts (names without .py)")
    sp.add_argument("--no-run", action="store_true", help="only tabulate the existing results")
    sp.set_defaults(func=_cmd_validate)
    sp = sub.add_parser("paper", help="run everything on the canonical case and print a summary")
    sp.add_argument("--figures", default="galerkin_rod_paper",
                    help="directory for the PNG figures (default ./galerkin_rod_paper)")
    sp.set_defaults(func=_cmd_paper)
    return parser


def main(argv=None, out=None):
    """Entry point of the ``galerkin-rod`` console script; returns the exit status."""
    out = sys.stdout if out is None else out
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args, out)
    except ValueError as exc:
        print(f"galerkin-rod: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
