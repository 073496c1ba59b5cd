"""Filippov sliding of the bang-bang law under the event-located method: closed forms on the
flat wall, a naive twin on seeded and generated cases, the counts, and the refusals."""

import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

import naive_sliding
import wallchaos as wc
from wallchaos.integrate.events import sense_feature
from wallchaos.integrate.rk4 import run_rows
from wallchaos.integrate.sliding import SLIDING_LAW, SLIDING_RAY, reading_gradient
from wallchaos.model.params import ParameterError, RobotParams
from wallchaos.model.switching import held_reading
from wallchaos.model.sensor import EDGE_LEFT, EDGE_RIGHT, INTERIOR, VERTEX

BB = {"law": "bang_bang", "method": "events"}


def test_parallel_slide_on_the_flat_wall_is_exact():
    """At distance r along the left edge ray of a flat wall, heading parallel: the sliding
    solution is the straight line at constant speed, θ = 0 (ω_eq = 0), the whole run slides."""
    phi = math.pi / 6
    r = 1.5 / math.sin(phi)
    ds = wc.simulate("flat", phi=phi, y0=-1.5, r=r, t_max=50.0, **BB)
    assert np.abs(ds["y"].values + 1.5).max() <= 1e-12
    assert np.abs(ds["theta_unwrapped"].values).max() <= 1e-12
    np.testing.assert_allclose(ds["x"].values, ds["t"].values, atol=1e-11)
    assert (ds["sliding"].values[1:] == SLIDING_LAW).all()
    assert ds.attrs["sliding_segments"] == 1 and ds.attrs["sliding_exits"] == 0
    assert ds.attrs["sliding_time"] == pytest.approx(50.0, abs=1e-9)


def _slide_rows(ds):
    return np.flatnonzero(ds["sliding"].values == SLIDING_LAW)


@pytest.mark.parametrize("phi, y0, theta0", [(0.25 * math.pi, -2.0, 0.3), (0.3 * math.pi, -2.8, -0.2),
                                             (0.15 * math.pi, -0.5, 0.1)])
def test_flat_wall_slide_follows_the_closed_form(phi, y0, theta0):
    """Sliding on s = r with the left ray's crossing seen: y = −r sin(θ + Φ) (the surface) and
    θ̇ = −v sin θ / (r cos(θ + Φ)), whose first integral r(cos Φ ln|sin θ| − θ sin Φ) + v t
    is constant."""
    r = 3.0
    ds = wc.simulate("flat", phi=phi, y0=y0, theta0=theta0, dt=0.01, t_max=30.0, **BB)
    rows = _slide_rows(ds)
    assert rows.size > 500, rows.size
    th = ds["theta_unwrapped"].values[rows]
    y = ds["y"].values[rows]
    t = ds["t"].values[rows]
    assert np.abs(y + r * np.sin(th + phi)).max() <= 1e-10
    keep = np.abs(th) > 1e-3
    inv = r * (math.cos(phi) * np.log(np.abs(np.sin(th[keep]))) - th[keep] * math.sin(phi)) + t[keep]
    assert keep.sum() > 20
    assert np.ptp(inv) <= 1e-8, np.ptp(inv)
    # θ → 0 along the slide (the parallel motion attracts at rate v / (r cos Φ)).
    assert abs(ds["theta_unwrapped"].values[-1]) < 1e-4


def _compare_with_naive(wall, phi, y0, theta0, steps, dt, tol):
    ds = wc.simulate(wall, phi=phi, y0=y0, theta0=theta0, dt=dt, steps=steps, **BB)
    assert ds.attrs["ray_sliding_segments"] == 0  # the naive twin has no ray slides
    rows, t_slide = naive_sliding.run(wc.get_wall(wall), 0.0, y0, theta0, steps, phi=phi, dt=dt)
    ref = np.array([row[1:4] for row in rows])
    got = np.column_stack([ds[c].values for c in ("x", "y", "theta_unwrapped")])
    err = np.abs(got - ref).max()
    assert err <= tol, (wall, phi, y0, theta0, err)
    flags = np.array([row[4] for row in rows])
    assert ((ds["sliding"].values == SLIDING_LAW) == flags).mean() >= 0.98
    assert ds.attrs["sliding_time"] == pytest.approx(t_slide, abs=max(tol, 1e-6))
    return ds


# Windows that end before the first vertex the robot meets while sliding where a ray slide
# starts (the naive twin follows the law surface only): square 0.2π (75 steps), triangle
# 0.22π (110), sine 0.2π (100; 64 segments make the naive sensor slow). The square's window
# passes a corner of the visible set (the slide's ray crossing reaches the top's end while
# the far bottom vertex, 1e-9 beyond r, takes over): the two resolve its ~1e-6-long chatter
# differently and differ by 4e-6 after it, hence its tolerance.
SEEDED = [("flat", 0.25 * math.pi, -2.0, 0.3, 300, 1e-7), ("flat", 0.1 * math.pi, -1.0, -0.4, 300, 1e-7),
          ("flat", 0.4 * math.pi, -3.5, 0.6, 300, 1e-7), ("square", 0.2 * math.pi, -2.0, 0.0, 75, 1e-5),
          ("triangle", 0.22 * math.pi, -2.5, 0.0, 110, 1e-7), ("sine", 0.2 * math.pi, -2.0, 0.0, 100, 1e-7)]


@pytest.mark.parametrize("wall, phi, y0, theta0, steps, tol", SEEDED)
def test_matches_the_naive_filippov_integrator(wall, phi, y0, theta0, steps, tol):
    ds = _compare_with_naive(wall, phi, y0, theta0, steps, 0.1, tol)
    assert ds.attrs["sliding_segments"] >= 1
    if wall in ("square", "triangle"):
        assert ds.attrs["sliding_exits"] >= 1  # entry and exit both compared


@settings(max_examples=12)
@given(phi=st.floats(0.08 * math.pi, 0.45 * math.pi), y0=st.floats(-3.6, -0.3), theta0=st.floats(-0.7, 0.7))
def test_matches_the_naive_integrator_on_the_flat_wall(phi, y0, theta0):
    _compare_with_naive("flat", phi, y0, theta0, 150, 0.1, 1e-7)


def test_entry_and_exit_are_counted_and_located():
    """On the square a slide along a top ends where the ray crossing reaches the corner
    vertex (b = 0 there: the reading no longer depends on θ)."""
    ds = wc.simulate("square", phi=0.2 * math.pi, y0=-2.0, t_max=300.0, **BB)
    a = ds.attrs
    assert a["sliding_segments"] >= 3 and a["sliding_segments"] - a["sliding_exits"] in (0, 1)
    flags = ds["sliding"].values != 0
    starts = np.flatnonzero(flags[1:] & ~flags[:-1])
    assert starts.size >= 2
    frac = flags.mean()
    assert abs(frac - a["sliding_time"] / 300.0) < 0.02
    assert 0 < a["sliding_time"] < 300.0


def test_rk4_chatters_where_events_slide():
    """The flat-wall slide: the fixed step flips sign(s − r) (hence ω) at nearly every step
    and its stages turn back and forth, so that θ returns to 0 at the grid times while y
    drifts; the sliding motion never flips and keeps its distance."""
    kw = dict(phi=0.25 * math.pi, y0=-2.0, theta0=0.3, t_max=60.0, law="bang_bang")
    ev = wc.simulate("flat", method="events", **kw)
    fx = wc.simulate("flat", **kw)
    late = ev["t"].values > 30.0
    flips_fx = int(np.sum(np.diff(np.sign(fx["s"].values[late] - 3.0)) != 0))
    flips_ev = int(np.sum(np.diff(np.sign(ev["s"].values[late] - 3.0)) != 0))
    assert flips_fx > 250 and flips_ev == 0
    assert np.ptp(ev["y"].values[late]) < 1e-6 < 1e-4 < np.ptp(fx["y"].values[late])
    assert (ev["sliding"].values[late] == SLIDING_LAW).all()


def test_analytic_gradient_matches_differences():
    wall = wc.get_wall("square")
    p = RobotParams(phi=0.3 * math.pi, dt=0.1)
    prm, geo = run_rows(p, "bang_bang"), tuple(wall.geometry(p.R))
    rng = np.random.default_rng(5)
    checked = 0
    for _ in range(200):
        x, y, th = rng.uniform(0, 10), rng.uniform(-4, -1.2), rng.uniform(-1.5, 1.5)
        k, i, m, qx, qy = sense_feature(x, y, th, prm, geo)
        if k not in (INTERIOR, VERTEX, EDGE_LEFT, EDGE_RIGHT):
            continue
        g = reading_gradient(k, i, m, qx, qy, x, y, th, prm, geo)
        for c in range(3):
            z = [x, y, th]
            h = 1e-6
            z[c] += h
            fp = held_reading(k, i, m, qx, qy, *z, prm, geo)
            z[c] -= 2 * h
            fm = held_reading(k, i, m, qx, qy, *z, prm, geo)
            assert g[c] == pytest.approx((fp - fm) / (2 * h), abs=1e-6 * (1 + abs(g[c])))
        checked += 1
    assert checked > 100


def test_runs_report_sliding_everywhere():
    sec = wc.section("square", phi=0.2 * math.pi, t_max=300.0, **BB)
    assert sec.attrs["method"] == "events" and sec.attrs["sliding_time"] > 0
    assert {"switches", "sliding_segments", "sliding_exits", "sliding_time"} <= set(sec.attrs)
    phis = np.array([0.15, 0.2, 0.25]) * math.pi
    b = wc.batch_section("square", phi=phis, t_max=300.0, **BB)
    s = wc.batch_section("square", phi=phis, t_max=300.0, parallel=False, **BB)
    for name in ("y", "theta", "t", "switches", "sliding_time", "sliding_exits", "x_final"):
        np.testing.assert_array_equal(b[name].values, s[name].values)
    assert sec.attrs["sliding_time"] == b["sliding_time"].values[1]
    one = wc.simulate("square", phi=phis[1], t_max=300.0, **BB)
    assert one.attrs["switches"] == int(b["switches"].values[1])
    np.testing.assert_array_equal(one["x"].values[-1], b["x_final"].values[1])


def test_smooth_laws_mark_their_ray_slides():
    ds = wc.simulate("square", phi="1/4pi", t_max=100.0, method="events")
    assert ((ds["sliding"].values == SLIDING_RAY) == (ds["kind"].values == 5)).all()
    assert (ds["sliding"].values == SLIDING_RAY).any()
    assert "sliding_time" not in ds.attrs


def test_the_finite_difference_twin_refuses_bang_bang_by_name():
    """(The saltation spectrum, the two-trajectory exponents and the section map run bang_bang
    on its kernel: tests/measures/test_spectrum_sliding.py, tests/measures/test_lyapunov_sliding.py.)"""
    from wallchaos.measures.spectrum import finite_difference_spectrum
    with pytest.raises(ParameterError, match="bang_bang"):
        finite_difference_spectrum("square", phi=0.5, law="bang_bang", t_max=10.0)
