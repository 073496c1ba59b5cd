"""The tick loop of a hybrid run, transport-neutral: poses in, readings, commands and a record out.

A transport (MQTT in :mod:`wallchaos.hybrid.mqtt`, or :class:`LocalTransport` for robots
in this process) hands every message a robot sends to :meth:`Inbox.deliver` with its
receive time, and publishes what the loop gives it (``clock``, ``scan``, ``cmd``,
``status``). The inbox checks each message (:func:`wallchaos.hybrid.schema.decode`),
refuses poses from robots that have not registered, counts and logs every rejection,
and keeps the latest pose of each robot; nothing a robot sends reaches the engine
except a checked pose.

Timing (the policy docs/hybrid.md states):

- **lockstep**: tick n publishes the clock, then waits up to ``timeout`` for a pose
  answering tick n from every registered real robot that is not lost. A robot without
  one is stale (its last pose is held, standing still); ``lost_after`` stale ticks in a
  row make it lost (no longer waited for). A fresh pose makes any robot live again.
- **realtime**: tick n is at t₀ + nΔt of the wall clock and uses each robot's latest pose;
  one older than ``timeout`` (or none newer than the last used one after ``timeout``) is
  stale, with the same lost rule. Each pose's latency and each used pose's age are recorded.
"""

from __future__ import annotations

import json
import threading
import time
from collections import Counter

import numpy as np

from wallchaos import config
from wallchaos.hybrid.core import (
    ABSENT,
    LIVE,
    LOST,
    STALE,
    VIRTUAL,
    HybridSetup,
    Stepper,
)
from wallchaos.hybrid.schema import REASONS, FastPayloads, Rejected, decode, decode_batch, encode

__all__ = ["EVENTS", "Inbox", "LocalTransport", "TickRecord", "run_loop"]

#: Event kinds in the record.
EVENTS = ("registered", "stale", "lost", "live", "offline", "disconnected", "reconnected", "late")


class Inbox:
    """Checked messages from the robots, shared between the transport's thread and the loop."""

    def __init__(self, setup: HybridSetup, now=time.monotonic):
        self.setup = setup
        self.now = now
        self.t0 = now()
        self.epoch = time.time()        # the Unix time of t0: relates the robots' stamps to the bridge's times
        self.cond = threading.Condition()
        self.ids = set(setup.real_ids)
        self.row_of = {rid: setup.real_index(rid) for rid in setup.real_ids}
        self.registered: set = set()
        self.batched: set = set()       # robots registered with "batch": their scans and commands go on batch/scan
        self.batch_limit = config.HYBRID_MAX_PAYLOAD + config.HYBRID_BATCH_BYTES * len(self.ids)
        self.rejoined: set = set()
        self.latest: dict = {}          # id -> (msg, recv) the newest accepted pose
        self.tick = 0                   # the tick being computed (a pose from a later tick is out of range)
        self.fresh_ids: set = set()     # robots with a pose for self.tick (see set_tick)
        self.need: set | None = None    # whom a lockstep tick waits for (woken when all are fresh)
        self.clock_sent: dict = {}      # tick -> wall time the clock for it was published
        self.rejected = Counter()
        self.reject_log: list = []      # (time, reason, topic id, detail)
        self.messages: list = []        # every accepted pose: (robot, tick, recv, stamp, x, y, θ, latency)
        self.events: list = []          # (time, tick, robot row or -1, kind)
        self.connections = 0            # (re)connections of the bridge and registrations of robots so far

    def elapsed(self) -> float:
        return self.now() - self.t0

    def event(self, kind: str, robot: int = -1):
        with self.cond:
            self.events.append((self.elapsed(), self.tick, robot, EVENTS.index(kind)))
            if kind == "reconnected":
                self.connections += 1
            self.cond.notify_all()

    def reject(self, reason: str, robot_id: str, detail: str):
        self.rejected[reason] += 1
        if len(self.reject_log) < config.HYBRID_REJECT_LOG:
            self.reject_log.append((self.elapsed(), REASONS.index(reason), str(robot_id)[:64], detail[:200]))

    def deliver(self, robot_id: str, leaf: str, payload: bytes, recv: float | None = None):
        """One message from robot ``robot_id``'s topic ``leaf``; never raises."""
        recv = self.elapsed() if recv is None else recv
        with self.cond:
            try:
                if len(payload) > config.HYBRID_MAX_PAYLOAD:
                    raise Rejected("oversized", f"{len(payload)} bytes")
                if robot_id not in self.ids:
                    raise Rejected("unknown_robot", f"{robot_id!r} is not a real robot of this run")
                msg = decode(payload, leaf, robot_id)
                row = self.row_of[robot_id]
                if leaf == "register":
                    self.connections += 1  # a robot (re)connected: it may have missed the clock
                    if robot_id in self.registered:
                        self.rejoined.add(robot_id)  # after a reconnection: waited for again even if lost
                    self.registered.add(robot_id)
                    if msg.get("batch", False):
                        self.batched.add(robot_id)
                    else:
                        self.batched.discard(robot_id)
                    self.events.append((recv, self.tick, row, EVENTS.index("registered")))
                elif robot_id not in self.registered:
                    raise Rejected("unregistered", f"{leaf} from {robot_id!r} before it registered")
                elif leaf == "live":
                    if msg.get("alive") is not False:
                        return  # a heartbeat: nothing to wake the loop for
                    self.events.append((recv, self.tick, row, EVENTS.index("offline")))
                else:
                    self._pose(robot_id, row, msg, recv)
                    if self.need is not None and not self.need <= self.fresh_ids:
                        return  # not the last pose the tick waits for: do not wake the loop (GIL hand-over)
            except Rejected as exc:
                self.reject(exc.reason, robot_id, exc.detail)
                return
            self.cond.notify_all()

    def deliver_batch(self, leaf: str, payload: bytes, recv: float | None = None):
        """One message on the shared topic ``batch/<leaf>`` (many robots' poses or heartbeats); never raises.

        Each entry is checked and counted as if its robot had sent it on its own topic.
        """
        recv = self.elapsed() if recv is None else recv
        with self.cond:
            try:
                msg, entries, bad = decode_batch(payload, leaf, self.batch_limit)
            except Rejected as exc:
                self.reject(exc.reason, "batch", exc.detail)
                return
            for rid, exc in bad:
                self.reject(exc.reason, rid or "batch", exc.detail)
            woke = False
            known, registered, row_of = self.ids, self.registered, self.row_of
            if leaf == "pose":
                k, stamp = msg["tick"], float(msg["stamp"])
                future = k > self.tick
                sent = self.clock_sent.get(k)
                latency = recv - sent if sent is not None else np.nan
                late = k < self.tick and self.setup.mode == "lockstep"
                # _pose, inlined for a whole tracker frame (one tick, one stamp, one receive time)
                for rid, x, y, th in entries:
                    if rid not in known:
                        self.reject("unknown_robot", rid, f"{rid!r} is not a real robot of this run")
                        continue
                    if rid not in registered:
                        self.reject("unregistered", rid, f"batch pose for {rid!r} before it registered")
                        continue
                    if future:
                        self.reject("out_of_range", rid, f"pose for tick {k} while at tick {self.tick}")
                        continue
                    row = row_of[rid]
                    self.messages.append((row, k, recv, stamp, float(x), float(y), float(th), latency))
                    if late:
                        self.events.append((recv, self.tick, row, EVENTS.index("late")))
                    woke = True
                    old = self.latest.get(rid)
                    if old is not None and old[0]["tick"] > k:
                        continue
                    self.latest[rid] = ({"tick": k, "stamp": stamp, "x": x, "y": y, "theta": th}, recv)
                    if k == self.tick:
                        self.fresh_ids.add(rid)
            else:
                for (rid,) in entries:
                    if rid not in known:
                        self.reject("unknown_robot", rid, f"{rid!r} is not a real robot of this run")
                    elif rid not in registered:
                        self.reject("unregistered", rid, f"batch live for {rid!r} before it registered")
                    elif msg.get("alive") is False:
                        self.events.append((recv, self.tick, row_of[rid], EVENTS.index("offline")))
                        woke = True
            if woke and (self.need is None or self.need <= self.fresh_ids):
                self.cond.notify_all()

    def _pose(self, robot_id, row, msg, recv):
        k = msg["tick"]
        if k > self.tick:
            raise Rejected("out_of_range", f"pose for tick {k} while at tick {self.tick}")
        sent = self.clock_sent.get(k)
        latency = recv - sent if sent is not None else np.nan
        self.messages.append((row, k, recv, float(msg["stamp"]), float(msg["x"]), float(msg["y"]),
                              float(msg["theta"]), latency))
        old = self.latest.get(robot_id)
        if k < self.tick and self.setup.mode == "lockstep":
            self.events.append((recv, self.tick, row, EVENTS.index("late")))  # after its tick's timeout
        if old is not None and old[0]["tick"] > k:
            return  # an older pose after a newer one: logged, not used
        self.latest[robot_id] = (msg, recv)
        if k == self.tick:
            self.fresh_ids.add(robot_id)

    def set_tick(self, tick: int):
        with self.cond:
            self.tick = tick
            self.fresh_ids = {rid for rid, (msg, _) in self.latest.items() if msg["tick"] == tick}

    def fresh(self, robot_id: str, tick: int) -> bool:
        got = self.latest.get(robot_id)
        return got is not None and got[0]["tick"] == tick


class LocalTransport:
    """Robots in this process (objects with ``register()``, ``on_clock(msg) -> payload | None``, ``on_cmd(payload)``).

    Synchronous and without a network: the reference a networked run is compared with.
    """

    def __init__(self, robots: dict):
        self.robots = robots
        self.inbox = None

    def start(self, inbox: Inbox):
        self.inbox = inbox
        for rid, robot in self.robots.items():
            inbox.deliver(rid, "register", robot.register())

    def publish(self, kind: str, payload: bytes, robot_id: str | None = None):
        if kind == "clock":
            msg = json.loads(payload)
            for rid, robot in self.robots.items():
                out = robot.on_clock(msg)
                if out is not None:
                    self.inbox.deliver(rid, "pose", out)
        elif kind == "cmd":
            self.robots[robot_id].on_cmd(payload)

    def close(self):
        pass


class TickRecord:
    """Everything the loop computes, tick by tick (copied out of the stepper's buffers).

    Held in memory; with a ``sink`` (a file the record streams to) every ``sink.chunk``
    ticks are handed to ``sink.add(rows)`` and dropped here, so at most one chunk is held.
    """

    KEYS = ("state", "reading", "info", "omega", "v_cmd", "status", "age", "latency", "memory", "tick_time",
            "tick_cost")

    def __init__(self, n, sink=None):
        self.n = n
        self.sink = sink
        self.ticks = 0  # ticks added so far (held or handed on)
        # tick_time: wall time of each tick's clock (s since the start); tick_cost: of its step and publishing
        self.rows = {k: [] for k in self.KEYS}

    def add(self, **cols):
        for k, v in cols.items():
            self.rows[k].append(np.array(v))
        self.ticks += 1
        if self.sink is not None and len(self.rows["reading"]) >= self.sink.chunk:
            self.flush()

    def flush(self):
        """Hand the held ticks to the sink (nothing without one)."""
        if self.sink is not None and self.rows["reading"]:
            self.sink.add(self.rows)
            self.rows = {k: [] for k in self.KEYS}


def _wait_registration(inbox: Inbox, transport, timeout: float):
    deadline = inbox.now() + timeout
    with inbox.cond:
        while inbox.registered != inbox.ids and inbox.now() < deadline:
            inbox.cond.wait(max(0.0, min(0.05, deadline - inbox.now())))


def run_loop(setup: HybridSetup, transport, *, register_timeout: float | None = None, on_tick=None,
             progress: bool = False, now=time.monotonic, sleep=time.sleep, sink=None):
    """Run ``setup`` over ``transport``; returns (record, inbox, stepper) for :mod:`wallchaos.hybrid.record`.

    ``on_tick(n)`` is called after each tick (tests use it to inject faults). ``sink``: a
    streamed record (:class:`wallchaos.hybrid.record.RecordFile`), bound to the inbox here.
    """
    sw = setup.swarm
    st = Stepper(setup)
    inbox = Inbox(setup, now)
    if sink is not None:
        sink.bind(inbox)
    transport.start(inbox)
    _wait_registration(inbox, transport, config.HYBRID_REGISTER_TIMEOUT if register_timeout is None
                       else register_timeout)
    nv, nr, n = setup.n_virtual, setup.n_real, sw.n
    ids = setup.real_ids
    stale = np.zeros(nr, np.int64)
    status = np.full(nr, ABSENT, np.int8)
    held = st.park()
    used_recv = np.full(nr, -np.inf)
    rec = TickRecord(n, sink)
    realtime = setup.mode == "realtime"
    dt = sw.dt
    phi = float(sw.robots["phi"][0])
    fast = FastPayloads(ids, float(sw.robots["R"][0]), -phi, phi, dt)
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=sw.steps, unit="tick", desc=f"hybrid {setup.mode}")
    start = inbox.elapsed()
    try:
        for tick in range(sw.steps):
            inbox.set_tick(tick)
            if setup.pace:
                wait = start + tick * dt - inbox.elapsed()
                if wait > 0:
                    sleep(wait)
            t_clock = inbox.elapsed()
            inbox.clock_sent[tick] = t_clock
            inbox.clock_sent.pop(tick - config.HYBRID_CLOCKS_KEPT, None)  # bounded: a pose that late has no latency
            clock = encode("clock", run=setup.run, tick=tick, t=tick * dt, dt=dt, mode=setup.mode)
            transport.publish("clock", clock)
            if not realtime:
                _wait_lockstep(inbox, transport, clock, tick, status, setup.timeout)
            t_used = inbox.elapsed()
            age = np.full(n, np.nan)
            latency = np.full(n, np.nan)
            moving = np.zeros(nr, bool)
            with inbox.cond:
                for k, rid in enumerate(ids):
                    got = inbox.latest.get(rid)
                    if realtime:
                        ok = got is not None and got[1] > used_recv[k] and t_used - got[1] <= setup.timeout
                    else:
                        ok = inbox.fresh(rid, tick)
                    row = nv + k
                    before = status[k]
                    if ok:
                        msg, recv = got
                        held[k] = (msg["x"], msg["y"], msg["theta"])
                        used_recv[k] = recv
                        stale[k] = 0
                        inbox.rejoined.discard(rid)
                        status[k] = LIVE
                        moving[k] = True
                        sent = inbox.clock_sent.get(msg["tick"])
                        latency[row] = recv - sent if sent is not None else np.nan
                    elif before != ABSENT:
                        stale[k] += 1
                        status[k] = LOST if stale[k] >= setup.lost_after else STALE
                    if got is not None:
                        age[row] = t_used - got[1]
                    if status[k] != before and status[k] in (STALE, LOST, LIVE):
                        name = {STALE: "stale", LOST: "lost", LIVE: "live"}[int(status[k])]
                        if not (name == "live" and before == ABSENT):
                            inbox.events.append((t_used, tick, row, EVENTS.index(name)))
            res = st.tick(held, moving)
            omega, v_cmd, cmds = st.outputs(res, moving)
            _publish_tick(transport, fast, inbox, ids, nv, tick, tick * dt, status, res, cmds)
            full_status = np.concatenate([np.full(nv, VIRTUAL, np.int8), status])
            rec.add(state=res.state, reading=res.reading, info=res.info, omega=omega, v_cmd=v_cmd,
                    status=full_status, age=age, latency=latency, memory=res.memory, tick_time=t_clock,
                    tick_cost=inbox.elapsed() - t_used)
            if bar is not None:
                bar.update(1)
            if on_tick is not None:
                on_tick(tick)
    finally:
        if bar is not None:
            bar.close()
        transport.close()
    return rec, inbox, st


def _publish_tick(transport, fast: FastPayloads, inbox: Inbox, ids, nv: int, tick: int, t: float, status, res,
                  cmds: dict):
    """Each present real robot's reading and, when its pose was fresh, its command.

    A robot registered with ``batch`` gets both in the tick's one ``batch/scan`` message;
    the others one ``scan`` and one ``cmd`` on their own topics.
    """
    batched = inbox.batched.copy()  # (a set the network thread may change)
    reading = res.reading[nv:].tolist()
    seen = res.info[nv:, 0].tolist()
    b_id, b_s, b_seen, b_om, b_v = [], [], [], [], []
    for k, rid in enumerate(ids):
        if status[k] == ABSENT:
            continue
        cmd = cmds.get(k)
        if rid in batched:
            b_id.append(rid)
            b_s.append(reading[k])
            b_seen.append(seen[k])
            b_om.append(None if cmd is None else cmd.omega)
            b_v.append(None if cmd is None else cmd.v)
            continue
        transport.publish("scan", fast.scan_payload(rid, tick, t, reading[k], seen[k]), rid)
        if cmd is not None:
            transport.publish("cmd", fast.cmd_payload(rid, tick, t, cmd.omega, cmd.v), rid)
    if b_id:
        transport.publish("batch_scan", fast.batch_scan(tick, t, b_id, b_s, b_seen, b_om, b_v))


def _wait_lockstep(inbox: Inbox, transport, clock: bytes, tick: int, status, timeout: float):
    """Until every registered real robot that is not lost (or has registered again) has a pose for ``tick``.

    At most ``timeout`` s. After a reconnection of the bridge or a robot's registration
    (which change whom to wait for) the clock may have been missed: it is published again,
    outside the inbox's lock (the transport's thread takes that lock).
    """
    deadline = inbox.now() + timeout
    ids = inbox.setup.real_ids
    seen = None
    while True:
        republish = False
        with inbox.cond:
            if inbox.connections != seen:
                republish = seen is not None  # not on the first pass: the clock has just gone out
                seen = inbox.connections
                need = {rid for k, rid in enumerate(ids)
                        if rid in inbox.registered and (status[k] != LOST or rid in inbox.rejoined)}
            left = deadline - inbox.now()
            if need <= inbox.fresh_ids or left <= 0:
                inbox.need = None
                return
            inbox.need = need
            if not republish:
                inbox.cond.wait(min(left, 0.05))
        if republish:
            transport.publish("clock", clock)
