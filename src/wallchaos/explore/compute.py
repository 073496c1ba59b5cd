"""What the explorer computes: the current run's panels, the diagram's chunks, the downloads.

Everything goes through the public API (``simulate``, ``section``, ``batch_section``,
``lyapunov_exponent``, ``classify``, ``cobweb_from_section``), so the page shows the numbers
a script would get. Nothing here knows about HTTP: the server calls these functions from
its one compute thread and turns what they return into JSON or files.
"""

from __future__ import annotations

import math
import time

import numpy as np
import xarray as xr

from wallchaos import config
from wallchaos.integrate.rk4 import batch_section, simulate
from wallchaos.integrate.section import BACKWARD, FORWARD, section
from wallchaos.measures.cobweb import cobweb_from_section
from wallchaos.measures.lyapunov import lyapunov_exponent
from wallchaos.measures.periods import classify
from wallchaos.model.params import TRANSIENT, ParameterError, format_phi
from wallchaos.explore.inputs import DiagramSpec, RunSpec, parse_diagram, parse_run

__all__ = ["run_payload", "diagram_order", "diagram_chunk", "diagram_table", "column_json", "run_tables", "warm_up",
           "finite_list"]


def finite_list(values, digits: int | None = None) -> list:
    """A JSON-ready list: floats (rounded to ``digits`` when given), ``None`` where not finite."""
    a = np.asarray(values, dtype=np.float64)
    if digits is not None:
        a = np.round(a, digits)
    return [float(v) if math.isfinite(v) else None for v in a.tolist()]


def _after_transient(values: np.ndarray, transient: float = TRANSIENT) -> np.ndarray:
    """The values left after discarding the first ``transient`` fraction (the project's rule)."""
    return values[int(math.ceil(transient * len(values) - 1e-9)):]


def _tail(sec: xr.Dataset, direction: int) -> dict[str, np.ndarray]:
    sel = np.flatnonzero(sec["direction"].values == direction)
    return {name: _after_transient(sec[name].values[sel]) for name in ("k", "y", "theta")}


def regime_of(sec: xr.Dataset, lyapunov=None):
    """The regime of one run from its section, as ``wallchaos regimes`` reads it: checked
    against its transverse exponent ``lyapunov`` when given (``disputed`` where they disagree)."""
    fwd, bwd = _tail(sec, FORWARD), _tail(sec, BACKWARD)
    main = fwd if fwd["k"].size >= bwd["k"].size else bwd
    progress = int(main["k"][-1] - main["k"][0]) if main["k"].size else 0
    return classify(fwd["y"], fwd["theta"], y_back=bwd["y"], theta_back=bwd["theta"], progress=progress,
                    lyapunov=lyapunov)


def _lyapunov(spec: RunSpec) -> dict:
    try:
        res = lyapunov_exponent(spec.wall, **spec.run_kwargs(), steps=spec.steps, transient=TRANSIENT)
    except ParameterError as exc:
        return {"error": str(exc)}
    return {"flow": finite_list([res.flow])[0], "transverse": finite_list([res.transverse])[0],
            "map": finite_list([res.map])[0], "time": res.time}


def _cobweb(sec: xr.Dataset) -> dict:
    try:
        cw = cobweb_from_section(sec, transient=TRANSIENT)
    except ParameterError as exc:
        return {"error": str(exc), "u": []}
    return {"u": finite_list(cw["u"].values)}


def run_payload(spec: RunSpec) -> dict:
    """Everything the page draws for one run: the path, the section, the cobweb, the measures."""
    kw = spec.run_kwargs()
    traj = simulate(spec.wall, **kw, steps=min(spec.steps, config.EXPLORE_PATH_STEPS))
    sec = section(spec.wall, **kw, steps=spec.steps)
    ly = _lyapunov(spec)
    reg = regime_of(sec, ly.get("transverse"))
    p = spec.params
    return {
        "params": {**kw, "phi_text": format_phi(p.phi), "steps": spec.steps, "t_max": spec.steps * p.dt},
        "wall": {"name": spec.wall.name, "period": spec.wall.period, "vertices": spec.wall.vertices.tolist()},
        "trajectory": {name: finite_list(traj[var].values, 6) for name, var in
                       (("t", "t"), ("x", "x"), ("y", "y"), ("theta", "theta"), ("s", "s"),
                        ("sx", "sensed_x"), ("sy", "sensed_y"))},
        "section": {"k": sec["k"].values.tolist(), "y": finite_list(sec["y"].values),
                    "theta": finite_list(sec["theta"].values), "direction": sec["direction"].values.tolist(),
                    "transient": TRANSIENT},
        "cobweb": _cobweb(sec),
        "lyapunov": ly,
        "regime": {"name": reg.name, "period": reg.period, "zero_one": finite_list([reg.zero_one])[0],
                   "n_forward": reg.n_forward, "n_backward": reg.n_backward},
    }


def diagram_order(count: int, chunk: int = config.EXPLORE_CHUNK_COLUMNS) -> list[np.ndarray]:
    """The column indices of a diagram in the order they are computed, cut into chunks.

    Coarse to fine (every 2^k-th column, then the ones halfway between, ...), so the first
    chunks already span the whole Φ range and the picture sharpens as the rest arrive.
    """
    order, seen, stride = [], np.zeros(count, bool), 1
    while stride < count:
        stride *= 2
    while stride >= 1:
        idx = np.arange(0, count, stride)
        new = idx[~seen[idx]]
        seen[new] = True
        order.extend(new.tolist())
        stride //= 2
    order = np.array(order, np.int64)
    return [order[i:i + chunk] for i in range(0, count, chunk)]


def diagram_chunk(spec: DiagramSpec, columns: np.ndarray) -> list[dict]:
    """Columns ``columns`` of the diagram: for each Φ, every initial state's post-transient values.

    Each run's values are those of the direction it mostly crossed in (``direction`` +1
    forward, −1 for a robot that drives backwards; 0 with no crossing after the transient).
    """
    phis = np.asarray(spec.phis)[columns]
    p = spec.run.params
    b = batch_section(spec.run.wall, phi=phis, y0=list(spec.y0s), x0=0.0, theta0=0.0, v=p.v, alpha=p.alpha,
                      R=p.R, r=p.r, dt=p.dt, steps=spec.steps, outer=True)
    n_y0 = len(spec.y0s)
    first, count = b["first"].values, b["count"].values
    vals, dirs = b[spec.value].values, b["direction"].values
    out = []
    for i, col in enumerate(columns.tolist()):
        runs, signs = [], []
        for j in range(n_y0):
            run = i * n_y0 + j
            sl = slice(int(first[run]), int(first[run] + count[run]))
            d, v = dirs[sl], vals[sl]
            fwd, bwd = _after_transient(v[d == FORWARD]), _after_transient(v[d == BACKWARD])
            main, sign = (fwd, FORWARD) if fwd.size >= bwd.size else (bwd, BACKWARD)
            runs.append(main)
            signs.append(sign if main.size else 0)
        out.append({"i": col, "phi": float(phis[i]), "values": runs, "direction": signs})
    return out


def column_json(column: dict) -> dict:
    """A column of :func:`diagram_chunk` for the page: values rounded to 6 decimals (a pixel is far coarser)."""
    return {**column, "values": [finite_list(v, 6) for v in column["values"]]}


def diagram_table(spec: DiagramSpec, columns: list[dict]) -> xr.Dataset:
    """A finished diagram as a long table (one row per kept section value) for CSV or netCDF."""
    rows = {"phi": [], "y0": [], spec.value: [], "direction": []}
    for col in sorted(columns, key=lambda c: c["i"]):
        for y0, values, sign in zip(spec.y0s, col["values"], col["direction"]):
            rows["phi"].extend([col["phi"]] * len(values))
            rows["y0"].extend([y0] * len(values))
            rows[spec.value].extend(values.tolist())
            rows["direction"].extend([sign] * len(values))
    ds = xr.Dataset({k: ("point", np.asarray(v, np.int8 if k == "direction" else np.float64))
                     for k, v in rows.items()},
                    attrs={**spec.run.wall.describe(), **{k: v for k, v in spec.run.params.as_dict().items()
                                                          if k != "phi"},
                           "x0": 0.0, "theta0": 0.0, "steps": spec.steps, "transient": TRANSIENT,
                           "value": spec.value, "phi_count": len(spec.phis),
                           "note": "post-transient section values of the direction each run mostly crossed in "
                                   "(direction +1 forward, -1 backward)"})
    units = {"phi": "rad", "y0": "length", "y": "length", "theta": "rad"}
    for k in ds.data_vars:
        if k in units:
            ds[k].attrs["units"] = units[k]
    return ds


def run_tables(spec: RunSpec) -> dict:
    """The current run's downloadable results: name → (Dataset, CSV columns)."""
    kw = spec.run_kwargs()
    return {
        "trajectory": (lambda: simulate(spec.wall, **kw, steps=spec.steps), ["t", "x", "y", "theta", "s"]),
        "section": (lambda: section(spec.wall, **kw, steps=spec.steps), ["k", "t", "y", "theta", "direction"]),
        "measures": (lambda: _measures(spec), None),
    }


def _measures(spec: RunSpec) -> dict:
    """One row: the run's parameters, its regime and its exponents (columns for ``write_table``)."""
    sec = section(spec.wall, **spec.run_kwargs(), steps=spec.steps)
    ly = _lyapunov(spec)
    reg = regime_of(sec, ly.get("transverse"))
    exps = {("lyapunov" if k == "flow" else f"lyapunov_{k}"): [math.nan if ly.get(k) is None else ly[k]]
            for k in ("flow", "transverse", "map")}
    return {**{k: [v] for k, v in spec.run_kwargs().items()}, "steps": [spec.steps], "wall": [spec.wall.name],
            "regime": [reg.name], "period": [reg.period], "zero_one": [reg.zero_one],
            "n_forward": [reg.n_forward], "n_backward": [reg.n_backward], **exps}


def warm_up() -> float:
    """Compile (or load from numba's cache) every kernel the explorer calls; returns seconds."""
    t = time.perf_counter()
    run_payload(parse_run({"t_max": "100"}))
    spec = parse_diagram({"phi_count": "2", "diagram_t_max": "20"})
    diagram_chunk(spec, np.arange(2))
    return time.perf_counter() - t
