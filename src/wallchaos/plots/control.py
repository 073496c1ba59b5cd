"""Chaos control figures: the section over crossings with control switched on, and the effort."""

from __future__ import annotations

import numpy as np

__all__ = ["plot_capture", "plot_effort"]


def _axes(ax):
    if ax is None:
        import matplotlib.pyplot as plt

        ax = plt.figure().subplots()
    return ax


def plot_capture(ds, start: int, *, var: str = "y", ax=None):
    """Section ``var`` of one start over its forward crossings, z* dashed, switch-on and capture marked."""
    ax = _axes(ax)
    v = ds[var].values[start]
    n = np.arange(v.size)
    ax.plot(n, v, ".", ms=2.5, color="C0")
    ax.axhline(ds.attrs["fixed_y" if var == "y" else "fixed_theta"], ls="--", lw=0.8, color="k", label="z* (fixed point)")
    on = ds.attrs.get("switch_on", 0)
    if on:
        ax.axvline(on, color="C2", lw=1, label="control on")
    c = int(ds["crossings_to_capture"].values[start])
    if c >= 0:
        ax.axvline(c, color="C3", lw=1, ls=":", label=f"captured ({c})")
    ax.set_xlabel("forward crossing n")
    ax.set_ylabel(f"{var} at the section")
    ax.legend(fontsize=7, loc="best")
    return ax


def plot_effort(ds, start: int, *, ax=None, label=None, color="C1", bound: bool = True):
    """|δp| set at each forward crossing of one start (log scale; zeros where control was off)."""
    ax = _axes(ax)
    e = ds["effort"].values[start]
    n = np.arange(e.size)
    pos = e > 0
    ax.semilogy(n[pos], e[pos], ".", ms=2.5, color=color, label=label)
    if bound:
        ax.axhline(ds.attrs["delta_max"], ls="--", lw=0.8, color="k", label="bound max_change·p")
    ax.set_xlabel("forward crossing n")
    ax.set_ylabel(f"|δ{ds.attrs['param']}|")
    ax.legend(fontsize=7, loc="best")
    return ax
