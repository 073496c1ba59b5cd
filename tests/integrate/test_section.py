"""The Poincaré section of one run: the kernel's crossings against the naive section of the same trajectory."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import naive
import wallchaos as wc
from conftest import WALL_NAMES


def _naive_section(wall, lam, **run):
    ds = wc.simulate(wall, **run)
    rows = list(zip(ds["t"].values, ds["x"].values, ds["y"].values, ds["theta_unwrapped"].values, ds["s"].values))
    return naive.section(rows, lam)


def _check(wall, section_period=None, **run):
    sec = wc.section(wall, section_period=section_period, **run)
    ref = _naive_section(wall, section_period or wc.get_wall(wall).period, **run)
    assert sec.sizes["crossing"] == len(ref)
    if ref:
        ref = np.array(ref)
        # The same trajectory and MODEL.md's formulas in the same order: equal to the bit.
        np.testing.assert_array_equal(sec["k"].values, ref[:, 0])
        np.testing.assert_array_equal(sec["direction"].values, ref[:, 4])
        for j, name in ((1, "t"), (2, "y"), (3, "theta")):
            np.testing.assert_array_equal(sec[name].values, ref[:, j])
    return sec


@settings(max_examples=25, deadline=None)
@given(name=st.sampled_from(WALL_NAMES), phi=st.floats(0.05, math.pi), y0=st.floats(-5.0, -0.5),
       theta0=st.floats(-math.pi, math.pi), x0=st.sampled_from([0.0, 10.0, -10.0, 3.7, 1e-300]))
def test_section_matches_naive_section_of_the_trajectory(name, phi, y0, theta0, x0):
    _check(name, phi=phi, x0=x0, y0=y0, theta0=theta0, steps=600)


@pytest.mark.parametrize("run", [
    dict(wall="sawtooth", phi=15 / 16 * math.pi, y0=-2.0, steps=3000),   # forward and backward crossings
    dict(wall="flat", phi=1.0, y0=-50.0, theta0=math.pi, r=4.0, steps=1000, x0=0.0),  # backward from x = 0
    dict(wall="square", phi=1.0, y0=-2.0, x0=10.0, steps=500),            # starts exactly on x = λ
    dict(wall="square", phi=1.0, y0=-2.0, steps=500, section_period=2.5),  # lines closer than the period
])
def test_section_matches_naive_section_degenerate(run):
    sec = _check(run.pop("wall"), **run)
    assert sec.sizes["crossing"] > 0


def test_backward_robot_has_only_backward_crossings():
    # Heading −x far from any wall the robot circles; aimed along −x with r = R it
    # never turns left and drives straight backwards: only backward crossings.
    sec = wc.section("flat", phi=1.0, y0=-50.0, theta0=math.pi, r=4.0, t_max=100)
    assert sec.sizes["crossing"] == 10
    assert (sec["direction"].values == -1).all()
    np.testing.assert_array_equal(sec["k"].values, -np.arange(10))
    np.testing.assert_allclose(sec["t"].values, 10.0 * np.arange(10), atol=1e-9)
    assert wc.forward(sec).sizes["crossing"] == 0 and wc.backward(sec).sizes["crossing"] == 10


