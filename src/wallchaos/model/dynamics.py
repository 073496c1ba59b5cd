"""Control laws and the right-hand side of the robot's equations of motion.

The integrator never knows which law it runs: each run's parameter row carries a law
number, and :func:`rhs_kernel` asks :func:`_omega` for ω. Adding a law means a branch in
``_omega`` and an entry in ``LAWS`` here; nothing in ``integrate`` changes. (Laws are
numbered rather than passed as compiled functions because numba cannot cache kernels
that take a function argument: every process would recompile them.)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from wallchaos.model.params import ParameterError, RobotParams
from wallchaos.model.sensor import sensor_kernel

__all__ = ["ControlLaw", "LAWS", "get_law", "param_row",
           "P_V", "P_ALPHA", "P_R", "P_SET", "P_PHI", "P_DT", "P_COSPHI", "P_SINPHI", "P_LAW", "N_PARAM"]

# Layout of one run's parameter row (float64), shared by every kernel.
P_V = 0        # forward speed v
P_ALPHA = 1    # turn gain α
P_R = 2        # sensor range R
P_SET = 3      # set-point distance r
P_PHI = 4      # half field of view Φ
P_DT = 5       # RK4 step Δt
P_COSPHI = 6   # cos Φ, precomputed once per run
P_SINPHI = 7   # sin Φ
P_LAW = 8      # control law number (see LAWS)
N_PARAM = 9

LINEAR = 0
BANG_BANG = 1
SATURATED = 2


@njit(cache=True, _nrt=False)
def _omega(law, s, prm):
    """Turn rate ω for reading s under control law number ``law``."""
    e = s - prm[P_SET]
    if law == LINEAR:
        return prm[P_ALPHA] * e
    if law == BANG_BANG:
        if e > 0.0:
            return prm[P_ALPHA]
        if e < 0.0:
            return -prm[P_ALPHA]
        return 0.0
    return prm[P_ALPHA] * math.tanh(e)


@dataclass(frozen=True)
class ControlLaw:
    """A control law ω(s): its name, its number in the kernels and its formula."""

    name: str
    number: int
    formula: str


LAWS: dict[str, ControlLaw] = {
    "linear": ControlLaw("linear", LINEAR, "ω = α (s − r)  (MODEL.md's law)"),
    "bang_bang": ControlLaw("bang_bang", BANG_BANG, "ω = α sign(s − r): full turn either way"),
    "saturated": ControlLaw("saturated", SATURATED, "ω = α tanh(s − r): linear near r, bounded far from it"),
}


def get_law(law) -> ControlLaw:
    if isinstance(law, ControlLaw):
        return law
    if law not in LAWS:
        raise ParameterError(f"unknown control law {law!r}: use one of {', '.join(LAWS)}")
    return LAWS[law]


def param_row(p: RobotParams, law="linear") -> np.ndarray:
    """The kernel's parameter row for validated parameters."""
    row = np.empty(N_PARAM)
    row[P_V], row[P_ALPHA], row[P_R], row[P_SET], row[P_PHI], row[P_DT] = p.v, p.alpha, p.R, p.r, p.phi, p.dt
    row[P_COSPHI] = math.cos(p.phi)
    row[P_SINPHI] = math.sin(p.phi)
    row[P_LAW] = get_law(law).number
    return row


@njit(cache=True, _nrt=False, inline="always")
def rhs_kernel(x, y, th, prm, geo):
    """(dx/dt, dy/dt, dθ/dt) and the full sensor report at state (x, y, θ)."""
    c = math.cos(th)
    sn = math.sin(th)
    rep = sensor_kernel(x, y, c, sn, prm[P_COSPHI], prm[P_SINPHI], prm[P_PHI] >= math.pi, prm[P_R], geo)
    v = prm[P_V]
    return v * c, v * sn, _omega(int(prm[P_LAW]), rep[0], prm), rep
