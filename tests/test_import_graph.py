"""Every import of the package runs downward (galerkin_rod._layers, docs/architecture.md).

Each module of ``galerkin_rod/`` is parsed with ``ast``; every import in it --
at module level, inside functions, under ``if TYPE_CHECKING``, relative or
absolute -- must name a module of a lower layer, or of its own layer without
a cycle.  The checker is first shown to catch injected faults on synthetic
sources, so a passing run of the package means something.
"""
import ast
from pathlib import Path

import pytest

from galerkin_rod._layers import LAYERS, imports_of, layer_of, package_sources, violations

PACKAGE = Path(__file__).resolve().parents[1] / "galerkin_rod"

#: a tiny synthetic package: "low" (rank 0) below "mid" (rank 1) below "top" (rank 2)
RANK = {"low": 0, "low2": 0, "mid": 1, "top": 2, "__init__": 3}


def synthetic(**sources):
    base = {"low": "import math\n", "low2": "", "mid": "from .low import x\n", "top": "",
            "__init__": "from .top import y\n"}
    base.update(sources)
    return base


def test_the_checker_passes_a_downward_package():
    assert violations(synthetic(), RANK) == []


@pytest.mark.parametrize("source", [
    "from .top import y\n",                                     # relative, module level
    "def f():\n    from .top import y\n    return y\n",         # function level
    "class C:\n    def m(self):\n        from . import top\n",  # method level, `from . import`
    "import galerkin_rod.top\n",                                # absolute
    "from galerkin_rod.top import y\n",                         # absolute from
    "from galerkin_rod import top\n",                           # absolute package attribute
    "if True:\n    from .top import y\n",                       # conditional
])
def test_the_checker_flags_an_injected_upward_import(source):
    found = violations(synthetic(mid=source), RANK)
    assert len(found) == 1 and found[0].startswith("mid:") and "imports top" in found[0], found
    assert "upward" in found[0]


def test_the_checker_flags_an_import_of_the_package_itself():
    # `from . import name` of a non-module name imports the package __init__ (the top)
    found = violations(synthetic(low="from . import __version__\n"), RANK)
    assert found and "imports __init__" in found[0]


def test_the_checker_flags_a_cycle_within_a_layer():
    found = violations(synthetic(low="def f():\n    from .low2 import z\n",
                                 low2="from .low import x\n"), RANK)
    assert found == ["import cycle among low, low2: low -> low2 -> low"], found


def test_the_checker_flags_a_module_missing_from_the_table():
    found = violations(synthetic(extra="from .low import x\n"), RANK)
    assert found == ["extra: not in the layer table"]


def test_imports_of_ignores_other_packages_and_resolves_submodules():
    src = ("import numpy as np\nimport galerkin_rod\nfrom scipy import linalg\n"
           "from . import analytic, __version__\nfrom ..other import thing\n")
    got = [m for m, _, _ in imports_of(src, {"analytic", "params"})]
    assert got == ["__init__", "analytic", "__init__"]


def test_every_module_of_the_package_is_in_exactly_one_layer():
    listed = [m for _, mods in LAYERS for m in mods]
    assert len(listed) == len(set(listed))
    files = {p.stem for p in PACKAGE.glob("*.py")}
    assert files == set(listed), (sorted(files - set(listed)), sorted(set(listed) - files))


def test_the_import_graph_of_the_package_runs_downward():
    sources = package_sources(PACKAGE)
    assert len(sources) > 20                   # the package was found
    assert violations(sources) == []


ROD_CLASSES = {"GalerkinRod", "FiniteDifferenceRod", "GalerkinDiscretization",
               "FiniteDifferenceDiscretization"}


def rod_constructions(source):
    """Lines of ``source`` that call a rod class by name or as ``type(d)(d.params, ...)``."""
    out = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Call):
            f = node.func
            name = f.id if isinstance(f, ast.Name) else f.attr if isinstance(f, ast.Attribute) else None
            # type(d)(d.params, ...): the class of a rod, called with its parameters
            by_type = (isinstance(f, ast.Call) and isinstance(f.func, ast.Name)
                       and f.func.id == "type" and node.args
                       and isinstance(node.args[0], ast.Attribute) and node.args[0].attr == "params")
            if name in ROD_CLASSES or by_type:
                out.append(node.lineno)
    return out


def test_rod_constructions_are_found():
    assert rod_constructions("def f(d):\n    return type(d)(d.params, 8)\n") == [2]
    assert rod_constructions("x = gr.GalerkinRod(p, 8)\ny = d.with_modes(8)\n") == [1]
    assert rod_constructions("f = type(f)(*fields)\n") == []


def test_the_solvers_construct_no_rod():
    """The solvers get other bases from the rod (``with_modes``), never by naming a class."""
    for mod in dict(LAYERS)["solvers"]:
        src = (PACKAGE / f"{mod}.py").read_text(encoding="utf-8")
        assert rod_constructions(src) == [], mod


def test_the_front_door_sits_above_the_solvers_and_the_discretisations_below():
    assert layer_of("rods")[0] > layer_of("resolution")[0] > layer_of("galerkin")[0]
    assert layer_of("api")[1] == layer_of("rods")[1] == "front door"
