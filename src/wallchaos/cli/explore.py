"""``wallchaos explore``: the explorer in the browser (docs/explore.md)."""

from __future__ import annotations

from wallchaos.cli._common import add_command
from wallchaos.model.params import ParameterError


def register(sub) -> None:
    p = add_command(sub, "explore", "start the explorer in the browser",
                    "Start a local web application that shows the robot driving along the wall, its path, "
                    "the Poincaré section and cobweb, a live bifurcation diagram, the Lyapunov exponent and "
                    "regime of the current run, and open it in the browser. Ctrl-C stops it.")
    p.add_argument("--host", default="127.0.0.1",
                   help="address to listen on (the default serves only this machine)")
    p.add_argument("--port", type=int, default=8765, help="port to listen on (0: any free port)")
    p.add_argument("--no-browser", action="store_true", help="do not open a browser, only print the address")
    p.set_defaults(func=_explore)


def _explore(a) -> int:
    if not 0 <= a.port <= 65535:
        raise ParameterError(f"--port must be in [0, 65535], got {a.port}")
    from wallchaos.explore import serve

    try:
        serve(a.host, a.port, open_browser=not a.no_browser)
    except KeyboardInterrupt:
        print("wallchaos explore: stopped")
    return 0
