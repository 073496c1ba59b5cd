"""A robot emulator: behaves as a real robot on the bridge's topics, for tests and demos without hardware.

Its motion is its own, a unicycle: between two ticks it turns at the last commanded ω and
drives at the commanded v for Δt, along the exact arc (:func:`advance`); a tick whose
command never came repeats the previous one (a real robot keeps moving). It answers
each clock tick with its pose, optionally late (``latency`` plus uniform ``jitter``
seconds), sometimes not at all (``drop`` probability), with Gaussian ``pose_noise`` on
the reported (not the true) pose and its stamps offset by ``clock_skew`` seconds. All
randomness comes from ``seed``.
"""

from __future__ import annotations

import heapq
import json
import math
import threading
import time

import numpy as np

from wallchaos import config
from wallchaos.hybrid.schema import BATCH_QOS, QOS, SCHEMA, Topics, check_robot_id, encode, json_list
from wallchaos.model.params import ParameterError, check_finite

__all__ = ["EmulatedRobot", "advance", "emulate"]


def advance(x: float, y: float, theta: float, omega: float, v: float, dt: float):
    """The pose after driving at speed v and turn rate ω for dt from (x, y, θ): the exact arc."""
    h = 0.5 * omega * dt
    chord = v * dt * (math.sin(h) / h if h != 0.0 else 1.0)
    mid = theta + h
    return x + chord * math.cos(mid), y + chord * math.sin(mid), theta + 2.0 * h


class EmulatedRobot:
    """The emulator's logic, transport-free: ``register()``, ``on_clock(msg) -> pose | None``, ``on_cmd(payload)``."""

    def __init__(self, robot_id: str, x0: float, y0: float, theta0: float = 0.0, *, drop: float = 0.0,
                 pose_noise: float = 0.0, clock_skew: float = 0.0, seed=None, now=time.time):
        self.id = check_robot_id(robot_id)
        self.pose = tuple(check_finite(k, q) for k, q in (("x0", x0), ("y0", y0), ("theta0", theta0)))
        if not 0.0 <= drop < 1.0:
            raise ParameterError(f"drop must be a probability in [0, 1), got {drop!r}")
        if not (math.isfinite(pose_noise) and pose_noise >= 0):
            raise ParameterError(f"pose_noise must be a standard deviation >= 0, got {pose_noise!r}")
        self.drop = float(drop)
        self.noise = float(pose_noise)
        self.skew = check_finite("clock_skew", clock_skew)
        self.rng = np.random.default_rng(seed)
        self.now = now
        self.tick = 0          # the tick self.pose is at
        self.cmds: dict = {}   # tick -> (ω, v, dt) commanded for the step from that tick
        self.last = (0.0, 0.0, None)  # no command yet: stand still
        self.answered: dict = {}      # tick -> the pose payload sent (answered again on a repeated clock)
        self.lock = threading.Lock()

    def register(self) -> bytes:
        return encode("register", id=self.id, stamp=self.now() + self.skew)

    def live(self, alive: bool = True) -> bytes:
        return encode("live", id=self.id, alive=alive, stamp=self.now() + self.skew)

    def answer(self, msg: dict):
        """The reported pose (tick, stamp, x, y, θ) answering clock ``msg``; None: dropped, or a past clock."""
        with self.lock:
            tick, dt = int(msg["tick"]), float(msg["dt"])
            if tick in self.answered:
                return self.answered[tick]  # the bridge asked again (after a reconnection)
            if tick < self.tick:
                return None
            while self.tick < tick:
                cmd = self.cmds.pop(self.tick, None)
                if cmd is not None:
                    self.last = cmd
                omega, v, cdt = self.last
                self.pose = advance(*self.pose, omega, v, cdt if cdt is not None else dt)
                self.tick += 1
            if self.drop and self.rng.random() < self.drop:
                return None
            x, y, th = self.pose
            if self.noise:
                dx, dy, dth = self.rng.normal(0.0, self.noise, 3)
                x, y, th = x + dx, y + dy, th + dth
            out = (tick, float(self.now() + self.skew), float(x), float(y), float(th))
            self.answered = {tick: out}
            return out

    def on_clock(self, msg: dict):
        """The pose payload answering clock ``msg`` (None: dropped, or a clock from the past)."""
        got = self.answer(msg)
        if got is None:
            return None
        tick, stamp, x, y, th = got
        return encode("pose", id=self.id, tick=tick, stamp=stamp, x=x, y=y, theta=th)

    def set_cmd(self, tick: int, omega, v, dt: float):
        """Drive (ω, v) from tick ``tick`` on (a command for a past tick, or None, is ignored)."""
        if omega is None or v is None:
            return
        with self.lock:
            if tick >= self.tick:
                self.cmds[int(tick)] = (float(omega), float(v), float(dt))

    def on_cmd(self, payload: bytes):
        msg = json.loads(payload)
        self.set_cmd(msg.get("tick", -1), msg.get("omega"), msg.get("v"), msg.get("dt"))


class _Later:
    """Publishes payloads at their due times from one thread (the emulated latency)."""

    def __init__(self):
        self.heap = []
        self.cond = threading.Condition()
        self.stopped = False
        self.n = 0
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def put(self, due, client, topic, payload, qos):
        with self.cond:
            self.n += 1
            heapq.heappush(self.heap, (due, self.n, client, topic, payload, qos))
            self.cond.notify()

    def _run(self):
        with self.cond:
            while not self.stopped:
                if not self.heap:
                    self.cond.wait()
                    continue
                wait = self.heap[0][0] - time.monotonic()
                if wait > 0:
                    self.cond.wait(wait)
                    continue
                _, _, client, topic, payload, qos = heapq.heappop(self.heap)
                client.publish(topic, payload, qos=qos)

    def stop(self):
        with self.cond:
            self.stopped = True
            self.cond.notify()


def emulate(broker, ids, *, run: str = "run", x0=0.0, y0=-2.0, theta0=0.0, latency: float = 0.0,
            jitter: float = 0.0, drop: float = 0.0, pose_noise: float = 0.0, clock_skew: float = 0.0,
            seed=None, stop: threading.Event | None = None, max_time: float | None = None,
            ready: threading.Event | None = None, batch: bool = False) -> dict:
    """Emulate robots ``ids`` (one MQTT connection each) until the bridge finishes, ``stop`` or ``max_time``.

    ``x0, y0, theta0``: one value or one per robot. Returns per-robot counts of the
    clocks answered and commands received. ``batch``: one connection for all of them
    instead (a gateway): one ``batch/pose`` message answers each clock for every robot
    not dropped, and the scans and commands come in the bridge's one ``batch/scan``.
    """
    from wallchaos.hybrid.mqtt import connect, make_client, status_of

    ids = [check_robot_id(q) for q in ids]
    if not ids:
        raise ParameterError("emulate: give at least one robot id")
    for name, val in (("latency", latency), ("jitter", jitter)):
        if not (math.isfinite(val) and val >= 0):
            raise ParameterError(f"{name} must be a time >= 0 in seconds, got {val!r}")
    starts = [np.broadcast_to(np.asarray(q, np.float64), (len(ids),)) for q in (x0, y0, theta0)]
    qos = QOS
    topics = Topics(run)
    stop = stop or threading.Event()
    seeds = np.random.SeedSequence(seed).spawn(len(ids))
    later = _Later() if latency > 0 or jitter > 0 else None
    jit = np.random.default_rng(seeds[0].spawn(1)[0])
    counts = {rid: {"clocks": 0, "poses": 0, "cmds": 0} for rid in ids}
    finished = threading.Event()
    clients = []
    robots = [EmulatedRobot(rid, starts[0][k], starts[1][k], starts[2][k], drop=drop, pose_noise=pose_noise,
                            clock_skew=clock_skew, seed=seeds[k]) for k, rid in enumerate(ids)]
    if batch:
        clients.append((_gateway(broker, robots, topics, counts, finished, later, latency, jitter, jit), None))
    for k, rid in enumerate(ids if not batch else ()):
        robot = robots[k]
        c = make_client(broker, f"wallchaos-robot-{run}-{rid}",
                        will=(topics.robot(rid, "live"), encode("live", id=rid, alive=False), 1, False))
        seen_running = threading.Event()

        def on_connect(client, userdata, flags, reason_code, properties, robot=robot):
            if reason_code.is_failure:
                return
            # (it drives by the bridge's commands: a robot with its own controller also subscribes to scan)
            client.subscribe([(topics.clock, qos["clock"]), (topics.robot(robot.id, "cmd"), qos["cmd"]),
                              (topics.status, 1)])
            client.publish(topics.robot(robot.id, "register"), robot.register(), qos=qos["register"])

        def on_message(client, userdata, msg, robot=robot, seen_running=seen_running):
            c = counts[robot.id]
            if msg.topic == topics.clock:
                c["clocks"] += 1
                out = robot.on_clock(json.loads(msg.payload))
                if out is None:
                    return
                c["poses"] += 1
                topic = topics.robot(robot.id, "pose")
                if later is None:
                    client.publish(topic, out, qos=qos["pose"])
                else:
                    later.put(time.monotonic() + latency + jitter * jit.random(), client, topic, out, qos["pose"])
            elif msg.topic.endswith("/cmd"):
                c["cmds"] += 1
                robot.on_cmd(msg.payload)
            elif msg.topic == topics.status:
                state = status_of(msg.payload)
                if state == "running":
                    # (again) after the bridge (re)connected: a registration sent before it listened is lost
                    seen_running.set()
                    client.publish(topics.robot(robot.id, "register"), robot.register(), qos=qos["register"])
                elif state == "finished" and seen_running.is_set():  # "gone" (its will): it may come back
                    finished.set()

        c.on_connect = on_connect
        c.on_message = on_message
        connect(c, broker)
        clients.append((c, robot))
    if ready is not None:
        ready.set()
    t_end = None if max_time is None else time.monotonic() + max_time
    next_beat = time.monotonic() + config.HYBRID_HEARTBEAT
    try:
        while not (stop.is_set() or finished.is_set()) and (t_end is None or time.monotonic() < t_end):
            stop.wait(0.05)
            if time.monotonic() >= next_beat:
                next_beat += config.HYBRID_HEARTBEAT
                for c, robot in clients:
                    if robot is None:  # the gateway: one heartbeat for all its robots
                        c.publish(topics.batch("live"), _batch_live(ids, True), qos=BATCH_QOS["live"])
                    else:
                        c.publish(topics.robot(robot.id, "live"), robot.live(), qos=qos["live"])
    finally:
        if later is not None:
            later.stop()
        for c, _ in clients:
            c.disconnect()
            c.loop_stop()
    return counts


def _batch_live(ids, alive: bool) -> bytes:
    return encode("live", id=list(ids), alive=alive)


def _gateway(broker, robots, topics: Topics, counts, finished, later, latency, jitter, jit):
    """One MQTT connection speaking for ``robots``: batched poses in, batched scans and commands out."""
    from wallchaos.hybrid.mqtt import connect, make_client, status_of

    ids = [r.id for r in robots]
    mine = {r.id: r for r in robots}
    pose_topic = topics.batch("pose")
    c = make_client(broker, f"wallchaos-gateway-{topics.run}-{ids[0]}",
                    will=(topics.batch("live"), _batch_live(ids, False), BATCH_QOS["live"], False))
    seen_running = threading.Event()
    head = f'{{"schema":{SCHEMA},"type":"pose","tick":'

    def register(client):
        for r in robots:
            client.publish(topics.robot(r.id, "register"),
                           encode("register", id=r.id, stamp=r.now() + r.skew, batch=True), qos=QOS["register"])

    def on_connect(client, userdata, flags, reason_code, properties):
        if reason_code.is_failure:
            return
        client.subscribe([(topics.clock, QOS["clock"]), (topics.batch("scan"), BATCH_QOS["scan"]),
                          (topics.status, 1)])
        register(client)

    def on_message(client, userdata, msg):
        if msg.topic == topics.clock:
            clock = json.loads(msg.payload)
            got = []
            for r in robots:
                counts[r.id]["clocks"] += 1
                a = r.answer(clock)
                if a is not None:
                    counts[r.id]["poses"] += 1
                    got.append((r.id, a))
            if not got:
                return
            # One tracker frame: one tick and one stamp (the first robot's clock) for all.
            tick, stamp = got[0][1][0], got[0][1][1]
            out = (f'{head}{tick},"stamp":{stamp!r},"id":{json_list([g[0] for g in got])}'
                   f',"x":{json_list([g[1][2] for g in got])},"y":{json_list([g[1][3] for g in got])}'
                   f',"theta":{json_list([g[1][4] for g in got])}}}').encode()
            if later is None:
                client.publish(pose_topic, out, qos=BATCH_QOS["pose"])
            else:
                later.put(time.monotonic() + latency + jitter * jit.random(), client, pose_topic, out,
                          BATCH_QOS["pose"])
        elif msg.topic == topics.status:
            state = status_of(msg.payload)
            if state == "running":
                seen_running.set()
                register(client)
            elif state == "finished" and seen_running.is_set():
                finished.set()
        else:
            m = json.loads(msg.payload)
            tick, dt = m["tick"], m["dt"]
            for rid, om, v in zip(m["id"], m["omega"], m["v"]):
                r = mine.get(rid)
                if r is not None and om is not None:
                    counts[rid]["cmds"] += 1
                    r.set_cmd(tick, om, v, dt)

    c.on_connect = on_connect
    c.on_message = on_message
    connect(c, broker)
    return c
