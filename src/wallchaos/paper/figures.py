"""Whole figures: layout, captions, atomic saving, and redrawing from saved data.

A *composer* turns one Dataset into a matplotlib Figure by calling the plot functions of
:mod:`wallchaos.plots` on its axes. :func:`save` writes the data (netCDF) and then the
figure (PNG, SVG or PDF), each atomically, and records in the data which composer drew it,
with which options and caption, so :func:`redraw` rebuilds the figure from the file alone.
"""

from __future__ import annotations

import json
import textwrap
from pathlib import Path
from typing import Callable

import xarray as xr

from wallchaos import plots
from wallchaos.plots import chaos as chaos_plots
from wallchaos.io import atomic_path, write_dataset
from wallchaos.model.params import ParameterError, format_phi

__all__ = ["COMPOSERS", "compose", "save", "save_figure", "redraw", "describe_run", "FIGURE_SUFFIXES",
           "new_figure", "require_matplotlib"]

FIGURE_SUFFIXES = (".png", ".svg", ".pdf")

#: PNG resolution (dots per inch).
DPI = 150


def require_matplotlib() -> None:
    """Fail before any work (ModuleNotFoundError naming matplotlib) when figures cannot be drawn."""
    import matplotlib.figure  # noqa: F401


def new_figure(width: float, height: float, *, layout: str | None = "constrained"):
    """A bare matplotlib Figure (not pyplot): no backend is chosen, nothing global is kept,
    nothing is shown; saving goes through its own Agg canvas."""
    from matplotlib.figure import Figure

    return Figure(figsize=(width, height), layout=layout)


def describe_run(attrs: dict, skip=()) -> str:
    """The parameters of a result, in the paper's notation, for a caption."""
    parts = []
    wall = attrs.get("wall")
    if wall is not None:
        shape = []
        if "wall_amplitude" in attrs:
            shape.append(f"A = {attrs['wall_amplitude']:g}")
        if "wavelength" in attrs:
            shape.append(f"λ = {attrs['wavelength']:g}")
        parts.append(f"{wall} wall" + (f" ({', '.join(shape)})" if shape else ""))
    if "phi" in attrs and "phi" not in skip:
        parts.append(f"Φ = {format_phi(float(attrs['phi']))}")
    for key, sym in (("R", "R"), ("r", "r"), ("alpha", "α"), ("v", "v"), ("dt", "Δt")):
        if key in attrs and key not in skip:
            parts.append(f"{sym} = {float(attrs[key]):g}")
    start = [f"{sym} = {float(attrs[k]):g}" for k, sym in (("x0", "x0"), ("y0", "y0"), ("theta0", "θ0"))
             if k in attrs and k not in skip]
    if start:
        parts.append("start " + ", ".join(start))
    if "t_max" in attrs:
        parts.append(f"T = {float(attrs['t_max']):g}")
    if attrs.get("transient"):
        parts.append(f"first {100 * float(attrs['transient']):g} % discarded as transient")
    law = attrs.get("control_law")
    if law and law != "linear":
        parts.append(f"control law {law}")
    return ", ".join(parts)


def _caption(fig, text: str | None) -> None:
    if not text:
        return
    width = int(fig.get_figwidth() * 15)
    # Below the axes; bbox_inches="tight" at save time grows the canvas to hold it.
    fig.text(0.0, -0.01, textwrap.fill(text, width), ha="left", va="top", fontsize=8, wrap=False)


# --- composers ----------------------------------------------------------------------------


def _walls(ds, **_):
    names = [str(w) for w in ds["wall"].values]
    fig = new_figure(7.5, 1.5 * len(names) + 0.5)
    axes = fig.subplots(len(names), 1, sharex=True, squeeze=False)[:, 0]
    for ax, name in zip(axes, names):
        plots.plot_wall(ds, ax=ax, wall=name)
    return fig


def _trajectory(ds, kinds=plots.TRAJECTORY_KINDS, mod=True, **_):
    kinds = list(kinds)
    for k in kinds:
        if k not in plots.TRAJECTORY_KINDS:
            raise ParameterError(f"kind must be one of {', '.join(plots.TRAJECTORY_KINDS)}, got {k!r}")
    fig = new_figure(5.2 * len(kinds) if len(kinds) > 1 else 7.5, 4.2)
    axes = fig.subplots(1, len(kinds), squeeze=False)[0]
    for ax, k in zip(axes, kinds):
        plots.plot_trajectory(ds, ax=ax, kind=k, mod=mod)
        ax.set_title({"xy": "x–y", "x_theta": "x–θ", "y_theta": "y–θ", "t_x": "x against t"}[k], loc="left",
                     fontsize=10)
    return fig


def _path_and_section(ds, mod=True, **_):
    fig = new_figure(11.0, 4.2)
    a, b = fig.subplots(1, 2, width_ratios=[1.2, 1])
    plots.plot_trajectory(ds, ax=a, kind="xy", mod=mod)
    a.set_title("(a) path", loc="left", fontsize=10)
    plots.plot_section_series(ds, ax=b)
    b.set_title("(b) y at each crossing of x = kλ", loc="left", fontsize=10)
    return fig


def _backward_path(ds, last=400, **_):
    fig = new_figure(15.0, 4.5)
    a, b, c = fig.subplots(1, 3, width_ratios=[1.3, 1, 1])
    plots.plot_trajectory(ds, ax=a, kind="xy", mod=True)
    a.set_title("(a) path, x mod λ", loc="left", fontsize=10)
    plots.plot_trajectory(ds, ax=b, kind="t_x")
    b.set_title("(b) x against t", loc="left", fontsize=10)
    tail = ds.isel(t=slice(-int(last) - 1, None))
    plots.plot_trajectory(tail, ax=c, kind="xy", mod=False, fit_path=True)
    c.set_aspect("equal", adjustable="box")
    span = float(tail["t"].values[-1] - tail["t"].values[0])
    c.set_title(f"(c) the last {span:g} time units, x not reduced", loc="left", fontsize=10)
    return fig


def _r_sweep(ds, mod=True, panels=False, **_):
    if not panels:
        fig = new_figure(7.5, 4.5)
        plots.plot_r_sweep(ds, ax=fig.subplots(), mod=mod)
        return fig
    n = ds.sizes["r"]
    fig = new_figure(5.0 * n, 4.5)
    axes = fig.subplots(1, n, squeeze=False)[0]
    for i, ax in enumerate(axes):
        plots.plot_r_sweep(ds.isel(r=[i]), ax=ax, mod=mod, fit_path=True)
        ax.set_title(f"r = {float(ds['r'].values[i]):g}", loc="left", fontsize=10)
    return fig


def _cobweb(ds, **_):
    fig = new_figure(6.0, 5.5)
    plots.plot_cobweb(ds, ax=fig.subplots())
    return fig


def _bifurcation(ds, color_by_y0=False, **_):
    fig = new_figure(11.0, 7.0)
    main, motion = fig.subplots(2, 1, sharex=True, height_ratios=[4, 1])
    plots.plot_bifurcation(ds, ax=main, color_by_y0=color_by_y0, mark_runs=False, colorbar=[main, motion])
    main.set_xlabel("")
    plots.plot_run_motion(ds, ax=motion)
    return fig


def _panel_label(ds, i, letters="abcdefgh"):
    return f"({letters[i]}) Φ = {format_phi(float(ds['phi'].values[i]))}"


def _poincare(ds, **_):
    n = ds.sizes["phi"]
    fig = new_figure(6.0 * n, 5.0)
    axes = fig.subplots(1, n, squeeze=False)[0]
    for i, ax in enumerate(axes):
        plots.plot_poincare(ds.isel(phi=i), ax=ax)
        ax.set_title(_panel_label(ds, i), loc="left", fontsize=10)
    return fig


def _attractors(ds, color_by="group", **_):
    n = ds.sizes["phi"]
    fig = new_figure(6.0 * n, 5.5)
    for i in range(n):
        ax = fig.add_subplot(1, n, i + 1, projection="3d")
        plots.plot_attractors_3d(ds.isel(phi=i), ax=ax, color_by=color_by)
        ax.set_title(_panel_label(ds, i) + f": {int(ds['n_groups'].values[i])} attractor group(s)", loc="left",
                     fontsize=10)
    return fig


def _convergence(ds, **_):
    fig = new_figure(9, 3.6)
    a0, a1 = fig.subplots(1, 2)
    chaos_plots.plot_convergence(ds, a0, var="spread")
    chaos_plots.plot_convergence(ds, a1, var="lambda_t")
    a0.set_title("section spread: events solid, fixed step dashed", fontsize=8)
    a1.set_title("λ⊥ (two-trajectory, the run's own method)", fontsize=8)
    a1.legend(fontsize=5, frameon=False, ncol=2, loc="best")
    return fig


COMPOSERS: dict[str, Callable] = {
    "walls": _walls,
    "trajectory": _trajectory,
    "path_and_section": _path_and_section,
    "backward_path": _backward_path,
    "r_sweep": _r_sweep,
    "cobweb": _cobweb,
    "bifurcation": _bifurcation,
    "poincare": _poincare,
    "attractors_3d": _attractors,
    "convergence": _convergence,
}


def compose(ds: xr.Dataset, figure: str, caption: str | None = None, **options):
    """Draw ``ds`` with the composer ``figure`` and add the caption; returns the Figure."""
    if figure not in COMPOSERS:
        raise ParameterError(f"unknown figure {figure!r}: use one of {', '.join(COMPOSERS)}")
    fig = COMPOSERS[figure](ds, **options)
    _caption(fig, caption)
    return fig


def save_figure(fig, path) -> Path:
    """Write ``fig`` to ``path`` atomically, in the format its suffix names."""
    p = Path(path)
    fmt = p.suffix.lower().lstrip(".")
    if "." + fmt not in FIGURE_SUFFIXES:
        raise ParameterError(f"figure file {str(p)!r} must end in one of {', '.join(FIGURE_SUFFIXES)}")
    with atomic_path(p) as tmp:
        fig.savefig(tmp, format=fmt, dpi=DPI, bbox_inches="tight", pad_inches=0.15,
                    metadata={"Software": "wallchaos"} if fmt == "png" else None)
    return p


def save(ds: xr.Dataset, figure: str, paths, *, data_path=None, caption: str | None = None, **options) -> dict:
    """Save the data behind a figure, then the figure in each of ``paths``.

    Parameters
    ----------
    ds : xarray.Dataset
        The figure's data.
    figure : str
        A composer of :data:`COMPOSERS`.
    paths : path or sequence of paths
        Figure files (.png, .svg, .pdf).
    data_path : path, optional
        Where the data goes (default: the first figure path with suffix .nc).
    caption : str, optional
        Printed under the figure and stored with the data.
    options
        Passed to the composer, and stored (as JSON) with the data for :func:`redraw`.

    Returns
    -------
    dict
        ``{"data": Path, "figures": [Path, ...], "caption": str}``.
    """
    paths = [Path(p) for p in ([paths] if isinstance(paths, (str, Path)) else paths)]
    if not paths:
        raise ParameterError("give at least one figure file")
    data_path = Path(data_path) if data_path is not None else paths[0].with_suffix(".nc")
    stored = ds.copy()
    stored.attrs.update(figure=figure, figure_options=json.dumps(options), caption=caption or "")
    fig = compose(ds, figure, caption, **options)
    write_dataset(stored, data_path)
    for p in paths:
        save_figure(fig, p)
    return {"data": data_path, "figures": paths, "caption": caption or ""}


def redraw(data_path, out_paths) -> list[Path]:
    """Redraw a figure from the netCDF file :func:`save` wrote beside it.

    Parameters
    ----------
    data_path : path
        The figure's data (.nc).
    out_paths : path or sequence of paths
        Figure files to write (.png, .svg, .pdf).
    """
    p = Path(data_path)
    if not p.is_file():
        raise ParameterError(f"data file {str(p)!r} does not exist")
    try:
        with xr.open_dataset(p, engine="h5netcdf") as opened:
            ds = opened.load()
    except (OSError, ValueError) as exc:
        raise ParameterError(f"data file {str(p)!r} cannot be read as netCDF: {exc}") from None
    figure = ds.attrs.get("figure")
    if figure is None:
        raise ParameterError(f"data file {str(p)!r} was not written with a figure (no 'figure' attribute)")
    options = json.loads(ds.attrs.get("figure_options", "{}"))
    fig = compose(ds, figure, ds.attrs.get("caption") or None, **options)
    outs = [Path(o) for o in ([out_paths] if isinstance(out_paths, (str, Path)) else out_paths)]
    return [save_figure(fig, o) for o in outs]
