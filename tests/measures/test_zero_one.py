"""The 0–1 test for chaos: known answers, against its naive definition, determinism, validation."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import naive_chaos
import wallchaos as wc
from wallchaos.measures.maps import logistic_series
from wallchaos.measures.zero_one import zero_one_kc, zero_one_test
from wallchaos.model.params import ParameterError


@pytest.mark.parametrize("r", [3.7, 3.9, 4.0])
def test_chaotic_logistic_map_gives_one(r):
    assert zero_one_test(logistic_series(r, 2000)) > 0.95


@pytest.mark.parametrize("r", [3.2, 3.5, 3.83])   # periods 2, 4 and 3
def test_periodic_logistic_map_gives_zero(r):
    assert abs(zero_one_test(logistic_series(r, 2000))) < 0.1


def test_quasi_periodic_series_gives_zero():
    n = np.arange(3000)
    series = np.sin(2 * math.pi * n * (math.sqrt(5) - 1) / 2) + 0.5 * np.cos(2 * math.pi * n * math.sqrt(2))
    assert abs(zero_one_test(series)) < 0.1


def test_model_section_series():
    chaotic = wc.forward(wc.section("square", phi=60 / 64 * math.pi, y0=-2.0, t_max=6000))["y"].values
    regular = wc.forward(wc.section("sawtooth", phi=54 / 64 * math.pi, y0=-2.0, t_max=6000))["y"].values  # period 2
    assert zero_one_test(chaotic[len(chaotic) * 3 // 10:]) > 0.8
    assert abs(zero_one_test(regular[len(regular) * 3 // 10:])) < 0.2


@settings(max_examples=20)
@given(seed=st.integers(0, 2**31), n=st.integers(40, 160), c=st.floats(0.7, 2.4),
       kind=st.sampled_from(["noise", "logistic", "periodic"]))
def test_kc_matches_naive_definition(seed, n, c, kind):
    rng = np.random.default_rng(seed)
    if kind == "noise":
        series = rng.normal(size=n) + rng.uniform(-2, 2)
    elif kind == "logistic":
        series = logistic_series(3.6 + 0.4 * rng.random(), n)
    else:
        series = np.tile(rng.normal(size=int(rng.integers(1, 6))), n)[:n]
    cut = max(4, int(n * 0.1))
    got = zero_one_kc(series, [c])[0]
    if np.ptp(series) <= 1e-12 * np.abs(series).max():
        assert got == 0.0
    else:
        assert got == pytest.approx(naive_chaos.zero_one_kc(series, c, cut), abs=1e-7)


def test_seeded_and_deterministic():
    s = logistic_series(3.9, 500)
    assert zero_one_test(s) == zero_one_test(s)
    assert zero_one_test(s, seed=1) != zero_one_test(s, seed=2)


def test_constant_series_is_regular():
    assert zero_one_test(np.full(100, 3.0)) == 0.0


@pytest.mark.parametrize("series, kw, pattern", [
    (np.ones(10), {}, "at least 40"),
    (np.r_[np.ones(50), np.nan], {}, "finite"),
    (np.ones((50, 2)), {}, "1-D"),
    (np.ones(50), {"c_range": (0.0, 1.0)}, r"c_range\[0\] must be in"),
    (np.ones(50), {"c_range": (2.0, 1.0)}, r"c_range\[1\] must be in"),
    (np.ones(50), {"n_c": 0}, "n_c must be a positive integer"),
    (np.ones(50), {"n_cut": 0.9}, r"n_cut must be in"),
])
def test_validation(series, kw, pattern):
    with pytest.raises(ParameterError, match=pattern):
        zero_one_test(series, **kw)
