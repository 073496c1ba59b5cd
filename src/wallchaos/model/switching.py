"""Switching functions: each seen feature as a smooth piece, and where one piece ends.

The sensor reading is piecewise smooth: between two changes of the seen *feature* (the
closest point inside one segment, one vertex, the crossing of one segment with one edge
ray, or nothing in range) it is a smooth function of the state. This module gives, for a
feature held fixed:

- :func:`held_reading`, its smooth continuation (distance to the segment's line, to the
  vertex, along the edge ray to the segment's line, or R), defined beyond where the
  feature is the one seen, so that an RK4 stage that overshoots a switch still sees one
  smooth piece;
- :func:`margin`, positive while the feature is a valid sensor candidate (the closest
  point inside the segment and inside the sector; the vertex inside the sector; the ray
  crossing inside the segment, ahead of the robot, with the segment's closest point
  hidden) and zero where it stops being one, every term a length;
- :func:`switching`, the switching function of a change F0 → F1,
  ``min(margin(F0), max(c1 − c0, −margin(F1)))``: positive while F0 is valid and F1 is
  not a nearer valid candidate, continuous, and zero exactly at the switch. A change by
  visibility (a point leaving the sector, a foot reaching a segment end) is found by the
  margins, a change by competition (a nearer segment, a vertex) by the difference of the
  two candidate distances, a change of range by ``R − c0``.

A feature is five numbers ``(kind, segment, copy, qx, qy)`` as :func:`sensor_kernel`
reports them; a vertex is identified by its point (two segments share it), the others by
kind, segment and copy (:func:`same_feature`).
"""

from __future__ import annotations

import math

from wallchaos._numba_cache import njit
from wallchaos.model.laws import omega_kernel
from wallchaos.model.rows import P_ALPHA, P_COSPHI, P_LAW, P_PHI, P_R, P_SET, P_SINPHI, P_V
from wallchaos.model.sensor import EDGE_LEFT, EDGE_RIGHT, INTERIOR, NONE, VERTEX

__all__ = ["adjacent_segment", "held_reading", "held_scaled", "margin", "margin_pole_free", "switching",
           "switching_pole_free", "held_rhs", "same_feature", "edge_direction", "law_omega", "bearing_rate",
           "feature_point", "SLIDE"]

#: A held "feature" that is a sliding motion (Filippov) along the surface "vertex q on an
#: edge ray": θ turns with the vertex's bearing, so q stays on the ray (see :func:`bearing_rate`).
SLIDE = 5

#: Two vertex points closer than this (relative to 1 + |q|) are the same vertex: the
#: sensor builds an end point as a + d or as the next copy's start, rounding differently.
_VERTEX_SAME = 1e-9


@njit(error_model="numpy", _nrt=False, inline="always")
def _segment(i, m, geo):
    """Start point, direction, squared length and length of segment i of period copy m."""
    seg = geo[0]
    shift = m * geo[7][6]
    return seg[i, 0] + shift, seg[i, 1], seg[i, 4], seg[i, 5], seg[i, 6], seg[i, 11]


@njit(error_model="numpy", _nrt=False, inline="always")
def edge_direction(kind, hx, hy, prm):
    """The edge ray's direction for the heading (hx, hy) = (cos θ, sin θ): h rotated by ±Φ
    as :func:`~wallchaos.model.sensor.sensor_kernel` rotates it (the same numbers, and no
    trigonometry beyond the heading's own, which the callers share with the velocity)."""
    c = prm[P_COSPHI]
    s = prm[P_SINPHI]
    if kind == EDGE_LEFT:
        return hx * c - hy * s, hx * s + hy * c
    return hx * c + hy * s, hy * c - hx * s


@njit(error_model="numpy", _nrt=False, inline="always")
def _inside(vx, vy, hx, hy, prm):
    """|v| sin(Φ − angle(v, h)): the sensor's own sector test (its cos Φ and sin Φ), without its slack."""
    return (vx * hx + vy * hy) * prm[P_SINPHI] - abs(vx * hy - vy * hx) * prm[P_COSPHI]


@njit(error_model="numpy", _nrt=False, inline="always")
def _edge_reading(kind, i, m, x, y, hx, hy, prm, geo):
    """The held reading of an edge-ray crossing: along the ray to the segment's line."""
    ax, ay, dx, dy, _len2, length = _segment(i, m, geo)
    ex, ey = edge_direction(kind, hx, hy, prm)
    wx = ax - x
    wy = ay - y
    den = ex * dy - ey * dx
    if den == 0.0:
        return math.inf  # the ray parallel to the segment's line: no crossing to continue
    return (wx * dy - wy * dx) / den


@njit(error_model="numpy", _nrt=False)
def held_reading(kind, i, m, qx, qy, x, y, th, prm, geo):
    """The reading at (x, y, θ) if the feature stayed the one seen (its smooth continuation)."""
    if kind == NONE:
        return prm[P_R]
    if kind == VERTEX or kind == SLIDE:
        return math.hypot(qx - x, qy - y)
    if kind == INTERIOR:
        ax, ay, dx, dy, _len2, length = _segment(i, m, geo)
        return abs((x - ax) * dy - (y - ay) * dx) / length
    return _edge_reading(kind, i, m, x, y, math.cos(th), math.sin(th), prm, geo)


@njit(error_model="numpy", _nrt=False)
def margin(kind, i, m, qx, qy, x, y, th, prm, geo):
    """Positive while the feature is a valid candidate of the sensor, zero where it stops."""
    if kind == NONE:
        return math.inf
    full = prm[P_PHI] >= math.pi
    if kind == VERTEX:
        return math.inf if full else _inside(qx - x, qy - y, math.cos(th), math.sin(th), prm)
    ax, ay, dx, dy, len2, length = _segment(i, m, geo)
    u = ((x - ax) * dx + (y - ay) * dy) / len2
    if kind == INTERIOR:
        mg = min(u, 1.0 - u) * length
        if not full:
            mg = min(mg, _inside(ax + u * dx - x, ay + u * dy - y, math.cos(th), math.sin(th), prm))
        return mg
    hx = math.cos(th)
    hy = math.sin(th)
    ex, ey = edge_direction(kind, hx, hy, prm)
    wx = ax - x
    wy = ay - y
    den = ex * dy - ey * dx
    if den == 0.0:
        return -math.inf
    t = (wx * dy - wy * dx) / den
    ur = (wx * ey - wy * ex) / den
    uc = min(max(u, 0.0), 1.0)
    hidden = -_inside(ax + uc * dx - x, ay + uc * dy - y, hx, hy, prm)
    return min(min(ur, 1.0 - ur) * length, t, hidden)


@njit(error_model="numpy", _nrt=False)
def switching(k0, i0, m0, qx0, qy0, k1, i1, m1, qx1, qy1, x, y, th, prm, geo):
    """Switching function of the change F0 → F1 at (x, y, θ): > 0 before it, <= 0 after."""
    c0 = held_reading(k0, i0, m0, qx0, qy0, x, y, th, prm, geo)
    c1 = held_reading(k1, i1, m1, qx1, qy1, x, y, th, prm, geo)
    return min(margin(k0, i0, m0, qx0, qy0, x, y, th, prm, geo),
               max(c1 - c0, -margin(k1, i1, m1, qx1, qy1, x, y, th, prm, geo)))


@njit(error_model="numpy", _nrt=False)
def held_scaled(kind, i, m, qx, qy, x, y, th, prm, geo):
    """The held reading as ``(n, s)`` with s > 0 and reading = n / s: s = |den| / length for
    an edge-ray crossing (its distance (w×d)/den has a pole where the ray turns parallel to
    the segment's line), s = 1 and n = the reading otherwise."""
    if kind != EDGE_LEFT and kind != EDGE_RIGHT:
        return held_reading(kind, i, m, qx, qy, x, y, th, prm, geo), 1.0
    ax, ay, dx, dy, _len2, length = _segment(i, m, geo)
    ex, ey = edge_direction(kind, math.cos(th), math.sin(th), prm)
    wx = ax - x
    wy = ay - y
    den = ex * dy - ey * dx
    if den == 0.0:
        return math.inf, 1.0
    sg = 1.0 if den > 0.0 else -1.0
    return (wx * dy - wy * dx) * sg / length, abs(den) / length


@njit(error_model="numpy", _nrt=False)
def margin_pole_free(kind, i, m, qx, qy, x, y, th, prm, geo):
    """:func:`margin` with its edge-ray terms multiplied by |den| / length > 0 (the same
    sign everywhere, no pole); the other kinds' margins unchanged."""
    if kind != EDGE_LEFT and kind != EDGE_RIGHT:
        return margin(kind, i, m, qx, qy, x, y, th, prm, geo)
    ax, ay, dx, dy, len2, length = _segment(i, m, geo)
    hx = math.cos(th)
    hy = math.sin(th)
    ex, ey = edge_direction(kind, hx, hy, prm)
    wx = ax - x
    wy = ay - y
    den = ex * dy - ey * dx
    if den == 0.0:
        return -math.inf
    sg = 1.0 if den > 0.0 else -1.0
    # ur·|den| = (w×e)·sign(den) and (1 − ur)·|den| = |den| − that; t·|den|/length.
    nu = (wx * ey - wy * ex) * sg
    t = (wx * dy - wy * dx) * sg / length
    u = ((x - ax) * dx + (y - ay) * dy) / len2
    uc = min(max(u, 0.0), 1.0)
    hidden = -_inside(ax + uc * dx - x, ay + uc * dy - y, hx, hy, prm)
    return min(min(nu, abs(den) - nu), t, hidden)


@njit(error_model="numpy", _nrt=False)
def switching_pole_free(k0, i0, m0, qx0, qy0, k1, i1, m1, qx1, qy1, x, y, th, prm, geo):
    """:func:`switching` with the same sign at every state, for the root finder.

    Every term of the min/max is multiplied by a positive factor (the sign of a min or a max
    depends only on its terms' signs): an edge-ray crossing's margin terms and distance by
    |den| / length, where den = e×d is the ray's cross product with the segment, so the
    function has no pole where the ray turns parallel to the segment's line. At a corner
    (the vertex on the ray while the segment is collinear with it, den ~ 1e-9) the
    unscaled margin's ray term swings by O(1) within 1e-10 in time beside terms of 1e-10
    and jumps across the pole to −1.3, and the root finder bisected (~40 evaluations).
    Without edge features it is :func:`switching` bit for bit.
    """
    n0, s0 = held_scaled(k0, i0, m0, qx0, qy0, x, y, th, prm, geo)
    n1, s1 = held_scaled(k1, i1, m1, qx1, qy1, x, y, th, prm, geo)
    d = n1 - n0 if s0 == 1.0 and s1 == 1.0 else n1 * s0 - n0 * s1
    return min(margin_pole_free(k0, i0, m0, qx0, qy0, x, y, th, prm, geo),
               max(d, -margin_pole_free(k1, i1, m1, qx1, qy1, x, y, th, prm, geo)))


@njit(error_model="numpy", _nrt=False)
def held_rhs(kind, i, m, qx, qy, x, y, th, prm, geo):
    """(dx/dt, dy/dt, dθ/dt) with the reading of the held feature."""
    v = prm[P_V]
    hx = math.cos(th)
    hy = math.sin(th)
    if kind == SLIDE:
        return v * hx, v * hy, bearing_rate(qx, qy, x, y, th, prm)
    if kind == EDGE_LEFT or kind == EDGE_RIGHT:
        s = _edge_reading(kind, i, m, x, y, hx, hy, prm, geo)  # the heading's cos and sin shared
    else:
        s = held_reading(kind, i, m, qx, qy, x, y, th, prm, geo)
    return v * hx, v * hy, law_omega(s, prm)


@njit(error_model="numpy", _nrt=False)
def law_omega(s, prm):
    """ω of the run's control law at reading s (as :func:`wallchaos.model.dynamics.rhs_kernel`)."""
    return omega_kernel(int(prm[P_LAW]), s - prm[P_SET], prm[P_ALPHA])


@njit(error_model="numpy", _nrt=False)
def bearing_rate(qx, qy, x, y, th, prm):
    """d/dt of the bearing of the point q seen from the robot: the turn rate that keeps q
    at a fixed angle from the heading, hence on an edge ray (the Filippov sliding motion)."""
    wx = qx - x
    wy = qy - y
    r2 = wx * wx + wy * wy
    if r2 == 0.0:
        return 0.0
    return prm[P_V] * (wy * math.cos(th) - wx * math.sin(th)) / r2


@njit(error_model="numpy", _nrt=False)
def feature_point(kind, i, m, qx, qy, x, y, th, prm, geo):
    """The point the held feature sees at (x, y, θ) (NaN for nothing in range)."""
    if kind == VERTEX or kind == SLIDE:
        return qx, qy
    if kind == NONE:
        return math.nan, math.nan
    ax, ay, dx, dy, len2, _length = _segment(i, m, geo)
    if kind == INTERIOR:
        u = ((x - ax) * dx + (y - ay) * dy) / len2
        return ax + u * dx, ay + u * dy
    t = held_reading(kind, i, m, qx, qy, x, y, th, prm, geo)
    ex, ey = edge_direction(kind, math.cos(th), math.sin(th), prm)
    return x + t * ex, y + t * ey


@njit(error_model="numpy", _nrt=False)
def same_feature(kind, i, m, qx, qy, rep):
    """Is the sensor report ``rep`` (as sensor_kernel returns it) the feature (kind, i, m, q)?"""
    if rep[5] != kind:
        return False
    if kind == NONE:
        return True
    if kind == VERTEX:
        tol = _VERTEX_SAME * (1.0 + abs(qx) + abs(qy))
        return abs(rep[1] - qx) <= tol and abs(rep[2] - qy) <= tol
    return rep[3] == i and rep[4] == m


@njit(error_model="numpy", _nrt=False)
def adjacent_segment(i, m, qx, qy, geo):
    """The other segment (index, copy) that has the vertex q of segment i (copy m) as an end,
    and whether there is one (the next or previous segment, across period copies)."""
    seg = geo[0]
    n = seg.shape[0]
    periodic = geo[7][7] > 0.0
    tol = _VERTEX_SAME * (1.0 + abs(qx) + abs(qy))
    for step in (1, -1):
        j = i + step
        mj = m
        if j == n:
            j = 0
            mj = m + 1 if periodic else m
        elif j < 0:
            j = n - 1
            mj = m - 1 if periodic else m
        ax, ay, dx, dy, _l2, _l = _segment(j, mj, geo)
        for ex, ey in ((ax, ay), (ax + dx, ay + dy)):
            if j != i and abs(ex - qx) <= tol and abs(ey - qy) <= tol:
                return j, mj, True
    return i, m, False
