"""Reproduce the paper: every figure, the data behind it, and a report of its claims.

:func:`reproduce` computes the datasets of MODEL.md's "What the paper shows" (the walls,
the paths at Φ = π/64 and 19π/64, the r sweep, the cobweb, the three bifurcation
diagrams, the backward path at 15π/16, the Poincaré plot) plus the x–θ and y–θ planes,
the 3-D view of the attractors and the r = R, r = 0 cases; saves each figure as PNG and
SVG with its data as netCDF beside it (``wallchaos redraw`` rebuilds a figure from it);
and writes ``report.md`` and a self-contained ``report.html`` that set each claim of the
paper beside what was measured (:mod:`wallchaos.paper.claims`).

Full fidelity: 512 Φ values × nine initial states × T = 3000 for each diagram;
``quick``: 64 Φ values, T = 1000, shorter paths: coarse but complete.
"""

from __future__ import annotations

import json
import math
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import xarray as xr

from wallchaos import measures as analysis
from wallchaos.paper import claims
from wallchaos.paper import figures
from wallchaos.paper import report
from wallchaos.paper.beyond import beyond_the_paper
from wallchaos.paper.survive import survive_section
from wallchaos.io import atomic_path, write_dataset
from wallchaos.model.params import DEFAULTS, PAPER_Y0, T_MAX, TRANSIENT, ParameterError, format_phi

__all__ = ["ReproduceSettings", "reproduce", "FIGURES", "FigureData", "check_out_dir", "save_figures",
           "compute_diagram", "compute_claim_exponents", "compute_paths", "compute_cobweb",
           "compute_backward_and_extremes", "compute_square_attractors"]


@dataclass(frozen=True)
class ReproduceSettings:
    """How fine the reproduction is. Frozen; checked when built.

    Parameters
    ----------
    quick : bool, default False
        Label of the settings (recorded in the report).
    phi_count : int, default 512
        Φ values per bifurcation diagram (Φ_k = kπ/N).
    t_max : float, default 3000
        Run time T of the diagrams, the Poincaré plot, the attractors and the cobweb.
    path_t_max : float, default 500
        Run time of the paths drawn point by point (Φ = π/64, the r sweep).
    stride_3d : int, default 4
        Keep every stride-th state in the 3-D view.
    """

    quick: bool = False
    phi_count: int = 512
    t_max: float = T_MAX
    path_t_max: float = 500.0
    stride_3d: int = 4

    def __post_init__(self):
        if int(self.phi_count) < 8:
            raise ParameterError(f"phi_count must be >= 8, got {self.phi_count!r}")
        for name in ("t_max", "path_t_max"):
            if not float(getattr(self, name)) > 0:
                raise ParameterError(f"{name} must be > 0, got {getattr(self, name)!r}")
        if int(self.stride_3d) < 1:
            raise ParameterError(f"stride_3d must be >= 1, got {self.stride_3d!r}")

    @classmethod
    def full(cls) -> "ReproduceSettings":
        return cls()

    @classmethod
    def coarse(cls) -> "ReproduceSettings":
        return cls(quick=True, phi_count=64, t_max=1000.0, path_t_max=200.0, stride_3d=4)


@dataclass(frozen=True)
class FigureSpec:
    key: str          # data key used by the claims
    stem: str         # file name without suffix
    title: str        # as the report lists it
    paper: str        # which of the paper's figures it reproduces


FIGURES = [
    FigureSpec("walls", "fig01_walls", "The four wall types", "Figure 1"),
    FigureSpec("path_low", "fig02_sawtooth_path_pi_64", "Path on the sawtooth, Φ = π/64 (x mod λ)", "Figure 2"),
    FigureSpec("r_sweep", "fig03_r_sweep", "Paths for r from 1.5 to 3.5, Φ = π/64, R = 4", "Figure 3"),
    FigureSpec("channel", "fig04_sawtooth_path_19pi_64", "Path on the sawtooth, Φ = 19π/64, and its section",
               "Figure 4"),
    FigureSpec("cobweb", "fig05_cobweb_sawtooth", "Cobweb of the sawtooth section, log(y + 2.65)", "Figure 5"),
    FigureSpec("bif_sawtooth", "fig06_bifurcation_sawtooth_y", "Bifurcation diagram, sawtooth, y", "Figure 6"),
    FigureSpec("backward", "fig07_sawtooth_backward_15pi_16", "The backward path on the sawtooth, Φ = 15π/16",
               "Figure 7"),
    FigureSpec("bif_triangle", "fig08_bifurcation_triangle_theta", "Bifurcation diagram, triangle, θ", "Figure 8"),
    FigureSpec("bif_square", "fig09_bifurcation_square_y", "Bifurcation diagram, square, y, nine initial states",
               "Figure 9"),
    FigureSpec("poincare", "fig10_poincare_square", "Poincaré plot, y against θ, square", "Figure 10"),
    FigureSpec("phase_planes", "fig11_phase_planes_sawtooth", "x–y, x–θ and y–θ planes (x mod λ), sawtooth",
               "text, §Procedures"),
    FigureSpec("attractors", "fig12_attractors_3d_square", "The attractors in 3-D (x mod λ, y, θ), square",
               "text, §Numerical results"),
    FigureSpec("r_extremes", "fig13_r_extremes", "The cases r = R and r = 0", "text, §Numerical results"),
]

FORMATS = (".png", ".svg")


def check_out_dir(out) -> Path:
    """The output folder, created if missing (its parent must exist); refused if not writable."""
    p = Path(out)
    if p.exists() and not p.is_dir():
        raise ParameterError(f"output folder {str(p)!r} exists and is not a folder")
    parent = p.parent if str(p.parent) else Path(".")
    if not p.exists() and not parent.is_dir():
        raise ParameterError(f"output folder {str(p)!r}: its parent {str(parent)!r} does not exist")
    p.mkdir(exist_ok=True)
    probe = p / ".wallchaos-write-test"
    try:
        probe.write_text("")
        probe.unlink()
    except OSError as exc:
        raise ParameterError(f"output folder {str(p)!r} is not writable: {exc}") from None
    return p


class _Progress:
    """One line per stage on stderr, with its time."""

    def __init__(self, total: int, stream=None, enabled: bool = True):
        self.total, self.n, self.stream, self.enabled = total, 0, stream or sys.stderr, enabled
        self.t0 = time.perf_counter()

    def start(self, what: str):
        self.n += 1
        self.t = time.perf_counter()
        if self.enabled:
            print(f"[{self.n:2d}/{self.total}] {what} ...", file=self.stream, flush=True)

    def done(self, what: str = ""):
        if self.enabled:
            print(f"        done in {time.perf_counter() - self.t:.1f} s{(' — ' + what) if what else ''}",
                  file=self.stream, flush=True)


def _caption(spec: FigureSpec, text: str) -> str:
    return f"{spec.title} (the paper's {spec.paper}). {text}"


def _pick_backward_y0(bif, phi: float) -> tuple[float, str]:
    """The initial state of the 15π/16 column that drifts most strongly in −x."""
    i = int(np.argmin(np.abs(bif["phi"].values - phi)))
    drift = bif["late_drift"].values[i]
    if np.isfinite(drift).any() and np.nanmin(drift) < 0:
        j = int(np.nanargmin(drift))
        return float(bif["y0"].values[j]), (f"y0 = {bif['y0'].values[j]:g} is the initial state of the diagram's "
                                            f"Φ = {format_phi(phi)} column that drifts most strongly in −x")
    return -2.0, (f"none of the diagram's runs at Φ = {format_phi(phi)} drifts in −x; the path from y0 = −2 "
                  "is shown")


def _pick_split_phi(bif, phi: float) -> float | None:
    """The Φ nearest ``phi`` at which the square's runs split into two or more attractor groups."""
    phis = bif["phi"].values
    sel = np.flatnonzero(bif["n_groups"].values >= 2)
    if sel.size == 0:
        return None
    return float(phis[sel[np.argmin(np.abs(phis[sel] - phi))]])


@dataclass(frozen=True)
class FigureData:
    """One figure's data, the composer that draws it, its caption and options.

    ``claims``: the data is handed to the claims (False for a fallback drawn instead of what
    the paper shows).
    """

    ds: xr.Dataset
    composer: str
    caption: str
    options: dict = field(default_factory=dict)
    claims: bool = True


#: The three bifurcation diagrams: figure key, wall, section value, coloured by initial state.
DIAGRAMS = (("bif_sawtooth", "sawtooth", "y", False), ("bif_triangle", "triangle", "theta", False),
            ("bif_square", "square", "y", True))


def compute_diagram(st: ReproduceSettings, wall: str, value: str, colour: bool,
                    progress: bool = False) -> FigureData:
    """One of the bifurcation diagrams (other figures choose their parameters from them)."""
    ds = analysis.bifurcation(wall, value=value, phi_count=st.phi_count, y0=PAPER_Y0, t_max=st.t_max,
                              transient=TRANSIENT, progress=progress)
    cap = (f"{figures.describe_run(ds.attrs)}; Φ_k = kπ/{st.phi_count}, nine initial states (0, y0, 0), "
           f"y0 = −1.0, −1.5, …, −5.0; forward crossings only. "
           + ("Points coloured by initial state, drawn in interleaved layers. " if colour else
              "Colour: values per bin over the column's peak (log scale). ")
           + "Lower panel: runs per column that loop back over the section, drift in −x after the transient, "
             "cross only backwards, or never cross.")
    return FigureData(ds, "bifurcation", cap, {"color_by_y0": colour})


def compute_claim_exponents(st: ReproduceSettings) -> xr.Dataset:
    """The exponents at the Φ where the paper names chaos (they decide chaotic or not)."""
    parts = []
    for wall in dict.fromkeys(w for w, _ in claims.LYAPUNOV_POINTS):
        phis = [p for w, p in claims.LYAPUNOV_POINTS if w == wall]
        ds = analysis.batch_lyapunov(wall, phi=phis, y0=PAPER_Y0, outer=True, t_max=st.t_max, transient=TRANSIENT)
        parts.append(ds.assign(wall=("run", np.full(ds.sizes["run"], wall))))
    return xr.concat(parts, dim="run")


def compute_paths(st: ReproduceSettings) -> dict[str, FigureData]:
    """The walls, the paths at Φ = π/64 and 19π/64, the r sweep and the phase planes."""
    describe = figures.describe_run
    out = {"walls": FigureData(analysis.wall_profiles(), "walls", "Two periods of each wall, A = 1, λ = 10 (the "
                               "paper studies the square, triangle and sawtooth; the sine wall is Mesburger and "
                               "Hübler's).")}
    ds = analysis.trajectory("sawtooth", phi=math.pi / 64, y0=-2.0, t_max=st.path_t_max, transient=TRANSIENT)
    out["path_low"] = FigureData(ds, "trajectory", f"{describe(ds.attrs)}; one point per RK4 step, transient in "
                                 "grey.", {"kinds": ["xy"]})
    ds = analysis.r_sweep("sawtooth", phi=math.pi / 64, r=analysis.PAPER_R_VALUES, y0=-2.0, t_max=st.path_t_max,
                          transient=TRANSIENT)
    out["r_sweep"] = FigureData(ds, "r_sweep", f"{describe(ds.attrs, skip=('r',))}; r = "
                                + ", ".join(f"{r:g}" for r in analysis.PAPER_R_VALUES) + "; one point per RK4 step.")
    ds = analysis.trajectory("sawtooth", phi=19 * math.pi / 64, y0=-2.0, t_max=st.t_max, transient=TRANSIENT)
    out["channel"] = FigureData(ds, "path_and_section", f"{describe(ds.attrs)}. (b) shows the channel's width: the "
                                "section values after the first few crossings vary in the fourth decimal.")
    out["phase_planes"] = FigureData(ds, "trajectory", f"{describe(ds.attrs)}; x taken mod λ as in the paper.",
                                     {"kinds": ["xy", "x_theta", "y_theta"]})
    return out


def compute_cobweb(st: ReproduceSettings) -> tuple[FigureData, str | None]:
    """The cobweb of log(y + 2.65); when the paper's shift does not fit, y itself and the reason."""
    describe = figures.describe_run
    try:
        ds = analysis.cobweb("sawtooth", phi=19 * math.pi / 64, y0=-2.0, t_max=st.t_max,
                             log_shift=analysis.PAPER_LOG_SHIFT)
        return FigureData(ds, "cobweb", f"{describe(ds.attrs)}; every forward section value, "
                          f"u = log(y + {analysis.PAPER_LOG_SHIFT:g})."), None
    except ParameterError as exc:
        ds = analysis.cobweb("sawtooth", phi=19 * math.pi / 64, y0=-2.0, t_max=st.t_max)
        return FigureData(ds, "cobweb", f"{describe(ds.attrs)}; the paper's log shift could not be applied "
                          f"({exc}), so y itself is drawn.", claims=False), str(exc)


def compute_backward_and_extremes(st: ReproduceSettings, bif_sawtooth: xr.Dataset) -> dict[str, FigureData]:
    """The backward path at 15π/16 (the diagram's most backward-drifting start) and r = R, r = 0."""
    describe = figures.describe_run
    y0b, why = _pick_backward_y0(bif_sawtooth, 15 * math.pi / 16)
    ds = analysis.trajectory("sawtooth", phi=15 * math.pi / 16, y0=y0b, t_max=st.t_max, transient=TRANSIENT)
    out = {"backward": FigureData(ds, "backward_path", f"{describe(ds.attrs)}; {why}. Mean dx/dt after the "
                                  f"transient {float(ds['late_x_speed']):.3f}, mean dθ/dt "
                                  f"{float(ds['late_turn_rate']):.3f}.")}
    ds = analysis.r_sweep("sawtooth", phi=math.pi / 64, r=[DEFAULTS["R"], 0.0], R=DEFAULTS["R"], y0=-2.0,
                          t_max=min(st.path_t_max, 300.0), transient=TRANSIENT)
    out["r_extremes"] = FigureData(ds, "r_sweep", f"{describe(ds.attrs, skip=('r',))}; left r = R = 4, right "
                                   "r = 0; x not reduced mod λ.", {"mod": False, "panels": True})
    return out


def compute_square_attractors(st: ReproduceSettings, bif_square: xr.Dataset) -> dict[str, FigureData]:
    """The Poincaré plot at 49π/64 and 15π/16 and the 3-D attractors (with the nearest split Φ)."""
    describe = figures.describe_run
    split = _pick_split_phi(bif_square, 49 * math.pi / 64)
    ds = analysis.poincare("square", phi=[49 * math.pi / 64, 15 * math.pi / 16], y0=PAPER_Y0, t_max=st.t_max,
                           transient=TRANSIENT)
    out = {"poincare": FigureData(ds, "poincare", f"{describe(ds.attrs, skip=('phi',))}; (a) Φ = 49π/64, (b) "
                                  "Φ = 15π/16; nine initial states (0, y0, 0), forward crossings in colour, backward "
                                  "ones as red crosses (axes fitted to the forward crossings).")}
    att_phis = [49 * math.pi / 64] + ([split] if split is not None and abs(split - 49 * math.pi / 64) > 1e-12 else [])
    ds = analysis.attractor_paths("square", phi=att_phis, y0=PAPER_Y0, t_max=st.t_max, transient=TRANSIENT,
                                  stride=st.stride_3d)
    note = ("; (b) Φ = " + format_phi(split) + ", the Φ nearest 49π/64 at which the diagram's runs split into "
            "two or more attractor groups") if len(att_phis) > 1 else (
        "; no Φ of the diagram splits the runs into two groups")
    out["attractors"] = FigureData(ds, "attractors_3d", f"{describe(ds.attrs, skip=('phi',))}; (a) Φ = 49π/64"
                                   f"{note}; every {st.stride_3d}th state after the transient; colour = attractor "
                                   "group.")
    return out


def save_figures(out: Path, items: dict[str, FigureData]) -> dict:
    """Draw and save each figure (PNG, SVG) with its data; returns stem → what :func:`figures.save` returns."""
    specs = {f.key: f for f in FIGURES}
    saved = {}
    for key, item in items.items():
        spec = specs[key]
        saved[spec.stem] = figures.save(item.ds, item.composer, [out / f"{spec.stem}{s}" for s in FORMATS],
                                        caption=_caption(spec, item.caption), **item.options)
    return saved


def reproduce(out_dir="wallchaos-output", *, quick: bool = False, settings: ReproduceSettings | None = None,
              progress: bool = True, beyond: bool = True, flow: bool = True) -> dict:
    """Compute every figure of the paper, save figures, data and the report into ``out_dir``.

    Parameters
    ----------
    out_dir : path, default "wallchaos-output"
        Created if missing (its parent must exist).
    quick : bool, default False
        Coarse settings (:meth:`ReproduceSettings.coarse`), under a minute.
    settings : ReproduceSettings, optional
        Explicit settings (overrides ``quick``).
    progress : bool, default True
        Print each stage, and progress bars for the long ones, on stderr.
    beyond : bool, default True
        Include the "beyond the paper" section (:mod:`wallchaos.paper.beyond`).
    flow : bool, default True
        Include the "Does it survive Δt → 0?" section (:mod:`wallchaos.paper.survive`): the
        claims of chaos integrated with both methods at four Δt (quick: three, T = 1000).

    Returns
    -------
    dict
        ``figures`` (stem → {"data", "figures", "caption"}), ``claims`` (list of
        :class:`~wallchaos.paper.claims.Claim`), ``report`` and ``report_html`` (paths),
        ``seconds``, ``errors``.
    """
    t_start = time.perf_counter()
    figures.require_matplotlib()  # first: without matplotlib nothing, not even the folder, is made
    out = check_out_dir(out_dir)
    st = settings or (ReproduceSettings.coarse() if quick else ReproduceSettings.full())
    prog = _Progress(9 if flow else 8, enabled=progress)
    items: dict[str, FigureData] = {}
    saved, errors = {}, {}

    def stage(what: str, compute):
        prog.start(what)
        new = compute()
        if new is not None:
            items.update(new)
            saved.update(save_figures(out, new))
        prog.done()

    specs = {f.key: f for f in FIGURES}
    for key, wall, value, colour in DIAGRAMS:
        stage(f"{specs[key].stem}: {wall}, {st.phi_count} Φ × {len(PAPER_Y0)} initial states × T = {st.t_max:g}",
              lambda key=key, wall=wall, value=value, colour=colour:
              {key: compute_diagram(st, wall, value, colour, progress)})
    lyap = None

    def exponents():
        nonlocal lyap
        lyap = compute_claim_exponents(st)
        write_dataset(lyap, out / "lyapunov_claims.nc")

    stage("Lyapunov exponents at the Φ where the paper names chaos", exponents)
    stage("walls, paths at Φ = π/64 and 19π/64, the r sweep", lambda: compute_paths(st))

    def cobweb_and_more():
        cob, err = compute_cobweb(st)
        if err is not None:
            # The paper's shift may not fit this model's values: report it, draw the unshifted map.
            errors["cobweb"] = err
        return {"cobweb": cob, **compute_backward_and_extremes(st, items["bif_sawtooth"].ds)}

    stage("cobweb, backward path, r = R and r = 0", cobweb_and_more)
    stage("Poincaré plot and the 3-D attractors (square)", lambda: compute_square_attractors(st, items["bif_square"].ds))
    flow_md = None

    def survive():
        nonlocal flow_md
        flow_md = survive_section(out, st.quick, progress=progress)

    if flow:
        stage("Does it survive Δt → 0? (fixed step and event-located, at each claim's Φ)", survive)

    prog.start("claims and report")
    data = {key: item.ds for key, item in items.items() if item.claims}
    data["lyapunov"] = lyap
    if "cobweb" in errors:
        data["cobweb_error"] = errors["cobweb"]
    found = claims.evaluate(data, {spec.key: spec.stem for spec in FIGURES})
    beyond_md = beyond_the_paper(out, st.quick) if beyond else None
    md_path, html_path = report.write_report(out, settings=st, specs=FIGURES, saved=saved, claim_list=found,
                                             rows=claims.summary_rows(data), beyond=beyond_md, flow=flow_md,
                                             seconds=time.perf_counter() - t_start)
    with atomic_path(out / "claims.json") as tmp:
        tmp.write_text(json.dumps([c.as_dict() for c in found], indent=2, ensure_ascii=False))
    prog.done()
    return {"figures": saved, "claims": found, "report": md_path, "report_html": html_path,
            "seconds": time.perf_counter() - t_start, "errors": errors}
