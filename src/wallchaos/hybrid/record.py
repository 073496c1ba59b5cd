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

import numpy as np
import xarray as xr

from wallchaos.hybrid.core import LIVE, STATUS, HybridSetup, Stepper, build_hybrid
from wallchaos.hybrid.loop import EVENTS, TickRecord
from wallchaos.hybrid.schema import REASONS
from wallchaos.model.params import ParameterError

__all__ = ["SIMULATED", "differences", "record_dataset", "replay", "setup_of"]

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


def _tick_vars(rec) -> dict:
    r = rec.rows
    state = np.stack(r["state"]) if r["state"] else np.zeros((0, rec.n, 3))
    info = np.stack(r["info"]) if r["info"] else np.zeros((0, rec.n, 4), np.int64)
    stack = {k: (np.stack(r[k]) if r[k] else np.zeros((0, rec.n))) for k in ("reading", "omega", "v_cmd")}
    for k in ("age", "latency", "status"):  # a replay has none of these
        stack[k] = np.stack(r[k]) if r[k] else np.zeros(stack["reading"].shape)
    return {"x": state[:, :, 0].copy(), "y": state[:, :, 1].copy(), "theta": state[:, :, 2].copy(),
            "s": stack["reading"], "seen": info[:, :, 0].astype(np.int32), "kind": info[:, :, 1].astype(np.int8),
            "segment": info[:, :, 2].astype(np.int32), "overlaps": info[:, :, 3].astype(np.int32),
            "omega": stack["omega"], "v_cmd": stack["v_cmd"], "status": stack["status"].astype(np.int8),
            "latency": stack["latency"], "age": stack["age"]}


def _columns(rows, names, dtypes):
    arr = list(zip(*rows)) if rows else [[] for _ in names]
    return {k: np.asarray(a, dtype=d) for k, a, d in zip(names, arr, dtypes)}


def record_dataset(setup: HybridSetup, rec, inbox, stepper: Stepper, attrs: dict | None = None) -> xr.Dataset:
    """The record of a run of :func:`wallchaos.hybrid.loop.run_loop` as a labelled Dataset."""
    sw = setup.swarm
    n_t = len(rec.rows["tick_time"])
    data = {k: (("tick", "robot"), v) for k, v in _tick_vars(rec).items()}
    data["tick_wall"] = ("tick", np.asarray(rec.rows["tick_time"], np.float64))
    data["tick_cost"] = ("tick", np.asarray(rec.rows["tick_cost"], np.float64))
    data["is_real"] = ("robot", (np.arange(sw.n) >= setup.n_virtual).astype(np.int8))
    for k, c in zip(("x_final", "y_final", "theta_final"), range(3)):
        data[k] = ("robot", stepper.X[:, c].copy())
    msgs = _columns(inbox.messages, ("msg_robot", "msg_tick", "msg_recv", "msg_stamp", "msg_x", "msg_y",
                                     "msg_theta", "msg_latency"), (np.int32, np.int64) + (np.float64,) * 6)
    data.update({k: ("message", v) for k, v in msgs.items()})
    ev = _columns(inbox.events, ("event_time", "event_tick", "event_robot", "event_kind"),
                  (np.float64, np.int64, np.int32, np.int8))
    data.update({k: ("event", v) for k, v in ev.items()})
    data["rejected"] = ("reason", np.array([inbox.rejected.get(q, 0) for q in REASONS], np.int64))
    rj = _columns(inbox.reject_log, ("rejection_time", "rejection_reason", "rejection_robot", "rejection_detail"),
                  (np.float64, np.int8, str, str))
    data.update({k: ("rejection", v) for k, v in rj.items()})
    coords = {"tick": np.arange(n_t), "t": ("tick", np.arange(n_t) * sw.dt), "robot": np.arange(sw.n),
              "robot_id": ("robot", np.array(setup.ids, dtype=str)), "reason": np.array(REASONS, dtype=str)}
    a = {"model": "wallchaos hybrid run (docs/hybrid.md)", "schema": 1, "ring_length": sw.ring_length,
         "bridge_epoch": inbox.epoch}
    a.update(setup.attrs())
    a.update(attrs or {})
    ds = xr.Dataset(data, coords=coords, attrs=a)
    for name, var in ds.variables.items():
        if name in _UNITS:
            var.attrs["units"], var.attrs["long_name"] = _UNITS[name]
    ds["status"].attrs.update(flag_values=sorted(STATUS), flag_meanings=" ".join(STATUS[k] for k in sorted(STATUS)))
    ds["event_kind"].attrs.update(flag_values=list(range(len(EVENTS))), flag_meanings=" ".join(EVENTS))
    return ds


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
    return build_hybrid(swarm_wall(ds), virtual=nv, real=real, periods=None if periods is None else int(periods),
                        mode=str(a["mode"]), steps=int(ds.sizes["tick"]), dt=float(a["dt"]), law=str(a["law"]),
                        timeout=float(a["timeout"]), lost_after=int(a["lost_after"]), run=str(a["run"]),
                        pace=bool(int(a.get("pace", 0))),
                        **kw, **start)


def replay(ds: xr.Dataset) -> xr.Dataset:
    """Re-run a record in pure simulation, the real robots following their recorded poses and status.

    Returns the :data:`SIMULATED` variables on (tick, robot), to compare with the record's.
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
        rec.add(state=res.state, reading=res.reading, info=res.info, omega=omega, v_cmd=v_cmd)
    cols = _tick_vars(rec)
    return xr.Dataset({k: (("tick", "robot"), cols[k]) for k in SIMULATED},
                      coords={"tick": np.arange(ds.sizes["tick"]), "robot": np.arange(setup.swarm.n)},
                      attrs={"replay_of": str(ds.attrs.get("run", ""))})


def differences(record: xr.Dataset, replayed: xr.Dataset) -> list[str]:
    """The SIMULATED variables where a replay differs from the record (bitwise; NaN equals NaN)."""
    bad = []
    for k in SIMULATED:
        a, b = record[k].values, replayed[k].values
        if a.shape != b.shape or not np.array_equal(a.view(np.uint8) if a.dtype == b.dtype else a,
                                                    b.view(np.uint8) if a.dtype == b.dtype else b):
            bad.append(k)
    return bad

