"""Cost of a controlled run against the plain section kernel, in one run.

    python benchmarks/bench_control.py [--starts N] [--crossings C] [--repeats K]

The same starts on the square at Φ = 60π/64 (one core each way): the baseline is
``batch_section`` integrating as many steps as the controlled runs took; then the control
kernel with OGY alone (no λ⊥ copy), OGY with one crossing of targeting (two probes per
crossing outside the neighbourhood), and OGY with the λ⊥ copy. Printed: seconds per
million RK4 steps of the reference trajectory, and the ratio to the baseline (a copy
doubles the work, targeting adds its probes; the aim is that the kernel itself adds
nothing per step: OGY alone within 1.1x of the baseline).

Compilation is done on a first tiny call; every figure is the median of repeats.
"""

from __future__ import annotations

import argparse
import statistics
import timeit

import numpy as np

import wallchaos as wc
from wallchaos.control import control_experiment, find_fixed_point

PHI = "60/64pi"


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--starts", type=int, default=8)
    ap.add_argument("--crossings", type=int, default=400)
    ap.add_argument("--repeats", type=int, default=3)
    a = ap.parse_args(argv)
    fp = find_fixed_point("square", phi=PHI)
    cases = {"ogy alone": dict(targeting=0, lyapunov=False), "ogy + targeting": dict(targeting=1, lyapunov=False),
             "ogy + λ⊥ copy": dict(targeting=0, lyapunov=True)}
    kw = dict(phi=PHI, starts=a.starts, crossings=a.crossings, hold=50, fixed_point=fp, parallel=False)
    ds = control_experiment("square", **{**kw, **cases["ogy alone"]})
    steps = int(np.nanmax(ds.t.values) / 0.1) + 1  # the longest run's steps
    y0 = ds.y0.values
    th0 = ds.theta0.values
    for c in cases.values():  # compile
        control_experiment("square", **{**kw, **c, "starts": 1, "crossings": 20, "hold": 5})
    wc.batch_section("square", phi=PHI, y0=y0[:1], theta0=th0[:1], steps=10, parallel=False)

    def base():
        wc.batch_section("square", phi=PHI, y0=y0, theta0=th0, steps=steps, parallel=False)

    tb = statistics.median(timeit.repeat(base, number=1, repeat=a.repeats))
    per = tb / (a.starts * steps) * 1e6
    print(f"square, Φ = {PHI}, {a.starts} starts x {steps} steps, one core")
    print(f"{'case':>18} {'s / 1e6 steps':>14} {'ratio':>6}")
    print(f"{'batch_section':>18} {per:>14.3f} {1.0:>6.2f}")
    for name, c in cases.items():
        t = statistics.median(timeit.repeat(lambda c=c: control_experiment("square", **{**kw, **c}), number=1,
                                            repeat=a.repeats))
        # The controlled runs stop at their crossing count: time per step of their own length.
        n = control_experiment("square", **{**kw, **c}).t.values
        own = float(np.nansum(np.nanmax(n, axis=1)) / 0.1)
        print(f"{name:>18} {t / own * 1e6:>14.3f} {t / own * 1e6 / per:>6.2f}")


if __name__ == "__main__":
    main()
