"""The compiled kernel of a controlled run: RK4 from crossing to crossing, the parameter reset at each.

One run is a reference trajectory and, for λ⊥, a copy displaced by d0 that is controlled
in the same way from its own crossings (the two-trajectory method of
:mod:`wallchaos.measures.lyapunov`, transverse variant). Each trajectory owns a state row,
a parameter row (its own copy: the controlled value lives in it) and a memory row (the
previous section point of delayed feedback, the ring buffer of the continuous delay, the
effort since the last crossing). At renormalisation the copy's memory and controlled
parameter are pulled back towards the reference's by the same factor as its state: they are
state of the closed loop.

Control laws (``cfg[C_METHOD]``):

``OGY``
    At each forward crossing z = (y, θ): with dz = z − z* (θ wrapped), δ = g·dz when
    max|dz| ≤ radius and |g·dz| ≤ δ_max, else 0 (outside the capture neighbourhood the
    parameter stays nominal). Applied from the step after the crossing until the next.
``DISCRETE``
    Delayed feedback on the section map: δ_n = clip(K·(z_n − z_{n−1}), ±δ_max).
``CONTINUOUS``
    ω = α(s − r) + K(σ(t − τ) − σ(t)), σ the reading s or the heading θ (unwrapped), τ = m·Δt
    from a ring buffer of m samples. The term is sampled at each step's start and held over
    the step's four stages (a sampled-data controller); it enters as a shift of the set point,
    δr = −K(σ(t − τ) − σ(t))/α, clipped to ±δ_max, which under the linear law is exactly the
    additive term. Effort per crossing: the largest |δr| since the previous crossing.

The kernel is pure: arrays in, arrays out; :mod:`wallchaos.control.run` validates and builds them.
"""

from __future__ import annotations

import math

import numpy as np
from numba import prange

from wallchaos._numba_cache import njit
from wallchaos.integrate.crossing import FORWARD, BACKWARD, crossing_point, section_cell, wrap_angle
from wallchaos.integrate.renormalise import renormalise_transverse
from wallchaos.integrate.rk4 import RK4_WORK, rk4_step
from wallchaos.model.dynamics import rhs_kernel
from wallchaos.model.rows import N_STATE, P_ALPHA, P_DT, P_SET, S_THETA, S_X, S_Y

__all__ = ["OGY", "DISCRETE", "CONTINUOUS", "READING", "HEADING", "N_CFG", "N_REC", "N_OUT", "memory_width",
           "control_batch", "control_serial", "target_delta", "N_WORK", "ogy_delta", "delayed_delta", "continuous_delta"]

# Methods.
OGY = 0
DISCRETE = 1
CONTINUOUS = 2
# Signals of continuous delayed feedback.
READING = 0
HEADING = 1

# Layout of the control configuration row.
C_METHOD = 0   # OGY, DISCRETE, CONTINUOUS
C_SLOT = 1     # parameter slot controlled (P_SET or P_ALPHA)
C_P0 = 2       # nominal value
C_DMAX = 3     # |δ| bound (absolute)
C_ZY = 4       # fixed point y*
C_ZTH = 5      # fixed point θ*
C_GY = 6       # gain on y (OGY g, discrete K)
C_GTH = 7      # gain on θ
C_RADIUS = 8   # OGY capture neighbourhood (max |dz|)
C_KC = 9       # continuous gain K
C_DELAY = 10   # continuous delay m (steps)
C_SIGNAL = 11  # READING or HEADING
C_ON = 12      # forward crossings before control switches on
C_HORIZON = 13  # OGY targeting: crossings ahead (0: off)
C_FUY = 14     # left unstable eigenvector f_u (y, θ) for targeting
C_FUTH = 15
C_PROBE = 16   # targeting's finite-difference step in the parameter
C_PROBE_STEPS = 17  # most RK4 steps a probe integrates
N_CFG = 18

# Memory row of one trajectory.
M_PREV_Y = 0
M_PREV_TH = 1
M_HAVE_PREV = 2
M_EFFORT = 3   # largest |δ| since the last crossing (continuous)
M_ACTIVE = 4   # control switched on (1.0) or not yet (0.0)
M_CROSS = 5    # forward crossings so far
M_RING = 6

# Per-crossing record (reference trajectory, forward crossings).
R_T = 0
R_Y = 1
R_TH = 2
R_EFFORT = 3   # |δ| applied after this crossing (continuous: largest |δr| since the previous one)
R_LOGSUM = 4   # transverse log-sum so far
R_INTERVALS = 5  # renormalisations so far
N_REC = 6

# Per-run results.
O_FORWARD = 0
O_BACKWARD = 1
O_STEPS = 2
O_LOGSUM = 3
O_INTERVALS = 4
O_COLLAPSED = 5
N_OUT = 6


#: Scratch state rows of a run: RK4's, the two trajectories (and their next states), a
#: separation, the flow vector, and a targeting probe's two.
N_WORK = RK4_WORK + 8


def memory_width(delay: int) -> int:
    """Width of a trajectory's memory row for a continuous delay of ``delay`` steps."""
    return M_RING + max(int(delay), 1)


@njit(_nrt=False, inline="always")
def _clip(x, bound):
    if x > bound:
        return bound
    if x < -bound:
        return -bound
    return x


@njit(_nrt=False)
def ogy_delta(y, th, zy, zth, gy, gth, radius, dmax):
    """OGY's δ at section point (y, θ): g·dz inside the capture neighbourhood, else 0."""
    dy = y - zy
    dth = wrap_angle(th - zth)
    if abs(dy) > radius or abs(dth) > radius:
        return 0.0
    d = gy * dy + gth * dth
    if abs(d) > dmax:
        return 0.0
    return d


@njit(_nrt=False)
def delayed_delta(y, th, py, pth, gy, gth, dmax):
    """Discrete delayed feedback: clip(K·(z_n − z_{n−1}), ±δ_max), θ's difference wrapped."""
    return _clip(gy * (y - py) + gth * wrap_angle(th - pth), dmax)


@njit(_nrt=False)
def continuous_delta(delayed, now, k, alpha, dmax):
    """The set-point shift δr = −K(σ(t − τ) − σ(t))/α of continuous delayed feedback, clipped."""
    return _clip(-k * (delayed - now) / alpha, dmax)


@njit(_nrt=False)
def _probe(s, cfg, geo, lam, horizon, w, pw):
    """The unstable component f_u·(z − z*) at the ``horizon``-th forward crossing from state ``s``.

    A copy of the trajectory is integrated with parameter row ``pw`` (exactly as the run
    would be, the same RK4 from the same state); NaN when it makes no such crossing in
    ``cfg[C_PROBE_STEPS]`` steps. ``w`` holds RK4's rows and two more at RK4_WORK + 6.
    """
    a = w[RK4_WORK + 6]
    a1 = w[RK4_WORK + 7]
    for i in range(N_STATE):
        a[i] = s[i]
    seen = 0
    for n in range(int(cfg[C_PROBE_STEPS])):
        rk4_step(a, a1, pw, geo, w)
        k, d, tc, yc, thc = crossing_point(a[S_X], a[S_Y], a[S_THETA], a1[S_X], a1[S_Y], a1[S_THETA],
                                           section_cell(a[S_X], lam), section_cell(a1[S_X], lam), n, 1.0, lam)
        a, a1 = a1, a
        if d == FORWARD:
            seen += 1
            if seen == horizon:
                return cfg[C_FUY] * (yc - cfg[C_ZY]) + cfg[C_FUTH] * wrap_angle(thc - cfg[C_ZTH])
            # After the first iterate the parameter is back to nominal (the law is re-decided then).
            pw[int(cfg[C_SLOT])] = cfg[C_P0]
    return math.nan


@njit(_nrt=False)
def target_delta(s, prm, cfg, geo, lam, w, pw):
    """Targeting: the δ (|δ| ≤ δ_max, else 0) that puts the orbit on z*'s stable direction
    ``cfg[C_HORIZON]`` crossings ahead, from two probes (δ = 0 and δ = h) and a secant."""
    slot = int(cfg[C_SLOT])
    horizon = int(cfg[C_HORIZON])
    h = cfg[C_PROBE]
    for i in range(prm.shape[0]):
        pw[i] = prm[i]
    pw[slot] = cfg[C_P0]
    u0 = _probe(s, cfg, geo, lam, horizon, w, pw)
    for i in range(prm.shape[0]):
        pw[i] = prm[i]
    pw[slot] = cfg[C_P0] + h
    u1 = _probe(s, cfg, geo, lam, horizon, w, pw)
    slope = (u1 - u0) / h
    if not (slope != 0.0 and math.isfinite(slope) and math.isfinite(u0)):
        return 0.0
    d = -u0 / slope
    if abs(d) > cfg[C_DMAX]:
        return 0.0
    return d


@njit(_nrt=False, inline="always")
def _on_crossing(y, th, s, prm, mem, cfg, geo, lam, w, pw):
    """A forward crossing of one trajectory (``s`` its state just past the line): set its
    parameter for the next iterate; return the effort."""
    method = int(cfg[C_METHOD])
    if mem[M_CROSS] >= cfg[C_ON]:
        mem[M_ACTIVE] = 1.0
    mem[M_CROSS] += 1.0
    if method == CONTINUOUS:
        eff = mem[M_EFFORT]
        mem[M_EFFORT] = 0.0
        return eff
    d = 0.0
    if mem[M_ACTIVE] > 0.0:
        if method == OGY:
            d = ogy_delta(y, th, cfg[C_ZY], cfg[C_ZTH], cfg[C_GY], cfg[C_GTH], cfg[C_RADIUS], cfg[C_DMAX])
            if d == 0.0 and cfg[C_HORIZON] > 0.0 and not _near(y, th, cfg):
                d = target_delta(s, prm, cfg, geo, lam, w, pw)
        elif mem[M_HAVE_PREV] > 0.0:
            d = delayed_delta(y, th, mem[M_PREV_Y], mem[M_PREV_TH], cfg[C_GY], cfg[C_GTH], cfg[C_DMAX])
    mem[M_PREV_Y] = y
    mem[M_PREV_TH] = th
    mem[M_HAVE_PREV] = 1.0
    prm[int(cfg[C_SLOT])] = cfg[C_P0] + d
    return abs(d)


@njit(_nrt=False, inline="always")
def _near(y, th, cfg):
    """Inside OGY's capture neighbourhood (where the local law, not targeting, decides)."""
    return abs(y - cfg[C_ZY]) <= cfg[C_RADIUS] and abs(wrap_angle(th - cfg[C_ZTH])) <= cfg[C_RADIUS]


@njit(_nrt=False, inline="always")
def _step(s, s1, prm, mem, cfg, geo, lam, n, work):
    """One RK4 step of one trajectory (continuous feedback set first); returns its crossing."""
    if int(cfg[C_METHOD]) == CONTINUOUS:
        if int(cfg[C_SIGNAL]) == READING:
            sig = rhs_kernel(s, prm, geo, work[0])[0]
        else:
            sig = s[S_THETA]
        m = int(cfg[C_DELAY])
        slot = M_RING + n % m
        d = 0.0
        if n >= m and mem[M_ACTIVE] > 0.0:
            d = continuous_delta(mem[slot], sig, cfg[C_KC], prm[P_ALPHA], cfg[C_DMAX])
        mem[slot] = sig
        prm[P_SET] = cfg[C_P0] + d
        if abs(d) > mem[M_EFFORT]:
            mem[M_EFFORT] = abs(d)
    rk4_step(s, s1, prm, geo, work)
    return crossing_point(s[S_X], s[S_Y], s[S_THETA], s1[S_X], s1[S_Y], s1[S_THETA],
                          section_cell(s[S_X], lam), section_cell(s1[S_X], lam), n, prm[P_DT], lam)


@njit(_nrt=False)
def _controlled_run(s0, prm0, cfg, geo, lam, max_cross, max_steps, d0, u, n_renorm, rec, out, w, pw, mw):
    """One controlled run from state row ``s0``: ``rec`` gets a row per forward crossing, ``out`` the totals.

    ``n_renorm`` = 0 runs the reference alone (no exponent). ``w`` is (N_WORK, N_STATE),
    ``pw`` (3, N_PARAM: the two trajectories' and a probe's) and ``mw`` (2, memory width) scratch rows.
    """
    ref = w[RK4_WORK]
    ref1 = w[RK4_WORK + 1]
    cp = w[RK4_WORK + 2]
    cp1 = w[RK4_WORK + 3]
    sep = w[RK4_WORK + 4]
    fl = w[RK4_WORK + 5]
    pr = pw[0]
    pc = pw[1]
    mr = mw[0]
    mc = mw[1]
    for i in range(pr.shape[0]):
        pr[i] = prm0[i]
        pc[i] = prm0[i]
    for i in range(mr.shape[0]):
        mr[i] = 0.0
        mc[i] = 0.0
    # Control on from the start unless it is to wait for some crossings (continuous feedback
    # acts between crossings, so "on at crossing 0" means from the first step).
    if cfg[C_ON] <= 0.0:
        mr[M_ACTIVE] = 1.0
        mc[M_ACTIVE] = 1.0
    for i in range(N_STATE):
        ref[i] = s0[i]
        cp[i] = s0[i] + d0 * u[i]
    slot = int(cfg[C_SLOT])
    nf = 0
    nb = 0
    logsum = 0.0
    n_int = 0
    n_col = 0
    n = 0
    while n < max_steps and nf < max_cross:
        k, d, tc, yc, thc = _step(ref, ref1, pr, mr, cfg, geo, lam, n, w)
        if d == FORWARD:
            eff = _on_crossing(yc, thc, ref1, pr, mr, cfg, geo, lam, w, pw[2])
            rec[nf, R_T] = tc
            rec[nf, R_Y] = yc
            rec[nf, R_TH] = thc
            rec[nf, R_EFFORT] = eff
            rec[nf, R_LOGSUM] = logsum
            rec[nf, R_INTERVALS] = n_int
            nf += 1
        elif d == BACKWARD:
            nb += 1
        ref, ref1 = ref1, ref
        if n_renorm > 0:
            k, d, tc, yc, thc = _step(cp, cp1, pc, mc, cfg, geo, lam, n, w)
            if d == FORWARD:
                _on_crossing(yc, thc, cp1, pc, mc, cfg, geo, lam, w, pw[2])
            cp, cp1 = cp1, cp
        n += 1
        if n_renorm > 0 and n % n_renorm == 0:
            # Transverse separation (its component along the reference's flow vector removed),
            # measured and pulled back as the Lyapunov kernels do (integrate.renormalise).
            rhs_kernel(ref, pr, geo, fl)
            lg, col, f = renormalise_transverse(ref, cp, sep, fl, d0, u)
            if col == 0:
                logsum += lg
                # The loop's continuous memory: the held parameter, the previous section point, the ring.
                pc[slot] = pr[slot] + (pc[slot] - pr[slot]) * f
                mc[M_PREV_Y] = mr[M_PREV_Y] + (mc[M_PREV_Y] - mr[M_PREV_Y]) * f
                mc[M_PREV_TH] = mr[M_PREV_TH] + wrap_angle(mc[M_PREV_TH] - mr[M_PREV_TH]) * f
                for i in range(M_RING, mr.shape[0]):
                    mc[i] = mr[i] + (mc[i] - mr[i]) * f
            else:  # the copy was re-seeded at ref + d0·u; its loop state restarts from the reference's
                n_col += 1
                for i in range(mr.shape[0]):
                    mc[i] = mr[i]
                for i in range(pr.shape[0]):
                    pc[i] = pr[i]
            n_int += 1
    out[O_FORWARD] = nf
    out[O_BACKWARD] = nb
    out[O_STEPS] = n
    out[O_LOGSUM] = logsum
    out[O_INTERVALS] = n_int
    out[O_COLLAPSED] = n_col


@njit(parallel=True)
def control_batch(state, prm, cfg, geo, lam, max_cross, max_steps, d0, u, n_renorm, mem_width, rec, out):
    """:func:`_controlled_run` for every start (rows of ``state``), on all cores.

    ``rec`` is (starts, max_cross, N_REC), ``out`` (starts, N_OUT); scratch rows are
    allocated once per run, never per step.
    """
    for j in prange(state.shape[0]):
        w = np.empty((N_WORK, N_STATE))
        pw = np.empty((3, prm.shape[0]))
        mw = np.empty((2, mem_width))
        _controlled_run(state[j], prm, cfg, geo, lam, max_cross, max_steps, d0, u, n_renorm, rec[j], out[j],
                        w, pw, mw)


@njit
def control_serial(state, prm, cfg, geo, lam, max_cross, max_steps, d0, u, n_renorm, mem_width, rec, out):
    """:func:`control_batch` on one thread (same numbers)."""
    w = np.empty((N_WORK, N_STATE))
    pw = np.empty((3, prm.shape[0]))
    mw = np.empty((2, mem_width))
    for j in range(state.shape[0]):
        _controlled_run(state[j], prm, cfg, geo, lam, max_cross, max_steps, d0, u, n_renorm, rec[j], out[j],
                        w, pw, mw)
