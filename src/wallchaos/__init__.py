"""wallchaos: wall-following robots and their transition to chaos.

The model is MODEL.md's: a robot at constant speed with one forward distance sensor of
half field of view Φ, steering with ω = α(s − r) along an infinite periodic wall.

>>> import wallchaos as wc
>>> traj = wc.simulate("sawtooth", phi="19/64pi", y0=-2.0, steps=3000)
>>> sec = wc.section("square", phi="pi/4", t_max=3000)
"""

from wallchaos._version import __version__
from wallchaos.integrate.rk4 import batch_section, simulate
from wallchaos.integrate.section import backward, forward, run_section, section
from wallchaos.model import walls
from wallchaos.model.controllers import Controller, controller, load_controller
from wallchaos.model.sensors import Sensor
from wallchaos.model.laws import LAWS, ControlLaw
from wallchaos.model.params import ParameterError, RobotParams, format_phi, parse_phi
from wallchaos.model.sensor import Reading, sense
from wallchaos.model.walls import Wall, get_wall, load_wall
from wallchaos.swarm import swarm

__all__ = [
    "walls", "Wall", "get_wall", "load_wall",
    "RobotParams", "ParameterError", "parse_phi", "format_phi",
    "sense", "Reading",
    "ControlLaw", "LAWS", "Controller", "controller", "load_controller", "Sensor",
    "simulate", "section", "batch_section", "run_section", "forward", "backward",
    "swarm",
]
