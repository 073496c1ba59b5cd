"""The bang-bang law with Filippov sliding against the fixed step, in one run.

    python benchmarks/bench_sliding.py [--t-max T] [--repeats K]

1. Sliding: per wall and Φ, the event-located run's sliding fraction (sliding time / T),
   its slide entries and located switches; and the chattering of the fixed step over the
   same run: how often sign(s − r), hence ω, flips per unit time, against the events run.
2. Cost per unit of simulated time: the same runs through ``batch_section`` on one core,
   ``method="rk4"`` (the baseline) and ``method="events"``, both with ``law="bang_bang"``,
   interleaved repeats, medians, the ratio printed; with the load average.

Compilation is done on a first tiny call.
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import time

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


def cost(t_max: float, repeats: int) -> None:
    phis = math.pi * np.arange(1, 9) / 8
    print(f"\n2. seconds per 1000 time units of one run (one core, {phis.size} runs per wall, T = {t_max:g}, "
          f"bang_bang; load average {os.getloadavg()[0]:.2f} at the start)")
    print(f"{'wall':>9} {'dt':>6} {'rk4':>8} {'events':>8} {'ratio':>6}")
    for wall in ("square", "triangle", "sawtooth"):
        for dt in (0.1, 0.025):
            times = {"rk4": [], "events": []}
            for method in times:
                wc.batch_section(wall, phi=phis[:1], dt=dt, steps=10, method=method, law="bang_bang",
                                 parallel=False)
            for _ in range(repeats):          # interleaved: the load changes under both alike
                for method in times:
                    t0 = time.perf_counter()
                    wc.batch_section(wall, phi=phis, dt=dt, t_max=t_max, method=method, law="bang_bang",
                                     parallel=False)
                    times[method].append(time.perf_counter() - t0)
            row = {m: statistics.median(v) / (phis.size * t_max) * 1000 for m, v in times.items()}
            print(f"{wall:>9} {dt:>6g} {row['rk4']:>8.3f} {row['events']:>8.3f} {row['events'] / row['rk4']:>6.2f}")
    print(f"load average at the end {os.getloadavg()[0]:.2f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--t-max", type=float, default=300.0)
    ap.add_argument("--repeats", type=int, default=3)
    a = ap.parse_args()
    sliding(a.t_max)
    cost(a.t_max, a.repeats)


if __name__ == "__main__":
    main()
