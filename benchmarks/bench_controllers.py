"""What controllers and sensors cost, against the built-in law and the build before controllers, in one run.

    python benchmarks/bench_controllers.py --baseline SRC_DIR [--steps N] [--repeats K] [--walls square,sine]

Three worker processes time the same batch (8 runs, Φ = π/8 … π, ``parallel=False``):
one imports SRC_DIR (a ``src`` folder of main before the controllers work) and runs the
built-in linear law; one imports this checkout and runs, on request, the built-in linear
law, a user controller of the same arithmetic (``p[P_ALPHA] * (r[0] - p[P_SET])``), the
same controller specialised (``Controller.specialised()``: kernels compiled around the law
instead of calling it through a pointer), and a three-sensor controller with three exact
sensors (one along the heading, two mounted at ±0.6 rad), beside the user controller
reading one.
Requests alternate between the workers repeat by repeat, so a change of load hits all
alike; every figure is the median of ``--repeats``, each repeat timed by the worker
thread's CPU time (a worker waiting for a core does not count). It prints each case's steps per
second and the three ratios the controllers issue asks for:

- built-in linear, this build / the baseline build (aim ≥ 0.97);
- user controller / built-in linear, as a cost (aim ≤ 1.10), shared kernel and specialised;
- three sensors / one sensor, as a cost (aim ≤ 3.3);

each also as the median of the ratios repeat by repeat ("paired"), which a drift of the
load between repeats does not move;
and the load average before and after.
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve()
SRC = HERE.parent.parent / "src"
PHIS = [math.pi * k / 8 for k in range(1, 9)]

CONTROLLERS = '''
from wallchaos.model.controllers import controller
from wallchaos.model.rows import P_ALPHA, P_SET

@controller
def same_as_linear(t, s, r, p, ds):
    return p[P_ALPHA] * (r[0] - p[P_SET])

@controller(sensors=3)
def three(t, s, r, p, ds):
    return p[P_ALPHA] * (r[0] - p[P_SET]) + 0.0 * (r[1] - r[2])
'''


def _serve(walls: list[str]) -> int:
    import numpy as np

    import wallchaos as wc

    cases = {"builtin": {}}
    try:
        from wallchaos.model.controllers import load_controller
        from wallchaos.model.sensors import Sensor

        path = Path(os.environ["BENCH_CTL_FILE"])
        user = load_controller(f"{path}:same_as_linear")
        three = load_controller(f"{path}:three")
        cases["user"] = {"law": user}
        if hasattr(user, "specialised"):  # a build before specialised kernels runs the rest
            cases["spec"] = {"law": user.specialised()}
        cases["three"] = {"law": three, "sensors": [Sensor(), Sensor(mount=0.6), Sensor(mount=-0.6)]}
    except ImportError:
        pass  # the baseline build has no controllers
    for w in walls:
        for kw in cases.values():
            wc.batch_section(w, phi=np.array(PHIS), y0=-2.0, steps=10, parallel=False, **kw)
    print("ready " + ",".join(cases), flush=True)
    for line in sys.stdin:
        case, wall, steps = line.split()
        # CPU time of this thread (parallel=False runs here): on a loaded machine the wall
        # clock also counts the time the worker waits for a core.
        t = time.thread_time()
        wc.batch_section(wall, phi=np.array(PHIS), y0=-2.0, steps=int(steps), parallel=False, **cases[case])
        print(time.thread_time() - t, flush=True)
    return 0


class _Worker:
    def __init__(self, src: str, walls: list[str], ctl_file: Path):
        env = {**os.environ, "PYTHONPATH": src, "NUMBA_NUM_THREADS": "1", "BENCH_CTL_FILE": str(ctl_file)}
        self.proc = subprocess.Popen([sys.executable, str(HERE), "--serve", "--walls", ",".join(walls)],
                                     stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, env=env, cwd="/")
        line = self.proc.stdout.readline().strip()
        if not line.startswith("ready"):
            raise SystemExit(f"the worker for {src} failed to start")
        self.cases = line.split()[1].split(",")

    def time(self, case: str, wall: str, steps: int) -> float:
        self.proc.stdin.write(f"{case} {wall} {steps}\n")
        self.proc.stdin.flush()
        return float(self.proc.stdout.readline())

    def close(self):
        self.proc.stdin.close()
        self.proc.wait()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--baseline", required=False, help="src folder of the build before controllers")
    ap.add_argument("--steps", type=int, default=20000)
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--walls", default="square,sine")
    ap.add_argument("--serve", action="store_true", help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    walls = a.walls.split(",")
    if a.serve:
        return _serve(walls)
    import tempfile

    load0 = os.getloadavg()
    with tempfile.TemporaryDirectory() as tmp:
        ctl_file = Path(tmp) / "bench_ctl.py"
        ctl_file.write_text(CONTROLLERS)
        new = _Worker(str(SRC), walls, ctl_file)
        old = _Worker(a.baseline, walls, ctl_file) if a.baseline else None
        plan = [("new", "builtin"), ("new", "user"), ("new", "spec"), ("new", "three")]
        if old is not None:
            plan.insert(1, ("old", "builtin"))
        times = {(w, c, wall): [] for wall in walls for w, c in plan}
        for rep in range(a.repeats):
            order = plan if rep % 2 == 0 else plan[::-1]
            for wall in walls:
                for who, case in order:
                    worker = new if who == "new" else old
                    times[(who, case, wall)].append(worker.time(case, wall, a.steps))
        new.close()
        if old is not None:
            old.close()
    load1 = os.getloadavg()
    steps = a.steps * len(PHIS)
    print(f"{len(PHIS)} runs x {a.steps} steps, 1 core, CPU time, median of {a.repeats}; "
          f"load average before {load0[0]:.2f} {load0[1]:.2f} {load0[2]:.2f}, after {load1[0]:.2f} {load1[1]:.2f} "
          f"{load1[2]:.2f}")
    for wall in walls:
        med = {k[:2]: statistics.median(v) for k, v in times.items() if k[2] == wall}
        rate = {k: steps / t for k, t in med.items()}
        line = "  ".join(f"{w}/{c} {rate[(w, c)] / 1e6:.3f} M steps/s" for w, c in plan)
        print(f"{wall}: {line}")

        def paired(a, b):
            # The median of the repeat-by-repeat ratios: a change of load between repeats cancels.
            return statistics.median(x / y for x, y in zip(times[a + (wall,)], times[b + (wall,)]))

        if old is not None:
            print(f"  built-in linear, this build / baseline: {rate[('new', 'builtin')] / rate[('old', 'builtin')]:.3f}"
                  f" (paired {paired(('old', 'builtin'), ('new', 'builtin')):.3f})  (aim >= 0.97)")
        print(f"  user controller cost / built-in: {med[('new', 'user')] / med[('new', 'builtin')]:.3f}"
              f" (paired {paired(('new', 'user'), ('new', 'builtin')):.3f})  (aim <= 1.10)")
        print(f"  specialised user controller cost / built-in: {med[('new', 'spec')] / med[('new', 'builtin')]:.3f}"
              f" (paired {paired(('new', 'spec'), ('new', 'builtin')):.3f})  (aim <= 1.10)")
        print(f"  three sensors cost / one sensor: {med[('new', 'three')] / med[('new', 'user')]:.3f}"
              f" (paired {paired(('new', 'three'), ('new', 'user')):.3f})  (aim <= 3.3)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
