"""Measurements of runs and their section series: data in, numbers and Datasets out, no drawing.

Data behind the figures:

- :mod:`~wallchaos.measures.bifurcation`: section values against Φ, measured per column;
- :mod:`~wallchaos.measures.cobweb`: the return map of one run's section values;
- :mod:`~wallchaos.measures.paths`: paths with x mod λ, r sweeps, attractors in 3-D,
  Poincaré plots, the walls;
- :mod:`~wallchaos.measures.series`: distinct values, bands, spreads and jumps of
  section values.

Chaos:

- :mod:`~wallchaos.measures.lyapunov`: largest exponents by the two-trajectory (Benettin)
  method, for the flow (:func:`lyapunov_exponent`, :func:`batch_lyapunov`) and the section
  map (:func:`section_map_lyapunov`, :func:`map_lyapunov` for any map), with either
  integration method;
- :mod:`~wallchaos.measures.spectrum`: all three exponents of the event-located flow from
  the variational equations with saltation matrices (:func:`lyapunov_spectrum`);
- :mod:`~wallchaos.measures.convergence`: does a claim survive Δt → 0 (both methods);
- :mod:`~wallchaos.measures.zero_one`: the 0–1 test for chaos (Gottwald–Melbourne);
- :mod:`~wallchaos.measures.periods`: the period rule (one series, or every run of a
  diagram at once) and regime classification;
- :mod:`~wallchaos.measures.regimes`: regime maps over Φ and initial states;
- :mod:`~wallchaos.measures.attractors`: the "same attractor" rules (section clouds for
  basins and jumps; value sets for a diagram's column);
- :mod:`~wallchaos.measures.bifpoints`: bifurcation points by bisection, period-doubling
  cascades, border collisions;
- :mod:`~wallchaos.measures.basins`: basins of attraction over (y0, θ0).

The methods, their parameters and what was measured with them are in docs/chaos.md.
"""

from wallchaos.measures.attractors import cloud_distance, match_attractors
from wallchaos.measures.basins import basins_of_attraction, write_basins
from wallchaos.measures.bifpoints import FEIGENBAUM_DELTA, bifurcation_points, write_bifurcation_points
from wallchaos.measures.bifurcation import bifurcation, phi_grid
from wallchaos.measures.cobweb import PAPER_LOG_SHIFT, cobweb, cobweb_from_section
from wallchaos.measures.lyapunov import (LyapunovResult, MapLyapunovResult, SectionMap, batch_lyapunov,
                                         lyapunov_exponent, lyapunov_settings, map_lyapunov, section_map,
                                         section_map_lyapunov)
from wallchaos.measures.maps import logistic, logistic_series
from wallchaos.measures.paths import (PAPER_R_VALUES, PAPER_WALLS, attractor_paths, poincare, r_sweep,
                                      trajectory, wall_profiles)
from wallchaos.measures.periods import REGIMES, Regime, classify, detect_period, series_periods
from wallchaos.measures.regimes import reclassify, regime_map, write_regime_map
from wallchaos.measures.spectrum import SpectrumResult, lyapunov_spectrum
from wallchaos.measures.zero_one import zero_one_test

__all__ = [
    "lyapunov_exponent", "batch_lyapunov", "lyapunov_settings", "LyapunovResult",
    "section_map", "SectionMap", "section_map_lyapunov", "map_lyapunov", "MapLyapunovResult",
    "zero_one_test", "lyapunov_spectrum", "SpectrumResult",
    "detect_period", "series_periods", "classify", "Regime", "REGIMES",
    "regime_map", "reclassify", "write_regime_map",
    "bifurcation_points", "write_bifurcation_points", "FEIGENBAUM_DELTA",
    "basins_of_attraction", "write_basins", "cloud_distance", "match_attractors",
    "logistic", "logistic_series",
    "bifurcation", "phi_grid", "cobweb", "cobweb_from_section", "PAPER_LOG_SHIFT",
    "trajectory", "r_sweep", "attractor_paths", "poincare", "wall_profiles", "PAPER_WALLS", "PAPER_R_VALUES",
]
