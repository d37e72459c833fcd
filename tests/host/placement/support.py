"""Test support for placement: a small synthetic :class:`PlacementProblem` without a map.

Also used by ``bench/placement.py`` for its synthetic cases.
"""

from __future__ import annotations

import numpy as np

from beaconnav.geometry import TriangleCoverage
from beaconnav.placement.problem import PlacementProblem


def random_problem(
    seed: int, k: int, s: int, poses_per_location: int = 4, size_m: float = 10.0
) -> PlacementProblem:
    """A small synthetic problem for tests: no walls, triangle coverage, random geometry.

    ``k`` poses on ``ceil(k / poses_per_location)`` mounting points scattered over a square of
    side ``size_m``; ``s`` samples along a random-walk path. Coverage is the triangle model
    (half-angle 60 degrees, range 0.6 * size_m) so that hulls and overlaps are plentiful.
    Deterministic in ``seed``.
    """
    rng = np.random.default_rng(seed)
    n_locations = -(-k // poses_per_location)
    location_xy = rng.uniform(0.0, size_m, size=(n_locations, 2))
    candidate_location = np.arange(k, dtype=np.int64) // poses_per_location
    candidate_xy = location_xy[candidate_location]
    candidate_theta_deg = rng.choice(np.arange(16) * 22.5, size=k)
    steps = rng.normal(0.0, size_m / 30.0, size=(s, 2))
    sample_xy = np.clip(size_m / 2 + np.cumsum(steps, axis=0), 0.0, size_m)
    shape = TriangleCoverage(half_angle_deg=60.0, max_range_m=0.6 * size_m)
    covers = np.stack(
        [shape.covers(candidate_xy[i], candidate_theta_deg[i], sample_xy) for i in range(k)]
    ).reshape(k, s)
    sample_length_m = np.full(s, 0.1)
    sample_weight = sample_length_m * rng.choice([1.0, 1.0, 1.0, 2.0], size=s)
    return PlacementProblem(
        candidate_xy=candidate_xy,
        candidate_theta_deg=candidate_theta_deg,
        covers=covers,
        sample_xy=sample_xy,
        sample_weight=sample_weight,
        utility=np.array([0.0, 1.0, 2.0, 3.0, 5.0]),
        candidate_location=candidate_location,
        sample_length_m=sample_length_m,
    )
