"""Candidate poses: wall corners x 16 headings, wall-facing headings discarded; user files."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from beaconnav.errors import InputFileError
from beaconnav.maps.floorplan import floor_plan_from_text
from beaconnav.maps.mapio import load_map
from beaconnav.placement.candidates import (
    MountingPoint,
    candidates_from_points,
    corner_candidates,
    load_candidates,
)

ROOM_WITH_PILLAR = floor_plan_from_text(
    """
    #######
    #.....#
    #..#..#
    #.....#
    #######
    """
)


def headings_at(candidates: object, x: float, y: float) -> list[float]:
    xy = candidates.xy  # type: ignore[attr-defined]
    at = np.all(xy == [x, y], axis=1)
    return sorted(candidates.theta_deg[at].tolist())  # type: ignore[attr-defined]


def test_that_an_inside_room_corner_keeps_only_headings_strictly_into_the_room() -> None:
    candidates = corner_candidates(ROOM_WITH_PILLAR, 16)
    assert headings_at(candidates, 1.0, 1.0) == [22.5, 45.0, 67.5]
    assert headings_at(candidates, 6.0, 4.0) == [202.5, 225.0, 247.5]


def test_that_a_wall_tip_keeps_the_eleven_headings_into_its_open_three_quarters() -> None:
    # The pillar occupies cell x in [3, 4], y in [2, 3]; its corner (3, 2) has free space
    # everywhere except the quadrant x > 3, y > 2 (headings 0 .. 90 face the pillar).
    candidates = corner_candidates(ROOM_WITH_PILLAR, 16)
    kept = headings_at(candidates, 3.0, 2.0)
    assert len(kept) == 11
    assert kept == [112.5 + 22.5 * i for i in range(11)]


def test_that_poses_at_one_corner_share_a_location_id() -> None:
    candidates = corner_candidates(ROOM_WITH_PILLAR, 16)
    assert candidates.location_xy.shape == (8, 2)  # 4 room corners + 4 pillar corners
    assert candidates.k == 4 * 3 + 4 * 11
    np.testing.assert_array_equal(candidates.location_xy[candidates.location], candidates.xy)


def test_that_a_candidates_file_gives_mounting_points_with_or_without_headings(
    tmp_path: Path,
) -> None:
    (tmp_path / "c.yaml").write_text(
        "mounting_points:\n"
        "  - {x: 1.0, y: 1.0}\n"
        "  - {x: 3.5, y: 1.0, theta_deg: [90, 450, 135], label: wall}\n"
        "  - {x: 5.0, y: 3.0, theta_deg: 180}\n"
    )
    candidates = load_candidates(tmp_path / "c.yaml", ROOM_WITH_PILLAR)
    assert headings_at(candidates, 1.0, 1.0) == [22.5, 45.0, 67.5]
    assert headings_at(candidates, 3.5, 1.0) == [90.0, 90.0, 135.0]
    assert candidates.location.tolist() == [0, 0, 0, 1, 1, 1, 2]
    assert candidates.labels[3] == "wall"


def test_that_a_mounting_point_off_the_map_is_named_with_its_line(tmp_path: Path) -> None:
    (tmp_path / "c.yaml").write_text("mounting_points:\n  - {x: 1, y: 1}\n  - {x: 99, y: 1}\n")
    with pytest.raises(InputFileError, match=r"c\.yaml:3: mounting_points\[1\] \(99, 1\) is off"):
        load_candidates(tmp_path / "c.yaml", ROOM_WITH_PILLAR)


def test_that_mounting_points_that_only_face_walls_give_zero_candidates(tmp_path: Path) -> None:
    (tmp_path / "c.yaml").write_text("mounting_points:\n  - {x: 0.5, y: 0.5}\n")  # inside a wall
    with pytest.raises(InputFileError, match="no candidate poses: every heading"):
        load_candidates(tmp_path / "c.yaml", ROOM_WITH_PILLAR)


def test_that_an_empty_candidates_file_is_refused(tmp_path: Path) -> None:
    (tmp_path / "c.yaml").write_text("mounting_points: []\n")
    with pytest.raises(InputFileError, match="lists no mounting points"):
        load_candidates(tmp_path / "c.yaml", ROOM_WITH_PILLAR)


def test_that_a_thin_wall_end_in_a_plain_map_faces_both_rooms(tmp_path: Path) -> None:
    (tmp_path / "plan.yaml").write_text(
        "resolution_m: 0.1\nwalls:\n  - [[0, 0], [4, 0], [4, 2], [0, 2], [0, 0]]\n"
        "  - [[2, 0], [2, 1.5]]\nfree:\n  - [[0, 0], [4, 0], [4, 2], [0, 2]]\n"
    )
    plan = load_map(tmp_path / "plan.yaml")
    candidates = candidates_from_points(plan, [MountingPoint(2.0, 1.5)], 16)
    # Only the heading straight down the wall (270) faces it.
    assert 270.0 not in candidates.theta_deg.tolist()
    assert candidates.k == 15


def test_that_noise_specks_and_unknown_edges_hold_no_mounting_point() -> None:
    from beaconnav.maps.floorplan import floor_plan_from_text
    from beaconnav.placement.candidates import corner_candidates

    plan = floor_plan_from_text(
        """
        ##########
        #........?
        #...#....?
        #........?
        ##########
        """,
        resolution_m=0.1,
    )
    kept = {(round(x, 6), round(y, 6)) for x, y in corner_candidates(plan).location_xy}
    every = {(round(x, 6), round(y, 6)) for x, y in corner_candidates(plan, 16, 0.0).location_xy}
    speck = {(0.4, 0.2), (0.5, 0.2), (0.4, 0.3), (0.5, 0.3)}  # the one-cell blob's vertices
    assert speck <= every and not speck & kept
    assert (0.1, 0.1) in kept and (0.1, 0.4) in kept  # the room's inside corners
    unknown_bounded = floor_plan_from_text(
        """
        ??????
        ?....?
        ?..???
        ?....?
        ??????
        """,
        resolution_m=0.1,
    )
    assert unknown_bounded.corner_xy.size > 0
    assert corner_candidates(unknown_bounded).k == 0  # no wall was seen: nothing to mount on
