"""Naive twins of the chaos-control code: maps with known fixed points, the laws, a controlled run."""

from __future__ import annotations

import math

import naive


def henon(a=1.4, b=0.3):
    """The Hénon map (x, y) ↦ (1 − a x² + y, b x), its fixed points and Jacobian, analytically."""
    def f(z):
        return [1.0 - a * z[0] ** 2 + z[1], b * z[0]]

    disc = math.sqrt((1.0 - b) ** 2 + 4.0 * a)
    fixed = [((-(1.0 - b) + sgn * disc) / (2.0 * a), b * (-(1.0 - b) + sgn * disc) / (2.0 * a)) for sgn in (1, -1)]

    def jac(z):
        return [[-2.0 * a * z[0], 1.0], [b, 0.0]]

    return f, fixed, jac


def eig2(A):
    """Eigenvalues of a real 2x2 matrix (real case), largest modulus first."""
    tr = A[0][0] + A[1][1]
    det = A[0][0] * A[1][1] - A[0][1] * A[1][0]
    d = math.sqrt(tr * tr / 4.0 - det)
    lam = [tr / 2.0 + d, tr / 2.0 - d]
    return sorted(lam, key=lambda q: -abs(q))


def ogy_gain(A, w):
    """OGY's g for a real saddle, by hand: g = −λ_u f_u / (f_u·w), f_u the left eigenvector."""
    lu = eig2(A)[0]
    # f_u (A − λ_u I) = 0: f_u = (A[1][0], λ_u − A[0][0]) unless that vanishes.
    fu = (A[1][0], lu - A[0][0])
    if abs(fu[0]) + abs(fu[1]) < 1e-14:
        fu = (lu - A[1][1], A[0][1])
    fw = fu[0] * w[0] + fu[1] * w[1]
    return [-lu * fu[0] / fw, -lu * fu[1] / fw]


def ogy_delta(y, th, zy, zth, g, radius, dmax):
    dy, dth = y - zy, naive.wrap(th - zth)
    if abs(dy) > radius or abs(dth) > radius:
        return 0.0
    d = g[0] * dy + g[1] * dth
    return 0.0 if abs(d) > dmax else d


def clip(x, b):
    return max(-b, min(b, x))


def probe_u(wall, state, r, p0, fu, z, *, phi, v, alpha, R, dt, lam, max_steps):
    """f_u·(z' − z*) at the next forward crossing from ``state``, r held for that iterate."""
    for _n in range(max_steps):
        new, _s = naive.rk4_step(wall, state, v, alpha, R, r, phi, dt)
        c0, c1 = math.floor(state[0] / lam), math.floor(new[0] / lam)
        if c1 != c0 and new[0] > state[0]:
            f = (c1 * lam - state[0]) / (new[0] - state[0])
            y = state[1] + f * (new[1] - state[1])
            th = naive.wrap(state[2] + f * (new[2] - state[2]))
            return fu[0] * (y - z[0]) + fu[1] * naive.wrap(th - z[1])
        state = new
    return math.nan


def controlled_run(wall, y0, theta0, steps, *, phi, method, p0, dmax, z, g, radius=0.0, kc=0.0, delay=1,
                   signal="reading", v=1.0, alpha=1.0, R=4.0, dt=0.1, lam=10.0, fu=None, probe_steps=0):
    """A controlled run of r, step by step, in plain Python: the forward crossings (t, y, θ, |δ|).

    With ``fu`` (OGY), targeting one crossing ahead outside the neighbourhood: probes with r
    at p0 and p0 + δ_max and the secant δ = −u0/slope when |δ| ≤ δ_max.
    method "ogy" / "discrete" reset r after each forward crossing; "continuous" sets
    r = p0 − clip(K(σ(t − τ) − σ(t))/α) before every step (σ the reading or θ at the step's start).
    """
    state = (0.0, y0, theta0)
    r = p0
    prev = None
    ring = {}
    effort = 0.0
    out = []
    for n in range(steps):
        if method == "continuous":
            sig = naive.sense(wall, *state, phi, R) if signal == "reading" else state[2]
            d = clip(-kc * (ring[n - delay] - sig) / alpha, dmax) if n >= delay else 0.0
            ring[n] = sig
            r = p0 + d
            effort = max(effort, abs(d))
        new, _s = naive.rk4_step(wall, state, v, alpha, R, r, phi, dt)
        x0, x1 = state[0], new[0]
        c0, c1 = math.floor(x0 / lam), math.floor(x1 / lam)
        if c1 != c0 and x1 > x0:
            f = (c1 * lam - x0) / (x1 - x0)
            t = (n + f) * dt
            y = state[1] + f * (new[1] - state[1])
            th = naive.wrap(state[2] + f * (new[2] - state[2]))
            if method == "continuous":
                e, effort = effort, 0.0
            else:
                if method == "ogy":
                    d = ogy_delta(y, th, z[0], z[1], g, radius, dmax)
                    near = abs(y - z[0]) <= radius and abs(naive.wrap(th - z[1])) <= radius
                    if d == 0.0 and fu is not None and not near:
                        kw = dict(phi=phi, v=v, alpha=alpha, R=R, dt=dt, lam=lam, max_steps=probe_steps)
                        u0 = probe_u(wall, new, p0, p0, fu, z, **kw)
                        u1 = probe_u(wall, new, p0 + dmax, p0, fu, z, **kw)
                        slope = (u1 - u0) / dmax
                        if slope != 0 and math.isfinite(slope) and abs(u0 / slope) <= dmax:
                            d = -u0 / slope
                else:
                    d = clip(g[0] * (y - prev[0]) + g[1] * naive.wrap(th - prev[1]), dmax) if prev else 0.0
                prev = (y, th)
                r = p0 + d
                e = abs(d)
            out.append((t, y, th, e))
        state = new
    return out
