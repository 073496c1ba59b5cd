"""RK4 runners: against the naive reference, analytic cases, determinism and memory."""

import math
import subprocess
import sys
import tracemalloc

import numba
import numpy as np
import pytest

import naive
from conftest import WALL_NAMES
import wallchaos as wc
from wallchaos import config
from wallchaos.cli import main
from wallchaos.integrate import rk4
from wallchaos.model.params import ParameterError


@pytest.mark.parametrize("name", WALL_NAMES)
@pytest.mark.parametrize("phi", [math.pi / 64, 19 * math.pi / 64, 0.6 * math.pi, math.pi])
@pytest.mark.parametrize("y0", [-1.5, -3.0])
def test_trajectory_matches_naive(name, phi, y0):
    """1000 RK4 steps, the sensor at every stage, within 1e-9 of the plain-Python reference."""
    steps = 1000
    ds = wc.simulate(name, phi=phi, y0=y0, theta0=0.1, steps=steps)
    ref = np.array(naive.trajectory(wc.get_wall(name), 0.0, y0, 0.1, steps, phi=phi))
    for i, col in enumerate(["t", "x", "y", "theta_unwrapped", "s"]):
        np.testing.assert_allclose(ds[col].values, ref[:, i], rtol=0, atol=1e-9, err_msg=col)


def test_trajectory_matches_naive_with_other_parameters():
    kw = dict(v=1.7, alpha=0.6, R=5.0, r=2.0, dt=0.05)
    ds = wc.simulate("sawtooth", phi=1.3, y0=-2.2, steps=1000, **kw)
    ref = np.array(naive.trajectory(wc.get_wall("sawtooth"), 0.0, -2.2, 0.0, 1000, phi=1.3, **kw))
    np.testing.assert_allclose(ds["y"].values, ref[:, 2], atol=1e-9)
    np.testing.assert_allclose(ds["s"].values, ref[:, 4], atol=1e-9)


def test_theta_is_wrapped_and_unwrapped_kept():
    ds = wc.simulate("flat", phi=0.5, y0=-50.0, steps=500)  # sees nothing: circles
    th = ds["theta"].values
    assert (th > -math.pi).all() and (th <= math.pi).all()
    np.testing.assert_allclose(np.cos(th), np.cos(ds["theta_unwrapped"].values), atol=1e-12)
    assert ds["theta_unwrapped"].values[-1] > 2 * math.pi


def _circle_error(dt, T=10.0):
    # No wall within R: ω = α(R − r) constant, a circle of radius v/ω.
    v, alpha, R, r = 1.0, 1.0, 4.0, 3.0
    ds = wc.simulate("flat", phi=1.0, y0=-100.0, v=v, alpha=alpha, R=R, r=r, dt=dt, t_max=T)
    w = alpha * (R - r)
    t = ds["t"].values
    x = v / w * np.sin(w * t)
    y = -100.0 + v / w * (1 - np.cos(w * t))
    return max(abs(ds["x"].values[-1] - x[-1]), abs(ds["y"].values[-1] - y[-1])), ds


def test_no_wall_in_range_drives_a_circle():
    err, ds = _circle_error(0.1)
    assert (ds["s"].values == 4.0).all() and (ds["kind"].values == 0).all()
    radius = np.hypot(ds["x"].values, ds["y"].values - (-100.0 + 1.0))
    np.testing.assert_allclose(radius, 1.0, atol=1e-6)  # v / (α (R − r)) = 1


def test_rk4_converges_with_order_four():
    dts = np.array([0.4, 0.2, 0.1, 0.05])
    errs = np.array([_circle_error(dt)[0] for dt in dts])
    slope = np.polyfit(np.log(dts), np.log(errs), 1)[0]
    assert 3.8 < slope < 4.2, (errs, slope)


@pytest.mark.parametrize("phi", [math.pi / 2, 3 * math.pi / 4, math.pi])
def test_flat_wall_equilibrium_at_distance_r(phi):
    # At distance r, heading along the wall, the reading is r and ω = 0 forever.
    ds = wc.simulate("flat", phi=phi, y0=-3.0, steps=5000)
    np.testing.assert_allclose(ds["y"].values, -3.0, atol=1e-12)
    np.testing.assert_allclose(ds["theta"].values, 0.0, atol=1e-12)
    np.testing.assert_allclose(ds["s"].values, 3.0, atol=1e-12)


def test_flat_wall_is_a_centre_not_an_attractor():
    # With Φ = π the foot of the perpendicular is always seen: s = −y, and
    # E = α(s − r)²/2 + v(1 − cos θ) is a first integral. The robot started off the set
    # point oscillates about it and does not settle.
    ds = wc.simulate("flat", phi=math.pi, y0=-2.5, steps=20000)
    E = 0.5 * (ds["s"].values - 3.0) ** 2 + (1 - np.cos(ds["theta"].values))
    np.testing.assert_allclose(E, E[0], rtol=1e-3)  # RK4 is not symplectic: a slow drift only
    assert np.ptp(ds["y"].values[-2000:]) > 0.5


@pytest.mark.parametrize("frac", [0.55, 0.6, 0.7])
def test_flat_wall_wide_orbits_are_damped_onto_the_foot_visibility_boundary(frac):
    # For π/2 < Φ < π the foot of the perpendicular is in view while |θ| <= Φ − π/2;
    # an orbit swinging wider loses it, sees a farther edge crossing, and is damped onto
    # the boundary orbit. Smaller orbits are closed (E is conserved) and stay as they are.
    phi = frac * math.pi
    wide = wc.simulate("flat", phi=phi, y0=-1.5, steps=60000)["theta"].values
    assert abs(np.abs(wide[-5000:]).max() - (phi - math.pi / 2)) < 0.01
    assert np.abs(wide[:3000]).max() > phi - math.pi / 2 + 0.1
    small = wc.simulate("flat", phi=phi, y0=-2.9, steps=60000)["theta"].values
    np.testing.assert_allclose(np.abs(small[-5000:]).max(), np.abs(small[:3000]).max(), rtol=1e-3)


def test_flat_wall_settles_at_distance_r_only_for_phi_half_pi():
    # At Φ = π/2 the family of closed orbits shrinks to the set point: the robot settles
    # (slowly); below π/2 it settles where a sector edge meets the wall, not at distance r.
    ds = wc.simulate("flat", phi=math.pi / 2, y0=-2.5, steps=200000)
    late = ds["y"].values[-5000:]
    assert np.ptp(late) < 1e-3 and abs(late.mean() + 3.0) < 1e-3
    below = wc.simulate("flat", phi=0.3 * math.pi, y0=-2.5, steps=40000)
    y = below["y"].values[-5000:]
    assert np.ptp(y) < 1e-9
    # The edge ray at θ + Φ meets the wall at distance r: −y = r sin(Φ).
    np.testing.assert_allclose(-y[-1], 3.0 * math.sin(0.3 * math.pi), rtol=1e-6)


def test_r_equal_R_never_turns_left_and_r_zero_never_right():
    ds = wc.simulate("square", phi=1.0, r=4.0, steps=3000)
    assert (np.diff(ds["theta_unwrapped"].values) <= 1e-15).all()
    ds = wc.simulate("square", phi=1.0, r=0.0, steps=3000)
    assert (np.diff(ds["theta_unwrapped"].values) >= -1e-15).all()


def test_simulate_records_parameters_and_units():
    ds = wc.simulate("sine", phi="19/64pi", y0=-2.0, steps=10)
    assert ds.attrs["phi"] == pytest.approx(19 / 64 * math.pi)
    assert ds.attrs["wall"] == "sine" and ds.attrs["wall_n"] == 64 and ds.attrs["steps"] == 10
    assert ds["theta"].attrs["units"] == "rad" and ds.sizes["t"] == 11
    assert ds["t"].values[-1] == pytest.approx(1.0)


def test_neither_steps_nor_t_max_means_t_max_T_MAX():
    from wallchaos.integrate.rk4 import resolve_steps
    from wallchaos.model.params import T_MAX

    assert resolve_steps(0.1) == resolve_steps(0.1, t_max=T_MAX) == 30000
    assert resolve_steps(0.25) == 12000
    traj = wc.simulate("square", phi=1, dt=0.5)
    assert traj.attrs["steps"] == 6000 and traj["t"].values[-1] == T_MAX
    # each run of a batch gets T_MAX in its own steps, as with t_max
    batch = wc.batch_section("square", phi=1.0, dt=[0.5, 1.0])
    assert batch["steps"].values.tolist() == [6000, 3000]
    assert wc.section("square", phi=1, dt=0.5).attrs["steps"] == 6000
    from wallchaos.sweep.api import run_grid

    grid = run_grid("square", axes={"phi": [1.0]}, fixed={"dt": 0.5})
    assert grid.attrs["steps"] == 6000


def test_t_max_and_steps():
    assert wc.simulate("square", phi=1, t_max=3000, dt=0.1).sizes["t"] == 30001
    with pytest.raises(ParameterError, match="either steps or t_max"):
        wc.simulate("square", phi=1, t_max=3, steps=3)
    with pytest.raises(ParameterError, match="steps must be a positive integer"):
        wc.simulate("square", phi=1, steps=0)
    with pytest.raises(ParameterError, match="t_max must be > 0"):
        wc.simulate("square", phi=1, t_max=-1)


@pytest.mark.parametrize("kw, pattern", [
    (dict(phi=0), "phi must be in"), (dict(phi=1, y0=np.nan), "y0 must be a finite number"),
    (dict(phi=1, r=5), r"r must be in \[0, R\]"), (dict(phi=1, law="no_such_law"), "unknown control law 'no_such_law'"),
])
def test_simulate_rejects_bad_input(kw, pattern):
    with pytest.raises(ParameterError, match=pattern):
        wc.simulate("square", **kw)


# --- batches --------------------------------------------------------------------------


def _grid_batch(**kw):
    phis = np.pi * np.array([1 / 64, 19 / 64, 0.5, 15 / 16, 1.0])
    return wc.batch_section("sawtooth", phi=phis, y0=[-1.0, -2.0, -4.0], outer=True, t_max=400, **kw)


def _sections_equal(a, b):
    for name in ("k", "t", "y", "theta", "direction", "count", "x_final", "y_final", "theta_final"):
        np.testing.assert_array_equal(a[name].values, b[name].values, err_msg=name)


def test_batch_matches_single_runs_and_naive_section():
    b = _grid_batch()
    assert b.sizes["run"] == 15
    for i in (0, 7, 14):
        run = wc.run_section(b, i)
        ds = wc.simulate("sawtooth", phi=run.attrs["phi"], y0=run.attrs["y0"], t_max=400)
        rows = list(zip(ds["t"].values, ds["x"].values, ds["y"].values, ds["theta_unwrapped"].values, ds["s"].values))
        ref = naive.section(rows, 10.0)
        assert len(ref) == run.sizes["crossing"]
        if ref:
            ref = np.array(ref)
            np.testing.assert_array_equal(run["k"].values, ref[:, 0])
            np.testing.assert_array_equal(run["direction"].values, ref[:, 4])
            np.testing.assert_allclose(run["t"].values, ref[:, 1], atol=1e-12)
            np.testing.assert_allclose(run["y"].values, ref[:, 2], atol=1e-12)
            np.testing.assert_allclose(run["theta"].values, ref[:, 3], atol=1e-12)


def test_batch_is_bitwise_independent_of_threads_order_and_size():
    ref = _grid_batch()
    numba.set_num_threads(1)
    try:
        _sections_equal(ref, _grid_batch())
    finally:
        numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    _sections_equal(ref, _grid_batch(parallel=False))
    # Reversed order and a sub-batch give the same per-run numbers.
    phis, y0s = ref["phi"].values[::-1], ref["y0"].values[::-1]
    rev = wc.batch_section("sawtooth", phi=phis, y0=y0s, t_max=400)
    for i in range(15):
        a, b = wc.run_section(ref, i), wc.run_section(rev, 14 - i)
        np.testing.assert_array_equal(a["y"].values, b["y"].values)
        np.testing.assert_array_equal(a["theta"].values, b["theta"].values)
    one = wc.batch_section("sawtooth", phi=phis[3], y0=y0s[3], t_max=400)
    np.testing.assert_array_equal(wc.run_section(one, 0)["y"].values, wc.run_section(rev, 3)["y"].values)


def test_batch_is_bitwise_independent_of_buffering(monkeypatch):
    ref = _grid_batch()
    monkeypatch.setattr(config, "SECTION_BUFFER", 3)  # every run stops and resumes often
    monkeypatch.setattr(config, "BUFFER_POINTS", 7)   # and few runs are in flight at once
    monkeypatch.setattr(config, "STEPS_PER_CALL", 10)
    _sections_equal(ref, _grid_batch())


def test_long_run_memory_is_only_its_section():
    # 2 x 10^6 steps: a stored trajectory would need 48 MB; the section is ~2 x 10^4 points.
    steps = 2_000_000
    wc.batch_section("square", phi=1.0, steps=1000)  # compile outside the measurement
    tracemalloc.start()
    b = wc.batch_section("square", phi=1.0, steps=steps)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    n = b.sizes["crossing"]
    assert n > 15_000
    assert peak < 64 * n * 8 + 2_000_000, (peak, n)  # a few copies of the section, nothing per step


def test_batch_broadcasting_and_validation():
    b = wc.batch_section("square", phi=[0.5, 1.0], y0=[[-1.0], [-2.0]], steps=100)
    assert b.sizes["run"] == 4
    with pytest.raises(ParameterError, match="do not broadcast"):
        wc.batch_section("square", phi=[0.5, 1.0, 2.0], y0=[-1.0, -2.0], steps=10)
    with pytest.raises(ParameterError, match=r"phi must be in \(0, pi\], got 4.0"):
        wc.batch_section("square", phi=[0.5, 4.0], steps=10)
    with pytest.raises(ParameterError, match=r"r must be in \[0, R\] = \[0, 2\]"):
        wc.batch_section("square", phi=1.0, R=[2.0, 4.0], r=3.0, steps=10)
    with pytest.raises(ParameterError, match="empty"):
        wc.batch_section("square", phi=[], steps=10)
    with pytest.raises(ParameterError, match="not periodic"):
        wc.batch_section(wc.walls.polygon([(-5, -5), (5, -5), (5, 5), (-5, 5)]), phi=1.0, steps=10)
    arena = wc.batch_section(wc.walls.polygon([(-5, -5), (5, -5), (5, 5), (-5, 5)]), phi=1.0, y0=0.0,
                             steps=2000, section_period=3.0)
    assert arena.sizes["crossing"] > 0


def test_phi_strings_in_batches():
    b = wc.batch_section("square", phi=["pi/4", "19/64pi"], steps=10)
    np.testing.assert_allclose(b["phi"].values, [math.pi / 4, 19 / 64 * math.pi])


@pytest.mark.parametrize("law", ["bang_bang", "saturated"])
def test_builtin_alternative_laws_run(law):
    ds = wc.simulate("triangle", phi=1.0, steps=200, law=law)
    assert np.isfinite(ds["y"].values).all()


def test_every_keeps_every_kth_state_of_the_same_run():
    full = wc.simulate("sawtooth", phi="19/64pi", steps=1000)
    for every in (1, 7, 250, 1000, 5000):
        part = wc.simulate("sawtooth", phi="19/64pi", steps=1000, every=every)
        assert part.sizes["t"] == 1000 // every + 1
        kept = full.isel(t=slice(0, None, every))
        for name in full.variables:
            np.testing.assert_array_equal(part[name].values, kept[name].values)
    assert "every" not in full.attrs and part.attrs["every"] == 5000
    with pytest.raises(ParameterError, match="every must be a positive integer, got 0"):
        wc.simulate("square", phi=1.0, steps=10, every=0)


def test_a_run_too_large_for_memory_is_refused_before_any_work():
    with pytest.raises(ParameterError) as exc:
        wc.simulate("square", phi=1.0, steps=100_000_000_000)
    msg = str(exc.value)
    assert "100,000,000,001 states" in msg and f"{100_000_000_001 * rk4._BYTES_PER_STATE:,} bytes" in msg
    assert "every=K" in msg and "section()" in msg
    # With a decimation that fits, the size check passes (the run itself is not started here).
    assert rk4._check_trajectory_size(100_000_000_000, 10**6) == 100_001


def test_cli_refuses_a_run_too_large_for_memory_and_writes_nothing(tmp_path):
    out = tmp_path / "traj.csv"
    proc = subprocess.run([sys.executable, "-m", "wallchaos", "simulate", "--phi", "1.0", "--steps", "100000000000",
                           "--out", str(out)], capture_output=True, text=True)
    assert proc.returncode == 2
    assert "bytes" in proc.stderr and "--every" in proc.stderr and "Traceback" not in proc.stderr
    assert not out.exists() and list(tmp_path.iterdir()) == []


def test_cli_every(tmp_path):
    out = tmp_path / "traj.csv"
    assert main(["simulate", "--wall", "square", "--phi", "1.0", "--steps", "100", "--every", "10",
                 "--out", str(out)]) == 0
    data = np.loadtxt(out, delimiter=",", skiprows=1)
    np.testing.assert_allclose(data[:, 0], np.arange(11) * 1.0, atol=1e-12)
    assert main(["simulate", "--phi", "1.0", "--steps", "10", "--every", "0", "--out", str(tmp_path / "b.csv")]) == 2
    assert not (tmp_path / "b.csv").exists()
