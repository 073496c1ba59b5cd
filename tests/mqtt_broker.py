"""A real MQTT broker for the hybrid tests (fixture `broker`): Debian's mosquitto on free loopback ports.

Listeners from a generated config: one anonymous, one that needs the user and password
of a generated password file (the credentials test), and, where openssl is installed,
one with TLS under a generated CA (the TLS test). The broker can be
restarted on the same ports (the fault tests). Skips, saying why, where mosquitto is
not installed (tools/run-tests.sh installs it where it can) or paho-mqtt is missing.
"""

import getpass
import shutil
import socket
import subprocess
import time
from dataclasses import dataclass
from pathlib import Path

import pytest

MOSQUITTO = shutil.which("mosquitto") or ("/usr/sbin/mosquitto" if Path("/usr/sbin/mosquitto").exists() else None)
PASSWD = shutil.which("mosquitto_passwd")
USER, PASSWORD = "robot", "s3cret-pw"


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@dataclass
class Broker:
    dir: Path
    port: int
    auth_port: int
    tls_port: int | None = None
    ca: Path | None = None
    proc: subprocess.Popen | None = None

    @property
    def address(self) -> str:
        return f"127.0.0.1:{self.port}"

    def start(self):
        conf = self.dir / "mosquitto.conf"
        self.proc = subprocess.Popen([MOSQUITTO, "-c", str(conf)], stdout=subprocess.DEVNULL,
                                     stderr=open(self.dir / "mosquitto.log", "ab"))
        deadline = time.monotonic() + 10
        for port in (self.port, self.auth_port) + ((self.tls_port,) if self.tls_port else ()):
            while True:
                try:
                    socket.create_connection(("127.0.0.1", port), timeout=0.2).close()
                    break
                except OSError:
                    if time.monotonic() > deadline or self.proc.poll() is not None:
                        raise RuntimeError(f"mosquitto did not start: {(self.dir / 'mosquitto.log').read_text()}")
                    time.sleep(0.02)

    def stop(self):
        if self.proc is not None and self.proc.poll() is None:
            self.proc.terminate()
            self.proc.wait(10)
        self.proc = None

    def restart(self, down: float = 0.0):
        self.stop()
        time.sleep(down)
        self.start()


def _certificates(d: Path) -> bool:
    """A CA and a server certificate for 127.0.0.1 signed by it (EC keys: quick to make)."""
    openssl = shutil.which("openssl")
    if openssl is None:
        return False
    ec = ["-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1", "-nodes"]
    (d / "san.ext").write_text("subjectAltName=IP:127.0.0.1\n")
    for cmd in ([openssl, "req", "-x509", *ec, "-keyout", "ca.key", "-out", "ca.crt", "-days", "2", "-subj",
                 "/CN=wallchaos test CA"],
                [openssl, "req", *ec, "-keyout", "server.key", "-out", "server.csr", "-subj", "/CN=127.0.0.1"],
                [openssl, "x509", "-req", "-in", "server.csr", "-CA", "ca.crt", "-CAkey", "ca.key", "-CAcreateserial",
                 "-out", "server.crt", "-days", "2", "-extfile", "san.ext"]):
        if subprocess.run(cmd, cwd=d, capture_output=True).returncode != 0:
            return False
    return True


@pytest.fixture(scope="session")
def broker(tmp_path_factory):
    pytest.importorskip("paho.mqtt", reason="paho-mqtt (the 'hybrid' extra) is not installed")
    if MOSQUITTO is None or PASSWD is None:
        pytest.skip("mosquitto (Debian package 'mosquitto') is not installed: tools/run-tests.sh installs it as root")
    d = tmp_path_factory.mktemp("mosquitto")
    pw = d / "passwd"
    subprocess.run([PASSWD, "-b", "-c", str(pw), USER, PASSWORD], check=True, capture_output=True)
    b = Broker(d, _free_port(), _free_port())
    tls = ""
    if _certificates(d):
        b.tls_port, b.ca = _free_port(), d / "ca.crt"
        tls = (f"listener {b.tls_port} 127.0.0.1\nallow_anonymous true\n"
               f"cafile {d / 'ca.crt'}\ncertfile {d / 'server.crt'}\nkeyfile {d / 'server.key'}\n")
    (d / "mosquitto.conf").write_text(
        # started as root, mosquitto would switch to user 'mosquitto', who cannot read this directory
        f"user {getpass.getuser()}\n"
        "per_listener_settings true\n"
        "set_tcp_nodelay true\n"
        f"listener {b.port} 127.0.0.1\nallow_anonymous true\n"
        f"listener {b.auth_port} 127.0.0.1\nallow_anonymous false\npassword_file {pw}\n" + tls)
    b.start()
    yield b
    b.stop()
