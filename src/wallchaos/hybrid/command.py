"""A real robot's command (ω, v): the swarm's law at the robot's exact reading, as the engine computes it.

Two paths, as in the engine: a built-in numbered law (:func:`robot_command`, the engine's
``omega_kernel`` arithmetic) and a controller (:func:`controller_commands`: its compiled law
called with the arguments of the engine's first RK4 stage). Either gives the turn rate the
engine gave the robot's disc in that step, bit for bit. The kernels live here, apart from
the hybrid's other modules, so that editing those does not start a new kernel cache.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wallchaos._numba_cache import njit
from wallchaos.integrate.rk4 import quiet
from wallchaos.model.controllers import call_law
from wallchaos.model.laws import omega_kernel
from wallchaos.model.rows import P_ALPHA, P_LAW, P_SET, P_V, S_X

__all__ = ["Command", "controller_commands", "robot_command", "robot_commands"]


@dataclass(frozen=True)
class Command:
    """What a real robot is told to do until the next tick: turn rate ω (rad/s) and speed v (m/s)."""

    omega: float
    v: float


@njit
def _omega(law, s, r, alpha):
    return omega_kernel(law, s - r, alpha)


def robot_command(reading: float, row: np.ndarray) -> Command:
    """The command of a real robot that reads ``reading`` (m), from its parameter row.

    A built-in law's (ω, v): ``omega_kernel``, the engine's own arithmetic, so ω equals the
    turn rate the engine gives the robot's disc in that step bit for bit; v is the row's
    speed. A controller's commands are :func:`controller_commands`.
    """
    return Command(float(_omega(int(row[P_LAW]), reading, row[P_SET], row[P_ALPHA])), float(row[P_V]))


@njit
def _builtin_commands(reading, prm, rows, omega, speed):
    for q in range(rows.size):
        i = rows[q]
        p = prm[i]
        omega[q] = omega_kernel(int(p[P_LAW]), reading[i] - p[P_SET], p[P_ALPHA])
        speed[q] = p[P_V]


def robot_commands(reading: np.ndarray, prm: np.ndarray, rows: np.ndarray):
    """(ω, v) arrays of robot rows ``rows`` under the built-in law: :func:`robot_command` for many in one call."""
    rows = np.ascontiguousarray(rows, np.int64)
    omega, speed = np.empty(rows.size), np.empty(rows.size)
    _builtin_commands(np.ascontiguousarray(reading, np.float64), np.ascontiguousarray(prm), rows, omega, speed)
    return omega, speed


@njit
def _law_commands(law, t, state, reading, prm, omega, speed):
    """ω and speed of every row under controller ``law`` at ``state`` (x, y, θ, memory) reading ``reading``.

    The engine's first-stage call, argument for argument (:func:`~wallchaos.model.dynamics.controlled_motion`):
    the derivative row holds the row's v in its speed slot and zero memory derivatives on entry.
    """
    r = np.empty(1)
    ds = np.zeros(state.shape[1])
    for i in range(state.shape[0]):
        r[0] = reading[i]
        for c in range(ds.size):
            ds[c] = 0.0
        ds[S_X] = prm[i, P_V]
        omega[i] = call_law(law, t, state[i], r, prm[i], ds)
        speed[i] = ds[S_X]


def controller_commands(law, t: float, state: np.ndarray, reading: np.ndarray, prm: np.ndarray):
    """(ω, v) arrays of every row under a controller's compiled ``law`` at time ``t``.

    ``state`` (n, width): x, y, θ and the memory after the tick's update; ``reading`` (n,):
    each row's reading; ``prm`` (n, width): the parameter rows. The same call, with the same
    arguments, as the engine's first RK4 stage, so ω is the engine's bit for bit.
    """
    n = state.shape[0]
    omega, speed = np.empty(n), np.empty(n)
    with quiet():
        _law_commands(law, float(t), np.ascontiguousarray(state), np.ascontiguousarray(reading),
                      np.ascontiguousarray(prm), omega, speed)
    return omega, speed
