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
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import xarray as xr

from wallchaos import measures as analysis
from wallchaos.paper import claims
from wallchaos.paper import figures
from wallchaos.paper import report
from wallchaos.io import atomic_path, write_dataset
from wallchaos.model.params import ParameterError, format_phi

__all__ = ["ReproduceSettings", "reproduce", "FIGURES", "check_out_dir"]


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
    t_max: float = 3000.0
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


def reproduce(out_dir="wallchaos-output", *, quick: bool = False, settings: ReproduceSettings | None = None,
              progress: bool = True, beyond: bool = True) -> dict:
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
        Include the "beyond the paper" section of :mod:`wallchaos.measures` when installed.

    Returns
    -------
    dict
        ``figures`` (stem → {"data", "figures", "caption"}), ``claims`` (list of
        :class:`~wallchaos.paper.claims.Claim`), ``report`` and ``report_html`` (paths),
        ``seconds``.
    """
    t_start = time.perf_counter()
    figures.use_agg()  # first: without matplotlib nothing, not even the folder, is made
    out = check_out_dir(out_dir)
    st = settings or (ReproduceSettings.coarse() if quick else ReproduceSettings.full())
    prog = _Progress(8, enabled=progress)
    data, saved, errors = {}, {}, {}
    specs = {f.key: f for f in FIGURES}
    y0s = analysis.PAPER_Y0
    T = st.t_max

    def save(key, ds, figure, caption, **options):
        spec = specs[key]
        res = figures.save(ds, figure, [out / f"{spec.stem}{s}" for s in FORMATS], caption=_caption(spec, caption),
                           **options)
        saved[spec.stem] = res
        data[key] = ds

    # --- the three bifurcation diagrams first: other figures choose from them ----------
    diagrams = (("bif_sawtooth", "sawtooth", "y", False), ("bif_triangle", "triangle", "theta", False),
                ("bif_square", "square", "y", True))
    for key, wall, value, colour in diagrams:
        prog.start(f"{specs[key].stem}: {wall}, {st.phi_count} Φ × {len(y0s)} initial states × T = {T:g}")
        ds = analysis.bifurcation(wall, value=value, phi_count=st.phi_count, y0=y0s, t_max=T, transient=0.3,
                                  progress=progress)
        cap = (f"{figures.describe_run(ds.attrs)}; Φ_k = kπ/{st.phi_count}, nine initial states (0, y0, 0), "
               f"y0 = −1.0, −1.5, …, −5.0; forward crossings only. "
               + ("Points coloured by initial state, drawn in interleaved layers. " if colour else
                  "Colour: values per bin over the column's peak (log scale). ")
               + "Lower panel: runs per column that loop back over the section, drift in −x after the transient, "
                 "cross only backwards, or never cross.")
        save(key, ds, "bifurcation", cap, color_by_y0=colour)
        prog.done()

    # --- exponents where the paper names chaos: they decide chaotic or not ----------------
    prog.start("Lyapunov exponents at the Φ where the paper names chaos")
    from wallchaos.measures import batch_lyapunov  # noqa: PLC0415 - the chaos package loads its records on import

    parts = []
    for wall in dict.fromkeys(w for w, _ in claims.LYAPUNOV_POINTS):
        phis = [p for w, p in claims.LYAPUNOV_POINTS if w == wall]
        ds = batch_lyapunov(wall, phi=phis, y0=y0s, outer=True, t_max=T, transient=0.3)
        parts.append(ds.assign(wall=("run", np.full(ds.sizes["run"], wall))))
    lyap = xr.concat(parts, dim="run")
    data["lyapunov"] = lyap
    write_dataset(lyap, out / "lyapunov_claims.nc")
    prog.done()

    # --- paths --------------------------------------------------------------------------
    prog.start("walls, paths at Φ = π/64 and 19π/64, the r sweep")
    ds = analysis.wall_profiles()
    save("walls", ds, "walls", "Two periods of each wall, A = 1, λ = 10 (the paper studies the square, triangle "
         "and sawtooth; the sine wall is Mesburger and Hübler's).")
    ds = analysis.trajectory("sawtooth", phi=math.pi / 64, y0=-2.0, t_max=st.path_t_max, transient=0.3)
    save("path_low", ds, "trajectory", f"{figures.describe_run(ds.attrs)}; one point per RK4 step, transient in grey.",
         kinds=["xy"])
    ds = analysis.r_sweep("sawtooth", phi=math.pi / 64, r=analysis.PAPER_R_VALUES, y0=-2.0, t_max=st.path_t_max,
                          transient=0.3)
    save("r_sweep", ds, "r_sweep", f"{figures.describe_run(ds.attrs, skip=('r',))}; r = "
         + ", ".join(f"{r:g}" for r in analysis.PAPER_R_VALUES) + "; one point per RK4 step.")
    ds = analysis.trajectory("sawtooth", phi=19 * math.pi / 64, y0=-2.0, t_max=T, transient=0.3)
    save("channel", ds, "path_and_section", f"{figures.describe_run(ds.attrs)}. (b) shows the channel's width: "
         "the section values after the first few crossings vary in the fourth decimal.")
    save("phase_planes", ds, "trajectory", f"{figures.describe_run(ds.attrs)}; x taken mod λ as in the paper.",
         kinds=["xy", "x_theta", "y_theta"])
    prog.done()

    prog.start("cobweb, backward path, r = R and r = 0")
    try:
        ds = analysis.cobweb("sawtooth", phi=19 * math.pi / 64, y0=-2.0, t_max=T,
                             log_shift=analysis.PAPER_LOG_SHIFT)
        save("cobweb", ds, "cobweb", f"{figures.describe_run(ds.attrs)}; every forward section value, "
             f"u = log(y + {analysis.PAPER_LOG_SHIFT:g}).")
    except ParameterError as exc:
        # The paper's shift may not fit this model's values: report it, draw the unshifted map.
        errors["cobweb"] = str(exc)
        data["cobweb_error"] = str(exc)
        ds = analysis.cobweb("sawtooth", phi=19 * math.pi / 64, y0=-2.0, t_max=T)
        save("cobweb", ds, "cobweb", f"{figures.describe_run(ds.attrs)}; the paper's log shift could not be applied "
             f"({exc}), so y itself is drawn.")
        data.pop("cobweb")
    y0b, why = _pick_backward_y0(data["bif_sawtooth"], 15 * math.pi / 16)
    ds = analysis.trajectory("sawtooth", phi=15 * math.pi / 16, y0=y0b, t_max=T, transient=0.3)
    save("backward", ds, "backward_path", f"{figures.describe_run(ds.attrs)}; {why}. Mean dx/dt after the transient "
         f"{float(ds['late_x_speed']):.3f}, mean dθ/dt {float(ds['late_turn_rate']):.3f}.")
    ds = analysis.r_sweep("sawtooth", phi=math.pi / 64, r=[4.0, 0.0], R=4.0, y0=-2.0, t_max=min(st.path_t_max, 300.0),
                          transient=0.3)
    save("r_extremes", ds, "r_sweep", f"{figures.describe_run(ds.attrs, skip=('r',))}; left r = R = 4, right "
         "r = 0; x not reduced mod λ.", mod=False, panels=True)
    prog.done()

    prog.start("Poincaré plot and the 3-D attractors (square)")
    sq = data["bif_square"]
    split = _pick_split_phi(sq, 49 * math.pi / 64)
    phis = [49 * math.pi / 64, 15 * math.pi / 16]
    ds = analysis.poincare("square", phi=phis, y0=y0s, t_max=T, transient=0.3)
    save("poincare", ds, "poincare", f"{figures.describe_run(ds.attrs, skip=('phi',))}; "
         "(a) Φ = 49π/64, (b) Φ = 15π/16; nine initial states (0, y0, 0), forward crossings in colour, backward "
         "ones as red crosses (axes fitted to the forward crossings).")
    att_phis = [49 * math.pi / 64] + ([split] if split is not None and abs(split - 49 * math.pi / 64) > 1e-12 else [])
    ds = analysis.attractor_paths("square", phi=att_phis, y0=y0s, t_max=T, transient=0.3, stride=st.stride_3d)
    note = ("; (b) Φ = " + format_phi(split) + ", the Φ nearest 49π/64 at which the diagram's runs split into "
            "two or more attractor groups") if len(att_phis) > 1 else (
        "; no Φ of the diagram splits the runs into two groups")
    save("attractors", ds, "attractors_3d", f"{figures.describe_run(ds.attrs, skip=('phi',))}; (a) Φ = 49π/64{note}; "
         f"every {st.stride_3d}th state after the transient; colour = attractor group.")
    prog.done()

    prog.start("claims and report")
    figure_names = {spec.key: spec.stem for spec in FIGURES}
    found = claims.evaluate(data, figure_names)
    beyond_md = report.beyond_the_paper(out, st.quick) if beyond else None
    md_path, html_path = report.write_report(out, settings=st, specs=FIGURES, saved=saved, claim_list=found,
                                             rows=claims.summary_rows(data), beyond=beyond_md,
                                             seconds=time.perf_counter() - t_start)
    with atomic_path(out / "claims.json") as tmp:
        tmp.write_text(json.dumps([c.as_dict() for c in found], indent=2, ensure_ascii=False))
    prog.done()
    return {"figures": saved, "claims": found, "report": md_path, "report_html": html_path,
            "seconds": time.perf_counter() - t_start, "errors": errors}
