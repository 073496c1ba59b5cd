"""Writing results: CSV or netCDF chosen by suffix, always atomically.

A result file either appears whole or not at all: everything is written to a temporary
file in the destination folder and renamed over the destination at the end, so an error
or an interrupt never leaves a half-written file behind.
"""

from __future__ import annotations

import csv

import contextlib
import os
import tempfile
from pathlib import Path

import numpy as np
import xarray as xr

from wallchaos.labels import label
from wallchaos.model.params import ParameterError

__all__ = ["atomic_path", "check_output", "write_dataset", "write_csv", "TABLE_SUFFIXES"]

TABLE_SUFFIXES = (".csv", ".nc")


def check_output(path, suffixes=TABLE_SUFFIXES) -> Path:
    """Refuse, before any work starts, an output path that cannot be written."""
    p = Path(path)
    if p.suffix.lower() not in suffixes:
        raise ParameterError(f"output file {str(p)!r} must end in one of {', '.join(suffixes)}")
    parent = p.parent if str(p.parent) else Path(".")
    if not parent.is_dir():
        raise ParameterError(f"output folder {str(parent)!r} does not exist")
    if p.is_dir():
        raise ParameterError(f"output file {str(p)!r} is a folder")
    if not os.access(parent, os.W_OK):
        raise ParameterError(f"output folder {str(parent)!r} is not writable")
    return p


@contextlib.contextmanager
def atomic_path(path):
    """Yield a temporary path beside ``path``; rename it onto ``path`` only on success."""
    p = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", suffix=".part", dir=p.parent if str(p.parent) else ".")
    os.close(fd)
    # mkstemp creates the file 0600; give the result the mode a plain open() would.
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)
    try:
        yield Path(tmp)
        with open(tmp, "rb+") as fh:
            os.fsync(fh.fileno())
        os.replace(tmp, p)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def write_csv(ds: xr.Dataset, path, columns) -> Path:
    """Write the named 1-D variables of ``ds`` as CSV columns, exactly (17 significant digits)."""
    p = Path(path)
    cols = []
    fmts = []
    for c in columns:
        arr = np.asarray(ds[c].values)
        cols.append(arr)
        fmts.append("%d" if arr.dtype.kind in "iub" else "%.17g")
    table = np.column_stack(cols) if cols and len(cols[0]) else np.zeros((0, len(cols)))
    with atomic_path(p) as tmp:
        with open(tmp, "w") as fh:
            fh.write(",".join(columns) + "\n")
            if len(table):
                # Columns of mixed kinds: format row by row through an object array.
                obj = np.empty(table.shape, dtype=object)
                for j, arr in enumerate(cols):
                    obj[:, j] = arr
                np.savetxt(fh, obj, fmt=fmts, delimiter=",")
    return p


def write_dataset(ds: xr.Dataset, path, columns=None) -> Path:
    """Write ``ds`` to ``path``: netCDF for ``.nc``, CSV of ``columns`` for ``.csv``."""
    p = Path(path)
    if p.suffix.lower() == ".nc":
        # Every file says what its numbers are: units, long names, the version (wallchaos.labels).
        clean = label(ds.copy())
        for name in clean.variables:
            # netCDF attributes cannot hold None or booleans.
            clean[name].attrs = {k: (int(v) if isinstance(v, bool) else v)
                                 for k, v in clean[name].attrs.items() if v is not None}
        clean.attrs = {k: (int(v) if isinstance(v, bool) else v) for k, v in clean.attrs.items() if v is not None}
        with atomic_path(p) as tmp:
            clean.to_netcdf(tmp, engine="h5netcdf")
        return p
    if p.suffix.lower() == ".csv":
        return write_csv(ds, p, columns or list(ds.data_vars))
    raise ParameterError(f"output file {str(p)!r} must end in .csv or .nc")

def table_dataset(columns: dict, dim: str, attrs: dict | None = None) -> xr.Dataset:
    """A Dataset of 1-D columns on one dimension."""
    return xr.Dataset({k: (dim, np.asarray(v)) for k, v in columns.items()}, attrs=dict(attrs or {}))


def write_table(columns: dict, path, *, dim: str = "row", attrs: dict | None = None,
                labels: dict | None = None) -> None:
    """Write columns (numbers or strings) to ``.csv`` (floats exactly, as shortest round-trip text) or ``.nc``.

    ``labels`` maps a column to its ``(units, long_name)`` where the package's table
    (:data:`wallchaos.labels.VARIABLES`) means something else by its name.
    """
    p = check_output(path)
    if p.suffix.lower() == ".nc":
        write_dataset(label(table_dataset(columns, dim, attrs), **(labels or {})), p)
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
