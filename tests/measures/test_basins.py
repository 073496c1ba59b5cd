"""Attractor matching and basins of attraction."""


import numpy as np
import pytest
import xarray as xr

from wallchaos.measures.basins import basins_of_attraction, write_basins
from wallchaos.model.params import ParameterError


def test_basins_on_the_triangle_near_three_quarters_pi():
    """The paper's triangle disconnect: two or more attractors share the (y0, θ0) plane."""
    y0 = np.linspace(-5, -1, 5)
    th = np.linspace(-0.8, 0.8, 5)
    b = basins_of_attraction("triangle", phi="3/4pi", y0=y0, theta0=th, t_max=2000)
    assert b["attractor"].dims == ("y0", "theta0") and b["attractor"].shape == (5, 5)
    n_att = b.sizes["attractor_id"]
    assert n_att >= 2
    labels = b["attractor"].values
    assert set(np.unique(labels[labels >= 0])) == set(range(n_att))
    np.testing.assert_allclose(b["attractor_fraction"].sum() + b.attrs["left_fraction"], 1.0)
    # Regression pin (the program's own output, docs/chaos.md, 'Basins of attraction'): the fixed
    # point near y = −4.125 that the regime map finds at this Φ is one of them.
    assert np.any((np.abs(b["attractor_y"].values + 4.125) < 0.05) & (b["attractor_period"].values == 1))


def test_write_basins(tmp_path):
    b = basins_of_attraction("square", phi=0.9, y0=[-3.0, -2.0], theta0=[0.0, 0.3], t_max=300)
    write_basins(b, tmp_path / "b.nc")
    write_basins(b, tmp_path / "b.csv")
    back = xr.open_dataset(tmp_path / "b.nc")
    np.testing.assert_array_equal(back["attractor"].values, b["attractor"].values)
    back.close()
    rows = (tmp_path / "b.csv").read_text().splitlines()
    assert rows[0] == "y0,theta0,attractor,regime,period" and len(rows) == 5


@pytest.mark.parametrize("kw, pattern", [
    (dict(phi=0.0), r"phi must be in \(0, pi\]"),
    (dict(phi=1.0, attractor_tol=0.0), "attractor_tol must be > 0"),
    (dict(phi=1.0, y0=[]), "non-empty"),
])
def test_validation(kw, pattern):
    with pytest.raises(ParameterError, match=pattern):
        basins_of_attraction("square", t_max=100, **kw)
