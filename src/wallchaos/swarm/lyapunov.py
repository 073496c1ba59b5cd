"""The swarm's largest Lyapunov exponent: two trajectories of the whole swarm state, renormalised.

The method is the single robot's (:mod:`wallchaos.measures.lyapunov`) on the state of
all N robots at once, a vector of N·N_STATE numbers: a reference swarm and a copy displaced
by ``d0`` (Euclidean norm over every robot's x, y, θ) are integrated side by side with the
swarm's own synchronous step (:func:`wallchaos.swarm.step.run_chunk`, exact mutual
sensing at every stage); every ``renorm`` time units the separation d is measured,
``log(d/d0)`` accumulated and the copy pulled back to distance d0 along the separation.
After the ``transient`` fraction the sum divided by the elapsed time is the largest
exponent. The default first perturbation puts (1, 1, 1)/√3 on every robot (normalised
over the swarm), so for N = 1 every number is the single robot's, bit for bit; a robot
that never sees another follows its own trajectory bit for bit, so a swarm spread out of
range measures the largest of its robots' exponents.

Where the perturbation lives: at each renormalisation the separation's weight on robot i is
``w_i = |δ_i|² / |δ|²`` (δ_i that robot's rows of the separation). The participation ratio
``PR = 1 / Σ w_i²`` runs from 1 (one robot carries it all) to N (spread evenly): chaos of
a few individuals has PR ≈ their number, collective chaos PR of order N. The mean
weights ``share`` tell which robots carry it.

Cost: one copy doubles the swarm run, plus an O(N) renormalisation every ``renorm``
(benchmarks/bench_swarm_lyapunov.py). ``transverse=True`` adds a second copy whose
separation loses its component along the swarm's flow vector at each renormalisation (a
common time shift is neutral), as the single robot's ``transverse`` exponent: about three
runs' cost.

Ensembles of initial conditions (``members``) run in parallel, one member per thread, for
swarms smaller than ``config.SWARM_PARALLEL_MIN`` (whose steps run on one thread); larger
swarms run member after member with the robots spread over the threads.
"""

from __future__ import annotations

import math

import numba
import numpy as np
import xarray as xr
from numba import prange

from wallchaos import config
from wallchaos._numba_cache import njit
from wallchaos.integrate.renormalise import default_d0, resolve_d0
from wallchaos.labels import label
from wallchaos.model.params import TRANSIENT, ParameterError, check_positive, check_range, check_steps
from wallchaos.model.rows import N_STATE, S_THETA, S_X, S_Y, state_rows
from wallchaos.swarm.events import N_MOTION_F, N_MOTION_I, N_SWITCHES, cluster_reach, events_steps, held_field
from wallchaos.swarm.run import SWITCH_COUNTS, _threads, engine_constants
from wallchaos.swarm.setup import SwarmSetup, build_setup
from wallchaos.swarm.step import run_chunk, sense_serial, step_scratch

__all__ = ["swarm_lyapunov", "default_d0", "setup_lyapunov", "member_states", "finite_time", "participation_ratio",
           "confidence_interval", "interval_steps"]

#: ``every`` handed to run_chunk: it records step 0 only (into a one-row buffer), never again.
_NEVER = 2 ** 62

# Layout of a member's result row.
O_FLOW = 0
O_TRANS = 1
O_INTERVALS = 2
O_COLLAPSE = 3
O_PR = 4
N_OUT = 5


@njit(_nrt=False)
def participation_ratio(sep, weights):
    """1 / Σ w_i² of the weights w_i = |sep_i|² / |sep|² (rows of ``sep`` = robots), into ``weights``.

    Returns (PR, |sep|); a vanished separation gives PR = 0 and weights 0.
    """
    n = sep.shape[0]
    d2 = 0.0
    for i in range(n):
        a = 0.0
        for c in range(sep.shape[1]):
            a += sep[i, c] * sep[i, c]
        weights[i] = a
        d2 += a
    if not (d2 > 0.0 and d2 < math.inf):
        for i in range(n):
            weights[i] = 0.0
        return 0.0, math.sqrt(d2)
    q = 0.0
    for i in range(n):
        weights[i] /= d2
        q += weights[i] * weights[i]
    return 1.0 / q, math.sqrt(d2)


@njit(_nrt=False)
def _pull_back(ref, copy, sep, d, d0, u, uhat, floor):
    """The copy moved to ref + d0·sep/d; a vanished separation re-seeds it along u (returns 1).

    A robot whose part of the renormalised separation is below ``floor``·d0 gets
    ``floor``·d0 along its own direction ``uhat`` added: robots out of each other's range
    evolve apart, and a robot whose part has decayed to nothing in the rounding of its
    position could never show that it has become the most unstable one (the copy would
    be bitwise the reference there). The added weight is at most floor² per robot.
    """
    if not (d > 0.0 and d < math.inf):
        for i in range(ref.shape[0]):
            for c in range(N_STATE):
                copy[i, c] = ref[i, c] + d0 * u[i, c]
        return 0.0, 1
    f = d0 / d
    lo = floor * d0
    for i in range(ref.shape[0]):
        a = 0.0
        for c in range(N_STATE):
            a += (sep[i, c] * f) ** 2
        top = lo if a < lo * lo else 0.0
        for c in range(N_STATE):
            copy[i, c] = ref[i, c] + (sep[i, c] * f + top * uhat[i, c])
    return math.log(d / d0), 0


@njit(_nrt=False)
def _start(X, Y, Z, d0, u, share, out):
    """Both copies at X + d0·u; the sums of ``share`` and ``out`` at zero."""
    for i in range(X.shape[0]):
        share[i] = 0.0
        for c in range(N_STATE):
            Y[i, c] = X[i, c] + d0 * u[i, c]
            Z[i, c] = Y[i, c]
    for k in range(N_OUT):
        out[k] = 0.0


@njit
def _member(X, u, uhat, floor, d0, n_renorm, n_skip, n_int, prm, rho, geo, L, side, reach, max_cells, stiff, transverse,
            hist, share, out):
    """Two-trajectory sums of one swarm from state X (advanced in place); see the module.

    ``hist`` (measured intervals, 3): log(d/d0) of the flow copy, its participation ratio,
    log(d/d0) of the transverse copy; ``share`` (n,): summed weights; ``out``: O_* slots.
    """
    n = X.shape[0]
    g, cell_of, cstart, items, K, P1, P2, rep_s, rep_seen, rep_kind, rep_seg, rep_ov = step_scratch(n, max_cells)
    rec_f = np.empty((1, n, 4))
    rec_i = np.empty((1, n, 4), np.int64)
    cross_n = np.zeros(n, np.int64)
    cross_k = np.empty((n, 1), np.int64)
    cross_v = np.empty((n, 1, 3))
    cross_d = np.empty((n, 1), np.int8)
    Y = np.empty((n, N_STATE))
    Z = np.empty((n, N_STATE))
    sep = np.empty((n, N_STATE))
    wgt = np.empty(n)
    _start(X, Y, Z, d0, u, share, out)
    n_meas = 0  # the sums accumulate in out, divided once at the end (_finish)
    for m in range(n_int):
        n0 = m * n_renorm
        # lam = 0: no section crossings, so every chunk runs its n_renorm steps; the
        # scratch is rebuilt at every step, so the trajectories share it.
        for which in range(3 if transverse else 2):
            S = X if which == 0 else (Y if which == 1 else Z)
            run_chunk(S, n0, n_renorm, _NEVER, prm, rho, geo, L, side,
                      reach, max_cells, 0.0, stiff, g, cell_of, cstart, items, K, P1, P2, rep_s, rep_seen, rep_kind,
                      rep_seg, rep_ov, rec_f, rec_i, cross_n, cross_k, cross_v, cross_d)
        measured = n0 >= n_skip
        for i in range(n):
            for c in range(N_STATE):
                sep[i, c] = Y[i, c] - X[i, c]
        pr, d = participation_ratio(sep, wgt)
        la, col = _pull_back(X, Y, sep, d, d0, u, uhat, floor)
        out[O_COLLAPSE] += col
        lb = 0.0
        if transverse:
            # The swarm's flow vector at the reference: stage-0 derivatives of every robot.
            sense_serial(X, prm, rho, geo, L, side, max_cells, g, cell_of, cstart, items, stiff, K,
                         rep_s, rep_seen, rep_kind, rep_seg, rep_ov, P1)
            lb, col = _pull_back_transverse(X, Z, sep, K[0], d0, u, uhat, floor)
            out[O_COLLAPSE] += col
        if measured:
            n_meas = _measure(hist, share, out, n_meas, la, pr, lb, wgt)
    _finish(share, out, n_meas)


@njit(_nrt=False)
def _pull_back_transverse(X, Z, sep, F, d0, u, uhat, floor):
    """The transverse copy Z pulled back: its separation less its component along the swarm's
    flow vector F (rows of robots; a common time shift is neutral). Returns (log(d/d0), collapsed)."""
    n = X.shape[0]
    num = 0.0
    den = 0.0
    for i in range(n):
        for c in range(N_STATE):
            sep[i, c] = Z[i, c] - X[i, c]
            num += sep[i, c] * F[i, c]
            den += F[i, c] * F[i, c]
    f = num / den if den > 0.0 else 0.0
    d2 = 0.0
    for i in range(n):
        for c in range(N_STATE):
            sep[i, c] -= f * F[i, c]
            d2 += sep[i, c] * sep[i, c]
    return _pull_back(X, Z, sep, math.sqrt(d2), d0, u, uhat, floor)


@njit(_nrt=False)
def _measure(hist, share, out, n_meas, la, pr, lb, wgt):
    """One measured interval into the sums (and ``hist`` while it has rows); returns the new count."""
    if n_meas < hist.shape[0]:
        hist[n_meas, 0] = la
        hist[n_meas, 1] = pr
        hist[n_meas, 2] = lb
    for i in range(share.shape[0]):
        share[i] += wgt[i]
    out[O_FLOW] += la
    out[O_TRANS] += lb
    out[O_PR] += pr
    return n_meas + 1


@njit(_nrt=False)
def _finish(share, out, n_meas):
    """The sums of n_meas intervals: the participation ratio and the shares as means."""
    out[O_INTERVALS] = n_meas
    out[O_PR] = out[O_PR] / n_meas if n_meas > 0 else math.nan
    for i in range(share.shape[0]):
        share[i] = share[i] / n_meas if n_meas > 0 else math.nan


@njit
def _member_events(X, u, uhat, floor, d0, n_renorm, n_skip, n_int, prm, rho, geo, L, C, transverse, parallel,
                   hist, share, out, sw):
    """:func:`_member` with every trajectory advanced by the event-located swarm
    (:func:`wallchaos.swarm.events.events_steps`), each with its own held motion.

    A copy moved by the renormalisation senses its features afresh (as the single robot's
    events exponent); the transverse projection removes the reference's held field
    (:func:`wallchaos.swarm.events.held_field`). ``sw`` (n, N_SWITCHES) receives the
    reference's switch counts. A state that stops being finite ends the sums with NaN.
    """
    n = X.shape[0]
    mi = np.full((3, n, N_MOTION_I), -1, np.int64)
    mf = np.zeros((3, n, N_MOTION_F))
    sws = np.zeros((3, n, N_SWITCHES), np.int64)
    sf = np.zeros((6, n, 3))
    s2 = np.zeros((2, n, 2))
    si = np.zeros((2, n, 4), np.int64)
    buf_k = np.empty((n, 1), np.int64)
    buf_v = np.empty((n, 1, 3))
    buf_d = np.empty((n, 1), np.int8)
    cnt = np.zeros(n, np.int64)
    status = np.full(N_STATE + 2, -1.0)
    S3 = np.empty((3, n, N_STATE))
    sep = np.empty((n, N_STATE))
    F = np.empty((n, N_STATE))
    wgt = np.empty(n)
    ref = S3[0]
    ref[:, :] = X[:, :N_STATE]
    _start(X, S3[1], S3[2], d0, u, share, out)
    n_meas = 0
    for m in range(n_int):
        n0 = m * n_renorm
        for which in range(3 if transverse else 2):
            events_steps(S3[which], n0, n_renorm, prm, rho, geo, L, C, 0.0, mi[which], mf[which], sws[which], sf,
                         s2, si, buf_k, buf_v, buf_d, cnt, status, parallel)
            if status[0] >= 0:
                for k in range(N_OUT):
                    out[k] = math.nan
                for i in range(n):
                    share[i] = math.nan
                return
        for i in range(n):
            for c in range(N_STATE):
                sep[i, c] = S3[1, i, c] - ref[i, c]
        pr, d = participation_ratio(sep, wgt)
        la, col = _pull_back(ref, S3[1], sep, d, d0, u, uhat, floor)
        out[O_COLLAPSE] += col
        mi[1, :, 0] = -1  # moved: its features sensed afresh at its next step
        lb = 0.0
        if transverse:
            held_field(ref, mi[0], mf[0], L, rho, prm, geo, F)
            lb, col = _pull_back_transverse(ref, S3[2], sep, F, d0, u, uhat, floor)
            out[O_COLLAPSE] += col
            mi[2, :, 0] = -1
        if n0 >= n_skip:
            n_meas = _measure(hist, share, out, n_meas, la, pr, lb, wgt)
    _finish(share, out, n_meas)
    for i in range(n):
        for c in range(N_STATE):
            X[i, c] = ref[i, c]
        for c in range(N_SWITCHES):
            sw[i, c] = sws[0, i, c]


@njit(parallel=True)
def _members_parallel(X0, u, uhat, floor, d0, n_renorm, n_skip, n_int, prm, rho, geo, L, side, reach, max_cells, stiff,
                      transverse, hist, share, out):
    """One member per thread (members' steps then run on their own thread: small swarms only)."""
    for k in prange(X0.shape[0]):
        _member(X0[k], u[k], uhat[k], floor, d0, n_renorm, n_skip, n_int, prm, rho, geo, L, side, reach,
                max_cells, stiff, transverse, hist[k], share[k], out[k])


@njit
def _members_serial(X0, u, uhat, floor, d0, n_renorm, n_skip, n_int, prm, rho, geo, L, side, reach, max_cells, stiff,
                    transverse, hist, share, out):
    """Member after member, each step's robots spread over the threads (large swarms)."""
    for k in range(X0.shape[0]):
        _member(X0[k], u[k], uhat[k], floor, d0, n_renorm, n_skip, n_int, prm, rho, geo, L, side, reach,
                max_cells, stiff, transverse, hist[k], share[k], out[k])


@njit(parallel=True)
def _members_events_parallel(X0, u, uhat, floor, d0, n_renorm, n_skip, n_int, prm, rho, geo, L, C, transverse, hist,
                             share, out, sw):
    """Events: one member per thread, each member's clusters on its thread (small swarms)."""
    for k in prange(X0.shape[0]):
        _member_events(X0[k], u[k], uhat[k], floor, d0, n_renorm, n_skip, n_int, prm, rho, geo, L, C, transverse,
                       False, hist[k], share[k], out[k], sw[k])


@njit
def _members_events_serial(X0, u, uhat, floor, d0, n_renorm, n_skip, n_int, prm, rho, geo, L, C, transverse, hist,
                           share, out, sw):
    """Events: member after member, each step's clusters spread over the threads (large swarms)."""
    for k in range(X0.shape[0]):
        _member_events(X0[k], u[k], uhat[k], floor, d0, n_renorm, n_skip, n_int, prm, rho, geo, L, C, transverse,
                       True, hist[k], share[k], out[k], sw[k])


# --- validation and set-up ---------------------------------------------------------------


def interval_steps(dt: float, steps: int, *, renorm=config.LYAP_RENORM, transient=TRANSIENT) -> tuple[int, int, int]:
    """``(n_renorm, n_skip, n_intervals)`` in RK4 steps, validated: the one rule of every two-trajectory
    exponent (:func:`wallchaos.measures.lyapunov.method_steps` is this); n_skip is
    ``sweep.grid.transient_drop``'s ceil(transient·steps)."""
    renorm = check_positive("renorm", renorm)
    transient = check_range("transient", transient, 0.0, 1.0, lo_open=False, hi_open=True)
    n_renorm = int(round(renorm / dt))
    if n_renorm < 1:
        raise ParameterError(f"renorm must be >= dt/2 = {dt / 2:g} (one RK4 step), got {renorm!r}")
    n_skip = int(math.ceil(transient * steps - 1e-9))
    n_int = steps // n_renorm
    if n_int - (-(-n_skip // n_renorm)) < 1:
        raise ParameterError(
            f"the run ({steps} steps) is too short to measure an exponent: with renorm = {renorm:g} "
            f"({n_renorm} steps) and transient = {transient:g} it leaves no interval after the transient")
    return n_renorm, n_skip, n_int


def _perturbations(perturbation, n: int, members: int, seed) -> np.ndarray:
    """(members, n, N_STATE) unit vectors over the whole swarm state (x, y, θ slots only)."""
    out = np.zeros((members, n, N_STATE))
    slots = [S_X, S_Y, S_THETA]
    if isinstance(perturbation, str):
        if perturbation != "random":
            raise ParameterError(f"perturbation must be 3 numbers, an (n, 3) array or 'random', got {perturbation!r}")
        rng = np.random.default_rng(None if seed is None else [int(seed), 7])
        out[:, :, slots] = rng.normal(size=(members, n, 3))
    else:
        p = np.asarray(config.LYAP_PERTURBATION if perturbation is None else perturbation, dtype=np.float64)
        if p.shape == (3,):
            p = np.broadcast_to(p, (n, 3))
        if p.shape != (n, 3) or not np.isfinite(p).all() or not np.linalg.norm(p) > 0:
            raise ParameterError(f"perturbation must be 3 finite numbers or an (n = {n}, 3) array, not all zero, "
                                 f"got shape {np.shape(perturbation)}")
        out[:, :, slots] = p
    norms = np.sqrt((out ** 2).sum(axis=(1, 2)))
    return out / norms[:, None, None]


def _robot_directions(u: np.ndarray) -> np.ndarray:
    """Each robot's part of u as a unit vector ((1, 1, 1)/√3 where its part is zero)."""
    norms = np.sqrt((u ** 2).sum(axis=2, keepdims=True))
    fallback = np.zeros(N_STATE)
    fallback[[S_X, S_Y, S_THETA]] = 1.0 / math.sqrt(3.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(norms > 0, u / norms, fallback)


def member_states(setup: SwarmSetup, members: int, *, seed=None, band=None) -> np.ndarray:
    """Starting states (members, n, N_STATE) of an ensemble: member 0 is the setup's own start,
    the others random placements (seeded by ``(seed, k)``) with the setup's robots."""
    members = check_steps("members", members)
    rb = setup.robots
    X0 = np.empty((members, setup.n, N_STATE))
    X0[0] = state_rows({k: rb[k] for k in ("phi", "x0", "y0", "theta0")})
    same = {k: list(rb[k]) for k in ("phi", "v", "alpha", "R", "r", "radius", "theta0")}
    for k in range(1, members):
        s = build_setup(setup.wall, n=setup.n, periods=setup.periods, placement="random", band=band,
                        seed=np.random.SeedSequence([0 if seed is None else int(seed), k]).generate_state(1)[0],
                        steps=setup.steps, dt=setup.dt, **same)
        X0[k] = state_rows({q: s.robots[q] for q in ("phi", "x0", "y0", "theta0")})
    return X0


def confidence_interval(values, level: float = 0.95) -> tuple[float, float, float]:
    """(mean, low, high): Student's t interval of the mean of finite ``values`` (NaN with fewer than 2).

    The t quantile is the Cornish–Fisher expansion to 1/ν² (within 2e-3 of the exact value
    for ν >= 4), so no statistics package is needed.
    """
    v = np.asarray(values, dtype=np.float64)
    v = v[np.isfinite(v)]
    if v.size < 2:
        m = float(v.mean()) if v.size else math.nan
        return m, math.nan, math.nan
    from statistics import NormalDist

    z = NormalDist().inv_cdf(0.5 + level / 2)
    nu = v.size - 1
    t = z + (z ** 3 + z) / (4 * nu) + (5 * z ** 5 + 16 * z ** 3 + 3 * z) / (96 * nu ** 2)
    m = float(v.mean())
    h = t * float(v.std(ddof=1)) / math.sqrt(v.size)
    return m, m - h, m + h


def setup_lyapunov(setup: SwarmSetup, *, initial=None, d0: float | None = None, renorm: float = config.LYAP_RENORM,
                   transient: float = TRANSIENT, perturbation=None, transverse: bool = False, seed=None,
                   parallel: bool = True, progress: bool = False) -> xr.Dataset:
    """The exponent of a validated swarm (see :func:`swarm_lyapunov`); ``initial`` (members, n, N_STATE)
    gives the ensemble's starting states (default the setup's own, one member); ``d0`` None is
    the method's (:func:`default_d0`)."""
    if setup.law.controlled:
        raise ParameterError(f"the swarm exponent runs the built-in laws only; law = {setup.law.where()} "
                             "is not supported here")
    d0 = resolve_d0(d0, setup.method)
    n_renorm, n_skip, n_int = interval_steps(setup.dt, setup.steps, renorm=renorm, transient=transient)
    X0 = (member_states(setup, 1) if initial is None else np.array(initial, dtype=np.float64))
    if X0.ndim != 3 or X0.shape[1:] != (setup.n, N_STATE) or not np.isfinite(X0).all():
        raise ParameterError(f"initial must be finite states of shape (members, n = {setup.n}, {N_STATE}), "
                             f"got {X0.shape}")
    members = X0.shape[0]
    u = _perturbations(perturbation, setup.n, members, seed)
    prm, rho, geo, reach, side, max_cells = engine_constants(setup)
    n_meas = n_int - (-(-n_skip // n_renorm))
    hist = np.zeros((members, n_meas, 3))
    share = np.zeros((members, setup.n))
    out = np.zeros((members, N_OUT))
    small = setup.n < config.SWARM_PARALLEL_MIN
    events = setup.method == "events"
    sw = np.zeros((members, setup.n, N_SWITCHES), np.int64)
    if events:
        kernel = _members_events_parallel if small else _members_events_serial
        C = cluster_reach(reach, float(setup.robots["v"].max()), setup.dt)
        args = (_robot_directions(u), config.SWARM_LYAP_FLOOR, d0, n_renorm, n_skip, n_int, prm, rho, geo,
                setup.ring_length, C, bool(transverse))
    else:
        kernel = _members_parallel if small else _members_serial
        args = (_robot_directions(u), config.SWARM_LYAP_FLOOR, d0, n_renorm, n_skip, n_int, prm, rho, geo,
                setup.ring_length, side, reach, max_cells, setup.repulsion, bool(transverse))
    block = members if not progress else max(1, 2 * numba.get_num_threads())
    starts = range(0, members, block)
    if progress:
        from tqdm.auto import tqdm

        starts = tqdm(starts, desc=f"swarm exponent, {members} member(s) of {setup.n}", unit="block")
    with _threads(parallel):
        for a in starts:
            b = min(members, a + block)
            tail = (sw[a:b],) if events else ()
            kernel(X0[a:b], u[a:b], args[0][a:b], *args[1:], hist[a:b], share[a:b], out[a:b], *tail)
    time = out[:, O_INTERVALS] * n_renorm * setup.dt
    with np.errstate(invalid="ignore", divide="ignore"):
        flow = out[:, O_FLOW] / time
        trans = out[:, O_TRANS] / time if transverse else np.full(members, np.nan)
    data = {"lyapunov": ("member", flow), "lyapunov_transverse": ("member", trans),
            "participation": ("member", out[:, O_PR]), "share": (("member", "robot"), share),
            "collapsed": ("member", out[:, O_COLLAPSE].astype(np.int64)),
            "log_growth": (("member", "interval"), hist[:, :, 0]),
            "participation_t": (("member", "interval"), hist[:, :, 1])}
    if transverse:
        data["log_growth_transverse"] = (("member", "interval"), hist[:, :, 2])
    if events:  # the reference's counts, summed over its robots (as simulate's, per run)
        data.update({name: ("member", sw[:, :, c].sum(axis=1)) for c, name in enumerate(SWITCH_COUNTS)})
    t_int = (np.arange(n_meas) + (-(-n_skip // n_renorm)) + 1) * n_renorm * setup.dt
    ds = xr.Dataset(data, coords={"member": np.arange(members), "robot": np.arange(setup.n), "interval": t_int})
    mean, lo, hi = confidence_interval(flow)
    how = "two-trajectory (Benettin) on the whole swarm state, renormalised"
    # "method" is the integration method (setup.attrs(), as every result names it), "estimator" the exponent's
    ds.attrs.update({"estimator": how + (", event-located steps" if events else ""),
                     "d0": d0, "renorm": n_renorm * setup.dt, "transient": float(transient),
                     "measured_time": float(time[0]), "lyapunov_mean": mean, "lyapunov_ci_low": lo,
                     "lyapunov_ci_high": hi, "ci_level": 0.95, "transverse": int(bool(transverse)),
                     "floor": config.SWARM_LYAP_FLOOR,
                     "wall": setup.wall.name, **setup.attrs()})
    ds["log_growth"].attrs["comment"] = "log(d/d0) of each measured renormalisation interval (ends at 'interval')"
    ds["share"].attrs["comment"] = "mean weight |delta_i|^2/|delta|^2 of the separation on each robot"
    return label(ds)


def swarm_lyapunov(wall="square", *, members: int = 1, d0: float | None = None,
                   renorm: float = config.LYAP_RENORM, transient: float = TRANSIENT, perturbation=None,
                   transverse: bool = False, parallel: bool = True, progress: bool = False,
                   **swarm_kw) -> xr.Dataset:
    """Largest Lyapunov exponent of a swarm by two trajectories of the whole state (see the module).

    Parameters
    ----------
    wall, **swarm_kw
        The swarm, as for :func:`wallchaos.swarm` (n, periods, radius, phi, placement, x0,
        y0, theta0, v, alpha, R, r, dt, steps or t_max, seed, band, params, repulsion, law).
    members : int, default 1
        Initial conditions: member 0 starts where the swarm keywords say, the others at
        random placements seeded by ``(seed, k)`` (same robots). Use >= 32 for the interval.
    d0 : float, optional
        Initial and renormalised separation over the whole state, in (0, 1); default 1e-8
        with the fixed step, 1e-4 with ``method="events"`` (:func:`default_d0`), as for the
        single robot, which an n = 1 swarm equals bit for bit.
    renorm : float, default 1.0
        Time between renormalisations, rounded to whole RK4 steps.
    transient : float, default 0.3
        Fraction of the run before the sums start, in [0, 1).
    perturbation : 3 floats, (n, 3) array or "random", optional
        First perturbation (default (1, 1, 1) on every robot, normalised over the swarm;
        "random": Gaussian, seeded by ``seed``).
    transverse : bool, default False
        Also the exponent transverse to the swarm's flow (a second copy: ~3 runs' cost).

    Returns
    -------
    xarray.Dataset
        On ``member``: ``lyapunov`` (1/time), ``lyapunov_transverse`` (NaN unless asked),
        ``participation`` (mean PR), ``collapsed``; ``share`` on (member, robot);
        ``log_growth`` and ``participation_t`` on (member, interval) for finite-time
        exponents (:func:`finite_time`). Attributes: the method's settings and the mean
        with its 95 % confidence interval over the members.
    """
    swarm_kw.setdefault("every", 1)
    for bad in ("out", "section_period"):
        if bad in swarm_kw:
            raise ParameterError(f"{bad} does not apply to swarm_lyapunov")
    setup = build_setup(wall, **swarm_kw)
    X0 = member_states(setup, members, seed=swarm_kw.get("seed"), band=swarm_kw.get("band"))
    return setup_lyapunov(setup, initial=X0, d0=d0, renorm=renorm, transient=transient, perturbation=perturbation,
                          transverse=transverse, seed=swarm_kw.get("seed"), parallel=parallel,
                          progress=progress)


def finite_time(ds: xr.Dataset, window: float) -> xr.DataArray:
    """Finite-time exponents: the log growth summed over consecutive windows of ``window`` time
    units (whole renormalisation intervals), divided by the window; on (member, window)."""
    window = check_positive("window", window)
    tau = float(ds.attrs["renorm"])
    k = int(round(window / tau))
    if k < 1 or k > ds.sizes["interval"]:
        raise ParameterError(f"window must hold between 1 and {ds.sizes['interval']} renormalisation intervals "
                             f"of {tau:g}, got {window!r}")
    m = ds.sizes["interval"] // k
    g = ds["log_growth"].values[:, :m * k].reshape(ds.sizes["member"], m, k).sum(axis=2) / (k * tau)
    da = xr.DataArray(g, dims=("member", "window"), coords={"member": ds["member"].values,
                                                              "window": (np.arange(m) + 1) * k * tau},
                      name="finite_time_lyapunov", attrs={"units": "1/time", "window": k * tau,
                                                          "long_name": "finite-time Lyapunov exponent"})
    return da

