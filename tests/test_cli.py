"""The galerkin-rod command: outputs and the one-line errors with exit status 2."""
import io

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
    assert rc == 0 and "gamma = 0.08" in text and "sigma   = 0.25" in text and "2 sigma = 0.5" in text


def test_paper_command(tmp_path):
    rc, text = run(["paper", "--figures", str(tmp_path)])
    assert rc == 0
    for needle in ("mu0 = 3.5603078", "sigma_c = 0.27069889", "48/48", "Kras",
                   "beta''(0) = -3.41762850", "as printed", "crease", "ellipticity",
                   "unstable everywhere: True"):
        assert needle in text
    assert len(list(tmp_path.glob("paper_*.png"))) == 3


@pytest.mark.parametrize("argv, needle", [
    (["sigma-c", "--eps", "-1"], "eps = -1.0 is outside the allowed range (0, inf)"),
    (["sigma-c", "--alpha", "2"], "alpha = 2.0 is outside"),
    (["sigma-c", "--eps", "abc"], "invalid float value"),
    (["sigma-c", "--h", "1"], "dimensional input needs all of"),
    (["sigma-c", "--h", "1", "--ell", "1", "--alpha1", "1", "--alpha2", "1", "--sigma-a", "0",
      "--sigma-b", "0"], "sigma_a + sigma_b"),
    (["nonsense"], "invalid choice"),
    ([], "required"),
])
def test_bad_arguments_one_line_exit_2(argv, needle, capsys):
    try:
        rc = main(argv, out=io.StringIO())
    except SystemExit as exc:
        rc = exc.code
    err = capsys.readouterr().err
    assert rc == 2
    assert needle in err
    assert err.count("\n") == 1 and err.startswith("galerkin-rod: error: ")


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


def test_branch_progress_bar(capsys):
    rc = main(["branch", "--n-modes", "12", "--eta-max", "0.03"], out=io.StringIO())
    err = capsys.readouterr().err
    assert rc == 0 and "[" in err and "eta =" in err and "\r" in err


def test_branch_bad_arguments(capsys):
    rc = main(["branch", "--n-modes", "0", "--quiet"], out=io.StringIO())
    err = capsys.readouterr().err
    assert rc == 2 and err.startswith("galerkin-rod: error: n_modes")
