"""``wallchaos hybrid``, ``wallchaos emulate-robot`` and ``wallchaos replay``: real and virtual robots over MQTT."""

from __future__ import annotations

import sys

from wallchaos import config
from wallchaos.cli._common import (
    add_command,
    add_robot_options,
    add_time_options,
    add_wall_options,
    per_robot_law_from_args,
    time_kwargs,
    wall_from_args,
)
from wallchaos.model.params import ParameterError


def _broker_options(p) -> None:
    g = p.add_argument_group("broker")
    g.add_argument("--broker", required=True, help="the MQTT broker, HOST:PORT (e.g. 127.0.0.1:1883)")
    g.add_argument("--run", default="run", help="run name: topics are wallchaos/<run>/...")
    g.add_argument("--username", default=None, help="broker user name")
    g.add_argument("--password-env", default=None,
                   help="name of an environment variable holding the broker password (never on the command line)")
    g.add_argument("--tls-ca", default=None, help="CA certificate file: connect with TLS")
    g.add_argument("--tls-cert", default=None, help="client certificate file (mutual TLS, with --tls-key)")
    g.add_argument("--tls-key", default=None, help="client key file")
    g.add_argument("--tls-insecure", action="store_true", help="skip the certificate's host-name check")


def _broker(a):
    import os

    from wallchaos.hybrid.mqtt import parse_broker

    password = None
    if a.password_env is not None:
        if a.password_env not in os.environ:
            raise ParameterError(f"--password-env: the environment variable {a.password_env!r} is not set")
        password = os.environ[a.password_env]
    return parse_broker(a.broker, username=a.username, password=password, tls_ca=a.tls_ca, tls_cert=a.tls_cert,
                        tls_key=a.tls_key, tls_insecure=a.tls_insecure)


def _floats(name, text):
    try:
        vals = [float(q) for q in str(text).split(",")]
    except ValueError:
        raise ParameterError(f"--{name} must be a number or a comma-separated list, got {text!r}") from None
    return vals[0] if len(vals) == 1 else vals


def register(sub) -> None:
    p = add_command(sub, "hybrid", "run real robots (over MQTT) and virtual ones in one swarm",
                    "Virtual robots are integrated by the swarm engine; real robots (or 'wallchaos emulate-robot') "
                    "register on the broker and send their poses; every robot reads the wall and every other disc, "
                    "and each real robot is sent its reading (scan) and command (cmd). Writes the run's record "
                    "(every pose, reading, command, latency, stale/lost event, rejection) to a netCDF file. "
                    "See docs/hybrid.md.")
    _broker_options(p)
    add_wall_options(p)
    g = p.add_argument_group("swarm")
    g.add_argument("--virtual", type=int, default=0, help="number of virtual robots")
    g.add_argument("--real", default="", help="the real robots' ids, comma-separated (ID,ID,...)")
    g.add_argument("--periods", type=int, default=None, help="ring length in wall periods")
    g.add_argument("--radius", type=float, default=None, help="body radius ρ >= 0 of every robot (default 0.25)")
    g.add_argument("--placement", default=None, help="virtual robots' placement: even, random or explicit")
    g.add_argument("--seed", type=int, default=None, help="seed for random placement")
    add_robot_options(p, method=False, controller=False)  # the swarm engine: fixed-step RK4, one law
    g.add_argument("--controller", default=None, metavar="FILE.py:NAME",
                   help="one controller for every robot, virtual and real, 'path/to/file.py:name' or "
                        "'package.module:name' (instead of --law; docs/controllers.md)")
    g.add_argument("--law-param", action="append", default=[], metavar="NAME=VALUE",
                   help="a parameter of the controller: one value, or a comma-separated list of one per robot "
                        "(virtual robots first, then the real ones in --real's order); repeat for several")
    g.add_argument("--x0", default=None, help="virtual robots' starting x (one value or a list)")
    g.add_argument("--y0", default=None, help="virtual robots' starting y")
    g.add_argument("--theta0", default=None, help="virtual robots' starting θ")
    t = p.add_argument_group("timing")
    t.add_argument("--mode", choices=("lockstep", "realtime"), default="lockstep",
                   help="lockstep: each tick waits for every live real robot; realtime: a tick every Δt seconds")
    t.add_argument("--pace", action="store_true",
                   help="lockstep: no faster than one tick per Δt of wall-clock time (realtime always is)")
    t.add_argument("--timeout", type=float, default=config.HYBRID_TIMEOUT,
                   help="s: lockstep wait per tick / real-time age beyond which a pose is stale")
    t.add_argument("--lost-after", type=int, default=config.HYBRID_LOST_AFTER,
                   help="consecutive stale ticks after which a real robot is lost")
    t.add_argument("--register-timeout", type=float, default=config.HYBRID_REGISTER_TIMEOUT,
                   help="s to wait for every real robot to register before tick 0")
    add_time_options(p)
    p.add_argument("--out", required=True, help="the record, a .nc file")
    p.add_argument("--progress", action="store_true", help="show a progress bar")
    p.set_defaults(func=_hybrid)

    e = add_command(sub, "emulate-robot", "behave as a real robot on a hybrid run's topics (no hardware)",
                    "Registers, answers every clock tick with its pose, drives the commanded (ω, v) along exact arcs; "
                    "optional latency, jitter, dropped poses, pose noise and clock skew. Exits when the bridge "
                    "finishes. Several --id values run several robots, one connection each.")
    _broker_options(e)
    e.add_argument("--id", required=True, help="robot id(s), comma-separated")
    e.add_argument("--x0", default="0", help="starting x (one value or one per id)")
    e.add_argument("--y0", default="-2", help="starting y (one value or one per id)")
    e.add_argument("--theta0", default="0", help="starting θ")
    e.add_argument("--latency", type=float, default=0.0, help="s added before each pose is sent")
    e.add_argument("--jitter", type=float, default=0.0, help="s: a uniform extra delay in [0, jitter)")
    e.add_argument("--drop", type=float, default=0.0, help="probability a pose is not sent")
    e.add_argument("--pose-noise", type=float, default=0.0, help="standard deviation of the reported pose's noise")
    e.add_argument("--clock-skew", type=float, default=0.0, help="s added to the robot's stamps")
    e.add_argument("--seed", type=int, default=None, help="seed of the drops, jitter and noise")
    e.add_argument("--max-time", type=float, default=None, help="exit after this many seconds")
    e.add_argument("--batch", action="store_true",
                   help="one connection for all ids (a gateway): batched poses, scans and commands (batch/* topics)")
    e.set_defaults(func=_emulate)

    r = add_command(sub, "replay", "re-run a hybrid record in pure simulation and compare it bit for bit",
                    "The real robots follow their recorded poses; exits 0 when every simulated variable equals the "
                    "record bit for bit, 1 otherwise.")
    r.add_argument("record", help="a .nc record written by 'wallchaos hybrid'")
    r.add_argument("--out", default=None, help="write the replay to this .nc file")
    r.set_defaults(func=_replay)


def _hybrid(a) -> int:
    import numpy as np

    from wallchaos.hybrid import hybrid

    kw = {k: (None if getattr(a, k) is None else _floats(k, getattr(a, k))) for k in ("x0", "y0", "theta0")}
    law, law_params = per_robot_law_from_args(a, _floats)
    ds = hybrid(_broker(a), wall_from_args(a), phi=a.phi, virtual=a.virtual, real=a.real, periods=a.periods,
                mode=a.mode, v=a.v, alpha=a.alpha, R=a.R, r=a.r, dt=a.dt, law=law,
                law_params=law_params, radius=a.radius,
                placement=a.placement, seed=a.seed, pace=a.pace, timeout=a.timeout, lost_after=a.lost_after, run=a.run,
                register_timeout=a.register_timeout, out=a.out, progress=a.progress, **kw, **time_kwargs(a))
    lat = ds["latency"].values
    print(f"hybrid: {ds.sizes['tick']} ticks, {ds.sizes['robot']} robots ({a.virtual} virtual), "
          f"{ds.sizes['message']} poses, {int(ds['rejected'].sum())} rejected -> {a.out}")
    if np.isfinite(lat).any():
        print(f"hybrid: pose round trip p50 {np.nanpercentile(lat, 50) * 1e3:.2f} ms, "
              f"p99 {np.nanpercentile(lat, 99) * 1e3:.2f} ms")
    return 0


def _emulate(a) -> int:
    from wallchaos.hybrid import emulate

    ids = [q.strip() for q in a.id.split(",") if q.strip()]
    counts = emulate(_broker(a), ids, run=a.run, x0=_floats("x0", a.x0), y0=_floats("y0", a.y0),
                     theta0=_floats("theta0", a.theta0), latency=a.latency, jitter=a.jitter, drop=a.drop,
                     pose_noise=a.pose_noise, clock_skew=a.clock_skew, seed=a.seed, max_time=a.max_time,
                     batch=a.batch)
    for rid, c in counts.items():
        print(f"emulate-robot {rid}: {c['clocks']} clocks, {c['poses']} poses, {c['cmds']} commands")
    return 0


def _replay(a) -> int:
    from wallchaos.hybrid import replay_file

    again, bad = replay_file(a.record, out=a.out)
    if bad:
        print(f"replay: differs from the record in {', '.join(bad)}", file=sys.stderr)
        return 1
    print(f"replay: {again.sizes['tick']} ticks x {again.sizes['robot']} robots identical to the record, bit for bit")
    return 0
