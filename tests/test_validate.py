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


@pytest.fixture
def phase_diagram(monkeypatch):
    """validation/phase_diagram.py as a module (it imports ``_claims`` from its folder)."""
    import importlib
    monkeypatch.syspath_prepend(str(VALIDATION))
    return importlib.import_module("phase_diagram")


def _phase_results():
    import json
    with open(VALIDATION / "results" / "phase_diagram.json") as fh:
        return json.load(fh)


def test_phase_diagram_plot_inputs_match_what_the_full_run_stored(phase_diagram):
    """--plot-only rebuilds the full run's arrays: the branch map in (eps, alpha, gamma)
    order (checked against the boundary re-check's own indices and the per-alpha counts)
    and closed-form maps whose statistics equal the stored ones."""
    import numpy as np
    pd, res = phase_diagram, _phase_results()
    d = pd.plot_inputs(res)
    n_eps, n_gam = len(res["branch_grid"]["eps"]), len(res["branch_grid"]["gamma"])
    assert d["first"].shape == (n_eps, len(pd.ALPHAS), n_gam)
    assert pd.counts(d["first"]) == res["branch_counts_all"]
    for row in res["boundary_check"]["points"]:
        i, k, j = row["index"]
        assert d["first"][i, k, j] == row["first_coarse"]
        assert (d["branch_eps"][i], pd.ALPHAS[k], d["branch_gamma"][j]) == \
            (row["params"]["eps"], row["params"]["alpha"], row["params"]["gamma"])
    assert d["sigma_c"].shape == (len(res["closed_form_grid"]["eps"]), len(pd.ALPHAS),
                                  len(res["closed_form_grid"]["gamma"]))
    from galerkin_rod.analytic import sigma_c   # the array kernel, on the maps' own coordinates
    E, A, G = np.meshgrid(d["eps"], pd.ALPHAS, d["gamma"], indexing="ij")
    np.testing.assert_allclose(d["sigma_c"], sigma_c(E, A, G), rtol=1e-12)
    for k, a in enumerate(res["alphas"]):
        v = res["per_alpha"][str(a)]
        s, b = d["sigma_c"][:, k, :], d["beta2"][:, k, :]
        assert pd.counts(d["first"][:, k, :]) == v["branch_counts"]
        assert np.mean(s < 0.5) == v["fraction_sigma_c_below_half"]
        assert np.mean(s < 1.0) == v["fraction_sigma_c_below_one"]
        np.testing.assert_allclose([s.min(), s.max()], v["sigma_c_range"], rtol=1e-12)
        np.testing.assert_allclose([b.min(), b.max()], v["beta2_range"], rtol=1e-12)
    assert int(d["unlocated"].sum()) == res["branch_classified_with_unlocated_events"]


def test_phase_diagram_unlocated_marks_from_the_stored_flags(phase_diagram):
    """'?' cells come from the stored ``located`` flags; without them only a recorded
    count of 0 lets the figure omit them, otherwise they are reported unavailable."""
    import copy
    import numpy as np
    pd, res = phase_diagram, _phase_results()
    for v in res["per_alpha"].values():
        v.pop("located", None)
    old = copy.deepcopy(res)
    old["branch_classified_with_unlocated_events"] = 3
    assert pd.plot_inputs(old)["unlocated"] is None
    first = np.array(res["per_alpha"]["0.5"]["branch_first"])
    i, j = np.argwhere(first == pd.FIRST_ELLIPTICITY)[0]
    for v in res["per_alpha"].values():
        v["located"] = [[1.0] * len(r) for r in v["branch_first"]]
    res["per_alpha"]["0.5"]["located"][i][j] = 0.0
    res["per_alpha"]["0.0"]["located"][0][0] = None            # a branch that raised
    unloc = pd.plot_inputs(res)["unlocated"]
    expected = np.zeros(unloc.shape, dtype=bool)
    expected[i, 1, j] = True
    expected[0, 0, 0] = res["per_alpha"]["0.0"]["branch_first"][0][0] in (1.0, 2.0)
    assert np.array_equal(unloc, expected)


def test_phase_diagram_plot_only_redraws_from_the_json(phase_diagram, monkeypatch, tmp_path):
    import _claims
    shutil.copy(VALIDATION / "results" / "phase_diagram.json", tmp_path / "phase_diagram.json")
    monkeypatch.setattr(_claims, "OUT", tmp_path)
    phase_diagram.main(["--plot-only"])
    assert (tmp_path / "phase_diagram.png").stat().st_size > 10000
