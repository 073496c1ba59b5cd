"""Event-located RK4: the same ODE, integrated so that every RK4 stage sees one smooth piece.

The fixed-step method (``rk4.rk4_step``) evaluates the exact sensor at four stages; where
the seen feature changes inside a step the reading jumps between stages and the step is
only first order. This method keeps the grid t = nΔt but splits a step at every switch:

1. From the current state, with the current feature F held (its smooth continuation,
   :func:`wallchaos.model.switching.held_reading`), take an RK4 sub-step of the remaining
   length and ask the exact sensor what it sees at stage 3 (the midpoint) and at the end
   (two sensor calls, against a fixed step's four: stages 2 and 4 lie within O(τ²) of
   stage 3 and the end; the end's is the next sub-step's start). F's field at the start, the first stage of
   every sub-step from there, is evaluated once per piece for the trial, the stiffness
   cut and every evaluation of the root finder.
2. If both see F, the sub-step is accepted. Otherwise G, the feature seen at the
   end (or at the midpoint), names the change, and its switching function
   g(τ) = ``switching_pole_free(F, G, z_F(τ))`` (the sign of ``switching``, without its
   pole where an edge ray turns parallel to a segment), where z_F(τ) is the RK4 sub-step of
   length τ with F held, is bracketed on [0, remaining] and its root located by Chandrupatla's method to a
   few ulps of τ. The state steps exactly onto it (on the side where G is seen) and the
   step continues from there with the feature the sensor sees.
3. A section line x = kλ crossed inside an accepted sub-step is located the same way, on
   the root of x_F(τ) − kλ, so y and θ at the crossing carry the method's full order.

Every piece is integrated by the same smooth map, so the method is fourth order where the
fixed-step one is first; its located switches are counted per run. Guards against the
sensor's own slack (a point exactly on an edge ray counts as inside it): a change whose
switching function is already <= 0 at the start only relabels the feature; at most
``config.EVENT_MAX_PIECES`` sub-steps per grid step, after which the rest of the step is
taken as one piece and counted as unlocated. The laws must be smooth in s (``linear``,
``saturated``): ``bang_bang`` switches on s = r as well, which needs Filippov sliding.
"""

from __future__ import annotations

import math

import numpy as np
from numba import prange

from wallchaos import config
from wallchaos._numba_cache import njit
from wallchaos.integrate.crossing import NO_CROSSING, crossing, section_cell, wrap_angle
from wallchaos.model.rows import P_COSPHI, P_DT, P_PHI, P_R, P_SINPHI, P_V
from wallchaos.model.sensor import EDGE_LEFT, EDGE_RIGHT, INTERIOR, VERTEX, sensor_kernel
from wallchaos.model.switching import (SLIDE, adjacent_segment, bearing_rate, feature_point, held_reading, held_rhs, law_omega, margin,
                                       same_feature, switching_pole_free)

__all__ = ["event_step", "sense_feature", "locate_switch", "chandrupatla_start", "chandrupatla_step",
           "segment_end", "piece_length", "record_state", "trajectory_events", "advance_events",
           "no_section_buffers", "probe_time", "SMOOTH_LAWS", "N_EREC", "ER_X", "ER_Y", "ER_TH", "ER_TAU", "ER_HOW",
           "ER_EVENT", "ER_F", "ER_NEXT", "ER_HELD", "ER_SLIDE", "ER_PLAIN", "EV_NONE", "EV_SWITCH", "EV_ENTRY",
           "EV_UNLOCATED", "EV_EXIT", "EV_FORCED", "EV_NEAR", "EV_FAR"]

# Columns of a step's piece record (``event_step(..., rec, rec_n)``): the piece's start and
# length, how it was stepped (ER_HELD: the held feature's RK4 map; ER_SLIDE: the sliding
# field's; ER_PLAIN: the exact sensor's), the event that ended it (EV_*), the motion held
# on it and the motion after it (kind, segment, copy, qx, qy; a slide: SLIDE, σ, 0, q).
ER_X, ER_Y, ER_TH, ER_TAU, ER_HOW, ER_EVENT, ER_F, ER_NEXT = 0, 1, 2, 3, 4, 5, 6, 11
N_EREC = 16
ER_HELD, ER_SLIDE, ER_PLAIN = 0, 1, 2
#: Events: none (the motion goes on); a located switch of the seen feature, or one
#: relabelled at the start (the sensor's slack); a slide entered there; a change taken
#: without locating it (past the piece budget, an escape with the exact sensor, a change
#: no switching function brackets); a slide's exit where β̇ reaches a side's ω; an exit
#: forced by the piece budget; a nearer feature ending a slide; the far side's feature changing.
EV_NONE, EV_SWITCH, EV_ENTRY, EV_UNLOCATED, EV_EXIT, EV_FORCED, EV_NEAR, EV_FAR = 0, 1, 2, 3, 4, 5, 6, 7

#: The control laws this method integrates to full order.
SMOOTH_LAWS = ("linear", "saturated")

_MAX_PIECES = config.EVENT_MAX_PIECES
_ROOT_ITER = config.EVENT_ROOT_ITER
_JUMP = config.EVENT_JUMP
_SIDE_TURN = config.EVENT_SIDE_TURN
_AT_END = config.EVENT_AT_END
_ON_RAY = config.EVENT_ON_RAY
_STALL = config.EVENT_STALL
_ESCAPE = config.EVENT_ESCAPE
_PROBES = config.EVENT_PROBES
_PROBE_GAP = config.EVENT_PROBE_GAP
_STIFF = config.EVENT_STIFF / config.EVENT_STIFF_DT
_STIFF_MAX = config.EVENT_STIFF_MAX
_STIFF_PIECES = config.EVENT_STIFF_PIECES
_STIFF_FD = config.EVENT_STIFF_FD
_EPS = 2.220446049250313e-16
_TINY = 5e-324  # the smallest double: a zero counted on one side
_DECADES = 1e3  # a bracket wider than this many times its near end's offset from lo is halved in log
#: A sub-step this short (relative to Δt) makes no progress: at a corner where switching
#: surfaces meet, relabelling cycles through features with τ = 0 or a few ulps (up to
#: ~1e-14 Δt seen on the triangle at 3π/16); the stall counter must see them all.
_NO_PROGRESS = 1e-12


@njit(error_model="numpy", _nrt=False, inline="always")
def _sense(x, y, th, prm, geo):
    return sensor_kernel(x, y, math.cos(th), math.sin(th), prm[P_COSPHI], prm[P_SINPHI],
                         prm[P_PHI] >= math.pi, prm[P_R], geo)


@njit(error_model="numpy", _nrt=False)
def sense_feature(x, y, th, prm, geo):
    """The feature (kind, segment, copy, qx, qy) the exact sensor sees at (x, y, θ)."""
    rep = _sense(x, y, th, prm, geo)
    return rep[5], rep[3], rep[4], rep[1], rep[2]


@njit(error_model="numpy", _nrt=False)
def _sub(x, y, th, tau, k, i, m, qx, qy, prm, geo):
    """One RK4 sub-step of length τ with the feature held: the smooth map z_F(τ)."""
    a1, b1, c1 = held_rhs(k, i, m, qx, qy, x, y, th, prm, geo)
    return _sub1(x, y, th, a1, b1, c1, tau, k, i, m, qx, qy, prm, geo)


@njit(error_model="numpy", _nrt=False)
def _sub1(x, y, th, a1, b1, c1, tau, k, i, m, qx, qy, prm, geo):
    """:func:`_sub` given its first stage (a1, b1, c1) = F's field at (x, y, θ), which does not
    depend on τ: the root finder evaluates z_F(τ) at many τ from one start (the same numbers
    as :func:`_sub`, bit for bit)."""
    h2 = 0.5 * tau
    a2, b2, c2 = held_rhs(k, i, m, qx, qy, x + h2 * a1, y + h2 * b1, th + h2 * c1, prm, geo)
    a3, b3, c3 = held_rhs(k, i, m, qx, qy, x + h2 * a2, y + h2 * b2, th + h2 * c2, prm, geo)
    a4, b4, c4 = held_rhs(k, i, m, qx, qy, x + tau * a3, y + tau * b3, th + tau * c3, prm, geo)
    h6 = tau / 6.0
    return (x + h6 * (a1 + 2.0 * a2 + 2.0 * a3 + a4),
            y + h6 * (b1 + 2.0 * b2 + 2.0 * b3 + b4),
            th + h6 * (c1 + 2.0 * c2 + 2.0 * c3 + c4))


@njit(error_model="numpy", _nrt=False)
def piece_length(x, y, th, rem, k, i, m, qx, qy, prm, geo):
    """The sub-step to try with F held: ``rem``, cut where F's field is stiff.

    Two fields can be: an edge-ray crossing, whose reading's θ-derivative, s·|cot β| with β
    the angle between the ray and the segment's line, is unbounded as the ray grazes the
    line; and the sliding motion, θ̇ = the bearing rate of q, whose derivatives grow as
    v/r^k close to the vertex (r = |q − p|; the sawtooth at π/64 slides past its tips at
    r ≈ 0.1). A segment, vertex or nothing in range gives |∂θ̇/∂θ| = 0, and the other
    Jacobian entries are bounded by α and v. Such a piece is cut so that τ·|∂θ̇/∂θ| <=
    EVENT_STIFF·Δt/EVENT_STIFF_DT (at most EVENT_STIFF_MAX): well inside RK4's stability
    interval, and in proportion to Δt, so that the method's error stays fourth order in Δt.
    ∂θ̇/∂θ is a forward difference at the start; a step is cut into at most
    EVENT_STIFF_PIECES such pieces.
    """
    if k != EDGE_LEFT and k != EDGE_RIGHT and k != SLIDE:
        return rem
    return _cut(x, y, th, held_rhs(k, i, m, qx, qy, x, y, th, prm, geo)[2], rem, k, i, m, qx, qy, prm, geo)


@njit(error_model="numpy", _nrt=False)
def _cut(x, y, th, w0, rem, k, i, m, qx, qy, prm, geo):
    """:func:`piece_length` given w0 = θ̇ of F's field at the start (the sub-step's first stage)."""
    if k != EDGE_LEFT and k != EDGE_RIGHT and k != SLIDE:
        return rem
    e = _STIFF_FD * (1.0 + abs(th))
    w1 = held_rhs(k, i, m, qx, qy, x, y, th + e, prm, geo)[2]
    rho = abs(w1 - w0) / e
    bound = min(_STIFF * prm[P_DT], _STIFF_MAX)
    if rho * rem > bound:
        # At most EVENT_STIFF_PIECES pieces a step go to this (the rest to switches).
        return max(bound / rho, min(rem, prm[P_DT] / _STIFF_PIECES))
    return rem


@njit(error_model="numpy", _nrt=False)
def _trial(x, y, th, d1, tau, k, i, m, qx, qy, prm, geo):
    """z_F(τ), and whether the exact sensor sees F at stage 3 (the midpoint) and the end.

    Returns ``(x1, y1, th1, ok, G, S)``: G (five numbers) the feature seen at the end when
    it differs, else the midpoint's, else F; S the midpoint's when it differs (else G).

    Two sensor calls, not one per stage: stages 2 and 3 are two estimates of the state at
    τ/2, stage 4 and the end two of the state at τ, and each pair lies within O(τ²) of
    each other, so the second of a pair names a change that the first misses only within
    that distance of a switching surface, where the end's (or the next piece's) sensor
    names it anyway. The stages' own values always come from F's held field; ``d1`` is
    F's field at (x, y, θ), the first stage.
    """
    gk, gi, gm, gqx, gqy = k, i, m, qx, qy
    ok = True
    px, py, pt = x, y, th
    sx = 0.0
    sy = 0.0
    st = 0.0
    for stage in range(4):
        if stage == 0:
            a, b, c = d1
        else:
            a, b, c = held_rhs(k, i, m, qx, qy, px, py, pt, prm, geo)
        w = 1.0 if (stage == 0 or stage == 3) else 2.0
        sx += w * a
        sy += w * b
        st += w * c
        if stage == 3:
            break
        f = tau if stage == 2 else 0.5 * tau
        px, py, pt = x + f * a, y + f * b, th + f * c
        if stage != 1:
            continue  # sensed at stage 3 only (and at the end)
        rep = _sense(px, py, pt, prm, geo)
        if ok and not same_feature(k, i, m, qx, qy, rep):
            ok = False
            gk, gi, gm, gqx, gqy = rep[5], rep[3], rep[4], rep[1], rep[2]
    h6 = tau / 6.0
    x1 = x + h6 * sx
    y1 = y + h6 * sy
    t1 = th + h6 * st
    sk, si, sm, sqx, sqy = gk, gi, gm, gqx, gqy
    rep = _sense(x1, y1, t1, prm, geo)
    if not same_feature(k, i, m, qx, qy, rep):
        ok = False
        gk, gi, gm, gqx, gqy = rep[5], rep[3], rep[4], rep[1], rep[2]
        if same_feature(k, i, m, qx, qy, (0.0, sqx, sqy, si, sm, sk)):
            sk, si, sm, sqx, sqy = gk, gi, gm, gqx, gqy
    return x1, y1, t1, ok, gk, gi, gm, gqx, gqy, sk, si, sm, sqx, sqy


@njit(error_model="numpy", _nrt=False)
def _piece_fn(mode, target, tau, x, y, th, d1, mk, mi, mm, mqx, mqy, ak, ai, am, aqx, aqy, bk, bi, bm, bqx, bqy,
              prm, geo):
    """The function whose root is located along z_M(τ) (M held): > 0 before the event, <= 0 after.
    ``d1`` is M's field at (x, y, θ), the sub-steps' common first stage.

    mode 0: ``switching(A, B)``; mode ±1: (kλ − x)·direction, the section line
    ``target`` = kλ; mode 2: the sliding exit, positive while the bearing rate of M's vertex
    lies strictly between ω on its near side and ω of the far feature B (``target`` = the
    sign of their difference); mode 3: the far-side feature B nearer than M's vertex;
    mode 4: ``switching(A, B)`` on the far side of the sliding surface (``target`` = σ);
    mode 5: the side of B's segment line the robot is on (``target`` = its sign before).
    """
    x1, y1, t1 = _sub1(x, y, th, d1[0], d1[1], d1[2], tau, mk, mi, mm, mqx, mqy, prm, geo)
    if mode == 0:
        return switching_pole_free(ak, ai, am, aqx, aqy, bk, bi, bm, bqx, bqy, x1, y1, t1, prm, geo)
    if mode == 2:
        br = bearing_rate(mqx, mqy, x1, y1, t1, prm)
        wn = law_omega(math.hypot(mqx - x1, mqy - y1), prm)
        wf = law_omega(held_reading(bk, bi, bm, bqx, bqy, x1, y1, t1, prm, geo), prm)
        return min((br - wn) * target, (wf - br) * target)
    if mode == 5:
        return _line_side(bi, bm, x1, y1, geo) * target
    if mode == 4:
        tf = _side_heading(x1, y1, mqx, mqy, target, -1, prm)
        return switching_pole_free(ak, ai, am, aqx, aqy, bk, bi, bm, bqx, bqy, x1, y1, tf, prm, geo)
    if mode == 3:
        cb = held_reading(bk, bi, bm, bqx, bqy, x1, y1, t1, prm, geo)
        return max(cb - math.hypot(mqx - x1, mqy - y1), -margin(bk, bi, bm, bqx, bqy, x1, y1, t1, prm, geo))
    return (target - x1) * mode


@njit(error_model="numpy", _nrt=False)
def _locate(mode, target, lo, flo, hi, fhi, x, y, th, d1, mk, mi, mm, mqx, mqy, ak, ai, am, aqx, aqy,
            bk, bi, bm, bqx, bqy, prm, geo):
    """:func:`_locate2`'s end where the event has happened."""
    return _locate2(mode, target, lo, flo, hi, fhi, x, y, th, d1, mk, mi, mm, mqx, mqy, ak, ai, am, aqx, aqy,
                    bk, bi, bm, bqx, bqy, prm, geo)[0]


@njit(error_model="numpy", _nrt=False)
def _locate2(mode, target, lo, flo, hi, fhi, x, y, th, d1, mk, mi, mm, mqx, mqy, ak, ai, am, aqx, aqy,
             bk, bi, bm, bqx, bqy, prm, geo):
    """Chandrupatla's method on [lo, hi], f(lo) > 0 >= f(hi); returns the final bracket's
    end where the event has happened (f < 0, or the given hi) and its end before it (f > 0).

    Inverse quadratic interpolation through the last three points where they look locally
    quadratic, bisection where not (Chandrupatla 1997): smooth switching functions take
    2–6 evaluations, a jump or a one-sided quadratic (a tangential switch) no more than
    bisection's ~45. Illinois' regula falsi with a bisection after three one-sided updates
    took 30–50 on smooth ones (most of them bisecting inside the band where the sign is
    rounding noise, a few bracket ends at a time) and up to 4 per halving on jumps; Brent's
    zeroin up to two per halving there. An evaluated zero counts as before the event, as
    the sensor's slack does. The bracket ends ``4ε(hi + (1 + |x| + |y|)/v)`` wide: a few
    ulps of τ, and no finer than the time in which the robot moves by a few ulps of its own
    coordinates (the states at the two ends are then the same numbers).
    """
    tol = 4.0 * _EPS * (hi + (1.0 + abs(x) + abs(y)) / prm[P_V])
    a, fa, b, fb, c, fc, t = chandrupatla_start(lo, flo, hi, fhi)
    for it in range(_ROOT_ITER):
        xt = a + t * (b - a)
        ft = _piece_fn(mode, target, xt, x, y, th, d1, mk, mi, mm, mqx, mqy, ak, ai, am, aqx, aqy,
                       bk, bi, bm, bqx, bqy, prm, geo)
        a, fa, b, fb, c, fc, t, done = chandrupatla_step(a, fa, b, fb, c, fc, xt, ft, lo, tol)
        if done:
            break
    return (a, b) if fa < 0.0 else (b, a)


@njit(error_model="numpy", _nrt=False, inline="always")
def chandrupatla_start(lo, flo, hi, fhi):
    """Chandrupatla's bracket on [lo, hi]: a the newest point, b the other end (f(a), f(b) of
    opposite signs), c the point a replaced; t the next point's place on [a, b]. Returns
    (a, fa, b, fb, c, fc, t)."""
    fa = fhi if fhi < 0.0 else -_TINY
    return hi, fa, lo, flo, hi, fa, 0.5


@njit(error_model="numpy", _nrt=False, inline="always")
def chandrupatla_step(a, fa, b, fb, c, fc, xt, ft, lo, tol):
    """One step of Chandrupatla's method (see :func:`_locate2`), shared with the swarm's root finder.

    (a, fa) the newest point, (b, fb) the other end of the bracket, (c, fc) the point a
    replaced; (xt, ft) the point just evaluated; ``lo`` the piece's start. Returns the new
    (a, fa, b, fb, c, fc), the next point's place t on [a, b], and whether the bracket is
    within ``tol``.
    """
    if ft == 0.0:
        ft = _TINY
    if (ft > 0.0) == (fa > 0.0):
        c = a
        fc = fa
    else:
        c = b
        fc = fb
        b = a
        fb = fa
    a = xt
    fa = ft
    xm = a if abs(fa) < abs(fb) else b
    tl = (2.0 * _EPS * abs(xm) + 0.5 * tol) / abs(b - a)
    if tl > 0.5:
        return a, fa, b, fb, c, fc, 0.5, True
    xi = (a - b) / (c - b)
    ph = (fa - fb) / (fc - fb)
    if ph * ph < xi and (1.0 - ph) * (1.0 - ph) < 1.0 - xi:
        # inverse quadratic interpolation through the three points
        t = fa / (fb - fa) * fc / (fb - fc) + (c - a) / (b - a) * fa / (fc - fa) * fb / (fc - fb)
    else:
        t = 0.5
        # A bracket that spans many decades above lo (a piece that starts just after a
        # switch, f(lo) ~ 1e-14, with the next root at ~1e-10 in a bracket of ~1e-2:
        # the corner cycles) is halved in log(τ − lo): its scale is found in a few
        # evaluations instead of one halving per one or two.
        near = max(min(a, b) - lo, tol)
        far = max(a, b) - lo
        if far > _DECADES * near:
            t = (lo + math.sqrt(near * far) - a) / (b - a)
    return a, fa, b, fb, c, fc, min(1.0 - tl, max(tl, t)), False


@njit(error_model="numpy", _nrt=False)
def _crossing(x, y, th, d1, x1, tau, k, i, m, qx, qy, prm, geo, lam):
    """Section crossing inside an accepted piece: (k, direction, τ at it, y, θ); direction 0: none.

    Which line is crossed, and in which direction, is MODEL.md's rule
    (:func:`wallchaos.integrate.crossing.crossing`) on the piece's ends; only the point
    on it is located on the piece's own RK4 map instead of interpolated linearly.
    """
    kk, d, _f = crossing(x, x1, section_cell(x, lam), section_cell(x1, lam), lam)
    if d == NO_CROSSING:
        return 0.0, NO_CROSSING, 0.0, 0.0, 0.0
    target = kk * lam
    f0 = (target - x) * d
    f1 = (target - x1) * d
    if f0 > 0.0 and f1 <= 0.0:
        tc = _locate(d, target, 0.0, f0, tau, f1, x, y, th, d1, k, i, m, qx, qy, k, i, m, qx, qy,
                     k, i, m, qx, qy, prm, geo)
    else:
        tc = 0.0  # x starts exactly on the line
    _xc, yc, tcr = _sub1(x, y, th, d1[0], d1[1], d1[2], tc, k, i, m, qx, qy, prm, geo)
    return float(kk), d, tc, yc, tcr


@njit(error_model="numpy", _nrt=False, inline="always")
def _side_heading(x, y, qx, qy, sigma, side, prm):
    """The heading that puts q at angle σ(Φ − side·δ) from it: just inside the sector
    (side = +1, the near side of the sliding surface) or just outside (−1, the far side).
    Taken from q's bearing rather than from θ, so that it means the same at every RK4
    stage point, which lies off the surface by O(τ²)."""
    return math.atan2(qy - y, qx - x) - sigma * (prm[P_PHI] - side * _SIDE_TURN)


@njit(error_model="numpy", _nrt=False)
def _side_feature(x, y, qx, qy, sigma, side, prm, geo):
    """The feature seen on one side of the sliding surface (see :func:`_side_heading`)."""
    return sense_feature(x, y, _side_heading(x, y, qx, qy, sigma, side, prm), prm, geo)


@njit(error_model="numpy", _nrt=False)
def _side_report(x, y, qx, qy, sigma, prm, geo):
    """The far side's feature (see :func:`_side_feature`) as a sensor report, for :func:`same_feature`."""
    k, i, m, fqx, fqy = _side_feature(x, y, qx, qy, sigma, -1, prm, geo)
    return 0.0, fqx, fqy, i, m, k


@njit(error_model="numpy", _nrt=False)
def _line_side(i, m, x, y, geo):
    """cross(d, p − a) / |d| for segment i of copy m: the signed distance of p from its line."""
    seg = geo[0]
    ax = seg[i, 0] + m * geo[7][6]
    return (seg[i, 4] * (y - seg[i, 1]) - seg[i, 5] * (x - ax)) / seg[i, 11]


@njit(error_model="numpy", _nrt=False)
def segment_end(i, m, px, py, geo):
    """The end of segment i (copy m) that (px, py) lies on, to ``_AT_END`` of its length."""
    seg = geo[0]
    shift = m * geo[7][6]
    tol = _AT_END * seg[i, 11]
    for e in range(2):
        ex = seg[i, 2 * e] + shift
        ey = seg[i, 2 * e + 1]
        if abs(px - ex) <= tol and abs(py - ey) <= tol:
            return ex, ey, True
    return px, py, False


@njit(error_model="numpy", _nrt=False, inline="always")
def ray_side(qx, qy, x, y, th, phi):
    """σ = +1 when q lies on the left edge ray (within EVENT_ON_RAY), −1 on the right one, 0
    when it does not lie on either (inside or outside the sector), as the robot at (x, y, θ)
    sees it. Where a segment's closest point reaches its end inside the sector the reading is
    continuous, whatever a heading turned off that vertex would see: no slide starts there."""
    cross = math.cos(th) * (qy - y) - math.sin(th) * (qx - x)
    if abs(abs(math.atan2(cross, math.cos(th) * (qx - x) + math.sin(th) * (qy - y))) - phi) > _ON_RAY:
        return 0
    return 1 if cross > 0.0 else -1


@njit(error_model="numpy", _nrt=False)
def _slide_test(k, i, m, qx, qy, gk, gi, gm, gqx, gqy, x, y, th, prm, geo):
    """At a switch F → G, is the motion an attracting Filippov sliding on "vertex on an edge ray"?

    The reading jumps there only where the nearer of the two features is a point q on an
    edge ray (a vertex, or an edge crossing at a segment's end; q within EVENT_ON_RAY of
    the ray). With a = bearing of q minus θ and β̇ its bearing rate, the near side (q
    seen, ω_n = ω(|q − p|)) and the far side (q hidden: the feature seen with the heading
    turned off q, ω_f) both push a towards the ray exactly when β̇ lies strictly between
    ω_n and ω_f (on the left ray ω_n < β̇ < ω_f, on the right one ω_f < β̇ < ω_n).
    Returns ``(sign, σ, qx, qy, far)``:
    sign 0 when the motion crosses (or the reading does not jump), else sign(ω_f − ω_n);
    σ = +1 for the left ray, −1 for the right one.
    """
    cf = held_reading(k, i, m, qx, qy, x, y, th, prm, geo)
    cg = held_reading(gk, gi, gm, gqx, gqy, x, y, th, prm, geo)
    if cf < cg:
        nk, ni, nm, nqx, nqy = k, i, m, qx, qy
    else:
        nk, ni, nm, nqx, nqy = gk, gi, gm, gqx, gqy
    if nk < VERTEX or nk > EDGE_RIGHT or prm[P_PHI] >= math.pi:
        return 0, 0, 0.0, 0.0, 0, 0, 0, 0.0, 0.0
    px, py = feature_point(nk, ni, nm, nqx, nqy, x, y, th, prm, geo)
    if nk != VERTEX:
        # An edge crossing jumps only where it is at a segment end: q is that vertex.
        px, py, at_end = segment_end(ni, nm, px, py, geo)
        if not at_end:
            return 0, 0, 0.0, 0.0, 0, 0, 0, 0.0, 0.0
    sigma = ray_side(px, py, x, y, th, prm[P_PHI])
    if sigma == 0:
        return 0, 0, 0.0, 0.0, 0, 0, 0, 0.0, 0.0
    left = sigma > 0
    fk, fi, fm, fqx, fqy = _side_feature(x, y, px, py, sigma, -1, prm, geo)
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
def _trial_slide(x, y, th, tau, qx, qy, sigma, fk, fi, fm, fqx, fqy, prm, geo):
    """A sliding sub-step, and whether the far side's feature stays F_far at its stages and
    end (sensed with the heading turned off q); returns ``(x1, y1, th1, ok, H)``, H the
    first other feature seen there."""
    h2 = 0.5 * tau
    ok = True
    hk, hi_, hm, hqx, hqy = fk, fi, fm, fqx, fqy
    px, py, pt = x, y, th
    sx = 0.0
    sy = 0.0
    st = 0.0
    for stage in range(5):
        if stage > 0:
            ek, ei, em, eqx, eqy = _side_feature(px, py, qx, qy, sigma, -1, prm, geo)
            if ok and not same_feature(fk, fi, fm, fqx, fqy, (0.0, eqx, eqy, ei, em, ek)):
                ok = False
                hk, hi_, hm, hqx, hqy = ek, ei, em, eqx, eqy
        if stage == 4:
            break
        a, b, c = held_rhs(SLIDE, 0, 0, qx, qy, px, py, pt, prm, geo)
        w = 1.0 if (stage == 0 or stage == 3) else 2.0
        sx += w * a
        sy += w * b
        st += w * c
        if stage == 3:
            h6 = tau / 6.0
            px, py, pt = x + h6 * sx, y + h6 * sy, th + h6 * st
        else:
            f = tau if stage == 2 else h2
            px, py, pt = x + f * a, y + f * b, th + f * c
    return px, py, pt, ok, hk, hi_, hm, hqx, hqy


@njit(error_model="numpy", _nrt=False)
def _bracket(x, y, th, d1, rem, x1, y1, t1, k, i, m, qx, qy, gk, gi, gm, gqx, gqy, prm, geo):
    """Where along z_F(τ), 0 <= τ <= rem, the change F → G happens: ``(g(0), τ, τ_before)``.

    (x1, y1, t1) is z_F(rem). τ is located to a few ulps when g changes sign on [0, rem]
    (looking at rem/4, rem/2, 3rem/4 too when the end is still before it), and −1 when it
    does not; when g(0) <= 0 the change is already at the start and τ is 0. τ_before is
    the other end of the root finder's final bracket (g > 0 there; 0 or −1 with τ).
    """
    g0 = switching_pole_free(k, i, m, qx, qy, gk, gi, gm, gqx, gqy, x, y, th, prm, geo)
    if g0 <= 0.0:
        return g0, 0.0, 0.0
    lo = 0.0
    flo = g0
    hi = rem
    fhi = switching_pole_free(k, i, m, qx, qy, gk, gi, gm, gqx, gqy, x1, y1, t1, prm, geo)
    if fhi > 0.0:
        # The stages saw G but the end is still before it: look inside.
        for q in range(1, 4):
            tq = rem * q / 4.0
            fq = _piece_fn(0, 0.0, tq, x, y, th, d1, k, i, m, qx, qy, k, i, m, qx, qy, gk, gi, gm, gqx, gqy, prm, geo)
            if fq < 0.0:
                hi = tq
                fhi = fq
                break
            lo = tq
            flo = fq
    if fhi >= 0.0:
        return g0, -1.0, -1.0
    after, before = _locate2(0, 0.0, lo, flo, hi, fhi, x, y, th, d1, k, i, m, qx, qy, k, i, m, qx, qy,
                             gk, gi, gm, gqx, gqy, prm, geo)
    return g0, after, before


@njit(error_model="numpy", _nrt=False)
def probe_time(probe, tau, tlo, moved):
    """Where the ``probe``-th sensor probe ahead of a switch located at τ goes (its root's final
    bracket ends at tlo before it): τ/2 and just before τ, in pairs; and ``moved`` (whether a
    probe moved τ), reset at each pair. −1: stop (nothing is located, or the last pair left τ
    where it was: the next would probe the same points); 0: skip this probe.

    "Just before τ" is no later than tlo: inside that bracket (a piece shorter than ~1e-7, as
    in the corner cycles) the switching function's sign is rounding, and a probe there found
    the same root again, a few ulps earlier each time, for every pair of probes.
    """
    if tau <= 0.0:
        return -1.0, moved
    if probe % 2 == 0:
        return (-1.0, moved) if probe > 0 and not moved else (0.5 * tau, False)
    tp = tau * (1.0 - _PROBE_GAP)
    if tp > tlo:
        if tlo <= 0.0:
            return 0.0, moved  # the whole piece lies within the final bracket
        tp = tlo
    return tp, moved


@njit(error_model="numpy", _nrt=False)
def _first_switch(x, y, th, d1, rem, x1, y1, t1, k, i, m, qx, qy, gk, gi, gm, gqx, gqy, sk, si, sm, sqx, sqy,
                  prm, geo):
    """The earliest of the changes to G (seen at the end) and S (seen at a stage), located:
    ``(τ, feature)`` as :func:`_bracket` (τ = 0: at the start; −1: none bracketed).

    The closest point leaving a vertex onto either of its segments is tried too.
    """
    g0, tau, tlo = _bracket(x, y, th, d1, rem, x1, y1, t1, k, i, m, qx, qy, gk, gi, gm, gqx, gqy, prm, geo)
    fk, fi, fm, fqx, fqy = gk, gi, gm, gqx, gqy
    if g0 > 0.0 and not same_feature(gk, gi, gm, gqx, gqy, (0.0, sqx, sqy, si, sm, sk)):
        g0s, taus, tlos = _bracket(x, y, th, d1, rem, x1, y1, t1, k, i, m, qx, qy, sk, si, sm, sqx, sqy, prm, geo)
        if g0s <= 0.0 or (taus >= 0.0 and (tau < 0.0 or taus < tau)):
            tau = 0.0 if g0s <= 0.0 else taus
            tlo = 0.0 if g0s <= 0.0 else tlos
            fk, fi, fm, fqx, fqy = sk, si, sm, sqx, sqy
    if k == VERTEX and g0 > 0.0:
        # The closest point leaving a vertex onto one of its two segments is a tangential (C¹)
        # switch that stages rarely see: try both segments' interiors. Only a change before
        # the one already located counts, so where one is (τ > 0) each segment is bracketed
        # on [0, τ_before] (τ_before: the located root's final bracket's end before it): a
        # segment whose switching function is still positive there changes, if at all,
        # within that final bracket, at the located instant itself. (Bracketed on the whole
        # piece, as before, the vertex's own margin, which ends all of its switching
        # functions at once, made each segment locate the same root again: two root
        # findings per vertex piece in the corner cycles of docs/flow.md.)
        j2, m2, has2 = adjacent_segment(i, m, qx, qy, geo)
        zx, zy, zt = x1, y1, t1
        zlen = rem
        if tau > 0.0:
            zlen = tlo
            zx, zy, zt = _sub1(x, y, th, d1[0], d1[1], d1[2], tlo, k, i, m, qx, qy, prm, geo)
        for side in range(2 if has2 else 1):
            jj = i if side == 0 else j2
            mm = m if side == 0 else m2
            if tau > 0.0 and switching_pole_free(k, i, m, qx, qy, INTERIOR, jj, mm, 0.0, 0.0, zx, zy, zt,
                                                 prm, geo) > 0.0:
                continue
            g0v, tauv, tlov = _bracket(x, y, th, d1, zlen, zx, zy, zt, k, i, m, qx, qy, INTERIOR, jj, mm, 0.0, 0.0,
                                       prm, geo)
            if g0v > 0.0 and tauv > 0.0 and (tau < 0.0 or tauv < tau):
                tau = tauv
                tlo = tlov
                fk, fi, fm, fqx, fqy = INTERIOR, jj, mm, 0.0, 0.0
                zlen = tlo
                zx, zy, zt = _sub1(x, y, th, d1[0], d1[1], d1[2], tlo, k, i, m, qx, qy, prm, geo)
    # A change that no stage saw can still come first: ask the sensor at τ/2 and just
    # before τ, and locate any change seen there on [0, that point] (a few times over).
    moved = False
    for probe in range(2 * _PROBES):
        tp, moved = probe_time(probe, tau, tlo, moved)
        if tp <= 0.0:
            if tp < 0.0:
                break
            continue
        xm, ym, tm = _sub1(x, y, th, d1[0], d1[1], d1[2], tp, k, i, m, qx, qy, prm, geo)
        hk, hi_, hm, hqx, hqy = sense_feature(xm, ym, tm, prm, geo)
        if not same_feature(k, i, m, qx, qy, (0.0, hqx, hqy, hi_, hm, hk)):
            g0h, tauh, tloh = _bracket(x, y, th, d1, tp, xm, ym, tm, k, i, m, qx, qy, hk, hi_, hm, hqx, hqy, prm, geo)
            if g0h <= 0.0 or tauh >= 0.0:
                tau_new = 0.0 if g0h <= 0.0 else tauh
                tlo = 0.0 if g0h <= 0.0 else tloh
                moved = moved or tau_new != tau
                tau = tau_new
                fk, fi, fm, fqx, fqy = hk, hi_, hm, hqx, hqy
    if tau < 0.0 and g0 <= 0.0:
        tau = 0.0
    return tau, fk, fi, fm, fqx, fqy


@njit(error_model="numpy", _nrt=False)
def locate_switch(x, y, th, tau_max, prm, geo):
    """The first switch of the seen feature within τ_max from (x, y, θ), as the method finds it.

    Returns ``(τ, F, G)``: τ the located instant (−1 when no switch is seen, or none
    bracketed), F the feature seen at the start and G the one the stages saw (ten numbers).
    """
    k, i, m, qx, qy = sense_feature(x, y, th, prm, geo)
    d1 = held_rhs(k, i, m, qx, qy, x, y, th, prm, geo)
    x1, y1, t1, ok, gk, gi, gm, gqx, gqy, sk, si, sm, sqx, sqy = _trial(x, y, th, d1, tau_max, k, i, m, qx, qy,
                                                                         prm, geo)
    tau = -1.0
    if not ok:
        tau, gk, gi, gm, gqx, gqy = _first_switch(x, y, th, d1, tau_max, x1, y1, t1, k, i, m, qx, qy,
                                                  gk, gi, gm, gqx, gqy, sk, si, sm, sqx, sqy, prm, geo)
    return tau, k, i, m, qx, qy, gk, gi, gm, gqx, gqy


@njit(error_model="numpy", _nrt=False)
def _exact_rhs(x, y, th, prm, geo):
    """(dx/dt, dy/dt, dθ/dt) with the exact sensor: ``rhs_kernel``'s, on scalars."""
    v = prm[P_V]
    return v * math.cos(th), v * math.sin(th), law_omega(_sense(x, y, th, prm, geo)[0], prm)


@njit(error_model="numpy", _nrt=False)
def _plain(x, y, th, tau, prm, geo):
    """An RK4 sub-step with the exact sensor at every stage (the fixed-step method's)."""
    h2 = 0.5 * tau
    a1, b1, c1 = _exact_rhs(x, y, th, prm, geo)
    a2, b2, c2 = _exact_rhs(x + h2 * a1, y + h2 * b1, th + h2 * c1, prm, geo)
    a3, b3, c3 = _exact_rhs(x + h2 * a2, y + h2 * b2, th + h2 * c2, prm, geo)
    a4, b4, c4 = _exact_rhs(x + tau * a3, y + tau * b3, th + tau * c3, prm, geo)
    h6 = tau / 6.0
    return (x + h6 * (a1 + 2.0 * a2 + 2.0 * a3 + a4),
            y + h6 * (b1 + 2.0 * b2 + 2.0 * b3 + b4),
            th + h6 * (c1 + 2.0 * c2 + 2.0 * c3 + c4))


@njit(error_model="numpy", _nrt=False)
def _after(x, y, th, d1, xt, yt, tt, tau, rem, k, i, m, qx, qy, gk, gi, gm, gqx, gqy, prm, geo):
    """The feature seen just after a switch located at τ: the sensor's at z_F(τ) = (xt, yt, tt),
    or, where its slack still shows F there, a hair further along z_F (else G)."""
    for nudge in (0.0, 1e-12, 1e-9, 1e-6):
        if nudge == 0.0:
            x1, y1, t1 = xt, yt, tt
        else:
            t = min(tau + nudge * rem, rem)
            x1, y1, t1 = _sub1(x, y, th, d1[0], d1[1], d1[2], t, k, i, m, qx, qy, prm, geo)
        nk, ni, nm, nqx, nqy = sense_feature(x1, y1, t1, prm, geo)
        if not same_feature(k, i, m, qx, qy, (0.0, nqx, nqy, ni, nm, nk)):
            return nk, ni, nm, nqx, nqy
    return gk, gi, gm, gqx, gqy


@njit(error_model="numpy", _nrt=False)
def event_step(x, y, th, k, i, m, qx, qy, sg, fk, fi, fm, fqx, fqy, prm, geo, lam, t0, buf_k, buf_v, buf_d, j, cnt,
               rec=None, rec_n=None):
    """Advance one grid step Δt.

    The motion is (k, i, m, qx, qy): the feature seen, or ``SLIDE`` with i = σ and q the
    vertex on the ray; while sliding ``sg`` is ±1 (0 otherwise) and (fk, fi, fm, fqx, fqy)
    is the far side's feature. When ``lam > 0`` section crossings are written to row j
    of the buffers from index ``cnt`` (times from ``t0``, the step's start). Returns
    ``(x, y, θ, k, i, m, qx, qy, sg, fk, fi, fm, fqx, fqy, cnt, located, unlocated, slides)``.

    With ``rec`` (rows × :data:`N_EREC`) and ``rec_n`` (one integer) the step's pieces are
    recorded, one row each (start, length, how it was stepped, the motion held, the event
    that ended it and the motion after: the ``ER_*`` columns), as many as fit, and their
    number is left in ``rec_n[0]``: the tangent map of :mod:`wallchaos.measures.spectrum`
    follows them. Omitted, the recording is compiled out.
    """
    h = prm[P_DT]
    done = 0.0
    located = 0
    unlocated = 0
    slides = 0
    pieces = 0
    stall = 0
    nrec = 0
    cap = buf_k.shape[1]
    while done < h:
        rem = h - done
        pieces += 1
        tau = rem
        # The held motion's field at the start: the first stage of every sub-step from here.
        d1 = held_rhs(k, i, m, qx, qy, x, y, th, prm, geo)
        plain = False  # the piece was stepped with the exact sensor, not with F held
        ev = EV_NONE
        if stall >= _STALL or not (math.isfinite(d1[0]) and math.isfinite(d1[1]) and math.isfinite(d1[2])):
            # A corner the switching functions cannot resolve (the robot on the line of a
            # segment through the vertex it slides on: an edge crossing's continuation is
            # singular there) keeps relabelling without moving, or the held field is not
            # finite here (that continuation exactly at its pole, where a slide's exit
            # hands over to it). Step past it with the exact sensor, whose field is bounded,
            # over a sub-step so short that its first-order error is below rounding, and
            # count it.
            tau = min(rem, _ESCAPE * h)
            x1, y1, t1 = _plain(x, y, th, tau, prm, geo)
            nxt = sense_feature(x1, y1, t1, prm, geo)
            sg = 0
            unlocated += 1
            stall = 0
            plain = True
            ev = EV_UNLOCATED
        elif sg != 0:
            # --- sliding on "vertex q on an edge ray" -------------------------------------
            piece = _cut(x, y, th, d1[2], rem, k, i, m, qx, qy, prm, geo)
            tau = piece
            x1, y1, t1, ok, hk, hi_, hm, hqx, hqy = _trial_slide(x, y, th, piece, qx, qy, i, fk, fi, fm, fqx, fqy,
                                                                 prm, geo)
            event = 0  # 1: the slide ends (λ leaves [0, 1]), 3: a nearer feature, 4: the far side changes
            e0 = _piece_fn(2, sg, 0.0, x, y, th, d1, k, i, m, qx, qy, k, i, m, qx, qy, fk, fi, fm, fqx, fqy, prm, geo)
            e1 = _piece_fn(2, sg, piece, x, y, th, d1, k, i, m, qx, qy, k, i, m, qx, qy, fk, fi, fm, fqx, fqy, prm, geo)
            forced = False
            if e0 <= 0.0 or pieces > _MAX_PIECES:
                tau = 0.0
                event = 1
                forced = e0 > 0.0
            elif e1 <= 0.0:
                tau = _locate(2, sg, 0.0, e0, piece, e1, x, y, th, d1, k, i, m, qx, qy, k, i, m, qx, qy,
                              fk, fi, fm, fqx, fqy, prm, geo)
                event = 1
            if not ok and (event == 0 or tau > 0.0):
                near = held_reading(hk, hi_, hm, hqx, hqy, x1, y1, t1, prm, geo) < math.hypot(qx - x1, qy - y1)
                mode = 3 if near else 4
                arg = float(i)
                if hk != 0 and hk != VERTEX:
                    _ex, _ey, through_q = segment_end(hi_, hm, qx, qy, geo)
                    if through_q:
                        # H's segment ends at q: the far side starts seeing it when the robot
                        # crosses its line (where its edge crossing's continuation is singular).
                        mode = 5
                        near = False
                        arg = 1.0 if _line_side(hi_, hm, x, y, geo) > 0.0 else -1.0
                g0 = _piece_fn(mode, arg, 0.0, x, y, th, d1, k, i, m, qx, qy, fk, fi, fm, fqx, fqy,
                               hk, hi_, hm, hqx, hqy, prm, geo)
                g1 = _piece_fn(mode, arg, tau, x, y, th, d1, k, i, m, qx, qy, fk, fi, fm, fqx, fqy,
                               hk, hi_, hm, hqx, hqy, prm, geo)
                if mode == 5 and same_feature(hk, hi_, hm, hqx, hqy, _side_report(x, y, qx, qy, i, prm, geo)):
                    # The far side sees H already at the piece's start: the robot crossed H's
                    # line at an earlier piece without any stage seeing it (the far side is
                    # sensed 1e-10 rad off q, where H's crossing is within the sensor's slack
                    # of q). The change is here; left alone, the slide would go on with a
                    # far side that is no longer seen (and a reading that no longer jumps).
                    g0 = 0.0
                if g0 <= 0.0:
                    tau = 0.0
                    event = 3 if near else 4
                elif g1 < 0.0:
                    tau = _locate(mode, arg, 0.0, g0, tau, g1, x, y, th, d1, k, i, m, qx, qy, fk, fi, fm, fqx, fqy,
                                  hk, hi_, hm, hqx, hqy, prm, geo)
                    event = 3 if near else 4
                # else: H's function touches zero without crossing it: nothing switches.
            if tau < piece:
                x1, y1, t1 = _sub1(x, y, th, d1[0], d1[1], d1[2], tau, k, i, m, qx, qy, prm, geo)
            nxt = (k, i, m, qx, qy)
            if event == 1:
                # Leave to the side whose own field points away from the ray: the near
                # side when σ(β̇ − ω_n) < 0 (σ = +1 on the left ray, −1 on the right one).
                br = bearing_rate(qx, qy, x1, y1, t1, prm)
                wn = law_omega(math.hypot(qx - x1, qy - y1), prm)
                # The far side's feature is the one the slide tracked (sensing it afresh can
                # land on a degenerate corner: the exit is often where an edge ray is parallel
                # to a segment through q).
                if i * (br - wn) < 0.0:
                    nxt = _side_feature(x1, y1, qx, qy, i, 1, prm, geo)
                else:
                    nxt = (fk, fi, fm, fqx, fqy)
                sg = 0
                located += 1
                ev = EV_FORCED if forced else EV_EXIT
            elif event == 3:
                nxt = (hk, hi_, hm, hqx, hqy)
                sg = 0
                located += 1
                ev = EV_NEAR
            elif event == 4:
                fk, fi, fm, fqx, fqy = hk, hi_, hm, hqx, hqy
                located += 1
                ev = EV_FAR
        else:
            piece = _cut(x, y, th, d1[2], rem, k, i, m, qx, qy, prm, geo)
            tau = piece
            x1, y1, t1, ok, gk, gi, gm, gqx, gqy, sk, si, sm, sqx, sqy = _trial(x, y, th, d1, piece, k, i, m, qx, qy,
                                                                                 prm, geo)
            # The feature after the piece: unchanged when accepted as is.
            nxt = (k, i, m, qx, qy)
            if not ok:
                if pieces > _MAX_PIECES:
                    unlocated += 1
                    nxt = sense_feature(x1, y1, t1, prm, geo)
                    ev = EV_UNLOCATED
                else:
                    tau, gk, gi, gm, gqx, gqy = _first_switch(x, y, th, d1, piece, x1, y1, t1, k, i, m, qx, qy,
                                                              gk, gi, gm, gqx, gqy, sk, si, sm, sqx, sqy, prm, geo)
                    if tau < 0.0:
                        # No sign change: only a stage point (off the solution) saw G, or a
                        # switch there and back within the piece, or one the switching function
                        # does not describe. Take the piece whole; count it when the end differs.
                        tau = piece
                        nxt = sense_feature(x1, y1, t1, prm, geo)
                        if not same_feature(k, i, m, qx, qy, (0.0, nxt[3], nxt[4], nxt[1], nxt[2], nxt[0])):
                            unlocated += 1
                            ev = EV_UNLOCATED
                    else:
                        if tau == 0.0:
                            # the change is already here (the sensor's slack)
                            x1, y1, t1 = x, y, th
                        else:
                            x1, y1, t1 = _sub1(x, y, th, d1[0], d1[1], d1[2], tau, k, i, m, qx, qy, prm, geo)
                            located += 1
                        s_, side, sqx, sqy, b1, b2, b3, b4, b5 = _slide_test(
                            k, i, m, qx, qy, gk, gi, gm, gqx, gqy, x1, y1, t1, prm, geo)
                        if s_ != 0:
                            sg = s_
                            fk, fi, fm, fqx, fqy = b1, b2, b3, b4, b5
                            nxt = (SLIDE, side, 0, sqx, sqy)
                            slides += 1
                            ev = EV_ENTRY
                        elif tau == 0.0:
                            nxt = (gk, gi, gm, gqx, gqy)
                            ev = EV_SWITCH
                        else:
                            nxt = _after(x, y, th, d1, x1, y1, t1, tau, piece, k, i, m, qx, qy, gk, gi, gm, gqx, gqy, prm, geo)
                            ev = EV_SWITCH
        if not (math.isfinite(x1) and math.isfinite(y1) and math.isfinite(t1)):
            # An RK4 sub-step whose stages met the held continuation's pole (an edge ray
            # turned parallel to the segment's line within the piece: close to the line the
            # pole is that close in θ). The exact sensor's field is bounded: step with it, a
            # sliver (or, past the piece budget, the rest of the step), and count it.
            tau = rem if pieces > _MAX_PIECES else min(rem, _ESCAPE * h)
            x1, y1, t1 = _plain(x, y, th, tau, prm, geo)
            nxt = sense_feature(x1, y1, t1, prm, geo)
            sg = 0
            unlocated += 1
            plain = True
            ev = EV_UNLOCATED
        if lam > 0.0 and cnt < cap and tau > 0.0:
            if plain:
                # No held map to locate it on (F's may not be finite): MODEL.md's linear
                # interpolation across the piece, as the fixed step's section.
                kk, d, f = crossing(x, x1, section_cell(x, lam), section_cell(x1, lam), lam)
                tc, yc, tcr = f * tau, y + f * (y1 - y), th + f * (t1 - th)
            else:
                kk, d, tc, yc, tcr = _crossing(x, y, th, d1, x1, tau, k, i, m, qx, qy, prm, geo, lam)
            if d != 0:
                buf_k[j, cnt] = int(kk)
                buf_v[j, cnt, 0] = t0 + done + tc
                buf_v[j, cnt, 1] = yc
                buf_v[j, cnt, 2] = wrap_angle(tcr)
                buf_d[j, cnt] = d
                cnt += 1
        if rec is not None:
            if nrec < rec.shape[0]:
                _record_piece(rec, nrec, x, y, th, tau, ER_PLAIN if plain else (ER_SLIDE if k == SLIDE else ER_HELD),
                              ev, k, i, m, qx, qy, nxt)
            nrec += 1
        x, y, th = x1, y1, t1
        k, i, m, qx, qy = nxt
        stall = stall + 1 if tau <= _NO_PROGRESS * h else 0
        done = h if tau >= rem else done + tau
    if rec_n is not None:
        rec_n[0] = nrec
    return x, y, th, k, i, m, qx, qy, sg, fk, fi, fm, fqx, fqy, cnt, located, unlocated, slides


@njit(error_model="numpy", _nrt=False, inline="always")
def _record_piece(rec, row, x, y, th, tau, how, ev, k, i, m, qx, qy, nxt):
    rec[row, ER_X] = x
    rec[row, ER_Y] = y
    rec[row, ER_TH] = th
    rec[row, ER_TAU] = tau
    rec[row, ER_HOW] = how
    rec[row, ER_EVENT] = ev
    rec[row, ER_F], rec[row, ER_F + 1], rec[row, ER_F + 2], rec[row, ER_F + 3], rec[row, ER_F + 4] = k, i, m, qx, qy
    rec[row, ER_NEXT], rec[row, ER_NEXT + 1], rec[row, ER_NEXT + 2] = nxt[0], nxt[1], nxt[2]
    rec[row, ER_NEXT + 3], rec[row, ER_NEXT + 4] = nxt[3], nxt[4]


@njit(error_model="numpy", _nrt=False, inline="always")
def record_state(out_f, out_i, row, t, x, y, th, rep):
    """Row ``row`` of a trajectory: (t, x, y, θ, s, qx, qy) and (segment, copy, kind)."""
    out_f[row, 0] = t
    out_f[row, 1] = x
    out_f[row, 2] = y
    out_f[row, 3] = th
    out_f[row, 4] = rep[0]
    out_f[row, 5] = rep[1]
    out_f[row, 6] = rep[2]
    out_i[row, 0] = rep[3]
    out_i[row, 1] = rep[4]
    out_i[row, 2] = rep[5]


#: Columns of the per-run motion kept between driver calls (integers, then floats).
N_MOTION_I = 7
N_MOTION_F = 4
#: Columns of the per-run counts: located switches, unlocated ones, sliding segments.
N_COUNTS = 3


def no_section_buffers():
    """Empty section buffers (one row of capacity 0), for event steps that record no crossing.

    Allocated by the caller so that the step loops can run without numba's reference
    counting (``_nrt=False``), which cannot allocate.
    """
    return np.empty((1, 0), np.int64), np.empty((1, 0, 3)), np.empty((1, 0), np.int8)


@njit(error_model="numpy", _nrt=False)
def _trajectory_events(x, y, th, n, every, prm, geo, out_f, out_i, counts, buf_k, buf_v, buf_d):
    dt = prm[P_DT]
    k, i, m, qx, qy = sense_feature(x, y, th, prm, geo)
    sg = 0
    fk, fi, fm, fqx, fqy = k, i, m, qx, qy
    for s in range(n + 1):
        if s % every == 0:
            row = s // every
            record_state(out_f, out_i, row, s * dt, x, y, th, _sense(x, y, th, prm, geo))
            if sg != 0:
                out_i[row, 2] = SLIDE
        if s < n:
            (x, y, th, k, i, m, qx, qy, sg, fk, fi, fm, fqx, fqy,
             _c, a, b, c) = event_step(x, y, th, k, i, m, qx, qy, sg, fk, fi, fm, fqx, fqy,
                                       prm, geo, 0.0, 0.0, buf_k, buf_v, buf_d, 0, 0)
            counts[0] += a
            counts[1] += b
            counts[2] += c


def trajectory_events(x, y, th, n, every, prm, geo, out_f, out_i, counts):
    """Fill rows of ``out_f`` (t, x, y, θ, s, qx, qy) and ``out_i`` (segment, copy, kind) at
    the grid times 0, every·Δt, 2·every·Δt, ... <= nΔt, as ``rk4._trajectory`` does, with
    event-located steps (every step is taken); adds the located and unlocated switches and
    the sliding segments to ``counts``. The sensor is reported at each stored grid state;
    ``out_i[:, 2]`` is ``SLIDE`` where the robot is sliding."""
    _trajectory_events(x, y, th, n, every, prm, geo, out_f, out_i, counts, *no_section_buffers())


@njit(error_model="numpy", _nrt=False)
def _advance_one(j, st, step, stop, prm, geo, lam, buf_k, buf_v, buf_d, mot_i, mot_f, sw):
    """``rk4._advance_one`` with event-located steps; run j's motion persists in
    ``mot_i``/``mot_f`` (``mot_i[j, 0] < 0``: not started) and its counts in ``sw``."""
    x, y, th = st[j, 0], st[j, 1], st[j, 2]
    n, end, p = step[j], stop[j], prm[j]
    cap = buf_k.shape[1]
    dt = p[P_DT]
    if mot_i[j, 0] < 0:
        k, i, m, qx, qy = sense_feature(x, y, th, p, geo)
        sg = 0
        fk, fi, fm, fqx, fqy = k, i, m, qx, qy
    else:
        k, i, m, sg, fk, fi, fm = (mot_i[j, 0], mot_i[j, 1], mot_i[j, 2], mot_i[j, 3], mot_i[j, 4],
                                   mot_i[j, 5], mot_i[j, 6])
        qx, qy, fqx, fqy = mot_f[j, 0], mot_f[j, 1], mot_f[j, 2], mot_f[j, 3]
    cnt = 0
    # A step crosses at most one line forward and one back: leave room for both.
    while n < end and cnt + 2 <= cap:
        (x, y, th, k, i, m, qx, qy, sg, fk, fi, fm, fqx, fqy,
         cnt, a, b, c) = event_step(x, y, th, k, i, m, qx, qy, sg, fk, fi, fm, fqx, fqy,
                                    p, geo, lam, n * dt, buf_k, buf_v, buf_d, j, cnt)
        sw[j, 0] += a
        sw[j, 1] += b
        sw[j, 2] += c
        n += 1
    st[j, 0], st[j, 1], st[j, 2] = x, y, th
    step[j] = n
    mot_i[j, 0] = k
    mot_i[j, 1] = i
    mot_i[j, 2] = m
    mot_i[j, 3] = sg
    mot_i[j, 4] = fk
    mot_i[j, 5] = fi
    mot_i[j, 6] = fm
    mot_f[j, 0] = qx
    mot_f[j, 1] = qy
    mot_f[j, 2] = fqx
    mot_f[j, 3] = fqy
    return cnt


@njit(error_model="numpy", parallel=True)
def _advance_parallel(st, step, stop, prm, geo, lam, buf_k, buf_v, buf_d, counts, mot_i, mot_f, sw):
    for j in prange(st.shape[0]):
        counts[j] = _advance_one(j, st, step, stop, prm, geo, lam, buf_k, buf_v, buf_d, mot_i, mot_f, sw)


@njit(error_model="numpy", _nrt=False)
def _advance_serial(st, step, stop, prm, geo, lam, buf_k, buf_v, buf_d, counts, mot_i, mot_f, sw):
    for j in range(st.shape[0]):
        counts[j] = _advance_one(j, st, step, stop, prm, geo, lam, buf_k, buf_v, buf_d, mot_i, mot_f, sw)


def advance_events(parallel: bool):
    """The batch kernel (parallel or serial) for ``rk4.run_section_kernel``'s driver."""
    return _advance_parallel if parallel else _advance_serial
