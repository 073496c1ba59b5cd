"""Deliberately naive references for the compiled kernels, written for clarity, not speed.

Plain Python floats, no culling beyond enumerating the period copies that can be within
R, and every candidate point of MODEL.md computed and filtered explicitly. The fast code
is checked against these on many seeded and property-generated cases.
"""

from __future__ import annotations

import math

from wallchaos import config
from wallchaos.model.params import DEFAULTS


def wall_segments_near(wall, x, R):
    """Every segment (a, b) of the wall, as absolute points, that could be within R of x."""
    a_all, b_all = wall.segments
    if not wall.periodic:
        return [((a[0], a[1]), (b[0], b[1]), (b[0] - a[0], b[1] - a[1]), i, 0)
                for i, (a, b) in enumerate(zip(a_all.tolist(), b_all.tolist()))]
    lam = wall.period
    vx = wall.vertices[:, 0]
    m_lo = math.floor((x - R - vx.max()) / lam) - 1
    m_hi = math.ceil((x + R - vx.min()) / lam) + 1
    out = []
    for m in range(m_lo, m_hi + 1):
        shift = m * lam
        for i, (a, b) in enumerate(zip(a_all.tolist(), b_all.tolist())):
            d = (b[0] - a[0], b[1] - a[1])
            out.append(((a[0] + shift, a[1]), (b[0] + shift, b[1]), d, i, m))
    return out


def in_sector(p, theta, phi, R, q):
    """Is q in S = {|q - p| <= R, angle(q - p, h) <= Φ}? (p itself is in S.)"""
    vx, vy = q[0] - p[0], q[1] - p[1]
    dist = math.sqrt(vx * vx + vy * vy)
    if dist > R:
        return False
    if dist <= config.ON_ROBOT_REL * R or phi >= math.pi:
        return True
    hx, hy = math.cos(theta), math.sin(theta)
    angle = math.atan2(abs(hx * vy - hy * vx), hx * vx + hy * vy)
    return angle <= phi + config.ANGLE_SLACK


def ray_hit(p, e, a, d, R):
    """Distance from p to where the ray p + t e (t >= 0) meets the segment a + u d, or None.

    The point is taken on the segment (at u) and its distance measured, so that it is a
    true wall point even where the ray is nearly parallel to the segment.
    """
    wx, wy = a[0] - p[0], a[1] - p[1]
    den = e[0] * d[1] - e[1] * d[0]
    length = math.sqrt(d[0] * d[0] + d[1] * d[1])
    if abs(den) > config.PARALLEL_SIN * length:
        t = (wx * d[1] - wy * d[0]) / den
        u = (wx * e[1] - wy * e[0]) / den
        if t < 0 or not -config.U_SLACK <= u <= 1 + config.U_SLACK:
            return None
        u = min(max(u, 0.0), 1.0)  # a rounding error beyond an end is that end
        q = (a[0] + u * d[0], a[1] + u * d[1]) if u < 1 else (a[0] + d[0], a[1] + d[1])
        return math.sqrt((q[0] - p[0]) ** 2 + (q[1] - p[1]) ** 2)
    # Parallel: seen only when the segment lies along the ray, at its point nearest p.
    if abs(wx * e[1] - wy * e[0]) > config.COLLINEAR_REL * R:
        return None
    ta = wx * e[0] + wy * e[1]
    tb = (wx + d[0]) * e[0] + (wy + d[1]) * e[1]
    if max(ta, tb) < 0:
        return None
    if min(ta, tb) <= 0:
        # The segment spans the robot along the ray: its point nearest p is the foot of
        # the perpendicular (0 when it truly passes through p, ~1e-12 when it grazes).
        return abs(wx * d[1] - wy * d[0]) / length
    q = a if ta <= tb else (a[0] + d[0], a[1] + d[1])
    return math.sqrt((q[0] - p[0]) ** 2 + (q[1] - p[1]) ** 2)


def sense(wall, x, y, theta, phi, R):
    """MODEL.md's reading: min(R, every candidate point of every segment that lies in S)."""
    p = (x, y)
    candidates = [R]
    # The edge rays: the heading h = (cos θ, sin θ) rotated by +Φ and by −Φ.
    hx, hy = math.cos(theta), math.sin(theta)
    c, s = math.cos(phi), math.sin(phi)
    edges = [(hx * c - hy * s, hx * s + hy * c), (hx * c + hy * s, hy * c - hx * s)]
    for a, b, d, _, _ in wall_segments_near(wall, x, R):
        len2 = d[0] * d[0] + d[1] * d[1]
        u = ((x - a[0]) * d[0] + (y - a[1]) * d[1]) / len2
        if u <= 0:
            q = a
        elif u >= 1:
            q = b
        else:
            q = (a[0] + u * d[0], a[1] + u * d[1])
        if in_sector(p, theta, phi, R, q):
            candidates.append(math.sqrt((q[0] - x) ** 2 + (q[1] - y) ** 2))
        for e in edges:
            t = ray_hit(p, e, a, d, R)
            if t is not None and t <= R:
                candidates.append(t)
    return min(candidates)


def sampled_min(wall, x, y, theta, phi, R, spacing, widen=False):
    """Brute force: the least distance over points sampled every ``spacing`` along each segment.

    With ``widen`` the sector is enlarged just enough that the sample nearest the exact
    minimiser is always inside it (by the angle that half a spacing can subtend, and by
    the spacing in range), so the exact reading is at least this minus the spacing.
    """
    best = R
    for a, b, d, _, _ in wall_segments_near(wall, x, R + spacing):
        length = math.hypot(*d)
        n = max(1, math.ceil(length / spacing))
        for j in range(n + 1):
            u = j / n
            q = (a[0] + u * d[0], a[1] + u * d[1])
            dist = math.hypot(q[0] - x, q[1] - y)
            if widen:
                slack = math.pi if dist <= spacing else math.asin(min(1.0, spacing / dist)) + 1e-9
                ok = dist <= R + spacing and in_sector((x, y), theta, min(math.pi, phi + slack), R + spacing, q)
            else:
                ok = in_sector((x, y), theta, phi, R, q)
            if ok:
                best = min(best, dist)
    return best


def rhs(wall, state, v, alpha, R, r, phi):
    x, y, th = state
    s = sense(wall, x, y, th, phi, R)
    return (v * math.cos(th), v * math.sin(th), alpha * (s - r)), s


def rk4_step(wall, state, v, alpha, R, r, phi, dt):
    """One classic RK4 step, the sensor evaluated at every stage."""
    k1, s = rhs(wall, state, v, alpha, R, r, phi)
    s2 = tuple(state[i] + 0.5 * dt * k1[i] for i in range(3))
    k2, _ = rhs(wall, s2, v, alpha, R, r, phi)
    s3 = tuple(state[i] + 0.5 * dt * k2[i] for i in range(3))
    k3, _ = rhs(wall, s3, v, alpha, R, r, phi)
    s4 = tuple(state[i] + dt * k3[i] for i in range(3))
    k4, _ = rhs(wall, s4, v, alpha, R, r, phi)
    new = tuple(state[i] + dt / 6.0 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]) for i in range(3))
    return new, s


def trajectory(wall, x0, y0, theta0, steps, *, phi, v=DEFAULTS["v"], alpha=DEFAULTS["alpha"], R=DEFAULTS["R"],
               r=DEFAULTS["r"], dt=DEFAULTS["dt"]):
    """Rows (t, x, y, θ unwrapped, s) for steps + 1 states."""
    state = (x0, y0, theta0)
    rows = []
    for n in range(steps):
        new, s = rk4_step(wall, state, v, alpha, R, r, phi, dt)
        rows.append((n * dt, state[0], state[1], state[2], s))
        state = new
    rows.append((steps * dt, state[0], state[1], state[2], sense(wall, *state, phi, R)))
    return rows


def wrap(theta):
    """θ wrapped to (−π, π]."""
    w = theta % (2 * math.pi)
    return w - 2 * math.pi if w > math.pi else w


def section(rows, lam):
    """MODEL.md's Poincaré section of trajectory rows: (k, t, y, θ wrapped, direction)."""
    out = []
    for (t0, x0, y0, th0, _), (t1, x1, y1, th1, _) in zip(rows, rows[1:]):
        c0, c1 = math.floor(x0 / lam), math.floor(x1 / lam)
        if c0 == c1:
            continue
        if x1 > x0:
            k, direction = c1, 1
        else:
            k, direction = c0, -1
        f = (k * lam - x0) / (x1 - x0)
        out.append((k, t0 + f * (t1 - t0), y0 + f * (y1 - y0), wrap(th0 + f * (th1 - th0)), direction))
    return out
