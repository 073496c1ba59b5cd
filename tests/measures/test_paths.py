"""Path data: x mod λ, the run's section, r sweeps, Poincaré plots, attractors, walls."""

import math

import numpy as np
import pytest

import wallchaos as wc
from wallchaos.measures import attractor_paths, poincare, r_sweep, trajectory, wall_profiles
from wallchaos.model.params import ParameterError


def test_trajectory_adds_x_mod_section_and_wall():
    ds = trajectory("sawtooth", phi="19/64pi", y0=-2.0, t_max=200, transient=0.25)
    ref = wc.simulate("sawtooth", phi="19/64pi", y0=-2.0, t_max=200)
    np.testing.assert_array_equal(ds["x"].values, ref["x"].values)
    np.testing.assert_array_equal(ds["x_mod"].values, np.mod(ref["x"].values, 10.0))
    sec = wc.section("sawtooth", phi="19/64pi", y0=-2.0, t_max=200)
    np.testing.assert_array_equal(ds["sec_y"].values, sec["y"].values)
    assert ds["settled"].values[0] == 0 and ds["settled"].values[-1] == 1
    assert ds["settled"].values.sum() == (ds["t"].values >= 50).sum()
    assert ds["wall_x"].values.min() <= ds["x"].values.min() and ds["wall_period_x"].values.max() == 10.0


def test_late_measures_on_the_flat_wall_equilibrium():
    ds = trajectory("flat", phi=1.0, y0=-3.0, t_max=100, transient=0.5)
    assert float(ds["late_x_speed"]) == pytest.approx(1.0) and abs(float(ds["late_turn_rate"])) < 1e-12
    assert float(ds["late_mean_s"]) == pytest.approx(3.0) and float(ds["late_near_r"]) == 1.0


def test_r_sweep_and_its_extremes():
    ds = r_sweep("sawtooth", phi=math.pi / 64, r=[4.0, 2.0, 0.0], t_max=100, transient=0.3)
    np.testing.assert_array_equal(ds["r"].values, [4.0, 2.0, 0.0])
    assert ds["x"].dims == ("r", "t")
    assert ds["turn_max"].values[0] <= 0 and ds["turn_min"].values[2] >= 0  # r = R never left, r = 0 never right
    with pytest.raises(ParameterError, match=r"r must be in \[0, R\]"):
        r_sweep("sawtooth", phi=1.0, r=[5.0], steps=10)
    with pytest.raises(ParameterError, match="at least one set point"):
        r_sweep("sawtooth", phi=1.0, r=[], steps=10)


def test_poincare_data():
    ds = poincare("square", phi=[math.pi / 2, "3pi/4"], y0=[-2.0, -3.0], t_max=200)
    assert ds["y"].dims == ("phi", "y0", "point") and ds["group"].dims == ("phi", "y0")
    np.testing.assert_allclose(ds["phi"].values, [math.pi / 2, 3 * math.pi / 4])
    assert (ds["n_groups"].values >= 1).all()


def test_attractor_paths():
    ds = attractor_paths("square", phi="49/64pi", y0=[-2.0, -4.0], t_max=100, stride=2)
    assert ds["x_mod"].dims == ("phi", "y0", "t") and ds.sizes["t"] == 351
    assert (ds["x_mod"].values >= 0).all() and (ds["x_mod"].values < 10).all()
    assert ds["t"].values[0] == pytest.approx(30.0)
    with pytest.raises(ParameterError, match="not periodic"):
        attractor_paths(wc.walls.polyline([(0, 0), (10, 0)]), phi=1.0, t_max=10)
    with pytest.raises(ParameterError, match="stride must be a positive integer"):
        attractor_paths("square", phi=1.0, t_max=10, stride=0)


def test_wall_profiles():
    ds = wall_profiles(["square", "sawtooth"], periods=1.5)
    assert list(ds["wall"].values) == ["square", "sawtooth"]
    x = ds["x"].values
    assert np.nanmin(x) == 0 and np.nanmax(x) == 15
    with pytest.raises(ParameterError, match="unknown wall 'zigzag'"):
        wall_profiles(["zigzag"])
    with pytest.raises(ParameterError, match="periods must be > 0"):
        wall_profiles(periods=0)
