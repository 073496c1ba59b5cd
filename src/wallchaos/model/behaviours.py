"""The library of behaviours: built-in controllers written on the controller protocol.

Each entry of :data:`BEHAVIOURS` is a :class:`wallchaos.model.controllers.Controller`
written exactly as a user would write one (:mod:`wallchaos.model.controllers`), with its
formula or state diagram in its docstring and in ``docs/controllers.md``. The three laws
of :mod:`wallchaos.model.laws` (linear, bang-bang, saturated) stay numbered laws compiled
into the kernels; they are not repeated here.

Notation used by every docstring: s is the reading ``r[0]`` (MODEL.md's s for the default
sensor), r the set point ``p[P_SET]``, e = s − r the distance error, α the run's turn gain
``p[P_ALPHA]``, R the range ``p[P_R]``, Δt the step ``p[P_DT]``. Every behaviour keeps α
as its overall gain, so at its neutral parameters it is MODEL.md's linear law and a
diagram over Φ compares like with like.

Each behaviour is a :class:`Behaviour`: a controller that also knows the allowed range of
each of its parameters, so a bad value is refused by name before any run starts (the
kernels would otherwise run it: a negative filter time, say, integrates an unstable
filter without complaint). The one exception the kernels guard themselves is the delay's
``lag``, which indexes memory: a lag outside the buffer gives ω = NaN, never a read
outside the row.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np

from wallchaos._numba_cache import njit
from wallchaos.model.controllers import P_CTL, S_MEM, Controller, controller
from wallchaos.model.laws import LAWS
from wallchaos.model.params import DEFAULTS, ParameterError
from wallchaos.model.rows import P_ALPHA, P_DT, P_R, P_SET

__all__ = ["BEHAVIOURS", "catalogue", "Behaviour", "ParamRange", "load_weights", "DELAY_BUFFER", "NEURAL_HIDDEN",
           "FOLLOW", "CORNER", "SEARCH"]


# --- parameter ranges -----------------------------------------------------------------
@dataclass(frozen=True)
class ParamRange:
    """The allowed values of one parameter: an interval, optionally of whole numbers."""

    name: str
    lo: float = -math.inf
    hi: float = math.inf
    lo_open: bool = False
    hi_open: bool = False
    integer: bool = False

    @property
    def shown(self) -> str:
        lo = "(" if self.lo_open or self.lo == -math.inf else "["
        hi = ")" if self.hi_open or self.hi == math.inf else "]"
        return ("an integer in " if self.integer else "in ") + f"{lo}{self.lo:g}, {self.hi:g}{hi}"

    def check(self, where: str, x: np.ndarray) -> None:
        ok = (x > self.lo if self.lo_open else x >= self.lo) & (x < self.hi if self.hi_open else x <= self.hi)
        if self.integer:
            ok &= x == np.round(x)
        if not np.all(ok):
            bad = np.atleast_1d(x)[~np.atleast_1d(ok)][0]
            raise ParameterError(f"{where}: parameter {self.name} must be {self.shown}, got {float(bad)!r}")


@dataclass(frozen=True, eq=False)
class Behaviour(Controller):
    """A built-in controller whose parameters are checked against their ranges.

    ``ranges`` holds a :class:`ParamRange` per constrained parameter; ``ordered`` holds
    pairs (a, b) that must satisfy a ≤ b run by run (a dead band's release threshold below
    its switch-on threshold).
    """

    ranges: tuple[ParamRange, ...] = ()
    ordered: tuple[tuple[str, str], ...] = ()

    def __post_init__(self):
        super().__post_init__()
        names = set(self.param_names)
        for rng in self.ranges:
            if rng.name not in names:
                raise ParameterError(f"behaviour {self.name!r}: a range names parameter {rng.name!r}, "
                                     f"which it does not declare")
        self.param_values()  # the defaults must satisfy the ranges

    def param_values(self, overrides: dict | None = None) -> dict[str, np.ndarray]:
        out = super().param_values(overrides)
        where = f"behaviour {self.name!r}"
        for rng in self.ranges:
            rng.check(where, out[rng.name])
        for a, b in self.ordered:
            if not np.all(out[a] <= out[b]):
                raise ParameterError(f"{where}: parameter {a} must be <= {b}, got {a} = "
                                     f"{out[a].tolist()!r} and {b} = {out[b].tolist()!r}")
        return out


def _behaviour(ctl: Controller, *ranges: ParamRange, ordered=()) -> Behaviour:
    return Behaviour(**{f.name: getattr(ctl, f.name) for f in fields(Controller)}, ranges=ranges,
                     ordered=tuple(ordered))


_POSITIVE = dict(lo=0.0, lo_open=True)
_NON_NEGATIVE = dict(lo=0.0)


# --- shared pieces ----------------------------------------------------------------------
@njit(inline="always")
def _filtered_derivative(e, z, tau):
    """ė estimated by a first-order filter: z' = (e − z)/τ, and ė ≈ z' (the 'dirty derivative').

    The reading jumps when the seen feature changes, so a raw difference of readings would
    give impulses of size jump/Δt; the filter bounds the derivative term by |e − z|/τ.
    """
    return (e - z) / tau


# --- PD -----------------------------------------------------------------------------------
PD_KP = P_CTL
PD_KD = P_CTL + 1
PD_TAU = P_CTL + 2
PD_Z = S_MEM


def _pd(t, s, r, p, ds):
    """ω = α (kp·e + kd·ė),  ė = (e − z)/τ_d,  z' = (e − z)/τ_d  (e = s − r).

    A proportional-derivative law with a filtered derivative: z is a first-order lag of e
    (continuous memory, z(0) = 0) and (e − z)/τ_d its rate. kp = 1, kd = 0 is the linear
    law. Parameters: kp (proportional gain, default 1), kd (derivative gain, time units,
    default 0.5), tau_d (filter time constant > 0, default 0.5).
    """
    e = r[0] - p[P_SET]
    d = _filtered_derivative(e, s[PD_Z], p[PD_TAU])
    ds[PD_Z] = d
    return p[P_ALPHA] * (p[PD_KP] * e + p[PD_KD] * d)


# --- PID with saturation and back-calculation anti-windup -------------------------------
PID_KP = P_CTL
PID_KI = P_CTL + 1
PID_KD = P_CTL + 2
PID_TAU = P_CTL + 3
PID_WMAX = P_CTL + 4
PID_TT = P_CTL + 5
PID_Q = S_MEM
PID_Z = S_MEM + 1


def _pid(t, s, r, p, ds):
    """ω = sat(u),  u = α (kp·e + kd·ė) + q,  q' = α·ki·e + (ω − u)/T_t  (sat: clip to ±ω_max).

    A PID law whose output is bounded by ω_max, with back-calculation anti-windup: q is the
    integral action (continuous memory, in rad/time), and while the output saturates the
    term (ω − u)/T_t bleeds q back towards the limit with time constant T_t, so the
    integral never winds up beyond what the bounded output can use (Åström & Hägglund).
    The derivative is filtered as in ``pd`` (z' = (e − z)/τ_d). Parameters: kp (default 1),
    ki (integral gain, 1/time, default 0.1), kd (default 0.5), tau_d (> 0, default 0.5),
    omega_max (output bound > 0, default 1.5), t_track (tracking time T_t > 0, default 1).
    """
    e = r[0] - p[P_SET]
    d = _filtered_derivative(e, s[PID_Z], p[PID_TAU])
    alpha = p[P_ALPHA]
    u = alpha * (p[PID_KP] * e + p[PID_KD] * d) + s[PID_Q]
    w = min(max(u, -p[PID_WMAX]), p[PID_WMAX])
    ds[PID_Z] = d
    # Back-calculation: the difference between the bounded and the wanted output is fed
    # back into the integrator; it is zero (plain integration) while the output is free.
    ds[PID_Q] = alpha * p[PID_KI] * e + (w - u) / p[PID_TT]
    return w


# --- hysteresis dead band ---------------------------------------------------------------------
DB_ON = P_CTL
DB_OFF = P_CTL + 1
DB_MODE = S_MEM


def _dead_band(t, s, r, p, ds):
    """ω = m·α·e, with a mode m ∈ {0 coast, 1 steer} switched with hysteresis after each step.

    The mode switches on the reading at the end of the step::

        steer (m = 1) --|e| < band_off--> coast (m = 0)
        coast (m = 0) --|e| > band_on --> steer (m = 1)

    A dead band with hysteresis: inside the band the robot drives straight, and because
    band_off < band_on it does not chatter at the edge. The mode is discrete memory
    (initially steer). band_on = band_off = 0 is the linear law. Parameters: band_on
    (|e| that switches steering on, ≥ 0, default 0.5), band_off (|e| below which it stops
    steering, 0 ≤ band_off ≤ band_on, default 0.1).
    """
    return s[DB_MODE] * p[P_ALPHA] * (r[0] - p[P_SET])


def _dead_band_update(t, s, r, p):
    e = abs(r[0] - p[P_SET])
    if s[DB_MODE] == 1.0:
        if e < p[DB_OFF]:
            s[DB_MODE] = 0.0
    elif e > p[DB_ON]:
        s[DB_MODE] = 1.0


# --- delayed feedback ---------------------------------------------------------------------------
#: Readings the delayed-feedback ring buffer holds; the largest lag is one less. (Here, not
#: in config.py: the compiled law reads it as a constant, and numba's cache is keyed on
#: this file, so a size kept elsewhere could change under a cached kernel.)
DELAY_BUFFER = 32
DL_GAIN = P_CTL
DL_LAG = P_CTL + 1
DL_COUNT = S_MEM        # completed steps n (readings stored)
DL_TLAST = S_MEM + 1    # time t_n at the end of the last step
DL_BUF = S_MEM + 2      # reading of step k ≥ 1 at DL_BUF + (k − 1) mod DELAY_BUFFER


@njit(inline="always")
def _buffered(s, k):
    return s[DL_BUF + (k - 1) % DELAY_BUFFER]


def _delayed(t, s, r, p, ds):
    """ω = α (s − r) + K (s(t − τ) − s(t)),  τ = m·Δt.

    Delayed feedback (Pyragas's form, on the reading): the readings at the end of the
    steps are kept in a ring buffer of DELAY_BUFFER slots (discrete memory); within step
    n + 1 (from t_n) a stage at t_n + f·Δt sees s(t − τ) = (1 − f)·s_{n−m} + f·s_{n−m+1},
    linear between the stored readings, so the delay is exactly τ at every RK4 stage.
    Until m + 1 steps are stored (n − m < 1) the delayed term is 0: there is no history yet.
    K = 0 is the linear law. Parameters: gain (K, default 0.5), lag (m, an integer in
    [1, DELAY_BUFFER − 1], default 5: τ = 0.5 at Δt = 0.1). A lag outside that range gives
    ω = NaN (it is refused by name before a run; the kernel never reads outside the row).
    """
    reading = r[0]
    w = p[P_ALPHA] * (reading - p[P_SET])
    m_f = p[DL_LAG]
    if not (m_f >= 1.0 and m_f <= DELAY_BUFFER - 1.0 and m_f == math.floor(m_f)):
        return math.nan
    n = int(s[DL_COUNT])
    m = int(m_f)
    if n - m < 1:
        return w
    f = min(max((t - s[DL_TLAST]) / p[P_DT], 0.0), 1.0)
    past = (1.0 - f) * _buffered(s, n - m) + f * _buffered(s, n - m + 1)
    return w + p[DL_GAIN] * (past - reading)


def _delayed_update(t, s, r, p):
    n = int(s[DL_COUNT]) + 1
    s[DL_BUF + (n - 1) % DELAY_BUFFER] = r[0]
    s[DL_COUNT] = float(n)
    s[DL_TLAST] = t


# --- two-sensor Braitenberg vehicle --------------------------------------------------------
BR_DIFF = P_CTL
BR_SUM = P_CTL + 1


def _braitenberg(t, s, r, p, ds):
    """ω = α [ k_diff·(s_L − s_R)/2 + k_sum·((s_L + s_R)/2 − r) ]  (s_L = r[0], s_R = r[1]).

    A two-sensor vehicle (sensors=2): sensor 0 looks into a left sector, sensor 1 into a
    right one. The difference term turns the robot away from the nearer side (towards the
    larger reading) like Braitenberg's cross-wired "fear" vehicle; the sum term holds the
    mean reading at the set point, which is what keeps it near the wall rather than fleeing
    it. The intended mounting, which makes the two sectors together the single sensor's
    sector: left at +Φ/2 and right at −Φ/2 about the heading, each with half field of view
    Φ/2 and range R (the sensors are chosen by the run, not by the controller). With the
    wall on the left and nothing on the right (s_R = R) the equilibrium is
    s_L = [(k_diff − k_sum)·R + 2·k_sum·r]/(k_diff + k_sum). Parameters: k_diff (default 1),
    k_sum (default 1).
    """
    left = r[0]
    right = r[1]
    return p[P_ALPHA] * (p[BR_DIFF] * 0.5 * (left - right) + p[BR_SUM] * (0.5 * (left + right) - p[P_SET]))


# --- finite-state wall follower (Bug-like) ------------------------------------------------------
#: Modes of the finite-state wall follower.
FOLLOW, CORNER, SEARCH = 0.0, 1.0, 2.0
FS_NEAR = P_CTL
FS_RELEASE = P_CTL + 1
FS_TURN = P_CTL + 2
FS_SEARCH = P_CTL + 3
FS_MODE = S_MEM


def _fsm(t, s, r, p, ds):
    """ω by mode: follow ω = α (s − r); corner ω = −ω_turn; search ω = +ω_search.

    A finite-state wall follower in the spirit of the Bug algorithms' boundary following
    (the wall on the left). The mode is discrete memory (initially follow), switched at the
    end of each step on the reading s at that time (checks in this order)::

        follow --s ≥ R--------------> search     (the wall ended: nothing in view)
        follow --s < near·r---------> corner     (a wall ahead, too close: an inner corner)
        corner --s ≥ R--------------> search
        corner --s ≥ release·r------> follow     (turned clear)
        search --s < near·r---------> corner
        search --s < R--------------> follow     (found the wall again)

    In a corner the robot turns right at a fixed rate, away from the wall; searching, it
    arcs left, towards where the wall was, at a fixed rate. release > near gives the
    corner mode hysteresis. Parameters: near (fraction of r, in (0, 1], default 0.5),
    release (fraction of r, near ≤ release ≤ R/r in effect, default 0.8), omega_turn
    (> 0, default 1.5), omega_search (≥ 0, default 0.5).
    """
    mode = s[FS_MODE]
    if mode == CORNER:
        return -p[FS_TURN]
    if mode == SEARCH:
        return p[FS_SEARCH]
    return p[P_ALPHA] * (r[0] - p[P_SET])


def _fsm_update(t, s, r, p):
    reading = r[0]
    mode = s[FS_MODE]
    seen = reading < p[P_R]
    near = reading < p[FS_NEAR] * p[P_SET]
    if mode == FOLLOW:
        if not seen:
            s[FS_MODE] = SEARCH
        elif near:
            s[FS_MODE] = CORNER
    elif mode == CORNER:
        if not seen:
            s[FS_MODE] = SEARCH
        elif reading >= p[FS_RELEASE] * p[P_SET]:
            s[FS_MODE] = FOLLOW
    elif near:
        s[FS_MODE] = CORNER
    elif seen:
        s[FS_MODE] = FOLLOW


# --- adaptive gain (MIT rule) --------------------------------------------------------------------
AD_K0 = P_CTL
AD_AM = P_CTL + 1
AD_GAMMA = P_CTL + 2
AD_K = S_MEM
AD_EM = S_MEM + 1


def _adaptive(t, s, r, p, ds):
    """ω = k·α·e, with the gain k adapted by the MIT rule towards a reference model.

    Reference model: e_m' = a_m (e − e_m) and ω_m = k0·α·e_m, the turn of a robot with the
    nominal gain k0 acting on a smoothed error (a first-order lag of time 1/a_m). The
    adaptation error is ε = ω − ω_m and the MIT rule descends ε²/2 along its gradient,
    k' = −γ·ε·∂ε/∂k = −γ·α·e·(k·α·e − k0·α·e_m): the gain falls when the error changes faster
    than the model follows and returns to k0 when it varies slowly. Both k (initially 1)
    and e_m (initially 0) are continuous memory. γ = 0 is the linear law. Parameters: k0
    (nominal gain, default 1), a_m (model rate > 0, default 1), gamma (adaptation rate ≥ 0,
    default 0.5).
    """
    e = r[0] - p[P_SET]
    alpha = p[P_ALPHA]
    k = s[AD_K]
    em = s[AD_EM]
    w = k * alpha * e
    ds[AD_EM] = p[AD_AM] * (e - em)
    ds[AD_K] = -p[AD_GAMMA] * alpha * e * (w - p[AD_K0] * alpha * em)
    return w


# --- neural controller --------------------------------------------------------------------------------
#: Hidden units of the neural controller (a smaller network pads with zero weights); kept
#: here for the same reason as DELAY_BUFFER.
NEURAL_HIDDEN = 8
NN_W1 = P_CTL
NN_B1 = P_CTL + NEURAL_HIDDEN
NN_W2 = P_CTL + 2 * NEURAL_HIDDEN
NN_B2 = P_CTL + 3 * NEURAL_HIDDEN


def _neural(t, s, r, p, ds):
    """ω = α (b2 + Σ_j w2_j·tanh(w1_j·e + b1_j)),  j = 0 … 7  (e = s − r).

    One hidden layer of NEURAL_HIDDEN tanh units on the error. The weights are the
    controller's parameters (w1_j, b1_j, w2_j, b2), so they travel with runs and sweeps
    like any gain; :func:`load_weights` reads them from a .npz or .json file. The default
    weights (w1_0 = w2_0 = 1, all others 0) make the network the saturated law α·tanh(e).
    """
    e = r[0] - p[P_SET]
    acc = p[NN_B2]
    for j in range(NEURAL_HIDDEN):
        acc += p[NN_W2 + j] * math.tanh(p[NN_W1 + j] * e + p[NN_B1 + j])
    return p[P_ALPHA] * acc


_NEURAL_LAYERS = ("w1", "b1", "w2")


def _neural_params() -> dict[str, float]:
    out = {}
    for layer in _NEURAL_LAYERS:
        for j in range(NEURAL_HIDDEN):
            out[f"{layer}_{j}"] = 1.0 if (layer != "b1" and j == 0) else 0.0
    out["b2"] = 0.0
    return out


def load_weights(path) -> dict[str, float]:
    """The neural controller's parameters from a weights file (.npz or .json).

    The file holds ``w1``, ``b1``, ``w2`` (each a list of H ≤ NEURAL_HIDDEN numbers: input
    weights, biases and output weights of the hidden units; shape (H,) or (H, 1) for w1 and
    (1, H) for w2 are accepted, as a one-input one-output layer is stored by most tools)
    and ``b2`` (one number). A network with H < NEURAL_HIDDEN units is padded with zero
    weights, which contribute nothing. Returns the parameter overrides (``w1_0`` …, ``b2``)
    to pass as the run's controller parameters, so the weights travel with runs and sweeps.
    Every problem names the file and the array.
    """
    path = Path(path)
    if not path.is_file():
        raise ParameterError(f"weights file {path} does not exist")
    try:
        if path.suffix == ".npz":
            with np.load(path, allow_pickle=False) as f:
                raw = {k: np.asarray(f[k], dtype=np.float64) for k in f.files}
        elif path.suffix == ".json":
            raw = {k: np.asarray(v, dtype=np.float64) for k, v in json.loads(path.read_text()).items()}
        else:
            raise ParameterError(f"weights file {path}: suffix {path.suffix!r} is not .npz or .json")
    except ParameterError:
        raise
    except Exception as exc:
        raise ParameterError(f"weights file {path} cannot be read: {type(exc).__name__}: {exc}") from exc
    need = _NEURAL_LAYERS + ("b2",)
    missing = [k for k in need if k not in raw]
    extra = [k for k in raw if k not in need]
    if missing or extra:
        raise ParameterError(f"weights file {path}: expected arrays {', '.join(need)}; missing {missing}, "
                             f"unknown {extra}")
    layers = {}
    for k in _NEURAL_LAYERS:
        a = raw[k]
        if a.ndim == 2 and 1 in a.shape:
            a = a.ravel()
        if a.ndim != 1 or not 1 <= a.size <= NEURAL_HIDDEN:
            raise ParameterError(f"weights file {path}: {k} has shape {raw[k].shape}; allowed: (H,) with "
                                 f"1 <= H <= {NEURAL_HIDDEN}")
        layers[k] = a
    sizes = {k: a.size for k, a in layers.items()}
    if len(set(sizes.values())) != 1:
        raise ParameterError(f"weights file {path}: w1, b1 and w2 must have the same length H, got {sizes}")
    if raw["b2"].size != 1:
        raise ParameterError(f"weights file {path}: b2 has shape {raw['b2'].shape}; allowed: one number")
    for k, a in list(layers.items()) + [("b2", raw["b2"])]:
        if not np.all(np.isfinite(a)):
            raise ParameterError(f"weights file {path}: {k} holds a value that is not finite")
    out = {}
    for k, a in layers.items():
        padded = np.zeros(NEURAL_HIDDEN)
        padded[:a.size] = a
        out.update({f"{k}_{j}": float(x) for j, x in enumerate(padded)})
    out["b2"] = float(raw["b2"].ravel()[0])
    return out


# --- the table ------------------------------------------------------------------------------------
# Each controller is built here, at module level under its own name, so that its source
# "wallchaos.model.behaviours:<name>" loads it in another process (a Dask worker).
pd = _behaviour(controller(_pd, name="pd", params={"kp": 1.0, "kd": 0.5, "tau_d": 0.5}, memory=["z"],
                           source="wallchaos.model.behaviours:pd"),
                ParamRange("tau_d", **_POSITIVE))
pid = _behaviour(controller(_pid, name="pid", params={"kp": 1.0, "ki": 0.1, "kd": 0.5, "tau_d": 0.5,
                                                      "omega_max": 1.5, "t_track": 1.0},
                            memory=["q", "z"], source="wallchaos.model.behaviours:pid"),
                 ParamRange("tau_d", **_POSITIVE), ParamRange("omega_max", **_POSITIVE),
                 ParamRange("t_track", **_POSITIVE))
dead_band = _behaviour(controller(_dead_band, name="dead_band", params={"band_on": 0.5, "band_off": 0.1},
                                  discrete=["mode"], discrete_init=[1.0], update=_dead_band_update,
                                  source="wallchaos.model.behaviours:dead_band"),
                       ParamRange("band_on", **_NON_NEGATIVE), ParamRange("band_off", **_NON_NEGATIVE),
                       ordered=[("band_off", "band_on")])
delayed = _behaviour(controller(_delayed, name="delayed", params={"gain": 0.5, "lag": 5.0},
                                discrete=["count", "t_last"] + [f"buf_{k}" for k in range(DELAY_BUFFER)],
                                update=_delayed_update, source="wallchaos.model.behaviours:delayed"),
                     ParamRange("lag", 1.0, DELAY_BUFFER - 1.0, integer=True))
braitenberg = _behaviour(controller(_braitenberg, name="braitenberg", params={"k_diff": 1.0, "k_sum": 1.0},
                                    sensors=2, source="wallchaos.model.behaviours:braitenberg"))
wall_fsm = _behaviour(controller(_fsm, name="wall_fsm", params={"near": 0.5, "release": 0.8, "omega_turn": 1.5,
                                                                "omega_search": 0.5},
                                 discrete=["mode"], discrete_init=[FOLLOW], update=_fsm_update,
                                 source="wallchaos.model.behaviours:wall_fsm"),
                      ParamRange("near", 0.0, 1.0, lo_open=True), ParamRange("release", **_POSITIVE),
                      ParamRange("omega_turn", **_POSITIVE), ParamRange("omega_search", **_NON_NEGATIVE),
                      ordered=[("near", "release")])
adaptive = _behaviour(controller(_adaptive, name="adaptive", params={"k0": 1.0, "a_m": 1.0, "gamma": 0.5},
                                 memory=["k", "e_m"], memory_init=[1.0, 0.0],
                                 source="wallchaos.model.behaviours:adaptive"),
                      ParamRange("a_m", **_POSITIVE), ParamRange("gamma", **_NON_NEGATIVE))
neural = _behaviour(controller(_neural, name="neural", params=_neural_params(),
                               source="wallchaos.model.behaviours:neural"))

#: The built-in behaviours by name.
BEHAVIOURS: dict[str, Controller] = {c.name: c for c in (pd, pid, dead_band, delayed, braitenberg, wall_fsm,
                                                          adaptive, neural)}


def catalogue() -> list[dict]:
    """Every built-in law and behaviour as a plain record (what ``wallchaos controllers`` lists).

    Each record: ``name``, ``kind`` ("law": a numbered law compiled into the kernels, whose
    one gain is the run's α; "behaviour": a controller of :data:`BEHAVIOURS`),
    ``formula``, ``params`` (name → default), ``ranges`` (name → allowed values, for the
    constrained ones), ``memory`` and ``discrete`` (slot names, with their initial values in
    ``memory_init`` and ``discrete_init``), ``sensors`` and ``source`` (how to load it).
    """
    out = [dict(name=law.name, kind="law", formula=law.formula, params={"alpha": DEFAULTS["alpha"]},
                ranges={"alpha": "in (0, inf) (the run's turn gain)"}, memory=[], discrete=[], memory_init=[],
                discrete_init=[], sensors=1, source=f"law={law.name}") for law in LAWS.values()]
    for c in BEHAVIOURS.values():
        ranges = {rng.name: rng.shown for rng in getattr(c, "ranges", ())}
        for a, b in getattr(c, "ordered", ()):
            ranges[a] = (ranges[a] + " and " if a in ranges else "") + f"<= {b}"
        out.append(dict(name=c.name, kind="behaviour", formula=c.formula, params=c.defaults, ranges=ranges,
                        memory=list(c.memory), discrete=list(c.discrete), memory_init=list(c.memory_init),
                        discrete_init=list(c.discrete_init), sensors=c.sensors, source=c.source))
    return out
