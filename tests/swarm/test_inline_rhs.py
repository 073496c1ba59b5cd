"""The swarm's right-hand side with the wall sensor inlined (step._rhs_inline) is rhs_at, bit for bit."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numba import njit

from wallchaos.model.dynamics import rhs_at
from wallchaos.model.laws import BANG_BANG, LINEAR, SATURATED
from wallchaos.model.rows import param_rows
from wallchaos.model.walls import get_wall
from wallchaos.swarm import step


@njit
def _both(x, y, th, R, prm, geo):
    a = np.empty(3)
    b = np.empty(3)
    c = math.cos(th)
    s = math.sin(th)
    ra = rhs_at(x, y, c, s, R, prm, geo, a)
    rb = step._rhs_inline(x, y, c, s, R, prm, geo, b)
    fa = np.array([ra[0], ra[1], ra[2], float(ra[3]), float(ra[4]), float(ra[5])])
    fb = np.array([rb[0], rb[1], rb[2], float(rb[3]), float(rb[4]), float(rb[5])])
    return a, b, fa, fb


@pytest.mark.parametrize("wall", ["square", "sine", "triangle"])
@settings(max_examples=80, deadline=None)
@given(x=st.floats(-25, 25), y=st.floats(-5, 1.5), th=st.floats(-7, 7), R=st.floats(0.0, 4.0),
       phi=st.sampled_from([0.05, 0.3, 0.75 * math.pi, math.pi]), law=st.sampled_from([LINEAR, BANG_BANG, SATURATED]))
def test_inlined_rhs_is_rhs_at(wall, x, y, th, R, phi, law):
    one = np.ones(1)
    prm = param_rows({"phi": one * phi, "v": one, "alpha": one, "R": one * 4.0, "r": one * 3.0, "dt": one * 0.1},
                     law)[0]
    geo = tuple(get_wall(wall).geometry(4.0))
    a, b, fa, fb = _both(x, y, th, R, prm, geo)
    assert a.tobytes() == b.tobytes()
    assert fa.tobytes() == fb.tobytes()  # reading, point (NaN alike), segment, copy, kind
