"""Property tests: sight lines against an independent reference (shapely), and the localiser's
visibility raster and placement's coverage matrix give exactly what the geometry gives."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import LineString, MultiLineString

from beaconnav._types import BoolArray, FloatArray
from beaconnav.deployment import Beacon, CoverageModel, Deployment
from beaconnav.geometry import beacon_covers, beacon_sight_clear, shape_for, sight_line_origin
from beaconnav.localize.coverage import BeaconTable, Visibility
from beaconnav.maps.random_map import generate_random_map
from beaconnav.placement.build import coverage_matrix
from beaconnav.placement.candidates import corner_candidates

seeds = st.integers(min_value=0, max_value=2**32 - 1)
models = st.one_of(
    st.builds(
        CoverageModel,
        coverage=st.just("triangle"),
        half_angle_deg=st.floats(min_value=5.0, max_value=85.0),
        max_range_m=st.floats(min_value=0.5, max_value=5.0),
    ),
    st.builds(
        CoverageModel, coverage=st.just("disc"), max_range_m=st.floats(min_value=0.5, max_value=5.0)
    ),
)


def _random_walls(rng: np.random.Generator, count: int, size_m: float) -> FloatArray:
    starts = rng.uniform(0.0, size_m, (count, 2))
    ends = starts + rng.uniform(-1.5, 1.5, (count, 2))
    walls: FloatArray = np.hstack((starts, ends))
    return walls


@settings(max_examples=60, deadline=None)
@given(seed=seeds, theta_deg=st.floats(min_value=0.0, max_value=360.0))
def test_that_sight_lines_are_blocked_exactly_by_the_walls_they_meet(
    seed: int, theta_deg: float
) -> None:
    rng = np.random.default_rng(seed)
    walls = _random_walls(rng, 12, 6.0)
    beacon = rng.uniform(0.0, 6.0, 2)
    points = rng.uniform(-1.0, 7.0, (150, 2))
    origin = sight_line_origin(beacon, theta_deg)
    reference = MultiLineString([[(w[0], w[1]), (w[2], w[3])] for w in walls])
    expected = np.array([not LineString([origin, p]).intersects(reference) for p in points])
    # Sight lines that pass within a micrometre of a wall end are too close to call.
    clearance = np.array([LineString([origin, p]).distance(reference) for p in points])
    ends = MultiLineString([[(w[0], w[1]), (w[0], w[1] + 1e-12)] for w in walls]).union(
        MultiLineString([[(w[2], w[3]), (w[2], w[3] + 1e-12)] for w in walls])
    )
    end_distance = np.array([LineString([origin, p]).distance(ends) for p in points])
    decided = (end_distance > 1e-6) & ((clearance > 1e-6) | ~expected)
    clear = beacon_sight_clear(beacon, theta_deg, points, walls)
    assert np.array_equal(clear[decided], expected[decided])


@dataclass(frozen=True)
class WalledRoom:
    """A localiser map: a free rectangle crossed by arbitrary wall segments."""

    size_m: float
    walls: FloatArray

    def bounds(self) -> tuple[float, float, float, float]:
        return (0.0, 0.0, self.size_m, self.size_m)

    def is_free(self, points_xy: FloatArray) -> BoolArray:
        inside: BoolArray = np.all((points_xy >= 0.0) & (points_xy <= self.size_m), axis=1)
        return inside


@settings(max_examples=25, deadline=None)
@given(model=models, seed=seeds, theta_deg=st.floats(min_value=-180.0, max_value=180.0))
def test_that_the_localiser_raster_is_the_geometry_at_its_cell_centres(
    model: CoverageModel, seed: int, theta_deg: float
) -> None:
    rng = np.random.default_rng(seed)
    room = WalledRoom(4.0, _random_walls(rng, 6, 4.0))
    x, y = rng.uniform(0.0, 4.0, 2)
    deployment = Deployment(beacons=[Beacon(id=1, x=x, y=y, theta_deg=theta_deg)], model=model)
    visibility = Visibility(BeaconTable.from_deployment(deployment), room, cell_m=0.1)
    centres = visibility.origin_xy + (np.indices((40, 40)).reshape(2, -1).T[:, ::-1] + 0.5) * 0.1
    expected = beacon_covers(shape_for(model), (x, y), theta_deg, centres, room.walls)
    assert np.array_equal(visibility.visible(0, centres[:, 0], centres[:, 1]), expected)


@settings(max_examples=10, deadline=None)
@given(model=models, map_seed=st.integers(min_value=0, max_value=50), seed=seeds)
def test_that_placement_coverage_is_the_geometry_for_every_pose(
    model: CoverageModel, map_seed: int, seed: int
) -> None:
    plan = generate_random_map(map_seed).plan
    candidates = corner_candidates(plan, 8)
    x_min, y_min, x_max, y_max = plan.bounds
    rng = np.random.default_rng(seed)
    samples = rng.uniform((x_min, y_min), (x_max, y_max), (300, 2))
    shape = shape_for(model)
    poses = rng.choice(candidates.k, size=min(20, candidates.k), replace=False)
    # Include points exactly on each chosen pose's outline (edges and corners).
    outlines = [shape.outline_xy(candidates.xy[i], candidates.theta_deg[i]) for i in poses]
    samples = np.vstack([samples, *outlines])
    covers = coverage_matrix(plan, candidates, model, samples)
    for pose in poses:
        expected = beacon_covers(
            shape, candidates.xy[pose], candidates.theta_deg[pose], samples, plan.walls
        )
        assert np.array_equal(covers[pose], expected)
