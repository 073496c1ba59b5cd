"""Cost of the swarm's largest Lyapunov exponent against the swarm run it measures, in one run.

    python benchmarks/bench_swarm_lyapunov.py [--sizes 16 128 1024] [--robot-steps M] [--repeats K]
                                              [--method rk4|events]

Four robots per period on the square wall (ρ = 0.25, Φ = 60π/64, random placement, seed 1).
For each N: the baseline is ``run_setup`` of the same swarm and length, recording one state
in 10⁶ (so it costs its steps, not its output); then ``setup_lyapunov`` (reference and one
copy, renormalised every time unit) and with ``transverse=True`` (a second copy). Compiled
first on a tiny run; each time is the median of ``--repeats``; printed as seconds and the
ratio to the baseline (aim: at most 2.2). The load average is printed (the machine may be shared).
With ``--method events`` every run, the baseline included, takes the event-located swarm
(docs/swarm.md, "Event-located swarm"): the ratio is then the exponent's cost over the
events run's.
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import sys
import timeit
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "src"))

from wallchaos.swarm import build_setup, run_setup  # noqa: E402
from wallchaos.swarm.lyapunov import setup_lyapunov  # noqa: E402


def _setup(n, steps, method="rk4"):
    return build_setup("square", n=n, periods=max(1, n // 4), radius=0.25, phi=60 * math.pi / 64, placement="random",
                       seed=1, steps=steps, every=10 ** 6, method=method)


def _median(fn, repeats):
    return statistics.median(timeit.repeat(fn, number=1, repeat=repeats))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[16, 128, 1024])
    ap.add_argument("--robot-steps", type=float, default=2e6, help="robot-steps per measured run")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--method", choices=("rk4", "events"), default="rk4")
    a = ap.parse_args(argv)
    tiny = _setup(4, 40, a.method)
    run_setup(tiny)
    setup_lyapunov(tiny)
    setup_lyapunov(tiny, transverse=True)
    print(f"load average {os.getloadavg()[0]:.2f} (1 min); method {a.method}")
    print(f"{'N':>6} {'steps':>7} {'run s':>8} {'λ s':>8} {'ratio':>6} {'λ+λ⊥ s':>8} {'ratio':>6}")
    worst = 0.0
    for n in a.sizes:
        steps = max(200, int(a.robot_steps / n) // 10 * 10)
        s = _setup(n, steps, a.method)
        base = _median(lambda: run_setup(s), a.repeats)
        lam = _median(lambda: setup_lyapunov(s), a.repeats)
        both = _median(lambda: setup_lyapunov(s, transverse=True), a.repeats)
        worst = max(worst, lam / base)
        print(f"{n:>6} {steps:>7} {base:>8.3f} {lam:>8.3f} {lam / base:>6.2f} {both:>8.3f} {both / base:>6.2f}")
    print(f"largest ratio of the exponent to its run: {worst:.2f} (aim <= 2.2)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
