"""Cost and accuracy of the swarm's event-located method against its fixed step, in one run.

    python benchmarks/bench_swarm_events.py [--t-max T] [--repeats K]

1. Cost: the same swarms with ``method="rk4"`` (the baseline) and ``method="events"`` on
   one thread (``parallel=False``), repeats interleaved, the median of each; the ratio
   events/rk4 per swarm and Δt, with the switches located and not located. Swarms: three
   robots that see each other (one cluster); 16 robots on a ring of 4 periods (every robot
   within reach of a neighbour: one cluster); 16 on a ring of 64 periods (none in reach:
   each robot takes the single robot's event step).
2. Accuracy: the three-robot clusters of docs/swarm.md, the error over T = 20 against each
   method's own run at Δt = 0.1/64, for Δt = 0.1 … 0.0125, and the ratio per halving.

Compilation is done on a first short call. Pin it for quiet figures:
``NUMBA_NUM_THREADS=1 taskset -c 1 python benchmarks/bench_swarm_events.py``.
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import time

import numpy as np

from wallchaos.swarm.run import swarm

X0, Y0 = [0.0, 1.2, 2.9], [-2.0, -2.6, -1.7]
COST = [("3 robots in one cluster, square 0.3π", "square", dict(n=3, periods=3, phi=0.3 * math.pi, x0=X0, y0=Y0)),
        ("16 robots, ring of 4 periods (one cluster), sawtooth 0.3π", "sawtooth",
         dict(n=16, phi=0.3 * math.pi, seed=1, placement="random")),
        ("16 robots, ring of 64 periods (no cluster), sawtooth 0.3π", "sawtooth",
         dict(n=16, periods=64, phi=0.3 * math.pi))]
ACCURACY = [("sawtooth", "19/64pi"), ("square", "1/4pi"), ("triangle", "0.3pi")]


def _run(wall, kw, dt, t_max, method, every):
    return swarm(wall, dt=dt, t_max=t_max, method=method, every=every, parallel=False, **kw)


def cost(t_max: float, repeats: int) -> None:
    print(f"cost per run, T = {t_max}, one thread, median of {repeats} (events / rk4 = the ratio)")
    for label, wall, kw in COST:
        for dt in (0.1, 0.025):
            every = round(1.0 / dt)
            for method in ("rk4", "events"):
                _run(wall, kw, dt, 1.0, method, every)  # both compiled before timing
            times = {"rk4": [], "events": []}
            for _ in range(repeats):
                for method in times:
                    t0 = time.perf_counter()
                    ds = _run(wall, kw, dt, t_max, method, every)
                    times[method].append(time.perf_counter() - t0)
                    if method == "events":
                        counts = (int(ds.switches.sum()), int(ds.unlocated_switches.sum()),
                                  int(ds.sliding_segments.sum()), int(ds.cluster_steps.sum()))
            rk, evt = statistics.median(times["rk4"]), statistics.median(times["events"])
            print(f"  {label}, Δt = {dt}: rk4 {rk:.3f} s, events {evt:.3f} s, ratio {evt / rk:.1f}; "
                  f"switches {counts[0]}, unlocated {counts[1]}, slides {counts[2]}, cluster steps {counts[3]}")


def accuracy() -> None:
    print("accuracy: largest state error on the t = 0.1·n grid over T = 20 against the method's own Δt = 0.1/64")
    dts = (0.1, 0.05, 0.025, 0.0125)
    for wall, phi in ACCURACY:
        kw = dict(n=3, periods=3, phi=phi, x0=X0, y0=Y0)
        for method in ("events", "rk4"):
            def end(dt):
                ds = _run(wall, kw, dt, 20.0, method, round(0.1 / dt))
                return np.stack([ds.x.values, ds.y.values, ds.theta_unwrapped.values])
            ref = end(dts[0] / 64)
            err = [float(np.abs(end(dt) - ref).max()) for dt in dts]
            ratios = " ".join(f"{a / b:.1f}" for a, b in zip(err, err[1:]))
            print(f"  {wall} {phi} {method:6s}: " + " ".join(f"{e:.2e}" for e in err) + f"   per halving: {ratios}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--t-max", type=float, default=200.0)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--no-accuracy", action="store_true")
    a = ap.parse_args()
    print("load average", os.getloadavg())
    cost(a.t_max, a.repeats)
    if not a.no_accuracy:
        accuracy()
    print("load average", os.getloadavg())


if __name__ == "__main__":
    main()
