"""The paper's claims, set beside what this project measures.

Each check reads the measures the data functions of :mod:`wallchaos.measures` computed
(distinct values and periods per run, spreads, bands and jumps per Φ column, drift of the
runs, ...) and returns a :class:`Claim`: what the paper says, what was found (with the
numbers), and a verdict. The rules that turn numbers into verdicts are fixed here, once,
and printed in the report (:data:`RULES`); nothing is tuned to make a claim agree.

Verdicts: ``agrees``, ``differs`` (the finding says how), ``cannot be decided`` (the
figure or the measures do not settle it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from wallchaos.config import LYAP_ZERO
from wallchaos.model.params import format_phi

__all__ = ["Claim", "evaluate", "RULES", "AGREES", "DIFFERS", "UNDECIDED", "column_summary",
           "irregular_onset", "visible_onset", "disconnects", "sharp_transitions", "band_doublings",
           "full_chaos_onset", "PHI_TOL", "LYAPUNOV_POINTS", "lyapunov_at"]

#: (wall, Φ) where the claims read the transverse Lyapunov exponent of the nine runs.
LYAPUNOV_POINTS = (("sawtooth", math.pi / 64), ("sawtooth", 19 * math.pi / 64), ("triangle", 3 * math.pi / 16),
                   ("square", math.pi / 4))

AGREES = "agrees"
DIFFERS = "differs"
UNDECIDED = "cannot be decided"

#: A Φ the paper names is matched by a measured one within this distance (half the
#: paper's coarsest step, π/16).
PHI_TOL = math.pi / 32

#: Width of the Φ window in which a feature is looked for around the paper's value.
PHI_WINDOW = math.pi / 16

#: A run is *irregular* when no period up to MAX_PERIOD repeats (period 0) and its values
#: are not still converging (settling ratio ≥ this).
SETTLED_RATIO = 0.5

#: Fraction of runs that must be irregular (or visibly chaotic) over [Φ, Φ + PHI_TOL]
#: for Φ to count as the onset of chaos.
ONSET_FRACTION = 0.75

#: A run's chaos is *visible* in the diagram when its spread is at least this fraction of
#: the diagram's whole value range.
VISIBLE_FRACTION = 0.01

#: A jump between neighbouring columns is a *disconnect* when it is at least this
#: fraction of the value range and DISCONNECT_MEDIAN times the median jump.
DISCONNECT_FRACTION = 0.05
DISCONNECT_MEDIAN = 10.0

#: A change of column spread by at least this factor from one column to the next is a
#: *sharp transition*.
SHARP_FACTOR = 10.0

#: Full chaos: every column from there to π spreads over at least this fraction of the
#: diagram's largest column spread.
FULL_CHAOS_FRACTION = 0.5

RULES = [
    "A Φ named by the paper is matched when the measured Φ lies within π/32 of it (half the "
    "paper's coarsest step, π/16); features are looked for within ±π/16 of the paper's Φ.",
    f"A run is irregular when its section values after the transient repeat with no period up to "
    f"the longest looked for, and the spread of their second half is at least {SETTLED_RATIO:g} times "
    f"that of the first (it is not still converging). Irregular means chaotic or quasi-periodic: "
    f"the section values alone do not tell the two apart.",
    f"Chaos at a Φ the paper names is decided by the largest transverse Lyapunov exponent λ⊥ "
    f"(wallchaos.measures, two-trajectory method) of the nine runs there: chaotic when λ⊥ > "
    f"{LYAP_ZERO:g} for most runs, not chaotic when λ⊥ ≤ {LYAP_ZERO:g} for every run, "
    f"undecided in between.",
    f"Chaos starts at the least Φ from which at least {100 * ONSET_FRACTION:g} % of the runs are "
    f"irregular over [Φ, Φ + π/32]; it is visible in the diagram when the runs' spread is also at "
    f"least {100 * VISIBLE_FRACTION:g} % of the diagram's value range.",
    f"A disconnect is a jump (Hausdorff distance between the value sets of neighbouring Φ columns) "
    f"of at least {100 * DISCONNECT_FRACTION:g} % of the value range and {DISCONNECT_MEDIAN:g} times "
    f"the diagram's median jump.",
    f"A sharp transition is a change of a column's spread by a factor of at least {SHARP_FACTOR:g} "
    f"from one Φ column to the next, the wider of the two being visible (as above).",
    "Period doubling is a column's number of bands (clusters of values separated by gaps wider than "
    "the band gap) going 1 → 2 → 4 as Φ grows.",
    f"Full chaos starts at the least Φ from which every column spreads over at least "
    f"{100 * FULL_CHAOS_FRACTION:g} % of the diagram's largest column spread.",
    "A run drifts backwards when its mean x velocity after the transient time is negative.",
]


@dataclass
class Claim:
    """One of the paper's claims and what this project found."""

    key: str
    paper: str
    finding: str
    verdict: str
    figures: list = field(default_factory=list)
    numbers: dict = field(default_factory=dict)

    def as_dict(self) -> dict:
        return {"key": self.key, "paper": self.paper, "finding": self.finding, "verdict": self.verdict,
                "figures": list(self.figures), "numbers": _plain(self.numbers)}


def _plain(obj):
    if isinstance(obj, dict):
        return {k: _plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_plain(v) for v in obj]
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (np.floating, float)):
        return None if not math.isfinite(float(obj)) else float(obj)
    return obj


def _pi(phi) -> str:
    """Φ in units of π, as the report prints measured values."""
    return "—" if phi is None or not np.isfinite(phi) else f"{phi / math.pi:.3f}π"


# --- measures over a bifurcation dataset --------------------------------------------------


def _range(ds) -> float:
    v = ds[ds.attrs.get("primary", ds.attrs["value"])].values
    v = v[np.isfinite(v)]
    return float(v.max() - v.min()) if v.size else 0.0


def _irregular(ds) -> np.ndarray:
    settling = np.nan_to_num(ds["settling"].values, nan=0.0)
    return (ds["period"].values == 0) & (ds["n_kept"].values > 0) & (settling >= SETTLED_RATIO)


def _visible(ds) -> np.ndarray:
    return _irregular(ds) & (np.nan_to_num(ds["spread_run"].values) >= VISIBLE_FRACTION * _range(ds))


def _onset(ds, mask_runs: np.ndarray, phi_from: float = 0.0) -> float:
    phis = ds["phi"].values
    frac = mask_runs.mean(axis=1)
    for i, p in enumerate(phis):
        if p < phi_from:
            continue
        win = (phis >= p) & (phis <= p + PHI_TOL + 1e-12)
        if frac[win].mean() >= ONSET_FRACTION and frac[i] >= ONSET_FRACTION:
            return float(p)
    return math.nan


def irregular_onset(ds, phi_from: float = 0.0) -> float:
    """The least Φ (≥ ``phi_from``) from which most runs are irregular (see :data:`RULES`)."""
    return _onset(ds, _irregular(ds), phi_from)


def visible_onset(ds, phi_from: float = 0.0) -> float:
    """The least Φ (≥ ``phi_from``) from which most runs are visibly chaotic."""
    return _onset(ds, _visible(ds), phi_from)


def disconnects(ds, y0: float | None = None) -> list[tuple[float, float]]:
    """(Φ, jump) of every disconnect, for the whole column or for one initial state."""
    jump = ds["jump"].values if y0 is None else ds["jump_run"].sel(y0=y0).values
    ok = np.isfinite(jump)
    if not ok.any():
        return []
    med = float(np.median(jump[ok]))
    lim = max(DISCONNECT_FRACTION * _range(ds), DISCONNECT_MEDIAN * med)
    phis = ds["phi"].values
    return [(float(phis[i]), float(jump[i])) for i in np.flatnonzero(ok & (jump >= lim))]


def sharp_transitions(ds) -> list[tuple[float, float]]:
    """(Φ, factor) where the column spread changes by SHARP_FACTOR or more from the previous column."""
    sp = np.nan_to_num(ds["spread"].values, nan=0.0)
    floor = max(1e-6 * _range(ds), 1e-12)
    sp = np.maximum(sp, floor)
    ratio = np.maximum(sp[1:] / sp[:-1], sp[:-1] / sp[1:])
    # Only changes the diagram shows: the wider of the two columns must be visible.
    seen = np.maximum(sp[1:], sp[:-1]) >= VISIBLE_FRACTION * _range(ds)
    phis = ds["phi"].values
    return [(float(phis[i + 1]), float(ratio[i])) for i in np.flatnonzero((ratio >= SHARP_FACTOR) & seen)]


def band_doublings(ds, phi_from: float, phi_to: float) -> dict:
    """The least Φ in [phi_from, phi_to] at which the column first holds 2, 4 and ≥ 8 bands."""
    phis = ds["phi"].values
    nb = ds["n_bands"].values
    out = {}
    for target in (2, 4, 8):
        sel = np.flatnonzero((phis >= phi_from) & (phis <= phi_to) & (nb >= target))
        out[target] = float(phis[sel[0]]) if sel.size else math.nan
    return out


def full_chaos_onset(ds) -> float:
    """The least Φ from which every column spreads over FULL_CHAOS_FRACTION of the largest spread."""
    sp = np.nan_to_num(ds["spread"].values, nan=0.0)
    lim = FULL_CHAOS_FRACTION * sp.max()
    ok = sp >= lim
    phis = ds["phi"].values
    # The last column that fails, and the one after it.
    fails = np.flatnonzero(~ok)
    if fails.size == 0:
        return float(phis[0])
    if fails[-1] == phis.size - 1:
        return math.nan
    return float(phis[fails[-1] + 1])


def _nearest(ds, phi) -> int:
    return int(np.argmin(np.abs(ds["phi"].values - phi)))


def _window(ds, phi, half=PHI_WINDOW) -> np.ndarray:
    phis = ds["phi"].values
    idx = np.flatnonzero(np.abs(phis - phi) <= half + 1e-12)
    return idx if idx.size else np.array([_nearest(ds, phi)])


def _closest(events, phi):
    if not events:
        return None
    return min(events, key=lambda e: abs(e[0] - phi))


def column_summary(ds, phi) -> dict:
    """The measures of the column nearest ``phi``, for the report's tables."""
    i = _nearest(ds, phi)
    col = ds.isel(phi=i)
    irr = _irregular(ds)[i]
    return {
        "phi": float(col["phi"]),
        "runs": int(col.sizes["y0"]),
        "irregular_runs": int(irr.sum()),
        "periodic_runs": int((col["period"].values > 0).sum()),
        "periods": sorted({int(p) for p in col["period"].values if p > 0}),
        "n_distinct": int(col["n_distinct"]),
        "n_bands": int(col["n_bands"]),
        "spread": float(col["spread"]),
        "median_run_spread": float(np.nanmedian(col["spread_run"].values)) if np.isfinite(
            col["spread_run"].values).any() else math.nan,
        "n_groups": int(col["n_groups"]),
        "drifting_back": int(col["n_drifting_back"]),
        "backward_only": int(col["n_backward_only"]),
        "looping": int(col["n_mixed"]),
        "no_crossing": int(col["n_no_crossing"]),
    }


def _fmt(x, digits=3) -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "—"
    return f"{x:.{digits}g}"


def lyapunov_at(lyap, wall: str, phi: float) -> dict | None:
    """The nine runs' transverse exponents λ⊥ at (wall, Φ), and what they say of chaos."""
    if lyap is None:
        return None
    sel = (lyap["wall"].values == wall) & np.isclose(lyap["phi"].values, phi, rtol=0, atol=1e-12)
    if not sel.any():
        return None
    lam = lyap["lyapunov_transverse"].values[sel]
    chaotic = int((lam > LYAP_ZERO).sum())
    if chaotic > lam.size / 2:
        word = "chaotic"
    elif chaotic == 0:
        word = "not chaotic"
    else:
        word = "mixed"
    return {"lambda_max": float(lam.max()), "lambda_min": float(lam.min()), "chaotic_runs": chaotic,
            "runs": int(lam.size), "reading": word}


def _lyap_text(L, phi) -> str:
    return (f" Transverse Lyapunov exponents at Φ = {format_phi(phi)}: λ⊥ from {L['lambda_min']:.3g} to "
            f"{L['lambda_max']:.3g} per unit time, {L['chaotic_runs']} of {L['runs']} runs above {LYAP_ZERO:g}: "
            f"{L['reading']}.")


def _lyap_verdict(L, fallback: str) -> str:
    if L is None:
        return fallback
    return {"chaotic": AGREES, "not chaotic": DIFFERS}.get(L["reading"], UNDECIDED)


def _read_by_exponent(finding: str, L, phi: float, not_chaotic: str, unknown: str) -> tuple[str, str]:
    """Aperiodic motion was found: let the exponents at Φ decide chaos (UNDECIDED without them)."""
    if L is None:
        return finding + unknown, UNDECIDED
    finding += _lyap_text(L, phi)
    if L["reading"] == "not chaotic":
        finding += not_chaotic
    return finding, _lyap_verdict(L, UNDECIDED)


# --- the claims ---------------------------------------------------------------------------


def _claim_channel(saw, fig, lyap=None) -> Claim:
    phi = 19 * math.pi / 64
    c = column_summary(saw, phi)
    rng = _range(saw)
    narrow = c["median_run_spread"] < VISIBLE_FRACTION * rng
    irregular = c["irregular_runs"] >= ONSET_FRACTION * c["runs"]
    # "Most pronounced": is the channel at 19π/64 the widest within ±π/16?
    phis = saw["phi"].values
    sp = np.where(_irregular(saw), saw["spread_run"].values, np.nan)
    col_sp = np.array([np.nanmedian(r) if np.isfinite(r).any() else np.nan for r in sp])
    win = _window(saw, phi)
    narrow_win = win[np.isfinite(col_sp[win]) & (col_sp[win] < VISIBLE_FRACTION * rng)]
    widest = float(phis[narrow_win[np.argmax(col_sp[narrow_win])]]) if narrow_win.size else math.nan
    finding = (f"At Φ = {_pi(c['phi'])}, {c['irregular_runs']} of {c['runs']} runs are irregular (no period up "
               f"to the longest looked for) and {c['n_distinct']} distinct section values remain after the "
               f"transient, all within a channel {_fmt(c['median_run_spread'])} wide (median run spread; "
               f"the diagram spans {_fmt(rng)}).")
    if narrow_win.size:
        finding += (f" Within ±π/16 the irregular channel is widest at Φ = {_pi(widest)} "
                    f"({_fmt(np.nanmax(col_sp[narrow_win]))}).")
    L = lyapunov_at(lyap, "sawtooth", phi)
    if narrow and irregular:
        finding += " A narrow, stable channel with aperiodic motion inside it, as described."
        if np.isfinite(widest) and abs(widest - phi) > PHI_TOL:
            finding += " 'Most pronounced at 19π/64' is not borne out."
        finding, verdict = _read_by_exponent(finding, L, phi, " The motion in the channel is aperiodic but not chaotic.",
                                             " Whether that motion is chaotic or quasi-periodic these measures "
                                             "cannot tell.")
    else:
        verdict = DIFFERS
    return Claim("sawtooth_channel", "Sawtooth: the path stays in a very narrow, stable channel but is chaotic "
                 "within it, most pronounced near Φ ≈ 19π/64.", finding, verdict, fig,
                 {**c, "widest_channel_phi_in_window": widest, "value_range": rng, "lyapunov": L})


def _claim_low_phi(saw, fig, lyap=None) -> Claim:
    phis = saw["phi"].values
    low = phis < 19 * math.pi / 64
    irr = _irregular(saw)[low]
    vis = _visible(saw)[low]
    hidden = irr & ~vis
    n = int(irr.size)
    finding = (f"For Φ < 19π/64 ({int(low.sum())} columns, {n} runs), {int(irr.sum())} runs are irregular, "
               f"{int(hidden.sum())} of them with a spread below {100 * VISIBLE_FRACTION:g} % of the diagram's "
               f"range: irregular but invisible at the diagram's scale.")
    L = lyapunov_at(lyap, "sawtooth", math.pi / 64)
    if hidden.sum() > 0:
        finding += " Aperiodic motion that looks stable exists."
        finding, verdict = _read_by_exponent(finding, L, math.pi / 64, " It is aperiodic, not chaotic.",
                                             " Chaotic or quasi-periodic, these measures cannot tell.")
    else:
        verdict = DIFFERS
    return Claim("sawtooth_low_phi", "Sawtooth: chaotic behaviour even at low Φ where the path appears stable "
                 "(perhaps because of the sharp corners).", finding, verdict, fig,
                 {"runs": n, "irregular": int(irr.sum()), "irregular_invisible": int(hidden.sum()), "lyapunov": L})


def _claim_dies_down(bifs, figs) -> Claim:
    first = {"sawtooth": 19 * math.pi / 64, "triangle": 3 * math.pi / 16, "square": math.pi / 4}
    parts, nums, verdicts = [], {}, []
    unseen = []
    for name, ds in bifs.items():
        phis = ds["phi"].values
        irr = _irregular(ds)
        sp = np.where(irr, ds["spread_run"].values, np.nan)
        before = (phis >= first[name]) & (phis <= math.pi / 2 - PHI_WINDOW)
        around = np.abs(phis - math.pi / 2) <= PHI_TOL + 1e-12
        s_before = float(np.nanmedian(sp[before])) if np.isfinite(sp[before]).any() else math.nan
        s_around = float(np.nanmedian(sp[around])) if np.isfinite(sp[around]).any() else math.nan
        f_before = float(irr[before].mean()) if before.any() else math.nan
        f_around = float(irr[around].mean()) if around.any() else math.nan
        later = visible_onset(ds, math.pi / 2 + PHI_TOL)
        died = (np.isfinite(s_before) and (not np.isfinite(s_around) or s_around <= 0.5 * s_before)) or (
            np.isfinite(f_before) and f_around <= 0.5 * f_before)
        verdicts.append(died and np.isfinite(later))
        if not np.isfinite(visible_onset(ds)) or visible_onset(ds) > math.pi / 2:
            unseen.append(name)
        parts.append(f"{name}: irregular runs {100 * f_before:.0f} % → {100 * f_around:.0f} %, median irregular "
                     f"spread {_fmt(s_before)} → {_fmt(s_around)} (from [{format_phi(first[name])}, π/2 − π/16] "
                     f"to π/2 ± π/32): {'dies down' if died else 'does not die down'}; visible chaos again from "
                     f"Φ = {_pi(later)}")
        nums[name] = {"irregular_before": f_before, "irregular_around": f_around, "spread_before": s_before,
                      "spread_around": s_around, "visible_chaos_after": later}
    verdict = AGREES if all(verdicts) else DIFFERS
    if unseen:
        parts.append(f"no chaos is visible at the diagrams' scale below π/2 on the {', '.join(unseen)} wall(s), so "
                     "at that scale there is nothing to die down; the irregularity below π/2 lies in narrow channels")
    return Claim("dies_down_half_pi", "All three walls: the chaotic patterns die down around Φ ≈ π/2; after that "
                 "all three undergo a transition to chaos.", "; ".join(parts) + ".", verdict, figs, nums)


def _claim_sawtooth_doubling(saw, fig) -> Claim:
    paper = 121 * math.pi / 128
    d = band_doublings(saw, math.pi / 2, paper + PHI_WINDOW)
    full = full_chaos_onset(saw)
    cascade = np.isfinite(d[2]) and np.isfinite(d[4]) and d[2] < d[4]
    finding = (f"Bands per column go 1 → 2 at Φ = {_pi(d[2])}, → 4 at {_pi(d[4])}, → 8 or more at {_pi(d[8])}; "
               f"full chaos (every later column spreads over ≥ {100 * FULL_CHAOS_FRACTION:g} % of the widest) "
               f"from Φ = {_pi(full)} (paper: {_pi(paper)}).")
    near = np.isfinite(full) and abs(full - paper) <= PHI_TOL
    if cascade and near:
        verdict = AGREES
    else:
        verdict = DIFFERS
        if not cascade:
            finding += " No 1 → 2 → 4 band doubling was found."
        if not near:
            finding += " Full chaos starts elsewhere."
    return Claim("sawtooth_period_doubling", "Sawtooth: a period-doubling bifurcation diagram; the full "
                 "transition to chaos at Φ ≈ 121π/128.", finding, verdict, fig,
                 {"two_bands": d[2], "four_bands": d[4], "eight_bands": d[8], "full_chaos": full})


def _claim_backward(saw, path, figs) -> Claim:
    paper = 15 * math.pi / 16
    c = column_summary(saw, paper)
    phis = saw["phi"].values
    back_cols = phis[saw["n_drifting_back"].values > 0]
    finding = (f"At Φ = {_pi(c['phi'])}, {c['drifting_back']} of {c['runs']} runs drift in −x after the "
               f"transient ({c['looping']} cross the section both ways, {c['backward_only']} only backwards).")
    if back_cols.size:
        finding += (f" Runs drifting in −x occur only for Φ ≥ {_pi(back_cols.min())} "
                    f"({back_cols.size} of {phis.size} columns), not regardless of Φ.")
    nums = dict(c)
    if path is not None:
        vx = float(path["late_x_speed"])
        turn = float(path["late_turn_rate"])
        finding += (f" The path drawn (y0 = {path.attrs['y0']:g}) moves at mean dx/dt = {vx:.3f} and turns at mean "
                    f"dθ/dt = {turn:.3f} rad per unit time ({'counter-clockwise' if turn > 0 else 'clockwise'}).")
        nums.update(path_x_speed=vx, path_turn_rate=turn, path_y0=float(path.attrs["y0"]))
    verdict = AGREES if c["drifting_back"] > 0 else DIFFERS
    if verdict == AGREES and path is not None and float(path["late_x_speed"]) < 0 and float(path["late_turn_rate"]) < 0:
        verdict = DIFFERS
        finding += " It does drive backwards, but turning clockwise, not counter-clockwise."
    return Claim("sawtooth_backward", "Sawtooth at Φ = 15π/16: the robot moves in the negative direction, turning "
                 "counter-clockwise in ellipses; perhaps another attractor regardless of Φ.", finding, verdict, figs,
                 {**nums, "first_backward_phi": float(back_cols.min()) if back_cols.size else math.nan})


def _claim_first_chaos(ds, name, paper, paper_text, fig, lyap=None) -> Claim:
    onset = irregular_onset(ds)
    vis = visible_onset(ds)
    finding = (f"Irregular runs dominate from Φ = {_pi(onset)}; chaos visible at the diagram's scale from "
               f"Φ = {_pi(vis)} (paper: {_pi(paper)}).")
    near = [p for p in (onset, vis) if np.isfinite(p) and abs(p - paper) <= PHI_TOL]
    if near:
        verdict = AGREES
    else:
        verdict = DIFFERS
        for label, p in (("irregularity", onset), ("visible chaos", vis)):
            if np.isfinite(p):
                finding += f" The onset of {label} is {'earlier' if p < paper else 'later'} by {_pi(abs(p - paper))}."
    L = lyapunov_at(lyap, name, paper)
    if L is not None:
        finding += _lyap_text(L, paper)
        # The exponent decides whether the motion at the paper's Φ is chaos at all.
        if L["reading"] == "not chaotic":
            verdict = DIFFERS
        elif L["reading"] == "chaotic" and verdict == DIFFERS and not np.isfinite(vis):
            verdict = UNDECIDED
    return Claim(f"{name}_first_chaos", paper_text, finding, verdict, fig,
                 {"irregular_onset": onset, "visible_onset": vis, "paper": paper, "lyapunov": L})


def _claim_disconnect(ds, name, paper, paper_text, fig, y0=None) -> Claim:
    key = f"{name}_disconnect" + ("" if y0 is None else "_y0")
    if y0 is not None and not np.isclose(ds["y0"].values, y0).any():
        return Claim(key, paper_text, f"No run of the diagram starts from (0, {y0:g}, 0).", UNDECIDED, fig)
    events = disconnects(ds, y0)
    near = _closest(events, paper)
    who = "the column" if y0 is None else f"the run from (0, {y0:g}, 0)"
    listing = ", ".join(f"{_pi(p)} (jump {_fmt(j)})" for p, j in events[:8]) or "none"
    finding = f"Disconnects of {who}: {listing}{' …' if len(events) > 8 else ''}."
    nums = {"disconnects": events, "paper": paper}
    if near is not None:
        i = _nearest(ds, near[0])
        finding += (f" Nearest to {_pi(paper)}: Φ = {_pi(near[0])}, where the runs fall into "
                    f"{int(ds['n_groups'].values[i])} attractor group(s)"
                    f"{'' if i == 0 else ' (' + str(int(ds['n_groups'].values[i - 1])) + ' just before)'}.")
        nums["nearest"] = near
    verdict = AGREES if near is not None and abs(near[0] - paper) <= PHI_TOL else DIFFERS
    return Claim(key, paper_text, finding, verdict, fig, nums)


def _claim_sharp(ds, paper, fig) -> Claim:
    events = sharp_transitions(ds)
    win = [e for e in events if abs(e[0] - paper) <= PHI_WINDOW + 1e-12]
    near = _closest(events, paper)
    listing = ", ".join(f"{_pi(p)} (×{f:.0f})" for p, f in win) or "none"
    finding = (f"Sharp changes of the column spread (factor ≥ {SHARP_FACTOR:g} between neighbouring columns) "
               f"within ±π/16 of 3π/4: {listing}.")
    if near is not None:
        finding += f" Nearest to 3π/4: Φ = {_pi(near[0])} (×{near[1]:.0f})."
    verdict = AGREES if near is not None and abs(near[0] - paper) <= PHI_TOL else DIFFERS
    return Claim("square_sharp_transition", "Square: a very sharp transition around Φ = 3π/4 ≈ 2.3.", finding,
                 verdict, fig, {"in_window": win, "nearest": near})


def _claim_curl(att, fig) -> Claim:
    groups = [int(g) for g in att["n_groups"].values]
    phis = [float(p) for p in att["phi"].values]
    finding = "; ".join(f"at Φ = {_pi(p)} the nine runs land on {g} attractor group(s)" for p, g in zip(phis, groups))
    finding += (". Whether two attractors 'curl around each other' is a matter of shape in the 3-D view, "
                "not settled by these measures.")
    verdict = UNDECIDED if max(groups) >= 2 else DIFFERS
    if verdict == DIFFERS:
        finding += " No Φ shown has two attractors."
    return Claim("square_two_attractors_3d", "Square: two strange attractors (runs from different initial states) "
                 "that curl around each other in 3-D.", finding, verdict, fig, {"phi": phis, "n_groups": groups})


def _claim_r_sweep(sweep, fig) -> Claim:
    rs = sweep["r"].values
    s = sweep["late_mean_s"].values
    order = np.argsort(rs)
    mono = bool(np.all(np.diff(s[order]) > 0))
    listing = ", ".join(f"r = {r:g}: {v:.2f}" for r, v in zip(rs[order], s[order]))
    finding = ("Mean reading s after the transient: " + listing
               + (" — it grows with r: a smaller r keeps the robot closer to the wall." if mono else
                  " — not monotone in r."))
    return Claim("r_sweep", "Φ = π/64, R = 4: decreasing r makes the robot follow the wall more closely.", finding,
                 AGREES if mono else DIFFERS, fig, {"r": rs.tolist(), "mean_s": s.tolist()})


def _claim_r_extremes(ext, fig) -> Claim:
    R = float(ext.attrs["R"])
    parts, ok, nums = [], [], {}
    for i, r in enumerate(ext["r"].values):
        row = ext.isel(r=i)
        tmax, tmin = float(row["turn_max"]), float(row["turn_min"])
        rate, ext_late, vx = float(row["late_turn_rate"]), float(row["late_extent"]), float(row["late_x_speed"])
        straight = abs(rate) < 1e-3
        circles = abs(rate) > 1e-2 and ext_late < 4 * R
        kind = "a straight line" if straight else "circles" if circles else "neither circles nor a straight line"
        if r == R:
            rule = tmax <= 1e-12
            parts.append(f"r = R = {r:g}: largest dθ/dt = {tmax:.3g} "
                         f"(never counter-clockwise: {'yes' if rule else 'no'}); after the transient it drives "
                         f"{kind} (dθ/dt = {rate:.3g}, dx/dt = {vx:.3g})")
        else:
            rule = tmin >= -1e-12
            parts.append(f"r = {r:g}: least dθ/dt = {tmin:.3g} (never clockwise: {'yes' if rule else 'no'}); "
                         f"after the transient it drives {kind} (dθ/dt = {rate:.3g}, extent {ext_late:.3g})")
        ok.append(rule and (straight or circles))
        nums[f"r={r:g}"] = {"turn_max": tmax, "turn_min": tmin, "late_turn_rate": rate, "late_extent": ext_late,
                            "late_x_speed": vx}
    return Claim("r_extremes", "r = R: the robot never turns counter-clockwise; r = 0: only counter-clockwise; "
                 "both tend to go in circles or drive off in a straight line.", "; ".join(parts) + ".",
                 AGREES if all(ok) else DIFFERS, fig, nums)


def _claim_cobweb(cob, fig) -> Claim:
    raw = cob["raw"].values
    c = float(cob.attrs["log_shift"])
    finding = (f"Φ = {format_phi(float(cob.attrs['phi']))}: {raw.size} forward section values from {raw.min():.5f} to "
               f"{raw.max():.5f}; every y + {c:g} > 0, so log(y + {c:g}) is defined for this run.")
    return Claim("cobweb_shift", f"Cobweb of the sawtooth section drawn as log(y + {c:g}) to make the lower left "
                 "readable.", finding, AGREES, fig, {"min_y": float(raw.min()), "max_y": float(raw.max())})


def evaluate(data: dict, figures: dict) -> list[Claim]:
    """All claims, from the reproduction's datasets.

    Parameters
    ----------
    data : dict of xarray.Dataset
        Keys ``bif_sawtooth``, ``bif_triangle``, ``bif_square`` (bifurcation data), and,
        when present, ``lyapunov`` (see :data:`LYAPUNOV_POINTS`), ``channel``, ``backward``, ``attractors``, ``r_sweep``,
        ``r_extremes``, ``cobweb``. A missing key skips its claims; a
        cobweb whose shift failed is passed as the error message under
        ``cobweb_error``.
    figures : dict
        Figure names by data key, for the report's references.
    """
    f = lambda *keys: [figures[k] for k in keys if k in figures]  # noqa: E731
    saw, tri, sq = data["bif_sawtooth"], data["bif_triangle"], data["bif_square"]
    lyap = data.get("lyapunov")
    out = [
        _claim_channel(saw, f("channel", "bif_sawtooth"), lyap),
        _claim_low_phi(saw, f("bif_sawtooth"), lyap),
        _claim_dies_down({"sawtooth": saw, "triangle": tri, "square": sq},
                         f("bif_sawtooth", "bif_triangle", "bif_square")),
        _claim_sawtooth_doubling(saw, f("bif_sawtooth")),
        _claim_backward(saw, data.get("backward"), f("backward", "bif_sawtooth")),
        _claim_first_chaos(tri, "triangle", 3 * math.pi / 16, "Triangle: the first chaotic behaviour around "
                           "Φ ≈ 3π/16.", f("bif_triangle"), lyap),
        _claim_disconnect(tri, "triangle", 3 * math.pi / 4, "Triangle: a sharp disconnect near Φ ≈ 3π/4, which "
                          "appears to indicate a second attractor.", f("bif_triangle")),
        _claim_first_chaos(sq, "square", math.pi / 4, "Square: the first expression of chaos around Φ ≈ π/4.",
                           f("bif_square"), lyap),
        _claim_disconnect(sq, "square", 49 * math.pi / 64, "Square: a disconnect around Φ ≈ 49π/64 with the "
                          "initial state (0, −2, 0).", f("bif_square"), y0=-2.0),
        _claim_sharp(sq, 3 * math.pi / 4, f("bif_square")),
    ]
    if "attractors" in data:
        out.append(_claim_curl(data["attractors"], f("attractors")))
    if "r_extremes" in data:
        out.append(_claim_r_extremes(data["r_extremes"], f("r_extremes")))
    if "r_sweep" in data:
        out.append(_claim_r_sweep(data["r_sweep"], f("r_sweep")))
    if "cobweb" in data:
        out.append(_claim_cobweb(data["cobweb"], f("cobweb")))
    elif "cobweb_error" in data:
        out.append(Claim("cobweb_shift", "Cobweb of the sawtooth section drawn as log(y + 2.65).",
                         f"The shift cannot be applied to this run: {data['cobweb_error']}", DIFFERS, f("cobweb")))
    return out


def summary_rows(data: dict) -> list[dict]:
    """The measures of the columns the paper names, one row per (wall, Φ), for the report."""
    named = {"bif_sawtooth": (math.pi / 64, 19 * math.pi / 64, math.pi / 2, 121 * math.pi / 128, 15 * math.pi / 16),
             "bif_triangle": (3 * math.pi / 16, math.pi / 2, 3 * math.pi / 4),
             "bif_square": (math.pi / 4, math.pi / 2, 3 * math.pi / 4, 49 * math.pi / 64)}
    rows = []
    for key, phis in named.items():
        ds = data.get(key)
        if ds is None:
            continue
        for p in phis:
            rows.append({"wall": ds.attrs["wall"], "value": ds.attrs["value"], "paper_phi": format_phi(p),
                         **column_summary(ds, p)})
    return rows


