"""Bifurcation data: the Φ grid, the paper's protocol, backward runs, measures and density."""

import math

import numpy as np
import pytest

import wallchaos as wc
from wallchaos.measures import phi_grid
from wallchaos.model.params import PAPER_Y0
from wallchaos.measures import bifurcation
from wallchaos.measures.bifurcation import MOTION_BACKWARD, MOTION_FORWARD
from wallchaos.model.params import ParameterError


def test_phi_grid_default_is_k_pi_over_n():
    g = phi_grid(512)
    assert g.size == 512 and g[-1] == math.pi
    np.testing.assert_array_equal(g, math.pi * np.arange(1, 513) / 512)
    assert 19 * math.pi / 64 in set(g)  # the paper's values are grid points exactly
    np.testing.assert_allclose(phi_grid(5, "pi/4", "3pi/4"), np.linspace(math.pi / 4, 3 * math.pi / 4, 5))
    assert phi_grid(1, "pi/2", "pi/2")[0] == pytest.approx(math.pi / 2)


@pytest.mark.parametrize("args, pattern", [
    ((0,), "phi_count must be a positive integer"),
    ((4, 0.0, 1.0), r"phi_min must be in \(0, pi\]"),
    ((4, 1.0, 4.0), r"phi_max must be in \(0, pi\]"),
    ((4, 2.0, 1.0), "phi_max must be >= phi_min"),
    ((4, 1.0, 1.0), "needs phi_max > phi_min"),
    ((4, "banana", None), "phi must be a number of radians"),
])
def test_phi_grid_refuses(args, pattern):
    with pytest.raises(ParameterError, match=pattern):
        phi_grid(*args)


@pytest.fixture(scope="module")
def small():
    return bifurcation("sawtooth", phi=[math.pi / 4, 0.5 * math.pi, 15 * math.pi / 16], y0=[-1.0, -3.0], t_max=400)


def test_values_are_the_forward_section_after_the_transient(small):
    assert small["y"].dims == ("phi", "y0", "point") and "theta" not in small
    for i, phi in enumerate(small["phi"].values):
        for j, y0 in enumerate(small["y0"].values):
            fwd = wc.forward(wc.section("sawtooth", phi=phi, y0=y0, t_max=400))["y"].values
            kept = fwd[math.ceil(0.3 * len(fwd) - 1e-9):]
            got = small["y"].values[i, j]
            np.testing.assert_array_equal(got[np.isfinite(got)], kept)
            assert small["n_kept"].values[i, j] == kept.size


def test_parameters_recorded(small):
    a = small.attrs
    assert a["value"] == "y" and a["direction"] == "forward" and a["t_max"] == 400 and a["transient"] == 0.3
    assert a["steps"] == 4000 and a["R"] == 4 and a["wall"] == "sawtooth" and a["y0_values"] == [-1.0, -3.0]


def test_density_is_normalised_per_column(small):
    d = small["density"].values
    assert d.shape == (3, small.sizes["bin"]) and small.sizes["bin_edge"] == small.sizes["bin"] + 1
    np.testing.assert_allclose(d.max(axis=1), 1.0)
    assert small.sizes["phi_edge"] == 4


def test_late_drift_matches_the_trajectory(small):
    i, j = 2, 0
    phi, y0 = small["phi"].values[i], small["y0"].values[j]
    sec = wc.section("sawtooth", phi=phi, y0=y0, t_max=400)
    t = sec["t"].values
    first = int(np.searchsorted(t, 0.3 * 400))
    x_end = float(wc.simulate("sawtooth", phi=phi, y0=y0, t_max=400)["x"].values[-1])
    expected = (x_end - sec["k"].values[first] * 10.0) / (400 - t[first])
    assert small["late_drift"].values[i, j] == pytest.approx(expected, rel=1e-12)


def test_backward_runs_are_visible_not_dropped():
    # Far from a flat wall with r = R the robot sees nothing and drives straight on: started
    # heading −x it crosses only backwards, and must show up as such.
    ds = bifurcation("flat", phi=[1.0], y0=[-50.0], theta0=math.pi, r=4.0, t_max=205)
    assert ds["n_forward"].values[0, 0] == 0 and ds["n_backward"].values[0, 0] == 21
    assert ds["motion"].values[0, 0] == MOTION_BACKWARD
    assert ds["n_backward_only"].values[0] == 1 and ds["n_drifting_back"].values[0] == 1
    assert ds["late_drift"].values[0, 0] == pytest.approx(-1.0)
    assert np.isfinite(ds["y_back"].values).sum() > 0 and not np.isfinite(ds["y"].values).any()
    back = bifurcation("flat", phi=[1.0], y0=[-50.0], theta0=math.pi, r=4.0, t_max=205, direction="backward")
    assert back.attrs["primary"] == "y_back" and back["n_kept"].values[0, 0] == 14
    assert back["period"].values[0, 0] == 1  # y = −50 at every crossing


def test_measures_of_known_columns():
    ds = bifurcation("flat", phi=[1.0, math.pi], y0=[-3.0, -2.5], t_max=300)
    # Φ = 1 from y0 = −3: the equilibrium at distance r, a fixed point (period 1).
    assert ds["period"].values[0, 0] == 1 and ds["n_distinct_run"].values[0, 0] == 1
    assert ds["spread_run"].values[0, 0] < 1e-12
    assert ds["motion"].values[0, 0] == MOTION_FORWARD and ds["n_groups"].values.min() >= 1
    assert math.isnan(ds["jump"].values[0]) and np.isfinite(ds["jump"].values[1])


def test_theta_diagram_and_color_options():
    ds = bifurcation("triangle", value="theta", phi_count=4, y0=PAPER_Y0[:2], t_max=200)
    assert "theta" in ds and "y" not in ds and ds.sizes["phi"] == 4
    assert (np.abs(ds["theta"].values[np.isfinite(ds["theta"].values)]) <= math.pi).all()
    assert ds["bin_edge"].values[0] == -math.pi and ds["bin_edge"].values[-1] == math.pi


@pytest.mark.parametrize("kw, pattern", [
    (dict(value="x"), "value must be one of y, theta"),
    (dict(direction="sideways"), "direction must be one of forward, backward"),
    (dict(y0=[]), "at least one initial height"),
    (dict(y0=[-1.0, -1.0]), "must be distinct"),
    (dict(y0=[float("nan")]), "y0 must be a finite number"),
    (dict(transient=1.0), r"transient must be in \[0, 1\)"),
    (dict(t_max=-1.0), "t_max must be > 0"),
    (dict(r=5.0), r"r must be in \[0, R\]"),
    (dict(bins=0), "bins must be a positive integer"),
])
def test_bifurcation_refuses_bad_input(kw, pattern):
    with pytest.raises(ParameterError, match=pattern):
        bifurcation("square", phi_count=2, t_max=kw.pop("t_max", 10.0), **kw)
