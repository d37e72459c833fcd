"""Tape-measure distances: visible, well-conditioned wall corners pin each beacon."""

from __future__ import annotations

import math

import numpy as np

from beaconnav.geometry import line_of_sight
from beaconnav.maps.floorplan import floor_plan_from_text
from beaconnav.sheet.tape import MIN_ANGLE_DEG, best_tape_pair, visible_corners

# 1 m cells: a 6 x 4 m room on the left, a wall with a door at x = 7, a second room.
ROOMS = """
##########
#......#.#
#......#.#
#........#
#......#.#
##########
"""


def test_that_the_chosen_corners_are_visible_and_the_distances_are_straight_lines() -> None:
    plan = floor_plan_from_text(ROOMS)
    beacon = (3.0, 1.0)  # on the bottom wall of the left room
    pair = best_tape_pair(plan, beacon)
    assert pair is not None
    for tape in pair.tapes:
        corner = np.array(tape.corner_xy)
        assert any(np.allclose(corner, c) for c in plan.corner_xy)
        assert math.isclose(tape.distance_m, math.dist(beacon, tape.corner_xy))
        # The tape line runs through the room, not through a wall.
        toward = (corner - np.array(beacon)) / tape.distance_m
        start, end = np.array(beacon) + 0.02 * toward, corner - 0.02 * toward
        assert line_of_sight(start, end.reshape(1, 2), plan.walls)[0]
    assert MIN_ANGLE_DEG <= pair.angle_deg <= 180.0 - MIN_ANGLE_DEG


def test_that_corners_behind_a_wall_are_not_offered() -> None:
    plan = floor_plan_from_text(ROOMS)
    corners = visible_corners(plan, (3.0, 1.0))
    # The far room's top corners are hidden by the wall at x = 7 (the door is at y = 2..3).
    assert corners.shape[0] > 0
    offered = {(float(x), float(y)) for x, y in corners}
    assert (7.0, 1.0) in offered
    assert (8.0, 5.0) not in offered and (9.0, 5.0) not in offered


def test_that_a_beacon_with_only_collinear_corners_gets_no_pair() -> None:
    # A long corridor seen from its middle: corners exist only at the far ends, beyond reach.
    corridor = "#" * 40 + "\n" + "#" + "." * 38 + "#\n" + "#" * 40
    plan = floor_plan_from_text(corridor)
    assert best_tape_pair(plan, (20.0, 1.0)) is None


def test_that_a_tape_may_run_along_a_wall_face_but_not_through_the_wall() -> None:
    from beaconnav.maps.mapio import load_map
    from tests.host.sheet.support import MAP

    plan = load_map(MAP)
    # The kitchen's north-east inside corner; the corridor wall (y 4.0 .. 4.2) runs west of it
    # to the door jamb at x = 13.4.
    offered = {(round(x, 2), round(y, 2)) for x, y in visible_corners(plan, (14.85, 4.0))}
    assert (13.4, 4.0) in offered  # along the wall's face, the kitchen side
    assert (13.4, 4.2) not in offered  # the jamb's far corner: only through the wall itself
