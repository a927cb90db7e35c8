"""Command line interface: ``galerkin-rod`` (also ``python -m galerkin_rod``).

Subcommands: ``sigma-c``, ``table1``, ``branch``, ``paper``, ``validate``; the
parser's description and epilog (:data:`DESCRIPTION`, :data:`EPILOG`) list
them with the exit statuses (:data:`EXIT_OK`, :data:`EXIT_STOPPED`,
:data:`EXIT_USAGE`, :data:`EXIT_IO`).
"""
from __future__ import annotations

import argparse
import os
import sys
import warnings

import numpy as np

from . import analytic
from ._version import __version__
from ._progress import progress_bar
from .params import CANONICAL, Params, sigma_const_eq

__all__ = ["main", "build_parser", "table1", "collect_claims", "claims_markdown", "TABLE1_ALPHA",
           "TABLE1_GAMMA", "TABLE1_PRINTED", "EXIT_OK", "EXIT_STOPPED", "EXIT_USAGE", "EXIT_IO"]

#: Exit statuses of ``galerkin-rod`` (listed in the help epilog, :data:`EPILOG`).
EXIT_OK = 0
#: The computation ran but did not finish as asked (a branch cut short, a failed part).
EXIT_STOPPED = 1
#: Bad command line: argparse's usage line and one error line.
EXIT_USAGE = 2
#: An output path that cannot be written (checked before any computation).
EXIT_IO = 3

DESCRIPTION = """\
Verified numbers for the epithelial rod model of Favata, Paroni, Recrosi and
Tomassetti: the critical imbalance sigma_c, Table 1, the folded branch with
its events, and the paper's claims.

sigma is everywhere the imbalance of the energy eq. (wtot),
(sigma_a - sigma_b)/(sigma_a + sigma_b), in [-1, 1] for non-negative tensions
(eq. (const) prints half of it; docs/errata.md, row 28)."""

EPILOG = """\
exit status:
  0  success
  1  the computation ran but did not finish as asked: a branch cut short
     (status max_steps, step_too_small or corrector_failed), a failed part of
     'paper', a failed validation script
  2  bad command line (usage line and one error line): unknown option, a value
     out of range, conflicting flags, an output name with an unknown extension
  3  an output path that cannot be written (checked before computing)

Progress bars (tqdm, optional extra 'progress') go to stderr, only when it is
a terminal; -q turns them off."""

#: Extensions ``branch --output`` writes (``Branch.save``: an .npz archive).
OUTPUT_EXTENSIONS = (".npz",)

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




class _OutputError(Exception):
    """An output path that cannot be written; reported in one line with EXIT_IO."""


def _check_output_file(path, allowed=OUTPUT_EXTENSIONS, flag="--output"):
    """Refuse before computing: an unknown extension (usage error), an unwritable place (I/O)."""
    ext = os.path.splitext(path)[1].lower()
    if ext not in allowed:
        raise _UsageError(f"{flag} = {path!r}: a branch is saved as {' or '.join(allowed)} "
                          f"(allowed extensions: {list(allowed)})")
    if os.path.isdir(path):
        raise _OutputError(f"{flag} = {path!r} is a directory, not a file name")
    _check_writable_dir(os.path.dirname(os.path.abspath(path)), flag, path)


def _check_output_dir(path, flag="--figures"):
    """Create the figure directory now and check that files can be written in it."""
    try:
        os.makedirs(path, exist_ok=True)
    except OSError as exc:
        raise _OutputError(f"{flag} = {path!r} cannot be created: {exc.strerror or exc}") from None
    _check_writable_dir(path, flag, path)


def _check_writable_dir(folder, flag, path):
    import tempfile
    if not os.path.isdir(folder):
        raise _OutputError(f"{flag} = {path!r}: the directory {folder!r} does not exist")
    try:
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError as exc:
        raise _OutputError(f"{flag} = {path!r}: cannot write in {folder!r} "
                           f"({exc.strerror or exc})") from None


class _UsageError(Exception):
    """A command-line problem found after parsing; reported by the subparser's ``error``."""


def _params_from_args(args):
    """``(Params, sigma or None)`` from the flags; _UsageError on a conflict or a bad value."""
    dim = {"--h": args.h, "--ell": args.ell, "--alpha1": args.alpha1, "--alpha2": args.alpha2,
           "--sigma-a": args.sigma_a, "--sigma-b": args.sigma_b}
    given = {"--eps": args.eps, "--alpha": args.alpha, "--gamma": args.gamma}
    try:
        if any(v is not None for v in dim.values()):
            missing = [k for k, v in dim.items() if v is None]
            if missing:
                raise _UsageError("dimensional input needs all of --h --ell --alpha1 --alpha2 "
                                  f"--sigma-a --sigma-b (missing {' '.join(missing)})")
            clash = [k for k, v in given.items() if v is not None]
            if clash:
                raise _UsageError(f"{' '.join(clash)} cannot be combined with the dimensional "
                                  "flags --h ... --sigma-b, which determine eps, alpha and gamma")
            return Params.from_dimensional(*dim.values())
        eps, alpha, gamma = (CANONICAL.eps if args.eps is None else args.eps,
                             CANONICAL.alpha if args.alpha is None else args.alpha,
                             CANONICAL.gamma if args.gamma is None else args.gamma)
        return Params(eps, alpha, gamma), None
    except ValueError as exc:
        raise _UsageError(str(exc)) from None


def _no_bifurcation_line(sigma_c, out):
    msg = analytic.no_bifurcation_message(sigma_c)
    if msg is not None:
        print(f"note: {msg}", file=out)


def _cmd_sigma_c(args, out):
    params, sigma = _params_from_args(args)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", analytic.NoBifurcationWarning)   # said below, in words
        cm = analytic.critical_mode(params)
    print(f"eps = {params.eps:.10g}, alpha = {params.alpha:.10g}, gamma = {params.gamma:.10g}", file=out)
    print(f"mu0     = {cm.mu0:.15g}", file=out)
    print(f"sigma_c = {cm.sigma_c:.15g}", file=out)
    print(f"kappa   = {cm.kappa:.15g}", file=out)
    if sigma is not None:
        side = "above" if abs(sigma) > cm.sigma_c else "below"
        print(f"sigma   = {sigma:.15g} (from the tensions, (sigma_a - sigma_b)/(sigma_a + sigma_b), "
              f"the units of eq. (wtot) and sigma_c): |sigma| is {side} sigma_c; eq. (const) "
              f"prints half of it, {float(sigma_const_eq(sigma)):.15g} (docs/errata.md, row 28)",
              file=out)
    _no_bifurcation_line(cm.sigma_c, out)
    return EXIT_OK


def _cmd_table1(args, out):
    values = table1()
    print("Table 1: sigma_c for eps = 0.1 (recomputed from eqs. (mu0), (CC), (sigmac))", file=out)
    print(_format_table(values, TABLE1_PRINTED), file=out)
    return EXIT_OK


def _section(title, out):
    print(f"\n== {title} ==", file=out)


def _paper_straight(p, state, out):
    m = float(analytic.mu0(*p.as_tuple()))
    ma = float(analytic.mu0_approx(*p.as_tuple()))
    print(f"mu0 = {m:.15g}; cube-root approximation {ma:.6g} (relative error {abs(ma - m) / m:.2e})",
          file=out)


def _paper_stiffnesses(p, state, out):
    cm = analytic.critical_mode(p)
    print(f"C11 = {cm.C11:.10g}, C13 = {cm.C13:.10g}, C22 = {cm.C22:.10g}, C33 = {cm.C33:.10g}",
          file=out)
    print(f"sigma_c = {cm.sigma_c:.15g}, kappa = {cm.kappa:.15g}", file=out)
    print("critical values of the straight state (eqs. (omega), (secsol)):", file=out)
    for v in analytic.critical_values(p, 4):
        print(f"  sigma = {v.sigma:.12g}  omega = {v.omega:.10g}  ({v.family}, k = {v.k})", file=out)


def _paper_table1(p, state, out):
    print(_format_table(table1(), TABLE1_PRINTED), file=out)


def _paper_kras(p, state, out):
    k = analytic.kras_softening(healthy=p)
    print(f"sigma_h = {k.sigma_h:.4f}, sigma_t = {k.sigma_t:.4f} (units of sigma_c); as eq. (const) "
          f"prints them: {k.sigma_h_const_eq:.4f} and {k.sigma_t_const_eq:.4f} (paper: 0.25 and 0)",
          file=out)
    print(f"softening ratio chi^3 (sa+sb)^h/(sa+sb)^t = {k.ratio_paper_formula:.4f} "
          f"(paper prints {k.ratio_printed})", file=out)
    print(f"same ratio with the exact quartic for mu0 at the canonical healthy tissue: "
          f"{k.ratio_exact:.4f} (gamma^t/gamma^h = {k.gamma_ratio_exact:.4f}, chi^3 = {k.chi**3:.4f})",
          file=out)


def _paper_pitchfork(p, state, out):
    from .rods import GalerkinRod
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


def _paper_branch(p, state, out):
    rod, br = _trace(p, 24, "truncated", 1.0, 200, ("ellipticity",), progress=False)
    state["rod"], state["br"] = rod, br
    print(f"{len(br)} points from sigma_c to the continuum end of the branch; unstable everywhere: "
          f"{bool(np.all(br.n_negative[1:] >= 1))} (negative Hessian eigenvalues: "
          f"{sorted(set(br.n_negative[1:].tolist()))})", file=out)
    _print_events(br, out)
    if br.status != "completed":
        raise RuntimeError(f"the branch was cut short: status {br.status} ({br.stop_reason})")
    from .first_integrals import locate_crease
    creases = br.events_of("crease")
    if not creases:
        raise RuntimeError("the branch holds no crease event")
    cr = creases[0]
    fi = locate_crease(p, 0.9 * cr.eta, 1.1 * cr.eta)
    print(f"crease from the first integrals (M), (C) (continuum): eta = {fi.eta:.12f} "
          f"+- {fi.error:.0e}, sigma = {fi.sigma:.12f}", file=out)
    end = [e for e in br.events_of("ellipticity") if not e.discrete]
    if end:
        e = end[0]
        print(f"continuum end (loss of strong ellipticity, first-integral route and saddle-passage "
              f"extrapolation, docs/continuum.md): eta = {e.eta:.9f} +- {e.eta_error:.1e}, "
              f"sigma = {e.sigma:.9f} +- {e.sigma_error:.1e}; the 24-mode event beyond it is "
              "the discrete problem's", file=out)


def _paper_figures(folder):
    def part(p, state, out):
        if "br" not in state:
            raise RuntimeError("no branch to draw (the branch part failed)")
        for path in _save_figures(state["rod"], state["br"], folder, "paper"):
            print(f"wrote {path}", file=out)
    return part


def _cmd_paper(args, out):
    p = CANONICAL
    if args.figures:
        _check_output_dir(args.figures)
    print("galerkin_rod: the paper's canonical case (section 4.1)", file=out)
    print(f"eps = {p.eps}, alpha = {p.alpha}, gamma = {p.gamma}", file=out)
    parts = [("Straight state (eqs. (mu0), (approx_mu0))", _paper_straight),
             ("Stiffnesses and critical imbalance (eqs. (CC), (sigmac), (K))", _paper_stiffnesses),
             ("Table 1", _paper_table1),
             ("Kras softening (section 5)", _paper_kras),
             ("Pitchfork coefficients (section 4, appendix B; docs/errata.md)", _paper_pitchfork),
             ("Folded branch (pseudo-arclength continuation, n_modes = 24)", _paper_branch)]
    if args.figures:
        parts.append(("Figures", _paper_figures(args.figures)))
    state, failed = {}, []
    bar = progress_bar(len(parts), "paper", enable=False if args.quiet else None, unit="part")
    try:
        for title, run in parts:
            bar.set_description_str(title.split(" (")[0], refresh=False)
            _section(title, out)
            try:
                run(p, state, out)
            except Exception as exc:    # a failed part is reported; the others still run
                failed.append(title.split(" (")[0])
                print(f"FAILED: {type(exc).__name__}: {exc}", file=out)
            bar.update(1)
    finally:
        bar.close()
    if failed:
        print(f"galerkin-rod: error: parts failed: {'; '.join(failed)}", file=sys.stderr)
        return EXIT_STOPPED
    return EXIT_OK


def _trace(params, n_modes, surface, eta_max, max_steps, stop, progress=False, ds_max=0.01):
    """GalerkinRod(params, n_modes).branch(...) with an optional step counter on stderr."""
    from .rods import GalerkinRod
    rod = GalerkinRod(params, n_modes, surface=surface)
    # indeterminate: a branch ends at an event, eta_max or max_steps, unknown in advance
    bar = progress_bar(None, "branch", enable=None if progress else False, unit="step")

    def report(step, eta, sigma):
        bar.update(max(0, step - bar.n))
        bar.set_postfix_str(f"eta = {eta:+.6f}, sigma = {sigma:.8f}", refresh=False)

    try:
        br = rod.branch(eta_max=eta_max, max_steps=max_steps, stop_at=stop, progress=report,
                        ds_max=ds_max)
    finally:
        bar.close()
    return rod, br


def _print_events(br, out):
    for ev in br.events:
        where = f"eta = {ev.eta:.10f}, sigma = {ev.sigma:.10f}"
        flag = "" if ev.converged else "  [not converged]"
        if ev.discrete:
            size = f"(bracket {ev.bracket[1] - ev.bracket[0]:.1e}"
            size += ", the discrete problem's)" if ev.kind == "ellipticity" else ")"
        else:
            size = f"(continuum: +- {ev.eta_error:.1e} in eta, +- {ev.sigma_error:.1e} in sigma)"
        print(f"  {ev.kind:12s} {where}  {size}{flag}", file=out)
        if ev.kind == "stop":
            print(f"  {'':12s} {ev.message}", file=out)


def _save_figures(rod, br, outdir, stem):
    """Bifurcation diagram, fields and shapes of a branch; returns the written paths."""
    import os
    from .plotting import plot_branch, plot_fields, plot_shapes
    from .shapes import deformed_shape
    os.makedirs(outdir, exist_ok=True)
    paths = []
    import matplotlib.pyplot as plt
    fig, _ = plot_branch(br, mirror=True)
    paths.append(os.path.join(outdir, f"{stem}_branch.png"))
    fig.savefig(paths[-1], dpi=120)
    plt.close(fig)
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
    plt.close(fig)
    fig, _ = plot_shapes(shapes, labels)
    paths.append(os.path.join(outdir, f"{stem}_shapes.png"))
    fig.savefig(paths[-1], dpi=120)
    plt.close(fig)
    return paths




def _cmd_branch(args, out):
    params, _ = _params_from_args(args)
    if args.output:
        _check_output_file(args.output)
    if args.figures:
        _check_output_dir(args.figures)
    stop = () if args.no_stop else ("ellipticity",)
    rod, br = _trace(params, args.n_modes, args.surface, args.eta_max, args.max_steps, stop,
                     not args.quiet, args.ds_max)
    print(f"branch of {rod!r}: {len(br)} points, status {br.status}", file=out)
    _print_events(br, out)
    if args.output:
        br.save(args.output)
        print(f"saved the branch to {args.output}", file=out)
    if args.figures:
        for path in _save_figures(rod, br, args.figures, "branch"):
            print(f"wrote {path}", file=out)
    if br.status != "completed":
        print(f"galerkin-rod: error: the branch was cut short: status {br.status} "
              f"({br.stop_reason})", file=sys.stderr)
        return EXIT_STOPPED
    return EXIT_OK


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
            raise _UsageError(f"--only names unknown scripts {sorted(unknown)}; "
                              f"available: {[p.stem for p in scripts]}")
        scripts = [p for p in scripts if p.stem in wanted]
    readme = folder / "README.md"
    if args.write_readme:
        _check_writable_dir(str(folder), "--write-readme", str(readme))
    failed = []
    if not args.no_run:
        bar = progress_bar(len(scripts), "validate", enable=False if args.quiet else None,
                           unit="script")
        try:
            for script in scripts:
                bar.set_description_str(script.stem, refresh=False)
                if args.quiet or not getattr(sys.stderr, "isatty", lambda: False)():
                    print(f"running {script.name} ...", file=sys.stderr)
                done = subprocess.run([sys.executable, str(script)], cwd=str(folder.parent),
                                      capture_output=True, text=True)
                if done.returncode != 0:
                    failed.append(script.name)
                    print(f"  {script.name} FAILED (exit {done.returncode}):\n{done.stderr[-2000:]}",
                          file=sys.stderr)
                bar.update(1)
        finally:
            bar.close()
    rows = collect_claims(folder)
    table = claims_markdown(rows)
    print(table, file=out)
    if args.write_readme:
        head = readme.read_text().split("<!-- table -->")[0] if readme.exists() else "# Validation\n\n"
        readme.write_text(head.rstrip() + "\n\n<!-- table -->\n" + table + "\n")
        where = f"table written to {readme}"
    else:
        where = f"{readme} left unchanged (--write-readme updates it)"
    print(f"\n{len(rows)} claims from {len(scripts)} scripts; {where}", file=out)
    if failed:
        print(f"galerkin-rod: error: validation scripts failed: {', '.join(failed)}", file=sys.stderr)
        return EXIT_STOPPED
    return EXIT_OK


def _add_param_args(sp):
    g = sp.add_argument_group("dimensionless parameters (eq. (const))")
    g.add_argument("--eps", type=float, default=None,
                   help=f"h / ell, in (0, 1] (default {CANONICAL.eps:g})")
    g.add_argument("--alpha", type=float, default=None,
                   help=f"alpha1 / (alpha1 + alpha2), in [0, 1] (default {CANONICAL.alpha:g})")
    g.add_argument("--gamma", type=float, default=None,
                   help=f"(sigma_a + sigma_b) / (ell (alpha1 + alpha2)), >= 0 (default "
                        f"{CANONICAL.gamma:g})")
    d = sp.add_argument_group(
        "dimensional parameters (all six, instead of --eps --alpha --gamma)",
        "Any consistent units: a length unit L for h and ell, moduli alpha in energy/L^2 "
        "(e.g. N/m = J/m^2), tensions sigma in energy/L (N, i.e. alpha units times L).")
    for name, unit, what in (("h", "L", "thickness of the strip"),
                             ("ell", "L", "length of the strip"),
                             ("alpha1", "energy/L^2", "bulk modulus alpha1"),
                             ("alpha2", "energy/L^2", "bulk modulus alpha2"),
                             ("sigma-a", "energy/L", "apical surface tension"),
                             ("sigma-b", "energy/L", "basal surface tension")):
        d.add_argument(f"--{name}", type=float, default=None, metavar=name.upper().replace("-", "_"),
                       help=f"{what} [{unit}]")


def _add_quiet(sp):
    sp.add_argument("--quiet", "-q", action="store_true",
                    help="no progress bar (there is none either when stderr is not a terminal)")


def build_parser():
    """The argparse parser of ``galerkin-rod``."""
    fmt = argparse.RawDescriptionHelpFormatter
    parser = argparse.ArgumentParser(prog="galerkin-rod", description=DESCRIPTION, epilog=EPILOG,
                                     formatter_class=fmt)
    parser.add_argument("--version", action="version", version=f"galerkin-rod {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True

    def add(name, help, **kw):
        sp = sub.add_parser(name, help=help, description=help[0].upper() + help[1:] + ".",
                            epilog=EPILOG, formatter_class=fmt, **kw)
        sp.set_defaults(parser=sp)
        return sp

    sp = add("sigma-c", "critical imbalance sigma_c for given parameters")
    _add_param_args(sp)
    sp.set_defaults(func=_cmd_sigma_c)
    sp = add("table1", "recompute the paper's Table 1")
    sp.set_defaults(func=_cmd_table1)
    sp = add("branch", "trace the folded branch, save it and draw it")
    _add_param_args(sp)
    sp.add_argument("--n-modes", type=int, default=24, help="Fourier modes per field (default 24)")
    sp.add_argument("--surface", choices=("truncated", "exact"), default="truncated",
                    help="surface energy: eq. (wtot) as truncated (default) or exact")
    sp.add_argument("--eta-max", type=float, default=1.0, help="stop at |eta| = eta_max (default 1)")
    sp.add_argument("--max-steps", type=int, default=200,
                    help="at most this many continuation steps (default 200); a branch cut "
                         "short by it exits with status 1")
    sp.add_argument("--ds-max", type=float, default=0.01,
                    help="largest continuation step in eta (default 0.01: smooth diagrams)")
    sp.add_argument("--no-stop", action="store_true",
                    help="continue the discrete problem past the ellipticity event")
    sp.add_argument("--output", "-o", metavar="FILE.npz",
                    help="save the branch (.npz with JSON metadata; checked before computing)")
    sp.add_argument("--figures", metavar="DIR", help="directory for the PNG figures")
    _add_quiet(sp)
    sp.set_defaults(func=_cmd_branch)
    sp = add("validate", "run validation/ and tabulate claim, paper, ours, verdict")
    sp.add_argument("--dir", default="validation", help="the validation folder (default ./validation)")
    sp.add_argument("--only", nargs="+", metavar="NAME",
                    help="run only these scripts (names without .py)")
    sp.add_argument("--no-run", action="store_true", help="only tabulate the existing results")
    sp.add_argument("--write-readme", action="store_true",
                    help="also write the table into DIR/README.md (not done otherwise)")
    _add_quiet(sp)
    sp.set_defaults(func=_cmd_validate)
    sp = add("paper", "run everything on the canonical case and print a summary")
    sp.add_argument("--figures", default="galerkin_rod_paper", metavar="DIR",
                    help="directory for the PNG figures (default ./galerkin_rod_paper; '' for none)")
    _add_quiet(sp)
    sp.set_defaults(func=_cmd_paper)
    return parser


def main(argv=None, out=None):
    """Entry point of the ``galerkin-rod`` console script; returns the exit status.

    Errors are one line on stderr (``galerkin-rod: error: ...``; a command-line
    error also prints the usage line); warnings of the library (e.g.
    sigma_c >= 1) are printed as ``galerkin-rod: warning: ...``.
    """
    out = sys.stdout if out is None else out
    parser = build_parser()
    args = parser.parse_args(argv)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", analytic.NoBifurcationWarning)
        try:
            rc = args.func(args, out)
        except _UsageError as exc:
            args.parser.error(str(exc))         # usage line, error line, exit status 2
        except _OutputError as exc:
            print(f"galerkin-rod: error: {exc}", file=sys.stderr)
            rc = EXIT_IO
        except OSError as exc:
            print(f"galerkin-rod: error: {exc}", file=sys.stderr)
            rc = EXIT_IO
        except ValueError as exc:
            print(f"galerkin-rod: error: {exc}", file=sys.stderr)
            rc = EXIT_USAGE
    seen = set()
    for w in caught:
        text = str(w.message)
        if text not in seen:
            seen.add(text)
            print(f"galerkin-rod: warning: {text}", file=sys.stderr)
    return rc


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
