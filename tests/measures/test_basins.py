"""Attractor matching and basins of attraction."""

import math

import numpy as np
import pytest
import xarray as xr

from wallchaos.measures import attractors as A
from wallchaos.measures.basins import basins_of_attraction, write_basins
from wallchaos.measures.maps import logistic_series
from wallchaos.measures.periods import CHAOTIC, FIXED_POINT, LEFT, PERIODIC
from wallchaos.model.params import ParameterError


def _sig(code, period, cloud, direction=1):
    cloud = A.thin(cloud)
    return A.Signature(code, period, direction, cloud, A.cloud_spacing(cloud))


def _logistic_cloud(x0, n=200):
    s = logistic_series(4.0, n + 1, x0=x0)
    return np.column_stack([s[:-1], s[1:]])


def test_cloud_distance_basics():
    rng = np.random.default_rng(0)
    a = rng.normal(size=(50, 2))
    assert A.cloud_distance(a, a) == 0.0
    b = a + 0.3
    assert A.cloud_distance(a, b) == pytest.approx(A.cloud_distance(b, a))
    # θ (column 1) is compared wrapped: π − ε and −π + ε are 2ε apart.
    assert A.cloud_distance([[0.0, math.pi - 1e-3]], [[0.0, -math.pi + 1e-3]]) == pytest.approx(2e-3)
    assert A.cloud_distance([[0.0, math.pi - 1e-3]], [[0.0, -math.pi + 1e-3]], angular=None) > 6
    assert A.cloud_distance(a, np.zeros((0, 2))) == math.inf


def test_two_samples_of_one_chaotic_attractor_match():
    a, b = _sig(CHAOTIC, 0, _logistic_cloud(0.3)), _sig(CHAOTIC, 0, _logistic_cloud(0.71))
    assert A.same_attractor(a, b)
    # ... but not a period-2 orbit inside the same square.
    orbit = np.array([[0.5130, 0.7995], [0.7995, 0.5130]] * 50)
    assert not A.same_attractor(a, _sig(PERIODIC, 2, orbit), by_regime=False)


def test_match_attractors_labels():
    fp1 = _sig(FIXED_POINT, 1, np.tile([[-4.0, 0.1]], (30, 1)) + 1e-3)
    fp2 = _sig(FIXED_POINT, 1, np.tile([[-2.5, 0.3]], (30, 1)))
    chaos_a, chaos_b = _sig(CHAOTIC, 0, _logistic_cloud(0.3)), _sig(CHAOTIC, 0, _logistic_cloud(0.42))
    back = _sig(FIXED_POINT, 1, np.tile([[-4.0, 0.1]], (30, 1)), direction=-1)
    left = A.Signature(LEFT, 0, 0, np.zeros((0, 2)))
    labels, reps = A.match_attractors([fp1, chaos_a, left, fp2, chaos_b, fp1, back])
    assert list(labels) == [0, 1, -1, 2, 1, 0, 3]
    assert [r.regime for r in reps] == [FIXED_POINT, CHAOTIC, FIXED_POINT, FIXED_POINT]
    with pytest.raises(ParameterError, match="tol must be > 0"):
        A.match_attractors([fp1], tol=0.0)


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
    # The fixed point near y = −4.1 found by the regime map at this Φ is one of them.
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
    (dict(phi=1.0, tol=0.0), "tol must be > 0"),
    (dict(phi=1.0, y0=[]), "non-empty"),
])
def test_validation(kw, pattern):
    with pytest.raises(ParameterError, match=pattern):
        basins_of_attraction("square", t_max=100, **kw)
