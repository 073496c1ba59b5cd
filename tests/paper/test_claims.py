"""The paper's claims: the rules on small made-up data, and the verdicts of the quick reproduction pinned.

``PINNED`` is a *regression pin*: the verdicts and key numbers were copied from the output
of ``wallchaos reproduce --quick`` (on the code of the layout redesign, which gives the
same netCDF data bit for bit as the main branch before it). A change that flips a verdict
or moves a key number beyond ``REL`` fails here until the pin is changed, deliberately,
with the reason in the commit. The rules themselves are checked against values worked out
by hand in the other tests.
"""

import json
import math

import numpy as np
import pytest
import xarray as xr

from wallchaos.config import LYAP_ZERO
from wallchaos.paper import claims as C

#: Relative tolerance of the pinned numbers (counts and Φ grid values must match exactly).
REL = 1e-6

#: claim key -> (verdict, {path into the claim's numbers: value}). Φ in radians.
PINNED = {
    "sawtooth_channel": ("differs", {"irregular_runs": 9, "periodic_runs": 0, "n_bands": 1,
                                     "spread": 0.0005104308780765621,
                                     "lyapunov.chaotic_runs": 0, "lyapunov.lambda_max": -0.6366093684367222}),
    "sawtooth_low_phi": ("differs", {"runs": 162, "irregular": 89, "lyapunov.chaotic_runs": 0,
                                     "lyapunov.lambda_max": -0.3260751968910118}),
    "dies_down_half_pi": ("differs", {"sawtooth.visible_chaos_after": 13 * math.pi / 16,
                                      "square.irregular_before": 0.811965811965812}),
    "sawtooth_period_doubling": ("differs", {"two_bands": 13 * math.pi / 16, "four_bands": 57 * math.pi / 64,
                                             "full_chaos": 57 * math.pi / 64}),
    "sawtooth_backward": ("agrees", {"drifting_back": 3, "looping": 5, "path_x_speed": -0.11175487289084007,
                                     "first_backward_phi": 58 * math.pi / 64}),
    "triangle_first_chaos": ("differs", {"irregular_onset": math.pi / 32, "visible_onset": 5 * math.pi / 8,
                                         "lyapunov.chaotic_runs": 0}),
    "triangle_disconnect": ("differs", {"nearest": [50 * math.pi / 64, 0.9063123721227764]}),
    "square_first_chaos": ("differs", {"irregular_onset": 10 * math.pi / 64, "visible_onset": 52 * math.pi / 64,
                                       "lyapunov.chaotic_runs": 0}),
    "square_disconnect_y0": ("differs", {"nearest": [52 * math.pi / 64, 1.503306338343763]}),
    "square_sharp_transition": ("differs", {"nearest": [46 * math.pi / 64, 46.621602086787]}),
    "square_two_attractors_3d": ("cannot be decided", {"n_groups": [1, 5]}),
    "r_extremes": ("agrees", {"r=4.turn_max": 0.0, "r=0.late_turn_rate": 1.6176085837198344}),
    "r_sweep": ("agrees", {"mean_s": [1.5096668793235533, 1.8514120532798664, 2.315072766746671,
                                      3.682640298504665, 3.8548664577246368]}),
    "cobweb_shift": ("agrees", {"min_y": -2.6477974856409325}),
}


def _get(numbers: dict, path: str):
    for part in path.split("."):
        numbers = numbers[part]
    return numbers


def test_quick_reproduction_verdicts_and_key_numbers_are_pinned(quick_out):
    found = {c["key"]: c for c in json.loads((quick_out / "claims.json").read_text())}
    assert sorted(found) == sorted(PINNED), "a claim was added or removed: update PINNED"
    for key, (verdict, numbers) in PINNED.items():
        assert found[key]["verdict"] == verdict, f"{key}: verdict {found[key]['verdict']!r}, pinned {verdict!r}"
        for path, want in numbers.items():
            got = _get(found[key]["numbers"], path)
            if isinstance(want, int):
                assert got == want, f"{key}.{path}: {got!r} != {want!r}"
            else:
                assert got == pytest.approx(want, rel=REL, abs=1e-12), f"{key}.{path}: {got!r} != {want!r}"


# --- the rules, on data made up for them --------------------------------------------------------


def _lyap(values, wall="square", phi=0.5):
    n = len(values)
    return xr.Dataset({"lyapunov_transverse": ("run", np.asarray(values, float)),
                       "wall": ("run", np.array([wall] * n)), "phi": ("run", np.full(n, phi))})


@pytest.mark.parametrize("values, reading, verdict", [
    ([0.1] * 5 + [-0.2] * 4, "chaotic", C.AGREES),          # 5 of 9 above LYAP_ZERO: a majority
    ([0.1] * 4 + [-0.2] * 5, "mixed", C.UNDECIDED),
    ([LYAP_ZERO] * 9, "not chaotic", C.DIFFERS),            # at the threshold is not above it
    ([-0.5] * 9, "not chaotic", C.DIFFERS),
])
def test_chaos_is_read_from_the_majority_of_transverse_exponents(values, reading, verdict):
    L = C.lyapunov_at(_lyap(values), "square", 0.5)
    assert L["reading"] == reading and L["runs"] == 9
    assert L["lambda_max"] == max(values) and L["lambda_min"] == min(values)
    assert C._lyap_verdict(L, "fallback") == verdict
    assert C.lyapunov_at(_lyap(values), "triangle", 0.5) is None
    assert C._lyap_verdict(None, "fallback") == "fallback"


def _columns(**vars_):
    n = len(next(iter(vars_.values())))
    ds = xr.Dataset({k: ("phi", np.asarray(v, float)) for k, v in vars_.items()},
                    coords={"phi": np.arange(1, n + 1) * 0.1})
    ds["y"] = (("phi", "point"), np.array([[0.0, 10.0]] * n))   # the diagram's range: 10
    ds.attrs.update(value="y")
    return ds


def test_band_doublings_are_the_first_columns_with_2_4_8_bands():
    ds = _columns(n_bands=[1, 1, 2, 2, 4, 3, 9, 1])
    got = C.band_doublings(ds, 0.15, 0.75)
    assert got[2] == pytest.approx(0.3) and got[4] == pytest.approx(0.5) and got[8] == pytest.approx(0.7)
    assert math.isnan(C.band_doublings(ds, 0.15, 0.45)[4])


def test_full_chaos_starts_after_the_last_narrow_column():
    # Largest spread 4: columns from the one after the last below 2 on.
    ds = _columns(spread=[4.0, 0.1, 3.0, 1.0, 2.5, 4.0])
    assert C.full_chaos_onset(ds) == pytest.approx(0.5)
    assert math.isnan(C.full_chaos_onset(_columns(spread=[4.0, 0.1])))
    assert C.full_chaos_onset(_columns(spread=[4.0, 3.0])) == pytest.approx(0.1)


def test_a_disconnect_is_a_jump_of_5_percent_of_the_range_or_ten_times_the_median():
    # Range 10: the limit is max(0.5, 10 × median 0.01) = 0.5.
    ds = _columns(jump=[np.nan, 0.01, 0.01, 0.6, 0.01, 0.4, 0.01])
    assert C.disconnects(ds) == [(pytest.approx(0.4), 0.6)]


def test_a_sharp_transition_is_a_tenfold_change_of_a_visible_spread():
    # Visible: the wider column at least 1 % of the range 10, i.e. 0.1.
    ds = _columns(spread=[0.001, 0.02, 0.5, 0.5, 0.04])
    got = C.sharp_transitions(ds)
    assert [(round(p, 9), round(f, 9)) for p, f in got] == [(0.3, 25.0), (0.5, 12.5)]


def test_a_claim_is_written_with_plain_numbers():
    claim = C.Claim("k", "p", "f", C.AGREES, ["a.png"], {"x": np.float64(1.5), "n": np.int64(2),
                                                       "bad": float("nan"), "l": (np.float32(0.5),)})
    d = claim.as_dict()
    assert d["numbers"] == {"x": 1.5, "n": 2, "bad": None, "l": [0.5]}
    assert json.loads(json.dumps(d)) == d and d["verdict"] == "agrees" and d["figures"] == ["a.png"]
