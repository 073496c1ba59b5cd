"""Figures of the chaos measures. Every function draws data it is given and computes nothing.

``plot_x(data, ax=None) -> Axes``: axes are made (on a new figure) only when none are
given. Matplotlib is imported when a function is called, so the package works without it.
"""

from __future__ import annotations

import math

import numpy as np

from wallchaos.measures.periods import CHAOTIC, REGIMES, regime_label

__all__ = ["REGIME_COLORS", "plot_bifurcation", "plot_regimes", "plot_exponents", "plot_regime_map",
           "plot_basins", "plot_attractor_clouds", "plot_lyapunov_settings", "plot_lyapunov_history",
           "plot_bifurcation_points", "plot_convergence"]

#: One colour per regime code.
#: Disputed runs (the 0–1 test and λ⊥ disagree) are magenta: neither chaotic red nor a regular colour.
REGIME_COLORS = {0: "#bbbbbb", 1: "#8c564b", 2: "#1f77b4", 3: "#2ca02c", 4: "#ff7f0e", 5: "#d62728", 6: "#000000",
                 7: "#e040fb"}

KIND_COLORS = {"period doubling": "#2ca02c", "period change": "#1f77b4", "attractor jump": "#9467bd",
               "regime change": "#d62728"}


def _ax(ax, **kw):
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots(**kw)
    return ax


def _phi_axis(ax, label=True):
    ticks = np.linspace(0, 1, 5)
    ax.set_xticks(ticks * math.pi)
    ax.set_xticklabels(["0", "π/4", "π/2", "3π/4", "π"])
    if label:
        ax.set_xlabel("Φ")


def plot_bifurcation(ds, ax=None, *, var: str = "y", backward: bool = True, size: float | None = None,
                     alpha: float = 0.3):
    """The bifurcation diagram of a grid with the ``section`` record: ``var`` ("y" or "theta") against Φ.

    Every initial state's post-transient forward section values are drawn as small,
    transparent, rasterised points; backward values (with ``backward``) in brown, so a
    robot that drives backwards stays visible. ``size`` (points²) defaults to 2 on grids
    of up to 128 Φ values and 0.3 on finer ones.
    """
    ax = _ax(ax, figsize=(8, 3))
    phi = ds["phi"].values
    if size is None:
        size = 2.0 if phi.size <= 128 else 0.3
    for name, color in ((var, "k"), (var + "_back", REGIME_COLORS[1])):
        if name not in ds or (name.endswith("_back") and not backward):
            continue
        vals = ds[name].transpose("phi", ...).values.reshape(phi.size, -1)
        xx = np.repeat(phi, vals.shape[1])
        yy = vals.ravel()
        ok = np.isfinite(yy)
        ax.scatter(xx[ok], yy[ok], s=size, c=color, alpha=alpha, linewidths=0, rasterized=True)
    ax.set_ylabel({"y": "y at x = kλ", "theta": "θ at x = kλ"}.get(var, var))
    ax.set_xlim(0, math.pi)
    _phi_axis(ax)
    return ax


def plot_regimes(ds, ax=None, *, legend: bool = True):
    """Regime of every (Φ, initial state) of a regime map, one colour per regime, y0 upwards.

    Disputed runs (the 0–1 test and λ⊥ disagree) have their own colour; the legend names
    each regime present with its count of runs."""
    from matplotlib.colors import BoundaryNorm, ListedColormap
    from matplotlib.patches import Patch

    ax = _ax(ax, figsize=(8, 1.6))
    phi = ds["phi"].values
    y0 = ds["y0"].values
    codes = ds["regime"].transpose("y0", "phi").values
    cmap = ListedColormap([REGIME_COLORS[c] for c in sorted(REGIMES)])
    norm = BoundaryNorm(np.arange(len(REGIMES) + 1) - 0.5, cmap.N)
    dphi = (phi[1] - phi[0]) if phi.size > 1 else 0.05
    edges = np.concatenate([phi - dphi / 2, [phi[-1] + dphi / 2]])
    ax.pcolormesh(edges, np.arange(y0.size + 1) - 0.5, codes, cmap=cmap, norm=norm, rasterized=True)
    ax.set_yticks(np.arange(y0.size))
    ax.set_yticklabels([f"{v:g}" for v in y0], fontsize=6)
    ax.set_ylabel("y0")
    ax.set_xlim(0, math.pi)
    _phi_axis(ax)
    if legend:
        present = sorted(set(np.unique(codes).tolist()))
        ax.legend(handles=[Patch(color=REGIME_COLORS[c], label=f"{REGIMES[c]} ({int((codes == c).sum())})")
                           for c in present], fontsize=6,
                  ncol=len(present), loc="upper left", bbox_to_anchor=(0, 1.45), frameon=False)
    return ax


def plot_exponents(ds, ax=None, *, var: str = "lyapunov_transverse", zero: float | None = None):
    """Largest exponent of every run against Φ, one point per initial state, with the zero line
    (and the band |λ| < ``zero`` read as zero, when given)."""
    ax = _ax(ax, figsize=(8, 2))
    phi = ds["phi"].values
    lam = ds[var].transpose("phi", ...).values.reshape(phi.size, -1)
    for j in range(lam.shape[1]):
        ax.plot(phi, lam[:, j], ".", ms=2, alpha=0.6, color="C0", rasterized=True)
    ax.axhline(0.0, color="k", lw=0.6)
    if zero:
        ax.axhspan(-zero, zero, color="0.85", lw=0)
    names = {"lyapunov": "λ (flow)", "lyapunov_transverse": "λ⊥", "lyapunov_map": "λ per crossing"}
    ax.set_ylabel(names.get(var, var) + (" [1/time]" if var != "lyapunov_map" else ""))
    ax.set_xlim(0, math.pi)
    _phi_axis(ax)
    return ax


def plot_regime_map(ds, axes=None, *, var: str = "y", exponent: str = "lyapunov_transverse", title: str = "",
                    zero: float | None = None):
    """Three panels sharing Φ: the bifurcation diagram, the regimes under it, the exponent under that.

    ``axes``: three Axes (top to bottom); a new figure is made when None. Returns them.
    """
    if axes is None:
        import matplotlib.pyplot as plt

        fig, axes = plt.subplots(3, 1, figsize=(8, 6.5), sharex=True, gridspec_kw={"height_ratios": [3, 1.2, 1.6]})
        fig.subplots_adjust(hspace=0.35)
    a0, a1, a2 = axes
    plot_bifurcation(ds, a0, var=var)
    plot_regimes(ds, a1)
    if exponent in ds:
        plot_exponents(ds, a2, var=exponent, zero=zero)
    for a in (a0, a1):
        a.set_xlabel("")
    if title:
        a0.set_title(title)
    return axes


def plot_basins(ds, ax=None, *, legend: bool = True):
    """Basins of attraction: the attractor each initial state (θ0, y0) reaches, one colour each
    (grey: left the wall), from :func:`~wallchaos.measures.basins.basins_of_attraction`."""
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Patch

    ax = _ax(ax, figsize=(5, 4))
    lab = ds["attractor"].transpose("y0", "theta0").values
    n_att = ds.sizes.get("attractor_id", 0)
    colors = ["#bbbbbb"] + [f"C{i % 10}" for i in range(n_att)]
    cmap = ListedColormap(colors)
    th, y0 = ds["theta0"].values, ds["y0"].values
    ax.pcolormesh(_edges(th), _edges(y0), lab + 1, cmap=cmap, vmin=-0.5, vmax=n_att + 0.5, rasterized=True)
    ax.set_xlabel("θ0 [rad]")
    ax.set_ylabel("y0")
    if legend:
        handles = [Patch(color=colors[i + 1], label=_attractor_label(ds, i)) for i in range(n_att)]
        if (lab < 0).any():
            handles.append(Patch(color=colors[0], label=f"left the wall ({(lab < 0).mean():.0%})"))
        ax.legend(handles=handles, fontsize=6, loc="upper left", bbox_to_anchor=(1.02, 1), frameon=False)
    return ax


def _attractor_label(ds, i) -> str:
    name = regime_label(ds["attractor_regime"].values[i], ds["attractor_period"].values[i])
    frac = float(ds["attractor_fraction"].values[i])
    return f"{i}: {name}, y≈{float(ds['attractor_y'].values[i]):.2f} ({frac:.0%})"


def plot_attractor_clouds(ds, ax=None):
    """The representative section cloud (θ, y) of every attractor of a basins result, in its basin's colour."""
    ax = _ax(ax, figsize=(4, 4))
    for i in range(ds.sizes.get("attractor_id", 0)):
        ax.scatter(ds["cloud_theta"].values[i], ds["cloud_y"].values[i], s=3, color=f"C{i % 10}", alpha=0.6,
                   linewidths=0, rasterized=True, label=str(i))
    ax.set_xlabel("θ at x = kλ")
    ax.set_ylabel("y at x = kλ")
    return ax


def plot_lyapunov_settings(table, ax=None, *, var: str = "lyapunov"):
    """Exponent against d0, one line per renormalisation interval (a settings table with dims d0, renorm)."""
    ax = _ax(ax, figsize=(4.5, 3))
    d0 = table["d0"].values
    for k, tau in enumerate(table["renorm"].values):
        ax.plot(d0, table[var].sel(renorm=tau).values, "o-", ms=3, label=f"Δt = {tau:g}", color=f"C{k}")
    ax.set_xscale("log")
    ax.set_xlabel("d0")
    ax.set_ylabel({"lyapunov": "λ (flow)", "lyapunov_transverse": "λ⊥"}.get(var, var) + " [1/time]")
    ax.legend(fontsize=7, frameon=False)
    return ax


def plot_lyapunov_history(t, flow, transverse=None, ax=None):
    """Running estimates of the exponent against the measured time (convergence)."""
    ax = _ax(ax, figsize=(5, 3))
    ax.plot(t, flow, lw=1, label="flow")
    if transverse is not None:
        ax.plot(t, transverse, lw=1, label="transverse")
    ax.axhline(0.0, color="k", lw=0.6)
    ax.set_xlabel("time after the transient")
    ax.set_ylabel("running λ [1/time]")
    ax.legend(fontsize=7, frameon=False)
    return ax


def plot_bifurcation_points(result, ax=None, *, y0_index: int = 0):
    """The coarse scan's period along Φ (steps) with the located points as vertical lines
    coloured by type; border collisions dashed."""
    ax = _ax(ax, figsize=(8, 2.5))
    phi = result.scan_phi
    per = result.scan_period[y0_index].astype(float)
    reg = result.scan_regime[y0_index]
    per[per == 0] = np.nan
    ax.step(phi, per, where="mid", color="k", lw=0.8)
    chaos = reg == CHAOTIC
    ax.plot(phi[chaos], np.full(chaos.sum(), 0.5), "s", ms=2, color=REGIME_COLORS[CHAOTIC], label="chaotic")
    y = result.scan_y0[y0_index]
    seen = set()
    for p in result.points:
        if p.y0 != y:
            continue
        label = p.kind if p.kind not in seen else None
        seen.add(p.kind)
        ax.axvline(p.phi, color=KIND_COLORS[p.kind], lw=0.8, ls="--" if p.border_collision else "-", label=label)
    ax.set_yscale("log", base=2)
    ax.set_ylabel("period")
    ax.set_xlim(0, math.pi)
    _phi_axis(ax)
    ax.legend(fontsize=6, frameon=False, ncol=5, loc="upper left")
    return ax


#: |λ⊥| beyond which :func:`plot_convergence` draws an exponent at the edge (1/time).
LAMBDA_CLIP = 1.0

#: Line style and marker of each integration method in :func:`plot_convergence`.
METHOD_STYLE = {"rk4": ("--", "s"), "events": ("-", "o")}


def plot_convergence(ds, ax=None, *, var: str = "spread"):
    """A Δt → 0 table (:func:`~wallchaos.measures.convergence.flow_convergence`): ``var``
    against Δt, one colour per case, the fixed step dashed (squares), events solid (circles).
    ``spread`` and ``residual`` are drawn log-log; ``lambda_t`` on a linear scale, values
    beyond ±``lambda_clip`` drawn at the edge as open triangles (so that one outlier does
    not flatten the rest)."""
    ax = _ax(ax, figsize=(5, 3.5))
    dts = ds["dt"].values
    clip = LAMBDA_CLIP if var == "lambda_t" else math.inf
    for c, case in enumerate(ds["case"].values):
        for method in ds["method"].values:
            ls, mk = METHOD_STYLE.get(str(method), (":", "^"))
            vals = ds[var].sel({"case": case, "method": method}).values  # not sel(method=): a keyword of sel
            color = f"C{c % 10}"
            ax.plot(dts, np.clip(vals, -clip, clip), ls=ls, marker=mk, ms=3, lw=1, color=color,
                    label=f"{case}, {method}")
            out = np.abs(vals) > clip
            if out.any():
                ax.plot(dts[out], np.sign(vals[out]) * clip, ls="none", marker="^" if vals[out][0] > 0 else "v",
                        ms=7, mfc="none", color=color)
    ax.set_xscale("log", base=2)
    ax.set_xticks(dts, [f"{d:g}" for d in dts])
    ax.minorticks_off()
    if var in ("spread", "residual"):
        ax.set_yscale("log")
    else:
        ax.axhline(0.0, color="k", lw=0.6)
    ax.set_xlabel("Δt")
    ax.set_ylabel({"spread": "section spread (max − min y)", "residual": "periodicity residual",
                   "lambda_t": "λ⊥ [1/time]"}.get(var, var))
    return ax


def _edges(v):
    v = np.asarray(v, dtype=float)
    if v.size == 1:
        return np.array([v[0] - 0.5, v[0] + 0.5])
    mid = 0.5 * (v[1:] + v[:-1])
    return np.concatenate([[2 * v[0] - mid[0]], mid, [2 * v[-1] - mid[-1]]])
