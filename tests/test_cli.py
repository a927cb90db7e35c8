"""The galerkin-rod command: outputs, documented exit statuses and errors without tracebacks."""
import io
import os
import subprocess
import sys

import numpy as np
import pytest

from galerkin_rod.cli import TABLE1_PRINTED, main, table1


def run(argv):
    out = io.StringIO()
    return main(argv, out=out), out.getvalue()


def test_table1_reproduces_all_48_printed_cells():
    """Table 1 of the paper, eps = 0.1, to the printed 4 decimals."""
    values = table1()
    assert values.shape == (6, 8)
    assert np.array_equal(np.round(values, 4), TABLE1_PRINTED)


def test_table1_command():
    rc, text = run(["table1"])
    assert rc == 0 and "48/48" in text


def test_sigma_c_dimensionless():
    rc, text = run(["sigma-c", "--eps", "0.1", "--alpha", "0.2", "--gamma", "5"])
    assert rc == 0 and "sigma_c = 0.2706988912" in text


def test_sigma_c_dimensional():
    rc, text = run(["sigma-c", "--h", "10", "--ell", "100", "--alpha1", "1", "--alpha2", "4",
                    "--sigma-a", "30", "--sigma-b", "10"])
    # (30 - 10)/(30 + 10) = 0.5 in the units of sigma_c; eq. (const) prints half, 0.25
    assert rc == 0 and "gamma = 0.08" in text and "sigma   = 0.5 " in text
    assert "prints half of it, 0.25" in text
    assert "sigma_c = 1.91" in text and "no bifurcation for non-negative tensions" in text


def test_paper_command(tmp_path):
    rc, text = run(["paper", "--figures", str(tmp_path)])
    assert rc == 0
    for needle in ("mu0 = 3.5603078", "sigma_c = 0.27069889", "48/48", "Kras",
                   "beta''(0) = -3.41762850", "as printed", "crease", "ellipticity",
                   "unstable everywhere: True"):
        assert needle in text
    assert len(list(tmp_path.glob("paper_*.png"))) == 3


@pytest.mark.parametrize("argv, needle", [
    (["sigma-c", "--eps", "-1"], "eps = -1.0 is outside the allowed range (0, 1]"),
    (["sigma-c", "--eps", "0.2", "--h", "10", "--ell", "100", "--alpha1", "1", "--alpha2", "4",
      "--sigma-a", "30", "--sigma-b", "10"], "--eps cannot be combined with the dimensional"),
    (["branch", "--output", "b.json"], "allowed extensions: ['.npz']"),
    (["sigma-c", "--alpha", "2"], "alpha = 2.0 is outside"),
    (["sigma-c", "--eps", "abc"], "invalid float value"),
    (["sigma-c", "--h", "1"], "dimensional input needs all of"),
    (["sigma-c", "--h", "1", "--ell", "1", "--alpha1", "1", "--alpha2", "1", "--sigma-a", "0",
      "--sigma-b", "0"], "sigma_a + sigma_b"),
    (["nonsense"], "invalid choice"),
    ([], "required"),
])
def test_bad_arguments_usage_and_exit_2(argv, needle, capsys):
    """argparse's convention: the usage line, then one error line, exit status 2."""
    try:
        rc = main(argv, out=io.StringIO())
    except SystemExit as exc:
        rc = exc.code
    err = capsys.readouterr().err
    assert rc == 2
    assert err.startswith("usage: galerkin-rod")
    last = err.rstrip("\n").splitlines()[-1]
    assert last.startswith("galerkin-rod") and ": error: " in last and needle in last
    assert "Traceback" not in err


def test_branch_command_saves_and_draws(tmp_path):
    out = tmp_path / "b.npz"
    figs = tmp_path / "figs"
    rc, text = run(["branch", "--n-modes", "12", "--quiet", "--output", str(out), "--figures", str(figs)])
    assert rc == 0, text
    assert "crease" in text and "ellipticity" in text and out.exists()
    from galerkin_rod import Branch
    b = Branch.load(out)
    assert b.status == "completed" and b.events[-1].kind == "stop"
    assert sorted(p.name for p in figs.iterdir()) == ["branch_branch.png", "branch_fields.png",
                                                      "branch_shapes.png"]


def test_branch_progress_bar_on_a_terminal(capsys, monkeypatch):
    """tqdm counts steps (a branch's length is unknown: no fraction that stops at 12 %)."""
    pytest.importorskip("tqdm")
    import sys
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True, raising=False)
    rc = main(["branch", "--n-modes", "12", "--eta-max", "0.03"], out=io.StringIO())
    err = capsys.readouterr().err
    assert rc == 0 and "branch" in err and "step" in err and "eta =" in err and "\r" in err
    assert "%" not in err                                     # indeterminate, not scaled
    rc = main(["branch", "--n-modes", "12", "--eta-max", "0.03", "-q"], out=io.StringIO())
    assert rc == 0 and capsys.readouterr().err == ""          # -q: nothing


def test_branch_bad_arguments(capsys):
    rc = main(["branch", "--n-modes", "0", "--quiet"], out=io.StringIO())
    err = capsys.readouterr().err
    assert rc == 2 and err.startswith("galerkin-rod: error: n_modes")


# --------------------------------------------------------------- exit statuses
def run_err(argv, capsys):
    try:
        rc = main(argv, out=io.StringIO())
    except SystemExit as exc:
        rc = exc.code
    return rc, capsys.readouterr().err


def test_branch_cut_short_exits_1(capsys):
    out = io.StringIO()
    rc = main(["branch", "--n-modes", "8", "--max-steps", "3", "-q"], out=out)
    err = capsys.readouterr().err
    assert rc == 1 and "status max_steps" in out.getvalue()
    assert err.count("\n") == 1 and "cut short: status max_steps" in err


def test_epilog_documents_the_exit_statuses_and_no_rest_markup():
    from galerkin_rod.cli import EXIT_IO, EXIT_OK, EXIT_STOPPED, EXIT_USAGE, build_parser
    assert (EXIT_OK, EXIT_STOPPED, EXIT_USAGE, EXIT_IO) == (0, 1, 2, 3)
    text = build_parser().format_help()
    assert "``" not in text and ":func:" not in text
    for code in ("0  success", "1  the computation ran", "2  bad command line", "3  an output path"):
        assert code in text
    sub = build_parser()._subparsers._group_actions[0].choices
    branch_help = sub["branch"].format_help()
    assert "thickness of the strip [L]" in branch_help and "[energy/L^2]" in branch_help
    assert "apical surface tension [energy/L]" in branch_help and "exit status:" in branch_help


def _refuse_compute(monkeypatch):
    """Any computation fails the test: output checks must come first."""
    from galerkin_rod import cli

    def boom(*a, **k):
        raise AssertionError("computed before checking the output path")
    monkeypatch.setattr(cli, "_trace", boom)
    for name in ("_paper_straight", "_paper_stiffnesses", "_paper_table1", "_paper_kras",
                 "_paper_pitchfork", "_paper_branch"):
        monkeypatch.setattr(cli, name, boom)


def test_unwritable_output_fails_first_in_one_line(tmp_path, monkeypatch, capsys):
    _refuse_compute(monkeypatch)
    rc, err = run_err(["branch", "--output", "/nonexistent/d/b.npz", "-q"], capsys)
    assert rc == 3 and err.count("\n") == 1 and "does not exist" in err
    afile = tmp_path / "afile"
    afile.write_text("x")
    rc, err = run_err(["paper", "--figures", str(afile / "x"), "-q"], capsys)
    assert rc == 3 and err.count("\n") == 1 and "cannot be created" in err
    rc, err = run_err(["branch", "--figures", str(afile), "-q"], capsys)
    assert rc == 3 and err.count("\n") == 1
    rc, err = run_err(["branch", "--output", str(tmp_path), "-q"], capsys)
    assert rc == 2 and "allowed extensions" in err       # a directory has no .npz extension
    (tmp_path / "d.npz").mkdir()
    rc, err = run_err(["branch", "--output", str(tmp_path / "d.npz"), "-q"], capsys)
    assert rc == 3 and "is a directory" in err


def test_paper_part_failure_exits_1(monkeypatch, capsys):
    from galerkin_rod import cli
    for name in ("_paper_pitchfork", "_paper_branch"):       # the slow parts: skipped here
        monkeypatch.setattr(cli, name, lambda p, state, out: None)

    def broken(p, state, out):
        raise RuntimeError("kras went wrong")
    monkeypatch.setattr(cli, "_paper_kras", broken)
    out = io.StringIO()
    rc = main(["paper", "--figures", "", "-q"], out=out)
    err = capsys.readouterr().err
    assert rc == 1
    assert "FAILED: RuntimeError: kras went wrong" in out.getvalue()
    assert "48/48" in out.getvalue()                           # later parts still ran
    assert err.strip() == "galerkin-rod: error: parts failed: Kras softening"


def test_version_and_python_m():
    import galerkin_rod
    env = dict(os.environ, PYTHONPATH=os.path.dirname(os.path.dirname(galerkin_rod.__file__)))
    done = subprocess.run([sys.executable, "-m", "galerkin_rod", "--version"], capture_output=True,
                          text=True, env=env, cwd=env["PYTHONPATH"])
    assert done.returncode == 0 and done.stdout.strip() == f"galerkin-rod {galerkin_rod.__version__}"
    done = subprocess.run([sys.executable, "-m", "galerkin_rod", "sigma-c", "--gamma", "-1"],
                          capture_output=True, text=True, env=env, cwd=env["PYTHONPATH"])
    assert done.returncode == 2 and done.stderr.startswith("usage: galerkin-rod sigma-c")
    assert "Traceback" not in done.stderr


# ------------------------------------------------------------------- progress
def test_progress_bar_quiet_off_a_terminal():
    from galerkin_rod._progress import _NoBar, progress_bar
    assert isinstance(progress_bar(10, "x", stream=io.StringIO()), _NoBar)   # not a tty
    assert isinstance(progress_bar(10, "x", enable=False), _NoBar)
    pytest.importorskip("tqdm")
    s = io.StringIO()
    bar = progress_bar(None, "branch", enable=True, unit="step", stream=s)
    bar.update(7)
    bar.close()
    assert "branch" in s.getvalue() and "7" in s.getvalue() and "step" in s.getvalue()


def test_branch_command_quiet_without_a_terminal(tmp_path, capsys):
    rc = main(["branch", "--n-modes", "8", "--eta-max", "0.05"], out=io.StringIO())
    assert rc == 0 and capsys.readouterr().err == ""          # stderr is not a tty under pytest
