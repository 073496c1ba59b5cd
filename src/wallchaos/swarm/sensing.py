"""Several imperfect sensors per swarm robot, each reading the wall and the other robots' discs in its own sector.

The single robot's sensors (:mod:`wallchaos.model.sensors`: mount, own Φ and R, noise,
dropout, quantisation, delay) on a swarm robot. Each sensor's exact reading is MODEL.md's
swarm reading in that sensor's sector: the least of its range, the wall candidates and
every other robot's disc (:func:`~wallchaos.model.discs.disc_kernel`), with the tie rules
of the one-sensor path. The imperfections and the timing are the single robot's, word for
word (docs/controllers.md): readings are *taken* at the grid state of step n (stage 0)
with step n's random numbers, the undelayed ones re-read at stages 1–3 with the same
numbers, the delayed ones held from the ring buffer, and ``update`` sees the readings
taken at the state it is called at.

Identity, not memory. The engine keeps its robots in cell order; everything a robot
carries from step to step here (its sensor work: noise, dropout, taken readings, ring
buffer) and its generator key live at the robot's index (``ids``), and its sensor table
at that index when the specs are per robot. A robot's noise is keyed on (seed, robot
key, step, sensor), the robot key defaulting to its index: the numbers do not depend on
the memory order, the thread count or the cell list, and a permutation of the robots
with their keys permuted alike permutes the outputs.

The kernels receive ``ctl`` = (law, update, tables, seed, work, at_grid, keys) (see
:func:`sensed_ctl`); the one-sensor tuple (law, update) and None select the existing
paths, unchanged (the dispatch is by type, at compile time).
"""

from __future__ import annotations

import math

import numpy as np
from numba import types
from numba.extending import overload

from wallchaos import config
from wallchaos._numba_cache import njit
from wallchaos.integrate.rk4 import call_update
from wallchaos.model.discs import disc_kernel
from wallchaos.model.dynamics import controlled_motion
from wallchaos.model.rows import P_COSPHI, P_DT, P_PHI, P_R, P_SINPHI, S_THETA, S_X, S_Y
from wallchaos.model.sensor import NONE, sensor_kernel
from wallchaos.model.sensors import (SENSOR_WORK, T_COSPHI, T_DELAY, T_DROP, T_FULL, T_MCOS, T_MSIN, T_NOISE,
                                     T_R, T_SINPHI, W_CUR, W_DROP, W_EFF, W_NOISE, W_RING, imperfect,
                                     normal_kernel, uniform_kernel)
from wallchaos.swarm.cells import nearest_image

__all__ = ["sensed_ctl", "sensed_robot", "record_readings", "disc_wins", "SENSED_WIDTH"]

#: Length of the ``ctl`` tuple of this path (the one-sensor controller path's has 2).
SENSED_WIDTH = 7

_CULL = 1.0 + config.SWARM_CULL_SLACK
_SCALE = config.SWARM_REPULSION_SCALE
_SPLIT = config.SWARM_CELL_SPLIT
_SEEN_NONE = -1
_SEEN_WALL = -2


def sensed_ctl(brain, tables: np.ndarray, keys: np.ndarray, ring: int):
    """The kernels' ``ctl`` for n robots with sensor ``tables`` (1 or n, sensors, columns) and generator ``keys``.

    Allocates each robot's sensor work (``SENSOR_WORK + ring`` rows) and the readings seen
    at the last grid state (what the records keep).
    """
    n = keys.size
    ns = tables.shape[1]
    c = brain.controller
    return (c.law, c.update, np.ascontiguousarray(tables, np.float64), np.uint64(brain.seed),
            np.zeros((n, SENSOR_WORK + ring, ns)), np.zeros((n, ns)), np.ascontiguousarray(keys, np.int64))


def _is_sensed(ctl) -> bool:
    return isinstance(ctl, types.BaseTuple) and len(ctl) == SENSED_WIDTH


def sensed_robot(ctl, i, pos, ids, rho, items, prm, geo, g, cell_of, cstart, stiff, out_k, stage,
                 rep_s, rep_seen, rep_kind, rep_seg, rep_ov, t, upd):
    """Evaluate the robot in slot i on this path and return True; False (doing nothing) on the other paths."""


@overload(sensed_robot, inline="always")
def _sensed_robot(ctl, i, pos, ids, rho, items, prm, geo, g, cell_of, cstart, stiff, out_k, stage,
                  rep_s, rep_seen, rep_kind, rep_seg, rep_ov, t, upd):
    if not _is_sensed(ctl):
        return lambda ctl, i, pos, ids, rho, items, prm, geo, g, cell_of, cstart, stiff, out_k, stage, \
            rep_s, rep_seen, rep_kind, rep_seg, rep_ov, t, upd: False

    def impl(ctl, i, pos, ids, rho, items, prm, geo, g, cell_of, cstart, stiff, out_k, stage,
             rep_s, rep_seen, rep_kind, rep_seg, rep_ov, t, upd):
        _eval_sensed(i, pos, ids, rho, items, prm, geo, g, cell_of, cstart, stiff, out_k, stage,
                     rep_s, rep_seen, rep_kind, rep_seg, rep_ov, ctl, t, upd)
        return True
    return impl


def record_readings(ctl, rec_m, row, oi, first):
    """Copy robot ``oi``'s readings at the recorded grid state into ``rec_m[row, oi, first:]`` (this path only)."""


@overload(record_readings, inline="always")
def _record_readings(ctl, rec_m, row, oi, first):
    if not _is_sensed(ctl):
        return lambda ctl, rec_m, row, oi, first: None

    def impl(ctl, rec_m, row, oi, first):
        at_grid = ctl[5]
        for k in range(at_grid.shape[1]):
            rec_m[row, oi, first + k] = at_grid[oi, k]
    return impl


@njit(_nrt=False, inline="always")
def _window(i, g, cell_of):
    """The cells robot slot i's search visits: first column, column count, row range (as the one-sensor walk)."""
    L = g[6]
    nx = int(g[2])
    ny = int(g[5])
    c = cell_of[i]
    ix = c // ny
    iy = c - ix * ny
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
    return jx, x_count, max(iy - _SPLIT, 0), min(iy + _SPLIT, ny - 1) + 1


@njit(_nrt=False, inline="always")
def disc_wins(tt, d2, oj, best, bj, bd2):
    """Whether robot oj's disc, at tt <= best and centre distance² d2, replaces the best so far (bj, bd2).

    Ties (two discs one distance away, typically 0 from inside both) go to the nearer
    centre, then the lower index: an order-free rule, and one that a permutation of the
    robots only changes in exact coincidences. A disc never replaces R itself (bj < 0).
    """
    return tt < best or (bj >= 0 and (d2 < bd2 or (d2 == bd2 and oj < bj)))


@njit(_nrt=False, inline="always")
def _contacts(i, pos, rho, items, g, cell_of, cstart, x, y, stiff):
    """Discs overlapping robot i's (count) and its repulsion velocity in fixed point (the one-sensor sums)."""
    L = g[6]
    nx = int(g[2])
    ny = int(g[5])
    inv_L = 1.0 / L if L > 0.0 else 0.0
    jx, x_count, y_lo, y_end = _window(i, g, cell_of)
    rho_i = rho[i]
    ov = 0
    fx = 0
    fy = 0
    for _ in range(x_count):
        base = jx * ny
        for qq in range(cstart[base + y_lo], cstart[base + y_end]):
            j = items[qq]
            if j == i:
                continue
            wx, wy = nearest_image(pos, j, x, y, L, inv_L)
            d2 = wx * wx + wy * wy
            sr = rho_i + rho[j]
            if d2 < sr * sr:
                ov += 1
                if stiff > 0.0 and d2 > 0.0:
                    d = math.sqrt(d2)
                    f = stiff * (sr - d) / d
                    fx -= int(math.floor(f * wx * _SCALE + 0.5))
                    fy -= int(math.floor(f * wy * _SCALE + 0.5))
        jx += 1
        if jx == nx:
            jx = 0
    return ov, fx, fy


@njit(_nrt=False, inline="always")
def _discs(i, pos, ids, rho, items, g, cell_of, cstart, x, y, hx, hy, cphi, sphi, full, R):
    """The least disc distance in one sector (range R) and who: (best, robot index or −1, kind)."""
    L = g[6]
    nx = int(g[2])
    ny = int(g[5])
    inv_L = 1.0 / L if L > 0.0 else 0.0
    lx = hx * cphi - hy * sphi
    ly = hx * sphi + hy * cphi
    rx = hx * cphi + hy * sphi
    ry = hy * cphi - hx * sphi
    jx, x_count, y_lo, y_end = _window(i, g, cell_of)
    best = R
    bj = -1
    bk = 0
    bd2 = math.inf
    for _ in range(x_count):
        base = jx * ny
        for qq in range(cstart[base + y_lo], cstart[base + y_end]):
            j = items[qq]
            if j == i:
                continue
            wx, wy = nearest_image(pos, j, x, y, L, inv_L)
            d2 = wx * wx + wy * wy
            rj = rho[j]
            lim = best + rj
            if d2 > lim * lim * _CULL:
                continue  # every point of j's disc is farther than the best so far
            tt, k = disc_kernel(wx, wy, hx, hy, lx, ly, rx, ry, cphi, sphi, full, R, rj)
            if tt <= best:
                oj = ids[j]
                if disc_wins(tt, d2, oj, best, bj, bd2):
                    best = tt
                    bj = oj
                    bk = k
                    bd2 = d2
        jx += 1
        if jx == nx:
            jx = 0
    return best, bj, bk


@njit(_nrt=False, inline="always")
def _exact(k, i, pos, ids, rho, items, g, cell_of, cstart, x, y, c, sn, p, geo, tab):
    """Sensor k's exact report at robot slot i's pose: (wall report of min(discs, wall), disc robot, disc kind, R).

    The sensor's axis, Φ and R are taken as :func:`wallchaos.model.sensors.take_readings` takes them.
    """
    mc = tab[k, T_MCOS]
    ms = tab[k, T_MSIN]
    if ms == 0.0 and mc == 1.0:
        hx = c
        hy = sn
    else:
        hx = c * mc - sn * ms
        hy = sn * mc + c * ms
    cphi = tab[k, T_COSPHI]
    if math.isnan(cphi):
        cphi = p[P_COSPHI]
        sphi = p[P_SINPHI]
        full = p[P_PHI] >= math.pi
    else:
        sphi = tab[k, T_SINPHI]
        full = tab[k, T_FULL] > 0.0
    R = tab[k, T_R]
    if math.isnan(R):
        R = p[P_R]
    best, bj, bk = _discs(i, pos, ids, rho, items, g, cell_of, cstart, x, y, hx, hy, cphi, sphi, full, R)
    # The discs' reading becomes the wall sensor's range: min(discs, wall), the disc on a tie.
    return sensor_kernel(x, y, hx, hy, cphi, sphi, full, best, geo), bj, bk, R


@njit(_nrt=False, inline="always")
def _eval_sensed(i, pos, ids, rho, items, prm, geo, g, cell_of, cstart, stiff, out_k, stage,
                 rep_s, rep_seen, rep_kind, rep_seg, rep_ov, ctl, t, upd):
    """The robot in slot i at stage ``stage``: readings, update (``upd``), law, repulsion, report (stage 0)."""
    law, update, tables, seed, work, at_grid, keys = ctl
    oi = ids[i]
    tab = tables[oi] if tables.shape[0] > 1 else tables[0]
    w = work[oi]
    ns = tab.shape[0]
    s = pos[i]
    p = prm[i]
    x = s[S_X]
    y = s[S_Y]
    c = math.cos(s[S_THETA])
    sn = math.sin(s[S_THETA])
    # A non-finite stage pose (a controller's NaN; the run stops after this step) is never sensed.
    ok = abs(x) < math.inf and abs(y) < math.inf and abs(c) <= 1.0
    if stage == 0:
        # Taken at the grid state of step n with step n's random numbers (t = nΔt exactly, so n is exact).
        n = int(math.floor(t / p[P_DT] + 0.5))
        key = keys[oi]
        ring = w.shape[0] - W_RING
        slot = W_RING + n % ring
        for k in range(ns):
            sg = tab[k, T_NOISE]
            w[W_NOISE, k] = sg * normal_kernel(seed, key, n, k) if sg > 0.0 else 0.0
            pd = tab[k, T_DROP]
            w[W_DROP, k] = 1.0 if pd > 0.0 and uniform_kernel(seed, key, n, k, 2) < pd else 0.0
            if ok:
                rep, bj, bk, R = _exact(k, i, pos, ids, rho, items, g, cell_of, cstart, x, y, c, sn, p, geo, tab)
                d = imperfect(k, rep[0], R, tab, w)
                if k == 0:  # the records' s and what was seen: the first sensor's exact report
                    rep_s[i] = rep[0]
                    if rep[5] != NONE:
                        rep_seen[i] = _SEEN_WALL
                        rep_kind[i] = rep[5]
                        rep_seg[i] = rep[3]
                    else:
                        rep_seen[i] = bj if bj >= 0 else _SEEN_NONE
                        rep_kind[i] = bk
                        rep_seg[i] = -1
            else:
                d = math.nan
                if k == 0:
                    rep_s[i] = math.nan
                    rep_seen[i] = _SEEN_NONE
                    rep_kind[i] = 0
                    rep_seg[i] = -1
            w[W_CUR, k] = d
            w[slot, k] = d
            dl = int(tab[k, T_DELAY])
            if dl == 0:
                w[W_EFF, k] = d
            else:
                w[W_EFF, k] = w[W_RING + max(n - dl, 0) % ring, k]
            at_grid[oi, k] = w[W_EFF, k]
    else:
        for k in range(ns):
            if tab[k, T_DELAY] == 0.0:  # re-read at this stage's pose with step n's numbers; delayed: held
                if ok:
                    rep, bj, bk, R = _exact(k, i, pos, ids, rho, items, g, cell_of, cstart, x, y, c, sn, p, geo,
                                            tab)
                    w[W_EFF, k] = imperfect(k, rep[0], R, tab, w)
                else:
                    w[W_EFF, k] = math.nan
    fx = 0
    fy = 0
    if stage == 0 or stiff > 0.0:
        ov, fx, fy = _contacts(i, pos, rho, items, g, cell_of, cstart, x, y, stiff)
        if stage == 0:
            rep_ov[i] = ov
    r = w[W_EFF]
    if upd:
        call_update(update, t, s, r, p)
    ds = out_k[stage, i]
    controlled_motion(t, s, p, ds, law, r, c, sn)
    if stiff > 0.0:
        ds[S_X] += fx / _SCALE
        ds[S_Y] += fy / _SCALE

