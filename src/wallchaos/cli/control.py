"""``wallchaos control``: OGY or Pyragas control of the period-1 orbit from many random starts.

Writes, per start, whether it was captured, the crossings until capture, the effort after
capture and λ⊥ of the controlled run (CSV: one row per start; netCDF: also every
crossing's section point and effort), and prints a summary. Every parameter and the
output path are checked before any work; the file is written atomically.
"""

from __future__ import annotations

import math

from wallchaos import config
from wallchaos.io import check_output
from wallchaos.model.params import ParameterError
from wallchaos.cli._common import add_command, add_robot_options, add_wall_options, wall_from_args

#: The per-start columns of the CSV table.
CSV_COLUMNS = ["y0", "theta0", "captured", "crossings_to_capture", "effort_after", "effort_max_after", "effort_final",
               "lyapunov_transverse", "lyapunov_map", "n_forward", "n_backward"]


def register(sub) -> None:
    p = add_command(sub, "control", "chaos control (OGY, Pyragas) of the period-1 orbit from random starts",
                    "Find the period-1 orbit of the section map and its linearisation from an uncontrolled "
                    "run's section (close returns refined by Newton), then control it from --starts random "
                    "starts by OGY (the parameter reset at each crossing from the unstable direction) or "
                    "Pyragas delayed feedback (on the section map, or continuous in time on the reading or "
                    "the heading), |δp| <= max_change·p. Writes per start: captured, crossings to capture, "
                    "effort, λ⊥ of the controlled run; prints the capture fraction and effort.")
    add_wall_options(p)
    add_robot_options(p, method=False, controller=False)
    g = p.add_argument_group("control")
    g.add_argument("--method", choices=("ogy", "pyragas"), default="ogy", help="control method")
    g.add_argument("--variant", choices=("discrete", "continuous"), default="discrete",
                   help="Pyragas on the section map or in time")
    g.add_argument("--signal", choices=("reading", "heading"), default="reading",
                   help="continuous Pyragas: the delayed signal")
    g.add_argument("--param", default="r", help="controlled parameter: r or alpha")
    g.add_argument("--max-change", type=float, default=0.01, help="|δp| <= max_change·p, in (0, 1)")
    g.add_argument("--gain", type=float, nargs="+", default=None,
                   help="gain instead of the design's (2 values discrete, 1 continuous)")
    g.add_argument("--delay", type=int, default=None, help="continuous delay in RK4 steps (default the orbit's period)")
    g.add_argument("--radius", type=float, default=config.CONTROL_RADIUS, help="OGY capture neighbourhood")
    g.add_argument("--switch-on", type=int, default=0, help="crossings before control switches on")
    g.add_argument("--targeting", type=int, default=config.CONTROL_TARGETING,
                   help="OGY: steer onto the stable direction this many crossings ahead outside the neighbourhood "
                        "(0: OGY alone)")
    g.add_argument("--integrator", choices=("rk4", "events"), default="rk4",
                   help="fixed-step RK4 (MODEL.md) or the event-located method (discrete laws; no λ⊥)")
    g = p.add_argument_group("experiment")
    g.add_argument("--starts", type=int, default=100, help="random starts (0, y0, θ0)")
    g.add_argument("--seed", type=int, default=0, help="seed of the starts")
    g.add_argument("--crossings", type=int, default=config.CONTROL_CROSSINGS, help="forward crossings per start")
    g.add_argument("--capture-tol", type=float, default=config.CONTROL_CAPTURE_TOL,
                   help="captured: every later section point within this of the orbit")
    g.add_argument("--hold", type=int, default=config.CONTROL_HOLD, help="crossings a capture must last")
    g.add_argument("--no-lyapunov", action="store_true", help="skip λ⊥ of the controlled run (half the work)")
    g.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--out", required=True, help="data file, .nc (everything) or .csv (one row per start)")
    p.set_defaults(func=_control)


def _control(a) -> int:
    from wallchaos.control import ControlSpec, control_experiment
    from wallchaos.io import write_dataset

    out = check_output(a.out)
    if out.suffix.lower() not in (".nc", ".csv"):
        raise ParameterError(f"--out must end in .nc or .csv, got {a.out!r}")
    if a.law != "linear":
        raise ParameterError(f"control runs the linear law (the set point is the actuated parameter), got --law {a.law!r}")
    wall = wall_from_args(a)
    spec = dict(method=a.method, param=a.param, max_change=a.max_change, variant=a.variant, signal=a.signal,
                gain=None if a.gain is None else tuple(a.gain), delay=a.delay, radius=a.radius,
                crossings=a.crossings, switch_on=a.switch_on, capture_tol=a.capture_tol, hold=a.hold,
                targeting=a.targeting)
    ControlSpec(**spec)  # every control value checked before any work
    # The event-located runs carry no λ⊥ copy: --integrator events implies --no-lyapunov.
    ds = control_experiment(wall, phi=a.phi, starts=a.starts, seed=a.seed, integrator=a.integrator,
                            lyapunov=not a.no_lyapunov and a.integrator == "rk4",
                            v=a.v, alpha=a.alpha, R=a.R, r=a.r, dt=a.dt, progress=not a.no_progress, **spec)
    write_dataset(ds, out, None if out.suffix.lower() == ".nc" else CSV_COLUMNS)
    print(summary_text(ds))
    return 0


def summary_text(ds) -> str:
    """The printed summary: the orbit, the design, and what the control achieved."""
    s = ds.attrs

    def f(x, spec=".4g"):
        return "n/a" if x is None or (isinstance(x, float) and math.isnan(x)) else format(x, spec)

    lines = [f"period-1 orbit (y*, θ*) = ({s['fixed_y']:.6f}, {s['fixed_theta']:.6f}), multipliers "
             f"{s['multiplier_unstable']:.4g}, {s['multiplier_stable']:.4g}, period {s['return_time']:.4g}",
             f"{s['method']} ({s['variant']}) on {s['param']}, |δ{s['param']}| <= {s['delta_max']:.4g}: "
             f"design {s['design']}, gain {[round(g, 5) for g in s['gain']]}, closed-loop radius "
             f"{f(s['closed_loop_radius'])}" + ("" if s["stabilisable"] else f" -- NOT STABILISABLE: {s['reason']}"),
             f"captured {int(round(s['capture_fraction'] * ds.sizes['start']))} of {ds.sizes['start']} starts "
             f"({s['capture_fraction']:.0%}); median crossings to capture {f(s['median_crossings_to_capture'], '.0f')}; "
             f"median effort after capture {f(s['median_effort_after'], '.3g')} (settled, largest: "
             f"{f(s['max_effort_final'], '.3g')}); "
             f"median λ⊥ {f(s['median_lyapunov_transverse'], '.4f')} ({s['integrator']})",
             s["outcome"]]
    return "\n".join(lines)
