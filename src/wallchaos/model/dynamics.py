"""The right-hand side of the robot's equations of motion (MODEL.md), on the kernels' rows.

:func:`rhs_kernel` reads a state row and a parameter row (layouts in
:mod:`wallchaos.model.rows`), evaluates the exact sensor and the run's control law
(:mod:`wallchaos.model.laws`) and writes the state's derivative. The integrator never
knows which law it runs, nor how wide the state is: a controller state added to the
row gets its derivative here, and nothing in ``integrate`` changes.
"""

from __future__ import annotations

import math

from wallchaos._numba_cache import njit
from wallchaos.model.controllers import call_law
from wallchaos.model.laws import omega_kernel
from wallchaos.model.rows import (P_ALPHA, P_COSPHI, P_LAW, P_PHI, P_R, P_SET, P_SINPHI, P_V, S_THETA, S_X,
                                  S_Y)
from wallchaos.model.sensor import sensor_kernel
from wallchaos.model.sensors import W_EFF, stage_readings

__all__ = ["rhs_kernel", "rhs_at", "controlled_rhs", "controlled_motion"]


# _nrt=False: numba's reference counting off. These kernels allocate nothing, and with it
# on every inlined sensor call paid about a dozen atomic reference-count updates on the
# wall's arrays, more than the geometry costs (2.7x fewer steps per second on the square
# wall). tests/test_numba_cache.py fails if a kernel's machine code still counts references.
@njit(_nrt=False, inline="always")
def rhs_kernel(s, prm, geo, ds):
    """Write d(state)/dt at state row ``s`` into ``ds``; return the sensor report there."""
    th = s[S_THETA]
    return rhs_at(s[S_X], s[S_Y], math.cos(th), math.sin(th), prm[P_R], prm, geo, ds)


@njit(_nrt=False, inline="always")
def rhs_at(x, y, c, sn, R, prm, geo, ds):
    """:func:`rhs_kernel` at pose (x, y), heading (c, sn) = (cos θ, sin θ), with sensor range R.

    A swarm robot calls it with the discs' reading as R (so the sensor returns
    min(discs, wall)) and the heading's cos and sin it already took for the discs.
    """
    rep = sensor_kernel(x, y, c, sn, prm[P_COSPHI], prm[P_SINPHI], prm[P_PHI] >= math.pi, R, geo)
    v = prm[P_V]
    ds[S_X] = v * c
    ds[S_Y] = v * sn
    ds[S_THETA] = omega_kernel(int(prm[P_LAW]), rep[0] - prm[P_SET], prm[P_ALPHA])
    return rep


@njit(_nrt=False, inline="always")
def controlled_rhs(t, s, prm, geo, ds, law, tab, w, fresh):
    """d(state)/dt at stage state ``s`` (time ``t``) under a controller ``law``.

    The readings the law sees are ``w[W_EFF]`` (:mod:`wallchaos.model.sensors`); with
    ``fresh`` False they are already there (stage 1 of a step: taken at its grid state),
    otherwise the undelayed sensors are read at ``s`` first. The memory's derivatives are
    zeroed, then the law fills the continuous ones (discrete memory keeps derivative 0, so
    RK4 carries it over exactly); ``ds[D_SPEED]`` holds v on entry and the speed on return.
    """
    th = s[S_THETA]
    c = math.cos(th)
    sn = math.sin(th)
    if fresh:
        stage_readings(s[S_X], s[S_Y], c, sn, prm, geo, tab, w)
    controlled_motion(t, s, prm, ds, law, w[W_EFF], c, sn)


@njit(_nrt=False, inline="always")
def controlled_motion(t, s, prm, ds, law, r, c, sn):
    """The law's part of :func:`controlled_rhs`: derivatives at ``s`` given the readings ``r``.

    ``c``, ``sn`` are cos θ and sin θ. Shared with the swarm, whose readings are the discs' and the wall's.
    """
    for i in range(S_THETA + 1, s.shape[0]):
        ds[i] = 0.0
    ds[S_X] = prm[P_V]
    om = call_law(law, t, s, r, prm, ds)
    v = ds[S_X]
    ds[S_X] = v * c
    ds[S_Y] = v * sn
    ds[S_THETA] = om
