"""The one simulated world (see ``simulator``): events for tests and benchmarks, host-link
bytes for replay and the demo, and the truth, all from the same seeded run."""

from beaconnav.motion import OdometryNoise
from beaconnav.sim.noise import PingOutcome, SimRangeNoise
from beaconnav.sim.simulator import Kidnap, Pings, SimConfig, WorldRun, simulate
from beaconnav.sim.world import World, load_world

__all__ = [
    "Kidnap",
    "OdometryNoise",
    "PingOutcome",
    "Pings",
    "SimConfig",
    "SimRangeNoise",
    "World",
    "WorldRun",
    "load_world",
    "simulate",
]
