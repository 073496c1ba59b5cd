"""Sensors: validation, parsing, the counter-based noise generator against its naive twin, the brain's checks."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import naive_controllers as nc
from wallchaos.model.brain import get_brain
from wallchaos.model.params import ParameterError
from wallchaos.model.sensors import (DEFAULT_SENSORS, Sensor, get_sensors, normal_kernel, parse_sensor, ring_rows,
                                     sensor_table, uniform_kernel)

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
