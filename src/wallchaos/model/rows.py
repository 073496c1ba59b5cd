"""The kernels' rows: which slot of a run's state and parameter row holds what.

Every compiled kernel reads a run through two float64 rows:

- the *state row* (:data:`STATE`), integrated by RK4 as a whole: today x, y, θ; a
  controller with memory appends its states here and gives their derivatives in
  :func:`wallchaos.model.dynamics.rhs_kernel`;
- the *parameter row* (:data:`PARAMS`), constant during a run: the robot's parameters,
  values precomputed from them (cos Φ, sin Φ) and the control law's number; per-robot
  parameters of later models (a disc radius ρ, a controller's gains) append slots here.

The kernels take the state as an array of width ``N_STATE`` (never as separate
scalars) and the parameters as an array of width ``N_PARAM``, and address both by the
slot constants below, which numba compiles in as constants. Growing a row is therefore
one name added to a layout and, for a parameter, how :func:`param_rows` fills it: no
kernel signature changes. (Slots are appended, never reordered, so that a slot's number
stays what the kernels were built with; this file is part of the kernel cache's key.)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wallchaos.model.params import ParameterError

__all__ = ["RowLayout", "STATE", "PARAMS", "N_STATE", "N_PARAM", "S_X", "S_Y", "S_THETA",
           "P_V", "P_ALPHA", "P_R", "P_SET", "P_PHI", "P_DT", "P_COSPHI", "P_SINPHI", "P_LAW",
           "state_rows", "param_rows"]


@dataclass(frozen=True)
class RowLayout:
    """The names of a kernel row's slots, in slot order."""

    names: tuple[str, ...]

    def __post_init__(self):
        if len(set(self.names)) != len(self.names):
            raise ValueError(f"a row layout names a slot twice: {self.names}")

    @property
    def width(self) -> int:
        return len(self.names)

    def slot(self, name: str) -> int:
        return self.names.index(name)

    def rows(self, columns: dict[str, np.ndarray | float], n: int) -> np.ndarray:
        """An (n, width) array with column ``name`` filled from ``columns[name]`` (scalar or (n,))."""
        missing = [k for k in self.names if k not in columns]
        extra = [k for k in columns if k not in self.names]
        if missing or extra:
            raise ParameterError(f"row {self.names}: missing {missing}, unknown {extra}")
        out = np.empty((n, self.width))
        for i, name in enumerate(self.names):
            out[:, i] = columns[name]
        return out


#: The state integrated by RK4 (θ unwrapped).
STATE = RowLayout(("x", "y", "theta"))

#: A run's constants: v, α, R, r (``set``: the set-point distance), Φ, Δt, cos Φ, sin Φ, law number.
PARAMS = RowLayout(("v", "alpha", "R", "set", "phi", "dt", "cos_phi", "sin_phi", "law"))

N_STATE = STATE.width
S_X = STATE.slot("x")
S_Y = STATE.slot("y")
S_THETA = STATE.slot("theta")

N_PARAM = PARAMS.width
P_V = PARAMS.slot("v")
P_ALPHA = PARAMS.slot("alpha")
P_R = PARAMS.slot("R")
P_SET = PARAMS.slot("set")
P_PHI = PARAMS.slot("phi")
P_DT = PARAMS.slot("dt")
P_COSPHI = PARAMS.slot("cos_phi")
P_SINPHI = PARAMS.slot("sin_phi")
P_LAW = PARAMS.slot("law")


def state_rows(runs: dict[str, np.ndarray]) -> np.ndarray:
    """Initial state rows (n, N_STATE) of validated runs (``x0``, ``y0``, ``theta0`` arrays)."""
    n = np.asarray(runs["phi"]).size
    return STATE.rows({"x": runs["x0"], "y": runs["y0"], "theta": runs["theta0"]}, n)


def param_rows(runs: dict[str, np.ndarray], law_number: int) -> np.ndarray:
    """Parameter rows (n, N_PARAM) of validated runs (arrays ``phi, v, alpha, R, r, dt``)."""
    phi = np.asarray(runs["phi"], dtype=np.float64)
    return PARAMS.rows({"v": runs["v"], "alpha": runs["alpha"], "R": runs["R"], "set": runs["r"], "phi": phi,
                        "dt": runs["dt"], "cos_phi": np.cos(phi), "sin_phi": np.sin(phi),
                        "law": float(law_number)}, phi.size)
