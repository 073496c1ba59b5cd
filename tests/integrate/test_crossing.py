"""MODEL.md's crossing rule, compiled once (integrate.crossing), against a plain-Python twin."""

import math

import numpy as np
from hypothesis import example, given, settings
from hypothesis import strategies as st

from wallchaos.integrate.crossing import (BACKWARD, FORWARD, NO_CROSSING, crossing, section_cell, wrap_angle,
                                          wrap_angles)


def naive_crossing(x0, x1, lam):
    """MODEL.md, literally: (k, direction, f), or None when floor(x0/λ) == floor(x1/λ)."""
    if math.floor(x0 / lam) == math.floor(x1 / lam):
        return None
    if x1 > x0:
        k, d = math.floor(x1 / lam), 1
    else:
        k, d = math.floor(x0 / lam), -1
    return k, d, (k * lam - x0) / (x1 - x0)


def fast(x0, x1, lam):
    k, d, f = crossing(x0, x1, section_cell(x0, lam), section_cell(x1, lam), lam)
    return None if d == NO_CROSSING else (k, d, f)


xs = st.floats(-1e4, 1e4, allow_nan=False)
lams = st.floats(1e-2, 1e3, allow_nan=False)


@settings(max_examples=3000)
@given(x0=xs, x1=xs, lam=lams)
@example(x0=9.5, x1=10.0, lam=10.0)     # lands exactly on x = λ: a forward crossing, f = 1
@example(x0=10.0, x1=10.5, lam=10.0)    # leaves x = λ forwards: none (both in strip 1)
@example(x0=10.0, x1=9.5, lam=10.0)     # leaves x = λ backwards: k = 1, f = 0
@example(x0=0.0, x1=-0.1, lam=10.0)     # backwards across x = 0
@example(x0=-0.0, x1=0.0, lam=10.0)
@example(x0=3.0, x1=3.0, lam=10.0)
@example(x0=-25.0, x1=31.0, lam=10.0)   # several lines in one step: k is the last one passed
@example(x0=31.0, x1=-25.0, lam=10.0)
def test_rule_matches_naive_twin(x0, x1, lam):
    assert fast(x0, x1, lam) == naive_crossing(x0, x1, lam)


@settings(max_examples=1000)
@given(k=st.integers(-1000, 1000), lam=lams, dx=st.floats(1e-6, 0.9), back=st.booleans())
def test_steps_onto_and_off_a_section_line(k, lam, dx, back):
    # x exactly on the float kλ, approached from either side and left to either side.
    on = k * lam
    for a, b in ((on - dx * lam, on), (on, on + dx * lam), (on + dx * lam, on), (on, on - dx * lam)):
        if back:
            a, b = b, a
        assert fast(a, b, lam) == naive_crossing(a, b, lam)


@settings(max_examples=1000)
@given(x0=xs, x1=xs, lam=lams)
def test_direction_k_and_fraction(x0, x1, lam):
    got = fast(x0, x1, lam)
    if got is None:
        assert math.floor(x0 / lam) == math.floor(x1 / lam)
        return
    k, d, f = got
    assert d == (FORWARD if x1 > x0 else BACKWARD)
    # the line x = kλ lies between the two positions (to rounding), and f places it there
    eps = 1e-14 * max(abs(x0), abs(x1), lam)
    assert min(x0, x1) - eps <= k * lam <= max(x0, x1) + eps
    assert f == (k * lam - x0) / (x1 - x0)
    assert k == math.floor((x1 if d == FORWARD else x0) / lam)


@settings(max_examples=500)
@given(theta=st.floats(-1e6, 1e6, allow_nan=False))
@example(theta=math.pi)
@example(theta=-math.pi)
@example(theta=3 * math.pi)
def test_wrap_angle_is_in_minus_pi_pi_and_numpy_agrees(theta):
    w = wrap_angle(theta)
    assert -math.pi < w <= math.pi
    assert math.isclose(math.cos(w), math.cos(theta), abs_tol=1e-9) and math.isclose(math.sin(w), math.sin(theta),
                                                                                      abs_tol=1e-9)
    assert wrap_angles(np.array([theta]))[0] == w
