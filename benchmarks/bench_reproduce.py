"""Wall-clock time of ``wallchaos reproduce``, quick and full, against the kernel's own rate.

    python benchmarks/bench_reproduce.py [--skip-full] [--repeats K] [--json FILE]

Each reproduction runs as its own process (``python -m wallchaos reproduce --quiet``),
exactly as a user starts it, compilation cache and all. The baseline, measured in the
same run (before and after the reproductions; the faster of the two counts), is the
section kernel's throughput on each wall (``run_grid`` on a 32 Φ × 9 grid, warmed up
first): from it follows the time the three diagrams' RK4 steps alone
need, and the ratio of the whole reproduction to that is its overhead (paths, measures,
drawing, files). The targets are the issue's: full under 600 s, quick under 60 s, on
this 2-core machine.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numba
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_kernel import _cpu_name  # noqa: E402

from wallchaos.model.params import PAPER_Y0  # noqa: E402
from wallchaos.paper.reproduce import ReproduceSettings  # noqa: E402
from wallchaos.sweep import run_grid  # noqa: E402

WALLS = ("sawtooth", "triangle", "square")
TARGET = {"quick": 60.0, "full": 600.0}


def kernel_rates(steps: int = 3000, repeats: int = 3) -> dict:
    """RK4 steps per second of the section kernel on each diagram's wall (all threads)."""
    phis = math.pi * np.arange(1, 33) / 32
    rates = {}
    for wall in WALLS:
        run_grid(wall, axes={"phi": phis[:2], "y0": [-2.0]}, steps=10)  # compile / load the cache
        times = []
        for _ in range(repeats):
            t = time.perf_counter()
            run_grid(wall, axes={"phi": phis, "y0": list(PAPER_Y0)}, steps=steps)
            times.append(time.perf_counter() - t)
        rates[wall] = phis.size * len(PAPER_Y0) * steps / statistics.median(times)
    return rates


def diagram_steps(st: ReproduceSettings) -> int:
    per_run = round(st.t_max / 0.1)
    return len(WALLS) * st.phi_count * len(PAPER_Y0) * per_run


def time_reproduce(quick: bool) -> float:
    with tempfile.TemporaryDirectory(prefix="bench-reproduce-") as tmp:
        cmd = [sys.executable, "-m", "wallchaos", "reproduce", "--out", str(Path(tmp) / "out"), "--quiet"]
        if quick:
            cmd.append("--quick")
        t = time.perf_counter()
        subprocess.run(cmd, check=True)
        return time.perf_counter() - t


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--skip-full", action="store_true", help="time only --quick")
    ap.add_argument("--repeats", type=int, default=1, help="repeats of each reproduction (median reported)")
    ap.add_argument("--json", default=None, help="also write the results to this file")
    a = ap.parse_args(argv)

    print(f"machine: {_cpu_name()}, {os.cpu_count()} CPUs, numba {numba.__version__} "
          f"({numba.get_num_threads()} threads), Python {platform.python_version()}")
    try:
        print(f"load average before: {os.getloadavg()[0]:.2f} (a shared machine makes every time indicative)")
    except OSError:
        pass
    before = kernel_rates()
    modes = ["quick"] + ([] if a.skip_full else ["full"])
    measured = {}
    for mode in modes:
        st = ReproduceSettings.coarse() if mode == "quick" else ReproduceSettings.full()
        measured[mode] = (diagram_steps(st), [time_reproduce(mode == "quick") for _ in range(max(1, a.repeats))])
    after = kernel_rates()
    # The baseline is measured before and after; the faster of the two is the less disturbed one.
    rates = {w: max(before[w], after[w]) for w in WALLS}
    mean_rate = len(rates) / sum(1 / r for r in rates.values())  # equal steps per wall
    for wall in WALLS:
        print(f"baseline kernel rate, {wall}: {before[wall] / 1e6:.2f} M steps/s before, "
              f"{after[wall] / 1e6:.2f} after (using {rates[wall] / 1e6:.2f})")
    results = {"rates_before": before, "rates_after": after, "runs": {}}
    print(f"{'mode':>6} {'diagram steps':>14} {'kernel-only s':>14} {'measured s':>11} {'× kernel-only':>14} "
          f"{'target s':>9}  verdict")
    for mode, (steps, times) in measured.items():
        ideal = steps / mean_rate
        t = statistics.median(times)
        ok = "within target" if t < TARGET[mode] else "OVER target"
        print(f"{mode:>6} {steps:>14,} {ideal:>14.1f} {t:>11.1f} {t / ideal:>14.2f} {TARGET[mode]:>9.0f}  {ok}")
        results["runs"][mode] = {"diagram_steps": steps, "kernel_only_s": ideal, "seconds": t, "all": times,
                                 "ratio": t / ideal, "target_s": TARGET[mode]}
    try:
        print(f"load average after: {os.getloadavg()[0]:.2f}")
    except OSError:
        pass
    if a.json:
        Path(a.json).write_text(json.dumps(results, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
