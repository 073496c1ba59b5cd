"""``wallchaos swarm-study``: when is the swarm chaotic (figures, data, report)."""

from __future__ import annotations

from wallchaos.cli._common import add_command
from wallchaos.integrate.rk4 import METHODS
from wallchaos.model.params import check_positive, check_steps


def register(sub) -> None:
    p = add_command(sub, "swarm-study", "when is the swarm chaotic: exponents, maps, order parameters, report",
                    "Measures the swarm's largest Lyapunov exponent (95 % intervals over initial conditions) "
                    "against density and against a spread of Φ at Φ = π/2 (a lone robot is periodic) and 60π/64 "
                    "(a lone robot is chaotic), regime maps over Φ × density and Φ × spread (run_grid, resumable), "
                    "finite-time exponents, participation ratios and order parameters; writes figures (PNG, SVG), "
                    "their data (netCDF), GIFs and a report (swarm_study.md, swarm_study.html) under --out.")
    p.add_argument("--quick", action="store_true", help="the quick preset (about a minute idle) instead of the full one")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--t-max", type=float, default=None, help="override the preset's run length of the exponents")
    p.add_argument("--map-t-max", type=float, default=None, help="override the preset's run length of the maps")
    p.add_argument("--members", type=int, default=None, help="override the initial conditions per exponent")
    p.add_argument("--d0", type=float, default=None,
                   help="the exponents' separation, in (0, 1) (default 1e-8 with rk4, 1e-4 with events: "
                        "docs/swarm.md)")
    p.add_argument("--dt", type=float, default=None,
                   help="every run's step (default 0.1, MODEL.md's)")
    p.add_argument("--method", choices=METHODS, default="rk4",
                   help="rk4: MODEL.md's fixed step; events: every switch located, the other robots' discs included "
                        "(docs/swarm.md)")
    p.add_argument("--workers", type=int, default=None, help="run the maps on a local Dask cluster of this many workers")
    p.add_argument("--scheduler", default=None, help="run the maps on this Dask scheduler")
    p.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    p.set_defaults(func=_study)


def _study(a) -> int:
    from wallchaos.paper.swarm_study import run_study, settings_for

    over = {}
    if a.t_max is not None:
        over["t_max"] = check_positive("t_max", a.t_max)
    if a.map_t_max is not None:
        over["map_t_max"] = check_positive("map_t_max", a.map_t_max)
    # dt and d0 are checked by StudySettings itself (as is dt against the finite-time window)
    over.update({k: v for k, v in (("dt", a.dt), ("d0", a.d0)) if v is not None})
    if a.members is not None:
        over["members"] = check_steps("members", a.members)
    res = run_study(a.out, settings=settings_for(a.quick, **over), method=a.method, progress=not a.no_progress,
                    workers=a.workers, scheduler=a.scheduler)
    for k, (answer, nums) in res["verdicts"].items():
        print(f"{k}: {answer} ({nums})")
    print(f"wrote {len(res['files'])} files to {a.out} in {res['elapsed']:.0f} s")
    return 0
