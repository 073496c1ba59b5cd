"""The swarm's event-located method (wallchaos.swarm.events): against the single robot, its own
fine-step limit, the fixed step, and naive twins of its disc features and clusters."""

import importlib
import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

import naive_swarm
import wallchaos as wc
from wallchaos.model.discs import ROBOT_EDGE_LEFT, ROBOT_EDGE_RIGHT, ROBOT_INSIDE, ROBOT_NEAREST, disc_distance
from wallchaos.model.params import ParameterError
from wallchaos.model.rows import P_COSPHI, P_PHI, P_SINPHI
from wallchaos.swarm import robot_section
from wallchaos.swarm.run import swarm

ev = importlib.import_module("wallchaos.swarm.events")

#: Three robots that see each other and the wall, at Φ where the single robot's events run
#: converges at fourth order (tests/integrate/test_events.py; docs/swarm.md's measurements).
CLUSTERS = [("sawtooth", "19/64pi"), ("square", "1/4pi")]
X0, Y0 = [0.0, 1.2, 2.9], [-2.0, -2.6, -1.7]


def test_one_robot_is_the_single_robot_events_run_bit_for_bit():
    kw = dict(phi="0.2pi", dt=0.1, steps=400)
    ds = swarm("square", n=1, x0=[0.0], y0=[-2.0], method="events", **kw)
    one = wc.simulate("square", x0=0.0, y0=-2.0, method="events", **kw)
    for name in ("x", "y", "theta"):
        assert np.array_equal(ds[name].values[:, 0], one[name].values)
    sec = wc.section("square", y0=-2.0, method="events", **kw)
    mine = robot_section(ds, 0)
    fwd = mine.where(mine.direction > 0, drop=True)
    assert np.array_equal(fwd.y.values, sec.y.values[:fwd.sizes["crossing"]])
    assert int(ds.switches[0]) == int(one.attrs["switches"])
    assert ds.attrs["method"] == "events" and int(ds.cluster_steps[0]) == 0


def test_robots_out_of_reach_are_single_robots():
    """On a ring of 12 periods, two robots 24 apart never come within C: each one's run is its own."""
    kw = dict(phi="0.3pi", dt=0.05, steps=300)
    ds = swarm("sawtooth", n=2, periods=12, x0=[0.0, 24.0], y0=[-2.0, -2.5], method="events", **kw)
    for i, (x0, y0) in enumerate(((0.0, -2.0), (24.0, -2.5))):
        one = wc.simulate("sawtooth", x0=x0, y0=y0, method="events", **kw)
        assert np.array_equal(ds.x.values[:, i], one.x.values)
        assert np.array_equal(ds.theta_unwrapped.values[:, i], one.theta_unwrapped.values)
    assert ds.cluster_steps.values.tolist() == [0, 0]


def _errors(wall, phi, method, dts, *, x0=X0, y0=Y0, periods=3):
    """Largest state error on the t = 0.1·n grid over T = 20 against the method's own run at Δt/64."""
    def run(dt):
        return swarm(wall, n=len(x0), periods=periods, phi=phi, x0=x0, y0=y0, dt=dt, t_max=20.0, method=method,
                     every=round(0.1 / dt))

    ref = run(dts[0] / 64)
    return [float(np.abs(_end3(run(dt)) - _end3(ref)).max()) for dt in dts], ref


def _end3(ds):
    return np.stack([ds.x.values, ds.y.values, ds.theta_unwrapped.values])


def test_a_cluster_is_fourth_order(monkeypatch):
    """Three robots 8 apart, which never see each other, forced into one cluster (C made huge):
    the cluster's pieces end at every member's switches, and each robot's error still falls
    by at least 2^3.5 per halving of Δt (the single robot's bar)."""
    monkeypatch.setattr(ev, "cluster_reach", lambda *a: 1e3)
    err, ref = _errors("square", "1/4pi", "events", (0.05, 0.025, 0.0125), x0=[0.0, 8.0, 16.0], y0=[-2.0] * 3,
                       periods=6)
    assert ref.cluster_steps.values.min() > 0
    assert (ref.seen.values < 0).all()  # the wall or nothing: no robot is seen
    assert min(a / b for a, b in zip(err, err[1:])) >= 2 ** 3.5


@pytest.mark.parametrize("wall, phi", CLUSTERS)
def test_clusters_that_see_each_other_are_far_more_accurate_than_the_fixed_step(wall, phi):
    """Each robot sees the others' discs (the seen robot's index is recorded), switches between
    discs, the wall and nothing, and slides along another's disc: with events the error is
    below 1e-5 at Δt = 0.025 and 1e-6 at 0.0125 and under 1 % of the fixed step's (first order),
    with every switch located."""
    ev_err, ref = _errors(wall, phi, "events", (0.025, 0.0125))
    rk_err, _ = _errors(wall, phi, "rk4", (0.025, 0.0125))
    assert (ref.seen.values >= 0).sum() > 100
    assert ev_err[0] < 1e-5 and ev_err[1] < 1e-6
    assert all(a < 1e-2 * b for a, b in zip(ev_err, rk_err))
    assert ref.unlocated_switches.values.sum() == 0 and ref.cluster_steps.values.min() > 0


def test_the_feature_after_a_switch_is_the_one_that_follows_it():
    """Square at 0.6π: robot 0's vertex leaves its sector onto the segment's edge crossing at
    t ≈ 0.1057, and 0.0025 later robot 1's disc becomes nearer. A step of 0.0125 sees only
    the disc at its end, and the located instant (the vertex's margin) still shows the vertex
    through the sensor's slack: the feature after it must be the sensor's a hair further on
    (the edge crossing), not the trial's end's disc. Taking the disc gave 9.2e-5 in θ at
    Δt = 0.0125 and 0.025 and one switch instead of two."""
    def run(dt):
        return swarm("square", n=3, periods=3, phi="0.6pi", x0=X0, y0=Y0, dt=dt, t_max=0.4, method="events",
                     every=round(0.025 / dt))

    ref = run(0.1 / 512)
    for dt in (0.025, 0.0125):
        ds = run(dt)
        assert float(np.abs(_end3(ds) - _end3(ref)).max()) < 1e-8
        assert ds.switches.values.tolist() == ref.switches.values.tolist()
    assert ref.switches.values[0] == 2


def test_a_slide_along_another_robots_disc_is_followed():
    """A robot's edge ray turns tangent to a neighbour's disc and stays so (both sides push onto
    the tangency): the run reports sliding segments along a disc and no unlocated switch."""
    ds = swarm("triangle", n=3, periods=3, phi="0.3pi", x0=X0, y0=Y0, dt=0.0125, t_max=1.0, method="events")
    assert ds.sliding_segments.values[1] > 0 and int(ds.seen.values[:, 1].max()) == 2
    assert ds.attrs["unlocated_switches"] == 0


@settings(max_examples=300, deadline=None)
@given(st.floats(-3, 3), st.floats(-3, 3), st.floats(-math.pi, math.pi), st.floats(0.05, 1.0),
       st.floats(0.05, 1.0))
def test_disc_features_continue_the_disc_kernel(wx, wy, th, phi_pi, rho):
    """The kind the disc kernel reports has a non-negative margin and a held reading equal to the
    kernel's distance, against the naive twin's candidates (law of cosines for the edge rays)."""
    phi = phi_pi * math.pi
    R = 4.0
    prm = np.zeros(16)
    prm[P_PHI], prm[P_COSPHI], prm[P_SINPHI] = phi, math.cos(phi), math.sin(phi)
    t, kind = disc_distance(0.0, 0.0, th, wx, wy, phi=phi, R=R, radius=rho, return_kind=True)
    naive = naive_swarm.disc_distance((0.0, 0.0), th, phi, R, (wx, wy), rho)
    if kind == 0:
        assert naive is None or naive > R - 1e-9
        return
    assert naive is not None and abs(naive - t) <= 1e-9
    held = ev._disc_held(kind, wx, wy, th, rho, prm)
    assert abs(held - t) <= 1e-9 * (1 + t)
    if kind in (ROBOT_EDGE_LEFT, ROBOT_EDGE_RIGHT):
        psi = th + phi if kind == ROBOT_EDGE_LEFT else th - phi
        b = math.cos(psi) * wx + math.sin(psi) * wy
        cosine_law = b - math.sqrt(max(b * b - (wx * wx + wy * wy) + rho * rho, 0.0))
        assert abs(held - cosine_law) <= 1e-7
    assert ev._disc_margin(kind, wx, wy, th, rho, prm) >= -1e-9
    if kind == ROBOT_INSIDE:
        assert t == 0.0
    if kind == ROBOT_NEAREST:
        assert abs(t - (math.hypot(wx, wy) - rho)) <= 1e-12


@settings(max_examples=60, deadline=None)
@given(st.integers(1, 30), st.integers(0, 10_000), st.sampled_from([0.0, 20.0]))
def test_clusters_are_the_components_of_the_reach_graph(n, seed, L):
    """:func:`neighbours` against all pairs and a plain graph search."""
    rng = np.random.default_rng(seed)
    X = np.column_stack([rng.uniform(-5, 25, n), rng.uniform(-3, 3, n), rng.uniform(-3, 3, n)])
    C = 3.0
    nb_start, nb_items, cl_start, cl_items = ev.neighbours(X, L, C)
    pairs = set()
    for a in range(n):
        for b in range(a + 1, n):
            dx = naive_swarm.nearest_image(X[b, 0] - X[a, 0], L)
            if dx * dx + (X[b, 1] - X[a, 1]) ** 2 < C * C:
                pairs.add((a, b))
    got = {tuple(sorted((a, int(b)))) for a in range(n) for b in nb_items[nb_start[a]:nb_start[a + 1]]}
    assert got == pairs
    label = list(range(n))
    for _ in range(n):
        for a, b in pairs:
            label[a] = label[b] = min(label[a], label[b])
    clusters = sorted(sorted(a for a in range(n) if label[a] == c) for c in set(label))
    mine = sorted(sorted(int(v) for v in cl_items[cl_start[c]:cl_start[c + 1]]) for c in range(cl_start.size - 1))
    assert mine == clusters


@pytest.mark.parametrize("kw, word", [(dict(law="bang_bang"), "law"), (dict(repulsion=1.0), "repulsion"),
                                      (dict(sensors="noise=0.1"), "sensors"), (dict(method="euler"), "method")])
def test_what_events_does_not_integrate_is_refused_by_name(kw, word):
    args = dict(n=2, phi="0.3pi", steps=10, method="events") | kw
    with pytest.raises(ParameterError, match=word):
        swarm("square", **args)


def test_a_held_field_that_is_not_finite_is_stepped_past_in_a_cluster():
    """The cluster kernel's guard (the single robot's: tests/integrate/test_events.py): robot 0
    of a cluster of two holds the left edge ray's crossing with the square's bottom plateau
    (y = −1) while that ray lies along the plateau's line, the crossing's pole (θ + Φ = 0,
    its held θ̇ infinite). The step takes the exact sensors over a sliver, counts it as
    unlocated, and ends where a step from the same state with robot 0's motion sensed afresh
    ends (it sees robot 1's disc); the swarm goes on finite. (Without the guard this state
    also comes out right, through the trial's infinite stages and a relabelling at its end,
    uncounted: the test pins the guard's contract, not a failure seen here.)"""
    from wallchaos.model.sensor import EDGE_LEFT
    from wallchaos.swarm.run import engine_constants
    from wallchaos.swarm.setup import build_setup

    phi = math.pi / 8
    setup = build_setup("square", n=2, periods=4, phi=phi, x0=[6.0, 7.0], y0=[-2.0, -2.6], theta0=[0.0, 0.0],
                        dt=0.05, steps=200, method="events")
    prm, rho, geo, reach, _side, _cells = engine_constants(setup)
    C = ev.cluster_reach(reach, 1.0, setup.dt)
    sf, s2, si = ev.step_scratch(2)
    bk, bv, bd, cnt = np.empty((2, 0), np.int64), np.empty((2, 0, 3)), np.empty((2, 0), np.int8), np.zeros(2, np.int64)
    status = np.full(8, -1.0)

    def steps(X, n0, n, mi, mf, sw):
        return ev.events_steps(X, n0, n, prm, rho, geo, setup.ring_length, C, 0.0, mi, mf, sw, sf, s2, si, bk, bv,
                               bd, cnt, status, False)

    mi, mf, sw = ev.motion_arrays(2)
    X = np.array([[6.0, -2.0, 0.0], [7.0, -2.6, 0.0]])
    assert steps(X, 0, 1, mi, mf, sw) == 1      # every motion started (the sensors' features)
    X[0] = (6.0, -2.0, -phi)                    # the left ray along y = −1
    mi[0, :4] = (EDGE_LEFT, 3, 0, 0)            # holding its crossing with segment 3, (5, −1) → (10, −1)
    mi[0, 7] = -1
    F = np.empty((2, 3))
    ev.held_field(X, mi, mf, setup.ring_length, rho, prm, geo, F)
    assert not np.isfinite(F[0]).all() and np.isfinite(F[1]).all()
    assert ev.neighbours(X, setup.ring_length, C)[2].size == 2   # one cluster of both
    fresh_i, fresh_f, fresh_sw = ev.motion_arrays(2)
    fresh_i[1], fresh_f[1] = mi[1], mf[1]
    fresh = X.copy()
    assert steps(fresh, 1, 1, fresh_i, fresh_f, fresh_sw) == 1 and int(fresh_sw[:, 1].sum()) == 0
    assert steps(X, 1, 1, mi, mf, sw) == 1 and status[0] < 0
    assert int(sw[:, 1].sum()) == 1
    assert np.abs(X - fresh).max() < 1e-12
    assert steps(X, 2, 198, mi, mf, sw) == 198 and status[0] < 0 and np.isfinite(X).all()
    assert (X[:, 1] < -1.0).all()               # still below the plateau, following the wall
