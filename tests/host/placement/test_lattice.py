"""Triangular-lattice layouts (Lasla et al.): the count, the covering and E[X] of the 2-TLA."""

from __future__ import annotations

import math

import numpy as np
import pytest

from beaconnav.placement.lattice import (
    SECOND_LAYER_OFFSETS,
    hexagon_expected_area,
    lattice_start_poses,
    prune_redundant,
    snap_to_candidates,
    tla_count_formula,
    triangular_lattice,
    two_layer_lattice,
)

BOX = (0.0, 0.0, 100.0, 100.0)


def _largest_gap_m(points: np.ndarray, bounds: tuple[float, float, float, float]) -> float:
    xs = np.linspace(bounds[0], bounds[2], 101)
    ys = np.linspace(bounds[1], bounds[3], 101)
    grid = np.stack(np.meshgrid(xs, ys), axis=-1).reshape(-1, 2)
    nearest2 = np.min(np.sum((grid[None] - points[:, None]) ** 2, axis=2), axis=0)
    return float(np.sqrt(nearest2.max()))


def test_that_the_formula_gives_39_anchors_for_100_by_100_m_at_10_m() -> None:
    assert tla_count_formula(100.0, 100.0, 10.0) == 39


def test_that_lattice_neighbours_are_sqrt3_r_apart() -> None:
    points = triangular_lattice(BOX, 10.0)
    distance = np.hypot(*(points[:, None] - points[None]).transpose(2, 0, 1))
    np.fill_diagonal(distance, np.inf)
    assert distance.min(axis=1) == pytest.approx(math.sqrt(3.0) * 10.0)


def test_that_the_lattice_and_its_pruned_form_cover_the_area_with_more_than_39() -> None:
    points = triangular_lattice(BOX, 10.0, (4.0, 6.0))
    assert _largest_gap_m(points, BOX) <= 10.0 + 1e-6
    pruned = prune_redundant(points, BOX, 10.0)
    assert _largest_gap_m(pruned, BOX) <= 10.0 + 1e-6
    assert tla_count_formula(100.0, 100.0, 10.0) < len(pruned) <= len(points)


def test_that_the_second_layer_is_the_first_shifted() -> None:
    first, second = two_layer_lattice(BOX, 10.0, "three")
    shifted = first + np.array([0.0, 10.0])
    common = {tuple(np.round(p, 6)) for p in shifted} & {tuple(np.round(p, 6)) for p in second}
    assert len(common) >= 0.8 * len(second)


def test_that_the_three_way_cut_gives_equal_pieces_and_e_x_of_sqrt3_over_2() -> None:
    rng = np.random.default_rng(3)
    expected, pieces = hexagon_expected_area(SECOND_LAYER_OFFSETS["three"], 1.0, 200_000, rng)
    assert len(pieces) == 3
    assert pieces == pytest.approx([math.sqrt(3.0) / 2.0] * 3, rel=0.02)
    assert expected == pytest.approx(math.sqrt(3.0) / 2.0, rel=0.01)


def test_that_the_four_way_cut_gives_e_x_of_13_over_8_sqrt3() -> None:
    rng = np.random.default_rng(4)
    expected, pieces = hexagon_expected_area(SECOND_LAYER_OFFSETS["four"], 1.0, 200_000, rng)
    big, small = 5.0 * math.sqrt(3.0) / 8.0, math.sqrt(3.0) / 8.0
    assert pieces == pytest.approx([big, big, small, small], rel=0.03)
    assert expected == pytest.approx(13.0 / (8.0 * math.sqrt(3.0)), rel=0.01)
    three, _ = hexagon_expected_area(SECOND_LAYER_OFFSETS["three"], 1.0, 200_000, rng)
    assert three < expected


def test_that_lattice_points_snap_to_the_nearest_free_mounting_points() -> None:
    candidate_xy = np.array([[0.0, 0.0], [0.0, 0.0], [5.0, 0.0], [5.2, 0.0], [10.0, 0.0]])
    location = np.array([0, 0, 1, 2, 3])
    preference = np.array([1.0, 3.0, 0.0, 0.0, 0.0])
    points = np.array([[0.1, 0.0], [5.05, 0.1], [0.0, 0.2]])
    # Pose 1 beats pose 0 at mounting point 0 (it hears more); the third point wants point 0
    # again and is skipped; padding to 3 takes the farthest point left, (10, 0).
    assert snap_to_candidates(points, candidate_xy, 3, location, preference).tolist() == [1, 2, 4]
    # Points 1 and 2 (5 m and 5.2 m) conflict: the second lattice point's neighbour is refused.
    conflict = np.eye(4, dtype=bool)
    conflict[1, 2] = conflict[2, 1] = True
    points = np.array([[5.2, 0.0], [5.0, 0.0]])
    assert snap_to_candidates(points, candidate_xy, 2, location, preference, conflict).tolist() == [
        3,
        1,
    ]
    # Too many: a spread-out subset, farthest-point order from the first.
    many = snap_to_candidates(candidate_xy, candidate_xy, 2, location, preference)
    assert many.tolist() == [1, 4]


def test_that_the_lattice_start_covers_the_route_box_with_lattice_spacing() -> None:
    xs = np.arange(0.0, 20.01, 0.5)
    grid = np.stack(np.meshgrid(xs, xs), axis=-1).reshape(-1, 2)
    samples = np.array([[2.0, 2.0], [18.0, 18.0]])
    covers = np.ones((len(grid), 2), dtype=bool)
    poses = lattice_start_poses(samples, grid, np.arange(len(grid)), covers, 12, 4.0)
    chosen = grid[poses]
    spacing = np.hypot(*(chosen[:, None, :] - chosen[None]).transpose(2, 0, 1))
    np.fill_diagonal(spacing, np.inf)
    # Lattice neighbours are sqrt(3) R = 6.93 m apart, up to the 0.5 m grid's snapping; the
    # 12 kept are a spread-out subset of them, never closer.
    assert len(poses) == 12 == len(set(poses))
    assert spacing.min() >= math.sqrt(3) * 4.0 - 0.75
