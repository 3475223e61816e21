"""Hypothesis strategies shared by the tests: random loop corners in 3-D."""

import math

import numpy as np
from hypothesis import assume
from hypothesis import strategies as st

from loopkin import plan_loop

coordinate = st.floats(min_value=-2.0, max_value=2.0, allow_nan=False)
point = st.tuples(coordinate, coordinate, coordinate).map(np.array)


@st.composite
def corners(draw):
    """(B, M, E) with legs of at least 1 cm and an angle BME between 3° and 177°."""
    B, M, E = draw(point), draw(point), draw(point)
    a, d = M - B, M - E
    assume(np.linalg.norm(a) > 0.01 and np.linalg.norm(d) > 0.01)
    cosine = a @ d / (np.linalg.norm(a) * np.linalg.norm(d))
    assume(math.cos(math.radians(177)) < cosine < math.cos(math.radians(3)))
    return B, M, E


@st.composite
def plans(draw):
    """A random plan: a corner, a loop size given as Δ or as R, and a loop speed."""
    B, M, E = draw(corners())
    v_max = draw(st.floats(min_value=0.01, max_value=5.0))
    size = draw(st.floats(min_value=1e-3, max_value=0.5))
    if draw(st.booleans()):
        return plan_loop(B, M, E, vmax=v_max, delta=size)
    return plan_loop(B, M, E, vmax=v_max, radius=size)
