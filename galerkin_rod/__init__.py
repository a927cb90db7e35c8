"""galerkin_rod: verified numbers for the epithelial rod model of Favata et al.

Layers (every import runs downward; the table is :data:`galerkin_rod._layers.LAYERS`,
checked by ``tests/test_import_graph.py``, described in ``docs/architecture.md``)::

    leaves          params, problem (the Protocol), estimates, extrema, _kernels, _blas, ...
    model           energy, analytic, pitchfork (closed forms), basis, shapes, branch, newton
    discretisations galerkin, finite_differences, first_integrals
    solvers         series, continuation, equilibrium, reduction, resolution, continuum
    front door      rods (gr.GalerkinRod, gr.FiniteDifferenceRod), api (gr.equilibria, gr.branch)
    apps            plotting, study, sweep, cli

Equation labels in docstrings refer to the paper (``shared/paper.tex``).

``import galerkin_rod`` imports only :mod:`galerkin_rod.params` (and numpy);
every other public name is imported from its module on first access (PEP 562
``__getattr__``), so a quick ``gr.sigma_c(...)`` never loads scipy's
linear algebra, pyfftw, dask or matplotlib (``benchmarks/bench_import.py``,
``tests/test_import.py``).
"""
from __future__ import annotations

import importlib
import sys
import types
from typing import TYPE_CHECKING

from ._version import __version__
from .params import CANONICAL, EPS_MAX, Params, sigma_const_eq


#: public name -> the module that defines it (imported on first access)
_LAZY = {
    "EnergyDensity": "energy",
    **dict.fromkeys(("NoBifurcationWarning", "critical_mode", "critical_values", "kras_softening",
                     "mu0", "mu0_approx", "sigma_c", "sigma_of_omega", "stiffnesses"), "analytic"),
    **dict.fromkeys(("Pitchfork", "pitchfork"), "pitchfork"),
    **dict.fromkeys(("FourierDirichletBasis", "LegendreDirichletBasis"), "basis"),
    **dict.fromkeys(("GalerkinRod", "FiniteDifferenceRod"), "rods"),
    "LargeProblemWarning": "galerkin",
    **dict.fromkeys(("lyapunov_schmidt", "modal_pitchfork"), "reduction"),
    "Discretization": "problem",
    **dict.fromkeys(("ContinuationSettings", "newton_equilibrium", "trace_branch"),
                    "continuation"),
    **dict.fromkeys(("Branch", "Event"), "branch"),
    **dict.fromkeys(("Equilibrium", "EquilibriumError"), "equilibrium"),
    "FirstIntegralRod": "first_integrals",
    **dict.fromkeys(("Shape", "deformed_shape"), "shapes"),
    **dict.fromkeys(("SweepResult", "sweep"), "sweep"),
    **dict.fromkeys(("equilibria", "equilibrium", "branch"), "api"),
    "truncation_study": "study",
}

__all__ = ["CANONICAL", "EPS_MAX", "Params", "sigma_const_eq", *_LAZY]

#: the submodules, reachable as attributes (``gr.series``) as after an eager import
_SUBMODULES = ("analytic", "api", "basis", "cli", "continuation", "continuum", "energy",
               "equilibrium", "estimates", "finite_differences", "first_integrals", "galerkin",
               "params", "pitchfork", "plotting", "problem", "reduction", "resolution", "rods",
               "series", "shapes", "study", "sweep")


def __getattr__(name):
    """Import the module of a public name on first access (PEP 562), and keep the name."""
    module = _LAZY.get(name)
    if module is None:
        if name in _SUBMODULES:
            return importlib.import_module(f".{name}", __name__)
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(__all__) | set(_SUBMODULES))


class _Package(types.ModuleType):
    """The package module: importing the submodules ``pitchfork`` and ``sweep`` (which the
    import system binds as package attributes) must not hide the functions of those names."""

    def __setattr__(self, name, value):
        if isinstance(value, types.ModuleType) and name in _LAZY:
            # a submodule named like a public function (pitchfork, sweep, branch): keep the function
            value = getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
        super().__setattr__(name, value)


sys.modules[__name__].__class__ = _Package


if TYPE_CHECKING:  # static analysers and IDEs see the eager imports
    from .analytic import (NoBifurcationWarning, critical_mode, critical_values, kras_softening,
                           mu0, mu0_approx, sigma_c, sigma_of_omega, stiffnesses)
    from .basis import FourierDirichletBasis, LegendreDirichletBasis
    from .branch import Branch, Event
    from .continuation import ContinuationSettings, newton_equilibrium, trace_branch
    from .energy import EnergyDensity
    from .equilibrium import Equilibrium, EquilibriumError
    from .first_integrals import FirstIntegralRod
    from .galerkin import LargeProblemWarning
    from .pitchfork import Pitchfork, pitchfork
    from .problem import Discretization
    from .reduction import lyapunov_schmidt, modal_pitchfork
    from .rods import FiniteDifferenceRod, GalerkinRod
    from .shapes import Shape, deformed_shape
    from .sweep import SweepResult, sweep
    from .api import branch, equilibria, equilibrium
    from .study import truncation_study
