"""Several imperfect sensors per swarm robot (swarm/sensing.py): the naive twin, the single robot, plain swarms, order."""

import math
from pathlib import Path

import numpy as np
import pytest

import naive_swarm
import wallchaos as wc
from wallchaos.model import walls
from wallchaos.model.params import ParameterError
from wallchaos.model.sensors import Sensor
from wallchaos.swarm import build_setup, run_setup

EXAMPLES = Path(__file__).resolve().parent.parent / "controller_examples.py"
ARENA = walls.polygon([(-8, -6), (8, -6), (8, 6), (-8, 6)], name="box")
FIELDS = ("x", "y", "theta", "theta_unwrapped", "s", "seen", "kind", "segment", "overlaps")


def ctl(name):
    return f"{EXAMPLES}:{name}"


#: (controller, its naive law, sensors): mounts, own Φ and R (one longer than any robot's), noise, dropout, delay.
SETS = {
    "linear": ("linear", lambda t, s, rd, rb: rb["alpha"] * (rd[0] - rb["r"]),
               [Sensor(noise=0.05, dropout=0.1), Sensor(mount=1.1, phi=0.4, R=5.5, delay=2)]),
    "two": (ctl("two_eyes"), lambda t, s, rd, rb: rb["alpha"] * (rd[0] - rb["r"]) - 0.2 * (4.0 - rd[1]),
            [Sensor(mount=-0.3, noise=0.03, delay=1), Sensor(mount=math.pi / 2, phi=math.pi, R=2.5, dropout=0.3)]),
    "three": (ctl("three_eyes"), lambda t, s, rd, rb: rb["alpha"] * (rd[0] - rb["r"]) + 0.1 * (rd[1] - rd[2]),
              [Sensor(noise=0.02), Sensor(mount=0.8, phi=0.5, noise=0.05, delay=3),
               Sensor(mount=-0.8, phi=0.5, R=6.0, dropout=0.2)]),
}


def _setup(name, n, law, sensors, *, seed=0, **kw):
    """A crowded heterogeneous swarm (robots see each other), as tests/swarm/test_engine.py's."""
    rng = np.random.default_rng(seed + 17 * n)
    args = dict(n=n, phi=list(rng.uniform(0.2, 1.0, n) * math.pi), R=list(rng.uniform(2.5, 4.0, n)),
                r=list(rng.uniform(1.0, 2.4, n)), radius=list(rng.uniform(0.0, 0.6, n)), seed=seed,
                placement="random", law=law, sensors=sensors)
    if name == "arena":
        wall = ARENA
    else:
        wall = walls.get_wall(name)
        # The shortest ring with L > 2(6 + 0.6) (the longest sensor range), one period more for n > 4.
        args["periods"] = math.floor(2 * 6.6 / wall.period) + 1 + (n > 4)
    args.update(kw)
    return build_setup(wall, **args)


def _robots(setup):
    rb = setup.robots
    return [{k: float(rb[k][i]) for k in rb} | {"k": setup.repulsion} for i in range(setup.n)]


def _sensor_lists(setup):
    return list(setup.sensors) if setup.per_robot_sensors else [setup.sensors] * setup.n


def _compare(setup, steps, law, tol, keys=None):
    ds = run_setup(setup)
    rows = naive_swarm.sensed_trajectory(setup.wall, _robots(setup), _sensor_lists(setup), steps, setup.dt,
                                         setup.ring_length, law, seed=setup.law.seed, keys=keys)
    ref = np.array([[r[:4] for r in row] for row in rows])
    for c, name in enumerate(("x", "y", "theta_unwrapped", "s")):
        err = np.abs(ds[name].values - ref[:, :, c]).max()
        assert err <= tol, (name, err)
    reading = np.array([[r[6] for r in row] for row in rows])
    assert np.abs(ds["reading"].values - reading).max() <= tol
    assert (ds["seen"].values == np.array([[r[4] for r in row] for row in rows])).all()
    assert (ds["overlaps"].values == np.array([[r[5] for r in row] for row in rows])).all()
    return ds


CASES = [("square", n, "linear") for n in (2, 4, 6)] + [("sine", n, "three") for n in (2, 3, 5)] \
    + [("arena", n, "two") for n in (2, 4, 6)] + [("sawtooth", 5, "two"), ("arena", 5, "three")]


#: Measured 1.2e-12 in x and 3.7e-12 in s at step 200 (rounding amplified by six robots in a
#: box: the kernel turns a sensor's axis by products with cos and sin of its mount, the twin
#: takes cos(θ + mount)).
_TOL = {("arena", 6, "two"): 1e-11}


@pytest.mark.parametrize("name, n, which", CASES)
def test_matches_the_naive_twin_200_steps(name, n, which):
    law, naive_law, sensors = SETS[which]
    setup = _setup(name, n, law, sensors, seed=3, steps=200)
    ds = _compare(setup, 200, naive_law, _TOL.get((name, n, which), 1e-12))
    if n >= 4:
        assert (ds["seen"].values >= 0).any(), "the case must make robots see each other"
    assert ds["reading"].dims == ("t", "robot", "sensor")


def test_per_robot_sensors_and_keys_against_the_naive_twin():
    law, naive_law, base = SETS["two"]
    n = 4
    per = [[Sensor(mount=-0.3 + 0.1 * i, noise=0.02 * i, delay=i % 3), Sensor(mount=1.5, R=2.0 + i, dropout=0.1)]
           for i in range(n)]
    keys = [7, 3, 11, 0]
    setup = _setup("square", n, law, per, seed=5, steps=200, robot_keys=keys, repulsion=1.5)
    ds = _compare(setup, 200, naive_law, 1e-12, keys=keys)
    assert list(ds["robot_key"].values) == keys
    assert '"delay": 2' in ds.attrs["sensors"]


@pytest.mark.parametrize("law, sensors, every, memory", [
    ("linear", [Sensor(noise=0.05), Sensor(mount=1.0, R=6.0, delay=4)], 1, ()),
    (ctl("three_eyes"), SETS["three"][2], 3, ()),
    (ctl("two_eyes"), [Sensor(quantum=0.05, dropout=0.2), Sensor(mount=-1.0, phi=math.pi, delay=2)], 4, ()),
    ("pid", [Sensor(noise=0.01, delay=2)], 1, ("q", "z")),
])
def test_one_robot_is_the_single_robot_with_the_same_sensors(law, sensors, every, memory):
    kw = dict(phi=0.75 * math.pi, theta0=0.3, steps=600, law=law, sensors=sensors, seed=9, every=every)
    ref = wc.simulate("square", x0=1.0, y0=-2.0, **kw)
    ds = wc.swarm("square", n=1, periods=2, x0=[1.0], y0=[-2.0], **kw)  # (L > 2(R + ρ) for R = 6)
    assert np.array_equal(ds["t"].values, ref["t"].values)
    for k in ("x", "y", "theta", "theta_unwrapped", "s", "segment") + memory:
        assert np.array_equal(ds[k].values[:, 0], ref[k].values), k
    assert np.array_equal(ds["reading"].values[:, 0], ref["reading"].values)
    assert ds.attrs["sensors"] == ref.attrs["sensors"] and ds.attrs["seed"] == 9


@pytest.mark.parametrize("repulsion", [None, 2.0])
@pytest.mark.parametrize("sensors", [[Sensor(R=4.0)], [Sensor(phi="0.75pi", noise=0.0, delay=0, quantum=0.0)],
                                     [Sensor(), Sensor(mount=1.0, noise=0.1, delay=3)]])
def test_exact_undelayed_first_sensor_is_the_plain_swarm(sensors, repulsion):
    kw = dict(n=10, periods=3, phi=0.75 * math.pi, radius=0.45, placement="random", seed=4, steps=300, every=2,
              repulsion=repulsion)
    plain = wc.swarm("sine", **kw)
    got = wc.swarm("sine", sensors=sensors, **kw)
    assert got.attrs["controller"] == "linear" and "reading" in got
    for k in FIELDS:
        assert np.array_equal(got[k].values, plain[k].values), k
    assert (plain["seen"].values >= 0).mean() > 0.05


def _noisy(n, order=None, **kw):
    """n robots with per-robot noisy, delayed sensors and keys, optionally given in another order."""
    rng = np.random.default_rng(1)
    L = 3.0 * n / 4
    vals = dict(x0=rng.uniform(0, L, n), y0=rng.uniform(-5.0, -1.0, n), theta0=rng.uniform(-3, 3, n),
                phi=rng.uniform(0.3, 1.0, n) * math.pi, radius=rng.uniform(0.1, 0.5, n))
    sensors = [[Sensor(noise=0.05 * (i % 3), dropout=0.1), Sensor(mount=1.2, R=5.0 + (i % 2), delay=i % 4)]
               for i in range(n)]
    keys = list(range(100, 100 + n))
    if order is not None:
        vals = {k: v[order] for k, v in vals.items()}
        sensors = [sensors[i] for i in order]
        keys = [keys[i] for i in order]
    return build_setup("square", n=n, periods=n // 4, placement="explicit", law=ctl("two_eyes"), sensors=sensors,
                       robot_keys=keys, seed=21, **{k: list(v) for k, v in vals.items()}, **kw)


def test_bitwise_across_threads_cells_and_permutations_with_noise():
    import numba

    n = 600  # above SWARM_PARALLEL_MIN: the passes run in parallel blocks
    setup = _noisy(n, steps=60, every=3)
    one = run_setup(setup, parallel=False)
    assert numba.get_num_threads() >= 2 or pytest.skip("one numba thread")
    many = run_setup(setup, parallel=True)
    brute = run_setup(setup, cell_list=False)
    order = np.random.default_rng(2).permutation(n)
    perm = run_setup(_noisy(n, order, steps=60, every=3))
    for k in FIELDS + ("reading",):
        assert np.array_equal(one[k].values, many[k].values), k
        assert np.array_equal(one[k].values, brute[k].values), k
        a, b = one[k].values[:, order], perm[k].values
        if k == "seen":  # robot indices are renamed by the permutation
            inv = np.argsort(order)
            a = np.where(a >= 0, inv[np.maximum(a, 0)], a)
        assert np.array_equal(a, b), k
    assert (one["seen"].values >= 0).mean() > 0.05


def test_cell_list_covers_the_longest_sensor_range():
    # Robots' own R is 1, a sensor looking down, away from the wall, reaches 6: a cell list
    # sized by R would miss what it sees (only robots: the flat wall is above).
    setup = build_setup("flat", n=80, periods=20, phi=0.5, R=1.0, r=0.5, placement="random", band=(8.0, 0.5),
                        seed=8, steps=150, sensors=[Sensor(), Sensor(mount=-math.pi / 2, phi=0.3, R=6.0)],
                        law=ctl("two_eyes"))
    cells = run_setup(setup)
    brute = run_setup(setup, cell_list=False)
    for k in FIELDS + ("reading",):
        assert np.array_equal(cells[k].values, brute[k].values), k
    far = cells["reading"].values[:, :, 1]
    assert ((far > 1.5) & (far < 6.0)).mean() > 0.05  # robots seen beyond the robots' own reach


@pytest.mark.parametrize("sensors", [None, [Sensor(noise=0.01)]])
def test_a_controller_that_speeds_up_never_misses_a_neighbour(sensors):
    # 25 times the speed: a stage moves a robot 2.5 per step, far beyond the list's 2·v·Δt skin.
    # Pairs head at each other from outside the list's search (cells 0.73 wide: 40 more robots
    # far below keep the grid fine); by stage 4 of the first step they are in range. Before the
    # fix the list was built for v only: x, y, θ differed from brute force by up to 0.03.
    pairs = [0.0, 6.2, 10.0, 16.5, 20.0, 25.9]
    x0 = pairs + list(np.linspace(0.0, 30.0, 40, endpoint=False))
    theta0 = [0.0, math.pi] * 3 + [0.0] * 40
    setup = build_setup("flat", n=46, periods=3, x0=x0, y0=[-2.0] * 6 + [-40.0] * 40, theta0=theta0, phi=0.6,
                        R=1.0, r=0.6, radius=0.25, steps=3, law=ctl("speed_up"), sensors=sensors)
    cells = run_setup(setup)
    brute = run_setup(setup, cell_list=False)
    assert (brute["seen"].values[1, [0, 1, 4, 5]] >= 0).all()
    for k in FIELDS:
        assert np.array_equal(cells[k].values, brute[k].values), k


def test_netcdf_holds_the_readings(tmp_path):
    kw = dict(n=6, periods=2, phi=0.75 * math.pi, placement="random", seed=2, steps=40, every=2,
              sensors=SETS["linear"][2])
    mem = wc.swarm("square", **kw)
    with wc.swarm("square", out=tmp_path / "s.nc", **kw) as f:
        assert f["reading"].dims == ("t", "robot", "sensor")
        assert np.array_equal(f["reading"].values, mem["reading"].values)
        assert np.array_equal(f["robot_key"].values, np.arange(6))


def test_refusals():
    base = dict(n=3, periods=3, phi=1.0, steps=2)
    with pytest.raises(ParameterError, match="needs n = 3 lists"):
        build_setup("square", sensors=[[Sensor()], [Sensor()]], **base)
    with pytest.raises(ParameterError, match="same number of sensors"):
        build_setup("square", sensors=[[Sensor()], [Sensor(), Sensor()], [Sensor()]], **base)
    with pytest.raises(ParameterError, match="reads 3 sensor"):
        build_setup("square", law=ctl("three_eyes"), sensors=[Sensor(), Sensor()], **base)
    with pytest.raises(ParameterError, match="reads 3 sensor"):
        build_setup("square", law=ctl("three_eyes"), **base)  # MODEL.md's one sensor
    with pytest.raises(ParameterError, match="robot_keys must be a list of n = 3"):
        build_setup("square", sensors=[Sensor(noise=0.1)], robot_keys=[1, 2], **base)
    with pytest.raises(ParameterError, match=r"robot_keys must be integers in \[0, 2\^63\), got -1 \(robot 1\)"):
        build_setup("square", sensors=[Sensor(noise=0.1)], robot_keys=[0, -1, 2], **base)
    with pytest.raises(ParameterError, match="sensor noise"):
        build_setup("square", sensors=["noise=-1"], **base)
    with pytest.raises(ParameterError, match=r"must exceed 2\(R \+ radius\) = 80.5 \(R: the largest sensor range\)"):
        build_setup("square", sensors=[Sensor(), Sensor(R=40.0)], **base)
    with pytest.raises(ParameterError, match="seed"):
        build_setup("square", sensors=[Sensor(noise=0.1)], seed=-3, **base)
    assert build_setup("square", sensors=[Sensor()], **base).sensors is None  # MODEL.md's sensor: the plain path
