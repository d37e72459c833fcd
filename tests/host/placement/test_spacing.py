"""--min-spacing-m: every solver keeps beacons apart; exact never loses best's placement."""

from __future__ import annotations

import numpy as np
import pytest

from beaconnav.errors import BeaconnavError
from beaconnav.placement.exact import milp_optimum
from beaconnav.placement.problem import PlacementProblem
from beaconnav.placement.route_model import route_problem
from beaconnav.placement.search import respace, solve, solve_route
from beaconnav.placement.search.compiled import compile_problem
from beaconnav.placement.search.delta import SwapState
from beaconnav.placement.search.local import LocalSearchSettings, local_search
from beaconnav.placement.spacing import packing, spacing_conflicts, violations
from tests.host.placement.support import random_problem

#: Wide enough that the unconstrained placements below put two beacons this close.
SPACING_M = 2.5


def points_of(problem: PlacementProblem) -> np.ndarray:
    location = problem.candidate_location
    first = np.array([np.flatnonzero(location == p)[0] for p in range(int(location.max()) + 1)])
    return np.asarray(problem.candidate_xy[first])


def spaced(seed: int, k: int, s: int) -> tuple[PlacementProblem, np.ndarray]:
    problem = random_problem(seed, k, s)
    return problem, spacing_conflicts(points_of(problem), SPACING_M)


def test_that_points_closer_than_the_spacing_conflict_and_those_exactly_at_it_do_not() -> None:
    xy = np.array([[0.0, 0.0], [0.25, 0.0], [0.5, 0.0], [3.0, 0.0]])
    conflict = spacing_conflicts(xy, 0.3)
    assert conflict.tolist() == [
        [True, True, False, False],
        [True, True, True, False],
        [False, True, True, False],
        [False, False, False, True],
    ]
    assert spacing_conflicts(xy, 0.5)[0, 2] == False  # noqa: E712 (exactly 0.5 apart)


def test_that_the_packing_counts_points_that_fit_at_the_spacing() -> None:
    xy = np.array([[0.0, 0.0], [0.25, 0.0], [0.5, 0.0], [3.0, 0.0]])
    location = np.array([0, 0, 1, 2, 3])
    assert packing(location, spacing_conflicts(xy, 0.3)) == 3
    assert packing(location, spacing_conflicts(xy, 0.3), enough=2) == 2


@pytest.mark.parametrize("algorithm", ["hc", "sa", "cd", "gh", "best", "exact"])
def test_that_every_paper_objective_algorithm_keeps_the_spacing(algorithm: str) -> None:
    problem, conflict = spaced(3, 120, 150)
    location = problem.candidate_location
    free = solve(problem, 4, algorithm, seed=1)
    kept = solve(problem, 4, algorithm, seed=1, conflict=conflict)
    assert violations(location, conflict, free.chosen) > 0  # the test has teeth
    assert violations(location, conflict, kept.chosen) == 0
    assert len(kept.chosen) == 4


@pytest.mark.parametrize("n", [2, 3])
def test_that_brute_force_and_enumeration_agree_on_the_spaced_optimum(n: int) -> None:
    problem, conflict = spaced(5, 28, 60)
    location = problem.candidate_location
    brute = solve(problem, n, "bf", conflict=conflict)
    exact = solve(problem, n, "exact", conflict=conflict)
    assert violations(location, conflict, brute.chosen) == 0
    assert violations(location, conflict, exact.chosen) == 0
    assert exact.utility == pytest.approx(brute.utility)


@pytest.mark.parametrize("algorithm", ["best", "exact"])
def test_that_the_route_objective_keeps_the_spacing(algorithm: str) -> None:
    problem, conflict = spaced(3, 48, 60)
    assert problem.sample_length_m is not None
    rp = route_problem(
        problem.covers,
        problem.candidate_xy,
        problem.sample_xy,
        np.ones(problem.s),
        problem.sample_length_m,
        4,
    )
    routed = solve_route(problem, rp, 4, algorithm, seed=1, conflict=conflict, max_blind_m=3.0)
    assert violations(problem.candidate_location, conflict, routed.chosen) == 0


def test_that_a_spacing_leaving_no_room_is_one_clear_error() -> None:
    problem = random_problem(3, 40, 50)
    wide = spacing_conflicts(points_of(problem), 100.0)
    with pytest.raises(BeaconnavError, match="min-spacing-m"):
        solve(problem, 2, "best", conflict=wide)


@pytest.mark.parametrize("seed", [0, 2])
def test_that_exact_is_never_worse_than_best_with_the_same_seed(seed: int) -> None:
    problem, conflict = spaced(seed, 80, 100)
    best = solve(problem, 5, "best", seed=seed, conflict=conflict)
    exact = solve(problem, 5, "exact", seed=seed, conflict=conflict)
    assert exact.utility >= best.utility - 1e-9
    assert exact.upper_bound is not None and exact.upper_bound >= exact.utility - 1e-9


def test_that_a_time_limited_milp_returns_its_warm_start_when_it_cannot_improve_it() -> None:
    problem = random_problem(4, 160, 160)
    cp = compile_problem(problem)
    start, value, _ = local_search(cp, 6, np.random.default_rng(0), LocalSearchSettings(4))
    result = milp_optimum(cp, 6, time_limit_s=0.01, incumbent=start)
    assert result.utility >= value - 1e-9
    assert result.upper_bound >= result.utility


def test_that_respacing_a_placement_removes_every_conflict_and_keeps_a_valid_one() -> None:
    problem, conflict = spaced(3, 120, 150)
    location = problem.candidate_location
    free = solve(problem, 4, "best", seed=1).chosen
    assert violations(location, conflict, free) > 0  # the test has teeth
    fixed = respace(problem, free, 4, conflict)
    assert violations(location, conflict, fixed) == 0 and len(set(fixed)) == 4
    kept = solve(problem, 4, "best", seed=1, conflict=conflict).chosen
    assert respace(problem, kept, 4, conflict) == kept
    # ... and after the repair no allowed single swap improves it (the swaps ran).
    state = SwapState(compile_problem(problem, conflict=conflict), fixed)
    assert state.swap_values().max() <= state.value + 1e-9
