"""Deliberately naive references for the chaos kernels, written for clarity, not speed.

Plain Python floats and loops on top of tests/naive.py's RK4 step (which is not edited):
the two-trajectory Lyapunov sums, the section map's next crossing, the 0–1 test's K_c by
its defining double sum, and period detection by comparing every pair of points.
"""

from __future__ import annotations

import math

import naive


def benettin(wall, x0, y0, theta0, *, phi, v=1.0, alpha=1.0, R=4.0, r=3.0, dt=0.1, d0, u, n_renorm, n_skip,
             n_total, lam):
    """Reference, full-separation copy and transverse copy, integrated side by side.

    Returns ``(logs, n_forward, n_backward)``: ``logs`` holds (log(d/d0) full,
    log(d/d0) transverse) for every measured interval (one starting at or after step
    ``n_skip``); the crossing counts are the reference's, over the measured intervals.
    """
    def step(state):
        return naive.rk4_step(wall, state, v, alpha, R, r, phi, dt)[0]

    ref = (x0, y0, theta0)
    full = tuple(ref[i] + d0 * u[i] for i in range(3))
    trans = full
    logs = []
    n_f = n_b = 0
    for m in range(n_total // n_renorm):
        measured = m * n_renorm >= n_skip
        for _ in range(n_renorm):
            new = step(ref)
            if math.floor(new[0] / lam) != math.floor(ref[0] / lam) and measured:
                if new[0] > ref[0]:
                    n_f += 1
                else:
                    n_b += 1
            ref = new
            full = step(full)
            trans = step(trans)
        sep = [full[i] - ref[i] for i in range(3)]
        d_full = math.sqrt(sum(c * c for c in sep))
        full = tuple(ref[i] + sep[i] * d0 / d_full for i in range(3))
        # Transverse copy: remove the separation's component along the flow vector F at the reference.
        f, _ = naive.rhs(wall, ref, v, alpha, R, r, phi)
        sep = [trans[i] - ref[i] for i in range(3)]
        along = sum(sep[i] * f[i] for i in range(3)) / sum(c * c for c in f)
        sep = [sep[i] - along * f[i] for i in range(3)]
        d_tr = math.sqrt(sum(c * c for c in sep))
        trans = tuple(ref[i] + sep[i] * d0 / d_tr for i in range(3))
        if measured:
            logs.append((math.log(d_full / d0), math.log(d_tr / d0)))
    return logs, n_f, n_b


def next_forward_crossing(wall, y, theta, *, phi, v=1.0, alpha=1.0, R=4.0, r=3.0, dt=0.1, lam, max_steps):
    """From (0, y, θ): RK4 to the first forward crossing of any line x = kλ, as (y, θ, t) or None."""
    state = (0.0, y, theta)
    for n in range(max_steps):
        new, _ = naive.rk4_step(wall, state, v, alpha, R, r, phi, dt)
        if math.floor(new[0] / lam) != math.floor(state[0] / lam) and new[0] > state[0]:
            k = math.floor(new[0] / lam)
            f = (k * lam - state[0]) / (new[0] - state[0])
            return state[1] + f * (new[1] - state[1]), state[2] + f * (new[2] - state[2]), (n + f) * dt
        state = new
    return None


def zero_one_kc(series, c, n_cut):
    """K_c of the 0–1 test from its definition: p, q as running sums, M_c(n) as a mean over j."""
    phi = [float(v) for v in series]
    n = len(phi)
    mean = sum(phi) / n
    p, q = [], []
    ps = qs = 0.0
    for j, val in enumerate(phi, start=1):
        ps += val * math.cos(j * c)
        qs += val * math.sin(j * c)
        p.append(ps)
        q.append(qs)
    d = []
    for lag in range(1, n_cut + 1):
        m = sum((p[j + lag] - p[j]) ** 2 + (q[j + lag] - q[j]) ** 2 for j in range(n - lag)) / (n - lag)
        d.append(m - mean * mean * (1 - math.cos(lag * c)) / (1 - math.cos(c)))
    xs = list(range(1, n_cut + 1))
    mx, md = sum(xs) / n_cut, sum(d) / n_cut
    cov = sum((x - mx) * (y - md) for x, y in zip(xs, d))
    vx = sum((x - mx) ** 2 for x in xs)
    vd = sum((y - md) ** 2 for y in d)
    return cov / math.sqrt(vx * vd) if vd > 0 else 0.0


def detect_period(points, tol, max_period, angular=()):
    """Smallest k with every coordinate of P[n+k] − P[n] within tol for all n (0 if none), by loops."""
    rows = [tuple(float(c) for c in p) for p in points]
    n = len(rows)
    for k in range(1, min(max_period, n // 2) + 1):
        ok = True
        for i in range(n - k):
            for col in range(len(rows[i])):
                diff = rows[i + k][col] - rows[i][col]
                if col in angular:
                    diff = (diff + math.pi) % (2 * math.pi) - math.pi
                if abs(diff) > tol:
                    ok = False
                    break
            if not ok:
                break
        if ok:
            return k
    return 0


def renormalise(ref, copy, d0, u, flow=None):
    """The two-trajectory renormalisation in plain floats: (new copy, log(d/d0), collapsed, factor).

    With ``flow`` the separation's component along it is removed first (the transverse copy).
    A vanished or non-finite separation re-seeds the copy at ref + d0·u (log 0, factor 0).
    The sums run left to right, as the kernel's loops do, so the two agree bit for bit.
    """
    m = len(ref)
    sep = [copy[i] - ref[i] for i in range(m)]
    if flow is not None:
        num = sep[0] * flow[0]
        den = flow[0] * flow[0]
        for i in range(1, m):
            num += sep[i] * flow[i]
            den += flow[i] * flow[i]
        c = num / den
        sep = [sep[i] - c * flow[i] for i in range(m)]
    d2 = 0.0
    for x in sep:
        d2 += x * x
    d = math.sqrt(d2)
    if 0.0 < d < math.inf:
        f = d0 / d
        return [ref[i] + sep[i] * f for i in range(m)], math.log(d / d0), 0, f
    return [ref[i] + d0 * u[i] for i in range(m)], 0.0, 1, 0.0
