"""Hybrid runs over a real broker: bit-for-bit equality with pure simulation, replay, faults, rejections."""

import json
import math
import os
import signal
import socket
import subprocess
import sys
import threading
from pathlib import Path

import numpy as np
import pytest
from mqtt_broker import PASSWORD, USER

import wallchaos as wc
from wallchaos.hybrid import (
    SIMULATED,
    EmulatedRobot,
    LocalTransport,
    advance,
    build_hybrid,
    differences,
    emulate,
    hybrid,
    parse_broker,
    replay,
    replay_file,
    run_hybrid,
)
from wallchaos.hybrid.core import LIVE, LOST, STALE
from wallchaos.hybrid.loop import EVENTS
from wallchaos.hybrid.schema import REASONS, SCHEMA, Topics, encode
from wallchaos.model.params import ParameterError

pytestmark = pytest.mark.timeout(120)

RUN = dict(wall="square", phi="0.75pi", virtual=4, periods=3)
STARTS = {"a": (5.0, -2.0, 0.0), "b": (15.0, -2.5, 0.3)}
SRC = str(Path(__file__).resolve().parents[2] / "src")


def _emulators(address, ids, run, **kw):
    """Emulated robots in a thread of this process (the same code the CLI runs); returns its stop event."""
    stop, ready = threading.Event(), threading.Event()
    starts = np.array([STARTS[i] for i in ids]).T
    t = threading.Thread(target=emulate, args=(parse_broker(address), ids),
                         kwargs=dict(run=run, x0=starts[0], y0=starts[1], theta0=starts[2], stop=stop, ready=ready,
                                     **kw), daemon=True)
    t.start()
    assert ready.wait(10)
    return stop


def _local(setup, ids=("a", "b")):
    # register_timeout 0: a listed robot that is not among ``ids`` never registers (absent)
    return run_hybrid(setup, LocalTransport({i: EmulatedRobot(i, *STARTS[i]) for i in ids}), register_timeout=0)


def _same(a, b, names=SIMULATED + ("status",)):
    for k in names:
        assert a[k].dtype == b[k].dtype and np.array_equal(a[k].values, b[k].values, equal_nan=True), k


def _every_used_pose_logged(ds):
    """Nothing lost from the record: each pose a tick used is in the message log (repeats allowed)."""
    logged = set(zip(ds["msg_robot"].values.tolist(), ds["msg_x"].values.tolist(), ds["msg_y"].values.tolist()))
    tick, row = np.nonzero(ds["status"].values == LIVE)
    used = set(zip(row.tolist(), ds["x"].values[tick, row].tolist(), ds["y"].values[tick, row].tolist()))
    assert used and used <= logged


def test_without_real_robots_the_core_is_the_swarm_bit_for_bit():
    ds = run_hybrid(build_hybrid(**RUN, steps=150), LocalTransport({}))
    sw = wc.swarm("square", n=4, periods=3, phi="0.75pi", steps=150)
    for k in ("x", "y", "s", "seen", "kind", "segment", "overlaps"):
        assert np.array_equal(ds[k].values, sw[k].values[:150]), k
    assert np.array_equal(ds["theta"].values, sw["theta_unwrapped"].values[:150])
    assert np.array_equal(ds["x_final"].values, sw["x_final"].values)


@pytest.mark.parametrize("law", ["linear", "bang_bang", "saturated"])
def test_a_real_robots_command_is_the_turn_rate_the_engine_gave_its_disc(law):
    from wallchaos.hybrid.core import Stepper, robot_command

    st = Stepper(build_hybrid(**RUN, real="a,b", steps=50, law=law))
    rng = np.random.default_rng(1)
    for _ in range(50):
        poses = np.column_stack([rng.uniform(0, 30, 2), rng.uniform(-5, -0.5, 2), rng.uniform(-4, 4, 2)])
        res = st.tick(poses, np.ones(2, bool))
        for row in range(6):
            cmd = robot_command(float(res.reading[row]), st.row)
            assert cmd.omega == res.omega[row] and cmd.v == 1.0


def test_lockstep_over_mqtt_equals_pure_simulation_and_replay_bit_for_bit(broker, tmp_path):
    stop = _emulators(broker.address, ["a", "b"], "eq")
    try:
        ds = hybrid(broker.address, **RUN, real="a,b", steps=200, timeout=5.0, run="eq", out=tmp_path / "run.nc")
    finally:
        stop.set()
    assert (ds["status"].values[:, 4:] == LIVE).all()
    assert int(ds["rejected"].sum()) == 0 and ds.sizes["message"] == 400
    # the same robots' motion in this process, no network: every number the same
    _same(ds, _local(build_hybrid(**RUN, real="a,b", steps=200)))
    # the real robots interact (they read discs and are read as discs), so this is not trivial
    assert (ds["seen"].values[:, 4:] >= 0).any() and np.isin(ds["seen"].values[:, :4], [4, 5]).any()
    assert np.all(np.isfinite(ds["latency"].values[:, 4:])) and np.isnan(ds["latency"].values[:, :4]).all()
    import xarray as xr

    from wallchaos.labels import unlabelled

    with xr.open_dataset(tmp_path / "run.nc", engine="h5netcdf") as f:
        assert unlabelled(f) == [] and f.attrs["mode"] == "lockstep" and f.attrs["real_ids"] == "a,b"
    again, bad = replay_file(tmp_path / "run.nc", out=tmp_path / "replay.nc")
    assert bad == []
    _same(ds, again, SIMULATED)


PID = {"kp": [0.8, 1.0, 1.2, 1.4, 0.9, 1.3], "ki": 0.3}


def _bad_batches(address, run):
    """Bad batch/pose messages; none carries a good entry. Returns the expected count of each reason."""
    import paho.mqtt.client as mqtt

    def pose(**kw):
        msg = {"schema": SCHEMA, "type": "pose", "tick": 0, "stamp": 0.0, "id": ["a"], "x": [1.0], "y": [-2.0],
               "theta": [0.0], **kw}
        return json.dumps(msg).encode()

    msgs = [b"[1]", pose(id=["zz", "a"], x=[1.0, math.nan], y=[0.0, 0.0], theta=[0.0, 0.0]),
            pose(tick=10 ** 6, id=["a", "b"], x=[1.0, 2.0], y=[0.0, 0.0], theta=[0.0, 0.0]),
            b" " * (4096 + 256 * 2 + 1), pose(schema=SCHEMA + 1), pose(id=["a"], x=[]),
            json.dumps({"schema": SCHEMA, "type": "live", "id": ["nobody"], "alive": False}).encode()]
    c = mqtt.Client(mqtt.CallbackAPIVersion.VERSION2, client_id="batch-fuzzer")
    host, port = address.split(":")
    c.connect(host, int(port))
    c.loop_start()
    t = Topics(run)
    for info in [c.publish(t.batch("live" if b'"live"' in m else "pose"), m, qos=1) for m in msgs]:
        info.wait_for_publish(10)
    c.disconnect()
    c.loop_stop()
    return {"malformed": 2, "unknown_robot": 2, "non_finite": 1, "out_of_range": 2, "oversized": 1, "schema": 1}


def test_batched_gateway_with_a_controller_equals_pure_simulation_and_replay(broker, tmp_path):
    """One connection for both robots (batch/pose in, batch/scan out), a PID controller with per-robot gains."""
    stop = _emulators(broker.address, ["a", "b"], "gw", batch=True)
    sent = {}
    try:
        ds = hybrid(broker.address, **RUN, real="a,b", steps=150, timeout=5.0, run="gw", law="pid", law_params=PID,
                    out=tmp_path / "gw.nc",
                    on_tick=lambda n: sent.update(_bad_batches(broker.address, "gw")) if n == 2 else None)
    finally:
        stop.set()
    assert (ds["status"].values[:, 4:] == LIVE).all() and ds.sizes["message"] == 300
    got = {k: v for k, v in zip(REASONS, ds["rejected"].values.tolist()) if v}
    assert got == sent
    local = _local(build_hybrid(**RUN, real="a,b", steps=150, law="pid", law_params=PID))
    _same(ds, local, SIMULATED + ("status", "q", "z"))
    assert (ds["q"].values[-1] != 0).all() and (ds["seen"].values[:, 4:] >= 0).any()
    again, bad = replay_file(tmp_path / "gw.nc")
    assert bad == []
    ds.close()


def test_killed_emulator_is_lost_after_the_timeout_and_the_run_goes_on(broker):
    stop = _emulators(broker.address, ["a"], "kill")
    x0, y0, th0 = STARTS["b"]
    proc = subprocess.Popen([sys.executable, "-m", "wallchaos", "emulate-robot", "--broker", broker.address,
                             "--id", "b", "--run", "kill", "--x0", str(x0), f"--y0={y0}", "--theta0", str(th0)],
                            env={**os.environ, "PYTHONPATH": SRC}, stdout=subprocess.PIPE, stderr=subprocess.PIPE)

    def kill(tick):
        if tick == 10:
            proc.send_signal(signal.SIGKILL)
            proc.wait(10)

    try:
        ds = hybrid(broker.address, **RUN, real="a,b", steps=30, timeout=0.3, lost_after=2, run="kill",
                    on_tick=kill, register_timeout=60)
    finally:
        stop.set()
        if proc.poll() is None:
            proc.kill()
    st = ds["status"].values
    assert ds.sizes["tick"] == 30 and (st[:, 4] == LIVE).all()
    assert (st[:11, 5] == LIVE).all() and st[11, 5] == STALE and (st[12:, 5] == LOST).all()
    kinds = [EVENTS[k] for k in ds["event_kind"].values[ds["event_robot"].values == 5]]
    assert "stale" in kinds and "lost" in kinds and "offline" in kinds  # the broker published its will
    assert differences(ds, replay(ds)) == []
    _every_used_pose_logged(ds)
    # the lost robot stands still at its last pose
    assert np.all(ds["x"].values[12:, 5] == ds["x"].values[11, 5])


def test_broker_restart_is_reconnected_and_the_gap_recorded(broker):
    stop = _emulators(broker.address, ["a", "b"], "restart")
    try:
        ds = hybrid(broker.address, **RUN, real="a,b", steps=40, timeout=0.3, lost_after=10, run="restart",
                    on_tick=lambda n: broker.restart(0.2) if n == 10 else None)
    finally:
        stop.set()
    kinds = [EVENTS[k] for k in ds["event_kind"].values]
    assert "disconnected" in kinds and "reconnected" in kinds
    st = ds["status"].values[:, 4:]
    assert ds.sizes["tick"] == 40 and (st[:11] == LIVE).all() and (st[-5:] == LIVE).all()
    # the gap: from the bridge's disconnection to its reconnection, at least the 0.2 s the broker was down
    t_ev = ds["event_time"].values
    kinds = np.array(kinds)
    assert t_ev[kinds == "reconnected"][0] - t_ev[kinds == "disconnected"][0] >= 0.2
    # nothing lost: one accepted pose per robot for every tick it was live
    _every_used_pose_logged(ds)
    assert differences(ds, replay(ds)) == []


def _fuzz(address, run):
    """Bad messages of every kind, for robot topics of the run; returns how many of each reason."""
    import paho.mqtt.client as mqtt

    t = Topics(run)
    good = json.loads(encode("pose", id="a", tick=0, stamp=0.0, x=1.0, y=-2.0, theta=0.0))
    rng = np.random.default_rng(5)
    msgs = []  # (robot id of the topic, leaf, payload, reason)
    for field in ("x", "y", "theta", "tick", "stamp"):
        for bad, reason in (("NaN", "non_finite"), ("Infinity", "non_finite"), ("-Infinity", "non_finite")):
            text = json.dumps({**good, field: 0.0}).replace(f'"{field}": 0.0', f'"{field}": {bad}')
            msgs.append(("a", "pose", text.encode(), reason))
        msgs.append(("a", "pose", json.dumps({**good, field: "1"}).encode(), "malformed"))
        msgs.append(("a", "pose", json.dumps({k: v for k, v in good.items() if k != field}).encode(), "malformed"))
    for field in ("x", "y", "theta"):
        msgs.append(("a", "pose", json.dumps({**good, field: 1e7}).encode(), "out_of_range"))
    msgs += [("a", "pose", json.dumps({**good, "tick": 10 ** 9}).encode(), "out_of_range"),
             ("a", "pose", json.dumps({**good, "tick": -1}).encode(), "out_of_range"),
             ("a", "pose", json.dumps({**good, "tick": 1.5}).encode(), "malformed"),
             ("a", "pose", json.dumps({**good, "schema": SCHEMA - 1}).encode(), "schema"),
             ("a", "pose", json.dumps({**good, "id": "b"}).encode(), "malformed"),
             ("a", "pose", json.dumps({**good, "type": "cmd"}).encode(), "malformed"),
             ("a", "pose", b"[1, 2, 3]", "malformed"), ("a", "pose", b"", "malformed"),
             ("a", "pose", b"{" * 5000, "oversized"), ("a", "pose", b" " * 5000, "oversized"),
             ("a", "live", json.dumps({"schema": SCHEMA, "type": "live", "id": "a", "alive": "no"}).encode(),
              "malformed"),
             ("zz", "pose", json.dumps({**good, "id": "zz"}).encode(), "unknown_robot"),
             ("v0", "register", encode("register", id="v0"), "unknown_robot"),
             ("c", "pose", json.dumps({**good, "id": "c"}).encode(), "unregistered")]
    # (other leaves, e.g. robot/a/teleport, never reach the bridge: it subscribes to register, pose, live only)
    for _ in range(100):  # random bytes, never JSON (a leading 0xff is not UTF-8)
        msgs.append(("a", "pose", b"\xff" + rng.bytes(int(rng.integers(0, 300))), "malformed"))
    c = mqtt.Client(mqtt.CallbackAPIVersion.VERSION2, client_id="fuzzer")
    c.max_inflight_messages_set(1000)
    host, port = address.split(":")
    c.connect(host, int(port))
    c.loop_start()
    for info in [c.publish(t.robot(rid, leaf), payload, qos=1) for rid, leaf, payload, _ in msgs]:
        info.wait_for_publish(10)
    c.disconnect()
    c.loop_stop()
    return {r: sum(1 for m in msgs if m[3] == r) for r in REASONS}


def test_fuzzed_bad_messages_change_nothing_and_are_counted(broker):
    stop = _emulators(broker.address, ["a", "b"], "fuzz")
    sent = {}
    try:
        # c is listed but never registers: absent throughout, and its poses are refused
        ds = hybrid(broker.address, **RUN, real="a,b,c", steps=60, timeout=5.0, run="fuzz", register_timeout=1.0,
                    on_tick=lambda n: sent.update(_fuzz(broker.address, "fuzz")) if n == 2 else None)
    finally:
        stop.set()
    got = dict(zip(REASONS, ds["rejected"].values.tolist()))
    assert got == sent and sum(got.values()) == 142
    assert ds.sizes["rejection"] == sum(got.values())
    _same(ds, _local(build_hybrid(**RUN, real="a,b,c", steps=60)))
    assert ds.sizes["message"] == 120 and (ds["status"].values[:, 6] == 4).all()  # c absent throughout
    assert differences(ds, replay(ds)) == []


def test_realtime_records_latency_and_staleness(broker):
    stop = _emulators(broker.address, ["a", "b"], "rt", latency=0.02, jitter=0.01, drop=0.25,
                      seed=3, pose_noise=1e-3, clock_skew=0.5)
    try:
        ds = hybrid(broker.address, **RUN, real="a,b", t_max=3.0, mode="realtime", timeout=0.15, run="rt")
    finally:
        stop.set()
    st = ds["status"].values[:, 4:]
    lat = ds["latency"].values[:, 4:]
    assert (st == LIVE).sum() > 20 and (st == STALE).sum() > 0  # dropped poses make ticks stale
    live = st == LIVE
    assert np.all(np.isfinite(lat[live])) and np.all(lat[live] >= 0.02) and np.all(lat[live] < 1.0)
    assert np.isnan(lat[~live]).all()
    # ticks follow the wall clock: Δt = 0.1 s apart
    gaps = np.diff(ds["tick_wall"].values)
    assert abs(np.median(gaps) - 0.1) < 0.02
    # stamps carry the emulator's clock skew (its stamps are on time.time() + 0.5)
    assert ds.sizes["message"] > 0 and np.all(np.isfinite(ds["msg_stamp"].values))
    _every_used_pose_logged(ds)
    assert differences(ds, replay(ds)) == []


def test_credentials_are_required_on_a_password_listener(broker):
    auth = f"127.0.0.1:{broker.auth_port}"
    kw = dict(**RUN, steps=3, run="auth")
    with pytest.raises(ParameterError, match="refused"):
        hybrid(auth, **kw)
    with pytest.raises(ParameterError, match="refused"):
        hybrid(auth, **kw, username=USER, password="wrong")
    ds = hybrid(auth, **kw, username=USER, password=PASSWORD)
    assert ds.sizes["tick"] == 3 and ds.attrs["broker"] == auth


def test_cli_reads_the_password_from_the_environment(broker, tmp_path, monkeypatch):
    from wallchaos.cli import main

    args = ["hybrid", "--broker", f"127.0.0.1:{broker.auth_port}", "--username", USER, "--password-env",
            "WC_TEST_PW", "--phi", "0.75pi", "--virtual", "2", "--steps", "3", "--out", str(tmp_path / "a.nc")]
    assert main(args) == 2  # the variable is not set
    monkeypatch.setenv("WC_TEST_PW", PASSWORD)
    assert main(args) == 0 and (tmp_path / "a.nc").is_file()


def test_tls_with_a_generated_ca(broker):
    if broker.tls_port is None:
        pytest.skip("openssl is not installed: no certificates for the TLS listener")
    tls = f"127.0.0.1:{broker.tls_port}"
    with pytest.raises(ParameterError, match="refused"):  # plain MQTT to a TLS listener
        hybrid(tls, **RUN, steps=3, run="tls")
    stop = threading.Event()
    t = threading.Thread(target=emulate, args=(parse_broker(tls, tls_ca=str(broker.ca)), ["a"]),
                         kwargs=dict(run="tls", x0=5.0, stop=stop), daemon=True)
    t.start()
    try:
        ds = hybrid(tls, **RUN, real="a", steps=20, run="tls", tls_ca=str(broker.ca), timeout=5.0)
    finally:
        stop.set()
    assert (ds["status"].values[:, 4] == LIVE).all()


def test_clients_set_tcp_nodelay_and_connect_out_only(broker):
    from wallchaos.hybrid.mqtt import connect, make_client

    opts = parse_broker(broker.address)
    c = make_client(opts, "nodelay-check")
    connect(c, opts)
    try:
        sock = c.socket()
        assert sock.getsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY) == 1
        assert sock.getpeername()[1] == broker.port  # a client socket to the broker, nothing listening
    finally:
        c.disconnect()
        c.loop_stop()


@pytest.mark.parametrize("kw, match", [
    (dict(mode="fast"), "mode"), (dict(real="a,a"), "unique"), (dict(real="v3"), "reserved"),
    (dict(real="a/b"), "id"), (dict(virtual=0), "at least one robot"), (dict(timeout=0), "timeout"),
    (dict(lost_after=0), "lost_after"), (dict(run="a b"), "id"), (dict(v=[1, 2]), "one value"),
])
def test_bad_setups_are_refused(kw, match):
    with pytest.raises(ParameterError, match=match):
        build_hybrid(**{**RUN, "steps": 5, **kw})


@pytest.mark.parametrize("text, kw, match", [
    ("localhost", {}, "HOST:PORT"), ("h:99999", {}, "port"), ("h:x", {}, "integer"),
    ("h:1883", dict(password="p"), "username"), ("h:1883", dict(tls_ca="/no/such"), "no such file"),
])
def test_bad_brokers_are_refused(text, kw, match):
    with pytest.raises(ParameterError, match=match):
        parse_broker(text, **kw)


def test_unreachable_broker_is_a_parameter_error():
    with pytest.raises(ParameterError, match="cannot connect"):
        hybrid("127.0.0.1:1", **RUN, steps=3)


def test_emulator_arc_is_exact():
    x, y, th = 1.0, 2.0, 0.3
    for omega in (0.0, 1e-12, 0.7, -2.0):
        x1, y1, th1 = advance(x, y, th, omega, 1.5, 0.1)
        if omega == 0.0:
            assert (x1, y1) == (x + 0.15 * math.cos(th), y + 0.15 * math.sin(th))
        else:  # on the circle of radius v/ω about the centre
            cx, cy = x - 1.5 / omega * math.sin(th), y + 1.5 / omega * math.cos(th)
            if abs(omega) > 1e-6:
                assert math.hypot(x1 - cx, y1 - cy) == pytest.approx(abs(1.5 / omega), rel=1e-12)
        assert th1 == pytest.approx(th + omega * 0.1, abs=1e-15)


def test_cli_hybrid_then_replay(broker, tmp_path, capsys):
    from wallchaos.cli import main

    stop = _emulators(broker.address, ["a", "b"], "cli")
    out = tmp_path / "run.nc"
    try:
        rc = main(["hybrid", "--broker", broker.address, "--run", "cli", "--wall", "square", "--phi", "0.75pi",
                   "--virtual", "4", "--real", "a,b", "--periods", "3", "--mode", "lockstep", "--steps", "50",
                   "--timeout", "5", "--out", str(out)])
    finally:
        stop.set()
    assert rc == 0 and out.is_file() and "50 ticks" in capsys.readouterr().out
    assert main(["replay", str(out)]) == 0 and "identical" in capsys.readouterr().out
    # a tampered record is caught
    import xarray as xr

    with xr.open_dataset(out, engine="h5netcdf") as ds:
        bad = ds.load()
    bad["s"].values[20, 1] = np.nextafter(bad["s"].values[20, 1], 10)
    bad.to_netcdf(tmp_path / "bad.nc", engine="h5netcdf")
    assert main(["replay", str(tmp_path / "bad.nc")]) == 1
    assert main(["hybrid", "--broker", "nohost", "--phi", "0.75pi", "--virtual", "1", "--steps", "2",
                 "--out", str(tmp_path / "x.nc")]) == 2
    assert not (tmp_path / "x.nc").exists()


def test_cli_gateway_emulator_and_a_controller_with_per_robot_gains(broker, tmp_path, capsys):
    from wallchaos.cli import main

    proc = subprocess.Popen([sys.executable, "-m", "wallchaos", "emulate-robot", "--broker", broker.address,
                             "--run", "cligw", "--id", "a,b", "--x0", "5,15", "--y0=-2.5", "--batch"],
                            env={**os.environ, "PYTHONPATH": SRC}, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    out = tmp_path / "gw.nc"
    try:
        rc = main(["hybrid", "--broker", broker.address, "--run", "cligw", "--phi", "0.75pi", "--virtual", "4",
                   "--real", "a,b", "--periods", "3", "--steps", "40", "--timeout", "5", "--register-timeout", "60",
                   "--law", "pid", "--law-param", "kp=0.8,1,1.2,1,0.9,1.1", "--law-param", "ki=0.2",
                   "--out", str(out)])
        stdout, _ = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert rc == 0 and proc.returncode == 0 and b"40 commands" in stdout
    import xarray as xr

    with xr.open_dataset(out, engine="h5netcdf") as ds:
        assert (ds["status"].values[:, 4:] == LIVE).all() and ds.attrs["controller"] == "pid"
        assert json.loads(ds.attrs["law_params"])["kp"] == [0.8, 1, 1.2, 1, 0.9, 1.1]
    assert main(["replay", str(out)]) == 0
    bad = ["hybrid", "--broker", broker.address, "--phi", "0.75pi", "--virtual", "2", "--steps", "2",
           "--out", str(tmp_path / "x.nc")]
    assert main(bad + ["--law-param", "kp"]) == 2 and main(bad + ["--law", "pid", "--controller", "a.py:b"]) == 2
    assert main(bad + ["--law", "pid", "--law-param", "kp=1,2,3"]) == 2  # 3 values for 2 robots
    assert not (tmp_path / "x.nc").exists()


def test_figures_draw_a_record(tmp_path):
    pytest.importorskip("matplotlib")
    from wallchaos.hybrid.figures import (
        plot_latency,
        plot_staleness,
        write_hybrid_animation,
        write_timing_figure,
    )

    ds = _local(build_hybrid(**RUN, real="a,b", steps=20))
    ax = plot_latency(ds)
    assert len(ax.lines) == 2 and ax.get_ylabel() == "round trip [ms]"
    assert len(plot_staleness(ds).lines) == 2
    write_timing_figure(ds, tmp_path / "t.png")
    write_hybrid_animation(ds, tmp_path / "a.gif", stride=5)
    assert (tmp_path / "t.png").stat().st_size > 0 and (tmp_path / "a.gif").stat().st_size > 0
