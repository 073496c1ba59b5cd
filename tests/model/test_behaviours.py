"""The library of behaviours against their naive twins (tests/naive_behaviours.py).

The compiled law and update are called from a small @njit harness, as the integrators
call them; the twins are plain Python. States, readings, parameters and memories are
drawn by hypothesis, including the degenerate readings s = R (nothing seen), s = r and
s = 0; behaviours with discrete memory are also stepped several times (three RK4-like
stage calls, then the update) and compared slot by slot after every step.
"""

import json
import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from numba import njit

import naive_behaviours as naive
from wallchaos.model.behaviours import (BEHAVIOURS, DELAY_BUFFER, NEURAL_HIDDEN, Behaviour, load_weights)
from wallchaos.model.controllers import S_MEM, call_law, invoke_update
from wallchaos.model.laws import LAWS
from wallchaos.model.params import ParameterError
from wallchaos.model.rows import N_STATE, P_ALPHA, P_DT, P_R, P_SET

MATCH = 1e-12


@njit
def _law(f, t, s, r, p, ds):
    return call_law(f, t, s, r, p, ds)


@njit
def _update(f, t, s, r, p):
    invoke_update(f, t, s, r, p)


def _close(a, b):
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    return abs(a - b) <= MATCH * max(1.0, abs(a), abs(b))


finite = st.floats(-5.0, 5.0, allow_nan=False)
positive = st.floats(0.05, 5.0)

# Parameters each behaviour is drawn with: every value inside its allowed range.
PARAM_STRATEGIES = {
    "pd": dict(kp=finite, kd=finite, tau_d=positive),
    "pid": dict(kp=finite, ki=finite, kd=finite, tau_d=positive, omega_max=positive, t_track=positive),
    "dead_band": dict(band_on=st.floats(0.0, 3.0), band_off=st.floats(0.0, 3.0)),
    "delayed": dict(gain=finite, lag=st.integers(1, DELAY_BUFFER - 1).map(float)),
    "braitenberg": dict(k_diff=finite, k_sum=finite),
    "wall_fsm": dict(near=st.floats(0.01, 1.0), release=st.floats(0.01, 1.5), omega_turn=positive,
                     omega_search=st.floats(0.0, 3.0)),
    "adaptive": dict(k0=finite, a_m=positive, gamma=st.floats(0.0, 5.0)),
    "neural": {k: finite for k in naive.PARAMS["neural"]},
}


def _memory_strategy(name):
    slots = naive.MEMORY[name]
    if name in ("dead_band",):
        return st.tuples(st.sampled_from([0.0, 1.0]))
    if name == "wall_fsm":
        return st.tuples(st.sampled_from([0.0, 1.0, 2.0]))
    if name == "delayed":
        return st.tuples(st.integers(0, 100).map(float), st.floats(0.0, 100.0),
                         *[st.floats(0.0, 4.0)] * DELAY_BUFFER)
    return st.tuples(*[finite] * len(slots))


@st.composite
def cases(draw, name):
    c = BEHAVIOURS[name]
    R = draw(st.floats(0.5, 6.0))
    r_set = draw(st.floats(0.0, 1.0)) * R
    p = np.zeros(c.param_width)
    p[P_ALPHA] = draw(st.floats(0.05, 3.0))
    p[P_R] = R
    p[P_SET] = r_set
    p[P_DT] = draw(st.sampled_from([0.1, 0.05, 0.013]))
    params = {k: draw(s) for k, s in PARAM_STRATEGIES[name].items()}
    for k, x in params.items():
        p[c.param_slot(k)] = x
    reading = st.one_of(st.floats(0.0, 1.0).map(lambda u: u * R), st.sampled_from([R, r_set, 0.0]))
    readings = np.array([draw(reading) for _ in range(c.sensors)])
    s = np.concatenate([[draw(finite), draw(finite), draw(finite)], draw(_memory_strategy(name))])
    t = draw(st.floats(0.0, 200.0))
    return t, s, readings, p


def _compare_law(name, t, s, r, p):
    c = BEHAVIOURS[name]
    ds = np.zeros_like(s)
    ds_naive = [0.0] * s.size
    w = _law(c.law, t, s, r, p, ds)
    w_naive = naive.LAWS[name](t, list(s), list(r), list(p), ds_naive)
    assert _close(w, w_naive), (name, w, w_naive)
    for k in range(N_STATE, s.size):
        assert _close(ds[k], ds_naive[k]), (name, k, ds[k], ds_naive[k])
    return w


@pytest.mark.parametrize("name", list(BEHAVIOURS))
def test_every_behaviour_has_a_twin_with_its_slots(name):
    c = BEHAVIOURS[name]
    assert isinstance(c, Behaviour)
    assert list(c.param_names) == naive.PARAMS[name]
    assert list(c.memory + c.discrete) == naive.MEMORY[name]
    assert (c.update is not None) == (name in naive.UPDATES)
    assert c.formula and c.source == f"wallchaos.model.behaviours:{name}"


@pytest.mark.parametrize("name", list(BEHAVIOURS))
@settings(max_examples=150, deadline=None)
@given(data=st.data())
def test_law_matches_naive_twin(name, data):
    _compare_law(name, *data.draw(cases(name)))


@pytest.mark.parametrize("name", list(naive.UPDATES))
@settings(max_examples=60, deadline=None)
@given(data=st.data())
def test_steps_with_updates_match_naive_twin(name, data):
    """Several steps: law at t_n, t_n + Δt/2, t_n + Δt, then the update at t_n + Δt."""
    c = BEHAVIOURS[name]
    t, s, r, p = data.draw(cases(name))
    if name == "delayed":  # start from an empty history, as a run does, and run past the buffer's wrap
        s[S_MEM:] = c.memory_row()
        t = 0.0
    s_naive = list(s)
    dt = p[P_DT]
    n_steps = data.draw(st.integers(1, 80 if name == "delayed" else 25))
    R = p[P_R]
    reading = st.one_of(st.floats(0.0, 1.0).map(lambda u: u * R), st.sampled_from([R, p[P_SET], 0.0]))
    for n in range(n_steps):
        t_n = t + n * dt
        for f in (0.0, 0.5, 1.0):
            rr = np.array([data.draw(reading) for _ in range(c.sensors)])
            assert s.tolist() == s_naive
            _compare_law(name, t_n + f * dt, s, rr, p)
        rr = np.array([data.draw(reading) for _ in range(c.sensors)])
        _update(c.update, t_n + dt, s, rr, p)
        naive.UPDATES[name](t_n + dt, s_naive, list(rr), list(p))
        assert s.tolist() == s_naive, (name, n)


def _row(c, **params):
    p = np.zeros(c.param_width)
    p[P_ALPHA], p[P_R], p[P_SET], p[P_DT] = 0.7, 4.0, 3.0, 0.1
    for k, v in c.defaults.items():
        p[c.param_slot(k)] = v
    for k, v in params.items():
        p[c.param_slot(k)] = v
    return p


@pytest.mark.parametrize("name, neutral", [
    ("pd", dict(kd=0.0)), ("pid", dict(ki=0.0, kd=0.0, omega_max=1e9)), ("dead_band", dict(band_on=0.0, band_off=0.0)),
    ("delayed", dict(gain=0.0)), ("adaptive", dict(gamma=0.0)), ("wall_fsm", {}),
])
def test_neutral_parameters_give_the_linear_law(name, neutral):
    c = BEHAVIOURS[name]
    p = _row(c, **neutral)
    s = np.concatenate([[0.0, 0.0, 0.0], c.memory_row()])
    for reading in (0.0, 1.3, 3.0, 3.9):
        if name == "wall_fsm" and reading < 1.5:
            continue  # below near·r the follower is in its corner mode, by design
        w = _law(c.law, 1.0, s, np.array([reading]), p, np.zeros_like(s))
        assert w == 0.7 * (reading - 3.0)


def test_neural_default_is_the_saturated_law_and_braitenberg_neutral_is_linear_on_the_left():
    c = BEHAVIOURS["neural"]
    p = _row(c)
    for reading in (0.0, 2.2, 3.0, 4.0):
        w = _law(c.law, 0.0, np.zeros(3), np.array([reading]), p, np.zeros(3))
        assert w == pytest.approx(0.7 * math.tanh(reading - 3.0), abs=1e-15)
    b = BEHAVIOURS["braitenberg"]
    w = _law(b.law, 0.0, np.zeros(3), np.array([2.5, 4.0]), _row(b), np.zeros(3))
    assert w == pytest.approx(0.7 * (2.5 - 3.0), abs=1e-15)


def test_pid_integral_does_not_wind_up_while_saturated():
    """A constant large error: plain integration grows q without bound, back-calculation holds it near the limit."""
    c = BEHAVIOURS["pid"]
    p = _row(c, kp=1.0, ki=1.0, kd=0.0, omega_max=0.5, t_track=0.5)
    s = np.concatenate([[0.0, 0.0, 0.0], c.memory_row()])
    ds = np.zeros_like(s)
    for _ in range(2000):  # explicit Euler on q, error e = 1
        w = _law(c.law, 0.0, s, np.array([4.0]), p, ds)
        s[S_MEM] += 0.01 * ds[S_MEM]
    assert w == 0.5
    # steady state of q' = α ki e + (ω_max − (α kp e + q))/T_t = 0
    q_star = 0.5 - 0.7 + 0.5 * 0.7
    assert s[S_MEM] == pytest.approx(q_star, abs=1e-6)


def test_delayed_sees_the_reading_m_steps_back():
    c = BEHAVIOURS["delayed"]
    p = _row(c, gain=1.0, lag=3.0)
    s = np.concatenate([[0.0, 0.0, 0.0], c.memory_row()])
    readings = [0.5 + 0.1 * k for k in range(40)]
    for n, x in enumerate(readings, start=1):
        _update(c.update, n * 0.1, s, np.array([x]), p)
    n = len(readings)
    # at the start of step n + 1, s(t − 3Δt) is the reading of step n − 3; halfway, halfway to step n − 2
    w0 = _law(c.law, n * 0.1, s, np.array([3.0]), p, np.zeros_like(s))
    w_half = _law(c.law, n * 0.1 + 0.05, s, np.array([3.0]), p, np.zeros_like(s))
    assert w0 == pytest.approx(readings[n - 4] - 3.0, abs=1e-12)
    assert w_half == pytest.approx(0.5 * (readings[n - 4] + readings[n - 3]) - 3.0, abs=1e-12)
    bad = _row(c, lag=0.0)
    assert math.isnan(_law(c.law, 0.0, s, np.array([3.0]), bad, np.zeros_like(s)))


@pytest.mark.parametrize("name, overrides, message", [
    ("pd", {"tau_d": 0.0}, r"tau_d must be in \(0, inf\), got 0.0"),
    ("pid", {"omega_max": -1.0}, "omega_max"),
    ("delayed", {"lag": 2.5}, r"lag must be an integer in \[1, 31\], got 2.5"),
    ("delayed", {"lag": np.array([3.0, 32.0])}, "got 32.0"),
    ("dead_band", {"band_off": 0.6}, "band_off must be <= band_on"),
    ("wall_fsm", {"near": 0.9, "release": 0.5}, "near must be <= release"),
    ("adaptive", {"gamma": -0.1}, "gamma"),
    ("neural", {"w1_9": 1.0}, "no parameter 'w1_9'"),
])
def test_bad_parameters_are_refused_by_name(name, overrides, message):
    with pytest.raises(ParameterError, match=message):
        BEHAVIOURS[name].param_values(overrides)


def test_every_default_is_accepted():
    for c in BEHAVIOURS.values():
        values = c.param_values()
        assert {k: float(v) for k, v in values.items()} == c.defaults


# --- weights files ---------------------------------------------------------------------------
def _weights(h):
    rng = np.random.default_rng(h)
    return {"w1": rng.normal(size=h), "b1": rng.normal(size=h), "w2": rng.normal(size=h), "b2": rng.normal()}


@pytest.mark.parametrize("suffix", [".npz", ".json"])
def test_load_weights_pads_and_round_trips(tmp_path, suffix):
    w = _weights(3)
    path = tmp_path / f"net{suffix}"
    if suffix == ".npz":
        np.savez(path, w1=w["w1"].reshape(3, 1), b1=w["b1"], w2=w["w2"].reshape(1, 3), b2=np.array([w["b2"]]))
    else:
        path.write_text(json.dumps({k: np.asarray(v).tolist() for k, v in w.items()}))
    params = load_weights(path)
    c = BEHAVIOURS["neural"]
    assert set(params) == set(c.param_names)
    assert params["w1_2"] == w["w1"][2] and params["w2_5"] == 0.0 and params["b2"] == w["b2"]
    p = _row(c, **params)
    e = 3.3 - 3.0
    expected = 0.7 * (w["b2"] + sum(w["w2"][j] * math.tanh(w["w1"][j] * e + w["b1"][j]) for j in range(3)))
    assert _law(c.law, 0.0, np.zeros(3), np.array([3.3]), p, np.zeros(3)) == pytest.approx(expected, rel=1e-13)
    c.param_values(params)


@pytest.mark.parametrize("content, message", [
    ({"w1": [1.0], "b1": [0.0], "w2": [1.0]}, r"missing \['b2'\]"),
    ({"w1": [1.0], "b1": [0.0], "w2": [1.0], "b2": 0.0, "w3": [1.0]}, r"unknown \['w3'\]"),
    ({"w1": [1.0] * (NEURAL_HIDDEN + 1), "b1": [0.0] * 9, "w2": [1.0] * 9, "b2": 0.0}, "w1 has shape"),
    ({"w1": [1.0, 2.0], "b1": [0.0], "w2": [1.0, 1.0], "b2": 0.0}, "same length"),
    ({"w1": [[1.0, 2.0], [3.0, 4.0]], "b1": [0.0, 0], "w2": [1.0, 1.0], "b2": 0.0}, "w1 has shape"),
    ({"w1": [1.0], "b1": [0.0], "w2": [1.0], "b2": [0.0, 1.0]}, "b2 has shape"),
    ({"w1": [1.0], "b1": [0.0], "w2": [float("nan")], "b2": 0.0}, "w2 holds a value that is not finite"),
])
def test_bad_weights_files_name_the_file_and_array(tmp_path, content, message):
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(content))
    with pytest.raises(ParameterError, match=rf"bad\.json.*{message}"):
        load_weights(path)


def test_weights_file_missing_unreadable_or_of_another_kind(tmp_path):
    with pytest.raises(ParameterError, match="does not exist"):
        load_weights(tmp_path / "none.npz")
    (tmp_path / "w.txt").write_text("1 2 3")
    with pytest.raises(ParameterError, match="not .npz or .json"):
        load_weights(tmp_path / "w.txt")
    (tmp_path / "w.json").write_text("{not json")
    with pytest.raises(ParameterError, match="w.json cannot be read"):
        load_weights(tmp_path / "w.json")


def test_the_numbered_laws_are_not_repeated():
    assert not set(BEHAVIOURS) & set(LAWS)


# --- through the integrators ----------------------------------------------------------------
NEUTRAL = {"pd": dict(kd=0.0), "dead_band": dict(band_on=0.0, band_off=0.0), "delayed": dict(gain=0.0),
           "adaptive": dict(gamma=0.0)}


@pytest.mark.parametrize("wall", ["square", "sawtooth"])
def test_neutral_behaviours_run_the_linear_law_bit_for_bit(wall):
    from wallchaos.integrate.rk4 import batch_section

    kw = dict(phi=np.array([0.3, 1.2, 2.9]), y0=-2.0, steps=3000)
    ref = batch_section(wall, law="linear", **kw)
    for name, params in NEUTRAL.items():
        got = batch_section(wall, law=name, law_params=params, **kw)
        for var in ("y", "theta", "x_final", "y_final"):
            assert np.array_equal(got[var].values, ref[var].values), (name, var)


def test_every_behaviour_runs_finite_and_a_bad_parameter_stops_nothing_but_is_refused():
    from wallchaos.integrate.rk4 import batch_section
    from wallchaos.model.sensors import Sensor

    for name in BEHAVIOURS:
        kw = {}
        if name == "braitenberg":
            kw["sensors"] = (Sensor(mount=0.4, phi=0.4), Sensor(mount=-0.4, phi=0.4))
        ds = batch_section("square", phi=0.8, y0=np.array([-1.0, -4.0]), steps=2000, law=name, **kw)
        assert np.isfinite(ds["x_final"].values).all() and ds.sizes["crossing"] > 0, name
    with pytest.raises(ParameterError, match="lag must be an integer in"):
        batch_section("square", phi=0.8, steps=10, law="delayed", law_params={"lag": 40})
