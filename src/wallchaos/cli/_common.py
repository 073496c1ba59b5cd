"""Options shared by the subcommands, so each means the same thing everywhere."""

from __future__ import annotations

import argparse

from wallchaos.integrate.rk4 import METHODS
from wallchaos.model.brain import get_brain
from wallchaos.model.controllers import load_controller
from wallchaos.model.laws import LAWS
from wallchaos.model.params import DEFAULTS, T_MAX, ParameterError, check_positive, check_range, check_steps
from wallchaos.model.walls import BUILTIN_WALLS, KINDS, get_wall


class Formatter(argparse.ArgumentDefaultsHelpFormatter, argparse.RawDescriptionHelpFormatter):
    pass


def add_command(sub, name: str, help: str, description: str | None = None) -> argparse.ArgumentParser:
    return sub.add_parser(name, help=help, description=description or help,
                          formatter_class=Formatter, allow_abbrev=False)


def _steps(text):
    try:
        return check_steps("--steps", text)
    except ParameterError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def add_wall_options(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("wall")
    g.add_argument("--wall", default="square",
                   help=f"a built-in wall ({', '.join(BUILTIN_WALLS)}) or a .csv/.json file of points")
    g.add_argument("--wall-kind", choices=KINDS, default=None,
                   help="how a wall file's points join (default: the file's own, else periodic)")
    g.add_argument("--amplitude", type=float, default=1.0, help="amplitude A of a built-in wall")
    g.add_argument("--wavelength", type=float, default=10.0, help="wavelength λ of a built-in wall")
    g.add_argument("--n-segments", type=int, default=64, help="segments per period of the sine wall")


def add_robot_options(p: argparse.ArgumentParser, *, phi: bool = True, method: bool = True,
                      controller: bool = True) -> None:
    """The robot's options; ``method=False`` for a command whose ``--method`` means something else
    (``wallchaos control --method ogy|pyragas`` names its integrator ``--integrator``), and
    ``controller=False`` for one that runs the built-in laws only (chaos control's kernels)."""
    g = p.add_argument_group("robot")
    if phi:
        g.add_argument("--phi", required=True,
                       help="half field of view Φ in (0, π]: radians (0.93) or a multiple of π (19/64pi, 0.25pi, pi/4)")
    g.add_argument("--R", type=float, default=DEFAULTS["R"], help="sensor range R > 0")
    g.add_argument("--r", type=float, default=DEFAULTS["r"], help="set-point distance r in [0, R]")
    g.add_argument("--alpha", type=float, default=DEFAULTS["alpha"], help="turn gain α > 0")
    g.add_argument("--v", type=float, default=DEFAULTS["v"], help="forward speed v > 0")
    g.add_argument("--dt", type=float, default=DEFAULTS["dt"], help="RK4 step Δt > 0")
    g.add_argument("--law", default="linear",
                   help="control law (linear: ω = α(s − r), bang_bang, saturated) or a library behaviour's name")
    if method:
        g.add_argument("--method", choices=METHODS, default="rk4",
                       help="rk4: MODEL.md's fixed step; events: switches of the seen feature and section crossings "
                            "located (docs/flow.md; a law smooth in s only)")
    if not controller:
        return
    g = p.add_argument_group("controller and sensors (docs/controllers.md)")
    g.add_argument("--controller", default=None, metavar="FILE.py:NAME",
                   help="a controller written by you, 'path/to/file.py:name' or 'package.module:name' "
                        "(instead of --law)")
    g.add_argument("--law-param", action="append", default=[], metavar="NAME=VALUE",
                   help="a parameter of the controller (repeat for several)")
    g.add_argument("--specialise", action="store_true",
                   help="compile the kernels around --controller's law (faster runs; one compile per law, "
                        "cached on disk)")
    g.add_argument("--sensor", action="append", default=[], metavar="KEY=VALUE,...",
                   help="a sensor, e.g. mount=0.3,phi=0.5pi,R=4,noise=0.01,dropout=0.1,quantum=0.05,delay=3 "
                        "(repeat for several; default MODEL.md's one exact sensor)")
    g.add_argument("--seed", type=int, default=None, help="seed of the sensors' noise (default 0)")


def add_start_options(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("initial state")
    g.add_argument("--x0", type=float, default=DEFAULTS["x0"], help="initial x")
    g.add_argument("--y0", type=float, default=DEFAULTS["y0"], help="initial y (below the wall)")
    g.add_argument("--theta0", type=float, default=DEFAULTS["theta0"], help="initial heading θ (radians)")


def add_time_options(p: argparse.ArgumentParser, *, transient: float | None = None,
                     transient_help: str = "fraction of each run's section values discarded, in [0, 1)") -> None:
    """``--steps`` or ``--t-max`` (neither: T = T_MAX), and ``--transient`` when a default is given."""
    g = p.add_argument_group("run length")
    x = g.add_mutually_exclusive_group()
    x.add_argument("--steps", type=_steps, default=None, help="number of RK4 steps (instead of --t-max)")
    x.add_argument("--t-max", type=float, default=None, help=f"run time T (default {T_MAX:g} unless --steps)")
    if transient is not None:
        g.add_argument("--transient", type=float, default=transient, help=transient_help)


def wall_from_args(a):
    return get_wall(a.wall, amplitude=a.amplitude, wavelength=a.wavelength, n=a.n_segments, kind=a.wall_kind)


def law_from_args(a):
    """``--law``/``--controller`` with ``--law-param``, ``--sensor`` and ``--seed``: a law name, or a
    :class:`~wallchaos.model.brain.Brain` when anything beyond a built-in law is asked for."""
    if a.controller is not None and a.law != "linear":
        raise ParameterError(f"give --law or --controller, not both (got --law {a.law} --controller {a.controller})")
    law = a.controller if a.controller is not None else a.law
    if getattr(a, "specialise", False):
        if a.controller is None:
            raise ParameterError("--specialise compiles kernels around a --controller's law: give --controller")
        law = load_controller(a.controller, specialise=True)
    params = {}
    for item in a.law_param:
        name, eq, value = item.partition("=")
        try:
            params[name.strip()] = float(value)
        except ValueError:
            eq = ""
        if not eq or not name.strip():
            raise ParameterError(f"--law-param {item!r}: expected NAME=VALUE with a number VALUE")
    if a.controller is None and not params and not a.sensor and a.seed is None and law in LAWS:
        return law
    brain = get_brain(law, law_params=params, sensors=a.sensor or None, seed=a.seed)
    return brain if brain.controlled else brain.law.name


def per_robot_law_from_args(a, parse):
    """``--law``/``--controller`` with ``--law-param NAME=V[,V...]`` for a swarm: ``(law, law_params)``.

    ``parse(label, text)`` reads one value or a per-robot list (each command checks its own
    list lengths); ``law_params`` is None when none is given.
    """
    if a.controller is not None and a.law != "linear":
        raise ParameterError(f"give --law or --controller, not both (got --law {a.law} --controller {a.controller})")
    law_params = {}
    for item in a.law_param:
        name, eq, value = (q.strip() for q in item.partition("="))
        if not eq or not name:
            raise ParameterError(f"--law-param {item!r}: expected NAME=VALUE")
        law_params[name] = parse(f"law-param {name}", value)
    return a.controller or a.law, law_params or None


def robot_kwargs(a, *, phi: bool = True) -> dict:
    kw = dict(v=a.v, alpha=a.alpha, R=a.R, r=a.r, dt=a.dt, law=law_from_args(a), method=a.method)
    if phi:
        kw["phi"] = a.phi
    return kw


def start_kwargs(a) -> dict:
    return dict(x0=a.x0, y0=a.y0, theta0=a.theta0)


def time_kwargs(a) -> dict:
    """``steps`` or ``t_max`` (T_MAX when neither was given), checked; and ``transient`` when the
    command has it."""
    if a.steps is not None:
        kw = dict(steps=a.steps, t_max=None)
    else:
        kw = dict(steps=None, t_max=check_positive("--t-max", T_MAX if a.t_max is None else a.t_max))
    if getattr(a, "transient", None) is not None:
        kw["transient"] = check_range("--transient", a.transient, 0.0, 1.0, lo_open=False, hi_open=True)
    return kw
