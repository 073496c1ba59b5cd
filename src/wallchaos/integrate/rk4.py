"""Fixed-step RK4 and the runners built on it: one trajectory, or a batch of sections.

The kernels (``rk4_step``, ``_trajectory``, ``_advance_*``) are pure compiled functions on
plain arrays. The public functions :func:`simulate` and :func:`batch_section` validate
their keywords, build the parameter rows, run the kernels and return labelled
:class:`xarray.Dataset` objects.

The kernels read each run's state and parameters as rows of width ``N_STATE`` and
``N_PARAM`` (:mod:`wallchaos.model.rows`), so a state or parameter added to those
layouts is integrated here without a change. Scratch space is passed in (``work``
arrays), so no step allocates.

Determinism: every run is integrated by the same scalar code from its own parameter row,
and time is ``n·Δt`` rather than an accumulated sum, so a run's numbers do not depend on
the thread count, the batch it is in, its position there, or how often the driver stopped
and resumed it to empty its section buffer.
"""

from __future__ import annotations

import contextlib
import math
import os
import warnings

import numba
import numpy as np
import xarray as xr
from numba import prange, types
from numba.extending import overload
from numba.core.errors import NumbaExperimentalFeatureWarning

from wallchaos import config
from wallchaos.labels import label
from wallchaos._numba_cache import njit
from wallchaos.integrate.crossing import NO_CROSSING, crossing_point, section_cell, wrap_angles
from wallchaos.integrate.events import (N_COUNTS, N_MOTION_F, N_MOTION_I, SMOOTH_LAWS, advance_events,
                                        record_state, trajectory_events)
from wallchaos.integrate.sliding import (N_MOT_F, N_MOT_I, N_SCOUNT_F, N_SCOUNT_I, SLIDING_RAY, advance_sliding,
                                         trajectory_sliding)
from wallchaos.model.dynamics import controlled_motion, controlled_rhs, rhs_kernel
from wallchaos.model.brain import get_brain
from wallchaos.model.controllers import call_law, invoke_update
from wallchaos.model.laws import get_law
from wallchaos.model.params import (DEFAULTS, RUN_PARAMETERS, T_MAX, ParameterError, RobotParams, check_finite,
                                    check_positive, check_run_values, check_set_point, check_steps, parse_phi)
from wallchaos.model.sensors import REPORT_WIDTH, REP_COS, REP_SIN, REP_STATUS, SENSOR_WORK, W_EFF, take_readings
from wallchaos.model.rows import N_STATE, P_COSPHI, P_DT, P_SINPHI, P_V, S_THETA, S_X, S_Y
from wallchaos.model.walls import Wall, get_wall

__all__ = ["simulate", "batch_section", "batch_runs", "run_section_kernel", "section_dataset", "resolve_steps",
           "resolve_section_period", "run_params", "run_rows", "rk4_step", "check_method", "is_filippov",
           "FILIPPOV_LAWS", "RK4_WORK", "RUN_WORK",
           "METHODS", "RunStopped", "controller_work", "probe_runs", "prime_runs", "run_state", "state_width",
           "call_update", "update_finite",
           "quiet"]

# --- kernels -----------------------------------------------------------------------------

#: Scratch rows of :func:`rk4_step` (four slopes and the stage state), each N_STATE wide.
RK4_WORK = 5
#: Scratch rows of one run of the trajectory and section kernels: RK4's, then two state rows.
RUN_WORK = RK4_WORK + 2


# _nrt=False (numba's reference counting off) on every kernel that loops over steps: see
# the note in wallchaos.model.dynamics; tests/test_numba_cache.py guards it.
@njit(_nrt=False, inline="always")
def rk4_step(s, out, prm, geo, work, ctl=None, n=0, cst=None):
    """One classic RK4 step from state row ``s`` into ``out``; returns the sensor report at ``s``.

    ``work`` is an (RK4_WORK, width) scratch array (the slopes and the stage state), so
    a step allocates nothing. ``out`` must not be ``s``.

    With a controller (``ctl`` = (law, update, sensor table, seed), ``cst`` = the run's
    (sensor work, report row, run key), ``n`` the step's index) the step is
    :func:`_controlled_step`; without one (``ctl`` None) this compiles to MODEL.md's step
    with the built-in numbered law, exactly as before controllers existed.
    """
    if ctl is not None:
        return _controlled_step(s, out, prm, geo, work, ctl, n, cst)
    dt = prm[P_DT]
    h2 = 0.5 * dt
    h6 = dt / 6.0
    k1 = work[0]
    k2 = work[1]
    k3 = work[2]
    k4 = work[3]
    st = work[4]
    rep = rhs_kernel(s, prm, geo, k1)
    for i in range(N_STATE):
        st[i] = s[i] + h2 * k1[i]
    rhs_kernel(st, prm, geo, k2)
    for i in range(N_STATE):
        st[i] = s[i] + h2 * k2[i]
    rhs_kernel(st, prm, geo, k3)
    for i in range(N_STATE):
        st[i] = s[i] + dt * k3[i]
    rhs_kernel(st, prm, geo, k4)
    for i in range(N_STATE):
        out[i] = s[i] + h6 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
    return rep


@njit(_nrt=False, inline="always")
def _finite_row(s):
    # The robot's slots unrolled (a constant count), then the memory: none for a memoryless controller.
    for i in range(N_STATE):
        if not abs(s[i]) < math.inf:
            return False
    for i in range(N_STATE, s.shape[0]):
        if not abs(s[i]) < math.inf:
            return False
    return True


def update_finite(update, t, s, r, p):
    """``update(t, s, r, p)``, then whether ``s`` is still finite; True at once without an update."""
    if update is None:  # the plain-Python body runs under NUMBA_DISABLE_JIT; compiled, the overload's
        return True
    invoke_update(update, t, s, r, p)
    return _finite_row(s)


# Not inline at numba's IR level (its pedantic SSA check warns on the impl's call); LLVM inlines it.
@overload(update_finite)
def _update_finite(update, t, s, r, p):
    # Without an update the state was checked just before (chosen at compile time, like call_update).
    if update is None or isinstance(update, types.NoneType):
        return lambda update, t, s, r, p: True

    def impl(update, t, s, r, p):
        invoke_update(update, t, s, r, p)
        return _finite_row(s)
    return impl


@njit(_nrt=False, inline="always")
def _controlled_step(s, out, prm, geo, work, ctl, n, cst):
    """RK4 step n (t_n = nΔt to t_{n+1}) under a controller; the report is the one at ``s``.

    The readings at ``s`` were taken when ``s`` was reached (:func:`prime_runs` or the
    previous step), with cos θ and sin θ there, which stage 1 reuses; stages 2-4 re-read
    the undelayed sensors. After the step the readings at ``out`` are taken (step n + 1's
    random numbers) and ``update`` is called with them. A non-finite state stops the run:
    the report row's status slot is set to n + 1 (the run's last finite state is ``s`` =
    s_n), and the caller stops before using ``out``.

    The stage combinations run over the robot's N_STATE slots (a constant: unrolled, as on
    the built-in path), then over the memory slots (none for a memoryless controller).
    """
    law, update, tab, seed = ctl
    w, rep_row, key = cst
    rep = (rep_row[0], rep_row[1], rep_row[2], int(rep_row[3]), int(rep_row[4]), int(rep_row[5]))
    m = s.shape[0]
    dt = prm[P_DT]
    h2 = 0.5 * dt
    h6 = dt / 6.0
    t0 = n * dt
    th = t0 + h2
    t1 = (n + 1) * dt
    k1 = work[0]
    k2 = work[1]
    k3 = work[2]
    k4 = work[3]
    st = work[4]
    controlled_motion(t0, s, prm, k1, law, w[W_EFF], rep_row[REP_COS], rep_row[REP_SIN])
    for i in range(N_STATE):
        st[i] = s[i] + h2 * k1[i]
    for i in range(N_STATE, m):
        st[i] = s[i] + h2 * k1[i]
    controlled_rhs(th, st, prm, geo, k2, law, tab, w, True)
    for i in range(N_STATE):
        st[i] = s[i] + h2 * k2[i]
    for i in range(N_STATE, m):
        st[i] = s[i] + h2 * k2[i]
    controlled_rhs(th, st, prm, geo, k3, law, tab, w, True)
    for i in range(N_STATE):
        st[i] = s[i] + dt * k3[i]
    for i in range(N_STATE, m):
        st[i] = s[i] + dt * k3[i]
    controlled_rhs(t1, st, prm, geo, k4, law, tab, w, True)
    for i in range(N_STATE):
        out[i] = s[i] + h6 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
    for i in range(N_STATE, m):
        out[i] = s[i] + h6 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
    if not _finite_row(out):
        rep_row[REP_STATUS] = n + 1.0
        return rep
    take_readings(n + 1, out, prm, geo, tab, seed, key, w, rep_row)
    if not update_finite(update, t1, out, w[W_EFF], prm):
        rep_row[REP_STATUS] = n + 1.0
    return rep


@njit(_nrt=False)
def prime_runs(st, prm, geo, ctl, cws, omega, ds):
    """Take each run's readings at its initial state and probe the law there once (ω into ``omega``).

    ``st`` (runs, width) are the initial states at step 0, ``cws`` the runs' (sensor work,
    report rows, run keys). The probe's derivatives go to the scratch row ``ds`` and are discarded.
    """
    law, update, tab, seed = ctl
    w_all, reps, keys = cws
    for j in range(st.shape[0]):
        s = st[j]
        w = w_all[j]
        take_readings(0, s, prm[j], geo, tab, seed, keys[j], w, reps[j])
        reps[j, REP_STATUS] = 0.0
        ds[0] = prm[j, P_V]
        omega[j] = call_law(law, 0.0, s, w[W_EFF], prm[j], ds)


@njit(_nrt=False)
def _trajectory(s0, n, every, prm, geo, out_f, out_i, work, ctl=None, cst=None, out_x=None):
    """Fill rows of ``out_f`` (t, x, y, θ, s, qx, qy) and ``out_i`` (segment, copy, kind).

    States 0, every, 2·every, ... <= n are written, one row each; ``work`` is (RUN_WORK,
    width). Returns the rows written. Under a controller (see :func:`rk4_step`) each row
    of ``out_x`` also gets the state's memory and the readings the controller saw there,
    and a non-finite state stops the run (its report row's status is set).
    """
    dt = prm[P_DT]
    s = work[RK4_WORK]
    s1 = work[RK4_WORK + 1]
    m = state_width(ctl, s0.shape[0])
    for i in range(m):
        s[i] = s0[i]
    row = 0
    left = 0
    for i in range(n + 1):
        keep = left == 0
        if ctl is not None:
            if keep:  # before the step, which re-reads the sensors at its stages
                _record_memory(out_x, row, s, cst[0])
        if i < n:
            rep = rk4_step(s, s1, prm, geo, work, ctl, i, cst)
        elif keep:
            if ctl is None:
                rep = rhs_kernel(s, prm, geo, work[0])
            else:
                rr = cst[1]
                rep = (rr[0], rr[1], rr[2], int(rr[3]), int(rr[4]), int(rr[5]))
        else:
            break
        if keep:
            record_state(out_f, out_i, row, i * dt, s[S_X], s[S_Y], s[S_THETA], rep)
            row += 1
            left = every
        if ctl is not None:
            if cst[1][REP_STATUS] != 0.0:
                break
        left -= 1
        s, s1 = s1, s
    if ctl is not None:
        for i in range(m):  # the last state reached (the last finite one when stopped)
            s0[i] = s[i]
    return row


@njit(_nrt=False, inline="always")
def _record_memory(out_x, row, s, w):
    k = 0
    for i in range(N_STATE, s.shape[0]):
        out_x[row, k] = s[i]
        k += 1
    for i in range(w.shape[1]):
        out_x[row, k] = w[W_EFF, i]
        k += 1


def call_update(update, t, s, r, p):
    """``update(t, s, r, p)``, or nothing for a controller without one (chosen at compile time)."""


@overload(call_update, inline="always")
def _call_update(update, t, s, r, p):
    # A controller without update passes None: no indirect call per step (~10-30 ns each).
    if update is None or isinstance(update, types.NoneType):
        return lambda update, t, s, r, p: None
    return lambda update, t, s, r, p: invoke_update(update, t, s, r, p)


def state_width(ctl, width):
    """Slots of a state row a kernel integrates: N_STATE without a controller, else ``width`` (the row's)."""
    return N_STATE if ctl is None else width  # under NUMBA_DISABLE_JIT; compiled, the overload's


@overload(state_width, inline="always")
def _state_width(ctl, width):
    # Chosen by type at compile time: without a controller the width is the constant
    # N_STATE, so the built-in path's loops over the state unroll as before controllers.
    if ctl is None or isinstance(ctl, (types.NoneType, types.Omitted)):
        return lambda ctl, width: N_STATE
    return lambda ctl, width: width


def run_state(cws, j):
    """Run j's (sensor work, report row, key) from every run's ``cws``; None without a controller."""


@overload(run_state, inline="always")
def _run_state(cws, j):
    # Chosen by type at compile time: a variable that is None on one path and a tuple on
    # another would be an Optional that numba cannot index.
    if cws is None or isinstance(cws, (types.NoneType, types.Omitted)):
        return lambda cws, j: None
    return lambda cws, j: (cws[0][j], cws[1][j], cws[2][j])


@njit(_nrt=False)
def _advance_one(j, st, step, stop, prm, geo, lam, buf_k, buf_v, buf_d, work, ctl=None, cws=None):
    """Advance run j from step[j] towards stop[j], recording section crossings.

    Stops early when the run's buffer row is full; the state and step count are written
    back so the driver can resume it exactly. Returns the number of crossings recorded.
    Under a controller (``cws`` = every run's sensor work, report rows and run keys) a
    non-finite state stops the run at the last finite one, with its report's status set.
    """
    w = work[j]
    s = w[RK4_WORK]
    s1 = w[RK4_WORK + 1]
    m = state_width(ctl, st.shape[1])
    cst = run_state(cws, j)
    for i in range(m):
        s[i] = st[j, i]
    n = step[j]
    end = stop[j]
    cap = buf_k.shape[1]
    p = prm[j]
    dt = p[P_DT]
    cnt = 0
    c0 = section_cell(s[S_X], lam)
    while n < end and cnt < cap:
        rk4_step(s, s1, p, geo, w, ctl, n, cst)
        if ctl is not None:
            if cst[1][REP_STATUS] != 0.0:
                break
        c1 = section_cell(s1[S_X], lam)
        k, d, tc, yc, thc = crossing_point(s[S_X], s[S_Y], s[S_THETA], s1[S_X], s1[S_Y], s1[S_THETA],
                                           c0, c1, n, dt, lam)
        if d != NO_CROSSING:
            buf_k[j, cnt] = k
            buf_v[j, cnt, 0] = tc
            buf_v[j, cnt, 1] = yc
            buf_v[j, cnt, 2] = thc
            buf_d[j, cnt] = d
            cnt += 1
        s, s1 = s1, s
        c0 = c1
        n += 1
    for i in range(m):
        st[j, i] = s[i]
    step[j] = n
    return cnt


@njit(parallel=True)
def _advance_parallel(st, step, stop, prm, geo, lam, buf_k, buf_v, buf_d, counts, work, ctl=None, cws=None):
    for j in prange(st.shape[0]):
        counts[j] = _advance_one(j, st, step, stop, prm, geo, lam, buf_k, buf_v, buf_d, work, ctl, cws)


@njit(_nrt=False)
def _advance_serial(st, step, stop, prm, geo, lam, buf_k, buf_v, buf_d, counts, work, ctl=None, cws=None):
    for j in range(st.shape[0]):
        counts[j] = _advance_one(j, st, step, stop, prm, geo, lam, buf_k, buf_v, buf_d, work, ctl, cws)


# --- parameter handling ------------------------------------------------------------------


def resolve_steps(dt: float, steps=None, t_max=None) -> int:
    """Step count from at most one of ``steps`` and ``t_max`` (t_max/Δt rounded up; neither: T_MAX)."""
    if steps is not None and t_max is not None:
        raise ParameterError("give either steps or t_max, not both")
    if steps is None and t_max is None:
        t_max = T_MAX
    if steps is not None:
        return check_steps("steps", steps)
    t_max = check_positive("t_max", t_max)
    n = t_max / dt
    # 3000 / 0.1 is 29999.999999999996: a ratio within rounding of a whole number is that number.
    n = round(n) if abs(n - round(n)) <= 1e-9 * max(1.0, n) else math.ceil(n)
    return check_steps("steps (t_max/dt)", max(n, 1))


def run_params(*, phi, v=DEFAULTS["v"], alpha=DEFAULTS["alpha"], R=DEFAULTS["R"], r=DEFAULTS["r"],
               dt=DEFAULTS["dt"]) -> RobotParams:
    return RobotParams(phi=phi, v=v, alpha=alpha, R=R, r=r, dt=dt)


#: The integration methods: MODEL.md's fixed step, and the event-located one (docs/flow.md).
METHODS = {"rk4": "RK4 fixed step", "events": "RK4, switches and section crossings located"}


#: Laws the event-located method integrates with Filippov sliding on s = r (integrate/sliding.py).
FILIPPOV_LAWS = ("bang_bang",)


def check_method(method, law="linear", *, filippov: bool = True) -> str:
    """``method`` validated: "rk4" (MODEL.md's fixed step) or "events" (event-located).

    With events a law smooth in s runs on :mod:`wallchaos.integrate.events`, ``bang_bang``
    on :mod:`wallchaos.integrate.sliding` (Filippov sliding on s = r); a caller whose
    kernel has no bang-bang variant passes ``filippov=False`` and refuses it by name.
    """
    if method not in METHODS:
        raise ParameterError(f"method must be one of {', '.join(METHODS)}, got {method!r}")
    brain = get_brain(law)
    if method == "events" and brain.controlled:
        raise ParameterError(f"method 'events' integrates the built-in laws with MODEL.md's sensor only; "
                             f"{brain.where()} (or other sensors) needs method 'rk4'")
    if brain.controlled:  # a controller under rk4: no built-in law to check
        return method
    law = brain.law
    name = get_law(law).name
    allowed = SMOOTH_LAWS + (FILIPPOV_LAWS if filippov else ())
    if method == "events" and name not in allowed:
        if name in FILIPPOV_LAWS:
            raise ParameterError(f"method 'events' with law {name!r} (Filippov sliding on s = r) runs in simulate, "
                                 "section, batch_section, run_grid, the two-trajectory exponents and the regime map; "
                                 "this computation's kernel steps the smooth laws only "
                                 f"({', '.join(SMOOTH_LAWS)}): use method 'rk4' or one of those laws")
        raise ParameterError(f"method 'events' needs a law smooth in s ({', '.join(SMOOTH_LAWS)}) or one with "
                             f"Filippov sliding ({', '.join(FILIPPOV_LAWS)}), got {name!r}")
    return method


def is_filippov(law) -> bool:
    """Does ``law`` run on the Filippov-sliding kernels under method 'events'?"""
    brain = get_brain(law)
    return not brain.controlled and get_law(brain.law).name in FILIPPOV_LAWS


def _attrs(wall: Wall, law, extra: dict, method: str = "rk4") -> dict:
    a = {"model": "wallchaos (MODEL.md)", **get_brain(law).describe(), "integrator": METHODS[method],
         "method": method}
    a.update(wall.describe())
    a.update({k: v for k, v in extra.items() if v is not None})
    return a


# --- public runners ----------------------------------------------------------------------

#: Bytes simulate() holds per stored state: the kernel's rows (7 floats, 3 ints) and the
#: Dataset's own arrays built from them (wrapped θ, the int8 kind, xarray's copies).
_BYTES_PER_STATE = 10 * 8 + 4 * 8 + 1


def _available_memory() -> int:
    """Bytes of memory the system can give now (MemAvailable), or its total as a fallback."""
    try:
        with open("/proc/meminfo") as f:  # closed at once: no ResourceWarning per simulate()
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        return 1 << 34


def _check_trajectory_size(n: int, every: int) -> int:
    """Stored states of a run of n steps; refused before any work when they cannot fit in memory."""
    rows = n // every + 1
    need = rows * _BYTES_PER_STATE
    limit = int(config.SIMULATE_MEMORY_FRACTION * _available_memory())
    if need > limit:
        k = -(-need // max(limit, 1)) * every
        raise ParameterError(
            f"simulate would store {rows:,} states, about {need:,} bytes, more than "
            f"{config.SIMULATE_MEMORY_FRACTION:.0%} of the {_available_memory():,} bytes of memory available: "
            f"keep every K-th state with every=K (--every K; K >= {k:,} fits), or compute only the "
            "Poincaré section with section() (wallchaos section), which stores only the crossings")
    return rows


def simulate(wall="square", *, phi, x0: float = DEFAULTS["x0"], y0: float = DEFAULTS["y0"],
             theta0: float = DEFAULTS["theta0"], v: float = DEFAULTS["v"], alpha: float = DEFAULTS["alpha"],
             R: float = DEFAULTS["R"], r: float = DEFAULTS["r"], dt: float = DEFAULTS["dt"],
             steps: int | None = None, t_max: float | None = None, law="linear", every: int = 1,
             method: str = "rk4", law_params: dict | None = None, sensors=None, seed: int | None = None
             ) -> xr.Dataset:
    """Integrate one trajectory and return its states (all, or every ``every``-th).

    Parameters
    ----------
    wall : Wall or str, default "square"
        A :class:`~wallchaos.model.walls.Wall`, a built-in name or a CSV/JSON file of points.
    phi : float or str
        Half field of view Φ in radians, 0 < Φ ≤ π (``"19/64pi"`` style accepted).
    x0, y0, theta0 : float, default 0, −2, 0
        Initial position and heading (radians).
    v, alpha, R, r, dt : float, default 1, 1, 4, 3, 0.1
        Speed, turn gain, sensor range, set-point distance (0 ≤ r ≤ R), RK4 step.
    steps : int, optional
        Number of RK4 steps (neither ``steps`` nor ``t_max``: ``t_max = T_MAX``, 3000).
    t_max : float, optional
        Integration time instead of ``steps`` (``ceil(t_max/dt)`` steps).
    law : str, ControlLaw or Controller, default "linear"
        The control law (``"linear"``: ω = α(s − r)), a library behaviour's name, a
        :class:`~wallchaos.model.controllers.Controller` or its source
        ``"path/to/file.py:name"`` / ``"package.module:name"`` (docs/controllers.md).
    law_params : dict, optional
        The controller's parameters by name (undeclared names are refused).
    sensors : list of Sensor, dict or str, optional
        The robot's sensors (:mod:`wallchaos.model.sensors`); default MODEL.md's one exact sensor.
    seed : int, optional
        Seed of the sensors' noise (default 0); the run's key in the generator is 0.
    every : int, default 1
        Keep the states n = 0, every, 2·every, ... ≤ steps only (the integration itself
        is unchanged: every RK4 step is taken). A run whose stored states would not fit
        in memory is refused before any work, naming the size and this option.
    method : {"rk4", "events"}, default "rk4"
        MODEL.md's fixed-step RK4, or the event-located RK4 of
        :mod:`wallchaos.integrate.events` (same grid; switches of the seen feature
        located; ``bang_bang`` with Filippov sliding on s = r,
        :mod:`wallchaos.integrate.sliding`). Both methods store only the kept states;
        with events the Dataset has ``sliding`` (t): 0, 1 on s = r, 2 vertex on an edge
        ray, and the attributes ``switches``, ``unlocated_switches``, ``sliding_segments``
        (and, for bang_bang, ``sliding_exits``, ``sliding_time``).

    Returns
    -------
    xarray.Dataset
        On dimension ``t``, an index coordinate in time units holding the stored times
        t = nΔt (steps // every + 1 states, so ``sel(t=...)``, ``interp(t=...)`` and
        ``traj.x.plot()`` work in time): ``x``, ``y``, ``theta``
        (wrapped to (−π, π]), ``theta_unwrapped``, ``s`` (the reading), and what the
        sensor saw: ``sensed_x``, ``sensed_y``, ``segment``, ``copy``, ``kind`` (see
        :mod:`wallchaos.model.sensor`); every variable has ``units`` and ``long_name``.
        Parameters are in the attributes, each with ``<name>_units``
        (:func:`wallchaos.labels.label`). Under a controller, also each memory slot by
        its name and ``reading`` (t, sensor): the readings the controller saw at each
        stored state; a run stopped by a non-finite state ends at its last finite state
        (attribute ``stopped_at``, and a :class:`RunStopped` warning naming t and the state).
    """
    wall = get_wall(wall)
    p = run_params(phi=phi, v=v, alpha=alpha, R=R, r=r, dt=dt)
    n = resolve_steps(p.dt, steps, t_max)
    every = check_steps("every", every)
    x0, y0, theta0 = (check_finite(k, val) for k, val in (("x0", x0), ("y0", y0), ("theta0", theta0)))
    brain = get_brain(law, law_params=law_params, sensors=sensors, seed=seed)
    method = check_method(method, brain)
    rows = _check_trajectory_size(n, every)
    prm = run_rows(p, brain)
    geo = tuple(wall.geometry(max(p.R, brain.max_range())))
    out_f = np.empty((rows, 7))
    out_i = np.empty((rows, 3), np.int64)
    extra = {}
    mem = None
    if brain.controlled:
        s0 = brain.state_rows({"phi": np.array([p.phi]), "x0": np.array([x0]), "y0": np.array([y0]),
                               "theta0": np.array([theta0])})
        cws = probe_runs(brain, s0, prm[None, :], geo, np.zeros(1, np.int64))
        c = brain.controller
        out_x = np.full((rows, s0.shape[1] - N_STATE + len(brain.sensors)), np.nan)
        with quiet():
            got = _trajectory(s0[0], n, every, prm, geo, out_f, out_i, np.empty((RUN_WORK, s0.shape[1])),
                              brain.kernel(), (cws[0][0], cws[1][0], cws[2][0]), out_x)
        stopped = _stopped(brain, cws, s0, prm[None, :])
        if stopped.size:
            extra["stopped_at"] = float(stopped[0, 1])
            out_f, out_i, out_x = out_f[:got], out_i[:got], out_x[:got]
        # Memory by its slot's name (prefixed where a name is taken: a slot may be called "x").
        taken = {"x", "y", "theta", "theta_unwrapped", "s", "sensed_x", "sensed_y", "segment", "copy", "kind",
                 "reading", "t"}
        mem = {(f"memory_{name}" if name in taken else name): ("t", out_x[:, k])
               for k, name in enumerate(c.memory + c.discrete)}
        mem["reading"] = (("t", "sensor"), out_x[:, len(mem):])
    elif method == "events" and is_filippov(brain):
        ci = np.zeros(N_SCOUNT_I, np.int64)
        cf = np.zeros(N_SCOUNT_F)
        flags = np.zeros(rows, np.int8)
        trajectory_sliding(x0, y0, theta0, n, every, prm, geo, out_f, out_i, flags, ci, cf)
        extra.update(switches=int(ci[0]), unlocated_switches=int(ci[1]), sliding_segments=int(ci[2]),
                     sliding_exits=int(ci[3]), sliding_time=float(cf[0]), ray_sliding_segments=int(ci[4]))
        mem = {"sliding": ("t", flags)}
    elif method == "events":
        cnt = np.zeros(N_COUNTS, np.int64)
        trajectory_events(x0, y0, theta0, n, every, prm, geo, out_f, out_i, cnt)
        extra.update(switches=int(cnt[0]), unlocated_switches=int(cnt[1]), sliding_segments=int(cnt[2]))
        mem = {"sliding": ("t", np.where(out_i[:, 2] == 5, SLIDING_RAY, 0).astype(np.int8))}
    else:
        _trajectory(np.array([x0, y0, theta0]), n, every, prm, geo, out_f, out_i, np.empty((RUN_WORK, N_STATE)))
    th = out_f[:, 3]
    if mem is not None:
        extra_vars = mem
    else:
        extra_vars = {}
    ds = xr.Dataset(
        {
            "x": ("t", out_f[:, 1]),
            "y": ("t", out_f[:, 2]),
            "theta": ("t", wrap_angles(th)),
            "theta_unwrapped": ("t", th),
            "s": ("t", out_f[:, 4]),
            "sensed_x": ("t", out_f[:, 5]),
            "sensed_y": ("t", out_f[:, 6]),
            "segment": ("t", out_i[:, 0]),
            "copy": ("t", out_i[:, 1]),
            "kind": ("t", out_i[:, 2].astype(np.int8)),
            **extra_vars,
        },
        coords={"t": ("t", out_f[:, 0])},
        attrs=_attrs(wall, brain, {**p.as_dict(), "x0": x0, "y0": y0, "theta0": theta0, "steps": n,
                                 **({"every": every} if every != 1 else {}), **extra}, method),
    )
    ds["kind"].attrs["flag_values"] = [0, 1, 2, 3, 4, 5]
    ds["kind"].attrs["flag_meanings"] = "none interior vertex edge_left edge_right sliding"
    if "sliding" in ds:
        ds["sliding"].attrs.update(flag_values=[0, 1, 2], flag_meanings="no on_s_equals_r on_vertex_on_edge_ray",
                                   long_name="Filippov sliding motion at the stored state", units="1")
    return label(ds)


def run_rows(p: RobotParams, law) -> np.ndarray:
    """The parameter row of one validated run (Φ's cos and sin by ``math``, as simulate always has)."""
    brain = get_brain(law)
    runs = {k: np.array([getattr(p, k)]) for k in ("phi", "v", "alpha", "R", "r", "dt")}
    row = brain.param_rows(runs)[0]
    # numpy's vectorised cos/sin may differ from libm's in the last bit; one run keeps libm's.
    row[P_COSPHI], row[P_SINPHI] = math.cos(p.phi), math.sin(p.phi)
    return row


class RunStopped(RuntimeWarning):
    """A run stopped early: its state (or its controller's output) became non-finite."""


@contextlib.contextmanager
def quiet():
    # numba flags first-class functions (how controllers reach the kernels) as experimental.
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", NumbaExperimentalFeatureWarning)
        yield


def controller_work(brain, keys: np.ndarray):
    """The per-run arrays of the controller path: sensor work, report rows, run keys (global indices)."""
    keys = np.ascontiguousarray(keys, np.int64)
    return (np.zeros((keys.size, SENSOR_WORK + brain.ring, len(brain.sensors))),
            np.zeros((keys.size, REPORT_WIDTH)), keys)


def probe_runs(brain, st: np.ndarray, prm: np.ndarray, geo, keys: np.ndarray):
    """Prime the runs' sensors at their initial states and refuse a controller that returns a non-finite ω there.

    Returns the runs' controller work (:func:`controller_work`), ready for step 0.
    """
    cws = controller_work(brain, keys)
    omega = np.empty(st.shape[0])
    with quiet():
        prime_runs(st, np.ascontiguousarray(prm), geo, brain.kernel(), cws, omega, np.empty(st.shape[1]))
    bad = np.flatnonzero(~np.isfinite(omega))
    if bad.size:
        j = int(bad[0])
        raise ParameterError(f"{brain.where()} returns omega = {float(omega[j])!r} at the initial state of run "
                             f"{int(keys[j])} (state {st[j].tolist()}, readings {cws[0][j][W_EFF].tolist()}, "
                             f"parameters {prm[j].tolist()}): a controller must return a finite turn rate")
    return cws


def _stopped(brain, cws, states, prm) -> np.ndarray:
    """Rows (run key, t, *state) of the runs that stopped on a non-finite state, at their last finite
    state (``states``); warns naming the first."""
    status = cws[1][:, REP_STATUS]
    keys = cws[2]
    bad = np.flatnonzero(status != 0.0)
    out = np.empty((bad.size, 2 + states.shape[1]))
    for row, j in enumerate(bad):
        t = float((status[j] - 1.0) * prm[j, P_DT])
        out[row, 0], out[row, 1], out[row, 2:] = keys[j], t, states[j]
    t_first = float(out[0, 1]) if bad.size else None
    if bad.size:
        j = int(bad[0])
        warnings.warn(f"{brain.where()}: {bad.size} run(s) stopped on a non-finite state; first run "
                      f"{int(keys[j])} at t = {t_first!r} from state {states[j].tolist()} "
                      "(the run's results end at that state)", RunStopped, stacklevel=3)
    return out


def batch_runs(*, phi, x0=DEFAULTS["x0"], y0=DEFAULTS["y0"], theta0=DEFAULTS["theta0"], v=DEFAULTS["v"],
               alpha=DEFAULTS["alpha"], R=DEFAULTS["R"], r=DEFAULTS["r"], dt=DEFAULTS["dt"],
               outer: bool = False) -> dict[str, np.ndarray]:
    """Validated, flattened per-run parameter arrays (broadcast, or outer product when ``outer``)."""
    raw = dict(phi=phi, x0=x0, y0=y0, theta0=theta0, v=v, alpha=alpha, R=R, r=r, dt=dt)
    arrays = {}
    for k, val in raw.items():
        if k == "phi":
            val = [parse_phi(q) for q in np.atleast_1d(np.asarray(val, dtype=object)).ravel()] \
                if np.asarray(val).dtype.kind in "OUS" else val
        try:
            arrays[k] = np.asarray(val, dtype=np.float64)
        except (TypeError, ValueError):
            raise ParameterError(f"{k} must be numbers, got {val!r}") from None
    if outer:
        vecs = [np.atleast_1d(arrays[k]).ravel() for k in RUN_PARAMETERS]
        grids = np.meshgrid(*vecs, indexing="ij")
        flat = {k: g.ravel() for k, g in zip(RUN_PARAMETERS, grids)}
    else:
        try:
            b = np.broadcast_arrays(*(arrays[k] for k in RUN_PARAMETERS))
        except ValueError:
            shapes = {k: arrays[k].shape for k in RUN_PARAMETERS}
            raise ParameterError(f"batch parameters do not broadcast together: {shapes}") from None
        flat = {k: np.ascontiguousarray(a).ravel() for k, a in zip(RUN_PARAMETERS, b)}
    if flat["phi"].size == 0:
        raise ParameterError("the batch is empty: every parameter needs at least one value")
    for k in RUN_PARAMETERS:
        if k != "r":
            check_run_values(k, flat[k])
    check_set_point(flat["r"], flat["R"])  # r's range depends on R
    return flat


def resolve_section_period(wall: Wall, period) -> float:
    if period is not None:
        return check_positive("section_period", period)
    if wall.period is None:
        raise ParameterError(
            f"wall '{wall.name}' is not periodic: give section_period, the spacing of the section lines x = k·λ"
        )
    return wall.period


def run_section_kernel(wall: Wall, runs: dict[str, np.ndarray], steps: np.ndarray, law, lam: float,
                       *, parallel: bool = True, progress=None, geometry_R: float | None = None,
                       method: str = "rk4", switches: np.ndarray | None = None,
                       run_keys: np.ndarray | None = None, stopped: list | None = None,
                       sliding: np.ndarray | None = None):
    """Drive the compiled section kernel over validated runs; returns per-run section arrays.

    The runs are fed to the kernel in groups whose section buffers fit
    ``config.BUFFER_POINTS``, and each call advances them by a bounded number of steps, so
    memory holds only the section points and progress can be reported between calls.
    Returns ``(k, values, direction, counts, final_state)`` where ``values`` has columns
    t, y, θ and the section points of run j are the ``counts[j]`` rows starting at
    ``counts[:j].sum()``; ``final_state`` has one state row (x, y, θ, ...) per run.
    ``geometry_R`` (default the runs' largest R) is the sensor range the wall's spatial
    hash is built for; a sweep passes its grid's largest R so that every chunk of it uses
    the same hash. With ``method="events"`` each run's located and unlocated switches and
    its sliding segments are added to the rows of ``switches`` (shape (runs, 3)) when given,
    and under the bang-bang law (Filippov sliding, :mod:`wallchaos.integrate.sliding`) its
    slide exits and sliding time to the rows of ``sliding`` (shape (runs, 2)).

    ``law`` may be anything :func:`wallchaos.model.brain.get_brain` resolves (a
    :class:`~wallchaos.model.brain.Brain` carries parameters, sensors and seed). Under a
    controller, ``run_keys`` are the runs' global indices (default 0, 1, ...: a sweep
    passes each run's index in its grid, so that noise does not depend on chunking), every
    run's controller is probed at its initial state before any work, and a run whose state
    becomes non-finite stops there: it is warned about, and its row (key, t, state) is
    appended to ``stopped`` when given (its final state is its last finite one).
    """
    n_runs = steps.size
    brain = get_brain(law)
    method = check_method(method, brain)
    r_max = max(float(runs["R"].max()), brain.max_range())
    if geometry_R is None:
        geometry_R = r_max
    elif not geometry_R >= r_max:
        raise ParameterError(f"geometry_R must be >= every run's R ({r_max!r}), got {geometry_R!r}")
    geo = tuple(wall.geometry(float(geometry_R)))
    prm = brain.param_rows(runs)
    state = brain.state_rows(runs)
    ctl = brain.kernel()
    if ctl is not None:
        keys = np.arange(n_runs, dtype=np.int64) if run_keys is None else np.asarray(run_keys, np.int64)
        probe_runs(brain, state, prm, geo, keys)  # every run, before any work
    done = np.zeros(n_runs, np.int64)
    # Each run's expected forward crossings, a little headroom, and the memory budget.
    expect = np.ceil(steps * runs["v"] * runs["dt"] / lam).astype(np.int64) + 8
    cap = int(min(max(expect.max(), 16), config.SECTION_BUFFER))
    group = max(1, min(n_runs, config.BUFFER_POINTS // cap))
    kernel = _advance_parallel if parallel else _advance_serial
    filippov = method == "events" and is_filippov(brain)
    if method == "events":
        ev_kernel = advance_sliding(parallel) if filippov else advance_events(parallel)
        if switches is None:
            switches = np.zeros((n_runs, N_COUNTS), np.int64)
        if sliding is None:
            sliding = np.zeros((n_runs, 2))
    per_run = [[] for _ in range(n_runs)]
    threads = numba.get_num_threads() if parallel else 1
    for g0 in range(0, n_runs, group):
        idx = np.arange(g0, min(n_runs, g0 + group))
        st = state[idx].copy()
        stp = done[idx].copy()
        tot = steps[idx]
        p = np.ascontiguousarray(prm[idx])
        buf_k = np.empty((idx.size, cap), np.int64)
        buf_v = np.empty((idx.size, cap, 3))
        buf_d = np.empty((idx.size, cap), np.int8)
        counts = np.empty(idx.size, np.int64)
        work = np.empty((idx.size, RUN_WORK, state.shape[1]))
        if ctl is not None:
            cws = probe_runs(brain, st, p, geo, keys[idx])
        if filippov:
            mot_i = np.full((idx.size, N_MOT_I), -1, np.int64)
            mot_f = np.zeros((idx.size, N_MOT_F))
            sw = np.zeros((idx.size, N_SCOUNT_I), np.int64)
            swf = np.zeros((idx.size, N_SCOUNT_F))
        elif method == "events":
            mot_i = np.full((idx.size, N_MOTION_I), -1, np.int64)
            mot_f = np.zeros((idx.size, N_MOTION_F))
            sw = np.zeros((idx.size, N_COUNTS), np.int64)
        # Steps per call: enough to amortise the call, few enough to report progress often.
        chunk = max(1000, config.STEPS_PER_CALL * threads // idx.size)
        while (stp < tot).any():
            stop = np.minimum(tot, stp + chunk)
            before = stp.copy()
            if filippov:
                ev_kernel(st, stp, stop, p, geo, lam, buf_k, buf_v, buf_d, counts, mot_i, mot_f, sw, swf)
            elif method == "events":
                ev_kernel(st, stp, stop, p, geo, lam, buf_k, buf_v, buf_d, counts, mot_i, mot_f, sw)
            elif ctl is not None:
                with quiet():
                    kernel(st, stp, stop, p, geo, lam, buf_k, buf_v, buf_d, counts, work, ctl, cws)
                tot = np.where(cws[1][:, REP_STATUS] != 0.0, stp, tot)  # a stopped run is done
            else:
                kernel(st, stp, stop, p, geo, lam, buf_k, buf_v, buf_d, counts, work)
            for jj in np.flatnonzero(counts):
                c = counts[jj]
                per_run[idx[jj]].append((buf_k[jj, :c].copy(), buf_v[jj, :c].copy(), buf_d[jj, :c].copy()))
            if progress is not None:
                progress.update(int((stp - before).sum()))
        state[idx] = st
        done[idx] = stp
        if ctl is not None:
            rows = _stopped(brain, cws, st, p)
            if stopped is not None:
                stopped.extend(rows)
        if filippov:
            switches[idx] += sw[:, :N_COUNTS]
            sliding[idx, 0] += sw[:, 3]
            sliding[idx, 1] += swf[:, 0]
        elif method == "events":
            switches[idx] += sw
    counts = np.array([sum(len(c[0]) for c in chunks) for chunks in per_run], np.int64)
    if counts.sum():
        k = np.concatenate([c[0] for chunks in per_run for c in chunks])
        vals = np.concatenate([c[1] for chunks in per_run for c in chunks])
        dirs = np.concatenate([c[2] for chunks in per_run for c in chunks])
    else:
        k, vals, dirs = np.zeros(0, np.int64), np.zeros((0, 3)), np.zeros(0, np.int8)
    return k, vals, dirs, counts, state


def batch_section(wall="square", *, phi, x0=DEFAULTS["x0"], y0=DEFAULTS["y0"], theta0=DEFAULTS["theta0"],
                  v=DEFAULTS["v"], alpha=DEFAULTS["alpha"], R=DEFAULTS["R"], r=DEFAULTS["r"], dt=DEFAULTS["dt"],
                  steps=None, t_max=None, law="linear", outer: bool = False,
                  section_period: float | None = None, parallel: bool = True,
                  progress: bool = False, method: str = "rk4", law_params: dict | None = None, sensors=None,
                  seed: int | None = None, run_keys=None) -> xr.Dataset:
    """Poincaré sections of many runs at once, on all cores, without storing trajectories.

    Every parameter may be a scalar or an array; arrays are broadcast together (numpy
    rules) or, with ``outer=True``, combined as an outer product (a grid). ``steps`` or
    ``t_max`` is one value for the whole batch. See :func:`simulate` for the parameters
    and :func:`wallchaos.integrate.section.section` for the section's definition.

    Parameters
    ----------
    section_period : float, optional
        Spacing λ of the section lines x = kλ; default the wall's period (required for a
        wall that is not periodic).
    parallel : bool, default True
        Spread the runs over all numba threads (results are identical either way).
    progress : bool, default False
        Show a progress bar of RK4 steps.
    method : {"rk4", "events"}, default "rk4"
        Fixed-step RK4 with crossings interpolated linearly (MODEL.md), or the event-located
        method (:mod:`wallchaos.integrate.events`), whose crossings are located on the
        step's own RK4 map; it adds ``switches``, ``unlocated_switches`` and
        ``sliding_segments`` per run, and with ``law="bang_bang"`` (Filippov sliding on
        s = r, :mod:`wallchaos.integrate.sliding`) also ``sliding_exits`` and ``sliding_time``.
    law, law_params, sensors, seed
        As in :func:`simulate`; a law parameter may be one value per run (an array of the
        batch's flattened size).
    run_keys : array of int, optional
        Each run's key in the noise generator (default its index 0, 1, ...): give a run
        the same key in another batch to give it the same noise.

    Returns
    -------
    xarray.Dataset
        Dimension ``run``: the parameters of each run, ``first`` and ``count`` (where its
        crossings start in the ``crossing`` dimension, and how many), and its final state
        ``x_final``, ``y_final``, ``theta_final``. Dimension ``crossing``: ``run``, ``k``,
        ``t``, ``y``, ``theta`` (wrapped) and ``direction`` (+1 forward, −1 backward),
        grouped by run in order. Both dimensions have index coordinates ``run`` and
        ``crossing`` (0, 1, ...); every variable has ``units`` and ``long_name``. Under a
        controller ``stopped_at`` (run) is the time a run stopped on a non-finite state
        (NaN: it ran to the end), and each parameter of the controller is a variable
        ``law_<name>`` (run).
    """
    wall = get_wall(wall)
    runs = batch_runs(phi=phi, x0=x0, y0=y0, theta0=theta0, v=v, alpha=alpha, R=R, r=r, dt=dt, outer=outer)
    dts = runs["dt"]
    if steps is None:  # a time (t_max, or T_MAX when neither is given): each run's own dt sets its steps
        n_steps = np.array([resolve_steps(d, None, t_max) for d in dts], np.int64)
    else:
        n_steps = np.full(dts.size, resolve_steps(dts[0], steps, t_max), np.int64)
    lam = resolve_section_period(wall, section_period)
    brain = get_brain(law, law_params=law_params, sensors=sensors, seed=seed)
    method = check_method(method, brain)
    switches = np.zeros((dts.size, N_COUNTS), np.int64) if method == "events" else None
    sliding = np.zeros((dts.size, 2)) if method == "events" and is_filippov(brain) else None
    stopped = [] if brain.controlled else None
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=int(n_steps.sum()), unit="step", unit_scale=True, desc=f"{wall.name} batch")
    try:
        k, vals, dirs, counts, final = run_section_kernel(wall, runs, n_steps, brain, lam, parallel=parallel,
                                                          progress=bar, method=method, switches=switches,
                                                          run_keys=run_keys, stopped=stopped, sliding=sliding)
    finally:
        if bar is not None:
            bar.close()
    return section_dataset(wall, brain, runs, n_steps, lam, k, vals, dirs, counts, final,
                           method=method, switches=switches, stopped=stopped, run_keys=run_keys, sliding=sliding)


def section_dataset(wall, law, runs, n_steps, lam, k, vals, dirs, counts, final, *, method="rk4",
                    switches=None, stopped=None, run_keys=None, sliding=None) -> xr.Dataset:
    first = np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(np.int64)
    run_of = np.repeat(np.arange(counts.size), counts)
    data = {key: ("run", runs[key]) for key in RUN_PARAMETERS}
    data.update(
        steps=("run", n_steps),
        first=("run", first),
        count=("run", counts),
        x_final=("run", final[:, S_X]),
        y_final=("run", final[:, S_Y]),
        theta_final=("run", wrap_angles(final[:, S_THETA])),
        run_index=("crossing", run_of),
        k=("crossing", k),
        t=("crossing", vals[:, 0]),
        y=("crossing", vals[:, 1]),
        theta=("crossing", vals[:, 2]),
        direction=("crossing", dirs),
    )
    if switches is not None:
        data.update(switches=("run", switches[:, 0]), unlocated_switches=("run", switches[:, 1]),
                    sliding_segments=("run", switches[:, 2]))
    if sliding is not None:
        data.update(sliding_exits=("run", sliding[:, 0].astype(np.int64)), sliding_time=("run", sliding[:, 1]))
    brain = get_brain(law)
    if brain.controlled:
        n = counts.size
        keys = np.arange(n) if run_keys is None else np.asarray(run_keys, np.int64)
        t_stop = np.full(n, np.nan)
        pos = {int(key): j for j, key in enumerate(keys)}
        for row in stopped or ():
            t_stop[pos[int(row[0])]] = row[1]
        data["stopped_at"] = ("run", t_stop)
        for name, value in brain.params().items():
            data[f"law_{name}"] = ("run", np.broadcast_to(np.asarray(value, np.float64).ravel(), (n,))
                                   if np.size(value) in (1, n) else value)
    ds = xr.Dataset(data, coords={"run": np.arange(counts.size), "crossing": np.arange(run_of.size)},
                    attrs=_attrs(wall, brain, {"section_period": lam}, method))
    ds["direction"].attrs["flag_values"] = [-1, 1]
    ds["direction"].attrs["flag_meanings"] = "backward forward"
    return label(ds, t=("time", "time of the section crossing"), y=("length", "y at the section crossing"),
                 theta=("rad", "heading at the section crossing, wrapped to (-pi, pi]"))
