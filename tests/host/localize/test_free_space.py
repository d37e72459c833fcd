"""Global start on padded SLAM-style maps: particles come from the list of free cells."""

from __future__ import annotations

import math

import numpy as np
from localize_helpers import ring_deployment

from beaconnav._types import BoolArray, FloatArray
from beaconnav.localize.filter import LocalizerConfig
from beaconnav.localize.maps import FreeSpaceSampler
from beaconnav.localize.runner import Localizer
from beaconnav.sim import SimConfig, World, simulate


class PaddedMap:
    """100 m x 100 m of image, free space a 6 m x 4 m room at (60, 70): 0.24 % free."""

    room = (60.0, 70.0, 66.0, 74.0)

    def bounds(self) -> tuple[float, float, float, float]:
        return (0.0, 0.0, 100.0, 100.0)

    def is_free(self, points_xy: FloatArray) -> BoolArray:
        x0, y0, x1, y1 = self.room
        x, y = points_xy[:, 0], points_xy[:, 1]
        free: BoolArray = (x > x0) & (x < x1) & (y > y0) & (y < y1)
        return free

    def line_of_sight(self, origin_xy: tuple[float, float], points_xy: FloatArray) -> BoolArray:
        return np.ones(len(points_xy), dtype=bool)

    @property
    def walls(self) -> FloatArray:
        return np.zeros((0, 4))


def test_that_draws_cover_only_the_free_room_and_all_of_it() -> None:
    sampler = FreeSpaceSampler(PaddedMap(), cell_m=0.1)
    points = sampler.sample(20_000, np.random.default_rng(1))
    assert PaddedMap().is_free(points).all()
    # Uniform over the room: each quarter gets a quarter of the draws.
    left = points[:, 0] < 63.0
    low = points[:, 1] < 72.0
    for part in (left & low, left & ~low, ~left & low, ~left & ~low):
        assert abs(part.mean() - 0.25) < 0.02
    assert math.isclose(sampler.free_area_m2, 24.0, rel_tol=0.05)


def test_that_a_global_start_on_a_padded_map_finds_the_robot() -> None:
    x0, y0 = 60.0, 70.0
    corners = [(x0, y0), (x0 + 6, y0), (x0 + 6, y0 + 4), (x0, y0 + 4)]
    deployment = ring_deployment(corners, centre=(x0 + 3, y0 + 2))
    run = simulate(
        deployment,
        World.through([(x0 + 1, y0 + 1), (x0 + 5, y0 + 1), (x0 + 5, y0 + 3)]),
        SimConfig(seed=2),
    )
    localizer = Localizer(deployment, PaddedMap(), LocalizerConfig(n_particles=2000), seed=1)
    last = None
    for event in run.events():
        estimate = localizer.feed(event)
        if estimate is not None:
            last = estimate
    assert last is not None
    assert localizer.stats.initialisations["lateration"] == 1
    true = run.poses_at([last.t_s])[0]
    assert math.hypot(last.x_m - true[0], last.y_m - true[1]) < 0.05
