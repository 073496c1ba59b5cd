"""Naive pure-Python twins of the built-in behaviours (wallchaos.model.behaviours).

Each twin reads its parameters and memory by name from the slots the protocol defines
(parameters after the model's, in declaration order; continuous memory then discrete after
x, y, θ), written out here again rather than imported, so a slot mix-up in the library
shows up as a mismatch. ``law(t, s, r, p, ds) -> ω`` fills ``ds`` for the continuous
memory; ``update(t, s, r, p)`` changes ``s`` in place. Plain floats, lists and ``math``.
"""

import math

N_STATE = 3   # x, y, θ
N_PARAM = 9   # v, alpha, R, set, phi, dt, cos_phi, sin_phi, law
ALPHA, RANGE, SET, DT = 1, 2, 3, 5

DELAY_BUFFER = 32
NEURAL_HIDDEN = 8

PARAMS = {
    "pd": ["kp", "kd", "tau_d"],
    "pid": ["kp", "ki", "kd", "tau_d", "omega_max", "t_track"],
    "dead_band": ["band_on", "band_off"],
    "delayed": ["gain", "lag"],
    "braitenberg": ["k_diff", "k_sum"],
    "wall_fsm": ["near", "release", "omega_turn", "omega_search"],
    "adaptive": ["k0", "a_m", "gamma"],
    "neural": [f"w1_{j}" for j in range(NEURAL_HIDDEN)] + [f"b1_{j}" for j in range(NEURAL_HIDDEN)]
              + [f"w2_{j}" for j in range(NEURAL_HIDDEN)] + ["b2"],
}
MEMORY = {
    "pd": ["z"],
    "pid": ["q", "z"],
    "dead_band": ["mode"],
    "delayed": ["count", "t_last"] + [f"buf_{k}" for k in range(DELAY_BUFFER)],
    "braitenberg": [],
    "wall_fsm": ["mode"],
    "adaptive": ["k", "e_m"],
    "neural": [],
}


def _named(name, p):
    return {k: p[N_PARAM + i] for i, k in enumerate(PARAMS[name])}


def _slot(name, key):
    return N_STATE + MEMORY[name].index(key)


def pd(t, s, r, p, ds):
    q = _named("pd", p)
    e = r[0] - p[SET]
    z = s[_slot("pd", "z")]
    rate = (e - z) / q["tau_d"]
    ds[_slot("pd", "z")] = rate
    return p[ALPHA] * (q["kp"] * e + q["kd"] * rate)


def pid(t, s, r, p, ds):
    q = _named("pid", p)
    e = r[0] - p[SET]
    z = s[_slot("pid", "z")]
    integral = s[_slot("pid", "q")]
    rate = (e - z) / q["tau_d"]
    wanted = p[ALPHA] * (q["kp"] * e + q["kd"] * rate) + integral
    if wanted > q["omega_max"]:
        out = q["omega_max"]
    elif wanted < -q["omega_max"]:
        out = -q["omega_max"]
    else:
        out = wanted
    ds[_slot("pid", "z")] = rate
    ds[_slot("pid", "q")] = p[ALPHA] * q["ki"] * e + (out - wanted) / q["t_track"]
    return out


def dead_band(t, s, r, p, ds):
    steering = s[_slot("dead_band", "mode")] == 1.0
    return p[ALPHA] * (r[0] - p[SET]) if steering else 0.0


def dead_band_update(t, s, r, p):
    q = _named("dead_band", p)
    i = _slot("dead_band", "mode")
    size = abs(r[0] - p[SET])
    if s[i] == 1.0 and size < q["band_off"]:
        s[i] = 0.0
    elif s[i] == 0.0 and size > q["band_on"]:
        s[i] = 1.0


def _history(s):
    """The stored readings as a dict step → reading (steps 1 … n, the last DELAY_BUFFER of them)."""
    n = int(s[_slot("delayed", "count")])
    return {k: s[N_STATE + 2 + (k - 1) % DELAY_BUFFER] for k in range(max(1, n - DELAY_BUFFER + 1), n + 1)}


def delayed(t, s, r, p, ds):
    q = _named("delayed", p)
    m = q["lag"]
    if m != int(m) or not 1 <= m <= DELAY_BUFFER - 1:
        return math.nan
    m = int(m)
    now = p[ALPHA] * (r[0] - p[SET])
    n = int(s[_slot("delayed", "count")])
    if n - m < 1:
        return now
    history = _history(s)
    f = (t - s[_slot("delayed", "t_last")]) / p[DT]
    f = 0.0 if f < 0.0 else (1.0 if f > 1.0 else f)
    past = (1.0 - f) * history[n - m] + f * history[n - m + 1]
    return now + q["gain"] * (past - r[0])


def delayed_update(t, s, r, p):
    n = int(s[_slot("delayed", "count")]) + 1
    s[N_STATE + 2 + (n - 1) % DELAY_BUFFER] = r[0]
    s[_slot("delayed", "count")] = float(n)
    s[_slot("delayed", "t_last")] = t


def braitenberg(t, s, r, p, ds):
    q = _named("braitenberg", p)
    left, right = r[0], r[1]
    difference = left - right
    mean = (left + right) / 2.0
    return p[ALPHA] * (q["k_diff"] * difference / 2.0 + q["k_sum"] * (mean - p[SET]))


FOLLOW, CORNER, SEARCH = 0.0, 1.0, 2.0


def wall_fsm(t, s, r, p, ds):
    q = _named("wall_fsm", p)
    mode = s[_slot("wall_fsm", "mode")]
    if mode == CORNER:
        return -q["omega_turn"]
    if mode == SEARCH:
        return q["omega_search"]
    return p[ALPHA] * (r[0] - p[SET])


def wall_fsm_update(t, s, r, p):
    q = _named("wall_fsm", p)
    i = _slot("wall_fsm", "mode")
    reading = r[0]
    sees_nothing = reading >= p[RANGE]
    too_close = reading < q["near"] * p[SET]
    clear = reading >= q["release"] * p[SET]
    if s[i] == FOLLOW:
        new = SEARCH if sees_nothing else (CORNER if too_close else FOLLOW)
    elif s[i] == CORNER:
        new = SEARCH if sees_nothing else (FOLLOW if clear else CORNER)
    else:
        new = CORNER if too_close else (SEARCH if sees_nothing else FOLLOW)
    s[i] = new


def adaptive(t, s, r, p, ds):
    q = _named("adaptive", p)
    e = r[0] - p[SET]
    k = s[_slot("adaptive", "k")]
    em = s[_slot("adaptive", "e_m")]
    omega = k * p[ALPHA] * e
    model = q["k0"] * p[ALPHA] * em
    sensitivity = p[ALPHA] * e          # ∂ω/∂k
    ds[_slot("adaptive", "e_m")] = q["a_m"] * (e - em)
    ds[_slot("adaptive", "k")] = -q["gamma"] * (omega - model) * sensitivity
    return omega


def neural(t, s, r, p, ds):
    q = _named("neural", p)
    e = r[0] - p[SET]
    hidden = [math.tanh(q[f"w1_{j}"] * e + q[f"b1_{j}"]) for j in range(NEURAL_HIDDEN)]
    return p[ALPHA] * (q["b2"] + sum(q[f"w2_{j}"] * h for j, h in enumerate(hidden)))


LAWS = {"pd": pd, "pid": pid, "dead_band": dead_band, "delayed": delayed, "braitenberg": braitenberg,
        "wall_fsm": wall_fsm, "adaptive": adaptive, "neural": neural}
UPDATES = {"dead_band": dead_band_update, "delayed": delayed_update, "wall_fsm": wall_fsm_update}
