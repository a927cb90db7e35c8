"""``import galerkin_rod`` is light: the heavy dependencies load on first use (PEP 562).

Each check runs in a fresh interpreter (``sys.modules`` of this test process already holds
everything); no timing here (``benchmarks/bench_import.py`` measures the times).
"""
import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
HEAVY = ("matplotlib", "pyfftw", "dask", "scipy.optimize", "scipy.sparse", "scipy.linalg",
         "scipy.integrate", "numba")


def loaded_after(code):
    """The HEAVY modules in sys.modules after running ``code`` in a fresh interpreter."""
    probe = (f"{code}\nimport json, sys\n"
             f"print(json.dumps([m for m in {HEAVY!r} if m in sys.modules]))")
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, cwd=ROOT,
                         check=True, env={"PYTHONPATH": str(ROOT), "PATH": ""})
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_import_loads_no_heavy_dependency():
    assert loaded_after("import galerkin_rod") == []


def test_a_scalar_sigma_c_loads_no_heavy_dependency():
    assert loaded_after("import galerkin_rod as gr; gr.sigma_c(0.1, 0.2, 5.0); gr.mu0(0.1, 0.2, 5.0)"
                        "; gr.Params(0.1, 0.2, 5.0)") == []


def test_the_cli_sigma_c_loads_no_heavy_dependency():
    code = ("import contextlib, io\nfrom galerkin_rod import cli\n"
            "with contextlib.redirect_stdout(io.StringIO()):\n"
            "    cli.main(['sigma-c', '--eps', '0.1', '--alpha', '0.2', '--gamma', '5'])")
    assert loaded_after(code) == []


def test_equilibria_at_the_default_size_load_no_scipy():
    """The first call of the amplitude jobs (with their 2N error bars) runs on numpy alone:
    scipy.linalg and scipy.fft cost a fresh process 165 and 60-100 ms of imports."""
    code = ("import sys, galerkin_rod as gr\n"
            "q = gr.GalerkinRod(gr.CANONICAL).equilibria([0.02, 0.05, 0.08, 0.1])\n"
            "assert all(e.sigma_error < 1e-9 for e in q)\n"
            "print('scipy' if 'scipy' in sys.modules else '')")
    assert loaded_after(code) == []
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT,
                         check=True, env={"PYTHONPATH": str(ROOT), "PATH": ""})
    assert out.stdout.strip() == ""


def test_the_default_rod_loads_neither_pyfftw_nor_matplotlib():
    got = loaded_after("import galerkin_rod as gr; gr.GalerkinRod(gr.CANONICAL).pitchfork()")
    assert "scipy.linalg" in got                     # the probe sees what is loaded
    assert not {"pyfftw", "dask", "matplotlib"} & set(got)


@pytest.mark.parametrize("name", ["GalerkinRod", "sweep", "pitchfork", "Pitchfork", "sigma_c",
                                  "Branch", "FirstIntegralRod", "deformed_shape"])
def test_lazy_names_resolve_to_the_objects_of_their_modules(name):
    import importlib

    import galerkin_rod as gr
    module = importlib.import_module(f"galerkin_rod.{gr._LAZY[name]}")
    assert getattr(gr, name) is getattr(module, name)


def test_all_and_dir_list_every_public_name():
    import galerkin_rod as gr
    assert set(gr.__all__) <= set(dir(gr))
    for name in gr.__all__:
        assert getattr(gr, name) is not None
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        gr.nope                                      # noqa: B018


def test_functions_are_not_hidden_by_their_modules():
    code = ("import galerkin_rod as gr, galerkin_rod.sweep, galerkin_rod.pitchfork\n"
            "assert callable(gr.sweep) and callable(gr.pitchfork), (gr.sweep, gr.pitchfork)\n"
            "assert gr.series.DEFAULT_ORDER > 0")
    loaded_after(code)
