"""Figures of a hybrid record: the run animated (real robots marked), latency and staleness over time.

Plot functions take ``ax=None`` and return the Axes; they compute nothing beyond unit
conversions of the record's own numbers.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from wallchaos.hybrid.core import LIVE, LOST, STALE
from wallchaos.plots.animation import render_frames
from wallchaos.plots.swarm import plot_swarm_frame

__all__ = [
    "as_swarm",
    "plot_hybrid_frame",
    "plot_latency",
    "plot_staleness",
    "write_hybrid_animation",
    "write_timing_figure",
]

_REAL = "#2ca02c"
_STATUS_COLOUR = {STALE: "#ff7f0e", LOST: "#d62728"}


def _axes(ax):
    if ax is None:
        import matplotlib.pyplot as plt

        ax = plt.figure().add_subplot()
    return ax


def as_swarm(ds: xr.Dataset) -> xr.Dataset:
    """The record in the shape of a swarm result (``t``, per-robot R, Φ, ρ) for the swarm's frame drawing."""
    n = ds.sizes["robot"]
    per = {k: ("robot", np.full(n, float(ds.attrs[f"robot_{src}"]))) for k, src in
           (("R", "R"), ("phi", "phi"), ("radius", "radius"))}
    out = ds[["x", "y", "theta", "seen", "overlaps"]].assign(per).swap_dims({"tick": "t"})
    out.attrs = dict(ds.attrs)
    return out


def plot_hybrid_frame(ds: xr.Dataset, i: int, ax=None, *, sectors: bool = True, data=None):
    """Tick ``i``: the swarm frame, real robots ringed green with their id (orange when stale, red when lost)."""
    from matplotlib.patches import Circle

    ax = plot_swarm_frame(as_swarm(ds) if data is None else data, i, ax=_axes(ax), sectors=sectors)
    L = float(ds.attrs.get("ring_length", 0.0))
    real = np.flatnonzero(ds["is_real"].values == 1)
    rho = max(float(ds.attrs["robot_radius"]), 0.04)
    st = ds["status"].values[i]
    for j in real:
        x = float(ds["x"].values[i, j])
        x = x % L if L > 0 else x
        y = float(ds["y"].values[i, j])
        colour = _STATUS_COLOUR.get(int(st[j]), _REAL)
        ax.add_patch(Circle((x, y), rho * 2.2, fill=False, lw=1.6, ec=colour))
        ax.annotate(str(ds["robot_id"].values[j]), (x, y), xytext=(0, 9), textcoords="offset points",
                    ha="center", fontsize=7, color=colour)
    ax.set_title(ax.get_title() + f"\nreal robots ringed: green live, orange stale, red lost ({ds.attrs['mode']})",
                 fontsize=8)
    return ax


def write_hybrid_animation(ds: xr.Dataset, path, *, fps: float = 20.0, stride: int = 1, dpi: int = 80,
                           width: float = 10.0, height: float = 4.0):
    """Render a hybrid record (every ``stride``-th tick) to ``.gif`` or ``.mp4``."""
    data = as_swarm(ds)
    return render_frames(lambda ax, i: plot_hybrid_frame(ds, i, ax=ax, data=data), ds.sizes["tick"], path,
                         fps=fps, stride=stride, dpi=dpi, width=width, height=height)


def _real_rows(ds):
    return np.flatnonzero(ds["is_real"].values == 1)


def plot_latency(ds: xr.Dataset, ax=None):
    """Each real robot's pose round trip (clock published → pose received, ms) at every tick it was live."""
    ax = _axes(ax)
    t = ds["t"].values
    for j in _real_rows(ds):
        ax.plot(t, ds["latency"].values[:, j] * 1e3, ".", ms=3, label=str(ds["robot_id"].values[j]))
    ax.set_xlabel("simulated time t [s]")
    ax.set_ylabel("round trip [ms]")
    ax.set_title(f"pose latency ({ds.attrs['mode']}); gaps: no fresh pose", fontsize=9)
    if len(_real_rows(ds)) <= 10:
        ax.legend(fontsize=7, markerscale=2)
    return ax


def plot_staleness(ds: xr.Dataset, ax=None):
    """Each real robot's pose age when its tick used it (ms), stale ticks orange and lost ones red."""
    ax = _axes(ax)
    t = ds["t"].values
    st = ds["status"].values
    for j in _real_rows(ds):
        ax.plot(t, ds["age"].values[:, j] * 1e3, lw=1, label=str(ds["robot_id"].values[j]))
        for code, colour in _STATUS_COLOUR.items():
            sel = st[:, j] == code
            if sel.any():
                ax.plot(t[sel], ds["age"].values[sel, j] * 1e3, "o", ms=3, color=colour)
    ax.set_xlabel("simulated time t [s]")
    ax.set_ylabel("age of latest pose [ms]")
    live = int((st == LIVE).sum())
    ax.set_title(f"staleness: {live} live, {int((st == STALE).sum())} stale, {int((st == LOST).sum())} lost "
                 "robot-ticks (orange stale, red lost)", fontsize=9)
    return ax


def write_timing_figure(ds: xr.Dataset, path, *, dpi: int = 100):
    """Latency over staleness, one PNG (or any suffix matplotlib writes), atomically."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from wallchaos.io import atomic_path

    fig = Figure(figsize=(8, 5.5), dpi=dpi, layout="constrained")
    FigureCanvasAgg(fig)
    a, b = fig.subplots(2, 1, sharex=True)
    plot_latency(ds, a)
    plot_staleness(ds, b)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format=str(path).rsplit(".", 1)[-1])
    return path
