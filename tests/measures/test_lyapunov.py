"""Two-trajectory Lyapunov exponents: against the naive twin, known answers, independence of the settings."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import naive_chaos
from conftest import WALL_NAMES
import wallchaos as wc
from wallchaos import config
from wallchaos.measures import lyapunov as L
from wallchaos.measures.maps import logistic
from wallchaos.integrate.rk4 import batch_runs
from wallchaos.model.rows import N_STATE, param_rows, state_rows
from wallchaos.model.params import ParameterError


def _kernel(wall, x0, y0, th0, *, phi, d0, u, n_renorm, n_skip, n_total, **robot):
    runs = batch_runs(phi=phi, x0=x0, y0=y0, theta0=th0, **robot)
    prm = param_rows(runs, 0)[0]
    hist = np.zeros((n_total // n_renorm, 2))
    out = np.zeros(L.N_OUT)
    u = np.asarray(u) / np.linalg.norm(u)
    L._benettin(state_rows(runs)[0], prm, tuple(wall.geometry(runs["R"][0])), wall.period, d0, u,
                n_renorm, n_skip, n_total, hist, out, np.empty((L.BENETTIN_WORK, N_STATE)))
    return hist[:int(out[L.O_INTERVALS])], out, u


def _check_twin(name, phi, y0, th0, d0, n_renorm, n_skip, n_total, **robot):
    wall = wc.get_wall(name)
    hist, out, u = _kernel(wall, 0.0, y0, th0, phi=phi, d0=d0, u=(1.0, -0.5, 2.0), n_renorm=n_renorm,
                           n_skip=n_skip, n_total=n_total, **robot)
    logs, n_f, n_b = naive_chaos.benettin(wall, 0.0, y0, th0, phi=phi, d0=d0, u=tuple(u), n_renorm=n_renorm,
                                          n_skip=n_skip, n_total=n_total, lam=wall.period, **robot)
    assert hist.shape[0] == len(logs)
    # Trajectories agree to ~1e-14, so the logarithms of separations of 1e-5 or more to ~1e-9.
    np.testing.assert_allclose(hist, np.array(logs).reshape(-1, 2), rtol=0, atol=1e-7)
    assert (out[L.O_FORWARD], out[L.O_BACKWARD]) == (n_f, n_b)
    np.testing.assert_allclose(out[L.O_FLOW], sum(a for a, _ in logs), atol=1e-6)


@settings(max_examples=30)
@given(name=st.sampled_from(WALL_NAMES), phi=st.floats(0.02, math.pi), y0=st.floats(-5.0, -0.5),
       th0=st.floats(-1.0, 1.0), d0=st.floats(1e-5, 1e-3), n_renorm=st.integers(1, 7), n_total=st.integers(1, 50),
       skip=st.floats(0.0, 0.9))
def test_kernel_matches_naive_twin(name, phi, y0, th0, d0, n_renorm, n_total, skip):
    n_total = max(n_total, n_renorm)
    _check_twin(name, phi, y0, th0, d0, n_renorm, int(skip * n_total), n_total)


@pytest.mark.parametrize("name, phi, y0, th0, robot", [
    ("flat", math.pi, -3.0, 0.0, {}),                  # Φ = π, exactly at the set point
    ("square", 0.5, -1.0, 0.0, {}),                    # starts on the wall's lower level
    ("sawtooth", 1.0, -2.0, 0.0, {"r": 4.0}),          # r = R: never turns left
    ("triangle", 2.0, -2.0, 0.3, {"r": 0.0}),          # r = 0: never turns right
    ("sine", math.pi / 2, -2.0, 0.0, {"dt": 0.05, "alpha": 2.0, "v": 1.5}),
    ("square", 19 / 64 * math.pi, -60.0, 0.0, {}),     # sees no wall: a circle
])
def test_kernel_matches_naive_twin_degenerate(name, phi, y0, th0, robot):
    _check_twin(name, phi, y0, th0, 1e-4, 3, 6, 90, **robot)


@settings(max_examples=15)
@given(name=st.sampled_from(["square", "triangle", "sawtooth", "sine"]), phi=st.floats(0.05, math.pi),
       y=st.floats(-5.0, -0.5), th=st.floats(-0.8, 0.8))
def test_next_forward_crossing_matches_naive(name, phi, y, th):
    wall = wc.get_wall(name)
    prm = param_rows(batch_runs(phi=phi), 0)[0]
    got = L._next_forward_crossing(y, th, prm, tuple(wall.geometry(4.0)), wall.period, 400,
                                   np.empty((L.MAP_WORK, N_STATE)))
    ref = naive_chaos.next_forward_crossing(wall, y, th, phi=phi, lam=wall.period, max_steps=400)
    if ref is None:
        assert not got[3] and math.isnan(got[0])
    else:
        assert got[3]
        np.testing.assert_allclose(got[:3], ref, atol=1e-9)


def test_reference_is_the_model_run():
    """The kernel's reference trajectory is the model's: its crossings are the section's."""
    res = L.lyapunov_exponent("sawtooth", phi=19 / 64 * math.pi, y0=-2.0, t_max=600, transient=0.25, renorm=0.5)
    sec = wc.section("sawtooth", phi=19 / 64 * math.pi, y0=-2.0, t_max=600)
    t0 = 0.25 * 600
    t = sec["t"].values
    d = sec["direction"].values
    assert res.crossings_forward == int(((t > t0) & (d == 1)).sum())
    assert res.crossings_backward == int(((t > t0) & (d == -1)).sum())


def test_batch_equals_single_runs():
    phis = np.pi * np.array([0.1, 0.5, 0.94])
    ds = L.batch_lyapunov("square", phi=phis, y0=[-2.0, -3.0], outer=True, t_max=400)
    for i, phi in enumerate(phis):
        for j, y0 in enumerate((-2.0, -3.0)):
            one = L.lyapunov_exponent("square", phi=phi, y0=y0, t_max=400)
            k = i * 2 + j
            assert ds["lyapunov"].values[k] == one.flow
            assert ds["lyapunov_transverse"].values[k] == one.transverse


def test_circle_has_zero_exponent():
    """A robot that sees no wall drives a circle of radius v/(α(R−r)) = 1: neutral, λ = 0."""
    res = L.lyapunov_exponent("square", phi=math.pi / 3, y0=-60.0, t_max=2000)
    # Separations stay bounded, so the estimate is log(C)/T: ~1e-3 for T = 1400.
    assert abs(res.flow) < 2e-3 and abs(res.transverse) < 2e-3
    assert res.collapsed == 0


def test_stable_orbits_have_nonpositive_exponents():
    flat = L.lyapunov_exponent("flat", phi=1.0, y0=-2.0, t_max=1000)
    assert abs(flat.flow) < 1e-3          # translation along the flat wall is exactly neutral
    assert flat.transverse < -0.05        # the approach to y = −3 is damped
    sq = L.lyapunov_exponent("square", phi=math.pi / 64, y0=-2.0)
    assert sq.flow < 0 and sq.transverse < 0 and sq.map < 0


@pytest.mark.parametrize("name, phi", [("square", 60 / 64 * math.pi), ("sawtooth", 121 / 128 * math.pi)])
def test_chaotic_exponent_does_not_depend_on_the_settings(name, phi):
    """Two independent settings of the method agree within 5 % (stated tolerance, docs/chaos.md)."""
    a = L.lyapunov_exponent(name, phi=phi, y0=-2.0, d0=1e-9, renorm=0.5)
    b = L.lyapunov_exponent(name, phi=phi, y0=-2.0, d0=1e-7, renorm=2.0, perturbation=(0.0, 1.0, -1.0))
    assert a.flow > 0.03 and b.flow > 0.03
    assert abs(a.flow - b.flow) < 0.05 * a.flow
    assert abs(a.transverse - b.transverse) < 0.05 * a.transverse


def test_regular_exponent_sign_does_not_depend_on_the_settings():
    for kw in (dict(d0=1e-10, renorm=0.2), dict(d0=1e-6, renorm=5.0)):
        res = L.lyapunov_exponent("triangle", phi=0.3 * math.pi, y0=-2.0, **kw)
        assert res.transverse < -0.1 and abs(res.flow) < config.LYAP_ZERO


def test_section_map_exponent_agrees_with_the_flow():
    flow = L.lyapunov_exponent("square", phi=60 / 64 * math.pi, y0=-2.0)
    smap = L.section_map_lyapunov("square", phi=60 / 64 * math.pi, y0=-2.0, n=1000)
    assert smap.left_at is None and smap.exponent > 1.0
    assert smap.per_time == pytest.approx(flow.transverse, rel=0.2)
    reg = L.section_map_lyapunov("triangle", phi=0.3 * math.pi, y0=-2.0, n=300)
    assert reg.exponent < 0


def test_logistic_map_exponent():
    res = L.map_lyapunov(logistic(4.0), 0.3, n=20000)
    assert res.exponent == pytest.approx(math.log(2.0), rel=0.01)
    r = 3.2
    x1, x2 = ((r + 1 + s * math.sqrt((r + 1) * (r - 3))) / (2 * r) for s in (1, -1))
    exact = 0.5 * math.log(abs(r * (1 - 2 * x1) * r * (1 - 2 * x2)))
    assert L.map_lyapunov(logistic(r), 0.3, n=4000).exponent == pytest.approx(exact, abs=1e-6)


def test_map_that_leaves_reports_it():
    res = L.map_lyapunov(lambda u: u * 2.0 if abs(u[0]) < 5 else np.array([math.nan]), [1.0], n=20, transient=0.0)
    assert res.left_at == 3 and math.isnan(res.exponent)


def test_running_estimate_ends_at_the_result():
    res = L.lyapunov_exponent("square", phi=0.9 * math.pi, y0=-2.0, t_max=500, history=True)
    t, flow, trans = res.running()
    assert t[-1] == pytest.approx(res.time) and flow[-1] == pytest.approx(res.flow)
    assert trans[-1] == pytest.approx(res.transverse)
    with pytest.raises(ParameterError, match="no history"):
        L.lyapunov_exponent("square", phi=1.0, t_max=50).running()


@pytest.mark.parametrize("kw, pattern", [
    (dict(d0=0.0), r"d0 must be in \(0, 1\)"),
    (dict(d0=1.5), r"d0 must be in \(0, 1\)"),
    (dict(renorm=0.0), "renorm must be > 0"),
    (dict(renorm=0.01), "renorm must be >= dt/2"),
    (dict(transient=1.0), r"transient must be in \[0, 1\)"),
    (dict(t_max=1.0, renorm=2.0), "too short"),
    (dict(perturbation=(0, 0, 0)), "perturbation must be"),
    (dict(phi=4.0), r"phi must be in \(0, pi\]"),
    (dict(y0=math.inf), "y0 must be a finite number"),
])
def test_validation(kw, pattern):
    args = dict(phi=1.0, t_max=100)
    args.update(kw)
    with pytest.raises(ParameterError, match=pattern):
        L.lyapunov_exponent("square", **args)


def test_section_map_needs_a_periodic_wall():
    arena = wc.walls.polygon([(0, 0), (10, 0), (10, 10), (0, 10)])
    with pytest.raises(ParameterError, match="not periodic"):
        L.section_map(arena, phi=1.0)
