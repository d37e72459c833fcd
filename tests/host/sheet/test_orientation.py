"""A beacon's heading in words, against the wall or corner it is mounted on."""

from __future__ import annotations

from beaconnav.maps.floorplan import floor_plan_from_text
from beaconnav.sheet.orientation import compass_word, describe, mounting_at, wrap_deg

ROOM = """
########
#......#
#......#
#......#
########
"""


def test_that_a_beacon_on_a_flat_wall_is_told_against_the_wall_normal() -> None:
    plan = floor_plan_from_text(ROOM)
    mounting = mounting_at(plan, (4.0, 1.0))  # bottom wall, room above
    assert mounting.kind == "wall"
    assert mounting.reference_deg is not None
    assert abs(wrap_deg(mounting.reference_deg - 90.0)) < 1e-6
    assert describe(120.0, mounting, None) == "facing map NW, 30° left of the wall normal"
    assert describe(60.0, mounting, "the corridor").startswith("facing the corridor (map NE)")
    assert describe(60.0, mounting, None).endswith("30° right of the wall normal")
    assert describe(90.0, mounting, None).endswith("along the wall normal")


def test_that_a_beacon_in_an_inside_corner_is_told_against_its_bisector() -> None:
    plan = floor_plan_from_text(ROOM)
    mounting = mounting_at(plan, (1.0, 1.0))
    assert mounting.kind == "inside corner"
    assert describe(45.0, mounting, None).endswith("along the corner's bisector")


def test_that_a_point_inside_a_wall_is_enclosed() -> None:
    plan = floor_plan_from_text(ROOM)
    assert mounting_at(plan, (0.5, 2.5)).kind == "enclosed"


def test_that_compass_words_take_plus_y_as_north() -> None:
    assert [compass_word(a) for a in (0, 90, 180, 270, 315)] == ["E", "N", "W", "S", "SE"]
