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
