"""``wallchaos simulate`` and ``wallchaos section``: the core engine from the shell."""

from __future__ import annotations

from wallchaos.integrate.rk4 import simulate
from wallchaos.io import check_output, write_dataset
from wallchaos.integrate.section import section
from wallchaos.cli._common import add_command, add_robot_options, add_start_options, add_time_options, add_wall_options, robot_kwargs, start_kwargs, time_kwargs, wall_from_args

TRAJECTORY_COLUMNS = ["t", "x", "y", "theta", "s"]
SECTION_COLUMNS = ["k", "t", "y", "theta", "direction"]


def register(sub) -> None:
    p = add_command(sub, "simulate", "integrate one trajectory and write every state",
                    "Integrate one trajectory with fixed-step RK4 and write t, x, y, θ (wrapped to "
                    "(−π, π]) and the reading s: CSV for .csv, netCDF (with what the sensor saw) for .nc.")
    _options(p)
    p.add_argument("--every", type=int, default=1,
                   help="write only every K-th state (t = 0, KΔt, 2KΔt, ...); every step is still integrated")
    p.add_argument("--out", required=True, help="output file, .csv or .nc")
    p.set_defaults(func=_simulate)

    p = add_command(sub, "section", "write the Poincaré section x = kλ of one run",
                    "Integrate one run without storing it and write every crossing of x = kλ: "
                    "k, t, y, θ and direction (+1 forward, −1 backward).")
    _options(p)
    p.add_argument("--section-period", type=float, default=None,
                   help="spacing λ of the section lines (default: the wall's period)")
    p.add_argument("--out", required=True, help="output file, .csv or .nc")
    p.add_argument("--progress", action="store_true", help="show a progress bar")
    p.set_defaults(func=_section)


def _options(p) -> None:
    add_wall_options(p)
    add_robot_options(p)
    add_start_options(p)
    add_time_options(p)


def _simulate(a) -> int:
    out = check_output(a.out)
    ds = simulate(wall_from_args(a), **robot_kwargs(a), **start_kwargs(a), **time_kwargs(a), every=a.every)
    write_dataset(ds, out, TRAJECTORY_COLUMNS)
    return 0


def _section(a) -> int:
    out = check_output(a.out)
    ds = section(wall_from_args(a), **robot_kwargs(a), **start_kwargs(a), **time_kwargs(a),
                 section_period=a.section_period, progress=a.progress)
    write_dataset(ds, out, SECTION_COLUMNS)
    return 0
