"""The two "same attractor" rules: section clouds (basins, jumps) and a diagram column's value sets."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import naive_figures
from wallchaos import config
from wallchaos.measures import attractors as A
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
        A.match_attractors([fp1], attractor_tol=0.0)


def test_attractor_groups():
    runs = np.array([
        [1.0, 1.0, 1.0],            # fixed point at 1
        [1.0 + 1e-4, 1.0, np.nan],  # the same
        [5.0, 5.5, 6.0],            # a band
        [5.1, 5.9, 5.6],            # the same band, sampled differently
        [np.nan, np.nan, np.nan],   # no crossings
    ])
    np.testing.assert_array_equal(A.attractor_groups(runs), [0, 0, 1, 1, -1])


def _naive_groups(runs, abs_tol, rel_tol, circular=False):
    """Single linkage by plain loops: repeat joining any two groups with a close pair until none is left."""
    rows = [[x for x in r if not math.isnan(x)] for r in runs]
    spread = [max(r) - min(r) if r else 0.0 for r in rows]
    group = list(range(len(rows)))
    changed = True
    while changed:
        changed = False
        for i in range(len(rows)):
            for j in range(len(rows)):
                if rows[i] and rows[j] and group[i] != group[j] and naive_figures.hausdorff(
                        rows[i], rows[j], circular) <= abs_tol + rel_tol * max(spread[i], spread[j]):
                    old, new = max(group[i], group[j]), min(group[i], group[j])
                    group = [new if g == old else g for g in group]
                    changed = True
    labels, seen = [], {}
    for i, r in enumerate(rows):
        labels.append(seen.setdefault(group[i], len(seen)) if r else -1)
    return labels


@given(st.lists(st.lists(st.sampled_from([0.0, 0.0005, 0.5, 1.0, 1.2, 3.0]) | st.floats(-4, 4), max_size=6),
                min_size=1, max_size=7), st.booleans())
def test_attractor_groups_match_single_linkage_by_loops(rows, circular):
    runs = np.full((len(rows), 6), np.nan)
    for i, r in enumerate(rows):
        runs[i, :len(r)] = r
    got = A.attractor_groups(runs, circular, config.ATTRACTOR_ABS, config.ATTRACTOR_REL)
    assert list(got) == _naive_groups(runs, config.ATTRACTOR_ABS, config.ATTRACTOR_REL, circular)


def test_attractor_groups_chain_transitively():
    """Single linkage: a ~ b and b ~ c put a and c together even when a and c are far apart."""
    runs = np.array([[0.0], [0.0009], [0.0018], [0.0027]])
    assert list(A.attractor_groups(runs, attractor_abs=1e-3, attractor_rel=0.0)) == [0, 0, 0, 0]
    assert list(A.attractor_groups(runs, attractor_abs=5e-4, attractor_rel=0.0)) == [0, 1, 2, 3]


def test_thin_keeps_finite_rows_evenly():
    c = np.column_stack([np.arange(1000.0), np.arange(1000.0)])
    c[3] = np.nan
    t = A.thin(c, n=11)
    assert t.shape == (11, 2) and np.isfinite(t).all()
    assert t[0, 0] == 0.0 and t[-1, 0] == 999.0
    assert A.thin([[1.0, 2.0], [np.nan, 0.0]]).shape == (1, 2)


def test_cloud_spacing_of_a_periodic_orbit_is_zero_and_of_a_grid_its_step():
    orbit = np.array([[1.0, 0.5], [2.0, -0.5]] * 20)
    assert A.cloud_spacing(orbit) == 0.0
    g = np.column_stack([np.linspace(0, 1, 11), np.zeros(11)])
    assert A.cloud_spacing(g, angular=None) == pytest.approx(0.1)
    assert A.cloud_spacing([[0.0, 0.0]]) == 0.0


def test_same_attractor_needs_the_same_direction_and_with_by_regime_the_same_period():
    fp = _sig(FIXED_POINT, 1, np.tile([[-4.0, 0.1]], (30, 1)))
    assert A.same_attractor(fp, fp)
    assert not A.same_attractor(fp, _sig(FIXED_POINT, 1, np.tile([[-4.0, 0.1]], (30, 1)), direction=-1))
    p2 = _sig(PERIODIC, 2, np.tile([[-4.0, 0.1]], (30, 1)))
    assert not A.same_attractor(fp, p2) and A.same_attractor(fp, p2, by_regime=False)
    # The tolerance is what decides: 0.05 apart matches at 0.1, not at 0.01.
    near = _sig(FIXED_POINT, 1, np.tile([[-3.95, 0.1]], (30, 1)))
    assert A.same_attractor(fp, near) and not A.same_attractor(fp, near, attractor_tol=0.01)


def test_a_run_joins_the_first_representative_it_matches():
    """Greedy, in run order: a run between two attractors joins the one founded first."""
    a = _sig(FIXED_POINT, 1, np.tile([[0.0, 0.0]], (10, 1)))
    b = _sig(FIXED_POINT, 1, np.tile([[0.15, 0.0]], (10, 1)))
    mid = _sig(FIXED_POINT, 1, np.tile([[0.075, 0.0]], (10, 1)))
    labels, reps = A.match_attractors([a, b, mid], attractor_tol=0.1)
    assert list(labels) == [0, 1, 0] and reps == [a, b]
    labels, _ = A.match_attractors([b, a, mid], attractor_tol=0.1)
    assert list(labels) == [0, 1, 0]
