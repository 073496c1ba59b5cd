"""Every plot function: takes ``ax=None``, returns the Axes, computes nothing."""

from wallchaos.plots.orbits import *  # noqa: F401,F403
from wallchaos.plots.orbits import __all__ as _orbits_all

__all__ = list(_orbits_all)
