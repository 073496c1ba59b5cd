"""Period detection and regime classification: synthetic series, the logistic map, the model."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import naive_chaos
import naive_figures
from wallchaos import config
from wallchaos.measures import periods as P
from wallchaos.measures.maps import logistic_series
from wallchaos.measures.regimes import regime_map
from wallchaos.model.params import ParameterError


@settings(max_examples=60)
@given(k=st.integers(1, 64), extra=st.integers(0, 40), seed=st.integers(0, 2**31), jitter=st.floats(0.0, 0.02))
def test_detects_every_period_up_to_64(k, extra, seed, jitter):
    rng = np.random.default_rng(seed)
    orbit = rng.permutation(k).astype(float)             # k distinct values, 1 apart
    n = 2 * k + extra
    series = np.tile(orbit, n // k + 1)[:n] + rng.uniform(-jitter, jitter, n)
    assert P.detect_period(series, period_tol=0.05, max_period=64) == k


@settings(max_examples=60)
@given(seed=st.integers(0, 2**31), n=st.integers(2, 60), k=st.integers(1, 8), noise=st.floats(0.0, 0.3),
       tol=st.floats(0.01, 0.5), angular=st.booleans())
def test_matches_naive_twin(seed, n, k, noise, tol, angular):
    rng = np.random.default_rng(seed)
    orbit = rng.uniform(-math.pi, math.pi, (k, 2))
    pts = np.tile(orbit, (n // k + 1, 1))[:n] + rng.normal(0, noise, (n, 2))
    if angular:
        pts[:, 1] = (pts[:, 1] + math.pi) % (2 * math.pi) - math.pi
    ang = (1,) if angular else ()
    got = P.detect_period(pts, period_tol=tol, max_period=16, angular=1 if angular else None)
    assert got == naive_chaos.detect_period(pts, tol, 16, ang)


def test_tolerance_is_a_parameter():
    rng = np.random.default_rng(3)
    series = np.tile([0.0, 1.0], 100) + rng.uniform(-0.01, 0.01, 200)
    assert P.detect_period(series, period_tol=0.05) == 2
    assert P.detect_period(series, period_tol=1e-3) == 0


def test_angles_are_compared_wrapped():
    th = np.where(np.arange(100) % 2 == 0, math.pi - 1e-3, -math.pi + 1e-3)
    pts = np.column_stack([np.zeros(100), th])
    assert P.detect_period(pts, period_tol=0.01, angular=1) == 1
    assert P.detect_period(pts, period_tol=0.01) == 2


def test_needs_two_repeats():
    assert P.detect_period(np.tile(np.arange(40.0), 2)[:79], max_period=64) == 0
    assert P.detect_period(np.tile(np.arange(40.0), 2), max_period=64) == 40


@pytest.mark.parametrize("r, period", [(3.2, 2), (3.5, 4), (3.83, 3), (3.55, 8), (4.0, 0)])
def test_logistic_periods(r, period):
    series = logistic_series(r, 1000, n_transient=20000)
    assert P.detect_period(series, period_tol=1e-6) == period


def test_logistic_regimes():
    assert P.classify(logistic_series(3.2, 1000), period_tol=1e-6).name == "periodic"
    assert P.classify(logistic_series(3.2, 1000), period_tol=1e-6).period == 2
    assert P.classify(logistic_series(2.5, 1000), period_tol=1e-6).name == "fixed point"
    chaos = P.classify(logistic_series(4.0, 1000), period_tol=1e-6)
    assert chaos.name == "chaotic" and chaos.zero_one > 0.9


def test_classes_from_direction_and_progress():
    fwd = np.arange(50.0)                           # no period, K ~ 0
    assert P.classify([], [], y_back=[], theta_back=[]).name == "left"
    assert P.classify(fwd, np.zeros(50), progress=1).name == "left"      # circles in place
    back = P.classify(fwd[:3], np.zeros(3), y_back=np.zeros(40), theta_back=np.zeros(40), progress=-40)
    assert back.name == "backward" and back.period == 1
    assert P.classify(fwd[:10], np.zeros(10)).name == "undetermined"
    qp = np.sin(2 * math.pi * np.arange(300) * (math.sqrt(5) - 1) / 2)
    assert P.classify(qp, np.zeros(300), progress=300).name == "quasi-periodic"


def test_model_runs_are_classified():
    """Fixed point, backward and left the wall, through the regime record on real runs."""
    flat = regime_map("flat", phi=[1.0], y0=[-2.0], t_max=600, lyapunov=False)
    assert P.REGIMES[int(flat["regime"][0, 0])] == "fixed point"
    back = regime_map("flat", phi=[1.0], y0=[-50.0], theta0=math.pi, r=4.0, t_max=600, lyapunov=False)
    assert P.REGIMES[int(back["regime"][0, 0])] == "backward"
    circle = regime_map("square", phi=[1.0], y0=[-60.0], t_max=600, lyapunov=False)
    assert P.REGIMES[int(circle["regime"][0, 0])] == "left" and int(circle["n_forward"][0, 0]) > 0


@pytest.mark.parametrize("kw, pattern", [
    (dict(period_tol=0.0), "period_tol must be > 0"),
    (dict(max_period=0), "max_period must be a positive integer"),
    (dict(angular=3), "out of range"),
])
def test_validation(kw, pattern):
    with pytest.raises(ParameterError, match=pattern):
        P.detect_period(np.zeros((10, 2)), **kw)


def test_classify_validation():
    with pytest.raises(ParameterError, match="same shape"):
        P.classify(np.zeros(5), np.zeros(4))
    with pytest.raises(ParameterError, match="together"):
        P.classify(np.zeros(5), np.zeros(5), y_back=np.zeros(3))


TOL = config.DISTINCT_TOL


@st.composite
def periodic_rows(draw):
    p = draw(st.integers(1, 6))
    base = draw(st.lists(st.floats(-5, 5, allow_nan=False), min_size=p, max_size=p))
    n = draw(st.integers(0, 30))
    vals = [base[i % p] for i in range(n)]
    if draw(st.booleans()) and n:
        i = draw(st.integers(0, n - 1))
        vals[i] += draw(st.sampled_from([1e-12, 1e-3, 0.5]))
    return vals


@given(st.lists(periodic_rows(), min_size=1, max_size=4), st.booleans())
def test_series_periods_match_the_naive_twin(rows, circular):
    """The vectorised rule of a whole diagram is the one-series rule, run by loops."""
    arr = naive_figures.padded(rows, 31)
    got = P.series_periods(arr, period_tol=TOL, max_period=8, circular=circular)
    assert list(got) == [naive_chaos.detect_period([[x] for x in r], TOL, 8, (0,) if circular else ()) for r in rows]


def test_period_needs_two_repeats_and_ignores_padding():
    assert P.series_periods(np.array([1.0, 2.0, 1.0, np.nan]), period_tol=TOL, max_period=4) == 0  # seen 1.5 times
    assert P.series_periods(np.array([1.0, 2.0, 1.0, 2.0, np.nan]), period_tol=TOL, max_period=4) == 2
    assert P.series_periods(np.array([3.0, 3.0, np.nan, np.nan]), period_tol=TOL, max_period=4) == 1
    assert P.series_periods(np.full(5, np.nan), period_tol=TOL, max_period=4) == 0


# --- one verdict per run: the 0–1 test against λ⊥ ------------------------------------------

def _qp_series(n=300):
    return np.sin(2 * math.pi * np.arange(n) * (math.sqrt(5) - 1) / 2)


@pytest.mark.parametrize("lam, name", [(0.3, "chaotic"), (-0.35, "disputed"), (config.LYAP_ZERO, "disputed"),
                                       (math.nan, "chaotic"), (None, "chaotic")])
def test_chaotic_series_needs_a_positive_exponent(lam, name):
    """K ≥ 0.5 (logistic r = 4) with λ⊥ ≤ LYAP_ZERO is disputed, both values kept."""
    reg = P.classify(logistic_series(4.0, 1000), period_tol=1e-6, lyapunov=lam)
    assert reg.name == name and reg.zero_one > 0.9
    assert (math.isnan(reg.lyapunov) if lam is None or math.isnan(lam) else reg.lyapunov == lam)


@pytest.mark.parametrize("lam, name", [(0.2, "disputed"), (-0.5, "quasi-periodic"), (0.0, "quasi-periodic")])
def test_quasi_periodic_series_with_a_positive_exponent_is_disputed(lam, name):
    reg = P.classify(_qp_series(), np.zeros(300), progress=300, lyapunov=lam)
    assert reg.name == name and reg.zero_one < 0.5


def test_dispute_leaves_other_verdicts_alone():
    codes = np.array(list(P.REGIMES), np.int8)
    lam = np.array([1.0, -1.0])
    for c in codes:
        out = P.dispute(np.full(2, c, np.int8), lam)
        assert out.dtype == np.int8
        if c == P.CHAOTIC:
            assert out.tolist() == [P.CHAOTIC, P.DISPUTED]
        elif c == P.QUASI_PERIODIC:
            assert out.tolist() == [P.DISPUTED, P.QUASI_PERIODIC]
        else:
            assert out.tolist() == [c, c]
    assert int(P.dispute(P.CHAOTIC, math.nan)) == P.CHAOTIC
    assert P.regime_label(P.DISPUTED, 0) == "disputed"


def test_regime_map_marks_disputed_runs_both_ways():
    """A constructed regime map: reclassify checks each run's series against its λ⊥."""
    import xarray as xr
    from wallchaos.measures.regimes import reclassify, regime_table

    chaos = logistic_series(4.0, 300)
    qp = _qp_series()
    y = np.stack([chaos, chaos, qp, qp])[None]          # (phi=1, y0=4, point)
    lam = np.array([[0.4, -0.35, 0.2, -0.5]])
    nan = np.full_like(y, np.nan)
    ds = xr.Dataset({"y": (("phi", "y0", "point"), y), "theta": (("phi", "y0", "point"), np.zeros_like(y)),
                     "y_back": (("phi", "y0", "point"), nan), "theta_back": (("phi", "y0", "point"), nan),
                     "progress": (("phi", "y0"), np.full((1, 4), 300)),
                     "lyapunov_transverse": (("phi", "y0"), lam)},
                    coords={"phi": [0.24 * math.pi], "y0": [-1.0, -2.0, -3.0, -4.0]})
    out = reclassify(ds, period_tol=1e-6)
    names = [P.REGIMES[int(c)] for c in out["regime"].values[0]]
    assert names == ["chaotic", "disputed", "disputed", "quasi-periodic"]
    series = [P.REGIMES[int(c)] for c in out["regime_series"].values[0]]
    assert series == ["chaotic", "chaotic", "quasi-periodic", "quasi-periodic"]
    assert "disputed" in out.attrs["regime_rule"] and out["regime"].attrs["flag_meanings"].split()[7] == "disputed"
    np.testing.assert_array_equal(out["lyapunov_transverse"].values, lam)     # both values kept
    assert np.isfinite(out["zero_one"].values).all()
    assert "regime_series" in regime_table(out)
