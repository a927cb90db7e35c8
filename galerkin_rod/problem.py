"""What a discretised rod provides: the protocol its solvers are written against.

A *discretisation* of the rod energy ``E(u, sigma)`` of eq. (wtot) replaces
``u = (mu - mu0, theta)`` by ``n = size`` coefficients ``a`` (Fourier-Galerkin
modes, finite-difference nodes, ...).  Everything above it -- the
pseudo-arclength tracer (:func:`galerkin_rod.continuation.trace_branch`), the
Newton solvers, the march (:func:`galerkin_rod.equilibrium.march_equilibria`),
the Lyapunov-Schmidt reduction
(:func:`galerkin_rod.reduction.lyapunov_schmidt`) and the continuum end of the
branch (:func:`galerkin_rod.continuum.end_at_continuum`) -- uses only the
members listed in :class:`Discretization` (and, where it says so, one of the
optional capabilities below).  :class:`~galerkin_rod.rods.GalerkinRod` and
:class:`~galerkin_rod.rods.FiniteDifferenceRod` satisfy it
(``tests/test_problem.py`` checks that, and that the consumers reach for no
other member).

Who provides what (the layers of :mod:`galerkin_rod._layers`): the
discretisation classes (:class:`~galerkin_rod.galerkin.GalerkinDiscretization`,
:class:`~galerkin_rod.finite_differences.FiniteDifferenceDiscretization`)
provide every member but ``pitchfork``, which is a solver (the reduction) run
on the discretisation; the user-facing rods of :mod:`galerkin_rod.rods` add it
with the rest of the front door.  The solvers never construct a rod: the basis
with another number of modes comes from the rod itself
(:class:`NestedDiscretization`), and the front door passes the first rod in.

The protocols are ``runtime_checkable``: ``isinstance(rod, Discretization)``
tests that every member is present (not their signatures).  This module
imports nothing but :mod:`typing`, so a type checker or a new discretisation
can use it without loading the solvers.

Conventions shared by every member
----------------------------------
* ``a`` is a float vector of shape ``(size,)``; ``a = 0`` is the straight
  state ``mu = mu0, theta = 0``, an equilibrium for every sigma
  (eq. (trivial)).
* sigma is the imbalance of eq. (wtot) (``docs/errata.md``, row 28); ``E``
  is affine in sigma, so ``gradient_sigma`` and ``hessian_sigma`` do not
  depend on it.
* The amplitude is the Lyapunov-Schmidt coordinate of decomposition
  (decomp), ``eta = <u, u_c> / <u_c, u_c>``, a linear functional
  ``eta = amplitude_vector() . a``.
* Invalid states (``mu <= 0`` somewhere) raise ``ValueError``; solvers treat
  that as a failed step.
* Optional attributes: ``residual_scale`` (float, default 1) scales the
  solvers' gradient tolerances
  (:attr:`galerkin_rod.rods.GalerkinRod.residual_scale`); ``n_cells``
  (grids) is copied into the pitchfork's details.
"""
from __future__ import annotations

from typing import Any, Callable, Mapping, Optional, Protocol, runtime_checkable

__all__ = ["Discretization", "BatchedDiscretization", "SparseHessian", "SeriesDiscretization",
           "NestedDiscretization"]


@runtime_checkable
class Discretization(Protocol):
    """A discretised rod energy ``E(a, sigma)`` and what its solvers read off it.

    Attributes
    ----------
    size : int
        Number of unknowns ``n``.
    params : Params
        (eps, alpha, gamma) of eq. (const); copied into branch metadata.
    surface : str
        ``"truncated"`` or ``"exact"`` (:class:`~galerkin_rod.energy.EnergyDensity`).
    mu0 : float
        Straight-state stretch (eq. (mu0)) about which ``a`` is measured.
    n_modes : int or None
        Number of modes of a modal basis (None for grids); metadata only.
    """

    size: int
    params: Any
    surface: str
    mu0: float
    n_modes: Optional[int]

    # -- the energy and its derivatives --------------------------------------------
    def energy(self, a, sigma) -> float:
        """``E(a, sigma)``, eq. (wtot) discretised."""

    def gradient(self, a, sigma):
        """``dE/da``, shape ``(size,)``: zero at an equilibrium."""

    def hessian(self, a, sigma):
        """``d^2E/da^2``, dense symmetric ``(size, size)``: the Jacobian of every Newton."""

    def gradient_sigma(self, a):
        """``d/dsigma`` of the gradient, shape ``(size,)`` (the bordered column)."""

    def hessian_sigma(self, a):
        """``d/dsigma`` of the Hessian, ``(size, size)``: ``d^2E_sigma`` of eq. (fab)."""

    def d3(self, a, sigma, u, v):
        """The vector ``d^3E(a, sigma)[u, v, .]`` (eq. (d3E)), shape ``(size,)``."""

    def d4(self, a, sigma, u, v, w, z) -> float:
        """The number ``d^4E(a, sigma)[u, v, w, z]`` (eq. (d4E))."""

    # -- amplitude and symmetry ----------------------------------------------------
    def amplitude(self, a) -> float:
        """``eta`` of ``a`` (decomposition (decomp))."""

    def amplitude_vector(self):
        """``l`` with ``eta = l . a``, shape ``(size,)``; ``l . critical_vector() = 1``."""

    def symmetry(self, a):
        """The Z2 image of ``a``: ``(xi, theta)(x) -> (xi(1 - x), -theta(1 - x))``."""

    # -- the straight state and the pitchfork ---------------------------------------
    def sigma_c(self) -> float:
        """The discrete critical imbalance (eq. (sigmac)): smallest positive singular
        point of ``hessian(0, sigma)``; the tracer refines it."""

    def critical_vector(self):
        """Null vector ``u_c`` of ``hessian(0, sigma_c())`` (eq. (Nuc)); any scale
        (the solvers rescale it to amplitude 1)."""

    def kappa(self) -> float:
        """``kappa`` of eq. (K) read off the discrete null vector."""

    def pitchfork(self):
        """A :class:`~galerkin_rod.pitchfork.Pitchfork` of this discretisation (at least
        ``beta2``, eq. (bpp)): the predictor ``sigma = sigma_c + beta2 eta^2 / 2``."""

    # -- fields and events ---------------------------------------------------------
    def fields(self, a, x=None):
        """:class:`~galerkin_rod.galerkin.RodFields` (``x``, ``mu``, ``mu_x``, ``theta``,
        ``theta_x``) of ``a`` on points ``x`` in [0, 1] (default: the rod's own points)."""

    def event_functions(self) -> Mapping[str, Callable]:
        """Kind -> test function ``f(a, sigma) -> float`` whose sign change marks the event
        (``"crease"``, ``"ellipticity"``), located by the tracer."""


@runtime_checkable
class BatchedDiscretization(Protocol):
    """Optional: stacked states, for the batched Newton
    (:func:`galerkin_rod.continuation.newton_equilibria`)."""

    def gradient_batch(self, A, sigmas):
        """Gradients of the rows of ``A`` (shape ``(k, size)``) at ``sigmas`` (k,)."""

    def gradient_sigma_batch(self, A):
        """``gradient_sigma`` of the rows of ``A``, shape ``(k, size)``."""

    def hessian_batch(self, A, sigmas):
        """Hessians of the rows of ``A``, shape ``(k, size, size)``."""


@runtime_checkable
class SparseHessian(Protocol):
    """Optional: a sparse Hessian; :mod:`galerkin_rod.reduction` then solves in O(n)."""

    def hessian_sparse(self, a, sigma, sigma_part=False):
        """``hessian`` (``sigma_part=True``: ``hessian_sigma``) as a ``scipy.sparse`` matrix."""


@runtime_checkable
class SeriesDiscretization(Protocol):
    """Optional: what the branch series of :mod:`galerkin_rod.series` needs besides
    :class:`Discretization` (a quadrature of the fields, the density's jets)."""

    density: Any

    def field_matrix(self):
        """``(B, w)``: grid fields ``(xi, xi', theta') = (B a).reshape(3, M)``, weights ``w``."""

    def straight_pencil(self):
        """``(H0, H1)`` with ``hessian(0, sigma) = H0 + sigma H1``."""


@runtime_checkable
class NestedDiscretization(Protocol):
    """Optional: a family of nested modal bases, for the continuum error checks and the
    tolerance-driven levels of :mod:`galerkin_rod.resolution` and the series' coefficient
    errors (:attr:`galerkin_rod.series.BranchSeries.sigma_coefficient_errors`)."""

    def with_modes(self, n_modes):
        """The same discretisation (same class, params, surface) with ``n_modes`` modes."""

    def embed(self, a, n_modes):
        """The state ``a`` in the basis of ``n_modes >= self.n_modes`` modes (same fields)."""

    def modal_tail(self, a):
        """Resolution test of a state: the largest top-quarter coefficient over the largest one."""
