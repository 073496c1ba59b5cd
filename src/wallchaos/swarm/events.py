"""Event-located RK4 for a swarm: every robot's switches located, the discs of the others included.

The fixed-step swarm (:mod:`wallchaos.swarm.step`) evaluates every robot's exact reading
at four stages; where the seen feature changes inside a step the reading jumps between
stages, and the step is only first order. The jump can come from the wall (as for one
robot) or from another robot's disc: it enters or leaves the sector, its nearest point
meets an edge ray, an edge ray turns tangent to it, it becomes nearer than the wall.

Robots interact only through their positions, and no robot can come within sensing
range of another during a step unless their centres are within
``C = R_max + ρ_max + 2·v_max·Δt`` at its start. So each step first cuts the swarm into
*clusters*, the connected components of "centres within C" (:func:`neighbours`): over one
step the clusters are independent ODEs.

- A cluster of one robot takes :func:`wallchaos.integrate.events.event_step`, the
  single robot's event-located step with all its guards and its Filippov ray slide:
  a robot that never has another within C follows the single-robot events run bit for bit.
- A cluster of several takes :func:`_cluster_step`: the whole cluster is one ODE and every
  member's feature is held while a sub-step of the cluster is tried (the stages are
  synchronous: a disc feature reads the other member's stage position). Where any member's
  exact sensor sees another feature at the sub-step's midpoint or end, that member's
  switching function (as :func:`wallchaos.model.switching.switching_pole_free`, with the
  disc features' readings and margins of :func:`_disc_held` and :func:`_disc_margin`) is
  bracketed along the cluster's sub-step map and its root located by Chandrupatla's
  method; the earliest member's switch ends the piece, the whole cluster steps onto it,
  and the step goes on from there. Section crossings are located on the same map.
- Filippov slides in a cluster (:func:`_slide_test`): where the reading jumps at a located
  switch and both sides' fields push onto the surface, the member slides. On the wall's
  "vertex on an edge ray" (the single robot's slide) θ turns with the vertex's bearing; on
  an edge ray *tangent to another robot's disc* it turns so that h = e×w stays at ±ρ while
  both robots move (:func:`_tangent_rate`). A slide ends at its exit function's root
  (:func:`_exit_fn`); a far side that changes during it is tracked after the piece (the
  slide's field does not read it), a nearer feature that ends it is counted as unlocated.
- An edge meeting's reading b − √(ρ² − h²) has an infinite derivative where the ray turns
  tangent to the disc: pieces beside a tangency are graded towards it
  (:func:`_tangency_cut`), as the wall's grazing edge rays are cut by stiffness.

Guards as the single robot's: a piece budget per step, and an escape by the exact sensors
over a sub-step too short to matter when relabelling stalls, counted as unlocated. The
swarm's repulsion, controllers and sensors are refused by the public API with events.

The cost of a cluster step grows with the cluster's size times its members' switches: a
swarm in which every robot is within C of its neighbours is one cluster, and events are
then for studying the flow at tens of robots, not for tens of thousands.
"""

from __future__ import annotations

import math

import numpy as np
from numba import prange

from wallchaos import config
from wallchaos._numba_cache import njit
from wallchaos.integrate.crossing import NO_CROSSING, crossing, section_cell, wrap_angle
from wallchaos.integrate.events import (chandrupatla_start, chandrupatla_step, event_step, piece_length,
                                       probe_time, ray_side, segment_end, sense_feature)
from wallchaos.model.discs import ROBOT_EDGE_LEFT, ROBOT_EDGE_RIGHT, ROBOT_INSIDE, ROBOT_NEAREST, disc_kernel
from wallchaos.model.rows import P_COSPHI, P_DT, P_PHI, P_R, P_SINPHI, P_V
from wallchaos.model.sensor import EDGE_LEFT, EDGE_RIGHT, NONE, VERTEX, sensor_kernel
from wallchaos.model.switching import (SLIDE, bearing_rate, edge_direction, feature_point, held_rhs, held_scaled,
                                       law_omega, margin_pole_free, same_feature)
from wallchaos.swarm.cells import nearest_image
from wallchaos.swarm.sensing import disc_wins

__all__ = ["neighbours", "events_steps", "step_scratch", "motion_arrays", "cluster_reach", "held_field",
           "N_MOTION_I", "N_MOTION_F", "N_SWITCHES"]

#: Per robot, the held motion between steps: (kind, segment, copy, sliding sign, far kind,
#: far segment, far copy, disc robot or −1, far disc robot or −1) and (qx, qy, far qx, far qy).
N_MOTION_I = 9
N_MOTION_F = 4
#: Per robot: located switches, unlocated ones, sliding segments, steps taken in a cluster.
N_SWITCHES = 4

_MAX_PIECES = config.EVENT_MAX_PIECES
_PROBES = config.EVENT_PROBES
_ROOT_ITER = config.EVENT_ROOT_ITER
_STALL = config.EVENT_STALL
_ESCAPE = config.EVENT_ESCAPE
_CULL = 1.0 + config.SWARM_CULL_SLACK
_EPS = 2.220446049250313e-16
_NO_PROGRESS = 1e-12
#: A held motion of a cluster member: sliding with an edge ray tangent to another robot's
#: disc (segment: the edge's kind, robot: the disc's). The wall's "vertex on an edge ray" is
#: ``switching.SLIDE`` with the disc robot −1.
DISC_SLIDE = 9
_JUMP = config.EVENT_JUMP
_SIDE_TURN = config.EVENT_SIDE_TURN
_TANGENT = 1e-9  # |h| within this of ρ (relative to ρ + b): the edge ray is tangent to the disc
_EXIT = -98  # G's kind for a sliding member whose exit function changes sign on the trial
_GRADE = 0.25  # a piece beside a disc's tangency changes δ = ρ − |h| by at most this fraction
_FLOOR_REL = 0.001  # the shortest such piece, relative to Δt at Δt = 0.1 (∝ Δt^(8/3))
_UNCHANGED = -99  # G's kind for a member whose sensor saw its held feature throughout the trial


def cluster_reach(reach: float, v_max: float, dt: float) -> float:
    """C: centres farther apart at a step's start stay out of each other's range (R + ρ) for the
    whole step, every RK4 stage included (a stage point lies within v·Δt of the start)."""
    return (reach + 2.0 * v_max * dt) * (1.0 + config.SWARM_SKIN_REL)


def motion_arrays(n: int):
    """The per-robot motion (not started: kind −1) and switch counts."""
    mot_i = np.full((n, N_MOTION_I), -1, np.int64)
    return mot_i, np.zeros((n, N_MOTION_F)), np.zeros((n, N_SWITCHES), np.int64)


# --- clusters ------------------------------------------------------------------------------


@njit
def neighbours(X, L, C):
    """Pairs of robots whose centres are within C (nearest image on a ring of length L > 0):
    ``(nb_start, nb_items, cl_start, cl_items)``, each robot's neighbours (CSR) and the
    clusters (connected components) as lists of robots, each in increasing index.

    A sweep along x sorted (wrapped into [0, L) on a ring): a pair within C is within C in x.
    """
    n = X.shape[0]
    xs = np.empty(n)
    for a in range(n):
        xs[a] = X[a, 0] - L * math.floor(X[a, 0] / L) if L > 0.0 else X[a, 0]
    order = np.argsort(xs, kind="mergesort")
    parent = np.arange(n)
    deg = np.zeros(n, np.int64)
    pa = np.empty(0, np.int64)
    pb = np.empty(0, np.int64)
    cnt = 0
    C2 = C * C
    for pass_ in range(2):
        if pass_ == 1:
            pa = np.empty(cnt, np.int64)
            pb = np.empty(cnt, np.int64)
            cnt = 0
        for ii in range(n):
            a = order[ii]
            for step in range(1, n):
                jj = ii + step
                if jj >= n and L <= 0.0:
                    break
                b = order[jj % n]
                dx = xs[b] - xs[a] + (L if jj >= n else 0.0)
                if dx >= C or b == a:
                    break
                wx = X[b, 0] - X[a, 0]
                if L > 0.0:
                    wx -= L * math.floor(wx / L + 0.5)
                wy = X[b, 1] - X[a, 1]
                if wx * wx + wy * wy < C2:
                    if pass_ == 1:
                        pa[cnt] = a
                        pb[cnt] = b
                    cnt += 1
    for q in range(cnt):
        a, b = pa[q], pb[q]
        deg[a] += 1
        deg[b] += 1
        ra = a
        while parent[ra] != ra:
            ra = parent[ra]
        rb = b
        while parent[rb] != rb:
            rb = parent[rb]
        if ra != rb:
            parent[max(ra, rb)] = min(ra, rb)
    nb_start = np.zeros(n + 1, np.int64)
    for a in range(n):
        nb_start[a + 1] = nb_start[a] + deg[a]
    fill = nb_start[:-1].copy()
    nb_items = np.empty(nb_start[n], np.int64)
    for q in range(cnt):
        a, b = pa[q], pb[q]
        nb_items[fill[a]] = b
        fill[a] += 1
        nb_items[fill[b]] = a
        fill[b] += 1
    root = np.empty(n, np.int64)
    for a in range(n):
        r = a
        while parent[r] != r:
            r = parent[r]
        root[a] = r
    # Clusters in the order of their lowest member, members in increasing index.
    size = np.zeros(n, np.int64)
    for a in range(n):
        size[root[a]] += 1
    first = np.full(n, -1, np.int64)
    n_cl = 0
    for a in range(n):
        if root[a] == a:
            first[a] = n_cl
            n_cl += 1
    cl_start = np.zeros(n_cl + 1, np.int64)
    for a in range(n):
        if root[a] == a:
            cl_start[first[a] + 1] = size[a]
    for c in range(n_cl):
        cl_start[c + 1] += cl_start[c]
    pos = cl_start[:-1].copy()
    cl_items = np.empty(n, np.int64)
    for a in range(n):
        c = first[root[a]]
        cl_items[pos[c]] = a
        pos[c] += 1
    return nb_start, nb_items, cl_start, cl_items


# --- one disc as a held feature --------------------------------------------------------------


@njit(error_model="numpy", _nrt=False, inline="always")
def _edge_dir(kind, hx, hy, p):
    """A disc's edge kind's ray direction: the wall's (``switching.edge_direction``) for the same side."""
    return edge_direction(EDGE_LEFT if kind == ROBOT_EDGE_LEFT else EDGE_RIGHT, hx, hy, p)


@njit(error_model="numpy", _nrt=False, inline="always")
def _sector(wx, wy, hx, hy, p):
    """|w| sin(Φ − angle(w, h)): the sensor's sector test, without its slack."""
    return (wx * hx + wy * hy) * p[P_SINPHI] - abs(wx * hy - wy * hx) * p[P_COSPHI]


@njit(error_model="numpy", _nrt=False)
def _disc_held(kind, wx, wy, th, rho, p):
    """The reading of the disc (centre p + w, radius ρ) if its seen kind stayed the one seen:
    0 inside, |w| − ρ for its nearest point, the first meeting of the edge ray with the
    circle (continued past tangency by its value there)."""
    if kind == ROBOT_INSIDE:
        return 0.0
    if kind == ROBOT_NEAREST:
        return math.hypot(wx, wy) - rho
    ex, ey = _edge_dir(kind, math.cos(th), math.sin(th), p)
    b = ex * wx + ey * wy
    h = ex * wy - ey * wx
    return b - math.sqrt(max(rho * rho - h * h, 0.0))


@njit(error_model="numpy", _nrt=False)
def _disc_margin(kind, wx, wy, th, rho, p):
    """Positive while the disc's seen kind is a valid candidate, zero where it stops (lengths):
    inside, ρ − |w|; the nearest point, outside the disc and inside the sector; an edge
    meeting, the ray meeting the circle ahead of the robot with the nearest point hidden."""
    d = math.hypot(wx, wy)
    if kind == ROBOT_INSIDE:
        return rho - d
    hx = math.cos(th)
    hy = math.sin(th)
    full = p[P_PHI] >= math.pi
    if kind == ROBOT_NEAREST:
        return d - rho if full else min(d - rho, _sector(wx, wy, hx, hy, p))
    ex, ey = _edge_dir(kind, hx, hy, p)
    b = ex * wx + ey * wy
    h = ex * wy - ey * wx
    return min(min(rho - abs(h), b), min(-_sector(wx, wy, hx, hy, p), d - rho))


# --- any feature of a cluster member ---------------------------------------------------------


@njit(error_model="numpy", _nrt=False, inline="always")
def _w(a, j, P, L):
    inv_L = 1.0 / L if L > 0.0 else 0.0
    return nearest_image(P, j, P[a, 0], P[a, 1], L, inv_L)


@njit(error_model="numpy", _nrt=False)
def _scaled(a, k, i, m, qx, qy, j, P, L, rho, p, geo):
    """The held reading of member a's feature as (n, s), reading = n / s (``held_scaled``)."""
    if j < 0:
        return held_scaled(k, i, m, qx, qy, P[a, 0], P[a, 1], P[a, 2], p, geo)
    wx, wy = _w(a, j, P, L)
    return _disc_held(i if k == DISC_SLIDE else k, wx, wy, P[a, 2], rho[j], p), 1.0


@njit(error_model="numpy", _nrt=False)
def _margin(a, k, i, m, qx, qy, j, P, L, rho, p, geo):
    if j < 0:
        return margin_pole_free(k, i, m, qx, qy, P[a, 0], P[a, 1], P[a, 2], p, geo)
    wx, wy = _w(a, j, P, L)
    return _disc_margin(k, wx, wy, P[a, 2], rho[j], p)


@njit(error_model="numpy", _nrt=False)
def _switching(a, k0, i0, m0, qx0, qy0, j0, k1, i1, m1, qx1, qy1, j1, P, L, rho, p, geo):
    """Member a's switching function of F0 → F1 at positions P: ``switching_pole_free``'s
    ``min(margin(F0), max(c1 − c0, −margin(F1)))`` over wall and disc features alike
    (for two wall features the same numbers)."""
    n0, s0 = _scaled(a, k0, i0, m0, qx0, qy0, j0, P, L, rho, p, geo)
    n1, s1 = _scaled(a, k1, i1, m1, qx1, qy1, j1, P, L, rho, p, geo)
    d = n1 - n0 if s0 == 1.0 and s1 == 1.0 else n1 * s0 - n0 * s1
    return min(_margin(a, k0, i0, m0, qx0, qy0, j0, P, L, rho, p, geo),
               max(d, -_margin(a, k1, i1, m1, qx1, qy1, j1, P, L, rho, p, geo)))


@njit(error_model="numpy", _nrt=False)
def _field(a, k, i, m, qx, qy, j, P, L, rho, prm, geo):
    """Member a's (dx/dt, dy/dt, dθ/dt) at positions P with its feature held (``prm`` all rows:
    a slide along another robot's disc reads that robot's speed)."""
    p = prm[a]
    if j < 0:
        return held_rhs(k, i, m, qx, qy, P[a, 0], P[a, 1], P[a, 2], p, geo)
    th = P[a, 2]
    v = p[P_V]
    if k == DISC_SLIDE:
        return v * math.cos(th), v * math.sin(th), _tangent_rate(a, i, j, P, L, prm)
    wx, wy = _w(a, j, P, L)
    return v * math.cos(th), v * math.sin(th), law_omega(_disc_held(k, wx, wy, th, rho[j], p), p)


@njit(error_model="numpy", _nrt=False)
def held_field(X, mi, mf, L, rho, prm, geo, F):
    """Every robot's (dx/dt, dy/dt, dθ/dt) at X with its held motion, into F (n, 3): the
    flow vector of the events method (a slide's sliding motion while it slides). Every
    robot must have taken a step (its motion started)."""
    for a in range(X.shape[0]):
        f0, f1, f2 = _field(a, mi[a, 0], mi[a, 1], mi[a, 2], mf[a, 0], mf[a, 1], mi[a, 7], X, L, rho, prm, geo)
        F[a, 0] = f0
        F[a, 1] = f1
        F[a, 2] = f2


@njit(error_model="numpy", _nrt=False)
def _sense(a, P, L, rho, p, geo, nb_start, nb_items):
    """Member a's exact reading at positions P and what it is: (s, kind, segment, copy, qx, qy, disc robot).

    MODEL.md's ``min(R, wall, discs)`` as the fixed-step swarm takes it (:mod:`wallchaos.swarm.sensing`):
    the discs first (ties: the nearer centre, then the lower index), their least distance
    then the wall sensor's range, which reports the wall only where strictly nearer."""
    x = P[a, 0]
    y = P[a, 1]
    th = P[a, 2]
    hx = math.cos(th)
    hy = math.sin(th)
    cphi = p[P_COSPHI]
    sphi = p[P_SINPHI]
    full = p[P_PHI] >= math.pi
    R = p[P_R]
    lx = hx * cphi - hy * sphi
    ly = hx * sphi + hy * cphi
    rx = hx * cphi + hy * sphi
    ry = hy * cphi - hx * sphi
    best = R
    bj = -1
    bk = 0
    bd2 = math.inf
    for q in range(nb_start[a], nb_start[a + 1]):
        j = nb_items[q]
        wx, wy = _w(a, j, P, L)
        d2 = wx * wx + wy * wy
        lim = best + rho[j]
        if d2 > lim * lim * _CULL:
            continue
        tt, kk = disc_kernel(wx, wy, hx, hy, lx, ly, rx, ry, cphi, sphi, full, R, rho[j])
        if tt <= best and disc_wins(tt, d2, j, best, bj, bd2):
            best = tt
            bj = j
            bk = kk
            bd2 = d2
    rep = sensor_kernel(x, y, hx, hy, cphi, sphi, full, best, geo)
    if rep[5] != NONE or bj < 0:
        return rep[0], rep[5], rep[3], rep[4], rep[1], rep[2], -1
    return rep[0], bk, 0, 0, 0.0, 0.0, bj


@njit(error_model="numpy", _nrt=False, inline="always")
def _same_as(k, i, m, qx, qy, j, rep):
    """Is :func:`_sense`'s report ``rep`` the feature (kind, segment, copy, q, disc robot)?"""
    if j >= 0 or rep[6] >= 0:
        return j == rep[6] and k == rep[1]
    return same_feature(k, i, m, qx, qy, (0.0, rep[4], rep[5], rep[2], rep[3], rep[1]))


@njit(error_model="numpy", _nrt=False, inline="always")
def _same_rep(a, mi, mf, rep):
    """Is ``rep`` member a's held feature?"""
    return _same_as(mi[a, 0], mi[a, 1], mi[a, 2], mf[a, 0], mf[a, 1], mi[a, 7], rep)


@njit(error_model="numpy", _nrt=False, inline="always")
def _same_far(a, mi, mf, rep):
    """Is ``rep`` member a's slide's far feature?"""
    return _same_as(mi[a, 4], mi[a, 5], mi[a, 6], mf[a, 2], mf[a, 3], mi[a, 8], rep)


@njit(error_model="numpy", _nrt=False)
def _edge_motion(a, kind, j, P, L, prm):
    """Member a's edge ray (``kind``) against robot j's disc: (b, h, e×ẇ) with w = c_j − p,
    b = e·w, h = e×w and ẇ the two robots' relative velocity."""
    wx, wy = _w(a, j, P, L)
    th = P[a, 2]
    p = prm[a]
    ex, ey = _edge_dir(kind, math.cos(th), math.sin(th), p)
    vj = prm[j, P_V]
    dwx = vj * math.cos(P[j, 2]) - p[P_V] * math.cos(th)
    dwy = vj * math.sin(P[j, 2]) - p[P_V] * math.sin(th)
    return ex * wx + ey * wy, ex * wy - ey * wx, ex * dwy - ey * dwx


@njit(error_model="numpy", _nrt=False)
def _tangent_rate(a, kind, j, P, L, prm):
    """The turn rate that keeps member a's edge ray (``kind``) tangent to robot j's disc: with
    h = e×w, dh/dt = e×ẇ − (e·w)·θ̇ = 0 (Filippov's sliding motion on |h| = ρ)."""
    b, _h, exw = _edge_motion(a, kind, j, P, L, prm)
    return 0.0 if b == 0.0 else exw / b


@njit(error_model="numpy", _nrt=False)
def _sense_at(a, th, P, L, rho, p, geo, nb_start, nb_items):
    """:func:`_sense` with member a's heading θ instead of its own (its row restored after)."""
    keep = P[a, 2]
    P[a, 2] = th
    rep = _sense(a, P, L, rho, p, geo, nb_start, nb_items)
    P[a, 2] = keep
    return rep


@njit(error_model="numpy", _nrt=False)
def _side_headings(a, mi, mf, P, L, rho, prm):
    """Member a's headings just inside (near side) and just outside (far side) its slide's surface."""
    p = prm[a]
    th = P[a, 2]
    if mi[a, 7] < 0:
        qx = mf[a, 0]
        qy = mf[a, 1]
        sigma = mi[a, 1]
        bq = math.atan2(qy - P[a, 1], qx - P[a, 0])
        return bq - sigma * (p[P_PHI] - _SIDE_TURN), bq - sigma * (p[P_PHI] + _SIDE_TURN)
    # The ray turned away from the disc's centre misses it: by −sign(h).
    return th + mi[a, 3] * _SIDE_TURN, th - mi[a, 3] * _SIDE_TURN


@njit(error_model="numpy", _nrt=False)
def _slide_rate(a, mi, mf, P, L, prm):
    """θ̇ of member a's held slide at positions P."""
    if mi[a, 7] < 0:
        return bearing_rate(mf[a, 0], mf[a, 1], P[a, 0], P[a, 1], P[a, 2], prm[a])
    return _tangent_rate(a, mi[a, 1], mi[a, 7], P, L, prm)


@njit(error_model="numpy", _nrt=False)
def _exit_fn(a, mi, mf, P, L, rho, prm, geo):
    """Positive while member a's slide goes on: its rate strictly between the two sides' ω
    (near: the slide's own point, far: the far feature held), the sign its entry found."""
    p = prm[a]
    rate = _slide_rate(a, mi, mf, P, L, prm)
    n0, s0 = _scaled(a, mi[a, 0], mi[a, 1], mi[a, 2], mf[a, 0], mf[a, 1], mi[a, 7], P, L, rho, p, geo)
    n1, s1 = _scaled(a, mi[a, 4], mi[a, 5], mi[a, 6], mf[a, 2], mf[a, 3], mi[a, 8], P, L, rho, p, geo)
    sg = mi[a, 3]
    wn = law_omega(n0 / s0, p)
    wf = law_omega(n1 / s1, p)
    return min((rate - wn) * sg, (wf - rate) * sg)


@njit(error_model="numpy", _nrt=False)
def _slide_test(a, k0, i0, m0, qx0, qy0, j0, mi, mf, P, L, rho, prm, geo, nb_start, nb_items):
    """At member a's located switch between F0 (given) and its new feature (``mi``/``mf``), does
    an attracting Filippov slide begin? Only where the nearer of the two is a point on an edge
    ray: a wall vertex (or an edge crossing at a segment end), or the tangent point of an
    edge ray and a disc; the far side, sensed with the heading turned off it, must read
    farther (the reading jumps), and the slide's rate must lie strictly between the two
    sides' ω (both fields push onto the surface). On success the slide is written into
    member a's motion and True returned."""
    p = prm[a]
    if p[P_PHI] >= math.pi:
        return False
    k1, i1, m1, qx1, qy1, j1 = mi[a, 0], mi[a, 1], mi[a, 2], mf[a, 0], mf[a, 1], mi[a, 7]
    n0, s0 = _scaled(a, k0, i0, m0, qx0, qy0, j0, P, L, rho, p, geo)
    n1, s1 = _scaled(a, k1, i1, m1, qx1, qy1, j1, P, L, rho, p, geo)
    if n0 * s1 < n1 * s0:
        nk, ni, nm, nqx, nqy, nj = k0, i0, m0, qx0, qy0, j0
    else:
        nk, ni, nm, nqx, nqy, nj = k1, i1, m1, qx1, qy1, j1
    x = P[a, 0]
    y = P[a, 1]
    th = P[a, 2]
    if nj < 0:
        if nk != VERTEX and nk != EDGE_LEFT and nk != EDGE_RIGHT:
            return False
        qx, qy = feature_point(nk, ni, nm, nqx, nqy, x, y, th, p, geo)
        if nk != VERTEX:
            qx, qy, at_end = segment_end(ni, nm, qx, qy, geo)
            if not at_end:
                return False
        sigma = ray_side(qx, qy, x, y, th, p[P_PHI])
        if sigma == 0:
            return False
        c_near = math.hypot(qx - x, qy - y)
        rate = bearing_rate(qx, qy, x, y, th, p)
        sg = sigma
        th_far = math.atan2(qy - y, qx - x) - sigma * (p[P_PHI] + _SIDE_TURN)
    else:
        if nk != ROBOT_EDGE_LEFT and nk != ROBOT_EDGE_RIGHT:
            return False
        wx, wy = _w(a, nj, P, L)
        ex, ey = _edge_dir(nk, math.cos(th), math.sin(th), p)
        b = ex * wx + ey * wy
        h = ex * wy - ey * wx
        if abs(abs(h) - rho[nj]) > _TANGENT * (rho[nj] + b):
            return False
        sg = 1 if h > 0.0 else -1
        c_near = _disc_held(nk, wx, wy, th, rho[nj], p)
        rate = _tangent_rate(a, nk, nj, P, L, prm)
        th_far = th - sg * _SIDE_TURN
    far = _sense_at(a, th_far, P, L, rho, p, geo, nb_start, nb_items)
    if not (far[0] - c_near > _JUMP * p[P_R]):
        return False
    wn = law_omega(c_near, p)
    wf = law_omega(far[0], p)
    if not (sg * wn < sg * rate < sg * wf):
        return False
    if nj < 0:
        mi[a, 0] = SLIDE
        mi[a, 1] = sigma
        mi[a, 2] = 0
        mf[a, 0] = qx
        mf[a, 1] = qy
    else:
        mi[a, 0] = DISC_SLIDE
        mi[a, 1] = nk
        mi[a, 2] = 0
    mi[a, 7] = nj
    mi[a, 3] = sg
    _store(a, mi, mf, 4, 8, 2, far)
    return True


# --- the cluster's sub-step map --------------------------------------------------------------


@njit(error_model="numpy", _nrt=False)
def _sub(mem, X, K1, tau, Z, P, Kt, A, mi, mf, L, rho, prm, geo):
    """The cluster's RK4 sub-step of length τ from X with every member's feature held: Z.

    ``K1`` is the held field at X (the first stage, shared by every τ from one start);
    ``P`` the stage positions, ``Kt`` a stage's field, ``A`` the weighted sum (rows of the
    members only: clusters never share a row). Every stage reads all members' positions
    of that stage: no member moves first."""
    h2 = 0.5 * tau
    for a in mem:
        for c in range(3):
            A[a, c] = K1[a, c]
            P[a, c] = X[a, c] + h2 * K1[a, c]
    for stage in range(1, 4):
        for a in mem:
            f0, f1, f2 = _field(a, mi[a, 0], mi[a, 1], mi[a, 2], mf[a, 0], mf[a, 1], mi[a, 7], P, L, rho, prm, geo)
            Kt[a, 0] = f0
            Kt[a, 1] = f1
            Kt[a, 2] = f2
        w = 1.0 if stage == 3 else 2.0
        f = tau if stage == 2 else h2
        for a in mem:
            for c in range(3):
                A[a, c] += w * Kt[a, c]
                P[a, c] = X[a, c] + f * Kt[a, c]
    h6 = tau / 6.0
    for a in mem:
        for c in range(3):
            Z[a, c] = X[a, c] + h6 * A[a, c]


@njit(error_model="numpy", _nrt=False)
def _plain(mem, X, tau, Z, P, Kt, A, L, rho, prm, geo, nb_start, nb_items):
    """The cluster's RK4 sub-step with every member's exact reading at every stage (the fixed step's)."""
    for stage in range(4):
        for a in mem:
            src = X if stage == 0 else P
            s = _sense(a, src, L, rho, prm[a], geo, nb_start, nb_items)[0]
            th = src[a, 2]
            v = prm[a, P_V]
            Kt[a, 0] = v * math.cos(th)
            Kt[a, 1] = v * math.sin(th)
            Kt[a, 2] = law_omega(s, prm[a])
        w = 1.0 if (stage == 0 or stage == 3) else 2.0
        f = tau if stage == 2 else 0.5 * tau
        for a in mem:
            for c in range(3):
                A[a, c] = w * Kt[a, c] if stage == 0 else A[a, c] + w * Kt[a, c]
                P[a, c] = X[a, c] + f * Kt[a, c]
    for a in mem:
        for c in range(3):
            Z[a, c] = X[a, c] + tau / 6.0 * A[a, c]


@njit(error_model="numpy", _nrt=False)
def _fn(mode, a, target, gi, gf, tau, mem, X, K1, Z, P, Kt, A, mi, mf, L, rho, prm, geo):
    """Along the cluster's map z(τ): mode 0, member a's switching function to the feature
    (gi, gf) (kind, segment, copy, robot; qx, qy); mode 2, member a's slide exit
    (:func:`_exit_fn`); mode ±1, (kλ − x_a)·direction, kλ = target."""
    _sub(mem, X, K1, tau, Z, P, Kt, A, mi, mf, L, rho, prm, geo)
    if mode == 2:
        return _exit_fn(a, mi, mf, Z, L, rho, prm, geo)
    if mode == 0:
        return _switching(a, mi[a, 0], mi[a, 1], mi[a, 2], mf[a, 0], mf[a, 1], mi[a, 7],
                          gi[0], gi[1], gi[2], gf[0], gf[1], gi[3], Z, L, rho, prm[a], geo)
    return (target - Z[a, 0]) * mode


@njit(error_model="numpy", _nrt=False)
def _locate(mode, a, target, gi, gf, lo, flo, hi, fhi, mem, X, K1, Z, P, Kt, A, mi, mf, L, rho, prm, geo):
    """Chandrupatla's method on [lo, hi], f(lo) > 0 >= f(hi), as ``events._locate2`` (its steps,
    ``chandrupatla_step``, and its tolerance: a few ulps of τ); returns (end after the event,
    end before it)."""
    x = X[a, 0]
    y = X[a, 1]
    tol = 4.0 * _EPS * (hi + (1.0 + abs(x) + abs(y)) / prm[a, P_V])
    aa, fa, b, fb, c, fc, t = chandrupatla_start(lo, flo, hi, fhi)
    for it in range(_ROOT_ITER):
        xt = aa + t * (b - aa)
        ft = _fn(mode, a, target, gi, gf, xt, mem, X, K1, Z, P, Kt, A, mi, mf, L, rho, prm, geo)
        aa, fa, b, fb, c, fc, t, done = chandrupatla_step(aa, fa, b, fb, c, fc, xt, ft, lo, tol)
        if done:
            break
    return (aa, b) if fa < 0.0 else (b, aa)


@njit(error_model="numpy", _nrt=False)
def _bracket(a, gi, gf, rem, mem, X, K1, Z1, Z, P, Kt, A, mi, mf, L, rho, prm, geo):
    """Where along z(τ), 0 <= τ <= rem, member a's change to G happens: 0 (already at the start),
    the located instant, or −1 (no sign change, also at rem/4, rem/2, 3rem/4). Z1 = z(rem).
    Returns (that, the end before it of the root's final bracket)."""
    g0 = _switching(a, mi[a, 0], mi[a, 1], mi[a, 2], mf[a, 0], mf[a, 1], mi[a, 7],
                    gi[0], gi[1], gi[2], gf[0], gf[1], gi[3], X, L, rho, prm[a], geo)
    if g0 <= 0.0:
        return 0.0, 0.0
    lo = 0.0
    flo = g0
    hi = rem
    fhi = _switching(a, mi[a, 0], mi[a, 1], mi[a, 2], mf[a, 0], mf[a, 1], mi[a, 7],
                     gi[0], gi[1], gi[2], gf[0], gf[1], gi[3], Z1, L, rho, prm[a], geo)
    if fhi > 0.0:
        for q in range(1, 4):
            tq = rem * q / 4.0
            fq = _fn(0, a, 0.0, gi, gf, tq, mem, X, K1, Z, P, Kt, A, mi, mf, L, rho, prm, geo)
            if fq < 0.0:
                hi = tq
                fhi = fq
                break
            lo = tq
            flo = fq
    if fhi >= 0.0:
        return -1.0, -1.0
    return _locate(0, a, 0.0, gi, gf, lo, flo, hi, fhi, mem, X, K1, Z, P, Kt, A, mi, mf, L, rho, prm, geo)


@njit(error_model="numpy", _nrt=False)
def _probe(who, best, blo, mem, X, K1, Zp, Z, P, Kt, A, G, GF, gi, gf, mi, mf, L, rho, prm, geo, nb_start, nb_items):
    """A change that the trial's midpoint and end did not see can still come before the located
    one (a feature seen for less than half the piece: a member passing a wall's edge crossing
    on its way to another robot's disc). As the single robot's ``_first_switch``: every
    sliding-free member's sensor at τ/2 and just before τ, any change seen there located on
    [0, that point] (a few times over). ``Zp`` is scratch. Returns (who, τ, its bracket's
    end before it); the member's new feature goes to its row of G/GF."""
    moved = False
    for probe in range(2 * _PROBES):
        tp, moved = probe_time(probe, best, blo, moved)
        if tp < 0.0:
            break
        if tp == 0.0:
            continue  # within the located root's final bracket
        _sub(mem, X, K1, tp, Zp, P, Kt, A, mi, mf, L, rho, prm, geo)
        for a in mem:
            if mi[a, 3] != 0:
                continue  # sliding: its end is the exit function's root
            rep = _sense(a, Zp, L, rho, prm[a], geo, nb_start, nb_items)
            if _same_rep(a, mi, mf, rep):
                continue
            gi[0], gi[1], gi[2], gi[3] = rep[1], rep[2], rep[3], rep[6]
            gf[0], gf[1] = rep[4], rep[5]
            ta, tlo = _bracket(a, gi, gf, tp, mem, X, K1, Zp, Z, P, Kt, A, mi, mf, L, rho, prm, geo)
            if 0.0 <= ta < best:
                moved = True
                best = ta
                blo = tlo
                who = a
                _store(a, G, GF, 0, 3, 0, rep)
                if best <= 0.0:
                    break
    return who, best, blo


@njit(error_model="numpy", _nrt=False)
def _nudged(who, mem, X, K1, Z, P, Kt, A, mi, mf, L, rho, prm, geo, nb_start, nb_items, h):
    """Where member ``who``'s sensor still shows its old feature at its located switch (the
    sensor's slack), what it sees a hair further along the cluster's map with the features
    held (1e-12, 1e-9, 1e-6 of Δt; the single robot's ``_after``): (True, that report), or
    (False, the report at X). The trial's end can see a later feature than the one that
    follows the switch (a vertex leaving the sector onto its segment's edge crossing, then
    another robot's disc within the piece), so the trial's feature is the last resort.
    K1 and Z are overwritten (the next piece recomputes them)."""
    for a in mem:
        f0, f1, f2 = _field(a, mi[a, 0], mi[a, 1], mi[a, 2], mf[a, 0], mf[a, 1], mi[a, 7], X, L, rho, prm, geo)
        K1[a, 0] = f0
        K1[a, 1] = f1
        K1[a, 2] = f2
    for q in range(3):
        nudge = 1e-12 if q == 0 else (1e-9 if q == 1 else 1e-6)
        _sub(mem, X, K1, nudge * h, Z, P, Kt, A, mi, mf, L, rho, prm, geo)
        rep = _sense(who, Z, L, rho, prm[who], geo, nb_start, nb_items)
        if not _same_rep(who, mi, mf, rep):
            return True, rep
    return False, _sense(who, X, L, rho, prm[who], geo, nb_start, nb_items)


@njit(error_model="numpy", _nrt=False, inline="always")
def _store(a, ints, floats, k0, kj, q0, rep):
    """Row a := the feature of :func:`_sense`'s report ``rep``: kind, segment, copy at
    ``ints[a, k0:k0 + 3]``, the disc robot at ``ints[a, kj]``, q at ``floats[a, q0:q0 + 2]``."""
    ints[a, k0] = rep[1]
    ints[a, k0 + 1] = rep[2]
    ints[a, k0 + 2] = rep[3]
    ints[a, kj] = rep[6]
    floats[a, q0] = rep[4]
    floats[a, q0 + 1] = rep[5]


@njit(error_model="numpy", _nrt=False, inline="always")
def _finite(mem, Z):
    """True when every member's row of Z (three columns) is finite."""
    for a in mem:
        if not (math.isfinite(Z[a, 0]) and math.isfinite(Z[a, 1]) and math.isfinite(Z[a, 2])):
            return False
    return True


@njit(error_model="numpy", _nrt=False)
def _set_feature(a, mi, mf, rep):
    """Member a's held feature := the sensor report ``rep`` (as :func:`_sense` returns it); not sliding."""
    _store(a, mi, mf, 0, 7, 0, rep)
    mi[a, 3] = 0


@njit(error_model="numpy", _nrt=False)
def _tangency_cut(a, kind, j, X, K1, L, rho, prm, h):
    """The piece to try while member a sees robot j's disc on an edge ray: graded towards the
    tangency of the ray with the circle.

    There the reading t = b − √(ρ² − h²) (h = e×w) has an infinite derivative: with
    δ = ρ − |h| it goes as √δ, and δ is linear in time, so a piece that starts or ends at a
    tangency carries a square-root point, which RK4 integrates to order 1.5. Pieces are cut
    so that δ changes by at most the fraction ``_GRADE`` within one (geometric grading
    towards the singular instant), but never below ``_FLOOR_REL``·Δt·(Δt/0.1)^(5/3): one RK4
    step over √τ errs by O(τ^1.5), so that floor keeps the error O(Δt⁴).
    """
    b, hh, exw = _edge_motion(a, kind, j, X, L, prm)
    delta = rho[j] - abs(hh)
    rate = abs(exw - b * K1[a, 2])  # |dh/dt| = |dδ/dt| with the held field
    floor = _FLOOR_REL * h * (h / 0.1) ** (5.0 / 3.0)
    if rate == 0.0:
        return h
    return max(_GRADE * max(delta, 0.0) / rate, floor)


@njit(error_model="numpy", _nrt=False)
def _slides_after(mem, who, X, mi, mf, sw, L, rho, prm, geo, nb_start, nb_items):
    """After a piece, each sliding member (but the one whose event ended it) looks at both
    sides: a far side that sees another feature now tracks it (the slide's field does not
    read the far side, only its exit test does: not a switch of the flow); a feature nearer
    than the slide's point, seen with the heading as it is, ends the slide, at an instant
    not located: counted as unlocated."""
    for a in mem:
        if mi[a, 3] == 0 or a == who:
            continue
        p = prm[a]
        th_far = _side_headings(a, mi, mf, X, L, rho, prm)[1]
        far = _sense_at(a, th_far, X, L, rho, p, geo, nb_start, nb_items)
        if not _same_far(a, mi, mf, far):
            _store(a, mi, mf, 4, 8, 2, far)
        n0, s0 = _scaled(a, mi[a, 0], mi[a, 1], mi[a, 2], mf[a, 0], mf[a, 1], mi[a, 7], X, L, rho, p, geo)
        rep = _sense(a, X, L, rho, p, geo, nb_start, nb_items)
        if rep[0] < n0 / s0 - _JUMP * p[P_R]:
            _set_feature(a, mi, mf, rep)
            sw[a, 1] += 1


@njit(error_model="numpy", _nrt=False)
def _cluster_step(mem, X, mi, mf, sw, L, rho, prm, geo, nb_start, nb_items, lam, t0, K1, Z1, Z, P, Kt, A, G, GF,
                  gi, gf, buf_k, buf_v, buf_d, cnt):
    """Advance the cluster ``mem`` (robot indices) one grid step Δt, its members' switches located.

    ``mi``/``mf`` hold each member's feature between pieces and steps, ``sw`` its counts
    (located, unlocated); ``G``/``GF`` (integers kind, segment, copy, robot; floats qx, qy)
    the feature a member's sensor saw instead on the trial; ``K1`` … ``A`` the sub-step's
    scratch, ``gi``/``gf`` one feature's. Crossings go to the members' rows of the buffers
    from ``cnt[a]``. Every array is indexed by robot: clusters share no row.
    """
    h = prm[mem[0], P_DT]
    cap = buf_k.shape[1]
    done = 0.0
    pieces = 0
    stall = 0
    while done < h:
        rem = h - done
        pieces += 1
        for a in mem:
            f0, f1, f2 = _field(a, mi[a, 0], mi[a, 1], mi[a, 2], mf[a, 0], mf[a, 1], mi[a, 7], X, L, rho, prm, geo)
            K1[a, 0] = f0
            K1[a, 1] = f1
            K1[a, 2] = f2
        who = -1
        changed = False
        escape = stall >= _STALL or not _finite(mem, K1)
        if escape:
            # A configuration the switching functions cannot resolve (two switching surfaces
            # meeting at a corner) keeps relabelling without moving, or a held field that is
            # not finite here (an edge crossing's continuation at its pole; the single
            # robot's guard): step past it with the exact sensors, whose fields are bounded,
            # over a sub-step too short to matter, and count it.
            tau = min(rem, _ESCAPE * h)
            _plain(mem, X, tau, Z1, P, Kt, A, L, rho, prm, geo, nb_start, nb_items)
            sw[mem[0], 1] += 1
            stall = 0
        else:
            tau = rem
            for a in mem:
                if mi[a, 7] < 0:  # an edge ray grazing a segment: the single robot's stiffness cut
                    tau = min(tau, piece_length(X[a, 0], X[a, 1], X[a, 2], rem, mi[a, 0], mi[a, 1], mi[a, 2],
                                                mf[a, 0], mf[a, 1], prm[a], geo))
                elif mi[a, 0] == ROBOT_EDGE_LEFT or mi[a, 0] == ROBOT_EDGE_RIGHT:
                    tau = min(tau, _tangency_cut(a, mi[a, 0], mi[a, 7], X, K1, L, rho, prm, h))
            # Each member's sensor at the trial's midpoint and end (as the single robot's
            # trial, which senses stage 3's point and the end).
            _sub(mem, X, K1, 0.5 * tau, Z, P, Kt, A, mi, mf, L, rho, prm, geo)
            _sub(mem, X, K1, tau, Z1, P, Kt, A, mi, mf, L, rho, prm, geo)
            for a in mem:
                G[a, 0] = _UNCHANGED
                if mi[a, 3] != 0:
                    # Sliding: its sensor chatters across the surface; the slide's end is the
                    # exit function's root (a nearer feature, or the far side's change, is
                    # looked at after the piece).
                    e0 = _exit_fn(a, mi, mf, X, L, rho, prm, geo)
                    e1 = _exit_fn(a, mi, mf, Z1, L, rho, prm, geo)
                    if e0 <= 0.0 or e1 <= 0.0:
                        G[a, 0] = _EXIT
                        changed = True
                    continue
                for src in range(2):
                    rep = _sense(a, Z1 if src == 0 else Z, L, rho, prm[a], geo, nb_start, nb_items)
                    if not _same_rep(a, mi, mf, rep):
                        _store(a, G, GF, 0, 3, 0, rep)
                        changed = True
                        break
            if changed and pieces <= _MAX_PIECES:
                best = math.inf
                blo = 0.0
                for a in mem:
                    if G[a, 0] == _UNCHANGED:
                        continue
                    if G[a, 0] == _EXIT:
                        e0 = _exit_fn(a, mi, mf, X, L, rho, prm, geo)
                        e1 = _exit_fn(a, mi, mf, Z1, L, rho, prm, geo)
                        ta = -1.0
                        if e0 <= 0.0:
                            ta = 0.0
                        elif e1 <= 0.0:
                            ta = _locate(2, a, 0.0, gi, gf, 0.0, e0, tau, e1, mem, X, K1, Z, P, Kt, A, mi, mf, L,
                                         rho, prm, geo)[0]
                        if 0.0 <= ta < best:
                            best = ta
                            blo = ta
                            who = a
                        continue
                    for c in range(4):
                        gi[c] = G[a, c]
                    gf[0] = GF[a, 0]
                    gf[1] = GF[a, 1]
                    ta, tlo = _bracket(a, gi, gf, tau, mem, X, K1, Z1, Z, P, Kt, A, mi, mf, L, rho, prm, geo)
                    if 0.0 <= ta < best:
                        best = ta
                        blo = tlo
                        who = a
                if who >= 0 and best > 0.0:
                    # Z1 is free: the piece's end is recomputed below.
                    who, best, blo = _probe(who, best, blo, mem, X, K1, Z1, Z, P, Kt, A, G, GF, gi, gf, mi, mf, L,
                                            rho, prm, geo, nb_start, nb_items)
                if who >= 0:
                    tau = best
                    if tau == 0.0:
                        for a in mem:
                            for c in range(3):
                                Z1[a, c] = X[a, c]
                    else:
                        _sub(mem, X, K1, tau, Z1, P, Kt, A, mi, mf, L, rho, prm, geo)
                        sw[who, 0] += 1
            if changed and who < 0:
                # Nothing bracketed (a stage point off the solution saw the change, or a
                # switch and back within the piece), or past the piece budget: the piece is
                # taken whole and relabelled from the sensors at its end; changes counted.
                for a in mem:
                    if mi[a, 3] == 0 and not _same_rep(a, mi, mf, _sense(a, Z1, L, rho, prm[a], geo, nb_start,
                                                                         nb_items)):
                        sw[a, 1] += 1
        if not escape and not _finite(mem, Z1):
            # A sub-step whose stages met a held continuation's pole (the single robot's
            # guard): the exact sensors over a sliver, or past the piece budget the rest of
            # the step, and count it.
            escape = True
            who = -1
            tau = rem if pieces > _MAX_PIECES else min(rem, _ESCAPE * h)
            _plain(mem, X, tau, Z1, P, Kt, A, L, rho, prm, geo, nb_start, nb_items)
            sw[mem[0], 1] += 1
        if lam > 0.0 and tau > 0.0:
            for a in mem:
                if cnt[a] >= cap:
                    continue
                kk, d, f = crossing(X[a, 0], Z1[a, 0], section_cell(X[a, 0], lam), section_cell(Z1[a, 0], lam), lam)
                if d == NO_CROSSING:
                    continue
                if escape:
                    # Stepped with the exact sensors, no held map to locate it on: MODEL.md's
                    # linear interpolation across the piece (the single robot's).
                    tc = f * tau
                    yc = X[a, 1] + f * (Z1[a, 1] - X[a, 1])
                    thc = X[a, 2] + f * (Z1[a, 2] - X[a, 2])
                else:
                    target = kk * lam
                    f0 = (target - X[a, 0]) * d
                    f1 = (target - Z1[a, 0]) * d
                    tc = 0.0  # x starts exactly on the line
                    if f0 > 0.0 and f1 <= 0.0:
                        tc = _locate(d, a, target, gi, gf, 0.0, f0, tau, f1, mem, X, K1, Z, P, Kt, A, mi, mf, L,
                                     rho, prm, geo)[0]
                    _sub(mem, X, K1, tc, Z, P, Kt, A, mi, mf, L, rho, prm, geo)
                    yc = Z[a, 1]
                    thc = Z[a, 2]
                buf_k[a, cnt[a]] = int(kk)
                buf_v[a, cnt[a], 0] = t0 + done + tc
                buf_v[a, cnt[a], 1] = yc
                buf_v[a, cnt[a], 2] = wrap_angle(thc)
                buf_d[a, cnt[a]] = d
                cnt[a] += 1
        for a in mem:
            for c in range(3):
                X[a, c] = Z1[a, c]
        if tau > 0.0 and not escape:
            _slides_after(mem, who, X, mi, mf, sw, L, rho, prm, geo, nb_start, nb_items)
        if who >= 0 and G[who, 0] == _EXIT:
            # Leave to the side whose own field points away from the surface: the near side
            # when sg·(rate − ω_near) < 0, else the far feature the slide tracked.
            p = prm[who]
            n0, s0 = _scaled(who, mi[who, 0], mi[who, 1], mi[who, 2], mf[who, 0], mf[who, 1], mi[who, 7], X, L,
                             rho, p, geo)
            if mi[who, 3] * (_slide_rate(who, mi, mf, X, L, prm) - law_omega(n0 / s0, p)) < 0.0:
                th_near = _side_headings(who, mi, mf, X, L, rho, prm)[0]
                _set_feature(who, mi, mf, _sense_at(who, th_near, X, L, rho, p, geo, nb_start, nb_items))
            else:
                mi[who, 0] = mi[who, 4]
                mi[who, 1] = mi[who, 5]
                mi[who, 2] = mi[who, 6]
                mi[who, 7] = mi[who, 8]
                mf[who, 0] = mf[who, 2]
                mf[who, 1] = mf[who, 3]
                mi[who, 3] = 0
        elif who >= 0:
            # The located member's feature just after its switch: its sensor's, or where the
            # sensor's slack still shows the old feature there, its sensor's a hair further
            # along (_nudged), else the one its trial saw.
            k0, i0, m0, qx0, qy0, j0 = mi[who, 0], mi[who, 1], mi[who, 2], mf[who, 0], mf[who, 1], mi[who, 7]
            rep = _sense(who, X, L, rho, prm[who], geo, nb_start, nb_items)
            found = False
            if _same_rep(who, mi, mf, rep):
                found, rep = _nudged(who, mem, X, K1, Z, P, Kt, A, mi, mf, L, rho, prm, geo, nb_start, nb_items, h)
            if not found and _same_rep(who, mi, mf, rep):
                mi[who, 0] = G[who, 0]
                mi[who, 1] = G[who, 1]
                mi[who, 2] = G[who, 2]
                mi[who, 7] = G[who, 3]
                mf[who, 0] = GF[who, 0]
                mf[who, 1] = GF[who, 1]
            else:
                _set_feature(who, mi, mf, rep)
            if _slide_test(who, k0, i0, m0, qx0, qy0, j0, mi, mf, X, L, rho, prm, geo, nb_start, nb_items):
                sw[who, 2] += 1
        elif escape or changed:
            for a in mem:
                if escape or mi[a, 3] == 0:
                    _set_feature(a, mi, mf, _sense(a, X, L, rho, prm[a], geo, nb_start, nb_items))
        stall = stall + 1 if tau <= _NO_PROGRESS * h else 0
        done = h if tau >= rem else done + tau


# --- the grid steps ----------------------------------------------------------------------------


@njit(error_model="numpy", _nrt=False)
def _advance_cluster(c, cl_start, cl_items, X, mi, mf, sw, L, rho, prm, geo, nb_start, nb_items, lam, t0,
                     K1, Z1, Z, P, Kt, A, G, GF, GW, GWF, buf_k, buf_v, buf_d, cnt):
    mem = cl_items[cl_start[c]:cl_start[c + 1]]
    a = mem[0]
    if mem.shape[0] == 1:
        # Alone: the single robot's event step, its motion carried from its last step alone
        # (re-sensed after a cluster's disc, or at the start).
        p = prm[a]
        if mi[a, 0] < 0 or mi[a, 7] >= 0 or (mi[a, 3] != 0 and mi[a, 8] >= 0):
            k, i, m, qx, qy = sense_feature(X[a, 0], X[a, 1], X[a, 2], p, geo)
            sg = 0
            fk, fi, fm, fqx, fqy = k, i, m, qx, qy
        else:
            k, i, m, sg, fk, fi, fm = mi[a, 0], mi[a, 1], mi[a, 2], mi[a, 3], mi[a, 4], mi[a, 5], mi[a, 6]
            qx, qy, fqx, fqy = mf[a, 0], mf[a, 1], mf[a, 2], mf[a, 3]
        (x, y, th, k, i, m, qx, qy, sg, fk, fi, fm, fqx, fqy,
         n_c, loc, unloc, slides) = event_step(X[a, 0], X[a, 1], X[a, 2], k, i, m, qx, qy, sg, fk, fi, fm, fqx, fqy,
                                               p, geo, lam, t0, buf_k, buf_v, buf_d, a, cnt[a])
        X[a, 0] = x
        X[a, 1] = y
        X[a, 2] = th
        mi[a, 0] = k
        mi[a, 1] = i
        mi[a, 2] = m
        mi[a, 3] = sg
        mi[a, 4] = fk
        mi[a, 5] = fi
        mi[a, 6] = fm
        mi[a, 7] = -1
        mi[a, 8] = -1
        mf[a, 0] = qx
        mf[a, 1] = qy
        mf[a, 2] = fqx
        mf[a, 3] = fqy
        cnt[a] = n_c
        sw[a, 0] += loc
        sw[a, 1] += unloc
        sw[a, 2] += slides
        return
    for b in mem:
        if mi[b, 0] < 0:
            _set_feature(b, mi, mf, _sense(b, X, L, rho, prm[b], geo, nb_start, nb_items))
        sw[b, 3] += 1
    _cluster_step(mem, X, mi, mf, sw, L, rho, prm, geo, nb_start, nb_items, lam, t0, K1, Z1, Z, P, Kt, A, G, GF,
                  GW[a], GWF[a], buf_k, buf_v, buf_d, cnt)


@njit(error_model="numpy", parallel=True)
def _clusters_parallel(n_cl, cl_start, cl_items, X, mi, mf, sw, L, rho, prm, geo, nb_start, nb_items, lam, t0,
                       sf, s2, si, buf_k, buf_v, buf_d, cnt):
    for c in prange(n_cl):
        _advance_cluster(c, cl_start, cl_items, X, mi, mf, sw, L, rho, prm, geo, nb_start, nb_items, lam, t0,
                         sf[0], sf[1], sf[2], sf[3], sf[4], sf[5], si[0], s2[0], si[1], s2[1],
                         buf_k, buf_v, buf_d, cnt)


@njit(error_model="numpy", _nrt=False)
def _clusters_serial(n_cl, cl_start, cl_items, X, mi, mf, sw, L, rho, prm, geo, nb_start, nb_items, lam, t0,
                     sf, s2, si, buf_k, buf_v, buf_d, cnt):
    for c in range(n_cl):
        _advance_cluster(c, cl_start, cl_items, X, mi, mf, sw, L, rho, prm, geo, nb_start, nb_items, lam, t0,
                         sf[0], sf[1], sf[2], sf[3], sf[4], sf[5], si[0], s2[0], si[1], s2[1],
                         buf_k, buf_v, buf_d, cnt)


def step_scratch(n: int):
    """The steps' scratch: (6, n, 3) and (2, n, 2) floats, (2, n, 4) integers."""
    return np.zeros((6, n, 3)), np.zeros((2, n, 2)), np.zeros((2, n, 4), np.int64)


@njit(error_model="numpy")
def events_steps(X, n0, n_steps, prm, rho, geo, L, C, lam, mi, mf, sw, sf, s2, si, buf_k, buf_v, buf_d, cnt,
                 status, parallel):
    """Advance the swarm X up to ``n_steps`` grid steps from step ``n0``; returns the steps taken.

    Stops early when a robot's crossing buffer has room for fewer than two more (a step
    crosses at most one line forward and one back), or when a state stops being finite
    (``status`` = robot, step, state, as the fixed-step swarm's).
    """
    n = X.shape[0]
    cap = buf_k.shape[1]
    dt = prm[0, P_DT]
    for s in range(n_steps):
        if lam > 0.0 and cnt.max() + 2 > cap:
            return s
        nb_start, nb_items, cl_start, cl_items = neighbours(X, L, C)
        n_cl = cl_start.shape[0] - 1
        t0 = (n0 + s) * dt
        if parallel:
            _clusters_parallel(n_cl, cl_start, cl_items, X, mi, mf, sw, L, rho, prm, geo, nb_start, nb_items, lam,
                               t0, sf, s2, si, buf_k, buf_v, buf_d, cnt)
        else:
            _clusters_serial(n_cl, cl_start, cl_items, X, mi, mf, sw, L, rho, prm, geo, nb_start, nb_items, lam,
                             t0, sf, s2, si, buf_k, buf_v, buf_d, cnt)
        for a in range(n):
            if not (abs(X[a, 0]) < math.inf and abs(X[a, 1]) < math.inf and abs(X[a, 2]) < math.inf):
                status[0] = a
                status[1] = n0 + s + 1
                for c in range(3):
                    status[2 + c] = X[a, c]
                return s + 1
    return n_steps
