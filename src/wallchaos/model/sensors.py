"""A robot's sensors: several distance sensors, each with its own mounting and imperfections.

MODEL.md's robot carries one exact sensor looking along its heading. A :class:`Sensor`
generalises it: mounted at angle ``mount`` relative to the heading, with its own half
field of view ``phi`` and range ``R`` (``None``: the run's Φ and R, so a sweep over Φ
still sweeps it), and four imperfections, applied in this order to the exact reading d:

1. additive Gaussian noise: d + σ·z, then clipped to [0, R];
2. quantisation: the nearest multiple of ``quantum`` (ties up), clipped to R;
3. dropout: with probability ``dropout`` the reading is R (nothing seen);
4. delay: the controller sees the reading taken ``delay`` steps (τ = delay·Δt) earlier.

Which reading a stage sees. Readings are *taken* at the states of the step grid,
t_n = nΔt, with that step's random numbers; step n (from t_n to t_{n+1}) uses one
normal z and one uniform per sensor, the same at all four RK4 stages, so noise is a
piecewise-constant signal and RK4 stays a consistent integrator of a definite system.

- An undelayed sensor (``delay = 0``) is read afresh at every RK4 stage of step n at the
  stage's own pose, with step n's noise and dropout: with no imperfection this is
  MODEL.md's sensor bit for bit.
- A delayed sensor is held over the whole step: at every stage of step n it reads the
  value taken at t_{n−delay} (at the state s_{n−delay}, with that step's noise); before
  t_delay it reads the value taken at t_0. The values are kept in a ring buffer of
  ``max delay + 1`` rows per run.
- The controller's ``update`` after step n sees the readings taken at t_{n+1} (held, for a
  delayed sensor, as above), which are also those of stage 1 of step n + 1.

The random numbers come from a counter-based generator: a splitmix64 hash of
(seed, run, step, sensor, stream) gives a uniform, two of them a normal (Box–Muller). So
a reading depends on nothing but its run's global index and its step: the same seed
gives bitwise the same run for any thread count, batch, chunking or executor.

The compiled part: :func:`sensor_table` packs the sensors into a float64 table (one row
each, columns ``T_*``), read by :func:`take_readings` (all sensors at a grid state) and
:func:`stage_readings` (the undelayed ones at an RK4 stage).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from wallchaos._numba_cache import njit
from wallchaos.model.params import ParameterError, parse_phi
from wallchaos.model.rows import P_COSPHI, P_PHI, P_R, P_SINPHI
from wallchaos.model.sensor import sensor_kernel

__all__ = ["Sensor", "DEFAULT_SENSORS", "get_sensors", "parse_sensor", "sensor_table", "ring_rows",
           "take_readings", "stage_readings", "imperfect", "uniform_kernel", "normal_kernel", "SENSOR_WORK",
           "W_CUR", "W_EFF",
           "W_NOISE", "W_DROP", "W_RING", "REPORT_WIDTH", "REP_STATUS", "REP_COS", "REP_SIN", "plain_sensor"]


@dataclass(frozen=True)
class Sensor:
    """One distance sensor of a robot (angles in radians, lengths in the model's units).

    mount : angle of its axis relative to the heading (counter-clockwise), default 0.
    phi : half field of view in (0, π]; None: the run's Φ.
    R : range > 0; None: the run's R.
    noise : standard deviation σ ≥ 0 of the additive Gaussian noise.
    dropout : probability in [0, 1) that a step's reading is R.
    quantum : quantisation step ≥ 0 (0: none).
    delay : delay in steps (τ = delay·Δt), an integer ≥ 0.
    """

    mount: float = 0.0
    phi: float | None = None
    R: float | None = None
    noise: float = 0.0
    dropout: float = 0.0
    quantum: float = 0.0
    delay: int = 0

    def __post_init__(self):
        def num(name, value):
            try:
                x = float(value)
            except (TypeError, ValueError):
                raise ParameterError(f"sensor {name} must be a number, got {value!r}") from None
            if not math.isfinite(x):
                raise ParameterError(f"sensor {name} = {value!r} must be finite")
            object.__setattr__(self, name, x)
            return x

        num("mount", self.mount)
        if self.phi is not None:
            phi = parse_phi(self.phi) if isinstance(self.phi, str) else num("phi", self.phi)
            if not 0.0 < phi <= math.pi:
                raise ParameterError(f"sensor phi = {self.phi!r}; allowed: in (0, pi]")
            object.__setattr__(self, "phi", float(phi))
        if self.R is not None and not num("R", self.R) > 0.0:
            raise ParameterError(f"sensor R = {self.R!r}; allowed: > 0")
        if not num("noise", self.noise) >= 0.0:
            raise ParameterError(f"sensor noise = {self.noise!r}; allowed: >= 0")
        if not 0.0 <= num("dropout", self.dropout) < 1.0:
            raise ParameterError(f"sensor dropout = {self.dropout!r}; allowed: in [0, 1)")
        if not num("quantum", self.quantum) >= 0.0:
            raise ParameterError(f"sensor quantum = {self.quantum!r}; allowed: >= 0")
        d = self.delay
        if isinstance(d, float) and d.is_integer():
            d = int(d)
        if isinstance(d, bool) or not isinstance(d, (int, np.integer)) or d < 0:
            raise ParameterError(f"sensor delay = {self.delay!r}; allowed: an integer number of steps >= 0")
        object.__setattr__(self, "delay", int(d))

    @property
    def exact(self) -> bool:
        """True when the sensor has no imperfection (it reads the exact sector distance)."""
        return self.noise == 0.0 and self.dropout == 0.0 and self.quantum == 0.0 and self.delay == 0

    def describe(self) -> dict:
        return {k: v for k, v in asdict(self).items()}


#: MODEL.md's robot: one exact sensor along the heading with the run's Φ and R.
DEFAULT_SENSORS = (Sensor(),)

_KEYS = {"mount": "mount", "phi": "phi", "R": "R", "range": "R", "noise": "noise", "sigma": "noise",
         "dropout": "dropout", "quantum": "quantum", "delay": "delay"}


def parse_sensor(text: str) -> Sensor:
    """A :class:`Sensor` from ``"mount=0.3,phi=0.5pi,R=4,noise=0.01,dropout=0.1,quantum=0.05,delay=3"``."""
    kw = {}
    for part in (p.strip() for p in str(text).split(",")):
        if not part:
            continue
        key, eq, value = part.partition("=")
        key = key.strip()
        if not eq or key not in _KEYS:
            raise ParameterError(f"sensor {text!r}: {part!r} is not KEY=VALUE with KEY one of "
                                 f"{', '.join(sorted(set(_KEYS)))}")
        value = value.strip()
        if _KEYS[key] in ("mount", "phi"):
            kw[_KEYS[key]] = parse_phi(value) if _KEYS[key] == "phi" else _angle(value)
        elif _KEYS[key] == "delay":
            try:
                kw["delay"] = int(value)
            except ValueError:
                raise ParameterError(f"sensor {text!r}: delay = {value!r}; allowed: an integer number of steps")
        else:
            kw[_KEYS[key]] = value
    return Sensor(**kw)


def _angle(value: str) -> float:
    # parse_phi reads "0.5pi", "19/64pi" and plain numbers but only in (0, π]; a mount may be any angle.
    neg = value.startswith("-")
    x = parse_phi(value[1:] if neg else value) if value.lstrip("-") not in ("0", "0.0") else 0.0
    return -x if neg else x


def get_sensors(sensors) -> tuple[Sensor, ...]:
    """``sensors`` as a tuple of :class:`Sensor` (None: :data:`DEFAULT_SENSORS`); strings are parsed."""
    if sensors is None:
        return DEFAULT_SENSORS
    if isinstance(sensors, (Sensor, str, dict)):
        sensors = [sensors]
    out = []
    for s in sensors:
        if isinstance(s, Sensor):
            out.append(s)
        elif isinstance(s, str):
            out.append(parse_sensor(s))
        elif isinstance(s, dict):
            unknown = [k for k in s if k not in _KEYS]
            if unknown:
                raise ParameterError(f"sensor {s!r}: unknown key(s) {unknown}; allowed: {', '.join(sorted(_KEYS))}")
            out.append(Sensor(**{_KEYS[k]: v for k, v in s.items()}))
        else:
            raise ParameterError(f"sensor {s!r}: expected a Sensor, a dict or 'mount=...,phi=...' text")
    if not out:
        raise ParameterError("sensors: a robot needs at least one sensor")
    return tuple(out)


# --- the compiled part ---------------------------------------------------------------------

#: Columns of the sensor table (NaN in T_COSPHI / T_R: the run's Φ / R). T_PLAIN is 1 for
#: MODEL.md's own sensor (along the heading, the run's Φ and R, exact, undelayed): a robot
#: with that one sensor takes the built-in path's reading code (see :func:`take_readings`).
T_MCOS, T_MSIN, T_COSPHI, T_SINPHI, T_FULL, T_R, T_NOISE, T_DROP, T_QUANT, T_DELAY, T_PLAIN = range(11)
N_COLUMNS = 11

#: Rows of a run's sensor work array (n_rows, n_sensors): the readings taken at the step's
#: start state, the readings the controller sees (effective), the step's noise σz and
#: dropout flags, then the ring buffer of taken readings (``ring_rows`` rows).
W_CUR, W_EFF, W_NOISE, W_DROP, W_RING = range(5)
SENSOR_WORK = W_RING
#: A run's report row: the first sensor's exact report at the step's start state (s, qx,
#: qy, segment, copy, kind), then a status (0 running, 1 stopped: non-finite state), then
#: cos θ and sin θ of that state (the step's first RK4 stage reuses them: one cos/sin
#: pair per step fewer).
REPORT_WIDTH = 9
REP_STATUS = 6
REP_COS = 7
REP_SIN = 8


def sensor_table(sensors) -> np.ndarray:
    """The (n_sensors, N_COLUMNS) float64 table of ``sensors`` that the kernels read."""
    sensors = get_sensors(sensors)
    tab = np.empty((len(sensors), N_COLUMNS))
    for i, s in enumerate(sensors):
        tab[i, T_MCOS] = math.cos(s.mount)
        tab[i, T_MSIN] = math.sin(s.mount)
        tab[i, T_COSPHI] = math.nan if s.phi is None else math.cos(s.phi)
        tab[i, T_SINPHI] = math.nan if s.phi is None else math.sin(s.phi)
        tab[i, T_FULL] = 0.0 if s.phi is None else float(s.phi >= math.pi)
        tab[i, T_R] = math.nan if s.R is None else s.R
        tab[i, T_NOISE] = s.noise
        tab[i, T_DROP] = s.dropout
        tab[i, T_QUANT] = s.quantum
        tab[i, T_DELAY] = s.delay
        tab[i, T_PLAIN] = float(s.exact and s.mount == 0.0 and s.phi is None and s.R is None)
    return tab


def ring_rows(sensors) -> int:
    """Rows of the ring buffer: the largest delay + 1."""
    return max(s.delay for s in get_sensors(sensors)) + 1


_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)
_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_S30 = np.uint64(30)
_S27 = np.uint64(27)
_S31 = np.uint64(31)
_S11 = np.uint64(11)
_TWO53 = 1.0 / 9007199254740992.0


@njit(_nrt=False, inline="always")
def _mix(z):
    """splitmix64's finaliser (a bijection of 64-bit words with full avalanche)."""
    z = (z ^ (z >> _S30)) * _M1
    z = (z ^ (z >> _S27)) * _M2
    return z ^ (z >> _S31)


@njit(_nrt=False, inline="always")
def _hash(seed, run, step, sensor, stream):
    h = _mix(np.uint64(seed) + _GOLDEN)
    h = _mix(h ^ np.uint64(run))
    h = _mix(h ^ np.uint64(step))
    return _mix(h ^ np.uint64(sensor * 4 + stream))


@njit(_nrt=False)
def uniform_kernel(seed, run, step, sensor, stream):
    """A uniform in [0, 1) that depends only on its five integer keys (53 random bits)."""
    return float(_hash(seed, run, step, sensor, stream) >> _S11) * _TWO53


@njit(_nrt=False)
def normal_kernel(seed, run, step, sensor):
    """A standard normal (Box–Muller on streams 0 and 1) keyed on (seed, run, step, sensor)."""
    u1 = (float(_hash(seed, run, step, sensor, 0) >> _S11) + 1.0) * _TWO53  # in (0, 1]: log is finite
    u2 = float(_hash(seed, run, step, sensor, 1) >> _S11) * _TWO53
    return math.sqrt(-2.0 * math.log(u1)) * math.cos(2.0 * math.pi * u2)


@njit(_nrt=False, inline="always")
def _exact(i, x, y, c, sn, prm, geo, tab):
    """Sensor i's exact report at pose (x, y) heading (c, sn) = (cos θ, sin θ), and its range."""
    mc = tab[i, T_MCOS]
    ms = tab[i, T_MSIN]
    if ms == 0.0 and mc == 1.0:
        hx = c
        hy = sn
    else:
        hx = c * mc - sn * ms
        hy = sn * mc + c * ms
    cphi = tab[i, T_COSPHI]
    if math.isnan(cphi):
        cphi = prm[P_COSPHI]
        sphi = prm[P_SINPHI]
        full = prm[P_PHI] >= math.pi
    else:
        sphi = tab[i, T_SINPHI]
        full = tab[i, T_FULL] > 0.0
    R = tab[i, T_R]
    if math.isnan(R):
        R = prm[P_R]
    return sensor_kernel(x, y, hx, hy, cphi, sphi, full, R, geo), R


@njit(_nrt=False, inline="always")
def imperfect(i, d, R, tab, w):
    """Reading d of sensor i after this step's noise, quantisation and dropout (in w's rows)."""
    if w[W_DROP, i] != 0.0:
        return R
    if tab[i, T_NOISE] > 0.0:
        d = min(max(d + w[W_NOISE, i], 0.0), R)
    q = tab[i, T_QUANT]
    if q > 0.0:
        d = min(q * math.floor(d / q + 0.5), R)
    return d


@njit(_nrt=False, inline="always")
def _finite_pose(x, y, c):
    # A non-finite pose would index the wall's spatial hash with garbage: never sense it.
    return abs(x) < math.inf and abs(y) < math.inf and abs(c) <= 1.0


@njit(_nrt=False, inline="always")
def plain_sensor(tab):
    """True when the robot carries MODEL.md's one sensor and nothing else (table column T_PLAIN)."""
    return tab.shape[0] == 1 and tab[0, T_PLAIN] != 0.0


@njit(_nrt=False, inline="always")  # once per step: a call would copy the wall's geometry tuple again
def take_readings(n, s, prm, geo, tab, seed, key, w, rep):
    """Take every sensor's reading at grid state ``s`` = s_n, with step n's random numbers.

    Fills ``w``: the step's noise and dropout, the taken readings (row W_CUR and ring row
    n mod ring), and the readings the controller sees (W_EFF: taken now, or held from
    n − delay); ``rep[:6]`` with the first sensor's exact report, and ``rep[REP_COS]``,
    ``rep[REP_SIN]`` with cos θ and sin θ at ``s``.
    """
    x = s[0]
    y = s[1]
    c = math.cos(s[2])
    sn = math.sin(s[2])
    rep[REP_COS] = c
    rep[REP_SIN] = sn
    ok = _finite_pose(x, y, c)
    if plain_sensor(tab):
        # MODEL.md's sensor: the built-in path's call (rhs_at), no per-sensor table work.
        # The general loop below gives the same numbers; this skips its branches.
        if ok:
            r6 = sensor_kernel(x, y, c, sn, prm[P_COSPHI], prm[P_SINPHI], prm[P_PHI] >= math.pi, prm[P_R], geo)
            d = r6[0]
            rep[0] = r6[0]
            rep[1] = r6[1]
            rep[2] = r6[2]
            rep[3] = r6[3]
            rep[4] = r6[4]
            rep[5] = r6[5]
        else:
            d = math.nan
            for k in range(6):
                rep[k] = math.nan
        w[W_NOISE, 0] = 0.0
        w[W_DROP, 0] = 0.0
        w[W_CUR, 0] = d
        w[W_RING, 0] = d  # ring of one row (no delay)
        w[W_EFF, 0] = d
        return
    ns = tab.shape[0]
    ring = w.shape[0] - W_RING
    slot = W_RING + n % ring
    for i in range(ns):
        sg = tab[i, T_NOISE]
        w[W_NOISE, i] = sg * normal_kernel(seed, key, n, i) if sg > 0.0 else 0.0
        pd = tab[i, T_DROP]
        w[W_DROP, i] = 1.0 if pd > 0.0 and uniform_kernel(seed, key, n, i, 2) < pd else 0.0
        if ok:
            r6, R = _exact(i, x, y, c, sn, prm, geo, tab)
            d = imperfect(i, r6[0], R, tab, w)
            if i == 0:
                rep[0] = r6[0]
                rep[1] = r6[1]
                rep[2] = r6[2]
                rep[3] = r6[3]
                rep[4] = r6[4]
                rep[5] = r6[5]
        else:
            d = math.nan
            if i == 0:
                for k in range(6):
                    rep[k] = math.nan
        w[W_CUR, i] = d
        w[slot, i] = d
        dl = int(tab[i, T_DELAY])
        if dl == 0:
            w[W_EFF, i] = d
        else:
            w[W_EFF, i] = w[W_RING + max(n - dl, 0) % ring, i]


@njit(_nrt=False, inline="always")
def stage_readings(x, y, c, sn, prm, geo, tab, w):
    """Re-read the undelayed sensors at an RK4 stage's pose into W_EFF (delayed ones are held)."""
    ok = _finite_pose(x, y, c)
    if plain_sensor(tab):  # as in take_readings
        if ok:
            w[W_EFF, 0] = sensor_kernel(x, y, c, sn, prm[P_COSPHI], prm[P_SINPHI], prm[P_PHI] >= math.pi, prm[P_R],
                                        geo)[0]
        else:
            w[W_EFF, 0] = math.nan
        return
    for i in range(tab.shape[0]):
        if tab[i, T_DELAY] == 0.0:
            if ok:
                r6, R = _exact(i, x, y, c, sn, prm, geo, tab)
                w[W_EFF, i] = imperfect(i, r6[0], R, tab, w)
            else:
                w[W_EFF, i] = math.nan
