"""``wallchaos explore``: its options, and the server it starts and stops."""

import json
import os
import signal
import subprocess
import sys
import threading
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


def test_serves_on_localhost_until_interrupted(tmp_path):
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    err_path = tmp_path / "stderr.txt"
    with open(err_path, "w") as err:
        proc = subprocess.Popen([sys.executable, "-m", "wallchaos", "explore", "--no-browser", "--port", "0"],
                                stdout=subprocess.PIPE, stderr=err, text=True, env=env)
    # The server compiles the explorer's kernels before it listens; on a cold numba cache
    # on a 2-core machine that has taken over 5 minutes. Lines are read until the URL or
    # EOF (a deadline checked between lines would give up right after "kernels ready"
    # when the compile alone outlasted it); a watchdog kills a hung server instead.
    watchdog = threading.Timer(1200, proc.kill)
    watchdog.start()
    try:
        url, lines = None, []
        for line in proc.stdout:
            lines.append(line)
            if "serving on " in line:
                url = line.split("serving on ")[1].split()[0]
                break
        why = f"stdout: {''.join(lines)!r}\nstderr: {err_path.read_text()[-4000:]!r}"
        assert url is not None and url.startswith("http://127.0.0.1:"), why
        with urllib.request.urlopen(url + "api/fields", timeout=60) as r:
            assert json.load(r)["fields"]["wall"] == "square"
        proc.send_signal(signal.SIGINT)
        out, _ = proc.communicate(timeout=60)
        assert proc.returncode == 0 and "stopped" in out, f"{out!r}\nstderr: {err_path.read_text()[-4000:]!r}"
    finally:
        watchdog.cancel()
        if proc.poll() is None:
            proc.kill()
            proc.wait()
