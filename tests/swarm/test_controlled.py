"""Swarms under a controller: the single robot's controller path bit for bit, the built-in swarm, refusals."""

import math
from pathlib import Path

import numpy as np
import pytest

import wallchaos as wc
from wallchaos import config
from wallchaos.integrate.rk4 import RunStopped
from wallchaos.model.params import ParameterError
from wallchaos.swarm import build_setup
from wallchaos.swarm.lyapunov import setup_lyapunov

EXAMPLES = Path(__file__).resolve().parent.parent / "controller_examples.py"
FIELDS = ("x", "y", "theta", "theta_unwrapped", "s", "seen", "kind", "segment", "overlaps")


def ctl(name):
    return f"{EXAMPLES}:{name}"


@pytest.mark.parametrize("law, law_params, memory, every", [
    (ctl("linear_copy"), None, (), 1),
    (ctl("pi_law"), {"ki": 0.3}, ("z",), 1),
    ("pid", {"kp": 1.3, "ki": 0.2}, ("q", "z"), 3),   # continuous memory; the last state on the grid
    ("dead_band", None, ("mode",), 1),                # discrete memory changed by update
    (ctl("moded"), None, ("n", "mode"), 4),            # update each step, recorded every 4th
])
def test_one_robot_is_the_single_robot_controller_path(law, law_params, memory, every):
    kw = dict(phi=0.75 * math.pi, theta0=0.3, steps=1200, law=law, law_params=law_params, every=every)
    ref = wc.simulate("square", x0=1.0, y0=-2.0, **kw)
    ds = wc.swarm("square", n=1, x0=[1.0], y0=[-2.0], **kw)
    assert np.array_equal(ds["t"].values, ref["t"].values)
    for k in ("x", "y", "theta", "theta_unwrapped", "s", "segment") + memory:
        assert np.array_equal(ds[k].values[:, 0], ref[k].values), k
    assert all(ds[k].dims == ("t", "robot") for k in memory)
    assert ds.attrs["controller"] == ref.attrs["controller"] and ds.attrs["law_params"] == ref.attrs["law_params"]
    assert float(ds["x_final"][0]) == float(ref["x"][-1])  # 1200 steps: the last state is on every grid


def test_robots_out_of_range_are_single_robots_with_their_own_parameters():
    n = 4
    kp = [0.8, 1.0, 1.25, 1.5]
    ds = wc.swarm("sawtooth", n=n, periods=3 * n, phi=19 * math.pi / 64, y0=-2.0, steps=800, law="pid",
                  law_params={"kp": kp, "ki": 0.05})
    assert (ds["seen"].values < 0).all()
    assert ds.attrs["law_params"].startswith('{"kp": [0.8, 1.0, 1.25, 1.5]')
    runs = []
    for i in range(n):
        ref = wc.simulate("sawtooth", phi=19 * math.pi / 64, x0=float(ds["x0"][i]), y0=-2.0, steps=800, law="pid",
                          law_params={"kp": kp[i], "ki": 0.05})
        for k in ("x", "y", "theta", "s", "q", "z"):
            assert np.array_equal(ds[k].values[:, i], ref[k].values), (i, k)
        runs.append(ref["y"].values)
    assert not np.array_equal(runs[0], runs[-1])  # the per-robot gains do differ


@pytest.mark.parametrize("repulsion", [None, 2.0])
def test_linear_copy_is_the_built_in_swarm(repulsion):
    # Eight heterogeneous robots crowded on two periods of the square: they see each other.
    rng = np.random.default_rng(8)
    kw = dict(n=8, periods=2, phi=list(rng.uniform(0.2, 1.0, 8) * math.pi), R=list(rng.uniform(2.5, 4.0, 8)),
              r=list(rng.uniform(1.0, 2.4, 8)), radius=list(rng.uniform(0.0, 0.6, 8)), placement="random", seed=1,
              steps=1500, repulsion=repulsion)
    a = wc.swarm("square", **kw)
    b = wc.swarm("square", law=ctl("linear_copy"), **kw)
    assert (a["seen"].values >= 0).any()
    for k in FIELDS + ("crossing_robot", "crossing_k", "crossing_t", "crossing_y", "crossing_theta", "direction",
                       "x_final", "y_final", "theta_final", "crossings"):
        assert np.array_equal(a[k].values, b[k].values), k
    assert a.attrs["control_law"] == "linear" and b.attrs["controller"] == "linear_copy"


def test_memory_named_like_a_variable_is_prefixed(tmp_path):
    path = tmp_path / "m.nc"
    got = wc.swarm("square", n=2, periods=2, phi=1.0, steps=30, law="dead_band",
                   law_params={"band_on": [0.5, 0.7]}, out=path)
    mem = wc.swarm("square", n=2, periods=2, phi=1.0, steps=30, law="dead_band", law_params={"band_on": [0.5, 0.7]})
    for k in FIELDS + ("mode",):
        assert np.array_equal(got[k].values, mem[k].values), k
    assert got["mode"].attrs["long_name"].startswith("controller 'dead_band'")
    got.close()


@pytest.mark.parametrize("kw, match", [
    (dict(law="pid", law_params={"kq": 1.0}), "kq"),
    (dict(law="pid", law_params={"kp": [1.0, 2.0]}), "law parameter kp .* n = 3"),
    (dict(law="linear", law_params={"k": 1.0}), "has no parameters"),
    (dict(law="braitenberg"), "reads 2 sensor"),
    (dict(law="no_such_law"), "unknown control law"),
    (dict(law=f"{EXAMPLES}:missing"), "missing"),
])
def test_bad_controller_input_is_refused_by_name(kw, match):
    with pytest.raises(ParameterError, match=match):
        wc.swarm("square", n=3, periods=2, phi=1.0, steps=5, **kw)


def test_swarm_exponent_refuses_a_controller():
    setup = build_setup("square", n=2, periods=2, phi=1.0, steps=50, law="pid")
    with pytest.raises(ParameterError, match="built-in laws only"):
        setup_lyapunov(setup)


@pytest.mark.parametrize("law", ["blows_up", "update_blows_up"])
@pytest.mark.parametrize("chunk_values", [None, 200])
def test_a_nan_mid_run_stops_the_swarm_naming_time_robot_and_state(law, chunk_values, monkeypatch):
    # Robot 1's controller fails at t = 5 (ω NaN at stage 4 of step 49, or its update at the state t = 5
    # makes its memory NaN): the swarm stops at t = 4.9, every robot at its last finite state.
    if chunk_values:  # 4 robots: chunks of 50 steps, so the failing update is the end of the first chunk's
        monkeypatch.setattr(config, "SWARM_RECORD_VALUES", chunk_values)
    kw = dict(phi=0.5, steps=300, law=ctl(law))
    t_bad = [1e9, 5.0, 1e9, 1e9]
    with pytest.warns(RunStopped, match=r"swarm stopped at t = 4\.9 .*robot 1's state became non-finite, \[.*nan"):
        ds = wc.swarm("square", n=4, periods=12, y0=-2.0, law_params={"t_bad": t_bad}, **kw)
    assert ds.attrs["stopped_at"] == pytest.approx(4.9) and ds.attrs["stopped_robot"] == 1
    assert ds["t"].values[-1] == pytest.approx(4.9) and ds.sizes["t"] == 50
    for k in FIELDS:
        assert np.isfinite(ds[k].values).all(), k
    assert np.isfinite(ds["x_final"].values).all() and (ds["crossing_t"].values <= 4.9 + 1e-12).all()
    # Robots out of range: robot 1 is the single robot, which stops at the same state.
    with pytest.warns(RunStopped):
        ref = wc.simulate("square", x0=float(ds["x0"][1]), y0=-2.0, law_params={"t_bad": 5.0}, **kw)
    for k in ("x", "y", "theta", "s"):
        assert np.array_equal(ds[k].values[:, 1], ref[k].values), k
    assert float(ds["x_final"][1]) == float(ref["x"][-1])
    # The robot is named by its index whatever the order it is given in (old robot 1 is now 3).
    order = [2, 3, 0, 1]
    with pytest.warns(RunStopped, match="robot 3's state"):
        ds2 = wc.swarm("square", n=4, periods=12, y0=-2.0, x0=list(ds["x0"].values[order]),
                       law_params={"t_bad": [t_bad[i] for i in order]}, **kw)
    assert ds2.attrs["stopped_robot"] == 3
    for k in FIELDS:
        assert np.array_equal(ds2[k].values, ds[k].values[:, order]), k
