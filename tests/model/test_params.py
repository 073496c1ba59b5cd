import math

import numpy as np
import pytest

from wallchaos.model.params import ParameterError, RobotParams, check_steps, format_phi, parse_phi


@pytest.mark.parametrize("text, value", [
    ("0.93", 0.93), ("19/64pi", 19 / 64 * math.pi), ("0.25pi", 0.25 * math.pi), ("pi/4", math.pi / 4),
    ("3pi/4", 0.75 * math.pi), ("pi", math.pi), ("15/16 pi", 15 / 16 * math.pi), ("1π", math.pi),
    ("1e-1", 0.1), (0.5, 0.5), ("121/128pi", 121 / 128 * math.pi),
])
def test_parse_phi(text, value):
    assert parse_phi(text) == pytest.approx(value, rel=1e-15)


@pytest.mark.parametrize("text", ["", "pie", "1/0pi", "abc", "pi pi", "1/2/3"])
def test_parse_phi_rejects(text):
    with pytest.raises(ParameterError, match="phi"):
        parse_phi(text)


def test_format_phi_round_trip():
    for k in (1, 19, 32, 64):
        phi = k * math.pi / 64
        assert parse_phi(format_phi(phi).replace("π", "pi")) == pytest.approx(phi)
    assert format_phi(0.123) == "0.123"


def test_defaults_follow_model():
    p = RobotParams(phi="pi/2")
    assert (p.v, p.alpha, p.R, p.r, p.dt) == (1.0, 1.0, 4.0, 3.0, 0.1)
    with pytest.raises(AttributeError):
        p.phi = 1.0  # frozen


@pytest.mark.parametrize("kwargs, pattern", [
    (dict(phi=0.0), r"phi must be in \(0, pi\], got 0.0"),
    (dict(phi=-1.0), r"phi must be in \(0, pi\]"),
    (dict(phi=math.pi + 1e-9), r"phi must be in \(0, pi\]"),
    (dict(phi="2pi"), r"phi must be in \(0, pi\], got 6.28"),
    (dict(phi=float("nan")), r"phi must be a finite number, got nan"),
    (dict(phi=1.0, R=0.0), r"R must be > 0, got 0.0"),
    (dict(phi=1.0, R=-4), r"R must be > 0, got -4"),
    (dict(phi=1.0, r=-0.1), r"r must be in \[0, R\] = \[0, 4\], got -0.1"),
    (dict(phi=1.0, r=4.5), r"r must be in \[0, R\] = \[0, 4\], got 4.5"),
    (dict(phi=1.0, alpha=0.0), r"alpha must be > 0"),
    (dict(phi=1.0, v=-1.0), r"v must be > 0"),
    (dict(phi=1.0, dt=0.0), r"dt must be > 0"),
    (dict(phi=1.0, dt=float("inf")), r"dt must be a finite number, got inf"),
    (dict(phi=1.0, v="fast"), r"v must be a finite number, got 'fast'"),
    (dict(phi=1.0, alpha=True), r"alpha must be a finite number"),
])
def test_bad_parameters_name_value_and_range(kwargs, pattern):
    with pytest.raises(ParameterError, match=pattern):
        RobotParams(**kwargs)


def test_edge_values_are_legal():
    RobotParams(phi=math.pi)
    RobotParams(phi=1.0, r=0.0)
    RobotParams(phi=1.0, r=4.0)


@pytest.mark.parametrize("value", [0, -3, 1.5, "ten", float("nan"), float("inf"), True, None])
def test_steps_must_be_positive_integers(value):
    with pytest.raises(ParameterError, match="steps must be a positive integer"):
        check_steps("steps", value)


def test_steps_accepts_whole_floats():
    assert check_steps("steps", 30000.0) == 30000
    assert check_steps("steps", np.int64(7)) == 7
