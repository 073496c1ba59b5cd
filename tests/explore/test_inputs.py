"""The explorer's fields: the CLI's checks, each message tied to its field, and the server's limits."""

import math

import pytest

import wallchaos as wc
from wallchaos import config
from wallchaos.explore.inputs import FIELDS, FieldErrors, canonical, parse_diagram, parse_run
from wallchaos.model.params import DEFAULTS, PAPER_Y0, ParameterError, RobotParams


def _errors(fn, **query):
    with pytest.raises(FieldErrors) as exc:
        fn({k: str(v) for k, v in query.items()})
    return exc.value.errors


def test_defaults_are_the_projects():
    spec = parse_run({})
    p = spec.params
    assert (p.v, p.alpha, p.R, p.r, p.dt) == tuple(DEFAULTS[k] for k in ("v", "alpha", "R", "r", "dt"))
    assert (spec.x0, spec.y0, spec.theta0) == (DEFAULTS["x0"], DEFAULTS["y0"], DEFAULTS["theta0"])
    assert spec.steps == round(config.EXPLORE_T_MAX / DEFAULTS["dt"])
    assert p.phi == math.pi / 4 and spec.wall.name == "square"


def test_phi_in_the_papers_notation():
    assert parse_run({"phi": "19/64pi"}).params.phi == pytest.approx(19 * math.pi / 64, rel=0, abs=1e-15)
    assert parse_run({"phi": "0.93"}).params.phi == 0.93


@pytest.mark.parametrize("field, value", [("phi", "abc"), ("phi", "2pi"), ("phi", "0"), ("v", "-1"), ("alpha", "0"),
                                          ("R", "nan"), ("dt", "x"), ("r", "5")])
def test_robot_field_messages_are_robotparams(field, value):
    errors = _errors(parse_run, **{field: value})
    assert list(errors) == [field]
    kw = {"phi": "pi/4", field: value}
    with pytest.raises(ParameterError) as exc:
        RobotParams(**kw)
    assert errors[field] == str(exc.value)


def test_every_bad_field_is_named_at_once():
    errors = _errors(parse_run, phi="abc", v="-1", y0="inf", t_max="-3", wall="nowhere")
    assert set(errors) == {"phi", "v", "y0", "wall"}  # t_max needs a valid dt and robot first
    assert "got 'abc'" in errors["phi"] and "y0 must be a finite number" in errors["y0"]


def test_r_is_checked_against_r_max():
    assert "[0, R] = [0, 2]" in _errors(parse_run, R="2", r="3")["r"]


def test_a_wall_file_path_is_refused():
    # The server reads no file a client names, not even a wall.
    errors = _errors(parse_run, wall="/etc/passwd.csv")
    assert "wall must be one of" in errors["wall"]


def test_custom_wall_from_pasted_points():
    spec = parse_run({"wall": "custom", "points": "0,0\n5,0\n5 1\n10,1\n10,0"})
    assert spec.wall.period == 10 and spec.wall.n_segments == 4
    spec = parse_run({"wall": "custom", "points": "[[0, 0], [3, 1], [6, 0]]"})
    assert spec.wall.period == 6
    assert "does not close" in _errors(parse_run, wall="custom", points="0,0\n10,1")["points"]
    assert "line 2" in _errors(parse_run, wall="custom", points="0,0\n1,2,3")["points"]


def test_limits_are_named_in_the_message():
    msg = _errors(parse_run, t_max="1e6")["t_max"]
    assert f"{config.EXPLORE_MAX_RUN_STEPS} RK4 steps" in msg and "limit" in msg
    msg = _errors(parse_diagram, phi_count="513")["phi_count"]
    assert f"at most {config.EXPLORE_MAX_PHI_COUNT}" in msg and "limit" in msg
    msg = _errors(parse_diagram, diagram_t_max="3001")["diagram_t_max"]
    assert f"{config.EXPLORE_MAX_DIAGRAM_STEPS} RK4 steps" in msg
    pts = "\n".join(f"{i * 0.001},0" for i in range(config.EXPLORE_MAX_WALL_POINTS + 1))
    assert f"at most {config.EXPLORE_MAX_WALL_POINTS} points" in _errors(parse_run, wall="custom", points=pts)["points"]


def test_diagram_grid_is_phi_grid():
    spec = parse_diagram({})
    assert len(spec.phis) == 512 and spec.phis[0] == math.pi / 512 and spec.phis[-1] == math.pi
    assert spec.y0s == PAPER_Y0
    spec = parse_diagram({"phi_min": "pi/2", "phi_max": "3/4pi", "phi_count": "5"})
    assert spec.phis == pytest.approx([math.pi / 2 + k * math.pi / 16 for k in range(5)])
    assert "phi_max must be >= phi_min" in _errors(parse_diagram, phi_min="3/4pi", phi_max="pi/2")["phi_max"]
    assert "value must be one of y, theta" in _errors(parse_diagram, value="x")["value"]


def test_the_diagram_key_ignores_the_run_only_fields():
    assert canonical({"phi": "0.3", "y0": "-3"}) == canonical({})
    assert canonical({"R": "5"}) != canonical({})
    assert set(FIELDS) >= {"wall", "phi", "r", "R", "alpha", "v", "dt", "x0", "y0", "theta0"}


def test_same_wall_as_the_api():
    spec = parse_run({"wall": "sine", "amplitude": "2", "wavelength": "8", "n_segments": "32"})
    ref = wc.get_wall("sine", amplitude=2, wavelength=8, n=32)
    assert (spec.wall.vertices == ref.vertices).all()
    assert "amplitude must be > 0" in _errors(parse_run, amplitude="-1")["amplitude"]
