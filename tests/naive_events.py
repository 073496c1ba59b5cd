"""Naive references for the event-located method: plain Python, every candidate enumerated.

``feature`` names what MODEL.md's sensor sees, in exact terms (the nearest candidate, its
kind and segment, with none of the kernel's rounding slack at sector edges and segment
ends); ``held_reading`` is each feature's smooth
continuation, computed from angles and a 2×2 solve rather than the kernel's cross
products; ``locate_by_bisection`` finds where the seen feature changes along the RK4
sub-step map z_F(τ) by bisecting τ on the *state*: it asks the naive sensor at z_F(τ)
whether it still sees F, never a switching function.
"""

from __future__ import annotations

import math

import naive

INTERIOR, VERTEX, EDGE_LEFT, EDGE_RIGHT, NONE = "interior", "vertex", "edge_left", "edge_right", "none"


def _in_sector(x, y, theta, phi, R, q):
    """MODEL.md's sector, exactly: no slack at its edges (the kernel's slack is ~1e-15)."""
    dist = math.hypot(q[0] - x, q[1] - y)
    if dist > R:
        return False
    if dist == 0.0 or phi >= math.pi:
        return True
    return abs(math.remainder(math.atan2(q[1] - y, q[0] - x) - theta, 2 * math.pi)) <= phi


def _ray_hit(x, y, psi, a, d):
    """(t, u) where the ray p + t(cos ψ, sin ψ), t >= 0, meets a + u d, 0 <= u <= 1 (None if not)."""
    e = (math.cos(psi), math.sin(psi))
    det = -e[0] * d[1] + e[1] * d[0]
    if det == 0.0:
        return None
    r = (a[0] - x, a[1] - y)
    t = (-r[0] * d[1] + r[1] * d[0]) / det
    u = (e[0] * r[1] - e[1] * r[0]) / det
    if t < 0 or not 0.0 <= u <= 1.0:
        return None
    return t, u


def _candidates(wall, x, y, theta, phi, R):
    """Every visible candidate (distance, kind, segment, copy, point) of MODEL.md's sensor."""
    out = []
    for a, b, d, i, m in naive.wall_segments_near(wall, x, R):
        len2 = d[0] ** 2 + d[1] ** 2
        u = ((x - a[0]) * d[0] + (y - a[1]) * d[1]) / len2
        if u <= 0:
            q, kind = a, VERTEX
        elif u >= 1:
            q, kind = b, VERTEX
        else:
            q, kind = (a[0] + u * d[0], a[1] + u * d[1]), INTERIOR
        if _in_sector(x, y, theta, phi, R, q):
            out.append((math.hypot(q[0] - x, q[1] - y), kind, i, m, q))
            continue  # the closest point is seen: no edge crossing of this segment is nearer
        for side, psi in ((EDGE_LEFT, theta + phi), (EDGE_RIGHT, theta - phi)):
            hit = _ray_hit(x, y, psi, a, d)
            if hit is not None and hit[0] <= R:
                t, uu = hit
                if uu == 0.0 or uu == 1.0:
                    out.append((t, VERTEX, i, m, a if uu == 0.0 else b))
                else:
                    out.append((t, side, i, m, (x + t * math.cos(psi), y + t * math.sin(psi))))
    return out


def feature(wall, x, y, theta, phi, R):
    """What the sensor sees: (kind, segment, copy, point); a vertex is named by its point."""
    cands = _candidates(wall, x, y, theta, phi, R)
    if not cands or min(c[0] for c in cands) > R:
        return (NONE, -1, 0, None)
    dist, kind, i, m, q = min(cands, key=lambda c: c[0])
    return (kind, i, m, q)


def same(f, g):
    if f[0] != g[0]:
        return False
    if f[0] == NONE:
        return True
    if f[0] == VERTEX:
        return math.hypot(f[3][0] - g[3][0], f[3][1] - g[3][1]) <= 1e-9 * (1 + abs(f[3][0]))
    return f[1] == g[1] and f[2] == g[2]


def held_reading(wall, f, x, y, theta, phi, R):
    """The feature's smooth continuation at (x, y, θ)."""
    kind = f[0]
    if kind == NONE:
        return R
    if kind == VERTEX:
        return math.hypot(f[3][0] - x, f[3][1] - y)
    a_all, b_all = wall.segments
    shift = f[2] * (wall.period or 0.0)
    a = (a_all[f[1]][0] + shift, a_all[f[1]][1])
    b = (b_all[f[1]][0] + shift, b_all[f[1]][1])
    ang = math.atan2(b[1] - a[1], b[0] - a[0])
    if kind == INTERIOR:
        # distance to the line: |component of p − a normal to the segment|
        return abs(-(x - a[0]) * math.sin(ang) + (y - a[1]) * math.cos(ang))
    psi = theta + phi if kind == EDGE_LEFT else theta - phi
    # p + t (cos ψ, sin ψ) = a + s (cos ang, sin ang): Cramer's rule for t.
    m11, m12, r1 = math.cos(psi), -math.cos(ang), a[0] - x
    m21, m22, r2 = math.sin(psi), -math.sin(ang), a[1] - y
    return (r1 * m22 - m12 * r2) / (m11 * m22 - m12 * m21)


def substep(wall, state, tau, f, *, phi, v=1.0, alpha=1.0, R=4.0, r=3.0):
    """One RK4 sub-step of length τ with the feature held (the reading its continuation)."""
    def rhs(s):
        return (v * math.cos(s[2]), v * math.sin(s[2]), alpha * (held_reading(wall, f, *s, phi, R) - r))

    k1 = rhs(state)
    k2 = rhs(tuple(state[j] + 0.5 * tau * k1[j] for j in range(3)))
    k3 = rhs(tuple(state[j] + 0.5 * tau * k2[j] for j in range(3)))
    k4 = rhs(tuple(state[j] + tau * k3[j] for j in range(3)))
    return tuple(state[j] + tau / 6 * (k1[j] + 2 * k2[j] + 2 * k3[j] + k4[j]) for j in range(3))


def locate_by_bisection(wall, state, tau_max, *, phi, R=4.0, **kw):
    """The instant in (0, τ_max] at which the seen feature stops being the start's, by bisection
    on τ of "the naive sensor at z_F(τ) still sees F" (None when it does at τ_max too)."""
    f = feature(wall, *state, phi, R)
    if same(f, feature(wall, *substep(wall, state, tau_max, f, phi=phi, R=R, **kw), phi, R)):
        return None
    lo, hi = 0.0, tau_max
    while hi - lo > 1e-17:
        mid = 0.5 * (lo + hi)
        if mid in (lo, hi):
            break
        if same(f, feature(wall, *substep(wall, state, mid, f, phi=phi, R=R, **kw), phi, R)):
            lo = mid
        else:
            hi = mid
    return hi


def tangential(wall, state, tau, *, phi, R=4.0, **kw):
    """Is the switch at τ one between closest points meeting at a segment end (the nearest two
    candidates of the start feature's continuation at τ equally far to 1e-12, at one point)?"""
    f = feature(wall, *state, phi, R)
    z = substep(wall, state, tau, f, phi=phi, R=R, **kw)
    cands = sorted(_candidates(wall, *z, phi, R))
    if len(cands) < 2 or cands[0][1] not in (INTERIOR, VERTEX) or cands[1][1] not in (INTERIOR, VERTEX):
        return False
    (d0, _k0, _i0, _m0, q0), (d1, _k1, _i1, _m1, q1) = cands[0], cands[1]
    return abs(d0 - d1) <= 1e-12 * (1 + d0) and math.hypot(q0[0] - q1[0], q0[1] - q1[1]) <= 1e-6
