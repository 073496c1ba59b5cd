"""The payload checks alone (no broker): anything decode() does not refuse is a well-formed, finite pose in range."""

import json
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from wallchaos import config
from wallchaos.hybrid.schema import REASONS, Rejected, Topics, decode, encode
from wallchaos.model.params import ParameterError

_values = st.one_of(st.none(), st.booleans(), st.integers(-2 ** 70, 2 ** 70), st.floats(allow_nan=True),
                    st.text(max_size=5), st.lists(st.integers(), max_size=2))
_GOOD = {"schema": 1, "type": "pose", "id": "a", "tick": 3, "stamp": 1.5, "x": 1.0, "y": -2.0, "theta": 0.1}


@given(st.dictionaries(st.sampled_from(sorted(_GOOD) + ["extra"]), _values, max_size=9), st.booleans())
def test_decode_accepts_only_good_poses(fields, merge):
    msg = {**_GOOD, **fields} if merge else fields
    payload = json.dumps(msg).encode()  # NaN/Infinity written as JSON's non-standard literals
    try:
        out = decode(payload, "pose", "a")
    except Rejected as exc:
        assert exc.reason in REASONS
        return
    assert out["schema"] == 1 and out["type"] == "pose" and out["id"] == "a"
    assert isinstance(out["tick"], int) and not isinstance(out["tick"], bool) and out["tick"] >= 0
    for k in ("stamp", "x", "y", "theta"):
        assert isinstance(out[k], (int, float)) and not isinstance(out[k], bool) and math.isfinite(out[k])
    for k in ("x", "y", "theta"):
        assert abs(out[k]) <= config.HYBRID_POSE_BOUND


@given(st.binary(max_size=300))
def test_decode_never_raises_anything_else(payload):
    for leaf in ("pose", "register", "live", "cmd"):
        try:
            decode(payload, leaf, "a")
        except Rejected as exc:
            assert exc.reason in REASONS


def test_encoded_payloads_round_trip_floats_exactly():
    x = 0.1 + 0.2
    msg = decode(encode("pose", id="a", tick=0, stamp=1e9 + 1e-7, x=x, y=-1 / 3, theta=math.pi), "pose", "a")
    assert (msg["x"], msg["y"], msg["theta"]) == (x, -1 / 3, math.pi)
    with pytest.raises(ValueError):
        encode("pose", x=math.nan)  # never sent


def test_topics():
    t = Topics("r1")
    assert t.robot("a", "pose") == "wallchaos/r1/robot/a/pose" and t.clock == "wallchaos/r1/clock"
    assert t.parse("wallchaos/r1/robot/a/pose") == ("a", "pose")
    assert t.parse("wallchaos/r1/robot/a/b/pose") is None and t.parse("wallchaos/r2/robot/a/pose") is None


def test_emulator_drops_noise_and_skew_are_seeded_and_leave_the_true_pose_alone():
    from wallchaos.hybrid import EmulatedRobot

    def poses(**kw):
        r = EmulatedRobot("a", 1.0, -2.0, 0.0, seed=7, now=lambda: 100.0, **kw)
        out = []
        for n in range(200):
            p = r.on_clock({"tick": n, "dt": 0.1})
            out.append(None if p is None else json.loads(p))
            r.on_cmd(encode("cmd", id="a", tick=n, t=n * 0.1, omega=0.3, v=1.0, dt=0.1))
        return out, r.pose

    clean, true_clean = poses()
    noisy, true_noisy = poses(drop=0.3, pose_noise=0.01, clock_skew=2.5)
    assert poses(drop=0.3, pose_noise=0.01, clock_skew=2.5)[0] == noisy  # the seed fixes everything
    assert true_noisy == true_clean  # noise is on the report, drops lose reports, not motion
    dropped = sum(p is None for p in noisy)
    assert 30 < dropped < 90 and all(p is not None for p in clean)
    sent = [(c, p) for c, p in zip(clean, noisy) if p is not None]
    assert all(p["stamp"] == 102.5 and c["stamp"] == 100.0 for c, p in sent)
    err = [p["x"] - c["x"] for c, p in sent]
    assert 0.005 < float(np.std(err)) < 0.02
    with pytest.raises(ParameterError):
        EmulatedRobot("a", 0, 0, drop=1.0)
