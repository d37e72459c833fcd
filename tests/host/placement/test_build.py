"""build_problem on the bundled office and a random map: coverage agrees with the geometry."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from beaconnav.deployment import CoverageModel
from beaconnav.geometry import line_of_sight, shape_for, sight_line_origin
from beaconnav.maps.mapio import load_map
from beaconnav.maps.paths import load_path, sample_path
from beaconnav.maps.random_map import generate_random_map
from beaconnav.placement.build import build_problem
from beaconnav.placement.candidates import corner_candidates

OFFICE = Path(__file__).parents[3] / "examples" / "office"


def test_that_every_covered_office_sample_is_in_the_shape_and_in_sight() -> None:
    plan = load_map(OFFICE / "office.yaml")
    spec = load_path(OFFICE / "office-route.yaml")
    model = CoverageModel()
    problem = build_problem(plan, spec, model)
    assert problem.k > 100 and problem.s > 150
    shape = shape_for(model)
    rng = np.random.default_rng(0)
    for pose in rng.choice(problem.k, size=25, replace=False):
        xy, theta = problem.candidate_xy[pose], problem.candidate_theta_deg[pose]
        in_shape = shape.covers(xy, theta, problem.sample_xy)
        in_sight = line_of_sight(sight_line_origin(xy, theta), problem.sample_xy, plan.walls)
        np.testing.assert_array_equal(problem.covers[pose], in_shape & in_sight)


def test_that_the_sample_weights_are_path_weight_times_length() -> None:
    plan = load_map(OFFICE / "office.yaml")
    spec = load_path(OFFICE / "office-route.yaml")
    sampled = sample_path(plan, spec)
    problem = build_problem(plan, sampled)
    np.testing.assert_allclose(problem.sample_weight, sampled.sample_w * sampled.sample_length_m)
    assert problem.sample_length_m is not None
    assert np.sum(problem.sample_length_m) == np.float64(sampled.length_m)
    assert set(np.unique(sampled.sample_w).tolist()) == {1.0, 2.0, 3.0}


def test_that_given_candidates_replace_the_corners() -> None:
    generated = generate_random_map(1)
    corners = corner_candidates(generated.plan, 8)
    problem = build_problem(generated.plan, generated.path, CoverageModel(orientations=8), corners)
    assert problem.k == corners.k
    np.testing.assert_array_equal(problem.candidate_location, corners.location)
    full = build_problem(generated.plan, generated.path)
    assert full.k > problem.k


def test_that_poses_hearing_no_path_sample_are_pruned_before_the_matrix() -> None:
    from beaconnav.deployment import CoverageModel
    from beaconnav.maps.floorplan import floor_plan_from_text
    from beaconnav.maps.paths import PathSpec, Waypoint, sample_path
    from beaconnav.placement.build import coverage_matrix, heard_candidates
    from beaconnav.placement.candidates import corner_candidates

    plan = floor_plan_from_text(
        """
        ##############################
        #............................#
        #............................#
        #.######################.....#
        #.#....................#.....#
        #.#....................#.....#
        ##############################
        """,
        resolution_m=0.5,
    )
    model = CoverageModel()
    route = sample_path(plan, PathSpec([Waypoint(1.0, 2.6), Waypoint(4.0, 2.6)]), 0.1)
    every = corner_candidates(plan, model.orientations)
    heard = heard_candidates(plan, every, model, route.sample_xy)
    full = coverage_matrix(plan, every, model, route.sample_xy)
    assert 0 < heard.k < every.k
    assert heard.k == int(full.any(axis=1).sum())
    assert coverage_matrix(plan, heard, model, route.sample_xy).any(axis=1).all()
