"""Line of sight against walls, and a beacon's sight lines starting off its mounting wall."""

from __future__ import annotations

import numpy as np

from beaconnav.geometry import (
    SIGHT_LINE_NUDGE_M,
    DiscCoverage,
    TriangleCoverage,
    beacon_covers,
    beacon_sight_clear,
    line_of_sight,
    sight_line_origin,
    walls_near,
)

WALL = np.array([[1.0, -1.0, 1.0, 1.0]])  # x = 1 from y = -1 to 1


def test_that_a_sight_line_crossing_a_wall_is_blocked() -> None:
    points = np.array([[2.0, 0.0], [0.5, 0.0], [2.0, 3.0]])
    assert line_of_sight(np.array([0.0, 0.0]), points, WALL).tolist() == [False, True, True]


def test_that_touching_a_wall_end_blocks_but_grazing_along_it_does_not() -> None:
    through_end = np.array([[2.0, 2.0]])  # the line from (0, 0) passes (1, 1)
    assert line_of_sight(np.array([0.0, 0.0]), through_end, WALL).tolist() == [False]
    along = np.array([[1.0, 3.0]])  # collinear with the wall, beyond its end
    assert line_of_sight(np.array([1.0, 2.0]), along, WALL).tolist() == [True]


def test_that_no_walls_or_no_points_mean_everything_is_clear() -> None:
    assert line_of_sight([0.0, 0.0], np.array([[2.0, 0.0]]), []).tolist() == [True]
    assert line_of_sight([0.0, 0.0], np.zeros((0, 2)), WALL).tolist() == []
    assert beacon_sight_clear([0.0, 0.0], 0.0, np.zeros((0, 2)), WALL).tolist() == []


def test_that_many_points_are_cast_in_blocks_with_the_same_answer() -> None:
    rng = np.random.default_rng(3)
    points = rng.uniform(-3.0, 3.0, (10_000, 2))
    expected = ~((points[:, 0] > 1.0) & (np.abs(points[:, 1]) < points[:, 0]))
    clear = line_of_sight(np.zeros(2), points, WALL)
    # Beyond x = 1, the wall's two ends subtend |y| < x from the origin.
    near_an_end = np.abs(np.abs(points[:, 1]) - points[:, 0]) < 1e-9
    assert np.array_equal(clear[~near_an_end], expected[~near_an_end])


def test_that_walls_near_keeps_walls_that_reach_the_disc_and_drops_far_ones() -> None:
    walls = np.array([[1.0, -1.0, 1.0, 1.0], [5.0, 5.0, 6.0, 5.0], [-2.0, 0.5, -1.5, 0.5]])
    kept = walls_near(walls, np.array([0.0, 0.0]), 1.0)
    assert kept.tolist() == [[1.0, -1.0, 1.0, 1.0]]


def test_that_a_beacon_on_a_wall_corner_sees_past_its_own_wall() -> None:
    # Beacon on the corner (0, 0) of two walls along +x and +y, heading into the room (45 deg).
    corner = np.array([[0.0, 0.0, 4.0, 0.0], [0.0, 0.0, 0.0, 4.0]])
    points = np.array([[1.0, 1.0], [3.0, 0.5], [-1.0, -1.0]])
    assert line_of_sight(np.zeros(2), points, corner).tolist() == [False, False, False]
    assert beacon_sight_clear(np.zeros(2), 45.0, points, corner).tolist() == [True, True, False]
    np.testing.assert_allclose(
        sight_line_origin(np.zeros(2), 45.0), SIGHT_LINE_NUDGE_M * np.sqrt([0.5, 0.5])
    )


def test_that_a_beacon_covers_what_its_shape_holds_and_it_can_see() -> None:
    walls = np.array([[2.0, -1.0, 2.0, 1.0]])
    points = np.array([[1.0, 0.0], [3.0, 0.0], [1.0, 1.5], [-1.0, 0.0]])
    disc = DiscCoverage(max_range_m=5.0)
    assert beacon_covers(disc, np.zeros(2), 0.0, points, walls).tolist() == [
        True,
        False,
        True,
        True,
    ]
    triangle = TriangleCoverage(half_angle_deg=30.0, max_range_m=5.0)
    assert beacon_covers(triangle, np.zeros(2), 0.0, points, walls).tolist() == [
        True,
        False,
        False,
        False,
    ]
