import math

import numpy as np
import pytest

import wallchaos as wc
from wallchaos.model.params import ParameterError
from wallchaos.sweep import run_grid


def test_grid_matches_single_sections_after_transient():
    phis = np.pi * np.array([0.25, 0.5, 15 / 16])
    ds = run_grid("sawtooth", axes={"phi": phis, "y0": [-1.0, -3.0]}, t_max=600, transient=0.3)
    assert ds["y"].dims == ("phi", "y0", "point")
    for i, phi in enumerate(phis):
        for j, y0 in enumerate((-1.0, -3.0)):
            sec = wc.section("sawtooth", phi=phi, y0=y0, t_max=600)
            fwd = wc.forward(sec)["y"].values
            assert ds["n_forward"].values[i, j] == len(fwd)
            kept = fwd[int(math.ceil(0.3 * len(fwd) - 1e-9)):]
            got = ds["y"].values[i, j]
            np.testing.assert_array_equal(got[~np.isnan(got)], kept)
            assert ds["n_backward"].values[i, j] == wc.backward(sec).sizes["crossing"]


def test_backward_runs_are_visible_not_dropped():
    ds = run_grid("flat", axes={"theta0": [0.0, math.pi]}, fixed={"phi": 1.0, "y0": -50.0, "r": 4.0}, t_max=205)
    assert list(ds["n_forward"].values) == [20, 0]
    assert list(ds["n_backward"].values) == [0, 21]  # k = 0, −1, ..., −20
    assert np.isnan(ds["y"].values[1]).all() and (~np.isnan(ds["y_back"].values[1, :14])).all()


@pytest.mark.parametrize("kw, pattern", [
    (dict(axes={"gain": [1.0]}, fixed={"phi": 1.0}), "unknown grid parameter 'gain'"),
    (dict(axes={"phi": []}), "non-empty"),
    (dict(axes={"phi": [1.0]}, fixed={"phi": 1.0}), "both an axis and fixed"),
    (dict(axes={"y0": [-1.0]}), "phi must be given"),
    (dict(axes={"phi": [1.0, 5.0]}), r"phi must be in \(0, pi\]"),
    (dict(axes={"phi": [1.0]}, transient=1.0), r"transient must be in \[0, 1\)"),
])
def test_grid_validation(kw, pattern):
    with pytest.raises(ParameterError, match=pattern):
        run_grid("square", steps=10, **kw)
