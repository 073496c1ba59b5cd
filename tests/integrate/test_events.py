"""The event-located method: located switches against a naive bisection, convergence orders,
exact section crossings, and the method recorded in every result."""

import math

import numpy as np
import pytest

import naive_events
import wallchaos as wc
from wallchaos.integrate.events import locate_switch
from wallchaos.integrate.rk4 import run_rows
from wallchaos.model.params import ParameterError, RobotParams
from wallchaos.model.sensor import VERTEX

T_ORDER = 100.0


def _final_errors(wall, phi, method, dts, *, y0=-2.0):
    """Largest state error on the t = 0.1·n grid over T = 100 against the method's own run at Δt/64."""
    ref = wc.simulate(wall, phi=phi, y0=y0, dt=dts[0] / 64, t_max=T_ORDER, method=method)
    every = 64
    r = np.column_stack([ref[c].values[::every] for c in ("x", "y", "theta_unwrapped")])
    out = []
    for dt in dts:
        ds = wc.simulate(wall, phi=phi, y0=y0, dt=dt, t_max=T_ORDER, method=method)
        st = round(dts[0] / dt)
        a = np.column_stack([ds[c].values[::st] for c in ("x", "y", "theta_unwrapped")])
        out.append(float(np.abs(a - r).max()))
    return np.array(out), ref.attrs


# Non-chaotic runs with a switch every few steps (located switches at Δt/64 over T = 100):
# sawtooth 19π/64 (19), square π/4 (46, 9 sliding segments), triangle 0.3π (39), sawtooth
# π/64 (55, 9 sliding segments; its edge-ray pieces graze the wall and are stiff). Not here:
# square 19π/64, which at Δt = 0.05 meets corners it steps over; and triangle 3π/16, whose
# orbit passes a corner each period (the valley vertex on the left edge ray while that ray
# grazes the next segment: two switching surfaces meet), resolved there by escapes with the
# exact sensor (88 unlocated switches at Δt/64), so it converges at about first order
# (2.4e-3, 1.2e-3, 3.6e-4 for Δt = 0.05, 0.025, 0.0125; docs/flow.md).
ORDER_CASES = [("sawtooth", "19/64pi"), ("square", "1/4pi"), ("triangle", "0.3pi"), ("sawtooth", "1/64pi")]


@pytest.mark.parametrize("wall, phi", ORDER_CASES)
def test_events_fourth_order_where_fixed_step_is_not(wall, phi):
    dts = (0.05, 0.025, 0.0125)
    err, attrs = _final_errors(wall, phi, "events", dts)
    orders = np.log2(err[:-1] / err[1:])
    assert attrs["switches"] >= 15
    assert (orders >= 3.5).all(), (err, orders)
    err_rk4, _ = _final_errors(wall, phi, "rk4", dts)
    # The fixed step is about first order here (shown, and far from fourth).
    assert np.log2(err_rk4[0] / err_rk4[-1]) / 2 < 3.0, err_rk4


@pytest.mark.parametrize("wall, y0", [("flat", -2.0), ("flat", -60.0)])
def test_both_fourth_order_without_jumps(wall, y0):
    dts = (0.1, 0.05, 0.025)
    for method in ("rk4", "events"):
        err, _ = _final_errors(wall, "0.25pi", method, dts, y0=y0)
        assert (np.log2(err[:-1] / err[1:]) >= 3.7).all(), (method, err)


def test_circle_matches_the_analytic_solution():
    """Nothing in range: ω = α(R − r) = 1, the robot drives the unit circle; both methods agree
    with it to fourth order and with each other bit for bit."""
    errs = {}
    for method in ("rk4", "events"):
        e = []
        for dt in (0.1, 0.05):
            ds = wc.simulate("flat", phi="0.25pi", y0=-60.0, dt=dt, t_max=20.0, method=method)
            t = ds["t"].values
            e.append(max(np.abs(ds["x"].values - np.sin(t)).max(), np.abs(ds["y"].values - (-60 + 1 - np.cos(t))).max()))
        errs[method] = e
        assert math.log2(e[0] / e[1]) > 3.8
    assert errs["rk4"] == errs["events"]


def _cases(n, seed):
    rng = np.random.default_rng(seed)
    walls = ["square", "triangle", "sawtooth", "sine"]
    for j in range(n):
        yield walls[j % 4], rng.uniform(0.05, 0.95) * math.pi, rng.uniform(-3.5, -1.2), rng.uniform(0, 200)


def test_located_switches_match_a_naive_bisection_on_the_state():
    """Along runs on every wall, each switch the method locates agrees to 1e-12 in time
    with a plain-Python bisection that asks the naive sensor at z_F(τ) what it sees.

    Except at tangential switches (the closest point passing from a segment onto its end
    vertex, or the next segment): there the two candidates' distances agree to second order,
    the reading is C¹, and which one the sensor names is decided by rounding for ~1e-7 in
    time (those are checked to 1e-6; their precision does not matter for the order)."""
    checked = tangential = 0
    for wall_name, phi, y0, t_skip in _cases(24, 11):
        wall = wc.get_wall(wall_name)
        p = RobotParams(phi=phi, dt=0.1)
        prm, geo = run_rows(p, "linear"), tuple(wall.geometry(p.R))
        ds = wc.simulate(wall, phi=phi, y0=y0, t_max=t_skip + 30.0)
        start = int(t_skip / 0.1)
        for n in range(start, start + 300):
            state = (float(ds["x"][n]), float(ds["y"][n]), float(ds["theta_unwrapped"][n]))
            tau, *features = locate_switch(*state, 0.1, prm, geo)
            if tau <= 0.0:
                continue
            ref = naive_events.locate_by_bisection(wall, state, 0.1, phi=phi)
            if ref is None:
                continue  # a switch there and back within the step: nothing to compare
            if naive_events.tangential(wall, state, ref, phi=phi):
                tangential += 1
                assert abs(tau - ref) <= 1e-6
                continue
            assert abs(tau - ref) <= 1e-12, (wall_name, phi, n, tau, ref, features)
            checked += 1
            if checked % 8 == 0:
                break
    assert checked >= 60 and tangential < checked


def test_event_section_of_a_periodic_orbit_repeats():
    """Sawtooth at Φ = 19π/64 (the paper's "chaotic channel"), Δt = 0.0125: the flow's orbit is a
    fixed point of the section map. With events its 1000 forward crossings repeat to 1e-9;
    the fixed step's jitter by more than 1e-7."""
    spread = {}
    for method in ("events", "rk4"):
        sec = wc.section("sawtooth", phi="19/64pi", dt=0.0125, t_max=11_500.0, method=method)
        y = sec["y"].values[sec["direction"].values == 1]
        y = y[-1000:]
        assert y.size == 1000
        spread[method] = float(np.ptp(y))
    assert spread["events"] <= 1e-9, spread
    assert spread["rk4"] >= 1e-7, spread


def test_results_name_their_method_and_count_switches():
    ds = wc.simulate("square", phi="1/4pi", t_max=50.0, method="events")
    assert ds.attrs["method"] == "events" and ds.attrs["switches"] > 0
    assert {"unlocated_switches", "sliding_segments"} <= set(ds.attrs)
    assert wc.simulate("square", phi="1/4pi", steps=10).attrs["method"] == "rk4"
    sec = wc.section("square", phi="1/4pi", t_max=200.0, method="events")
    assert sec.attrs["method"] == "events" and sec.attrs["switches"] > 0
    b = wc.batch_section("square", phi=[0.7, 0.8, 0.9], t_max=200.0, method="events")
    assert b.attrs["method"] == "events" and (b["switches"].values > 0).all()


def test_batch_equals_single_runs_and_serial_equals_parallel():
    phis = np.array([0.5, 0.8, 1.1, 2.0])
    b = wc.batch_section("triangle", phi=phis, y0=-2.5, t_max=400.0, method="events")
    s = wc.batch_section("triangle", phi=phis, y0=-2.5, t_max=400.0, method="events", parallel=False)
    for name in ("y", "theta", "t", "switches", "x_final"):
        np.testing.assert_array_equal(b[name].values, s[name].values)
    one = wc.section("triangle", phi=phis[2], y0=-2.5, t_max=400.0, method="events")
    first, count = int(b["first"][2]), int(b["count"][2])
    np.testing.assert_array_equal(one["y"].values, b["y"].values[first:first + count])


def test_events_agree_with_rk4_where_nothing_switches():
    a = wc.simulate("flat", phi="0.25pi", y0=-60.0, steps=500)
    b = wc.simulate("flat", phi="0.25pi", y0=-60.0, steps=500, method="events")
    np.testing.assert_array_equal(a["x"].values, b["x"].values)


# bang_bang runs with Filippov sliding (tests/integrate/test_sliding.py); a controller does not.
@pytest.mark.parametrize("kw, word", [({"method": "euler"}, "method"), ({"method": "events", "law": "dead_band"}, "dead_band")])
def test_bad_method_is_a_parameter_error(kw, word):
    with pytest.raises(ParameterError, match=word):
        wc.simulate("square", phi=1.0, steps=5, **kw)
    with pytest.raises(ParameterError):
        wc.batch_section("square", phi=1.0, steps=5, **kw)


def test_events_every_keeps_the_same_states_as_all_of_them():
    full = wc.simulate("square", phi="1/4pi", steps=301, method="events")
    kept = wc.simulate("square", phi="1/4pi", steps=301, method="events", every=7)
    assert kept.sizes["t"] == 301 // 7 + 1
    for name in ("t", "x", "y", "theta_unwrapped", "s", "segment", "kind"):
        np.testing.assert_array_equal(kept[name].values, full[name].values[::7])
    assert kept.attrs["switches"] == full.attrs["switches"] and kept.attrs["every"] == 7


def test_coarse_steps_follow_the_flow_at_a_narrow_sector():
    """Sawtooth, Φ = π/64 (the paper's "narrow channel"): the sector is 0.098 rad wide, so the
    left edge ray meets the wall at a grazing angle right after "nothing in range" gives way
    to it, and the held field there is stiff (|∂θ̇/∂θ| ≈ 94: Δt·λ ≈ −4.7 at Δt = 0.05, outside
    RK4's stability interval); past the teeth the robot slides within 0.1 of a vertex. Before
    those pieces were cut (``EVENT_STIFF``) the robot turned back at Δt = 0.05 and 0.1. Now
    the runs at Δt = 0.1 and 0.05 agree with the one at Δt = 0.1/64 on the whole grid of T = 100
    (measured 3.0e-5 and 1.4e-6; rk4 is off by ~1e-2 there) and x grows at every step."""
    ref = wc.simulate("sawtooth", phi="1/64pi", y0=-2.0, dt=0.1 / 64, t_max=T_ORDER, method="events")
    for dt, tol in ((0.1, 1e-4), (0.05, 1e-5)):
        ds = wc.simulate("sawtooth", phi="1/64pi", y0=-2.0, dt=dt, t_max=T_ORDER, method="events")
        st = round(dt / (0.1 / 64))
        err = max(float(np.abs(ds[c].values - ref[c].values[::st]).max()) for c in ("x", "y", "theta_unwrapped"))
        assert err <= tol, (dt, err)
        assert (np.diff(ds["x"].values) > 0.0).all(), dt
        assert ds.attrs["unlocated_switches"] == 0
    sec = wc.section("sawtooth", phi="1/64pi", y0=-2.0, dt=0.1, t_max=1000.0, method="events")
    assert (sec["direction"].values == 1).sum() >= 90 and (sec["direction"].values == -1).sum() == 0


def test_a_vertex_reached_inside_the_sector_starts_no_slide():
    """Sine, Φ = 0.6π, from t = 11 of the run at y0 = −2.5: the closest point of a segment
    reaches its end inside the sector, where the reading is continuous. The slide test took
    that vertex for one on an edge ray and sensed the far side with the heading turned off
    it (another heading's reading, farther): 5 of 6 starts 1e-8 apart slid and ended 0.09
    from the flow after one time unit. Now none slides and each follows the flow (the fixed
    step at Δt = 1e-4, measured 9e-9 away) past the vertex."""
    ref = wc.simulate("sine", phi="0.6pi", y0=-2.5, dt=0.025, t_max=11.0, method="events")
    c = np.array([float(ref.x[-1]), float(ref.y[-1]), float(ref.theta_unwrapped[-1])])
    flow = wc.simulate("sine", phi="0.6pi", x0=c[0], y0=c[1], theta0=c[2], dt=1e-4, t_max=1.0)
    end = np.array([float(flow.x[-1]), float(flow.y[-1]), float(flow.theta_unwrapped[-1])])
    rng = np.random.default_rng(1)
    for _ in range(6):
        e = rng.normal(size=3)
        s = c + 1e-8 * e / np.linalg.norm(e)
        run = wc.simulate("sine", phi="0.6pi", x0=s[0], y0=s[1], theta0=s[2], dt=0.025, t_max=1.0, method="events")
        assert run.attrs["sliding_segments"] == 0 and (run["kind"].values == VERTEX).any()
        got = np.array([float(run.x[-1]), float(run.y[-1]), float(run.theta_unwrapped[-1])])
        assert np.linalg.norm(got - end) < 1e-6


def test_a_slide_that_reaches_the_line_of_its_vertex_segment_stays_finite():
    """Square, Φ = π/8: the robot slides on the vertex (5, −1) on its left ray until it reaches
    the line y = −1 of the next segment, where the ray lies along that segment and the far
    side's edge crossing (which the exit hands over to) has its continuation's pole. At
    Δt = 0.003125 the exit landed on the line to 1e-15: the held reading was infinite, θ
    became inf at t = 4.006 and the run NaN (or a segmentation fault in the sensor). Now
    the kernel steps past a held field that is not finite with the exact sensor, counted as
    unlocated, and the run follows the Δt = 0.00625 one (measured 2.1e-6 apart at T = 40)."""
    ends = []
    for dt in (0.00625, 0.003125):
        run = wc.simulate("square", phi="pi/8", dt=dt, t_max=40.0, method="events")
        for name in ("x", "y", "theta_unwrapped"):
            assert np.isfinite(run[name].values).all(), (dt, name)
        assert run.attrs["unlocated_switches"] >= 1
        ends.append(np.array([float(run.x[-1]), float(run.y[-1]), float(run.theta_unwrapped[-1])]))
    assert np.abs(ends[1] - ends[0]).max() < 1e-5
    sec = wc.section("square", phi="pi/8", dt=0.003125, t_max=40.0, method="events")
    assert sec.sizes["crossing"] >= 3 and np.isfinite(sec["y"].values).all() and np.isfinite(sec["theta"].values).all()


def test_a_step_records_its_pieces_without_changing_them():
    """``event_step(..., rec, rec_n)`` (the spectrum's tangent map follows it): the same step
    as without a record, bit for bit; its pieces chain (each starts with the motion the last
    one ended with, the lengths add up to Δt) and the slides are marked (square π/4 slides)."""
    from wallchaos import config
    from wallchaos.integrate.events import (ER_F, ER_HOW, ER_NEXT, ER_SLIDE, ER_TAU, EV_ENTRY, ER_EVENT, N_EREC,
                                            event_step, no_section_buffers, sense_feature)
    from wallchaos.measures.spectrum import _setup
    from wallchaos.model.params import DEFAULTS as D

    _w, prm, geo, _n, _r, _s = _setup("square", math.pi / 4, D["y0"], D["theta0"], D["v"], D["alpha"], D["R"],
                                      D["r"], 0.05, 2000, None, "linear", 0.3, config.LYAP_RENORM)
    bk, bv, bd = no_section_buffers()
    rec = np.full((config.EVENT_MAX_PIECES + config.EVENT_STIFF_PIECES + 16, N_EREC), np.nan)
    rec_n = np.zeros(1, np.int64)
    k, i, m, qx, qy = sense_feature(0.0, D["y0"], D["theta0"], prm, geo)
    state = (0.0, D["y0"], D["theta0"], k, i, m, qx, qy, 0, k, i, m, qx, qy)
    def same(a, b):  # a segment's motion has no point: (nan, nan)
        return np.array_equal(np.asarray(a, float), np.asarray(b, float), equal_nan=True)

    slid = entries = 0
    for _ in range(2000):
        plain = event_step(*state, prm, geo, 0.0, 0.0, bk, bv, bd, 0, 0)
        out = event_step(*state, prm, geo, 0.0, 0.0, bk, bv, bd, 0, 0, rec, rec_n)
        assert same(out, plain)
        n = int(rec_n[0])
        assert 1 <= n <= rec.shape[0]
        assert same(rec[0, :3], state[:3]) and same(rec[0, ER_F:ER_F + 5], state[3:8])
        for p in range(n - 1):
            assert same(rec[p, ER_NEXT:ER_NEXT + 5], rec[p + 1, ER_F:ER_F + 5])
        assert same(rec[n - 1, ER_NEXT:ER_NEXT + 5], out[3:8])
        assert rec[:n, ER_TAU].sum() == pytest.approx(0.05, abs=1e-12)
        slid += int((rec[:n, ER_HOW] == ER_SLIDE).sum())
        entries += int((rec[:n, ER_EVENT] == EV_ENTRY).sum())
        state = out[:14]
    assert slid > 100 and entries > 5
