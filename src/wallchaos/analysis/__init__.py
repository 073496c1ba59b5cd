"""Data behind the figures: pure computations returning xarray Datasets, no plotting.

- :mod:`~wallchaos.analysis.bifurcation`: section values against Φ, measured per column;
- :mod:`~wallchaos.analysis.cobweb`: the return map of one run's section values;
- :mod:`~wallchaos.analysis.paths`: paths with x mod λ, r sweeps, attractors in 3-D,
  Poincaré plots, the walls;
- :mod:`~wallchaos.analysis.measures`: distinct values, periods, spreads, jumps and
  attractor groups of section values.
"""

from .bifurcation import PAPER_Y0, bifurcation, phi_grid
from .cobweb import PAPER_LOG_SHIFT, cobweb, cobweb_from_section
from .paths import PAPER_R_VALUES, PAPER_WALLS, attractor_paths, poincare, r_sweep, trajectory, wall_profiles

__all__ = ["bifurcation", "phi_grid", "PAPER_Y0", "cobweb", "cobweb_from_section", "PAPER_LOG_SHIFT",
           "trajectory", "r_sweep", "attractor_paths", "poincare", "wall_profiles", "PAPER_WALLS",
           "PAPER_R_VALUES"]
