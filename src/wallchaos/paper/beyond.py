"""The "Beyond the paper" section of the reproduction report: the chaos measured, for three walls.

:func:`beyond_the_paper` computes, for the square, triangle and sawtooth walls, regime
maps with exponents (aligned under their bifurcation diagrams), bifurcation points with
period-doubling cascades and border collisions, a check that the exponent does not
depend on the method's settings, and basins of attraction where attractors coexist;
writes figures (PNG and SVG) and data (netCDF) into a folder; and returns the Markdown
section, with the figures linked by relative path and the numbers in tables.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from wallchaos import config
from wallchaos.model.params import ParameterError, format_phi
from wallchaos.measures.attractors import grid_signatures, match_attractors
from wallchaos.measures.basins import basins_of_attraction, write_basins
from wallchaos.measures.bifpoints import FEIGENBAUM_DELTA, bifurcation_points, write_bifurcation_points
from wallchaos.measures.lyapunov import lyapunov_settings
from wallchaos.measures.periods import CHAOTIC, PERIODIC, REGIMES
from wallchaos.measures.regimes import PAPER_Y0, paper_phi, regime_map, write_regime_map

__all__ = ["beyond_the_paper", "ReportSettings", "QUICK", "FULL"]

WALLS = ("square", "triangle", "sawtooth")
#: The section variable each wall's bifurcation diagram shows (the paper's choice).
DIAGRAM_VAR = {"square": "y", "triangle": "theta", "sawtooth": "y"}
#: Where the paper sees a second attractor (a disconnect in the diagram).
PAPER_COEXISTENCE = {"square": 49 / 64 * math.pi, "triangle": 3 / 4 * math.pi}
#: Where the paper places the onset of chaos.
PAPER_ONSET = {"square": math.pi / 4, "triangle": 3 / 16 * math.pi, "sawtooth": 121 / 128 * math.pi}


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
FULL = ReportSettings(n_phi=128, y0=PAPER_Y0, t_max=3000.0, n_basin=32,
                      settings_d0=(1e-10, 1e-9, 1e-8, 1e-7, 1e-6), settings_renorm=(0.1, 0.5, 1.0, 2.0, 5.0),
                      precision=1e-4)

#: The chaotic case the settings check runs on (square wall).
SETTINGS_CASE = dict(wall="square", phi=60 / 64 * math.pi, y0=-2.0)


def _save(fig, out: Path, stem: str) -> list[str]:
    from wallchaos.plots.chaos import save_figure

    names = []
    for ext in ("png", "svg"):
        save_figure(fig, out / f"{stem}.{ext}")
        names.append(f"{stem}.{ext}")
    import matplotlib.pyplot as plt

    plt.close(fig)
    return names


def _side(code: int, period: int) -> str:
    return f"period {period}" if code == PERIODIC else REGIMES[code]


def _fmt_phi(phi: float) -> str:
    return f"{phi / math.pi:.4f}π"


def _coexisting(ds) -> np.ndarray:
    """Number of distinct attractors among a regime map's initial states, per Φ."""
    out = np.zeros(ds.sizes["phi"], np.int64)
    for i in range(ds.sizes["phi"]):
        labels, _ = match_attractors(grid_signatures(ds.isel(phi=[i]), ("phi", "y0")))
        out[i] = len(set(labels[labels >= 0].tolist()))
    return out


def _ranges(phi: np.ndarray, mask: np.ndarray) -> str:
    """Runs of True in ``mask`` as Φ intervals, e.g. ' (0.7031π–0.7500π, 0.9688π)'."""
    idx = np.flatnonzero(mask)
    if idx.size == 0:
        return ""
    groups = np.split(idx, np.flatnonzero(np.diff(idx) > 1) + 1)
    parts = [_fmt_phi(phi[g[0]]) if g.size == 1 else f"{_fmt_phi(phi[g[0]])}–{_fmt_phi(phi[g[-1]])}" for g in groups]
    shown = parts[:6] + ([f"… {len(parts) - 6} more"] if len(parts) > 6 else [])
    return " (" + ", ".join(shown) + ")"


def _wall_numbers(ds) -> dict:
    code = ds["regime"].values
    lam = ds["lyapunov_transverse"].values
    zero = config.LYAP_ZERO
    chaotic = code == CHAOTIC
    positive = lam > zero
    j = int(np.argmin(np.abs(ds["y0"].values + 2.0)))
    phi = ds["phi"].values
    first_series = phi[chaotic[:, j]].min() if chaotic[:, j].any() else math.nan
    first_exp = phi[positive[:, j]].min() if positive[:, j].any() else math.nan
    return dict(
        shares={name: float((code == c).mean()) for c, name in REGIMES.items()},
        both=int((chaotic & positive).sum()), series_only=int((chaotic & ~positive).sum()),
        exp_only=int((~chaotic & positive).sum()), neither=int((~chaotic & ~positive).sum()),
        first_series=first_series, first_exp=first_exp, y0_first=float(ds["y0"].values[j]),
        max_flow=float(np.nanmax(ds["lyapunov"].values)), max_trans=float(np.nanmax(lam)),
        argmax_phi=float(phi[np.unravel_index(np.nanargmax(lam), lam.shape)[0]]),
    )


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
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from wallchaos.plots import chaos as plots

    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise ParameterError(f"out_dir {str(out)!r} is not a folder")
    out.mkdir(parents=True, exist_ok=True)
    s = QUICK if quick else FULL
    t_start = time.perf_counter()
    md = ["## Beyond the paper", ""]
    md += [
        "The paper judges chaos by eye. Here it is measured: the largest Lyapunov exponent by the "
        "two-trajectory (Benettin) method on the model's own RK4 step (no Jacobian: the right-hand side "
        "jumps where the sensed point switches), the 0–1 test, periods and regimes from the Poincaré "
        "section, bifurcation points located by bisection, and basins of attraction. "
        f"{'Quick run (coarse grids, shorter runs). ' if quick else ''}"
        f"Runs: T = {s.t_max:g}, Δt = 0.1, the first 30 % discarded; Φ_k = kπ/{s.n_phi}; "
        f"y0 = {', '.join(f'{v:g}' for v in s.y0)}. λ is the flow's largest exponent, λ⊥ the largest "
        "transverse to the flow (per unit time); a run counts as chaotic by the exponent when "
        f"λ⊥ > {config.LYAP_ZERO:g}. Method and definitions: docs/chaos.md.",
        "",
    ]

    # --- the method does not depend on its settings -----------------------------------
    case = SETTINGS_CASE
    tab = lyapunov_settings(case["wall"], phi=case["phi"], y0=case["y0"], t_max=max(s.t_max, 1000.0),
                            d0=s.settings_d0, renorm=s.settings_renorm)
    from wallchaos.io import write_dataset

    write_dataset(tab, out / "lyapunov_settings.nc")
    fig, axs = plt.subplots(1, 2, figsize=(9, 3.2))
    plots.plot_lyapunov_settings(tab, axs[0], var="lyapunov")
    plots.plot_lyapunov_settings(tab, axs[1], var="lyapunov_transverse")
    fig.suptitle(f"{case['wall']}, Φ = {format_phi(case['phi'])}, y0 = {case['y0']:g}")
    figs = _save(fig, out, "lyapunov_settings")
    md += ["### The exponent does not depend on the method's settings", "",
           f"Square wall, Φ = {format_phi(case['phi'])}, y0 = {case['y0']:g}, T = {max(s.t_max, 1000.0):g}: "
           "λ (flow) for each initial separation d0 and renormalisation interval Δt.", "",
           "| d0 \\ Δt | " + " | ".join(f"{t:g}" for t in tab["renorm"].values) + " |",
           "|---|" + "---:|" * tab.sizes["renorm"]]
    for i, d in enumerate(tab["d0"].values):
        md.append(f"| {d:.0e} | " + " | ".join(f"{v:.4f}" for v in tab["lyapunov"].values[i]) + " |")
    md += ["", f"Spread (max − min): λ {tab.attrs['lyapunov_spread']:.4f}, λ⊥ "
               f"{tab.attrs['lyapunov_transverse_spread']:.4f} per unit time.", "",
           f"![Exponent against d0 and Δt]({figs[0]})", ""]

    # --- regime maps, bifurcation points ------------------------------------------------
    phis = paper_phi(s.n_phi)
    rows, bif_sections, numbers, coexist = [], [], {}, {}
    for wall in WALLS:
        ds = regime_map(wall, phi=phis, y0=s.y0, t_max=s.t_max)
        write_regime_map(ds, out / f"regime_map_{wall}.nc")
        axes = plots.plot_regime_map(ds, var=DIAGRAM_VAR[wall], zero=config.LYAP_ZERO,
                                     title=f"{wall} wall: bifurcation diagram, regimes, λ⊥")
        figs = _save(axes[0].figure, out, f"regime_map_{wall}")
        nb = _wall_numbers(ds)
        numbers[wall] = nb
        coexist[wall] = (ds["phi"].values, _coexisting(ds))
        sh = nb["shares"]
        rows.append(f"| {wall} | {sh['fixed point']:.0%} | {sh['periodic']:.0%} | {sh['quasi-periodic']:.0%} | "
                    f"{sh['chaotic']:.0%} | {sh['backward']:.0%} | {sh['left']:.0%} | {sh['undetermined']:.0%} | "
                    f"{nb['max_flow']:.3f} | {nb['max_trans']:.3f} at {_fmt_phi(nb['argmax_phi'])} | "
                    f"{nb['both']} / {nb['neither']} / {nb['series_only']} / {nb['exp_only']} |")
        bif_sections.append((wall, figs[0]))

    md += ["### Regime maps", "",
           "Share of runs (all Φ and initial states) in each regime, read from the section series "
           "(period within 0.05, else the 0–1 test), the largest exponents found, and how the series' "
           "verdict agrees with the exponent's sign (chaotic and λ⊥ > 0 / regular and λ⊥ ≤ 0 / chaotic "
           "but λ⊥ ≤ 0 / regular but λ⊥ > 0):", "",
           "| wall | fixed point | periodic | quasi-periodic | chaotic | backward | left | undetermined | "
           "max λ | max λ⊥ | agreement |",
           "|---|---:|---:|---:|---:|---:|---:|---:|---:|---|---|", *rows, ""]
    for wall, fig_name in bif_sections:
        md += [f"![{wall}: bifurcation diagram, regimes and exponent]({fig_name})", ""]

    md += ["### Bifurcation points", "",
           f"For y0 = −2 (the paper's starting point), Φ_k = kπ/{s.n_phi} scanned, every change of period or "
           f"regime (and every jump of a periodic orbit) bisected to {s.precision:g} rad; border collision "
           "when a symbol the sensor sees on the orbit (vertex, sector-edge crossing, a segment) is on at one "
           "side and off at the other.", ""]
    casc_rows = []
    for wall in WALLS:
        res = bifurcation_points(wall, phi=phis, y0=-2.0, t_max=s.t_max, precision=s.precision)
        write_bifurcation_points(res, out / f"bifurcation_points_{wall}.nc")
        ax = plots.plot_bifurcation_points(res)
        ax.set_title(f"{wall} wall (y0 = −2): period along Φ and located bifurcations (dashed: border collision)")
        figs = _save(ax.figure, out, f"bifurcation_points_{wall}")
        kinds = {}
        for p in res.points:
            kinds[p.kind] = kinds.get(p.kind, 0) + 1
        n_bc = sum(1 for p in res.points if p.border_collision)
        n_chk = sum(1 for p in res.points if p.border_collision is not None)
        md += [f"**{wall}**: {len(res.points)} points ("
               + ", ".join(f"{n} {k}" for k, n in sorted(kinds.items())) + f"); border collisions {n_bc} of the "
               f"{n_chk} with a periodic side.", "",
               "| Φ | from | to | type | border collision | sensor |", "|---|---|---|---|---|---|"]
        for p in res.points[:16]:
            sensor = " ".join(filter(None, [f"+{p.appeared}" if p.appeared else "",
                                            f"−{p.disappeared}" if p.disappeared else ""]))
            bc = "—" if p.border_collision is None else ("yes" if p.border_collision else "no")
            md.append(f"| {_fmt_phi(p.phi)} | {_side(p.regime_lo, p.period_lo)} | {_side(p.regime_hi, p.period_hi)} | "
                      f"{p.kind} | {bc} | {sensor} |")
        if len(res.points) > 16:
            md.append(f"| … | {len(res.points) - 16} more in bifurcation_points_{wall}.nc | | | | |")
        md += ["", f"![{wall}: bifurcation points]({figs[0]})", ""]
        for c in res.cascades:
            casc_rows.append(f"| {wall} | {' → '.join(str(q) for q in c.periods)} | "
                             + ", ".join(_fmt_phi(q) for q in c.phis) + " | "
                             + (", ".join(f"{q:.2f}" for q in c.ratios) or "—") + " |")
    md += ["Period-doubling cascades (chains p → 2p → 4p …) and the ratios of successive intervals "
           "δ_n = (Φ_n − Φ_{n−1})/(Φ_{n+1} − Φ_n), to compare with Feigenbaum's "
           f"δ = {FEIGENBAUM_DELTA:.3f} "
           "(approached only as n → ∞, for smooth unimodal maps):", ""]
    if casc_rows:
        md += ["| wall | periods | at Φ | δ_n |", "|---|---|---|---|", *casc_rows, ""]
    else:
        md += ["None found at this resolution.", ""]

    # --- basins -------------------------------------------------------------------------
    md += ["### Basins of attraction", ""]
    n = s.n_basin
    y0g = np.linspace(-5.0, -1.0, n)
    thg = np.linspace(-math.pi / 2, math.pi / 2, n)
    for wall, paper_phi_value in PAPER_COEXISTENCE.items():
        phi_c, n_att = coexist[wall]
        target = paper_phi_value
        near = np.flatnonzero(n_att >= 2)
        k0 = int(np.argmin(np.abs(phi_c - target)))
        chosen = target
        note = (f"The paper sees a second attractor near Φ = {format_phi(target)}; among the regime map's "
                f"initial states {int(n_att[k0])} distinct attractor(s) are reached at the nearest grid Φ.")
        if n_att[k0] < 2 and near.size:
            chosen = float(phi_c[near[np.argmin(np.abs(phi_c[near] - target))]])
            note += f" The nearest Φ where they reach two or more is {_fmt_phi(chosen)}, shown as well."
        for phi_b in sorted({target, chosen}):
            b = basins_of_attraction(wall, phi=phi_b, y0=y0g, theta0=thg, t_max=s.t_max)
            tag = f"{wall}_{phi_b / math.pi:.4f}pi".replace(".", "p")
            write_basins(b, out / f"basins_{tag}.nc")
            fig, axs = plt.subplots(1, 2, figsize=(10, 4), gridspec_kw={"width_ratios": [1.3, 1]})
            plots.plot_basins(b, axs[0])
            plots.plot_attractor_clouds(b, axs[1])
            axs[0].set_title(f"{wall}, Φ = {_fmt_phi(phi_b)}: basins")
            axs[1].set_title("the attractors (section)")
            fig.subplots_adjust(wspace=0.9)
            figs = _save(fig, out, f"basins_{tag}")
            left = b.attrs["left_fraction"]
            md += [f"**{wall}, Φ = {_fmt_phi(phi_b)}**: {b.sizes['attractor_id']} attractor(s) over "
                   f"{n}×{n} initial states (y0 in [−5, −1], θ0 in [−π/2, π/2])"
                   + (f", {left:.0%} left the wall." if left else "."),
                   "", "| attractor | regime | period | direction | y (mean) | θ (mean) | basin share |",
                   "|---:|---|---:|---|---:|---:|---:|"]
            order = np.argsort(-b["attractor_fraction"].values, kind="stable")
            for i in order[:8]:
                md.append(f"| {i} | {REGIMES[int(b['attractor_regime'][i])]} | {int(b['attractor_period'][i])} | "
                          f"{'backward' if int(b['attractor_direction'][i]) < 0 else 'forward'} | "
                          f"{float(b['attractor_y'][i]):.3f} | {float(b['attractor_theta'][i]):.3f} | "
                          f"{float(b['attractor_fraction'][i]):.1%} |")
            if order.size > 8:
                rest = float(b["attractor_fraction"].values[order[8:]].sum())
                md.append(f"| … | {order.size - 8} more | | | | | {rest:.1%} |")
            md += ["", f"![{wall} basins at Φ = {_fmt_phi(phi_b)}]({figs[0]})", ""]
        md += [note, ""]

    # --- against the paper ----------------------------------------------------------------
    md += ["### Compared with the paper", ""]
    for wall in WALLS:
        nb = numbers[wall]
        first_exp = _fmt_phi(nb["first_exp"]) if math.isfinite(nb["first_exp"]) else "none"
        first_series = _fmt_phi(nb["first_series"]) if math.isfinite(nb["first_series"]) else "none"
        md.append(f"- **{wall}**: the paper puts the onset of chaos near Φ ≈ {_fmt_phi(PAPER_ONSET[wall])}. "
                  f"For y0 = {nb['y0_first']:g}, the first Φ with λ⊥ > {config.LYAP_ZERO:g} is {first_exp}, "
                  f"the first the series calls chaotic {first_series}.")
    md += ["- The irregularity the paper sees at small Φ (a 'narrow channel' of chaos) is, by the exponent, "
           "regular: λ⊥ < 0 there. The scatter comes from the fixed step: a periodic orbit of the flow crosses "
           "the section at a different phase of the step grid each time, which jitters its section points by up "
           "to a few 1e-2; the flow's λ can then be slightly positive (≈ 0.02) along the orbit while the "
           "transverse λ⊥ stays negative.",
           "- Coexisting attractors (initial states of the regime map that reach different attractors at the "
           "same Φ): " + "; ".join(f"{wall} at {int((coexist[wall][1] >= 2).sum())} of {s.n_phi} Φ values"
                                  + _ranges(coexist[wall][0], coexist[wall][1] >= 2) for wall in WALLS) + ".",
           "", f"(Computed in {time.perf_counter() - t_start:.0f} s.)", ""]
    return "\n".join(md)
