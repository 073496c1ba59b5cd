"""A hybrid run's record as an xarray Dataset (netCDF), and its replay in pure simulation.

On (tick, robot): the pose every robot had at the tick (``x, y, theta``; a real robot's as
it reported it, or held/parked), its reading ``s`` and what it saw, the turn rate and speed
(``omega``, ``v_cmd``: a real robot's command), ``status`` (virtual, live, stale, lost,
absent), the latency of the pose used and the age of the robot's latest pose. On
``message``: every accepted pose message; on ``event``: registrations, stale/lost/live
changes, disconnections; on ``reason``: the rejection counts, and the first rejected
messages on ``rejection``. :func:`replay` re-runs the record through the same engine with
the real robots' recorded poses scripted and returns the same (tick, robot) variables.
"""

from __future__ import annotations

import contextlib
import json

import numpy as np
import xarray as xr

from wallchaos import config
from wallchaos.hybrid.core import LIVE, STATUS, HybridSetup, Stepper, build_hybrid, memory_names
from wallchaos.hybrid.loop import EVENTS, TickRecord
from wallchaos.hybrid.schema import REASONS
from wallchaos.labels import label
from wallchaos.model.params import ParameterError

__all__ = ["SIMULATED", "TICK_VARS", "RecordFile", "differences", "record_dataset", "record_memory", "replay",
           "setup_of"]

#: The (tick, robot) variables a replay recomputes; they must match the record bit for bit.
SIMULATED = ("x", "y", "theta", "s", "seen", "kind", "segment", "overlaps", "omega", "v_cmd")

_UNITS = {
    "t": ("s", "simulated time of the tick"), "tick": ("1", "tick number"), "robot": ("1", "robot row"),
    "robot_id": ("1", "robot id (v0, v1, ... virtual; the real robots' own ids)"),
    "is_real": ("1", "1 for a real robot"),
    "x": ("m", "x position at the tick"), "y": ("m", "y position at the tick"),
    "theta": ("rad", "heading at the tick (virtual: unwrapped; real: as reported)"),
    "s": ("m", "reading: nearest visible point of the wall or of another disc"),
    "seen": ("1", "what the reading came from: robot row >= 0, -2 the wall, -1 nothing"),
    "kind": ("1", "sensor kind of the reading"), "segment": ("1", "wall segment seen, -1 if none"),
    "overlaps": ("1", "discs overlapping this robot's"),
    "omega": ("rad/s", "turn rate (a real robot's command)"), "v_cmd": ("m/s", "speed (a real robot's command)"),
    "status": ("1", "0 virtual, 1 live, 2 stale, 3 lost, 4 absent"),
    "latency": ("s", "round trip of the pose used: clock published to pose received"),
    "age": ("s", "age of the robot's latest pose when the tick used it (bridge clock)"),
    "tick_wall": ("s", "wall time the tick's clock was published, since the bridge started"),
    "tick_cost": ("s", "wall time of the tick's step and publishing"),
    "msg_robot": ("1", "robot row"), "msg_tick": ("1", "tick the pose answers"),
    "msg_recv": ("s", "wall time received (bridge clock)"), "msg_stamp": ("s", "robot's own stamp (its clock)"),
    "msg_x": ("m", "reported x"), "msg_y": ("m", "reported y"), "msg_theta": ("rad", "reported heading"),
    "msg_latency": ("s", "clock published to pose received"),
    "event_time": ("s", "wall time (bridge clock)"), "event_tick": ("1", "tick"),
    "event_robot": ("1", "robot row, -1 the bridge"), "event_kind": ("1", "event kind (see flag_meanings)"),
    "rejected": ("1", "messages rejected, by reason"), "reason": ("1", "rejection reason"),
    "rejection_time": ("s", "wall time (bridge clock)"), "rejection_reason": ("1", "index into reason"),
    "rejection_robot": ("1", "the topic's robot id"), "rejection_detail": ("1", "why"),
    "x_final": ("m", "x after the last tick (virtual robots)"), "y_final": ("m", "y after the last tick"),
    "theta_final": ("rad", "heading after the last tick"),
}


#: The (tick, robot) variables and their types, in the record's order (then any memory slots, float64).
TICK_VARS = (("x", np.float64), ("y", np.float64), ("theta", np.float64), ("s", np.float64), ("seen", np.int32),
             ("kind", np.int8), ("segment", np.int32), ("overlaps", np.int32), ("omega", np.float64),
             ("v_cmd", np.float64), ("status", np.int8), ("latency", np.float64), ("age", np.float64))
_MSG = (("msg_robot", np.int32), ("msg_tick", np.int64), ("msg_recv", np.float64), ("msg_stamp", np.float64),
        ("msg_x", np.float64), ("msg_y", np.float64), ("msg_theta", np.float64), ("msg_latency", np.float64))
_EVENT = (("event_time", np.float64), ("event_tick", np.int64), ("event_robot", np.int32), ("event_kind", np.int8))


def record_memory(setup: HybridSetup) -> list[str]:
    """The record's variable of each controller memory slot (none under a built-in law)."""
    return memory_names(setup, taken=set(_UNITS) | {"t", "tick", "robot"})


def _tick_vars(rows: dict, n: int, mem: list) -> dict:
    """The (tick, robot) variables from a TickRecord's rows (lists of per-tick arrays)."""
    def stack(k, tail=(), dtype=np.float64):
        return np.stack(rows[k]) if rows.get(k) else np.zeros((0, n) + tail, dtype)

    state = stack("state", (3,))
    info = stack("info", (4,), np.int64)
    out = {"x": state[:, :, 0].copy(), "y": state[:, :, 1].copy(), "theta": state[:, :, 2].copy(),
           "s": stack("reading"), "seen": info[:, :, 0].astype(np.int32), "kind": info[:, :, 1].astype(np.int8),
           "segment": info[:, :, 2].astype(np.int32), "overlaps": info[:, :, 3].astype(np.int32),
           "omega": stack("omega"), "v_cmd": stack("v_cmd")}
    m = out["s"].shape[0]
    for k in ("status", "latency", "age"):  # a replay has none of these
        out[k] = stack(k) if rows.get(k) else np.zeros((m, n))
    out["status"] = out["status"].astype(np.int8)
    if mem:
        memory = stack("memory", (len(mem),))
        for j, name in enumerate(mem):
            out[name] = memory[:, :, j].copy()
    return out


def _columns(rows, spec):
    arr = list(zip(*rows)) if rows else [[] for _ in spec]
    return {k: np.asarray(a, dtype=d) for (k, d), a in zip(spec, arr)}


def _robot_vars(setup: HybridSetup, inbox, stepper: Stepper) -> dict:
    """What is not streamed: per robot, the rejection counts and log (at most HYBRID_REJECT_LOG)."""
    sw = setup.swarm
    data = {"is_real": ("robot", (np.arange(sw.n) >= setup.n_virtual).astype(np.int8))}
    for k, c in zip(("x_final", "y_final", "theta_final"), range(3)):
        data[k] = ("robot", stepper.X[:, c].copy())
    data["rejected"] = ("reason", np.array([inbox.rejected.get(q, 0) for q in REASONS], np.int64))
    rj = _columns(inbox.reject_log, (("rejection_time", np.float64), ("rejection_reason", np.int8),
                                     ("rejection_robot", str), ("rejection_detail", str)))
    data.update({k: ("rejection", v) for k, v in rj.items()})
    return data


def _attrs(setup: HybridSetup, inbox, attrs) -> dict:
    a = {"model": "wallchaos hybrid run (docs/hybrid.md)", "schema": 1, "ring_length": setup.swarm.ring_length,
         "bridge_epoch": inbox.epoch}
    a.update(setup.attrs())
    a.update(attrs or {})
    return a


def _var_attrs(setup: HybridSetup) -> dict:
    """Each variable's attributes: units and long name, flags."""
    out = {k: {"units": u, "long_name": n} for k, (u, n) in _UNITS.items()}
    brain = setup.swarm.law
    if brain.controlled:
        c = brain.controller
        for name, slot in zip(record_memory(setup), c.memory + c.discrete):
            out[name] = {"units": "1", "long_name": f"controller {c.name!r} memory slot {slot!r} the tick's law used"}
    out["status"].update(flag_values=sorted(STATUS), flag_meanings=" ".join(STATUS[k] for k in sorted(STATUS)))
    out["event_kind"].update(flag_values=list(range(len(EVENTS))), flag_meanings=" ".join(EVENTS))
    return out


def record_dataset(setup: HybridSetup, rec, inbox, stepper: Stepper, attrs: dict | None = None) -> xr.Dataset:
    """The record of a run of :func:`wallchaos.hybrid.loop.run_loop` as a labelled Dataset (in memory)."""
    sw = setup.swarm
    mem = record_memory(setup)
    n_t = len(rec.rows["reading"])
    data = {k: (("tick", "robot"), v) for k, v in _tick_vars(rec.rows, sw.n, mem).items()}
    data["tick_wall"] = ("tick", np.asarray(rec.rows["tick_time"], np.float64))
    data["tick_cost"] = ("tick", np.asarray(rec.rows["tick_cost"], np.float64))
    data.update({k: ("message", v) for k, v in _columns(inbox.messages, _MSG).items()})
    data.update({k: ("event", v) for k, v in _columns(inbox.events, _EVENT).items()})
    data.update(_robot_vars(setup, inbox, stepper))
    coords = {"tick": np.arange(n_t), "t": ("tick", np.arange(n_t) * sw.dt), "robot": np.arange(sw.n),
              "robot_id": ("robot", np.array(setup.ids, dtype=str)), "reason": np.array(REASONS, dtype=str)}
    ds = xr.Dataset(data, coords=coords, attrs=_attrs(setup, inbox, attrs))
    extra = _var_attrs(setup)
    for name, var in ds.variables.items():
        var.attrs.update(extra.get(name, {}))
    return ds


class RecordFile:
    """A record streamed to a netCDF file (HDF5, h5netcdf) as the run goes: memory bounded by one chunk.

    Every ``chunk`` ticks (``config.HYBRID_RECORD_CHUNK`` values of a (tick, robot)
    variable) the loop hands the ticks over (:meth:`add`) and the pose messages and events
    received since are moved out of the inbox; the per-robot variables, the rejections and
    the attributes are written by :meth:`finish`. Write it to a temporary path and rename
    it when finished (:func:`wallchaos.io.atomic_path`): a run that stops half way leaves no
    file under the record's name. The file holds what :func:`record_dataset` holds.
    """

    def __init__(self, setup: HybridSetup, path, chunk_values: int | None = None):
        import h5netcdf

        self.setup = setup
        n = setup.swarm.n
        self.n = n
        self.mem = record_memory(setup)
        self.chunk = max(1, (config.HYBRID_RECORD_CHUNK if chunk_values is None else int(chunk_values)) // n)
        self.inbox = None
        self.f = f = h5netcdf.File(path, "w")
        f.dimensions = {"tick": None, "robot": n, "message": None, "event": None}
        self.v = {"tick": f.create_variable("tick", ("tick",), np.int64, chunks=(1024,)),
                  "t": f.create_variable("t", ("tick",), np.float64, chunks=(1024,)),
                  "tick_wall": f.create_variable("tick_wall", ("tick",), np.float64, chunks=(1024,)),
                  "tick_cost": f.create_variable("tick_cost", ("tick",), np.float64, chunks=(1024,))}
        for name, dt in TICK_VARS + tuple((q, np.float64) for q in self.mem):
            self.v[name] = f.create_variable(name, ("tick", "robot"), dt, chunks=(self.chunk, n))
        for spec, dim in ((_MSG, "message"), (_EVENT, "event")):
            for name, dt in spec:
                self.v[name] = f.create_variable(name, (dim,), dt, chunks=(4096,))
        self.size = {"tick": 0, "message": 0, "event": 0}

    def bind(self, inbox):
        self.inbox = inbox

    def _append(self, dim: str, cols: dict):
        m = len(next(iter(cols.values())))
        if not m:
            return
        a, b = self.size[dim], self.size[dim] + m
        self.f.resize_dimension(dim, b)
        for k, v in cols.items():
            self.v[k][a:b, ...] = v
        self.size[dim] = b

    def add(self, rows: dict):
        """Append ticks (a TickRecord's rows), then the messages and events received so far."""
        cols = _tick_vars(rows, self.n, self.mem)
        a = self.size["tick"]
        m = cols["s"].shape[0]
        cols.update(tick=np.arange(a, a + m), t=np.arange(a, a + m) * self.setup.swarm.dt,
                    tick_wall=np.asarray(rows["tick_time"], np.float64),
                    tick_cost=np.asarray(rows["tick_cost"], np.float64))
        self._append("tick", cols)
        self._drain()

    def _drain(self):
        ib = self.inbox
        with ib.cond:  # the network thread appends to these lists
            msgs, ib.messages = ib.messages, []
            events, ib.events = ib.events, []
        self._append("message", _columns(msgs, _MSG))
        self._append("event", _columns(events, _EVENT))

    def finish(self, rec, stepper: Stepper, attrs: dict | None = None):
        """Write what is left and what is not streamed, and close the file."""
        import h5py

        rec.flush()
        self._drain()
        setup, f = self.setup, self.f
        f.dimensions["reason"] = len(REASONS)
        f.dimensions["rejection"] = len(self.inbox.reject_log)
        f.create_variable("robot", ("robot",), np.int64, data=np.arange(self.n))
        string = h5py.string_dtype()
        f.create_variable("robot_id", ("robot",), string, data=np.array(setup.ids, dtype=object))
        f.create_variable("reason", ("reason",), string, data=np.array(REASONS, dtype=object))
        for k, (dim, v) in _robot_vars(setup, self.inbox, stepper).items():
            if v.dtype.kind == "U":
                f.create_variable(k, (dim,), string, data=np.asarray(v, dtype=object))
            else:
                f.create_variable(k, (dim,), v.dtype, data=v)
        extra = _var_attrs(setup)
        for name, var in f.variables.items():
            for k, val in extra.get(name, {}).items():
                var.attrs[k] = val
            dims = var.dimensions
            # the non-index coordinates, as xarray writes them (t on tick, robot_id on robot)
            co = [c for c, d in (("t", "tick"), ("robot_id", "robot")) if d in dims and name not in ("t", "robot_id")]
            if co and name not in ("tick", "robot"):
                var.attrs["coordinates"] = " ".join(co)
        for k, val in label(xr.Dataset(attrs=_attrs(setup, self.inbox, attrs))).attrs.items():
            if val is not None:
                f.attrs[k] = int(val) if isinstance(val, bool) else val
        f.close()

    def abort(self):
        with contextlib.suppress(Exception):
            self.f.close()


def setup_of(ds: xr.Dataset) -> HybridSetup:
    """The hybrid set-up a record was made with (wall, robots, virtual start poses, timing)."""
    from wallchaos.plots.swarm import swarm_wall

    a = ds.attrs
    if "n_virtual" not in a or "wall_json" not in a:
        raise ParameterError("this file is not a wallchaos hybrid record (no n_virtual / wall_json attributes)")
    nv = int(a["n_virtual"])
    real = [q for q in str(a.get("real_ids", "")).split(",") if q]
    kw = {k: float(a[f"robot_{k}"]) for k in ("phi", "v", "alpha", "R", "r", "radius")}
    start = {}
    if nv:
        if ds.sizes["tick"] == 0:
            raise ParameterError("the record has no ticks to take the virtual robots' start from")
        start = {k: ds[name].values[0, :nv].tolist() for k, name in (("x0", "x"), ("y0", "y"), ("theta0", "theta"))}
        start["placement"] = "explicit"
    periods = a.get("periods")
    law, law_params = str(a["law"]), None
    if "controller_source" in a:  # a controller: loaded again from its source, with the run's parameters
        law, law_params = str(a["controller_source"]), json.loads(str(a["law_params"]))
    return build_hybrid(swarm_wall(ds), virtual=nv, real=real, periods=None if periods is None else int(periods),
                        mode=str(a["mode"]), steps=int(ds.sizes["tick"]), dt=float(a["dt"]), law=law,
                        law_params=law_params,
                        timeout=float(a["timeout"]), lost_after=int(a["lost_after"]), run=str(a["run"]),
                        pace=bool(int(a.get("pace", 0))),
                        **kw, **start)


def replay(ds: xr.Dataset) -> xr.Dataset:
    """Re-run a record in pure simulation, the real robots following their recorded poses and status.

    Returns the :data:`SIMULATED` variables on (tick, robot) and any controller memory, to
    compare with the record's.
    """
    setup = setup_of(ds)
    st = Stepper(setup)
    nv = setup.n_virtual
    real_xyz = np.stack([ds[k].values[:, nv:] for k in ("x", "y", "theta")], axis=-1)
    live = ds["status"].values[:, nv:] == LIVE
    rec = TickRecord(setup.swarm.n)
    for n in range(ds.sizes["tick"]):
        res = st.tick(real_xyz[n], live[n])
        omega, v_cmd, _ = st.outputs(res, live[n])
        rec.add(state=res.state, reading=res.reading, info=res.info, omega=omega, v_cmd=v_cmd, memory=res.memory)
    mem = record_memory(setup)
    cols = _tick_vars(rec.rows, setup.swarm.n, mem)
    return xr.Dataset({k: (("tick", "robot"), cols[k]) for k in SIMULATED + tuple(mem)},
                      coords={"tick": np.arange(ds.sizes["tick"]), "robot": np.arange(setup.swarm.n)},
                      attrs={"replay_of": str(ds.attrs.get("run", ""))})


def differences(record: xr.Dataset, replayed: xr.Dataset) -> list[str]:
    """The SIMULATED variables (and memory slots) where a replay differs from the record (bitwise; NaN equals NaN)."""
    bad = []
    mem = [k for k in replayed.data_vars if k not in SIMULATED]
    for k in SIMULATED + tuple(mem):
        if k not in record:
            bad.append(k)
            continue
        a, b = record[k].values, replayed[k].values
        if a.shape != b.shape or not np.array_equal(a.view(np.uint8) if a.dtype == b.dtype else a,
                                                    b.view(np.uint8) if a.dtype == b.dtype else b):
            bad.append(k)
    return bad

