"""The "Does it survive Δt → 0?" section of the reproduction report.

For each Φ at which the paper makes a claim of chaos (:data:`wallchaos.paper.claims.LYAPUNOV_POINTS`,
and the sawtooth's full chaos at 121π/128 as the control that should survive), the
section's spread, period and λ⊥ at four steps Δt with MODEL.md's fixed step and with the
event-located method (docs/flow.md), side by side
(:func:`wallchaos.measures.convergence.flow_convergence`), and a verdict per claim for the
flow itself by one stated rule (:data:`~wallchaos.measures.convergence.VERDICT_RULE`).

Three steps, as the other sections: :func:`compute_survive` (the table),
:func:`survive_markdown` (the Markdown), :func:`survive_section` (both, with the figure
and its data, ``flow_convergence.{png,svg,nc}``, written into the report's folder).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import xarray as xr

from wallchaos import config
from wallchaos.measures.convergence import CONVERGENCE_DT, VERDICT_RULE, flow_convergence, flow_verdicts
from wallchaos.model.params import T_MAX, TRANSIENT, ParameterError
from wallchaos.paper import figures
from wallchaos.paper.claims import LYAPUNOV_POINTS

__all__ = ["SurviveSettings", "QUICK", "FULL", "FLOW_CASES", "compute_survive", "survive_markdown",
           "survive_section", "STEM"]

#: What the paper claims at each Φ (keys: wall and Φ as k/N of π).
_CLAIM_TEXT = {("sawtooth", 1, 64): "a narrow channel of chaos at low Φ (Figs. 2, 6)",
               ("sawtooth", 19, 64): "the chaotic channel, most pronounced at 19π/64 (Figs. 4–6)",
               ("triangle", 3, 16): "first chaos near 3π/16 (Fig. 8)",
               ("square", 1, 4): "first chaos near π/4 (Fig. 9)",
               ("sawtooth", 121, 128): "full transition to chaos near 121π/128 (Fig. 6)"}


def _case(wall: str, phi: float) -> tuple[str, str, str]:
    for (w, k, n), text in _CLAIM_TEXT.items():
        if w == wall and abs(phi - k * math.pi / n) < 1e-12:
            return wall, f"{k}/{n}pi", text
    raise ParameterError(f"no claim text for {wall} at Φ = {phi!r}")


#: (wall, Φ, claim) of the study: the paper's claims of chaos, then the control.
FLOW_CASES = tuple(_case(w, p) for w, p in LYAPUNOV_POINTS) + (_case("sawtooth", 121 * math.pi / 128),)

#: File stem of the figure and its data.
STEM = "flow_convergence"


@dataclass(frozen=True)
class SurviveSettings:
    """Steps and run length of the study (quick: fewer steps, shorter runs)."""

    dts: tuple
    t_max: float

    def __post_init__(self):
        if not self.dts or not all(float(d) > 0 for d in self.dts):
            raise ParameterError(f"dts must be positive steps, got {self.dts!r}")
        if not float(self.t_max) > 0:
            raise ParameterError(f"t_max must be > 0, got {self.t_max!r}")


QUICK = SurviveSettings(dts=(0.1, 0.05, 0.025), t_max=1000.0)
FULL = SurviveSettings(dts=CONVERGENCE_DT, t_max=T_MAX)


def compute_survive(quick: bool, *, cases=FLOW_CASES, progress: bool = False) -> xr.Dataset:
    """The convergence table of :data:`FLOW_CASES` (``quick``: :data:`QUICK`, else :data:`FULL`),
    with each case's verdict (``verdict``, ``verdict_text``) and the computing time in the attributes."""
    s = QUICK if quick else FULL
    t0 = time.perf_counter()
    ds = flow_convergence(cases, dts=s.dts, t_max=s.t_max, transient=TRANSIENT, progress=progress)
    found = flow_verdicts(ds)
    cases_ = [str(c) for c in ds["case"].values]
    ds["verdict"] = ("case", np.array([found[c][0] for c in cases_], dtype=object).astype(str))
    ds["verdict_text"] = ("case", np.array([found[c][1] for c in cases_], dtype=object).astype(str))
    ds.attrs.update(seconds=time.perf_counter() - t0, quick=int(bool(quick)),
                    verdict_rule=VERDICT_RULE.format(z=config.LYAP_ZERO))
    return ds


def _e(x) -> str:
    return "—" if not np.isfinite(x) else f"{x:.1e}"


def _period(p, r) -> str:
    return f"— ({_e(r)})" if not np.isfinite(p) or int(p) == 0 else f"{int(p)} ({_e(r)})"


def _lam(x) -> str:
    return "—" if not np.isfinite(x) else f"{x:+.3f}"


def _lost_runs(ds: xr.Dataset) -> list[str]:
    """A warning for each event-located run with fewer than half the fixed step's forward
    crossings at the same Δt: it did not follow the wall forward, so that column is not
    converged. (Sawtooth π/64 turned back at Δt >= 0.05 until stiff edge-ray pieces were
    cut, docs/flow.md; no case of the study does now.) The warning states the counts."""
    lines = []
    for case in ds["case"].values:
        c = ds.sel(case=case)
        ev, rk = c.sel({"method": "events"})["crossings"].values, c.sel({"method": "rk4"})["crossings"].values
        bad = [f"Δt = {d:g} ({int(e)} against {int(r)})" for d, e, r in zip(ds["dt"].values, ev, rk) if e < 0.5 * r]
        if bad:
            lines.append(f"⚠ {str(case).replace('pi', 'π')}: with events the robot does not keep following the wall "
                         f"forward at {', '.join(bad)} (forward crossings, events against the fixed step): read "
                         "those columns as not converged.")
    return lines + ([""] if lines else [])


def survive_markdown(ds: xr.Dataset, fig_name: str | None = None) -> str:
    """The section, Markdown, starting with a level-2 heading."""
    dts = ds["dt"].values
    head = "| claim | method | measure | " + " | ".join(f"Δt = {d:g}" for d in dts) + " |"
    md = ["## Does it survive Δt → 0?", "",
          "The paper's chaos at low Φ could be the fixed step's: the reading jumps where the seen feature changes, "
          "RK4 at fixed Δt is only first order across those instants, and a periodic orbit of the flow crosses the "
          "section at a different phase of the step grid each time. Here each claim's run (y0 = "
          f"{ds.attrs['y0']:g}, T = {ds.attrs['t_max']:g}, the first {ds.attrs['transient']:.0%} of the forward "
          "section values discarded) is integrated at every Δt with MODEL.md's fixed step (rk4) and with the "
          "event-located method (events: every switch of the seen feature and every section crossing located, "
          "Filippov sliding where the robot slides; docs/flow.md). Spread = max − min of y; period = the "
          f"smallest k ≤ 64 with every |P_(n+k) − P_n| ≤ {ds.attrs['period_tol']:g} (P = (y, θ)), with in "
          "brackets the largest deviation for that k (or the smallest over k: how far from periodic); λ⊥ = the "
          "transverse two-trajectory exponent with the run's own method.", "",
          head, "|---|---|---|" + "---:|" * dts.size]
    for case in ds["case"].values:
        c = ds.sel(case=case)
        label = f"**{case.replace('pi', 'π')}**: {str(c['claim'].values)}"
        for mi, method in enumerate(ds["method"].values):
            m = c.sel({"method": method})  # sel(method=...) is sel's own keyword
            rows = [("spread", [_e(v) for v in m["spread"].values]),
                    ("period (residual)", [_period(p, r) for p, r in zip(m["period"].values, m["residual"].values)]),
                    ("λ⊥", [_lam(v) for v in m["lambda_t"].values])]
            if method == "events":
                rows.append(("switches / slides", [f"{int(a)} / {int(b)}" if np.isfinite(a) else "—"
                                                   for a, b in zip(m["switches"].values, m["sliding"].values)]))
            for ri, (name, vals) in enumerate(rows):
                first = label if mi == 0 and ri == 0 else ""
                md.append(f"| {first} | {method if ri == 0 else ''} | {name} | " + " | ".join(vals) + " |")
    md += ["", f"**The rule.** Each claim's verdict for the flow is {ds.attrs['verdict_rule']}.", ""]
    md += _lost_runs(ds)
    for case in ds["case"].values:
        c = ds.sel(case=case)
        md.append(f"- **{str(case).replace('pi', 'π')}** ({str(c['claim'].values)}): {str(c['verdict'].values)} — "
                  f"{str(c['verdict_text'].values)}.")
    counts = {v: int((ds["verdict"].values == v).sum()) for v in dict.fromkeys(ds["verdict"].values.tolist())}
    md += ["", "In all: " + ", ".join(f"{n} {v}" for v, n in counts.items()) + f" (computed in "
           f"{ds.attrs['seconds']:.0f} s; data {STEM}.nc).", ""]
    if fig_name:
        md += [f"![Section spread and λ⊥ against Δt, both methods]({fig_name})", ""]
    return "\n".join(md)


def survive_section(out_dir, quick: bool, progress: bool = False) -> str:
    """Compute the study, write its figure (PNG, SVG) and data (``flow_convergence.nc``) into
    ``out_dir``, and return the Markdown section (figures linked by relative path)."""
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise ParameterError(f"out_dir {str(out)!r} is not a folder")
    out.mkdir(parents=True, exist_ok=True)
    ds = compute_survive(quick, progress=progress)
    saved = figures.save(ds, "convergence", [out / f"{STEM}.png", out / f"{STEM}.svg"],
                         caption="Section spread (left) and λ⊥ (right) against Δt for each claim: fixed step "
                                 "dashed, event-located solid.")
    return survive_markdown(ds, saved["figures"][0].name)
