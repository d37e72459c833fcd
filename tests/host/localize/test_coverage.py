"""Coverage and walls: the localiser uses the geometry model and honours walls."""

from __future__ import annotations

import numpy as np
from localize_helpers import ring_deployment

from beaconnav._types import BoolArray, FloatArray
from beaconnav.geometry import TriangleCoverage
from beaconnav.localize.coverage import BeaconTable, Visibility
from beaconnav.localize.maps import BoxMap


class WallMap:
    """A 4 x 4 m room split by a wall along x = 2 from y = 0 to y = 3 (a door above)."""

    def bounds(self) -> tuple[float, float, float, float]:
        return (0.0, 0.0, 4.0, 4.0)

    def is_free(self, points_xy: FloatArray) -> BoolArray:
        inside = BoxMap(0.0, 0.0, 4.0, 4.0).is_free(points_xy)
        in_wall = (np.abs(points_xy[:, 0] - 2.0) < 0.05) & (points_xy[:, 1] < 3.0)
        free: BoolArray = inside & ~in_wall
        return free

    @property
    def walls(self) -> FloatArray:
        return np.array([[2.0, 0.0, 2.0, 3.0]])


def test_that_triangle_coverage_matches_the_placement_model() -> None:
    deployment = ring_deployment(
        [(0.0, 0.0)], centre=(1.0, 1.0), coverage="triangle", half_angle_deg=27.5, max_range_m=3.0
    )
    table = BeaconTable.from_deployment(deployment)
    points = np.random.default_rng(1).uniform(-1.0, 4.0, (5000, 2))
    ours = table.covers(0, points[:, 0], points[:, 1])
    theirs = TriangleCoverage(27.5, 3.0).covers(np.zeros(2), 45.0, points)
    assert np.array_equal(ours, theirs)


def test_that_a_beacon_behind_a_wall_is_not_heard() -> None:
    deployment = ring_deployment([(0.5, 1.0)], centre=(3.0, 1.0), coverage="disc", max_range_m=6.0)
    visibility = Visibility(BeaconTable.from_deployment(deployment), WallMap(), cell_m=0.05)
    x = np.array([1.5, 3.0, 2.5])
    y = np.array([1.0, 1.0, 3.9])
    # Same room: heard. Behind the wall: not. Through the door above the wall: heard.
    assert visibility.visible(0, x, y).tolist() == [True, False, True]


def test_that_particles_inside_a_wall_or_off_the_map_are_not_free() -> None:
    deployment = ring_deployment([(0.5, 1.0)], coverage="disc")
    visibility = Visibility(BeaconTable.from_deployment(deployment), WallMap(), cell_m=0.05)
    free = visibility.free(np.array([1.0, 2.0, 9.0]), np.array([1.0, 1.0, 1.0]))
    assert free.tolist() == [True, False, False]


def test_that_a_floor_plan_wall_blocks_a_beacon_through_the_adapter() -> None:
    from beaconnav.localize.maps import FloorPlanMap
    from beaconnav.maps.floorplan import floor_plan_from_text

    # 0.5 m cells; a wall column at x = 2.0..2.5 m with a gap in the top row.
    plan = floor_plan_from_text(
        """
        .........
        ....#....
        ....#....
        ....#....
        """,
        resolution_m=0.5,
    )
    area = FloorPlanMap(plan)
    deployment = ring_deployment([(0.5, 0.5)], centre=(4.0, 0.5), coverage="disc", max_range_m=6.0)
    visibility = Visibility(BeaconTable.from_deployment(deployment), area, cell_m=0.05)
    x = np.array([1.5, 3.5, 2.25])
    y = np.array([0.5, 0.5, 0.75])
    assert visibility.visible(0, x, y).tolist() == [True, False, False]
    assert visibility.free(x, y).tolist() == [True, True, False]


def test_that_the_box_shortcut_agrees_with_the_cells_it_covers() -> None:
    deployment = ring_deployment([(0.5, 0.5), (3.5, 0.5), (3.5, 3.5), (0.5, 3.5)], (2.0, 2.0))
    beacons = BeaconTable.from_deployment(deployment)
    visibility = Visibility(beacons, WallMap(), cell_m=0.1)
    rng = np.random.default_rng(4)
    answers: set[bool | None] = set()
    for _ in range(300):
        centre = rng.uniform(-0.5, 4.5, 2)
        spread = rng.uniform(0.0, 0.6)
        points = centre + spread * rng.standard_normal((50, 2))
        x32 = points[:, 0].astype(np.float32)
        y32 = points[:, 1].astype(np.float32)
        box = visibility.cell_box(x32, y32)
        cells = visibility.cells(x32, y32)
        for index in range(len(beacons)):
            seen = visibility.visible_cells(index, cells).astype(bool)
            verdict = visibility.visible_in_box(index, box)
            answers.add(verdict)
            if verdict is not None:
                assert (seen == verdict).all()
        free = visibility.free_cells(cells)
        verdict = visibility.free_in_box(box)
        if verdict is not None:
            assert (free == verdict).all()
    assert answers == {True, False, None}
