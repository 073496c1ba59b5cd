"""Largest Lyapunov exponents by the two-trajectory (Benettin) method, for the flow and the section map.

Why two trajectories
--------------------
The right-hand side jumps whenever the sensed point switches (a vertex comes into view,
an edge ray sweeps onto a nearer segment): ω = α(s − r) is only piecewise smooth. A
Jacobian method integrates the variational equation of each smooth piece and misses the
kicks a perturbation gets where the pieces meet, so it is wrong here. The two-trajectory
method needs no derivative: a reference trajectory and a copy displaced by ``d0`` are
integrated side by side with the model's own RK4 step (``integrate.rk4_step``, sensor at
every stage, exactly MODEL.md); every ``renorm`` time units the separation d is measured,
``log(d/d0)`` accumulated, and the copy pulled back to distance d0 along the separation.
After a ``transient`` the sum divided by the elapsed time is the largest exponent.

Two copies ride along the reference in the same kernel:

- ``flow``: the textbook largest exponent of the flow (per unit time), separation
  measured in the Euclidean norm of (x, y, θ);
- ``transverse``: the same, but at every renormalisation the separation's component
  along the flow vector F = (v cos θ, v sin θ, ω) is removed. A time shift along the
  orbit is (nearly) neutral, so for a stable periodic orbit ``flow`` is ≈ 0 while
  ``transverse`` is its (negative) Floquet exponent; for chaos the two agree.

The section map's exponent, per crossing, is measured two ways: ``map`` is the
transverse sum divided by the number of crossings in the measured window (the same
sum of logarithms, renormalised every ``renorm`` instead of at each crossing, which does
not change it), and :func:`section_map_lyapunov` runs the same two-trajectory method on
the section map itself (:class:`SectionMap`, which restarts every iterate on x = 0).

Parameters of the method and their defaults (``wallchaos.config``): d0 = 1e-8 (state
units), renorm = 1.0 time unit (rounded to whole RK4 steps), transient = 0.3 of the run,
total time t_max = 3000 (the paper's run; the sums cover the last 2100), first
perturbation along (1, 1, 1)/√3. The estimate does not depend on them: on the
square wall at Φ = 60π/64 (T = 3000) the flow exponent changes by 0.1 % for d0 from 1e-9
to 1e-6 and renorm from 0.1 to 5, the transverse one by 1.5 % (docs/chaos.md, tested).
At d0 = 1e-10 the separation starts to drown in the rounding of x ~ 10^3 (±2 %); above
≈ 1e-4 the two trajectories straddle switches of the sensed point within one RK4 stage
(a probability proportional to d0) often enough to bias the sum.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import xarray as xr
from numba import prange

from wallchaos import config
from wallchaos._numba_cache import njit
from wallchaos.integrate.crossing import BACKWARD, FORWARD, crossing, section_cell
from wallchaos.integrate.events import N_COUNTS, N_MOTION_F, N_MOTION_I, event_step, sense_feature
from wallchaos.integrate.renormalise import default_d0, pull_back, renormalise, renormalise_transverse, resolve_d0
from wallchaos.integrate.sliding import (F_QX, F_QY, FREE, LAW_SLIDE, M_I, M_K, M_M, M_MODE, M_SIG, N_MOT_F, N_MOT_I,
                                        N_REC, N_SCOUNT_F, N_SCOUNT_I, RAY_SLIDE, bang_step, start_motion)
from wallchaos.integrate.sliding_tangent import motion_rate
from wallchaos.integrate.rk4 import (METHODS, RK4_WORK, batch_runs, check_method, is_filippov, probe_runs, quiet,
                                     resolve_section_period, resolve_steps, rk4_step, run_params, run_state,
                                     state_width)
from wallchaos.labels import label
from wallchaos.model.brain import get_brain
from wallchaos.model.dynamics import controlled_rhs, rhs_kernel
from wallchaos.model.sensors import REP_STATUS, take_readings
from wallchaos.model.laws import get_law
from wallchaos.model.params import (DEFAULTS, TRANSIENT, T_MAX, ParameterError, check_finite, check_positive,
                                    check_range, check_steps, parse_phi)
from wallchaos.model.rows import N_STATE, P_DT, P_V, S_THETA, S_X, S_Y, param_rows, state_rows
from wallchaos.model.switching import held_reading, held_rhs
from wallchaos.model.walls import get_wall
from wallchaos.swarm.lyapunov import interval_steps
from wallchaos.sweep.grid import run_length, transient_drop

__all__ = ["lyapunov_exponent", "batch_lyapunov", "lyapunov_settings", "LyapunovResult", "SectionMap", "section_map",
           "map_lyapunov", "MapLyapunovResult", "section_map_lyapunov", "method_steps", "default_d0"]

# Layout of the kernel's result row.
O_FLOW = 0       # Σ log(d/d0), full separation
O_TRANS = 1      # Σ log(d/d0), transverse separation
O_INTERVALS = 2  # measured renormalisation intervals
O_FORWARD = 3    # forward section crossings of the reference in the measured window
O_BACKWARD = 4   # backward ones
O_COLLAPSE = 5   # times a separation vanished (copy re-seeded), both copies together
N_OUT = 6


# --- kernels -----------------------------------------------------------------------------

#: Scratch rows of :func:`_benettin`: RK4's, then the reference, the two copies (each
#: with its next state), a separation and the flow vector.
_W_REF = RK4_WORK
_W_FLOW = RK4_WORK + 7
BENETTIN_WORK = RK4_WORK + 8
#: Scratch rows of :func:`_next_forward_crossing`: RK4's and two state rows.
MAP_WORK = RK4_WORK + 2


@njit(_nrt=False, inline="always")
def _reread(ctl, cst, n, s, prm, geo):
    """A copy moved by renormalisation takes its readings afresh at its new state (step n's noise)."""
    law, update, tab, seed = ctl
    w, rep_row, key = cst
    take_readings(n, s, prm, geo, tab, seed, key, w, rep_row)
    rep_row[REP_STATUS] = 0.0


@njit(_nrt=False, inline="always")
def _start(s0, d0, u, ref, a, b, out, m=N_STATE):
    """The reference at ``s0``, both copies at s0 + d0·u (``m`` slots), the sums of ``out`` at zero."""
    for i in range(m):
        ref[i] = s0[i]
        a[i] = s0[i] + d0 * u[i]
        b[i] = a[i]
    for i in range(N_OUT):
        out[i] = 0.0


@njit(_nrt=False, inline="always")
def _measure(out, hist, la, lb):
    """One measured interval's logarithms (full, transverse) into the sums of ``out`` and,
    while it has rows, into ``hist``."""
    n = int(out[O_INTERVALS])
    if n < hist.shape[0]:
        hist[n, 0] = la
        hist[n, 1] = lb
    out[O_FLOW] += la
    out[O_TRANS] += lb
    out[O_INTERVALS] = n + 1


@njit(_nrt=False)
def _benettin(s0, prm, geo, lam, d0, u, n_renorm, n_skip, n_total, hist, out, w, ctl=None, cws=None):
    """Two-trajectory Lyapunov sums for one run, written to ``out`` (see O_*).

    The reference starts at state row ``s0``, each copy at s0 + d0·u. ``n_total // n_renorm``
    intervals of ``n_renorm`` RK4 steps are integrated; an interval is measured when it
    starts at or after step ``n_skip``. ``hist``, when it has rows, receives each measured
    interval's two logarithms (full, transverse), in order. ``w`` is (BENETTIN_WORK, width).

    Under a controller (``ctl``, and ``cws`` the three copies' sensor work, report rows and
    keys, primed at their initial states: reference, full copy, transverse copy) the
    separations are measured in the whole state row, memory included; all three copies see
    the same noise (the run's key); a copy moved by renormalisation takes fresh readings
    (its delayed readings keep their history); a reference that becomes non-finite stops
    the run with NaN exponents.
    """
    ref = w[_W_REF]
    ref1 = w[_W_REF + 1]
    a = w[_W_REF + 2]
    a1 = w[_W_REF + 3]
    b = w[_W_REF + 4]
    b1 = w[_W_REF + 5]
    sep = w[_W_REF + 6]
    fl = w[_W_FLOW]
    nw = state_width(ctl, s0.shape[0])
    cr = run_state(cws, 0)
    ca = run_state(cws, 1)
    cb = run_state(cws, 2)
    _start(s0, d0, u, ref, a, b, out, nw)
    if ctl is not None:
        _reread(ctl, ca, 0, a, prm, geo)
        _reread(ctl, cb, 0, b, prm, geo)
    n_f = 0
    n_b = 0
    n_col = 0
    n_int = n_total // n_renorm
    c0 = section_cell(ref[S_X], lam)
    for m in range(n_int):
        measured = m * n_renorm >= n_skip
        for q in range(n_renorm):
            n = m * n_renorm + q
            rk4_step(ref, ref1, prm, geo, w, ctl, n, cr)
            rk4_step(a, a1, prm, geo, w, ctl, n, ca)
            rk4_step(b, b1, prm, geo, w, ctl, n, cb)
            if ctl is not None:
                if cr[1][REP_STATUS] != 0.0:  # the reference stopped: no exponent (the counts so far stay)
                    out[O_FLOW] = math.nan
                    out[O_TRANS] = math.nan
                    out[O_FORWARD] = n_f
                    out[O_BACKWARD] = n_b
                    out[O_COLLAPSE] = n_col
                    return
            c1 = section_cell(ref1[S_X], lam)
            _k, d, _f = crossing(ref[S_X], ref1[S_X], c0, c1, lam)
            if measured:
                if d == FORWARD:
                    n_f += 1
                elif d == BACKWARD:
                    n_b += 1
            ref, ref1 = ref1, ref
            a, a1 = a1, a
            b, b1 = b1, b
            c0 = c1
        la, col, _f = renormalise(ref, a, sep, d0, u, nw)
        n_col += col
        # Transverse copy: remove the separation's component along the flow vector at the reference.
        if ctl is None:
            rhs_kernel(ref, prm, geo, fl)
        else:
            controlled_rhs((m + 1) * n_renorm * prm[P_DT], ref, prm, geo, fl, ctl[0], ctl[2], cr[0], False)
        lb, col, _f = renormalise_transverse(ref, b, sep, fl, d0, u, nw)
        n_col += col
        if ctl is not None:
            _reread(ctl, ca, (m + 1) * n_renorm, a, prm, geo)
            _reread(ctl, cb, (m + 1) * n_renorm, b, prm, geo)
        if measured:
            _measure(out, hist, la, lb)
    out[O_FORWARD] = n_f
    out[O_BACKWARD] = n_b
    out[O_COLLAPSE] = n_col


@njit(parallel=True)
def _benettin_batch(state, prm, geo, lam, d0, u, n_renorm, n_skip, n_total, out, ctl=None, cws=None):
    hist = np.empty((0, 2))
    for j in prange(state.shape[0]):
        w = np.empty((BENETTIN_WORK, state.shape[1]))  # one per run, not per step
        _benettin(state[j], prm[j], geo, lam, d0, u, n_renorm[j], n_skip[j], n_total[j], hist, out[j], w, ctl,
                  run_state(cws, j))  # run j's three copies


# --- the same two-trajectory sums with event-located steps (method="events") -------------

#: Rows of an events Benettin run's motion (reference, flow copy, transverse copy).
_EV_REF, _EV_A, _EV_B = 0, 1, 2


@njit(error_model="numpy", _nrt=False)
def _ev_sense(s, mot_i, mot_f, prm, geo):
    """Start (or restart, after the state was moved) the held motion of state row ``s``."""
    k, i, m, qx, qy = sense_feature(s[S_X], s[S_Y], s[S_THETA], prm, geo)
    mot_i[0], mot_i[1], mot_i[2], mot_i[3], mot_i[4], mot_i[5], mot_i[6] = k, i, m, 0, k, i, m
    mot_f[0], mot_f[1], mot_f[2], mot_f[3] = qx, qy, qx, qy


@njit(error_model="numpy", _nrt=False)
def _ev_advance(s, mot_i, mot_f, n, prm, geo, lam, bk, bv, bd, sw):
    """``n`` event steps of state row ``s`` with its motion; adds its switches to ``sw``.

    With ``lam > 0`` the section crossings are counted (``bk, bv, bd`` hold at least two);
    returns (forward, backward) crossings.
    """
    x, y, th = s[S_X], s[S_Y], s[S_THETA]
    k, i, m, sg, fk, fi, fm = mot_i[0], mot_i[1], mot_i[2], mot_i[3], mot_i[4], mot_i[5], mot_i[6]
    qx, qy, fqx, fqy = mot_f[0], mot_f[1], mot_f[2], mot_f[3]
    n_f = 0
    n_b = 0
    for _ in range(n):
        (x, y, th, k, i, m, qx, qy, sg, fk, fi, fm, fqx, fqy, cnt, a, b, c) = event_step(
            x, y, th, k, i, m, qx, qy, sg, fk, fi, fm, fqx, fqy, prm, geo, lam, 0.0, bk, bv, bd, 0, 0)
        for q in range(cnt):
            if bd[0, q] == FORWARD:
                n_f += 1
            elif bd[0, q] == BACKWARD:
                n_b += 1
        sw[0] += a
        sw[1] += b
        sw[2] += c
    s[S_X], s[S_Y], s[S_THETA] = x, y, th
    mot_i[0], mot_i[1], mot_i[2], mot_i[3], mot_i[4], mot_i[5], mot_i[6] = k, i, m, sg, fk, fi, fm
    mot_f[0], mot_f[1], mot_f[2], mot_f[3] = qx, qy, fqx, fqy
    return n_f, n_b


@njit(error_model="numpy", _nrt=False, inline="always")
def _pull_back_transverse(ref, b, sep, fx, fy, ft, d0, u):
    """The transverse copy ``b`` pulled back: its separation less the component along the
    reference's field (fx, fy, ft). Returns (log(d/d0), collapsed)."""
    for q in range(N_STATE):
        sep[q] = b[q] - ref[q]
    c = (sep[S_X] * fx + sep[S_Y] * fy + sep[S_THETA] * ft) / (fx * fx + fy * fy + ft * ft)
    sep[S_X] -= c * fx
    sep[S_Y] -= c * fy
    sep[S_THETA] -= c * ft
    lb, col, _f = pull_back(ref, b, sep, d0, u)
    return lb, col


@njit(error_model="numpy", _nrt=False)
def _benettin_events(s0, prm, geo, lam, d0, u, n_renorm, n_skip, n_total, hist, out, w, mot_i, mot_f, bk, bv, bd,
                     sw, scratch):
    """:func:`_benettin` with every trajectory advanced by event-located steps.

    Each of the three trajectories carries its own held motion (``mot_i``, ``mot_f``: one
    row each); a copy moved by the renormalisation senses its feature afresh. The flow
    vector of the transverse projection is the reference's held field (the sliding motion
    while it slides). ``w`` has four state rows; ``sw`` receives the reference's located
    and unlocated switches and sliding segments (``scratch``, of the same shape, the copies').
    """
    ref = w[0]
    a = w[1]
    b = w[2]
    sep = w[3]
    _start(s0, d0, u, ref, a, b, out)
    _ev_sense(ref, mot_i[_EV_REF], mot_f[_EV_REF], prm, geo)
    _ev_sense(a, mot_i[_EV_A], mot_f[_EV_A], prm, geo)
    _ev_sense(b, mot_i[_EV_B], mot_f[_EV_B], prm, geo)
    n_f = 0
    n_b = 0
    n_col = 0
    for r in range(n_total // n_renorm):
        measured = r * n_renorm >= n_skip
        f_, b_ = _ev_advance(ref, mot_i[_EV_REF], mot_f[_EV_REF], n_renorm, prm, geo, lam, bk, bv, bd, sw)
        _ev_advance(a, mot_i[_EV_A], mot_f[_EV_A], n_renorm, prm, geo, 0.0, bk, bv, bd, scratch)
        _ev_advance(b, mot_i[_EV_B], mot_f[_EV_B], n_renorm, prm, geo, 0.0, bk, bv, bd, scratch)
        if measured:
            n_f += f_
            n_b += b_
        la, col, _f = renormalise(ref, a, sep, d0, u)
        n_col += col
        _ev_sense(a, mot_i[_EV_A], mot_f[_EV_A], prm, geo)
        mi = mot_i[_EV_REF]
        mf = mot_f[_EV_REF]
        fx, fy, ft = held_rhs(mi[0], mi[1], mi[2], mf[0], mf[1], ref[S_X], ref[S_Y], ref[S_THETA], prm, geo)
        lb, col = _pull_back_transverse(ref, b, sep, fx, fy, ft, d0, u)
        n_col += col
        _ev_sense(b, mot_i[_EV_B], mot_f[_EV_B], prm, geo)
        if measured:
            _measure(out, hist, la, lb)
    out[O_FORWARD] = n_f
    out[O_BACKWARD] = n_b
    out[O_COLLAPSE] = n_col


@njit(error_model="numpy", parallel=True)
def _benettin_events_batch(state, prm, geo, lam, d0, u, n_renorm, n_skip, n_total, out, sw):
    hist = np.empty((0, 2))
    for j in prange(state.shape[0]):
        w = np.empty((4, N_STATE))  # one set per run, not per step
        mot_i = np.empty((3, N_MOTION_I), np.int64)
        mot_f = np.empty((3, N_MOTION_F))
        bk = np.empty((1, 2), np.int64)
        bv = np.empty((1, 2, 3))
        bd = np.empty((1, 2), np.int8)
        scratch = np.zeros(N_COUNTS, np.int64)
        _benettin_events(state[j], prm[j], geo, lam, d0, u, n_renorm[j], n_skip[j], n_total[j], hist, out[j], w,
                         mot_i, mot_f, bk, bv, bd, sw[j], scratch)


# --- the bang-bang law's Filippov flow (method="events", law="bang_bang") ----------------
#
# Each trajectory is advanced by the sliding kernel's own grid step (``sliding.bang_step``)
# with its own motion (arc, law slide on s = r, or ray slide). A copy moved by the
# renormalisation senses its motion afresh while the reference flies; while the reference
# slides, the copy takes the reference's sliding motion and its heading is turned onto the
# reference's level of the sliding surface (the way a perturbed robot returns to a Filippov
# surface: along e_θ, the projection the spectrum's saltation applies). Why not sense afresh
# there: the slide keeps the level of h it entered on (about 2e-6 off r after a long slide
# on the sine wall), so a fresh copy would fly back onto h = 0, a jump of |h|/d0 that is no
# separation of the flow; and a copy left off the reference's level keeps that offset (the
# sliding field keeps every level), a neutral direction that is not the flow's either.

@njit(error_model="numpy", _nrt=False)
def _sl_level(x, y, th, mi, mf, prm, geo):
    """The sliding surface's function at (x, y, θ): the held reading (law slide; its level
    c_F − r up to the constant r) or q's bearing − θ (ray slide)."""
    if mi[M_MODE] == LAW_SLIDE:
        return held_reading(mi[M_K], mi[M_I], mi[M_M], mf[F_QX], mf[F_QY], x, y, th, prm, geo)
    return math.atan2(mf[F_QY] - y, mf[F_QX] - x) - th


@njit(error_model="numpy", _nrt=False)
def _sl_off(x, y, th, target, mi, mf, prm, geo):
    """The level at (x, y, θ) less ``target`` (a bearing difference wrapped into (−π, π])."""
    d = _sl_level(x, y, th, mi, mf, prm, geo) - target
    if mi[M_MODE] == RAY_SLIDE:
        d -= 2.0 * math.pi * math.floor(d / (2.0 * math.pi) + 0.5)
    return d


@njit(error_model="numpy", _nrt=False)
def _sl_restart(ref, mi_r, mf_r, c, mi_c, mf_c, prm, geo):
    """The motion of copy ``c`` after it was moved: sensed afresh while the reference flies,
    the reference's slide (heading turned onto its level by secant steps in θ) while it slides."""
    if mi_r[M_MODE] == FREE:
        start_motion(c[S_X], c[S_Y], c[S_THETA], prm, geo, mi_c, mf_c)
        return
    for q in range(N_MOT_I):
        mi_c[q] = mi_r[q]
    for q in range(N_MOT_F):
        mf_c[q] = mf_r[q]
    target = _sl_level(ref[S_X], ref[S_Y], ref[S_THETA], mi_r, mf_r, prm, geo)
    th0 = c[S_THETA]
    f0 = _sl_off(c[S_X], c[S_Y], th0, target, mi_c, mf_c, prm, geo)
    th1 = th0 + 1e-7
    for _ in range(30):
        f1 = _sl_off(c[S_X], c[S_Y], th1, target, mi_c, mf_c, prm, geo)
        if f1 == 0.0 or f1 == f0:
            break
        th0, th1, f0 = th1, th1 - f1 * (th1 - th0) / (f1 - f0), f1
    c[S_THETA] = th1


@njit(error_model="numpy", _nrt=False)
def _sl_advance(s, mi, mf, n, prm, geo, lam, bk, bv, bd, ci, cf, rec):
    """``n`` sliding-kernel steps of state row ``s`` with its motion (counts into ``ci``, ``cf``).

    With ``lam > 0`` the section crossings are counted (``bk, bv, bd`` hold at least two);
    returns (forward, backward) crossings.
    """
    x, y, th = s[S_X], s[S_Y], s[S_THETA]
    n_f = 0
    n_b = 0
    for _ in range(n):
        x, y, th, cnt, _r = bang_step(x, y, th, mi, mf, prm, geo, lam, 0.0, bk, bv, bd, 0, 0, ci, cf, rec)
        for q in range(cnt):
            if bd[0, q] == FORWARD:
                n_f += 1
            elif bd[0, q] == BACKWARD:
                n_b += 1
    s[S_X], s[S_Y], s[S_THETA] = x, y, th
    return n_f, n_b


@njit(error_model="numpy", _nrt=False)
def _benettin_sliding(s0, prm, geo, lam, d0, u, n_renorm, n_skip, n_total, hist, out, w, mot_i, mot_f, bk, bv, bd,
                      ci, cf, scratch_i, scratch_f, rec):
    """:func:`_benettin_events` for the bang-bang law's Filippov flow (see above).

    ``mot_i``, ``mot_f`` hold three motions (reference, flow copy, transverse copy);
    ``ci``, ``cf`` receive the reference's counts (``sliding.bang_step``'s), ``scratch_i``,
    ``scratch_f`` the copies'; ``rec`` is an empty piece record. The transverse projection
    removes the reference's held field (the sliding field while it slides).
    """
    ref = w[0]
    a = w[1]
    b = w[2]
    sep = w[3]
    _start(s0, d0, u, ref, a, b, out)
    ci[2] += start_motion(ref[S_X], ref[S_Y], ref[S_THETA], prm, geo, mot_i[_EV_REF], mot_f[_EV_REF])
    start_motion(a[S_X], a[S_Y], a[S_THETA], prm, geo, mot_i[_EV_A], mot_f[_EV_A])
    start_motion(b[S_X], b[S_Y], b[S_THETA], prm, geo, mot_i[_EV_B], mot_f[_EV_B])
    v = prm[P_V]
    n_f = 0
    n_b = 0
    n_col = 0
    for r in range(n_total // n_renorm):
        measured = r * n_renorm >= n_skip
        mi = mot_i[_EV_REF]
        mf = mot_f[_EV_REF]
        f_, b_ = _sl_advance(ref, mi, mf, n_renorm, prm, geo, lam, bk, bv, bd, ci, cf, rec)
        _sl_advance(a, mot_i[_EV_A], mot_f[_EV_A], n_renorm, prm, geo, 0.0, bk, bv, bd, scratch_i, scratch_f, rec)
        _sl_advance(b, mot_i[_EV_B], mot_f[_EV_B], n_renorm, prm, geo, 0.0, bk, bv, bd, scratch_i, scratch_f, rec)
        if measured:
            n_f += f_
            n_b += b_
        la, col, _f = renormalise(ref, a, sep, d0, u)
        n_col += col
        _sl_restart(ref, mi, mf, a, mot_i[_EV_A], mot_f[_EV_A], prm, geo)
        fx = v * math.cos(ref[S_THETA])
        fy = v * math.sin(ref[S_THETA])
        ft = motion_rate(mi[M_MODE], mi[M_SIG], mi[M_K], mi[M_I], mi[M_M], mf[F_QX], mf[F_QY], ref[S_X], ref[S_Y],
                         ref[S_THETA], prm, geo)
        lb, col = _pull_back_transverse(ref, b, sep, fx, fy, ft, d0, u)
        n_col += col
        _sl_restart(ref, mi, mf, b, mot_i[_EV_B], mot_f[_EV_B], prm, geo)
        if measured:
            _measure(out, hist, la, lb)
    out[O_FORWARD] = n_f
    out[O_BACKWARD] = n_b
    out[O_COLLAPSE] = n_col


def _sliding_work(ci, cf):
    """One run's buffers for :func:`_benettin_sliding` after ``w``: motions, section buffers,
    the reference's counts ``ci``, ``cf`` as given, the copies', an empty piece record."""
    return (np.zeros((3, N_MOT_I), np.int64), np.zeros((3, N_MOT_F)), np.empty((1, 2), np.int64),
            np.empty((1, 2, 3)), np.empty((1, 2), np.int8), ci, cf, np.zeros(N_SCOUNT_I, np.int64),
            np.zeros(N_SCOUNT_F), np.empty((0, N_REC)))


@njit(error_model="numpy", parallel=True)
def _benettin_sliding_batch(state, prm, geo, lam, d0, u, n_renorm, n_skip, n_total, out, ci, cf):
    hist = np.empty((0, 2))
    for j in prange(state.shape[0]):
        w = np.empty((4, N_STATE))  # one set per run, not per step
        mot_i = np.zeros((3, N_MOT_I), np.int64)
        mot_f = np.zeros((3, N_MOT_F))
        bk = np.empty((1, 2), np.int64)
        bv = np.empty((1, 2, 3))
        bd = np.empty((1, 2), np.int8)
        si = np.zeros(N_SCOUNT_I, np.int64)
        sf = np.zeros(N_SCOUNT_F)
        rec = np.empty((0, N_REC))
        _benettin_sliding(state[j], prm[j], geo, lam, d0, u, n_renorm[j], n_skip[j], n_total[j], hist, out[j], w,
                          mot_i, mot_f, bk, bv, bd, ci[j], cf[j], si, sf, rec)


@njit(_nrt=False)
def _next_forward_crossing(y, th, prm, geo, lam, max_steps, w):
    """From (0, y, θ), RK4 until the first forward crossing of any line x = kλ.

    Returns ``(y, θ, t, ok)`` at the crossing, interpolated as MODEL.md's section (θ not
    wrapped: it continues the start's θ); ``ok`` is False when none came in ``max_steps``.
    ``w`` is (MAP_WORK, N_STATE).
    """
    dt = prm[P_DT]
    s = w[RK4_WORK]
    s1 = w[RK4_WORK + 1]
    for i in range(N_STATE):
        s[i] = 0.0
    s[S_Y] = y
    s[S_THETA] = th
    c0 = section_cell(s[S_X], lam)
    for n in range(max_steps):
        rk4_step(s, s1, prm, geo, w)
        c1 = section_cell(s1[S_X], lam)
        _k, d, f = crossing(s[S_X], s1[S_X], c0, c1, lam)
        if d == FORWARD:
            return s[S_Y] + f * (s1[S_Y] - s[S_Y]), s[S_THETA] + f * (s1[S_THETA] - s[S_THETA]), (n + f) * dt, True
        s, s1 = s1, s
        c0 = c1
    return math.nan, math.nan, max_steps * dt, False


@njit(error_model="numpy", _nrt=False)
def _next_forward_crossing_events(y, th, prm, geo, lam, max_steps, bk, bv, bd):
    """:func:`_next_forward_crossing` with event-located steps: the crossing is the one the
    events method locates on its own sub-step map (θ continued from the start's, not
    wrapped). ``bk, bv, bd`` are section buffers of one row holding at least two."""
    dt = prm[P_DT]
    x = 0.0
    k, i, m, qx, qy = sense_feature(x, y, th, prm, geo)
    sg, fk, fi, fm, fqx, fqy = 0, k, i, m, qx, qy
    for n in range(max_steps):
        (x, y, th, k, i, m, qx, qy, sg, fk, fi, fm, fqx, fqy, cnt, _a, _b, _c) = event_step(
            x, y, th, k, i, m, qx, qy, sg, fk, fi, fm, fqx, fqy, prm, geo, lam, n * dt, bk, bv, bd, 0, 0)
        for q in range(cnt):
            if bd[0, q] == FORWARD:
                tc = bv[0, q, 2]
                d = tc - th
                return bv[0, q, 1], th + (d - 2.0 * math.pi * math.floor(d / (2.0 * math.pi) + 0.5)), bv[0, q, 0], True
    return math.nan, math.nan, max_steps * dt, False


@njit(error_model="numpy", _nrt=False)
def _next_forward_crossing_sliding(y, th, prm, geo, lam, max_steps, mi, mf, ci, cf, bk, bv, bd, rec):
    """:func:`_next_forward_crossing_events` for the bang-bang law's Filippov flow: from
    (0, y, θ) with the motion sensed there (``sliding.start_motion``), the sliding kernel's
    steps until the first forward crossing it locates (θ continued, not wrapped)."""
    dt = prm[P_DT]
    x = 0.0
    start_motion(x, y, th, prm, geo, mi, mf)
    for n in range(max_steps):
        x, y, th, cnt, _r = bang_step(x, y, th, mi, mf, prm, geo, lam, n * dt, bk, bv, bd, 0, 0, ci, cf, rec)
        for q in range(cnt):
            if bd[0, q] == FORWARD:
                tc = bv[0, q, 2]
                d = tc - th
                return bv[0, q, 1], th + (d - 2.0 * math.pi * math.floor(d / (2.0 * math.pi) + 0.5)), bv[0, q, 0], True
    return math.nan, math.nan, max_steps * dt, False


# --- the flow ----------------------------------------------------------------------------


@dataclass(frozen=True)
class LyapunovResult:
    """Largest Lyapunov exponents of one run (see :func:`lyapunov_exponent`).

    flow : largest exponent of the flow, per unit time.
    transverse : largest exponent transverse to the flow, per unit time.
    map : the section map's exponent, per crossing (transverse sum / crossings).
    time : measured time (after the transient); intervals : renormalisations in it.
    crossings_forward, crossings_backward : section crossings of the reference in it.
    collapsed : renormalisations at which a separation vanished (the copy was re-seeded).
    d0, renorm, transient, steps : the method's settings as used (renorm in whole steps · Δt).
    history : (intervals, 2) log(d/d0) of every measured interval (full, transverse), or None.
    """

    flow: float
    transverse: float
    map: float
    time: float
    intervals: int
    crossings_forward: int
    crossings_backward: int
    collapsed: int
    d0: float
    renorm: float
    transient: float
    steps: int
    history: np.ndarray | None = None

    def running(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(t, flow, transverse)``: the estimates after each measured interval (needs ``history``)."""
        if self.history is None:
            raise ParameterError("this result has no history: call lyapunov_exponent(..., history=True)")
        t = self.renorm * np.arange(1, self.history.shape[0] + 1)
        return t, np.cumsum(self.history[:, 0]) / t, np.cumsum(self.history[:, 1]) / t


def method_steps(dt: float, steps: int, *, renorm=config.LYAP_RENORM, transient=TRANSIENT) -> tuple[int, int]:
    """``(n_renorm, n_skip)`` in RK4 steps for a run of ``steps`` steps, validated.

    ``renorm`` (time) is rounded to whole steps, at least one; ``n_skip`` is the transient
    fraction of the run. Refuses a run too short to leave a measured interval.
    """
    n_renorm, n_skip, _ = interval_steps(dt, steps, renorm=renorm, transient=transient)
    return n_renorm, n_skip


def _perturbation(perturbation) -> np.ndarray:
    """The first perturbation, normalised, as a state row (zero in any state beyond x, y, θ)."""
    u = np.asarray(config.LYAP_PERTURBATION if perturbation is None else perturbation, dtype=np.float64)
    if u.shape != (3,) or not np.isfinite(u).all() or not np.linalg.norm(u) > 0:
        raise ParameterError(f"perturbation must be three finite numbers, not all zero, got {perturbation!r}")
    row = np.zeros(N_STATE)
    row[[S_X, S_Y, S_THETA]] = u / np.linalg.norm(u)
    return row


def _exponents(out: np.ndarray, n_renorm: np.ndarray, dt: np.ndarray) -> dict[str, np.ndarray]:
    time = out[:, O_INTERVALS] * n_renorm * dt
    n_f, n_b = out[:, O_FORWARD], out[:, O_BACKWARD]
    main = np.where(n_f >= n_b, n_f, n_b)
    with np.errstate(invalid="ignore", divide="ignore"):
        return {
            "flow": out[:, O_FLOW] / time,
            "transverse": out[:, O_TRANS] / time,
            "map": np.where(main > 0, out[:, O_TRANS] / np.maximum(main, 1), np.nan),
            "time": time,
        }


def run_benettin(wall, runs: dict, steps: np.ndarray, *, law="linear", section_period=None,
                 d0=None, renorm=config.LYAP_RENORM, transient=TRANSIENT, perturbation=None,
                 method: str = "rk4", run_keys=None) -> dict:
    """The batch kernel on validated flat runs (as ``integrate.batch_runs`` returns them).

    Returns ``{"flow", "transverse", "map", "time", "intervals", "crossings_forward",
    "crossings_backward", "collapsed", "renorm"}``, one value per run; with
    ``method="events"`` (every trajectory event-located, docs/flow.md) also ``switches``,
    ``unlocated_switches``, ``sliding_segments`` of each reference trajectory (under
    ``bang_bang``, the Filippov kernel's located and unlocated switches and slide entries). ``law`` may be
    anything :func:`wallchaos.model.brain.get_brain` resolves; under a controller
    ``run_keys`` are the runs' noise keys (default 0, 1, ...) and a run whose reference
    becomes non-finite gives NaN. ``d0`` None is the method's (:func:`default_d0`).
    """
    method = check_method(method, law)
    wall = get_wall(wall)
    d0 = resolve_d0(d0, method)
    u = _perturbation(perturbation)
    lam = resolve_section_period(wall, section_period)
    steps = np.asarray(steps, np.int64)
    dts = runs["dt"]
    n_renorm = np.empty(steps.size, np.int64)
    n_skip = np.empty(steps.size, np.int64)
    for j in range(steps.size):
        n_renorm[j], n_skip[j] = method_steps(float(dts[j]), int(steps[j]), renorm=renorm, transient=transient)
    brain = get_brain(law)
    prm = brain.param_rows(runs)
    geo = tuple(wall.geometry(max(float(runs["R"].max()), brain.max_range())))
    state = brain.state_rows(runs)
    out = np.zeros((steps.size, N_OUT))
    sw = np.zeros((steps.size, N_COUNTS), np.int64)
    filippov = method == "events" and is_filippov(brain)
    if filippov:
        ci = np.zeros((steps.size, N_SCOUNT_I), np.int64)
        _benettin_sliding_batch(state, prm, geo, lam, d0, u, n_renorm, n_skip, steps, out, ci,
                                np.zeros((steps.size, N_SCOUNT_F)))
        sw[:] = ci[:, :N_COUNTS]
    elif method == "events":
        _benettin_events_batch(state, prm, geo, lam, d0, u, n_renorm, n_skip, steps, out, sw)
    elif brain.controlled:
        keys = np.arange(steps.size) if run_keys is None else np.asarray(run_keys, np.int64)
        with quiet():
            _benettin_batch(state, prm, geo, lam, d0, _widen(u, state.shape[1]), n_renorm, n_skip, steps, out,
                            brain.kernel(), _copies(brain, state, prm, geo, keys))
    else:
        _benettin_batch(state, prm, geo, lam, d0, u, n_renorm, n_skip, steps, out)
    res = _exponents(out, n_renorm, dts)
    if method == "events":
        res.update(switches=sw[:, 0], unlocated_switches=sw[:, 1], sliding_segments=sw[:, 2])
    res.update(intervals=out[:, O_INTERVALS].astype(np.int64), crossings_forward=out[:, O_FORWARD].astype(np.int64),
               crossings_backward=out[:, O_BACKWARD].astype(np.int64), collapsed=out[:, O_COLLAPSE].astype(np.int64),
               renorm=n_renorm * dts)
    return res


def _widen(u: np.ndarray, width: int) -> np.ndarray:
    """The perturbation in (x, y, θ), with zeros for a controller's memory."""
    out = np.zeros(width)
    out[:N_STATE] = u
    return out


def _copies(brain, state, prm, geo, keys):
    """The three copies' controller work per run (all primed at the run's initial state; the
    controller probed there once, refused when it returns a non-finite ω)."""
    w, reps, keys = probe_runs(brain, state, prm, geo, keys)
    return (np.ascontiguousarray(np.repeat(w[:, None], 3, axis=1)),
            np.ascontiguousarray(np.repeat(reps[:, None], 3, axis=1)),
            np.ascontiguousarray(np.repeat(keys[:, None], 3, axis=1)))


def lyapunov_exponent(wall="square", *, phi, x0: float = DEFAULTS["x0"], y0: float = DEFAULTS["y0"],
                      theta0: float = DEFAULTS["theta0"], v: float = DEFAULTS["v"], alpha: float = DEFAULTS["alpha"],
                      R: float = DEFAULTS["R"], r: float = DEFAULTS["r"], dt: float = DEFAULTS["dt"],
                      steps: int | None = None, t_max: float | None = T_MAX, law="linear",
                      transient: float = TRANSIENT, d0: float | None = None, renorm: float = config.LYAP_RENORM,
                      perturbation=None, section_period: float | None = None,
                      history: bool = False, method: str = "rk4", law_params: dict | None = None, sensors=None,
                      seed: int | None = None) -> LyapunovResult:
    """Largest Lyapunov exponents of one run by the two-trajectory method (see the module).

    Parameters
    ----------
    wall, phi, x0, y0, theta0, v, alpha, R, r, dt, law
        The run, as in :func:`wallchaos.simulate` (defaults 0, −2, 0, 1, 1, 4, 3, 0.1, "linear").
    steps : int, optional
        RK4 steps of the whole run (transient included); give this or ``t_max``.
    t_max : float, default 3000
        Length of the run in time units, when ``steps`` is not given.
    transient : float, default 0.3
        Fraction of the run discarded before the sums start, in [0, 1); the copies are
        renormalised during it too, so that the separation has turned towards the most
        unstable direction when measuring begins.
    d0 : float, optional
        Initial and renormalised separation (state units: length and radians), in (0, 1);
        default 1e-8 with the fixed step, 1e-4 with ``method="events"`` (:func:`default_d0`:
        from smaller ones the event steps' non-smooth errors kick the copies apart).
    renorm : float, default 1.0
        Time between renormalisations, rounded to whole RK4 steps (at least one).
    perturbation : 3 floats, optional
        First perturbation in (x, y, θ), default (1, 1, 1)/√3.
    section_period : float, optional
        Spacing λ of the section lines for the crossing counts (default the wall's period).
    history : bool, default False
        Also return every measured interval's log(d/d0).
    method : {"rk4", "events"}, default "rk4"
        Integrate the reference and both copies with MODEL.md's fixed step or with the
        event-located method (docs/flow.md); under ``law="bang_bang"`` that is the
        Filippov flow's kernel, whose copies slide with a sliding reference.

    Returns
    -------
    LyapunovResult
        ``flow`` and ``transverse`` per unit time, ``map`` per section crossing (forward
        crossings, or backward ones for a robot that drives backwards; NaN with none).
    """
    wall = get_wall(wall)
    steps, t_max = run_length(steps, t_max)
    p = run_params(phi=phi, v=v, alpha=alpha, R=R, r=r, dt=dt)
    n = resolve_steps(p.dt, steps, t_max)
    x0, y0, theta0 = (check_finite(k, val) for k, val in (("x0", x0), ("y0", y0), ("theta0", theta0)))
    d0 = resolve_d0(d0, method)
    u = _perturbation(perturbation)
    n_renorm, n_skip = method_steps(p.dt, n, renorm=renorm, transient=transient)
    lam = resolve_section_period(wall, section_period)
    runs = batch_runs(phi=p.phi, x0=x0, y0=y0, theta0=theta0, v=p.v, alpha=p.alpha, R=p.R, r=p.r, dt=p.dt)
    brain = get_brain(law, law_params=law_params, sensors=sensors, seed=seed)
    method = check_method(method, brain)
    prm = brain.param_rows(runs)[0]
    n_meas = n // n_renorm - (-(-n_skip // n_renorm))
    hist = np.zeros((n_meas if history else 0, 2))
    out = np.zeros(N_OUT)
    state = brain.state_rows(runs)
    geo = tuple(wall.geometry(max(p.R, brain.max_range())))
    if brain.controlled:
        cws = _copies(brain, state, prm[None, :], geo, np.zeros(1, np.int64))
        with quiet():
            _benettin(state[0], prm, geo, lam, d0, _widen(u, state.shape[1]), n_renorm, n_skip, n, hist, out,
                      np.empty((BENETTIN_WORK, state.shape[1])), brain.kernel(), (cws[0][0], cws[1][0], cws[2][0]))
    elif method == "events" and is_filippov(brain):
        _benettin_sliding(state_rows(runs)[0], prm, geo, lam, d0, u, n_renorm, n_skip, n, hist, out,
                          np.empty((4, N_STATE)), *_sliding_work(np.zeros(N_SCOUNT_I, np.int64), np.zeros(N_SCOUNT_F)))
    elif method == "events":
        _benettin_events(state_rows(runs)[0], prm, geo, lam, d0, u, n_renorm, n_skip, n, hist, out,
                         np.empty((4, N_STATE)), np.empty((3, N_MOTION_I), np.int64), np.empty((3, N_MOTION_F)),
                         np.empty((1, 2), np.int64), np.empty((1, 2, 3)), np.empty((1, 2), np.int8),
                         np.zeros(N_COUNTS, np.int64), np.zeros(N_COUNTS, np.int64))
    else:
        _benettin(state_rows(runs)[0], prm, geo, lam, d0, u, n_renorm, n_skip, n, hist, out,
                  np.empty((BENETTIN_WORK, N_STATE)))
    ex = _exponents(out[None, :], np.array([n_renorm]), np.array([p.dt]))
    return LyapunovResult(
        flow=float(ex["flow"][0]), transverse=float(ex["transverse"][0]), map=float(ex["map"][0]),
        time=float(ex["time"][0]), intervals=int(out[O_INTERVALS]), crossings_forward=int(out[O_FORWARD]),
        crossings_backward=int(out[O_BACKWARD]), collapsed=int(out[O_COLLAPSE]), d0=d0,
        renorm=n_renorm * p.dt, transient=float(transient), steps=n, history=hist if history else None)


def batch_lyapunov(wall="square", *, phi, x0=DEFAULTS["x0"], y0=DEFAULTS["y0"], theta0=DEFAULTS["theta0"],
                   v=DEFAULTS["v"], alpha=DEFAULTS["alpha"], R=DEFAULTS["R"], r=DEFAULTS["r"], dt=DEFAULTS["dt"],
                   steps=None, t_max=T_MAX, law="linear", outer: bool = False, transient: float = TRANSIENT,
                   d0: float | None = None, renorm: float = config.LYAP_RENORM, perturbation=None,
                   section_period=None, method: str = "rk4", law_params: dict | None = None, sensors=None,
                   seed: int | None = None) -> xr.Dataset:
    """:func:`lyapunov_exponent` for many runs at once, on all cores.

    Run parameters may be arrays, broadcast together (or combined as an outer product with
    ``outer=True``), as in :func:`wallchaos.batch_section`; the method's parameters are one
    value for the batch. Returns a Dataset on dimension ``run`` with the run parameters and
    ``lyapunov`` (flow), ``lyapunov_transverse``, ``lyapunov_map``, ``time``, ``intervals``,
    ``crossings_forward``, ``crossings_backward``, ``collapsed``. ``method`` is the
    integration method ("rk4", or "events": then also each run's ``switches``,
    ``unlocated_switches``, ``sliding_segments``); ``d0`` None is the method's (1e-8, or
    1e-4 with events: :func:`default_d0`).
    """
    wall = get_wall(wall)
    steps, t_max = run_length(steps, t_max)
    runs = batch_runs(phi=phi, x0=x0, y0=y0, theta0=theta0, v=v, alpha=alpha, R=R, r=r, dt=dt, outer=outer)
    n_steps = np.array([resolve_steps(d, steps, t_max) for d in runs["dt"]], np.int64)
    brain = get_brain(law, law_params=law_params, sensors=sensors, seed=seed)
    d0 = resolve_d0(d0, check_method(method, brain))
    res = run_benettin(wall, runs, n_steps, law=brain, section_period=section_period, d0=d0, renorm=renorm,
                       transient=transient, perturbation=perturbation, method=method)
    data = {k: ("run", val) for k, val in runs.items()}
    data.update({k: ("run", res[k]) for k in ("switches", "unlocated_switches", "sliding_segments") if k in res})
    data.update(steps=("run", n_steps), lyapunov=("run", res["flow"]),
                lyapunov_transverse=("run", res["transverse"]), lyapunov_map=("run", res["map"]),
                time=("run", res["time"]), intervals=("run", res["intervals"]),
                crossings_forward=("run", res["crossings_forward"]),
                crossings_backward=("run", res["crossings_backward"]), collapsed=("run", res["collapsed"]))
    ds = xr.Dataset(data, attrs={"method": check_method(method, brain), "integrator": METHODS[method],
                                 "lyapunov_method": "two-trajectory (Benettin) with renormalisation", "d0": d0,
                                 "renorm": float(renorm), "transient": float(transient), **wall.describe(),
                                 **brain.describe()})
    return label(ds)


def lyapunov_settings(wall="square", *, phi, d0=(1e-10, 1e-9, 1e-8, 1e-7, 1e-6), renorm=(0.1, 0.5, 1.0, 2.0, 5.0),
                      **run) -> xr.Dataset:
    """The same run's exponents for every method setting: does the estimate depend on them?

    ``d0`` and ``renorm`` are the values tried (defaults 1e-10 … 1e-6 and 0.1 … 5 time
    units); ``run`` holds the keywords of :func:`lyapunov_exponent` (y0, t_max, transient …).
    Returns a Dataset on (``d0``, ``renorm``) with ``lyapunov``, ``lyapunov_transverse``
    and ``lyapunov_map``, and the spread of each (max − min) in the attributes.
    """
    d0s = np.array([resolve_d0(d, "rk4") for d in np.atleast_1d(d0)], dtype=np.float64)
    taus = np.array([check_positive("renorm", t) for t in np.atleast_1d(renorm)], dtype=np.float64)
    out = {k: np.empty((d0s.size, taus.size)) for k in ("lyapunov", "lyapunov_transverse", "lyapunov_map")}
    for i, d in enumerate(d0s):
        for j, t in enumerate(taus):
            res = lyapunov_exponent(wall, phi=phi, d0=float(d), renorm=float(t), **run)
            out["lyapunov"][i, j], out["lyapunov_transverse"][i, j], out["lyapunov_map"][i, j] = \
                res.flow, res.transverse, res.map
    ds = xr.Dataset({k: (("d0", "renorm"), v) for k, v in out.items()}, coords={"d0": d0s, "renorm": taus},
                    attrs={"phi": parse_phi(phi), **get_wall(wall).describe()})
    for k, v in out.items():
        ds.attrs[f"{k}_spread"] = float(np.nanmax(v) - np.nanmin(v))
    return label(ds)


# --- the section map ---------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class SectionMap:
    """The Poincaré map of the section x = kλ as a map of (y, θ): P(y, θ) = (y', θ').

    An iterate starts the robot at (0, y, θ) -- on the line x = 0, every line being the
    same for a periodic wall -- and integrates with the model's RK4 until the first
    forward crossing of any line, read as MODEL.md's section (linear interpolation; with
    ``method="events"``, event-located steps and the crossing located on them; under
    ``bang_bang`` the Filippov flow's, its motion sensed afresh at every start). The
    step grid restarts at every iterate, so this map has no hidden step phase; it differs
    from one long run's section by the interpolation error, O(Δt²).

    Calling it returns ``(point, time)``: the next (y, θ) (θ continuing the input's, not
    wrapped) and the return time; NaN when no forward crossing came within ``max_steps``.
    Build it with :func:`section_map`.
    """

    prm: np.ndarray
    geo: tuple
    period: float
    max_steps: int
    method: str = "rk4"
    filippov: bool = False   # events on the Filippov-sliding kernel (integrate.rk4.is_filippov)

    def __call__(self, point):
        y, th = (float(q) for q in point)
        if self.filippov:
            y1, th1, t, ok = _next_forward_crossing_sliding(
                y, th, self.prm, self.geo, self.period, self.max_steps, np.zeros(N_MOT_I, np.int64),
                np.zeros(N_MOT_F), np.zeros(N_SCOUNT_I, np.int64), np.zeros(N_SCOUNT_F),
                np.empty((1, 2), np.int64), np.empty((1, 2, 3)), np.empty((1, 2), np.int8), np.empty((0, N_REC)))
        elif self.method == "events":
            y1, th1, t, ok = _next_forward_crossing_events(y, th, self.prm, self.geo, self.period, self.max_steps,
                                                           np.empty((1, 2), np.int64), np.empty((1, 2, 3)),
                                                           np.empty((1, 2), np.int8))
        else:
            y1, th1, t, ok = _next_forward_crossing(y, th, self.prm, self.geo, self.period, self.max_steps,
                                                    np.empty((MAP_WORK, N_STATE)))
        return np.array([y1, th1]), t


def section_map(wall="square", *, phi, v: float = DEFAULTS["v"], alpha: float = DEFAULTS["alpha"],
                R: float = DEFAULTS["R"], r: float = DEFAULTS["r"], dt: float = DEFAULTS["dt"], law="linear",
                max_steps: int = config.SECTION_MAP_MAX_STEPS, method: str = "rk4") -> SectionMap:
    """The section map of a periodic wall for one robot (see :class:`SectionMap`).

    Parameters are those of :func:`wallchaos.simulate` (``method`` included); ``max_steps``
    (default 100 000) bounds the steps of one iterate.
    """
    method = check_method(method, law)
    wall = get_wall(wall)
    if wall.period is None:
        raise ParameterError(f"wall '{wall.name}' is not periodic: the section map needs a periodic wall")
    p = run_params(phi=phi, v=v, alpha=alpha, R=R, r=r, dt=dt)
    runs = batch_runs(phi=p.phi, v=p.v, alpha=p.alpha, R=p.R, r=p.r, dt=p.dt)
    if get_brain(law).controlled:
        raise ParameterError(f"section_map is the map (y, θ) -> (y, θ) of a built-in law with MODEL.md's sensor; "
                             f"{get_brain(law).where()} is not supported here (use batch_section, or "
                             "lyapunov_exponent for its exponents)")
    return SectionMap(param_rows(runs, get_law(get_brain(law).law).number)[0], tuple(wall.geometry(p.R)),
                      float(wall.period), check_steps("max_steps", max_steps), method,
                      method == "events" and is_filippov(law))


@dataclass(frozen=True)
class MapLyapunovResult:
    """Largest Lyapunov exponent of a map (see :func:`map_lyapunov`).

    exponent : per iterate. per_time : per unit of the iterates' durations (NaN when the
    map reports none). iterations : measured iterates. time : their total duration.
    left_at : iterate at which the map returned a non-finite point (None if it never did;
    the exponent is then NaN). history : log(d/d0) of every measured iterate.
    """

    exponent: float
    per_time: float
    iterations: int
    time: float
    d0: float
    left_at: int | None
    history: np.ndarray


def map_lyapunov(f, u0, *, n: int = 2000, transient: float = TRANSIENT, d0: float = config.LYAP_D0,
                 perturbation=None) -> MapLyapunovResult:
    """Largest Lyapunov exponent of a map u ↦ f(u) by the two-trajectory method.

    The same method as for the flow, on iterates: the reference u and a copy at u + d0·e
    are mapped, the separation d measured, log(d/d0) accumulated and the copy pulled back
    to distance d0 -- every iterate. Works for any map, smooth or not (the logistic map,
    :class:`SectionMap`).

    Parameters
    ----------
    f : callable
        ``f(u)`` returns the next point (array_like of the same length), or a pair
        ``(next point, duration)`` whose durations are summed for ``per_time``.
    u0 : array_like or float
        Starting point.
    n : int, default 2000
        Iterates in all, transient included.
    transient : float, default 0.3
        Fraction of the iterates discarded before the sum starts, in [0, 1).
    d0 : float, default 1e-8
        Separation, in (0, 1).
    perturbation : array_like, optional
        First perturbation (default all ones, normalised).
    """
    n = check_steps("n", n)
    transient = check_range("transient", transient, 0.0, 1.0, lo_open=False, hi_open=True)
    d0 = resolve_d0(d0, "rk4")
    u = np.atleast_1d(np.asarray(u0, dtype=np.float64)).copy()
    if u.ndim != 1 or not np.isfinite(u).all():
        raise ParameterError(f"u0 must be a finite point, got {u0!r}")
    e = np.ones_like(u) if perturbation is None else np.atleast_1d(np.asarray(perturbation, dtype=np.float64))
    if e.shape != u.shape or not np.isfinite(e).all() or not np.linalg.norm(e) > 0:
        raise ParameterError(f"perturbation must be a finite, non-zero vector like u0, got {perturbation!r}")
    e = e / np.linalg.norm(e)
    skip = transient_drop(n, transient)
    if skip >= n:
        raise ParameterError(f"n = {n} with transient = {transient:g} leaves no iterate to measure")
    w = u + d0 * e
    logs = np.zeros(n - skip)
    total_t = 0.0
    timed = True
    left = None
    for i in range(n):
        fu, tu = _apply(f, u)
        fw, _ = _apply(f, w)
        if not (np.isfinite(fu).all() and np.isfinite(fw).all()):
            left = i
            break
        sep = fw - fu
        d = float(np.linalg.norm(sep))
        if i >= skip:
            logs[i - skip] = math.log(d / d0) if d > 0 else -math.inf
            if tu is None:
                timed = False
            else:
                total_t += tu
        u = fu
        w = fu + sep * (d0 / d) if d > 0 else fu + d0 * e
    m = n - skip
    if left is not None:
        return MapLyapunovResult(math.nan, math.nan, max(0, left - skip), total_t, d0, left, logs[:max(0, left - skip)])
    total = float(logs.sum())
    per_time = total / total_t if timed and total_t > 0 else math.nan
    return MapLyapunovResult(total / m, per_time, m, total_t if timed else math.nan, d0, None, logs)


def _apply(f, u):
    res = f(u)
    if isinstance(res, tuple) and len(res) == 2:
        return np.atleast_1d(np.asarray(res[0], dtype=np.float64)), float(res[1])
    return np.atleast_1d(np.asarray(res, dtype=np.float64)), None


def section_map_lyapunov(wall="square", *, phi, y0: float = DEFAULTS["y0"], theta0: float = DEFAULTS["theta0"],
                         v: float = DEFAULTS["v"], alpha: float = DEFAULTS["alpha"], R: float = DEFAULTS["R"],
                         r: float = DEFAULTS["r"], dt: float = DEFAULTS["dt"], law="linear", n: int = 1000,
                         transient: float = TRANSIENT, d0: float | None = None,
                         max_steps: int = config.SECTION_MAP_MAX_STEPS, method: str = "rk4") -> MapLyapunovResult:
    """The section map's largest exponent, by :func:`map_lyapunov` on :func:`section_map`.

    Starts at the section point (y0, θ0) on x = 0 and iterates ``n`` times (default 1000,
    the first ``transient`` fraction discarded). ``exponent`` is per crossing,
    ``per_time`` per unit time (divided by the mean return time) for comparison with the
    flow's exponent. NaN, with ``left_at`` set, when the robot stops crossing forwards.
    ``d0`` None is the method's (:func:`default_d0`).
    """
    y0, theta0 = check_finite("y0", y0), check_finite("theta0", theta0)
    m = section_map(wall, phi=phi, v=v, alpha=alpha, R=R, r=r, dt=dt, law=law, max_steps=max_steps, method=method)
    return map_lyapunov(m, [y0, theta0], n=n, transient=transient, d0=resolve_d0(d0, m.method),
                        perturbation=[1.0, 1.0])
