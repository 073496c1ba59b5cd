"""Walls: infinite periodic polylines, open polylines and closed polygons (arenas).

A :class:`Wall` holds the vertices the user gave and nothing else; the compiled sensor
works on a :class:`WallGeometry`, a set of plain arrays (segments, culling blocks and a
spatial hash) built for one sensor range by :meth:`Wall.geometry` and cached.

Culling has two levels. The spatial hash the paper proposes, in two dimensions: the
plane (reduced to one period for a periodic wall) is cut into cells about R/2 wide. Over
the segments sits a bounding-box tree (consecutive segments, halved recursively). Each
cell stores its own walk of that tree: the nodes, with the period copy they belong to,
that can come within R of the cell, in depth-first order with the nearer child (to the
cell's centre) first, and for each node the position just past its subtree. The sensor
walks a cell's list without a stack, jumping past every subtree whose box is farther
than the best reading so far or outside the sector; visiting near boxes first makes the
best reading shrink early. A finely sampled wall costs about the logarithm of its
segment count, not the count.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import NamedTuple

import numpy as np

from wallchaos import config
from wallchaos.model.params import WALL_DEFAULTS, ParameterError, check_positive, check_steps

__all__ = [
    "Wall",
    "WallGeometry",
    "square",
    "triangle",
    "sawtooth",
    "sine",
    "flat",
    "periodic",
    "polyline",
    "polygon",
    "load_wall",
    "get_wall",
    "BUILTIN_WALLS",
]

KINDS = ("periodic", "polyline", "polygon")


class WallGeometry(NamedTuple):
    """Plain arrays the compiled sensor reads (see ``sensor.sensor_kernel``).

    seg : (n, 12) float64 -- ax, ay, bx, by, dx, dy, |d|², xmin, xmax, ymin, ymax, |d|
    node_box : (nn, 4) float64 -- bounding box (xmin, xmax, ymin, ymax) of each tree node
    node_seg : (nn,) int64 -- the segment of a leaf, −1 for an inner node
    cell_ptr : (nc + 1,) int64 -- where each cell's walk starts in the ``walk_*`` arrays
    walk_node : (nw,) int64 -- tree node of each step of the walks
    walk_copy : (nw,) int64 -- its period copy, relative to the robot's period
    walk_skip : (nw,) int64 -- the step just past that node's subtree in the walk
    grid : (8,) float64 -- x_lo, cell_w, nx, y_lo, cell_h, ny, period, periodic flag
    """

    seg: np.ndarray
    node_box: np.ndarray
    node_seg: np.ndarray
    cell_ptr: np.ndarray
    walk_node: np.ndarray
    walk_copy: np.ndarray
    walk_skip: np.ndarray
    grid: np.ndarray


@dataclass(frozen=True, eq=False)
class Wall:
    """A wall the robot follows.

    Parameters
    ----------
    vertices : (n, 2) array
        ``periodic``: one period's vertices, the last a period to the right of the first
        and at the same height, repeated at every shift by the period. ``polyline``: an
        open chain. ``polygon``: a closed chain (the last vertex joins the first).
    kind : {"periodic", "polyline", "polygon"}
    name : str
        A label used in results and figures.
    params : dict
        The parameters the wall was built from (amplitude, wavelength, n ...), recorded
        in results' attributes.
    """

    vertices: np.ndarray
    kind: str = "periodic"
    name: str = "custom"
    params: dict = field(default_factory=dict)
    _cache: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ParameterError(f"wall kind must be one of {', '.join(KINDS)}, got {self.kind!r}")
        try:
            v = np.array(self.vertices, dtype=np.float64)
        except (TypeError, ValueError):
            raise ParameterError(f"wall '{self.name}': vertices must be numbers, got {self.vertices!r}") from None
        if v.ndim != 2 or v.shape[1] != 2:
            raise ParameterError(
                f"wall '{self.name}': vertices must be an (n, 2) array of points, got shape {v.shape}"
            )
        need = 3 if self.kind == "polygon" else 2
        if v.shape[0] < need:
            raise ParameterError(
                f"wall '{self.name}': a {self.kind} wall needs at least {need} points, got {v.shape[0]}"
            )
        bad = ~np.isfinite(v).all(axis=1)
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise ParameterError(f"wall '{self.name}': point {i} is not finite: {tuple(v[i])}")
        seg_a, seg_b = _segments(v, self.kind)
        length = np.hypot(*(seg_b - seg_a).T)
        if (length == 0).any():
            i = int(np.flatnonzero(length == 0)[0])
            raise ParameterError(
                f"wall '{self.name}': segment {i} has zero length (point {tuple(seg_a[i])} repeated)"
            )
        if self.kind == "periodic":
            period = v[-1, 0] - v[0, 0]
            if not period > 0:
                raise ParameterError(
                    f"wall '{self.name}': a periodic wall's last point must lie a period to the "
                    f"right of its first (last x > first x), got first x = {v[0, 0]:g}, "
                    f"last x = {v[-1, 0]:g}"
                )
            if v[-1, 1] != v[0, 1]:
                raise ParameterError(
                    f"wall '{self.name}': a periodic wall's period does not close: the last "
                    f"point's y ({v[-1, 1]:g}) must equal the first point's y ({v[0, 1]:g}), "
                    f"which is the next period's first point"
                )
        v.setflags(write=False)
        object.__setattr__(self, "vertices", v)
        object.__setattr__(self, "params", dict(self.params))

    # --- derived properties ---------------------------------------------------------------

    @property
    def periodic(self) -> bool:
        return self.kind == "periodic"

    @property
    def period(self) -> float | None:
        """The wavelength λ of a periodic wall, ``None`` for an arena or open polyline."""
        return float(self.vertices[-1, 0] - self.vertices[0, 0]) if self.periodic else None

    @property
    def segments(self) -> tuple[np.ndarray, np.ndarray]:
        """Start and end points ``(a, b)``, each (n, 2): one period for a periodic wall."""
        return _segments(self.vertices, self.kind)

    @property
    def n_segments(self) -> int:
        return len(self.segments[0])

    def bounds_y(self) -> tuple[float, float]:
        return float(self.vertices[:, 1].min()), float(self.vertices[:, 1].max())

    def points(self, x_min: float | None = None, x_max: float | None = None) -> np.ndarray:
        """The wall's vertices as one chain covering ``[x_min, x_max]`` (for drawing).

        A periodic wall is repeated over enough periods; other walls return their own
        vertices (closed for a polygon) and ignore the range.
        """
        if not self.periodic:
            return np.vstack([self.vertices, self.vertices[:1]]) if self.kind == "polygon" else self.vertices.copy()
        lam = self.period
        x_min = self.vertices[0, 0] if x_min is None else x_min
        x_max = x_min + lam if x_max is None else x_max
        k0 = math.floor((x_min - self.vertices[-1, 0]) / lam)
        k1 = math.ceil((x_max - self.vertices[0, 0]) / lam)
        chunks = [self.vertices[:-1] + [k * lam, 0.0] for k in range(k0, k1 + 1)]
        chunks.append(self.vertices[-1:] + [k1 * lam, 0.0])
        return np.vstack(chunks)

    def describe(self) -> dict:
        """Attributes recorded with every result computed on this wall."""
        d = {"wall": self.name, "wall_kind": self.kind, "wall_segments": self.n_segments}
        if self.periodic:
            d["wavelength"] = self.period
        for key, value in self.params.items():
            d[f"wall_{key}"] = value
        return d

    def to_json(self) -> str:
        """The wall as JSON (name, kind, params, points): enough to rebuild it, arenas included."""
        return json.dumps({"name": self.name, "kind": self.kind, "params": self.params,
                           "points": self.vertices.tolist()})

    # --- compiled geometry --------------------------------------------------------------

    def geometry(self, R: float) -> WallGeometry:
        """Arrays for the compiled sensor, culled for sensor range ``R`` (cached)."""
        R = check_positive("R", R)
        geo = self._cache.get(R)
        if geo is None:
            geo = _build_geometry(self, R)
            self._cache[R] = geo
        return geo

    def __repr__(self) -> str:
        extra = f", period={self.period:g}" if self.periodic else ""
        return f"Wall({self.name!r}, kind={self.kind!r}, segments={self.n_segments}{extra})"


def _segments(v: np.ndarray, kind: str) -> tuple[np.ndarray, np.ndarray]:
    if kind == "polygon":
        return v, np.roll(v, -1, axis=0)
    return v[:-1], v[1:]


# --- built-in walls (MODEL.md's table) --------------------------------------------------


def _shape(amplitude, wavelength):
    return check_positive("amplitude", amplitude), check_positive("wavelength", wavelength)


def square(amplitude: float = WALL_DEFAULTS["amplitude"], wavelength: float = WALL_DEFAULTS["wavelength"]) -> Wall:
    """Square wave: high (y = A) on the first half period, vertical pieces included."""
    A, lam = _shape(amplitude, wavelength)
    pts = [(0, -A), (0, A), (lam / 2, A), (lam / 2, -A), (lam, -A)]
    return Wall(pts, "periodic", "square", {"amplitude": A})


def triangle(amplitude: float = WALL_DEFAULTS["amplitude"], wavelength: float = WALL_DEFAULTS["wavelength"]) -> Wall:
    """Triangle wave rising through 0 at x = 0."""
    A, lam = _shape(amplitude, wavelength)
    pts = [(0, 0), (lam / 4, A), (3 * lam / 4, -A), (lam, 0)]
    return Wall(pts, "periodic", "triangle", {"amplitude": A})


def sawtooth(amplitude: float = WALL_DEFAULTS["amplitude"], wavelength: float = WALL_DEFAULTS["wavelength"]) -> Wall:
    """Rising ramp from −A to A with a vertical drop at each multiple of λ."""
    A, lam = _shape(amplitude, wavelength)
    pts = [(0, -A), (lam, A), (lam, -A)]
    return Wall(pts, "periodic", "sawtooth", {"amplitude": A})


def sine(amplitude: float = WALL_DEFAULTS["amplitude"], wavelength: float = WALL_DEFAULTS["wavelength"],
         n: int = WALL_DEFAULTS["n"]) -> Wall:
    """y = A sin(2πx/λ) sampled at n + 1 evenly spaced x: n segments per period."""
    A, lam = _shape(amplitude, wavelength)
    n = check_steps("n", n)
    x = np.linspace(0.0, lam, n + 1)
    y = A * np.sin(2 * np.pi * x / lam)
    y[-1] = y[0]  # sin(2π) is 2e-16, not 0: the period must close exactly
    return Wall(np.column_stack([x, y]), "periodic", "sine", {"amplitude": A, "n": n})


def flat(wavelength: float = WALL_DEFAULTS["wavelength"]) -> Wall:
    """The line y = 0 (one segment per period)."""
    lam = check_positive("wavelength", wavelength)
    return Wall([(0, 0), (lam, 0)], "periodic", "flat", {})


BUILTIN_WALLS = {"square": square, "triangle": triangle, "sawtooth": sawtooth, "sine": sine, "flat": flat}


def periodic(points, name: str = "custom") -> Wall:
    """A user's periodic wall from one period's vertices."""
    return Wall(points, "periodic", name)


def polyline(points, name: str = "polyline") -> Wall:
    """An open, non-periodic chain of segments."""
    return Wall(points, "polyline", name)


def polygon(points, name: str = "arena") -> Wall:
    """A closed polygon (an arena); the last vertex joins the first."""
    return Wall(points, "polygon", name)


def load_wall(path, kind: str | None = None) -> Wall:
    """Read a wall from a CSV (``x,y`` per line, optional header) or JSON file.

    JSON is either a list of ``[x, y]`` points or an object with ``points`` and
    optionally ``kind`` and ``name``. ``kind`` overrides the file; the default is
    ``periodic``.
    """
    p = Path(path)
    if not p.is_file():
        raise ParameterError(f"wall file {str(p)!r} does not exist")
    name = p.stem
    file_kind = None
    try:
        text = p.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise ParameterError(f"wall file {str(p)!r} cannot be read: {exc}") from None
    if p.suffix.lower() == ".json":
        try:
            obj = json.loads(text)
        except json.JSONDecodeError as exc:
            raise ParameterError(f"wall file {str(p)!r} is not valid JSON: {exc}") from None
        if isinstance(obj, dict):
            if "points" not in obj:
                raise ParameterError(f"wall file {str(p)!r}: a JSON object needs a 'points' list")
            pts, file_kind, name = obj["points"], obj.get("kind"), obj.get("name", name)
        else:
            pts = obj
    elif p.suffix.lower() in (".csv", ".txt"):
        pts = _read_csv_points(p, text)
    else:
        raise ParameterError(f"wall file {str(p)!r}: the suffix must be .csv, .txt or .json")
    try:
        arr = np.array(pts, dtype=np.float64)
    except (TypeError, ValueError):
        raise ParameterError(f"wall file {str(p)!r}: points must be pairs of numbers") from None
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise ParameterError(f"wall file {str(p)!r}: points must be pairs of numbers (x, y), got shape {arr.shape}")
    return Wall(arr, kind or file_kind or "periodic", str(name))


def _read_csv_points(p: Path, text: str) -> list[tuple[float, float]]:
    pts = []
    first = True
    for lineno, line in enumerate(text.splitlines(), 1):
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        cells = [c.strip() for c in line.replace(";", ",").split(",")]
        if len(cells) != 2:
            raise ParameterError(f"wall file {str(p)!r} line {lineno}: expected 'x,y', got {line!r}")
        try:
            pts.append((float(cells[0]), float(cells[1])))
        except ValueError:
            if not first:
                raise ParameterError(f"wall file {str(p)!r} line {lineno}: not numbers: {line!r}") from None
            # the first line may be a header such as "x,y"
        first = False
    return pts


def get_wall(wall, *, amplitude: float = WALL_DEFAULTS["amplitude"], wavelength: float = WALL_DEFAULTS["wavelength"],
             n: int = WALL_DEFAULTS["n"],
             kind: str | None = None) -> Wall:
    """A :class:`Wall` from a Wall, a built-in name, or a path to a CSV/JSON file."""
    if isinstance(wall, Wall):
        return wall
    if not isinstance(wall, (str, Path)):
        raise ParameterError(f"wall must be a Wall, a name ({', '.join(BUILTIN_WALLS)}) or a file path, got {wall!r}")
    name = str(wall)
    if name in BUILTIN_WALLS:
        if name == "sine":
            return sine(amplitude, wavelength, n)
        if name == "flat":
            return flat(wavelength)
        return BUILTIN_WALLS[name](amplitude, wavelength)
    if Path(name).suffix.lower() in (".csv", ".json", ".txt"):
        return load_wall(name, kind)
    raise ParameterError(
        f"unknown wall {name!r}: use one of {', '.join(BUILTIN_WALLS)} or a .csv/.json file of points"
    )


# --- spatial hash ------------------------------------------------------------------------


def _build_tree(seg: np.ndarray):
    """Bounding box tree over consecutive segments: boxes, leaf segment (−1 inner), children.

    A polyline's consecutive segments lie close together, so halving the index range
    gives tight boxes without any spatial sorting.
    """
    boxes, segs, kids = [], [], []

    def build(s0: int, s1: int) -> int:
        i = len(boxes)
        boxes.append((seg[s0:s1, 7].min(), seg[s0:s1, 8].max(), seg[s0:s1, 9].min(), seg[s0:s1, 10].max()))
        segs.append(s0 if s1 - s0 == 1 else -1)
        kids.append(None)
        if s1 - s0 > 1:
            mid = (s0 + s1) // 2
            kids[i] = (build(s0, mid), build(mid, s1))
        return i

    build(0, len(seg))
    return np.array(boxes, dtype=np.float64), np.array(segs, dtype=np.int64), kids


def _build_geometry(wall: Wall, R: float) -> WallGeometry:
    a, b = wall.segments
    d = b - a
    seg = np.empty((len(a), 12))
    seg[:, 0:2] = a
    seg[:, 2:4] = b
    seg[:, 4:6] = d
    seg[:, 6] = d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1]
    seg[:, 7] = np.minimum(a[:, 0], b[:, 0])
    seg[:, 8] = np.maximum(a[:, 0], b[:, 0])
    seg[:, 9] = np.minimum(a[:, 1], b[:, 1])
    seg[:, 10] = np.maximum(a[:, 1], b[:, 1])
    seg[:, 11] = np.sqrt(seg[:, 6])
    node_box, node_seg, kids = _build_tree(seg)

    reach = R * (1.0 + 1e-6) + 1e-9  # conservative: a walk may hold a little too much
    y_lo = float(seg[:, 9].min()) - reach
    y_hi = float(seg[:, 10].max()) + reach
    if wall.periodic:
        period = wall.period
        x_lo, x_hi = 0.0, period
    else:
        period = 0.0
        x_lo = float(seg[:, 7].min()) - reach
        x_hi = float(seg[:, 8].max()) + reach
    # Cells about R/2 wide, but never more than MAX_CELLS of them (a huge arena).
    target = max(config.CELL_FRACTION * R, math.sqrt((x_hi - x_lo) * (y_hi - y_lo) / config.MAX_CELLS))
    nx = max(1, math.ceil((x_hi - x_lo) / target))
    ny = max(1, math.ceil((y_hi - y_lo) / target))
    cell_w = (x_hi - x_lo) / nx
    cell_h = (y_hi - y_lo) / ny

    if wall.periodic:
        m_lo = math.floor((x_lo - reach - node_box[0, 1]) / period) - 1
        m_hi = math.ceil((x_hi + reach - node_box[0, 0]) / period) + 1
        copies = list(range(m_lo, m_hi + 1))
    else:
        copies = [0]

    def gap(i, m, x0, x1, y0, y1):
        shift = m * period
        gx = max(0.0, node_box[i, 0] + shift - x1, x0 - (node_box[i, 1] + shift))
        gy = max(0.0, node_box[i, 2] - y1, y0 - node_box[i, 3])
        return math.hypot(gx, gy)

    nodes, ncopy, skip = [], [], []

    def walk(i, m, rect, centre):
        if gap(i, m, *rect) > reach:
            return
        at = len(nodes)
        nodes.append(i)
        ncopy.append(m)
        skip.append(-1)
        if kids[i] is not None:
            for child in sorted(kids[i], key=lambda c: gap(c, m, *centre)):
                walk(child, m, rect, centre)
        skip[at] = len(nodes)

    ptr = [0]
    for iy in range(ny):
        cy0, cy1 = y_lo + iy * cell_h, y_lo + (iy + 1) * cell_h
        for ix in range(nx):
            cx0, cx1 = x_lo + ix * cell_w, x_lo + (ix + 1) * cell_w
            cx, cy = 0.5 * (cx0 + cx1), 0.5 * (cy0 + cy1)
            centre = (cx, cx, cy, cy)
            for m in sorted(copies, key=lambda m: gap(0, m, *centre)):
                walk(0, m, (cx0, cx1, cy0, cy1), centre)
            ptr.append(len(nodes))
    grid = np.array([x_lo, cell_w, nx, y_lo, cell_h, ny, period, 1.0 if wall.periodic else 0.0])
    return WallGeometry(
        seg=np.ascontiguousarray(seg),
        node_box=node_box,
        node_seg=node_seg,
        cell_ptr=np.array(ptr, dtype=np.int64),
        walk_node=np.array(nodes, dtype=np.int64),
        walk_copy=np.array(ncopy, dtype=np.int64),
        walk_skip=np.array(skip, dtype=np.int64),
        grid=grid,
    )
