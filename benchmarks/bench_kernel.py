"""Throughput of the compiled RK4 kernel, against the naive reference or another build, in one run.

    python benchmarks/bench_kernel.py [--steps N] [--repeats K] [--json FILE]
    python benchmarks/bench_kernel.py --baseline SRC_DIR [--steps N] [--repeats K] [--cpu C]

For each wall it integrates the same set of runs (Φ = π/8 ... π, y0 = −2, the paper's
defaults otherwise) and prints RK4 steps per second:

- naive: the plain-Python reference of the tests (tests/naive.py), a few hundred steps;
- 1 core: the compiled batch kernel, serial;
- all cores: the same runs, one copy per thread, on the parallel kernel; efficiency is
  its rate over (threads x the 1-core rate).

Compilation (or loading from numba's cache) is timed separately on a first tiny call;
every timed figure is the median of ``--repeats`` repeats.

With ``--baseline SRC_DIR`` (a ``src`` folder of another checkout, e.g. main before a
change) it measures the 1-core rate of this checkout and of SRC_DIR in the same run: two
worker processes, one importing each build, warm their kernels, then time the same
batch (the 8 runs above, ``parallel=False``) alternately, A B then B A, wall by wall and
repeat by repeat, so that a change in the machine's load hits both alike. It prints each
wall's median rates, their ratio new/baseline and the load average before and after.
``--cpu C`` pins both workers to CPU C.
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
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve()
WALL_NAMES = ["square", "triangle", "sawtooth", "sine", "flat", "sine-256"]
PHIS = math.pi * np.arange(1, 9) / 8


def _walls():
    """name -> wall; the finer sine shows how the cost grows with the segment count."""
    import wallchaos as wc

    walls = {name: wc.get_wall(name) for name in WALL_NAMES[:5]}
    walls["sine-256"] = wc.walls.sine(n=256)
    return walls


def _serve() -> int:
    """Worker: warm every wall's kernel, then time one batch per request line ``WALL STEPS``."""
    import wallchaos as wc

    walls = _walls()
    for wall in walls.values():
        wc.batch_section(wall, phi=PHIS, y0=-2.0, steps=10, parallel=False)
    print("ready", flush=True)
    for line in sys.stdin:
        name, steps = line.split()
        t, c = time.perf_counter(), time.process_time()
        wc.batch_section(walls[name], phi=PHIS, y0=-2.0, steps=int(steps), parallel=False)
        print(time.perf_counter() - t, time.process_time() - c, flush=True)
    return 0


class _Worker:
    def __init__(self, src: str, cpu: int | None):
        env = {**os.environ, "PYTHONPATH": src, "NUMBA_NUM_THREADS": "1"}
        self.proc = subprocess.Popen([sys.executable, str(HERE), "--serve"], stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, text=True, env=env, cwd="/")
        if cpu is not None:
            os.sched_setaffinity(self.proc.pid, {cpu})
        if self.proc.stdout.readline().strip() != "ready":
            raise SystemExit(f"the worker for {src} failed to start")

    def time(self, name: str, steps: int) -> tuple[float, float]:
        """(wall-clock, CPU) seconds of one timed batch."""
        self.proc.stdin.write(f"{name} {steps}\n")
        self.proc.stdin.flush()
        wall, cpu = self.proc.stdout.readline().split()
        return float(wall), float(cpu)

    def close(self):
        self.proc.stdin.close()
        self.proc.wait()


def _load() -> str:
    return " ".join(Path("/proc/loadavg").read_text().split()[:3])


def compare(baseline: str, steps: int, repeats: int, cpu: int | None, names=WALL_NAMES) -> dict:
    """Median 1-core steps per second of this build and of ``baseline``, measured alternately.

    Rates are steps per second of the worker's CPU time (``time.process_time``): on a
    shared machine the wall clock also counts the time other processes held the core,
    which can swing a repeat by tens of percent; the CPU time does not. The wall-clock
    rates are reported beside them.
    """
    new = _Worker(str(HERE.parent.parent / "src"), cpu)
    base = _Worker(str(Path(baseline).resolve()), cpu)
    times = {name: {"new": [], "baseline": []} for name in names}
    try:
        for rep in range(repeats):
            for name in names:
                order = [("new", new), ("baseline", base)]
                for label, worker in (order if rep % 2 == 0 else order[::-1]):
                    times[name][label].append(worker.time(name, steps))
    finally:
        new.close()
        base.close()
    runs = PHIS.size * steps
    out = {}
    for name, t in times.items():
        r = {}
        for label in ("new", "baseline"):
            cpu = [c for _w, c in t[label]]
            r[label] = runs / statistics.median(cpu)
            r[f"{label}_wall"] = runs / statistics.median([w for w, _c in t[label]])
            r[f"spread_{label}"] = (max(cpu) - min(cpu)) / statistics.median(cpu)
            r[f"{label}_best"] = runs / min(cpu)
        r["ratio"] = r["new"] / r["baseline"]
        r["ratio_best"] = r["new_best"] / r["baseline_best"]
        r["ratio_wall"] = r["new_wall"] / r["baseline_wall"]
        out[name] = r
    return out


def main_baseline(a) -> int:
    print(f"machine: {_cpu_name()}, {os.cpu_count()} logical cores; load average before: {_load()}")
    print(f"workload: 8 runs per wall (Φ = kπ/8, y0 = −2, paper defaults), {a.steps:,} steps each, 1 core; "
          f"median of {a.repeats} alternating repeats")
    print(f"new: {HERE.parent.parent / 'src'}   baseline: {Path(a.baseline).resolve()}")
    res = compare(a.baseline, a.steps, a.repeats, a.cpu, a.walls or WALL_NAMES)
    print(f"load average after: {_load()}")
    print()
    head = (f"{'wall':9s} {'new':>12s} {'baseline':>12s} {'new/base':>9s} {'spread new':>11s} {'spread base':>12s}"
            f" {'best new/base':>14s} {'wall-clock new/base':>20s}")
    print(head)
    print("-" * len(head))
    for name, r in res.items():
        print(f"{name:9s} {r['new']:12,.0f} {r['baseline']:12,.0f} {r['ratio']:8.3f}x {r['spread_new']:10.1%} "
              f"{r['spread_baseline']:11.1%} {r['ratio_best']:13.3f}x {r['ratio_wall']:19.3f}x")
    print("(steps per CPU second, median; spread = (max − min) / median of the repeats' CPU times; best: the\n"
          " fastest repeat of each, the least disturbed by other processes; wall-clock: medians of elapsed time)")
    if a.json:
        Path(a.json).write_text(json.dumps({"steps": a.steps, "repeats": a.repeats, "results": res}, indent=2))
    return 0


def _median_time(fn, repeats):
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def _cpu_name() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def bench(steps: int, repeats: int, naive_steps: int) -> dict:
    import numba

    import wallchaos as wc

    sys.path.insert(0, str(HERE.parent.parent / "tests"))
    import naive

    threads = numba.get_num_threads()
    results = {}
    walls = _walls()
    for name, wall in walls.items():
        t = time.perf_counter()
        wc.batch_section(wall, phi=PHIS, y0=-2.0, steps=10, parallel=False)
        wc.batch_section(wall, phi=np.tile(PHIS, threads), y0=-2.0, steps=10, parallel=True)
        first_call = time.perf_counter() - t

        t1 = _median_time(lambda: wc.batch_section(wall, phi=PHIS, y0=-2.0, steps=steps, parallel=False), repeats)
        one = PHIS.size * steps / t1
        tn = _median_time(lambda: wc.batch_section(wall, phi=np.tile(PHIS, threads), y0=-2.0, steps=steps,
                                                    parallel=True), repeats)
        allc = threads * PHIS.size * steps / tn

        def run_naive():
            for phi in PHIS:
                naive.trajectory(wall, 0.0, -2.0, 0.0, naive_steps, phi=float(phi))

        tnv = _median_time(run_naive, 1)
        nv = PHIS.size * naive_steps / tnv
        results[name] = dict(first_call_s=first_call, naive=nv, one_core=one, all_cores=allc,
                             ratio_vs_naive=one / nv, efficiency=allc / (threads * one))
    return results


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", type=int, default=400_000, help="RK4 steps per run (8 runs per wall)")
    ap.add_argument("--repeats", type=int, default=3, help="repeats; the median is reported")
    ap.add_argument("--naive-steps", type=int, default=150, help="steps per run for the naive reference")
    ap.add_argument("--json", help="also write the figures to this JSON file")
    ap.add_argument("--baseline", metavar="SRC_DIR", help="compare 1-core rates with the build in SRC_DIR")
    ap.add_argument("--cpu", type=int, default=None, help="with --baseline: pin both workers to this CPU")
    ap.add_argument("--walls", nargs="+", choices=WALL_NAMES, help="with --baseline: only these walls")
    ap.add_argument("--serve", action="store_true", help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    if a.serve:
        return _serve()
    if a.baseline:
        return main_baseline(a)

    import numba

    threads = numba.get_num_threads()
    print(f"machine: {_cpu_name()}, {os.cpu_count()} logical cores, numba {numba.__version__} "
          f"({threads} threads, layer {numba.config.THREADING_LAYER}), numpy {np.__version__}, "
          f"Python {platform.python_version()}")
    print(f"workload: 8 runs per wall (Φ = kπ/8, k = 1..8, y0 = −2, R = 4, r = 3, Δt = 0.1), "
          f"{a.steps:,} steps each; median of {a.repeats}")
    res = bench(a.steps, a.repeats, a.naive_steps)
    print(f"threading layer used: {numba.threading_layer()}")
    print()
    head = f"{'wall':9s} {'first call':>10s} {'naive':>10s} {'1 core':>12s} {'all cores':>12s} {'x naive':>9s} {'efficiency':>10s}"
    print(head)
    print("-" * len(head))
    for name, r in res.items():
        print(f"{name:9s} {r['first_call_s']:9.2f}s {r['naive']:10,.0f} {r['one_core']:12,.0f} "
              f"{r['all_cores']:12,.0f} {r['ratio_vs_naive']:8.0f}x {r['efficiency']:9.0%}")
    print("(steps per second)")
    sine_cost = res["square"]["one_core"] / res["sine"]["one_core"]
    walls = _walls()
    sq = walls["square"].n_segments
    print()
    for name in ("sine", "sine-256"):
        cost = res["square"]["one_core"] / res[name]["one_core"]
        print(f"{name}: {walls[name].n_segments} segments per period, costs {cost:.2f}x the square wall "
              f"({sq} segments) per step")
    if a.json:
        Path(a.json).write_text(json.dumps({"threads": threads, "steps": a.steps, "results": res,
                                            "sine_over_square": sine_cost}, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
