"""Control experiments: many random starts of a controlled robot, and what each achieved.

:func:`control_experiment` finds the period-1 orbit and its linearisation from measured
section data (:func:`wallchaos.control.orbit.find_fixed_point`), designs the gain
(:mod:`wallchaos.control.design`), runs every start with the compiled kernel
(:func:`wallchaos.control.kernel.control_batch`, all cores) and reads from each run:
captured or not, the crossings until capture, the effort |δp| at every crossing, the
controlled orbit's section points and λ⊥ of the controlled run (both trajectories
controlled). A method that cannot stabilise the orbit says so in the result
(``stabilisable``, ``reason``: the unstable multiplier, the closed-loop radius) as well as
by its capture fraction.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np
import xarray as xr

from wallchaos import config
from wallchaos.control import kernel as K
from wallchaos.control.design import Design, delayed_design, delayed_matrix, left_unstable, ogy_design
from wallchaos.control.orbit import PARAM_SLOTS, FixedPoint, find_fixed_point, map_with
from wallchaos.integrate.crossing import wrap_angles
from wallchaos.control.events import EventSectionMap, event_control_batch
from wallchaos.integrate.rk4 import check_method, resolve_section_period, run_params, run_rows
from wallchaos.labels import VARIABLES, label
from wallchaos.measures.lyapunov import section_map
from wallchaos.model.params import DEFAULTS, ParameterError, check_positive, check_range, check_steps
from wallchaos.model.rows import N_STATE, S_THETA, S_Y
from wallchaos.model.walls import get_wall

__all__ = ["ControlSpec", "METHODS", "VARIANTS", "SIGNALS", "control_experiment", "summarise", "section_jitter"]

METHODS = ("ogy", "pyragas")
VARIANTS = ("discrete", "continuous")
SIGNALS = {"reading": K.READING, "heading": K.HEADING}


@dataclass(frozen=True)
class ControlSpec:
    """How to control: validated on construction (every bad value a ParameterError).

    method : "ogy" or "pyragas". variant : Pyragas on the section map ("discrete") or in
    time ("continuous"; OGY is always discrete). param : "r" or "alpha" (continuous: "r",
    the additive term in ω being a set-point shift). max_change : |δp| ≤ max_change·p, in
    (0, 1). signal : continuous feedback on the "reading" s or the "heading" θ. gain : the
    gain instead of the design's (two values for a discrete law, one for continuous).
    delay : continuous delay in RK4 steps (default the orbit's period, rounded). radius : OGY's
    capture neighbourhood. crossings : forward crossings per start. switch_on : crossings
    before control switches on. capture_tol, hold : the capture rule (see config).
    targeting : OGY only: outside the capture neighbourhood, steer the orbit onto z*'s stable
    direction this many crossings ahead (two probes of the exact dynamics per crossing, a
    secant in δ, |δ| ≤ δ_max); 0 is OGY alone, which waits for the orbit to come by.
    """

    method: str = "ogy"
    param: str = "r"
    max_change: float = 0.01
    variant: str = "discrete"
    signal: str = "reading"
    gain: tuple | None = None
    delay: int | None = None
    radius: float = config.CONTROL_RADIUS
    crossings: int = config.CONTROL_CROSSINGS
    switch_on: int = 0
    capture_tol: float = config.CONTROL_CAPTURE_TOL
    hold: int = config.CONTROL_HOLD
    targeting: int = config.CONTROL_TARGETING

    def __post_init__(self):
        if self.method not in METHODS:
            raise ParameterError(f"method must be one of {', '.join(METHODS)}, got {self.method!r}")
        if self.param not in PARAM_SLOTS:
            raise ParameterError(f"param must be one of {', '.join(PARAM_SLOTS)}, got {self.param!r}")
        check_range("max_change", self.max_change, 0.0, 1.0, lo_open=True, hi_open=True)
        if self.variant not in VARIANTS:
            raise ParameterError(f"variant must be one of {', '.join(VARIANTS)}, got {self.variant!r}")
        if self.method == "ogy" and self.variant != "discrete":
            raise ParameterError("variant 'continuous' is Pyragas's only: OGY acts at section crossings")
        if self.continuous and self.param != "r":
            raise ParameterError(f"continuous delayed feedback acts through r (ω's additive term), got "
                                 f"param={self.param!r}")
        if self.signal not in SIGNALS:
            raise ParameterError(f"signal must be one of {', '.join(SIGNALS)}, got {self.signal!r}")
        if self.gain is not None:
            g = np.atleast_1d(np.asarray(self.gain, dtype=np.float64))
            want = 1 if self.continuous else 2
            if g.shape != (want,) or not np.isfinite(g).all():
                raise ParameterError(f"gain must be {want} finite number(s) for {self.label}, got {self.gain!r}")
            object.__setattr__(self, "gain", tuple(float(q) for q in g))
        if self.delay is not None:
            object.__setattr__(self, "delay", check_steps("delay", self.delay))
        check_positive("radius", self.radius)
        check_steps("crossings", self.crossings)
        if not (isinstance(self.switch_on, (int, np.integer)) and 0 <= self.switch_on < self.crossings):
            raise ParameterError(f"switch_on must be an integer in [0, crossings={self.crossings}), "
                                 f"got {self.switch_on!r}")
        check_positive("capture_tol", self.capture_tol)
        if not (isinstance(self.targeting, (int, np.integer)) and 0 <= self.targeting <= config.CONTROL_TARGETING_MAX):
            raise ParameterError(f"targeting must be an integer in [0, {config.CONTROL_TARGETING_MAX}] (crossings "
                                 f"ahead; 0: pure OGY), got {self.targeting!r}")
        if not (isinstance(self.hold, (int, np.integer)) and 1 <= self.hold < self.crossings):
            raise ParameterError(f"hold must be an integer in [1, crossings={self.crossings}), got {self.hold!r}")

    @property
    def continuous(self) -> bool:
        return self.method == "pyragas" and self.variant == "continuous"

    @property
    def label(self) -> str:
        return "ogy" if self.method == "ogy" else f"pyragas ({self.variant})"


def _design(spec: ControlSpec, fp: FixedPoint) -> Design:
    """The gain the spec asks for, with what the linearisation promises of it."""
    if spec.continuous:
        # No map-level design: the loop is a delay equation. Report the orbit's own multiplier.
        mu = fp.unstable
        g = np.array(spec.gain if spec.gain is not None else (config.CONTROL_CONTINUOUS_GAIN,))
        limited = abs(mu.imag) < 1e-12 and mu.real > 1.0
        return Design(g, "continuous", math.nan, not limited,
                      f"odd-number limitation: real unstable multiplier {mu.real:.4g} > 1" if limited else "")
    d = ogy_design(fp.jacobian, fp.sensitivity) if spec.method == "ogy" else \
        delayed_design(fp.jacobian, fp.sensitivity)
    if spec.gain is not None:
        g = np.array(spec.gain)
        M = (fp.jacobian + np.outer(fp.sensitivity, g)) if spec.method == "ogy" else \
            delayed_matrix(fp.jacobian, fp.sensitivity, g)
        rad = float(np.abs(np.linalg.eigvals(M)).max())
        return Design(g, d.kind + " (given gain)", rad, rad < 1.0, "" if rad < 1.0 else
                      f"the given gain leaves closed-loop radius {rad:.4g} >= 1 ({d.reason or 'a design exists'})")
    return d


def _config_row(spec: ControlSpec, fp: FixedPoint, design: Design, dt: float) -> np.ndarray:
    cfg = np.zeros(K.N_CFG)
    cfg[K.C_METHOD] = K.CONTINUOUS if spec.continuous else (K.OGY if spec.method == "ogy" else K.DISCRETE)
    cfg[K.C_SLOT] = PARAM_SLOTS[spec.param]
    cfg[K.C_P0] = fp.value
    cfg[K.C_DMAX] = spec.max_change * abs(fp.value)
    cfg[K.C_ZY], cfg[K.C_ZTH] = fp.point
    if spec.continuous:
        cfg[K.C_KC] = design.gain[0]
    else:
        cfg[K.C_GY], cfg[K.C_GTH] = design.gain
    cfg[K.C_RADIUS] = spec.radius
    cfg[K.C_DELAY] = _delay(spec, fp, dt)
    cfg[K.C_SIGNAL] = SIGNALS[spec.signal]
    cfg[K.C_ON] = spec.switch_on
    if spec.method == "ogy" and spec.targeting:
        fu = left_unstable(fp.jacobian)
        cfg[K.C_HORIZON] = spec.targeting
        cfg[K.C_FUY], cfg[K.C_FUTH] = fu
        cfg[K.C_PROBE] = cfg[K.C_DMAX]  # a secant over the whole range δ may take
        cfg[K.C_PROBE_STEPS] = math.ceil(4.0 * spec.targeting * fp.return_time / dt)
    return cfg


def _delay(spec: ControlSpec, fp: FixedPoint, dt: float) -> int:
    """The continuous delay in steps: given, or the orbit's period T* rounded to whole steps."""
    if spec.delay is not None:
        return spec.delay
    return max(1, int(round(fp.return_time / dt)))


def _starts(starts: int, seed, y0_range, theta0_range) -> np.ndarray:
    rng = np.random.default_rng(seed)
    st = np.zeros((starts, N_STATE))
    st[:, S_Y] = rng.uniform(*y0_range, size=starts)
    st[:, S_THETA] = rng.uniform(*theta0_range, size=starts)
    return st


def _capture(z: np.ndarray, zs: np.ndarray, n: int, spec: ControlSpec) -> int:
    """The first crossing c after which every section point is within capture_tol of z* (−1: none)."""
    if n < spec.crossings:
        return -1  # the run stopped crossing forward before its end: not held
    d = np.abs(z[:n] - zs)
    d[:, 1] = np.abs(np.mod(z[:n, 1] - zs[1] + math.pi, 2 * math.pi) - math.pi)
    far = np.flatnonzero(d.max(axis=1) > spec.capture_tol)
    c = 0 if far.size == 0 else int(far[-1]) + 1
    return c if n - c >= spec.hold else -1


def control_experiment(wall="square", *, phi, method: str = "ogy", param: str = "r", max_change: float = 0.01,
                       starts: int = 100, seed=0, variant: str = "discrete", signal: str = "reading", gain=None,
                       delay: int | None = None, radius: float = config.CONTROL_RADIUS,
                       crossings: int = config.CONTROL_CROSSINGS, switch_on: int = 0,
                       capture_tol: float = config.CONTROL_CAPTURE_TOL, hold: int = config.CONTROL_HOLD,
                       targeting: int = config.CONTROL_TARGETING, integrator: str = "rk4", lyapunov: bool = True,
                       d0: float = config.LYAP_D0, renorm: float = config.LYAP_RENORM,
                       v: float = DEFAULTS["v"], alpha: float = DEFAULTS["alpha"], R: float = DEFAULTS["R"],
                       r: float = DEFAULTS["r"], dt: float = DEFAULTS["dt"], y0_range=config.CONTROL_Y0_RANGE,
                       theta0_range=config.CONTROL_THETA0_RANGE, fixed_point: FixedPoint | None = None,
                       progress: bool = False, parallel: bool = True) -> xr.Dataset:
    """Control the period-1 orbit from many random starts; per start, what the control achieved.

    Parameters
    ----------
    wall, phi, v, alpha, R, r, dt
        The robot, as in :func:`wallchaos.simulate` (law linear).
    method, param, max_change, variant, signal, gain, delay, radius, crossings, switch_on, capture_tol, hold,
    targeting
        The control (see :class:`ControlSpec`); |δp| ≤ max_change·p.
    starts : int, default 100
        Random starts (0, y0, θ0), y0 and θ0 uniform in ``y0_range`` and ``theta0_range``.
    seed : int, default 0
        Seed of the starts (numpy's default_rng).
    integrator : {"rk4", "events"}, default "rk4"
        MODEL.md's fixed step, or the event-located method (:mod:`wallchaos.control.events`;
        discrete laws, one crossing of targeting, no λ⊥: ``lyapunov`` must be False).
    lyapunov : bool, default True
        Also integrate a copy (controlled too) for λ⊥ of the controlled run; ``d0`` and
        ``renorm`` as in :func:`wallchaos.measures.lyapunov_exponent`.
    fixed_point : FixedPoint, optional
        The orbit to control (default: found by :func:`find_fixed_point` with y0 = −2).
    progress : bool
        A progress bar over the starts. parallel : spread the starts over all cores (the same
        numbers either way; the event-located kernel always runs on all cores).

    Returns
    -------
    xarray.Dataset
        Dimension ``start``: ``y0``, ``theta0``, ``captured``, ``crossings_to_capture``
        (−1 when not captured), ``effort_after`` (median |δp| after capture),
        ``effort_max_after``, ``effort_final`` (largest |δp| over the last ``hold`` crossings:
        the settled level), ``lyapunov_transverse`` (per unit time, after capture, or
        over the run's last 70 % when not captured), ``lyapunov_map`` (per crossing),
        ``n_forward``, ``n_backward``. Dimensions (``start``, ``crossing``): ``y``, ``theta``,
        ``t``, ``effort`` (|δp| set at each forward crossing; NaN after a run's last).
        Attributes: the spec, the fixed point (``fixed_y``, ``fixed_theta``, multipliers,
        sensitivity), the design (``design``, ``gain``, ``closed_loop_radius``,
        ``stabilisable``, ``reason``) and the summary (:func:`summarise`).
    """
    spec = ControlSpec(method=method, param=param, max_change=max_change, variant=variant, signal=signal, gain=gain,
                       delay=delay, radius=radius, crossings=crossings, switch_on=switch_on,
                       capture_tol=capture_tol, hold=hold, targeting=targeting)
    starts = check_steps("starts", starts)
    integrator = check_method(integrator)
    if integrator == "events":
        if spec.continuous:
            raise ParameterError("integrator 'events' runs the discrete laws (OGY, discrete Pyragas), not continuous")
        if lyapunov:
            raise ParameterError("integrator 'events' measures no λ⊥ (one trajectory per start): pass lyapunov=False")
        if spec.targeting > 1:
            raise ParameterError(f"integrator 'events' targets one crossing ahead, got targeting={spec.targeting}")
    wall = get_wall(wall)
    p = run_params(phi=phi, v=v, alpha=alpha, R=R, r=r, dt=dt)
    for name, rng in (("y0_range", y0_range), ("theta0_range", theta0_range)):
        if len(rng) != 2 or not (np.isfinite(rng).all() and rng[0] < rng[1]):
            raise ParameterError(f"{name} must be two finite numbers, low < high, got {rng!r}")
    if lyapunov:
        d0 = check_range("d0", d0, 0.0, 1.0, lo_open=True, hi_open=True)
        n_renorm = max(1, int(round(check_positive("renorm", renorm) / p.dt)))
    else:
        n_renorm = 0
    lam = resolve_section_period(wall, None)
    if fixed_point is None:
        fixed_point = find_fixed_point(wall, phi=p.phi, param=spec.param, v=p.v, alpha=p.alpha, R=p.R, r=p.r,
                                       dt=p.dt, integrator=integrator)
    fp = fixed_point
    if fp.integrator != integrator:
        raise ParameterError(f"fixed_point was found with integrator {fp.integrator!r}, the run uses {integrator!r}")
    design = _design(spec, fp)
    cfg = _config_row(spec, fp, design, p.dt)
    prm = run_rows(p, "linear")
    geo = tuple(wall.geometry(p.R))
    state = _starts(starts, seed, y0_range, theta0_range)
    u = np.zeros(N_STATE)
    u[:3] = 1.0 / math.sqrt(3.0)
    # Enough steps for every crossing at the slowest plausible pace (4x the orbit's period).
    max_steps = int(math.ceil(4.0 * max(fp.return_time, lam / p.v) * spec.crossings / p.dt))
    mem_width = K.memory_width(int(cfg[K.C_DELAY]))
    rec = np.full((starts, spec.crossings, K.N_REC), np.nan)
    out = np.zeros((starts, K.N_OUT))
    threads = numba.get_num_threads() if parallel else 1
    group = max(1, 2 * threads)
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=starts, unit="start", desc=f"{wall.name} {spec.label}")
    try:
        for g0 in range(0, starts, group):
            sl = slice(g0, min(starts, g0 + group))
            if integrator == "events":
                event_control_batch(state[sl, S_Y], state[sl, S_THETA], prm, cfg, geo, lam, spec.crossings,
                                    max_steps, rec[sl], out[sl])
            elif parallel:
                K.control_batch(state[sl], prm, cfg, geo, lam, spec.crossings, max_steps, d0 if lyapunov else 0.0,
                                u, n_renorm, mem_width, rec[sl], out[sl])
            else:
                K.control_serial(state[sl], prm, cfg, geo, lam, spec.crossings, max_steps,
                                 d0 if lyapunov else 0.0, u, n_renorm, mem_width, rec[sl], out[sl])
            if bar is not None:
                bar.update(sl.stop - sl.start)
    finally:
        if bar is not None:
            bar.close()
    ds = _dataset(wall, p, spec, fp, design, state, rec, out, n_renorm, seed)
    ds.attrs["integrator"] = integrator
    return ds


def _dataset(wall, p, spec, fp, design, state, rec, out, n_renorm, seed) -> xr.Dataset:
    starts = state.shape[0]
    nf = out[:, K.O_FORWARD].astype(np.int64)
    cap = np.full(starts, -1, np.int64)
    eff_med = np.full(starts, np.nan)
    eff_max = np.full(starts, np.nan)
    eff_final = np.full(starts, np.nan)
    lyap = np.full(starts, np.nan)
    lyap_map = np.full(starts, np.nan)
    zs = np.asarray(fp.point)
    for j in range(starts):
        n = int(nf[j])
        z = rec[j, :n, K.R_Y:K.R_TH + 1]
        c = _capture(z, zs, n, spec)
        cap[j] = c
        if c >= 0:
            e = rec[j, c:n, K.R_EFFORT]
            eff_med[j] = float(np.median(e))
            eff_max[j] = float(e.max())
            eff_final[j] = float(rec[j, n - spec.hold:n, K.R_EFFORT].max())
        if n_renorm > 0 and n >= 2:
            c0 = c if c >= 0 else int(0.3 * n)
            c0 = min(c0, n - 2)
            dl = out[j, K.O_LOGSUM] - rec[j, c0, K.R_LOGSUM]
            di = out[j, K.O_INTERVALS] - rec[j, c0, K.R_INTERVALS]
            if di > 0:
                lyap[j] = dl / (di * n_renorm * p.dt)
                lyap_map[j] = dl / (n - c0)
    captured = cap >= 0
    crossing = np.arange(spec.crossings)
    data = {
        "y0": ("start", state[:, S_Y]), "theta0": ("start", state[:, S_THETA]),
        "captured": ("start", captured), "crossings_to_capture": ("start", cap),
        "effort_after": ("start", eff_med), "effort_max_after": ("start", eff_max),
        "effort_final": ("start", eff_final),
        "lyapunov_transverse": ("start", lyap), "lyapunov_map": ("start", lyap_map),
        "n_forward": ("start", nf), "n_backward": ("start", out[:, K.O_BACKWARD].astype(np.int64)),
        "y": (("start", "crossing"), rec[:, :, K.R_Y]),
        "theta": (("start", "crossing"), wrap_angles(rec[:, :, K.R_TH])),
        "t": (("start", "crossing"), rec[:, :, K.R_T]),
        "effort": (("start", "crossing"), rec[:, :, K.R_EFFORT]),
    }
    attrs = {"model": "wallchaos (MODEL.md)", "control_law": "linear", "method": spec.method,
             "variant": spec.variant, "param": spec.param, "max_change": spec.max_change,
             "delta_max": spec.max_change * abs(fp.value), "nominal": fp.value, "seed": int(seed) if seed is not None else -1,
             "radius": spec.radius, "capture_tol": spec.capture_tol, "hold": spec.hold,
             "switch_on": spec.switch_on, "targeting": spec.targeting if spec.method == "ogy" else 0,
             "design": design.kind, "gain": [float(q) for q in design.gain],
             "closed_loop_radius": design.radius, "stabilisable": int(design.stabilisable),
             "reason": design.reason, **fp.describe(), **p.as_dict(), **wall.describe()}
    if spec.continuous:
        attrs.update(signal=spec.signal, delay_steps=_delay(spec, fp, p.dt))
    ds = xr.Dataset(data, coords={"start": np.arange(starts), "crossing": crossing}, attrs=attrs)
    ds.attrs.update(summarise(ds))
    ds.attrs["outcome"] = _outcome(ds.attrs, starts)
    units = VARIABLES[spec.param][0]
    return label(ds, start=("1", "random start"), y=("length", "y at the forward crossing"),
                 theta=("rad", "heading at the forward crossing, wrapped to (-pi, pi]"),
                 t=("time", "time of the forward crossing"), captured=("1", "captured by the control (flag)"),
                 effort=(units, f"|delta {spec.param}| set at the forward crossing"),
                 effort_after=(units, f"median |delta {spec.param}| after capture"),
                 effort_max_after=(units, f"largest |delta {spec.param}| after capture"),
                 effort_final=(units, f"largest |delta {spec.param}| over the last hold crossings (settled)"),
                 lyapunov_transverse=("1/time", "transverse Lyapunov exponent of the controlled run"),
                 lyapunov_map=("1/crossing", "section-map exponent of the controlled run"),
                 crossings_to_capture=("1", "forward crossings until capture (-1: not captured)"),
                 n_forward=("1", "forward crossings of the run"), n_backward=("1", "backward crossings of the run"))


def _outcome(a: dict, starts: int) -> str:
    """One sentence on what the control achieved, with the numbers it rests on."""
    n = int(round(a["capture_fraction"] * starts))
    if math.isnan(a["closed_loop_radius"]):
        basis = f"no linear design: the loop is a delay equation; unstable multiplier {a['multiplier_unstable']:.4g}"
    else:
        basis = (f"closed-loop radius {a['closed_loop_radius']:.4g} of the linearisation, unstable multiplier "
                 f"{a['multiplier_unstable']:.4g}")
    if not a["stabilisable"]:
        return f"cannot stabilise the orbit: {a['reason']}; {n} of {starts} starts captured"
    if n == 0:
        return f"not stabilised: 0 of {starts} starts captured ({basis}; |delta| <= {a['delta_max']:.4g})"
    return f"stabilised: {n} of {starts} starts captured ({basis})"


def summarise(ds: xr.Dataset) -> dict:
    """Capture fraction, median crossings to capture, median effort and λ⊥ after capture."""
    cap = ds["captured"].values
    n = cap.size
    cc = ds["crossings_to_capture"].values[cap]
    return {"capture_fraction": float(cap.mean()) if n else math.nan,
            "median_crossings_to_capture": float(np.median(cc)) if cc.size else math.nan,
            "median_effort_after": float(np.median(ds["effort_after"].values[cap])) if cc.size else math.nan,
            "max_effort_final": float(np.max(ds["effort_final"].values[cap])) if cc.size else math.nan,
            "median_lyapunov_transverse": float(np.nanmedian(ds["lyapunov_transverse"].values))
            if np.isfinite(ds["lyapunov_transverse"].values).any() else math.nan}


def section_jitter(ds: xr.Dataset, wall="square", *, start: int | None = None, count: int = 50,
                   quantile: float = 0.5) -> float:
    """The integrator's own section jitter on a captured run: a quantile (default the median)
    of max|z_{n+1} − P_{p_n}(z_n)| over ``count`` crossings from the capture.

    P is the restarted section map with the parameter the control set at crossing n; the
    long run crosses each line at another phase of the step grid, and this difference is
    the noise the control has to fight once the orbit is captured (max over y, θ).
    """
    cap = np.flatnonzero(ds["captured"].values)
    if cap.size == 0:
        raise ParameterError("section_jitter needs a captured start: none of this experiment's was captured")
    j = int(cap[0]) if start is None else int(start)
    c = int(ds["crossings_to_capture"].values[j])
    if c < 0:
        raise ParameterError(f"start {j} was not captured")
    a = ds.attrs
    m = section_map(wall, phi=a["phi"], v=a["v"], alpha=a["alpha"], R=a["R"], r=a["r"], dt=a["dt"])
    if a.get("integrator", "rk4") == "events":
        m = EventSectionMap(m.prm, m.geo, m.period, m.max_steps)
    slot = PARAM_SLOTS[a["param"]]
    y = ds["y"].values[j]
    th = ds["theta"].values[j]
    n = int(ds["n_forward"].values[j])
    out = []
    for i in range(c, min(n - 1, c + count)):
        # The δ the kernel applied after crossing i, recomputed by the same law.
        dp = _applied(ds, y[i], th[i], y[i - 1] if i > 0 else math.nan, th[i - 1] if i > 0 else math.nan)
        q = map_with(m, slot, a["nominal"] + dp)((y[i], th[i]))[0]
        e = np.array([q[0] - y[i + 1], (q[1] - th[i + 1] + math.pi) % (2 * math.pi) - math.pi])
        out.append(float(np.abs(e).max()))
    return float(np.quantile(out, check_range("quantile", quantile, 0.0, 1.0, lo_open=False, hi_open=False)))


def _applied(ds, y, th, py, pth) -> float:
    """δp the discrete kernel applied after a crossing at (y, θ) (previous point (py, pθ))."""
    a = ds.attrs
    g = a["gain"]
    if a["method"] == "ogy":
        return float(K.ogy_delta(y, th, a["fixed_y"], a["fixed_theta"], g[0], g[1], a["radius"], a["delta_max"]))
    if a["variant"] == "discrete":
        return float(K.delayed_delta(y, th, py, pth, g[0], g[1], a["delta_max"]))
    raise ParameterError("section_jitter reads discrete laws only (OGY, discrete Pyragas)")
