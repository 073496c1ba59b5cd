"""``wallchaos explore``: its options, and the server it starts and stops."""

import json
import os
import signal
import subprocess
import sys
import time
import urllib.request


from wallchaos.cli import build_parser, main


def test_options():
    a = build_parser().parse_args(["explore"])
    assert (a.host, a.port, a.no_browser) == ("127.0.0.1", 8765, False)
    a = build_parser().parse_args(["explore", "--host", "0.0.0.0", "--port", "9000", "--no-browser"])
    assert (a.host, a.port, a.no_browser) == ("0.0.0.0", 9000, True)


def test_bad_port_exits_2(capsys):
    assert main(["explore", "--port", "70000", "--no-browser"]) == 2
    assert "--port must be in [0, 65535], got 70000" in capsys.readouterr().err


def test_serves_on_localhost_until_interrupted():
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    proc = subprocess.Popen([sys.executable, "-m", "wallchaos", "explore", "--no-browser", "--port", "0"],
                            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True, env=env)
    try:
        url = None
        deadline = time.monotonic() + 300
        while url is None and time.monotonic() < deadline:
            line = proc.stdout.readline()
            if not line:
                break
            if "serving on " in line:
                url = line.split("serving on ")[1].split()[0]
        assert url is not None and url.startswith("http://127.0.0.1:")
        with urllib.request.urlopen(url + "api/fields", timeout=60) as r:
            assert json.load(r)["fields"]["wall"] == "square"
        proc.send_signal(signal.SIGINT)
        out, _ = proc.communicate(timeout=60)
        assert proc.returncode == 0 and "stopped" in out
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
