"""Coverage shapes: the paper's triangle and the disc, at hand-computable points."""

from __future__ import annotations

import math

import numpy as np
import pytest

from beaconnav.deployment import CoverageModel, schema
from beaconnav.errors import BeaconnavError
from beaconnav.geometry import (
    COVERAGE_SHAPES,
    EDGE_TOLERANCE_M,
    HALF_ANGLE_RANGE_DEG,
    DiscCoverage,
    TriangleCoverage,
    shape_for,
)

ORIGIN = np.array([0.0, 0.0])


def test_that_the_triangle_far_edge_is_at_range_times_cos_half_angle() -> None:
    triangle = TriangleCoverage(half_angle_deg=30.0, max_range_m=2.0)
    far = 2.0 * math.cos(math.radians(30))
    points = np.array([[far - 1e-6, 0.0], [far + 1e-6, 0.0], [1.0, 0.0], [0.0, 0.0]])
    assert triangle.covers(ORIGIN, 0.0, points).tolist() == [True, False, True, True]


def test_that_the_triangle_sides_are_at_plus_minus_the_half_angle() -> None:
    triangle = TriangleCoverage(half_angle_deg=30.0, max_range_m=2.0)
    on_side = np.array([[math.cos(math.radians(a)), math.sin(math.radians(a))] for a in (29, 31)])
    assert triangle.covers(ORIGIN, 0.0, on_side).tolist() == [True, False]
    assert triangle.covers(ORIGIN, 0.0, on_side * [1, -1]).tolist() == [True, False]
    corner = triangle.vertices(ORIGIN, 0.0)[1]  # the left end of the far edge
    np.testing.assert_allclose(corner, [math.sqrt(3), 1.0])
    assert triangle.covers(ORIGIN, 0.0, corner[None, :]).tolist() == [True]


def test_that_nothing_behind_the_beacon_is_covered() -> None:
    triangle = TriangleCoverage(half_angle_deg=80.0, max_range_m=3.0)
    assert triangle.covers(ORIGIN, 0.0, np.array([[-0.1, 0.0], [-0.1, 0.01]])).tolist() == [
        False,
        False,
    ]


def test_that_the_heading_turns_the_triangle_and_the_apex_moves_with_the_beacon() -> None:
    triangle = TriangleCoverage(half_angle_deg=27.5, max_range_m=3.0)
    beacon = np.array([5.0, 5.0])
    points = np.array([[5.0, 7.0], [7.0, 5.0], [5.0, 3.0]])
    assert triangle.covers(beacon, 90.0, points).tolist() == [True, False, False]
    assert triangle.covers(beacon, 270.0, points).tolist() == [False, False, True]
    assert triangle.covers(beacon, -90.0, points).tolist() == [False, False, True]


def test_that_the_disc_ignores_the_heading() -> None:
    disc = DiscCoverage(max_range_m=1.0)
    points = np.array([[1.0, 0.0], [-0.6, 0.8], [0.8, 0.61]])
    assert disc.covers(ORIGIN, 0.0, points).tolist() == [True, True, False]
    assert disc.covers(ORIGIN, 123.0, points).tolist() == [True, True, False]


@pytest.mark.parametrize("half_angle_deg", [0.0, -5.0, 90.0, 120.0, 180.0])
def test_that_a_triangle_outside_zero_to_ninety_degrees_is_refused(half_angle_deg: float) -> None:
    with pytest.raises(BeaconnavError, match="0 < half_angle_deg < 90"):
        TriangleCoverage(half_angle_deg=half_angle_deg, max_range_m=3.0)


def test_that_a_shape_needs_a_positive_range() -> None:
    with pytest.raises(BeaconnavError, match="max_range_m must be > 0"):
        DiscCoverage(max_range_m=0.0)
    with pytest.raises(BeaconnavError, match="max_range_m must be > 0"):
        TriangleCoverage(half_angle_deg=30.0, max_range_m=float("nan"))


def test_that_the_schema_allows_exactly_the_half_angles_the_code_does() -> None:
    bounds = schema()["properties"]["model"]["properties"]["half_angle_deg"]
    low, high = HALF_ANGLE_RANGE_DEG
    assert bounds["exclusiveMinimum"] == low
    assert bounds["exclusiveMaximum"] == high
    assert set(schema()["properties"]["model"]["properties"]["coverage"]["enum"]) == set(
        COVERAGE_SHAPES
    )


def test_that_points_just_outside_an_edge_count_as_inside_within_the_tolerance() -> None:
    triangle = TriangleCoverage(half_angle_deg=30.0, max_range_m=2.0)
    far = 2.0 * math.cos(math.radians(30))
    within = np.array([[far + 0.5 * EDGE_TOLERANCE_M, 0.0], [-0.5 * EDGE_TOLERANCE_M, 0.0]])
    beyond = np.array([[far + 10 * EDGE_TOLERANCE_M, 0.0], [-10 * EDGE_TOLERANCE_M, 0.0]])
    assert triangle.covers(ORIGIN, 0.0, within).tolist() == [True, True]
    assert triangle.covers(ORIGIN, 0.0, beyond).tolist() == [False, False]
    disc = DiscCoverage(max_range_m=1.0)
    assert disc.covers(ORIGIN, 0.0, np.array([[1.0 + 0.5 * EDGE_TOLERANCE_M, 0.0]])).tolist() == [
        True
    ]


def test_that_the_outline_of_a_disc_lies_on_its_edge() -> None:
    disc = DiscCoverage(max_range_m=1.5)
    ring = disc.outline_xy(np.array([1.0, 2.0]), 0.0)
    np.testing.assert_allclose(np.hypot(ring[:, 0] - 1.0, ring[:, 1] - 2.0), 1.5)
    assert disc.covers(np.array([1.0, 2.0]), 0.0, ring).all()


def test_that_the_model_names_its_shape() -> None:
    assert isinstance(shape_for(CoverageModel()), TriangleCoverage)
    assert isinstance(shape_for(CoverageModel(coverage="disc")), DiscCoverage)
    with pytest.raises(BeaconnavError, match="unknown coverage model 'cone'"):
        shape_for(CoverageModel(coverage="cone"))
