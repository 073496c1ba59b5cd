"""Plot functions: each draws one Dataset from :mod:`wallchaos.measures` on one Axes.

They compute nothing: every number they draw is in the Dataset (so a saved figure can be
redrawn from its netCDF file), and they make axes only when none are given. Each returns
the Axes it drew on. Axes are labelled in the paper's terms: Φ/π, y, θ, x mod λ.

Matplotlib is imported lazily by the callers' choice of backend; the command line and
the tests use the non-interactive Agg backend.
"""

from __future__ import annotations

import math

import numpy as np

from wallchaos.model.params import ParameterError

__all__ = [
    "plot_wall", "plot_trajectory", "plot_r_sweep", "plot_section_series", "plot_cobweb", "plot_bifurcation",
    "plot_run_motion", "plot_poincare", "plot_attractors_3d", "plot_robot_frame", "TRAJECTORY_KINDS",
]

TRAJECTORY_KINDS = ("xy", "x_theta", "y_theta", "t_x")

#: Colours used throughout: forward values, transient, backward crossings, walls.
C_MAIN = "#1f4e79"
C_TRANSIENT = "#b0b0b0"
C_BACK = "#d62728"
C_WALL = "#333333"

_VALUE_LABEL = {"y": "y at x = kλ", "theta": "θ at x = kλ (rad)"}


def _axes(ax, projection=None):
    if ax is not None:
        return ax
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(7, 4.5))
    return fig.add_subplot(projection=projection)


def _draw_wall(ax, data, mod: bool, **kw):
    if mod and "wall_period_x" in data:
        ax.plot(data["wall_period_x"].values, data["wall_period_y"].values, color=C_WALL, lw=1.6, **kw)
    elif "wall_x" in data:
        ax.plot(data["wall_x"].values, data["wall_y"].values, color=C_WALL, lw=1.6, **kw)


def _fit_to_drawn(ax, margin: float = 0.25):
    """Freeze the frame around what is drawn so far (with a margin): what follows is clipped."""
    ax.margins(margin)
    ax.autoscale_view()
    ax.set_autoscale_on(False)


def plot_wall(data, ax=None, wall: str | None = None):
    """One wall of :func:`~wallchaos.measures.wall_profiles` (default its first).

    Parameters
    ----------
    data : xarray.Dataset
        From :func:`wallchaos.measures.wall_profiles`.
    ax : matplotlib Axes, optional
    wall : str, optional
        Which of ``data.wall`` to draw.
    """
    ax = _axes(ax)
    names = [str(w) for w in data["wall"].values]
    name = wall if wall is not None else names[0]
    if name not in names:
        raise ParameterError(f"wall must be one of {', '.join(names)}, got {name!r}")
    row = data.sel(wall=name)
    ax.plot(row["x"].values, row["y"].values, color=C_WALL, lw=1.8)
    ax.set_title(f"{name}", loc="left", fontsize=10)
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)
    return ax


def plot_trajectory(data, ax=None, kind: str = "xy", mod: bool = True, show_wall: bool = True,
                    show_transient: bool = True, fit_path: bool = False):
    """A path as the paper draws it: one point per RK4 step.

    Parameters
    ----------
    data : xarray.Dataset
        From :func:`wallchaos.measures.trajectory`.
    kind : {"xy", "x_theta", "y_theta", "t_x"}, default "xy"
        Which pair of coordinates (the first named is horizontal; ``t_x`` draws x, not
        reduced, against time).
    mod : bool, default True
        Draw x mod λ (the paper's way) rather than x.
    show_wall : bool, default True
        Draw the wall (xy only).
    show_transient : bool, default True
        Draw the transient part (``settled == 0``) in grey; otherwise leave it out.
    fit_path : bool, default False
        Fit the frame to the path rather than to the wall (xy, x not reduced).
    """
    if kind not in TRAJECTORY_KINDS:
        raise ParameterError(f"kind must be one of {', '.join(TRAJECTORY_KINDS)}, got {kind!r}")
    ax = _axes(ax)
    xname = "x_mod" if mod else "x"
    xlabel = "x mod λ" if mod else "x"
    cols = {"xy": (xname, "y", xlabel, "y"), "x_theta": (xname, "theta", xlabel, "θ (rad)"),
            "y_theta": ("y", "theta", "y", "θ (rad)"), "t_x": ("t", "x", "t", "x")}[kind]
    settled = data["settled"].values.astype(bool)
    h, v = data[cols[0]].values, data[cols[1]].values
    if show_transient and (~settled).any():
        ax.plot(h[~settled], v[~settled], ".", ms=1.0, color=C_TRANSIENT, label="transient", rasterized=True)
    ax.plot(h[settled], v[settled], ".", ms=1.0, color=C_MAIN, label="path", rasterized=True)
    if kind == "xy" and show_wall:
        if fit_path:
            _fit_to_drawn(ax)
        _draw_wall(ax, data, mod, label="wall")
    ax.set_xlabel(cols[2])
    ax.set_ylabel(cols[3])
    ax.grid(alpha=0.3)
    return ax


def plot_r_sweep(data, ax=None, mod: bool = True, fit_path: bool = False):
    """The paths of :func:`~wallchaos.measures.r_sweep`, one colour per set point r.

    Parameters
    ----------
    data : xarray.Dataset
        From :func:`wallchaos.measures.r_sweep`.
    mod : bool, default True
        Draw x mod λ (else x).
    fit_path : bool, default False
        Fit the frame to the paths (with a margin) rather than to the wall, so a robot
        circling in one place is not lost beside a long stretch of wall.
    """
    import matplotlib as mpl

    ax = _axes(ax)
    rs = data["r"].values
    cmap = mpl.colormaps["viridis"]
    for i, r in enumerate(rs):
        row = data.isel(r=i)
        h = row["x_mod" if mod else "x"].values
        ax.plot(h, row["y"].values, ".", ms=1.0, color=cmap(i / max(len(rs) - 1, 1)), label=f"r = {r:g}",
                rasterized=True)
    if fit_path:
        _fit_to_drawn(ax)
    _draw_wall(ax, data, mod, label="wall")
    ax.set_xlabel("x mod λ" if mod else "x")
    ax.set_ylabel("y")
    ax.legend(fontsize=8, markerscale=8, loc="best")
    ax.grid(alpha=0.3)
    return ax


def plot_section_series(data, ax=None, value: str = "y"):
    """A run's section values against crossing number: forward in blue, backward in red.

    Parameters
    ----------
    data : xarray.Dataset
        From :func:`wallchaos.measures.trajectory` (its ``sec_*`` variables).
    value : {"y", "theta"}, default "y"
    """
    ax = _axes(ax)
    if "sec_direction" not in data:
        raise ParameterError("the data holds no Poincaré section (a wall that is not periodic?)")
    d = data["sec_direction"].values
    vals = data[f"sec_{value}"].values
    n = np.arange(d.size)
    fwd = d == 1
    ax.plot(n[fwd], vals[fwd], ".", ms=2.5, color=C_MAIN, label="forward crossings")
    if (~fwd).any():
        ax.plot(n[~fwd], vals[~fwd], "x", ms=3.0, color=C_BACK, label="backward crossings")
    ax.set_xlabel("crossing number n")
    ax.set_ylabel(_VALUE_LABEL[value])
    ax.ticklabel_format(axis="y", useOffset=False)
    ax.grid(alpha=0.3)
    return ax


def plot_cobweb(data, ax=None):
    """The return map u_{n+1} against u_n, the diagonal and the staircase.

    Parameters
    ----------
    data : xarray.Dataset
        From :func:`wallchaos.measures.cobweb`.
    """
    ax = _axes(ax)
    value = data.attrs.get("value", "y")
    c = data.attrs.get("log_shift", math.nan)
    tex = r"\theta" if value == "theta" else "y"
    if c is not None and np.isfinite(c):
        lab = rf"$\log({tex}_{{n}} + {c:g})$", rf"$\log({tex}_{{n+1}} + {c:g})$"
        diag = r"$u_{n+1} = u_n$"
    else:
        lab = rf"${tex}_n$", rf"${tex}_{{n+1}}$"
        diag = rf"${tex}_{{n+1}} = {tex}_n$"
    ax.plot(data["stair_x"].values, data["stair_y"].values, "-", lw=0.5, color=C_TRANSIENT, label="staircase")
    ax.axline((float(data["u"].values[0]),) * 2, slope=1.0, color=C_WALL, lw=0.8, ls="--", label=diag)
    ax.plot(data["u_prev"].values, data["u_next"].values, ".", ms=3, color=C_MAIN, label="return map")
    ax.set_xlabel(lab[0])
    ax.set_ylabel(lab[1])
    ax.legend(fontsize=8, loc="best")
    ax.grid(alpha=0.3)
    return ax


def plot_bifurcation(data, ax=None, color_by_y0: bool = False, show_backward: bool = False,
                     mark_runs: bool = True, colorbar=True, legend: bool = True):
    """A bifurcation diagram: section values against Φ/π.

    Density is drawn from the per-column histogram (``density``, on a logarithmic colour
    scale) or, with ``color_by_y0``, as rasterised translucent points coloured by initial
    state (the paper's square figure), drawn in interleaved layers so that where several
    initial states share an attractor their colours mix instead of the last one hiding
    the others. Columns holding runs that drift in −x (``n_drifting_back``), that
    have only backward crossings (``n_backward_only``) or none at all are marked along the
    top edge (``mark_runs``), so no run is hidden; :func:`plot_run_motion` counts them.

    Parameters
    ----------
    data : xarray.Dataset
        From :func:`wallchaos.measures.bifurcation`.
    color_by_y0 : bool, default False
    show_backward : bool, default False
        Also draw the values of the other direction's crossings (in red, beneath).
    mark_runs : bool, default True
        Mark columns with runs drifting in −x, backward-only or without crossings.
    colorbar : bool or list of Axes, default True
        Add a colour bar (density mode), taking its room from ``ax`` or, when a list of
        Axes is given, from all of them (to keep panels that share x aligned).
    legend : bool, default True
    """
    import matplotlib as mpl
    from matplotlib.colors import LogNorm
    from matplotlib.lines import Line2D

    ax = _axes(ax)
    value = data.attrs["value"]
    main = data.attrs.get("primary", value)
    other = f"{value}_back" if main == value else value
    phi_pi = data["phi"].values / math.pi
    handles = []
    if color_by_y0:
        y0s = data["y0"].values
        palette = mpl.colormaps["viridis"]
        cols = [palette(j / max(len(y0s) - 1, 1)) for j in range(len(y0s))]
        vals = data[main].values                                   # (phi, y0, point)
        # Draw order only: each initial state's points in interleaved layers, so that where
        # several share an attractor their colours mix instead of the last hiding the rest.
        layers = 16
        for layer in range(layers):
            for j, col in enumerate(cols):
                ys = vals[:, j, layer::layers]
                xl = np.broadcast_to(phi_pi[:, None], ys.shape)
                ax.plot(xl.ravel(), ys.ravel(), ".", ms=1.3, mew=0, color=col, alpha=0.55, rasterized=True,
                        zorder=2)
        handles += [Line2D([], [], ls="", marker="s", color=c, label=f"y0 = {y0:g}") for c, y0 in zip(cols, y0s)]
    else:
        mesh = ax.pcolormesh(data["phi_edge"].values / math.pi, data["bin_edge"].values,
                             data["density"].values.T,  # empty bins (0) are masked by the log scale
                             norm=LogNorm(vmin=1e-3, vmax=1.0), cmap="magma_r", shading="flat", rasterized=True,
                             zorder=2)
        if colorbar is not False:
            cb = ax.figure.colorbar(mesh, ax=ax if colorbar is True else colorbar, pad=0.01, fraction=0.04)
            cb.set_label("values per bin / column peak")
    if show_backward and np.isfinite(data[other].values).any():
        vals = data[other].values
        ax.plot(np.broadcast_to(phi_pi[:, None, None], vals.shape).ravel(), vals.ravel(), ".", ms=0.8,
                color=C_BACK, alpha=0.3, rasterized=True, zorder=1)
        handles.append(Line2D([], [], ls="", marker=".", color=C_BACK,
                              label=f"{'backward' if main == value else 'forward'} crossings"))
    top = ax.get_xaxis_transform()
    for name, marker, colour, label in _RUN_MARKS:
        if mark_runs and name in data and (data[name].values > 0).any():
            sel = data[name].values > 0
            ax.plot(phi_pi[sel], np.full(sel.sum(), 1.0), marker, color=colour, ms=4, transform=top, clip_on=False,
                    zorder=3)
            handles.append(Line2D([], [], ls="", marker=marker, color=colour, label=label))
    if legend and handles:
        ax.legend(handles=handles, fontsize=7, loc="lower left", framealpha=0.85, ncol=2 if color_by_y0 else 1)
    ax.set_xlabel("Φ/π")
    ax.set_ylabel(_VALUE_LABEL[value])
    ax.set_xlim(data["phi_edge"].values[0] / math.pi, data["phi_edge"].values[-1] / math.pi)
    ax.grid(alpha=0.25, zorder=0)
    return ax


_RUN_MARKS = (("n_drifting_back", "v", C_BACK, "runs drifting in −x"),
              ("n_backward_only", "<", "black", "backward-only runs"),
              ("n_no_crossing", "x", "grey", "runs with no crossing"))


def plot_run_motion(data, ax=None):
    """How the runs of each Φ column move: counts of runs drifting in −x, looping
    (crossing both ways), backward-only and without crossings, against Φ/π.

    Parameters
    ----------
    data : xarray.Dataset
        From :func:`wallchaos.measures.bifurcation`.
    """
    ax = _axes(ax)
    phi_pi = data["phi"].values / math.pi
    n = data.sizes["y0"]
    for name, colour, label in (("n_mixed", "#ff7f0e", "loop back (cross both ways)"),
                                ("n_drifting_back", C_BACK, "drift in −x after the transient"),
                                ("n_backward_only", "black", "backward crossings only"),
                                ("n_no_crossing", "grey", "no crossing")):
        ax.step(phi_pi, data[name].values, where="mid", color=colour, lw=1.0, label=label)
    from matplotlib.ticker import MaxNLocator

    ax.yaxis.set_major_locator(MaxNLocator(integer=True))
    ax.set_ylim(-0.3, n + 0.3)
    ax.set_xlim(data["phi_edge"].values[0] / math.pi, data["phi_edge"].values[-1] / math.pi)
    ax.set_xlabel("Φ/π")
    ax.set_ylabel(f"runs (of {n})")
    ax.legend(fontsize=7, loc="upper left", ncol=4, framealpha=0.85)
    ax.grid(alpha=0.25)
    return ax


def plot_poincare(data, ax=None, color_by_y0: bool = True, show_backward: bool = True):
    """Poincaré plot: y against θ at the section x = kλ, for each initial state.

    Parameters
    ----------
    data : xarray.Dataset
        From :func:`wallchaos.measures.poincare`.
    color_by_y0 : bool, default True
        One colour per initial state (else all in one colour).
    show_backward : bool, default True
        Also mark backward crossings (red crosses) inside the frame, which is fitted to
        the forward ones.
    """
    import matplotlib as mpl

    ax = _axes(ax)
    y0s = data["y0"].values
    cmap = mpl.colormaps["viridis"]
    for j, y0 in enumerate(y0s):
        col = cmap(j / max(len(y0s) - 1, 1)) if color_by_y0 else C_MAIN
        ax.plot(data["theta"].values[j], data["y"].values[j], ".", ms=1.5, color=col, alpha=0.7,
                label=f"y0 = {y0:g}" if color_by_y0 else None, rasterized=True)
    if show_backward and np.isfinite(data["y_back"].values).any():
        # The frame is fitted to the forward crossings (the map the paper plots): a few
        # backward crossings far away would otherwise shrink the attractor to a dot.
        _fit_to_drawn(ax, margin=0.05)
        ax.plot(data["theta_back"].values.ravel(), data["y_back"].values.ravel(), "x", ms=2, color=C_BACK,
                alpha=0.6, label="backward crossings (in frame)", rasterized=True)
    ax.set_xlabel("θ at x = kλ (rad)")
    ax.set_ylabel("y at x = kλ")
    ax.ticklabel_format(useOffset=False)
    if color_by_y0:
        ax.legend(fontsize=7, markerscale=4, loc="best", ncol=2)
    ax.grid(alpha=0.3)
    return ax


def plot_attractors_3d(data, ax=None, color_by: str = "group"):
    """The attractors in 3-D: (x mod λ, y, θ) after the transient, for each initial state.

    Parameters
    ----------
    data : xarray.Dataset
        From :func:`wallchaos.measures.attractor_paths`.
    ax : a 3-D matplotlib Axes, optional
    color_by : {"group", "y0"}, default "group"
        Colour by attractor group (runs landing on the same attractor share a colour) or
        by initial state.
    """
    import matplotlib as mpl

    if color_by not in ("group", "y0"):
        raise ParameterError(f"color_by must be 'group' or 'y0', got {color_by!r}")
    ax = _axes(ax, projection="3d")
    if not hasattr(ax, "zaxis"):
        raise ParameterError("plot_attractors_3d needs a 3-D Axes (fig.add_subplot(projection='3d'))")
    from matplotlib.lines import Line2D

    groups = data["group"].values
    y0s = data["y0"].values
    tab = mpl.colormaps["tab10"]
    seq = mpl.colormaps["viridis"]
    if color_by == "group":
        colours = [tab(int(g) % 10) if g >= 0 else (0.5, 0.5, 0.5, 1.0) for g in groups]
        labels = {int(g): (f"attractor {int(g) + 1}" if g >= 0 else "no crossings", colours[j])
                  for j, g in enumerate(groups)}
    else:
        colours = [seq(j / max(len(y0s) - 1, 1)) for j in range(len(y0s))]
        labels = {j: (f"y0 = {y0:g}", colours[j]) for j, y0 in enumerate(y0s)}
    shape = data["x_mod"].shape                                     # (y0, t)
    which = np.broadcast_to(np.arange(shape[0])[:, None], shape).ravel()
    # One scatter in a fixed shuffled order: where attractors overlap, both colours show.
    order = np.random.default_rng(0).permutation(which.size)
    ax.scatter(data["x_mod"].values.ravel()[order], data["y"].values.ravel()[order],
               data["theta"].values.ravel()[order], s=0.3, c=np.asarray(colours)[which[order]], alpha=0.35,
               depthshade=False, rasterized=True)
    ax.legend(handles=[Line2D([], [], ls="", marker="o", color=c, label=lab) for lab, c in labels.values()],
              fontsize=7, loc="upper left")
    ax.set_xlabel("x mod λ")
    ax.set_ylabel("y")
    ax.set_zlabel("θ (rad)")
    return ax


def plot_robot_frame(data, i: int, ax=None, trail: int = 400, window: float | None = None):
    """One frame of the robot driving: wall, recent path, robot, field of view, sensed point.

    Parameters
    ----------
    data : xarray.Dataset
        From :func:`wallchaos.measures.trajectory` (uses ``x, y, theta, sensed_x,
        sensed_y, kind`` and the run's ``phi`` and ``R``).
    i : int
        The state (time step) to draw.
    trail : int, default 400
        How many earlier states to draw as the path.
    window : float, optional
        Half width of the view in x (default 2.5 R).
    """
    from matplotlib.patches import Wedge

    n = data.sizes["t"]
    if not 0 <= i < n:
        raise ParameterError(f"frame i must be in [0, {n - 1}], got {i}")
    ax = _axes(ax)
    R, phi = float(data.attrs["R"]), float(data.attrs["phi"])
    x, y, th = (float(data[k].values[i]) for k in ("x", "y", "theta"))
    half = window if window is not None else 2.5 * R
    _draw_wall(ax, data, mod=False)
    lo = max(0, i - trail)
    ax.plot(data["x"].values[lo:i + 1], data["y"].values[lo:i + 1], "-", lw=1.0, color=C_MAIN, alpha=0.7)
    ax.add_patch(Wedge((x, y), R, math.degrees(th - phi), math.degrees(th + phi), color="#f2b134", alpha=0.25,
                       lw=0))
    ax.plot([x], [y], marker=(3, 0, math.degrees(th) - 90.0), ms=11, color=C_MAIN, ls="")
    if int(data["kind"].values[i]) != 0:
        sx, sy = float(data["sensed_x"].values[i]), float(data["sensed_y"].values[i])
        ax.plot([x, sx], [y, sy], "-", color=C_BACK, lw=0.8)
        ax.plot([sx], [sy], "*", color=C_BACK, ms=10)
    ax.set_xlim(x - half, x + half)
    ys = np.concatenate([data["wall_y"].values, data["y"].values])
    ax.set_ylim(float(ys.min()) - 0.5 * R, float(ys.max()) + 0.5 * R)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.set_title(f"t = {float(data['t'].values[i]):.1f}   s = {float(data['s'].values[i]):.3f}", fontsize=9)
    return ax
