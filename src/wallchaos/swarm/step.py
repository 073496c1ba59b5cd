"""Synchronous RK4 of a whole swarm: every stage evaluates every robot at that stage's positions.

One step: build the cell list on the step's starting positions (search radius
``R_max + ρ_max + 2·v_max·Δt``, so the same list serves all four stages: no stage
position is farther than v·Δt from its start), then four parallel passes over the robots,
one per stage, each reading only that stage's positions of all robots (so no robot moves
"first"); the last pass also combines the stages, finds section crossings and records. Per robot the arithmetic is that of
:func:`wallchaos.integrate.rk4.rk4_step`, in the same order, so a robot that never has
another in range follows the single-robot trajectory bit for bit.

A robot's reading is MODEL.md's ``min(R, wall, discs)``. The discs are looked at first;
their least distance ``s_disc`` (or R) then becomes the wall sensor's range, i.e. the row's
``P_R`` slot handed to :func:`~wallchaos.model.dynamics.rhs_kernel`, whose sensor returns
``min(s_disc, wall)`` and applies the control law to it. So the swarm drives the very
right-hand side of one robot, and any law added there drives swarms too. On a tie the
disc is reported (the wall sensor replaces its range only by a strictly nearer point);
between discs at one distance the one with the nearer centre, then the lower index, is
reported: a rule that does not depend on the order robots are visited in.

With soft repulsion (stiffness k > 0), each overlap δ = ρ_i + ρ_j − |c_i − c_j| > 0 adds
``k·δ`` along the unit vector from j to i to robot i's velocity. The sum over neighbours
is taken in fixed point (``config.SWARM_REPULSION_SCALE``) so that it is exact and free
of order; the stage displacements are then checked against the cell list's skin and the
list rebuilt wider in the rare step that needs it.
"""

from __future__ import annotations

import math

import numpy as np
from numba import prange

from wallchaos import config
from wallchaos._numba_cache import njit
from wallchaos.integrate.crossing import NO_CROSSING, crossing_point, section_cell
from wallchaos.integrate.rk4 import call_update
from wallchaos.model.discs import disc_kernel
from wallchaos.model.dynamics import controlled_motion, rhs_kernel
from wallchaos.model.rows import N_STATE, P_COSPHI, P_DT, P_PHI, P_R, P_SINPHI, S_THETA, S_X, S_Y
from wallchaos.model.sensor import NONE, sensor_kernel
from wallchaos.swarm.cells import GRID_SIZE, build_cells

__all__ = ["SEEN_NONE", "SEEN_WALL", "run_chunk", "sense_all", "step_scratch"]

#: ``seen`` values: a robot index (>= 0), the wall, or nothing within R.
SEEN_NONE = -1
SEEN_WALL = -2

_CULL = 1.0 + config.SWARM_CULL_SLACK
_SCALE = config.SWARM_REPULSION_SCALE
_SPLIT = config.SWARM_CELL_SPLIT
_PARALLEL_MIN = config.SWARM_PARALLEL_MIN


@njit(_nrt=False, inline="always")
def _fixed(v):
    return int(math.floor(v * _SCALE + 0.5))


@njit(_nrt=False, inline="always")
def _eval_robot(i, pos, prm, work, rho, geo, g, cell_of, cstart, items, stiff, out_k, stage,
                rep_s, rep_seen, rep_kind, rep_seg, rep_ov, ctl, rd, t, upd):
    """Derivatives of robot i at positions ``pos`` into ``out_k[stage, i]``; at stage 0 also its report.

    ``ctl`` None: the built-in numbered law (:func:`rhs_kernel`, compiled as before
    controllers existed). Otherwise ``ctl`` = (law, update) of a controller, ``rd`` the
    robots' readings rows, ``t`` the stage's time; with ``upd`` (stage 0 of a step after
    the first) the controller's update for the previous step is called first, with the
    readings at this state, as the single robot's step calls it when it reaches a state.
    """
    x = pos[i, S_X]
    y = pos[i, S_Y]
    th = pos[i, S_THETA]
    p = prm[i]
    R = p[P_R]
    cphi = p[P_COSPHI]
    sphi = p[P_SINPHI]
    full = p[P_PHI] >= math.pi
    hx = math.cos(th)
    hy = math.sin(th)
    lx = hx * cphi - hy * sphi
    ly = hx * sphi + hy * cphi
    rx = hx * cphi + hy * sphi
    ry = hy * cphi - hx * sphi
    rho_i = rho[i]
    L = g[6]
    nx = int(g[2])
    ny = int(g[5])
    count = stage == 0
    best = R
    bj = -1
    bk = 0
    bd2 = math.inf
    ov = 0
    fx = 0
    fy = 0
    c = cell_of[i]
    ix = c % nx
    iy = c // nx
    inv_L = 1.0 / L if L > 0.0 else 0.0
    # Cells are at least C / _SPLIT wide: visit _SPLIT columns and rows either side (mod nx
    # on a ring), or every column of a ring too short for that (none is visited twice).
    if L > 0.0 and nx < 2 * _SPLIT + 1:
        x_first = 0
        x_count = nx
    elif L > 0.0:
        x_first = ix - _SPLIT
        x_count = 2 * _SPLIT + 1
    else:
        x_first = max(ix - _SPLIT, 0)
        x_count = min(ix + _SPLIT, nx - 1) - x_first + 1
    for jy in range(max(iy - _SPLIT, 0), min(iy + _SPLIT, ny - 1) + 1):
        for a in range(x_count):
            jx = (x_first + a) % nx
            cell = jy * nx + jx
            for q in range(cstart[cell], cstart[cell + 1]):
                j = items[q]
                if j == i:
                    continue
                wx = pos[j, S_X] - x
                if L > 0.0:
                    # Nearest image, in [−L/2, L/2) (a multiplication by 1/L can only move
                    # the choice at |wx| ≈ L/2, far out of range: L > 2(R + ρ)).
                    wx -= L * math.floor(wx * inv_L + 0.5)
                wy = pos[j, S_Y] - y
                d2 = wx * wx + wy * wy
                rj = rho[j]
                if count or stiff > 0.0:
                    sr = rho_i + rj
                    if d2 < sr * sr:
                        ov += 1
                        if stiff > 0.0 and d2 > 0.0:
                            d = math.sqrt(d2)
                            f = stiff * (sr - d) / d
                            fx -= _fixed(f * wx)
                            fy -= _fixed(f * wy)
                lim = best + rj
                if d2 > lim * lim * _CULL:
                    continue  # every point of j's disc is farther than the best so far
                t, k = disc_kernel(wx, wy, hx, hy, lx, ly, rx, ry, cphi, sphi, full, R, rj)
                # Ties (two discs one distance away, typically 0 from inside both) go to the
                # nearer centre, then the lower index: an order-free rule, and one that a
                # permutation of the robots only changes in exact coincidences.
                if t < best or (t == best and bj >= 0 and (d2 < bd2 or (d2 == bd2 and j < bj))):
                    best = t
                    bj = j
                    bk = k
                    bd2 = d2
    w = work[i]
    w[P_R] = best  # the discs' reading becomes the wall sensor's range: s = min(best, wall)
    ds = out_k[stage, i]
    if ctl is None:
        rep = rhs_kernel(pos[i], w, geo, ds)
    else:
        s = pos[i]
        rep = sensor_kernel(x, y, hx, hy, cphi, sphi, full, best, geo)
        ri = rd[i]
        ri[0] = rep[0]
        if upd:
            call_update(ctl[1], t, s, ri, p)
        # The law sees the robot's own parameter row (its P_R is R, not the discs' reading).
        controlled_motion(t, s, p, ds, ctl[0], ri, hx, hy)
    if stiff > 0.0:
        ds[S_X] += fx / _SCALE
        ds[S_Y] += fy / _SCALE
    if count:
        rep_s[i] = rep[0]
        if rep[5] != NONE:
            rep_seen[i] = SEEN_WALL
            rep_kind[i] = rep[5]
            rep_seg[i] = rep[3]
        else:
            rep_seen[i] = bj if bj >= 0 else SEEN_NONE
            rep_kind[i] = bk
            rep_seg[i] = -1
        rep_ov[i] = ov


@njit(_nrt=False)
def _max_shift(a, b):
    m = 0.0
    for i in range(a.shape[0]):
        m = max(m, math.hypot(a[i, S_X] - b[i, S_X], a[i, S_Y] - b[i, S_Y]))
    return m


#: Robots per block of a parallel pass: each block is one call of a compiled function
#: without reference counting, so the per-robot work is inlined and pays no call overhead.
_BLOCK = 64


@njit(_nrt=False)
def _stage_block(lo, hi, stage, src, dst, a, X, prm, work, rho, geo, g, cell_of, cstart, items, stiff, K,
                 rep_s, rep_seen, rep_kind, rep_seg, rep_ov, ctl=None, rd=None, t=0.0, upd=False):
    """Stage ``stage`` for robots lo..hi−1 at positions src; their next-stage positions into dst."""
    for i in range(lo, hi):
        _eval_robot(i, src, prm, work, rho, geo, g, cell_of, cstart, items, stiff, K, stage,
                    rep_s, rep_seen, rep_kind, rep_seg, rep_ov, ctl, rd, t, upd)
        for c in range(X.shape[1]):
            dst[i, c] = X[i, c] + a * K[stage, i, c]


@njit(_nrt=False)
def _last_block(lo, hi, src, X, prm, work, rho, geo, g, cell_of, cstart, items, stiff, K,
                rep_s, rep_seen, rep_kind, rep_seg, rep_ov, step, record, row, lam, rec_f, rec_i,
                cross_n, cross_k, cross_v, cross_d, ctl=None, rd=None, rec_m=None):
    """Stage 4 for robots lo..hi−1, then the RK4 combination, recording and section crossings.

    Under a controller each recorded row of ``rec_m`` gets the robots' memory slots.
    Returns how many of these robots filled their crossing buffer.
    """
    dt = prm[0, P_DT]
    h6 = dt / 6.0
    cap = cross_k.shape[1]
    full = 0
    for i in range(lo, hi):
        _eval_robot(i, src, prm, work, rho, geo, g, cell_of, cstart, items, stiff, K, 3,
                    rep_s, rep_seen, rep_kind, rep_seg, rep_ov, ctl, rd, (step + 1) * dt, False)
        x = X[i, S_X]
        y = X[i, S_Y]
        th = X[i, S_THETA]
        if ctl is not None:
            if record:
                for c in range(N_STATE, X.shape[1]):
                    rec_m[row, i, c - N_STATE] = X[i, c]
        # rk4_step's combination, slot by slot in the same order (bit for bit)
        for c in range(X.shape[1]):
            X[i, c] = X[i, c] + h6 * (K[0, i, c] + 2.0 * K[1, i, c] + 2.0 * K[2, i, c] + K[3, i, c])
        x1 = X[i, S_X]
        y1 = X[i, S_Y]
        th1 = X[i, S_THETA]
        if record:
            rec_f[row, i, 0] = x
            rec_f[row, i, 1] = y
            rec_f[row, i, 2] = th
            rec_f[row, i, 3] = rep_s[i]
            rec_i[row, i, 0] = rep_seen[i]
            rec_i[row, i, 1] = rep_kind[i]
            rec_i[row, i, 2] = rep_seg[i]
            rec_i[row, i, 3] = rep_ov[i]
        if lam > 0.0:
            k, d, tc, yc, thc = crossing_point(x, y, th, x1, y1, th1, section_cell(x, lam), section_cell(x1, lam),
                                               step, dt, lam)
            if d != NO_CROSSING:
                m = cross_n[i]
                cross_k[i, m] = k
                cross_v[i, m, 0] = tc
                cross_v[i, m, 1] = yc
                cross_v[i, m, 2] = thc
                cross_d[i, m] = d
                cross_n[i] = m + 1
                if m + 1 >= cap:
                    full += 1
    return full


@njit(parallel=True)
def sense_all(X, prm, work, rho, geo, L, C, max_cells, g, cell_of, cstart, items, stiff, K,
              rep_s, rep_seen, rep_kind, rep_seg, rep_ov, scratch, ctl=None, rd=None, t=0.0, upd=False):
    """Stage-0 derivatives and reports of every robot at positions X (builds the cell list).

    Under a controller with ``upd``, each robot's update for the step that reached X runs first.
    """
    build_cells(X, L, C, max_cells, g, cell_of, cstart, items)
    n = X.shape[0]
    for b in prange((n + _BLOCK - 1) // _BLOCK):
        _stage_block(b * _BLOCK, min(n, (b + 1) * _BLOCK), 0, X, scratch, 0.0, X, prm, work, rho, geo, g,
                     cell_of, cstart, items, stiff, K, rep_s, rep_seen, rep_kind, rep_seg, rep_ov, ctl, rd, t, upd)


@njit(parallel=True)
def run_chunk(X, n0, n_steps, every, prm, work, rho, geo, L, C, reach, max_cells, lam, stiff,
              g, cell_of, cstart, items, K, P1, P2, rep_s, rep_seen, rep_kind, rep_seg, rep_ov,
              rec_f, rec_i, cross_n, cross_k, cross_v, cross_d, ctl=None, rd=None, rec_m=None):
    """Advance the swarm X (N state rows: x, y, θ unwrapped, then any controller memory) from step n0 by up to n_steps steps.

    Records every state n with n % every == 0 before stepping from it: rows of ``rec_f``
    (x, y, θ, s) and ``rec_i`` (seen, kind, segment, overlaps). Section crossings go to
    ``cross_*`` per robot (``lam`` = 0: none). Stops early when a robot's crossing buffer
    is full. Returns (steps done, rows recorded).

    ``ctl`` = (law, update) runs a controller (readings rows ``rd``, memory into ``rec_m``);
    None compiles the built-in law's step, unchanged.
    """
    n = X.shape[0]
    nb = (n + _BLOCK - 1) // _BLOCK
    # A small swarm's step costs less than four parallel regions' start and barrier
    # (far more on a shared machine): run it on this thread. The numbers are the same.
    serial = n < _PARALLEL_MIN
    dt = prm[0, P_DT]
    h2 = 0.5 * dt
    rows = 0
    done = 0
    for i in range(n):
        cross_n[i] = 0
    while done < n_steps:
        step = n0 + done
        build_cells(X, L, C, max_cells, g, cell_of, cstart, items)
        record = step % every == 0
        upd = step > 0
        t0 = step * dt
        th = t0 + h2
        # Stage s reads the positions of stage s and writes each robot's position for stage
        # s + 1 into the other buffer (X → P1 → P2 → P1), so one parallel pass per stage
        # suffices; the last pass combines the stages, moves X and records.
        for stage in range(3):
            src = X if stage == 0 else (P2 if stage == 2 else P1)
            dst = P2 if stage == 1 else P1
            a = h2 if stage < 2 else dt
            ts = t0 if stage == 0 else th
            _widen(stage, stiff, reach, X, src, L, max_cells, g, cell_of, cstart, items)
            if serial:
                _stage_block(0, n, stage, src, dst, a, X, prm, work, rho, geo, g, cell_of, cstart, items, stiff,
                             K, rep_s, rep_seen, rep_kind, rep_seg, rep_ov, ctl, rd, ts, upd and stage == 0)
                continue
            for b in prange(nb):
                _stage_block(b * _BLOCK, min(n, (b + 1) * _BLOCK), stage, src, dst, a, X, prm, work, rho, geo,
                             g, cell_of, cstart, items, stiff, K, rep_s, rep_seen, rep_kind, rep_seg, rep_ov,
                             ctl, rd, ts, upd and stage == 0)
        _widen(3, stiff, reach, X, P1, L, max_cells, g, cell_of, cstart, items)
        full = 0
        if serial:
            full = _last_block(0, n, P1, X, prm, work, rho, geo, g, cell_of, cstart, items, stiff, K, rep_s,
                               rep_seen, rep_kind, rep_seg, rep_ov, step, record, rows, lam, rec_f, rec_i,
                               cross_n, cross_k, cross_v, cross_d, ctl, rd, rec_m)
        else:
            for b in prange(nb):
                full += _last_block(b * _BLOCK, min(n, (b + 1) * _BLOCK), P1, X, prm, work, rho, geo, g, cell_of,
                                    cstart, items, stiff, K, rep_s, rep_seen, rep_kind, rep_seg, rep_ov, step,
                                    record, rows, lam, rec_f, rec_i, cross_n, cross_k, cross_v, cross_d,
                                    ctl, rd, rec_m)
        if record:
            rows += 1
        done += 1
        if full > 0:
            break
    return done, rows


@njit(_nrt=False)
def _widen(stage, stiff, reach, X, src, L, max_cells, g, cell_of, cstart, items):
    """With repulsion a robot can move farther than v·Δt within a step: widen the cell list if one did."""
    if stiff > 0.0 and stage > 0:
        need = (reach + 2.0 * _max_shift(X, src) * (1.0 + config.SWARM_SKIN_REL)) / _SPLIT
        if need > g[7]:
            build_cells(X, L, need, max_cells, g, cell_of, cstart, items)


@njit
def step_scratch(n, max_cells, width=N_STATE):
    """The scratch a step of n robots rebuilds every step, in run_chunk's argument order:
    ``(g, cell_of, cstart, items, K, P1, P2, rep_s, rep_seen, rep_kind, rep_seg, rep_ov)``."""
    return (np.zeros(GRID_SIZE), np.empty(n, np.int64), np.empty(max_cells + 1, np.int64), np.empty(n, np.int64),
            np.empty((4, n, width)), np.empty((n, width)), np.empty((n, width)), np.empty(n),
            np.empty(n, np.int64), np.empty(n, np.int64), np.empty(n, np.int64), np.empty(n, np.int64))
