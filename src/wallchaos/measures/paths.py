"""Paths of the robot as the paper draws them: x mod λ against y and θ, sweeps of r, the
3-D view of attractors, Poincaré plots and the walls themselves.

Every function integrates with :func:`wallchaos.simulate` (or the section kernel) and
returns an :class:`xarray.Dataset` holding everything its figure draws, so a figure can be
redrawn from the saved data without rerunning.
"""

from __future__ import annotations


import numpy as np
import xarray as xr

from wallchaos.integrate.rk4 import simulate
from wallchaos.labels import label
from wallchaos.model.params import (DEFAULTS, PAPER_Y0, TRANSIENT, T_MAX, ParameterError, check_positive, check_range,
                                    check_steps, parse_phi)
from wallchaos.integrate.section import section
from wallchaos.sweep import run_grid
from wallchaos.model.walls import BUILTIN_WALLS, get_wall
from wallchaos.measures.attractors import attractor_groups
from wallchaos.measures.bifurcation import check_y0
from wallchaos.sweep.grid import after_transient, run_length

__all__ = ["trajectory", "r_sweep", "attractor_paths", "poincare", "wall_profiles", "PAPER_WALLS",
           "PAPER_R_VALUES"]

#: The four waves of the paper's first figure.
PAPER_WALLS = ("sine", "square", "triangle", "sawtooth")

#: The set points of the paper's r sweep, from 1.5 to 3.5.
PAPER_R_VALUES = (1.5, 2.0, 2.5, 3.0, 3.5)


def _wall_arrays(wall, x_lo: float, x_hi: float) -> dict:
    """The wall's vertices over [x_lo, x_hi] and, for a periodic wall, over one period."""
    pts = wall.points(x_lo, x_hi)
    out = {"wall_x": ("wall_vertex", pts[:, 0]), "wall_y": ("wall_vertex", pts[:, 1])}
    if wall.periodic:
        one = wall.points(0.0, wall.period)
        keep = (one[:, 0] >= -1e-12) & (one[:, 0] <= wall.period + 1e-12)
        out.update(wall_period_x=("wall_period_vertex", one[keep, 0]),
                   wall_period_y=("wall_period_vertex", one[keep, 1]))
    return out


def _x_mod(wall, x: np.ndarray) -> np.ndarray:
    return np.mod(x, wall.period) if wall.periodic else np.asarray(x, dtype=np.float64).copy()


def trajectory(wall="sawtooth", *, phi, x0: float = DEFAULTS["x0"], y0: float = DEFAULTS["y0"],
               theta0: float = DEFAULTS["theta0"], v: float = DEFAULTS["v"], alpha: float = DEFAULTS["alpha"],
               R: float = DEFAULTS["R"], r: float = DEFAULTS["r"], dt: float = DEFAULTS["dt"], steps=None, t_max=None,
               law="linear", method: str = "rk4", transient: float = 0.0) -> xr.Dataset:
    """One run with everything its figures draw: the path, x mod λ, the section, the wall.

    Parameters
    ----------
    wall, phi, x0, y0, theta0, v, alpha, R, r, dt, steps, t_max, law, method
        As for :func:`wallchaos.simulate`; neither ``steps`` nor ``t_max``: ``t_max = T_MAX``.
    transient : float, default 0
        Fraction of the run's time marked as transient (``settled`` is 0 before it, 1
        after), in [0, 1).

    Returns
    -------
    xarray.Dataset
        :func:`wallchaos.simulate`'s variables (dimension and coordinate ``t``) plus ``x_mod``
        (x mod λ), ``settled``, the run's Poincaré section (``sec_k``, ``sec_t``,
        ``sec_y``, ``sec_theta``, ``sec_direction`` on ``crossing``) and the wall's
        vertices (``wall_x``, ``wall_y`` over the path's x range; ``wall_period_x``,
        ``wall_period_y`` over one period).
    """
    transient = check_range("transient", transient, 0.0, 1.0, lo_open=False, hi_open=True)
    wall = get_wall(wall)
    steps, t_max = run_length(steps, t_max)
    kw = dict(phi=phi, x0=x0, y0=y0, theta0=theta0, v=v, alpha=alpha, R=R, r=r, dt=dt, steps=steps,
              t_max=t_max, law=law, method=method)
    ds = simulate(wall, **kw)
    t = ds["t"].values
    ds["x_mod"] = ("t", _x_mod(wall, ds["x"].values))
    ds["settled"] = ("t", (t >= transient * t[-1]).astype(np.int8))
    if wall.periodic:
        sec = section(wall, **kw)
        for name in ("k", "t", "y", "theta", "direction"):
            ds[f"sec_{name}"] = ("crossing", sec[name].values)
        ds = ds.assign_coords(crossing=sec["crossing"].values)
    x = ds["x"].values
    ds = ds.assign(_wall_arrays(wall, float(x.min()) - R, float(x.max()) + R))
    ds = ds.assign(_late_measures(ds, transient, r))
    ds.attrs.update(transient=transient, t_max=float(t[-1]))
    return label(ds)


def _late_measures(ds: xr.Dataset, transient: float, r: float) -> dict:
    """How the run moves after the transient (the whole run when transient is 0).

    ``late_x_speed`` mean dx/dt (negative: drifting in −x); ``late_turn_rate`` mean
    dθ/dt (positive: turning counter-clockwise); ``late_heading_change`` θ turned
    (unwrapped); ``late_extent`` largest side of the path's bounding box; ``late_mean_s``
    mean reading; ``late_near_r`` fraction of states with |s − r| < 0.05; ``turn_max`` and
    ``turn_min`` the largest and least dθ/dt over the whole run (rad/time).
    """
    t = ds["t"].values
    th = ds["theta_unwrapped"].values
    x, y, s = ds["x"].values, ds["y"].values, ds["s"].values
    i = int(np.searchsorted(t, transient * t[-1]))
    i = min(i, t.size - 2)
    span = t[-1] - t[i]
    rate = np.diff(th) / np.diff(t)
    scalar = {
        "late_x_speed": (x[-1] - x[i]) / span,
        "late_turn_rate": (th[-1] - th[i]) / span,
        "late_heading_change": th[-1] - th[i],
        "late_extent": max(np.ptp(x[i:]), np.ptp(y[i:])),
        "late_mean_s": float(s[i:].mean()),
        "late_near_r": float((np.abs(s[i:] - r) < 0.05).mean()),
        "turn_max": float(rate.max()),
        "turn_min": float(rate.min()),
    }
    return {k: ((), float(v)) for k, v in scalar.items()}


def r_sweep(wall="sawtooth", *, phi, r=PAPER_R_VALUES, x0: float = DEFAULTS["x0"], y0: float = DEFAULTS["y0"],
            theta0: float = DEFAULTS["theta0"], v: float = DEFAULTS["v"], alpha: float = DEFAULTS["alpha"],
            R: float = DEFAULTS["R"], dt: float = DEFAULTS["dt"], steps=None, t_max=None, law="linear", method: str = "rk4",
            transient: float = 0.0) -> xr.Dataset:
    """The same start driven with several set points r (the paper's r from 1.5 to 3.5).

    Parameters
    ----------
    r : sequence of float, default 1.5, 2.0, 2.5, 3.0, 3.5
        Set points, each in [0, R].
    (others as for :func:`trajectory`)

    Returns
    -------
    xarray.Dataset
        Dimensions ``r`` and ``t`` (coordinate in time units): ``x``, ``y``, ``x_mod``, ``theta``,
        ``theta_unwrapped``, ``s``; per r the measures of :func:`trajectory` after the
        transient (``late_x_speed``, ``late_turn_rate``, ``late_heading_change``,
        ``late_extent``, ``late_mean_s``, ``late_near_r``, ``turn_max``, ``turn_min``);
        the wall's vertices.
    """
    wall = get_wall(wall)
    rs = np.atleast_1d(np.asarray(r, dtype=np.float64)).ravel()
    if rs.size == 0:
        raise ParameterError("r must hold at least one set point, got an empty list")
    runs = [trajectory(wall, phi=phi, x0=x0, y0=y0, theta0=theta0, v=v, alpha=alpha, R=R, r=float(ri), dt=dt,
                       steps=steps, t_max=t_max, law=law, method=method, transient=transient) for ri in rs]
    keep = ["x", "y", "x_mod", "theta", "theta_unwrapped", "s", "late_x_speed", "late_turn_rate",
            "late_heading_change", "late_extent", "late_mean_s", "late_near_r", "turn_max", "turn_min"]
    stacked = xr.concat([d[keep] for d in runs], dim="r").assign_coords(r=rs)
    x = stacked["x"].values
    stacked = stacked.assign(_wall_arrays(wall, float(x.min()) - R, float(x.max()) + R))
    stacked.attrs = {k: val for k, val in runs[0].attrs.items() if k != "r"}
    stacked.attrs["r_values"] = rs.tolist()
    return label(stacked)


def _phis(phi) -> np.ndarray:
    arr = np.atleast_1d(np.asarray(phi, dtype=object)).ravel()
    if arr.size == 0:
        raise ParameterError("phi must hold at least one value, got an empty list")
    return np.array([parse_phi(p) for p in arr], dtype=np.float64)


def attractor_paths(wall="square", *, phi, y0=PAPER_Y0, x0: float = DEFAULTS["x0"],
                    theta0: float = DEFAULTS["theta0"], v: float = DEFAULTS["v"], alpha: float = DEFAULTS["alpha"],
                    R: float = DEFAULTS["R"], r: float = DEFAULTS["r"], dt: float = DEFAULTS["dt"],
                    t_max: float = T_MAX, transient: float = TRANSIENT, law="linear", method: str = "rk4", stride: int = 1) -> xr.Dataset:
    """Paths from several initial states after the transient, for the 3-D view (x mod λ, y, θ).

    Parameters
    ----------
    phi : float, str or sequence
        One Φ or several (each becomes a coordinate of dimension ``phi``).
    y0 : sequence of float, default the paper's nine heights
    t_max : float, default 3000
    transient : float, default 0.3
        Fraction of the time dropped before the path is kept (and of the forward
        section values before the runs are grouped by attractor), in [0, 1).
    stride : int, default 1
        Keep every stride-th state (to lighten the figure).
    (others as for :func:`wallchaos.simulate`)

    Returns
    -------
    xarray.Dataset
        Dimensions ``phi``, ``y0``, ``t`` (coordinate in time units): ``x_mod``, ``y``, ``theta``; per run the
        forward section values ``section_y`` (dimension ``point``) and ``group``
        (attractor label, see :func:`wallchaos.measures.attractors.attractor_groups`); per
        Φ ``n_groups``.
    """
    wall = get_wall(wall)
    if not wall.periodic:
        raise ParameterError(f"wall '{wall.name}' is not periodic: the attractor view needs x mod λ")
    transient = check_range("transient", transient, 0.0, 1.0, lo_open=False, hi_open=True)
    stride = check_steps("stride", stride)
    phis = _phis(phi)
    y0s = check_y0(y0)
    paths, sec_y = [], []
    attrs = {}
    for p in phis:
        for y in y0s:
            kw = dict(phi=float(p), x0=x0, y0=float(y), theta0=theta0, v=v, alpha=alpha, R=R, r=r, dt=dt,
                      t_max=t_max, law=law, method=method)
            d = simulate(wall, **kw)
            t = d["t"].values
            sel = np.flatnonzero(t >= transient * t[-1])[::stride]
            paths.append((t[sel], _x_mod(wall, d["x"].values[sel]), d["y"].values[sel], d["theta"].values[sel]))
            sec = section(wall, **kw)
            fy = sec["y"].values[sec["direction"].values == 1]
            sec_y.append(after_transient(fy, transient))
            attrs = d.attrs
    shape = (phis.size, y0s.size)
    width = max(1, max(len(q) for q in sec_y))
    padded = np.full(shape + (width,), np.nan)
    for i, q in enumerate(sec_y):
        padded.reshape(-1, width)[i, :q.size] = q
    groups = np.stack([attractor_groups(padded[i]) for i in range(phis.size)])
    n = min(len(q[0]) for q in paths)

    def stack(k):
        return np.stack([q[k][:n] for q in paths]).reshape(shape + (n,))

    ds = xr.Dataset(
        {
            "x_mod": (("phi", "y0", "t"), stack(1)),
            "y": (("phi", "y0", "t"), stack(2)),
            "theta": (("phi", "y0", "t"), stack(3)),
            "section_y": (("phi", "y0", "point"), padded),
            "group": (("phi", "y0"), groups),
            "n_groups": ("phi", groups.max(axis=1) + 1),
        },
        coords={"phi": phis, "y0": y0s, "t": paths[0][0][:n]},
        attrs={**{k: val for k, val in attrs.items() if k not in ("phi", "y0", "steps")},
               "t_max": float(t_max), "transient": transient, "stride": stride},
    )
    return label(ds)


def poincare(wall="square", *, phi, y0=PAPER_Y0, x0: float = DEFAULTS["x0"], theta0: float = DEFAULTS["theta0"],
             v: float = DEFAULTS["v"], alpha: float = DEFAULTS["alpha"], R: float = DEFAULTS["R"],
             r: float = DEFAULTS["r"], dt: float = DEFAULTS["dt"], t_max: float = T_MAX, transient: float = TRANSIENT,
             law="linear", method: str = "rk4", progress: bool = False) -> xr.Dataset:
    """Section values (y, θ) at x = kλ of several runs: the Poincaré plot's data.

    Parameters
    ----------
    phi : float, str or sequence
        One Φ or several (dimension ``phi``).
    y0 : sequence of float, default the paper's nine heights
    t_max, transient : float, default 3000, 0.3
    (others as for :func:`wallchaos.simulate`)

    Returns
    -------
    xarray.Dataset
        :func:`wallchaos.sweep.run_grid`'s section record on dimensions ``phi``, ``y0``
        and ``point`` (forward ``y``, ``theta``; backward ``y_back``, ``theta_back``), per
        run ``group`` (attractor label from y) and per Φ ``n_groups``.
    """
    wall = get_wall(wall)
    y0s = check_y0(y0)
    ds = run_grid(wall, axes={"phi": _phis(phi), "y0": y0s},
                  fixed=dict(x0=x0, theta0=theta0, v=v, alpha=alpha, R=R, r=r, dt=dt),
                  t_max=t_max, law=law, method=method, records=("section", "final"), transient=transient, progress=progress)
    groups = np.stack([attractor_groups(ds["y"].values[i]) for i in range(ds.sizes["phi"])])
    ds["group"] = (("phi", "y0"), groups)
    ds["n_groups"] = ("phi", groups.max(axis=1) + 1)
    ds.attrs.update(t_max=float(t_max))
    return label(ds)


def wall_profiles(names=PAPER_WALLS, *, periods: float = 2.0, amplitude: float = 1.0,
                  wavelength: float = 10.0) -> xr.Dataset:
    """The vertices of built-in walls over a few periods (the paper's first figure).

    Parameters
    ----------
    names : sequence of str, default sine, square, triangle, sawtooth
        Built-in wall names.
    periods : float, default 2
        How many wavelengths to draw, from x = 0.
    amplitude, wavelength : float, default 1, 10

    Returns
    -------
    xarray.Dataset
        Dimensions ``wall`` (the names) and ``vertex``: ``x``, ``y`` (NaN-padded).
    """
    periods = check_positive("periods", periods)
    names = list(names)
    if not names:
        raise ParameterError("names must hold at least one wall")
    chains = []
    for name in names:
        if name not in BUILTIN_WALLS:
            raise ParameterError(f"unknown wall {name!r}: use one of {', '.join(BUILTIN_WALLS)}")
        w = get_wall(name, amplitude=amplitude, wavelength=wavelength)
        pts = w.points(0.0, periods * wavelength)
        pts = pts[(pts[:, 0] >= -1e-12) & (pts[:, 0] <= periods * wavelength + 1e-12)]
        chains.append(pts)
    n = max(len(c) for c in chains)
    xs = np.full((len(chains), n), np.nan)
    ys = np.full((len(chains), n), np.nan)
    for i, c in enumerate(chains):
        xs[i, :len(c)] = c[:, 0]
        ys[i, :len(c)] = c[:, 1]
    return label(xr.Dataset({"x": (("wall", "vertex"), xs), "y": (("wall", "vertex"), ys)},
                            coords={"wall": names},
                            attrs={"amplitude": amplitude, "wavelength": wavelength, "periods": periods}),
                 x=("length", "wall vertex x"), y=("length", "wall vertex y"))
