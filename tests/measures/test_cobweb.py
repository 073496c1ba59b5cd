"""Cobweb data: the return map, the staircase, and the log shift's errors."""

import math

import numpy as np
import pytest

import naive_figures
import wallchaos as wc
from wallchaos.measures import PAPER_LOG_SHIFT, cobweb_from_section
from wallchaos.measures import cobweb
from wallchaos.model.params import ParameterError


@pytest.fixture(scope="module")
def sec():
    return wc.section("sawtooth", phi=19 * math.pi / 64, y0=-2.0, t_max=600)


def test_return_map_and_staircase(sec):
    ds = cobweb_from_section(sec)
    y = wc.forward(sec)["y"].values
    np.testing.assert_array_equal(ds["u"].values, y)
    np.testing.assert_array_equal(ds["u_prev"].values, y[:-1])
    np.testing.assert_array_equal(ds["u_next"].values, y[1:])
    ref = naive_figures.staircase(list(y))
    np.testing.assert_array_equal(np.column_stack([ds["stair_x"].values, ds["stair_y"].values]), np.array(ref))
    assert ds.attrs["n_forward"] == y.size and math.isnan(ds.attrs["log_shift"])


def test_log_shift(sec):
    ds = cobweb_from_section(sec, log_shift=PAPER_LOG_SHIFT, transient=0.3)
    y = wc.forward(sec)["y"].values
    y = y[math.ceil(0.3 * y.size - 1e-9):]
    np.testing.assert_allclose(ds["u"].values, np.log(y + 2.65))
    np.testing.assert_array_equal(ds["raw"].values, y)
    assert ds.attrs["log_shift"] == 2.65 and ds.attrs["transient"] == 0.3


def test_log_shift_that_does_not_fit_is_an_error_naming_it(sec):
    y = wc.forward(sec)["y"].values
    with pytest.raises(ParameterError) as exc:
        cobweb_from_section(sec, log_shift=2.6)
    msg = str(exc.value)
    assert "log_shift c = 2.6" in msg and f"y = {y[0]:.6g}" in msg and "at crossing k = 1" in msg
    assert f"{y.size} of {y.size} values" in msg and "give a shift above" in msg
    with pytest.raises(ParameterError, match="log_shift must be a finite number"):
        cobweb_from_section(sec, log_shift=float("nan"))
    with pytest.raises(ParameterError, match="log_shift"):
        cobweb("sawtooth", phi=1.0, log_shift=float("inf"), steps=10)


def test_a_robot_driving_backwards_has_no_forward_cobweb():
    sec = wc.section("flat", phi=1.0, y0=-50.0, theta0=math.pi, r=4.0, t_max=205)
    with pytest.raises(ParameterError, match=r"0 forward and 21 backward crossings.*direction='backward'"):
        cobweb_from_section(sec)
    ds = cobweb_from_section(sec, direction="backward")
    assert ds.sizes["n"] == 21 and ds.attrs["direction"] == "backward"


@pytest.mark.parametrize("kw, pattern", [
    (dict(value="s"), "value must be one of"), (dict(direction="up"), "direction must be one of"),
    (dict(transient=-0.1), r"transient must be in \[0, 1\)"),
])
def test_cobweb_refuses_bad_input(sec, kw, pattern):
    with pytest.raises(ParameterError, match=pattern):
        cobweb_from_section(sec, **kw)


def test_cobweb_runs_the_section_itself():
    ds = cobweb("square", phi="pi/4", t_max=300, value="theta")
    assert ds.attrs["value"] == "theta" and ds.attrs["wall"] == "square" and ds.sizes["n"] > 10
