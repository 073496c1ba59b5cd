"""Fixed-step RK4 and its runners: one trajectory, one section, batches of sections."""

from wallchaos.integrate.rk4 import batch_section, simulate
from wallchaos.integrate.section import backward, forward, run_section, section

__all__ = ["simulate", "section", "batch_section", "run_section", "forward", "backward"]
