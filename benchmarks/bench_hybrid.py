"""Loopback latency and message rates of a hybrid run, with the broker in the same run.

    python benchmarks/bench_hybrid.py [--robots 10 100] [--rates 10 100] [--seconds S] [--repeats K]
                                      [--procs P] [--modes batch per-robot] [--json FILE]

Starts Debian's mosquitto on a free loopback port (``set_tcp_nodelay true``), then, for
each number of real robots N, tick rate f and robot protocol, runs N emulated robots
(``wallchaos emulate-robot``, zero added latency) and N virtual robots on the square wall
in lockstep paced at f ticks per second (Δt = 1/f) for ``--seconds``, ``--repeats`` times,
the configurations interleaved. Robot protocols:

- ``batch``: ``--procs`` emulator processes (default 1), each a gateway with one MQTT
  connection for its N/P robots: one ``batch/pose`` message answers each clock, the bridge
  sends one ``batch/scan`` per tick with every robot's reading and command (docs/hybrid.md);
- ``per-robot``: ``--robot-procs`` processes (default 4), one connection (and paho thread)
  per robot: a pose per robot per tick in, a scan and a command per robot per tick out.

**Round trip** (what p50/p99 are over): for every live robot-tick, the bridge's monotonic
time when the robot's pose answering tick n was received by its network thread, minus
the time just before it published tick n's clock. It includes the broker twice, the
emulator's wake-up, motion and encoding, and the bridge's paho decoding; it excludes the
step and the pacing wait.

Printed per configuration (medians over the repeats, every repeat in the JSON):

- round trip p50, p99, max;
- messages per second through the bridge (poses in; clock, scans, commands out);
- *behind*: wall time / (ticks·Δt) − 1: how far the run fell behind a pure run of the same
  swarm paced at f, which takes ticks·Δt exactly: the bridge's addition to it;
- *busy*: the tick's step, outputs and publishing (median), against the pure engine step
  of the same 2N-robot swarm with every robot virtual (median, measured here);
- bridge CPU per tick (its process, network thread included) and the emulators' CPU per tick;
- stale robot-ticks, and the load average before and after.

A floor: ``ping`` is the round trip of a ~100-byte MQTT message bridge → broker → an echo
client in another process → broker → bridge, paho on both ends (the least any protocol
over this broker can take).

Aims (issue 16): p99 < 5 ms for 100 robots at 10 Hz in lockstep; the bridge adding at most
20 % to a pure run of the same swarm at 10 Hz.
"""

from __future__ import annotations

import argparse
import getpass
import json
import os
import resource
import shutil
import socket
import statistics
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

import numpy as np

SRC = Path(__file__).resolve().parent.parent / "src"
sys.path.insert(0, str(SRC))

from wallchaos.hybrid import LocalTransport, build_hybrid, hybrid, run_hybrid  # noqa: E402
from wallchaos.hybrid.core import LIVE, STALE, Stepper  # noqa: E402


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _broker(d: Path):
    exe = shutil.which("mosquitto") or "/usr/sbin/mosquitto"
    port = _free_port()
    (d / "m.conf").write_text(f"user {getpass.getuser()}\nset_tcp_nodelay true\nmax_queued_messages 100000\n"
                              f"listener {port} 127.0.0.1\nallow_anonymous true\n")
    proc = subprocess.Popen([exe, "-c", str(d / "m.conf")], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    for _ in range(200):
        try:
            socket.create_connection(("127.0.0.1", port), timeout=0.2).close()
            return proc, port
        except OSError:
            time.sleep(0.02)
    raise RuntimeError("mosquitto did not start")


_ECHO = textwrap.dedent("""
    import sys, time
    import paho.mqtt.client as mqtt
    sys.path.insert(0, {src!r})
    from wallchaos.hybrid.mqtt import connect, parse_broker, make_client
    opts = parse_broker({broker!r})
    c = make_client(opts, "bench-echo")
    c.on_connect = lambda cl, u, f, rc, p: cl.subscribe("bench/ping", 0)
    c.on_message = lambda cl, u, m: cl.publish("bench/pong", m.payload, 0)
    connect(c, opts)
    time.sleep({seconds})
""")


def _ping(port, n=300):
    """Round trips of a 100-byte message through the broker and an echo process (s)."""
    import threading

    from wallchaos.hybrid.mqtt import connect, make_client, parse_broker

    broker = f"127.0.0.1:{port}"
    echo = subprocess.Popen([sys.executable, "-c", _ECHO.format(src=str(SRC), broker=broker, seconds=60)])
    opts = parse_broker(broker)
    c = make_client(opts, "bench-ping")
    got = threading.Event()
    c.on_connect = lambda cl, u, f, rc, p: cl.subscribe("bench/pong", 0)
    c.on_message = lambda cl, u, m: got.set()
    connect(c, opts)
    out = []
    try:
        payload = b"x" * 100
        deadline = time.monotonic() + 20
        while time.monotonic() < deadline:  # until the echo client is up
            got.clear()
            c.publish("bench/ping", payload, 0)
            if got.wait(0.2):
                break
        for _ in range(n):
            got.clear()
            t = time.monotonic()
            c.publish("bench/ping", payload, 0)
            if got.wait(1.0):
                out.append(time.monotonic() - t)
            time.sleep(0.005)
    finally:
        c.disconnect()
        c.loop_stop()
        echo.terminate()
        echo.wait(10)
    return np.array(out)


def _periods(n_real):
    return max(3, int(np.ceil(2 * n_real * 2.5 / 10.0)))


def _pure_step(n_real, dt, repeats=200):
    """Median seconds of one engine step of the same swarm, all 2N robots virtual."""
    setup = build_hybrid("square", phi="0.75pi", virtual=2 * n_real, periods=_periods(n_real), steps=10, dt=dt)
    st = Stepper(setup)
    none = np.zeros((0, 3))
    moving = np.zeros(0, bool)
    st.tick(none, moving)  # compile
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        st.tick(none, moving)
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def _cpu(a, b):
    return (b.ru_utime + b.ru_stime) - (a.ru_utime + a.ru_stime)


def bench(port, n_real, rate, seconds, procs, mode, tag):
    dt = 1.0 / rate
    steps = int(round(seconds * rate))
    ids = [f"r{i}" for i in range(n_real)]
    periods = _periods(n_real)
    L = periods * 10.0
    run = f"bench{n_real}x{rate}{mode[0]}{tag}"
    env = {**os.environ, "PYTHONPATH": str(SRC)}
    emus = []
    for part in np.array_split(np.arange(n_real), min(procs, n_real)):
        xs = ",".join(f"{(2 * i + 1) * L / (2 * n_real):.6f}" for i in part)
        emus.append(subprocess.Popen(
            [sys.executable, "-m", "wallchaos", "emulate-robot", "--broker", f"127.0.0.1:{port}", "--run", run,
             "--id", ",".join(ids[i] for i in part), "--x0", xs, "--y0=-2.5"] + (["--batch"] if mode == "batch"
                                                                                 else []),
            env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
    load0 = os.getloadavg()[0]
    try:
        t0 = time.perf_counter()
        cpu0 = resource.getrusage(resource.RUSAGE_SELF)
        ds = hybrid(f"127.0.0.1:{port}", "square", phi="0.75pi", virtual=n_real, real=ids, periods=periods,
                    steps=steps, dt=dt, mode="lockstep", pace=True, timeout=0.5, lost_after=1000, run=run,
                    register_timeout=60)
        wall_total = time.perf_counter() - t0
        cpu1 = resource.getrusage(resource.RUSAGE_SELF)
        kids0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    finally:
        for p in emus:
            p.wait(30)
    kids1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    st = ds["status"].values[:, n_real:]
    lat = ds["latency"].values[:, n_real:][st == LIVE]
    tick_wall = ds["tick_wall"].values
    wall = tick_wall[-1] - tick_wall[0] + dt  # from tick 0's clock to the end of the last tick's period
    span = float(tick_wall[-1] - tick_wall[0] + ds["tick_cost"].values[-1])
    n_in = ds.sizes["message"] if mode == "per-robot" else steps * min(procs, n_real)
    n_out = steps * (1 + (2 * n_real if mode == "per-robot" else 1))
    return {"mode": mode, "real": n_real, "virtual": n_real, "rate_hz": rate, "ticks": steps,
            "p50_ms": float(np.percentile(lat, 50) * 1e3), "p99_ms": float(np.percentile(lat, 99) * 1e3),
            "max_ms": float(lat.max() * 1e3), "msgs_per_s": (n_in + n_out) / span,
            "behind": wall / (steps * dt) - 1.0, "busy_ms": float(np.median(ds["tick_cost"].values) * 1e3),
            "bridge_cpu_ms": _cpu(cpu0, cpu1) / steps * 1e3, "emulator_cpu_ms": _cpu(kids0, kids1) / steps * 1e3,
            "stale": int((st == STALE).sum()), "load": (load0, os.getloadavg()[0]),
            "wall_s_with_registration": wall_total}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--robots", type=int, nargs="+", default=[10, 100])
    ap.add_argument("--rates", type=int, nargs="+", default=[10, 100])
    ap.add_argument("--seconds", type=float, default=10.0)
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--procs", type=int, default=1, help="emulator processes of the batch mode (gateways)")
    ap.add_argument("--robot-procs", type=int, default=4,
                    help="emulator processes of the per-robot mode (its one connection and thread per robot)")
    ap.add_argument("--modes", nargs="+", default=["batch", "per-robot"], choices=["batch", "per-robot"])
    ap.add_argument("--json", default=None)
    a = ap.parse_args(argv)
    run_hybrid(build_hybrid("square", phi="0.75pi", virtual=2, steps=2), LocalTransport({}))  # compile
    d = Path(tempfile.mkdtemp())
    proc, port = _broker(d)
    rows = []
    try:
        ping = _ping(port)
        print(f"ping (paho -> broker -> echo process -> broker -> paho, 100 B): p50 {np.median(ping) * 1e3:.2f} ms, "
              f"p99 {np.percentile(ping, 99) * 1e3:.2f} ms over {ping.size}; load {os.getloadavg()[0]:.1f}",
              flush=True)
        pure = {(n, rate): _pure_step(n, 1.0 / rate) for n in a.robots for rate in a.rates}
        configs = [(m, n, rate) for n in a.robots for rate in a.rates for m in a.modes]
        for rep in range(a.repeats):  # interleaved: every configuration once per round
            for m, n, rate in configs:
                r = bench(port, n, rate, a.seconds, a.procs if m == "batch" else a.robot_procs, m, rep)
                r["pure_step_ms"] = pure[(n, rate)] * 1e3
                r["repeat"] = rep
                rows.append(r)
                print(f"  [{rep}] {m:>9} {n:>4} robots {rate:>3} Hz: p50 {r['p50_ms']:.2f} p99 {r['p99_ms']:.2f} "
                      f"max {r['max_ms']:.1f} ms, behind {r['behind'] * 100:.1f}%, busy {r['busy_ms']:.2f} ms, "
                      f"cpu {r['bridge_cpu_ms']:.2f} ms/tick, load {r['load'][0]:.1f}-{r['load'][1]:.1f}",
                      flush=True)
    finally:
        proc.terminate()
        proc.wait(10)
    print(f"\nmedians over {a.repeats} repeat(s), {os.cpu_count()} cores, load average now {os.getloadavg()}")
    print(f"{'mode':>9} {'real':>5} {'Hz':>4} {'ticks':>5} {'p50 ms':>7} {'p99 ms':>7} {'max ms':>7} {'msg/s':>7} "
          f"{'behind':>7} {'busy ms':>8} {'pure ms':>8} {'cpu br':>7} {'cpu emu':>7} {'stale':>5} {'load':>9}")
    for m, n, rate in configs:
        rs = [r for r in rows if (r["mode"], r["real"], r["rate_hz"]) == (m, n, rate)]

        def med(k, rs=rs):
            return statistics.median(r[k] for r in rs)

        loads = [x for r in rs for x in r["load"]]
        print(f"{m:>9} {n:>5} {rate:>4} {rs[0]['ticks']:>5} {med('p50_ms'):>7.2f} {med('p99_ms'):>7.2f} "
              f"{med('max_ms'):>7.1f} {med('msgs_per_s'):>7.0f} {med('behind') * 100:>6.1f}% {med('busy_ms'):>8.2f} "
              f"{med('pure_step_ms'):>8.3f} {med('bridge_cpu_ms'):>7.2f} {med('emulator_cpu_ms'):>7.2f} "
              f"{sum(r['stale'] for r in rs):>5} {min(loads):>4.1f}-{max(loads):<4.1f}")
    if a.json:
        Path(a.json).write_text(json.dumps({"ping_ms": (ping * 1e3).tolist(), "rows": rows}, indent=1))


if __name__ == "__main__":
    main()
