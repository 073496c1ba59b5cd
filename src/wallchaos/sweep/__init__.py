"""Parameter sweeps: grids of independent runs, computed in chunks and labelled by their axes.

:func:`run_grid` is the one entry point every grid computation of the package goes
through (bifurcation diagrams, regime maps, basins, TOML sweeps), so that all of them
share the same chunking, storage and executors:

- ``spec``: a sweep described in TOML (:func:`load_spec`, :class:`SweepSpec`), validated whole;
- ``plan``: the runs, the chunks and the grid-wide values that keep results chunk-independent;
- ``store``, ``zarr_store``: the resumable chunked stores, a folder of netCDF chunk files or a
  Zarr v3 store at any fsspec location; ``location`` picks one (:func:`open_store`);
- ``engine``: the embedded and Dask executors, progress and the summary (:func:`run_sweep`);
- ``records``: the records by name (:data:`RECORDS`, :func:`register_record`);
- ``grid``: the runs of a grid, their context and the built-in records;
- ``api``: :func:`run_grid`.
"""

from wallchaos.sweep.api import run_grid
from wallchaos.sweep.grid import RunContext
from wallchaos.sweep.records import RECORDS, Record, get_record, register_record
from wallchaos.sweep.engine import SweepSummary, run_sweep
from wallchaos.sweep.spec import SweepSpec, load_spec
from wallchaos.sweep.location import open_store

__all__ = ["run_grid", "run_sweep", "open_store", "load_spec", "SweepSpec", "SweepSummary",
           "register_record", "get_record", "RECORDS", "Record", "RunContext"]
