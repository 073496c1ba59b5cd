"""Naive references for the swarm: the disc-in-sector distance and a brute-force swarm integrator.

Plain Python floats, every other robot looked at (no cell list, no culling), every
candidate of MODEL.md's "A swarm" computed and filtered explicitly, the wall read by
``naive.sense``. The edge directions, the perpendicular distance of a disc's centre
from an edge ray and the nearest-image rule are written with the same products as the
kernels, so a ray tangent to a disc is decided alike (that decision is ill-conditioned:
any other rounding moves the tangent point by ~1e-8).
"""

from __future__ import annotations

import math

import naive
from wallchaos import config

SEEN_NONE = -1
SEEN_WALL = -2


def edges(theta, phi):
    hx, hy = math.cos(theta), math.sin(theta)
    c, s = math.cos(phi), math.sin(phi)
    return [(hx * c - hy * s, hx * s + hy * c), (hx * c + hy * s, hy * c - hx * s)]


def disc_distance(p, theta, phi, R, c, rho):
    """MODEL.md: least distance from p to a point of the disc (c, ρ) in the sector, or None."""
    wx, wy = c[0] - p[0], c[1] - p[1]
    d = math.sqrt(wx * wx + wy * wy)
    if wx * wx + wy * wy <= rho * rho:
        return 0.0
    candidates = []
    # The disc's point nearest p lies at distance d − ρ in the direction of w.
    # p itself (within ON_ROBOT_REL·R, as naive.in_sector) belongs to the sector whatever the direction.
    if d - rho <= R and (phi >= math.pi or d - rho <= config.ON_ROBOT_REL * R
                         or _direction_in_sector(theta, phi, wx, wy)):
        candidates.append(d - rho)
    for ex, ey in edges(theta, phi):
        b = ex * wx + ey * wy            # along the ray to the foot of the perpendicular from c
        h = ex * wy - ey * wx            # perpendicular distance of c from the ray's line
        # Touching within SWARM_RAY_SLACK (relative to the distance along the ray) counts.
        if abs(h) <= rho + config.SWARM_RAY_SLACK * b and b >= 0.0:
            # The first of the two meetings (p is outside, so t >= 0 but for rounding).
            t = max(0.0, b - math.sqrt(max(0.0, rho * rho - h * h)))
            if t <= R:
                candidates.append(t)
    return min(candidates) if candidates else None


def _direction_in_sector(theta, phi, wx, wy):
    """Is the direction (wx, wy) within Φ of the heading? (the wall reference's angle rule)."""
    hx, hy = math.cos(theta), math.sin(theta)
    angle = math.atan2(abs(hx * wy - hy * wx), hx * wx + hy * wy)
    return angle <= phi + config.ANGLE_SLACK


def nearest_image(dx, L):
    return dx - L * math.floor(dx / L + 0.5) if L > 0 else dx  # (the kernel multiplies by 1/L: same choice in range)


def fixed(v):
    return math.floor(v * config.SWARM_REPULSION_SCALE + 0.5)


def reading(wall, states, robots, i, L):
    """(s, seen, overlaps, repulsion velocity) of robot i with every robot at ``states``."""
    x, y, th = states[i]
    rb = robots[i]
    best, seen, best_d2 = rb["R"], SEEN_NONE, math.inf
    overlaps, fx, fy = 0, 0, 0
    for j, (xj, yj, _) in enumerate(states):
        if j == i:
            continue
        wx, wy = nearest_image(xj - x, L), yj - y
        rr = rb["radius"] + robots[j]["radius"]
        if wx * wx + wy * wy < rr * rr:
            overlaps += 1
            d = math.sqrt(wx * wx + wy * wy)
            if d > 0:
                f = rb.get("k", 0.0) * (rr - d) / d
                fx -= fixed(f * wx)
                fy -= fixed(f * wy)
        t = disc_distance((x, y), th, rb["phi"], rb["R"], (x + wx, y + wy), robots[j]["radius"])
        d2 = wx * wx + wy * wy  # ties: the nearer centre, then the lower index
        if t is not None and (t < best or (t == best and seen >= 0 and (d2, j) < (best_d2, seen))):
            best, seen, best_d2 = t, j, d2
    s_wall = naive.sense(wall, x, y, th, rb["phi"], rb["R"])
    if s_wall < best:  # on a tie the robot is reported
        best, seen = s_wall, SEEN_WALL
    scale = config.SWARM_REPULSION_SCALE
    return best, seen, overlaps, (fx / scale, fy / scale)


def derivatives(wall, states, robots, L):
    out = []
    for i, (x, y, th) in enumerate(states):
        rb = robots[i]
        s, seen, ov, (fx, fy) = reading(wall, states, robots, i, L)
        dx, dy = rb["v"] * math.cos(th), rb["v"] * math.sin(th)
        if rb.get("k", 0.0) > 0:
            dx, dy = dx + fx, dy + fy
        out.append(((dx, dy, rb["alpha"] * (s - rb["r"])), (s, seen, ov)))
    return out


def step(wall, states, robots, dt, L):
    """One synchronous RK4 step of the whole swarm; also the readings at its start."""
    d1 = derivatives(wall, states, robots, L)
    k1 = [d for d, _ in d1]
    s2 = [tuple(st[c] + 0.5 * dt * k[c] for c in range(3)) for st, k in zip(states, k1)]
    k2 = [d for d, _ in derivatives(wall, s2, robots, L)]
    s3 = [tuple(st[c] + 0.5 * dt * k[c] for c in range(3)) for st, k in zip(states, k2)]
    k3 = [d for d, _ in derivatives(wall, s3, robots, L)]
    s4 = [tuple(st[c] + dt * k[c] for c in range(3)) for st, k in zip(states, k3)]
    k4 = [d for d, _ in derivatives(wall, s4, robots, L)]
    new = [tuple(st[c] + dt / 6.0 * (a[c] + 2 * b[c] + 2 * e[c] + f[c]) for c in range(3))
           for st, a, b, e, f in zip(states, k1, k2, k3, k4)]
    return new, [rep for _, rep in d1]


def trajectory(wall, robots, steps, dt, L):
    """Synchronous RK4 of the whole swarm. Returns per step the list of (x, y, θ, s, seen, overlaps)."""
    states = [(rb["x0"], rb["y0"], rb["theta0"]) for rb in robots]
    rows = []
    for _ in range(steps):
        new, reps = step(wall, states, robots, dt, L)
        rows.append([st + rep for st, rep in zip(states, reps)])
        states = new
    rows.append([st + rep for st, (_, rep) in zip(states, derivatives(wall, states, robots, L))])
    return rows


def sampled_disc_min(p, theta, phi, R, c, rho, spacing, widen=False):
    """Brute force: least distance over points of the disc sampled on a polar grid of ``spacing``.

    With ``widen`` the sector is enlarged (angle and range) just enough that the sample
    nearest the exact minimiser is always inside, so the exact value >= this − spacing.
    """
    best = math.inf
    rings = max(1, math.ceil(rho / spacing))
    for a in range(rings + 1):
        rad = rho * a / rings
        m = max(1, math.ceil(2 * math.pi * rad / spacing))
        for b in range(m):
            ang = 2 * math.pi * b / m
            q = (c[0] + rad * math.cos(ang), c[1] + rad * math.sin(ang))
            dist = math.hypot(q[0] - p[0], q[1] - p[1])
            if widen:
                slack = math.pi if dist <= spacing else math.asin(min(1.0, spacing / dist)) + 1e-9
                ok = naive.in_sector(p, theta, min(math.pi, phi + slack), R + spacing, q)
            else:
                ok = naive.in_sector(p, theta, phi, R, q)
            if ok:
                best = min(best, dist)
    return best


# --- several imperfect sensors per robot (docs/swarm.md, "Sensors") ------------------------


def contacts(states, robots, i, L):
    """(overlaps, repulsion velocity) of robot i: the fixed-point sums of :func:`reading`."""
    x, y, _ = states[i]
    rb = robots[i]
    overlaps, fx, fy = 0, 0, 0
    for j, (xj, yj, _) in enumerate(states):
        if j == i:
            continue
        wx, wy = nearest_image(xj - x, L), yj - y
        rr = rb["radius"] + robots[j]["radius"]
        if wx * wx + wy * wy < rr * rr:
            overlaps += 1
            d = math.sqrt(wx * wx + wy * wy)
            if d > 0:
                f = rb.get("k", 0.0) * (rr - d) / d
                fx -= fixed(f * wx)
                fy -= fixed(f * wy)
    scale = config.SWARM_REPULSION_SCALE
    return overlaps, (fx / scale, fy / scale)


def sensor_exact(wall, states, robots, i, L, sen):
    """Sensor ``sen`` of robot i, exact: the least of its range, the wall and every other disc in its own sector."""
    x, y, th = states[i]
    rb = robots[i]
    th_k = th + sen.mount
    phi_k = rb["phi"] if sen.phi is None else sen.phi
    R_k = rb["R"] if sen.R is None else sen.R
    best, seen, best_d2 = R_k, SEEN_NONE, math.inf
    for j, (xj, yj, _) in enumerate(states):
        if j == i:
            continue
        wx, wy = nearest_image(xj - x, L), yj - y
        t = disc_distance((x, y), th_k, phi_k, R_k, (x + wx, y + wy), robots[j]["radius"])
        d2 = wx * wx + wy * wy
        if t is not None and (t < best or (t == best and seen >= 0 and (d2, j) < (best_d2, seen))):
            best, seen, best_d2 = t, j, d2
    s_wall = naive.sense(wall, x, y, th_k, phi_k, R_k)
    if s_wall < best:
        best, seen = s_wall, SEEN_WALL
    return best, seen, R_k


def imperfect(d, sen, R_k, seed, key, n, k):
    """docs/controllers.md's order: dropout (reads R), then noise clipped to [0, R], then quantisation."""
    import naive_controllers as nc

    if sen.dropout > 0 and nc.uniform(seed, key, n, k, 2) < sen.dropout:
        return R_k
    if sen.noise > 0:
        d = min(max(d + sen.noise * nc.normal(seed, key, n, k), 0.0), R_k)
    if sen.quantum > 0:
        d = min(sen.quantum * math.floor(d / sen.quantum + 0.5), R_k)
    return d


def sensed_trajectory(wall, robots, sensors, steps, dt, L, law, *, seed=0, keys=None):
    """Synchronous RK4 of a swarm whose robots carry several imperfect sensors.

    ``sensors[i]`` is robot i's list of Sensors, ``keys[i]`` its key in the generator
    (default i); ``law(t, state, readings, robot) -> ω`` (speed v). Readings are taken at
    every grid state with that step's random numbers; undelayed sensors are re-read at
    every stage (the stage positions of every robot) with the step's numbers, delayed ones
    hold the value taken ``delay`` steps before (the first one before that). Returns per
    grid state, per robot ``(x, y, θ, s, seen, overlaps, readings)``, s and seen the first
    sensor's exact reading and source.
    """
    keys = list(range(len(robots))) if keys is None else list(keys)
    taken = []  # taken[n][i][k]: sensor k of robot i at grid state n, before delay

    def take(states, n):
        out = []
        for i in range(len(robots)):
            row = []
            for k, sen in enumerate(sensors[i]):
                d, _, R_k = sensor_exact(wall, states, robots, i, L, sen)
                row.append(imperfect(d, sen, R_k, seed, keys[i], n, k))
            out.append(row)
        return out

    def shown(n, i, fresh=None):
        return [(taken[n][i][k] if fresh is None else fresh[i][k]) if sen.delay == 0
                else taken[max(n - sen.delay, 0)][i][k] for k, sen in enumerate(sensors[i])]

    def deriv(t, states, n, fresh):
        out = []
        for i, (x, y, th) in enumerate(states):
            rb = robots[i]
            _, (fx, fy) = contacts(states, robots, i, L)
            om = law(t, states[i], shown(n, i, fresh), rb)
            dx, dy = rb["v"] * math.cos(th), rb["v"] * math.sin(th)
            if rb.get("k", 0.0) > 0:
                dx, dy = dx + fx, dy + fy
            out.append((dx, dy, om))
        return out

    def moved(states, ks, a):
        return [tuple(st[c] + a * kk[c] for c in range(3)) for st, kk in zip(states, ks)]

    def report(states, n):
        rows = []
        for i in range(len(robots)):
            s, seen, _ = sensor_exact(wall, states, robots, i, L, sensors[i][0])
            rows.append(tuple(states[i]) + (s, seen, contacts(states, robots, i, L)[0], tuple(shown(n, i))))
        return rows

    states = [(rb["x0"], rb["y0"], rb["theta0"]) for rb in robots]
    taken.append(take(states, 0))
    out = []
    for n in range(steps):
        out.append(report(states, n))
        t0 = n * dt
        k1 = deriv(t0, states, n, None)
        s2 = moved(states, k1, 0.5 * dt)
        k2 = deriv(t0 + 0.5 * dt, s2, n, take(s2, n))
        s3 = moved(states, k2, 0.5 * dt)
        k3 = deriv(t0 + 0.5 * dt, s3, n, take(s3, n))
        s4 = moved(states, k3, dt)
        k4 = deriv((n + 1) * dt, s4, n, take(s4, n))
        states = [tuple(st[c] + dt / 6.0 * (a[c] + 2 * b[c] + 2 * e[c] + f[c]) for c in range(3))
                  for st, a, b, e, f in zip(states, k1, k2, k3, k4)]
        taken.append(take(states, n + 1))
    out.append(report(states, steps))
    return out
