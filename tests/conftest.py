import os
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, settings

# The naive twins and helpers live beside this file; test modules in sub-folders import them by name.
sys.path.insert(0, str(Path(__file__).resolve().parent))

# Derandomised by default so CI is repeatable; WALLCHAOS_HYPOTHESIS=random explores afresh.
settings.register_profile(
    "ci", derandomize=True, deadline=None, print_blob=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
settings.register_profile("random", deadline=None, print_blob=True,
                          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
settings.load_profile("random" if os.environ.get("WALLCHAOS_HYPOTHESIS") == "random" else "ci")

WALL_NAMES = ["square", "triangle", "sawtooth", "sine", "flat"]


@pytest.fixture
def rng():
    return np.random.default_rng(20261214)
