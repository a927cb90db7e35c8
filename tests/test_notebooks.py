"""The notebooks in ``notebooks/`` run without error and are stored without outputs.

Each notebook is executed by nbclient in a fresh ``python3`` kernel whose working
directory is a temporary directory, with ``MPLBACKEND=Agg`` and this checkout
first on ``PYTHONPATH``. nbformat, nbclient and ipykernel belong to the ``test``
extra. If one is missing, these tests fail (they do not skip), so that CI cannot
pass without running the notebooks.
"""
from __future__ import annotations

import importlib
import importlib.util
import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOK_DIR = ROOT / "notebooks"
EXPECTED = ("01_tutorial.ipynb", "02_modal_truncation.ipynb", "03_errata.ipynb")
NOTEBOOKS = sorted(p.name for p in NOTEBOOK_DIR.glob("*.ipynb"))


def _require(module):
    """Import ``module``, or fail (not skip) with an installation hint."""
    if importlib.util.find_spec(module) is None:
        pytest.fail(f"{module} is not installed; the notebook tests need nbformat, nbclient and "
                    "ipykernel (python3 -m pip install '.[test]')", pytrace=False)
    return importlib.import_module(module)


def _read(name):
    nbformat = _require("nbformat")
    nb = nbformat.read(NOTEBOOK_DIR / name, as_version=4)
    nbformat.validate(nb)
    return nb


def _code_cells(nb):
    return [c for c in nb.cells if c.cell_type == "code"]


def _kernel_env():
    path = [str(ROOT)] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]
    return dict(os.environ, MPLBACKEND="Agg", PYTHONPATH=os.pathsep.join(path))


def test_expected_notebooks_are_present():
    missing = sorted(set(EXPECTED) - set(NOTEBOOKS))
    assert not missing, f"notebooks missing from {NOTEBOOK_DIR}: {missing}"


@pytest.mark.parametrize("name", NOTEBOOKS)
def test_notebook_is_stored_without_outputs(name):
    nb = _read(name)
    cells = _code_cells(nb)
    assert cells, f"{name} has no code cells"
    dirty = [i for i, c in enumerate(nb.cells)
             if c.cell_type == "code" and (c.outputs or c.execution_count is not None)]
    assert not dirty, (f"{name}: cells {dirty} carry outputs or execution counts; store the "
                       "notebook cleared (see notebooks/README.md)")
    assert nb.metadata.get("kernelspec", {}).get("name") == "python3"


@pytest.mark.parametrize("name", NOTEBOOKS)
def test_notebook_executes(name, tmp_path):
    nbclient = _require("nbclient")
    _require("ipykernel")
    nb = _read(name)
    client = nbclient.NotebookClient(nb, kernel_name="python3", timeout=300,
                                     resources={"metadata": {"path": str(tmp_path)}})
    client.execute(env=_kernel_env())   # raises CellExecutionError at the first failing cell
    cells = _code_cells(nb)
    errors = [o for c in cells for o in c.outputs if o.output_type == "error"]
    assert not errors, [f"{o.ename}: {o.evalue}" for o in errors]
    assert all(c.execution_count is not None for c in cells), "some code cells did not run"
    assert sorted(p.name for p in tmp_path.iterdir()) == [], \
        f"{name} wrote files into its working directory"
