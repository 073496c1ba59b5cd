"""Cost and accuracy of the event-located method against the fixed step, in one run.

    python benchmarks/bench_events.py [--t-max T] [--repeats K] [--baseline SRC_DIR] [--no-accuracy]

1. Cost per unit of simulated time: the same runs (Φ = π/8 ... π on the square, triangle
   and sawtooth walls, y0 = −2) through ``batch_section`` on one core, with
   ``method="rk4"`` (the baseline) and ``method="events"``, at Δt = 0.1 and 0.025, the two
   methods' repeats interleaved; the ratio events/rk4 is printed per wall (aim: at most 3).
   With ``--baseline SRC_DIR`` (a ``src`` folder of another checkout) the events runs of
   that build are timed too, in a subprocess between this build's repeats, and the ratio
   of the two builds' events times is printed. The load average is printed before and after.
2. The step each method needs for a section error of 1e-8: the first forward crossings
   (y) of periodic runs against the event-located run at Δt = 0.1/512, for Δt = 0.1/2^k;
   the largest Δt whose error is at most 1e-8 is printed (none when no tried Δt reaches it).

Compilation is done on a first tiny call; every timed figure is the median of repeats.
``--cpu-time`` times each run by the process's CPU time instead of the wall clock, so
that on a loaded machine the waits for a core move the figures less (both builds alike).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

import wallchaos as wc

PHIS = math.pi * np.arange(1, 9) / 8
WALLS = ("square", "triangle", "sawtooth")
#: Runs whose flow orbit is periodic (docs/flow.md), for the section error.
ACCURACY_CASES = (("sawtooth", "19/64pi"), ("square", "1/4pi"), ("triangle", "0.3pi"))


DTS = (0.1, 0.025)

#: The clock (``--cpu-time``: the process's CPU time; the wall clock otherwise).
_CLOCK = time.perf_counter


def _load() -> str:
    return " ".join(Path("/proc/loadavg").read_text().split()[:3])


def _time_one(wall, dt, t_max, method) -> float:
    """Seconds per 1000 time units of one run, for one batch of PHIS (compiled beforehand)."""
    t0 = _CLOCK()
    wc.batch_section(wall, phi=PHIS, dt=dt, t_max=t_max, method=method, parallel=False)
    return (_CLOCK() - t0) / (PHIS.size * t_max) * 1000


def _warm(methods=("rk4", "events")) -> None:
    for wall in WALLS:
        for dt in DTS:
            for method in methods:
                wc.batch_section(wall, phi=PHIS[:1], dt=dt, steps=10, method=method, parallel=False)


def _serve(t_max: float) -> None:
    """One round of events timings (every wall and Δt), as JSON on stdout: the baseline's worker."""
    _warm(("events",))
    print(json.dumps({f"{w} {dt}": _time_one(w, dt, t_max, "events") for w in WALLS for dt in DTS}))


def _baseline_round(src: str, t_max: float) -> dict:
    env = dict(os.environ, PYTHONPATH=str(Path(src).resolve()))
    clock = ["--cpu-time"] if _CLOCK is time.process_time else []
    out = subprocess.run([sys.executable, str(Path(__file__).resolve()), "--serve", "--t-max", str(t_max)] + clock,
                         env=env, cwd="/", check=True, capture_output=True, text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def cost(t_max: float, repeats: int, baseline: str | None = None) -> None:
    clock = "CPU time" if _CLOCK is time.process_time else "wall clock"
    print(f"1. seconds per 1000 time units of one run (one core, {PHIS.size} runs per wall, T = {t_max:g}, "
          f"median of {repeats}, rk4 and events interleaved, {clock})")
    print(f"   load average before: {_load()}")
    _warm()
    times = {(w, dt, m): [] for w in WALLS for dt in DTS for m in ("rk4", "events", "baseline")}
    for rep in range(repeats):
        for wall in WALLS:
            for dt in DTS:
                order = ("rk4", "events") if rep % 2 == 0 else ("events", "rk4")
                for method in order:
                    times[wall, dt, method].append(_time_one(wall, dt, t_max, method))
        if baseline:
            for key, v in _baseline_round(baseline, t_max).items():
                w, d = key.split()
                times[w, float(d), "baseline"].append(v)
    head = f"{'wall':>9} {'dt':>6} {'rk4':>8} {'events':>8} {'ratio':>6}"
    if baseline:
        head += f" {'baseline events':>16} {'its ratio':>9} {'new/base':>8}"
    print(head)
    for wall in WALLS:
        for dt in DTS:
            rk = statistics.median(times[wall, dt, "rk4"])
            ev = statistics.median(times[wall, dt, "events"])
            line = f"{wall:>9} {dt:>6g} {rk:>8.4f} {ev:>8.4f} {ev / rk:>6.2f}"
            if baseline:
                b = statistics.median(times[wall, dt, "baseline"])
                line += f" {b:>16.4f} {b / rk:>9.2f} {ev / b:>8.2f}"
            print(line)
    print(f"   load average after: {_load()}")


def _section_y(wall, phi, dt, method, n):
    sec = wc.section(wall, phi=phi, dt=dt, t_max=12.0 * n, method=method)
    y = sec["y"].values[sec["direction"].values == 1]
    return y[:n]


def accuracy(n: int = 20) -> None:
    print(f"\n2. error of the first {n} forward section values y against events at dt = 0.1/512")
    dts = [0.1 / 2 ** k for k in range(8)]
    print(f"{'case':>17} {'method':>7} " + " ".join(f"{d:>9.2e}" for d in dts) + "   dt for 1e-8")
    for wall, phi in ACCURACY_CASES:
        ref = _section_y(wall, phi, 0.1 / 512, "events", n)
        for method in ("rk4", "events"):
            errs = []
            for dt in dts:
                y = _section_y(wall, phi, dt, method, n)
                errs.append(float(np.abs(y - ref).max()) if y.size == ref.size else math.inf)
            ok = [d for d, e in zip(dts, errs) if e <= 1e-8]
            need = f"{max(ok):.2e}" if ok else f"< {dts[-1]:.1e}"
            print(f"{wall + ' ' + phi:>17} {method:>7} " + " ".join(f"{e:>9.1e}" for e in errs) + f"   {need}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--t-max", type=float, default=300.0, help="simulated time per run for the cost")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--baseline", metavar="SRC_DIR", help="also time the events method of the build in SRC_DIR")
    ap.add_argument("--no-accuracy", action="store_true", help="only the cost")
    ap.add_argument("--cpu-time", action="store_true", help="time by the process's CPU time, not the wall clock")
    ap.add_argument("--serve", action="store_true", help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.cpu_time:
        global _CLOCK
        _CLOCK = time.process_time
    if a.serve:
        _serve(a.t_max)
        return
    cost(a.t_max, a.repeats, a.baseline)
    if not a.no_accuracy:
        accuracy()


if __name__ == "__main__":
    main()
