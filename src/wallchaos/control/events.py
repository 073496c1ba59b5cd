"""Controlled runs and the section map with the event-located integrator (``method="events"``).

The same laws as :mod:`wallchaos.control.kernel` (OGY with targeting, discrete delayed
feedback), stepped by :func:`wallchaos.integrate.events.event_step`: every switch of the
sensed feature and every section crossing located, so the section map is smooth (fourth
order) instead of carrying the fixed step's kinks and interpolation error. It is how the
effort after capture is measured against the integrator's own section error. One
trajectory per start (no λ⊥ copy); continuous delayed feedback is the fixed-step kernel's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import prange

from wallchaos._numba_cache import njit
from wallchaos.control.kernel import (C_DMAX, C_GTH, C_GY, C_HORIZON, C_FUTH, C_FUY, C_METHOD, C_ON, C_P0,
                                      C_PROBE, C_PROBE_STEPS, C_RADIUS, C_SLOT, C_ZTH, C_ZY, DISCRETE, O_BACKWARD, O_FORWARD, O_STEPS, OGY, R_EFFORT, R_T, R_TH, R_Y,
                                      delayed_delta, ogy_delta)
from wallchaos.integrate.crossing import FORWARD, wrap_angle
from wallchaos.integrate.events import event_step, sense_feature
from wallchaos.measures.lyapunov import SectionMap
from wallchaos.model.rows import P_DT

__all__ = ["EventSectionMap", "event_control_batch"]


@njit(error_model="numpy", _nrt=False)
def _forward(x, y, th, k, i, m, qx, qy, sg, fk, fi, fm, fqx, fqy, prm, geo, lam, t0, bk, bv, bd):
    """One event-located grid step; returns the new motion and its forward crossing (found, t, y, θ)."""
    (x, y, th, k, i, m, qx, qy, sg, fk, fi, fm, fqx, fqy,
     cnt, _a, _b, _c) = event_step(x, y, th, k, i, m, qx, qy, sg, fk, fi, fm, fqx, fqy, prm, geo, lam, t0,
                                   bk, bv, bd, 0, 0)
    found = 0
    tc = 0.0
    yc = 0.0
    thc = 0.0
    nb = 0
    for c in range(cnt):
        if bd[0, c] == FORWARD:
            found = 1
            tc, yc, thc = bv[0, c, 0], bv[0, c, 1], bv[0, c, 2]
        else:
            nb += 1
    return x, y, th, k, i, m, qx, qy, sg, fk, fi, fm, fqx, fqy, found, nb, tc, yc, thc


@njit(error_model="numpy", _nrt=False)
def _next_crossing(x, y, th, k, i, m, qx, qy, sg, fk, fi, fm, fqx, fqy, prm, geo, lam, max_steps, count,
                   bk, bv, bd):
    """(found, t, y, θ) of the ``count``-th forward crossing from a motion; the parameter row as given
    for the first iterate only (the caller's probe resets it after)."""
    seen = 0
    dt = prm[P_DT]
    for n in range(max_steps):
        (x, y, th, k, i, m, qx, qy, sg, fk, fi, fm, fqx, fqy,
         found, _nb, tc, yc, thc) = _forward(x, y, th, k, i, m, qx, qy, sg, fk, fi, fm, fqx, fqy, prm, geo, lam,
                                            n * dt, bk, bv, bd)
        if found:
            seen += 1
            if seen == count:
                return True, tc, yc, thc
    return False, math.nan, math.nan, math.nan


@njit(error_model="numpy", _nrt=False)
def _section_map(y, th, prm, geo, lam, max_steps, bk, bv, bd):
    k, i, m, qx, qy = sense_feature(0.0, y, th, prm, geo)
    return _next_crossing(0.0, y, th, k, i, m, qx, qy, 0, k, i, m, qx, qy, prm, geo, lam, max_steps, 1, bk, bv, bd)


@dataclass(frozen=True, eq=False)
class EventSectionMap(SectionMap):
    """:class:`wallchaos.measures.lyapunov.SectionMap` with the event-located integrator:
    (y, θ) on x = 0 ↦ the next forward crossing's (y, θ continuing the input's), and the return time."""

    def __call__(self, point):
        y, th = (float(q) for q in point)
        bk, bv, bd = np.empty((1, 4), np.int64), np.empty((1, 4, 3)), np.empty((1, 4), np.int8)
        ok, t, y1, th1 = _section_map(y, th, self.prm, self.geo, self.period, self.max_steps, bk, bv, bd)
        # Continue the input's θ (the fixed-step map's convention), so that P(z) − z is small.
        th1 = th + wrap_angle(th1 - th)
        return np.array([y1, th1]), t


@njit(error_model="numpy", _nrt=False)
def _probe_u(x, y, th, k, i, m, qx, qy, sg, fk, fi, fm, fqx, fqy, prm, pw, cfg, geo, lam, value, bk, bv, bd):
    """f_u·(z − z*) at the next forward crossing with the parameter at ``value`` (one crossing of targeting)."""
    for q in range(prm.shape[0]):
        pw[q] = prm[q]
    slot = int(cfg[C_SLOT])
    pw[slot] = value
    ok, _t, yc, thc = _next_crossing(x, y, th, k, i, m, qx, qy, sg, fk, fi, fm, fqx, fqy, pw, geo, lam,
                                     int(cfg[C_PROBE_STEPS]), 1, bk, bv, bd)
    if not ok:
        return math.nan
    return cfg[C_FUY] * (yc - cfg[C_ZY]) + cfg[C_FUTH] * wrap_angle(thc - cfg[C_ZTH])


@njit(error_model="numpy", _nrt=False)
def _event_run(y0, th0, prm0, cfg, geo, lam, max_cross, max_steps, rec, out, pr, pw, bk, bv, bd):
    for q in range(prm0.shape[0]):
        pr[q] = prm0[q]
    slot = int(cfg[C_SLOT])
    method = int(cfg[C_METHOD])
    dt = pr[P_DT]
    x, y, th = 0.0, y0, th0
    k, i, m, qx, qy = sense_feature(x, y, th, pr, geo)
    sg = 0
    fk, fi, fm, fqx, fqy = k, i, m, qx, qy
    nf = 0
    nb = 0
    n = 0
    py = 0.0
    pth = 0.0
    have = False
    while n < max_steps and nf < max_cross:
        (x, y, th, k, i, m, qx, qy, sg, fk, fi, fm, fqx, fqy,
         found, nbk, tc, yc, thc) = _forward(x, y, th, k, i, m, qx, qy, sg, fk, fi, fm, fqx, fqy, pr, geo, lam,
                                            n * dt, bk, bv, bd)
        nb += nbk
        n += 1
        if not found:
            continue
        d = 0.0
        if nf >= cfg[C_ON]:
            if method == OGY:
                d = ogy_delta(yc, thc, cfg[C_ZY], cfg[C_ZTH], cfg[C_GY], cfg[C_GTH], cfg[C_RADIUS], cfg[C_DMAX])
                near = abs(yc - cfg[C_ZY]) <= cfg[C_RADIUS] and abs(wrap_angle(thc - cfg[C_ZTH])) <= cfg[C_RADIUS]
                if d == 0.0 and cfg[C_HORIZON] > 0.0 and not near:
                    h = cfg[C_PROBE]
                    u0 = _probe_u(x, y, th, k, i, m, qx, qy, sg, fk, fi, fm, fqx, fqy, pr, pw, cfg, geo, lam,
                                  cfg[C_P0], bk, bv, bd)
                    u1 = _probe_u(x, y, th, k, i, m, qx, qy, sg, fk, fi, fm, fqx, fqy, pr, pw, cfg, geo, lam,
                                  cfg[C_P0] + h, bk, bv, bd)
                    slope = (u1 - u0) / h
                    if slope != 0.0 and math.isfinite(slope) and math.isfinite(u0) and abs(u0 / slope) <= cfg[C_DMAX]:
                        d = -u0 / slope
            elif method == DISCRETE and have:
                d = delayed_delta(yc, thc, py, pth, cfg[C_GY], cfg[C_GTH], cfg[C_DMAX])
        py, pth, have = yc, thc, True
        pr[slot] = cfg[C_P0] + d
        rec[nf, R_T] = tc
        rec[nf, R_Y] = yc
        rec[nf, R_TH] = thc
        rec[nf, R_EFFORT] = abs(d)
        nf += 1
    out[O_FORWARD] = nf
    out[O_BACKWARD] = nb
    out[O_STEPS] = n


@njit(error_model="numpy", parallel=True)
def event_control_batch(state_y, state_th, prm, cfg, geo, lam, max_cross, max_steps, rec, out):
    """:func:`_event_run` for every start, on all cores (scratch allocated once per run)."""
    for j in prange(state_y.shape[0]):
        pr = np.empty(prm.shape[0])
        pw = np.empty(prm.shape[0])
        bk, bv, bd = np.empty((1, 4), np.int64), np.empty((1, 4, 3)), np.empty((1, 4), np.int8)
        _event_run(state_y[j], state_th[j], prm, cfg, geo, lam, max_cross, max_steps, rec[j], out[j], pr, pw,
                   bk, bv, bd)
