"""Parameter sweeps: grids of independent runs, computed in chunks and labelled by their axes.

:func:`run_grid` is the one entry point every grid computation of the package goes
through (bifurcation diagrams, regime maps, basins, TOML sweeps), so that all of them
share the same chunking, storage and executors.
"""

from .grid import RECORDS, Record, register_record, run_grid

__all__ = ["run_grid", "register_record", "RECORDS", "Record"]
