"""Filippov sliding for the bang-bang law under the event-located method.

With ``law="bang_bang"`` (ω = α sign(s − r)) the right-hand side is discontinuous on the
*law surface* Σ = {h(z) = c_F(z) − r = 0}, c_F the reading of the seen feature F, as well
as where the reading itself jumps (a vertex entering the sector on an edge ray). The
fields on the two sides of Σ differ only in ω = ±α. With ∇c_F = (c_x, c_y, c_θ)
(:func:`reading_gradient`) the Lie derivatives of h along them are

    L± = a ± α b,   a = v (c_x cos θ + c_y sin θ),   b = c_θ,

and the motion

- *crosses* Σ where L+ and L− have the same sign (ω flips, the switch is located on h);
- *slides* where L+ < 0 < L− (both fields push onto Σ, which needs b < 0 and |a| < α|b|):
  Filippov's convex combination λ f+ + (1 − λ) f− tangent to Σ, i.e. the equivalent
  control ω_eq = −a / b (:func:`equivalent_omega`), λ = (ω_eq + α) / 2α; the slide ends
  where λ leaves [0, 1] (|ω_eq| reaches α; the robot leaves to the side sign(ω_eq)).

Only a feature whose reading depends on θ can carry a slide: the crossing of a segment's
line with an edge ray. A foot or a vertex (b = 0) is always crossed (L+ = L− = a).

This module integrates every piece with RK4 on its own smooth field, as
:mod:`wallchaos.integrate.events` does for the smooth laws: a *free* piece with the
branch σ held (ω = σα, an arc), a *law slide* with ω = ω_eq(F, z), and a *ray slide*
(the reading jumps across r where a vertex q sits on an edge ray: θ̇ = β̇, q's bearing
rate, while β̇ lies strictly between ω on the near side and on the far side; exactly the
construction of the smooth laws' sliding, with ω = ±α). Changes of the seen feature are
found by sampling the exact sensor at quarter points of the piece and bisecting the
label to 2^-60 of the piece; law switches, slide exits and section crossings are located
on their own continuous functions along the piece's RK4 map (Illinois). Located events
are counted per run, with the sliding time and the slide entries and exits.

``integrate.events`` is not involved: its pieces hold the seen feature and evaluate the
law on its continuation, which for bang-bang is itself discontinuous.
"""

from __future__ import annotations

import math

import numpy as np
from numba import prange

from wallchaos import config
from wallchaos._numba_cache import njit
from wallchaos.integrate.crossing import NO_CROSSING, crossing, section_cell, wrap_angle
# The sensor call and the segment-end test are the event method's own (one home each).
from wallchaos.integrate.events import ray_side, segment_end, _sense, record_state, sense_feature
from wallchaos.model.rows import P_ALPHA, P_COSPHI, P_DT, P_PHI, P_R, P_SET, P_SINPHI, P_V
from wallchaos.model.sensor import EDGE_LEFT, EDGE_RIGHT, INTERIOR, NONE, VERTEX, sensor_kernel
from wallchaos.model.switching import SLIDE, bearing_rate, held_reading, law_omega, same_feature

__all__ = ["reading_gradient", "equivalent_omega", "sliding_condition", "bang_step", "trajectory_sliding",
           "advance_sliding", "N_MOT_I", "N_MOT_F", "N_SCOUNT_I", "N_SCOUNT_F", "FREE", "LAW_SLIDE", "RAY_SLIDE",
           "SLIDING_LAW", "SLIDING_RAY", "N_REC", "MAP_PLAIN"]

#: Motions (``mot_i[M_MODE]``).
FREE = 0
LAW_SLIDE = 1
RAY_SLIDE = 2
#: Values of simulate's ``sliding`` variable: not sliding, on s = r, on "vertex on an edge ray".
SLIDING_LAW = 1
SLIDING_RAY = 2

# Integer motion slots: mode, σ (the branch; the ray's side in a ray slide), the feature
# (kind, segment, copy), the ray slide's far feature (kind, segment, copy), sign(ω_f − ω_n).
M_MODE, M_SIG, M_K, M_I, M_M, M_FK, M_FI, M_FM, M_SG = range(9)
N_MOT_I = 9
# Float motion slots: the feature's point (q for a vertex or a ray slide), the far feature's.
F_QX, F_QY, F_FQX, F_FQY = range(4)
N_MOT_F = 4
#: Counts per run: located switches, unlocated ones, slide entries, slide exits, ray-slide
#: entries (among the entries); sliding time.
N_SCOUNT_I = 5
N_SCOUNT_F = 1

_MAP_ARC = 0
_MAP_LAW = 1
_MAP_RAY = 2
#: The map of a piece stepped over with the exact sensor (no smooth field).
MAP_PLAIN = -1

#: Columns of a recorded piece (``bang_step``'s ``rec``): its start (x, y, θ), length τ,
#: map (``_MAP_*``, -1 for a stepped-over piece), the event that ended it (0 none; on a
#: free piece 1 the law switch, 2 the seen feature's change; on a law slide 1 its exit,
#: 2 the feature's change; on a ray slide 1 its exit, 2 a nearer feature, 3 the far side's
#: change), the located feature of a change (kind, segment, copy, qx, qy), and the motion
#: (N_MOT_I integer slots, then N_MOT_F float slots) before and after the piece.
R_X, R_Y, R_TH, R_TAU, R_MAP, R_EVENT, R_G = 0, 1, 2, 3, 4, 5, 6
R_BEFORE = 11
R_AFTER = R_BEFORE + 13
N_REC = R_AFTER + 13

_FN_LAW = 0     # σ (c_F − r): > 0 on the branch's own side
_FN_EXIT = 1    # α − |ω_eq|: > 0 while a law slide lasts
_FN_X = 2       # (kλ − x)·d: > 0 before the section line
_FN_RAY = 3     # β̇ strictly between ω_n and ω_f: > 0 while a ray slide lasts

_MAX_PIECES = config.EVENT_MAX_PIECES
_ROOT_ITER = config.EVENT_ROOT_ITER
_JUMP = config.EVENT_JUMP
_SIDE_TURN = config.EVENT_SIDE_TURN
_STALL = config.EVENT_STALL
_ESCAPE = config.EVENT_ESCAPE
_BISECT = 62
#: How far past a located change of the seen feature (relative to Δt) the sensor is asked
#: again: a label seen only within the sensor's slack (a vertex between two collinear
#: segments, a corner the ray sweeps across) is not the feature that decides the motion.
_PAST = 1e-8
#: A point seen this close to a ray slide's vertex (relative to R) is the vertex.
_NEAR_Q = 1e-7
#: How far (relative to R) the reading may leave r before a motion with ω = 0 on Σ ends.
_LEAVE = 1e-12
_EPS = 2.220446049250313e-16


# --- the law surface ---------------------------------------------------------------------

@njit(error_model="numpy", _nrt=False)
def reading_gradient(kind, i, m, qx, qy, x, y, th, prm, geo):
    """∇ of the held feature's reading c_F (``held_reading``) in (x, y, θ), analytically.

    Nothing in range: 0. A vertex q: ((p − q)/|p − q|, 0). A foot on segment a + u d:
    ± n, the line's unit normal towards p, and 0 in θ. The crossing of the line with the
    edge ray ψ = θ ± Φ, e = (cos ψ, sin ψ), at t = ((a − p) × d) / (e × d):
    ∂t/∂p = (−d_y, d_x) / (e × d), ∂t/∂θ = t (e · d) / (e × d).
    """
    if kind == NONE:
        return 0.0, 0.0, 0.0
    if kind == VERTEX or kind == SLIDE:
        dx = x - qx
        dy = y - qy
        d = math.hypot(dx, dy)
        if d == 0.0:
            return 0.0, 0.0, 0.0
        return dx / d, dy / d, 0.0
    seg = geo[0]
    ax = seg[i, 0] + m * geo[7][6]
    ay = seg[i, 1]
    dx = seg[i, 4]
    dy = seg[i, 5]
    length = seg[i, 11]
    if kind == INTERIOR:
        sg = 1.0 if (x - ax) * dy - (y - ay) * dx >= 0.0 else -1.0
        return sg * dy / length, -sg * dx / length, 0.0
    psi = th + prm[P_PHI] if kind == EDGE_LEFT else th - prm[P_PHI]
    ex = math.cos(psi)
    ey = math.sin(psi)
    den = ex * dy - ey * dx
    if den == 0.0:
        return math.nan, math.nan, math.nan
    t = ((ax - x) * dy - (ay - y) * dx) / den
    return -dy / den, dx / den, t * (ex * dx + ey * dy) / den


@njit(error_model="numpy", _nrt=False)
def _lie(kind, i, m, qx, qy, x, y, th, prm, geo):
    """(a, b): dh/dt = a + ω b along the field with turn rate ω."""
    cx, cy, ct = reading_gradient(kind, i, m, qx, qy, x, y, th, prm, geo)
    return prm[P_V] * (cx * math.cos(th) + cy * math.sin(th)), ct


@njit(error_model="numpy", _nrt=False)
def equivalent_omega(kind, i, m, qx, qy, x, y, th, prm, geo):
    """ω_eq = −a / b, the turn rate that keeps h = c_F − r constant (NaN where b = 0)."""
    a, b = _lie(kind, i, m, qx, qy, x, y, th, prm, geo)
    if b == 0.0:
        return math.nan
    return -a / b


@njit(error_model="numpy", _nrt=False)
def sliding_condition(kind, i, m, qx, qy, x, y, th, prm, geo):
    """On Σ: +2 the motion slides (L+ < 0 < L−), else the side (+1, −1) both fields push
    towards, or 0 when neither does (a repelling surface, or both fields tangent to it)."""
    a, b = _lie(kind, i, m, qx, qy, x, y, th, prm, geo)
    al = prm[P_ALPHA]
    lp = a + al * b
    lm = a - al * b
    if lp < 0.0 and lm > 0.0:
        return 2
    if lp > 0.0 and lm > 0.0:
        return 1
    if lp < 0.0 and lm < 0.0:
        return -1
    if lp > 0.0 and lm < 0.0:
        return 1 if a >= 0.0 else -1  # repelling: Filippov leaves the choice; take the drift's side
    if lp == 0.0 and lm == 0.0:
        return 0
    return 1 if lp + lm > 0.0 else -1


# --- the pieces' maps --------------------------------------------------------------------

@njit(error_model="numpy", _nrt=False)
def _rate(mp, w, k, i, m, qx, qy, x, y, th, prm, geo):
    if mp == _MAP_ARC:
        return w
    if mp == _MAP_RAY:
        return bearing_rate(qx, qy, x, y, th, prm)
    return equivalent_omega(k, i, m, qx, qy, x, y, th, prm, geo)


@njit(error_model="numpy", _nrt=False)
def _sub(mp, w, k, i, m, qx, qy, x, y, th, tau, prm, geo):
    """One RK4 sub-step of length τ of the piece's field (ω = w, ω_eq(F) or β̇(q))."""
    v = prm[P_V]
    h2 = 0.5 * tau
    c1 = _rate(mp, w, k, i, m, qx, qy, x, y, th, prm, geo)
    a1 = v * math.cos(th)
    b1 = v * math.sin(th)
    x2 = x + h2 * a1
    y2 = y + h2 * b1
    t2 = th + h2 * c1
    c2 = _rate(mp, w, k, i, m, qx, qy, x2, y2, t2, prm, geo)
    a2 = v * math.cos(t2)
    b2 = v * math.sin(t2)
    x3 = x + h2 * a2
    y3 = y + h2 * b2
    t3 = th + h2 * c2
    c3 = _rate(mp, w, k, i, m, qx, qy, x3, y3, t3, prm, geo)
    a3 = v * math.cos(t3)
    b3 = v * math.sin(t3)
    x4 = x + tau * a3
    y4 = y + tau * b3
    t4 = th + tau * c3
    c4 = _rate(mp, w, k, i, m, qx, qy, x4, y4, t4, prm, geo)
    a4 = v * math.cos(t4)
    b4 = v * math.sin(t4)
    h6 = tau / 6.0
    return (x + h6 * (a1 + 2.0 * a2 + 2.0 * a3 + a4),
            y + h6 * (b1 + 2.0 * b2 + 2.0 * b3 + b4),
            th + h6 * (c1 + 2.0 * c2 + 2.0 * c3 + c4))


@njit(error_model="numpy", _nrt=False, inline="always")
def _side_heading(x, y, qx, qy, sigma, side, prm):
    """The heading that puts q just inside the sector (side +1) or just outside (−1), on
    the ray of side σ; from q's bearing, so it means the same at every point of a piece."""
    return math.atan2(qy - y, qx - x) - sigma * (prm[P_PHI] - side * _SIDE_TURN)


@njit(error_model="numpy", _nrt=False)
def _label(x, y, th, look, sigma, qx, qy, prm, geo):
    """The feature the sensor sees at (x, y, θ) (look 0), or on the near (+1) / far (−1)
    side of the ray slide on q (heading turned as :func:`_side_heading`)."""
    if look != 0:
        th = _side_heading(x, y, qx, qy, sigma, look, prm)
    return sense_feature(x, y, th, prm, geo)


@njit(error_model="numpy", _nrt=False)
def _fn(fn, par, target, mp, w, k, i, m, qx, qy, fk, fi, fm, fqx, fqy, x, y, th, prm, geo):
    """The event functions (> 0 before the event) at the point (x, y, θ)."""
    if fn == _FN_LAW:
        e = held_reading(k, i, m, qx, qy, x, y, th, prm, geo) - prm[P_SET]
        if par == 0.0:
            # On Σ with neither field pushing off it (ω = 0, e.g. parallel to a flat wall
            # at s = r): the event is the reading leaving r.
            return _LEAVE * prm[P_R] - abs(e)
        return par * e
    if fn == _FN_EXIT:
        wq = equivalent_omega(k, i, m, qx, qy, x, y, th, prm, geo)
        if not abs(wq) < math.inf:
            return -1.0
        return prm[P_ALPHA] - abs(wq)
    if fn == _FN_X:
        return (target - x) * par
    br = bearing_rate(qx, qy, x, y, th, prm)
    wn = law_omega(math.hypot(qx - x, qy - y), prm)
    wf = law_omega(held_reading(fk, fi, fm, fqx, fqy, x, y, th, prm, geo), prm)
    return min((br - wn) * par, (wf - br) * par)


@njit(error_model="numpy", _nrt=False)
def _fn_at(fn, par, target, tau, mp, w, k, i, m, qx, qy, fk, fi, fm, fqx, fqy, x, y, th, prm, geo):
    x1, y1, t1 = _sub(mp, w, k, i, m, qx, qy, x, y, th, tau, prm, geo)
    return _fn(fn, par, target, mp, w, k, i, m, qx, qy, fk, fi, fm, fqx, fqy, x1, y1, t1, prm, geo)


@njit(error_model="numpy", _nrt=False)
def _locate(fn, par, target, lo, flo, hi, fhi, mp, w, k, i, m, qx, qy, fk, fi, fm, fqx, fqy, x, y, th,
            prm, geo):
    """Illinois on [lo, hi] with f(lo) > 0 >= f(hi), bisecting after three one-sided
    updates; returns hi, on the side where the event has happened (a few ulps wide)."""
    tol = 4.0 * _EPS * hi
    side = 0
    streak = 0
    for _it in range(_ROOT_ITER):
        if hi - lo <= tol:
            break
        if streak >= 3:
            c = 0.5 * (lo + hi)
        else:
            c = hi - fhi * (hi - lo) / (fhi - flo)
            if not (c > lo and c < hi):
                c = 0.5 * (lo + hi)
        fc = _fn_at(fn, par, target, c, mp, w, k, i, m, qx, qy, fk, fi, fm, fqx, fqy, x, y, th, prm, geo)
        new_side = -1 if fc > 0.0 else 1
        streak = streak + 1 if new_side == side else 0
        if fc > 0.0:
            lo = c
            flo = fc
            if side == -1:
                fhi *= 0.5
        else:
            hi = c
            fhi = fc
            if side == 1:
                flo *= 0.5
        side = new_side
    return hi


@njit(error_model="numpy", _nrt=False)
def _first_event(fn, par, target, rem, mp, w, k, i, m, qx, qy, fk, fi, fm, fqx, fqy, x, y, th, prm, geo):
    """The first τ in (0, rem] where the event function turns <= 0, from samples at rem/4 ..
    rem (−1 when none does; 0 when it is <= 0 at the start already)."""
    f0 = _fn(fn, par, target, mp, w, k, i, m, qx, qy, fk, fi, fm, fqx, fqy, x, y, th, prm, geo)
    if fn == _FN_LAW and f0 < 0.0 and f0 >= -_LEAVE * prm[P_R]:
        # On Σ to rounding (a switch located onto it, or a nearer feature at distance r):
        # the branch's own field decides, at the samples.
        f0 = 0.0
    if f0 < 0.0 or (f0 == 0.0 and fn != _FN_LAW):
        return 0.0
    lo = 0.0
    flo = f0
    for q in range(1, 5):
        tq = rem if q == 4 else 0.25 * q * rem
        fq = _fn_at(fn, par, target, tq, mp, w, k, i, m, qx, qy, fk, fi, fm, fqx, fqy, x, y, th, prm, geo)
        if fq <= 0.0:
            if flo <= 0.0:
                # A law function that starts exactly on Σ and never leaves it positive.
                return 0.0 if fq < 0.0 else -1.0
            return _locate(fn, par, target, lo, flo, tq, fq, mp, w, k, i, m, qx, qy, fk, fi, fm, fqx, fqy,
                           x, y, th, prm, geo)
        lo = tq
        flo = fq
    return -1.0


@njit(error_model="numpy", _nrt=False, inline="always")
def _sees(look, lk, li, lm, lqx, lqy, gk, gi, gm, gqx, gqy, prm):
    """Is G the feature L? On the near side of a ray slide (look +1) any feature seen at the
    slide's vertex q is q: the crossing of a segment that ends at q, seen with the ray
    turned just past q, is q itself (and would otherwise relabel the slide endlessly)."""
    if look == 1:
        return math.hypot(gqx - lqx, gqy - lqy) <= _NEAR_Q * prm[P_R]
    return same_feature(lk, li, lm, lqx, lqy, (0.0, gqx, gqy, gi, gm, gk))


@njit(error_model="numpy", _nrt=False)
def _first_change(rem, look, sigma, lk, li, lm, lqx, lqy, mp, w, k, i, m, qx, qy, x, y, th, prm, geo):
    """The first τ in (0, rem] at which the sensor (look as :func:`_label`) stops seeing the
    feature L, by samples at rem/4 .. rem and a bisection of the label; −1: it sees L at
    every sample. Returns (τ, the feature seen at τ)."""
    lo = 0.0
    hi = -1.0
    nk, ni, nm, nqx, nqy = lk, li, lm, lqx, lqy
    for q in range(1, 5):
        tq = rem if q == 4 else 0.25 * q * rem
        x1, y1, t1 = _sub(mp, w, k, i, m, qx, qy, x, y, th, tq, prm, geo)
        gk, gi, gm, gqx, gqy = _label(x1, y1, t1, look, sigma, qx, qy, prm, geo)
        if not _sees(look, lk, li, lm, lqx, lqy, gk, gi, gm, gqx, gqy, prm):
            hi = tq
            nk, ni, nm, nqx, nqy = gk, gi, gm, gqx, gqy
            break
        lo = tq
    if hi < 0.0:
        return -1.0, nk, ni, nm, nqx, nqy
    for _b in range(_BISECT):
        mid = 0.5 * (lo + hi)
        if not (mid > lo and mid < hi):
            break
        x1, y1, t1 = _sub(mp, w, k, i, m, qx, qy, x, y, th, mid, prm, geo)
        gk, gi, gm, gqx, gqy = _label(x1, y1, t1, look, sigma, qx, qy, prm, geo)
        if _sees(look, lk, li, lm, lqx, lqy, gk, gi, gm, gqx, gqy, prm):
            lo = mid
        else:
            hi = mid
            nk, ni, nm, nqx, nqy = gk, gi, gm, gqx, gqy
    return hi, nk, ni, nm, nqx, nqy


# --- what happens at a switch of the seen feature -----------------------------------------

@njit(error_model="numpy", _nrt=False)
def _past(mp, w, k, i, m, qx, qy, x, y, th, tau, rem, h, gk, gi, gm, gqx, gqy, prm, geo):
    """The feature after a change F → G located at τ: the one seen a hair (``_PAST`` Δt)
    further along the piece, unless that is F again or the step ends first (then G)."""
    t2 = min(tau + _PAST * h, rem)
    if not t2 > tau:
        return gk, gi, gm, gqx, gqy
    x2, y2, th2 = _sub(mp, w, k, i, m, qx, qy, x, y, th, t2, prm, geo)
    hk, hi_, hm, hqx, hqy = sense_feature(x2, y2, th2, prm, geo)
    if same_feature(k, i, m, qx, qy, (0.0, hqx, hqy, hi_, hm, hk)):
        return gk, gi, gm, gqx, gqy
    return hk, hi_, hm, hqx, hqy


@njit(error_model="numpy", _nrt=False)
def _ray_test(k, i, m, qx, qy, gk, gi, gm, gqx, gqy, x, y, th, prm, geo):
    """At a switch F → G where the reading jumps: does the motion slide on "vertex q on an
    edge ray"? As the smooth laws' test (docs/flow.md), with ω = ±α on the two sides.
    Returns (sg, σ, qx, qy, far feature): sg 0 when it crosses."""
    cf = held_reading(k, i, m, qx, qy, x, y, th, prm, geo)
    cg = held_reading(gk, gi, gm, gqx, gqy, x, y, th, prm, geo)
    if cf < cg:
        nk, ni, nm, nqx, nqy = k, i, m, qx, qy
    else:
        nk, ni, nm, nqx, nqy = gk, gi, gm, gqx, gqy
    if nk < VERTEX or nk > EDGE_RIGHT or prm[P_PHI] >= math.pi:
        return 0, 0, 0.0, 0.0, 0, 0, 0, 0.0, 0.0
    if nk == VERTEX:
        px, py = nqx, nqy
    else:
        t = held_reading(nk, ni, nm, nqx, nqy, x, y, th, prm, geo)
        psi = th + prm[P_PHI] if nk == EDGE_LEFT else th - prm[P_PHI]
        px, py, at_end = segment_end(ni, nm, x + t * math.cos(psi), y + t * math.sin(psi), geo)
        if not at_end:
            return 0, 0, 0.0, 0.0, 0, 0, 0, 0.0, 0.0
    sigma = ray_side(px, py, x, y, th, prm[P_PHI])
    if sigma == 0:
        return 0, 0, 0.0, 0.0, 0, 0, 0, 0.0, 0.0
    left = sigma > 0
    fk, fi, fm, fqx, fqy = _label(x, y, th, -1, sigma, px, py, prm, geo)
    dq = math.hypot(px - x, py - y)
    cfar = held_reading(fk, fi, fm, fqx, fqy, x, y, th, prm, geo)
    if not (cfar - dq > _JUMP * prm[P_R]):
        return 0, sigma, px, py, fk, fi, fm, fqx, fqy
    br = bearing_rate(px, py, x, y, th, prm)
    wn = law_omega(dq, prm)
    wf = law_omega(cfar, prm)
    slides = (wn < br < wf) if left else (wf < br < wn)
    sg = 0
    if slides:
        sg = 1 if wf > wn else -1
    return sg, sigma, px, py, fk, fi, fm, fqx, fqy


@njit(error_model="numpy", _nrt=False)
def _enter(mi, mf, k, i, m, qx, qy, x, y, th, on_surface, prm, geo):
    """Set the motion from the feature F seen at (x, y, θ): free on the side of its reading,
    or, on Σ (exactly, or ``on_surface``: a located switch), by the Lie derivatives.
    Returns 1 when a law slide starts."""
    mi[M_K] = k
    mi[M_I] = i
    mi[M_M] = m
    mf[F_QX] = qx
    mf[F_QY] = qy
    e = held_reading(k, i, m, qx, qy, x, y, th, prm, geo) - prm[P_SET]
    if e != 0.0 and not on_surface:
        mi[M_MODE] = FREE
        mi[M_SIG] = 1 if e > 0.0 else -1
        return 0
    c = sliding_condition(k, i, m, qx, qy, x, y, th, prm, geo)
    if c == 2:
        mi[M_MODE] = LAW_SLIDE
        mi[M_SIG] = 0
        return 1
    mi[M_MODE] = FREE
    mi[M_SIG] = c
    return 0


@njit(error_model="numpy", _nrt=False)
def start_motion(x, y, th, prm, geo, mi, mf):
    """The motion at a run's start (``mi``, ``mf`` rows); returns 1 when it starts sliding."""
    k, i, m, qx, qy = sense_feature(x, y, th, prm, geo)
    return _enter(mi, mf, k, i, m, qx, qy, x, y, th, False, prm, geo)


@njit(error_model="numpy", _nrt=False)
def _after_switch(mi, mf, k, i, m, qx, qy, gk, gi, gm, gqx, gqy, x, y, th, sliding, prm, geo):
    """The motion after the seen feature changed from F to G at (x, y, θ) (``sliding``: on
    Σ with F). Returns (entry, exit): entry 1 a law slide starts, 2 a ray slide; exit 1
    the law slide ended."""
    cf = held_reading(k, i, m, qx, qy, x, y, th, prm, geo)
    cg = held_reading(gk, gi, gm, gqx, gqy, x, y, th, prm, geo)
    jump = not (abs(cg - cf) <= _JUMP * prm[P_R])
    if jump:
        sg, sigma, px, py, fk, fi, fm, fqx, fqy = _ray_test(k, i, m, qx, qy, gk, gi, gm, gqx, gqy, x, y, th,
                                                            prm, geo)
        if sg != 0:
            mi[M_MODE] = RAY_SLIDE
            mi[M_SIG] = sigma
            mi[M_SG] = sg
            mi[M_K] = SLIDE
            mi[M_FK] = fk
            mi[M_FI] = fi
            mi[M_FM] = fm
            mf[F_QX] = px
            mf[F_QY] = py
            mf[F_FQX] = fqx
            mf[F_FQY] = fqy
            return 2, 1 if sliding else 0
        e = cg - prm[P_SET]
        s_ = _enter(mi, mf, gk, gi, gm, gqx, gqy, x, y, th, e == 0.0, prm, geo)
        return s_, 1 if sliding else 0
    # The reading is continuous: on Σ it stays there (if G slides too), else the branch is
    # the side of the reading.
    s_ = _enter(mi, mf, gk, gi, gm, gqx, gqy, x, y, th, sliding, prm, geo)
    if sliding:
        return 0, 1 - s_
    return s_, 0


# --- one grid step -----------------------------------------------------------------------

@njit(error_model="numpy", _nrt=False)
def _plain(x, y, th, tau, prm, geo):
    """An RK4 sub-step with the exact sensor and law at every stage (the fixed step's)."""
    v = prm[P_V]
    h2 = 0.5 * tau
    c1 = law_omega(_sense(x, y, th, prm, geo)[0], prm)
    x2, y2, t2 = x + h2 * v * math.cos(th), y + h2 * v * math.sin(th), th + h2 * c1
    c2 = law_omega(_sense(x2, y2, t2, prm, geo)[0], prm)
    x3, y3, t3 = x + h2 * v * math.cos(t2), y + h2 * v * math.sin(t2), th + h2 * c2
    c3 = law_omega(_sense(x3, y3, t3, prm, geo)[0], prm)
    x4, y4, t4 = x + tau * v * math.cos(t3), y + tau * v * math.sin(t3), th + tau * c3
    c4 = law_omega(_sense(x4, y4, t4, prm, geo)[0], prm)
    h6 = tau / 6.0
    return (x + h6 * v * (math.cos(th) + 2.0 * math.cos(t2) + 2.0 * math.cos(t3) + math.cos(t4)),
            y + h6 * v * (math.sin(th) + 2.0 * math.sin(t2) + 2.0 * math.sin(t3) + math.sin(t4)),
            th + h6 * (c1 + 2.0 * c2 + 2.0 * c3 + c4))


@njit(error_model="numpy", _nrt=False, inline="always")
def _record_motion(rec, row, col, mi, mf):
    for c in range(N_MOT_I):
        rec[row, col + c] = mi[c]
    for c in range(N_MOT_F):
        rec[row, col + N_MOT_I + c] = mf[c]


@njit(error_model="numpy", _nrt=False)
def bang_step(x, y, th, mi, mf, prm, geo, lam, t0, buf_k, buf_v, buf_d, j, cnt, ci, cf, rec):
    """Advance one grid step Δt of the bang-bang law with Filippov sliding.

    ``mi``, ``mf`` are the run's motion (see the slots above; set by :func:`start_motion`),
    ``ci`` (located, unlocated, slide entries, slide exits, ray-slide entries) and ``cf``
    (sliding time) its
    counts, all updated in place. Section crossings (``lam > 0``) go to row j of the
    buffers from index ``cnt``. ``rec`` (rows × :data:`N_REC`; zero rows: nothing kept)
    receives one row per piece (see ``R_*``: its start, length, map, the event that ended
    it and the motion before and after), for the tangent map of the step
    (:mod:`wallchaos.integrate.sliding_tangent`). Returns (x, y, θ, cnt, rows recorded);
    the recording changes no arithmetic.
    """
    h = prm[P_DT]
    al = prm[P_ALPHA]
    done = 0.0
    pieces = 0
    stall = 0
    cap = buf_k.shape[1]
    nrec = 0
    while done < h:
        rem = h - done
        pieces += 1
        mode = mi[M_MODE]
        keep = nrec < rec.shape[0]
        if keep:
            rec[nrec, R_X] = x
            rec[nrec, R_Y] = y
            rec[nrec, R_TH] = th
            _record_motion(rec, nrec, R_BEFORE, mi, mf)
        event = 0
        rk, ri, rm, rqx, rqy = 0, 0, 0, 0.0, 0.0   # the located feature of a change, for rec
        k, i, m, qx, qy = mi[M_K], mi[M_I], mi[M_M], mf[F_QX], mf[F_QY]
        fk, fi, fm, fqx, fqy = mi[M_FK], mi[M_FI], mi[M_FM], mf[F_FQX], mf[F_FQY]
        sig = mi[M_SIG]
        if mode == FREE:
            mp = _MAP_ARC
        elif mode == LAW_SLIDE:
            mp = _MAP_LAW
        else:
            mp = _MAP_RAY
        w = sig * al
        if stall >= _STALL or pieces > _MAX_PIECES:
            # Events that keep relabelling without moving: step over them with the exact
            # sensor and law for a sub-step whose first-order error is below rounding.
            tau = min(rem, _ESCAPE * h) if stall >= _STALL else rem
            x1, y1, t1 = _plain(x, y, th, tau, prm, geo)
            if mode != FREE:
                ci[3] += 1
            ci[2] += start_motion(x1, y1, t1, prm, geo, mi, mf)
            ci[1] += 1
            stall = 0
            mp = -1
        elif mode == FREE:
            tau = rem
            event = 0  # 1: the law switches, 2: the seen feature changes
            tl = _first_event(_FN_LAW, float(sig), 0.0, rem, mp, w, k, i, m, qx, qy, fk, fi, fm, fqx, fqy,
                              x, y, th, prm, geo)
            if tl >= 0.0:
                tau = tl
                event = 1
            tg, gk, gi, gm, gqx, gqy = _first_change(tau, 0, 0, k, i, m, qx, qy, mp, w, k, i, m, qx, qy,
                                                     x, y, th, prm, geo)
            if tg >= 0.0 and (event == 0 or tg < tau):
                tau = tg
                event = 2
            x1, y1, t1 = _sub(mp, w, k, i, m, qx, qy, x, y, th, tau, prm, geo)
            if event == 1 and sig == 0:
                ci[2] += _enter(mi, mf, k, i, m, qx, qy, x1, y1, t1, False, prm, geo)
            elif event == 1:
                ci[0] += 1
                c = sliding_condition(k, i, m, qx, qy, x1, y1, t1, prm, geo)
                if c == 2:
                    mi[M_MODE] = LAW_SLIDE
                    mi[M_SIG] = 0
                    ci[2] += 1
                else:
                    mi[M_SIG] = -sig if c == 0 or c == sig else c
            elif event == 2:
                ci[0] += 1
                rk, ri, rm, rqx, rqy = gk, gi, gm, gqx, gqy
                gk, gi, gm, gqx, gqy = _past(mp, w, k, i, m, qx, qy, x, y, th, tau, rem, h, gk, gi, gm, gqx, gqy,
                                             prm, geo)
                a_, b_ = _after_switch(mi, mf, k, i, m, qx, qy, gk, gi, gm, gqx, gqy, x1, y1, t1, False,
                                       prm, geo)
                ci[2] += 1 if a_ > 0 else 0
                ci[4] += 1 if a_ == 2 else 0
        elif mode == LAW_SLIDE:
            tau = rem
            event = 0  # 1: λ leaves [0, 1], 2: the seen feature changes
            te = _first_event(_FN_EXIT, 0.0, 0.0, rem, mp, w, k, i, m, qx, qy, fk, fi, fm, fqx, fqy,
                              x, y, th, prm, geo)
            if te >= 0.0:
                tau = te
                event = 1
            tg, gk, gi, gm, gqx, gqy = _first_change(tau, 0, 0, k, i, m, qx, qy, mp, w, k, i, m, qx, qy,
                                                     x, y, th, prm, geo)
            if tg >= 0.0 and (event == 0 or tg < tau):
                tau = tg
                event = 2
            x1, y1, t1 = _sub(mp, w, k, i, m, qx, qy, x, y, th, tau, prm, geo)
            cf[0] += tau
            if event == 1:
                ci[0] += 1
                ci[3] += 1
                wq = equivalent_omega(k, i, m, qx, qy, x1, y1, t1, prm, geo)
                mi[M_MODE] = FREE
                mi[M_SIG] = 1 if wq > 0.0 else -1
            elif event == 2:
                ci[0] += 1
                rk, ri, rm, rqx, rqy = gk, gi, gm, gqx, gqy
                gk, gi, gm, gqx, gqy = _past(mp, w, k, i, m, qx, qy, x, y, th, tau, rem, h, gk, gi, gm, gqx, gqy,
                                             prm, geo)
                a_, b_ = _after_switch(mi, mf, k, i, m, qx, qy, gk, gi, gm, gqx, gqy, x1, y1, t1, True,
                                       prm, geo)
                ci[2] += 1 if a_ > 0 else 0
                ci[4] += 1 if a_ == 2 else 0
                ci[3] += b_
        else:
            # --- ray slide: θ̇ = β̇(q), q on the ray of side σ -----------------------------
            tau = rem
            event = 0  # 1: β̇ leaves (ω_n, ω_f), 2: a nearer feature, 3: the far side changes
            sgn = float(mi[M_SG])
            te = _first_event(_FN_RAY, sgn, 0.0, rem, mp, w, k, i, m, qx, qy, fk, fi, fm, fqx, fqy,
                              x, y, th, prm, geo)
            if te >= 0.0:
                tau = te
                event = 1
            tn, nk, ni, nm, nqx, nqy = _first_change(tau, 1, sig, VERTEX, 0, 0, qx, qy, mp, w, k, i, m, qx, qy,
                                                     x, y, th, prm, geo)
            if tn >= 0.0 and (event == 0 or tn < tau):
                tau = tn
                event = 2
            tf, hk, hi_, hm, hqx, hqy = _first_change(tau, -1, sig, fk, fi, fm, fqx, fqy, mp, w, k, i, m, qx,
                                                      qy, x, y, th, prm, geo)
            if tf >= 0.0 and (event == 0 or tf < tau):
                tau = tf
                event = 3
            x1, y1, t1 = _sub(mp, w, k, i, m, qx, qy, x, y, th, tau, prm, geo)
            cf[0] += tau
            if event != 0:
                ci[0] += 1
            if event == 2:
                rk, ri, rm, rqx, rqy = nk, ni, nm, nqx, nqy
            elif event == 3:
                rk, ri, rm, rqx, rqy = hk, hi_, hm, hqx, hqy
            if event == 3:
                # The far side sees another feature: slide on with it while β̇ stays between.
                mi[M_FK] = hk
                mi[M_FI] = hi_
                mi[M_FM] = hm
                mf[F_FQX] = hqx
                mf[F_FQY] = hqy
                if _fn(_FN_RAY, sgn, 0.0, mp, w, k, i, m, qx, qy, hk, hi_, hm, hqx, hqy, x1, y1, t1,
                       prm, geo) <= 0.0 or not (held_reading(hk, hi_, hm, hqx, hqy, x1, y1, t1, prm, geo)
                                               - math.hypot(qx - x1, qy - y1) > _JUMP * prm[P_R]):
                    event = 1
            if event == 1 or event == 2:
                ci[3] += 1
                if event == 2:
                    gk, gi, gm, gqx, gqy = nk, ni, nm, nqx, nqy
                else:
                    # Leave to the side whose own field points away from the ray: the near
                    # side when σ(β̇ − ω_n) < 0.
                    br = bearing_rate(qx, qy, x1, y1, t1, prm)
                    wn = law_omega(math.hypot(qx - x1, qy - y1), prm)
                    look = 1 if sig * (br - wn) < 0.0 else -1
                    gk, gi, gm, gqx, gqy = _label(x1, y1, t1, look, sig, qx, qy, prm, geo)
                ci[2] += _enter(mi, mf, gk, gi, gm, gqx, gqy, x1, y1, t1, False, prm, geo)
        if lam > 0.0 and cnt < cap and tau > 0.0:
            kk, d, fr = crossing(x, x1, section_cell(x, lam), section_cell(x1, lam), lam)
            if d != NO_CROSSING:
                target = kk * lam
                f0 = (target - x) * d
                f1 = (target - x1) * d
                if mp < 0:
                    # the stepped-over sub-step: MODEL.md's linear interpolation
                    tc, yc, tcr = fr * tau, y + fr * (y1 - y), th + fr * (t1 - th)
                else:
                    tc = 0.0
                    if f0 > 0.0 and f1 <= 0.0:
                        tc = _locate(_FN_X, float(d), target, 0.0, f0, tau, f1, mp, w, k, i, m, qx, qy,
                                     fk, fi, fm, fqx, fqy, x, y, th, prm, geo)
                    _xc, yc, tcr = _sub(mp, w, k, i, m, qx, qy, x, y, th, tc, prm, geo)
                buf_k[j, cnt] = int(kk)
                buf_v[j, cnt, 0] = t0 + done + tc
                buf_v[j, cnt, 1] = yc
                buf_v[j, cnt, 2] = wrap_angle(tcr)
                buf_d[j, cnt] = d
                cnt += 1
        if keep:
            rec[nrec, R_TAU] = tau
            rec[nrec, R_MAP] = mp
            rec[nrec, R_EVENT] = event
            rec[nrec, R_G] = rk
            rec[nrec, R_G + 1] = ri
            rec[nrec, R_G + 2] = rm
            rec[nrec, R_G + 3] = rqx
            rec[nrec, R_G + 4] = rqy
            _record_motion(rec, nrec, R_AFTER, mi, mf)
            nrec += 1
        x, y, th = x1, y1, t1
        stall = stall + 1 if tau <= _EPS * h else 0
        done = h if tau >= rem else done + tau
    return x, y, th, cnt, nrec


# --- drivers -----------------------------------------------------------------------------

@njit(error_model="numpy", _nrt=False)
def _trajectory_sliding(x, y, th, n, every, prm, geo, out_f, out_i, flags, ci, cf, mi, mf, buf_k, buf_v, buf_d,
                        norec):
    dt = prm[P_DT]
    ci[2] += start_motion(x, y, th, prm, geo, mi, mf)
    for s in range(n + 1):
        if s % every == 0:
            row = s // every
            record_state(out_f, out_i, row, s * dt, x, y, th, _sense(x, y, th, prm, geo))
            md = mi[M_MODE]
            flags[row] = SLIDING_LAW if md == LAW_SLIDE else (SLIDING_RAY if md == RAY_SLIDE else 0)
            if md == RAY_SLIDE:
                out_i[row, 2] = SLIDE
        if s < n:
            x, y, th, _c, _r = bang_step(x, y, th, mi, mf, prm, geo, 0.0, 0.0, buf_k, buf_v, buf_d, 0, 0, ci, cf,
                                         norec)


def trajectory_sliding(x, y, th, n, every, prm, geo, out_f, out_i, flags, ci, cf):
    """``events.trajectory_events`` for the bang-bang law: rows of ``out_f``/``out_i`` at the
    grid times 0, every·Δt, ...; ``flags`` (int8 per row) marks the sliding rows
    (:data:`SLIDING_LAW`, :data:`SLIDING_RAY`); counts are added to ``ci`` and ``cf``."""
    mi = np.zeros(N_MOT_I, np.int64)
    mf = np.zeros(N_MOT_F)
    _trajectory_sliding(x, y, th, n, every, prm, geo, out_f, out_i, flags, ci, cf, mi, mf,
                        np.empty((1, 0), np.int64), np.empty((1, 0, 3)), np.empty((1, 0), np.int8),
                        np.empty((0, N_REC)))


@njit(error_model="numpy", _nrt=False)
def _advance_one(j, st, step, stop, prm, geo, lam, buf_k, buf_v, buf_d, mot_i, mot_f, ci, cf, norec):
    x, y, th = st[j, 0], st[j, 1], st[j, 2]
    n, end, p = step[j], stop[j], prm[j]
    mi = mot_i[j]
    mf = mot_f[j]
    if mi[M_MODE] < 0:
        ci[j, 2] += start_motion(x, y, th, p, geo, mi, mf)
    cap = buf_k.shape[1]
    dt = p[P_DT]
    cnt = 0
    while n < end and cnt + 2 <= cap:
        x, y, th, cnt, _r = bang_step(x, y, th, mi, mf, p, geo, lam, n * dt, buf_k, buf_v, buf_d, j, cnt,
                                      ci[j], cf[j], norec)
        n += 1
    st[j, 0], st[j, 1], st[j, 2] = x, y, th
    step[j] = n
    return cnt


@njit(error_model="numpy", parallel=True)
def _advance_parallel(st, step, stop, prm, geo, lam, buf_k, buf_v, buf_d, counts, mot_i, mot_f, ci, cf):
    norec = np.empty((0, N_REC))
    for j in prange(st.shape[0]):
        counts[j] = _advance_one(j, st, step, stop, prm, geo, lam, buf_k, buf_v, buf_d, mot_i, mot_f, ci, cf, norec)


@njit(error_model="numpy")
def _advance_serial(st, step, stop, prm, geo, lam, buf_k, buf_v, buf_d, counts, mot_i, mot_f, ci, cf):
    norec = np.empty((0, N_REC))     # bang_step keeps no pieces here (one allocation a chunk)
    for j in range(st.shape[0]):
        counts[j] = _advance_one(j, st, step, stop, prm, geo, lam, buf_k, buf_v, buf_d, mot_i, mot_f, ci, cf, norec)


def advance_sliding(parallel: bool):
    """The batch kernel for ``rk4.run_section_kernel`` under the bang-bang law: as
    ``events.advance_events`` with the motion in (runs, N_MOT_I) / (runs, N_MOT_F) arrays
    (``mot_i[:, 0] < 0``: not started) and the counts in (runs, N_SCOUNT_I) / (runs, N_SCOUNT_F)."""
    return _advance_parallel if parallel else _advance_serial
