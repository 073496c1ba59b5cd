"""Small tables with text columns, written atomically (CSV) or as netCDF."""

from __future__ import annotations

import csv

import numpy as np
import xarray as xr

from ..io import atomic_path, check_output, write_dataset


def table_dataset(columns: dict, dim: str, attrs: dict | None = None) -> xr.Dataset:
    """A Dataset of 1-D columns on one dimension."""
    return xr.Dataset({k: (dim, np.asarray(v)) for k, v in columns.items()}, attrs=dict(attrs or {}))


def write_table(columns: dict, path, *, dim: str = "row", attrs: dict | None = None) -> None:
    """Write columns (numbers or strings) to ``.csv`` (floats exactly, as shortest round-trip text) or ``.nc``."""
    p = check_output(path)
    if p.suffix.lower() == ".nc":
        write_dataset(table_dataset(columns, dim, attrs), p)
        return
    names = list(columns)
    cols = [np.asarray(columns[k]) for k in names]
    with atomic_path(p) as tmp:
        with open(tmp, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(names)
            for row in zip(*cols):
                w.writerow([_cell(v) for v in row])


def _cell(v):
    if isinstance(v, (np.floating, float)):
        return repr(float(v)) if np.isfinite(v) else ("nan" if np.isnan(v) else str(float(v)))
    if isinstance(v, (np.integer, np.bool_)):
        return int(v)
    return v
