"""FloorPlan: transforms, wall extraction and corner vertices on hand-drawn grids."""

from __future__ import annotations

import numpy as np
import pytest

from beaconnav.maps.floorplan import FREE, OCCUPIED, floor_plan_from_text


def test_that_world_and_cell_coordinates_round_trip() -> None:
    plan = floor_plan_from_text("....\n....\n....", resolution_m=0.5, origin_xy=(-1.0, 2.0))
    rows, cols = plan.world_to_cell([[-0.9, 2.1], [0.99, 3.4]])
    assert rows.tolist() == [0, 2] and cols.tolist() == [0, 3]
    centres = plan.cell_to_world(rows, cols)
    np.testing.assert_allclose(centres, [[-0.75, 2.25], [0.75, 3.25]])
    assert plan.bounds == (-1.0, 2.0, 1.0, 3.5)


def test_that_the_text_map_puts_its_first_line_at_the_top() -> None:
    plan = floor_plan_from_text("#.\n..")
    assert plan.cell_state[1, 0] == OCCUPIED and plan.cell_state[0, 0] == FREE
    assert not plan.is_free([[0.5, 1.5]])[0]
    assert plan.is_free([[0.5, 0.5]])[0]


def test_that_points_off_the_map_are_not_free() -> None:
    plan = floor_plan_from_text("..\n..")
    assert plan.is_free([[-0.1, 0.5], [0.5, 2.0], [1.5, 1.5]]).tolist() == [False, False, True]


def test_that_a_single_free_cell_has_four_walls_and_four_corners() -> None:
    plan = floor_plan_from_text("###\n#.#\n###")
    walls = {tuple(w) for w in plan.walls.tolist()}
    assert walls == {(1, 1, 2, 1), (1, 2, 2, 2), (1, 1, 1, 2), (2, 1, 2, 2)}
    assert {tuple(c) for c in plan.corner_xy.tolist()} == {(1, 1), (2, 1), (1, 2), (2, 2)}


def test_that_the_walls_of_a_room_are_merged_into_straight_runs() -> None:
    plan = floor_plan_from_text("######\n#....#\n#....#\n######")
    assert plan.walls.shape == (4, 4)
    lengths = np.hypot(plan.walls[:, 2] - plan.walls[:, 0], plan.walls[:, 3] - plan.walls[:, 1])
    assert sorted(lengths.tolist()) == [2.0, 2.0, 4.0, 4.0]


def test_that_a_free_cell_on_the_border_gets_a_wall_on_the_map_edge() -> None:
    plan = floor_plan_from_text("..")
    walls = {tuple(w) for w in plan.walls.tolist()}
    assert (0, 0, 2, 0) in walls and (0, 1, 2, 1) in walls and (0, 0, 0, 1) in walls


def test_that_inside_corners_and_wall_tips_are_corners_but_straight_walls_are_not() -> None:
    # An L-shaped room: 6 corners, 5 inside (one free cell of 4) and 1 wall tip (3 of 4).
    plan = floor_plan_from_text(
        """
        #####
        #...#
        #.###
        #####
        """
    )
    corners = {tuple(c) for c in plan.corner_xy.tolist()}
    assert corners == {(1, 1), (2, 1), (2, 2), (4, 2), (4, 3), (1, 3)}
    assert (3, 3) not in corners  # the middle of the top wall


def test_that_diagonally_touching_free_cells_are_not_a_mounting_point() -> None:
    plan = floor_plan_from_text("####\n#.##\n##.#\n####")
    assert (2.0, 2.0) not in {tuple(c) for c in plan.corner_xy.tolist()}


def test_that_a_text_map_rejects_ragged_lines() -> None:
    with pytest.raises(ValueError, match="equally long"):
        floor_plan_from_text("...\n..")


def test_that_the_known_bounds_crop_unknown_padding_with_a_margin() -> None:
    from beaconnav.maps.floorplan import floor_plan_from_text

    plan = floor_plan_from_text(
        """
        ??????????
        ??####????
        ??#..#????
        ??####????
        ??????????
        """,
        resolution_m=1.0,
    )
    assert plan.known_bounds(0.0) == (2.0, 1.0, 6.0, 4.0)
    assert plan.known_bounds(0.5) == (1.5, 0.5, 6.5, 4.5)
    assert plan.known_bounds(10.0) == plan.bounds


def test_that_a_picture_shows_the_known_area_and_everything_drawn() -> None:
    import numpy as np

    from beaconnav.maps.floorplan import floor_plan_from_text
    from beaconnav.placement.render import _view

    plan = floor_plan_from_text("??????????\n??####????\n??#..#????\n??####????", resolution_m=1.0)
    assert _view(plan, None, None, [], margin_m=0.0) == (2.0, 0.0, 6.0, 3.0)
    route = np.array([[3.5, 1.5], [8.5, 1.5]])
    assert _view(plan, route, None, [(1.0, 1.0, 0.0)], margin_m=0.0) == (1.0, 0.0, 8.5, 3.0)
