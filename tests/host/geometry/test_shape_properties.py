"""Property tests: the coverage shapes against an independent reference (shapely), on random
points and on points exactly on their edges."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import Point, Polygon

from beaconnav.geometry import EDGE_TOLERANCE_M, DiscCoverage, TriangleCoverage

coordinates = st.floats(min_value=-10.0, max_value=10.0, allow_nan=False)
headings_deg = st.floats(min_value=-720.0, max_value=720.0, allow_nan=False)
half_angles_deg = st.floats(min_value=0.5, max_value=89.5, allow_nan=False)
ranges_m = st.floats(min_value=0.1, max_value=10.0, allow_nan=False)
fractions = st.lists(st.floats(min_value=0.0, max_value=1.0), min_size=1, max_size=30)
seeds = st.integers(min_value=0, max_value=2**32 - 1)

#: Outside points closer than this to the reference boundary are not judged: a triangle whose
#: sides are each widened by the tolerance pokes out by up to tolerance / sin(corner angle).
UNDECIDED_M = 1e-6


def _edge_points(corners: np.ndarray, t: list[float]) -> np.ndarray:
    """Points exactly on each of the triangle's three edges, at fractions ``t`` along it."""
    fraction = np.asarray(t)[:, None]
    edges = [(corners[i], corners[(i + 1) % 3]) for i in range(3)]
    return np.vstack([start + fraction * (end - start) for start, end in edges])


@settings(max_examples=200, deadline=None)
@given(
    x=coordinates,
    y=coordinates,
    theta_deg=headings_deg,
    half_angle_deg=half_angles_deg,
    max_range_m=ranges_m,
    seed=seeds,
)
def test_that_the_triangle_covers_exactly_the_reference_polygon(
    x: float, y: float, theta_deg: float, half_angle_deg: float, max_range_m: float, seed: int
) -> None:
    triangle = TriangleCoverage(half_angle_deg, max_range_m)
    beacon = np.array([x, y])
    reference = Polygon(triangle.vertices(beacon, theta_deg))
    points = beacon + np.random.default_rng(seed).uniform(-1.2, 1.2, (200, 2)) * max_range_m
    distance = np.array([reference.distance(Point(p)) for p in points])
    covered = triangle.covers(beacon, theta_deg, points)
    assert covered[distance == 0.0].all()
    assert not covered[distance > UNDECIDED_M].any()


@settings(max_examples=200, deadline=None)
@given(
    x=coordinates,
    y=coordinates,
    theta_deg=headings_deg,
    half_angle_deg=half_angles_deg,
    max_range_m=ranges_m,
    t=fractions,
)
def test_that_points_on_a_triangle_edge_are_covered_and_just_beyond_it_are_not(
    x: float, y: float, theta_deg: float, half_angle_deg: float, max_range_m: float, t: list[float]
) -> None:
    triangle = TriangleCoverage(half_angle_deg, max_range_m)
    beacon = np.array([x, y])
    corners = triangle.vertices(beacon, theta_deg)
    on_edges = _edge_points(corners, t)
    assert triangle.covers(beacon, theta_deg, on_edges).all()
    assert triangle.covers(beacon, theta_deg, corners).all()
    # Push each edge point outwards, perpendicular to its edge, by 1000 tolerances.
    centroid = corners.mean(axis=0)
    pushed = []
    for i in range(3):
        start, end = corners[i], corners[(i + 1) % 3]
        normal = np.array([end[1] - start[1], start[0] - end[0]])
        normal /= np.hypot(*normal)
        if np.dot(normal, start - centroid) < 0:
            normal = -normal
        pushed.append(on_edges[i * len(t) : (i + 1) * len(t)] + 1000 * EDGE_TOLERANCE_M * normal)
    assert not triangle.covers(beacon, theta_deg, np.vstack(pushed)).any()


@settings(max_examples=200, deadline=None)
@given(x=coordinates, y=coordinates, theta_deg=headings_deg, max_range_m=ranges_m, t=fractions)
def test_that_the_disc_covers_its_circle_and_nothing_beyond(
    x: float, y: float, theta_deg: float, max_range_m: float, t: list[float]
) -> None:
    disc = DiscCoverage(max_range_m)
    beacon = np.array([x, y])
    angles = 2.0 * math.pi * np.asarray(t)
    ring = np.column_stack((np.cos(angles), np.sin(angles)))
    on_circle = beacon + max_range_m * ring
    assert disc.covers(beacon, theta_deg, on_circle).all()
    assert disc.covers(beacon, theta_deg, beacon + 0.5 * max_range_m * ring).all()
    beyond = beacon + (max_range_m + 1000 * EDGE_TOLERANCE_M) * ring
    assert not disc.covers(beacon, theta_deg, beyond).any()


@settings(max_examples=100, deadline=None)
@given(half_angle_deg=half_angles_deg, max_range_m=ranges_m, theta_deg=headings_deg)
def test_that_a_triangle_lies_inside_the_disc_of_its_range(
    half_angle_deg: float, max_range_m: float, theta_deg: float
) -> None:
    triangle = TriangleCoverage(half_angle_deg, max_range_m)
    corners = triangle.vertices(np.zeros(2), theta_deg)
    assert DiscCoverage(triangle.reach_m).covers(np.zeros(2), 0.0, corners).all()
