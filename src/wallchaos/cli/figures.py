"""Figure subcommands: ``trajectory``, ``cobweb``, ``bifurcation``, ``poincare``, ``walls``,
``animate``, ``reproduce`` and ``redraw``.

Each writes a figure (.png, .svg or .pdf) and the data behind it (.nc, beside it unless
``--data`` says otherwise), both atomically; every input is checked before work starts.
"""

from __future__ import annotations

import math
from pathlib import Path

from wallchaos.io import check_output
from wallchaos.model.params import PAPER_Y0, T_MAX, TRANSIENT, ParameterError, check_finite, check_range
from wallchaos.cli._common import add_command, add_robot_options, add_start_options, add_time_options, add_wall_options, robot_kwargs, start_kwargs, time_kwargs, wall_from_args


def _outputs(p) -> None:
    p.add_argument("--out", required=True, help="figure file: .png, .svg or .pdf")
    p.add_argument("--data", default=None, help="where the figure's data goes (.nc; default: beside the figure)")


def _check_outputs(a) -> tuple[Path, Path]:
    from wallchaos.paper.figures import FIGURE_SUFFIXES

    fig = check_output(a.out, FIGURE_SUFFIXES)
    data = check_output(a.data if a.data else fig.with_suffix(".nc"), (".nc",))
    if data.resolve() == fig.resolve():
        raise ParameterError(f"--data and --out name the same file {str(fig)!r}")
    return fig, data


def _save(ds, figure, a, caption, **options) -> int:
    from wallchaos.paper import figures

    fig, data = _check_outputs(a)
    figures.require_matplotlib()
    figures.save(ds, figure, [fig], data_path=data, caption=caption, **options)
    return 0


def _one_run_command(sub, name, help_text, description, transient_help: str | None = None):
    """A subcommand about one run: the wall, the robot, the start and the run length (and, with
    ``transient_help``, a ``--transient`` fraction, default 0: the whole run)."""
    p = add_command(sub, name, help_text, description)
    add_wall_options(p)
    add_robot_options(p)
    add_start_options(p)
    if transient_help:
        add_time_options(p, transient=0.0, transient_help=transient_help)
    else:
        add_time_options(p)
    return p


def _y0_list(p, help_text):
    p.add_argument("--y0", type=float, nargs="+", default=list(PAPER_Y0), metavar="Y0",
                   help=help_text + " (default the paper's −1.0, −1.5, …, −5.0)")


def register(sub) -> None:
    from wallchaos.measures.bifurcation import DIRECTIONS, VALUES
    from wallchaos.plots import TRAJECTORY_KINDS

    p = _one_run_command(sub, "trajectory", "draw a path: x–y, x–θ and y–θ with x mod λ",
                         "Integrate one run and draw it as the paper does (one point per RK4 step, x taken mod λ).",
                         "fraction of the run drawn in grey as transient")
    p.add_argument("--kind", choices=[*TRAJECTORY_KINDS, "all"], default="all",
                   help="which plane to draw (all: x–y, x–θ and y–θ side by side)")
    p.add_argument("--no-mod", action="store_true", help="draw x itself, not x mod λ")
    _outputs(p)
    p.set_defaults(func=_trajectory)

    p = _one_run_command(sub, "cobweb", "draw the cobweb (Verhulst) diagram of one run's section values",
                         "The return map u_{n+1} against u_n of one run's section values, the diagonal and the "
                         "staircase; u = y (or θ), or log(y + c) with --log-shift c (the paper uses 2.65 on "
                         "the sawtooth).", "fraction of the values discarded first")
    p.add_argument("--value", choices=VALUES, default="y", help="section coordinate")
    p.add_argument("--log-shift", type=float, default=None,
                   help="draw log(value + c); every value must exceed −c (else the command fails, naming it)")
    p.add_argument("--direction", choices=DIRECTIONS, default="forward", help="which crossings form the sequence")
    _outputs(p)
    p.set_defaults(func=_cobweb)

    p = add_command(sub, "bifurcation", "draw a bifurcation diagram: section values against Φ",
                    "For each Φ of a grid and each initial state (0, y0, 0), integrate for T and keep the section "
                    "values after the transient (MODEL.md's protocol), drawn as per-column density or coloured by "
                    "initial state; runs that drive backwards are counted in a panel below.")
    add_wall_options(p)
    add_robot_options(p, phi=False)
    p.add_argument("--value", choices=VALUES, default="y", help="section coordinate drawn")
    p.add_argument("--phi-count", type=int, default=512, help="number of Φ values")
    p.add_argument("--phi-min", default=None, help="least Φ (default π/N; with --phi-max: evenly spaced values)")
    p.add_argument("--phi-max", default=None, help="largest Φ (default π)")
    _y0_list(p, "initial heights")
    p.add_argument("--x0", type=float, default=0.0, help="initial x")
    p.add_argument("--theta0", type=float, default=0.0, help="initial heading (radians)")
    p.add_argument("--t-max", type=float, default=T_MAX, help="run time T of every run")
    p.add_argument("--transient", type=float, default=TRANSIENT, help="fraction of each run's section values discarded")
    p.add_argument("--direction", choices=DIRECTIONS, default="forward", help="which crossings are drawn")
    p.add_argument("--color-by-y0", action="store_true", help="colour points by initial state instead of density")
    p.add_argument("--progress", action="store_true", help="show a progress bar")
    _outputs(p)
    p.set_defaults(func=_bifurcation)

    p = add_command(sub, "poincare", "draw the Poincaré plot: y against θ at x = kλ",
                    "Section values (y, θ) of runs from several initial states, one panel per Φ.")
    add_wall_options(p)
    add_robot_options(p, phi=False)
    p.add_argument("--phi", nargs="+", required=True,
                   help="one or more Φ (radians or multiples of π), one panel each")
    _y0_list(p, "initial heights")
    p.add_argument("--t-max", type=float, default=T_MAX, help="run time T")
    p.add_argument("--transient", type=float, default=TRANSIENT, help="fraction of the section values discarded")
    _outputs(p)
    p.set_defaults(func=_poincare)

    p = add_command(sub, "walls", "draw walls (the paper's first figure)", "Built-in walls over a few periods.")
    p.add_argument("--walls", nargs="+", default=["sine", "square", "triangle", "sawtooth"], help="built-in walls")
    p.add_argument("--periods", type=float, default=2.0, help="wavelengths drawn")
    p.add_argument("--amplitude", type=float, default=1.0, help="amplitude A")
    p.add_argument("--wavelength", type=float, default=10.0, help="wavelength λ")
    _outputs(p)
    p.set_defaults(func=_walls)

    p = _one_run_command(sub, "animate", "animate the robot driving (GIF, or MP4 with ffmpeg)",
                         "Draw the wall, the path, the robot, its field-of-view sector and the sensed point frame by "
                         "frame. GIF needs only Pillow; MP4 needs ffmpeg on PATH.")
    p.add_argument("--fps", type=float, default=20.0, help="frames per second")
    p.add_argument("--stride", type=int, default=5, help="draw every stride-th RK4 state")
    p.add_argument("--trail", type=int, default=400, help="states of path drawn behind the robot")
    p.add_argument("--dpi", type=int, default=80, help="resolution")
    p.add_argument("--out", required=True, help="animation file: .gif or .mp4")
    p.add_argument("--data", default=None, help="where the run's data goes (.nc; default: beside the animation)")
    p.add_argument("--swarm", default=None, metavar="FILE.nc",
                   help="animate a swarm result (from wallchaos swarm) instead of one run; --phi is then not needed")
    next(act for act in p._actions if act.dest == "phi").required = False  # checked in _animate instead
    p.set_defaults(func=_animate)

    p = add_command(sub, "reproduce", "reproduce every figure of the paper, with data and a report",
                    "Every figure of MODEL.md's 'What the paper shows' plus the x–θ, y–θ and 3-D views, as PNG "
                    "and SVG with their data (netCDF), and report.md / report.html setting the paper's claims beside "
                    "this project's measurements. Full fidelity takes minutes; --quick under one.")
    p.add_argument("--out", default="wallchaos-output", help="output folder (created if missing)")
    p.add_argument("--quick", action="store_true", help="coarse but complete: 64 Φ values, T = 1000")
    p.add_argument("--no-beyond", action="store_true", help="leave out the 'beyond the paper' chaos section")
    p.add_argument("--no-flow", action="store_true",
                   help="leave out the 'Does it survive Δt → 0?' section (both integration methods at four Δt)")
    p.add_argument("--quiet", action="store_true", help="no progress output")
    p.set_defaults(func=_reproduce)

    p = add_command(sub, "redraw", "redraw a figure from the data saved beside it",
                    "Rebuild a figure from the netCDF file written with it (by reproduce or a figure command), "
                    "without rerunning anything.")
    p.add_argument("data", help="the figure's data file (.nc)")
    p.add_argument("--out", nargs="+", default=None,
                   help="figure files to write (default: the data file's name with .png and .svg)")
    p.set_defaults(func=_redraw)


def _transient(a) -> float:
    return check_range("--transient", a.transient, 0.0, 1.0, lo_open=False, hi_open=True)


def _trajectory(a) -> int:
    from wallchaos import measures as analysis
    from wallchaos.paper import figures

    _check_outputs(a)
    ds = analysis.trajectory(wall_from_args(a), **robot_kwargs(a), **start_kwargs(a), **time_kwargs(a))
    kinds = list(("xy", "x_theta", "y_theta") if a.kind == "all" else (a.kind,))
    return _save(ds, "trajectory", a, figures.describe_run(ds.attrs) + ("; x mod λ" if not a.no_mod else ""),
                 kinds=kinds, mod=not a.no_mod)


def _cobweb(a) -> int:
    from wallchaos import measures as analysis
    from wallchaos.paper import figures

    _check_outputs(a)
    if a.log_shift is not None:
        check_finite("log_shift", a.log_shift)
    ds = analysis.cobweb(wall_from_args(a), **robot_kwargs(a), **start_kwargs(a), **time_kwargs(a),
                         value=a.value, log_shift=a.log_shift, direction=a.direction)
    shift = "" if a.log_shift is None else f"; u = log({a.value} + {a.log_shift:g})"
    return _save(ds, "cobweb", a, figures.describe_run(ds.attrs) + f"; {a.direction} crossings{shift}")


def _bifurcation(a) -> int:
    from wallchaos import measures as analysis
    from wallchaos.paper import figures

    _check_outputs(a)
    _transient(a)
    phis = analysis.phi_grid(a.phi_count, a.phi_min, a.phi_max)
    ds = analysis.bifurcation(wall_from_args(a), value=a.value, phi=phis, y0=a.y0, x0=a.x0, theta0=a.theta0,
                              t_max=a.t_max, transient=a.transient, direction=a.direction,
                              **robot_kwargs(a, phi=False), progress=a.progress)
    cap = (f"{figures.describe_run(ds.attrs)}; {phis.size} Φ values from {phis[0] / math.pi:.4g}π to "
           f"{phis[-1] / math.pi:.4g}π; y0 = {', '.join(f'{y:g}' for y in a.y0)}; {a.direction} crossings")
    return _save(ds, "bifurcation", a, cap, color_by_y0=a.color_by_y0)


def _poincare(a) -> int:
    from wallchaos import measures as analysis
    from wallchaos.paper import figures

    _check_outputs(a)
    _transient(a)
    ds = analysis.poincare(wall_from_args(a), phi=a.phi, y0=a.y0, t_max=a.t_max, transient=a.transient,
                           **robot_kwargs(a, phi=False))
    return _save(ds, "poincare", a, figures.describe_run(ds.attrs, skip=("phi",))
                 + f"; y0 = {', '.join(f'{y:g}' for y in a.y0)}")


def _walls(a) -> int:
    from wallchaos import measures as analysis

    _check_outputs(a)
    ds = analysis.wall_profiles(a.walls, periods=a.periods, amplitude=a.amplitude, wavelength=a.wavelength)
    return _save(ds, "walls", a, f"{', '.join(a.walls)} walls, A = {a.amplitude:g}, λ = {a.wavelength:g}")


def _animate(a) -> int:
    if a.swarm:
        from wallchaos.cli.swarm import animate_swarm

        return animate_swarm(a)
    if a.phi is None:
        raise ParameterError("--phi is required (or --swarm FILE.nc)")
    from wallchaos import measures as analysis
    from wallchaos.plots.animation import check_animation_path, write_animation
    from wallchaos.io import write_dataset

    out = check_animation_path(a.out)
    data = check_output(a.data if a.data else out.with_suffix(".nc"), (".nc",))
    ds = analysis.trajectory(wall_from_args(a), **robot_kwargs(a), **start_kwargs(a), **time_kwargs(a))
    write_animation(ds, out, fps=a.fps, stride=a.stride, trail=a.trail, dpi=a.dpi)
    write_dataset(ds, data)
    return 0


def _reproduce(a) -> int:
    from wallchaos.paper.reproduce import reproduce

    res = reproduce(a.out, quick=a.quick, progress=not a.quiet, beyond=not a.no_beyond, flow=not a.no_flow)
    if not a.quiet:
        counts = {}
        for c in res["claims"]:
            counts[c.verdict] = counts.get(c.verdict, 0) + 1
        print(f"wrote {len(res['figures'])} figures with their data and {res['report']} "
              f"({', '.join(f'{n} {v}' for v, n in counts.items())}) in {res['seconds']:.0f} s")
    return 0


def _redraw(a) -> int:
    from wallchaos.paper import figures

    data = Path(a.data)
    outs = a.out or [str(data.with_suffix(".png")), str(data.with_suffix(".svg"))]
    for o in outs:
        check_output(o, figures.FIGURE_SUFFIXES)
    figures.redraw(data, outs)
    return 0
