"""The distance sensor: the nearest wall point inside the field-of-view sector.

MODEL.md's sector is ``S = {q : |q - p| <= R, angle(q - p, h) <= Φ}``. Over one segment
the nearest point of ``segment ∩ S`` is the segment's closest point when that lies in S,
and otherwise one of the segment's crossings with the two edge rays (the distance along a
segment is convex, so leaving the sector can only move the minimum to where the segment
leaves it). :func:`sensor_kernel` therefore tests the closest point first and computes the edge
crossings only for segments whose closest point is hidden.

``sensor_kernel`` is the compiled kernel, pure and on plain arrays; :func:`sense` is the public,
validating wrapper, which also reports what was seen.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from wallchaos._numba_cache import njit

from wallchaos import config
from wallchaos.model.params import DEFAULTS, ParameterError, RobotParams, check_finite
from wallchaos.model.walls import get_wall

__all__ = ["sense", "Reading", "NONE", "INTERIOR", "VERTEX", "EDGE_LEFT", "EDGE_RIGHT", "KIND_NAMES"]

#: What the sensed point was.
NONE = 0         #: nothing within R: the reading is R
INTERIOR = 1     #: the closest point of a segment, inside it
VERTEX = 2       #: a segment's end point (a wall vertex)
EDGE_LEFT = 3    #: where a segment crosses the left sector edge (direction θ + Φ)
EDGE_RIGHT = 4   #: where a segment crosses the right sector edge (direction θ − Φ)
KIND_NAMES = {NONE: "none", INTERIOR: "interior", VERTEX: "vertex",
              EDGE_LEFT: "edge_left", EDGE_RIGHT: "edge_right"}

_PAR = config.PARALLEL_SIN
_COL = config.COLLINEAR_REL
_US = config.U_SLACK
_ON = config.ON_ROBOT_REL
_CULL = 1.0 + config.CULL_SLACK
_CONE = config.CONE_SLACK
_ANG = config.ANGLE_SLACK


@njit(_nrt=False)
def _edge_hit(px, py, ex, ey, ax, ay, dx, dy, length, R):
    """Where the ray p + t e (t >= 0, |e| = 1) meets segment a + u d.

    Returns ``(distance, qx, qy, at_vertex)``, distance inf when they do not meet. The
    point is taken on the segment, at parameter u, and its distance measured directly:
    for a ray nearly parallel to the segment t is ill-conditioned, and this way every
    candidate is a true wall point at its true distance. A crossing within ``U_SLACK``
    beyond an end counts and is that end (a vertex lying exactly on an edge ray must be
    seen whatever the rounding). The range tests use the numerators, multiplied through
    by the sign of the denominator, so the division is paid only for a real crossing.
    """
    wx = ax - px
    wy = ay - py
    den = ex * dy - ey * dx
    if abs(den) > _PAR * length:
        nt = wx * dy - wy * dx
        nu = wx * ey - wy * ex
        if den < 0.0:
            nt = -nt
            nu = -nu
            aden = -den
        else:
            aden = den
        if nt < 0.0 or nu < -_US * aden or nu > (1.0 + _US) * aden:
            return math.inf, 0.0, 0.0, False
        u = (wx * ey - wy * ex) / den
        if u < 0.0:
            return math.sqrt(wx * wx + wy * wy), ax, ay, True
        if u > 1.0:
            qx = ax + dx
            qy = ay + dy
            at_vertex = True
        else:
            qx = ax + u * dx
            qy = ay + u * dy
            at_vertex = False
        vx = qx - px
        vy = qy - py
        return math.sqrt(vx * vx + vy * vy), qx, qy, at_vertex
    # Parallel: only a segment on the ray's own line is seen, at its point nearest p.
    if abs(wx * ey - wy * ex) > _COL * R:
        return math.inf, 0.0, 0.0, False
    ta = wx * ex + wy * ey
    tb = ta + (dx * ex + dy * ey)
    if max(ta, tb) < 0.0:
        return math.inf, 0.0, 0.0, False
    if min(ta, tb) <= 0.0:
        # The segment spans the robot along the ray: its point nearest p is the foot of
        # the perpendicular (at a distance below COLLINEAR_REL·R).
        u = -(wx * dx + wy * dy) / (length * length)
        return abs(wx * dy - wy * dx) / length, ax + u * dx, ay + u * dy, False
    if ta <= tb:
        return math.sqrt(wx * wx + wy * wy), ax, ay, True
    qx = ax + dx
    qy = ay + dy
    vx = qx - px
    vy = qy - py
    return math.sqrt(vx * vx + vy * vy), qx, qy, True


@njit(_nrt=False)
def _box_hidden(x0, x1, y0, y1, lx, ly, rx, ry, wide, eps):
    """True when the box (relative to p) lies wholly outside the sector's cone.

    With Φ < π/2 the cone is the intersection of the half-planes left of the right edge
    (cross(e_R, w) >= 0) and right of the left edge (cross(e_L, w) <= 0); with Φ >= π/2
    the hidden part is the intersection of their complements, a convex wedge behind the
    robot. The extreme of a linear function over a box is at a corner picked by signs.
    """
    # max over the box of cross(e_R, w) = rx*wy - ry*wx, and min of cross(e_L, w).
    max_cr = rx * (y1 if rx > 0.0 else y0) - ry * (x0 if ry > 0.0 else x1)
    min_cl = lx * (y0 if lx > 0.0 else y1) - ly * (x1 if ly > 0.0 else x0)
    if not wide:
        return max_cr < -eps or min_cl > eps
    min_cr = rx * (y0 if rx > 0.0 else y1) - ry * (x1 if ry > 0.0 else x0)
    max_cl = lx * (y1 if lx > 0.0 else y0) - ly * (x0 if ly > 0.0 else x1)
    return max_cr < -eps and min_cl > eps and min_cr < -eps and max_cl > eps


@njit(_nrt=False)
def sensor_kernel(px, py, hx, hy, cphi, sphi, full, R, geo):
    """Sensor reading at p = (px, py) heading h = (hx, hy); Φ given by its cos and sin.

    ``full`` is True when Φ = π (the sector is the whole disc). ``geo`` is a
    :class:`~wallchaos.model.walls.WallGeometry` as a plain tuple, built for a range >= R.
    Returns ``(s, qx, qy, segment, copy, kind)``: the reading, the sensed point, its
    segment (index within one period), the period copy the segment belongs to, and what
    the point was (NONE, INTERIOR, VERTEX, EDGE_LEFT, EDGE_RIGHT).

    Culling never changes the result: a block or segment is skipped only when a lower
    bound of its distance exceeds the best reading so far (with a relative margin), or
    when it lies wholly outside the sector's cone (with an absolute margin).
    """
    seg, node_box, node_seg, cell_ptr, walk_node, walk_copy, walk_skip, grid = geo
    best = R
    best2 = R * R
    bqx = math.nan
    bqy = math.nan
    bseg = -1
    bcopy = 0
    bkind = NONE

    if not (math.isfinite(px) and math.isfinite(py)):
        # A state that is no longer finite sees nothing. Left to the grid lookup below, its
        # cell index (int() of NaN) is undefined and the walk read outside the tables.
        return best, bqx, bqy, bseg, bcopy, bkind
    period = grid[6]
    nx = int(grid[2])
    ny = int(grid[5])
    if grid[7] > 0.0:
        k = math.floor(px / period)
        xr = px - k * period
    else:
        k = 0.0
        xr = px
    fx = (xr - grid[0]) / grid[1]
    fy = (py - grid[3]) / grid[4]
    if fy < 0.0 or fy >= ny:
        return best, bqx, bqy, bseg, bcopy, bkind
    if grid[7] > 0.0:
        ix = min(max(int(fx), 0), nx - 1)  # rounding can put xr a hair outside [0, λ)
    else:
        if fx < 0.0 or fx >= nx:
            return best, bqx, bqy, bseg, bcopy, bkind
        ix = int(fx)
    cell = int(fy) * nx + ix
    kk = int(k)

    # Edge directions: h rotated by +Φ (left) and −Φ (right).
    lx = hx * cphi - hy * sphi
    ly = hx * sphi + hy * cphi
    rx_ = hx * cphi + hy * sphi
    ry_ = hy * cphi - hx * sphi
    wide = cphi <= 0.0
    eps = _CONE * R
    on2 = (_ON * R) * (_ON * R)

    # Walk the cell's tree nodes, near ones first; a dismissed node skips its subtree.
    q = cell_ptr[cell]
    end = cell_ptr[cell + 1]
    while q < end:
        node = walk_node[q]
        m = kk + walk_copy[q]
        shift = m * period
        bx0 = node_box[node, 0] + shift - px
        bx1 = node_box[node, 1] + shift - px
        by0 = node_box[node, 2] - py
        by1 = node_box[node, 3] - py
        gx = max(bx0, 0.0, -bx1)
        gy = max(by0, 0.0, -by1)
        if gx * gx + gy * gy > best2 * _CULL or (
                not full and _box_hidden(bx0, bx1, by0, by1, lx, ly, rx_, ry_, wide, eps)):
            q = walk_skip[q]
            continue
        q += 1
        i = node_seg[node]
        if i < 0:
            continue  # an inner node that may hold something: descend
        ax = seg[i, 0] + shift
        ay = seg[i, 1]
        dx = seg[i, 4]
        dy = seg[i, 5]
        len2 = seg[i, 6]
        num = (px - ax) * dx + (py - ay) * dy
        if num <= 0.0:
            qx = ax
            qy = ay
            kind = VERTEX
        else:
            u = num / len2
            if u >= 1.0:
                qx = seg[i, 2] + shift
                qy = seg[i, 3]
                kind = VERTEX
            else:
                qx = ax + u * dx
                qy = ay + u * dy
                kind = INTERIOR
        vx = qx - px
        vy = qy - py
        d2 = vx * vx + vy * vy
        if d2 >= best2:
            continue  # no point of this segment is nearer than the best so far
        # angle(v, h) <= Φ  <=>  sin(Φ − angle) >= 0  <=>  (v·h) sin Φ − |v×h| cos Φ >= 0,
        # which resolves angles to rounding level even for tiny Φ (a cosine test
        # cannot tell angles below 1e-8 apart); ANGLE_SLACK keeps a point that lies on
        # an edge ray in exact arithmetic inside whatever the rounding of cos Φ.
        d = math.sqrt(d2)
        if full or d2 <= on2 or (vx * hx + vy * hy) * sphi - abs(vx * hy - vy * hx) * cphi >= -_ANG * d:
            best = d
            best2 = d2
            bqx = qx
            bqy = qy
            bseg = i
            bcopy = m
            bkind = kind
            continue
        # The closest point is hidden: the nearest visible point is where the segment
        # enters the sector, on one of the two edge rays.
        length = seg[i, 11]
        for side in range(2):
            ex = lx if side == 0 else rx_
            ey = ly if side == 0 else ry_
            t, qx, qy, at_vertex = _edge_hit(px, py, ex, ey, ax, ay, dx, dy, length, R)
            if t < best:
                best = t
                best2 = t * t  # sqrt(fl(t*t)) == t, so the d2 >= best2 test stays exact
                bqx = qx
                bqy = qy
                bseg = i
                bcopy = m
                bkind = VERTEX if at_vertex else (EDGE_LEFT if side == 0 else EDGE_RIGHT)
    return best, bqx, bqy, bseg, bcopy, bkind


@njit(_nrt=False)
def _sense_many(px, py, theta, phi, R, geo, out_s, out_q, out_seg, out_copy, out_kind):
    """Readings at many poses (one Φ and R), for the public :func:`sense` and the tests."""
    cphi = math.cos(phi)
    sphi = math.sin(phi)
    full = phi >= math.pi
    for n in range(px.shape[0]):
        s, qx, qy, i, m, kind = sensor_kernel(px[n], py[n], math.cos(theta[n]), math.sin(theta[n]),
                                       cphi, sphi, full, R, geo)
        out_s[n] = s
        out_q[n, 0] = qx
        out_q[n, 1] = qy
        out_seg[n] = i
        out_copy[n] = m
        out_kind[n] = kind


@dataclass(frozen=True)
class Reading:
    """What the sensor saw at each pose (arrays shaped like the inputs).

    s : reading (distance, ≤ R). point : (..., 2) sensed point, NaN when nothing seen.
    segment : index of the segment within one period (−1 when nothing seen).
    copy : period copy of that segment (its vertices are shifted by copy·λ).
    kind : NONE, INTERIOR, VERTEX, EDGE_LEFT or EDGE_RIGHT (see ``KIND_NAMES``).
    """

    s: np.ndarray
    point: np.ndarray
    segment: np.ndarray
    copy: np.ndarray
    kind: np.ndarray


def sense(wall, x, y, theta, *, phi, R: float = DEFAULTS["R"], return_details: bool = False):
    """The sensor reading at pose(s) ``(x, y, θ)``.

    Parameters
    ----------
    wall : Wall or str
        The wall (a :class:`~wallchaos.model.walls.Wall`, a built-in name or a file path).
    x, y, theta : float or array_like
        Position and heading (radians, counter-clockwise from +x); broadcast together.
    phi : float or str
        Half field of view Φ, 0 < Φ ≤ π.
    R : float, default 4
        Sensor range, > 0.
    return_details : bool, default False
        Return a :class:`Reading` (value, sensed point, segment, kind) instead of s.
    """
    wall = get_wall(wall)
    p = RobotParams(phi=phi, R=R, r=0.0)
    try:
        bx, by, bt = np.broadcast_arrays(np.asarray(x, float), np.asarray(y, float), np.asarray(theta, float))
    except ValueError:
        raise ParameterError("x, y and theta must broadcast to one shape") from None
    for name, arr in (("x", bx), ("y", by), ("theta", bt)):
        if not np.isfinite(arr).all():
            check_finite(name, arr[~np.isfinite(arr)].flat[0])
    shape = bx.shape
    px, py, pt = (np.ascontiguousarray(a.ravel()) for a in (bx, by, bt))
    n = px.size
    out_s = np.empty(n)
    out_q = np.empty((n, 2))
    out_seg = np.empty(n, np.int64)
    out_copy = np.empty(n, np.int64)
    out_kind = np.empty(n, np.int64)
    _sense_many(px, py, pt, p.phi, p.R, tuple(wall.geometry(p.R)), out_s, out_q, out_seg, out_copy, out_kind)
    if not return_details:
        return out_s.reshape(shape) if shape else float(out_s[0])
    return Reading(out_s.reshape(shape), out_q.reshape(shape + (2,)), out_seg.reshape(shape),
                   out_copy.reshape(shape), out_kind.reshape(shape))
