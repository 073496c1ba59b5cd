"""Controlled runs: the kernel against the plain-Python twin, the square-wall OGY check, bad input."""

import math
import pickle

import numpy as np
import pytest

import naive_control as nc
import wallchaos as wc
from wallchaos.control import ControlSpec, control_experiment, find_fixed_point, section_jitter
from wallchaos.control import kernel as K
from wallchaos.integrate.rk4 import run_params, run_rows
from wallchaos.model.params import ParameterError
from wallchaos.model.rows import N_STATE, P_SET

PHI = 60 * math.pi / 64


@pytest.fixture(scope="module")
def fixed_point():
    return find_fixed_point("square", phi=PHI)


def _kernel_run(y0, th0, steps, cfg):
    wall = wc.get_wall("square")
    p = run_params(phi=PHI)
    prm = run_rows(p, "linear")
    rec = np.full((1, 200, K.N_REC), np.nan)
    out = np.zeros((1, K.N_OUT))
    st = np.zeros((1, N_STATE))
    st[0, 1], st[0, 2] = y0, th0
    K.control_serial(st, prm, cfg, tuple(wall.geometry(p.R)), 10.0, 200, steps, 0.0, np.zeros(N_STATE), 0,
                     K.memory_width(int(cfg[K.C_DELAY])), rec, out)
    return rec[0, :int(out[0, K.O_FORWARD])]


@pytest.mark.parametrize("method", ["ogy", "ogy-target", "discrete", "continuous-reading", "continuous-heading"])
def test_kernel_matches_naive_controlled_run(method):
    """1000 steps (5-6 crossings) with the law acting at every crossing / step, within 1e-9 of plain Python."""
    cfg = np.zeros(K.N_CFG)
    z, g = (-5.0, 0.3), (-0.09, 0.11)
    cfg[K.C_SLOT], cfg[K.C_P0], cfg[K.C_DMAX] = P_SET, 3.0, 0.2
    cfg[K.C_ZY], cfg[K.C_ZTH], cfg[K.C_GY], cfg[K.C_GTH], cfg[K.C_RADIUS] = *z, *g, 2.0
    cfg[K.C_KC], cfg[K.C_DELAY] = 0.1, 163
    name, _, signal = method.partition("-")
    fu = None
    if signal == "target":
        fu, signal = (0.6, 0.8), ""
        cfg[K.C_RADIUS] = 0.01  # the local law never acts: targeting decides
        cfg[K.C_HORIZON], cfg[K.C_FUY], cfg[K.C_FUTH], cfg[K.C_PROBE], cfg[K.C_PROBE_STEPS] = 1, *fu, 0.2, 400
        # A target near the uncontrolled run's third crossing, so that a small δ reaches it.
        cfg[K.C_METHOD], cfg[K.C_DMAX] = K.OGY, 0.0
        free = _kernel_run(-5.1, 0.25, 1000, cfg)
        cfg[K.C_DMAX] = 0.2
        z = (free[2, K.R_Y] + 0.05, free[2, K.R_TH])
        cfg[K.C_ZY], cfg[K.C_ZTH] = z
    cfg[K.C_METHOD] = {"ogy": K.OGY, "discrete": K.DISCRETE, "continuous": K.CONTINUOUS}[name]
    cfg[K.C_SIGNAL] = K.HEADING if signal == "heading" else K.READING
    got = _kernel_run(-5.1, 0.25, 1000, cfg)
    ref = np.array(nc.controlled_run(wc.get_wall("square"), -5.1, 0.25, 1000, phi=PHI, method=name, p0=3.0,
                                     dmax=0.2, z=z, g=g, radius=cfg[K.C_RADIUS], kc=0.1, delay=163,
                                     signal=signal or "reading", fu=fu, probe_steps=400))
    assert len(got) == len(ref) >= 3
    np.testing.assert_allclose(got[:, [K.R_T, K.R_Y, K.R_TH, K.R_EFFORT]], ref, rtol=0, atol=1e-9)
    assert (got[:, K.R_EFFORT] > 0).any()  # the law acted


def test_fixed_point_from_section_data(fixed_point):
    """The square at 60π/64: a flip saddle found by Newton from close returns, P(z*) = z*."""
    fp = fixed_point
    assert fp.residual <= 1e-10
    np.testing.assert_allclose(fp.point, [-5.2132354, 0.3041530], atol=1e-6)
    assert fp.multipliers[0].real < -3.5 and abs(fp.multipliers[1]) < 1
    m = wc.measures.section_map("square", phi=PHI)
    np.testing.assert_allclose(m(fp.point)[0], fp.point, atol=1e-9)


@pytest.fixture(scope="module")
def ogy(fixed_point):
    return control_experiment("square", phi=PHI, method="ogy", param="r", max_change=0.01, starts=100, seed=1,
                              crossings=600, fixed_point=fixed_point)


def test_ogy_captures_and_stabilises(ogy):
    """OGY on r, |δr| ≤ 1 % of r, 100 starts: >= 90 % captured within 500 crossings, λ⊥ < 0 once captured,
    and the effort after capture at the level of the integrator's own section jitter."""
    ds = ogy
    cap = ds.captured.values
    assert cap.mean() >= 0.9
    assert (ds.crossings_to_capture.values[cap] <= 500).all()
    assert (ds.lyapunov_transverse.values[cap] < 0.0).all()
    assert (np.abs(ds.effort.values) <= 0.03 + 1e-15)[np.isfinite(ds.effort.values)].all()
    assert np.nanmax(ds.effort_after.values) < 3e-3
    jitter = section_jitter(ds, "square")
    assert 1e-5 < jitter < 3e-3
    # The effort after capture is the gain times the jitter: the same order.
    assert np.nanmedian(ds.effort_after.values) < 3 * jitter * np.abs(ds.attrs["gain"]).sum()


def test_ogy_alone_waits_for_the_orbit(fixed_point):
    """Without targeting OGY acts only when the chaotic orbit comes by z*, which is rare here."""
    ds = control_experiment("square", phi=PHI, starts=100, seed=1, crossings=600, targeting=0,
                            fixed_point=fixed_point, lyapunov=False)
    assert 0.05 <= ds.attrs["capture_fraction"] <= 0.5


def test_pyragas_discrete_reports_failure(fixed_point):
    """Discrete delayed feedback within 1 % of r captures nothing here: the result says so, with numbers."""
    ds = control_experiment("square", phi=PHI, method="pyragas", starts=4, crossings=300, hold=50,
                            fixed_point=fixed_point, lyapunov=False)
    assert ds.attrs["capture_fraction"] == 0.0
    assert ds.attrs["outcome"].startswith(("not stabilised", "cannot stabilise"))
    assert "radius" in ds.attrs["outcome"] and "0 of 4" in ds.attrs["outcome"]


def test_odd_number_limitation_is_reported(fixed_point):
    """A fixed point with a real multiplier above 1 (here a made-up one) is refused by the design, said in the result."""
    import dataclasses

    fake = dataclasses.replace(fixed_point, jacobian=np.diag([2.5, 0.2]), multipliers=np.array([2.5, 0.2]))
    ds = control_experiment("square", phi=PHI, method="pyragas", starts=2, crossings=120, hold=20,
                            fixed_point=fake, lyapunov=False)
    assert ds.attrs["stabilisable"] == 0 and "odd-number limitation" in ds.attrs["reason"]
    assert ds.attrs["outcome"].startswith("cannot stabilise") and "2.5" in ds.attrs["outcome"]


def test_results_are_deterministic_and_thread_free(fixed_point):
    kw = dict(phi=PHI, starts=3, crossings=150, hold=20, fixed_point=fixed_point, seed=5)
    a = control_experiment("square", parallel=True, **kw)
    b = control_experiment("square", parallel=False, **kw)
    for v in ("y", "theta", "effort", "lyapunov_transverse"):
        np.testing.assert_array_equal(a[v].values, b[v].values)


@pytest.mark.parametrize("kw, words", [
    (dict(param="v"), ["param", "'v'", "r, alpha"]),
    (dict(max_change=0.0), ["max_change", "0"]),
    (dict(max_change=1.0), ["max_change", "1"]),
    (dict(max_change=-0.5), ["max_change"]),
    (dict(method="chaos"), ["method", "ogy, pyragas"]),
    (dict(method="ogy", variant="continuous"), ["continuous"]),
    (dict(method="pyragas", variant="continuous", param="alpha"), ["param", "alpha"]),
    (dict(gain=(1.0,)), ["gain"]),
    (dict(signal="smell"), ["signal"]),
    (dict(targeting=-1), ["targeting", "[0, 8]"]),
])
def test_bad_spec_is_refused(kw, words):
    with pytest.raises(ParameterError) as e:
        ControlSpec(**kw)
    for w in words:
        assert w in str(e.value)


def test_no_period_one_orbit_is_refused():
    """A robot that leaves the wall at once has no section to search: refused, naming Φ."""
    with pytest.raises(ParameterError, match=r"no period-1 orbit found at phi=.*"):
        find_fixed_point("square", phi=PHI, y0=-60.0, t_max=500.0)
    with pytest.raises(ParameterError, match="param"):
        find_fixed_point("square", phi=PHI, param="R")


def test_dataset_is_labelled_and_writable(fixed_point, tmp_path):
    from wallchaos.labels import unlabelled
    from wallchaos.io import write_dataset

    ds = control_experiment("square", phi=PHI, starts=2, crossings=120, hold=20, fixed_point=fixed_point)
    assert unlabelled(ds) == []
    write_dataset(ds, tmp_path / "c.nc")
    assert (tmp_path / "c.nc").exists()
    pickle.dumps(fixed_point)


def test_events_effort_falls_below_1e6(fixed_point):
    """With the event-located integrator the section map is smooth: once captured, |δr| < 1e-6."""
    fp = find_fixed_point("square", phi=PHI, integrator="events", t_max=1000.0, guesses=[fixed_point.point])
    assert abs(fp.point - fixed_point.point).max() < 1e-3
    assert fp.integrator == "events" and fp.residual <= 1e-10
    ds = control_experiment("square", phi=PHI, starts=6, seed=2, crossings=300, hold=50, fixed_point=fp,
                            integrator="events", lyapunov=False)
    cap = ds.captured.values
    assert cap.mean() >= 0.5
    assert np.nanmax(ds.effort_after.values[cap]) < 1e-6
    assert np.nanmax(ds.effort_final.values[cap]) < 1e-6
    assert section_jitter(ds, "square") < 1e-4
    with pytest.raises(ParameterError, match="integrator"):
        control_experiment("square", phi=PHI, starts=2, fixed_point=fp)  # an events orbit on the rk4 run
    with pytest.raises(ParameterError, match="lyapunov=False"):
        control_experiment("square", phi=PHI, starts=2, fixed_point=fp, integrator="events")
