"""Order parameters of a swarm: platoons against all pairs, and the per-time measures on known cases."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import naive_swarm_order
import wallchaos as wc
from wallchaos.model.params import ParameterError
from wallchaos.swarm.order import ORDER_PARAMETERS, clusters, order_parameters

coord = st.floats(-30.0, 30.0, allow_nan=False)


@st.composite
def frames(draw):
    n = draw(st.integers(1, 14))
    ring = draw(st.booleans())
    L = draw(st.sampled_from([20.0, 30.0, 45.5])) if ring else 0.0
    grid = draw(st.booleans())  # integer positions: exact ties at the link distance
    if grid:
        x = [float(draw(st.integers(-12, 12))) for _ in range(n)]
        y = [float(draw(st.integers(-4, 4))) for _ in range(n)]
        R = [float(draw(st.sampled_from([2.0, 3.0, 4.0]))) for _ in range(n)]
        rho = [float(draw(st.sampled_from([0.0, 1.0]))) for _ in range(n)]
    else:
        x = [draw(coord) for _ in range(n)]
        y = [draw(st.floats(-6.0, 0.0)) for _ in range(n)]
        R = [draw(st.floats(0.5, 4.0)) for _ in range(n)]
        rho = [draw(st.floats(0.0, 0.8)) for _ in range(n)]
    return x, y, R, rho, L


@settings(max_examples=300, deadline=None)
@given(frames())
def test_clusters_match_all_pairs(frame):
    x, y, R, rho, L = frame
    count, labels = clusters(x, y, R, rho, L)
    want_count, want = naive_swarm_order.clusters(x, y, R, rho, L)
    assert count == want_count
    assert list(labels) == want


def test_clusters_degenerate():
    # one robot; all robots at one point; a chain that closes only across the ring's seam
    assert clusters([1.0], [0.0], [4.0], [0.0], 10.0)[0] == 1
    assert clusters([2.0] * 5, [-1.0] * 5, [1.0] * 5, [0.0] * 5)[0] == 1
    x = [1.0, 5.0, 9.0, 13.0, 17.0]
    assert clusters(x, [0.0] * 5, [4.0] * 5, [0.0] * 5, 0.0)[0] == 1
    assert clusters(x, [0.0] * 5, [3.9] * 5, [0.0] * 5, 0.0)[0] == 5
    assert clusters([0.5, 19.5], [0.0, 0.0], [1.5, 1.5], [0.0, 0.0], 20.0)[0] == 1
    assert clusters([0.5, 19.5], [0.0, 0.0], [1.5, 1.5], [0.0, 0.0], 0.0)[0] == 2


def test_order_parameters_of_a_run():
    ds = wc.swarm("square", n=8, periods=2, phi=0.75 * math.pi, t_max=60, every=5, placement="random", seed=3)
    op = order_parameters(ds, transient=0.0)
    assert set(ORDER_PARAMETERS) <= set(op.data_vars)
    assert op.sizes["t"] == ds.sizes["t"]
    # every frame's platoons against all pairs, and the size histogram against the counts
    for f in range(0, ds.sizes["t"], 4):
        fr = ds.isel(t=f)
        want, _ = naive_swarm_order.clusters(list(fr.x.values), list(fr.y.values), list(ds.R.values),
                                             list(ds.radius.values), ds.attrs["ring_length"])
        assert int(op.clusters[f]) == want
    assert int((op.cluster_size * op["size"]).sum()) == 8 * ds.sizes["t"]
    assert int(op.cluster_size.sum()) == int(op.clusters.sum())
    np.testing.assert_allclose(op.robot_readings, (ds.seen >= 0).mean("robot"))
    assert ((op.polarisation >= 0) & (op.polarisation <= 1 + 1e-12)).all()
    assert op.attrs["mean_clusters"] == pytest.approx(float(op.clusters.mean()))


def test_order_parameters_known_values():
    # evenly spaced, all heading forwards at t = 0: spacing CV 0, polarisation 1, no one backwards
    ds = wc.swarm("flat", n=6, periods=6, phi=0.5 * math.pi, steps=2, placement="even", theta0=0.0)
    op = order_parameters(ds.isel(t=[0]), transient=0.0)
    assert float(op.spacing_cv[0]) == pytest.approx(0.0, abs=1e-12)
    assert float(op.polarisation[0]) == pytest.approx(1.0)
    assert float(op.backwards[0]) == 0.0
    # all facing backwards
    ds = wc.swarm("flat", n=4, periods=4, phi=0.5 * math.pi, steps=2, theta0=math.pi)
    assert float(order_parameters(ds.isel(t=[0]), transient=0.0).backwards[0]) == 1.0


def test_order_parameters_refuses_other_data():
    ds = wc.swarm("square", n=2, periods=1, phi=0.75 * math.pi, steps=5)
    with pytest.raises(ParameterError, match="transient"):
        order_parameters(ds, transient=1.0)
    with pytest.raises(ParameterError, match="missing"):
        order_parameters(ds.drop_vars("seen"))
