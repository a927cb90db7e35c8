"""The notebooks in ``notebooks/`` run without error and are stored without outputs.

Each notebook is executed by nbclient in a fresh ``python3`` kernel whose working
directory is a temporary directory, with Jupyter's inline matplotlib backend (what a
reader sees: every figure a cell makes is displayed once, at the end of the cell) and
this checkout first on ``PYTHONPATH``. nbformat, nbclient and ipykernel belong to the ``test``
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
    return dict(os.environ, MPLBACKEND="module://matplotlib_inline.backend_inline",
                PYTHONPATH=os.pathsep.join(path))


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


def _assert_each_figure_shown_once(name, nb):
    """No cell displays the same image twice (a trailing ``fig`` after the inline show)."""
    shown = 0
    for i, cell in enumerate(nb.cells):
        if cell.cell_type != "code":
            continue
        pngs = [o.data["image/png"] for o in cell.outputs
                if o.output_type in ("display_data", "execute_result") and "image/png" in o.data]
        shown += len(pngs)
        if len(set(pngs)) != len(pngs):       # (not an assert: it would print the PNGs)
            pytest.fail(f"{name}, cell {i}: the same figure is shown twice", pytrace=False)
        texts = [o.data.get("text/plain", "") for o in cell.outputs
                 if o.output_type == "execute_result" and "image/png" not in o.data]
        if any(t.startswith("<Figure size") for t in texts):
            pytest.fail(f"{name}, cell {i}: a figure is printed as text", pytrace=False)
    if "plt." in "".join(c.source for c in nb.cells if c.cell_type == "code") and not shown:
        pytest.fail(f"{name}: makes figures but displays none", pytrace=False)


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
    _assert_each_figure_shown_once(name, nb)
    assert sorted(p.name for p in tmp_path.iterdir()) == [], \
        f"{name} wrote files into its working directory"
