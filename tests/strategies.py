"""Hypothesis strategies for the admissible parameter space."""
from hypothesis import settings
from hypothesis import strategies as st

from galerkin_rod import Params

#: The ranges of the issues' property tests.
EPS = st.floats(0.02, 0.3)
ALPHA = st.floats(0.0, 1.0)
GAMMA = st.floats(0.3, 20.0)


@st.composite
def params(draw, eps=EPS, alpha=ALPHA, gamma=GAMMA):
    """A ``Params`` drawn from the admissible box."""
    return Params(draw(eps), draw(alpha), draw(gamma))


def examples(fraction):
    """A fraction of the active hypothesis profile's max_examples (at least 3), so that
    ``HYPOTHESIS_PROFILE=thorough`` scales the slower property tests up too."""
    return max(3, int(settings.default.max_examples * fraction))

#: The whole box that :class:`Params` accepts, as issue 10 asks the continuum tests to cover
#: (gamma log-uniform over five decades).
EPS_BOX = st.floats(0.005, 1.0)
GAMMA_BOX = st.floats(-2.0, 3.0).map(lambda e: 10.0 ** e)


@st.composite
def box_params(draw):
    """A ``Params`` from the whole box: eps 0.005-1, alpha 0-1, gamma 0.01-1000."""
    return Params(draw(EPS_BOX), draw(ALPHA), draw(GAMMA_BOX))
