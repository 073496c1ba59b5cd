"""Loopback latency and message rates of a hybrid run, with the broker in the same run.

    python benchmarks/bench_hybrid.py [--robots 10 100] [--rates 10 100] [--seconds S] [--procs P] [--json FILE]

Starts Debian's mosquitto on a free loopback port (``set_tcp_nodelay true``), then for
each number of real robots N and tick rate f: N emulated robots (``wallchaos
emulate-robot``, spread over ``--procs`` processes, one MQTT connection per robot, zero
added latency) and N virtual robots on the square wall, run in lockstep paced at f ticks
per second (Δt = 1/f) for ``--seconds``. It prints, over every live robot-tick:

- the round trip p50 and p99 (clock published → pose received, on the bridge's clock);
- messages per second through the bridge (poses in; clock, scan and cmd out);
- how far the run fell behind the wall clock: wall time / (ticks·Δt) − 1 (the bridge's
  addition to a pure run of the same swarm paced at f, which takes ticks·Δt exactly);
- the bridge's busy time per tick (step + publishing) against the pure engine's step of
  the same 2N-robot swarm (measured in the same run, median of repeats);
- CPU time per tick of the bridge's process (its network thread included) and of the
  emulator processes together (the machine may be shared: CPU time says what idle cores
  would need, wall-clock latency what this machine gave);
- stale robot-ticks (a pose later than the timeout) and the load average.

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
import time
from pathlib import Path

import numpy as np

SRC = Path(__file__).resolve().parent.parent / "src"
sys.path.insert(0, str(SRC))

from wallchaos.hybrid import LocalTransport, build_hybrid, hybrid
from wallchaos.hybrid.core import LIVE, STALE, Stepper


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


def _periods(n_real):
    return max(3, int(np.ceil(2 * n_real * 2.5 / 10.0)))


def bench(port, n_real, rate, seconds, procs):
    dt = 1.0 / rate
    steps = int(round(seconds * rate))
    ids = [f"r{i}" for i in range(n_real)]
    periods = _periods(n_real)
    L = periods * 10.0
    run = f"bench{n_real}x{rate}"
    env = {**os.environ, "PYTHONPATH": str(SRC)}
    emus = []
    for part in np.array_split(np.arange(n_real), min(procs, n_real)):
        xs = ",".join(f"{(2 * i + 1) * L / (2 * n_real):.6f}" for i in part)
        emus.append(subprocess.Popen(
            [sys.executable, "-m", "wallchaos", "emulate-robot", "--broker", f"127.0.0.1:{port}", "--run", run,
             "--id", ",".join(ids[i] for i in part), "--x0", xs, "--y0=-2.5"], env=env,
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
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
    n_in = ds.sizes["message"]
    n_out = steps * (1 + 2 * n_real)  # clock, and scan + cmd per live robot (upper bound: every robot live)
    return {"real": n_real, "virtual": n_real, "rate_hz": rate, "ticks": steps,
            "p50_ms": float(np.percentile(lat, 50) * 1e3), "p99_ms": float(np.percentile(lat, 99) * 1e3),
            "max_ms": float(lat.max() * 1e3), "msgs_per_s": (n_in + n_out) / span,
            "behind": wall / (steps * dt) - 1.0, "busy_ms": float(np.median(ds["tick_cost"].values) * 1e3),
            "bridge_cpu_ms": _cpu(cpu0, cpu1) / steps * 1e3, "emulator_cpu_ms": _cpu(kids0, kids1) / steps * 1e3,
            "pure_step_ms": _pure_step(n_real, dt) * 1e3, "stale": int((st == STALE).sum()),
            "wall_s_with_registration": wall_total}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--robots", type=int, nargs="+", default=[10, 100])
    ap.add_argument("--rates", type=int, nargs="+", default=[10, 100])
    ap.add_argument("--seconds", type=float, default=5.0)
    ap.add_argument("--procs", type=int, default=4, help="emulator processes")
    ap.add_argument("--json", default=None)
    a = ap.parse_args(argv)
    # compile the kernels once, outside the timings
    run_local = build_hybrid("square", phi="0.75pi", virtual=2, steps=2)
    from wallchaos.hybrid import run_hybrid

    run_hybrid(run_local, LocalTransport({}))
    d = Path(tempfile.mkdtemp())
    proc, port = _broker(d)
    rows = []
    try:
        print(f"{'real':>5} {'Hz':>4} {'ticks':>5} {'p50 ms':>7} {'p99 ms':>7} {'max ms':>7} {'msg/s':>8} "
              f"{'behind':>7} {'busy ms':>8} {'pure ms':>8} {'cpu br':>7} {'cpu emu':>7} {'stale':>5}")
        for n in a.robots:
            for rate in a.rates:
                r = bench(port, n, rate, a.seconds, a.procs)
                rows.append(r)
                print(f"{n:>5} {rate:>4} {r['ticks']:>5} {r['p50_ms']:>7.2f} {r['p99_ms']:>7.2f} {r['max_ms']:>7.1f} "
                      f"{r['msgs_per_s']:>8.0f} {r['behind'] * 100:>6.1f}% {r['busy_ms']:>8.2f} "
                      f"{r['pure_step_ms']:>8.3f} {r['bridge_cpu_ms']:>7.2f} {r['emulator_cpu_ms']:>7.2f} {r['stale']:>5}",
                      flush=True)
    finally:
        proc.terminate()
        proc.wait(10)
    print(f"load average {os.getloadavg()}, {os.cpu_count()} cores")
    if a.json:
        Path(a.json).write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
