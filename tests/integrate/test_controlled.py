"""Controllers and sensors through the RK4 runners: bitwise against the built-in law, naive twins, noise, failures."""

import math
import warnings
from pathlib import Path

import numba
import numpy as np
import pytest

import naive_controllers as nc
import wallchaos as wc
from wallchaos import config
from wallchaos.integrate.rk4 import RunStopped
from wallchaos.model.controllers import load_controller
from wallchaos.model.params import ParameterError
from wallchaos.model.sensors import Sensor
from wallchaos.model.walls import BUILTIN_WALLS

EXAMPLES = Path(__file__).resolve().parent.parent / "controller_examples.py"


def ctl(name):
    return load_controller(f"{EXAMPLES}:{name}")


TRAJ = ["x", "y", "theta_unwrapped", "s", "sensed_x", "sensed_y", "segment", "copy", "kind"]
SECTION = ["k", "t", "y", "theta", "direction", "count", "x_final", "y_final", "theta_final"]


@pytest.mark.parametrize("wall", list(BUILTIN_WALLS))
def test_user_linear_law_is_the_built_in_bit_for_bit(wall):
    a = wc.simulate(wall, phi=19 / 64 * math.pi, steps=3000)
    b = wc.simulate(wall, phi=19 / 64 * math.pi, steps=3000, law=ctl("linear_copy"))
    for v in TRAJ:
        np.testing.assert_array_equal(a[v].values, b[v].values, err_msg=v)
    phis = math.pi * np.arange(1, 9) / 8
    A = wc.batch_section(wall, phi=phis, y0=[-1.0, -2.0, -3.0, -4.0] * 2, steps=4000)
    B = wc.batch_section(wall, phi=phis, y0=[-1.0, -2.0, -3.0, -4.0] * 2, steps=4000,
                         law=ctl("linear_copy"))
    for v in SECTION:
        np.testing.assert_array_equal(A[v].values, B[v].values, err_msg=v)
    assert B.attrs["controller"] == "linear_copy" and B.attrs["controller_source"].endswith(":linear_copy")
    assert np.isnan(B["stopped_at"].values).all()


@pytest.mark.parametrize("wall", ["square", "sine"])
def test_a_specialised_controller_gives_the_same_numbers(wall):
    # Kernels compiled around the law (Controller.specialised) against the shared kernel that
    # calls it through a pointer: the same arithmetic, so the same bits; with continuous memory too.
    phis = math.pi * np.arange(1, 9) / 8
    for name in ("linear_copy", "pi_law"):
        c = ctl(name)
        s = c.specialised()
        assert s.specialise and not c.specialise and type(s.kernel_law).__name__ == "LawToken"
        a = wc.simulate(wall, phi=19 / 64 * math.pi, steps=2000, law=c)
        b = wc.simulate(wall, phi=19 / 64 * math.pi, steps=2000, law=s)
        for v in a.data_vars:
            np.testing.assert_array_equal(a[v].values, b[v].values, err_msg=f"{name} {v}")
    A = wc.batch_section(wall, phi=phis, y0=-2.0, steps=3000, law=ctl("linear_copy"))
    B = wc.batch_section(wall, phi=phis, y0=-2.0, steps=3000, law=ctl("linear_copy").specialised())
    for v in SECTION:
        np.testing.assert_array_equal(A[v].values, B[v].values, err_msg=v)


def test_exact_undelayed_sensors_are_the_plain_sensor_bit_for_bit():
    # σ = 0, dropout 0, quantum 0, τ = 0 on the first sensor, extra sensors present: the
    # controller path (the built-in law's compiled twin) must reproduce the numbered path.
    a = wc.simulate("sawtooth", phi=0.6, steps=2000)
    b = wc.simulate("sawtooth", phi=0.6, steps=2000,
                    sensors=[Sensor(noise=0.0, delay=0, quantum=0.0), Sensor(mount=1.0, noise=0.3, delay=4)])
    assert b.attrs["controller"] == "linear"
    for v in TRAJ:
        np.testing.assert_array_equal(a[v].values, b[v].values, err_msg=v)
    np.testing.assert_array_equal(a["s"].values, b["reading"].values[:, 0])


def _naive_run(wall, law, update, s0, steps, sensors, phi, params=(), seed=0, run=0, **kw):
    p = dict(v=1.0, alpha=1.0, R=4.0, r=3.0, dt=0.1)
    p.update(kw)
    return nc.trajectory(wc.get_wall(wall), law, update, s0, steps, sensors=sensors, phi=phi, params=params,
                         seed=seed, run=run, **p)


def test_continuous_memory_against_a_naive_rk4_twin():
    def law(t, s, rd, p):
        e = rd[0] - p["r"]
        return p["alpha"] * e + p["ki"] * s[3], (e,), p["v"]

    steps = 300
    got = wc.simulate("square", phi=0.7, steps=steps, law=ctl("pi_law"), law_params={"ki": 0.3})
    ref = _naive_run("square", law, None, (0.0, -2.0, 0.0, 0.5), steps, [Sensor()], 0.7, params={"ki": 0.3})
    ref = np.array(ref)
    np.testing.assert_allclose(got["x"].values, ref[:, 0], atol=1e-9)
    np.testing.assert_allclose(got["theta_unwrapped"].values, ref[:, 2], atol=1e-9)
    np.testing.assert_allclose(got["z"].values, ref[:, 3], atol=1e-9)
    assert got.attrs["law_params"] == '{"ki": 0.3}'


def test_discrete_update_against_a_naive_twin():
    def law(t, s, rd, p):
        gain = 1.5 if s[4] > 0.5 else 1.0
        return gain * p["alpha"] * (rd[0] - p["r"]), (0.0, 0.0), p["v"]

    def update(t, s, rd, p):
        n, mode = s[3] + 1.0, s[4]
        if rd[0] < p["r"]:
            mode = 1.0 - mode
        return s[:3] + (n, mode)

    steps = 400
    got = wc.simulate("triangle", phi=1.1, steps=steps, law=ctl("moded"))
    ref = np.array(_naive_run("triangle", law, update, (0.0, -2.0, 0.0, 0.0, 0.0), steps, [Sensor()], 1.1))
    np.testing.assert_array_equal(got["n"].values, np.arange(steps + 1))
    np.testing.assert_array_equal(got["mode"].values, ref[:, 4])
    np.testing.assert_allclose(got["y"].values, ref[:, 1], atol=1e-9)


SENSOR_SETS = [
    [Sensor(mount=0.4, phi=0.3, R=3.0), Sensor(mount=-1.2, phi=1.0), Sensor(mount=math.pi, R=2.0)],
    [Sensor(noise=0.05), Sensor(mount=0.8, dropout=0.2, quantum=0.1), Sensor(mount=-0.8, delay=3, noise=0.02)],
    [Sensor(delay=5, quantum=0.05), Sensor(mount=2.0, phi=math.pi, delay=1), Sensor(mount=-0.3, dropout=0.5)],
]


@pytest.mark.parametrize("k", range(len(SENSOR_SETS)))
def test_three_sensors_with_imperfections_against_the_naive_twin(k):
    sensors = SENSOR_SETS[k]

    def law(t, s, rd, p):
        return p["alpha"] * (rd[0] - p["r"]) + 0.1 * (rd[1] - rd[2]), (), p["v"]

    steps, seed = 250, 17 + k
    got = wc.simulate("sine", phi=0.9, y0=-2.5, steps=steps, law=ctl("three_eyes"), sensors=sensors, seed=seed)
    ref = np.array(_naive_run("sine", law, None, (0.0, -2.5, 0.0), steps, sensors, 0.9, seed=seed))
    np.testing.assert_allclose(got["x"].values, ref[:, 0], atol=1e-8)
    np.testing.assert_allclose(got["theta_unwrapped"].values, ref[:, 2], atol=1e-8)
    # The readings the controller saw at each grid state, against the naive ones there.
    wall = wc.get_wall("sine")
    for n in range(0, steps, 37):
        x, y, th = ref[n, :3]
        for i, sen in enumerate(sensors):
            m = max(n - sen.delay, 0)
            xm, ym, thm = ref[m, :3]
            want = nc.reading(wall, sen, xm, ym, thm, 0.9, 4.0, seed, 0, m)
            assert abs(got["reading"].values[n, i] - want) <= 1e-8, (n, i)
    assert '"delay"' in got.attrs["sensors"] and got.attrs["seed"] == seed


def test_speed_is_set_through_d_speed():
    got = wc.simulate("flat", phi=0.5, steps=50, law=ctl("slow_down"))
    step = np.hypot(np.diff(got["x"].values), np.diff(got["y"].values))
    assert np.all(step < 0.051) and np.all(step > 0.049)


def _noisy_batch(**kw):
    phis = math.pi * np.arange(1, 13) / 12
    return wc.batch_section("square", phi=phis, steps=3000, law=ctl("three_eyes"), seed=kw.pop("seed", 5),
                            sensors=[Sensor(noise=0.05, dropout=0.05), Sensor(mount=0.7, noise=0.1, delay=2),
                                     Sensor(mount=-0.7, quantum=0.2)], **kw)


def test_noise_is_reproducible_across_threads_batches_and_groups(monkeypatch):
    ref = _noisy_batch()
    threads = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        one = _noisy_batch()
    finally:
        numba.set_num_threads(threads)
    serial = _noisy_batch(parallel=False)
    monkeypatch.setattr(config, "BUFFER_POINTS", 700)  # several groups of runs
    grouped = _noisy_batch()
    for other in (one, serial, grouped):
        for v in SECTION:
            np.testing.assert_array_equal(ref[v].values, other[v].values, err_msg=v)
    # A run alone in a batch, given its key, is the same run.
    j = 7
    alone = wc.batch_section("square", phi=math.pi * (j + 1) / 12, steps=3000, law=ctl("three_eyes"), seed=5,
                             sensors=[Sensor(noise=0.05, dropout=0.05), Sensor(mount=0.7, noise=0.1, delay=2),
                                      Sensor(mount=-0.7, quantum=0.2)], run_keys=[j])
    f, c = int(ref["first"][j]), int(ref["count"][j])
    np.testing.assert_array_equal(alone["y"].values, ref["y"].values[f:f + c])
    other_seed = _noisy_batch(seed=6)
    assert not np.array_equal(other_seed["y_final"].values, ref["y_final"].values)


def test_a_nan_mid_run_stops_that_run_with_its_time_and_state():
    # Stage 4 of step 49 (t = 5.0) returns NaN: the run ends at its last finite state, t = 4.9.
    with pytest.warns(RunStopped, match=r"run 1 at t = 4\.9"):
        got = wc.batch_section("square", phi=[0.5, 0.5, 0.5], steps=500, law=ctl("blows_up"),
                               law_params={"t_bad": np.array([1e9, 5.0, 1e9])})
    assert np.isnan(got["stopped_at"].values[[0, 2]]).all() and got["stopped_at"].values[1] == pytest.approx(4.9)
    assert np.isfinite(got["x_final"].values).all()
    assert (got["t"].values[got["run_index"].values == 1] <= 4.9).all()
    with pytest.warns(RunStopped, match=r"t = 4\.9 from state"):
        traj = wc.simulate("square", phi=0.5, steps=500, law=ctl("blows_up"))
    assert traj.attrs["stopped_at"] == pytest.approx(4.9) and traj["t"].values[-1] == pytest.approx(4.9)
    assert np.isfinite(traj["x"].values).all()


def test_a_nan_mid_run_stops_section_and_lyapunov_too():
    # The same failing controller through section() and the single-run Lyapunov exponent.
    from wallchaos.measures.lyapunov import lyapunov_exponent

    with pytest.warns(RunStopped, match=r"t = 4\.9 from state"):
        sec = wc.section("square", phi=0.5, steps=500, law=ctl("blows_up"))
    assert sec.attrs["stopped_at"] == pytest.approx(4.9) and (sec["t"].values <= 4.9).all()
    res = lyapunov_exponent("square", phi=0.5, steps=3000, law=ctl("blows_up"))
    assert math.isnan(res.flow) and math.isnan(res.transverse)


def test_bad_controllers_are_refused_before_any_work(tmp_path):
    with pytest.raises(ParameterError, match=r"nan_at_start.*controller_examples\.py.*omega = nan"):
        wc.simulate("square", phi=0.5, steps=10, law=ctl("nan_at_start"))
    with pytest.raises(ParameterError, match="no parameter 'kp'.*declares ki"):
        wc.batch_section("square", phi=0.5, steps=10, law=ctl("pi_law"), law_params={"kp": 1.0})
    with pytest.raises(ParameterError, match="does not exist"):
        wc.simulate("square", phi=0.5, steps=10, law=f"{tmp_path}/none.py:f")
    with pytest.raises(ParameterError, match="reads 3 sensor"):
        wc.simulate("square", phi=0.5, steps=10, law=ctl("three_eyes"))
    with pytest.raises(ParameterError, match="has no parameters"):
        wc.simulate("square", phi=0.5, steps=10, law="linear", law_params={"kp": 1.0})
    with pytest.raises(ParameterError, match="method 'events'"):
        wc.simulate("square", phi=0.5, steps=10, law=ctl("linear_copy"), method="events")
    with pytest.raises(ParameterError, match="unknown control law"):
        wc.simulate("square", phi=0.5, steps=10, law="no_such_law")
    with pytest.raises(ParameterError, match="seed"):
        wc.simulate("square", phi=0.5, steps=10, law=ctl("linear_copy"), seed=-1)


def test_a_law_given_by_its_source_string_and_section():
    sec = wc.section("square", phi=0.5, steps=2000, law=f"{EXAMPLES}:linear_copy")
    ref = wc.section("square", phi=0.5, steps=2000)
    np.testing.assert_array_equal(sec["y"].values, ref["y"].values)
    assert sec.attrs["control_law"] == "linear_copy" and "stopped_at" in sec.attrs
    from numba.core.errors import NumbaExperimentalFeatureWarning

    with warnings.catch_warnings():
        warnings.simplefilter("error", NumbaExperimentalFeatureWarning)
        wc.simulate("square", phi=0.5, steps=10, law=ctl("linear_copy"))  # no numba warning leaks


def test_a_second_process_loads_the_controller_path_from_the_cache():
    import json
    import os
    import subprocess
    import sys
    import textwrap

    code = textwrap.dedent(f"""
        import json, numpy as np, wallchaos as wc
        from wallchaos.integrate import rk4
        from wallchaos.model.controllers import load_controller
        c = load_controller({str(EXAMPLES)!r} + ":pi_law")
        wc.simulate("square", phi=0.5, steps=20, law=c, sensors=["noise=0.1,delay=2"])
        wc.batch_section("square", phi=[0.5, 1.0], steps=20, law=c, parallel=False)
        wc.batch_section("square", phi=[0.5, 1.0], steps=20, law=c)
        ks = [rk4._trajectory, rk4._advance_serial, rk4._advance_parallel, rk4.prime_runs]
        print(json.dumps([[sum(k.stats.cache_hits.values()), sum(k.stats.cache_misses.values())] for k in ks]))
    """)
    src = str(Path(wc.__file__).resolve().parent.parent)

    def run():
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                             env={**os.environ, "PYTHONPATH": src + os.pathsep + str(EXAMPLES.parent)})
        return json.loads(out.stdout.strip().splitlines()[-1])

    run()  # compiles what is missing, if anything
    assert run() == [[1, 0], [1, 0], [1, 0], [1, 0]]
