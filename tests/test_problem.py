"""The protocol of a discretised rod (galerkin_rod.problem).

Both discretisations satisfy it, an object lacking a member does not, and the
consumers (tracer, march, batched Newton, reduction, series) reach for no
member of a rod outside the protocols: a recording proxy lists what they touch.
"""
import numpy as np
import pytest

from galerkin_rod import CANONICAL, ContinuationSettings
from galerkin_rod.continuation import newton_equilibria, trace_branch
from galerkin_rod.equilibrium import march_equilibria
from galerkin_rod.rods import FiniteDifferenceRod, GalerkinRod
from galerkin_rod.problem import (BatchedDiscretization, Discretization, SeriesDiscretization,
                                  SparseHessian)
from galerkin_rod.reduction import lyapunov_schmidt
from galerkin_rod.series import branch_series

PROTOCOLS = (Discretization, BatchedDiscretization, SparseHessian, SeriesDiscretization)
#: optional attributes documented in the module doc of galerkin_rod.problem
OPTIONAL = {"residual_scale", "n_cells"}


def members(proto):
    return {k for k in vars(proto) if not k.startswith("_")} | set(proto.__annotations__)


class Recorder:
    """Forwards every attribute to the rod and records its name."""

    def __init__(self, rod):
        self._rod, self._seen = rod, set()

    def __getattr__(self, name):
        self._seen.add(name)
        return getattr(self._rod, name)


@pytest.fixture(scope="module")
def rods():
    return GalerkinRod(CANONICAL, 8), FiniteDifferenceRod(CANONICAL, 16)


def test_both_rods_satisfy_the_protocol(rods):
    gal, fd = rods
    for rod in rods:
        assert isinstance(rod, Discretization)
    assert isinstance(gal, BatchedDiscretization) and isinstance(gal, SeriesDiscretization)
    assert isinstance(fd, SparseHessian) and not isinstance(fd, BatchedDiscretization)
    assert not isinstance(gal, SparseHessian)


def test_a_rod_without_a_member_does_not():
    class Partial:
        pass

    rod = GalerkinRod(CANONICAL, 4)
    for name in ("gradient", "size", "event_functions"):
        fake = Partial()
        for m in members(Discretization) - {name}:
            setattr(fake, m, getattr(rod, m))
        assert not isinstance(fake, Discretization), name
    fake = Partial()
    for m in members(Discretization):
        setattr(fake, m, getattr(rod, m))
    assert isinstance(fake, Discretization)


@pytest.mark.parametrize("which", ["galerkin", "fd"])
def test_consumers_use_only_protocol_members(rods, which):
    rod = rods[0] if which == "galerkin" else rods[1]
    allowed = set().union(*map(members, PROTOCOLS)) | OPTIONAL
    seen = set()
    r = Recorder(rod)
    br = trace_branch(r, ContinuationSettings(eta_max=0.04), stop_at=("crease",))
    assert br.status == "completed"
    seen |= r._seen
    r = Recorder(rod)
    eqs = march_equilibria(r, [0.02, 0.04])
    assert len(eqs) == 2
    seen |= r._seen
    r = Recorder(rod)
    pf = lyapunov_schmidt(r)
    assert np.isfinite(pf.beta2) and np.all(np.isfinite(pf.Psi))
    seen |= r._seen
    if which == "galerkin":
        r = Recorder(rod)
        c = rod.critical_vector()
        c = c / rod.amplitude(c)
        res = newton_equilibria(r, np.array([0.02 * c, 0.03 * c]), np.full(2, rod.sigma_c()),
                                np.array([0.02, 0.03]))
        assert res is not None
        seen |= r._seen
        r = Recorder(rod)
        assert branch_series(r).order >= 3
        seen |= r._seen
    assert seen <= allowed, sorted(seen - allowed)
    assert {"gradient", "hessian", "amplitude_vector", "sigma_c"} <= seen   # the proxy works
