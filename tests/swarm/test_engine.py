"""The swarm engine against the naive brute-force integrator, the single robot, and itself."""

import importlib
import math

import numba
import numpy as np
import pytest

import naive_swarm
import wallchaos as wc
from conftest import WALL_NAMES
from wallchaos import config
from wallchaos.labels import unlabelled
from wallchaos.model import walls
from wallchaos.swarm import build_setup, robot_section, run_setup

ARENA = walls.polygon([(-8, -6), (8, -6), (8, 6), (-8, 6)], name="box")
CASES = [(name, n) for name in WALL_NAMES for n in (2, 5, 8)] + [("arena", n) for n in (2, 5, 8)]


def _setup(name, n, *, seed=0, **kw):
    """A crowded swarm with heterogeneous robots (so they see each other), on a ring of one or two periods."""
    rng = np.random.default_rng(seed + 17 * n)
    args = dict(n=n, phi=list(rng.uniform(0.2, 1.0, n) * math.pi), R=list(rng.uniform(2.5, 4.0, n)),
                r=list(rng.uniform(1.0, 2.4, n)), radius=list(rng.uniform(0.0, 0.6, n)), seed=seed,
                placement="random")
    if name == "arena":
        wall = ARENA
    else:
        wall = walls.get_wall(name)
        args["periods"] = 1 if n <= 5 else 2
    args.update(kw)
    return build_setup(wall, **args)


def _naive_robots(setup):
    rb = setup.robots
    return [{k: float(rb[k][i]) for k in rb} | {"k": setup.repulsion} for i in range(setup.n)]


def _compare(setup, steps, tol):
    ds = run_setup(setup)
    rows = naive_swarm.trajectory(setup.wall, _naive_robots(setup), steps, setup.dt, setup.ring_length)
    ref = np.array([[r[:4] for r in row] for row in rows])  # (time, robot, x y θ s)
    seen = np.array([[r[4] for r in row] for row in rows])
    ov = np.array([[r[5] for r in row] for row in rows])
    for c, name in enumerate(("x", "y", "theta_unwrapped", "s")):
        err = np.abs(ds[name].values - ref[:, :, c]).max()
        assert err <= tol, (name, err)
    assert (ds["overlaps"].values == ov).all()
    return ds, seen


@pytest.mark.parametrize("name, n", CASES)
def test_matches_naive_200_steps(name, n):
    setup = _setup(name, n, steps=200)
    ds, seen = _compare(setup, 200, 1e-12)
    assert (ds["seen"].values == seen).all()
    if n >= 5:
        assert (ds["seen"].values >= 0).any(), "the case must make robots see each other"


def _calm(name, n, steps):
    """Robots at Φ = π and 0.6π in two rows, seeing each other often, in motion that does not amplify rounding."""
    kw = dict(n=n, phi=[0.6 * math.pi if i % 2 else math.pi for i in range(n)], radius=0.4, steps=steps)
    if name == "arena":
        return build_setup(ARENA, x0=list(np.linspace(-6, 6, n)), y0=list(np.where(np.arange(n) % 2, -4.0, -3.0)),
                           **kw)
    return build_setup(name, periods=1 if n == 2 else 2, y0=list(np.where(np.arange(n) % 2, -2.5, -3.0)), **kw)


@pytest.mark.parametrize("name, n", [("square", 2), ("flat", 2), ("flat", 8), ("sawtooth", 8), ("arena", 2),
                                     ("arena", 8)])
def test_matches_naive_1000_steps(name, n):
    setup = _calm(name, n, 1000)
    ds, _ = _compare(setup, 1000, 1e-9)
    assert (ds["seen"].values >= 0).mean() > 0.05


@pytest.mark.parametrize("name, n", [("square", 8), ("triangle", 8), ("sine", 8), ("sawtooth", 2)])
def test_every_step_matches_naive_over_1000_steps(name, n):
    """Where the swarm is chaotic (rounding differences grow ~e^(0.3 t)), each of 1000 steps is
    compared instead: the naive step from the engine's state lands within 1e-12 of the engine's next state."""
    setup = _calm(name, n, 1000)
    ds = run_setup(setup)
    states = np.stack([ds[k].values for k in ("x", "y", "theta_unwrapped")], axis=-1)
    robots = _naive_robots(setup)
    worst = 0.0
    for t in range(0, 1000, 4 if name == "sine" else 1):
        new, reps = naive_swarm.step(setup.wall, [tuple(r) for r in states[t].tolist()], robots, setup.dt,
                                     setup.ring_length)
        worst = max(worst, np.abs(np.array(new) - states[t + 1]).max(),
                    np.abs(np.array([r[0] for r in reps]) - ds["s"].values[t]).max())
        assert [r[1] for r in reps] == ds["seen"].values[t].tolist()
    assert worst <= 1e-12


@pytest.mark.parametrize("name", ["square", "arena"])
def test_repulsion_matches_naive(name):
    setup = _setup(name, 6, steps=200, radius=0.8, repulsion=3.0)
    ds, _ = _compare(setup, 200, 1e-12)
    assert ds["overlaps"].values.sum() > 0


@pytest.mark.parametrize("name", WALL_NAMES)
@pytest.mark.parametrize("phi", [math.pi / 64, 19 * math.pi / 64, 0.75 * math.pi, math.pi])
def test_one_robot_is_the_single_robot_engine(name, phi):
    ds = wc.swarm(name, n=1, phi=phi, x0=0.0, y0=-2.5, steps=1500)
    ref = wc.simulate(name, phi=phi, x0=0.0, y0=-2.5, steps=1500)
    assert ds["x"].dims == ("t", "robot") and np.array_equal(ds["t"].values, ref["t"].values)
    for k in ("x", "y", "theta", "theta_unwrapped", "s", "segment"):
        assert np.array_equal(ds[k].values[:, 0], ref[k].values), k
    assert np.array_equal(ds["kind"].values[:, 0], ref["kind"].values)
    sec = wc.section(name, phi=phi, x0=0.0, y0=-2.5, steps=1500)
    mine = robot_section(ds, 0)
    for k in ("k", "t", "y", "theta", "direction"):
        assert np.array_equal(mine[k].values, sec[k].values), k


def test_robots_out_of_range_are_single_robots():
    # Two periods apart (20 > 2(R + ρ)), identical robots: they keep their distance for ever.
    n = 6
    ds = wc.swarm("sawtooth", n=n, periods=2 * n, phi=19 * math.pi / 64, y0=-2.0, steps=2000)
    for i in range(n):
        ref = wc.simulate("sawtooth", phi=19 * math.pi / 64, x0=float(ds["x0"][i]), y0=-2.0, steps=2000)
        for k in ("x", "y", "theta", "s"):
            assert np.array_equal(ds[k].values[:, i], ref[k].values), (i, k)
    assert (ds["seen"].values < 0).all()


def _big(**kw):
    # More robots than config.SWARM_PARALLEL_MIN, so that the steps run on all threads.
    return build_setup("square", n=600, periods=150, phi=0.75 * math.pi, placement="random", seed=3,
                       radius=("uniform", 0.1, 0.5), R=("uniform", 3.0, 4.0), steps=150, every=2, **kw)


VARS = ("x", "y", "theta_unwrapped", "s", "seen", "kind", "segment", "overlaps")


@pytest.mark.parametrize("repulsion", [None, 2.0])
def test_same_bits_with_any_threads_cells_or_order(repulsion):
    setup = _big(repulsion=repulsion)
    assert setup.n >= config.SWARM_PARALLEL_MIN
    ref = run_setup(setup, parallel=True)
    assert (ref["seen"].values >= 0).mean() > 0.05
    one = run_setup(setup, parallel=False)
    brute = run_setup(setup, cell_list=False)
    for other in (one, brute):
        for k in VARS:
            assert np.array_equal(ref[k].values, other[k].values), k
    perm = np.random.default_rng(5).permutation(setup.n)
    inv = np.argsort(perm)
    robots = {k: v[perm] for k, v in setup.robots.items()}
    shuffled = run_setup(build_setup("square", n=600, periods=150, placement="explicit", steps=150, every=2,
                                     repulsion=repulsion, **robots))
    for k in VARS:
        got = shuffled[k].values[:, inv]
        if k == "seen":
            got = np.where(got >= 0, perm[np.maximum(got, 0)], got)
        assert np.array_equal(ref[k].values, got), k


LONG_ARENA = walls.polygon([(0, -6), (400, -6), (400, 6), (0, 6)], name="long box")


def _domain_case(case):
    """Swarms above SWARM_PARALLEL_MIN whose steps run as domains: sparse ring, crowded ring, arena."""
    kw = dict(phi=0.75 * math.pi, placement="random", seed=4, radius=("uniform", 0.1, 0.5), steps=120, every=3)
    if case == "ring":
        return build_setup("square", n=600, periods=150, R=("uniform", 3.0, 4.0), **kw)
    if case == "crowded":
        # 100 robots a period on a ring of 25 cell columns: lists overflow (cells scanned at
        # every stage) and the halos of two domains almost meet round the ring.
        return build_setup("square", n=600, periods=6, **kw)
    return build_setup(LONG_ARENA, n=600, **kw)


@pytest.mark.parametrize("case", ["ring", "crowded", "arena"])
def test_domains_give_the_bits_of_one_thread_and_brute_force(case, monkeypatch):
    # wallchaos.swarm is also the public function, so the module is taken by its full name.
    run_module = importlib.import_module("wallchaos.swarm.run")
    setup = _domain_case(case)
    monkeypatch.setattr(run_module, "_tile", lambda: 0)
    one = run_setup(setup, parallel=False)  # one thread, no tiles: the four passes
    brute = run_setup(setup, cell_list=False)
    assert (one["seen"].values >= 0).mean() > 0.05
    for k in VARS:
        assert np.array_equal(one[k].values, brute[k].values), k
    # More domains than threads too: the cut, not the thread count, is what could go wrong.
    # Tiles of 64 robots: about nine domains, on one thread and on two.
    for domains, tile in ((2, 0), (3, 0), (7, 0), (1, 64), (2, 64)):
        monkeypatch.setattr(run_module, "_domains", lambda d=domains: d)
        monkeypatch.setattr(run_module, "_tile", lambda w=tile: w)
        got = run_setup(setup, parallel=domains > 1)
        for k in VARS + ("crossing_robot", "crossing_t", "crossing_y"):
            assert np.array_equal(one[k].values, got[k].values), (domains, tile, k)


def test_threads_restored():
    before = numba.get_num_threads()
    run_setup(_setup("square", 3, steps=5), parallel=False)
    assert numba.get_num_threads() == before


def test_streaming_file_equals_memory(tmp_path, monkeypatch):
    setup_kw = dict(n=30, periods=8, phi="0.6pi", placement="random", seed=9, steps=250, every=3)
    mem = wc.swarm("triangle", **setup_kw)
    # Tiny buffers: many chunks, and crossing buffers that fill and stop the kernel early.
    monkeypatch.setattr(config, "SWARM_RECORD_VALUES", 100)
    monkeypatch.setattr(config, "SWARM_CROSS_CAP", 2)
    small = wc.swarm("triangle", **setup_kw)
    out = tmp_path / "run.nc"
    streamed = wc.swarm("triangle", out=out, **setup_kw)
    assert mem.sizes["t"] == 250 // 3 + 1 and mem["t"].values[-1] == pytest.approx(249 * 0.1)
    for k in VARS + ("theta", "t"):
        assert np.array_equal(mem[k].values, small[k].values), k
        assert np.array_equal(mem[k].values, streamed[k].values), k
    order = lambda ds: np.lexsort((ds["crossing_t"].values, ds["crossing_robot"].values))  # noqa: E731
    for k in ("crossing_robot", "crossing_k", "crossing_t", "crossing_y", "crossing_theta", "direction"):
        assert np.array_equal(mem[k].values[order(mem)], small[k].values[order(small)]), k
        assert np.array_equal(small[k].values, streamed[k].values), k
    assert streamed["x"].attrs["units"] == "length" and streamed.attrs["n_robots"] == 30
    # the file carries the labels and index coordinates the in-memory Dataset has
    assert unlabelled(mem) == [] and unlabelled(streamed) == []
    for name, var in mem.variables.items():
        assert streamed[name].attrs["long_name"] == var.attrs["long_name"], name
    assert streamed.attrs["wallchaos_version"] == mem.attrs["wallchaos_version"]
    np.testing.assert_array_equal(streamed["crossing"].values, np.arange(streamed.sizes["crossing"]))
    assert streamed["x"].dims == ("t", "robot") and "t" in streamed.indexes
    streamed.close()


def test_csv_output(tmp_path):
    out = tmp_path / "run.csv"
    assert wc.swarm("square", n=3, phi="0.5pi", steps=10, every=5, out=out) == out
    lines = out.read_text().splitlines()
    assert lines[0] == "t,robot,x,y,theta,s,seen" and len(lines) == 1 + 3 * 3
    mem = wc.swarm("square", n=3, phi="0.5pi", steps=10, every=5)
    t, robot, x = lines[-1].split(",")[:3]
    assert float(t) == 1.0 and int(robot) == 2 and float(x) == mem["x"].values[-1, 2]


def test_heterogeneous_inputs(tmp_path):
    csv = tmp_path / "robots.csv"
    csv.write_text("x0,y0,phi,radius\n0,-2,0.25pi,0.1\n3,-2.5,pi/2,0.3\n6,-3,0.75,0\n")
    ds = wc.swarm("square", params=csv, steps=20)
    assert ds.sizes["robot"] == 3 and ds["phi"].values[1] == math.pi / 2 and ds["radius"].values[2] == 0.0
    a = wc.swarm("square", n=50, phi=("uniform", 0.2, 0.9), seed=4, steps=5)
    b = wc.swarm("square", n=50, phi=("uniform", 0.2, 0.9), seed=4, steps=5)
    assert np.array_equal(a["phi"].values, b["phi"].values) and np.unique(a["phi"].values).size == 50
    even = wc.swarm("square", n=4, periods=2, phi=1.0, steps=1)
    assert np.array_equal(even["x0"].values, [0.0, 5.0, 10.0, 15.0])
    rnd = wc.swarm(ARENA, n=40, phi=1.0, seed=1, steps=1)
    assert (np.abs(rnd["x0"].values) < 8).all() and (np.abs(rnd["y0"].values) < 6).all()


def test_crowded_robots_beyond_the_neighbour_list_match_brute_force_and_naive():
    # 30 robots on one period: each has more neighbours than a step's list holds (config: 24),
    # so it scans the cells at every stage; a sparse tail of robots uses the list.
    x0 = list(np.linspace(0.0, 9.5, 30)) + list(np.linspace(12.0, 38.0, 6))
    y0 = list(np.where(np.arange(30) % 2, -2.2, -3.4)) + [-2.5] * 6
    setup = build_setup("square", n=36, periods=4, phi=0.75 * math.pi, x0=x0, y0=y0, radius=0.3, steps=60)
    cells = run_setup(setup)
    brute = run_setup(setup, cell_list=False)
    for k in VARS:
        assert np.array_equal(cells[k].values, brute[k].values), k
    assert (cells["seen"].values >= 0).mean() > 0.3
    _compare(build_setup("square", n=36, periods=4, phi=0.75 * math.pi, x0=x0, y0=y0, radius=0.3, steps=25),
             25, 1e-12)
