"""Compare two output folders of `wallchaos reproduce`: every data variable of every netCDF file, bitwise.

    python tools/compare_outputs.py BEFORE_DIR AFTER_DIR

Exits 1 and names the first differences when any file, variable, shape, dtype or bit differs
(NaNs compare equal when their positions match). Coordinates are compared too; attributes
are not (they name versions and timings). An index coordinate present on one side only
(a dimension's labels that a newer version adds, such as ``crossing`` = 0..n-1) is
listed but not counted as a difference; every data variable is still compared bitwise.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import xarray as xr


def same(a: np.ndarray, b: np.ndarray) -> bool:
    if a.shape != b.shape or a.dtype != b.dtype:
        return False
    if a.dtype.kind in "fc":
        # Bitwise, except that every NaN is the same NaN (netCDF fill values).
        nan_a, nan_b = np.isnan(a), np.isnan(b)
        return bool(np.array_equal(nan_a, nan_b)
                    and np.array_equal(np.ascontiguousarray(a[~nan_a]).view(np.uint8),
                                       np.ascontiguousarray(b[~nan_b]).view(np.uint8)))
    if a.dtype.kind == "O":
        return bool(np.array_equal(a, b))
    return bool(np.array_equal(np.ascontiguousarray(a).reshape(-1).view(np.uint8),
                               np.ascontiguousarray(b).reshape(-1).view(np.uint8)))


def main(before: str, after: str) -> int:
    b_files = {p.name for p in Path(before).glob("*.nc")}
    a_files = {p.name for p in Path(after).glob("*.nc")}
    problems = [f"only in {before}: {n}" for n in sorted(b_files - a_files)]
    problems += [f"only in {after}: {n}" for n in sorted(a_files - b_files)]
    n_vars = 0
    added = []
    for name in sorted(b_files & a_files):
        with xr.open_dataset(Path(before) / name) as db, xr.open_dataset(Path(after) / name) as da:
            names = sorted(set(db.variables) | set(da.variables))
            for v in names:
                if v not in db.variables or v not in da.variables:
                    side = db if v in db.variables else da
                    if v in side.indexes and v in side.coords:
                        added.append(f"{name}: index coordinate {v} only in "
                                     f"{before if side is db else after} (ignored)")
                    else:
                        problems.append(f"{name}: variable {v} missing on one side")
                    continue
                n_vars += 1
                if not same(db[v].values, da[v].values):
                    problems.append(f"{name}: {v} differs")
    print(f"compared {len(b_files & a_files)} files, {n_vars} variables: {len(problems)} differences")
    for p in problems[:50]:
        print("  " + p)
    for p in added:
        print("  note: " + p)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:3]))
