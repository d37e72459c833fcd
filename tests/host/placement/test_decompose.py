"""Decomposed placement: regions own every sample once, budgets add up, the stitched answer
is a valid placement, and its bound holds (it is never below the proven optimum)."""

from __future__ import annotations

import functools
from pathlib import Path

import numpy as np
import pytest

from beaconnav.cli import main
from beaconnav.deployment import CoverageModel, load_deployment
from beaconnav.errors import BeaconnavError
from beaconnav.maps.random_map import RandomMapSpec, generate_random_map
from beaconnav.placement.build import build_problem
from beaconnav.placement.decompose import (
    RegionResult,
    allocate_budget,
    grid_regions,
    solve_decomposed,
    stitch,
)
from beaconnav.placement.problem import PlacementProblem
from beaconnav.placement.search import solve
from beaconnav.placement.search.compiled import compile_problem


@functools.cache
def long_hallway() -> PlacementProblem:
    """A 30 m random hallway (the paper's generator), 8 headings per corner."""
    hallway = generate_random_map(3, RandomMapSpec(cols=30, rows=6))
    return build_problem(hallway.plan, hallway.path, CoverageModel(orientations=8))


def test_every_sample_is_owned_by_exactly_one_region_and_seen_with_its_overlap() -> None:
    problem = long_hallway()
    regions = grid_regions(problem, region_m=6.0, overlap_m=3.0)
    owned = np.concatenate([r.owned for r in regions])
    covered = np.flatnonzero(problem.covers.any(axis=0))
    assert np.unique(owned).size == owned.size  # no sample owned twice
    assert set(covered.tolist()) <= set(owned.tolist())  # every sample a beacon can reach
    for region in regions:
        assert set(region.owned.tolist()) <= set(region.samples.tolist())
        assert region.samples.size > region.owned.size  # the overlap adds the neighbours'
        # the region's candidates are exactly those that reach one of its own samples
        reach = problem.covers[:, region.owned].any(axis=1)
        assert np.array_equal(np.flatnonzero(reach), region.candidates)


def test_the_budget_is_shared_by_route_weight_and_never_exceeds_a_regions_mounting_points() -> None:
    problem = long_hallway()
    regions = grid_regions(problem, region_m=6.0, overlap_m=0.0)
    for n in (1, 5, 12):
        budget = allocate_budget(problem, regions, n)
        assert sum(budget) == n
        assert all(
            0 <= b <= r.mounting_points(problem) for b, r in zip(budget, regions, strict=True)
        )
    weight = [problem.sample_weight[r.owned].sum() for r in regions]
    budget = allocate_budget(problem, regions, 12)
    assert budget[int(np.argmax(weight))] == max(budget)


def test_stitching_keeps_one_beacon_per_mounting_point_and_tops_up_to_the_budget() -> None:
    problem = long_hallway()
    cp = compile_problem(problem)
    location = problem.candidate_location
    pose = int(np.flatnonzero(np.bincount(location)[location] > 1)[0])  # a point with 2 poses
    twin = int(np.flatnonzero(location == location[pose])[1])
    # Two regions chose the same mounting point (two headings of it): one beacon is kept.
    results = [
        RegionResult(0, [pose], 1, 0.0, None, 0.0),
        RegionResult(1, [twin], 1, 0.0, None, 0.0),
    ]
    chosen = stitch(cp, results, 2)
    assert len(chosen) == 2 and chosen[0] == pose
    problem.check_chosen(chosen)  # distinct mounting points


def test_the_decomposed_bound_is_never_below_the_proven_optimum() -> None:
    problem = long_hallway()
    optimum = solve(problem, 8, "exact", seed=0)
    assert optimum.gap == 0.0
    decomposed = solve_decomposed(
        problem, 8, region_m=6.0, overlap_m=3.0, algorithm="exact", seed=2, progress=False
    )
    problem.check_chosen(decomposed.chosen)
    assert len(decomposed.chosen) == 8
    assert decomposed.utility == pytest.approx(problem.evaluate(decomposed.chosen))
    assert decomposed.utility <= optimum.utility + 1e-9
    assert decomposed.upper_bound >= optimum.utility - 1e-9
    assert decomposed.gap == pytest.approx(
        (decomposed.upper_bound - decomposed.utility) / decomposed.upper_bound
    )
    # The swap pass over the whole floor only ever improves on the stitched placement.
    assert decomposed.utility >= decomposed.stitched_utility - 1e-9
    assert len(decomposed.region_results) == len(decomposed.regions) > 1


def test_the_same_seed_gives_the_same_decomposed_placement() -> None:
    # Same seed, same placement holds when no time limit cuts a step short: the bound's MILP
    # gets time enough to prove this small floor (a 1 s limit was cut short on a loaded machine).
    problem = long_hallway()
    solutions = [
        solve_decomposed(
            problem, 6, region_m=6.0, algorithm="gh", seed=5, bound_time_s=120.0, progress=False
        )
        for _ in range(2)
    ]
    assert all(solution.bound_proven_optimal for solution in solutions)
    assert solutions[0].chosen == solutions[1].chosen


def test_a_bad_region_size_is_one_clear_error() -> None:
    with pytest.raises(BeaconnavError, match="region size must be a positive number"):
        grid_regions(long_hallway(), region_m=0.0, overlap_m=1.0)


FLOOR = Path(__file__).parents[3] / "examples" / "floor"


def test_place_with_regions_writes_a_deployment_with_its_bound(tmp_path: Path) -> None:
    out = tmp_path / "d.yaml"
    status = main(
        [
            "place",
            "--map",
            str(FLOOR / "floor.yaml"),
            "--path",
            str(FLOOR / "floor-route.yaml"),
            "--beacons",
            "6",
            "--region-m",
            "20",
            "--algorithm",
            "exact",
            "--bound-time",
            "5",
            "--sample-spacing-m",
            "0.5",
            "--no-progress",
            "--out",
            str(out),
        ]
    )
    assert status == 0
    deployment = load_deployment(out)
    assert len(deployment.beacons) == 6
    score = deployment.score
    assert score["algorithm"] == "regions+exact" and score["objective"] == "paper"
    assert score["upper_bound"] >= score["utility"] > 0
