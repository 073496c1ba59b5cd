"""Drawing a swarm: the wall, every robot's disc and its field-of-view sector, coloured by what it sees.

:func:`plot_swarm_frame` draws one recorded state of a :func:`wallchaos.swarm` result;
:func:`write_swarm_animation` renders a run to GIF or MP4. On a ring the picture is one
ring length, x taken modulo L, and a sector that crosses an end is drawn at both ends.
"""

from __future__ import annotations

import json
import math

import numpy as np

from wallchaos.model.params import ParameterError
from wallchaos.model.walls import Wall
from wallchaos.plots.animation import render_frames
from wallchaos.plots.orbits import C_WALL, _axes

__all__ = ["plot_swarm_frame", "write_swarm_animation", "SEEN_COLOURS", "swarm_wall"]

#: Sector colours by what the robot sees.
SEEN_COLOURS = {"wall": "#f2b134", "robot": "#2b83ba", "nothing": "#bdbdbd"}
_DISC = "#1f4e79"
_OVERLAP = "#d62728"


def swarm_wall(data) -> Wall:
    """The wall a swarm result was computed on (stored in its attributes)."""
    if "wall_json" not in data.attrs:
        raise ParameterError("this Dataset has no 'wall_json' attribute: is it a wallchaos swarm result?")
    spec = json.loads(data.attrs["wall_json"])
    return Wall(spec["points"], spec["kind"], spec["name"], spec.get("params", {}))


def plot_swarm_frame(data, i: int, ax=None, *, sectors: bool = True):
    """Draw recorded state ``i`` of a swarm: the wall, discs of radius ρ, sectors coloured by what is seen.

    Sectors are orange where the robot reads the wall, blue where it reads another robot,
    grey where it sees nothing within R; a disc overlapping another is drawn red.
    """
    from matplotlib.collections import PatchCollection
    from matplotlib.patches import Circle, Wedge

    n_t = data.sizes["t"]
    if not 0 <= i < n_t:
        raise ParameterError(f"frame i must be in [0, {n_t - 1}], got {i}")
    ax = _axes(ax)
    wall = swarm_wall(data)
    L = float(data.attrs.get("ring_length", 0.0))
    x = data["x"].values[i].astype(float)
    y = data["y"].values[i]
    th = data["theta"].values[i]
    seen = data["seen"].values[i]
    R = data["R"].values
    phi = data["phi"].values
    rho = data["radius"].values
    ov = data["overlaps"].values[i]
    if L > 0:
        x = np.mod(x, L)
        pts = wall.points(0.0, L)
        lo, hi = 0.0, L
    else:
        pts = wall.points()
        lo, hi = float(pts[:, 0].min()), float(pts[:, 0].max())
    ax.plot(pts[:, 0], pts[:, 1], color=C_WALL, lw=1.4)
    shifts = [0.0]
    if L > 0:
        shifts = [0.0, -L, L]
    wedges, wedge_c, discs, disc_c = [], [], [], []
    for j in range(x.size):
        colour = SEEN_COLOURS["wall" if seen[j] == -2 else ("nothing" if seen[j] == -1 else "robot")]
        for sh in shifts:
            cx = x[j] + sh
            if cx + R[j] < lo or cx - R[j] > hi:
                continue  # an image wholly outside the picture
            if sectors:
                wedges.append(Wedge((cx, y[j]), R[j], math.degrees(th[j] - phi[j]), math.degrees(th[j] + phi[j])))
                wedge_c.append(colour)
            discs.append(Circle((cx, y[j]), max(rho[j], 0.04)))
            disc_c.append(_OVERLAP if ov[j] > 0 else _DISC)
    if wedges:
        ax.add_collection(PatchCollection(wedges, facecolors=wedge_c, edgecolors="none", alpha=0.28))
    ax.add_collection(PatchCollection(discs, facecolors=disc_c, edgecolors="none"))
    ymin = min(float(pts[:, 1].min()), float(y.min())) - float(R.max()) * 0.6
    ymax = max(float(pts[:, 1].max()), float(y.max())) + float(R.max()) * 0.6
    ax.set_xlim(lo, hi)
    ax.set_ylim(ymin, ymax)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("x mod L" if L > 0 else "x")
    ax.set_ylabel("y")
    counts = (int((seen == -2).sum()), int((seen >= 0).sum()), int((seen == -1).sum()))
    ax.set_title(f"t = {float(data['t'].values[i]):.1f}   {x.size} robots: wall {counts[0]}, robot {counts[1]}, "
                 f"nothing {counts[2]}   overlapping {int((ov > 0).sum())}", fontsize=9)
    return ax


def write_swarm_animation(data, path, *, fps: float = 20.0, stride: int = 1, dpi: int = 80, width: float = 10.0,
                          height: float = 3.5, sectors: bool = True):
    """Render a swarm result (every ``stride``-th recorded state) to ``.gif`` or ``.mp4``."""
    return render_frames(lambda ax, i: plot_swarm_frame(data, i, ax=ax, sectors=sectors), data.sizes["t"], path,
                         fps=fps, stride=stride, dpi=dpi, width=width, height=height)
