"""Controllers the tests load by file path ("tests/controller_examples.py:name"), as a user would."""

import math

from wallchaos.model.controllers import P_CTL, S_MEM, controller
from wallchaos.model.rows import P_ALPHA, P_SET

KI = P_CTL
Z = S_MEM


@controller
def linear_copy(t, s, r, p, ds):
    """ω = α (s − r), written as a user would: the built-in linear law."""
    return p[P_ALPHA] * (r[0] - p[P_SET])


@controller(params={"ki": 0.2}, memory=["z"], memory_init=[0.5])
def pi_law(t, s, r, p, ds):
    """ω = α e + ki z, z' = e with e = s − r (continuous memory)."""
    e = r[0] - p[P_SET]
    ds[Z] = e
    return p[P_ALPHA] * e + p[KI] * s[Z]


def _count(t, s, r, p):
    s[S_MEM] += 1.0
    if r[0] < p[P_SET]:
        s[S_MEM + 1] = 1.0 - s[S_MEM + 1]


@controller(discrete=["n", "mode"], update=_count)
def moded(t, s, r, p, ds):
    """Discrete memory: a step counter and a mode that flips whenever the reading is below r after a step."""
    gain = 1.5 if s[S_MEM + 1] > 0.5 else 1.0
    return gain * p[P_ALPHA] * (r[0] - p[P_SET])


@controller(sensors=3)
def three_eyes(t, s, r, p, ds):
    """Three sensors: the front one steers, the side ones push away from near walls."""
    return p[P_ALPHA] * (r[0] - p[P_SET]) + 0.1 * (r[1] - r[2])


@controller
def slow_down(t, s, r, p, ds):
    """Halves the speed through D_SPEED."""
    ds[0] = 0.5 * ds[0]
    return p[P_ALPHA] * (r[0] - p[P_SET])


@controller(params={"t_bad": 5.0})
def blows_up(t, s, r, p, ds):
    """Returns NaN from t_bad on (a controller that fails mid-run)."""
    if t >= p[P_CTL]:
        return math.nan
    return p[P_ALPHA] * (r[0] - p[P_SET])


@controller
def nan_at_start(t, s, r, p, ds):
    """Returns NaN at once."""
    return math.inf * 0.0


def _poison(t, s, r, p):
    if t >= p[P_CTL]:
        s[S_MEM] = math.nan


@controller(params={"t_bad": 5.0}, discrete=["flag"], update=_poison)
def update_blows_up(t, s, r, p, ds):
    """Its update makes its memory NaN from t_bad on (the state goes non-finite, not ω)."""
    return p[P_ALPHA] * (r[0] - p[P_SET])


@controller
def speed_up(t, s, r, p, ds):
    """Twenty-five times the run's speed through D_SPEED (a controller that outruns the cell list's v·Δt skin)."""
    ds[0] = 25.0 * ds[0]
    return p[P_ALPHA] * (r[0] - p[P_SET])


@controller(sensors=2)
def two_eyes(t, s, r, p, ds):
    """Two sensors: the first steers as the linear law, the second turns away from what it sees near."""
    return p[P_ALPHA] * (r[0] - p[P_SET]) - 0.2 * (4.0 - r[1])
