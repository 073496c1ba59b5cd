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

PHI_COUNT = 96                 # Φ_k = kπ/96
Y0 = (-1.0, -3.0, -5.0)        # three of the paper's nine initial heights
T_MAX = 2000.0                 # 20,000 steps at Δt = 0.1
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


def _sections_diagram(wall, phis, *, y0, t_max, law, law_params=None, sensors=None, seed=None) -> xr.Dataset:
    """The diagram of :func:`wallchaos.measures.bifurcation` built from ``batch_section``.

    For a controller while ``run_grid`` (hence ``bifurcation``) takes only the numbered
    laws: the same runs, the same transient rule (``transient_drop``), the same measures
    (``measure_columns``). ``late_drift`` is left NaN (it is a sweep record).
    """
    from wallchaos.integrate.rk4 import batch_section
    from wallchaos.measures.bifurcation import measure_columns
    from wallchaos.model.params import DEFAULTS, TRANSIENT
    from wallchaos.sweep.grid import transient_drop

    y0 = np.asarray(y0, dtype=np.float64)
    sec = batch_section(wall, phi=np.asarray(phis), y0=y0, outer=True, t_max=t_max, law=law, law_params=law_params,
                        sensors=sensors, seed=seed)
    first, count = sec["first"].values.ravel(), sec["count"].values.ravel()
    ys, direction = sec["y"].values, sec["direction"].values
    kept = {+1: [], -1: []}
    for j in range(first.size):
        for d in (+1, -1):
            v = ys[first[j]:first[j] + count[j]][direction[first[j]:first[j] + count[j]] == d]
            kept[d].append(v[transient_drop(v.size, TRANSIENT):])
    width = max(1, max(v.size for vs in kept.values() for v in vs))

    def grid(vs):
        out = np.full((len(vs), width), np.nan)
        for j, v in enumerate(vs):
            out[j, width - v.size:] = v
        return out.reshape(len(phis), y0.size, width)

    shape = (len(phis), y0.size)
    steps = int(round(t_max / DEFAULTS["dt"]))
    ds = xr.Dataset({"y": (("phi", "y0", "point"), grid(kept[+1])), "y_back": (("phi", "y0", "point"), grid(kept[-1])),
                     "x_final": (("phi", "y0"), sec["x_final"].values.reshape(shape)),
                     "late_drift": (("phi", "y0"), np.full(shape, np.nan))},
                    coords={"phi": np.asarray(phis), "y0": y0},
                    attrs=dict(value="y", direction="forward", steps=steps, dt=DEFAULTS["dt"], x0=DEFAULTS["x0"]))
    return measure_columns(ds)


def diagram(name: str, wall: str, variant: str) -> xr.Dataset:
    from wallchaos.measures.bifurcation import phi_grid

    phis = phi_grid(PHI_COUNT)
    kw = dict(y0=list(Y0), t_max=T_MAX, law=name, law_params=_law_params(name), seed=SEED if variant == "noisy" else None)
    if name != "braitenberg":
        return _sections_diagram(wall, phis, sensors=_sensors(name, variant, None), **kw)
    # The Braitenberg sectors depend on Φ: one column at a time.
    cols = [_sections_diagram(wall, [phi], sensors=_sensors(name, variant, phi), **kw) for phi in phis]
    width = max(c.sizes["point"] for c in cols)
    cols = [c.pad(point=(width - c.sizes["point"], 0)) for c in cols]
    return measure_columns(xr.concat([c[["y", "y_back", "x_final", "late_drift"]] for c in cols], dim="phi"))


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
    return {"chaos_from_phi_over_pi": round(float(phi[chaotic][0] / math.pi), 4) if chaotic.any() else math.nan,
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
                rows.append({"law": name, "wall": wall, "sensor": variant, **onset(ds),
                             "seconds": round(time.perf_counter() - t0, 1)})
                print(rows[-1], flush=True)
    for name in names:
        figure(name, panels, a.out / f"{name}.png")
    with open(a.out / "summary.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
