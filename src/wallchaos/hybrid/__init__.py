"""Real and virtual robots in one run: a bridge between the swarm engine and robots over MQTT.

:func:`hybrid` runs a swarm whose virtual robots the engine integrates and whose real
robots send their poses over an MQTT broker, in lockstep or real time, and returns the
run's record; :func:`replay_file` re-runs a record in pure simulation. The core
(:mod:`~wallchaos.hybrid.core`, :mod:`~wallchaos.hybrid.loop`) knows no network; MQTT is
one transport (:mod:`~wallchaos.hybrid.mqtt`). See docs/hybrid.md.
"""

from wallchaos.hybrid.core import (
           MODES,
           STATUS,
           Command,
           HybridSetup,
           build_hybrid,
           robot_command,
)
from wallchaos.hybrid.emulator import EmulatedRobot, advance, emulate
from wallchaos.hybrid.loop import LocalTransport
from wallchaos.hybrid.mqtt import BrokerOptions, parse_broker
from wallchaos.hybrid.record import SIMULATED, differences, replay, setup_of
from wallchaos.hybrid.run import hybrid, replay_file, run_hybrid

__all__ = [
           "MODES",
           "SIMULATED",
           "STATUS",
           "BrokerOptions",
           "Command",
           "EmulatedRobot",
           "HybridSetup",
           "LocalTransport",
           "advance",
           "build_hybrid",
           "differences",
           "emulate",
           "hybrid",
           "parse_broker",
           "replay",
           "replay_file",
           "robot_command",
           "run_hybrid",
           "setup_of",
]
