"""The nearest point of another robot's disc inside the field-of-view sector (MODEL.md, "A swarm").

For a disc of centre c and radius ρ seen from p with heading h, MODEL.md's candidates are:

- p inside or on the disc (|c − p| ≤ ρ): the distance is 0;
- the disc's point nearest p, at |c − p| − ρ along the line to c, if that point is in S
  (its direction is that of c − p, so the angle test is the one the wall sensor uses);
- the first intersection of each edge ray (θ ± Φ) with the circle, at t ≤ R.

The least of these that exists is the distance to ``disc ∩ S`` (distance to p is convex
over the disc, so when its minimiser is hidden the minimum moves onto the sector's
boundary, an edge ray or the range circle, where the reading is R anyway).

:func:`disc_kernel` is the compiled kernel on a relative vector and precomputed edge
directions, so the swarm pays for the rotation once per robot and stage;
:func:`disc_distance` is the validating public wrapper.
"""

from __future__ import annotations

import math

import numpy as np
from wallchaos._numba_cache import njit

from wallchaos import config
from wallchaos.model.params import ParameterError, check_finite, check_positive, parse_phi

__all__ = ["disc_distance", "ROBOT_INSIDE", "ROBOT_NEAREST", "ROBOT_EDGE_LEFT", "ROBOT_EDGE_RIGHT",
           "ROBOT_KIND_NAMES"]

#: What was seen of a robot (numbered after the wall sensor's kinds 0–4).
ROBOT_INSIDE = 5      #: the sensing robot is inside or on the other's disc: distance 0
ROBOT_NEAREST = 6     #: the disc's point nearest the sensing robot
ROBOT_EDGE_LEFT = 7   #: where the left edge ray (θ + Φ) first meets the circle
ROBOT_EDGE_RIGHT = 8  #: where the right edge ray (θ − Φ) first meets the circle
ROBOT_KIND_NAMES = {ROBOT_INSIDE: "robot_inside", ROBOT_NEAREST: "robot_nearest",
                    ROBOT_EDGE_LEFT: "robot_edge_left", ROBOT_EDGE_RIGHT: "robot_edge_right"}

_ANG = config.ANGLE_SLACK
_FAR = config.SWARM_CULL_SLACK
_RAY = config.SWARM_RAY_SLACK
_ON = config.ON_ROBOT_REL


@njit(_nrt=False, inline="always")
def _ray_circle(wx, wy, ex, ey, rho):
    """Distance along the ray p + t e (|e| = 1) to its first meeting with the circle |q − c| = ρ.

    ``w = c − p`` with p outside the disc, so both roots have the sign of ``b = e·w``.
    Written as the textbook ``b − sqrt(ρ² − h²)`` with h the perpendicular distance of c
    from the ray's line; the naive twin uses the same two products, so a ray tangent to
    the circle (h = ρ in exact arithmetic) is decided alike by both.
    """
    b = ex * wx + ey * wy
    if b < 0.0:
        return math.inf
    h = ex * wy - ey * wx
    if abs(h) > rho + _RAY * b:
        return math.inf
    # Within SWARM_RAY_SLACK of tangent (or of passing through a point disc) counts as
    # touching: the angle test cannot place a direction closer than that to an edge ray.
    disc = max(rho * rho - h * h, 0.0)
    return max(b - math.sqrt(disc), 0.0)  # p is outside: below 0 only by rounding, p on the circle


@njit(_nrt=False, inline="always")
def disc_kernel(wx, wy, hx, hy, lx, ly, rx, ry, cphi, sphi, full, R, rho):
    """Distance from p to the nearest point of the disc (centre p + w, radius ρ) in the sector.

    ``(hx, hy)`` is the heading, ``(lx, ly)`` and ``(rx, ry)`` the left and right edge
    directions (the heading rotated by ±Φ, computed as in ``sensor_kernel``), ``full``
    True when Φ = π. Returns ``(t, kind)``: t is inf when no point of the disc is in the
    sector within R; kind is one of the ROBOT_* numbers (0 when nothing is seen).
    """
    d2 = wx * wx + wy * wy
    if d2 <= rho * rho:
        return 0.0, ROBOT_INSIDE
    d = math.sqrt(d2)
    near = d - rho
    if near > R + _FAR * (R + d):
        return math.inf, 0  # every point of the disc is out of range, with room for rounding
    # The nearest point lies along w: the wall sensor's test sin(Φ − angle(w, h)) >= 0. A
    # point within ON_ROBOT_REL·R of p is p itself, which belongs to the sector (MODEL.md),
    # as for wall points: its direction is rounding noise.
    if near <= R and (full or near <= _ON * R
                      or (wx * hx + wy * hy) * sphi - abs(wx * hy - wy * hx) * cphi >= -_ANG * d):
        return near, ROBOT_NEAREST
    t_l = _ray_circle(wx, wy, lx, ly, rho)
    t_r = _ray_circle(wx, wy, rx, ry, rho)
    if t_l <= t_r:
        if t_l <= R:
            return t_l, ROBOT_EDGE_LEFT
    elif t_r <= R:
        return t_r, ROBOT_EDGE_RIGHT
    return math.inf, 0


@njit(_nrt=False)
def _disc_many(px, py, theta, cx, cy, phi, R, rho, out_t, out_kind):
    cphi = math.cos(phi)
    sphi = math.sin(phi)
    full = phi >= math.pi
    for n in range(px.shape[0]):
        hx = math.cos(theta[n])
        hy = math.sin(theta[n])
        lx = hx * cphi - hy * sphi
        ly = hx * sphi + hy * cphi
        rx = hx * cphi + hy * sphi
        ry = hy * cphi - hx * sphi
        t, k = disc_kernel(cx[n] - px[n], cy[n] - py[n], hx, hy, lx, ly, rx, ry, cphi, sphi, full, R, rho[n])
        out_t[n] = t
        out_kind[n] = k


def disc_distance(x, y, theta, cx, cy, *, phi, R: float | None = None, radius=None, return_kind: bool = False):
    """Distance from pose(s) ``(x, y, θ)`` to the nearest point of disc(s) ``(cx, cy, radius)`` in the sector.

    Every array argument broadcasts with the others. Returns inf where no point of the
    disc is in the sector within R (the sensor then reads something else, or R). With
    ``return_kind`` also returns the ROBOT_* kind of each (0 for nothing seen).
    """
    from wallchaos.model.params import DEFAULTS

    R = check_positive("R", DEFAULTS["R"] if R is None else R)
    phi_v = parse_phi(phi)
    if not 0.0 < phi_v <= math.pi:
        raise ParameterError(f"phi must be in (0, pi], got {phi!r}")
    radius = config.SWARM_RADIUS if radius is None else radius
    try:
        arrs = np.broadcast_arrays(*(np.asarray(a, float) for a in (x, y, theta, cx, cy, radius)))
    except (TypeError, ValueError):
        raise ParameterError("x, y, theta, cx, cy and radius must be numbers that broadcast together") from None
    for name, arr in zip(("x", "y", "theta", "cx", "cy", "radius"), arrs):
        if not np.isfinite(arr).all():
            check_finite(name, arr[~np.isfinite(arr)].flat[0])
    if (arrs[5] < 0).any():
        raise ParameterError(f"radius must be >= 0, got {float(arrs[5][arrs[5] < 0].flat[0])!r}")
    shape = arrs[0].shape
    flat = [np.ascontiguousarray(a.ravel()) for a in arrs]
    out_t = np.empty(flat[0].size)
    out_k = np.empty(flat[0].size, np.int64)
    _disc_many(flat[0], flat[1], flat[2], flat[3], flat[4], phi_v, R, flat[5], out_t, out_k)
    t = out_t.reshape(shape) if shape else float(out_t[0])
    if return_kind:
        return t, (out_k.reshape(shape) if shape else int(out_k[0]))
    return t
