"""Measuring the chaos: Lyapunov exponents, the 0–1 test, periods, regimes, bifurcation points, basins.

- :mod:`.lyapunov` -- largest exponents by the two-trajectory (Benettin) method, for the
  flow (:func:`lyapunov_exponent`, :func:`batch_lyapunov`) and the section map
  (:func:`section_map_lyapunov`, :func:`map_lyapunov` for any map);
- :mod:`.zero_one` -- the 0–1 test for chaos (Gottwald–Melbourne) on a section series;
- :mod:`.periods` -- period detection and regime classification from a section series;
- :mod:`.regimes` -- regime maps over Φ and initial states (``run_grid`` records
  ``"regime"`` and ``"lyapunov"``);
- :mod:`.attractors` -- comparing and matching attractors by their section clouds;
- :mod:`.bifpoints` -- bifurcation points by bisection, period-doubling cascades, border
  collisions;
- :mod:`.basins` -- basins of attraction over (y0, θ0);
- :mod:`.plots` -- their figures; :mod:`.report` -- the "Beyond the paper" report section.

The method, its parameters and what was measured with it are in docs/chaos.md.
"""

from .attractors import cloud_distance, match_attractors
from .basins import basins_of_attraction, write_basins
from .bifpoints import FEIGENBAUM_DELTA, bifurcation_points, write_bifurcation_points
from .lyapunov import (LyapunovResult, MapLyapunovResult, SectionMap, batch_lyapunov, lyapunov_exponent,
                       lyapunov_settings, map_lyapunov, section_map, section_map_lyapunov)
from .maps import logistic, logistic_series
from .periods import REGIMES, Regime, classify, detect_period
from .regimes import PAPER_Y0, paper_phi, reclassify, regime_map, write_regime_map
from .report import beyond_the_paper
from .zero_one import zero_one_test

__all__ = [
    "lyapunov_exponent", "batch_lyapunov", "lyapunov_settings", "LyapunovResult",
    "section_map", "SectionMap", "section_map_lyapunov", "map_lyapunov", "MapLyapunovResult",
    "zero_one_test",
    "detect_period", "classify", "Regime", "REGIMES",
    "regime_map", "reclassify", "write_regime_map", "paper_phi", "PAPER_Y0",
    "bifurcation_points", "write_bifurcation_points", "FEIGENBAUM_DELTA",
    "basins_of_attraction", "write_basins", "cloud_distance", "match_attractors",
    "logistic", "logistic_series",
    "beyond_the_paper",
]
