"""Throughput of the swarm engine: the cell list against brute force over all pairs, in one run.

    python benchmarks/bench_swarm.py [--sizes 100 1000 10000 100000] [--settle T] [--window S]
                                     [--robot-steps M] [--repeats K] [--brute-max N]
                                     [--baseline SRC_DIR] [--json FILE]

Four robots per period on the square wall (ρ = 0.25, Φ = 0.75π, random placement in the
default band, seed 1), each step RK4 with four exact sensor evaluations per robot
(wall and every robot in range).

Every N is timed in the same regime: the swarm first runs ``--settle`` time units from the
placement (untimed, this build on every thread; 0: time from the placement itself), then
each timed run is robot-steps / N steps, and at least ``--window``, from that state. Why:
from the placement the robots leave their band, and a step costs up to 1.3× what it costs
once they follow the wall (about 150 time units later). Timing each N for robot-steps / N
steps from the placement, as this script once did, timed small swarms settled and large
ones fresh, and the fitted exponent mostly measured that. One-thread
runs are pinned to the core they start on. For each N it prints robot-steps per second:

- cells, 1 core and all cores (``numba.set_num_threads``): the engine as used;
- brute, 1 core and all cores: the same kernel with one cell holding every robot (O(N²)),
  for N up to ``--brute-max``; the ratio cells/brute at each N;
- with ``--baseline SRC_DIR`` (the ``src`` folder of another checkout, e.g. main before a
  change): the same cell-list runs of that build, and the ratio new/baseline.

Every figure is measured in worker processes, one per build (each imports its own
``wallchaos`` and warms its kernels first), which time the same run on request; repeats
are interleaved (new, baseline, then baseline, new, ...) so a change of the machine's load
hits both alike, and each figure is the median of ``--repeats``. Rates are per second of
wall-clock time and, in brackets, per CPU-second of the worker (on a shared machine the
latter estimates what idle cores would give; with two threads it includes barrier waits).
Then: the exponent of cost against N (least squares on log CPU time per step), the peak
memory traced during a run of the largest N against the output it recorded, and the load
average with every row (the machine may be shared).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve()
SRC = HERE.parent.parent / "src"
#: The default step, Δt (the swarm's, as the single robot's).
DT = 0.1


def _setup(n, steps, every=None, state=None):
    """The benchmark's swarm of n robots: from the random placement, or from ``state`` (x, y, θ unwrapped)."""
    from wallchaos.swarm import build_setup

    start = dict(placement="random", seed=1) if state is None else dict(x0=state[0], y0=state[1], theta0=state[2])
    return build_setup("square", n=n, periods=max(1, n // 4), radius=0.25, phi=0.75 * math.pi, steps=steps,
                       every=every or steps, **start)


def _state(path: str):
    if path == "-":
        return None
    with np.load(path) as f:
        return f["x"], f["y"], f["theta"]


@contextlib.contextmanager
def _one_core(threads: int):
    """Pin this thread to the core it is on for a one-thread run (so the run cannot migrate and lose its caches)."""
    if threads != 1 or not hasattr(os, "sched_setaffinity"):
        yield
        return
    before = os.sched_getaffinity(0)
    try:  # the core this thread is on: field 39 of its stat line
        cpu = int(Path("/proc/thread-self/stat").read_text().rsplit(")", 1)[1].split()[36])
    except (OSError, IndexError, ValueError):
        cpu = max(before)
    os.sched_setaffinity(0, {cpu} if cpu in before else {max(before)})
    try:
        yield
    finally:
        os.sched_setaffinity(0, before)


def _serve() -> int:
    """Worker: warm the kernels, then answer requests, one line each.

    ``N STEPS THREADS CELLS STATE``: wall and CPU seconds of one run of STEPS steps
    from STATE (an .npz file of ``_settle``, or ``-`` for the placement).
    ``SETTLE N STEPS FILE``: run N robots STEPS steps from the placement on every thread and
    save the final state to FILE (answers its wall seconds).
    ``MEMORY N`` answers the peak traced bytes and the output's bytes of a 200-step run recorded every 10th.
    """
    import tracemalloc

    import numba

    from wallchaos.swarm import run_setup

    run_setup(_setup(8, 3))
    run_setup(_setup(8, 3), cell_list=False)
    run_setup(_setup(600, 3))  # above SWARM_PARALLEL_MIN: the parallel passes
    print("ready", numba.config.NUMBA_NUM_THREADS, flush=True)
    for line in sys.stdin:
        words = line.split()
        if words[0] == "MEMORY":
            numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
            setup = _setup(int(words[1]), 200, every=10)
            tracemalloc.start()
            ds = run_setup(setup)
            peak = tracemalloc.get_traced_memory()[1]
            tracemalloc.stop()
            print(peak, ds.nbytes, flush=True)
            continue
        if words[0] == "SETTLE":
            numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
            t = time.perf_counter()
            ds = run_setup(_setup(int(words[1]), int(words[2])))  # records the first state and the last
            np.savez(words[3], x=ds["x"].values[-1], y=ds["y"].values[-1], theta=ds["theta_unwrapped"].values[-1])
            print(time.perf_counter() - t, flush=True)
            continue
        n, steps, threads, cells = (int(w) for w in words[:4])
        numba.set_num_threads(threads)
        setup = _setup(n, steps, state=_state(words[4]))
        with _one_core(threads):
            t, c = time.perf_counter(), time.process_time()
            run_setup(setup, cell_list=bool(cells))
            print(time.perf_counter() - t, time.process_time() - c, flush=True)
    return 0


class _Worker:
    def __init__(self, src: Path):
        env = {**os.environ, "PYTHONPATH": str(src)}
        self.src = src
        self.proc = subprocess.Popen([sys.executable, str(HERE), "--serve"], stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, text=True, env=env, cwd="/")
        words = self.proc.stdout.readline().split()
        if not words or words[0] != "ready":
            raise SystemExit(f"the worker for {src} failed to start")
        self.threads = int(words[1])

    def ask(self, line: str) -> list[float]:
        self.proc.stdin.write(line + "\n")
        self.proc.stdin.flush()
        return [float(w) for w in self.proc.stdout.readline().split()]

    def close(self):
        self.proc.stdin.close()
        self.proc.wait()


def _load() -> float:
    return os.getloadavg()[0]


def _measure(workers: dict, n: int, steps: int, state: str, threads: int, cells: bool, repeats: int) -> dict:
    """name -> (robot-steps/s of wall clock, per CPU-second), medians of interleaved repeats."""
    times = {name: [] for name in workers}
    names = list(workers)
    for rep in range(repeats):
        for name in (names if rep % 2 == 0 else names[::-1]):
            times[name].append(workers[name].ask(f"{n} {steps} {threads} {int(cells)} {state}"))
    done = n * steps
    return {name: (done / statistics.median(w for w, _ in t), done / statistics.median(c for _, c in t))
            for name, t in times.items()}


def _fmt(rate) -> str:
    return f"{rate[0]:10.3e} ({rate[1]:9.3e})" if rate is not None else " " * 22


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--serve", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--sizes", type=int, nargs="+", default=[100, 1000, 10000, 100000])
    ap.add_argument("--robot-steps", type=float, default=2e6, help="robot-steps per timed run (cells), at least")
    ap.add_argument("--settle", type=float, default=150.0,
                    help="time run from the placement before the timed windows (0: time from the placement)")
    ap.add_argument("--window", type=int, default=100, help="fewest steps of a timed run")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--brute-max", type=int, default=10000)
    ap.add_argument("--baseline", metavar="SRC_DIR", help="also time the cell-list runs of the build in SRC_DIR")
    ap.add_argument("--json", default=None)
    a = ap.parse_args(argv)
    if a.serve:
        return _serve()
    t = time.perf_counter()
    workers = {"new": _Worker(SRC)}
    if a.baseline:
        workers["baseline"] = _Worker(Path(a.baseline).resolve())
    cores = workers["new"].threads
    print(f"new: {SRC}" + (f"   baseline: {Path(a.baseline).resolve()}" if a.baseline else ""))
    print(f"workers ready in {time.perf_counter() - t:.1f} s; threads: {cores}; load average before: "
          f"{os.getloadavg()}")
    print("robot-steps per second of wall-clock time (in brackets: per CPU-second of the worker)")
    head = f"{'N':>7} {'threads':>7} {'cells':>22} {'brute':>22} {'cells/brute':>11}"
    if a.baseline:
        head += f" {'baseline cells':>22} {'new/base cpu (wall)':>19}"
    print(head + "  load")
    rows = []
    tmp = Path(tempfile.mkdtemp(prefix="bench-swarm-"))
    try:
        for n in a.sizes:
            # At least the window, and robot-steps / N (a short run of a small swarm would time
            # run_setup's fixed cost); settled, a step costs about the same at any time.
            steps = max(a.window, int(a.robot_steps / n))
            b_steps = max(2, min(steps, int(min(a.robot_steps, 3e9 / n) / n)))  # brute force costs N² per step
            state = "-"
            if a.settle > 0:
                state = str(tmp / f"settled-{n}.npz")
                took = workers["new"].ask(f"SETTLE {n} {round(a.settle / DT)} {state}")[0]
                print(f"{n:>7} settled for t = {a.settle:g} ({round(a.settle / DT)} steps) in {took:.1f} s", flush=True)
            for threads in sorted({1, cores}):
                cells = _measure(workers, n, steps, state, threads, True, a.repeats)
                brute = None
                if n <= a.brute_max:
                    reps = 1 if n >= 10000 else a.repeats
                    brute = _measure({"new": workers["new"]}, n, b_steps, state, threads, False, reps)["new"]
                new = cells["new"]
                line = f"{n:>7} {threads:>7} {_fmt(new)} {_fmt(brute)} "
                line += f"{new[0] / brute[0]:11.1f}" if brute else " " * 11
                row = {"n": n, "threads": threads, "steps": steps, "cells": new, "brute": brute}
                if a.baseline:
                    base = cells["baseline"]
                    row.update(baseline=base, ratio=new[1] / base[1], ratio_wall=new[0] / base[0])
                    line += f" {_fmt(base)} {new[1] / base[1]:8.2f} ({new[0] / base[0]:.2f})"
                row["load"] = _load()
                print(f"{line}  {row['load']:.1f}", flush=True)
                rows.append(row)
        exponent = {}
        for threads in sorted({1, cores}):
            sel = [r for r in rows if r["threads"] == threads]
            ns = np.array([r["n"] for r in sel], float)
            cost = ns / np.array([r["cells"][1] for r in sel])  # CPU-seconds per step
            exponent[threads] = float(np.polyfit(np.log(ns), np.log(cost), 1)[0]) if len(ns) > 1 else math.nan
        print("fitted cost exponent (CPU time per step ~ N^p): "
              + ", ".join(f"p = {p:.3f} on {k} thread(s)" for k, p in exponent.items()))
        n = max(a.sizes)
        peak, out = workers["new"].ask(f"MEMORY {n}")
        print(f"memory, N = {n}, 200 steps, every 10: peak traced {peak / 1e6:.1f} MB for an output of "
              f"{out / 1e6:.1f} MB (ratio {peak / out:.2f})")
    finally:
        for w in workers.values():
            w.close()
        shutil.rmtree(tmp, ignore_errors=True)
    print(f"load average after: {os.getloadavg()}")
    if a.json:
        Path(a.json).write_text(json.dumps({"settle": a.settle, "window": a.window, "rows": rows, "exponent": exponent, "peak_bytes": peak,
                                            "output_bytes": out, "threads": cores, "load": os.getloadavg()},
                                           indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
