"""galerkin-rod validate: runs validation scripts and tabulates their claims."""
import io
import pathlib
import shutil

import pytest

from galerkin_rod.cli import main

VALIDATION = pathlib.Path(__file__).resolve().parents[1] / "validation"


@pytest.fixture
def folder(tmp_path):
    dst = tmp_path / "validation"
    dst.mkdir()
    for name in ("_claims.py", "table1.py", "kras.py"):
        shutil.copy(VALIDATION / name, dst / name)
    return dst


def test_validate_runs_scripts_and_writes_the_table(folder):
    out = io.StringIO()
    rc = main(["validate", "--dir", str(folder), "--write-readme"], out=out)
    text = out.getvalue()
    assert rc == 0, text
    assert "| Table 1: sigma_c, eps = 0.1, 48 cells | printed 4 decimals | 48/48" in text
    assert "2.62" in text and "2.6498" in text
    readme = (folder / "README.md").read_text()
    assert "<!-- table -->" in readme and "48/48" in readme
    assert (folder / "results" / "table1.png").stat().st_size > 1000


def test_validate_bad_arguments(folder, tmp_path, capsys):
    assert main(["validate", "--dir", str(tmp_path / "nowhere")], out=io.StringIO()) == 2
    assert "holds no validation scripts" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exc:                  # a usage error: argparse's exit
        main(["validate", "--dir", str(folder), "--only", "nosuch"], out=io.StringIO())
    err = capsys.readouterr().err
    assert exc.value.code == 2 and "unknown scripts" in err and err.startswith("usage: ")


def test_validate_no_run_leaves_the_readme_alone(folder):
    readme = folder / "README.md"
    readme.write_text("# mine\n")
    assert main(["validate", "--dir", str(folder), "--no-run"], out=io.StringIO()) == 0
    assert readme.read_text() == "# mine\n"
    out = io.StringIO()
    assert main(["validate", "--dir", str(folder), "--no-run", "--write-readme"], out=out) == 0
    assert readme.read_text().startswith("# mine\n\n<!-- table -->\n| claim |")


def test_validate_failing_script_exits_1(folder, capsys):
    (folder / "broken.py").write_text("raise SystemExit(5)\n")
    rc = main(["validate", "--dir", str(folder), "--only", "broken", "-q"], out=io.StringIO())
    err = capsys.readouterr().err
    assert rc == 1 and "broken.py FAILED (exit 5)" in err
    assert err.rstrip().splitlines()[-1] == "galerkin-rod: error: validation scripts failed: broken.py"


def test_every_validation_script_declares_claims():
    """Each script in validation/ writes claim rows (so the table has a row per claim)."""
    for script in VALIDATION.glob("*.py"):
        if script.name.startswith(("_", "derive_")):
            continue
        assert "claims" in script.read_text(), script.name
