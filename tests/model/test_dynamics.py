"""The right-hand side: every control law turns the way MODEL.md says, by the amount its formula says.

Expected values are worked out by hand from the formulas (the reading s is exact in
each pose: R when nothing is in range, the perpendicular distance to the flat wall when
its foot is in view), never copied from the program's output.
"""

import math

import numpy as np
import pytest

import wallchaos as wc
from wallchaos.model.dynamics import rhs_kernel
from wallchaos.model.laws import LAWS
from wallchaos.model.rows import N_STATE, S_THETA, S_X, S_Y, param_rows, state_rows
from wallchaos.integrate.rk4 import batch_runs

ALPHA, V = 3.0, 1.5
FLAT = wc.get_wall("flat")


def _rhs(law, y, *, r, R=4.0, phi=math.pi / 2, theta=0.0, law_number=None):
    runs = batch_runs(phi=phi, y0=y, theta0=theta, alpha=ALPHA, v=V, R=R, r=r)
    prm = param_rows(runs, LAWS[law].number if law_number is None else law_number)[0]
    ds = np.full(N_STATE, np.nan)
    rep = rhs_kernel(state_rows(runs)[0], prm, tuple(FLAT.geometry(R)), ds)
    return ds, rep[0]


# (pose, r, e = s − r): far from the wall s = R = 4; at y = −1 below the flat wall, heading
# along it with Φ = π/2, the foot of the perpendicular is in view and s = 1.
CASES = [(-50.0, 2.0, 2.0), (-1.0, 3.0, -2.0), (-3.0, 3.0, 0.0)]
EXPECTED = {  # ω(e) for α = 3
    "linear": {2.0: 6.0, -2.0: -6.0, 0.0: 0.0},
    "bang_bang": {2.0: 3.0, -2.0: -3.0, 0.0: 0.0},
    "saturated": {2.0: 3.0 * math.tanh(2.0), -2.0: -3.0 * math.tanh(2.0), 0.0: 0.0},
}


@pytest.mark.parametrize("law", sorted(EXPECTED))
@pytest.mark.parametrize("y, r, e", CASES)
def test_turn_rate_of_each_law(law, y, r, e):
    ds, s = _rhs(law, y, r=r)
    assert s == r + e
    assert ds[S_THETA] == pytest.approx(EXPECTED[law][e], abs=1e-15)
    # Heading θ = 0: dx/dt = v, dy/dt = 0.
    assert (ds[S_X], ds[S_Y]) == (V, 0.0)


def test_saturated_is_not_tanh_of_alpha_e():
    ds, _ = _rhs("saturated", -50.0, r=2.0)
    assert abs(ds[S_THETA] - math.tanh(ALPHA * 2.0)) > 1.0   # α·tanh(2) = 2.89, tanh(6) = 0.99998
    assert ds[S_THETA] == pytest.approx(2.8920827402274507, abs=1e-14)


@pytest.mark.parametrize("law", sorted(EXPECTED))
def test_far_robot_turns_left_near_robot_turns_right(law):
    # MODEL.md: s < r turns right (clockwise, ω < 0), s > r turns left.
    assert _rhs(law, -50.0, r=2.0)[0][S_THETA] > 0
    assert _rhs(law, -1.0, r=3.0)[0][S_THETA] < 0


def test_velocity_follows_the_heading():
    ds, _ = _rhs("linear", -50.0, r=2.0, theta=2.0)
    assert ds[S_X] == V * math.cos(2.0) and ds[S_Y] == V * math.sin(2.0)


def test_impossible_law_number_in_a_row_poisons_the_run():
    ds, _ = _rhs("linear", -50.0, r=2.0, law_number=9)
    assert math.isnan(ds[S_THETA])


@pytest.mark.parametrize("law", sorted(EXPECTED))
def test_one_rk4_step_far_from_the_wall_turns_by_dt_times_omega(law):
    # s = R at every stage, so ω is constant and RK4 gives θ1 = θ0 + Δt·ω exactly (to rounding).
    ds = wc.simulate("flat", phi=1.0, y0=-100.0, r=2.0, alpha=ALPHA, steps=1, law=law)
    assert ds["theta_unwrapped"].values[1] == pytest.approx(0.1 * EXPECTED[law][2.0], rel=1e-14)
    assert ds.attrs["control_law"] == law
