"""Synchronous RK4 of a whole swarm: every stage evaluates every robot at that stage's positions.

One step: build the cell list on the step's starting positions (search radius
``R_max + ρ_max + 2·v_max·Δt``, so the same list serves all four stages: no stage
position is farther than v·Δt from its start), then four parallel passes over the robots,
one per stage, each reading only that stage's positions of all robots (so no robot moves
"first"); the last pass also combines the stages, finds section crossings and records. The
built-in laws without repulsion run the step instead as one parallel region of domains
(:func:`_domain`, stretches of the ring of about ``config.SWARM_TILE`` robots, at least one
per thread), each evaluating the halo of stage positions it reads itself: a step has one
barrier instead of four, and each domain's rows stay in cache through its four stages
instead of being read from memory once per stage. Per robot the arithmetic is that of
:func:`wallchaos.integrate.rk4.rk4_step`, in the same order, so a robot that never has
another in range follows the single-robot trajectory bit for bit.

A robot's reading is MODEL.md's ``min(R, wall, discs)``. The discs are looked at first;
their least distance ``s_disc`` (or R) then becomes the wall sensor's range handed to
:func:`~wallchaos.model.dynamics.rhs_at` (the single robot's ``rhs_kernel`` with the range
and the heading's cos and sin given; compiled here as ``_rhs_inline``, the same lines with
the sensor inlined), whose sensor returns ``min(s_disc, wall)`` and applies the control
law to it. So the swarm drives the very right-hand side of one robot, and any law added
there (``omega_kernel``) drives swarms too. On a tie the
disc is reported (the wall sensor replaces its range only by a strictly nearer point);
between discs at one distance the one with the nearer centre, then the lower index, is
reported: a rule that does not depend on the order robots are visited in.

With soft repulsion (stiffness k > 0), each overlap δ = ρ_i + ρ_j − |c_i − c_j| > 0 adds
``k·δ`` along the unit vector from j to i to robot i's velocity. The sum over neighbours
is taken in fixed point (``config.SWARM_REPULSION_SCALE``) so that it is exact and free
of order; the stage displacements are then checked against the cell list's skin and the
list rebuilt wider in the rare step that needs it.

Memory order. Within :func:`run_chunk` the robots are stored in the cell list's order,
re-sorted at every step (a stable counting sort, then the robots whose slot changed, few
since robots barely move in a step, have their state, parameters and radius moved in
place, :func:`_sort`): a pass then walks every array it touches in
memory order, and a robot's candidates are its neighbours in memory. Each slot keeps its
robot's index (``ids``), which the tie rule, the records and the crossings use, so the
numbers are those of any other order; the caller's arrays stay in robot order.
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
from wallchaos.model.dynamics import controlled_motion
from wallchaos.model.laws import omega_kernel
from wallchaos.model.rows import (N_STATE, P_ALPHA, P_COSPHI, P_DT, P_LAW, P_PHI, P_R, P_SET, P_SINPHI, P_V,
                                  S_THETA, S_X, S_Y)
from wallchaos.model.sensor import NONE, sensor_kernel
from wallchaos.swarm.cells import GRID_SIZE, build_cells, nearest_image
from wallchaos.swarm.sensing import disc_wins, record_readings, sensed_robot

__all__ = ["SEEN_NONE", "SEEN_WALL", "run_chunk", "sense_all", "sense_serial", "step_scratch"]

#: ``seen`` values: a robot index (>= 0), the wall, or nothing within R.
SEEN_NONE = -1
SEEN_WALL = -2

_CULL = 1.0 + config.SWARM_CULL_SLACK
_SCALE = config.SWARM_REPULSION_SCALE
_SPLIT = config.SWARM_CELL_SPLIT
_PARALLEL_MIN = config.SWARM_PARALLEL_MIN

#: The wall sensor compiled into the passes: ``sensor_kernel``'s own source, inlined by numba.
#: Called, it receives the wall's eight arrays on the stack (about sixty words pushed, four
#: times a robot-step); inlined, they stay in registers across the robots of a block (1.10x
#: the robot-steps per second at N = 10^4 on one core). Same source, same operations in the
#: same order (no fast-math), so the same bits: tests/swarm pins N = 1 to the single robot.
# (getattr: under NUMBA_DISABLE_JIT sensor_kernel is the plain function itself.)
_wall_sensor = njit(_nrt=False, inline="always")(getattr(sensor_kernel, "py_func", sensor_kernel))


@njit(_nrt=False, inline="always")
def _rhs_inline(x, y, c, sn, R, prm, geo, ds):
    """:func:`~wallchaos.model.dynamics.rhs_at` line for line, with the wall sensor inlined (``_wall_sensor``)."""
    rep = _wall_sensor(x, y, c, sn, prm[P_COSPHI], prm[P_SINPHI], prm[P_PHI] >= math.pi, R, geo)
    v = prm[P_V]
    ds[S_X] = v * c
    ds[S_Y] = v * sn
    ds[S_THETA] = omega_kernel(int(prm[P_LAW]), rep[0] - prm[P_SET], prm[P_ALPHA])
    return rep


@njit(_nrt=False, inline="always")
def _fixed(v):
    return int(math.floor(v * _SCALE + 0.5))


@njit(_nrt=False, inline="always")
def _finite_row(s):
    for c in range(s.shape[0]):
        if not abs(s[c]) < math.inf:
            return False
    return True


@njit(_nrt=False, inline="always")
def _eval_robot(i, pos, ids, rho, items, prm, geo, g, cell_of, cstart, stiff, out_k, stage,
                rep_s, rep_seen, rep_kind, rep_seg, rep_ov, ctl, rd, t, upd, nbr, nbn):
    """Derivatives of the robot in slot i at positions ``pos`` into ``out_k[stage, i]``; at stage 0 also its report.

    ``ids`` are the slots' robot indices (what ``seen`` reports and ties compare).
    ``nbr``, ``nbn`` (rows of ``_NBR`` slots, or empty): at stage 0 the robots within the
    cell list's search radius are listed there, and stages 1–3 look at that list instead
    of the cells (a robot farther at the step's start cannot come within range of the
    robot during the step, which is why one list serves the four stages); a robot with
    more than ``_NBR`` of them (count −1) scans the cells at every stage.
    ``ctl`` None: the built-in numbered law (``_rhs_inline``, compiled as before
    controllers existed). Otherwise ``ctl`` = (law, update) of a controller, ``rd`` the
    robots' readings rows, ``t`` the stage's time; with ``upd`` (stage 0 of a step after
    the first) the controller's update for the previous step is called first, with the
    readings at this state, as the single robot's step calls it when it reaches a state.
    """
    if sensed_robot(ctl, i, pos, ids, rho, items, prm, geo, g, cell_of, cstart, stiff, out_k, stage,
                    rep_s, rep_seen, rep_kind, rep_seg, rep_ov, t, upd):
        return  # several sensors per robot (swarm/sensing.py); compiled out on the other paths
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
    inv_L = 1.0 / L if L > 0.0 else 0.0
    # The list needs each stage within v·Δt of the step's start: the built-in law, no repulsion.
    # Brute force (one cell, an infinite search radius) looks at every pair at every stage.
    listing = nbr.shape[0] > 0 and ctl is None and stiff == 0.0 and g[7] < math.inf
    nb = nbn[i] if listing and stage > 0 else -1  # read once: another thread may rewrite it alike
    from_list = nb >= 0
    m = 0
    bq = 0
    cnt = 0
    if from_list:
        # Stages 1–3 of a listed robot: only the cull, the disc and the tie rule (no overlap
        # count, no repulsion, no listing happen there), in a loop of its own, which keeps
        # its few values in registers. The list is walked from the robot that gave the
        # previous stage's reading (it usually gives this one), so the farther ones fail the
        # cull without their disc being evaluated. The least reading and the tie rule do not
        # depend on the order candidates are looked at, so neither does the result.
        cnt = nb & _COUNT_MASK
        rot = nb >> _FIRST_SHIFT
        for u in range(cnt):
            qq = u + rot
            if qq >= cnt:
                qq -= cnt
            j = nbr[i, qq]
            wx, wy = nearest_image(pos, j, x, y, L, inv_L)
            d2 = wx * wx + wy * wy
            rj = rho[j]
            lim = best + rj
            if d2 > lim * lim * _CULL:
                continue
            tt, k = disc_kernel(wx, wy, hx, hy, lx, ly, rx, ry, cphi, sphi, full, R, rj)
            if tt <= best:
                oj = ids[j]
                if disc_wins(tt, d2, oj, best, bj, bd2):
                    best = tt
                    bj = oj
                    bk = k
                    bd2 = d2
                    bq = qq
    else:
        c = cell_of[i]
        ix = c // ny
        iy = c - ix * ny
        # Cells are at least C / _SPLIT wide: visit _SPLIT columns and rows either side (mod nx
        # on a ring), or every column of a ring too short for that (none is visited twice).
        # Cells are numbered column by column, so a column's rows are one run of ``items``.
        if L > 0.0 and nx < 2 * _SPLIT + 1:
            jx = 0
            x_count = nx
        elif L > 0.0:
            jx = ix - _SPLIT
            if jx < 0:
                jx += nx
            x_count = 2 * _SPLIT + 1
        else:
            jx = max(ix - _SPLIT, 0)
            x_count = min(ix + _SPLIT, nx - 1) - jx + 1
        y_lo = max(iy - _SPLIT, 0)
        y_end = min(iy + _SPLIT, ny - 1) + 1
        r2 = (g[7] * _SPLIT) ** 2 * _LIST_SLACK
        for _ in range(x_count):
            base = jx * ny
            for u in range(cstart[base + y_lo], cstart[base + y_end]):
                j = items[u]
                if j == i:
                    continue
                wx, wy = nearest_image(pos, j, x, y, L, inv_L)
                d2 = wx * wx + wy * wy
                at = m  # j's place in the list, if it is listed now
                if listing and stage == 0 and d2 <= r2:
                    if m < _NBR:
                        nbr[i, m] = j
                    m += 1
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
                tt, k = disc_kernel(wx, wy, hx, hy, lx, ly, rx, ry, cphi, sphi, full, R, rj)
                if tt <= best:  # the tie rule: disc_wins
                    oj = ids[j]
                    if disc_wins(tt, d2, oj, best, bj, bd2):
                        best = tt
                        bj = oj
                        bk = k
                        bd2 = d2
                        bq = at
            jx += 1
            if jx == nx:
                jx = 0
    if listing and stage == 0:
        if bj < 0 or bq >= m:
            bq = 0
        nbn[i] = m | (bq << _FIRST_SHIFT) if m <= _NBR else -1
    elif from_list and stage < 3 and bj >= 0:
        # Where the next stage starts. Under domains two threads may evaluate this robot
        # (the halo), at different stages: either value is a place in the same list.
        nbn[i] = cnt | (bq << _FIRST_SHIFT)
    ds = out_k[stage, i]
    if ctl is None:
        # The discs' reading becomes the wall sensor's range: s = min(best, wall).
        rep = _rhs_inline(x, y, hx, hy, best, p, geo, ds)
    else:
        s = pos[i]
        if abs(x) < math.inf and abs(y) < math.inf and abs(hx) <= 1.0:
            rep = sensor_kernel(x, y, hx, hy, cphi, sphi, full, best, geo)
        else:
            # A stage a controller made non-finite (the run stops after this step): a
            # non-finite pose would index the wall's spatial hash with garbage.
            rep = (math.nan, math.nan, math.nan, -1, 0, 0)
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


#: Neighbours listed per robot at stage 0 for the other three stages (more: it scans cells).
_NBR = 24
#: The list takes every robot within the search radius, with room for the rounding of d².
_LIST_SLACK = 1.0 + 1e-9
#: ``nbn`` packs a listed robot's count (low bits) and the place stages 1–3 start from.
_FIRST_SHIFT = 8
_COUNT_MASK = (1 << _FIRST_SHIFT) - 1


#: Robots per block of a parallel pass: each block is one call of a compiled function
#: without reference counting, so the per-robot work is inlined and pays no call overhead.
#: Blocks are slices of the cell order: equal stretches of the ring, neighbours in memory.
_BLOCK = 64


@njit(_nrt=False)
def _stage_block(lo, hi, stage, src, dst, a, X, ids, prm, rho, geo, g, cell_of, cstart, items, stiff, K,
                 rep_s, rep_seen, rep_kind, rep_seg, rep_ov, nbr, nbn, ctl=None, rd=None, t=0.0, upd=False):
    """Stage ``stage`` for the robots items[lo..hi−1] at positions src; their next-stage positions into dst.

    Returns how many of these robots a controller's update (``upd``) left non-finite.
    """
    bad = 0
    for q in range(lo, hi):
        i = items[q]
        _eval_robot(i, src, ids, rho, items, prm, geo, g, cell_of, cstart, stiff, K, stage,
                    rep_s, rep_seen, rep_kind, rep_seg, rep_ov, ctl, rd, t, upd, nbr, nbn)
        if ctl is not None:
            if upd and not _finite_row(src[i]):
                bad += 1  # the controller's update made this state non-finite
        for c in range(X.shape[1]):
            dst[i, c] = X[i, c] + a * K[stage, i, c]
    return bad


#: Added to a block's count of full crossing buffers for each robot whose state is not finite.
_BAD = 1 << 32


@njit(_nrt=False)
def _last_block(lo, hi, src, X, ids, prm, rho, geo, g, cell_of, cstart, items, stiff, K,
                rep_s, rep_seen, rep_kind, rep_seg, rep_ov, step, record, row, lam, rec_f, rec_i,
                cross_n, cross_k, cross_v, cross_d, bak, cstep, nbr, nbn, ctl=None, rd=None, rec_m=None):
    """Stage 4 for the robots items[lo..hi−1], then the RK4 combination, recording and section crossings.

    Records and crossings go to each robot's index (``ids``). Each robot's state before the
    step is kept in ``bak`` and the step of its last crossing in ``cstep``, so that a step
    that makes any state non-finite can be undone. Under a controller each recorded row of
    ``rec_m`` gets the robots' memory slots. Returns how many of these robots filled their
    crossing buffer, plus ``_BAD`` for each whose new state is not finite.
    """
    dt = prm[0, P_DT]
    h6 = dt / 6.0
    cap = cross_k.shape[1]
    full = 0
    for q in range(lo, hi):
        i = items[q]
        _eval_robot(i, src, ids, rho, items, prm, geo, g, cell_of, cstart, stiff, K, 3,
                    rep_s, rep_seen, rep_kind, rep_seg, rep_ov, ctl, rd, (step + 1) * dt, False, nbr, nbn)
        oi = ids[i]
        x = X[i, S_X]
        y = X[i, S_Y]
        th = X[i, S_THETA]
        if ctl is not None:
            if record:
                for c in range(N_STATE, X.shape[1]):
                    rec_m[row, oi, c - N_STATE] = X[i, c]
                record_readings(ctl, rec_m, row, oi, X.shape[1] - N_STATE)
        # rk4_step's combination, slot by slot in the same order (bit for bit)
        for c in range(X.shape[1]):
            bak[i, c] = X[i, c]
            X[i, c] = X[i, c] + h6 * (K[0, i, c] + 2.0 * K[1, i, c] + 2.0 * K[2, i, c] + K[3, i, c])
        if not _finite_row(X[i]):
            full += _BAD
        x1 = X[i, S_X]
        y1 = X[i, S_Y]
        th1 = X[i, S_THETA]
        if record:
            rec_f[row, oi, 0] = x
            rec_f[row, oi, 1] = y
            rec_f[row, oi, 2] = th
            rec_f[row, oi, 3] = rep_s[i]
            rec_i[row, oi, 0] = rep_seen[i]
            rec_i[row, oi, 1] = rep_kind[i]
            rec_i[row, oi, 2] = rep_seg[i]
            rec_i[row, oi, 3] = rep_ov[i]
        if lam > 0.0:
            k, d, tc, yc, thc = crossing_point(x, y, th, x1, y1, th1, section_cell(x, lam), section_cell(x1, lam),
                                               step, dt, lam)
            if d != NO_CROSSING:
                m = cross_n[oi]
                cross_k[oi, m] = k
                cross_v[oi, m, 0] = tc
                cross_v[oi, m, 1] = yc
                cross_v[oi, m, 2] = thc
                cross_d[oi, m] = d
                cross_n[oi] = m + 1
                cstep[oi] = step
                if m + 1 >= cap:
                    full += 1
    return full


#: Stages a domain evaluates beyond its own columns: a robot reads robots at most _SPLIT
#: columns away, so stage s (0–2) is needed 3 − s such layers out.
_LAYERS = 3
#: Fewest own columns per domain (the halos of one domain must not meet round a ring).
_DOMAIN_MIN = 2 * _LAYERS * _SPLIT


@njit(_nrt=False, inline="always")
def _cut(n, nx, threads, tile):
    """How many domains a step of n robots on nx cell columns is cut into; 0: run the passes.

    About n / ``tile`` when ``tile`` > 0, even on one thread: few enough robots that a
    domain's rows stay in a core's L2 cache through its four stages, so a step reads each
    robot's rows from memory about once instead of once per stage (the halos cost a few per
    cent more robot evaluations). A multiple of the threads, each taking a contiguous run of
    as many domains (3 domains on 2 threads would leave one thread idle a third of the
    step). At most nx / _DOMAIN_MIN, so that no domain's halos meet round a ring. Fewer
    than two, or fewer than the threads, and the passes run instead.
    """
    d = threads
    if tile > 0:
        d = max(d, n // tile)
    d = -(-d // threads) * threads
    cap = nx // _DOMAIN_MIN
    if d > cap:
        d = cap - cap % threads
    if d < 2 or d < threads:
        return 0
    return d


@njit(_nrt=False)
def _domain(d, D, Xs, S1, S2, S3, Xn, bak, ids, prm, rho, geo, g, cell_of, cstart, items, K,
            rep_s, rep_seen, rep_kind, rep_seg, rep_ov, step, record, row, lam, rec_f, rec_i,
            cross_n, cross_k, cross_v, cross_d, cstep, nbr, nbn, h2, dt):
    """One whole step of the robots in domain d of D (columns d·nx/D … (d+1)·nx/D − 1), in no barrier.

    Stage s is evaluated for the domain's robots and those within _LAYERS − s layers of
    _SPLIT columns around it (the stage-(s+1) positions the next layer needs), so the
    domain never waits for another: the robots near its edges are evaluated by both
    neighbouring domains, with the same arithmetic on the same inputs. Every store to a
    slot of S1–S3, K, the reports and the neighbour list during the step therefore writes
    the same bits whichever domain makes it, and a domain reads a slot only after storing
    it itself; the new states go to Xn (own slots only), Xs is only read. Returns what
    :func:`_last_block` returns for the domain's robots.
    """
    nx = int(g[2])
    ny = int(g[5])
    ring = g[6] > 0.0
    c0 = d * nx // D
    c1 = (d + 1) * nx // D
    for stage in range(_LAYERS):
        src = Xs if stage == 0 else (S1 if stage == 1 else S2)
        dst = S1 if stage == 0 else (S2 if stage == 1 else S3)
        a = h2 if stage < 2 else dt
        halo = _SPLIT * (_LAYERS - stage)
        lo = c0 - halo
        hi = c1 + halo
        if ring and lo < 0:
            _stage_block(cstart[(lo + nx) * ny], cstart[nx * ny], stage, src, dst, a, Xs, ids, prm, rho, geo, g,
                         cell_of, cstart, items, 0.0, K, rep_s, rep_seen, rep_kind, rep_seg, rep_ov, nbr, nbn)
        if ring and hi > nx:
            _stage_block(0, cstart[(hi - nx) * ny], stage, src, dst, a, Xs, ids, prm, rho, geo, g,
                         cell_of, cstart, items, 0.0, K, rep_s, rep_seen, rep_kind, rep_seg, rep_ov, nbr, nbn)
        lo = max(lo, 0)
        hi = min(hi, nx)
        _stage_block(cstart[lo * ny], cstart[hi * ny], stage, src, dst, a, Xs, ids, prm, rho, geo, g,
                     cell_of, cstart, items, 0.0, K, rep_s, rep_seen, rep_kind, rep_seg, rep_ov, nbr, nbn)
    lo = cstart[c0 * ny]
    hi = cstart[c1 * ny]
    for q in range(lo, hi):
        for c in range(Xs.shape[1]):
            Xn[q, c] = Xs[q, c]
    return _last_block(lo, hi, S3, Xn, ids, prm, rho, geo, g, cell_of, cstart, items, 0.0, K,
                       rep_s, rep_seen, rep_kind, rep_seg, rep_ov, step, record, row, lam, rec_f, rec_i,
                       cross_n, cross_k, cross_v, cross_d, bak, cstep, nbr, nbn)


@njit(parallel=True)
def sense_all(X, prm, rho, geo, L, C, max_cells, g, cell_of, cstart, items, stiff, K,
              rep_s, rep_seen, rep_kind, rep_seg, rep_ov, scratch, ctl=None, rd=None, t=0.0, upd=False):
    """Stage-0 derivatives and reports of every robot at positions X (builds the cell list).

    Under a controller with ``upd``, each robot's update for the step that reached X runs first.
    """
    n = X.shape[0]
    ids = np.arange(n)
    nbr = np.empty((0, 1), np.int64)
    nbn = np.empty(0, np.int64)
    build_cells(X, L, C, max_cells, g, cell_of, cstart, items)
    for b in prange((n + _BLOCK - 1) // _BLOCK):
        _stage_block(b * _BLOCK, min(n, (b + 1) * _BLOCK), 0, X, scratch, 0.0, X, ids, prm, rho, geo, g,
                     cell_of, cstart, items, stiff, K, rep_s, rep_seen, rep_kind, rep_seg, rep_ov, nbr, nbn,
                     ctl, rd, t, upd)


@njit
def sense_serial(X, prm, rho, geo, L, C, max_cells, g, cell_of, cstart, items, stiff, K,
                 rep_s, rep_seen, rep_kind, rep_seg, rep_ov, scratch):
    """:func:`sense_all` on this thread (for callers that are themselves one of many threads)."""
    n = X.shape[0]
    build_cells(X, L, C, max_cells, g, cell_of, cstart, items)
    _stage_block(0, n, 0, X, scratch, 0.0, X, np.arange(n), prm, rho, geo, g, cell_of, cstart, items, stiff, K,
                 rep_s, rep_seen, rep_kind, rep_seg, rep_ov, np.empty((0, 1), np.int64), np.empty(0, np.int64))


@njit(_nrt=False)
def _sort(X, prm, rho, ids, Xt, Pt, Rt, It, Ct, L, C, max_cells, g, cell_of, cstart, items):
    """Build the cell list on X and move every robot to its slot in the cell order, in place.

    Afterwards slot q of X, prm, rho and ids holds the q-th robot of the order: ``items``
    is the identity and ``cell_of`` follows the slots; ``It`` gets the ids before the move
    (the order a backup taken in the previous step is in). The robots were in the previous
    step's cell order and barely moved, and the counting sort is stable, so only the few
    that changed cell (and those they passed) change slot: just those rows are gathered
    into Xt, Pt, Rt, Ct and put back, instead of moving every row at every step.
    """
    build_cells(X, L, C, max_cells, g, cell_of, cstart, items)
    n = X.shape[0]
    w = X.shape[1]
    pw = prm.shape[1]
    for q in range(n):
        It[q] = ids[q]
    for q in range(n):
        j = items[q]
        if j != q:
            for c in range(w):
                Xt[q, c] = X[j, c]
            for c in range(pw):
                Pt[q, c] = prm[j, c]
            Rt[q] = rho[j]
            Ct[q] = cell_of[j]
    for q in range(n):
        j = items[q]
        if j != q:
            for c in range(w):
                X[q, c] = Xt[q, c]
            for c in range(pw):
                prm[q, c] = Pt[q, c]
            rho[q] = Rt[q]
            ids[q] = It[j]
            cell_of[q] = Ct[q]
            items[q] = q


@njit(_nrt=False)
def _undo(X, bak, bak_ids, ids, out, cross_n, cstep, step, status):
    """Stop on a non-finite state: every robot back at the state before step ``step``.

    ``bak`` holds that state, its slots' robots ``bak_ids``; it goes to ``out`` in robot
    order and that step's crossings are dropped. ``status`` (when given) gets the lowest
    robot index whose row of X (slots ``ids``) is not finite, the step of the state the
    run goes back to, and that robot's non-finite row.
    """
    n = X.shape[0]
    first = -1
    at = 0
    for i in range(n):
        if not _finite_row(X[i]) and (first < 0 or ids[i] < first):
            first = ids[i]
            at = i
    if status is not None:
        status[0] = first
        status[1] = step
        for c in range(X.shape[1]):
            status[2 + c] = X[at, c]
    for i in range(n):
        oi = bak_ids[i]
        for c in range(X.shape[1]):
            out[oi, c] = bak[i, c]
        if cstep[oi] == step:
            cross_n[oi] -= 1


@njit(parallel=True)
def run_chunk(X, n0, n_steps, every, prm, rho, geo, L, C, reach, max_cells, lam, stiff,
              g, cell_of, cstart, items, K, P1, P2, rep_s, rep_seen, rep_kind, rep_seg, rep_ov,
              rec_f, rec_i, cross_n, cross_k, cross_v, cross_d, ctl=None, rd=None, rec_m=None, status=None,
              first_update=False, domains=1, tile=0):
    """Advance the swarm X (N state rows: x, y, θ unwrapped, then any controller memory) from step n0 by up to n_steps steps.

    Records every state n with n % every == 0 before stepping from it: rows of ``rec_f``
    (x, y, θ, s) and ``rec_i`` (seen, kind, segment, overlaps). Section crossings go to
    ``cross_*`` per robot (``lam`` = 0: none). Stops early when a robot's crossing buffer
    is full. Returns (steps done, rows recorded). X, K and the ``rep_*`` arrays are left in
    robot order, as the caller gave them (the chunk works in the cell order).

    ``ctl`` = (law, update) runs a controller (readings rows ``rd``, memory into ``rec_m``);
    None compiles the built-in law's step, unchanged. Under a controller the chunk ends with
    each robot's update at the state it reached (so its first step calls none: the
    previous chunk did, and the first chunk starts at step 0, which has none).
    ``first_update`` instead calls the update at the chunk's first step (when n0 > 0) and
    none at its end: a hybrid run, whose real robots' rows are set from outside between
    one-step chunks, updates their memory at the reported pose, and reads K[0] as the
    turn rate of the step's first stage. A non-finite update there stops the chunk with
    0 steps done and X unchanged.

    ``domains`` (the caller's thread count; a compiled function that asked numba for it
    could not be cached) and ``tile`` (robots per domain, 0: none): a step of the built-in
    law without repulsion runs as :func:`_cut`'s number of :func:`_domain` tasks in one
    parallel region, instead of one parallel pass per stage with a barrier after each.

    A state that becomes non-finite (after a step, or after a controller's update) stops the
    run at the last state before it, for every robot: X is put back there, the crossings of
    the step undone are dropped, and ``status`` (width + 2) gets the robot (lowest index),
    the last finite state's step and the non-finite row; ``status[0]`` stays −1 otherwise.
    """
    n = X.shape[0]
    w = X.shape[1]
    nb = (n + _BLOCK - 1) // _BLOCK
    # A small swarm's step costs less than four parallel regions' start and barrier
    # (far more on a shared machine): run it on this thread. The numbers are the same.
    serial = n < _PARALLEL_MIN
    dt = prm[0, P_DT]
    h2 = 0.5 * dt
    rows = 0
    done = 0
    # The robots in cell order (two copies of each, swapped at every re-sort); allocated per
    # chunk, never in the step loop.
    Xs = X.copy()
    Xt = np.empty((n, w))
    Ps = prm.copy()
    Pt = np.empty((n, prm.shape[1]))
    Rs = rho.copy()
    Rt = np.empty(n)
    ids = np.arange(n)
    It = np.arange(n)
    Ct = np.empty(n, np.int64)
    Ks = np.empty((4, n, w))
    rs = np.empty(n)
    rseen = np.empty(n, np.int64)
    rkind = np.empty(n, np.int64)
    rseg = np.empty(n, np.int64)
    rov = np.empty(n, np.int64)
    cstep = np.full(n, -1, np.int64)
    nbr = np.empty((n, _NBR), np.int64)
    nbn = np.zeros(n, np.int64)
    for i in range(n):
        cross_n[i] = 0
    S3 = np.empty((n, w))
    Xn = np.empty((n, w))
    stopped = False
    bad = 0
    # A stage may move a robot farther than v·Δt under repulsion, or under a controller
    # (which may change the speed): those stages check the displacement and widen the list.
    free = stiff > 0.0 or ctl is not None
    while done < n_steps:
        step = n0 + done
        _sort(Xs, Ps, Rs, ids, Xt, Pt, Rt, It, Ct, L, C, max_cells, g, cell_of, cstart, items)
        record = step % every == 0
        upd = step > n0 or (first_update and step > 0)
        t0 = step * dt
        th = t0 + h2
        D = 0
        if ctl is None and stiff == 0.0 and not serial and g[7] < math.inf:
            D = _cut(n, int(g[2]), domains, tile)
        if D > 0:
            # The built-in law without repulsion: the step as D domains in one parallel region.
            full = 0
            for d in prange(D):
                full += _domain(d, D, Xs, P1, P2, S3, Xn, Xt, ids, Ps, Rs, geo, g, cell_of, cstart, items, Ks,
                                rs, rseen, rkind, rseg, rov, step, record, rows, lam, rec_f, rec_i,
                                cross_n, cross_k, cross_v, cross_d, cstep, nbr, nbn, h2, dt)
            if record:
                rows += 1
            if full >= _BAD:
                _undo(Xn, Xt, ids, ids, X, cross_n, cstep, step, status)
                stopped = True
                break
            Xs, Xn = Xn, Xs
            done += 1
            if full > 0:
                break
            continue
        # Stage s reads the positions of stage s and writes each robot's position for stage
        # s + 1 into the other buffer (Xs → P1 → P2 → P1), so one parallel pass per stage
        # suffices; the last pass combines the stages, moves Xs and records.
        for stage in range(3):
            src = Xs if stage == 0 else (P2 if stage == 2 else P1)
            dst = P2 if stage == 1 else P1
            a = h2 if stage < 2 else dt
            ts = t0 if stage == 0 else th
            _widen(stage, free, reach, Xs, src, L, max_cells, g, cell_of, cstart, items)
            if serial:
                bad = _stage_block(0, n, stage, src, dst, a, Xs, ids, Ps, Rs, geo, g, cell_of, cstart, items,
                                   stiff, Ks, rs, rseen, rkind, rseg, rov, nbr, nbn, ctl, rd, ts, upd and stage == 0)
            else:
                for b in prange(nb):
                    bad += _stage_block(b * _BLOCK, min(n, (b + 1) * _BLOCK), stage, src, dst, a, Xs, ids, Ps,
                                        Rs, geo, g, cell_of, cstart, items, stiff, Ks, rs, rseen, rkind, rseg,
                                        rov, nbr, nbn, ctl, rd, ts, upd and stage == 0)
            if bad > 0:
                break
        if bad > 0 and first_update and done == 0:
            stopped = True  # X is untouched (the chunk works on copies)
            break
        if bad > 0:
            # The update at this state (reached by the previous step) made it non-finite.
            _undo(Xs, P2, It, ids, X, cross_n, cstep, step - 1, status)
            done -= 1
            stopped = True
            break
        _widen(3, free, reach, Xs, P1, L, max_cells, g, cell_of, cstart, items)
        full = 0
        if serial:
            full = _last_block(0, n, P1, Xs, ids, Ps, Rs, geo, g, cell_of, cstart, items, stiff, Ks, rs,
                               rseen, rkind, rseg, rov, step, record, rows, lam, rec_f, rec_i,
                               cross_n, cross_k, cross_v, cross_d, P2, cstep, nbr, nbn, ctl, rd, rec_m)
        else:
            for b in prange(nb):
                full += _last_block(b * _BLOCK, min(n, (b + 1) * _BLOCK), P1, Xs, ids, Ps, Rs, geo, g, cell_of,
                                    cstart, items, stiff, Ks, rs, rseen, rkind, rseg, rov,
                                    step, record, rows, lam, rec_f, rec_i, cross_n, cross_k, cross_v, cross_d,
                                    P2, cstep, nbr, nbn, ctl, rd, rec_m)
        if record:
            rows += 1
        if full >= _BAD:
            _undo(Xs, P2, ids, ids, X, cross_n, cstep, step, status)
            stopped = True
            break
        done += 1
        if full > 0:
            break
    if ctl is not None and not stopped and done > 0 and not first_update:
        # Each robot's update at the state reached, where the next chunk would have called it.
        _sort(Xs, Ps, Rs, ids, Xt, Pt, Rt, It, Ct, L, C, max_cells, g, cell_of, cstart, items)
        t0 = (n0 + done) * dt
        if serial:
            bad = _stage_block(0, n, 0, Xs, P1, 0.0, Xs, ids, Ps, Rs, geo, g, cell_of, cstart, items, stiff, Ks,
                               rs, rseen, rkind, rseg, rov, nbr, nbn, ctl, rd, t0, True)
        else:
            for b in prange(nb):
                bad += _stage_block(b * _BLOCK, min(n, (b + 1) * _BLOCK), 0, Xs, P1, 0.0, Xs, ids, Ps, Rs, geo,
                                    g, cell_of, cstart, items, stiff, Ks, rs, rseen, rkind, rseg, rov, nbr, nbn,
                                    ctl, rd, t0, True)
        if bad > 0:
            _undo(Xs, P2, It, ids, X, cross_n, cstep, n0 + done - 1, status)
            done -= 1
            stopped = True
    if not stopped:
        # Back to robot order: the state, and the last stage-0 slopes and reports.
        for q in range(n):
            oi = ids[q]
            for c in range(w):
                X[oi, c] = Xs[q, c]
                for s in range(4):
                    K[s, oi, c] = Ks[s, q, c]
            rep_s[oi] = rs[q]
            rep_seen[oi] = rseen[q]
            rep_kind[oi] = rkind[q]
            rep_seg[oi] = rseg[q]
            rep_ov[oi] = rov[q]
    return done, rows


@njit(_nrt=False)
def _widen(stage, free, reach, X, src, L, max_cells, g, cell_of, cstart, items):
    """With repulsion or a controller a robot can move farther than v·Δt within a step: widen the cell list if one did.

    ``free``: repulsion is on or a controller drives the robots (it may set any speed,
    ``D_SPEED``), so the list's v_max·Δt skin bounds nothing. (The robots stay in their
    slots: the wider list's ``items`` orders them anew.)
    """
    if free and stage > 0:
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
