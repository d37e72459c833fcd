"""Wall cleaning: specks hold no mounting point, a rotated wall's staircase collapses."""

from __future__ import annotations

import math

import numpy as np

from beaconnav.maps.floorplan import FREE, OCCUPIED, UNKNOWN, floor_plan_from_grid
from beaconnav.maps.walls import cleaned_free, real_wall_cells, wall_corners

RESOLUTION_M = 0.05


def rotated_room(angle_deg: float, specks: int = 0, seed: int = 0):  # type: ignore[no-untyped-def]
    """A 4 m x 3 m room turned by ``angle_deg`` (pixel staircases), walls 2 cells thick,
    unknown outside, ``specks`` single occupied cells scattered inside."""
    size = 140
    rows, cols = np.mgrid[0:size, 0:size]
    x = (cols + 0.5 - size / 2) * RESOLUTION_M
    y = (rows + 0.5 - size / 2) * RESOLUTION_M
    a = math.radians(angle_deg)
    u = x * math.cos(a) + y * math.sin(a)
    v = -x * math.sin(a) + y * math.cos(a)
    inside = (np.abs(u) < 2.0) & (np.abs(v) < 1.5)
    wall = (np.abs(u) < 2.1) & (np.abs(v) < 1.6) & ~inside
    state = np.full((size, size), UNKNOWN, dtype=np.int8)
    state[inside] = FREE
    state[wall] = OCCUPIED
    rng = np.random.default_rng(seed)
    free_r, free_c = np.nonzero((np.abs(u) < 1.5) & (np.abs(v) < 1.0))
    for i in rng.choice(free_r.size, size=specks, replace=False):
        state[free_r[i], free_c[i]] = OCCUPIED
    return floor_plan_from_grid(state, RESOLUTION_M, (0.0, 0.0))


def test_that_a_rotated_room_keeps_few_corners_near_its_four_real_ones() -> None:
    plan = rotated_room(20.0)
    walls = wall_corners(plan)
    assert walls.grid_corners > 100  # every staircase step is a grid corner
    assert 4 <= walls.simplified <= 24
    centre = np.array([3.5, 3.5])
    a = math.radians(20.0)
    rotation = np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])
    real = centre + np.array([[2, 1.5], [-2, 1.5], [-2, -1.5], [2, -1.5]]) @ rotation.T
    for corner in real:  # each real corner keeps a mounting point within 15 cm
        assert np.min(np.hypot(*(walls.xy - corner).T)) < 0.15


def test_that_an_axis_aligned_room_keeps_every_grid_corner() -> None:
    plan = rotated_room(0.0)
    walls = wall_corners(plan)
    assert walls.simplified == walls.on_real_walls == 4


def test_that_noise_specks_are_not_walls_and_their_holes_are_filled() -> None:
    plan = rotated_room(0.0, specks=12)
    assert plan.corner_xy.shape[0] >= 4 + 2 * 12  # (specks may touch)
    assert not real_wall_cells(plan)[plan.cell_state == OCCUPIED].all()
    assert cleaned_free(plan).sum() > plan.free.sum()
    assert wall_corners(plan).simplified == 4


def test_that_a_map_without_walls_has_no_mounting_points() -> None:
    state = np.full((20, 20), UNKNOWN, dtype=np.int8)
    state[5:15, 5:15] = FREE
    plan = floor_plan_from_grid(state, RESOLUTION_M, (0.0, 0.0))
    assert wall_corners(plan).xy.shape == (0, 2)
