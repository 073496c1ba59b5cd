"""``wallchaos lyapunov``, ``regimes``, ``bifurcation-points`` and ``basins``: the chaos measures.

Each writes its data (netCDF for .nc, a table for .csv) and a figure (PNG, SVG or PDF by
suffix; default beside the data, as .png). Both paths and every parameter are checked
before any work starts; the files are written atomically, after the computation.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from wallchaos import config
from wallchaos.io import check_output
from wallchaos.model.params import PAPER_Y0, TRANSIENT, ParameterError, check_range, check_steps, parse_phi
from wallchaos.cli._common import (add_command, add_robot_options, add_start_options, add_time_options, add_wall_options,
                                   robot_kwargs, start_kwargs, time_kwargs, wall_from_args)

FIGURE_SUFFIXES = (".png", ".svg", ".pdf")


def register(sub) -> None:
    p = add_command(sub, "lyapunov", "largest Lyapunov exponents of one run (two-trajectory method)",
                    "Largest Lyapunov exponents of one run by the two-trajectory (Benettin) method with "
                    "renormalisation: of the flow, transverse to the flow, and of the section map (per "
                    "crossing, and by the same method on the section map itself). With --vary, the exponent "
                    "for a table of initial separations d0 and renormalisation intervals instead. Writes one "
                    "row (with every interval's log-growth in netCDF) and the running estimates as a figure.")
    add_wall_options(p)
    add_robot_options(p)
    add_start_options(p)
    _run_options(p)
    _method_options(p)
    p.add_argument("--section-map-count", type=int, default=1000,
                   help="iterates of the section-map estimate (0: skip it)")
    p.add_argument("--vary", action="store_true",
                   help="tabulate the exponent for d0 in 1e-10 … 1e-6 and renorm in 0.1 … 5 instead")
    _output_options(p)
    p.set_defaults(func=_lyapunov)

    p = add_command(sub, "spectrum", "all three Lyapunov exponents from the variational equations (events)",
                    "The Lyapunov spectrum of the event-located flow: the tangent map carried through every "
                    "piece with saltation matrices at the switches (it needs --method events). The Filippov "
                    "sliding pieces are carried too (the smooth laws' ray slides and bang_bang's): where the run "
                    "slides the spectrum is (λ1, λ2, -inf), and the output says which was measured, and when no "
                    "exponent is near zero that it is not the flow's. Prints the exponents "
                    "and the measurement; --out writes them as one CSV or netCDF row.")
    add_wall_options(p)
    add_robot_options(p)
    add_start_options(p)
    _run_options(p)
    p.add_argument("--renorm", type=float, default=config.LYAP_RENORM,
                   help="time between QR re-orthonormalisations (whole steps)")
    p.add_argument("--out", default=None, help="data file, .nc or .csv (default: print only)")
    p.set_defaults(func=_spectrum)

    p = add_command(sub, "regimes", "regime map: regime, period and exponent for every Φ and initial state",
                    "For a wall and a Φ grid (Φ_k = kπ/N within [--phi-min, --phi-max]) and initial states "
                    "(0, y0, θ0): the regime of every run (fixed point, period k, quasi-periodic, chaotic, "
                    "backward, left the wall) from its section series, and its largest exponents. Writes "
                    "netCDF (everything, with the section values) or CSV (one row per run), and a figure: the "
                    "bifurcation diagram with the regimes and the exponent aligned under it.")
    _grid_command_options(p, 256, list(PAPER_Y0), "initial heights (default the paper's nine, −1 … −5)")
    p.add_argument("--period-tol", type=float, default=config.PERIOD_TOL,
                   help="period detection tolerance (y and θ, absolute)")
    p.add_argument("--max-period", type=int, default=config.MAX_PERIOD, help="longest period looked for")
    p.add_argument("--no-lyapunov", action="store_true", help="skip the exponents (about 4x faster)")
    p.add_argument("--var", choices=("y", "theta"), default="y", help="section variable of the diagram")
    _output_options(p)
    p.set_defaults(func=_regimes)

    p = add_command(sub, "bifurcation-points", "locate bifurcation points along Φ by bisection",
                    "Scan a Φ grid, then bisect every interval where the period or regime changes or a "
                    "periodic orbit jumps, down to --precision; type each point (period doubling, period "
                    "change, attractor jump, regime change), tell border collisions from what the sensor "
                    "sees on the orbit, and report period-doubling cascades with the ratios of successive "
                    "intervals (Feigenbaum's δ = 4.669). Writes the points as a table and a figure.")
    _grid_command_options(p, 128, [-2.0], "initial height(s), each followed separately")
    p.add_argument("--precision", type=float, default=1e-4, help="final bracket width in Φ (radians)")
    p.add_argument("--jump-tol", type=float, default=config.ATTRACTOR_TOL,
                   help="distance at which a periodic orbit has jumped")
    p.add_argument("--no-border", action="store_true", help="skip the border-collision analysis")
    _output_options(p)
    p.set_defaults(func=_bifurcation_points)

    p = add_command(sub, "basins", "basins of attraction over initial states (y0, θ0) for one Φ",
                    "Run a grid of initial states (0, y0, θ0) for one Φ, match the attractors they reach by "
                    "their post-transient section clouds, and write the label of every state (netCDF also "
                    "holds the attractors' clouds) and a figure of the basins beside the attractors.")
    add_wall_options(p)
    add_robot_options(p)
    g = p.add_argument_group("initial states")
    g.add_argument("--y0-min", type=float, default=-5.0, help="lowest initial height")
    g.add_argument("--y0-max", type=float, default=-1.0, help="highest initial height")
    g.add_argument("--y0-count", type=int, default=33, help="number of initial heights")
    g.add_argument("--theta0-min", default="-pi/2",
                   help="lowest initial heading, radians or a multiple of pi (negative: --theta0-min=-pi/4)")
    g.add_argument("--theta0-max", default="pi/2", help="highest initial heading")
    g.add_argument("--theta0-count", type=int, default=33, help="number of initial headings")
    _run_options(p)
    p.add_argument("--attractor-tol", type=float, default=config.ATTRACTOR_TOL, help="attractor matching tolerance")
    _output_options(p)
    p.set_defaults(func=_basins)


# --- shared options ----------------------------------------------------------------------


def _run_options(p) -> None:
    add_time_options(p, transient=TRANSIENT, transient_help="fraction of each run discarded, in [0, 1)")


def _method_options(p) -> None:
    g = p.add_argument_group("two-trajectory method")
    g.add_argument("--d0", type=float, default=None,
                   help=f"initial and renormalised separation, in (0, 1) (default {config.LYAP_D0:g}; "
                        f"{config.LYAP_EVENTS_D0:g} with --method events)")
    g.add_argument("--renorm", type=float, default=config.LYAP_RENORM,
                   help="time between renormalisations (whole RK4 steps)")


def _grid_command_options(p, default_n: int, default_y0: list, y0_help: str) -> None:
    """Wall, robot, Φ grid, initial states and run length of the Φ-grid commands."""
    add_wall_options(p)
    add_robot_options(p, phi=False)
    g = p.add_argument_group("Φ grid")
    g.add_argument("--phi-count", type=int, default=default_n, help="N of the grid Φ_k = kπ/N, k = 1..N")
    g.add_argument("--phi-min", default="0", help="smallest Φ kept (radians or a multiple of pi)")
    g.add_argument("--phi-max", default="pi", help="largest Φ kept")
    p.add_argument("--y0", type=float, nargs="+", default=default_y0, help=y0_help)
    p.add_argument("--theta0", type=float, default=0.0, help="initial heading θ0 (radians)")
    _run_options(p)


def _output_options(p) -> None:
    p.add_argument("--out", required=True, help="data file, .nc or .csv")
    p.add_argument("--figure", default=None, help="figure file, .png/.svg/.pdf (default: --out with .png)")
    p.add_argument("--progress", action="store_true", help="show a progress bar")


def _outputs(a) -> tuple[Path, Path]:
    from wallchaos.paper.figures import require_matplotlib

    require_matplotlib()  # before any work: every command draws a figure
    out = check_output(a.out)
    fig = Path(a.figure) if a.figure else out.with_suffix(".png")
    fig = check_output(fig, FIGURE_SUFFIXES)
    if fig.resolve() == out.resolve():
        raise ParameterError(f"--figure and --out are the same file: {str(out)!r}")
    return out, fig


def _phi_grid(a) -> np.ndarray:
    from wallchaos.measures.bifurcation import phi_grid

    n = check_steps("--phi-count", a.phi_count)
    lo, hi = parse_phi(a.phi_min), parse_phi(a.phi_max)
    check_range("--phi-min", lo, 0.0, math.pi, lo_open=False, hi_open=False, shown="[0, pi]")
    check_range("--phi-max", hi, lo, math.pi, lo_open=True, hi_open=False, shown=f"({lo:g}, pi]")
    grid = phi_grid(n)
    grid = grid[(grid >= lo - 1e-12) & (grid <= hi + 1e-12)]
    if grid.size < 2:
        raise ParameterError(f"the Φ grid kπ/{n} has fewer than two values in [{lo:g}, {hi:g}]")
    return grid


def _angle(name: str, text) -> float:
    """An angle in radians or as a signed multiple of π ("-pi/2", "0.25pi")."""
    t = str(text).strip()
    sign = -1.0 if t.startswith("-") else 1.0
    try:
        value = sign * parse_phi(t[1:] if t[:1] in "+-" else t)
    except ParameterError:
        raise ParameterError(f"{name} must be radians or a multiple of pi such as '-pi/2', got {text!r}") from None
    return check_range(name, value, -math.pi, math.pi, lo_open=False, hi_open=False, shown="[-pi, pi]")


def _grid_setup(a) -> tuple[Path, Path, object, dict]:
    """Outputs, wall and the keywords of a Φ-grid command, all checked before any work."""
    out, fig_path = _outputs(a)
    wall = wall_from_args(a)
    kw = dict(phi=_phi_grid(a), y0=a.y0, theta0=a.theta0, **robot_kwargs(a, phi=False), **time_kwargs(a),
              progress=a.progress)
    return out, fig_path, wall, kw


# --- handlers ----------------------------------------------------------------------------


def _lyapunov(a) -> int:
    from wallchaos.io import write_dataset, write_table
    from wallchaos.measures.lyapunov import lyapunov_exponent, lyapunov_settings, section_map_lyapunov
    from wallchaos.paper.beyond import settings_figure
    from wallchaos.paper.figures import new_figure, save_figure
    from wallchaos.plots.chaos import plot_lyapunov_history

    out, fig_path = _outputs(a)
    wall = wall_from_args(a)
    run = dict(**robot_kwargs(a), **start_kwargs(a), **time_kwargs(a))
    if a.section_map_count < 0:
        raise ParameterError(f"--section-map-count must be >= 0, got {a.section_map_count}")
    if a.vary:
        tab = lyapunov_settings(wall, d0=(1e-10, 1e-9, 1e-8, 1e-7, 1e-6), renorm=(0.1, 0.5, 1.0, 2.0, 5.0), **run)
        if out.suffix.lower() == ".nc":
            write_dataset(tab, out)
        else:
            flat = tab.stack(setting=("d0", "renorm")).reset_index("setting")
            write_dataset(flat, out, ["d0", "renorm", "lyapunov", "lyapunov_transverse", "lyapunov_map"])
        save_figure(settings_figure(tab), fig_path)
        return 0
    res = lyapunov_exponent(wall, d0=a.d0, renorm=a.renorm, history=True, **run)
    sm = None
    if a.section_map_count and isinstance(run["law"], str):  # a controller's robot has no (y, θ) map
        sm = section_map_lyapunov(wall, phi=a.phi, y0=a.y0, theta0=a.theta0, v=a.v, alpha=a.alpha, R=a.R, r=a.r,
                                  dt=a.dt, law=run["law"], n=a.section_map_count, transient=run["transient"], d0=a.d0,
                                  method=a.method)
    row = dict(phi=[parse_phi(a.phi)], x0=[a.x0], y0=[a.y0], theta0=[a.theta0], lyapunov=[res.flow],
               lyapunov_transverse=[res.transverse], lyapunov_map=[res.map],
               section_map=[sm.exponent if sm else math.nan], section_map_per_time=[sm.per_time if sm else math.nan],
               time=[res.time], intervals=[res.intervals], crossings_forward=[res.crossings_forward],
               crossings_backward=[res.crossings_backward], collapsed=[res.collapsed], d0=[res.d0],
               renorm=[res.renorm], transient=[res.transient])
    t, flow, trans = res.running()
    fig = new_figure(5, 3, layout=None)
    ax = plot_lyapunov_history(t, flow, trans, ax=fig.subplots())
    ax.set_title(f"{wall.name}, Φ = {a.phi}: λ = {res.flow:.4f}, λ⊥ = {res.transverse:.4f}", fontsize=9)
    if out.suffix.lower() == ".nc":
        import xarray as xr

        ds = xr.Dataset({k: ("run", np.asarray(v)) for k, v in row.items()})
        ds["log_growth"] = (("interval", "estimate"), res.history)
        ds = ds.assign_coords(estimate=["flow", "transverse"])
        ds.attrs.update(wall.describe())
        write_dataset(ds, out)
    else:
        write_table(row, out)
    save_figure(fig, fig_path)
    return 0


def _spectrum(a) -> int:
    from wallchaos.io import write_table
    from wallchaos.measures.spectrum import lyapunov_spectrum

    out = check_output(a.out) if a.out else None
    if a.method != "events":
        raise ParameterError(f"the spectrum is that of the event-located flow: give --method events (got {a.method})")
    if a.x0 != 0.0:
        raise ParameterError(f"the spectrum's run starts at x0 = 0, got --x0 {a.x0}")
    kw = robot_kwargs(a)
    kw.pop("method")
    res = lyapunov_spectrum(wall_from_args(a), y0=a.y0, theta0=a.theta0, renorm=a.renorm, **kw, **time_kwargs(a))
    lam = res.exponents
    print(f"lambda1 {lam[0]:.6g}  lambda2 {lam[1]:.6g}  lambda3 {lam[2]:.6g}  ({res.measurement})")
    if out is not None:
        row = dict(phi=[parse_phi(a.phi)], y0=[a.y0], theta0=[a.theta0], lambda1=[lam[0]], lambda2=[lam[1]],
                   lambda3=[lam[2]], divergence=[res.divergence], area_change=[res.area_change], time=[res.time],
                   switches=[res.switches], mismatches=[res.mismatches], sliding_time=[res.sliding_time],
                   sliding_entries=[res.sliding_entries], stepped_over=[res.stepped_over],
                   singular=[res.singular], chatters=[res.chatters], unstable=[res.unstable],
                   refined=[res.refined], has_flow_zero=[int(res.has_flow_zero)], measurement=[res.measurement])
        write_table(row, out)
    return 0


def _regimes(a) -> int:
    from wallchaos.measures.regimes import regime_map, write_regime_map
    from wallchaos.paper.beyond import regime_map_figure
    from wallchaos.paper.figures import save_figure

    out, fig_path, wall, kw = _grid_setup(a)
    ds = regime_map(wall, **kw, lyapunov=not a.no_lyapunov, period_tol=a.period_tol, max_period=a.max_period)
    fig = regime_map_figure(ds, var=a.var, title=f"{wall.name} wall")
    write_regime_map(ds, out)
    save_figure(fig, fig_path)
    return 0


def _bifurcation_points(a) -> int:
    from wallchaos.measures.bifpoints import bifurcation_points, write_bifurcation_points
    from wallchaos.paper.beyond import bifurcation_points_figure
    from wallchaos.paper.figures import save_figure

    out, fig_path, wall, kw = _grid_setup(a)
    res = bifurcation_points(wall, **kw, precision=a.precision, jump_tol=a.jump_tol, border=not a.no_border)
    fig = bifurcation_points_figure(res, f"{wall.name} wall, y0 = {a.y0[0]:g}: "
                                    + ("; ".join(c.describe() for c in res.cascades[:2])
                                       or "no period-doubling cascade"))
    write_bifurcation_points(res, out)
    save_figure(fig, fig_path)
    return 0


def _basins(a) -> int:
    from wallchaos.measures.basins import basins_of_attraction, write_basins
    from wallchaos.paper.beyond import basins_figure
    from wallchaos.paper.figures import save_figure

    out, fig_path = _outputs(a)
    wall = wall_from_args(a)
    n_y = check_steps("--y0-count", a.y0_count)
    n_t = check_steps("--theta0-count", a.theta0_count)
    if not a.y0_min <= a.y0_max:
        raise ParameterError(f"--y0-min must be <= --y0-max, got {a.y0_min:g} > {a.y0_max:g}")
    t_lo, t_hi = _angle("--theta0-min", a.theta0_min), _angle("--theta0-max", a.theta0_max)
    if not t_lo <= t_hi:
        raise ParameterError(f"--theta0-min must be <= --theta0-max, got {t_lo:g} > {t_hi:g}")
    b = basins_of_attraction(wall, phi=a.phi, y0=np.linspace(a.y0_min, a.y0_max, n_y),
                             theta0=np.linspace(t_lo, t_hi, n_t), **robot_kwargs(a, phi=False), **time_kwargs(a),
                             attractor_tol=a.attractor_tol, progress=a.progress)
    fig = basins_figure(b, f"{wall.name}, Φ = {a.phi}: basins")
    write_basins(b, out)
    save_figure(fig, fig_path)
    return 0
