"""The public hybrid API: :func:`hybrid` (a run over an MQTT broker) and :func:`replay_file`."""

from __future__ import annotations

import time
from pathlib import Path

import xarray as xr

from wallchaos.hybrid.core import build_hybrid
from wallchaos.hybrid.loop import run_loop
from wallchaos.hybrid.mqtt import BrokerOptions, MqttTransport, parse_broker
from wallchaos.hybrid.record import RecordFile, differences, record_dataset, replay
from wallchaos.io import atomic_path, check_output, write_dataset
from wallchaos.model.params import ParameterError

__all__ = ["hybrid", "replay_file", "run_hybrid"]


def run_hybrid(setup, transport, *, out=None, register_timeout=None, on_tick=None, progress: bool = False,
               attrs: dict | None = None, chunk_values: int | None = None, now=time.monotonic) -> xr.Dataset:
    """Run a validated set-up over any transport; the record (in memory, or streamed to ``out``).

    With ``out`` (.nc) the record is streamed to a temporary file beside it, a chunk of
    ``chunk_values`` (tick, robot) values at a time (default ``config.HYBRID_RECORD_CHUNK``),
    renamed onto ``out`` when the run has finished, and returned opened lazily from it.
    ``now``: the bridge's clock (tests give a fake one to make two runs' times equal).
    """
    path = None if out is None else check_output(out, (".nc",))
    kw = dict(register_timeout=register_timeout, on_tick=on_tick, progress=progress, now=now)
    if path is None:
        rec, inbox, st = run_loop(setup, transport, **kw)
        return record_dataset(setup, rec, inbox, st, attrs)
    with atomic_path(path) as tmp:
        sink = RecordFile(setup, tmp, chunk_values)
        try:
            rec, _, st = run_loop(setup, transport, sink=sink, **kw)
            sink.finish(rec, st, attrs)
        except BaseException:
            sink.abort()
            raise
    return xr.open_dataset(path, engine="h5netcdf")


def hybrid(broker, wall="square", *, phi, virtual: int = 0, real=None, periods=None, mode: str = "lockstep",
           steps=None, t_max=None, dt=None, v=None, alpha=None, R=None, r=None, radius=None, placement=None,
           x0=None, y0=None, theta0=None, seed=None, law="linear", law_params=None, timeout=None, lost_after=None,
           run: str = "run", pace: bool = False, username=None, password=None, tls_ca=None, tls_cert=None, tls_key=None,
           tls_insecure: bool = False, register_timeout=None, on_tick=None, out=None,
           progress: bool = False) -> xr.Dataset:
    """A swarm of ``virtual`` simulated robots and the real robots ``real`` over the MQTT broker ``broker``.

    Parameters
    ----------
    broker : str or BrokerOptions
        ``HOST:PORT`` of the broker (with ``username``/``password`` and ``tls_*`` for
        anything beyond loopback).
    wall, phi, periods, v, alpha, R, r, radius, dt :
        As in :func:`wallchaos.swarm.swarm` (one value for every robot).
    law, law_params :
        One law or controller for every robot, virtual and real, as in
        :func:`wallchaos.swarm.swarm` (a built-in law, a library behaviour, a
        :class:`~wallchaos.model.controllers.Controller`, ``"path/to/file.py:name"``);
        each parameter one value or a list of one per robot, virtual robots first, then the
        real ones in the order of ``real``. A real robot's command is that law at its exact
        reading, with its memory kept by the bridge.
    virtual : int
        Number of virtual robots, placed as :func:`wallchaos.swarm.swarm` places them
        (``placement``, ``x0``, ``y0``, ``theta0``, ``seed``).
    real : list of str or "ID,ID,..."
        The real robots' ids; they must register before their poses count.
    mode : {"lockstep", "realtime"}
        Lockstep waits each tick for every live real robot's pose (at most ``timeout`` s);
        real time ticks every Δt seconds of wall-clock time with the latest poses.
    pace : bool
        Lockstep only: also wait for the wall clock (tick n no earlier than nΔt s after
        tick 0), i.e. lockstep at 1/Δt ticks per second at most.
    timeout, lost_after :
        The stale/lost policy (docs/hybrid.md); defaults ``config.HYBRID_TIMEOUT`` and
        ``config.HYBRID_LOST_AFTER``.
    steps, t_max : run length (one of them).
    run : str
        The run's name, the topic level ``wallchaos/<run>/...``.
    out : path, optional
        Stream the record to this ``.nc`` file (a temporary file renamed when the run ends;
        memory bounded by one chunk); the Dataset returned is then opened from it.

    Returns
    -------
    xarray.Dataset
        The record: every pose, reading, command, latency, stale/lost event and rejection.
    """
    opts = broker if isinstance(broker, BrokerOptions) else parse_broker(
        broker, username=username, password=password, tls_ca=tls_ca, tls_cert=tls_cert, tls_key=tls_key,
        tls_insecure=tls_insecure)
    if out is not None:
        check_output(out, (".nc",))
    setup = build_hybrid(wall, phi=phi, virtual=virtual, real=real, periods=periods, mode=mode, steps=steps,
                         t_max=t_max, dt=dt, v=v, alpha=alpha, R=R, r=r, radius=radius, placement=placement,
                         x0=x0, y0=y0, theta0=theta0, seed=seed, law=law, law_params=law_params, timeout=timeout,
                         lost_after=lost_after,
                         run=run, pace=pace)
    return run_hybrid(setup, MqttTransport(opts, setup), out=out, register_timeout=register_timeout,
                      on_tick=on_tick, progress=progress, attrs={"broker": f"{opts.host}:{opts.port}"})


def replay_file(path, out=None) -> tuple[xr.Dataset, list[str]]:
    """Replay the record at ``path``; returns (the replay, the variables that differ from the record)."""
    p = Path(path)
    if not p.is_file() or p.suffix.lower() != ".nc":
        raise ParameterError(f"replay needs an existing .nc record written by 'wallchaos hybrid', got {str(path)!r}")
    if out is not None:
        check_output(out, (".nc",))
    with xr.open_dataset(p, engine="h5netcdf") as ds:
        ds = ds.load()
    again = replay(ds)
    if out is not None:
        write_dataset(again, out)
    return again, differences(ds, again)
