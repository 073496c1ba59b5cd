"""The public swarm runner: set-up, the compiled steps in bounded chunks, and the outputs.

The kernel advances the swarm a chunk of steps at a time, into buffers sized by
``config.SWARM_RECORD_VALUES`` (recorded values) and ``config.SWARM_CROSS_CAP`` (section
crossings per robot); after each chunk the driver hands the rows to a sink: memory (a
Dataset at the end), a netCDF file growing along ``t`` and ``crossing`` (so a long run
needs memory for one chunk only), or a CSV table. The returned Dataset and the file hold
the same numbers in the same order.
"""

from __future__ import annotations

import contextlib
import json
import math
import warnings

import numba
import numpy as np
import xarray as xr

from wallchaos import config
from wallchaos.integrate.crossing import wrap_angles
from wallchaos.integrate.rk4 import METHODS, RunStopped, quiet, run_rows
from wallchaos.io import atomic_path, check_output
from wallchaos.labels import VARIABLES, label
from wallchaos.model.discs import ROBOT_KIND_NAMES
from wallchaos.model.params import ParameterError, RobotParams
from wallchaos.model.rows import N_STATE
from wallchaos.model.sensor import KIND_NAMES
from wallchaos.swarm import events as _events
from wallchaos.swarm.sensing import sensed_ctl
from wallchaos.swarm.setup import PER_ROBOT, SwarmSetup, build_setup
from wallchaos.swarm.step import SEEN_NONE, SEEN_WALL, run_chunk, sense_all, step_scratch

__all__ = ["swarm", "run_setup", "robot_section", "engine_constants", "SWARM_SUFFIXES", "CSV_COLUMNS"]

SWARM_SUFFIXES = (".nc", ".csv")
CSV_COLUMNS = ("t", "robot", "x", "y", "theta", "s", "seen")

#: (name, dtype) of the (t, robot) variables.
_FIELDS = (("x", np.float64), ("y", np.float64), ("theta", np.float64), ("theta_unwrapped", np.float64),
           ("s", np.float64), ("seen", np.int32), ("kind", np.int8), ("segment", np.int32), ("overlaps", np.int32))
#: (name, dtype) of the crossing variables.
_CROSS = (("crossing_robot", np.int64), ("crossing_k", np.int64), ("crossing_t", np.float64),
          ("crossing_y", np.float64), ("crossing_theta", np.float64), ("direction", np.int8))
_KINDS = {**KIND_NAMES, **ROBOT_KIND_NAMES}
_VAR_ATTRS = {
    "seen": {"flag_values": [SEEN_WALL, SEEN_NONE], "flag_meanings": "wall nothing",
             "comment": "what the reading came from: the index of a robot (>= 0), -2 the wall, -1 nothing within R"},
    "kind": {"flag_values": sorted(_KINDS), "flag_meanings": " ".join(_KINDS[k] for k in sorted(_KINDS))},
    "segment": {"comment": "wall segment seen (index within one period), -1 when not the wall"},
    "overlaps": {"comment": "how many other robots' discs overlap this robot's (|c_i - c_j| < rho_i + rho_j)"},
    "direction": {"flag_values": [-1, 1], "flag_meanings": "backward forward"},
    "reading": {"units": "length", "long_name": "readings the controller saw at the state, one per sensor"},
    "robot_key": {"units": "1", "long_name": "robot's key in the sensors' noise generator"},
}


def _memory_names(ctl) -> list[str]:
    """The (t, robot) variable of each memory slot: its name, prefixed where a name is taken."""
    taken = {name for name, _ in _FIELDS} | set(PER_ROBOT) | {"t", "robot", "crossing", "crossings", "x_final",
                                                              "reading", "sensor", "robot_key",
                                                              "y_final", "theta_final"} | {n for n, _ in _CROSS}
    return [f"memory_{name}" if name in taken else name for name in ctl.memory + ctl.discrete]


def _fields(setup: SwarmSetup) -> tuple:
    """(name, dtype) of every (t, robot) variable: _FIELDS, then a controller's memory slots
    (then ``reading``, on (t, robot, sensor), with sensors)."""
    if not setup.law.controlled:
        return _FIELDS
    out = _FIELDS + tuple((name, np.float64) for name in _memory_names(setup.law.controller))
    return out + ((("reading", np.float64),) if setup.sensors is not None else ())


def _dims(name: str) -> tuple:
    return ("t", "robot", "sensor") if name == "reading" else ("t", "robot")


def _var_attrs(setup: SwarmSetup) -> dict:
    out = dict(_VAR_ATTRS)
    if setup.law.controlled:
        c = setup.law.controller
        for name, slot in zip(_memory_names(c), c.memory + c.discrete):
            out[name] = {"units": "1", "long_name": f"controller {c.name!r} memory slot {slot!r}"}
    return out


def _param_rows(setup: SwarmSetup) -> np.ndarray:
    """Each robot's kernel parameter row, built by the single robot's ``run_rows`` (bit for bit)."""
    rb = setup.robots
    keys = np.column_stack([rb["phi"], rb["v"], rb["alpha"], rb["R"], rb["r"]])
    uniq, inv = np.unique(keys, axis=0, return_inverse=True)
    brain = setup.law
    # A controller's rows: the model's (as a single robot's, libm's cos/sin), then its per-robot parameters.
    law = brain if not brain.controlled else "linear"
    rows = np.array([run_rows(RobotParams(phi=u[0], v=u[1], alpha=u[2], R=u[3], r=u[4], dt=setup.dt), law)
                     for u in uniq])
    rows = np.ascontiguousarray(rows[np.asarray(inv).ravel()])
    return rows if not brain.controlled else np.ascontiguousarray(brain.param_rows({}, rows))


def engine_constants(setup: SwarmSetup, cell_list: bool = True):
    """What the compiled step needs besides scratch: ``(prm, rho, geo, reach, side, max_cells)``.

    Parameter rows, body radii, wall geometry, the search radius R_max + ρ_max (R_max the
    largest range of any sensor of any robot), the cell side (one list serves the four
    stages of a step at speeds up to v_max; the step widens it when a stage moved a robot
    farther, under repulsion or a controller) and the cell budget.
    """
    rb = setup.robots
    prm = _param_rows(setup)
    rho = np.ascontiguousarray(rb["radius"])
    r_max = setup.sensor_reach()  # R_max, or the largest range of any robot's sensors
    geo = tuple(setup.wall.geometry(r_max))
    reach = r_max + float(rho.max())
    C = (reach + 2.0 * float(rb["v"].max()) * setup.dt) * (1.0 + config.SWARM_SKIN_REL) if cell_list else math.inf
    side = C / config.SWARM_CELL_SPLIT  # cell side: the search visits SWARM_CELL_SPLIT cells either way
    return prm, rho, geo, reach, side, 2 * setup.n + 16


# --- sinks ---------------------------------------------------------------------------------


class _MemorySink:
    def __init__(self, setup):
        self.fields = _fields(setup)
        self.rows = {name: [] for name, _ in self.fields}
        self.t = []
        self.cross = {name: [] for name, _ in _CROSS}

    def add_rows(self, t, cols):
        # Copies: the columns are views of the kernel's buffers, which the next chunk reuses.
        self.t.append(np.array(t))
        for k, v in cols.items():
            self.rows[k].append(np.array(v))

    def add_crossings(self, cols):
        for k, v in cols.items():
            self.cross[k].append(np.array(v))

    def finish(self, setup, per_robot, attrs):
        data = {k: (_dims(k), np.concatenate(v) if v else np.zeros((0, setup.n) + (len(_dims(k)) - 2) * (0,), dt))
                for (k, dt), v in zip(self.fields, self.rows.values())}
        data.update({k: ("robot", v) for k, v in per_robot.items()})
        data.update({k: ("crossing", np.concatenate(self.cross[k]) if self.cross[k] else np.zeros(0, dt))
                     for k, dt in _CROSS})
        n_cross = data["crossing_robot"][1].size
        ds = xr.Dataset(data, coords={"t": np.concatenate(self.t), "robot": np.arange(setup.n),
                                      "crossing": np.arange(n_cross)}, attrs=attrs)
        extra = _var_attrs(setup)
        for name, var in ds.variables.items():
            var.attrs.update(extra.get(name, {}))
        return label(ds)


class _NetCDFSink:
    """Grows ``t`` and ``crossing`` in an HDF5-backed netCDF file as chunks arrive."""

    def __init__(self, setup, path):
        import h5netcdf

        self.f = h5netcdf.File(path, "w")
        n = setup.n
        self.f.dimensions = {"t": None, "robot": n, "crossing": None,
                             **({"sensor": setup.sensor_tables().shape[1]} if setup.sensors is not None else {})}
        rows = max(1, min(2 ** 16 // n, 256))  # chunks of at most 64k values (HDF5 allocates whole chunks)
        self.v = {"t": self.f.create_variable("t", ("t",), np.float64, chunks=(1024,)),
                  "crossing": self.f.create_variable("crossing", ("crossing",), np.int64, chunks=(4096,))}
        for name, dt in _fields(setup):
            dims = _dims(name)
            size = (rows, n) + ((self.f.dimensions["sensor"].size,) if len(dims) == 3 else ())
            self.v[name] = self.f.create_variable(name, dims, dt, chunks=size)
        for name, dt in _CROSS:
            self.v[name] = self.f.create_variable(name, ("crossing",), dt, chunks=(4096,))
        self.f.create_variable("robot", ("robot",), np.int64, data=np.arange(n))
        self.nt = 0
        self.nc = 0

    def add_rows(self, t, cols):
        a, b = self.nt, self.nt + t.size
        self.f.resize_dimension("t", b)
        self.v["t"][a:b] = t
        for k, v in cols.items():
            self.v[k][a:b, ...] = v
        self.nt = b

    def add_crossings(self, cols):
        m = next(iter(cols.values())).size
        if not m:
            return
        a, b = self.nc, self.nc + m
        self.f.resize_dimension("crossing", b)
        self.v["crossing"][a:b] = np.arange(a, b)
        for k, v in cols.items():
            self.v[k][a:b] = v
        self.nc = b

    def finish(self, setup, per_robot, attrs):
        for k, v in per_robot.items():
            self.f.create_variable(k, ("robot",), v.dtype, data=v)
        # The attributes label() gives the in-memory Dataset, written the same way.
        extra = _var_attrs(setup)
        for name, var in self.f.variables.items():
            for k, val in {**dict(zip(("units", "long_name"), VARIABLES.get(name, ()))),
                           **extra.get(name, {})}.items():
                var.attrs[k] = val
        for k, val in label(xr.Dataset(attrs=dict(attrs))).attrs.items():
            self.f.attrs[k] = int(val) if isinstance(val, bool) else val
        self.f.close()

    def abort(self):
        with contextlib.suppress(Exception):
            self.f.close()


class _CSVSink:
    """Rows ``t,robot,x,y,theta,s,seen``, floats exact (17 significant digits); crossings are not written."""

    def __init__(self, setup, path):
        self.fh = open(path, "w")
        self.fh.write(",".join(CSV_COLUMNS) + "\n")
        self.robot = np.arange(setup.n)

    def add_rows(self, t, cols):
        for r in range(t.size):
            table = np.column_stack([np.full(self.robot.size, t[r]), self.robot, cols["x"][r], cols["y"][r],
                                     cols["theta"][r], cols["s"][r], cols["seen"][r]])
            np.savetxt(self.fh, table, fmt=["%.17g", "%d", "%.17g", "%.17g", "%.17g", "%.17g", "%d"], delimiter=",")

    def add_crossings(self, cols):
        pass

    def finish(self, setup, per_robot, attrs):
        self.fh.close()

    def abort(self):
        self.fh.close()


# --- the run -------------------------------------------------------------------------------


@contextlib.contextmanager
def _threads(parallel: bool):
    import numba

    before = numba.get_num_threads()
    if not parallel:
        numba.set_num_threads(1)
    try:
        yield
    finally:
        numba.set_num_threads(before)


def _domains() -> int:
    """The fewest domains a parallel step is cut into: one per thread numba runs now."""
    return numba.get_num_threads()


def _tile() -> int:
    """Robots per domain of a step (``config.SWARM_TILE``; 0: domains only per thread)."""
    return config.SWARM_TILE


def run_setup(setup: SwarmSetup, sink=None, *, parallel: bool = True, progress: bool = False,
              cell_list: bool = True):
    """Integrate a validated swarm into ``sink`` (memory by default); returns the sink's result.

    ``cell_list=False`` searches every pair (brute force, O(N²)); the numbers are the same.
    """
    n = setup.n
    rb = setup.robots
    sink = _MemorySink(setup) if sink is None else sink
    prm, rho, geo, reach, side, max_cells = engine_constants(setup, cell_list)
    brain = setup.law
    X = brain.state_rows({k: rb[k] for k in ("phi", "x0", "y0", "theta0")})
    g, cell_of, cstart, items, K, P1, P2, rep_s, rep_seen, rep_kind, rep_seg, rep_ov = step_scratch(
        n, max_cells, X.shape[1])
    rows_cap = max(1, config.SWARM_RECORD_VALUES // n)
    n_mem = X.shape[1] - N_STATE
    # Controller path only: its (law, update), the robots' readings, the recorded memory.
    ctl = None if not brain.controlled else (brain.controller.law, brain.controller.update)
    n_read = 0
    if setup.sensors is not None:
        # Several or imperfect sensors (swarm/sensing.py); the readings seen are recorded after the memory.
        ctl = sensed_ctl(brain, setup.sensor_tables(), setup.robot_keys, setup.sensor_ring())
        n_read = ctl[2].shape[1]
    rd = np.zeros((n, 1))
    rec_m = np.empty((rows_cap, n, n_mem + n_read))
    mem_names = [] if not brain.controlled else _memory_names(brain.controller)
    rec_f = np.empty((rows_cap, n, 4))
    rec_i = np.empty((rows_cap, n, 4), np.int64)
    cap = config.SWARM_CROSS_CAP
    cross_n = np.zeros(n, np.int64)
    cross_k = np.empty((n, cap), np.int64)
    cross_v = np.empty((n, cap, 3))
    cross_d = np.empty((n, cap), np.int8)
    lam = setup.section_period
    every = setup.every
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=setup.steps, unit="step", desc=f"swarm of {n}")

    def emit(steps_recorded, f, i, m):
        cols = {**{name: m[:, :, k] for k, name in enumerate(mem_names)}, "x": f[:, :, 0], "y": f[:, :, 1], "theta": wrap_angles(f[:, :, 2]), "theta_unwrapped": f[:, :, 2],
                "s": f[:, :, 3], "seen": i[:, :, 0].astype(np.int32), "kind": i[:, :, 1].astype(np.int8),
                "segment": i[:, :, 2].astype(np.int32), "overlaps": i[:, :, 3].astype(np.int32)}
        if n_read:
            cols["reading"] = m[:, :, n_mem:]
        sink.add_rows(steps_recorded * setup.dt, cols)

    counts = np.zeros(n, np.int64)
    status = np.full(X.shape[1] + 2, -1.0)  # robot, step, row of a state that became non-finite

    def flush_crossings():
        nonlocal counts
        if cross_n.any():
            robot = np.repeat(np.arange(n), cross_n)
            sel = np.arange(cap)[None, :] < cross_n[:, None]
            sink.add_crossings({"crossing_robot": robot, "crossing_k": cross_k[sel],
                                "crossing_t": cross_v[:, :, 0][sel], "crossing_y": cross_v[:, :, 1][sel],
                                "crossing_theta": cross_v[:, :, 2][sel], "direction": cross_d[sel]})
            counts += cross_n

    def record(row, t):
        sense_all(X, prm, rho, geo, setup.ring_length, side, max_cells, g, cell_of, cstart, items,
                  setup.repulsion, K, rep_s, rep_seen, rep_kind, rep_seg, rep_ov, P1, ctl, rd, t, False)
        rec_m[row, :, :n_mem] = X[:, N_STATE:]
        if n_read:
            rec_m[row, :, n_mem:] = ctl[5]
        rec_f[row, :, :3] = X[:, :N_STATE]
        rec_f[row, :, 3] = rep_s
        for c, arr in enumerate((rep_seen, rep_kind, rep_seg, rep_ov)):
            rec_i[row, :, c] = arr

    switches = None
    try:
        with _threads(parallel), quiet():
            step = 0
            if setup.method == "events":
                switches = _events_loop(setup, X, prm, rho, geo, reach, rows_cap, record,
                                        lambda t, k: emit(t, rec_f[:k], rec_i[:k], rec_m[:k]), flush_crossings,
                                        cross_n, cross_k, cross_v, cross_d, status, bar, parallel, lam)
                step = setup.steps
            while step < setup.steps:
                todo = min(setup.steps - step, rows_cap * every)
                done, rows = run_chunk(X, step, todo, every, prm, rho, geo, setup.ring_length, side, reach,
                                       max_cells, lam, setup.repulsion, g, cell_of, cstart, items, K, P1, P2,
                                       rep_s, rep_seen, rep_kind, rep_seg, rep_ov, rec_f, rec_i,
                                       cross_n, cross_k, cross_v, cross_d, ctl, rd, rec_m, status,
                                       domains=_domains(), tile=_tile())
                if rows:  # the grid states from step on (a stopped run's last one may be past its last step)
                    first = -(-step // every) * every
                    emit(first + every * np.arange(rows), rec_f[:rows], rec_i[:rows], rec_m[:rows])
                flush_crossings()
                step += done
                if bar is not None:
                    bar.update(done)
                if status[0] >= 0:
                    break
            if status[0] < 0 and setup.steps % every == 0 and switches is None:
                # (a controller's update at this state ran at the end of the last chunk)
                record(0, setup.steps * setup.dt)
                emit(np.array([setup.steps]), rec_f[:1], rec_i[:1], rec_m[:1])
    except BaseException:
        if hasattr(sink, "abort"):
            sink.abort()
        raise
    finally:
        if bar is not None:
            bar.close()
    per_robot = {k: np.asarray(rb[k], np.float64) for k in PER_ROBOT}
    per_robot.update(x_final=X[:, 0].copy(), y_final=X[:, 1].copy(), theta_final=wrap_angles(X[:, 2]),
                     crossings=counts)
    if setup.sensors is not None:
        per_robot["robot_key"] = setup.robot_keys.copy()
    attrs = {"model": "wallchaos swarm (MODEL.md, A swarm)", **brain.describe(),
             "integrator": "RK4 fixed step, synchronous over the swarm", "neighbour_search":
             "cell list" if cell_list else "all pairs"}
    if switches is not None:
        per_robot.update({name: switches[:, c].copy() for c, name in enumerate(SWITCH_COUNTS)})
        attrs.update(integrator=METHODS["events"] + ", synchronous within each cluster of robots in reach",
                     neighbour_search="sorted sweep", switches=int(switches[:, 0].sum()),
                     unlocated_switches=int(switches[:, 1].sum()), sliding_segments=int(switches[:, 2].sum()))
    attrs.pop("seed", None)  # the sensors' noise seed is the swarm's, in setup.attrs()
    if setup.sensors is None:
        attrs.pop("sensors", None)  # MODEL.md's one exact sensor plus the discs
    elif setup.per_robot_sensors:
        attrs["sensors"] = json.dumps([[q.describe() for q in lst] for lst in setup.sensors])
    if status[0] >= 0:
        attrs.update(_stopped(setup, brain, status, X))
    attrs.update(setup.wall.describe())
    attrs["wall_json"] = setup.wall.to_json()  # so that figures can redraw any wall, arenas included
    attrs.update(setup.attrs())
    return sink.finish(setup, per_robot, attrs)


#: Per-robot counts of an events run (docs/swarm.md, "Event-located swarm").
SWITCH_COUNTS = ("switches", "unlocated_switches", "sliding_segments", "cluster_steps")


def _events_loop(setup, X, prm, rho, geo, reach, rows_cap, record, emit_rows, flush_crossings, cross_n, cross_k,
                 cross_v, cross_d, status, bar, parallel, lam):
    """The events method's steps (:mod:`wallchaos.swarm.events`), recorded as the fixed step's:
    the states at 0, every·Δt, … <= steps·Δt with the sensor's report there. Returns the
    per-robot switch counts. X is advanced in place (the built-in laws' rows are the state alone)."""
    n = setup.n
    every = setup.every
    C = _events.cluster_reach(reach, float(setup.robots["v"].max()), setup.dt)
    mi, mf, sw = _events.motion_arrays(n)
    sf, s2, si = _events.step_scratch(n)
    st = np.full(N_STATE + 2, -1.0)
    rows = 0
    first = 0
    step = 0
    while True:
        if step % every == 0:
            record(rows, step * setup.dt)
            rows += 1
        if rows == rows_cap or (step >= setup.steps and rows):
            emit_rows(first + every * np.arange(rows), rows)
            first += every * rows
            rows = 0
        if step >= setup.steps:
            break
        todo = min(setup.steps - step, every - step % every)
        cross_n[:] = 0
        done = _events.events_steps(X, step, todo, prm, rho, geo, setup.ring_length, C, lam, mi, mf, sw, sf, s2,
                                    si, cross_k, cross_v, cross_d, cross_n, st, parallel)
        flush_crossings()
        step += done
        if bar is not None:
            bar.update(done)
        if st[0] >= 0:
            status[:N_STATE + 2] = st
            if rows:
                emit_rows(first + every * np.arange(rows), rows)
            break
    return sw


def _stopped(setup: SwarmSetup, brain, status: np.ndarray, X: np.ndarray) -> dict:
    """Warn that the run stopped on a non-finite state (naming time, robot and state); its attributes."""
    i, step = int(status[0]), int(status[1])
    t = step * setup.dt
    what = brain.where() if brain.controlled else f"the built-in law {brain.name!r}"
    warnings.warn(f"swarm stopped at t = {t!r} (step {step}): robot {i}'s state became non-finite, "
                  f"{status[2:].tolist()} (x, y, theta{', memory' if X.shape[1] > N_STATE else ''}), under {what}; "
                  f"its last finite state was {X[i].tolist()}. The results end at t = {t!r}, every robot at its "
                  "state there", RunStopped, stacklevel=3)
    return {"stopped_at": t, "stopped_robot": i}


def swarm(wall="square", *, n=None, periods=None, radius=None, phi=None, placement=None, x0=None, y0=None,
          theta0=None, v=None, alpha=None, R=None, r=None, dt=None, steps=None, t_max=None, every: int = 1,
          seed=None, band=None, params=None, repulsion=None, law="linear", law_params=None, section_period=None,
          sensors=None, robot_keys=None, method="rk4", out=None, parallel: bool = True, progress: bool = False):
    """Integrate a swarm of N robots that see the wall and each other (MODEL.md, "A swarm").

    Parameters
    ----------
    wall : Wall or str, default "square"
        A periodic wall (the swarm lives on a ring of ``periods`` periods) or a closed
        polygon (an arena); an open polyline needs explicit positions.
    n : int
        Number of robots, >= 1 (default: the length of ``x0`` or of the ``params`` CSV).
    periods : int, optional
        Ring length in periods (default ceil(n/4)); L = periods·λ must exceed 2(R + radius).
    radius, phi, v, alpha, R, r : scalar, list of n, or a distribution
        Per-robot body radius ρ >= 0 (default 0.25), half field of view Φ (required),
        speed, gain, range and set point. A distribution is ``("uniform", lo, hi)`` or
        ``("normal", mean, sd)``, drawn with ``seed``.
    placement : {"even", "random", "explicit"}, optional
        "even": x = x0 + i·L/n at y0 (default −2); "random": seeded, uniform along the
        ring within ``band`` = (far, near) below the wall's lowest point (default
        (3, 0.5)), or uniform inside an arena; "explicit": ``x0``, ``y0`` lists. Default:
        explicit when x0 is a list, else even on a ring and random in an arena.
    x0, y0, theta0 : scalar or list of n
        Starting positions and headings (θ default 0).
    dt : float, default 0.1
        The RK4 step, shared by the swarm.
    steps, t_max : int, float
        Run length (one of them; default t_max = 3000).
    every : int, default 1
        Record every ``every``-th state (and the last when it falls on the grid).
    seed : int, optional
        Seed for random placement and distributions, and of the sensors' noise (0 when
        none is given, as for ``simulate``).
    params : path, optional
        CSV with one row per robot and columns among x0, y0, theta0, phi, v, alpha, R, r, radius.
    repulsion : float, optional
        Soft-repulsion stiffness k > 0 (default none: discs may overlap).
    law : str, ControlLaw or Controller, default "linear"
        One law for the swarm: a built-in law, a library behaviour's name, a
        :class:`~wallchaos.model.controllers.Controller` or ``"path/to/file.py:name"``
        (docs/controllers.md). A controller reads one sensor: the robot's reading
        min(R, wall, discs); its ``update`` runs once per robot after each step.
    law_params : dict, optional
        The controller's parameters by name, each a scalar or a list of n (one per robot).
    section_period : float, optional
        λ of the section lines x = kλ (default the wall's period; none in an arena).
    sensors : optional
        The robots' sensors, as ``simulate`` takes them (a :class:`~wallchaos.model.sensors.Sensor`,
        ``"mount=...,phi=...,R=...,noise=...,dropout=...,quantum=...,delay=..."`` text, a dict, or
        a list of these): shared by every robot; or a list of n such lists, one per robot (each
        of the same length). Each sensor reads the wall and the other robots' discs exactly in
        its own sector, then its imperfections apply (docs/swarm.md, "Sensors"). Default:
        MODEL.md's one exact sensor.
    robot_keys : list of n int, optional
        Each robot's key in the noise generator (default its index): noise is keyed on (seed,
        robot key, step, sensor), so a robot keeps its noise under any reordering of the
        robots when its key goes with it.
    method : {"rk4", "events"}, default "rk4"
        "rk4": MODEL.md's fixed step, synchronous over the swarm. "events": every robot's
        switches located, the other robots' discs included, so that each RK4 stage sees one
        smooth piece (:mod:`wallchaos.swarm.events`; docs/swarm.md, "Event-located swarm"):
        the laws ``linear`` and ``saturated``, MODEL.md's one exact sensor, no repulsion.
        Adds per robot ``switches``, ``unlocated_switches``, ``sliding_segments``
        and ``cluster_steps`` (steps it took in a cluster of several robots).
    out : path, optional
        Stream the result to ``.nc`` (returned as a lazily opened Dataset) or ``.csv``
        (columns t, robot, x, y, theta, s, seen; the path is returned), atomically.
    parallel : bool, default True
        All numba threads (the numbers are identical on one).

    Returns
    -------
    xarray.Dataset
        Dimensions (t, robot): ``x``, ``y``, ``theta`` (wrapped), ``theta_unwrapped``,
        ``s``, ``seen`` (robot index, −2 wall, −1 nothing), ``kind``, ``segment``,
        ``overlaps``; coordinates ``t`` (= nΔt), ``robot`` and ``crossing`` (an index),
        every variable with ``units`` and ``long_name``; under a controller also each
        memory slot by its name (``memory_<name>`` where the name is taken), and with
        ``sensors`` the readings the controller saw, ``reading`` (t, robot, sensor); ``s``,
        ``seen``, ``kind``, ``segment`` are then the first sensor's exact report. Per robot:
        its parameters, start and final state, number of section crossings (and with
        ``sensors`` its ``robot_key``). Dimension ``crossing``: ``crossing_robot``,
        ``crossing_k``, ``crossing_t``, ``crossing_y``, ``crossing_theta`` and
        ``direction`` (+1 forward, −1 backward), chunk by chunk in time, robots in order
        within a chunk (:func:`robot_section` picks one robot's).
    """
    path = None if out is None else check_output(out, SWARM_SUFFIXES)
    setup = build_setup(wall, n=n, periods=periods, radius=radius, phi=phi, placement=placement, x0=x0, y0=y0,
                        theta0=theta0, v=v, alpha=alpha, R=R, r=r, dt=dt, steps=steps, t_max=t_max, every=every,
                        seed=seed, band=band, params=params, repulsion=repulsion, law=law, law_params=law_params,
                        section_period=section_period, sensors=sensors, robot_keys=robot_keys, method=method)
    if path is None:
        return run_setup(setup, parallel=parallel, progress=progress)
    with atomic_path(path) as tmp:
        sink = (_NetCDFSink if path.suffix.lower() == ".nc" else _CSVSink)(setup, tmp)
        run_setup(setup, sink, parallel=parallel, progress=progress)
    if path.suffix.lower() == ".nc":
        return xr.open_dataset(path, engine="h5netcdf")
    return path


def robot_section(ds: xr.Dataset, i: int) -> xr.Dataset:
    """Robot ``i``'s section crossings, in time order, as ``k, t, y, theta, direction`` on ``crossing``."""
    if not 0 <= int(i) < ds.sizes["robot"]:
        raise ParameterError(f"robot must be in [0, {ds.sizes['robot'] - 1}], got {i!r}")
    sel = np.flatnonzero(ds["crossing_robot"].values == int(i))
    sub = ds[["crossing_k", "crossing_t", "crossing_y", "crossing_theta", "direction"]].isel(crossing=sel)
    return sub.rename({"crossing_k": "k", "crossing_t": "t", "crossing_y": "y", "crossing_theta": "theta"})
