"""The model of MODEL.md: parameters, walls, the exact sensor, control laws, the right-hand side.

Nothing here imports any other part of the package (only :mod:`wallchaos.config`).
"""

from wallchaos.model import walls
from wallchaos.model.laws import LAWS, ControlLaw, get_law
from wallchaos.model.params import ParameterError, RobotParams, format_phi, parse_phi
from wallchaos.model.sensor import Reading, sense
from wallchaos.model.walls import Wall, get_wall, load_wall

__all__ = ["walls", "Wall", "get_wall", "load_wall", "RobotParams", "ParameterError", "parse_phi",
           "format_phi", "sense", "Reading", "ControlLaw", "LAWS", "get_law"]
