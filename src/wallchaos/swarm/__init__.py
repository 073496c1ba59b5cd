"""Swarms of wall-following robots that see the wall and each other (MODEL.md, "A swarm").

:func:`swarm` validates, integrates (synchronous RK4, a cell list, all cores) and returns
an xarray Dataset over (t, robot); see docs/swarm.md.
"""

from wallchaos.swarm.run import CSV_COLUMNS, SWARM_SUFFIXES, robot_section, run_setup, swarm
from wallchaos.swarm.setup import PLACEMENTS, SwarmSetup, build_setup
from wallchaos.swarm.step import SEEN_NONE, SEEN_WALL

__all__ = ["swarm", "robot_section", "run_setup", "build_setup", "SwarmSetup", "PLACEMENTS",
           "SEEN_NONE", "SEEN_WALL", "CSV_COLUMNS", "SWARM_SUFFIXES"]
