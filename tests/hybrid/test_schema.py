"""The payload checks alone (no broker): anything decode() does not refuse is a well-formed, finite pose in range."""

import json
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from wallchaos import config
from wallchaos.hybrid.schema import REASONS, FastPayloads, Rejected, Topics, decode, decode_batch, encode
from wallchaos.model.params import ParameterError

_values = st.one_of(st.none(), st.booleans(), st.integers(-2 ** 70, 2 ** 70), st.floats(allow_nan=True),
                    st.text(max_size=5), st.lists(st.integers(), max_size=2))
_GOOD = {"schema": config.HYBRID_SCHEMA, "type": "pose", "id": "a", "tick": 3, "stamp": 1.5, "x": 1.0, "y": -2.0,
         "theta": 0.1}


@given(st.dictionaries(st.sampled_from(sorted(_GOOD) + ["extra"]), _values, max_size=9), st.booleans())
def test_decode_accepts_only_good_poses(fields, merge):
    msg = {**_GOOD, **fields} if merge else fields
    payload = json.dumps(msg).encode()  # NaN/Infinity written as JSON's non-standard literals
    try:
        out = decode(payload, "pose", "a")
    except Rejected as exc:
        assert exc.reason in REASONS
        return
    assert out["schema"] == config.HYBRID_SCHEMA and out["type"] == "pose" and out["id"] == "a"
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


_BATCH = {"schema": config.HYBRID_SCHEMA, "type": "pose", "tick": 3, "stamp": 1.5, "id": ["a", "b"],
          "x": [1.0, 2.0], "y": [-2.0, -3.0], "theta": [0.1, 0.2]}
_cells = st.one_of(_values, st.sampled_from(["a", "b", "c", "a/b", ""]))


@given(st.dictionaries(st.sampled_from(sorted(_BATCH) + ["extra"]),
                       st.one_of(_values, st.lists(_cells, max_size=3)), max_size=8), st.booleans())
def test_decode_batch_accepts_only_good_entries(fields, merge):
    msg = {**_BATCH, **fields} if merge else fields
    try:
        out, entries, bad = decode_batch(json.dumps(msg).encode(), "pose", 10_000)
    except Rejected as exc:
        assert exc.reason in REASONS
        return
    assert isinstance(out["tick"], int) and not isinstance(out["tick"], bool) and out["tick"] >= 0
    assert math.isfinite(out["stamp"]) and len(entries) + len(bad) == len(out["id"])
    assert len({e[0] for e in entries}) == len(entries)  # a robot at most once
    for rid, *xyz in entries:
        assert isinstance(rid, str) and 1 <= len(rid) <= 32 and "/" not in rid
        assert all(isinstance(q, (int, float)) and not isinstance(q, bool) and math.isfinite(q)
                   and abs(q) <= config.HYBRID_POSE_BOUND for q in xyz)
    assert all(exc.reason in REASONS for _, exc in bad)


@given(st.binary(max_size=300))
def test_decode_batch_never_raises_anything_else(payload):
    for leaf in ("pose", "live", "scan"):
        try:
            decode_batch(payload, leaf, 200)
        except Rejected as exc:
            assert exc.reason in REASONS


def test_decode_batch_refuses_entries_alone_and_whole_messages():
    good = json.dumps(_BATCH).encode()
    msg, entries, bad = decode_batch(good, "pose", 10_000)
    assert entries == [("a", 1.0, -2.0, 0.1), ("b", 2.0, -3.0, 0.2)] and bad == []
    one_bad = json.dumps({**_BATCH, "id": ["a", "a"], "x": [1.0, 1e7]}).encode()
    _, entries, bad = decode_batch(one_bad, "pose", 10_000)
    assert entries == [("a", 1.0, -2.0, 0.1)] and [e.reason for _, e in bad] == ["malformed"]
    _, entries, bad = decode_batch(json.dumps({**_BATCH, "x": [1.0, 1e7]}).encode(), "pose", 10_000)
    assert [r for r, _ in bad] == ["b"] and bad[0][1].reason == "out_of_range"
    for change, reason in ((dict(x=[1.0]), "malformed"), (dict(tick=-1), "out_of_range"), (dict(tick=1.0), "malformed"),
                           (dict(schema=1), "schema"), (dict(type="scan"), "malformed"), (dict(id="a"), "malformed")):
        with pytest.raises(Rejected) as exc:
            decode_batch(json.dumps({**_BATCH, **change}).encode(), "pose", 10_000)
        assert exc.value.reason == reason, change
    with pytest.raises(Rejected, match="oversized"):
        decode_batch(good, "pose", len(good) - 1)


def test_fast_payloads_are_what_encode_writes():
    f = FastPayloads(["a", "r-7"], 5.0, -1.2, 1.2, 0.1)
    for rid in ("a", "r-7"):
        for tick, t, s, seen in ((0, 0.0, 5.0, -1), (41, 4.1000000000000005, 0.1 + 0.2, 3), (7, 0.7, 1e-300, -2)):
            assert f.scan_payload(rid, tick, t, s, seen) == encode(
                "scan", id=rid, tick=tick, t=t, range=s, range_max=5.0, angle_min=-1.2, angle_max=1.2, seen=seen)
            assert f.cmd_payload(rid, tick, t, -s, 1.0) == encode("cmd", id=rid, tick=tick, t=t, omega=-s, v=1.0,
                                                                   dt=0.1)
    b = f.batch_scan(3, 0.30000000000000004, ["a", "r-7"], [0.1 + 0.2, 5.0], [-2, 1], [0.5, None], [1.0, None])
    assert b == encode("scan", tick=3, t=0.30000000000000004, dt=0.1, range_max=5.0, angle_min=-1.2, angle_max=1.2,
                       id=["a", "r-7"], range=[0.1 + 0.2, 5.0], seen=[-2, 1], omega=[0.5, None], v=[1.0, None])
    assert json.loads(f.cmd_payload("a", 1, 0.1, math.nan, 1.0))["omega"] is None  # never NaN on the wire
