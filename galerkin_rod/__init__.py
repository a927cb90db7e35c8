"""galerkin_rod: verified numbers for the epithelial rod model of Favata et al."""
from .params import Params, CANONICAL
from .energy import EnergyDensity
from .analytic import (mu0, mu0_approx, stiffnesses, sigma_c, sigma_of_omega,
                       critical_mode, critical_values, kras_softening)

__version__ = "0.1.0"
