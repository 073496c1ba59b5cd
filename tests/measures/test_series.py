"""Measures of section values: the vectorised functions against plain-Python twins."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import naive_figures
from wallchaos import config
from wallchaos.measures import series as measures

TOL = config.DISTINCT_TOL


# Values on a coarse grid so that clusters, exact repeats and near-ties all occur.
grid_values = st.lists(st.integers(-40, 40).map(lambda k: k * 0.25) | st.floats(-10, 10, allow_nan=False),
                       min_size=0, max_size=30)
angle_values = st.lists(st.floats(-math.pi, math.pi, allow_nan=False) | st.sampled_from([math.pi, -math.pi + 1e-9]),
                        min_size=0, max_size=30)


@given(st.lists(grid_values, min_size=1, max_size=4), st.sampled_from([TOL, 0.1, 0.3]))
def test_distinct_count_matches_naive(rows, tol):
    arr = naive_figures.padded(rows, 31)
    got = measures.distinct_count(arr, tol)
    assert list(got) == [naive_figures.distinct_count(r, tol) for r in rows]


@given(st.lists(angle_values, min_size=1, max_size=4), st.sampled_from([TOL, 0.05]))
def test_distinct_count_circular_matches_naive(rows, tol):
    arr = naive_figures.padded(rows, 31)
    got = measures.distinct_count(arr, tol, circular=True)
    assert list(got) == [naive_figures.distinct_count(r, tol, circular=True) for r in rows]


@given(grid_values, grid_values)
def test_hausdorff_matches_naive(a, b):
    got = measures.hausdorff(np.array(a + [np.nan]), np.array(b))
    ref = naive_figures.hausdorff(a, b)
    assert (math.isnan(got) and math.isnan(ref)) or got == pytest.approx(ref, abs=1e-12)


@given(angle_values, angle_values)
def test_hausdorff_circular_matches_naive(a, b):
    circular = True
    got = measures.hausdorff(np.array(a + [np.nan]), np.array(b), circular)
    ref = naive_figures.hausdorff(a, b, circular)
    if math.isnan(ref):
        assert math.isnan(got)
    else:
        assert got == pytest.approx(ref, abs=1e-12)


def test_hausdorff_wraps_angles():
    assert measures.hausdorff([math.pi - 0.01], [-math.pi + 0.01], circular=True) == pytest.approx(0.02)
    assert measures.hausdorff([math.pi - 0.01], [-math.pi + 0.01]) == pytest.approx(2 * math.pi - 0.02)


def test_spread_and_counts_with_padding():
    arr = np.array([[1.0, 4.0, np.nan], [np.nan, np.nan, np.nan], [2.0, 2.0, 2.0]])
    np.testing.assert_array_equal(measures.finite_count(arr), [2, 0, 3])
    sp = measures.spread(arr)
    assert sp[0] == 3.0 and math.isnan(sp[1]) and sp[2] == 0.0
    assert list(measures.band_count(np.array([[0.0, 0.01, 1.0, 1.005, 3.0]]), band_gap=0.1)) == [3]


def test_settling_ratio_tells_converging_from_settled():
    t = np.arange(200)
    converging = 1 + np.exp(-t / 20.0) * np.cos(t)
    settled = np.sin(1.7 * t)
    arr = np.stack([converging, settled, np.full(200, 2.0)])
    r = measures.settling_ratio(arr)
    assert r[0] < 0.01 and 0.9 < r[1] < 1.1 and math.isnan(r[2])
