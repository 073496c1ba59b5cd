"""``wallchaos swarm``: a swarm of robots that see the wall and each other, streamed to a file."""

from __future__ import annotations

from wallchaos.cli._common import (add_command, add_time_options, add_wall_options, per_robot_law_from_args,
                                    time_kwargs, wall_from_args)
from wallchaos.integrate.rk4 import METHODS
from wallchaos.io import check_output
from wallchaos.model.params import ParameterError, parse_phi
from wallchaos.swarm import PLACEMENTS, SWARM_SUFFIXES, swarm

_LISTS = ("phi", "v", "alpha", "R", "r", "radius", "x0", "y0", "theta0")


def register(sub) -> None:
    p = add_command(sub, "swarm", "integrate a swarm of robots that see the wall and each other",
                    "N robots, each a disc of radius ρ, on a ring of P periods of the wall (or in a polygon "
                    "arena), integrated together with RK4; each reading is the nearest visible point of the wall "
                    "or of another robot's disc (MODEL.md, 'A swarm'). Writes x, y, θ, s and what was seen over "
                    "(t, robot): netCDF (.nc, with section crossings) or CSV (.csv: t,robot,x,y,theta,s,seen). "
                    "Per-robot options take one value or a comma-separated list of N.")
    add_wall_options(p)
    g = p.add_argument_group("swarm")
    g.add_argument("--n", type=int, default=None, help="number of robots (default: the length of --x0 or --params)")
    g.add_argument("--periods", type=int, default=None, help="ring length in wall periods (default ceil(n/4))")
    g.add_argument("--placement", choices=PLACEMENTS, default=None,
                   help="even along the ring, random (seeded) in a band below the wall / inside an arena, or "
                        "explicit (--x0, --y0 lists); default explicit when --x0 is a list, else even (random in an arena)")
    g.add_argument("--seed", type=int, default=None,
                   help="seed for random placement and distributions, and of the sensors' noise (default 0)")
    g.add_argument("--params", default=None,
                   help="CSV with one row per robot, columns among x0,y0,theta0,phi,v,alpha,R,r,radius")
    g.add_argument("--repulsion", type=float, default=None, help="soft-repulsion stiffness k > 0 (default: none)")
    g.add_argument("--every", type=int, default=1, help="record every k-th state")
    r = p.add_argument_group("robots (one value or a comma-separated list of n)")
    r.add_argument("--phi", default=None, help="half field of view Φ in (0, π]: 0.75pi, 3/4pi, 2.36")
    r.add_argument("--radius", default=None, help="body radius ρ >= 0 (default 0.25)")
    for name, text in (("R", "sensor range R > 0 (default 4)"), ("r", "set point r in [0, R] (default 3)"),
                       ("alpha", "turn gain α > 0 (default 1)"), ("v", "speed v > 0 (default 1)"),
                       ("x0", "starting x"), ("y0", "starting y (default -2)"), ("theta0", "starting θ (default 0)")):
        r.add_argument(f"--{name.replace('_', '-')}", dest=name, default=None, help=text)
    r.add_argument("--dt", type=float, default=None, help="RK4 step Δt > 0, shared (default 0.1)")
    r.add_argument("--law", default="linear",
                   help="control law (linear: ω = α(s − r), bang_bang, saturated) or a library behaviour's name")
    r.add_argument("--controller", default=None, metavar="FILE.py:NAME",
                   help="one controller for the swarm, 'path/to/file.py:name' or 'package.module:name' "
                        "(instead of --law; docs/controllers.md); it reads min(R, wall, discs) or its --sensor s")
    r.add_argument("--law-param", action="append", default=[], metavar="NAME=VALUE",
                   help="a parameter of the controller, one value or a comma-separated list of n (repeat for several)")
    r.add_argument("--sensor", action="append", default=[], metavar="KEY=VALUE,...",
                   help="a sensor of every robot, e.g. mount=0.3,phi=0.5pi,R=4,noise=0.01,dropout=0.1,quantum=0.05,"
                        "delay=3 (repeat for several; default MODEL.md's one exact sensor); each reads the wall and "
                        "the other robots' discs in its own sector")
    r.add_argument("--method", choices=METHODS, default="rk4",
                   help="rk4: MODEL.md's fixed step; events: every robot's switches located, the other robots' "
                        "discs included (docs/swarm.md; laws linear and saturated, the one exact sensor)")
    add_time_options(p)
    p.add_argument("--out", required=True, help="output file: .nc (streamed, with section crossings) or .csv")
    p.add_argument("--progress", action="store_true", help="show a progress bar")
    p.set_defaults(func=_swarm)


def _value(name: str, text):
    """One number, or a list of them, from the command line."""
    if text is None:
        return None
    parts = [q.strip() for q in str(text).split(",")]
    try:
        vals = [parse_phi(q) if name == "phi" else float(q) for q in parts]
    except (ParameterError, ValueError):
        raise ParameterError(f"--{name} must be a number or a comma-separated list of numbers, got {text!r}") from None
    return vals[0] if len(vals) == 1 else vals


def _swarm(a) -> int:
    out = check_output(a.out, SWARM_SUFFIXES)
    kw = {name: _value(name, getattr(a, name)) for name in _LISTS}
    law, law_params = per_robot_law_from_args(a, _value)
    ds = swarm(wall_from_args(a), n=a.n, periods=a.periods, placement=a.placement, seed=a.seed, params=a.params,
               repulsion=a.repulsion, every=a.every, dt=a.dt, law=law,
               law_params=law_params, sensors=a.sensor or None, method=a.method, out=out, progress=a.progress, **kw,
               **time_kwargs(a))
    if hasattr(ds, "close"):
        ds.close()
    return 0


def animate_swarm(a) -> int:
    """``wallchaos animate --swarm FILE.nc --out swarm.gif``: draw a saved swarm run."""
    from pathlib import Path

    import xarray as xr

    from wallchaos.plots.animation import check_animation_path
    from wallchaos.plots.swarm import write_swarm_animation

    out = check_animation_path(a.out)
    src = Path(a.swarm)
    if not src.is_file() or src.suffix.lower() != ".nc":
        raise ParameterError(f"--swarm must be an existing .nc file written by 'wallchaos swarm', got {a.swarm!r}")
    with xr.open_dataset(src, engine="h5netcdf") as ds:
        if "seen" not in ds or "robot" not in ds.dims:
            raise ParameterError(f"--swarm {a.swarm!r} is not a swarm result (no 'seen' over (t, robot))")
        write_swarm_animation(ds.load(), out, fps=a.fps, stride=a.stride, dpi=a.dpi)
    return 0
