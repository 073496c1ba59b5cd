"""The wire format of a hybrid run: topics, JSON payloads (schema version, SI units) and their checks.

Nothing here touches a network: :func:`decode` turns raw bytes from any transport into a
checked message or a :class:`Rejected` with its reason, so every transport rejects the
same things for the same reasons. Lengths are metres, angles radians, times seconds
(a hybrid run fixes the model's length and time units as m and s).
"""

from __future__ import annotations

import json
import math
import re
from dataclasses import dataclass

from wallchaos import config
from wallchaos.model.params import ParameterError

__all__ = ["BATCH_LEAVES", "BATCH_QOS", "FastPayloads", "QOS", "REASONS", "SCHEMA", "Rejected", "Topics",
           "check_robot_id", "decode", "decode_batch", "encode", "json_list"]

SCHEMA = config.HYBRID_SCHEMA

#: Why a message was rejected (the record counts each).
REASONS = ("oversized", "malformed", "schema", "non_finite", "out_of_range", "unknown_robot", "unregistered",
           "unknown_topic")

#: Message types robots send, with their required numeric fields.
_FROM_ROBOT = {
    "register": (),
    "live": (),
    "pose": ("tick", "stamp", "x", "y", "theta"),
}
#: Integer fields (a JSON float such as 3.0 is refused: a tick is a count).
_INTEGER = ("tick",)
#: Leaves of the shared batch topics ``<run>/batch/<leaf>`` robots send on (a gateway or a
#: tracker speaking for many robots): one message per tick for all of them.
BATCH_LEAVES = ("pose", "live")
_ID = re.compile(r"^[A-Za-z0-9_-]{1,32}$")

#: MQTT QoS per topic. Clients use clean sessions, so the broker keeps nothing for a client
#: that is away and QoS 1 would only add an acknowledgement per message on a live TCP
#: connection (measured: 30 % more bridge CPU for 100 robots): the per-tick topics are QoS 0,
#: and a tick lost in a disconnection is recovered by the protocol (the clock is published
#: again, the robot answers again, a missing command repeats the last). Registration and
#: liveness are QoS 1 (rare, and they change whom a tick waits for); the status is retained.
QOS = {"clock": 0, "pose": 0, "scan": 0, "cmd": 0, "register": 1, "live": 1, "status": 1}
#: The batch topics: the same QoS as their per-robot leaves.
BATCH_QOS = {"pose": 0, "scan": 0, "live": 1}


class Rejected(Exception):
    """A message refused, with its reason (one of :data:`REASONS`)."""

    def __init__(self, reason: str, detail: str):
        super().__init__(f"{reason}: {detail}")
        self.reason = reason
        self.detail = detail


def check_robot_id(text) -> str:
    """A robot id: 1 to 32 letters, digits, '_' or '-' (it is a topic level)."""
    if not isinstance(text, str) or not _ID.match(text):
        raise ParameterError(f"a real robot id must be 1-32 letters, digits, '_' or '-', got {text!r}")
    return text


@dataclass(frozen=True)
class Topics:
    """The topic tree of run ``run``: ``<prefix>/<run>/clock``, ``.../robot/<id>/<leaf>``, ``.../bridge/status``."""

    run: str
    prefix: str = config.HYBRID_PREFIX

    @property
    def root(self) -> str:
        return f"{self.prefix}/{self.run}"

    @property
    def clock(self) -> str:
        return f"{self.root}/clock"

    @property
    def status(self) -> str:
        return f"{self.root}/bridge/status"

    def robot(self, robot_id: str, leaf: str) -> str:
        return f"{self.root}/robot/{robot_id}/{leaf}"

    def batch(self, leaf: str) -> str:
        """A shared topic carrying one message per tick for many robots: ``<root>/batch/<leaf>``."""
        return f"{self.root}/batch/{leaf}"

    def parse_batch(self, topic: str):
        """The leaf of a batch topic of this run, or None."""
        head = f"{self.root}/batch/"
        if not topic.startswith(head) or "/" in topic[len(head):]:
            return None
        return topic[len(head):]

    def parse(self, topic: str):
        """(robot id, leaf) of a robot topic of this run, or None."""
        head = f"{self.root}/robot/"
        if not topic.startswith(head):
            return None
        parts = topic[len(head):].split("/")
        if len(parts) != 2:
            return None
        return parts[0], parts[1]


def encode(kind: str, **fields) -> bytes:
    """A payload: ``{"schema": SCHEMA, "type": kind, ...}`` as compact JSON (floats round-trip exactly)."""
    return json.dumps({"schema": SCHEMA, "type": kind, **fields}, separators=(",", ":"), allow_nan=False).encode()


def _num(x: float) -> str:
    # json.dumps writes a float as repr(); a non-finite value (a controller's NaN) becomes null.
    return repr(x) if math.isfinite(x) else "null"


class FastPayloads:
    """The bridge's per-tick payloads from precomputed text: what :func:`encode` writes, 3-4 times faster.

    Every robot id is checked (letters, digits, '_', '-'), so it needs no JSON escaping;
    floats are written as ``repr`` (json's own float format, exact), non-finite ones as null.
    """

    def __init__(self, ids, range_max: float, angle_min: float, angle_max: float, dt: float):
        head = f'{{"schema":{SCHEMA},"type":'
        self.scan = {rid: f'{head}"scan","id":"{check_robot_id(rid)}","tick":' for rid in ids}
        self.cmd = {rid: f'{head}"cmd","id":"{rid}","tick":' for rid in ids}
        self.scan_tail = f',"range_max":{_num(range_max)},"angle_min":{_num(angle_min)},' \
                         f'"angle_max":{_num(angle_max)},"seen":'
        self.dt = _num(dt)
        self.batch_head = f'{head}"scan","tick":'
        self.batch_mid = f',"dt":{self.dt},"range_max":{_num(range_max)},"angle_min":{_num(angle_min)},' \
                         f'"angle_max":{_num(angle_max)},"id":'

    def scan_payload(self, rid: str, tick: int, t: float, reading: float, seen: int) -> bytes:
        return f'{self.scan[rid]}{tick},"t":{_num(t)},"range":{_num(reading)}{self.scan_tail}{seen}}}'.encode()

    def cmd_payload(self, rid: str, tick: int, t: float, omega: float, v: float) -> bytes:
        return f'{self.cmd[rid]}{tick},"t":{_num(t)},"omega":{_num(omega)},"v":{_num(v)},"dt":{self.dt}}}'.encode()

    def batch_scan(self, tick: int, t: float, ids, reading, seen, omega, v) -> bytes:
        """One message with the scans (and commands: null where none) of robots ``ids``, columnar."""
        return (f'{self.batch_head}{tick},"t":{_num(t)}{self.batch_mid}{json_list(ids)},"range":{json_list(reading)}'
                f',"seen":{json_list(seen)},"omega":{json_list(omega)},"v":{json_list(v)}}}').encode()


def json_list(xs: list) -> str:
    """A list of numbers, None or ids as compact JSON, floats exact, non-finite ones as null (json's C encoder)."""
    out = json.dumps(xs, separators=(",", ":"))
    if "N" in out or "I" in out:  # NaN, Infinity: never sent (a repr of a float has neither letter)
        out = "[" + ",".join("null" if x is None else _num(x) if isinstance(x, float) else json.dumps(x)
                             for x in xs) + "]"
    return out


def _finite(name, value):
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise Rejected("malformed", f"{name} must be a number, got {type(value).__name__}")
    if not math.isfinite(value):
        raise Rejected("non_finite", f"{name} = {value!r}")
    return value


def decode(payload: bytes, leaf: str, topic_id: str) -> dict:
    """The checked message a robot sent on ``.../robot/<topic_id>/<leaf>``; raises :class:`Rejected`.

    Checks, in order: size, JSON object, schema version, type matching the topic, the id in
    the payload matching the topic, numeric fields present, finite and in range.
    """
    if len(payload) > config.HYBRID_MAX_PAYLOAD:
        raise Rejected("oversized", f"{len(payload)} bytes > {config.HYBRID_MAX_PAYLOAD}")
    if leaf not in _FROM_ROBOT:
        raise Rejected("unknown_topic", f"robot topic leaf {leaf!r}")
    try:
        # NaN and Infinity are not JSON; Python's parser accepts them, so they are parsed and refused below.
        msg = json.loads(payload)
    except (UnicodeDecodeError, ValueError, RecursionError) as exc:
        raise Rejected("malformed", f"not JSON: {exc.__class__.__name__}") from None
    if not isinstance(msg, dict):
        raise Rejected("malformed", f"not a JSON object but {type(msg).__name__}")
    if msg.get("schema") != SCHEMA:
        raise Rejected("schema", f"schema {msg.get('schema')!r}, expected {SCHEMA}")
    if msg.get("type") != leaf:
        raise Rejected("malformed", f"type {msg.get('type')!r} on a {leaf!r} topic")
    if msg.get("id") != topic_id:
        raise Rejected("malformed", f"id {msg.get('id')!r} on robot {topic_id!r}'s topic")
    for name in _FROM_ROBOT[leaf]:
        if name not in msg:
            raise Rejected("malformed", f"{leaf} without {name!r}")
        value = _finite(name, msg[name])
        if name in _INTEGER:
            if not isinstance(value, int) or value < 0:
                raise Rejected("out_of_range" if isinstance(value, int) else "malformed", f"{name} = {value!r}")
        elif name != "stamp" and abs(value) > config.HYBRID_POSE_BOUND:
            raise Rejected("out_of_range", f"|{name}| = {abs(value):g} > {config.HYBRID_POSE_BOUND:g}")
    if leaf == "live" and not isinstance(msg.get("alive", True), bool):
        raise Rejected("malformed", "alive must be true or false")
    if leaf == "register" and not isinstance(msg.get("batch", False), bool):
        raise Rejected("malformed", "batch must be true or false")
    return msg


def _load(payload: bytes, limit: int):
    if len(payload) > limit:
        raise Rejected("oversized", f"{len(payload)} bytes > {limit}")
    try:
        msg = json.loads(payload)
    except (UnicodeDecodeError, ValueError, RecursionError) as exc:
        raise Rejected("malformed", f"not JSON: {exc.__class__.__name__}") from None
    if not isinstance(msg, dict):
        raise Rejected("malformed", f"not a JSON object but {type(msg).__name__}")
    if msg.get("schema") != SCHEMA:
        raise Rejected("schema", f"schema {msg.get('schema')!r}, expected {SCHEMA}")
    return msg


_NUMBER = {float, int}


def _plain(ids: list, cols: list) -> bool:
    """Whether a batch is all good (the common case), checked a column at a time at C speed.

    Distinct valid ids; every value a float or a (non-bool) int, finite, within the bound.
    False sends the batch through the entry-by-entry checks, which say what is wrong.
    """
    if set(map(type, ids)) - {str} or len(set(ids)) != len(ids) or not all(map(_ID.match, ids)):
        return False
    bound = config.HYBRID_POSE_BOUND
    for col in cols:
        if not col:
            continue
        if set(map(type, col)) - _NUMBER:
            return False
        try:
            # A finite exact sum means no NaN or ±inf (and no int beyond a float); then the bound.
            if not math.isfinite(math.fsum(col)) or max(map(abs, col)) > bound:
                return False
        except (OverflowError, ValueError):
            return False
    return True


def decode_batch(payload: bytes, leaf: str, limit: int):
    """A checked batch message from ``<root>/batch/<leaf>``: (message, entries, rejections).

    A batch is columnar: ``id`` a list of robot ids and, for ``pose``, ``x``, ``y``,
    ``theta`` lists of the same length, with one ``tick`` and ``stamp`` for all (one
    tracker frame, or one gateway's answer to one clock); for ``live``, one ``alive``.
    What is wrong with the whole message (size over ``limit``, not JSON, schema, type,
    shape, the tick or stamp) raises :class:`Rejected`; an entry with a bad id or a
    non-finite or out-of-range coordinate is refused alone: ``entries`` are the accepted
    (id, x, y, theta) (``live``: (id,)), ``rejections`` (id or "", Rejected) the others.
    """
    if leaf not in BATCH_LEAVES:
        raise Rejected("unknown_topic", f"batch topic leaf {leaf!r}")
    msg = _load(payload, limit)
    if msg.get("type") != leaf:
        raise Rejected("malformed", f"type {msg.get('type')!r} on a batch {leaf!r} topic")
    ids = msg.get("id")
    if not isinstance(ids, list):
        raise Rejected("malformed", f"batch {leaf}: id must be a list of robot ids")
    if leaf == "live":
        if not isinstance(msg.get("alive", True), bool):
            raise Rejected("malformed", "alive must be true or false")
        cols = ()
    else:
        for name in ("tick", "stamp"):
            if name not in msg:
                raise Rejected("malformed", f"batch pose without {name!r}")
            _finite(name, msg[name])
        tick = msg["tick"]
        if not isinstance(tick, int) or tick < 0:
            raise Rejected("out_of_range" if isinstance(tick, int) else "malformed", f"tick = {tick!r}")
        cols = ("x", "y", "theta")
        for name in cols:
            col = msg.get(name)
            if not isinstance(col, list) or len(col) != len(ids):
                raise Rejected("malformed", f"batch pose: {name} must be a list as long as id ({len(ids)})")
    if _plain(ids, [msg[name] for name in cols]):
        return msg, list(zip(ids, *(msg[name] for name in cols))), []
    entries, bad, seen = [], [], set()
    bound = config.HYBRID_POSE_BOUND
    for k, rid in enumerate(ids):
        if not isinstance(rid, str) or not _ID.match(rid):
            bad.append(("", Rejected("malformed", f"batch {leaf}: id {str(rid)[:40]!r}")))
            continue
        if rid in seen:
            bad.append((rid, Rejected("malformed", f"batch {leaf}: robot {rid!r} twice")))
            continue
        seen.add(rid)
        try:
            vals = tuple(_finite(name, msg[name][k]) for name in cols)
            for name, value in zip(cols, vals):
                if abs(value) > bound:
                    raise Rejected("out_of_range", f"|{name}| = {abs(value):g} > {bound:g}")
        except Rejected as exc:
            bad.append((rid, exc))
            continue
        entries.append((rid, *vals))
    return msg, entries, bad
