"""The kernels' row layouts: slots by name, widths derived, rows filled by name."""

import math

import numpy as np
import pytest

from wallchaos.integrate.rk4 import batch_runs, run_params, run_rows
from wallchaos.model import rows
from wallchaos.model.laws import LAWS
from wallchaos.model.params import ParameterError


def test_slots_are_the_layouts_positions_and_widths_follow():
    assert rows.N_STATE == len(rows.STATE.names) == 3
    assert rows.N_PARAM == len(rows.PARAMS.names)
    assert (rows.S_X, rows.S_Y, rows.S_THETA) == tuple(rows.STATE.slot(n) for n in ("x", "y", "theta"))
    consts = {n: getattr(rows, n) for n in dir(rows) if n.startswith("P_")}
    assert sorted(consts.values()) == list(range(rows.N_PARAM))  # every slot named once


def test_param_and_state_rows_are_filled_by_name():
    runs = batch_runs(phi=[0.5, 2.0], v=2.0, alpha=[0.5, 1.5], R=5.0, r=[1.0, 4.5], dt=0.05, x0=3.0, y0=-1.0,
                      theta0=0.25)
    prm = rows.param_rows(runs, LAWS["saturated"].number)
    assert prm.shape == (2, rows.N_PARAM)
    np.testing.assert_array_equal(prm[:, rows.P_PHI], [0.5, 2.0])
    np.testing.assert_array_equal(prm[:, rows.P_ALPHA], [0.5, 1.5])
    np.testing.assert_array_equal(prm[:, rows.P_SET], [1.0, 4.5])
    assert (prm[:, rows.P_V] == 2.0).all() and (prm[:, rows.P_R] == 5.0).all() and (prm[:, rows.P_DT] == 0.05).all()
    np.testing.assert_array_equal(prm[:, rows.P_COSPHI], np.cos([0.5, 2.0]))
    assert (prm[:, rows.P_LAW] == 2).all()
    st = rows.state_rows(runs)
    np.testing.assert_array_equal(st, [[3.0, -1.0, 0.25]] * 2)


def test_one_run_row_uses_libm_trig_like_simulate_always_has():
    p = run_params(phi=0.7, R=4.5)
    row = run_rows(p, "linear")
    assert row[rows.P_COSPHI] == math.cos(0.7) and row[rows.P_SINPHI] == math.sin(0.7)
    assert row[rows.P_R] == 4.5 and row[rows.P_LAW] == 0


def test_a_layout_refuses_duplicates_and_rows_refuse_missing_or_unknown_names():
    with pytest.raises(ValueError, match="twice"):
        rows.RowLayout(("x", "x"))
    with pytest.raises(ParameterError, match="missing"):
        rows.STATE.rows({"x": 0.0, "y": 0.0}, 1)
    with pytest.raises(ParameterError, match="unknown"):
        rows.STATE.rows({"x": 0.0, "y": 0.0, "theta": 0.0, "rho": 1.0}, 1)
