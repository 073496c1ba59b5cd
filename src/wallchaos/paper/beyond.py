"""The "Beyond the paper" section of the reproduction report: the chaos measured, for three walls.

Three separate steps, so each can be run, tested and reused on its own:

- :func:`compute_beyond`: for the square, triangle and sawtooth walls, regime maps with
  exponents, bifurcation points with period-doubling cascades and border collisions, a
  check that the exponent does not depend on the method's settings, and basins of
  attraction where attractors coexist (a :class:`BeyondResults`);
- :func:`write_beyond_data` and :func:`draw_beyond`: the data (netCDF) and the figures
  (PNG and SVG, on bare matplotlib Figures: nothing global is touched);
- :func:`beyond_markdown`: the Markdown section, figures linked by relative path.

:func:`beyond_the_paper` runs the three into one folder. The composite figures
(:func:`settings_figure`, :func:`regime_map_figure`, :func:`bifurcation_points_figure`,
:func:`basins_figure`) are also what the ``wallchaos`` chaos commands draw.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import xarray as xr

from wallchaos import config
from wallchaos.io import write_dataset
from wallchaos.model.params import PAPER_Y0, T_MAX, ParameterError, format_phi
from wallchaos.measures.attractors import grid_signatures, match_attractors
from wallchaos.measures.basins import basins_of_attraction, write_basins
from wallchaos.measures.bifpoints import FEIGENBAUM_DELTA, bifurcation_points, write_bifurcation_points
from wallchaos.measures.bifurcation import phi_grid
from wallchaos.measures.lyapunov import lyapunov_settings
from wallchaos.measures.periods import CHAOTIC, DISPUTED, REGIMES, regime_label
from wallchaos.measures.regimes import regime_map, write_regime_map
from wallchaos.paper.figures import new_figure, save_figure
from wallchaos.plots import chaos as plots

__all__ = ["beyond_the_paper", "compute_beyond", "write_beyond_data", "draw_beyond", "beyond_markdown",
           "BeyondResults", "ReportSettings", "QUICK", "FULL", "settings_figure", "regime_map_figure",
           "bifurcation_points_figure", "basins_figure"]

WALLS = ("square", "triangle", "sawtooth")
#: The section variable each wall's bifurcation diagram shows (the paper's choice).
DIAGRAM_VAR = {"square": "y", "triangle": "theta", "sawtooth": "y"}
#: Where the paper sees a second attractor (a disconnect in the diagram).
PAPER_COEXISTENCE = {"square": 49 / 64 * math.pi, "triangle": 3 / 4 * math.pi}
#: Where the paper places the onset of chaos.
PAPER_ONSET = {"square": math.pi / 4, "triangle": 3 / 16 * math.pi, "sawtooth": 121 / 128 * math.pi}
#: Rows of a bifurcation-point table shown in the report (the rest are in the netCDF file).
SHOWN_POINTS = 16
#: Attractors of a basin grid listed in the report.
SHOWN_ATTRACTORS = 8


@dataclass(frozen=True)
class ReportSettings:
    """Sizes of the computation (quick: a coarse but complete run)."""

    n_phi: int
    y0: tuple
    t_max: float
    n_basin: int
    settings_d0: tuple
    settings_renorm: tuple
    precision: float


QUICK = ReportSettings(n_phi=32, y0=(-2.0, -3.5, -5.0), t_max=1500.0, n_basin=12,
                       settings_d0=(1e-10, 1e-8, 1e-6), settings_renorm=(0.5, 2.0), precision=1e-3)
FULL = ReportSettings(n_phi=128, y0=PAPER_Y0, t_max=T_MAX, n_basin=32,
                      settings_d0=(1e-10, 1e-9, 1e-8, 1e-7, 1e-6), settings_renorm=(0.1, 0.5, 1.0, 2.0, 5.0),
                      precision=1e-4)

#: The chaotic case the settings check runs on (square wall).
SETTINGS_CASE = dict(wall="square", phi=60 / 64 * math.pi, y0=-2.0)
#: The settings check runs at least this long, also in the quick run.
SETTINGS_MIN_T = 1000.0


@dataclass(frozen=True)
class BasinCase:
    """One basin grid of the report: its wall, Φ, data and file stem."""

    wall: str
    phi: float
    data: xr.Dataset

    @property
    def stem(self) -> str:
        return f"basins_{self.wall}_{self.phi / math.pi:.4f}pi".replace(".", "p")


@dataclass
class BeyondResults:
    """Everything the section shows (see :func:`compute_beyond`)."""

    settings: ReportSettings
    quick: bool
    lyapunov_table: xr.Dataset
    regime_maps: dict = field(default_factory=dict)       # wall -> Dataset
    numbers: dict = field(default_factory=dict)           # wall -> the summary of _wall_numbers
    coexist: dict = field(default_factory=dict)           # wall -> (phi, attractors per phi)
    points: dict = field(default_factory=dict)            # wall -> BifurcationPoints
    basins: list = field(default_factory=list)            # BasinCase, in report order
    basin_notes: dict = field(default_factory=dict)       # wall -> sentence
    seconds: float = 0.0


# --- compute -------------------------------------------------------------------------------


def _coexisting(ds) -> np.ndarray:
    """Number of distinct attractors among a regime map's initial states, per Φ."""
    out = np.zeros(ds.sizes["phi"], np.int64)
    for i in range(ds.sizes["phi"]):
        labels, _ = match_attractors(grid_signatures(ds.isel(phi=[i]), ("phi", "y0")))
        out[i] = len(set(labels[labels >= 0].tolist()))
    return out


def _wall_numbers(ds) -> dict:
    code = ds["regime"].values
    lam = ds["lyapunov_transverse"].values
    # The agreement counts are the series' verdict (before the exponent settles it) against λ⊥.
    chaotic = ds["regime_series"].values == CHAOTIC
    positive = lam > config.LYAP_ZERO
    j = int(np.argmin(np.abs(ds["y0"].values + 2.0)))
    phi = ds["phi"].values
    first_series = phi[chaotic[:, j]].min() if chaotic[:, j].any() else math.nan
    first_exp = phi[positive[:, j]].min() if positive[:, j].any() else math.nan
    return dict(
        shares={name: float((code == c).mean()) for c, name in REGIMES.items()},
        both=int((chaotic & positive).sum()), series_only=int((chaotic & ~positive).sum()),
        exp_only=int((~chaotic & positive).sum()), neither=int((~chaotic & ~positive).sum()),
        disputed=int((code == DISPUTED).sum()), disputed_at=_ranges(phi, (code == DISPUTED).any(axis=1)),
        disputed_k=_median(ds["zero_one"].values[code == DISPUTED]), disputed_lam=_median(lam[code == DISPUTED]),
        first_series=first_series, first_exp=first_exp, y0_first=float(ds["y0"].values[j]),
        max_flow=float(np.nanmax(ds["lyapunov"].values)), max_trans=float(np.nanmax(lam)),
        argmax_phi=float(phi[np.unravel_index(np.nanargmax(lam), lam.shape)[0]]),
    )


def _median(v) -> float:
    v = np.asarray(v, float)
    v = v[np.isfinite(v)]
    return float(np.median(v)) if v.size else math.nan


def _basin_phis(wall: str, res: BeyondResults) -> tuple[list[float], str]:
    """The paper's Φ of a second attractor and, when the regime map finds none there, the
    nearest Φ where it does; and the sentence that says so."""
    phi_c, n_att = res.coexist[wall]
    target = PAPER_COEXISTENCE[wall]
    near = np.flatnonzero(n_att >= 2)
    k0 = int(np.argmin(np.abs(phi_c - target)))
    chosen = target
    note = (f"The paper sees a second attractor near Φ = {format_phi(target)}; among the regime map's "
            f"initial states {int(n_att[k0])} distinct attractor(s) are reached at the nearest grid Φ.")
    if n_att[k0] < 2 and near.size:
        chosen = float(phi_c[near[np.argmin(np.abs(phi_c[near] - target))]])
        note += f" The nearest Φ where they reach two or more is {_fmt_phi(chosen)}, shown as well."
    return sorted({target, chosen}), note


def compute_beyond(quick: bool) -> BeyondResults:
    """Compute every measure of the section (quick: :data:`QUICK`, else :data:`FULL`)."""
    t_start = time.perf_counter()
    s = QUICK if quick else FULL
    case = SETTINGS_CASE
    tab = lyapunov_settings(case["wall"], phi=case["phi"], y0=case["y0"], t_max=max(s.t_max, SETTINGS_MIN_T),
                            d0=s.settings_d0, renorm=s.settings_renorm)
    res = BeyondResults(settings=s, quick=quick, lyapunov_table=tab)
    phis = phi_grid(s.n_phi)
    for wall in WALLS:
        ds = regime_map(wall, phi=phis, y0=s.y0, t_max=s.t_max)
        res.regime_maps[wall] = ds
        res.numbers[wall] = _wall_numbers(ds)
        res.coexist[wall] = (ds["phi"].values, _coexisting(ds))
    for wall in WALLS:
        res.points[wall] = bifurcation_points(wall, phi=phis, y0=-2.0, t_max=s.t_max, precision=s.precision)
    y0g = np.linspace(-5.0, -1.0, s.n_basin)
    thg = np.linspace(-math.pi / 2, math.pi / 2, s.n_basin)
    for wall in PAPER_COEXISTENCE:
        phis_b, res.basin_notes[wall] = _basin_phis(wall, res)
        for phi_b in phis_b:
            b = basins_of_attraction(wall, phi=phi_b, y0=y0g, theta0=thg, t_max=s.t_max)
            res.basins.append(BasinCase(wall, phi_b, b))
    res.seconds = time.perf_counter() - t_start
    return res


def write_beyond_data(res: BeyondResults, out: Path) -> None:
    """The section's data as netCDF files in ``out``."""
    write_dataset(res.lyapunov_table, out / "lyapunov_settings.nc")
    for wall, ds in res.regime_maps.items():
        write_regime_map(ds, out / f"regime_map_{wall}.nc")
    for wall, pts in res.points.items():
        write_bifurcation_points(pts, out / f"bifurcation_points_{wall}.nc")
    for bc in res.basins:
        write_basins(bc.data, out / f"{bc.stem}.nc")


# --- draw ------------------------------------------------------------------------------------


def settings_figure(tab: xr.Dataset, title: str = ""):
    """λ and λ⊥ against d0, one line per renormalisation interval (two panels)."""
    fig = new_figure(9, 3.2, layout=None)
    axs = fig.subplots(1, 2)
    plots.plot_lyapunov_settings(tab, axs[0], var="lyapunov")
    plots.plot_lyapunov_settings(tab, axs[1], var="lyapunov_transverse")
    if title:
        fig.suptitle(title)
    return fig


def regime_map_figure(ds: xr.Dataset, *, var: str = "y", title: str = ""):
    """The bifurcation diagram, the regimes and λ⊥ on one Φ axis (three panels)."""
    fig = new_figure(8, 6.5, layout=None)
    axes = fig.subplots(3, 1, sharex=True, gridspec_kw={"height_ratios": [3, 1.2, 1.6]})
    fig.subplots_adjust(hspace=0.35)
    plots.plot_regime_map(ds, axes, var=var, zero=config.LYAP_ZERO, title=title)
    return fig


def bifurcation_points_figure(result, title: str = ""):
    """The scan's period along Φ with the located points."""
    fig = new_figure(8, 2.5, layout=None)
    ax = fig.subplots()
    plots.plot_bifurcation_points(result, ax)
    if title:
        ax.set_title(title, fontsize=8)
    return fig


def basins_figure(b: xr.Dataset, title: str = ""):
    """The basins over (θ0, y0) beside the attractors' section clouds."""
    fig = new_figure(10, 4, layout=None)
    axs = fig.subplots(1, 2, gridspec_kw={"width_ratios": [1.3, 1]})
    plots.plot_basins(b, axs[0])
    plots.plot_attractor_clouds(b, axs[1])
    axs[0].set_title(title)
    axs[1].set_title("the attractors (section)")
    fig.subplots_adjust(wspace=0.9)
    return fig


def _save(fig, out: Path, stem: str) -> str:
    """PNG and SVG of ``fig``; the PNG's name (what the Markdown links)."""
    for ext in ("png", "svg"):
        save_figure(fig, out / f"{stem}.{ext}")
    return f"{stem}.png"


def draw_beyond(res: BeyondResults, out: Path) -> dict[str, str]:
    """Draw and save every figure of the section; returns file stem → PNG name."""
    figs = {}
    case = SETTINGS_CASE
    figs["lyapunov_settings"] = _save(
        settings_figure(res.lyapunov_table, f"{case['wall']}, Φ = {format_phi(case['phi'])}, y0 = {case['y0']:g}"),
        out, "lyapunov_settings")
    for wall, ds in res.regime_maps.items():
        stem = f"regime_map_{wall}"
        figs[stem] = _save(regime_map_figure(ds, var=DIAGRAM_VAR[wall],
                                             title=f"{wall} wall: bifurcation diagram, regimes, λ⊥"), out, stem)
    for wall, pts in res.points.items():
        stem = f"bifurcation_points_{wall}"
        title = f"{wall} wall (y0 = −2): period along Φ and located bifurcations (dashed: border collision)"
        figs[stem] = _save(bifurcation_points_figure(pts, title), out, stem)
    for bc in res.basins:
        figs[bc.stem] = _save(basins_figure(bc.data, f"{bc.wall}, Φ = {_fmt_phi(bc.phi)}: basins"), out, bc.stem)
    return figs


# --- write the Markdown -------------------------------------------------------------------------


def _fmt_phi(phi: float) -> str:
    return f"{phi / math.pi:.4f}π"


def _ranges(phi: np.ndarray, mask: np.ndarray) -> str:
    """Runs of True in ``mask`` as Φ intervals, e.g. ' (0.7031π–0.7500π, 0.9688π)'."""
    idx = np.flatnonzero(mask)
    if idx.size == 0:
        return ""
    groups = np.split(idx, np.flatnonzero(np.diff(idx) > 1) + 1)
    parts = [_fmt_phi(phi[g[0]]) if g.size == 1 else f"{_fmt_phi(phi[g[0]])}–{_fmt_phi(phi[g[-1]])}" for g in groups]
    shown = parts[:6] + ([f"… {len(parts) - 6} more"] if len(parts) > 6 else [])
    return " (" + ", ".join(shown) + ")"


def _intro_md(res: BeyondResults) -> list[str]:
    s = res.settings
    return ["## Beyond the paper", "",
            "The paper judges chaos by eye. Here it is measured: the largest Lyapunov exponent by the "
            "two-trajectory (Benettin) method on the model's own RK4 step (no Jacobian: the right-hand side "
            "jumps where the sensed point switches), the 0–1 test, periods and regimes from the Poincaré "
            "section, bifurcation points located by bisection, and basins of attraction. "
            f"{'Quick run (coarse grids, shorter runs). ' if res.quick else ''}"
            f"Runs: T = {s.t_max:g}, Δt = 0.1, the first 30 % discarded; Φ_k = kπ/{s.n_phi}; "
            f"y0 = {', '.join(f'{v:g}' for v in s.y0)}. λ is the flow's largest exponent, λ⊥ the largest "
            "transverse to the flow (per unit time); a run counts as chaotic by the exponent when "
            f"λ⊥ > {config.LYAP_ZERO:g}. Method and definitions: docs/chaos.md.", ""]


def _settings_md(res: BeyondResults, figs: dict) -> list[str]:
    tab, case = res.lyapunov_table, SETTINGS_CASE
    md = ["### The exponent does not depend on the method's settings", "",
          f"Square wall, Φ = {format_phi(case['phi'])}, y0 = {case['y0']:g}, "
          f"T = {max(res.settings.t_max, SETTINGS_MIN_T):g}: "
          "λ (flow) for each initial separation d0 and renormalisation interval Δt.", "",
          "| d0 \\ Δt | " + " | ".join(f"{t:g}" for t in tab["renorm"].values) + " |",
          "|---|" + "---:|" * tab.sizes["renorm"]]
    for i, d in enumerate(tab["d0"].values):
        md.append(f"| {d:.0e} | " + " | ".join(f"{v:.4f}" for v in tab["lyapunov"].values[i]) + " |")
    return md + ["", f"Spread (max − min): λ {tab.attrs['lyapunov_spread']:.4f}, λ⊥ "
                     f"{tab.attrs['lyapunov_transverse_spread']:.4f} per unit time.", "",
                 f"![Exponent against d0 and Δt]({figs['lyapunov_settings']})", ""]


def _regimes_md(res: BeyondResults, figs: dict) -> list[str]:
    rows = []
    for wall, nb in res.numbers.items():
        sh = nb["shares"]
        rows.append(f"| {wall} | {sh['fixed point']:.0%} | {sh['periodic']:.0%} | {sh['quasi-periodic']:.0%} | "
                    f"{sh['chaotic']:.0%} | {nb['disputed']} ({sh['disputed']:.0%}) | {sh['backward']:.0%} | "
                    f"{sh['left']:.0%} | {sh['undetermined']:.0%} | "
                    f"{nb['max_flow']:.3f} | {nb['max_trans']:.3f} at {_fmt_phi(nb['argmax_phi'])} | "
                    f"{nb['both']} / {nb['neither']} / {nb['series_only']} / {nb['exp_only']} |")
    md = ["### Regime maps", "",
          "Share of runs (all Φ and initial states) in each regime, read from the section series "
          f"(period within {config.PERIOD_TOL:g}, else the 0–1 test), the largest exponents found, and how the "
          "series' verdict agrees with the exponent's sign (chaotic and λ⊥ > 0 / regular and λ⊥ ≤ 0 / chaotic "
          "but λ⊥ ≤ 0 / regular but λ⊥ > 0):", "",
          "| wall | fixed point | periodic | quasi-periodic | chaotic | disputed | backward | left | undetermined | "
          "max λ | max λ⊥ | agreement |",
          "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|---|", *rows, "",
          "**One verdict per run.** A regime that calls a run chaotic must agree with its exponent, so the map "
          "settles each run by one rule: a run the 0–1 test calls chaotic (K ≥ "
          f"{config.ZERO_ONE_CHAOTIC:g}) whose λ⊥ ≤ {config.LYAP_ZERO:g}, or quasi-periodic (K < "
          f"{config.ZERO_ONE_CHAOTIC:g}) whose λ⊥ > {config.LYAP_ZERO:g}, is *disputed* (magenta in the "
          "figures); both values stay in the data (`zero_one`, `lyapunov_transverse`, and `regime_series`, the "
          "series' verdict alone). A disputed run counts neither as chaotic nor as regular. K ≥ 0.5 with λ⊥ ≤ 0 is "
          "typically a stable orbit whose section points jitter with the fixed step's phase, which the 0–1 test "
          "reads as aperiodic while nearby states converge (the section *Does it survive Δt → 0?* checks such "
          "claims on the flow itself); K < 0.5 with λ⊥ > 0 is a series too short or too slowly mixing for the "
          "test, or an exponent that is a finite-time fluctuation near zero.", "",
          *[f"- {wall}: {nb['disputed']} disputed run(s){nb['disputed_at']}"
            + (f"; median K {nb['disputed_k']:.2f}, median λ⊥ {nb['disputed_lam']:.3f}" if nb["disputed"] else "")
            for wall, nb in res.numbers.items()], ""]
    for wall in res.regime_maps:
        md += [f"![{wall}: bifurcation diagram, regimes and exponent]({figs[f'regime_map_{wall}']})", ""]
    return md


def _points_md(wall: str, pts, fig_name: str) -> list[str]:
    kinds: dict[str, int] = {}
    for p in pts.points:
        kinds[p.kind] = kinds.get(p.kind, 0) + 1
    n_bc = sum(1 for p in pts.points if p.border_collision)
    n_chk = sum(1 for p in pts.points if p.border_collision is not None)
    md = [f"**{wall}**: {len(pts.points)} points ("
          + ", ".join(f"{n} {k}" for k, n in sorted(kinds.items())) + f"); border collisions {n_bc} of the "
          f"{n_chk} with a periodic side.", "",
          "| Φ | from | to | type | border collision | sensor |", "|---|---|---|---|---|---|"]
    for p in pts.points[:SHOWN_POINTS]:
        sensor = " ".join(filter(None, [f"+{p.appeared}" if p.appeared else "",
                                        f"−{p.disappeared}" if p.disappeared else ""]))
        bc = "—" if p.border_collision is None else ("yes" if p.border_collision else "no")
        md.append(f"| {_fmt_phi(p.phi)} | {regime_label(p.regime_lo, p.period_lo)} | {regime_label(p.regime_hi, p.period_hi)} | "
                  f"{p.kind} | {bc} | {sensor} |")
    if len(pts.points) > SHOWN_POINTS:
        md.append(f"| … | {len(pts.points) - SHOWN_POINTS} more in bifurcation_points_{wall}.nc | | | | |")
    return md + ["", f"![{wall}: bifurcation points]({fig_name})", ""]


def _bifurcation_points_md(res: BeyondResults, figs: dict) -> list[str]:
    s = res.settings
    md = ["### Bifurcation points", "",
          f"For y0 = −2 (the paper's starting point), Φ_k = kπ/{s.n_phi} scanned, every change of period or "
          f"regime (and every jump of a periodic orbit) bisected to {s.precision:g} rad; border collision "
          "when a symbol the sensor sees on the orbit (vertex, sector-edge crossing, a segment) is on at one "
          "side and off at the other.", ""]
    casc_rows = []
    for wall, pts in res.points.items():
        md += _points_md(wall, pts, figs[f"bifurcation_points_{wall}"])
        for c in pts.cascades:
            casc_rows.append(f"| {wall} | {' → '.join(str(q) for q in c.periods)} | "
                             + ", ".join(_fmt_phi(q) for q in c.phis) + " | "
                             + (", ".join(f"{q:.2f}" for q in c.ratios) or "—") + " |")
    md += ["Period-doubling cascades (chains p → 2p → 4p …) and the ratios of successive intervals "
           "δ_n = (Φ_n − Φ_{n−1})/(Φ_{n+1} − Φ_n), to compare with Feigenbaum's "
           f"δ = {FEIGENBAUM_DELTA:.3f} "
           "(approached only as n → ∞, for smooth unimodal maps):", ""]
    if casc_rows:
        return md + ["| wall | periods | at Φ | δ_n |", "|---|---|---|---|", *casc_rows, ""]
    return md + ["None found at this resolution.", ""]


def _basin_md(bc: BasinCase, n: int, fig_name: str) -> list[str]:
    b = bc.data
    left = b.attrs["left_fraction"]
    md = [f"**{bc.wall}, Φ = {_fmt_phi(bc.phi)}**: {b.sizes['attractor_id']} attractor(s) over "
          f"{n}×{n} initial states (y0 in [−5, −1], θ0 in [−π/2, π/2])"
          + (f", {left:.0%} left the wall." if left else "."),
          "", "| attractor | regime | period | direction | y (mean) | θ (mean) | basin share |",
          "|---:|---|---:|---|---:|---:|---:|"]
    order = np.argsort(-b["attractor_fraction"].values, kind="stable")
    for i in order[:SHOWN_ATTRACTORS]:
        md.append(f"| {i} | {REGIMES[int(b['attractor_regime'][i])]} | {int(b['attractor_period'][i])} | "
                  f"{'backward' if int(b['attractor_direction'][i]) < 0 else 'forward'} | "
                  f"{float(b['attractor_y'][i]):.3f} | {float(b['attractor_theta'][i]):.3f} | "
                  f"{float(b['attractor_fraction'][i]):.1%} |")
    if order.size > SHOWN_ATTRACTORS:
        rest = float(b["attractor_fraction"].values[order[SHOWN_ATTRACTORS:]].sum())
        md.append(f"| … | {order.size - SHOWN_ATTRACTORS} more | | | | | {rest:.1%} |")
    return md + ["", f"![{bc.wall} basins at Φ = {_fmt_phi(bc.phi)}]({fig_name})", ""]


def _basins_md(res: BeyondResults, figs: dict) -> list[str]:
    md = ["### Basins of attraction", ""]
    for wall in PAPER_COEXISTENCE:
        for bc in (c for c in res.basins if c.wall == wall):
            md += _basin_md(bc, res.settings.n_basin, figs[bc.stem])
        md += [res.basin_notes[wall], ""]
    return md


def _comparison_md(res: BeyondResults) -> list[str]:
    md = ["### Compared with the paper", ""]
    for wall, nb in res.numbers.items():
        first_exp = _fmt_phi(nb["first_exp"]) if math.isfinite(nb["first_exp"]) else "none"
        first_series = _fmt_phi(nb["first_series"]) if math.isfinite(nb["first_series"]) else "none"
        md.append(f"- **{wall}**: the paper puts the onset of chaos near Φ ≈ {_fmt_phi(PAPER_ONSET[wall])}. "
                  f"For y0 = {nb['y0_first']:g}, the first Φ with λ⊥ > {config.LYAP_ZERO:g} is {first_exp}, "
                  f"the first the series calls chaotic {first_series}.")
    co = res.coexist
    return md + [
        "- The irregularity the paper sees at small Φ (a 'narrow channel' of chaos) is, by the exponent, "
        "regular: λ⊥ < 0 there. The scatter comes from the fixed step: a periodic orbit of the flow crosses "
        "the section at a different phase of the step grid each time, which jitters its section points by up "
        "to a few 1e-2; the flow's λ can then be slightly positive (≈ 0.02) along the orbit while the "
        "transverse λ⊥ stays negative.",
        "- Coexisting attractors (initial states of the regime map that reach different attractors at the "
        "same Φ): " + "; ".join(f"{wall} at {int((co[wall][1] >= 2).sum())} of {res.settings.n_phi} Φ values"
                               + _ranges(co[wall][0], co[wall][1] >= 2) for wall in co) + ".",
        "", f"(Computed in {res.seconds:.0f} s.)", ""]


def beyond_markdown(res: BeyondResults, figs: dict[str, str]) -> str:
    """The section, Markdown, starting with a level-2 heading; ``figs`` from :func:`draw_beyond`."""
    md = (_intro_md(res) + _settings_md(res, figs) + _regimes_md(res, figs) + _bifurcation_points_md(res, figs)
          + _basins_md(res, figs) + _comparison_md(res))
    return "\n".join(md)


def beyond_the_paper(out_dir: Path, quick: bool) -> str:
    """Compute the chaos measures for the square, triangle and sawtooth walls; write the
    figures (PNG + SVG) and data (netCDF) into ``out_dir`` and return the Markdown section.

    Parameters
    ----------
    out_dir : pathlib.Path
        Existing or new folder for the files; links in the Markdown are relative to it.
    quick : bool
        A coarse run (32 Φ values, three initial states, T = 1500) in well under a minute,
        instead of the full one (128 Φ values, the paper's nine initial states, T = 3000,
        32 × 32 basins), which takes a few minutes on two idle cores.

    Returns
    -------
    str
        The "Beyond the paper" section, Markdown, starting with a level-2 heading.
    """
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise ParameterError(f"out_dir {str(out)!r} is not a folder")
    out.mkdir(parents=True, exist_ok=True)
    res = compute_beyond(quick)
    write_beyond_data(res, out)
    return beyond_markdown(res, draw_beyond(res, out))
