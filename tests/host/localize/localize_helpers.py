"""Small deployments built in memory for the localiser tests."""

from __future__ import annotations

import math

from beaconnav.deployment import Beacon, CoverageModel, Deployment
from beaconnav.sim import SimConfig, World, WorldRun, simulate


def ring_deployment(
    points: list[tuple[float, float]],
    centre: tuple[float, float] = (2.0, 2.0),
    coverage: str = "disc",
    half_angle_deg: float = 60.0,
    max_range_m: float = 6.5,
) -> Deployment:
    """Beacons at ``points``, each aimed at ``centre``."""
    beacons = [
        Beacon(
            id=index + 1,
            x=x,
            y=y,
            theta_deg=math.degrees(math.atan2(centre[1] - y, centre[0] - x)),
        )
        for index, (x, y) in enumerate(points)
    ]
    return Deployment(
        beacons=beacons,
        model=CoverageModel(
            coverage=coverage, half_angle_deg=half_angle_deg, max_range_m=max_range_m
        ),
    )


SQUARE_4 = [(0.0, 0.0), (4.0, 0.0), (4.0, 4.0), (0.0, 4.0)]
RING_8 = [(0, 0), (2, 0), (4, 0), (4, 2), (4, 4), (2, 4), (0, 4), (0, 2)]


def square_deployment() -> Deployment:
    return ring_deployment(SQUARE_4)


def ring_deployment_8() -> Deployment:
    return ring_deployment([(float(x), float(y)) for x, y in RING_8])


def world_run(
    deployment: Deployment, route: list[tuple[float, float]], seed: int, **config: object
) -> WorldRun:
    """The simulated world driving straight through ``route`` (no map)."""
    return simulate(deployment, World.through(route), SimConfig(seed=seed, **config))  # type: ignore[arg-type]
