"""PlacementProblem: classes, the convex-hull (well-seen) test, the objective and fractions."""

from __future__ import annotations

import numpy as np
import pytest
import shapely

from beaconnav.deployment import CLASS_NAMES
from beaconnav.placement.problem import (
    PlacementProblem,
    class_fractions,
    in_closed_hull,
)

UTILITY = np.array([0.0, 1.0, 2.0, 3.0, 5.0])


def open_field(
    beacons_xy: list[tuple[float, float]],
    samples_xy: list[tuple[float, float]],
    covers: np.ndarray | None = None,
) -> PlacementProblem:
    k, s = len(beacons_xy), len(samples_xy)
    return PlacementProblem(
        candidate_xy=np.array(beacons_xy, dtype=float),
        candidate_theta_deg=np.zeros(k),
        covers=np.ones((k, s), dtype=bool) if covers is None else covers,
        sample_xy=np.array(samples_xy, dtype=float),
        sample_weight=np.full(s, 0.5),
        utility=UTILITY,
        candidate_location=np.arange(k),
        sample_length_m=np.full(s, 0.25),
    )


TRIANGLE = [(0.0, 0.0), (4.0, 0.0), (0.0, 4.0)]


def test_that_a_point_inside_the_triangle_of_three_covering_beacons_is_well_seen() -> None:
    problem = open_field(TRIANGLE, [(1.0, 1.0), (3.0, 3.0)])
    assert problem.classes([0, 1, 2]).tolist() == [4, 3]


def test_that_hull_edges_and_beacon_positions_count_as_inside() -> None:
    problem = open_field(TRIANGLE, [(2.0, 0.0), (2.0, 2.0), (0.0, 4.0), (2.0, -1e-6)])
    assert problem.classes([0, 1, 2]).tolist() == [4, 4, 4, 3]


def test_that_collinear_beacons_see_only_the_points_between_them() -> None:
    problem = open_field([(0.0, 0.0), (1.0, 0.0), (3.0, 0.0)], [(2.0, 0.0), (4.0, 0.0), (2, 1)])
    assert problem.classes([0, 1, 2]).tolist() == [4, 3, 3]


def test_that_only_the_covering_beacons_make_the_hull() -> None:
    covers = np.ones((4, 1), dtype=bool)
    covers[3, 0] = False  # the beacon that would close the hull around (1, 1) does not hear it
    problem = open_field([(0, 0), (2, 0), (2, -1), (0, 4)], [(1.0, 1.0)], covers)
    assert problem.classes([0, 1, 2, 3]).tolist() == [3]
    everyone_hears = open_field([(0, 0), (2, 0), (2, -1), (0, 4)], [(1.0, 1.0)])
    assert everyone_hears.classes([0, 1, 2, 3]).tolist() == [4]


def test_that_counts_below_three_give_classes_zero_one_two() -> None:
    covers = np.array(
        [[True, True, True, False], [False, True, True, False], [False, False, True, False]]
    )
    problem = open_field(TRIANGLE, [(1, 1)] * 4, covers)
    assert problem.classes([0, 1, 2]).tolist() == [1, 2, 4, 0]


def test_that_the_objective_is_weight_times_utility_summed() -> None:
    covers = np.array(
        [[True, True, True, False], [False, True, True, False], [False, False, True, False]]
    )
    problem = open_field(TRIANGLE, [(1, 1)] * 4, covers)
    # classes 1, 2, well-seen, 0 with weight 0.5 each: 0.5 * (1 + 2 + 5 + 0)
    assert problem.evaluate([0, 1, 2]) == pytest.approx(4.0)
    assert problem.evaluate([]) == 0.0


def test_that_class_fractions_are_by_length_exclusive_and_sum_to_one() -> None:
    covers = np.array(
        [[True, True, True, False], [False, True, True, False], [False, False, True, False]]
    )
    problem = open_field(TRIANGLE, [(1, 1)] * 4, covers)
    fractions = class_fractions(problem, [0, 1, 2])
    assert list(fractions) == list(CLASS_NAMES)
    assert fractions == {"0": 0.25, "1": 0.25, "2": 0.25, "well_heard": 0.0, "well_seen": 0.25}


def test_that_two_beacons_on_one_mounting_point_are_refused() -> None:
    problem = PlacementProblem(
        candidate_xy=np.zeros((2, 2)),
        candidate_theta_deg=np.array([0.0, 90.0]),
        covers=np.ones((2, 1), dtype=bool),
        sample_xy=np.ones((1, 2)),
        sample_weight=np.ones(1),
        utility=UTILITY,
        candidate_location=np.array([7, 7]),
    )
    with pytest.raises(ValueError, match="two beacons on one mounting point"):
        problem.evaluate([0, 1])
    with pytest.raises(ValueError, match="repeat"):
        problem.evaluate([0, 0])
    with pytest.raises(ValueError, match="out of range"):
        problem.evaluate([2])


def test_that_the_problem_arrays_are_read_only_copies() -> None:
    weights = np.ones(3)
    problem = open_field(TRIANGLE, [(1, 1)] * 3)
    problem = PlacementProblem(**{**problem.__dict__, "sample_weight": weights})
    weights[0] = 99.0
    assert problem.sample_weight[0] == 1.0
    with pytest.raises(ValueError):
        problem.covers[0, 0] = False


def test_that_a_problem_with_mismatched_shapes_is_refused() -> None:
    with pytest.raises(ValueError, match=r"sample_weight must be \(s,\)"):
        PlacementProblem(
            candidate_xy=np.zeros((1, 2)),
            candidate_theta_deg=np.zeros(1),
            covers=np.ones((1, 3), dtype=bool),
            sample_xy=np.zeros((3, 2)),
            sample_weight=np.ones(2),
            utility=UTILITY,
            candidate_location=np.zeros(1),
        )


def test_that_the_hull_test_agrees_with_shapely_on_random_point_sets() -> None:
    rng = np.random.default_rng(5)
    points = rng.uniform(0, 10, size=(400, 2))
    sites = rng.uniform(0, 10, size=(6, 2))
    member = rng.random((400, 6)) < 0.6
    ours = in_closed_hull(points, sites, member)
    for m in range(400):
        chosen = sites[member[m]]
        hull = shapely.MultiPoint(chosen).convex_hull if len(chosen) else None
        expected = hull is not None and hull.distance(shapely.Point(points[m])) < 1e-12
        if (
            hull is not None
            and abs(
                hull.exterior.distance(shapely.Point(points[m]))
                if hull.geom_type == "Polygon"
                else 1.0
            )
            < 1e-7
        ):
            continue  # too close to the boundary for a floating-point comparison
        assert ours[m] == expected, (m, chosen, points[m])
    assert 50 < ours.sum() < 350  # both outcomes are exercised
