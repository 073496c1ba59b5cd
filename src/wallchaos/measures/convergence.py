"""Does it survive Δt → 0? The paper's low-Φ claims under both integration methods.

The fixed-step model (MODEL.md) is only first order across the instants where the seen
feature changes, so a periodic orbit of the flow can show up as a jittering, aperiodic
section. :func:`flow_convergence` measures, for each claim and each step Δt, with the
fixed-step method and with the event-located one (:mod:`wallchaos.integrate.events`):

- ``spread``: max − min of the forward section values y after the transient;
- ``period``: the smallest k ≤ 64 with every |P_{n+k} − P_n| ≤ ``period_tol``
  (P = (y, θ), θ wrapped), 0 when none; and ``residual``, that largest deviation (or the
  smallest over k when there is no period: how far from periodic, whatever the tolerance);
- ``lambda_t``: the transverse Lyapunov exponent (two-trajectory method, as
  :func:`wallchaos.measures.lyapunov.lyapunov_exponent`, with the run's own method);
- ``switches``, ``sliding``: the located switches and sliding segments (events only).

:func:`flow_verdicts` reads the table by :data:`VERDICT_RULE`: a claim of chaos survives
for the flow when, with events, the section has no period at the smallest Δt and λ⊥ is
positive at every Δt; it collapses onto a periodic orbit when the event-located section
repeats.
"""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

from wallchaos import config
from wallchaos.integrate.crossing import FORWARD
from wallchaos.integrate.rk4 import batch_runs, batch_section, resolve_steps
from wallchaos.measures.lyapunov import run_benettin
from wallchaos.model.params import DEFAULTS, TRANSIENT, T_MAX, ParameterError
from wallchaos.model.walls import get_wall

__all__ = ["flow_convergence", "verdicts", "flow_verdicts", "section_residual", "PAPER_LOW_PHI", "CONVERGENCE_DT",
           "VERDICT_RULE", "PERIODIC_ORBIT", "CHAOS_SURVIVES", "NOT_CHAOTIC"]

#: The paper's low-Φ claims of chaos: (wall, Φ as the paper writes it, what it claims).
PAPER_LOW_PHI = (
    ("sawtooth", "19/64pi", "chaotic channel (Figs. 4–6)"),
    ("triangle", "3/16pi", "chaos near 3π/16 (Fig. 8)"),
    ("square", "1/4pi", "chaos near π/4 (Fig. 9)"),
)

#: The steps of the study.
CONVERGENCE_DT = (0.1, 0.05, 0.025, 0.0125)


def section_residual(y, theta, *, period_tol: float, max_period: int = config.MAX_PERIOD) -> tuple[int, float]:
    """(period, residual) of forward section points (y, θ).

    The residual of a shift k is max_n max(|y_{n+k} − y_n|, |θ_{n+k} − θ_n| wrapped). The
    period is the smallest k ≤ ``max_period`` whose residual is at most ``period_tol``
    (0 when none), and the residual reported is that k's, or the smallest over all k.
    """
    y = np.asarray(y, float)
    th = np.asarray(theta, float)
    best = math.inf
    for k in range(1, min(max_period, y.size // 2) + 1):
        dy = np.abs(y[k:] - y[:-k])
        dth = np.abs((th[k:] - th[:-k] + math.pi) % (2 * math.pi) - math.pi)
        r = float(max(dy.max(), dth.max()))
        if r <= period_tol:
            return k, r
        best = min(best, r)
    return 0, best


def flow_convergence(cases=PAPER_LOW_PHI, *, dts=CONVERGENCE_DT, methods=("rk4", "events"),
                     y0: float = DEFAULTS["y0"], t_max: float = T_MAX, transient: float = TRANSIENT,
                     period_tol: float = 1e-6, lyapunov: bool = True, progress: bool = False) -> xr.Dataset:
    """The convergence table: every (case, method, Δt) run's section spread, period and λ⊥.

    ``cases`` are (wall, Φ, claim) triples (default the paper's low-Φ claims). Returns a
    Dataset on dimensions ``case``, ``method``, ``dt`` with ``spread``, ``period``,
    ``residual``, ``lambda_t`` (NaN when ``lyapunov`` is False), ``crossings``, and for
    events ``switches``, ``sliding``, ``unlocated``.
    """
    if not 0.0 <= transient < 1.0:
        raise ParameterError(f"transient must be in [0, 1), got {transient!r}")
    cases = list(cases)
    dts = [float(d) for d in dts]
    shape = (len(cases), len(methods), len(dts))
    out = {name: np.full(shape, np.nan) for name in
           ("spread", "period", "residual", "lambda_t", "crossings", "switches", "sliding", "unlocated")}
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=int(np.prod(shape)), desc="convergence")
    for a, (wall_name, phi, _claim) in enumerate(cases):
        wall = get_wall(wall_name)
        for b, method in enumerate(methods):
            for c, dt in enumerate(dts):
                steps = resolve_steps(dt, None, t_max)
                sec = batch_section(wall, phi=phi, y0=y0, dt=dt, steps=steps, method=method, parallel=False)
                fwd = sec["direction"].values == FORWARD
                yv, tv = sec["y"].values[fwd], sec["theta"].values[fwd]
                keep = slice(int(transient * yv.size), None)
                yv, tv = yv[keep], tv[keep]
                out["crossings"][a, b, c] = yv.size
                if yv.size >= 4:
                    out["spread"][a, b, c] = float(np.ptp(yv))
                    out["period"][a, b, c], out["residual"][a, b, c] = section_residual(yv, tv, period_tol=period_tol)
                if method == "events":
                    out["switches"][a, b, c] = int(sec["switches"].values[0])
                    out["sliding"][a, b, c] = int(sec["sliding_segments"].values[0])
                    out["unlocated"][a, b, c] = int(sec["unlocated_switches"].values[0])
                if lyapunov:
                    runs = batch_runs(phi=phi, y0=y0, dt=dt)
                    res_l = run_benettin(wall, runs, np.array([steps]), transient=transient, method=method)
                    out["lambda_t"][a, b, c] = float(res_l["transverse"][0])
                if bar is not None:
                    bar.update(1)
    if bar is not None:
        bar.close()
    dims = ("case", "method", "dt")
    ds = xr.Dataset({k: (dims, v) for k, v in out.items()},
                    coords={"case": [f"{w} {p}" for w, p, _ in cases], "method": list(methods), "dt": dts,
                            "wall": ("case", [w for w, _, _ in cases]), "phi": ("case", [p for _, p, _ in cases]),
                            "claim": ("case", [c for _, _, c in cases])},
                    attrs={"y0": y0, "t_max": t_max, "transient": transient, "period_tol": period_tol})
    ds["spread"].attrs["units"] = "length"
    ds["residual"].attrs["units"] = "length or rad"
    ds["lambda_t"].attrs["units"] = "1/time"
    ds["dt"].attrs["units"] = "time"
    return ds


#: The verdicts of :func:`flow_verdicts`, in the order the rule tries them.
PERIODIC_ORBIT = "periodic orbit"
CHAOS_SURVIVES = "chaos survives"
NOT_CHAOTIC = "aperiodic, not chaotic"

#: The rule, as the report states it.
VERDICT_RULE = ("read off the event-located runs at the finest Δt: if the section repeats (a period k ≤ 64 with "
                "every |P_(n+k) − P_n| ≤ period_tol, P = (y, θ)), the motion is a periodic orbit of the flow and "
                "any irregularity the fixed step shows is its step-phase jitter; otherwise, if λ⊥ > {z:g} at every "
                "Δt with events, the chaos survives Δt → 0; otherwise the motion is aperiodic but not chaotic")


def flow_verdicts(table: xr.Dataset, *, lambda_zero: float = config.LYAP_ZERO) -> dict[str, tuple[str, str]]:
    """``{case: (verdict, sentence)}``: what the event-located flow does as Δt → 0 (:data:`VERDICT_RULE`)."""
    out = {}
    ev = table.sel({"method": "events"})
    fine = ev.isel(dt=int(np.argmin(table["dt"].values)))
    for case in table["case"].values:
        f = fine.sel(case=case)
        spreads = ev["spread"].sel(case=case).values
        lams = ev["lambda_t"].sel(case=case).values
        period = int(f["period"]) if np.isfinite(f["period"]) else 0
        lam = float(f["lambda_t"])
        if period > 0:
            verdict = PERIODIC_ORBIT
            text = (f"collapses onto a periodic orbit: period {period}, section repeats to "
                    f"{float(f['residual']):.1e}")
            if np.isfinite(lam) and lam > lambda_zero:
                text += (f" (but the two-trajectory λ⊥ = {lam:.3f} > 0 at Δt = {float(f['dt']):g} contradicts the "
                         "repeating section: a flagged measurement, not a property of the flow)")
        elif np.isfinite(lams).all() and (lams > lambda_zero).all():
            verdict = CHAOS_SURVIVES
            text = f"chaos survives: no period, λ⊥ = {lam:.3f} > 0 at every Δt"
        else:
            verdict = NOT_CHAOTIC
            text = (f"aperiodic but not chaotic at the finest Δt (λ⊥ = {lam:.3f}, residual "
                    f"{float(f['residual']):.1e}; spread {spreads[0]:.3g} → {spreads[-1]:.3g})")
        out[str(case)] = (verdict, text)
    return out


def verdicts(table: xr.Dataset, *, lambda_zero: float = config.LYAP_ZERO) -> dict[str, str]:
    """One sentence per case: what the event-located flow does as Δt → 0 (see :func:`flow_verdicts`)."""
    return {case: text for case, (_, text) in flow_verdicts(table, lambda_zero=lambda_zero).items()}
