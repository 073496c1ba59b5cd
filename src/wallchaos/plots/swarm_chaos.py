"""Plots of the swarm's chaos: exponents against density, regime maps, finite-time exponents, order.

Every function takes ``ax=None`` and returns the Axes; it draws what it is given and
computes nothing beyond reshaping.
"""

from __future__ import annotations

import numpy as np

from wallchaos.plots.orbits import _axes

__all__ = ["plot_exponent_scan", "plot_swarm_map", "plot_finite_time", "plot_order_series", "plot_share"]


def plot_exponent_scan(x, mean, low, high, ax=None, *, lone=None, label="swarm", color="C0", xlabel="density"):
    """Exponent means with their intervals against ``x``; ``lone`` = (mean, low, high) drawn as a band."""
    ax = _axes(ax)
    x = np.asarray(x, float)
    ax.errorbar(x, mean, yerr=[np.asarray(mean) - low, np.asarray(high) - mean], fmt="o-", color=color,
                capsize=3, label=label)
    if lone is not None:
        m, lo, hi = lone
        ax.axhspan(lo, hi, color="0.6", alpha=0.35, lw=0)
        ax.axhline(m, color="0.3", lw=1, ls="--", label="lone robot (95 % interval)")
    ax.axhline(0, color="k", lw=0.5)
    ax.set_xlabel(xlabel)
    ax.set_ylabel("largest Lyapunov exponent (1/time)")
    ax.legend(fontsize=8)
    return ax


def plot_swarm_map(phi, y, values, ax=None, *, ylabel="robots per period", cmap="magma", vmin=None, vmax=None,
                   colorbar_label="swarm exponent (1/time)"):
    """A map of ``values`` (len(y) × len(phi)) over Φ (in units of π) and ``y``, one row per y value
    (rows of equal height, labelled with the values: densities and spreads are not evenly spaced)."""
    ax = _axes(ax)
    phi = np.asarray(phi, float) / np.pi
    y = np.asarray(y, float)
    rows = np.arange(y.size + 1) - 0.5
    mesh = ax.pcolormesh(_edges(phi), rows, np.asarray(values), cmap=cmap, vmin=vmin, vmax=vmax, shading="flat")
    ax.set_yticks(np.arange(y.size), [f"{q:g}" for q in y])
    ax.figure.colorbar(mesh, ax=ax, label=colorbar_label)
    ax.set_xlabel("Φ / π")
    ax.set_ylabel(ylabel)
    return ax


def _edges(c):
    if c.size == 1:
        return np.array([c[0] - 0.5, c[0] + 0.5])
    mid = (c[1:] + c[:-1]) / 2
    return np.concatenate([[c[0] - (mid[0] - c[0])], mid, [c[-1] + (c[-1] - mid[-1])]])


def plot_finite_time(samples: dict, ax=None, *, bins=40):
    """Histograms (densities) of finite-time exponents, one per entry of ``samples`` (label -> values)."""
    ax = _axes(ax)
    allv = np.concatenate([np.ravel(v) for v in samples.values()])
    edges = np.linspace(np.nanmin(allv), np.nanmax(allv), bins + 1)
    for k, v in samples.items():
        ax.hist(np.ravel(v), bins=edges, density=True, histtype="step", lw=1.5, label=k)
    ax.axvline(0, color="k", lw=0.5)
    ax.set_xlabel("finite-time exponent (1/time)")
    ax.set_ylabel("density")
    ax.legend(fontsize=8)
    return ax


def plot_order_series(t, series: dict, ax=None):
    """Order parameters over time (label -> values on ``t``)."""
    ax = _axes(ax)
    for k, v in series.items():
        ax.plot(t, v, lw=1, label=k)
    ax.set_xlabel("t")
    ax.legend(fontsize=7, ncol=2)
    return ax


def plot_share(share, ax=None, *, label=None, offset: float = 0.0, width: float = 0.8, even: bool = True):
    """Each robot's mean weight of the separation vector (bars, shifted by ``offset`` to set several side by side)."""
    ax = _axes(ax)
    share = np.asarray(share, float)
    ax.bar(np.arange(share.size) + offset, share, width=width, label=label)
    if even:
        ax.axhline(1.0 / share.size, color="k", lw=0.7, ls=":", label="even share 1/n")
    ax.set_xlabel("robot")
    ax.set_ylabel("weight of the separation")
    ax.legend(fontsize=8)
    return ax
