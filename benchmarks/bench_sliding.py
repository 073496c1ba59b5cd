"""The bang-bang law with Filippov sliding against the fixed step, in one run.

    python benchmarks/bench_sliding.py [--t-max T] [--repeats K] [--baseline SRC_DIR] [--cost-only]

1. Sliding: per wall and Φ, the event-located run's sliding fraction (sliding time / T),
   its slide entries and located switches; and the chattering of the fixed step over the
   same run: how often sign(s − r), hence ω, flips per unit time, against the events run.
2. Cost per unit of simulated time: the same runs through ``batch_section`` on one core,
   ``method="rk4"`` (the baseline) and ``method="events"``, both with ``law="bang_bang"``,
   interleaved repeats, medians, the ratio printed; with the load average. With
   ``--baseline SRC_DIR`` (the ``src`` of another checkout) that build's events runs are
   timed too, in a subprocess between this build's repeats, and the ratio of the two
   builds' events times is printed (the piece record added to ``bang_step`` should cost
   nothing where no rows are kept).

Compilation is done on a first tiny call.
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

CASES = (("square", 0.2), ("square", 0.25), ("square", 0.5), ("triangle", 0.22), ("sawtooth", 0.3), ("flat", 0.25))


def _flips_per_time(ds, r=3.0):
    e = np.sign(ds["s"].values - r)
    return float(np.sum(np.diff(e) != 0)) / float(ds["t"].values[-1])


def sliding(t_max: float) -> None:
    print(f"1. bang_bang, y0 = -2, T = {t_max:g}, dt = 0.1")
    print(f"{'wall':>9} {'phi/pi':>6} {'slide %':>8} {'entries':>7} {'switches':>8} {'unloc':>5} "
          f"{'flips/t rk4':>11} {'flips/t ev':>10}")
    for wall, f in CASES:
        kw = dict(phi=f * math.pi, t_max=t_max, law="bang_bang")
        ev = wc.simulate(wall, method="events", **kw)
        fx = wc.simulate(wall, **kw)
        a = ev.attrs
        print(f"{wall:>9} {f:>6.3f} {100 * a['sliding_time'] / t_max:>8.2f} {a['sliding_segments']:>7d} "
              f"{a['switches']:>8d} {a['unlocated_switches']:>5d} {_flips_per_time(fx):>11.2f} "
              f"{_flips_per_time(ev):>10.2f}")


PHIS = math.pi * np.arange(1, 9) / 8
WALLS = ("square", "triangle", "sawtooth")
DTS = (0.1, 0.025)


def _time_one(wall, dt, t_max, method):
    t0 = time.perf_counter()
    wc.batch_section(wall, phi=PHIS, dt=dt, t_max=t_max, method=method, law="bang_bang", parallel=False)
    return time.perf_counter() - t0


def _warm():
    for wall in WALLS:
        for method in ("rk4", "events"):
            wc.batch_section(wall, phi=PHIS[:1], dt=0.1, steps=10, method=method, law="bang_bang", parallel=False)


def serve(t_max: float) -> None:
    """One round of events timings (every wall and Δt), as JSON on stdout: the baseline's worker."""
    _warm()
    print(json.dumps({f"{w} {dt}": _time_one(w, dt, t_max, "events") for w in WALLS for dt in DTS}))


def _baseline_round(src: str, t_max: float) -> dict:
    env = dict(os.environ, PYTHONPATH=str(Path(src).resolve()))
    out = subprocess.run([sys.executable, str(Path(__file__).resolve()), "--serve", "--t-max", str(t_max)],
                         env=env, cwd="/", check=True, capture_output=True, text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def cost(t_max: float, repeats: int, baseline: str | None = None) -> None:
    print(f"\n2. seconds per 1000 time units of one run (one core, {PHIS.size} runs per wall, T = {t_max:g}, "
          f"bang_bang; load average {os.getloadavg()[0]:.2f} at the start)")
    _warm()
    times = {(w, dt, m): [] for w in WALLS for dt in DTS for m in ("rk4", "events", "baseline")}
    for rep_ in range(repeats):               # interleaved: the load changes under both alike
        for wall in WALLS:
            for dt in DTS:
                for method in (("rk4", "events") if rep_ % 2 == 0 else ("events", "rk4")):
                    times[wall, dt, method].append(_time_one(wall, dt, t_max, method))
        if baseline:
            for key, v in _baseline_round(baseline, t_max).items():
                w, d = key.split()
                times[w, float(d), "baseline"].append(v)
    head = f"{'wall':>9} {'dt':>6} {'rk4':>8} {'events':>8} {'ratio':>6}"
    print(head + (f" {'baseline events':>16} {'new/base':>8}" if baseline else ""))
    scale = 1000 / (PHIS.size * t_max)
    for wall in WALLS:
        for dt in DTS:
            rk = statistics.median(times[wall, dt, "rk4"]) * scale
            ev = statistics.median(times[wall, dt, "events"]) * scale
            line = f"{wall:>9} {dt:>6g} {rk:>8.3f} {ev:>8.3f} {ev / rk:>6.2f}"
            if baseline:
                b = statistics.median(times[wall, dt, "baseline"]) * scale
                line += f" {b:>16.3f} {ev / b:>8.3f}"
            print(line)
    print(f"load average at the end {os.getloadavg()[0]:.2f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--t-max", type=float, default=300.0)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--baseline", default=None, help="src folder of another build to time beside this one")
    ap.add_argument("--cost-only", action="store_true", help="skip part 1")
    ap.add_argument("--serve", action="store_true", help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.serve:
        serve(a.t_max)
        return
    if not a.cost_only:
        sliding(a.t_max)
    cost(a.t_max, a.repeats, a.baseline)


if __name__ == "__main__":
    main()
