"""A naive Filippov integrator for the bang-bang law, in plain Python.

Independent of ``integrate.sliding``: what the robot sees is ``naive.sense`` (the reading,
every candidate enumerated) and ``naive_events.feature`` (the seen feature, with no
rounding slack); the gradient of a feature's reading is taken by central differences of
``naive_events.held_reading`` (not the analytic formulas); every switch instant is found
by bisecting τ on the *state* (the sign of s − r, or "still the same feature"); the
sliding field is the equivalent control ω_eq = −a/b of that numerical gradient, and a
slide ends where |ω_eq| reaches α. Pieces are RK4 sub-steps on the grid t = nΔt, cut at
every event, as the method does; only the "vertex on an edge ray" slide is not modelled
(callers check that the fast run has none).
"""

from __future__ import annotations

import math

import naive
import naive_events

_FD = 1e-6
_SAMPLES = 8


def reading(wall, z, phi, R):
    return naive.sense(wall, z[0], z[1], z[2], phi, R)


def gradient(wall, f, z, phi, R):
    """∇ of feature f's held reading by central differences (x, y, θ)."""
    out = []
    for c in range(3):
        zp = list(z)
        zm = list(z)
        zp[c] += _FD
        zm[c] -= _FD
        out.append((naive_events.held_reading(wall, f, *zp, phi, R)
                    - naive_events.held_reading(wall, f, *zm, phi, R)) / (2 * _FD))
    return out


def lie(wall, f, z, phi, R, v):
    """(a, b) with dh/dt = a + ω b."""
    g = gradient(wall, f, z, phi, R)
    return v * (g[0] * math.cos(z[2]) + g[1] * math.sin(z[2])), g[2]


def rk4(z, tau, rate, v):
    def rhs(s):
        return (v * math.cos(s[2]), v * math.sin(s[2]), rate(s))

    k1 = rhs(z)
    k2 = rhs(tuple(z[j] + 0.5 * tau * k1[j] for j in range(3)))
    k3 = rhs(tuple(z[j] + 0.5 * tau * k2[j] for j in range(3)))
    k4 = rhs(tuple(z[j] + tau * k3[j] for j in range(3)))
    return tuple(z[j] + tau / 6 * (k1[j] + 2 * k2[j] + 2 * k3[j] + k4[j]) for j in range(3))


def _first(pred, tau_max):
    """The first τ in (0, τ_max] where pred(τ) is False (sampled, then bisected); None if none."""
    lo = 0.0
    hi = None
    for q in range(1, _SAMPLES + 1):
        tq = tau_max * q / _SAMPLES
        if not pred(tq):
            hi = tq
            break
        lo = tq
    if hi is None:
        return None
    while hi - lo > 2e-16 * tau_max:
        mid = 0.5 * (lo + hi)
        if mid in (lo, hi):
            return hi
        if pred(mid):
            lo = mid
        else:
            hi = mid
    return hi


def run(wall, x0, y0, theta0, steps, *, phi, dt, v=1.0, alpha=1.0, R=4.0, r=3.0):
    """Rows (t, x, y, θ, sliding) at t = nΔt, n = 0..steps, and the sliding time."""
    z = (float(x0), float(y0), float(theta0))
    e = reading(wall, z, phi, R) - r
    mode, sigma = "free", (1 if e > 0 else -1 if e < 0 else 0)
    if e == 0:
        mode, sigma = _classify(wall, naive_events.feature(wall, *z, phi, R), z, phi, R, v, alpha)
    rows = [(0.0, *z, mode == "slide")]
    t_slide = 0.0
    for n in range(steps):
        done = 0.0
        stall = 0
        while done < dt:
            rem = dt - done
            if stall >= 3:
                # Relabelling without moving (a corner): a tiny step with the exact law, as the method.
                tau = min(rem, 1e-9 * dt)
                z = rk4(z, tau, lambda s: alpha * math.copysign(1.0, reading(wall, s, phi, R) - r)
                        if reading(wall, s, phi, R) != r else 0.0, v)
                done += tau
                e = reading(wall, z, phi, R) - r
                mode, sigma = "free", (1 if e > 0 else -1 if e < 0 else 0)
                stall = 0
                continue
            d_before = done
            if mode == "free":
                w = sigma * alpha
                f0 = naive_events.feature(wall, *z, phi, R)

                def rate(s, w=w):
                    return w

                def own_side(zz):
                    ee = reading(wall, zz, phi, R) - r
                    return sigma * ee > 0 if sigma != 0 else abs(ee) <= 1e-12 * R

                def unchanged(tau, f0=f0):
                    zz = rk4(z, tau, rate, v)
                    return own_side(zz) and naive_events.same(f0, naive_events.feature(wall, *zz, phi, R))

                tau = _first(unchanged, rem)
                if tau is None:
                    z = rk4(z, rem, rate, v)
                    done = dt
                    continue
                before = rk4(z, tau * (1 - 1e-12), rate, v)
                z = rk4(z, tau, rate, v)
                done += tau
                jump = abs(reading(wall, z, phi, R) - reading(wall, before, phi, R)) > 1e-6
                if jump:
                    ee = reading(wall, z, phi, R) - r
                    if ee != 0:
                        sigma = 1 if ee > 0 else -1
                elif own_side(z) or sigma == 0 and abs(reading(wall, z, phi, R) - r) <= 1e-12 * R:
                    pass  # the seen feature changed, the reading did not: a new piece, same branch
                else:     # the law switches on Σ: cross, or slide
                    mode, s2 = _classify(wall, f0, z, phi, R, v, alpha)
                    sigma = -sigma if s2 in (0, sigma) and mode == "free" and sigma != 0 else s2
            else:
                f = naive_events.feature(wall, *z, phi, R)
                if lie(wall, f, z, phi, R, v)[1] == 0.0:
                    # a point label (the vertex between collinear segments): the slide's feature
                    # is the one just ahead
                    hair = 1e-9 * dt * v
                    f = naive_events.feature(wall, z[0] + hair * math.cos(z[2]), z[1] + hair * math.sin(z[2]),
                                             z[2], phi, R)

                def rate(s, f=f):
                    a, b = lie(wall, f, s, phi, R, v)
                    return -a / b

                def sliding(tau, f=f):
                    zz = rk4(z, tau, rate, v)
                    a, b = lie(wall, f, zz, phi, R, v)
                    return abs(a / b) < alpha and naive_events.same(f, naive_events.feature(wall, *zz, phi, R))

                tau = _first(sliding, rem)
                if tau is None:
                    z = rk4(z, rem, rate, v)
                    t_slide += rem
                    done = dt
                    continue
                z = rk4(z, tau, rate, v)
                t_slide += tau
                done += tau
                g = naive_events.feature(wall, *z, phi, R)
                # The feature a hair further (1e-9 Δt): a label held only at one point (the
                # vertex between two collinear segments) does not end the slide.
                hair = 1e-9 * dt * v
                g2 = naive_events.feature(wall, z[0] + hair * math.cos(z[2]), z[1] + hair * math.sin(z[2]), z[2],
                                          phi, R)
                if not naive_events.same(f, g2):
                    g = g2
                a, b = lie(wall, f, z, phi, R, v)
                if naive_events.same(f, g):       # λ left [0, 1]: leave to the side of ω_eq
                    mode, sigma = "free", (1 if -a / b > 0 else -1)
                else:                              # the seen feature changed on Σ
                    mode, sigma = _classify(wall, g, z, phi, R, v, alpha)
            stall = stall + 1 if done - d_before <= 1e-13 * dt else 0
        rows.append(((n + 1) * dt, *z, mode == "slide"))
    return rows, t_slide


def _classify(wall, f, z, phi, R, v, alpha):
    """On Σ with feature f: ("slide", 0) when L+ < 0 < L−, else ("free", the side both push to)."""
    a, b = lie(wall, f, z, phi, R, v)
    lp, lm = a + alpha * b, a - alpha * b
    if lp < 0 < lm:
        return "slide", 0
    if lp > 0 and lm > 0:
        return "free", 1
    if lp < 0 and lm < 0:
        return "free", -1
    return "free", (1 if a >= 0 else -1) if (lp, lm) != (0.0, 0.0) else 0


def two_trajectory(wall, *, phi, dt, t_max, y0=-2.0, theta0=0.0, d0=1e-4, renorm=1.0, transient=0.3,
                   transverse=False):
    """The two-trajectory (Benettin) estimate of the largest exponent of the bang-bang law's
    Filippov flow, driven in Python: the reference and a copy d0 away, each advanced by the
    sliding kernel's own grid step (``integrate.sliding.bang_step``) with its own motion;
    every ``renorm`` the separation is measured (``transverse``: with its component along
    the reference's field removed, the field of the motion it holds: the arc, ω_eq or β̇),
    the copy is put back at d0 along it and senses its motion afresh (``start_motion``), or,
    while the reference slides, takes the reference's sliding motion and is turned onto the
    reference's level of the sliding surface.
    ``measures.lyapunov`` has no bang-bang variant, so this is the estimate the sliding
    spectrum is compared with. Returns the mean of log(d/d0) per unit time after the
    transient fraction. d0 defaults to the kernel's with events (config.LYAP_EVENTS_D0)."""
    import numpy as np

    from wallchaos.integrate import sliding as sl
    from wallchaos.measures.spectrum import _setup
    from wallchaos.model.rows import P_ALPHA, P_V
    from wallchaos.model.switching import bearing_rate, held_reading

    _w, prm, geo, n, n_renorm, n_skip = _setup(wall, phi, y0, theta0, 1.0, 1.0, 4.0, 3.0, dt, None, t_max,
                                               "bang_bang", transient, renorm, filippov=True)
    bk, bv, bd = np.empty((1, 0), np.int64), np.empty((1, 0, 3)), np.empty((1, 0), np.int8)
    rec = np.empty((0, sl.N_REC))

    def fresh(z):
        mi = np.zeros(sl.N_MOT_I, np.int64)
        mf = np.zeros(sl.N_MOT_F)
        sl.start_motion(z[0], z[1], z[2], prm, geo, mi, mf)
        return mi, mf

    def omega(z, mi, mf):
        if mi[sl.M_MODE] == sl.FREE:
            return mi[sl.M_SIG] * prm[P_ALPHA]
        if mi[sl.M_MODE] == sl.LAW_SLIDE:
            return sl.equivalent_omega(mi[sl.M_K], mi[sl.M_I], mi[sl.M_M], mf[sl.F_QX], mf[sl.F_QY], *z, prm, geo)
        return bearing_rate(mf[sl.F_QX], mf[sl.F_QY], *z, prm)

    def level(z, mi, mf):
        """The sliding surface's function at z: c_F − r (law slide), q's bearing − θ (ray slide)."""
        if mi[sl.M_MODE] == sl.LAW_SLIDE:
            return held_reading(mi[sl.M_K], mi[sl.M_I], mi[sl.M_M], mf[sl.F_QX], mf[sl.F_QY], *z, prm, geo)
        return math.atan2(mf[sl.F_QY] - z[1], mf[sl.F_QX] - z[0]) - z[2]

    def on_surface(zr, zc, mi, mf):
        """The heading that puts zc on the level of h through zr (secant iterations in θ)."""
        target = level(zr, mi, mf)
        th0 = zc[2]
        f0 = level(zc, mi, mf) - target
        th1 = th0 + 1e-7
        for _ in range(30):
            f1 = level(np.array([zc[0], zc[1], th1]), mi, mf) - target
            if f1 == 0.0 or f1 == f0:
                break
            th0, th1, f0 = th1, th1 - f1 * (th1 - th0) / (f1 - f0), f1
        return th1

    ci = np.zeros(sl.N_SCOUNT_I, np.int64)
    cf = np.zeros(sl.N_SCOUNT_F)
    zr = np.array([0.0, float(y0), float(theta0)])
    zc = zr + d0 * np.ones(3) / math.sqrt(3.0)
    mr, fr = fresh(zr)
    mc, fc = fresh(zc)
    logs = 0.0
    t = 0.0
    for step in range((n // n_renorm) * n_renorm):
        zr[:] = sl.bang_step(*zr, mr, fr, prm, geo, 0.0, 0.0, bk, bv, bd, 0, 0, ci, cf, rec)[:3]
        zc[:] = sl.bang_step(*zc, mc, fc, prm, geo, 0.0, 0.0, bk, bv, bd, 0, 0, ci, cf, rec)[:3]
        if (step + 1) % n_renorm:
            continue
        d = zc - zr
        if transverse:
            f = np.array([prm[P_V] * math.cos(zr[2]), prm[P_V] * math.sin(zr[2]), omega(zr, mr, fr)])
            d = d - (d @ f) / (f @ f) * f
        size = float(np.linalg.norm(d))
        if (step + 1 - n_renorm) >= n_skip:
            logs += math.log(size / d0)
            t += n_renorm * dt
        zc = zr + d0 * d / size
        if mr[sl.M_MODE] == sl.FREE:
            mc, fc = fresh(zc)
        else:
            # While the reference slides the copy slides with it, put on the reference's own
            # surface by turning its heading (the way a perturbed robot returns to a Filippov
            # surface: along e_θ). The slide keeps the level of h it entered on (~2e-6 off
            # r after a long slide on the sine wall): a copy that sensed afresh would fly
            # back onto h = 0, a jump of |e| / d0 that is no separation of the flow; a copy
            # left off the reference's level would keep that offset (the sliding field keeps
            # every level), a neutral direction that is not the flow's either.
            mc, fc = mr.copy(), fr.copy()
            zc[2] = on_surface(zr, zc, mr, fr)
    return logs / t
