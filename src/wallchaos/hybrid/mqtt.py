"""The MQTT transport (paho-mqtt >= 2): broker options, a low-latency client, the bridge's side.

Every client connects out to the broker and keeps one connection for the whole run
(paho reconnects by itself after a drop, with a short back-off); nothing here binds or
listens on a port. Sockets get TCP_NODELAY as soon as they open, so a 150-byte pose is
sent at once instead of waiting for Nagle's algorithm. Credentials and TLS (a CA file,
optionally a client certificate) are for anything beyond loopback.
"""

from __future__ import annotations

import json
import socket
from dataclasses import dataclass
from pathlib import Path

from wallchaos import config
from wallchaos.hybrid.schema import BATCH_LEAVES, BATCH_QOS, QOS, Topics, encode
from wallchaos.model.params import ParameterError

__all__ = ["BrokerOptions", "MqttTransport", "make_client", "parse_broker"]


@dataclass(frozen=True)
class BrokerOptions:
    """Where the broker is and how to log in: ``host:port``, optional user and password, optional TLS."""

    host: str
    port: int
    username: str | None = None
    password: str | None = None
    tls_ca: str | None = None        #: CA certificate file: TLS on
    tls_cert: str | None = None      #: client certificate (with tls_key) for mutual TLS
    tls_key: str | None = None
    tls_insecure: bool = False       #: skip the host-name check (a test broker's self-signed certificate)

    def __post_init__(self):
        if not self.host or any(c.isspace() for c in self.host):
            raise ParameterError(f"broker host must be a host name or address, got {self.host!r}")
        if isinstance(self.port, bool) or not isinstance(self.port, int) or not 1 <= self.port <= 65535:
            raise ParameterError(f"broker port must be an integer in [1, 65535], got {self.port!r}")
        if self.password is not None and self.username is None:
            raise ParameterError("broker password given without a username")
        if (self.tls_cert is None) != (self.tls_key is None):
            raise ParameterError("tls_cert and tls_key go together (a client certificate and its key)")
        for name in ("tls_ca", "tls_cert", "tls_key"):
            path = getattr(self, name)
            if path is not None and not Path(path).is_file():
                raise ParameterError(f"{name}: no such file {path!r}")
        if self.tls_cert is not None and self.tls_ca is None:
            raise ParameterError("tls_cert needs tls_ca (TLS is on only with a CA file)")

    def __repr__(self):  # never print a password
        return f"BrokerOptions({self.host}:{self.port}, user={self.username!r}, tls={self.tls_ca is not None})"


def parse_broker(text: str, **kw) -> BrokerOptions:
    """``HOST:PORT`` (an IPv6 address in brackets: ``[::1]:1883``) into :class:`BrokerOptions`."""
    if not isinstance(text, str) or ":" not in text:
        raise ParameterError(f"broker must be HOST:PORT, got {text!r}")
    host, _, port = text.rpartition(":")
    host = host[1:-1] if host.startswith("[") and host.endswith("]") else host
    try:
        port_n = int(port)
    except ValueError:
        raise ParameterError(f"broker must be HOST:PORT with an integer port, got {text!r}") from None
    return BrokerOptions(host, port_n, **kw)


def _nodelay(client, userdata, sock):
    # paho hands over the socket as soon as it is opened (before CONNECT): disable Nagle.
    if isinstance(sock, socket.socket) and sock.family in (socket.AF_INET, socket.AF_INET6):
        sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)


def make_client(options: BrokerOptions, client_id: str, *, will: tuple | None = None):
    """A paho client (MQTT 3.1.1, clean session) set up for ``options``; not yet connected.

    ``will`` = (topic, payload, qos, retain): what the broker publishes if this client
    vanishes without disconnecting (a crash, a cut cable).
    """
    import paho.mqtt.client as mqtt

    c = mqtt.Client(mqtt.CallbackAPIVersion.VERSION2, client_id=client_id, protocol=mqtt.MQTTv311,
                    clean_session=True)
    c.on_socket_open = _nodelay
    c.reconnect_delay_set(min_delay=0.05, max_delay=1)
    c.max_inflight_messages_set(1000)
    if options.username is not None:
        c.username_pw_set(options.username, options.password)
    if options.tls_ca is not None:
        c.tls_set(ca_certs=options.tls_ca, certfile=options.tls_cert, keyfile=options.tls_key)
        c.tls_insecure_set(options.tls_insecure)
    if will is not None:
        c.will_set(*will)
    return c


def connect(client, options: BrokerOptions):
    """Connect (refusals and unreachable brokers become a ParameterError), then start paho's network thread."""
    try:
        client.connect(options.host, options.port, keepalive=config.HYBRID_KEEPALIVE)
    except OSError as exc:
        raise ParameterError(f"broker {options.host}:{options.port}: cannot connect ({exc})") from None
    client.loop_start()


class MqttTransport:
    """The bridge's side: subscribes to the robots' register/pose/live topics, publishes clock/scan/cmd/status."""

    def __init__(self, options: BrokerOptions, setup):
        self.options = options
        self.setup = setup
        self.topics = Topics(setup.run)
        self.qos = QOS
        self.client = None
        self.inbox = None
        self.connected = 0
        self.refused = None
        self._topic = {}  # (kind, robot id) -> (topic, QoS): formatted once

    def _status(self, state: str) -> bytes:
        s = self.setup
        return encode("status", state=state, run=s.run, mode=s.mode, dt=s.swarm.dt, steps=s.swarm.steps,
                      real=list(s.real_ids))

    def start(self, inbox):
        import threading

        self.inbox = inbox
        t = self.topics
        self.client = make_client(self.options, f"wallchaos-bridge-{self.setup.run}",
                                  will=(t.status, self._status("gone"), 1, True))
        ready = threading.Event()

        def on_connect(client, userdata, flags, reason_code, properties):
            if reason_code.is_failure:
                self.refused = str(reason_code)
                ready.set()
                return
            for leaf in ("register", "pose", "live"):
                client.subscribe(t.robot("+", leaf), qos=self.qos[leaf])
            for leaf in BATCH_LEAVES:
                client.subscribe(t.batch(leaf), qos=BATCH_QOS[leaf])
            client.publish(t.status, self._status("running"), qos=1, retain=True)
            if self.connected:
                inbox.event("reconnected")
            self.connected += 1
            ready.set()

        def on_disconnect(client, userdata, flags, reason_code, properties):
            if self.connected:
                inbox.event("disconnected")
            elif not ready.is_set():  # dropped before CONNACK: a TLS or protocol mismatch
                self.refused = f"connection closed before it was accepted ({reason_code})"
                ready.set()

        def on_message(client, userdata, msg):
            topic = msg.topic
            parsed = t.parse(topic)
            if parsed is not None:
                inbox.deliver(parsed[0], parsed[1], msg.payload)
                return
            leaf = t.parse_batch(topic)
            if leaf is not None:
                inbox.deliver_batch(leaf, msg.payload)
                return
            with inbox.cond:
                inbox.reject("unknown_topic", "", topic)

        c = self.client
        c.on_connect = on_connect
        c.on_disconnect = on_disconnect
        c.on_message = on_message
        connect(c, self.options)
        if not ready.wait(10.0) or self.refused is not None:
            c.loop_stop()
            raise ParameterError(f"broker {self.options.host}:{self.options.port} refused the bridge: "
                                 f"{self.refused or 'no answer within 10 s'}")

    def publish(self, kind: str, payload: bytes, robot_id: str | None = None):
        """``kind``: clock, scan or cmd (robot ``robot_id``'s topic), or batch_scan."""
        key = (kind, robot_id)
        got = self._topic.get(key)
        if got is None:
            t = self.topics
            got = ((t.clock, QOS["clock"]) if kind == "clock" else (t.batch("scan"), BATCH_QOS["scan"])
                   if kind == "batch_scan" else (t.robot(robot_id, kind), QOS[kind]))
            self._topic[key] = got
        self.client.publish(got[0], payload, qos=got[1])

    def close(self):
        if self.client is None:
            return
        info = self.client.publish(self.topics.status, self._status("finished"), qos=1, retain=True)
        try:
            info.wait_for_publish(2.0)
        except (RuntimeError, ValueError):
            pass  # not connected: the will says "gone" instead
        self.client.disconnect()
        self.client.loop_stop()


def status_of(payload: bytes) -> str | None:
    """The ``state`` of a bridge status payload, or None."""
    try:
        msg = json.loads(payload)
    except ValueError:
        return None
    return msg.get("state") if isinstance(msg, dict) else None
