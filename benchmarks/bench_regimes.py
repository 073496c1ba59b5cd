"""Cost of a regime map, against the plain bifurcation diagram of the same grid, in one run.

    python benchmarks/bench_regimes.py [--wall square] [--n-phi 32] [--target 512] [--t-max 3000]
                                       [--repeats 3] [--json FILE]

The regime map is MODEL.md's protocol -- Φ_k = kπ/N, the nine initial states y0 = −1 …
−5, T = 3000 (30 000 RK4 steps) -- with the ``section``, ``regime`` and ``lyapunov``
records of ``run_grid``. It is timed on ``--n-phi`` values of Φ (every run costs about
the same, so the time is linear in the number of runs) and extrapolated to ``--target``
values; the target is 512 values in under 5 minutes. Pass ``--n-phi 512`` to measure it
directly. Measured in the same run, on the same grid:

- baseline: the bifurcation diagram alone (``records=("section",)``);
- regimes only: ``("section", "regime")`` -- the classification's own cost;
- regime map: ``("section", "regime", "lyapunov")`` -- what ``wallchaos regimes`` computes.

Compilation (or loading from numba's cache) is timed separately on a first tiny map;
every timed figure is the median of ``--repeats`` repeats, interleaved (baseline, regimes,
map, baseline, …) so that a drifting load on a shared machine hits all three alike.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from pathlib import Path

import numba
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_kernel import _cpu_name, _median_time  # noqa: E402  (the kernel benchmark's timing helpers)

from wallchaos.measures.bifurcation import phi_grid as paper_phi  # noqa: E402
from wallchaos.model.params import PAPER_Y0  # noqa: E402
from wallchaos.sweep import run_grid  # noqa: E402

TARGET_SECONDS = 300.0


def bench(wall: str, n_phi: int, target: int, t_max: float, repeats: int) -> dict:
    # The measured grid: every (target/n_phi)-th value of the target grid, so the runs
    # sample the whole Φ range (their cost depends on Φ through the sensor's work).
    full = paper_phi(target)
    phis = full[np.linspace(0, target - 1, min(n_phi, target)).round().astype(int)]
    axes = {"phi": phis, "y0": list(PAPER_Y0)}
    n_runs = phis.size * len(PAPER_Y0)
    steps = int(round(t_max / 0.1))

    t = time.perf_counter()
    run_grid(wall, axes={"phi": phis[:2], "y0": [-2.0]}, t_max=20, records=("section", "regime", "lyapunov"))
    first_call = time.perf_counter() - t

    variants = {"base": ("section",), "regimes": ("section", "regime"), "map": ("section", "regime", "lyapunov")}
    times = {k: [] for k in variants}
    # Interleaved repeats: on a shared machine the load drifts, and the ratios should
    # compare runs made under the same load.
    for _ in range(repeats):
        for k, records in variants.items():
            times[k].append(_median_time(lambda: run_grid(wall, axes=axes, t_max=t_max, records=records), 1))
    base, regimes, full_map = (statistics.median(times[k]) for k in variants)
    scale = target * len(PAPER_Y0) / n_runs
    return dict(wall=wall, n_phi=int(phis.size), target_n_phi=target, y0=len(PAPER_Y0), t_max=t_max, steps=steps,
                runs=n_runs, first_call_s=first_call, bifurcation_s=base, regimes_only_s=regimes,
                regime_map_s=full_map, ratio_regime_map_to_bifurcation=full_map / base,
                ratio_regimes_only_to_bifurcation=regimes / base,
                regime_map_steps_per_s=n_runs * steps * 4 / full_map,
                extrapolated_target_s=full_map * scale, extrapolated_bifurcation_s=base * scale)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--wall", default="square")
    ap.add_argument("--n-phi", type=int, default=32, help="Φ values measured")
    ap.add_argument("--target", type=int, default=512, help="Φ values the time is extrapolated to")
    ap.add_argument("--t-max", type=float, default=3000.0)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--json", default=None, help="also write the results here")
    a = ap.parse_args(argv)
    if a.n_phi < 2 or a.target < a.n_phi or a.repeats < 1 or not a.t_max > 0:
        ap.error("need 2 <= --n-phi <= --target, --repeats >= 1 and --t-max > 0")
    print(f"machine: {_cpu_name()}, {os.cpu_count()} CPUs, numba {numba.__version__} with "
          f"{numba.get_num_threads()} threads, Python {sys.version.split()[0]}")
    r = bench(a.wall, a.n_phi, a.target, a.t_max, a.repeats)
    print(f"{r['wall']} wall, {r['n_phi']} Φ values x {r['y0']} initial states = {r['runs']} runs of {r['steps']} steps"
          f" (first call, compilation or cache load: {r['first_call_s']:.1f} s)")
    print(f"  bifurcation diagram (baseline): {r['bifurcation_s']:8.1f} s")
    print(f"  + regime record:                {r['regimes_only_s']:8.1f} s  ({r['ratio_regimes_only_to_bifurcation']:.2f}x)")
    print(f"  + lyapunov record (regime map): {r['regime_map_s']:8.1f} s  ({r['ratio_regime_map_to_bifurcation']:.2f}x;"
          f" {r['regime_map_steps_per_s'] / 1e6:.2f} M RK4 steps/s: section run, reference and two copies)")
    verdict = "within" if r["extrapolated_target_s"] < TARGET_SECONDS else "OVER"
    how = "measured" if r["n_phi"] == r["target_n_phi"] else "extrapolated linearly from the runs measured"
    print(f"  {r['target_n_phi']} Φ values x {r['y0']} states: {r['extrapolated_target_s']:.0f} s ({how}), "
          f"{verdict} the {TARGET_SECONDS:.0f} s target; bifurcation diagram alone {r['extrapolated_bifurcation_s']:.0f} s")
    if a.json:
        Path(a.json).write_text(json.dumps(r, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
