"""The transport-neutral core of a hybrid run: its set-up, one tick of the swarm, a real robot's command.

A hybrid swarm is a :class:`~wallchaos.swarm.SwarmSetup` whose first ``n_virtual`` robots
are integrated by the swarm engine and whose last robots are real: at every tick their
poses come from outside. One tick (:meth:`Stepper.tick`) puts the real robots' poses into
the engine's state rows and runs exactly one synchronous step of the swarm engine
(:func:`wallchaos.swarm.step.run_chunk`), so every robot, real or virtual, reads the wall
and every other disc through the exact sensor, and the virtual robots advance one RK4
step. Within that step a real robot's disc follows the model from its reported pose (its
stage positions are the engine's; a stale, lost or absent one stands still: its speed is
0 in the step); afterwards its state is replaced by its next reported pose. The same
arithmetic runs in a live run and in its replay, which is why they agree bit for bit.

A real robot's command (ω, v) is the swarm's law at the robot's exact reading: a built-in
law through :func:`robot_command` (the engine's own arithmetic), or a controller (a
library behaviour, a :class:`~wallchaos.model.controllers.Controller`, a
``"path/to/file.py:name"``) with per-robot ``law_params``, through :func:`controller_commands`:
the controller's law evaluated exactly as the engine evaluates it at the step's first stage,
with the robot's memory, which the engine integrates (continuous slots) and updates
(discrete slots, once per tick) along with the virtual robots'. Virtual robots run the same
controller.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wallchaos import config
from wallchaos.hybrid.command import Command, controller_commands, robot_command, robot_commands
from wallchaos.hybrid.schema import check_robot_id
from wallchaos.integrate.rk4 import quiet
from wallchaos.model.params import ParameterError, check_positive, check_steps
from wallchaos.model.rows import N_STATE, P_DT, P_V
from wallchaos.model.walls import get_wall
from wallchaos.swarm.cells import GRID_SIZE
from wallchaos.swarm.run import engine_constants
from wallchaos.swarm.setup import SwarmSetup, build_setup
from wallchaos.swarm.step import run_chunk

__all__ = [
    "ABSENT",
    "LIVE",
    "LOST",
    "MODES",
    "STALE",
    "STATUS",
    "VIRTUAL",
    "Command",
    "HybridSetup",
    "Stepper",
    "build_hybrid",
    "controller_commands",
    "memory_names",
    "robot_command",
]

MODES = ("lockstep", "realtime")

#: A robot's status at a tick: virtual; real with a fresh pose; stale (no fresh pose: the
#: last one is held); lost (stale ``lost_after`` ticks in a row: no longer waited for);
#: absent (no pose yet: parked out of range).
VIRTUAL, LIVE, STALE, LOST, ABSENT = 0, 1, 2, 3, 4
STATUS = {VIRTUAL: "virtual", LIVE: "live", STALE: "stale", LOST: "lost", ABSENT: "absent"}


@dataclass(frozen=True, eq=False)
class HybridSetup:
    """A validated hybrid run: the whole swarm (virtual robots first, then the real ones) and its timing."""

    swarm: SwarmSetup
    n_virtual: int
    real_ids: tuple
    mode: str
    timeout: float          #: s: lockstep wait per tick; real time: a pose older than this is stale
    lost_after: int         #: consecutive stale ticks after which a real robot is lost
    run: str                #: the run's name, a topic level
    pace: bool = False      #: lockstep: also start tick n no earlier than t₀ + nΔt of the wall clock

    @property
    def n_real(self) -> int:
        return len(self.real_ids)

    @property
    def ids(self) -> tuple:
        """Every robot's id: ``v0, v1, ...`` for the virtual ones, then the real ids."""
        return tuple(f"v{i}" for i in range(self.n_virtual)) + self.real_ids

    def real_index(self, robot_id: str) -> int:
        """The robot row of real robot ``robot_id``."""
        return self.n_virtual + self.real_ids.index(robot_id)

    def attrs(self) -> dict:
        a = dict(self.swarm.attrs())
        brain = self.swarm.law
        if brain.controlled:  # what a replay needs to load it again (its source, its parameters)
            a.update({k: v for k, v in brain.describe().items() if k not in ("sensors", "seed")})
        a.update(mode=self.mode, pace=int(self.pace), timeout=self.timeout, lost_after=self.lost_after, run=self.run,
                 n_virtual=self.n_virtual, real_ids=",".join(self.real_ids), law=brain.name,
                 wall_json=self.swarm.wall.to_json())
        for k in ("phi", "v", "alpha", "R", "r", "radius"):
            a[f"robot_{k}"] = float(self.swarm.robots[k][0])
        return a


def parse_real(real) -> tuple:
    """Real robot ids from a list or a comma-separated string (unique, each a topic level)."""
    if real is None:
        return ()
    items = [q.strip() for q in real.split(",")] if isinstance(real, str) else list(real)
    ids = tuple(check_robot_id(q) for q in items if q != "")
    dup = sorted({q for q in ids if ids.count(q) > 1})
    if dup:
        raise ParameterError(f"real: robot ids must be unique, {dup} repeated")
    for q in ids:
        if q[0] == "v" and q[1:].isdigit():
            raise ParameterError(f"real: id {q!r} is reserved for virtual robots (v0, v1, ...)")
    return ids


def build_hybrid(wall="square", *, phi, virtual: int = 0, real=None, periods=None, mode: str = "lockstep",
                 steps=None, t_max=None, dt=None, v=None, alpha=None, R=None, r=None, radius=None,
                 placement=None, x0=None, y0=None, theta0=None, seed=None, law="linear", law_params=None,
                 timeout=None, lost_after=None, run: str = "run", pace: bool = False) -> HybridSetup:
    """Validate a hybrid run: ``virtual`` robots placed as in :func:`wallchaos.swarm.swarm`, real ids ``real``.

    Robot parameters are one value for every robot; the real robots' start poses come from
    the robots themselves (x0, y0, theta0 place the virtual ones). ``law`` is one law or
    controller for the swarm (as :func:`wallchaos.swarm.swarm`), ``law_params`` its
    parameters by name, each one value or a list with one per robot in row order
    (the virtual robots, then the real ones in the order of ``real``).
    """
    ids = parse_real(real)
    nv = check_steps("virtual", virtual) if virtual else 0
    if nv + len(ids) == 0:
        raise ParameterError("a hybrid run needs at least one robot: virtual >= 1 or a real id")
    if mode not in MODES:
        raise ParameterError(f"mode must be one of {', '.join(MODES)}, got {mode!r}")
    timeout = check_positive("timeout", config.HYBRID_TIMEOUT if timeout is None else timeout)
    lost_after = check_steps("lost_after", config.HYBRID_LOST_AFTER if lost_after is None else lost_after)
    check_robot_id(run)
    scalars = dict(phi=phi, v=v, alpha=alpha, R=R, r=r, radius=radius)
    for k, val in scalars.items():
        if val is not None and np.ndim(val) != 0:
            raise ParameterError(f"{k}: a hybrid run takes one value for every robot, got {val!r}")
    common = dict(periods=periods, dt=dt, steps=steps, t_max=t_max, **scalars)
    if nv:
        placed = build_setup(wall, n=nv, placement=placement, x0=x0, y0=y0, theta0=theta0, seed=seed, **common)
        xs, ys, ths = (placed.robots[k] for k in ("x0", "y0", "theta0"))
        if periods is None:
            common["periods"] = placed.periods
    else:
        xs = ys = ths = np.zeros(0)
    # Real robots start parked below the wall until their first pose arrives.
    lo = get_wall(wall).bounds_y()[0]
    nr = len(ids)
    sw = build_setup(wall, n=nv + nr, placement="explicit", seed=seed,
                     x0=np.concatenate([xs, np.zeros(nr)]).tolist(),
                     y0=np.concatenate([ys, np.full(nr, lo - config.HYBRID_PARK_DEPTH)]).tolist(),
                     theta0=np.concatenate([ths, np.zeros(nr)]).tolist(), law=law, law_params=law_params, **common)
    return HybridSetup(swarm=sw, n_virtual=nv, real_ids=ids, mode=mode, timeout=float(timeout),
                       lost_after=int(lost_after), run=run, pace=bool(pace) or mode == "realtime")


def memory_names(setup: HybridSetup, taken=()) -> list[str]:
    """The record's variable for each memory slot of the swarm's controller: its name, ``memory_<name>`` if taken."""
    brain = setup.swarm.law
    if not brain.controlled:
        return []
    c = brain.controller
    return [f"memory_{q}" if q in taken else q for q in c.memory + c.discrete]


# --- one tick of the swarm -----------------------------------------------------------------------


@dataclass
class TickResult:
    """One tick's numbers (views into the stepper's buffers: copy what you keep)."""

    state: np.ndarray     #: (n, 3) x, y, θ of every robot at the tick (before stepping)
    reading: np.ndarray   #: (n,) s
    info: np.ndarray      #: (n, 4) seen, kind, segment, overlaps
    omega: np.ndarray     #: (n,) the turn rate the engine used at stage 1 (a real robot's command)
    memory: np.ndarray    #: (n, m) the controller's memory the tick's law used (m = 0 without one)


class Stepper:
    """The swarm engine, one step at a time, with the real robots' rows set from outside before each step."""

    def __init__(self, setup: HybridSetup):
        sw = setup.swarm
        n = sw.n
        self.setup = setup
        self.n = n
        self.real = np.arange(setup.n_virtual, n)
        rb = sw.robots
        brain = sw.law
        # The swarm's own constants (parameter rows per robot, with a controller's law_params).
        prm, rho, geo, reach, side, max_cells = engine_constants(sw)
        self.prm = np.ascontiguousarray(prm)
        self.v = self.prm[:, P_V].copy()   # each robot's speed v (a held real robot's is 0 in its step)
        self.row = self.prm[0].copy()
        self.rho, self.geo, self.reach, self.side, self.max_cells = rho, geo, reach, side, max_cells
        self.X = brain.state_rows({k: rb[k] for k in ("phi", "x0", "y0", "theta0")})
        width = self.X.shape[1]
        self.n_mem = width - N_STATE
        self.ctl = None if not brain.controlled else (brain.controller.law, brain.controller.update)
        self.step_no = 0
        e = np.empty
        self.buf = dict(g=np.zeros(GRID_SIZE), cell_of=e(n, np.int64), cstart=e(self.max_cells + 1, np.int64),
                        items=e(n, np.int64), K=e((4, n, width)), P1=e((n, width)), P2=e((n, width)),
                        rep_s=e(n), rep_seen=e(n, np.int64), rep_kind=e(n, np.int64), rep_seg=e(n, np.int64),
                        rep_ov=e(n, np.int64), rec_f=e((1, n, 4)), rec_i=e((1, n, 4), np.int64),
                        cross_n=np.zeros(n, np.int64), cross_k=e((n, 1), np.int64), cross_v=e((n, 1, 3)),
                        cross_d=e((n, 1), np.int8), rd=np.zeros((n, 1)), rec_m=np.zeros((1, n, self.n_mem)))

    def tick(self, real_state: np.ndarray, moving: np.ndarray) -> TickResult:
        """One step from the current state with the real robots at ``real_state`` ((n_real, 3) x, y, θ).

        ``moving[k]`` False holds real robot k still within the step (stale, lost, absent:
        its speed is 0). Under a controller its memory goes on as the engine integrates and
        updates it at the held pose, so that every recorded ω is the engine's.
        """
        X = self.X
        X[self.real, :N_STATE] = real_state
        v = np.where(moving, self.v[self.real], 0.0)
        self.prm[self.real, P_V] = v
        b = self.buf
        with quiet():
            done, rows = run_chunk(X, self.step_no, 1, 1, self.prm, self.rho, self.geo,
                                   self.setup.swarm.ring_length, self.side, self.reach, self.max_cells, 0.0, 0.0,
                                   b["g"], b["cell_of"], b["cstart"], b["items"], b["K"], b["P1"], b["P2"],
                                   b["rep_s"], b["rep_seen"], b["rep_kind"], b["rep_seg"], b["rep_ov"],
                                   b["rec_f"], b["rec_i"], b["cross_n"], b["cross_k"], b["cross_v"], b["cross_d"],
                                   self.ctl, b["rd"], b["rec_m"], None, True)
        if done != 1 or rows != 1:  # a controller's update made a state non-finite, or a crossing buffer is full
            raise RuntimeError(f"the swarm engine did {done} steps and {rows} records instead of 1 at tick "
                               f"{self.step_no} (a non-finite state from the controller, or a full crossing buffer)")
        self.step_no += 1
        f = b["rec_f"][0]
        return TickResult(state=f[:, :3], reading=f[:, 3], info=b["rec_i"][0], omega=b["K"][0, :, 2],
                          memory=b["rec_m"][0])

    def outputs(self, res: TickResult, moving: np.ndarray):
        """(ω, v) of every robot at this tick and the commands of the moving real robots ({k: Command}).

        Built-in law: ω is the engine's for virtual and held robots and a moving real robot's
        command (:func:`robot_command`, all at once by ``robot_commands``; equal to the
        engine's). Controller: every robot's (ω, v) is the law at its state, memory and
        reading (:func:`controller_commands`), the engine's first-stage call. A command with a
        non-finite ω or v is not sent (it is recorded).
        """
        nv = self.setup.n_virtual
        cmds = {}
        if self.ctl is not None:
            state = np.concatenate([res.state, res.memory], axis=1)
            omega, v = controller_commands(self.ctl[0], (self.step_no - 1) * self.row[P_DT], state,
                                           res.reading, self.prm)
            for k in np.flatnonzero(moving):
                om, sp = float(omega[nv + k]), float(v[nv + k])
                if np.isfinite(om) and np.isfinite(sp):
                    cmds[int(k)] = Command(om, sp)
            return omega, v, cmds
        omega = res.omega.copy()
        v = self.v.copy()
        v[nv:] = np.where(moving, self.v[nv:], 0.0)
        ks = np.flatnonzero(moving)
        om, sp = robot_commands(res.reading, self.prm, nv + ks)
        omega[nv + ks], v[nv + ks] = om, sp
        for k, a, b in zip(ks.tolist(), om.tolist(), sp.tolist()):
            cmds[k] = Command(a, b)
        return omega, v, cmds

    def park(self) -> np.ndarray:
        """Where a real robot without a pose stands: its starting row (below the wall, out of range)."""
        rb = self.setup.swarm.robots
        return np.column_stack([rb["x0"], rb["y0"], rb["theta0"]])[self.real].astype(np.float64)
