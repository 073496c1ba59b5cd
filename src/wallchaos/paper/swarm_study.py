"""When is the swarm chaotic: the study behind ``wallchaos swarm-study`` (issue 12).

Four questions, each answered by a stated rule on measured numbers (``RULES``):

1. Does interaction make robots chaotic where a lone robot is periodic (square, Φ = π/2)?
2. Does it calm robots that are chaotic alone (square, Φ = 60π/64)?
3. From what density does the swarm's exponent differ from the lone robot's?
4. What do heterogeneous swarms (a spread of Φ across the robots) do?

The numbers: at both Φ, the swarm's exponent with its 95 % interval over ``members``
initial conditions for n = 1 … robots on a ring of ``periods`` periods (density n/periods),
against the lone robot's over as many initial conditions (the n = 1 swarm, which is the
single robot bit for bit); the same for spreads of Φ at the study's density; regime maps
over Φ × density and Φ × spread through the sweep machinery (:func:`wallchaos.measures.swarm.swarm_map`,
resumable in ``out/maps``); finite-time exponents, participation ratios and order
parameters. Everything is written under ``out``: figures (PNG and SVG), their data
(netCDF), GIFs of a representative swarm per regime, ``swarm_study.md`` and a
self-contained ``swarm_study.html``.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import numpy as np
import xarray as xr

from wallchaos import config
from wallchaos.integrate.rk4 import METHODS
from wallchaos.io import atomic_path, write_dataset
from wallchaos.measures.swarm import swarm_map
from wallchaos.model.params import DEFAULTS, ParameterError, check_positive, check_range, check_steps
from wallchaos.paper.figures import new_figure, require_matplotlib, save_figure
from wallchaos.paper.report import markdown_to_html
from wallchaos.plots.swarm import write_swarm_animation
from wallchaos.plots.swarm_chaos import (plot_exponent_scan, plot_finite_time, plot_order_series, plot_share,
                                         plot_swarm_map)
from wallchaos.swarm import swarm
from wallchaos.swarm.lyapunov import confidence_interval, default_d0, finite_time, swarm_lyapunov
from wallchaos.swarm.order import order_parameters

__all__ = ["StudySettings", "QUICK", "FULL", "run_study", "RULES", "PHI_PERIODIC", "PHI_CHAOTIC"]

PHI_PERIODIC = math.pi / 2
PHI_CHAOTIC = 60 * math.pi / 64
_CASES = (("pi/2", PHI_PERIODIC), ("60pi/64", PHI_CHAOTIC))

#: The verdict rules, as printed in the report.
RULES = {
    "chaotic": f"an exponent is chaotic when the lower end of its 95 % interval exceeds LYAP_ZERO = "
               f"{config.LYAP_ZERO:g} per unit time, regular when the upper end is below it, else undecided",
    "differs": "two exponents differ when their 95 % intervals are disjoint",
    "q1": "yes when the lone robot is regular and the swarm chaotic at some density (the first such density is given)",
    "q2": "calmed when the swarm's interval lies wholly below the lone robot's at some density, "
          "made more chaotic when wholly above, else no effect",
    "q3": "the least density at which the swarm's interval and the lone robot's are disjoint",
    "q4": "a spread changes the swarm when its interval and the homogeneous swarm's (spread 0) are disjoint",
}


@dataclass(frozen=True)
class StudySettings:
    """The study's sizes (see :data:`QUICK` and :data:`FULL`); ``dt`` is every run's step."""

    t_max: float
    members: int
    n: tuple
    periods: int
    spreads: tuple          #: spreads of Φ, in units of π
    map_phi: int            #: Φ values of the maps
    map_n: tuple
    map_t_max: float
    map_members: int
    window: float           #: finite-time exponents' window
    anim_t: float           #: animation length
    seed: int = 0
    dt: float = DEFAULTS["dt"]  #: every run's step (the exponents, the maps, the order parameters, the GIFs)
    d0: float | None = None     #: the exponents' separation (None: the method's, swarm.lyapunov.default_d0)

    def __post_init__(self):
        for k in ("t_max", "map_t_max", "window", "anim_t", "dt"):
            check_positive(k, getattr(self, k))
        for k in ("members", "periods", "map_phi", "map_members"):
            check_steps(k, getattr(self, k))
        for k in ("n", "map_n"):
            for q in getattr(self, k):
                check_steps(k, q)
        if self.d0 is not None:
            check_range("d0", self.d0, 0.0, 1.0, lo_open=True, hi_open=True)
        if self.dt >= self.window:
            raise ParameterError(f"dt must be below the finite-time window {self.window:g}, got {self.dt:g}")


QUICK = StudySettings(t_max=300.0, members=32, n=(1, 2, 4, 8, 16), periods=4, spreads=(0.0, 0.1, 0.3), map_phi=8,
                      map_n=(1, 4, 16), map_t_max=200.0, map_members=1, window=20.0, anim_t=40.0)
FULL = StudySettings(t_max=2000.0, members=32, n=(1, 2, 4, 8, 16, 32), periods=4, spreads=(0.0, 0.05, 0.1, 0.2, 0.4),
                     map_phi=24, map_n=(1, 2, 4, 8, 16, 32), map_t_max=1000.0, map_members=2, window=50.0,
                     anim_t=80.0)


#: The smallest d0 at which docs/swarm.md found the events exponent of the dense swarm the
#: same at every Δt from 0.1 down (the report warns below it: 1e-8 is kicked apart).
_EVENTS_D0_TRUSTED = 1e-5


def _verdict(lo: float, hi: float) -> str:
    if lo > config.LYAP_ZERO:
        return "chaotic"
    if hi < config.LYAP_ZERO:
        return "regular"
    return "undecided"


def _ensemble(s: StudySettings, phi: float, n: int, spread: float = 0.0, method: str = "rk4"):
    kw = dict(n=n, periods=s.periods, phi=phi, dt=s.dt, d0=s.d0, t_max=s.t_max, placement="random", seed=s.seed,
              members=s.members, method=method)
    if spread > 0:
        rng = np.random.default_rng([s.seed, 1])
        kw["phi"] = list(np.clip(phi + spread * math.pi * (rng.random(n) - 0.5), 1e-9, math.pi))
    return swarm_lyapunov("square", **kw)


def _scan(s: StudySettings, bar, method: str = "rk4") -> xr.Dataset:
    """Exponent intervals against n (and spread at the largest n), at both Φ; finite-time samples."""
    rows = {k: np.full((2, len(s.n)), np.nan) for k in ("mean", "low", "high", "participation")}
    srows = {k: np.full((2, len(s.spreads)), np.nan) for k in ("mean", "low", "high")}
    n_big = max(s.n)
    extra = {}
    for a, (name, phi) in enumerate(_CASES):
        for b, n in enumerate(s.n):
            ds = _ensemble(s, phi, n, method=method)
            if "unlocated_switches" in ds:
                for k in ("switches", "unlocated_switches"):
                    rows.setdefault(k, np.zeros((2, len(s.n))))[a, b] = float(ds[k].sum())
            m, lo, hi = confidence_interval(ds["lyapunov"].values)
            rows["mean"][a, b], rows["low"][a, b], rows["high"][a, b] = m, lo, hi
            rows["participation"][a, b] = float(ds["participation"].mean()) / n
            if n in (1, n_big):
                tag = "lone" if n == 1 else "swarm"
                extra[f"finite_time_{tag}_{a}"] = (("sample",), finite_time(ds, s.window).values.ravel())
                if n == n_big:
                    extra[f"share_{a}"] = (("robot",), ds["share"].values[0])
            bar.update()
        for b, sp in enumerate(s.spreads):
            if sp > 0:
                vals = confidence_interval(_ensemble(s, phi, n_big, sp, method)["lyapunov"].values)
            else:  # the homogeneous swarm is the density scan's largest
                vals = tuple(rows[k][a, s.n.index(n_big)] for k in ("mean", "low", "high"))
            srows["mean"][a, b], srows["low"][a, b], srows["high"][a, b] = vals
            bar.update()
    counts = ("participation", "switches", "unlocated_switches")
    data = {f"swarm_lyapunov_{k}": (("phi", "n"), v) for k, v in rows.items() if k not in counts}
    data.update({k: (("phi", "n"), rows[k]) for k in counts if k in rows})
    data.update({f"spread_lyapunov_{k}": (("phi", "spread"), v) for k, v in srows.items()})
    out = xr.Dataset(data, coords={"phi": [p for _, p in _CASES], "n": list(s.n), "spread": list(s.spreads)})
    out = out.assign_coords(density=("n", np.asarray(s.n, float) / s.periods))
    ft = {}
    for k, (dims, v) in extra.items():
        ft[k] = xr.DataArray(v, dims=(f"{k}_i",))
    for k, v in ft.items():
        out[k] = v
    out.attrs.update(asdict(s) | {"n": list(s.n), "spreads": list(s.spreads), "map_n": list(s.map_n),
                                  "d0": default_d0(method) if s.d0 is None else s.d0})
    out.attrs = {k: (json.dumps(v) if isinstance(v, (list, tuple)) else v) for k, v in out.attrs.items()}
    out["spread"].attrs["units"] = "pi rad"
    return out


def _answers(scan: xr.Dataset, s: StudySettings) -> dict:
    """The four verdicts, by RULES, from the scan."""
    dens = scan["density"].values
    res = {}
    lone = [(float(scan.swarm_lyapunov_mean[a, 0]), float(scan.swarm_lyapunov_low[a, 0]),
             float(scan.swarm_lyapunov_high[a, 0])) for a in range(2)]
    first = [None, None]
    for a in range(2):
        for b in range(1, len(s.n)):
            lo, hi = float(scan.swarm_lyapunov_low[a, b]), float(scan.swarm_lyapunov_high[a, b])
            if first[a] is None and (lo > lone[a][2] or hi < lone[a][1]):
                first[a] = float(dens[b])
    # Q1
    lone_v = _verdict(lone[0][1], lone[0][2])
    chaotic_at = [float(dens[b]) for b in range(1, len(s.n))
                  if _verdict(float(scan.swarm_lyapunov_low[0, b]), float(scan.swarm_lyapunov_high[0, b])) == "chaotic"]
    res["q1"] = ("yes" if lone_v == "regular" and chaotic_at else "no",
                 f"lone robot at Φ = π/2: λ = {lone[0][0]:.4f} [{lone[0][1]:.4f}, {lone[0][2]:.4f}] ({lone_v}); "
                 + (f"the swarm is chaotic from density {chaotic_at[0]:g} robots per period"
                    if chaotic_at else "the swarm is not chaotic at any density tried"))
    # Q2
    above = [float(dens[b]) for b in range(1, len(s.n)) if float(scan.swarm_lyapunov_low[1, b]) > lone[1][2]]
    below = [float(dens[b]) for b in range(1, len(s.n)) if float(scan.swarm_lyapunov_high[1, b]) < lone[1][1]]
    verdict = "calmed" if below and not above else ("more chaotic" if above and not below else
                                                   ("both" if above else "no effect"))
    res["q2"] = (verdict, f"lone robot at Φ = 60π/64: λ = {lone[1][0]:.4f} [{lone[1][1]:.4f}, {lone[1][2]:.4f}]; "
                          f"swarm wholly above at densities {above or 'none'}, wholly below at {below or 'none'}")
    # Q3
    res["q3"] = ("; ".join(f"{nm}: {'density ' + format(first[a], 'g') if first[a] is not None else 'none tried'}"
                           for a, (nm, _) in enumerate(_CASES)),
                 "densities tried: " + ", ".join(f"{d:g}" for d in dens[1:]))
    # Q4
    parts = []
    for a, (nm, _) in enumerate(_CASES):
        lo0, hi0 = float(scan.spread_lyapunov_low[a, 0]), float(scan.spread_lyapunov_high[a, 0])
        ch = [f"{sp:g}π ({'higher' if float(scan.spread_lyapunov_low[a, b]) > hi0 else 'lower'})"
              for b, sp in enumerate(s.spreads[1:], start=1)
              if float(scan.spread_lyapunov_low[a, b]) > hi0 or float(scan.spread_lyapunov_high[a, b]) < lo0]
        parts.append(f"{nm}: changed by spreads {', '.join(ch) if ch else 'none'}")
    res["q4"] = ("; ".join(parts), f"at density {max(s.n) / s.periods:g} (n = {max(s.n)})")
    return res


def _pair(out, saved, stem: str, draw):
    """A figure of two panels, one per Φ of the study: ``draw(ax, a, name)`` fills panel a."""
    fig = new_figure(10, 4)
    for a, (ax, (name, _)) in enumerate(zip(fig.subplots(1, 2), _CASES)):
        draw(ax, a, name)
    _save(fig, out, stem, saved)


def _fig_scan(scan, out, saved):
    def draw(ax, a, name):
        d = scan["density"].values[1:]
        lone = tuple(float(scan[f"swarm_lyapunov_{k}"][a, 0]) for k in ("mean", "low", "high"))
        plot_exponent_scan(d, scan.swarm_lyapunov_mean.values[a, 1:], scan.swarm_lyapunov_low.values[a, 1:],
                           scan.swarm_lyapunov_high.values[a, 1:], ax=ax, lone=lone, label=f"swarm, Φ = {name}",
                           xlabel="robots per period")
        ax.set_xscale("log", base=2)
        ax.set_title(f"square wall, Φ = {name}")

    _pair(out, saved, "exponent_density", draw)


def _fig_spread(scan, s, out, saved):
    def draw(ax, a, name):
        plot_exponent_scan(scan["spread"].values, scan.spread_lyapunov_mean.values[a],
                           scan.spread_lyapunov_low.values[a], scan.spread_lyapunov_high.values[a], ax=ax,
                           label=f"swarm of {max(s.n)}", xlabel="spread of Φ across the robots (units of π)")
        ax.set_title(f"Φ = {name} ± spread/2, density {max(s.n) / s.periods:g}")

    _pair(out, saved, "exponent_spread", draw)


def _fig_finite(scan, out, saved):
    def draw(ax, a, name):
        plot_finite_time({"lone robot": scan[f"finite_time_lone_{a}"].values,
                          "swarm": scan[f"finite_time_swarm_{a}"].values}, ax=ax)
        ax.set_title(f"finite-time exponents, Φ = {name}, window {scan.attrs['window']:g}")

    _pair(out, saved, "finite_time", draw)


def _fig_participation(scan, out, saved):
    fig = new_figure(10, 4)
    axs = fig.subplots(1, 2)
    for a, (name, _) in enumerate(_CASES):
        axs[0].plot(scan["density"].values, scan.participation.values[a], "o-", label=f"Φ = {name}")
        plot_share(scan[f"share_{a}"].values, ax=axs[1], label=f"Φ = {name}", offset=0.4 * a - 0.2, width=0.4,
                   even=a == 0)
    axs[0].set_xscale("log", base=2)
    axs[0].set_xlabel("robots per period")
    axs[0].set_ylabel("participation ratio / n")
    axs[0].set_ylim(0, 1.05)
    axs[0].legend(fontsize=8)
    axs[1].set_title("who carries the separation (member 0, largest swarm)")
    _save(fig, out, "participation", saved)


def _fig_maps(m_n, m_s, out, saved):
    vmax = float(np.nanmax([np.nanmax(m_n.swarm_lyapunov.values), np.nanmax(m_s.swarm_lyapunov.values), 0.05]))
    fig = new_figure(11, 7.5)
    axs = fig.subplots(2, 2)
    phi = m_n["phi"].values
    plot_swarm_map(phi, m_n["density"].values, m_n.swarm_lyapunov.isel(spread=0).values, ax=axs[0, 0], vmin=0,
                   vmax=vmax)
    axs[0, 0].set_title("swarm exponent over Φ × density")
    diff = m_n.swarm_lyapunov.isel(spread=0).values - m_n.lyapunov.isel(spread=0).values
    lim = float(np.nanmax(np.abs(diff))) or 1.0
    plot_swarm_map(phi, m_n["density"].values, diff, ax=axs[0, 1], cmap="RdBu_r", vmin=-lim, vmax=lim,
                   colorbar_label="swarm − lone exponent (1/time)")
    axs[0, 1].set_title("swarm minus lone robot")
    plot_swarm_map(phi, m_s["spread"].values, m_s.swarm_lyapunov.isel(n=0).values, ax=axs[1, 0], vmin=0, vmax=vmax,
                   ylabel="spread of Φ (units of π)")
    axs[1, 0].set_title(f"swarm exponent over Φ × spread (n = {int(m_s['n'][0])})")
    axs[1, 1].plot(phi / np.pi, m_n.lyapunov.isel(spread=0, n=0).values, "k-", label="lone robot")
    for j in range(m_n.sizes["n"]):
        axs[1, 1].plot(phi / np.pi, m_n.clusters.isel(spread=0, n=j).values / int(m_n["n"][j]), ".-",
                       label=f"platoons / n, n = {int(m_n['n'][j])}")
    axs[1, 1].set_xlabel("Φ / π")
    axs[1, 1].legend(fontsize=7)
    axs[1, 1].set_title("lone exponent and platoons per robot")
    _save(fig, out, "regime_maps", saved)


def _fig_order(runs: dict, out, saved):
    fig = new_figure(10, 6)
    axs = fig.subplots(len(runs), 1, sharex=True)
    for ax, (name, op) in zip(np.atleast_1d(axs), runs.items()):
        n = op.attrs["n_robots"]
        plot_order_series(op["t"].values, {"platoons / n": op.clusters.values / n,
                                           "largest platoon / n": op.largest_cluster.values / n,
                                           "readings from robots": op.robot_readings.values,
                                           "polarisation": op.polarisation.values,
                                           "moving backwards": op.backwards.values,
                                           "overlapping": op.overlapping.values}, ax=ax)
        ax.set_title(f"order parameters, {name}")
        ax.set_ylim(-0.02, 1.02)
    _save(fig, out, "order_parameters", saved)


def _save(fig, out: Path, stem: str, saved: dict):
    for ext in (".png", ".svg"):
        save_figure(fig, out / f"{stem}{ext}")
    saved[stem] = out / f"{stem}.png"


def run_study(out, *, settings: StudySettings = QUICK, method: str = "rk4", progress: bool = True, store=None,
              scheduler=None, workers=None) -> dict:
    """Run the study into folder ``out``; returns {"verdicts", "elapsed", "files"}.

    ``method`` integrates every swarm and lone robot of the study: "rk4" (MODEL.md's fixed
    step) or "events" (every switch located, the discs included; docs/swarm.md)."""
    require_matplotlib()
    import markdown  # noqa: F401  (fail before the work when the HTML cannot be written)

    if method not in METHODS:
        raise ParameterError(f"method must be one of {', '.join(METHODS)}, got {method!r}")
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ParameterError(f"--out must be a folder, got the file {str(out)!r}")
    out.mkdir(parents=True, exist_ok=True)
    s = settings
    t0 = time.perf_counter()
    from tqdm.auto import tqdm

    steps = 2 * (len(s.n) + len(s.spreads)) + 2 + 5
    bar = tqdm(total=steps, desc="swarm study", unit="part", disable=not progress)
    scan = _scan(s, bar, method)
    write_dataset(scan, out / "exponent_scan.nc")
    phis = np.linspace(0.25, 1.0, s.map_phi) * math.pi
    maps = Path(store) if store is not None else out / "maps"
    m_n = swarm_map("square", phi=phis, n=s.map_n, periods=s.periods, members=s.map_members, seed=s.seed,
                    dt=s.dt, d0=s.d0, t_max=s.map_t_max, method=method, store=maps / "density", scheduler=scheduler,
                    workers=workers)
    bar.update()
    m_s = swarm_map("square", phi=phis, n=(max(s.n),), spread=[q * math.pi for q in s.spreads], periods=s.periods,
                    members=s.map_members, seed=s.seed, dt=s.dt, d0=s.d0, t_max=s.map_t_max, method=method,
                    store=maps / "spread", scheduler=scheduler, workers=workers)
    m_s = m_s.assign_coords(spread=m_s["spread"].values / math.pi)
    bar.update()
    write_dataset(m_n, out / "map_density.nc")
    write_dataset(m_s, out / "map_spread.nc")
    # representative swarms: the largest swarm at each Φ, order parameters and an animation
    # (recorded at the same times whatever the step: SWARM_STUDY_EVERY and 5 steps are at the default Δt)
    scale = DEFAULTS["dt"] / s.dt
    ops = {}
    for name, phi in _CASES:
        run = swarm("square", n=max(s.n), periods=s.periods, phi=phi, dt=s.dt, t_max=s.t_max,
                    placement="random", seed=s.seed, every=max(1, round(config.SWARM_STUDY_EVERY * scale)),
                    method=method)
        ops[f"Φ = {name}, n = {max(s.n)}"] = order_parameters(run)
        anim = swarm("square", n=max(s.n), periods=s.periods, phi=phi, dt=s.dt, t_max=s.anim_t,
                     placement="random", seed=s.seed, every=max(1, round(5 * scale)), method=method)
        write_swarm_animation(anim, out / f"swarm_{name.replace('/', '_')}.gif", fps=12, dpi=60)
        bar.update()
    for k, op in ops.items():
        write_dataset(op, out / f"order_{'periodic' if 'pi/2' in k else 'chaotic'}.nc")
    saved = {}
    _fig_scan(scan, out, saved)
    _fig_spread(scan, s, out, saved)
    _fig_finite(scan, out, saved)
    _fig_participation(scan, out, saved)
    _fig_maps(m_n, m_s, out, saved)
    _fig_order(ops, out, saved)
    bar.update()
    verdicts = _answers(scan, s)
    elapsed = time.perf_counter() - t0
    _report(out, s, scan, ops, verdicts, saved, elapsed, method)
    bar.update()
    bar.close()
    return {"verdicts": verdicts, "elapsed": elapsed, "files": sorted(p.name for p in out.iterdir())}


def _report(out, s, scan, ops, verdicts, saved, elapsed, method="rk4"):
    from wallchaos._version import __version__

    how = ("RK4, fixed step (MODEL.md)" if method == "rk4" else
           "event-located RK4 (every switch located, the other robots' discs included)")
    L = ["# When is the swarm chaotic", "",
         f"wallchaos {__version__}; square wall; robots of radius {config.SWARM_RADIUS:g} on a ring of "
         f"{s.periods} periods (density = robots per period); run length {s.t_max:g} (first 30 % discarded); "
         f"{s.members} initial conditions per exponent (random placements, seed {s.seed}); "
         f"integration: {how}, Δt = {s.dt:g}; exponents from a separation d0 = {float(scan.attrs['d0']):g}; "
         f"{elapsed:.0f} s.", ""]
    if "unlocated_switches" in scan:
        L += [f"The exponents' reference runs located {int(scan.switches.sum()):d} switches; "
              f"{int(scan.unlocated_switches.sum()):d} more were stepped over unlocated."]
        d0 = float(scan.attrs["d0"])
        if d0 < _EVENTS_D0_TRUSTED:
            L[-1] += (f" With d0 = {d0:g} the events exponent is not to be trusted at Δt ≳ 0.01: the event steps' "
                      "errors that are not smooth in the state (graded pieces beside a disc's tangency, switches "
                      "stepped over) kick the two trajectories apart (the dense swarm at π/2: 1.05 at Δt = 0.1 "
                      "with d0 = 1e-8 against 0.27–0.28 with 1e-4 at every Δt; docs/swarm.md, *How far apart the "
                      "two trajectories start*); leave --d0 to its default (1e-4 with events).")
        L.append("")
    L += ["## Rules", ""]
    L += [f"- **{k}**: {v}" for k, v in RULES.items()]
    L += ["", "## Answers", "", "| question | answer | numbers |", "|---|---|---|"]
    qs = {"q1": "Does interaction make robots chaotic where a lone robot is periodic (Φ = π/2)?",
          "q2": "Does it calm robots that are chaotic alone (Φ = 60π/64)?",
          "q3": "From what density does the swarm's exponent differ from the lone robot's?",
          "q4": "What do heterogeneous swarms (a spread of Φ) do?"}
    for k, q in qs.items():
        a, nums = verdicts[k]
        L.append(f"| {q} | **{a}** | {nums} |")
    L += ["", "## Exponents against density", "", "| Φ | robots per period | λ (mean) | 95 % interval | verdict "
                                                  "| participation / n |", "|---|---|---|---|---|---|"]
    for a, (name, _) in enumerate(_CASES):
        for b, n in enumerate(s.n):
            lo, hi = float(scan.swarm_lyapunov_low[a, b]), float(scan.swarm_lyapunov_high[a, b])
            L.append(f"| {name} | {n / s.periods:g}{' (lone)' if n == 1 else ''} | "
                     f"{float(scan.swarm_lyapunov_mean[a, b]):.4f} | [{lo:.4f}, {hi:.4f}] | {_verdict(lo, hi)} | "
                     f"{float(scan.participation[a, b]):.2f} |")
    L += ["", f"![exponent against density]({saved['exponent_density'].name})", "",
          "## Heterogeneous swarms", "", "| Φ | spread of Φ | λ (mean) | 95 % interval |", "|---|---|---|---|"]
    for a, (name, _) in enumerate(_CASES):
        for b, sp in enumerate(s.spreads):
            L.append(f"| {name} | {sp:g}π | {float(scan.spread_lyapunov_mean[a, b]):.4f} | "
                     f"[{float(scan.spread_lyapunov_low[a, b]):.4f}, {float(scan.spread_lyapunov_high[a, b]):.4f}] |")
    L += ["", f"![exponent against spread]({saved['exponent_spread'].name})", "",
          "## Regime maps", "", "From `wallchaos.measures.swarm.swarm_map` (run_grid, stores under `maps/`): "
          f"{s.map_phi} values of Φ from π/4 to π, run length {s.map_t_max:g}, {s.map_members} member(s) per cell.",
          "", f"![regime maps]({saved['regime_maps'].name})", "",
          "## Finite-time exponents and where the separation lives", "",
          f"![finite-time exponents]({saved['finite_time'].name})", "",
          f"![participation]({saved['participation'].name})", "", "## Order parameters", ""]
    for k, op in ops.items():
        L.append(f"- {k}: " + ", ".join(f"{q} {op.attrs['mean_' + q]:.3g}" for q in
                                        ("clusters", "largest_cluster", "robot_readings", "polarisation",
                                         "backwards", "overlapping", "spacing_cv")))
    L += ["", f"![order parameters]({saved['order_parameters'].name})", "", "## Animations", ""]
    L += [f"- [`swarm_{nm.replace('/', '_')}.gif`](swarm_{nm.replace('/', '_')}.gif): Φ = {nm}, n = {max(s.n)}"
          for nm, _ in _CASES]
    text = "\n".join(L) + "\n"
    with atomic_path(out / "swarm_study.md") as tmp:
        Path(tmp).write_text(text)
    page = markdown_to_html(text, title="wallchaos: when is the swarm chaotic", base=out)
    with atomic_path(out / "swarm_study.html") as tmp:
        Path(tmp).write_text(page)


def settings_for(quick: bool, **overrides) -> StudySettings:
    """QUICK or FULL with some fields replaced (tests use tiny ones)."""
    return replace(QUICK if quick else FULL, **overrides)
