"""galerkin_rod: verified numbers for the epithelial rod model of Favata et al.

Layers (data flows one way)::

    params -> energy -> analytic, pitchfork (closed forms)
                     -> basis, galerkin, first_integrals (discretizations / routes)
                     -> reduction (Lyapunov-Schmidt), continuation, equilibrium, branch
                     -> shapes, plotting, cli

Equation labels in docstrings refer to the paper (``shared/paper.tex``).
"""
from .params import CANONICAL, EPS_MAX, Params, sigma_const_eq
from .energy import EnergyDensity
from .analytic import (NoBifurcationWarning, critical_mode, critical_values, kras_softening, mu0,
                       mu0_approx, sigma_c, sigma_of_omega, stiffnesses)
from .pitchfork import Pitchfork, pitchfork
from .basis import FourierDirichletBasis, LegendreDirichletBasis
from .galerkin import GalerkinRod, LargeProblemWarning
from .reduction import modal_pitchfork
from .continuation import ContinuationSettings, newton_equilibrium, trace_branch
from .branch import Branch, Event
from .equilibrium import Equilibrium, EquilibriumError
from .first_integrals import FirstIntegralRod
from .shapes import Shape, deformed_shape
from .sweep import SweepResult, sweep

__version__ = "0.1.0"

__all__ = [
    "CANONICAL", "EPS_MAX", "Params", "sigma_const_eq", "NoBifurcationWarning",
    "LargeProblemWarning", "EnergyDensity", "critical_mode", "critical_values", "kras_softening",
    "mu0", "mu0_approx", "sigma_c", "sigma_of_omega", "stiffnesses", "Pitchfork", "pitchfork",
    "FourierDirichletBasis", "LegendreDirichletBasis", "GalerkinRod", "modal_pitchfork",
    "ContinuationSettings", "newton_equilibrium", "trace_branch", "Branch", "Event",
    "Equilibrium", "EquilibriumError", "FirstIntegralRod", "Shape", "deformed_shape",
    "SweepResult", "sweep",
]
