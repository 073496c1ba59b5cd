"""run_grid: the keywords become a spec, the spec runs through the engine; defaults from model.params."""

import numpy as np

import wallchaos.sweep as sw
from wallchaos.model.params import DEFAULTS, T_MAX, TRANSIENT
from wallchaos.sweep.api import run_grid


def test_the_package_exports_the_api_run_grid():
    assert sw.run_grid is run_grid


def test_fixed_parameters_default_to_the_model_and_are_in_the_attributes():
    ds = run_grid("square", axes={"phi": [0.5, 1.0]}, steps=50)
    for name in ("x0", "y0", "theta0", "v", "alpha", "R", "r", "dt"):
        assert ds.attrs[name] == DEFAULTS[name], name
    assert ds.attrs["transient"] == TRANSIENT and ds.attrs["steps"] == 50
    assert list(ds.data_vars)[:2] == ["y", "theta"]


def test_a_grid_equals_its_runs_one_by_one():
    phis = [0.4, 2.9]
    whole = run_grid("triangle", axes={"phi": phis}, t_max=T_MAX / 10, records=("final",))
    for i, phi in enumerate(phis):
        one = run_grid("triangle", axes={"phi": [phi]}, t_max=T_MAX / 10, records=("final",))
        assert np.array_equal(whole["x_final"].values[i:i + 1], one["x_final"].values)
