"""The tangent map of the bang-bang law's Filippov flow, piece by piece.

:func:`wallchaos.integrate.sliding.bang_step` records the pieces of a grid step (start,
length, map, the event that ended it, the motion before and after). This module carries a
tangent matrix Y through them:

- *on a piece* dY/dt = J Y with J the Jacobian of the piece's own field
  (v cos θ, v sin θ, ω(z)): ω = σα on a free arc (J has no θ̇ row), ω = ω_eq(z) = −a/b on a
  law slide and ω = β̇(z) (the bearing rate of q) on a ray slide, their gradients by central
  differences (relative step 1e-7). Y is advanced by the variational RK4 of the piece's own
  RK4 map, so it is that map's derivative (RK4 commutes with linearisation);
- *on a sliding piece* Y is first projected onto the surface's tangent plane along e_θ,
  P = I − e_θ ∇hᵀ / (∇h · e_θ). This is the entry saltation itself: the arriving field
  f_F and the sliding field f_s differ only in ω, so f_s − f_F = −(∇h·f_F / ∇h·e_θ) e_θ and
  S = I + (f_s − f_F) ∇hᵀ / (∇h·f_F) = P, whatever σ the robot arrived with; and it is the
  Filippov flow's tangent for a perturbation off the surface *during* a slide too (that
  perturbation is back on Σ after a time of its own size). P is idempotent on the tangent
  plane, so applying it at every sliding piece changes nothing inside the surface. det P = 0:
  from the first slide on the tangent cocycle has rank 2 and one exponent is −∞;
- *at an event* between two pieces with different fields, the saltation matrix
  S = I + (f+ − f−) ∇hᵀ / (∇h · f−) on the event's own surface h: the law surface c_F − r
  (∇c_F analytic, ``reading_gradient``) for a law switch on a free arc; the switching
  function of the feature change F → G (``model.switching.switching``, ∇ by central
  differences) for a change that flips the branch or moves a slide onto another feature; for
  a nearer feature ending a ray slide, c_G − |q − p|. A slide's exit (λ reaches 0 or 1, or
  β̇ reaches the side's ω) is where the sliding field equals the leaving arc, so S = I there,
  and so it is at every event where the field does not change (a feature change on a free
  arc that keeps σ).

On the surface the 2-D area of the tangent image changes by ∫ tr J dt + Δ log|∇h| over a
sliding piece (the sliding field keeps every level set of h, so the volume element
dA · dh/|∇h| keeps dh), and at an event between two sliding pieces by log|det S| +
log|∇h_G| − log|∇h_F|; :func:`step_tangent` sums both (the sum rule of a run that slides
throughout).
"""

from __future__ import annotations

import math

from wallchaos._numba_cache import njit
from wallchaos.integrate.sliding import (F_FQX, F_FQY, F_QX, F_QY, FREE, LAW_SLIDE, M_FI, M_FK, M_FM, M_I, M_K, M_M,
                                         M_MODE, M_SIG, MAP_PLAIN, N_MOT_I, R_BEFORE, R_EVENT, R_G, R_MAP, R_TAU,
                                         R_TH, R_X, R_Y, RAY_SLIDE, _rate, _sub, reading_gradient)
from wallchaos.model.rows import P_ALPHA, P_DT, P_PHI, P_V
from wallchaos.model.sensor import EDGE_LEFT, EDGE_RIGHT
from wallchaos.model.switching import held_reading, switching

__all__ = ["step_tangent", "piece_tangent", "N_ACC", "A_TRACE", "A_SALT", "A_AREA", "A_SLIDE_T", "A_FREE_T",
           "A_ENTRIES", "A_EVENTS", "A_PLAIN", "A_DEGENERATE", "A_MISMATCH", "A_PREV", "A_SINGULAR", "N_PEND",
           "surface_gradient", "project_on_surface", "switch_gradient", "saltate"]

#: Relative step of the central differences (ω's gradient, ∇h).
_FD = 1e-7
#: A piece's recomputed end farther than this (relative to 1 + |z|) from the next piece's
#: recorded start is a mismatch (the recomputation uses the kernel's own sub-step: 0 expected).
_MATCH = 1e-12

# Accumulator slots (``acc``) of :func:`step_tangent`.
A_TRACE = 0       # ∫ tr J dt
A_SALT = 1        # Σ log|det S| over the saltations applied (entries excluded: det P = 0)
A_AREA = 2        # Σ over sliding pieces of ∫ tr J dt + Δ log|∇h|, and over slide-to-slide events
A_SLIDE_T = 3     # time on sliding pieces
A_FREE_T = 4      # time on free arcs and stepped-over pieces
A_ENTRIES = 5     # sliding pieces that follow a non-sliding one (rank collapses there)
A_EVENTS = 6      # events between pieces (located by the kernel)
A_PLAIN = 7       # pieces stepped over with the exact sensor (tangent taken as I there)
A_DEGENERATE = 8  # saltations with ∇h · f− = 0 (taken as I), pieces with no linearisation (tangent kept)
A_MISMATCH = 9    # recomputed piece ends off the recorded next start
A_PREV = 10       # state carried between steps: 1 when the last piece slid
A_SINGULAR = 11   # law-slide pieces through the ray-along-the-line singularity (tangent kept)
N_ACC = 12
# Slots of the pending event (``pend``): held or not, its code, the motion before it (mode,
# σ, feature: kind, segment, copy, qx, qy), the located feature of a change, a ray slide's
# far feature.
P_FLAG, P_EV, P_MODE, P_SIG, P_F, P_G, P_FAR = 0, 1, 2, 3, 4, 9, 14
N_PEND = 19
#: A piece no longer than this (relative to Δt) has zero length: its event is the previous one's.
_ZERO = 1e-14
#: A law slide on an edge ray whose sine with the segment's line falls below this (at the
#: piece's start or end) passes the singular point e × d = 0: ∇c_F and ∇ω_eq are unbounded.
_SINGULAR = 1e-6


@njit(error_model="numpy", _nrt=False)
def _motion(rec, row, col):
    """(mode, σ, kind, segment, copy, qx, qy) of the motion recorded at column ``col``."""
    return (int(rec[row, col + M_MODE]), int(rec[row, col + M_SIG]), int(rec[row, col + M_K]),
            int(rec[row, col + M_I]), int(rec[row, col + M_M]), rec[row, col + N_MOT_I + F_QX],
            rec[row, col + N_MOT_I + F_QY])


@njit(error_model="numpy", _nrt=False, inline="always")
def _map_of(mode):
    return 0 if mode == FREE else (1 if mode == LAW_SLIDE else 2)


@njit(error_model="numpy", _nrt=False)
def motion_rate(mode, sig, k, i, m, qx, qy, x, y, th, prm, geo):
    """The motion's turn rate at (x, y, θ) (its field's θ̇)."""
    return _rate(_map_of(mode), sig * prm[P_ALPHA], k, i, m, qx, qy, x, y, th, prm, geo)


@njit(error_model="numpy", _nrt=False)
def _omega_gradient(mp, w, k, i, m, qx, qy, x, y, th, prm, geo, g):
    """∇ω of the piece's field into g (0 on an arc: ω = σα is constant)."""
    if mp == 0:
        g[0], g[1], g[2] = 0.0, 0.0, 0.0
        return
    z = (x, y, th)
    for c in range(3):
        h = _FD * (1.0 + abs(z[c]))
        xp, yp, tp = x + (h if c == 0 else 0.0), y + (h if c == 1 else 0.0), th + (h if c == 2 else 0.0)
        xm, ym, tm = x - (h if c == 0 else 0.0), y - (h if c == 1 else 0.0), th - (h if c == 2 else 0.0)
        g[c] = (_rate(mp, w, k, i, m, qx, qy, xp, yp, tp, prm, geo)
                - _rate(mp, w, k, i, m, qx, qy, xm, ym, tm, prm, geo)) / (2.0 * h)


@njit(error_model="numpy", _nrt=False)
def _stage(mp, w, k, i, m, qx, qy, x, y, th, tan, kin, cin, kout, prm, geo, g):
    """One stage of the variational RK4: kout = J(x, y, θ) (tan + cin kin); returns tr J."""
    v = prm[P_V]
    _omega_gradient(mp, w, k, i, m, qx, qy, x, y, th, prm, geo, g)
    s = math.sin(th)
    c = math.cos(th)
    for col in range(3):
        d0 = tan[0, col] + cin * kin[0, col]
        d1 = tan[1, col] + cin * kin[1, col]
        d2 = tan[2, col] + cin * kin[2, col]
        kout[0, col] = -v * s * d2
        kout[1, col] = v * c * d2
        kout[2, col] = g[0] * d0 + g[1] * d1 + g[2] * d2
    return g[2]


@njit(error_model="numpy", _nrt=False)
def piece_tangent(mp, w, k, i, m, qx, qy, x, y, th, tau, prm, geo, tan, work):
    """Advance ``tan`` (3 × 3, in place) over the piece's RK4 sub-step of length τ (its
    stages exactly :func:`wallchaos.integrate.sliding._sub`'s). Returns (∫ tr J dt, the
    end state). ``work`` is (5, 3, 3) scratch."""
    v = prm[P_V]
    h2 = 0.5 * tau
    g = work[4, 0]
    k1, k2, k3, k4 = work[0], work[1], work[2], work[3]
    c1 = _rate(mp, w, k, i, m, qx, qy, x, y, th, prm, geo)
    a1 = v * math.cos(th)
    b1 = v * math.sin(th)
    tr1 = _stage(mp, w, k, i, m, qx, qy, x, y, th, tan, k1, 0.0, k1, prm, geo, g)
    x2 = x + h2 * a1
    y2 = y + h2 * b1
    t2 = th + h2 * c1
    c2 = _rate(mp, w, k, i, m, qx, qy, x2, y2, t2, prm, geo)
    a2 = v * math.cos(t2)
    b2 = v * math.sin(t2)
    tr2 = _stage(mp, w, k, i, m, qx, qy, x2, y2, t2, tan, k1, h2, k2, prm, geo, g)
    x3 = x + h2 * a2
    y3 = y + h2 * b2
    t3 = th + h2 * c2
    c3 = _rate(mp, w, k, i, m, qx, qy, x3, y3, t3, prm, geo)
    a3 = v * math.cos(t3)
    b3 = v * math.sin(t3)
    tr3 = _stage(mp, w, k, i, m, qx, qy, x3, y3, t3, tan, k2, h2, k3, prm, geo, g)
    x4 = x + tau * a3
    y4 = y + tau * b3
    t4 = th + tau * c3
    tr4 = _stage(mp, w, k, i, m, qx, qy, x4, y4, t4, tan, k3, tau, k4, prm, geo, g)
    h6 = tau / 6.0
    for r in range(3):
        for c in range(3):
            tan[r, c] += h6 * (k1[r, c] + 2.0 * k2[r, c] + 2.0 * k3[r, c] + k4[r, c])
    xe, ye, te = _sub(mp, w, k, i, m, qx, qy, x, y, th, tau, prm, geo)
    return h6 * (tr1 + 2.0 * tr2 + 2.0 * tr3 + tr4), xe, ye, te


@njit(error_model="numpy", _nrt=False)
def surface_gradient(mode, k, i, m, qx, qy, x, y, th, prm, geo, g):
    """∇h of the surface a sliding motion keeps: c_F − r (law slide) or q's bearing − θ
    (ray slide, q on an edge ray). Returns ∇h · e_θ."""
    if mode == LAW_SLIDE:
        g[0], g[1], g[2] = reading_gradient(k, i, m, qx, qy, x, y, th, prm, geo)
    else:
        dx = qx - x
        dy = qy - y
        d2 = dx * dx + dy * dy
        g[0], g[1], g[2] = dy / d2, -dx / d2, -1.0
    return g[2]


@njit(error_model="numpy", _nrt=False)
def project_on_surface(g, tan):
    """tan ← P tan, P = I − e_θ ∇hᵀ / (∇h · e_θ): onto the tangent plane along e_θ.
    Returns 1 (and leaves tan) where ∇h · e_θ is 0 or ∇h is not finite."""
    if not (abs(g[2]) > 0.0 and abs(g[0]) < math.inf and abs(g[1]) < math.inf and abs(g[2]) < math.inf):
        return 1
    for c in range(3):
        tan[2, c] = -(g[0] * tan[0, c] + g[1] * tan[1, c]) / g[2]
    return 0


@njit(error_model="numpy", _nrt=False)
def switch_gradient(fk, fi, fm, fqx, fqy, gk, gi, gm, gqx, gqy, x, y, th, prm, geo, g, ray_near):
    """∇ of the feature change's switching function by central differences (``ray_near``:
    of c_G − |q − p|, q = (fqx, fqy), the competition that ends a ray slide)."""
    z = (x, y, th)
    for c in range(3):
        h = _FD * (1.0 + abs(z[c]))
        hp = 0.0
        hm = 0.0
        for sgn in (1.0, -1.0):
            xx = x + (sgn * h if c == 0 else 0.0)
            yy = y + (sgn * h if c == 1 else 0.0)
            tt = th + (sgn * h if c == 2 else 0.0)
            if ray_near:
                hv = held_reading(gk, gi, gm, gqx, gqy, xx, yy, tt, prm, geo) - math.hypot(fqx - xx, fqy - yy)
            else:
                hv = switching(fk, fi, fm, fqx, fqy, gk, gi, gm, gqx, gqy, xx, yy, tt, prm, geo)
            if sgn > 0.0:
                hp = hv
            else:
                hm = hv
        g[c] = (hp - hm) / (2.0 * h)


@njit(error_model="numpy", _nrt=False)
def _ray_sine(kind, i, th, prm, geo):
    """|sin| of the angle between the edge ray of ``kind`` and segment i's line (1 for other
    kinds)."""
    if kind != EDGE_LEFT and kind != EDGE_RIGHT:
        return 1.0
    seg = geo[0]
    psi = th + prm[P_PHI] if kind == EDGE_LEFT else th - prm[P_PHI]
    return abs(math.cos(psi) * seg[i, 5] - math.sin(psi) * seg[i, 4]) / seg[i, 11]


@njit(error_model="numpy", _nrt=False)
def saltate(fm_, fp_, g, tan):
    """tan ← S tan with S = I + (f+ − f−) ∇hᵀ / (∇h · f−); returns (log|det S|, degenerate)."""
    den = g[0] * fm_[0] + g[1] * fm_[1] + g[2] * fm_[2]
    num = g[0] * fp_[0] + g[1] * fp_[1] + g[2] * fp_[2]
    if den == 0.0 or not abs(den) < math.inf or not abs(num) < math.inf or not abs(fp_[2] - fm_[2]) < math.inf:
        return 0.0, 1
    for c in range(3):
        proj = (g[0] * tan[0, c] + g[1] * tan[1, c] + g[2] * tan[2, c]) / den
        for r in range(3):
            tan[r, c] += (fp_[r] - fm_[r]) * proj
    return math.log(abs(num / den)) if num != 0.0 else -math.inf, 0


@njit(error_model="numpy", _nrt=False)
def _apply_pending(pend, mb, sb, kb, ib, mb_m, qxb, qyb, x, y, th, tan, prm, geo, acc, g, fm_, fp_):
    """The saltation of the event held in ``pend``, into the field of the piece that starts
    at (x, y, θ) with the motion (mb, sb, F_b): S = I + (f+ − f−) ∇hᵀ / (∇h · f−) on the
    event's own surface, f− the field of the piece the event ended."""
    ev = int(pend[P_EV])
    me, se = int(pend[P_MODE]), int(pend[P_SIG])
    fk, fi, fmm, fqx, fqy = int(pend[P_F]), int(pend[P_F + 1]), int(pend[P_F + 2]), pend[P_F + 3], pend[P_F + 4]
    pend[P_FLAG] = 0.0
    if me == FREE and mb != FREE:
        return              # an entry: the sliding piece starts with P = S
    if me == LAW_SLIDE and ev == 1:
        return              # a law slide's exit: the sliding field is the leaving arc's, S = I
    v = prm[P_V]
    fm_[0] = fp_[0] = v * math.cos(th)
    fm_[1] = fp_[1] = v * math.sin(th)
    fm_[2] = motion_rate(me, se, fk, fi, fmm, fqx, fqy, x, y, th, prm, geo)
    fp_[2] = motion_rate(mb, sb, kb, ib, mb_m, qxb, qyb, x, y, th, prm, geo)
    if fp_[2] == fm_[2]:
        return              # the same field on both sides (a feature change on one arc)
    gk, gi, gm, gqx, gqy = int(pend[P_G]), int(pend[P_G + 1]), int(pend[P_G + 2]), pend[P_G + 3], pend[P_G + 4]
    if me == RAY_SLIDE and ev != 2:
        if abs(fp_[2] - fm_[2]) <= 1e-9 * (abs(fm_[2]) + prm[P_ALPHA]):
            return          # β̇ reached the leaving side's ω: the fields agree, S = I
        # The far side's feature changed so that the reading no longer jumps there: the
        # slide ends with a jump of the field, on the far feature's switching surface.
        fk, fi, fmm, fqx, fqy = int(pend[P_FAR]), int(pend[P_FAR + 1]), int(pend[P_FAR + 2]), pend[P_FAR + 3], \
            pend[P_FAR + 4]
        switch_gradient(fk, fi, fmm, fqx, fqy, gk, gi, gm, gqx, gqy, x, y, th, prm, geo, g, False)
    elif me == FREE and ev == 1:
        g[0], g[1], g[2] = reading_gradient(fk, fi, fmm, fqx, fqy, x, y, th, prm, geo)
    else:
        switch_gradient(fk, fi, fmm, fqx, fqy, gk, gi, gm, gqx, gqy, x, y, th, prm, geo, g, me == RAY_SLIDE)
    lds, deg = saltate(fm_, fp_, g, tan)
    acc[A_DEGENERATE] += deg
    acc[A_SALT] += lds
    if me != FREE and mb != FREE:
        # slide to slide: the area on the surface jumps by det S and the normals' ratio
        surface_gradient(me, fk, fi, fmm, fqx, fqy, x, y, th, prm, geo, g)
        nf = math.sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2])
        surface_gradient(mb, kb, ib, mb_m, qxb, qyb, x, y, th, prm, geo, g)
        acc[A_AREA] += lds + math.log(math.sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]) / nf)


@njit(error_model="numpy", _nrt=False)
def step_tangent(rec, nrec, tan, prm, geo, acc, pend, work):
    """Carry ``tan`` (3 × 3, in place) through the ``nrec`` pieces recorded by one
    :func:`~wallchaos.integrate.sliding.bang_step` (see the module), adding to ``acc``
    (the ``A_*`` slots; ``acc[A_PREV]`` carries whether the last piece slid). An event's
    saltation is applied where the next piece of positive length starts (``pend``, N_PEND
    slots, carries it across steps): events located at one point (a law switch at τ = 0
    right after a feature change onto s = r) make one jump, from the field before the
    first to the field after the last, on the first one's surface, the one the orbit hit
    (applied event by event, the zero-length one's ∇h · f− ≈ 0 would give gains of 1e9).
    ``work`` is (6, 3, 3) scratch. Returns the end state of the last piece (NaN after a
    stepped-over one)."""
    al = prm[P_ALPHA]
    tiny = _ZERO * prm[P_DT]
    g = work[4, 0]          # shared with piece_tangent's scratch: not kept across its call
    fm_ = work[4, 1]
    fp_ = work[4, 2]
    xe, ye, te = 0.0, 0.0, 0.0
    for r in range(nrec):
        x, y, th, tau = rec[r, R_X], rec[r, R_Y], rec[r, R_TH], rec[r, R_TAU]
        if r > 0 and (abs(x - xe) > _MATCH * (1.0 + abs(x)) or abs(y - ye) > _MATCH * (1.0 + abs(y))
                      or abs(th - te) > _MATCH * (1.0 + abs(th))):
            acc[A_MISMATCH] += 1
        mp = int(rec[r, R_MAP])
        mb, sb, kb, ib, mb_m, qxb, qyb = _motion(rec, r, R_BEFORE)
        ev = int(rec[r, R_EVENT])
        if ev != 0:
            acc[A_EVENTS] += 1
        if mp == MAP_PLAIN:
            # Stepped over with the exact sensor (a stall of relabellings, ≤ 1e-9 Δt, or a step
            # past its piece budget): no smooth field to linearise, the tangent is kept over it.
            # The motion may change across it (a slide left, the branch flipped): taken as an
            # event at its start, the law switch of the motion before it unless an event is
            # pending already, so that the field before is still mapped onto the field after.
            acc[A_PLAIN] += 1
            acc[A_FREE_T] += tau
            acc[A_PREV] = 0.0
            if pend[P_FLAG] == 0.0:
                _hold(pend, rec, r)
                pend[P_EV] = 1.0
            xe, ye, te = math.nan, math.nan, math.nan     # no check of the next start
            continue
        if tau <= tiny:
            # A zero-length piece: its event joins the pending one (the first keeps its surface).
            if ev != 0 and pend[P_FLAG] == 0.0:
                _hold(pend, rec, r)
            xe, ye, te = x, y, th
            continue
        if pend[P_FLAG] != 0.0:
            _apply_pending(pend, mb, sb, kb, ib, mb_m, qxb, qyb, x, y, th, tan, prm, geo, acc, g, fm_, fp_)
        sliding = mb != FREE
        keep = work[5]
        for rr in range(3):
            for cc in range(3):
                keep[rr, cc] = tan[rr, cc]
        if sliding:
            if acc[A_PREV] == 0.0:
                acc[A_ENTRIES] += 1
            surface_gradient(mb, kb, ib, mb_m, qxb, qyb, x, y, th, prm, geo, g)
            acc[A_DEGENERATE] += project_on_surface(g, tan)
            area0 = math.log(math.sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]))
        w = sb * al
        if ev != 0:
            _hold(pend, rec, r)
        if mb == LAW_SLIDE:
            xe, ye, te = _sub(mp, w, kb, ib, mb_m, qxb, qyb, x, y, th, tau, prm, geo)
            if min(_ray_sine(kb, ib, th, prm, geo), _ray_sine(kb, ib, te, prm, geo)) < _SINGULAR:
                # The edge ray lies along the segment's line (e × d = 0; the square's vertical
                # side at Φ = θ ± π/2): the reading's gradient and ω_eq's are unbounded, the
                # central differences straddle the singularity and give gains of 1e6. No
                # linearisation: the tangent is kept (projected), the piece counted.
                acc[A_SINGULAR] += 1
                acc[A_SLIDE_T] += tau
                acc[A_PREV] = 1.0
                continue
        trace, xe, ye, te = piece_tangent(mp, w, kb, ib, mb_m, qxb, qyb, x, y, th, tau, prm, geo, tan, work)
        if not (abs(trace) < math.inf and abs(tan[0, 0] + tan[1, 1] + tan[2, 2]) < math.inf
                and abs(tan[0, 1] + tan[0, 2] + tan[1, 0] + tan[1, 2] + tan[2, 0] + tan[2, 1]) < math.inf):
            # A field whose linearisation does not exist here (a ray parallel to the segment's
            # line, b = 0 on a slide: the degenerate corners, e.g. the square at Φ = π/2):
            # keep the tangent as it was, and count the piece.
            for rr in range(3):
                for cc in range(3):
                    tan[rr, cc] = keep[rr, cc]
            acc[A_DEGENERATE] += 1
            trace = 0.0
            sliding = False
        acc[A_TRACE] += trace
        if sliding:
            acc[A_SLIDE_T] += tau
            surface_gradient(mb, kb, ib, mb_m, qxb, qyb, xe, ye, te, prm, geo, g)
            acc[A_AREA] += trace + math.log(math.sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2])) - area0
        else:
            acc[A_FREE_T] += tau
        acc[A_PREV] = 1.0 if sliding else 0.0
    return xe, ye, te


@njit(error_model="numpy", _nrt=False)
def _hold(pend, rec, r):
    """Keep row r's event (its code, the motion before it, the located feature) pending."""
    pend[P_FLAG] = 1.0
    pend[P_EV] = rec[r, R_EVENT]
    pend[P_MODE] = rec[r, R_BEFORE + M_MODE]
    pend[P_SIG] = rec[r, R_BEFORE + M_SIG]
    pend[P_F] = rec[r, R_BEFORE + M_K]
    pend[P_F + 1] = rec[r, R_BEFORE + M_I]
    pend[P_F + 2] = rec[r, R_BEFORE + M_M]
    pend[P_F + 3] = rec[r, R_BEFORE + N_MOT_I + F_QX]
    pend[P_F + 4] = rec[r, R_BEFORE + N_MOT_I + F_QY]
    for c in range(5):
        pend[P_G + c] = rec[r, R_G + c]
    pend[P_FAR] = rec[r, R_BEFORE + M_FK]
    pend[P_FAR + 1] = rec[r, R_BEFORE + M_FI]
    pend[P_FAR + 2] = rec[r, R_BEFORE + M_FM]
    pend[P_FAR + 3] = rec[r, R_BEFORE + N_MOT_I + F_FQX]
    pend[P_FAR + 4] = rec[r, R_BEFORE + N_MOT_I + F_FQY]
