"""The Lyapunov spectrum of the event-located flow from its variational equations.

Between switches the flow is smooth (the held feature F's field f_F), so a tangent vector
obeys dδ/dt = J_F δ with J_F = ∂f_F/∂z (here by central differences of the held field,
:func:`wallchaos.model.switching.held_rhs`, integrated with the same RK4 as the state). At a
switch F → G located on its switching function h (:func:`~wallchaos.model.switching.switching`,
zero at the switch) the tangent jumps by the saltation matrix (Müller 1995)

    S = I + (f_G − f_F) ∇hᵀ / (∇h · f_F),

whose determinant ∇h·f_G / ∇h·f_F is the jump of phase volume there. Three tangent vectors
are carried and re-orthonormalised (QR) every ``renorm``; the logarithms of R's diagonal
give all three exponents. Their sum must equal the mean phase-volume change: the
divergence tr J_F integrated along the orbit plus Σ log|det S| over its switches, divided by
the measured time; and one exponent (along the flow) is zero.

The reference trajectory is the event-located method's own (:func:`~wallchaos.integrate.events.event_step`
advances it; this module locates the switches of each step again, independently, to build
the tangent map, and counts a *mismatch* where its pieces end elsewhere than the method's
step). Sliding motion (Filippov) is covered for the bang-bang law only, whose kernel
(:mod:`wallchaos.integrate.sliding`) slides: its tangent map is built piece by piece by
:mod:`wallchaos.integrate.sliding_tangent` (the Jacobian of the sliding field with ω_eq's
gradient, the projection onto the surface at every sliding piece, the saltations of the
crossings and feature changes). Once the run slides the cocycle has rank 2, so the spectrum
is (λ1, λ2, −∞); :attr:`SpectrumResult.measurement` says which was measured.

A smooth law's run that slides (the ray slide: a vertex held on an edge ray) is followed
through the pieces its own kernel records (``event_step(..., rec, rec_n)``): each piece's
variational RK4 on the held feature's or the sliding field's map, the projection onto the
surface at every sliding piece (the entry saltation, as for bang-bang), the saltation
between two held features, S on c_G − |q − p| where a nearer feature ends a slide, and I at
a slide's exit (the sliding field equals the leaving side's there). Pieces shorter than the
escape's sliver are passed over: the transition is from the last piece with a length to the
next. Where that is F → M → F with M of no length, F's field pushes into M and M's back:
the kernel chatters across their surface (the sensor's slack relabels within 1e-13), which
is a slide there, and the tangent is projected onto the surface along e_θ as at a ray
slide's entry (without it the square's 3π/32 read +0.36 for its zero exponent). An
edge-crossing piece with τ|∂θ̇/∂θ| > 0.25 has its tangent followed on sub-steps of the piece
from its recorded start: the kernel's one RK4 sub-step there (its stages on the steep part
of a field near its pole, where a slide's exit hands over to it) has a tangent map that
grows where the flow's contracts (the square at π/16, Δt = 0.0125, read λ1 = +0.096). Runs that do not
slide keep the reconstruction above; the two agree there (tests). Where no exponent is
near zero :attr:`SpectrumResult.measurement` says that the spectrum is not the flow's, and
it names pieces beyond RK4's stability interval, where the method's orbit is not.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from wallchaos import config
from wallchaos._numba_cache import njit
from wallchaos.integrate.events import (ER_EVENT, ER_F, ER_HELD, ER_HOW, ER_NEXT, ER_PLAIN, ER_SLIDE, ER_TAU, EV_ENTRY,
                                       EV_FORCED, EV_NEAR, EV_UNLOCATED, N_EREC, event_step,
                                       no_section_buffers, piece_length, sense_feature)
from wallchaos.integrate.rk4 import batch_runs, check_method, is_filippov, resolve_steps, run_params
from wallchaos.integrate.sliding import (N_MOT_F, N_MOT_I, N_REC, N_SCOUNT_F, N_SCOUNT_I, RAY_SLIDE, bang_step,
                                        start_motion)
from wallchaos.integrate.sliding_tangent import (A_AREA, A_DEGENERATE, A_ENTRIES, A_EVENTS, A_FREE_T, A_MISMATCH,
                                                 A_PLAIN, A_PREV, A_SALT, A_SINGULAR, A_SLIDE_T, A_TRACE, N_ACC,
                                                 N_PEND, project_on_surface, saltate, step_tangent, surface_gradient,
                                                 switch_gradient)
from wallchaos.measures.lyapunov import method_steps
from wallchaos.model.laws import get_law
from wallchaos.model.params import DEFAULTS, TRANSIENT, T_MAX, ParameterError
from wallchaos.model.rows import P_DT, param_rows
from wallchaos.model.sensor import EDGE_LEFT, EDGE_RIGHT
from wallchaos.model.switching import SLIDE, held_rhs, same_feature
from wallchaos.model.walls import get_wall
from wallchaos.sweep.grid import run_length

__all__ = ["lyapunov_spectrum", "SpectrumResult", "finite_difference_spectrum", "FLOW_ZERO"]

#: Relative step of the central differences (held field's Jacobian, ∇h).
_FD = 1e-7
#: Bisection steps of a switch's root (the bracket shrinks to 2^-60 of a step).
_BISECT = 60
#: Pieces one grid step may be cut into before the step counts as a mismatch.
_MAX_PIECES = 64
#: A reconstructed step that ends farther than this from the method's step is a mismatch.
_MATCH = 1e-8

# Slots of the kernel's result row.
_O_LOG = 0        # 0..2: Σ log R_ii
_O_TRACE = 3      # ∫ tr J_F dt over the measured window
_O_SALT = 4       # Σ log|det S| over the measured switches
_O_TIME = 5       # measured time
_O_SWITCH = 6     # switches located (measured window)
_O_MISMATCH = 7   # steps whose pieces ended elsewhere than the method's
_O_SLID = 8       # grid steps at which the reference slid
_O_OTHER = 9      # steps ending at the method's state through another number of switches
N_SPEC = 10

# Slots of the sliding kernel's result row (then its N_ACC accumulators, measured window).
_Q_LOG = 0        # 0..2: Σ log R_ii
_Q_TIME = 3       # measured time
_Q_END = 4        # steps whose last recomputed piece ended off the kernel's state
_Q_FULL = 5       # steps whose pieces overflowed the record (tangent incomplete)
_Q_BAD = 6        # time at which the tangent stopped being finite (0: never)
_Q_ACC = 7
N_SPEC_SLIDING = _Q_ACC + N_ACC
#: Rows of a step's piece record: the kernel's piece budget and its escapes.
_REC_ROWS = config.EVENT_MAX_PIECES + 8

#: Rows of an event step's piece record: the piece budget, then past it at most one piece
#: per stiff cut (EVENT_STIFF_PIECES) and the forced exit's and escapes' few.
_EREC_ROWS = config.EVENT_MAX_PIECES + config.EVENT_STIFF_PIECES + 16

# Slots of the smooth laws' recorded kernel's result row (a run that slides).
_E_LOG = 0        # 0..2: Σ log R_ii
_E_TIME = 3       # measured time
_E_TRACE = 4      # ∫ tr J dt (measured window)
_E_SALT = 5       # Σ log|det S| over the saltations applied (entries excluded: det P = 0)
_E_SWITCH = 6     # located switches (saltations applied, identities at exits and far-side changes included)
_E_SLIDE_T = 7    # time on sliding pieces
_E_ENTRIES = 8    # slide entries
_E_PLAIN = 9      # pieces stepped with the exact sensor and changes taken unlocated (tangent kept there)
_E_MISMATCH = 10  # recomputed piece ends off the recorded next start (or the step's end)
_E_FULL = 11      # steps whose pieces overflowed the record
_E_DEGENERATE = 12  # exits forced by the piece budget (S taken as I), saltations with ∇h · f− = 0
_E_BAD = 13       # time at which the tangent stopped being finite (0: never)
_E_UNSTABLE = 14  # held pieces beyond RK4's stability interval (τ |∂θ̇/∂θ| > _RK4_STABLE)
_E_CHATTER = 15   # F → M → F with M of no length: a slide on their surface (projected)
_E_REFINED = 16   # stiff edge-crossing pieces whose tangent was followed on sub-steps
_E_PROJECTED = 17  # 1 once the tangent was projected (a slide or a chatter, transient included)
N_SPEC_EVENTS = 18
#: An exponent within this of zero is the flow direction's (:attr:`SpectrumResult.has_flow_zero`):
#: measured 1e-7 … 2e-3 where the spectrum agrees with the two-trajectory estimate, 0.03 … 12
#: at the corners where it does not (docs/flow.md).
FLOW_ZERO = 1e-2
#: RK4's stability interval on the negative real axis: a piece whose τ |∂θ̇/∂θ| exceeds
#: it (the stiff cut's floor, Δt / EVENT_STIFF_PIECES, in a boundary layer) is not the
#: flow's, so neither is the method's orbit there (its tangent is followed on sub-steps).
_RK4_STABLE = 2.785
#: An edge-crossing piece whose τ |∂θ̇/∂θ| exceeds this has its tangent followed on
#: ceil(τ |∂θ̇/∂θ| / _SUB_STIFF) sub-steps (at most _SUB_MAX).
_SUB_STIFF = 0.25
_SUB_MAX = 256
#: A recomputed piece end farther than this (relative to 1 + |z|) from the recorded next
#: start is a mismatch (the recomputation is the kernel's own RK4 map: 0 expected).
_PIECE_MATCH = 1e-12


@njit(error_model="numpy")
def _field(k, i, m, qx, qy, z, prm, geo, out):
    a, b, c = held_rhs(k, i, m, qx, qy, z[0], z[1], z[2], prm, geo)
    out[0], out[1], out[2] = a, b, c


@njit(error_model="numpy")
def _jacobian(k, i, m, qx, qy, z, prm, geo, jac, zp, fp, fm):
    """J_F at z by central differences of the held field (columns x, y, θ)."""
    for c in range(3):
        h = _FD * (1.0 + abs(z[c]))
        for r in range(3):
            zp[r] = z[r]
        zp[c] = z[c] + h
        _field(k, i, m, qx, qy, zp, prm, geo, fp)
        zp[c] = z[c] - h
        _field(k, i, m, qx, qy, zp, prm, geo, fm)
        for r in range(3):
            jac[r, c] = (fp[r] - fm[r]) / (2.0 * h)


@njit(error_model="numpy")
def _piece(k, i, m, qx, qy, z, tan, tau, prm, geo, z1, tan1, w):
    """RK4 of the state and its tangent matrix over τ with F held; returns ∫ tr J_F dt."""
    ks = w[0:4]          # state stages (4, 3)
    zs = w[4]            # a stage's state
    jac = w[5:8]
    zp, fp, fm = w[8], w[9], w[10]
    kt = np.empty((4, 3, 3))
    tr = np.empty(4)
    weights = (0.0, 0.5, 0.5, 1.0)
    for s in range(4):
        for r in range(3):
            zs[r] = z[r] + (weights[s] * tau * ks[s - 1, r] if s > 0 else 0.0)
        _field(k, i, m, qx, qy, zs, prm, geo, ks[s])
        _jacobian(k, i, m, qx, qy, zs, prm, geo, jac, zp, fp, fm)
        tr[s] = jac[0, 0] + jac[1, 1] + jac[2, 2]
        for r in range(3):
            for c in range(3):
                acc = 0.0
                for q in range(3):
                    prev = kt[s - 1, q, c] if s > 0 else 0.0
                    acc += jac[r, q] * (tan[q, c] + weights[s] * tau * prev)
                kt[s, r, c] = acc
    for r in range(3):
        z1[r] = z[r] + tau / 6.0 * (ks[0, r] + 2.0 * ks[1, r] + 2.0 * ks[2, r] + ks[3, r])
        for c in range(3):
            tan1[r, c] = tan[r, c] + tau / 6.0 * (kt[0, r, c] + 2.0 * kt[1, r, c] + 2.0 * kt[2, r, c] + kt[3, r, c])
    return tau / 6.0 * (tr[0] + 2.0 * tr[1] + 2.0 * tr[2] + tr[3])


@njit(error_model="numpy")
def _state_at(k, i, m, qx, qy, z, tau, prm, geo, out, w):
    """z_F(τ) (the state part of :func:`_piece`, tangent discarded)."""
    dummy = np.zeros((3, 3))
    _piece(k, i, m, qx, qy, z, dummy, tau, prm, geo, out, np.empty((3, 3)), w)


@njit(error_model="numpy")
def _sees(k, i, m, qx, qy, z, prm, geo):
    nk, ni, nm, nqx, nqy = sense_feature(z[0], z[1], z[2], prm, geo)
    return same_feature(k, i, m, qx, qy, (0.0, nqx, nqy, ni, nm, nk)), nk, ni, nm, nqx, nqy


@njit(error_model="numpy")
def _switch_saltation(F, G, z, prm, geo, tan, w, ray_near):
    """tan ← S tan with S = I + (f_G − f_F) ∇hᵀ / (∇h · f_F) the saltation of F → G at z, on
    the feature change's switching function h, or (``ray_near``: a nearer feature G ending a
    slide on the vertex q = F's, f_F the sliding field) on c_G − |q − p|. The surfaces'
    gradients and S are sliding_tangent's own. Returns (log|det S|, degenerate: ∇h · f_F = 0
    or not finite, S taken as I)."""
    fk, fi, fm, fqx, fqy = F
    gk, gi, gm, gqx, gqy = G
    g, f_minus, f_plus = w[8], w[9], w[10]
    switch_gradient(fk, fi, fm, fqx, fqy, gk, gi, gm, gqx, gqy, z[0], z[1], z[2], prm, geo, g, ray_near)
    _field(SLIDE if ray_near else fk, fi, fm, fqx, fqy, z, prm, geo, f_minus)
    _field(gk, gi, gm, gqx, gqy, z, prm, geo, f_plus)
    ls, degenerate = saltate(f_minus, f_plus, g, tan)
    return ls, degenerate != 0


@njit(error_model="numpy")
def _counted_saltation(F, G, z, prm, geo, tan, w, ray_near, res, measured):
    """:func:`_switch_saltation`, its degenerate case counted in ``res`` when ``measured``;
    returns log|det S|."""
    ls, degenerate = _switch_saltation(F, G, z, prm, geo, tan, w, ray_near)
    if degenerate and measured:
        res[_E_DEGENERATE] += 1
    return ls


# Slots of the motion carried from one piece of nonzero length to the next (``carry``):
# set or not, how it was stepped, its motion (kind, segment, copy, qx, qy), and what the
# events since its end were: a nearer feature ended its slide, a change was unlocated, an
# exit was forced.
_C_SET, _C_HOW, _C_F, _C_NEAR, _C_UNLOC, _C_FORCED, _C_EVENT, _C_MID = 0, 1, 2, 7, 8, 9, 10, 11
N_CARRY = 16
#: A piece no longer than this (relative to Δt) has no length: the relabellings of the
#: sensor's slack (F → G → F within 1e-13 at a corner) and the escapes' slivers. The tangent
#: passes over such pieces, and the transition is from the last piece with a length to the next.
_ZERO = config.EVENT_ESCAPE


@njit(error_model="numpy")
def _project_along_theta(F, M, z, prm, geo, tan, w):
    """tan ← P tan, P = I − e_θ ∇hᵀ / (∇h · e_θ), on h = switching(F, M) (sliding_tangent's
    gradient and projection); returns True (tan kept) where ∇h · e_θ = 0 or ∇h is not finite."""
    fk, fi, fm, fqx, fqy = F
    mk, mi, mm, mqx, mqy = M
    g = w[8]
    switch_gradient(fk, fi, fm, fqx, fqy, mk, mi, mm, mqx, mqy, z[0], z[1], z[2], prm, geo, g, False)
    return project_on_surface(g, tan) != 0


@njit(error_model="numpy")
def _transition(carry, how, G, z, tan, prm, geo, res, measured, w):
    """Apply the saltation from the carried motion to (how, G) at z, the start of the next
    piece with a length: S(F → G) between two held features; where G is F again after a
    feature M of no length, the projection onto the surface of F and M (a slide the kernel
    chatters across) or I (nothing between them); the projection at a slide's start is the piece's own;
    S on c_G − |q − p| where a nearer feature ended the slide; I at a slide's exit (the
    sliding field equals the leaving side's there), and between slides. Next to a piece
    stepped with the exact sensor or a change taken unlocated (counted): S(F → G) where both
    sides are held features that differ (the flow switched inside the sliver or the piece),
    else I."""
    if carry[_C_SET] == 0.0:
        return
    fhow = int(carry[_C_HOW])
    F = (int(carry[_C_F]), int(carry[_C_F + 1]), int(carry[_C_F + 2]), carry[_C_F + 3], carry[_C_F + 4])
    ls = 0.0
    counted = True
    plain = carry[_C_UNLOC] != 0.0 or fhow == ER_PLAIN or how == ER_PLAIN
    if plain:
        counted = False
        if measured:
            res[_E_PLAIN] += 1
    held = fhow == ER_HELD and how == ER_HELD
    if held and not same_feature(F[0], F[1], F[2], F[3], F[4], (0.0, G[3], G[4], G[1], G[2], G[0])):
        # S(F → G). Where the flow switched inside the escape's sliver (the exact sensor
        # over 1e-9 Δt) or an unlocated piece, at its end (without it the triangle's π/16
        # read λ2 −0.370 / −0.476 / −0.513 at Δt 0.05 / 0.025 / 0.0125, with it −0.408 /
        # −0.487 / −0.513).
        ls = _counted_saltation(F, G, z, prm, geo, tan, w, False, res, measured)
    elif plain:
        pass
    elif held:
        M = (int(carry[_C_MID]), int(carry[_C_MID + 1]), int(carry[_C_MID + 2]), carry[_C_MID + 3],
             carry[_C_MID + 4])
        if M[0] != SLIDE and not same_feature(F[0], F[1], F[2], F[3], F[4], (0.0, M[3], M[4], M[1], M[2], M[0])):
            # F → M → F with M of no length: F's field pushes into M and M's back into F, so
            # the robot slides on their surface h = switching(F, M) (the kernel chatters
            # across it): the Filippov sliding field differs from F's only in θ̇, and its
            # saltation is the projection along e_θ onto the surface's tangent plane
            if _project_along_theta(F, M, z, prm, geo, tan, w):
                if measured:
                    res[_E_DEGENERATE] += 1
            else:
                res[_E_PROJECTED] = 1.0
                if measured:
                    res[_E_CHATTER] += 1
        else:
            counted = False
    elif fhow == ER_SLIDE and how == ER_HELD:
        if carry[_C_NEAR] != 0.0:
            ls = _counted_saltation(F, G, z, prm, geo, tan, w, True, res, measured)
        elif carry[_C_FORCED] != 0.0 and measured:
            res[_E_DEGENERATE] += 1
    elif fhow == ER_SLIDE and how == ER_SLIDE and (F[3] != G[3] or F[4] != G[4]) and measured:
        res[_E_DEGENERATE] += 1   # a slide handed to another vertex: no saltation for it here
    if measured:
        res[_E_SALT] += ls
        if counted and carry[_C_EVENT] != 0.0:
            res[_E_SWITCH] += 1
    carry[_C_SET] = 0.0


@njit(error_model="numpy")
def _step_tangent_recorded(rec, nrec, xe, ye, te, tan, prm, geo, res, measured, carry, w):
    """Carry ``tan`` through the pieces one ``event_step`` recorded (their starts, lengths,
    motions and events), each by the variational RK4 of its own map, with the projection at
    every sliding piece and the saltation between pieces (:func:`_transition`). (xe, ye, te):
    the kernel's state at the step's end; ``carry`` the motion carried across steps."""
    z = np.empty(3)
    z1 = np.empty(3)
    t1 = np.empty((3, 3))
    jac = np.empty((3, 3))
    zero = _ZERO * prm[P_DT]
    for p in range(nrec):
        z[0], z[1], z[2] = rec[p, 0], rec[p, 1], rec[p, 2]
        tau = rec[p, ER_TAU]
        how = int(rec[p, ER_HOW])
        ev = int(rec[p, ER_EVENT])
        F = (int(rec[p, ER_F]), int(rec[p, ER_F + 1]), int(rec[p, ER_F + 2]), rec[p, ER_F + 3], rec[p, ER_F + 4])
        if measured and ev == EV_ENTRY:
            res[_E_ENTRIES] += 1
        if tau > zero:
            _transition(carry, how, F, z, tan, prm, geo, res, measured, w)
            if how == ER_PLAIN:
                # stepped with the exact sensor past the budget: no map of a smooth piece
                # to linearise; the tangent is kept there, and counted
                if measured:
                    res[_E_PLAIN] += 1
            else:
                if how == ER_SLIDE:
                    # the entry saltation, and the Filippov flow's tangent off the surface
                    # during the slide: P = I + e_θ ∇hᵀ on h = bearing(q) − θ − σΦ
                    surface_gradient(RAY_SLIDE, F[0], F[1], F[2], F[3], F[4], z[0], z[1], z[2], prm, geo, w[8])
                    project_on_surface(w[8], tan)
                    res[_E_PROJECTED] = 1.0
                    if measured:
                        res[_E_SLIDE_T] += tau
                m = 1
                if how != ER_SLIDE and (F[0] == EDGE_LEFT or F[0] == EDGE_RIGHT):
                    # the one field whose θ-derivative is unbounded (a ray grazing a segment's line)
                    _jacobian(F[0], F[1], F[2], F[3], F[4], z, prm, geo, jac, w[8], w[9], w[10])
                    stiff = tau * abs(jac[2, 2])
                    if measured and stiff > _RK4_STABLE:
                        res[_E_UNSTABLE] += 1
                    if stiff > _SUB_STIFF:
                        m = min(_SUB_MAX, int(math.ceil(stiff / _SUB_STIFF)))
                if m == 1:
                    tr = _piece(F[0], F[1], F[2], F[3], F[4], z, tan, tau, prm, geo, z1, t1, w)
                    tan[:, :] = t1
                else:
                    # a stiff edge-crossing piece: the kernel's one RK4 sub-step has a tangent
                    # map that grows where the flow's contracts (its stages meet the field's
                    # steep part); the tangent follows the flow on m sub-steps of the piece
                    # instead, from its recorded start (the next piece starts at the kernel's)
                    tr = 0.0
                    zz = z.copy()
                    for _j in range(m):
                        tr += _piece(F[0], F[1], F[2], F[3], F[4], zz, tan, tau / m, prm, geo, z1, t1, w)
                        tan[:, :] = t1
                        zz[:] = z1
                    if measured:
                        res[_E_REFINED] += 1
                if measured:
                    res[_E_TRACE] += tr
                if p + 1 < nrec:
                    nx, ny, nt = rec[p + 1, 0], rec[p + 1, 1], rec[p + 1, 2]
                else:
                    nx, ny, nt = xe, ye, te
                if m == 1 and (abs(z1[0] - nx) > _PIECE_MATCH * (1.0 + abs(nx))
                               or abs(z1[1] - ny) > _PIECE_MATCH * (1.0 + abs(ny))
                               or abs(z1[2] - nt) > _PIECE_MATCH * (1.0 + abs(nt))):
                    if measured:
                        res[_E_MISMATCH] += 1
            carry[_C_SET] = 1.0
            carry[_C_HOW] = how
            for c in range(5):
                carry[_C_F + c] = rec[p, ER_F + c]
            carry[_C_NEAR] = 0.0
            carry[_C_UNLOC] = 0.0
            carry[_C_FORCED] = 0.0
            carry[_C_EVENT] = 0.0
            for c in range(5):
                carry[_C_MID + c] = rec[p, ER_NEXT + c]
        if ev != 0:
            carry[_C_EVENT] = 1.0
        if ev == EV_NEAR:
            carry[_C_NEAR] = 1.0
        elif ev == EV_UNLOCATED:
            carry[_C_UNLOC] = 1.0
        elif ev == EV_FORCED:
            carry[_C_FORCED] = 1.0


@njit(error_model="numpy")
def _spectrum_recorded(x, y, th, prm, geo, n_renorm, n_skip, n_total, res):
    """A smooth law's spectrum through its kernel's recorded pieces (``event_step`` with a
    record, :func:`_step_tangent_recorded`), QR every n_renorm steps."""
    h = prm[P_DT]
    bk, bv, bd = np.empty((1, 0), np.int64), np.empty((1, 0, 3)), np.empty((1, 0), np.int8)
    rec = np.empty((_EREC_ROWS, N_EREC))
    rec_n = np.zeros(1, np.int64)
    w = np.empty((11, 3))
    carry = np.zeros(N_CARRY)
    tan = np.eye(3)
    k, i, m, qx, qy = sense_feature(x, y, th, prm, geo)
    sg, fk, fi, fm, fqx, fqy = 0, k, i, m, qx, qy
    n_last = (n_total // n_renorm) * n_renorm
    for n in range(n_last):
        measured = (n // n_renorm) * n_renorm >= n_skip
        (x, y, th, k, i, m, qx, qy, sg, fk, fi, fm, fqx, fqy, _c, _a, _b, _s) = event_step(
            x, y, th, k, i, m, qx, qy, sg, fk, fi, fm, fqx, fqy, prm, geo, 0.0, 0.0, bk, bv, bd, 0, 0, rec, rec_n)
        nrec = rec_n[0]
        if nrec > rec.shape[0]:
            res[_E_FULL] += 1
            nrec = rec.shape[0]
        _step_tangent_recorded(rec, nrec, x, y, th, tan, prm, geo, res, measured, carry, w)
        if not np.isfinite(tan).all():
            res[_E_BAD] = (n + 1) * h
            return
        if measured:
            res[_E_TIME] += h
        if (n + 1) % n_renorm == 0:
            _qr_renormalise(tan, res, _E_LOG, measured)


@njit(error_model="numpy")
def _tangent_step(F, z, tan, h, prm, geo, out, w):
    """One grid step of length h from z with F held at its start, cut at every switch the
    sensor shows (sampled at quarter steps, each located by bisection on the sensor and
    refined on h); the tangent ``tan`` is advanced in place. Returns (trace, log|det S|
    summed, switches, pieces) and leaves the end state in ``out``."""
    z0 = z.copy()
    z1 = np.empty(3)
    t1 = np.empty((3, 3))
    zt = np.empty(3)
    k, i, m, qx, qy = F
    done = 0.0
    trace = 0.0
    salt = 0.0
    n_sw = 0
    pieces = 0
    while done < h and pieces < _MAX_PIECES:
        pieces += 1
        rem = h - done
        # The method's own cut of a stiff piece (integrate.events.piece_length), so that the
        # pieces, and the RK4 maps on them, are the method's.
        cut = piece_length(z0[0], z0[1], z0[2], rem, k, i, m, qx, qy, prm, geo)
        hit = -1.0
        G = F
        for q in range(1, 5):
            _state_at(k, i, m, qx, qy, z0, 0.25 * q * cut, prm, geo, zt, w)
            ok, nk, ni, nm, nqx, nqy = _sees(k, i, m, qx, qy, zt, prm, geo)
            if not ok:
                hit = 0.25 * q * cut
                G = (nk, ni, nm, nqx, nqy)
                break
        if hit < 0.0:
            trace += _piece(k, i, m, qx, qy, z0, tan, cut, prm, geo, z1, t1, w)
            z0[:] = z1
            tan[:, :] = t1
            if cut >= rem:
                break
            done += cut
            continue
        lo = hit - 0.25 * cut
        hi = hit
        for _ in range(_BISECT):
            mid = 0.5 * (lo + hi)
            _state_at(k, i, m, qx, qy, z0, mid, prm, geo, zt, w)
            ok, nk, ni, nm, nqx, nqy = _sees(k, i, m, qx, qy, zt, prm, geo)
            if ok:
                lo = mid
            else:
                hi = mid
                G = (nk, ni, nm, nqx, nqy)
        trace += _piece(k, i, m, qx, qy, z0, tan, hi, prm, geo, z1, t1, w)
        salt += _switch_saltation((k, i, m, qx, qy), G, z1, prm, geo, t1, w, False)[0]
        tan[:, :] = t1
        z0[:] = z1
        k, i, m, qx, qy = G
        n_sw += 1
        done += hi
    out[:] = z0
    return trace, salt, n_sw, pieces


@njit(error_model="numpy")
def _qr_renormalise(tan, res, off, measured):
    """Y ← Q of Y = QR, Q's columns pointing the way Y's did; log|R_jj| added to
    res[off + j] when ``measured`` (−inf for a zero: a rank lost at a slide)."""
    q, r = np.linalg.qr(tan)
    for j in range(3):
        if measured:
            res[off + j] += math.log(abs(r[j, j])) if r[j, j] != 0.0 else -math.inf
        if r[j, j] < 0.0:       # keep Q's columns pointing the way the vectors did
            for c in range(3):
                q[c, j] = -q[c, j]
    tan[:, :] = q


@njit(error_model="numpy")
def _spectrum(x, y, th, prm, geo, n_renorm, n_skip, n_total, res):
    h = prm[P_DT]
    bk, bv, bd = np.empty((1, 0), np.int64), np.empty((1, 0, 3)), np.empty((1, 0), np.int8)
    w = np.empty((11, 3))
    z = np.array([x, y, th])
    zend = np.empty(3)
    tan = np.eye(3)
    k, i, m, qx, qy = sense_feature(x, y, th, prm, geo)
    sg, fk, fi, fm, fqx, fqy = 0, k, i, m, qx, qy
    n_last = (n_total // n_renorm) * n_renorm
    for n in range(n_last):
        # A step is measured when its renormalisation interval starts after the transient.
        measured = (n // n_renorm) * n_renorm >= n_skip
        if sg == 0:
            tr, sl, nsw, pieces = _tangent_step((k, i, m, qx, qy), z, tan, h, prm, geo, zend, w)
        else:
            tr, sl, nsw, pieces = 0.0, 0.0, 0, 0
        (x, y, th, k, i, m, qx, qy, sg2, fk, fi, fm, fqx, fqy, _c, located, _b, slides) = event_step(
            x, y, th, k, i, m, qx, qy, sg, fk, fi, fm, fqx, fqy, prm, geo, 0.0, 0.0, bk, bv, bd, 0, 0)
        if sg != 0 or sg2 != 0 or slides > 0:
            # the run slides: its spectrum is taken through the recorded pieces instead
            res[_O_SLID] += 1
            return
        elif (abs(zend[0] - x) > _MATCH or abs(zend[1] - y) > _MATCH or abs(zend[2] - th) > _MATCH
              or pieces >= _MAX_PIECES):
            res[_O_MISMATCH] += 1
        elif nsw != located:
            res[_O_OTHER] += 1
        sg = sg2
        z[0], z[1], z[2] = x, y, th
        if measured:
            res[_O_TRACE] += tr
            res[_O_SALT] += sl
            res[_O_SWITCH] += nsw
            res[_O_TIME] += h
        if (n + 1) % n_renorm == 0:
            _qr_renormalise(tan, res, _O_LOG, measured)


@njit(error_model="numpy")
def _spectrum_sliding(x, y, th, prm, geo, n_renorm, n_skip, n_total, res):
    """The bang-bang law's spectrum: its kernel's steps (``bang_step``, pieces recorded) and
    the tangent through them (``step_tangent``), QR every n_renorm steps."""
    h = prm[P_DT]
    bk, bv, bd = np.empty((1, 0), np.int64), np.empty((1, 0, 3)), np.empty((1, 0), np.int8)
    mi = np.zeros(N_MOT_I, np.int64)
    mf = np.zeros(N_MOT_F)
    ci = np.zeros(N_SCOUNT_I, np.int64)
    cf = np.zeros(N_SCOUNT_F)
    rec = np.empty((_REC_ROWS, N_REC))
    work = np.empty((6, 3, 3))
    acc = np.zeros(N_ACC)
    pend = np.zeros(N_PEND)
    tan = np.eye(3)
    start_motion(x, y, th, prm, geo, mi, mf)
    n_last = (n_total // n_renorm) * n_renorm
    for n in range(n_last):
        measured = (n // n_renorm) * n_renorm >= n_skip
        for c in range(N_ACC):
            if c != A_PREV:
                acc[c] = 0.0
        x, y, th, _c, nrec = bang_step(x, y, th, mi, mf, prm, geo, 0.0, 0.0, bk, bv, bd, 0, 0, ci, cf, rec)
        if nrec >= rec.shape[0]:
            res[_Q_FULL] += 1
        xe, ye, te = step_tangent(rec, nrec, tan, prm, geo, acc, pend, work)
        if not np.isfinite(tan).all():
            # saltations without bound (a corner where the kernel chatters across s = r
            # by crossings of ~1e-8, each |det S| >> 1): no exponent to report
            res[_Q_BAD] = (n + 1) * h
            return
        if abs(xe - x) > _MATCH or abs(ye - y) > _MATCH or abs(te - th) > _MATCH:
            res[_Q_END] += 1
        if measured:
            res[_Q_TIME] += h
            for c in range(N_ACC):
                if c != A_PREV:
                    res[_Q_ACC + c] += acc[c]
        if (n + 1) % n_renorm == 0:
            _qr_renormalise(tan, res, _Q_LOG, measured)


@dataclass(frozen=True)
class SpectrumResult:
    """The three exponents (largest first, 1/time) and their checks.

    ``divergence``: the mean phase-volume change (∫ tr J dt + Σ log|det S|) / time, which
    the sum must equal; ``switches``: located in the measured window; ``mismatches``:
    grid steps whose reconstructed pieces ended farther than 1e-8 from the method's step;
    ``other_switches``: steps that ended at the method's state through another number of
    switches than the method located (a tangential switch pair, say).

    Under ``bang_bang`` (Filippov sliding): ``sliding_time`` (measured window) and
    ``sliding_entries`` (sliding pieces after a non-sliding one); where the run slides the
    exponents are (λ1, λ2, −inf) and ``divergence`` is −inf (det P = 0 at every slide);
    ``area_change`` is the mean change of the tangent image's area on the sliding surface,
    the sum rule of λ1 + λ2, where it applies (the run slides throughout the measured
    window; NaN otherwise); ``stepped_over``: pieces the kernel stepped over with the exact
    sensor (tangent kept there); ``degenerate``: saltations with ∇h · f− = 0 (taken as I)
    and pieces whose field has no linearisation (tangent kept); ``failed_at``: the time the
    tangent map overflowed (exponents NaN then; 0 when it did not); ``singular``: sliding
    pieces through the point where the edge ray lies along the segment's line (no
    linearisation there: the tangent is kept; the exponents are not the flow's where > 0);
    ``unstable`` (a smooth law's run that slides): edge-crossing pieces whose τ|∂θ̇/∂θ|
    exceeds RK4's stability interval, where the method's orbit is not the flow's (a smaller
    Δt may move the exponents where > 0); ``chatters``: changes
    F → M → F with M of no length, where the kernel chatters across the surface of F and M
    (a slide there: the tangent is projected onto it); ``refined``: stiff edge-crossing
    pieces (τ|∂θ̇/∂θ| > 0.25) whose tangent was followed on sub-steps of the piece.
    :attr:`measurement` says in words which was measured.
    """

    exponents: np.ndarray
    divergence: float
    time: float
    switches: int
    mismatches: int
    other_switches: int = 0
    law: str = "linear"
    sliding_time: float = 0.0
    sliding_entries: int = 0
    area_change: float = math.nan
    stepped_over: int = 0
    degenerate: int = 0
    failed_at: float = 0.0
    singular: int = 0
    unstable: int = 0
    chatters: int = 0
    refined: int = 0

    @property
    def sum(self) -> float:
        return float(np.sum(self.exponents))

    @property
    def finite_sum(self) -> float:
        """The sum of the finite exponents (λ1 + λ2 where one is −inf)."""
        lam = self.exponents[np.isfinite(self.exponents)]
        return float(np.sum(lam))

    @property
    def flow_exponent(self) -> float:
        """The finite exponent nearest zero: the flow direction's, which must be zero."""
        lam = self.exponents[np.isfinite(self.exponents)]
        return float(lam[np.argmin(np.abs(lam))]) if lam.size else math.nan

    @property
    def has_flow_zero(self) -> bool:
        """Whether an exponent is zero within :data:`FLOW_ZERO` (the check every spectrum of a
        flow passes; one that fails is not the flow's, and :attr:`measurement` says so)."""
        return abs(self.flow_exponent) <= FLOW_ZERO

    @property
    def sliding_fraction(self) -> float:
        return self.sliding_time / self.time if self.time > 0 else math.nan

    @property
    def measurement(self) -> str:
        """Which spectrum was measured: three finite exponents, or (λ1, λ2, −inf) and why."""
        if self.failed_at > 0.0:
            return (f"none: the tangent map overflowed at t = {self.failed_at:g} (saltations without bound where "
                    f"the kernel chatters across s = r at a corner; {self.degenerate} degenerate pieces)")
        unstable = ""
        if not self.has_flow_zero:
            unstable = (f"; NOT THE FLOW'S: no exponent is within {FLOW_ZERO:g} of zero (the nearest is "
                        f"{self.flow_exponent:+.3g}), and the one along the flow must be: the tangent map of the "
                        "method's pieces grows without the flow's doing so, at corners where a slide on a vertex "
                        "reaches the line of a segment through it (docs/flow.md); use the two-trajectory exponent")
        if self.unstable:
            unstable += (f"; {self.unstable} edge-crossing pieces beyond RK4's stability interval (a boundary layer "
                        "where the stiff cut reached its floor): the method's orbit there is not the flow's (the "
                        "tangent is followed on sub-steps of those pieces), and a smaller dt may move the exponents")
        if self.sliding_time <= 0.0 and not self.chatters:
            if self.exponents[2] == -math.inf:
                return ("(lambda1, lambda2, -inf): the run slid before the measured window only, and the rank its "
                        "tangent map lost there is not regained" + unstable)
            return "three exponents (the run does not slide in the measured window)" + unstable
        how = ("throughout the measured window" if self.sliding_fraction >= 1.0 - 1e-9
               else f"{100 * self.sliding_fraction:.1f} % of the measured time")
        if self.chatters:
            how += (f", and {self.chatters} times across a switching surface the kernel chatters on "
                    "(a feature of no length between two pieces of the same one; projected as a slide)")
        rule = ("lambda1 + lambda2 = the mean area change on the surface" if math.isfinite(self.area_change)
                else "no sum rule (it flies between slides)")
        if self.singular or self.stepped_over:
            rule += (f"; {self.singular} sliding pieces through the ray-along-the-line singularity and "
                     f"{self.stepped_over} stepped-over pieces carry no tangent map: not the flow's exponents "
                     "there")
        return (f"(lambda1, lambda2, -inf): Filippov sliding {how} ({self.sliding_entries} slide entries); "
                f"each slide projects the tangent space onto the surface (det = 0), so the cocycle has rank 2; "
                f"{rule}{unstable}")


def _setup(wall, phi, y0, theta0, v, alpha, R, r, dt, steps, t_max, law, transient, renorm, filippov=False):
    wall = get_wall(wall)
    check_method("events", law, filippov=filippov)
    steps, t_max = run_length(steps, t_max)
    p = run_params(phi=phi, v=v, alpha=alpha, R=R, r=r, dt=dt)
    n = resolve_steps(p.dt, steps, t_max)
    n_renorm, n_skip = method_steps(p.dt, n, renorm=renorm, transient=transient)
    runs = batch_runs(phi=p.phi, y0=y0, theta0=theta0, v=p.v, alpha=p.alpha, R=p.R, r=p.r, dt=p.dt)
    prm = param_rows(runs, get_law(law).number)[0]
    return wall, prm, tuple(wall.geometry(p.R)), n, n_renorm, n_skip


def lyapunov_spectrum(wall="sawtooth", *, phi, y0: float = DEFAULTS["y0"], theta0: float = DEFAULTS["theta0"],
                      v: float = DEFAULTS["v"], alpha: float = DEFAULTS["alpha"], R: float = DEFAULTS["R"],
                      r: float = DEFAULTS["r"], dt: float = DEFAULTS["dt"], steps: int | None = None,
                      t_max: float | None = T_MAX, law="linear", transient: float = TRANSIENT,
                      renorm: float = config.LYAP_RENORM) -> SpectrumResult:
    """All three Lyapunov exponents of the event-located flow (see the module).

    The run starts at (0, y0, θ0); the first ``transient`` fraction aligns the tangent
    vectors and is not measured; QR every ``renorm`` (time, whole steps). Under ``bang_bang``
    the Filippov-sliding kernel's run, sliding included ((λ1, λ2, −inf) where it slides; see
    :attr:`SpectrumResult.measurement`); a smooth law's run that slides through its kernel's
    recorded pieces (the module), (λ1, λ2, −inf) too.
    """
    wall, prm, geo, n, n_renorm, n_skip = _setup(wall, phi, y0, theta0, v, alpha, R, r, dt, steps, t_max, law,
                                                 transient, renorm, filippov=True)
    if is_filippov(law):
        return _sliding_result(prm, geo, n_renorm, n_skip, n, float(y0), float(theta0), get_law(law).name)
    res = np.zeros(N_SPEC)
    _spectrum(0.0, float(y0), float(theta0), prm, geo, n_renorm, n_skip, n, res)
    if res[_O_SLID] > 0:
        return _recorded_result(prm, geo, n_renorm, n_skip, n, float(y0), float(theta0), get_law(law).name)
    t = res[_O_TIME]
    lam = np.sort(res[_O_LOG:_O_LOG + 3] / t)[::-1]
    return SpectrumResult(lam, float((res[_O_TRACE] + res[_O_SALT]) / t), float(t), int(res[_O_SWITCH]),
                          int(res[_O_MISMATCH]), int(res[_O_OTHER]), get_law(law).name)


def _recorded_result(prm, geo, n_renorm, n_skip, n, y0, theta0, law) -> SpectrumResult:
    """A smooth law's run that slides: the tangent through the kernel's recorded pieces."""
    res = np.zeros(N_SPEC_EVENTS)
    _spectrum_recorded(0.0, y0, theta0, prm, geo, n_renorm, n_skip, n, res)
    if res[_E_FULL] > 0:
        raise RuntimeError(f"{int(res[_E_FULL])} steps had more pieces than the record holds ({_EREC_ROWS})")
    t = res[_E_TIME]
    slid = float(res[_E_SLIDE_T])
    common = dict(time=float(t), switches=int(res[_E_SWITCH]), mismatches=int(res[_E_MISMATCH]), law=law,
                  sliding_time=slid, sliding_entries=int(res[_E_ENTRIES]), stepped_over=int(res[_E_PLAIN]),
                  degenerate=int(res[_E_DEGENERATE]), unstable=int(res[_E_UNSTABLE]),
                  chatters=int(res[_E_CHATTER]), refined=int(res[_E_REFINED]))
    if res[_E_BAD] > 0.0:
        return SpectrumResult(np.full(3, np.nan), math.nan, failed_at=float(res[_E_BAD]), **common)
    if res[_E_PROJECTED] > 0:
        # rank 2 from the first slide (or chatter) on, transient included (det P = 0, and no
        # later map regains the rank): λ1, λ2 from R's first two diagonals
        two = np.sort(res[_E_LOG:_E_LOG + 2] / t)[::-1]
        return SpectrumResult(np.array([two[0], two[1], -np.inf]), -math.inf, **common)
    # it never projected: its slide entries led to no sliding piece with a length
    return SpectrumResult(np.sort(res[_E_LOG:_E_LOG + 3] / t)[::-1], float((res[_E_TRACE] + res[_E_SALT]) / t),
                          **common)


def _sliding_result(prm, geo, n_renorm, n_skip, n, y0, theta0, law) -> SpectrumResult:
    res = np.zeros(N_SPEC_SLIDING)
    _spectrum_sliding(0.0, y0, theta0, prm, geo, n_renorm, n_skip, n, res)
    if res[_Q_FULL] > 0:
        raise RuntimeError(f"{int(res[_Q_FULL])} steps had more pieces than the record holds ({_REC_ROWS})")
    t = res[_Q_TIME]
    acc = res[_Q_ACC:]
    slid = acc[A_SLIDE_T]
    if res[_Q_BAD] > 0.0:
        nan = np.full(3, np.nan)
        return SpectrumResult(nan, math.nan, float(t), int(acc[A_EVENTS]), int(res[_Q_END] + acc[A_MISMATCH]), 0,
                              law, float(slid), int(acc[A_ENTRIES]), math.nan, int(acc[A_PLAIN]),
                              int(acc[A_DEGENERATE]), float(res[_Q_BAD]), int(acc[A_SINGULAR]))
    if slid > 0.0:
        # rank 2 from the first slide on: λ1, λ2 from R's first two diagonals (they do not
        # depend on the third column), the third is −inf
        two = np.sort(res[_Q_LOG:_Q_LOG + 2] / t)[::-1]
        lam = np.array([two[0], two[1], -np.inf])
        div = -math.inf
        area = float(acc[A_AREA] / t) if acc[A_FREE_T] == 0.0 else math.nan
    else:
        lam = np.sort(res[_Q_LOG:_Q_LOG + 3] / t)[::-1]
        div = float((acc[A_TRACE] + acc[A_SALT]) / t)
        area = math.nan
    return SpectrumResult(lam, div, float(t), int(acc[A_EVENTS]), int(res[_Q_END] + acc[A_MISMATCH]), 0, law,
                          float(slid), int(acc[A_ENTRIES]), area, int(acc[A_PLAIN]), int(acc[A_DEGENERATE]), 0.0,
                          int(acc[A_SINGULAR]))


def finite_difference_spectrum(wall="sawtooth", *, phi, y0: float = DEFAULTS["y0"],
                               theta0: float = DEFAULTS["theta0"], dt: float = DEFAULTS["dt"],
                               steps: int | None = None, t_max: float | None = None, law="linear",
                               transient: float = TRANSIENT, renorm: float = config.LYAP_RENORM,
                               eps: float = 1e-7) -> np.ndarray:
    """The naive twin: the same QR on the finite-difference Jacobian of the method's grid
    step map (each column from two event steps at z ± ε e_c with the reference's held
    motion), in plain Python. Returns the three exponents, largest first."""
    wall, prm, geo, n, n_renorm, n_skip = _setup(wall, phi, y0, theta0, DEFAULTS["v"], DEFAULTS["alpha"],
                                                 DEFAULTS["R"], DEFAULTS["r"], dt, steps, t_max, law, transient,
                                                 renorm)
    bk, bv, bd = no_section_buffers()
    z = np.array([0.0, float(y0), float(theta0)])
    k, i, m, qx, qy = sense_feature(*z, prm, geo)
    mot = (k, i, m, qx, qy, 0, k, i, m, qx, qy)
    tan = np.eye(3)
    logs = np.zeros(3)
    t = 0.0
    for step in range((n // n_renorm) * n_renorm):
        measured = (step // n_renorm) * n_renorm >= n_skip
        jac = np.empty((3, 3))
        for c in range(3):
            h = eps * (1.0 + abs(z[c]))
            ends = []
            for sgn in (1.0, -1.0):
                zz = z.copy()
                zz[c] += sgn * h
                ends.append(np.array(event_step(*zz, *mot, prm, geo, 0.0, 0.0, bk, bv, bd, 0, 0)[:3]))
            jac[:, c] = (ends[0] - ends[1]) / (2.0 * h)
        out = event_step(*z, *mot, prm, geo, 0.0, 0.0, bk, bv, bd, 0, 0)
        z = np.array(out[:3])
        mot = tuple(out[3:14])
        tan = jac @ tan
        if measured:
            t += prm[P_DT]
        if (step + 1) % n_renorm == 0:
            q, r_ = np.linalg.qr(tan)
            if measured:
                logs += np.log(np.abs(np.diag(r_)))
            tan = q * np.sign(np.diag(r_))
    return np.sort(logs / t)[::-1]
