"""The two-trajectory exponents with event-located steps (method="events") against a naive driver."""

import math

import numpy as np
import pytest

import naive
import wallchaos as wc
from wallchaos.integrate.events import N_COUNTS, N_MOTION_F, N_MOTION_I
from wallchaos.integrate.rk4 import batch_runs
from wallchaos.measures import lyapunov as L
from wallchaos.model.params import ParameterError
from wallchaos.model.rows import N_STATE, param_rows, state_rows

SLIDING = 5


def _kernel(wall, phi, y0, d0, n_renorm, n_skip, n_total):
    runs = batch_runs(phi=phi, y0=y0)
    out = np.zeros(L.N_OUT)
    sw = np.zeros(N_COUNTS, np.int64)
    L._benettin_events(state_rows(runs)[0], param_rows(runs, 0)[0], tuple(wall.geometry(4.0)), wall.period, d0,
                       L._perturbation(None), n_renorm, n_skip, n_total, np.zeros((0, 2)), out, np.empty((4, N_STATE)),
                       np.empty((3, N_MOTION_I), np.int64), np.empty((3, N_MOTION_F)), np.empty((1, 2), np.int64),
                       np.empty((1, 2, 3)), np.empty((1, 2), np.int8), sw, np.zeros(N_COUNTS, np.int64))
    return out, sw


def _events_run(wall, phi, c, n):
    """The state after n event-located steps from state c (NaN stays NaN)."""
    if not np.isfinite(c).all():
        return c
    r = wc.simulate(wall, phi=phi, x0=c[0], y0=c[1], theta0=c[2], steps=n, method="events")
    return np.array([float(r["x"][-1]), float(r["y"][-1]), float(r["theta_unwrapped"][-1])])


def _naive(wall, phi, y0, d0, n_renorm, n_skip, n_total):
    """The same sums, driven in Python: the reference is one event-located run (its motion
    carries on), each copy a fresh event-located run of n_renorm steps from its renormalised
    state (so it senses afresh), the flow vector the exact sensor's field at the reference.
    Where the reference slides at a renormalisation, the field is the sliding motion's,
    whose point q the driver cannot see: the transverse sum is then NaN (not compared)."""
    u = np.ones(3) / math.sqrt(3.0)
    ref = wc.simulate(wall, phi=phi, y0=y0, steps=n_total, method="events")
    rs = np.column_stack([ref["x"].values, ref["y"].values, ref["theta_unwrapped"].values])
    kind = ref["kind"].values
    a = b = rs[0] + d0 * u
    s_full = s_tr = 0.0
    n_f = n_b = 0
    lam = wall.period
    slid = 0
    for m in range(n_total // n_renorm):
        lo, hi = m * n_renorm, (m + 1) * n_renorm
        measured = lo >= n_skip
        cells = np.floor(rs[lo:hi + 1, 0] / lam)
        if measured:
            n_f += int((np.diff(cells) > 0).sum())
            n_b += int((np.diff(cells) < 0).sum())
        a, b = (_events_run(wall, phi, c, n_renorm) for c in (a, b))
        sep = a - rs[hi]
        d = np.linalg.norm(sep)
        a = rs[hi] + sep * d0 / d
        if kind[hi] == SLIDING:
            slid += 1
            f = np.full(3, np.nan)
        else:
            f = np.array(naive.rhs(wall, tuple(rs[hi]), 1.0, 1.0, 4.0, 3.0, phi)[0])
        sep = b - rs[hi]
        sep = sep - (sep @ f) / (f @ f) * f
        dt_ = np.linalg.norm(sep)
        b = rs[hi] + sep * d0 / dt_ if np.isfinite(dt_) else np.full(3, np.nan)
        if measured:
            s_full += math.log(d / d0)
            s_tr += math.log(dt_ / d0)
    return s_full, s_tr, n_f, n_b, slid


@pytest.mark.parametrize("name, phi, y0, slides", [
    ("sawtooth", 19 / 64 * math.pi, -2.0, False), ("triangle", 0.3 * math.pi, -2.0, False),
    ("sine", 0.4 * math.pi, -2.0, False), ("flat", math.pi / 4, -2.0, False),
    ("sine", 0.6 * math.pi, -2.5, False), ("square", 0.7 * math.pi, -3.0, False), ("square", 0.55 * math.pi, -2.0, True)])
def test_events_kernel_matches_a_naive_driver(name, phi, y0, slides):
    wall = wc.get_wall(name)
    out, sw = _kernel(wall, phi, y0, 1e-6, 5, 20, 300)
    s_full, s_tr, n_f, n_b, slid = _naive(wall, phi, y0, 1e-6, 5, 20, 300)
    assert (slid > 0) == slides     # renormalised while sliding, or never
    assert sw[0] > 0                # switches were located on the way
    assert (out[L.O_FORWARD], out[L.O_BACKWARD]) == (n_f, n_b) and out[L.O_INTERVALS] == 56
    np.testing.assert_allclose(out[L.O_FLOW], s_full, rtol=0, atol=1e-6)
    if not slides:
        np.testing.assert_allclose(out[L.O_TRANS], s_tr, rtol=0, atol=1e-6)


def test_events_exponents_agree_with_the_fixed_step_on_a_smooth_orbit():
    """Sawtooth 19π/64 (a stable orbit, switches every few steps): λ⊥ −0.636 with both methods."""
    kw = dict(phi=19 / 64 * math.pi, y0=-2.0, t_max=1000)
    rk = L.lyapunov_exponent("sawtooth", **kw)
    ev = L.lyapunov_exponent("sawtooth", method="events", **kw)
    assert ev.transverse < -0.5 and abs(ev.transverse - rk.transverse) < 2e-3
    assert abs(ev.flow) < 5e-3 and ev.crossings_forward == rk.crossings_forward


def test_events_equal_rk4_where_nothing_is_seen():
    kw = dict(phi=1.0, y0=-60.0, t_max=200, d0=1e-8)
    rk = L.lyapunov_exponent("square", **kw)
    ev = L.lyapunov_exponent("square", method="events", **kw)
    np.testing.assert_allclose([ev.flow, ev.transverse], [rk.flow, rk.transverse], rtol=0, atol=1e-9)


def test_batch_records_method_and_switches():
    ds = L.batch_lyapunov("triangle", phi=[0.3 * math.pi, 0.6 * math.pi], y0=-2.0, t_max=300, method="events")
    assert ds.attrs["method"] == "events" and (ds["switches"].values > 0).all()
    assert "sliding_segments" in ds and "unlocated_switches" in ds
    assert L.batch_lyapunov("triangle", phi=[1.0], t_max=300).attrs["method"] == "rk4"
    res = L.lyapunov_exponent("triangle", phi=1.0, t_max=300, method="events", history=True)
    t, flow, trans = res.running()
    assert t.size == res.intervals and flow[-1] == pytest.approx(res.flow) and trans[-1] == pytest.approx(res.transverse)


def test_triangle_first_chaos_point_is_attracting_with_events():
    """Triangle, Φ = 3π/16 (the paper's "first chaos"): its event-located section repeats, and
    λ⊥ with events is negative at every Δt (measured −0.545, −0.546, −0.546, −0.546 for Δt = 0.1,
    0.05, 0.025, 0.0125), as with the fixed step (about −0.55), with the flow exponent zero.

    It used to be +3.4: while sliding on the valley vertex, the reference could keep a far
    side ("nothing in range") that the sensor no longer saw, once the robot had crossed the
    next segment's line without a stage seeing it; a copy 1e-8 away, sensing afresh, did not
    slide, and the two separated by O(1) once a period. And where switching surfaces meet,
    relabellings of a few ulps of Δt escaped the stall counter until the step's 64 pieces
    were used up and its last 0.08 was taken as one first-order piece."""
    for dt in (0.1, 0.05):
        r = L.lyapunov_exponent("triangle", phi="3/16pi", dt=dt, t_max=1000.0, method="events", history=True)
        assert -0.6 < r.transverse < -0.5, (dt, r.transverse)
        assert abs(r.flow) < 1e-3, (dt, r.flow)
        assert r.history[:, 1].max() < 0.0  # no interval in which the copies separate


def test_the_events_default_d0_keeps_a_periodic_square_orbit_periodic_at_the_papers_step():
    """Square 0.3π at Δt = 0.1 (T = 3000): λ = 0.004 from the default d0 = 1e-4 (measured),
    0.334 from 1e-8, whose copies the event steps' non-smooth errors kick apart; at Δt = 0.05
    |λ| < 0.001 from either (config.LYAP_EVENTS_D0)."""
    kw = dict(phi="0.3pi", y0=-2.0, t_max=3000, method="events")
    default = L.lyapunov_exponent("square", dt=0.1, **kw)
    assert default.d0 == 1e-4 and abs(default.flow) < 0.02 and default.transverse < -0.2
    assert L.lyapunov_exponent("square", dt=0.1, d0=1e-8, **kw).flow > 0.2
    assert L.lyapunov_exponent("square", phi=1.0, t_max=300).d0 == 1e-8  # the fixed step's
    fine = L.lyapunov_exponent("square", dt=0.05, **kw)
    assert abs(fine.flow) < 1e-3 and abs(fine.transverse - default.transverse) < 0.02
