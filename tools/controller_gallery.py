"""Regenerate the gallery of behaviours in docs/controllers.md (figures in docs/images/controllers/).

For each behaviour of ``wallchaos.model.behaviours.BEHAVIOURS`` (and the linear law itself),
the bifurcation diagram over Φ on the square and sawtooth walls, beside the linear law's,
with the exact sensor, a noisy sensor and a delayed sensor; plus a table of where the
aperiodic columns start. Every diagram is ``wallchaos.measures.bifurcation`` (run_grid,
MODEL.md's protocol on a coarser grid; the sizes are the constants below).

    PYTHONPATH=src python tools/controller_gallery.py [--cache DIR] [--only NAME ...]
    PYTHONPATH=src python tools/controller_gallery.py --make-weights   # examples/controllers/neural_saturating.json

``--cache`` keeps each diagram as netCDF so the figures can be redrawn without rerunning.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import time
from pathlib import Path

import numpy as np
import xarray as xr

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "docs" / "images" / "controllers"
WEIGHTS = ROOT / "examples" / "controllers" / "neural_saturating.json"

PHI_COUNT = 128                # Φ_k = kπ/128
Y0 = (-1.0, -2.0, -3.0, -4.0, -5.0)   # five of the paper's nine initial heights
T_MAX = 3000.0                 # the paper's T: 30,000 steps at Δt = 0.1
NOISE = 0.05                   # σ of the noisy sensor (length units; r = 3, R = 4)
DELAY = 3                      # steps of the delayed sensor (τ = 0.3)
SEED = 1
WALLS = ("square", "sawtooth")
VARIANTS = ("exact", "noisy", "delayed")
DPI = 80


def make_weights(path: Path = WEIGHTS, hidden: int = 8, seed: int = 0) -> dict:
    """Fit eight tanh units to clip(e, −1.5, 1.5) on e ∈ [−4, 4]: random hidden layer, least-squares output."""
    rng = np.random.default_rng(seed)
    w1 = rng.uniform(0.3, 2.0, hidden) * rng.choice([-1.0, 1.0], hidden)
    b1 = rng.uniform(-2.0, 2.0, hidden)
    e = np.linspace(-4.0, 4.0, 801)
    target = np.clip(e, -1.5, 1.5)
    design = np.column_stack([np.tanh(np.outer(e, w1) + b1), np.ones_like(e)])
    coef, *_ = np.linalg.lstsq(design, target, rcond=None)
    weights = {"w1": w1.tolist(), "b1": b1.tolist(), "w2": coef[:-1].tolist(), "b2": float(coef[-1])}
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(weights, indent=1) + "\n")
    err = np.max(np.abs(design @ coef - target))
    print(f"wrote {path}: max |net − clip(e, ±1.5)| on [−4, 4] = {err:.3g}")
    return weights


def _sensors(name: str, variant: str, phi: float | None):
    from wallchaos.model.sensors import Sensor

    extra = {"exact": {}, "noisy": {"noise": NOISE}, "delayed": {"delay": DELAY}}[variant]
    if name == "braitenberg":  # left and right halves of the single sensor's sector
        return (Sensor(mount=phi / 2, phi=phi / 2, **extra), Sensor(mount=-phi / 2, phi=phi / 2, **extra))
    return None if variant == "exact" else (Sensor(**extra),)


def _law_params(name: str):
    if name == "neural":
        from wallchaos.model.behaviours import load_weights

        return load_weights(WEIGHTS)
    return None


def diagram(name: str, wall: str, variant: str) -> xr.Dataset:
    """One bifurcation diagram: ``bifurcation`` with the behaviour, its parameters, sensors and seed as a Brain."""
    from wallchaos.measures.bifurcation import bifurcation, measure_columns, phi_grid
    from wallchaos.model.brain import get_brain

    def brain(phi=None):
        return get_brain(name, law_params=_law_params(name), sensors=_sensors(name, variant, phi),
                         seed=SEED if variant == "noisy" else None)

    kw = dict(y0=list(Y0), t_max=T_MAX)
    if name != "braitenberg":
        return bifurcation(wall, phi_count=PHI_COUNT, law=brain(), **kw)
    # The Braitenberg sectors depend on Φ: one column at a time, measured together after.
    cols = [bifurcation(wall, phi=[phi], law=brain(phi), **kw) for phi in phi_grid(PHI_COUNT)]
    width = max(c.sizes["point"] for c in cols)
    keep = ["y", "y_back", "x_final", "late_drift"]
    cols = [c[keep].pad(point=(0, width - c.sizes["point"])) for c in cols]
    return measure_columns(xr.concat(cols, dim="phi"))


def onset(ds: xr.Dataset) -> dict:
    """Where chaos starts: the first Φ with a run classified chaotic (no period ≤ 64 within 0.05, 0–1 test K ≥ 0.5).

    ``measures.periods.classify`` on each run's forward y values after the transient. A
    noisy sensor makes every series irregular, so for it "chaotic" means irregular.
    """
    from wallchaos.measures.periods import BACKWARD, CHAOTIC, classify

    y, yb = ds["y"].values, ds["y_back"].values
    codes = np.array([[classify(y[i, j], y_back=yb[i, j]).code for j in range(y.shape[1])] for i in range(y.shape[0])])
    chaotic = (codes == CHAOTIC).any(axis=1)
    phi = ds["phi"].values
    return {"first_chaotic_phi_over_pi": round(float(phi[chaotic][0] / math.pi), 4) if chaotic.any() else math.nan,
            "chaotic_columns": int(chaotic.sum()), "backward_columns": int((codes == BACKWARD).any(axis=1).sum()),
            "columns": int(phi.size)}


def figure(name: str, panels: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from wallchaos.plots.chaos import plot_bifurcation

    cols = [("linear", "exact")] + ([] if name == "linear" else [(name, "exact")]) + [(name, "noisy"),
                                                                                       (name, "delayed")]
    fig, axes = plt.subplots(len(WALLS), len(cols), figsize=(3.2 * len(cols), 5.4), sharex=True, squeeze=False)
    for i, wall in enumerate(WALLS):
        for j, (law, variant) in enumerate(cols):
            ax = axes[i, j]
            plot_bifurcation(panels[(law, wall, variant)], ax=ax, size=1.0, alpha=0.35)
            extra = {"exact": "", "noisy": f", noise σ = {NOISE:g}", "delayed": f", sensor delay {DELAY}Δt"}[variant]
            ax.set_title(f"{law}{extra} — {wall}", fontsize=8)
            ax.tick_params(labelsize=7)
            ax.xaxis.label.set_size(7)
            ax.yaxis.label.set_size(7)
            if j:
                ax.set_ylabel("")
            if i < len(WALLS) - 1:
                ax.set_xlabel("")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=DPI)
    plt.close(fig)


def main(argv=None) -> int:
    from wallchaos.model.behaviours import BEHAVIOURS

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, default=OUT)
    ap.add_argument("--cache", type=Path, default=None, help="keep/reuse each diagram as netCDF here")
    ap.add_argument("--only", nargs="*", default=None, help="behaviours to draw (default: all, and linear)")
    ap.add_argument("--make-weights", action="store_true", help="(re)write the neural example weights and stop")
    a = ap.parse_args(argv)
    if a.make_weights:
        make_weights()
        return 0
    names = a.only or (["linear"] + list(BEHAVIOURS))
    rows = []
    panels = {}
    for name in dict.fromkeys(["linear"] + names):
        for wall in WALLS:
            for variant in VARIANTS:
                key = (name, wall, variant)
                cached = a.cache / f"{name}-{wall}-{variant}.nc" if a.cache else None
                t0 = time.perf_counter()
                if cached is not None and cached.exists():
                    ds = xr.load_dataset(cached)
                else:
                    ds = diagram(name, wall, variant)
                    if cached is not None:
                        cached.parent.mkdir(parents=True, exist_ok=True)
                        ds.to_netcdf(cached)
                panels[key] = ds
                rows.append({"law": name, "wall": wall, "sensor": variant, **onset(ds)})
                print(rows[-1], f"{time.perf_counter() - t0:.1f} s", flush=True)
    for name in names:
        figure(name, panels, a.out / f"{name}.png")
    with open(a.out / "summary.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    print(markdown(rows))
    return 0


def markdown(rows) -> str:
    """The summary as the table of docs/controllers.md: the first chaotic column's Φ/π (chaotic columns)."""
    head = [f"{w} {v}" for w in WALLS for v in VARIANTS]
    lines = ["| law | " + " | ".join(head) + " |", "| --- |" + " --- |" * len(head)]
    for name in dict.fromkeys(r["law"] for r in rows):
        cells = []
        for w in WALLS:
            for v in VARIANTS:
                r = next(r for r in rows if (r["law"], r["wall"], r["sensor"]) == (name, w, v))
                first = r["first_chaotic_phi_over_pi"]
                cells.append("none" if math.isnan(first) else f"{first:.3f} ({r['chaotic_columns']})")
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


if __name__ == "__main__":
    raise SystemExit(main())
