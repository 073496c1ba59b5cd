"""Sensors: validation, parsing, the counter-based noise generator against its naive twin, the brain's checks."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import naive_controllers as nc
from wallchaos.model.brain import get_brain
from wallchaos.model.params import ParameterError
from wallchaos._numba_cache import njit
from wallchaos.model.rows import P_COSPHI, P_SINPHI
from wallchaos.model.sensors import (DEFAULT_SENSORS, REPORT_WIDTH, SENSOR_WORK, T_PLAIN, Sensor,
                                     get_sensors, normal_kernel, parse_sensor, ring_rows, sensor_table, stage_readings,
                                     take_readings, uniform_kernel)

keys = st.tuples(st.integers(0, 2 ** 63 - 1), st.integers(0, 2 ** 40), st.integers(0, 2 ** 40), st.integers(0, 7))


@settings(max_examples=200, deadline=None)
@given(keys, st.integers(0, 2))
def test_uniform_is_the_naive_splitmix_hash(key, stream):
    seed, run, step, sensor = key
    u = uniform_kernel(seed, run, step, sensor, stream)
    assert u == nc.uniform(seed, run, step, sensor, stream) and 0.0 <= u < 1.0


@settings(max_examples=200, deadline=None)
@given(keys)
def test_normal_is_the_naive_box_muller(key):
    z = normal_kernel(*key)
    assert math.isfinite(z) and abs(z - nc.normal(*key)) <= 1e-14 * max(1.0, abs(z))


def test_normals_look_standard_and_keys_decorrelate():
    z = np.array([normal_kernel(3, run, step, 0) for run in range(40) for step in range(500)])
    assert abs(z.mean()) < 0.03 and abs(z.std() - 1.0) < 0.03
    a = np.array([normal_kernel(3, 0, step, 0) for step in range(5000)])
    b = np.array([normal_kernel(3, 0, step, 1) for step in range(5000)])
    assert abs(np.corrcoef(a, b)[0, 1]) < 0.05 and abs(np.corrcoef(a[1:], a[:-1])[0, 1]) < 0.05


def test_sensor_validation_names_the_field():
    for kw, field in [({"phi": 0.0}, "phi"), ({"phi": 4.0}, "phi"), ({"R": -1.0}, "R"), ({"noise": -0.1}, "noise"),
                      ({"dropout": 1.0}, "dropout"), ({"quantum": -1.0}, "quantum"), ({"delay": 1.5}, "delay"),
                      ({"delay": -1}, "delay"), ({"mount": math.nan}, "mount")]:
        with pytest.raises(ParameterError, match=f"sensor {field}"):
            Sensor(**kw)


def test_parse_sensor_and_table():
    s = parse_sensor("mount=-0.25pi, phi=0.5pi, R=3, noise=0.01, dropout=0.1, quantum=0.05, delay=3")
    assert s == Sensor(mount=-math.pi / 4, phi=math.pi / 2, R=3.0, noise=0.01, dropout=0.1, quantum=0.05, delay=3)
    assert parse_sensor("mount=0") == Sensor()
    with pytest.raises(ParameterError, match="KEY=VALUE"):
        parse_sensor("range")
    with pytest.raises(ParameterError, match="KEY=VALUE"):
        parse_sensor("colour=red")
    tab = sensor_table([Sensor(), s])
    assert np.isnan(tab[0, 2]) and np.isnan(tab[0, 5]) and tab[1, 5] == 3.0 and tab[1, 9] == 3
    assert ring_rows([Sensor(), s]) == 4 and get_sensors(None) == DEFAULT_SENSORS
    assert get_sensors([{"mount": 0.5}, "delay=2"]) == (Sensor(mount=0.5), Sensor(delay=2))


def test_brain_resolution():
    plain = get_brain("linear")
    assert not plain.controlled and plain.describe() == {"control_law": "linear"}
    wide = get_brain("saturated", sensors=["noise=0.1", "mount=1"], seed=4)
    assert wide.controlled and wide.controller.name == "saturated" and wide.describe()["seed"] == 4
    with pytest.raises(ParameterError, match="seed"):
        get_brain("linear", seed=1.5)
    with pytest.raises(ParameterError, match="unknown control law 'nope'"):
        get_brain("nope")


# --- the multi-sensor reading against its naive twin, on hypothesis-drawn degenerate poses ------------

_FINITE = dict(allow_nan=False, allow_infinity=False)


@st.composite
def _sensor_cases(draw, wall):
    """A pose (on the wall, on a vertex, free), up to three sensors and a step, biased to degenerate cases."""
    lam = wall.period
    a, b = wall.segments
    i = draw(st.integers(0, len(a) - 1))
    A, B = a[i], b[i]
    where = draw(st.sampled_from(["free", "vertex", "on_segment", "near_vertex"]))
    if where == "free":
        p = np.array([draw(st.floats(-2 * lam, 2 * lam, **_FINITE)), draw(st.floats(-7.0, 4.0, **_FINITE))])
    elif where == "vertex":
        p = A.copy()
    elif where == "on_segment":
        p = A + draw(st.sampled_from([0.0, 0.5, 1.0]) | st.floats(0.0, 1.0)) * (B - A)
    else:
        p = A + np.array([draw(st.floats(-1e-6, 1e-6, **_FINITE)), draw(st.floats(-1e-6, 1e-6, **_FINITE))])
    phi = draw(st.sampled_from([math.pi, math.pi / 2, 1e-6]) | st.floats(1e-6, math.pi, **_FINITE))
    R = draw(st.sampled_from([4.0, 1e-6, 1e-3]) | st.floats(1e-6, 12.0, **_FINITE))
    j = draw(st.integers(0, len(a) - 1))
    seg = math.atan2(b[j, 1] - a[j, 1], b[j, 0] - a[j, 0])
    sensors = []
    for _ in range(draw(st.integers(1, 3))):
        mount = draw(st.sampled_from([0.0, math.pi, -math.pi, 0.6]) | st.floats(-math.pi, math.pi, **_FINITE))
        s_phi = draw(st.none() | st.sampled_from([math.pi, 1e-6]) | st.floats(1e-6, math.pi, **_FINITE))
        s_R = draw(st.none() | st.sampled_from([1e-6, 2.0]) | st.floats(1e-6, 8.0, **_FINITE))
        sensors.append(Sensor(mount=mount, phi=s_phi, R=s_R,
                              noise=draw(st.sampled_from([0.0, 0.05, 1.0])),
                              dropout=draw(st.sampled_from([0.0, 0.3, 0.999])),
                              quantum=draw(st.sampled_from([0.0, 0.1, 1e-7]))))
    # The first sensor's axis along a segment, or an edge of its sector parallel to one.
    first_phi = sensors[0].phi if sensors[0].phi is not None else phi
    axis = draw(st.sampled_from([seg, seg + first_phi, seg - first_phi, None]))
    theta = draw(st.floats(-4.0, 4.0, **_FINITE)) if axis is None else axis - sensors[0].mount
    return float(p[0]), float(p[1]), float(theta), float(phi), float(R), sensors, draw(st.integers(0, 10 ** 6))


def _compiled_readings(wall, x, y, theta, phi, R, sensors, seed, run, step):
    from wallchaos.model.rows import P_COSPHI, P_SINPHI
    from wallchaos.model.sensors import REPORT_WIDTH, SENSOR_WORK, W_CUR, take_readings

    brain = get_brain("linear", sensors=sensors, seed=seed)
    runs = {k: np.array([v]) for k, v in dict(phi=phi, v=1.0, alpha=1.0, R=R, r=0.0, dt=0.1, x0=x, y0=y,
                                               theta0=theta).items()}
    prm = brain.param_rows(runs)[0]
    prm[P_COSPHI], prm[P_SINPHI] = math.cos(phi), math.sin(phi)
    geo = tuple(wall.geometry(max(R, brain.max_range())))
    w = np.zeros((SENSOR_WORK + brain.ring, len(sensors)))
    rep = np.zeros(REPORT_WIDTH)
    take_readings(step, np.array([x, y, theta]), prm, geo, sensor_table(sensors), np.uint64(seed), run, w, rep)
    return w[W_CUR].copy()


def _well_conditioned(wall, x, y, th, phi, R, sensor):
    # The compiled sensor turns the heading by the mount with a rotation (cos θ cos m − sin θ sin m, …),
    # the twin by cos(θ + m): 1e-16 apart. Where a grazing ray makes the reading jump on that scale,
    # both are right for the heading each computed, so such poses are left out for a mounted sensor.
    import naive

    s_phi = sensor.phi if sensor.phi is not None else phi
    s_R = sensor.R if sensor.R is not None else R
    s = naive.sense(wall, x, y, th + sensor.mount, s_phi, s_R)
    return all(abs(naive.sense(wall, x, y, th + sensor.mount + d, s_phi, s_R) - s) < 1e-6 for d in (1e-9, -1e-9))


@pytest.mark.parametrize("name", ["square", "sawtooth", "sine"])
def test_multi_sensor_reading_matches_the_naive_twin_on_degenerate_poses(name):
    """Mount angles (±π too), own Φ (π too) and R (tiny too), noise, dropout and quantum: within 1e-12."""
    from hypothesis import assume

    from wallchaos.model.walls import get_wall

    wall = get_wall(name)

    @settings(max_examples=400, deadline=None)
    @given(_sensor_cases(wall), st.integers(0, 2 ** 32), st.integers(0, 2 ** 20))
    def check(case, seed, run):
        x, y, theta, phi, R, sensors, step = case
        for sen in sensors:
            if sen.mount != 0.0:
                assume(_well_conditioned(wall, x, y, theta, phi, R, sen))
        got = _compiled_readings(wall, x, y, theta, phi, R, sensors, seed, run, step)
        for i, sen in enumerate(sensors):
            nc._INDEX[id(sen)] = i
            want = nc.reading(wall, sen, x, y, theta, phi, R, seed, run, step)
            assert abs(got[i] - want) <= 1e-12, (i, sen, got[i], want)

    check()


@njit(_nrt=False)
def _read_both_ways(n, s, st_pose, prm, geo, tab, w, rep, w_stage):
    """take_readings at ``s`` then stage_readings at ``st_pose`` (x, y, θ), into ``w``/``rep`` and ``w_stage``."""
    take_readings(n, s, prm, geo, tab, np.uint64(7), 3, w, rep)
    for i in range(w.shape[0]):
        for j in range(w.shape[1]):
            w_stage[i, j] = w[i, j]
    th = st_pose[2]
    stage_readings(st_pose[0], st_pose[1], math.cos(th), math.sin(th), prm, geo, tab, w_stage)


@pytest.mark.parametrize("name", ["square", "sawtooth", "sine"])
def test_plain_sensor_takes_the_general_path_s_numbers(name):
    """MODEL.md's one sensor has its own short path (T_PLAIN): bit for bit the general loop's
    readings, report and work rows, on the degenerate poses above and on non-finite ones."""
    from wallchaos.model.walls import get_wall

    wall = get_wall(name)
    tab = sensor_table(DEFAULT_SENSORS)
    general = tab.copy()
    general[0, T_PLAIN] = 0.0
    assert tab[0, T_PLAIN] == 1.0
    assert all(sensor_table([s])[0, T_PLAIN] == 0.0 for s in (Sensor(mount=0.1), Sensor(phi=1.0), Sensor(R=2.0),
                                                            Sensor(noise=0.1), Sensor(delay=1), Sensor(quantum=0.1),
                                                            Sensor(dropout=0.1)))
    assert sensor_table([Sensor(), Sensor()])[:, T_PLAIN].tolist() == [1.0, 1.0]  # but two are not one

    @settings(max_examples=300, deadline=None)
    @given(_sensor_cases(wall), st.sampled_from([None, math.nan, math.inf]), st.integers(0, 2))
    def check(case, bad, slot):
        x, y, theta, phi, R, _sensors, step = case
        pose = np.array([x, y, theta])
        stage = pose + np.array([0.05, -0.02, 0.01])
        if bad is not None:
            (pose if slot < 2 else stage)[slot % 3 if slot < 2 else 0] = bad
        runs = {k: np.array([v]) for k, v in dict(phi=phi, v=1.0, alpha=1.0, R=R, r=0.0, dt=0.1).items()}
        prm = get_brain("linear").param_rows(runs)[0]
        prm[P_COSPHI], prm[P_SINPHI] = math.cos(phi), math.sin(phi)
        geo = tuple(wall.geometry(R))
        out = []
        for t in (tab, general):
            w = np.full((SENSOR_WORK + 1, 1), -1.0)
            rep = np.full(REPORT_WIDTH, -1.0)
            ws = np.empty_like(w)
            _read_both_ways(step, pose, stage, prm, geo, t, w, rep, ws)
            out.append((w, rep, ws))
        for a, b in zip(*out):
            np.testing.assert_array_equal(a, b)

    check()
