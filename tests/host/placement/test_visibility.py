"""Placement honours walls: beacons behind walls are not heard, corner beacons are."""

from __future__ import annotations

import numpy as np

from beaconnav.deployment import CoverageModel
from beaconnav.maps.floorplan import floor_plan_from_text
from beaconnav.maps.paths import PathSpec, Waypoint
from beaconnav.placement.build import build_problem
from beaconnav.placement.candidates import Candidates


def one_beacon(x: float, y: float, theta_deg: float) -> Candidates:
    return Candidates(
        xy=np.array([[x, y]]),
        theta_deg=np.array([theta_deg]),
        location=np.array([0]),
        location_xy=np.array([[x, y]]),
    )


def test_that_a_beacon_behind_a_wall_is_not_heard() -> None:
    # Two rooms side by side, a wall between them; the path runs through the right room only.
    plan = floor_plan_from_text(
        """
        #########
        #...#...#
        #...#...#
        #...#...#
        #########
        """
    )
    path = PathSpec([Waypoint(5.5, 2.5), Waypoint(7.5, 2.5)], sample_spacing_m=0.5)
    model = CoverageModel(coverage="disc", max_range_m=10.0)
    behind = build_problem(plan, path, model, one_beacon(1.0, 3.0, 0.0))
    assert not behind.covers.any()
    in_front = build_problem(plan, path, model, one_beacon(5.0, 3.99, 0.0))
    assert in_front.covers.all()


def test_that_a_beacon_on_a_wall_corner_hears_into_its_room_but_not_through_the_wall() -> None:
    # Beacon on the inside corner (5, 1) of the right room, heading 45 degrees; the triangle
    # reaches into the left room too, but the wall x in [4, 5] stops it.
    plan = floor_plan_from_text(
        """
        #########
        #.......#
        #...#...#
        #...#...#
        #########
        """
    )
    path = PathSpec([Waypoint(1.5, 1.5), Waypoint(7.5, 1.5)], sample_spacing_m=0.25)
    model = CoverageModel(coverage="disc", max_range_m=20.0)
    problem = build_problem(plan, path, model, one_beacon(5.0, 1.0, 45.0))
    route_x = problem.sample_xy[:, 0]
    heard = problem.covers[0]
    assert heard[(route_x > 5.0) & (problem.sample_xy[:, 1] < 3.0)].all()
    assert not heard[(route_x < 4.0) & (problem.sample_xy[:, 1] < 3.0)].any()
