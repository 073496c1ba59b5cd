"""Cost and accuracy of the event-located method against the fixed step, in one run.

    python benchmarks/bench_events.py [--t-max T] [--repeats K]

1. Cost per unit of simulated time: the same runs (Φ = π/8 ... π on the square, triangle
   and sawtooth walls, y0 = −2) through ``batch_section`` on one core, with
   ``method="rk4"`` (the baseline) and ``method="events"``, at Δt = 0.1 and 0.025; the
   ratio events/rk4 is printed per wall (aim: at most 3).
2. The step each method needs for a section error of 1e-8: the first forward crossings
   (y) of periodic runs against the event-located run at Δt = 0.1/512, for Δt = 0.1/2^k;
   the largest Δt whose error is at most 1e-8 is printed (none when no tried Δt reaches it).

Compilation is done on a first tiny call; every timed figure is the median of repeats.
"""

from __future__ import annotations

import argparse
import math
import statistics
import timeit

import numpy as np

import wallchaos as wc

PHIS = math.pi * np.arange(1, 9) / 8
WALLS = ("square", "triangle", "sawtooth")
#: Runs whose flow orbit is periodic (docs/flow.md), for the section error.
ACCURACY_CASES = (("sawtooth", "19/64pi"), ("square", "1/4pi"), ("triangle", "0.3pi"))


def _median_time(fn, repeats):
    return statistics.median(timeit.repeat(fn, number=1, repeat=repeats))


def cost(t_max: float, repeats: int) -> None:
    print(f"1. seconds per 1000 time units of one run (one core, {PHIS.size} runs per wall, T = {t_max:g})")
    print(f"{'wall':>9} {'dt':>6} {'rk4':>8} {'events':>8} {'ratio':>6}")
    for wall in WALLS:
        for dt in (0.1, 0.025):
            row = {}
            for method in ("rk4", "events"):
                def run():
                    wc.batch_section(wall, phi=PHIS, dt=dt, t_max=t_max, method=method, parallel=False)
                wc.batch_section(wall, phi=PHIS[:1], dt=dt, steps=10, method=method, parallel=False)
                row[method] = _median_time(run, repeats) / (PHIS.size * t_max) * 1000
            print(f"{wall:>9} {dt:>6g} {row['rk4']:>8.3f} {row['events']:>8.3f} {row['events'] / row['rk4']:>6.2f}")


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
    a = ap.parse_args()
    cost(a.t_max, a.repeats)
    accuracy()


if __name__ == "__main__":
    main()
