"""A real robot's command under a controller: the engine's own first-stage law, its memory kept by the bridge."""

import json
import math

import numpy as np
import pytest

import wallchaos as wc
from wallchaos.hybrid import EmulatedRobot, LocalTransport, build_hybrid, differences, replay, run_hybrid
from wallchaos.hybrid.core import LIVE, STALE, Stepper
from wallchaos.hybrid.schema import encode
from wallchaos.model.params import ParameterError

RUN = dict(wall="square", phi="0.75pi", periods=3)
#: A user controller with both kinds of memory, an update and its own speed (a file, as a user writes one).
CAREFUL = '''
import math
from wallchaos import controller
from wallchaos.model.controllers import D_SPEED, P_CTL, S_MEM
from wallchaos.model.rows import P_SET, P_V


def _count_near(t, s, r, p):
    if r[0] < p[P_SET]:
        s[S_MEM + 1] += 1.0


@controller(params={"k": 0.8, "slow": 0.5}, memory=["z"], discrete=["near"], update=_count_near)
def careful(t, s, r, p, ds):
    """omega = k e + 0.1 z, z' = e; slower when something is near; counts the ticks it was too near."""
    e = r[0] - p[P_SET]
    ds[S_MEM] = e
    ds[D_SPEED] = p[P_V] * (1.0 - p[P_CTL + 1] * math.exp(-r[0]))
    return p[P_CTL] * e + 0.1 * s[S_MEM]
'''


@pytest.fixture(scope="module")
def careful(tmp_path_factory):
    path = tmp_path_factory.mktemp("ctl") / "careful.py"
    path.write_text(CAREFUL)
    return f"{path}:careful"


class Scripted:
    """A robot that reports given poses (tick by tick) and logs the commands it is sent."""

    def __init__(self, rid, xs, ys, ths):
        self.id, self.xs, self.ys, self.ths = rid, xs, ys, ths
        self.cmds = {}

    def register(self):
        return encode("register", id=self.id, stamp=0.0)

    def on_clock(self, msg):
        n = msg["tick"]
        return encode("pose", id=self.id, tick=n, stamp=0.0, x=float(self.xs[n]), y=float(self.ys[n]),
                      theta=float(self.ths[n]))

    def on_cmd(self, payload):
        m = json.loads(payload)
        self.cmds[m["tick"]] = (m["omega"], m["v"])


@pytest.mark.parametrize("law, law_params", [("pid", {"kp": [0.8, 1.0, 1.2, 1.4, 0.9, 1.3], "ki": 0.3}),
                                             ("dead_band", None), ("careful", {"k": [0.5, 0.9, 1.3, 0.7, 1.1, 0.6]})])
def test_commands_are_the_engines_first_stage_turn_rate(law, law_params, careful):
    law = careful if law == "careful" else law
    st = Stepper(build_hybrid(**RUN, virtual=4, real="a,b", steps=60, law=law, law_params=law_params))
    rng = np.random.default_rng(2)
    for n in range(60):
        poses = np.column_stack([rng.uniform(0, 30, 2), rng.uniform(-5, -0.5, 2), rng.uniform(-4, 4, 2)])
        moving = np.array([True, n % 3 != 0])
        res = st.tick(poses, moving)
        omega, v, cmds = st.outputs(res, moving)
        assert np.array_equal(omega, res.omega)  # ω: the engine's own, every robot, bit for bit
        # v: the speed the law set, which the engine drove the disc at (x' = v cos θ)
        K = st.buf["K"][0]
        assert np.allclose(K[:, 0], v * np.cos(res.state[:, 2]), rtol=1e-14, atol=1e-14)
        assert sorted(cmds) == [k for k in (0, 1) if moving[k]]
        for k, cmd in cmds.items():
            assert (cmd.omega, cmd.v) == (omega[4 + k], v[4 + k])
        if not moving[1]:
            assert v[5] == 0.0  # a held robot stands still: its law sees speed 0


@pytest.mark.parametrize("law, law_params, memory", [
    ("pid", {"kp": [0.8, 1.0, 1.2, 1.4, 0.9, 1.3], "ki": 0.3}, ("q", "z")),
    ("dead_band", {"band_on": [0.5, 0.7, 0.5, 0.7, 0.6, 0.4]}, ("mode",)),
    ("careful", {"k": [0.5, 0.9, 1.3, 0.7, 1.1, 0.6]}, ("z", "near")),
])
def test_real_robots_that_move_as_the_model_make_the_hybrid_the_pure_swarm(law, law_params, memory, careful):
    """Two of six robots real: reporting the poses the swarm engine gives them, they make every number the swarm's."""
    law = careful if law == "careful" else law
    steps = 300
    x0 = [1.0, 6.0, 11.5, 17.0, 22.0, 26.5]
    y0 = [-2.0, -2.4, -1.8, -2.2, -2.6, -2.0]
    th0 = [0.0, 0.3, -0.2, 0.1, 0.4, -0.3]
    pure = wc.swarm("square", n=6, periods=3, phi="0.75pi", x0=x0, y0=y0, theta0=th0, steps=steps, law=law,
                    law_params=law_params)
    robots = {rid: Scripted(rid, pure["x"].values[:, 4 + k], pure["y"].values[:, 4 + k],
                            pure["theta_unwrapped"].values[:, 4 + k]) for k, rid in enumerate(("a", "b"))}
    setup = build_hybrid(**RUN, virtual=4, real="a,b", x0=x0[:4], y0=y0[:4], theta0=th0[:4], placement="explicit",
                         steps=steps, law=law, law_params=law_params)
    ds = run_hybrid(setup, LocalTransport(robots))
    assert (ds["status"].values[:, 4:] == LIVE).all()
    assert (ds["seen"].values >= 0).any()  # they interact
    for k in ("x", "y", "s", "seen", "kind", "segment", "overlaps") + memory:
        assert np.array_equal(ds[k].values, pure[k].values[:steps]), k
    assert np.array_equal(ds["theta"].values, pure["theta_unwrapped"].values[:steps])
    assert (ds[memory[0]].values != ds[memory[0]].values[0]).any()  # the memory moves
    # each real robot was sent the command its controller computes at its reading and memory
    for k, robot in enumerate(robots.values()):
        sent = np.array([robot.cmds[n] for n in range(steps)])
        assert np.array_equal(sent[:, 0], ds["omega"].values[:, 4 + k])
        assert np.array_equal(sent[:, 1], ds["v_cmd"].values[:, 4 + k])
    assert differences(ds, replay(ds)) == []


def test_a_robot_that_drives_its_commands_differs_from_the_model_by_its_own_motion(careful):
    """An emulated robot drives each (ω, v) along an arc for Δt; the model turns within the step (RK4)."""
    steps = 60
    x0 = [1.0, 11.5, 22.0]
    pure = wc.swarm("square", n=3, periods=3, phi="0.75pi", x0=x0, y0=[-2.0] * 3, steps=steps, law=careful)
    robot = EmulatedRobot("a", x0[2], -2.0, 0.0)
    ds = run_hybrid(build_hybrid(**RUN, virtual=2, real="a", x0=x0[:2], y0=[-2.0] * 2, placement="explicit",
                                 steps=steps, law=careful), LocalTransport({"a": robot}))
    d = np.hypot(ds["x"].values[:, 2] - pure["x"].values[:steps, 2], ds["y"].values[:, 2] - pure["y"].values[:steps, 2])
    assert d[0] == 0.0 and 0.0 < d[1] < 1e-2 and d[-1] > 0.0
    # What is the same: the command is the law at the robot's reported pose, its reading and its memory.
    z = ds["z"].values[:, 2]
    r = float(ds.attrs["robot_r"])
    assert np.array_equal(ds["omega"].values[:, 2], 0.8 * (ds["s"].values[:, 2] - r) + 0.1 * z)
    assert np.all(np.diff(z) != 0.0)


def test_a_stale_robot_gets_no_command_its_controller_runs_on_and_the_replay_is_exact(careful):
    robot = EmulatedRobot("a", 12.0, -2.0, 0.0, drop=0.3, seed=4)
    got = []
    robot_cmd = robot.on_cmd
    robot.on_cmd = lambda payload: (got.append(json.loads(payload)["tick"]), robot_cmd(payload))
    ds = run_hybrid(build_hybrid(**RUN, virtual=3, real="a", steps=80, law=careful, timeout=0.01, lost_after=50),
                    LocalTransport({"a": robot}))
    st = ds["status"].values[:, 3]
    assert (st == STALE).sum() > 5 and got == np.flatnonzero(st == LIVE).tolist()  # commands for live ticks only
    held = np.flatnonzero(st == STALE)
    assert np.all(ds["v_cmd"].values[held, 3] == 0.0)  # standing still: its law sees speed 0
    z = ds["z"].values[:, 3]
    assert np.all(np.diff(z) != 0.0)  # the controller's memory runs on at the held pose, as the engine's
    assert differences(ds, replay(ds)) == []
    assert ds.attrs["controller"] == "careful" and json.loads(ds.attrs["law_params"])["k"] == 0.8


def test_controller_errors_are_refused_by_name(careful):
    with pytest.raises(ParameterError, match="no parameter"):
        build_hybrid(**RUN, virtual=2, real="a", steps=5, law="pid", law_params={"kq": 1.0})
    with pytest.raises(ParameterError, match="n = 3"):
        build_hybrid(**RUN, virtual=2, real="a", steps=5, law="pid", law_params={"kp": [1.0, 2.0]})
    with pytest.raises(ParameterError, match="built-in law"):
        build_hybrid(**RUN, virtual=2, real="a", steps=5, law="linear", law_params={"kp": 1.0})
    with pytest.raises(ParameterError, match="does not exist"):
        build_hybrid(**RUN, virtual=2, steps=5, law="/no/such/file.py:law")


def test_the_built_in_law_path_is_unchanged():
    # the numbered law keeps robot_command (the engine's omega_kernel), v the row's speed
    st = Stepper(build_hybrid(**RUN, virtual=4, real="a,b", steps=5))
    res = st.tick(np.array([[5.0, -2.0, 0.0], [15.0, -2.0, 0.0]]), np.array([True, False]))
    omega, v, cmds = st.outputs(res, np.array([True, False]))
    assert np.array_equal(omega, res.omega) and v.tolist() == [1.0] * 5 + [0.0] and list(cmds) == [0]
    assert math.isfinite(cmds[0].omega) and res.memory.shape == (6, 0)


@pytest.mark.parametrize("law", ["linear", "bang_bang", "saturated"])
def test_robot_commands_is_robot_command_row_by_row(law):
    from wallchaos.hybrid.command import robot_command, robot_commands

    st = Stepper(build_hybrid(**RUN, virtual=3, real="a,b,c", steps=5, law=law))
    rng = np.random.default_rng(5)
    reading = np.concatenate([rng.uniform(0, 4, 5), [0.0, 3.0, 4.0]])  # the set point and the range included
    prm = np.tile(st.prm[0], (8, 1))
    rows = np.array([7, 0, 5, 2, 6])
    om, v = robot_commands(reading, prm, rows)
    for q, i in enumerate(rows):
        cmd = robot_command(float(reading[i]), prm[i])
        assert (om[q], v[q]) == (cmd.omega, cmd.v)
    assert robot_commands(reading, prm, np.array([], np.int64))[0].size == 0
