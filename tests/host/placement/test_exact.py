"""Certified optima: enumeration and MILP agree with brute force and report honest bounds."""

from __future__ import annotations

import itertools
from dataclasses import replace

import numpy as np
import pytest

from beaconnav.errors import BeaconnavError
from beaconnav.placement.exact import enumerate_optimum, milp_optimum, solve_exact
from beaconnav.placement.problem import PlacementProblem
from beaconnav.placement.search import solve
from beaconnav.placement.search.compiled import compile_problem
from tests.host.placement.support import random_problem
from tests.host.placement.test_search_support import make_random_problem


def brute_force(problem, n: int) -> float:  # type: ignore[no-untyped-def]
    best = -np.inf
    for combo in itertools.combinations(range(problem.covers.shape[0]), n):
        if len(set(problem.candidate_location[list(combo)].tolist())) == n:
            best = max(best, problem.evaluate(list(combo)))
    return float(best)


@pytest.mark.parametrize("seed", range(4))
def test_that_exact_agrees_with_brute_force_on_small_problems(seed: int) -> None:
    problem = (
        random_problem(seed, 12, 90, poses_per_location=2)
        if seed % 2
        else make_random_problem(seed, n_locations=6, poses_per_location=2, n_samples=50)
    )
    cp = compile_problem(problem)
    for n in (1, 2, 3, 4):
        optimum = brute_force(problem, n)
        solution = solve(problem, n, "exact", seed=seed)
        assert solution.utility == pytest.approx(optimum)
        assert solution.gap == 0.0
        assert solution.upper_bound == pytest.approx(optimum)
        milp = milp_optimum(cp, n)
        assert milp.proven
        assert milp.utility == pytest.approx(optimum)
        assert milp.upper_bound == pytest.approx(optimum)
        if n <= 3:
            assert enumerate_optimum(cp, n).utility == pytest.approx(optimum)


def test_that_enumeration_and_milp_agree_on_a_larger_problem() -> None:
    problem = random_problem(21, 60, 300)
    cp = compile_problem(problem)
    enum = enumerate_optimum(cp, 3)
    milp = milp_optimum(cp, 3)
    assert milp.proven and enum.proven
    assert enum.utility == pytest.approx(milp.utility)
    assert enum.utility == pytest.approx(problem.evaluate(enum.chosen))


def test_that_a_time_limited_milp_reports_a_bound_at_least_its_utility() -> None:
    problem = random_problem(22, 120, 400)
    solution = solve(problem, 10, "exact", seed=0, time_limit_s=0.3)
    assert solution.upper_bound is not None and solution.gap is not None
    assert solution.upper_bound >= solution.utility - 1e-9
    assert 0.0 <= solution.gap <= 1.0
    assert solution.utility == pytest.approx(problem.evaluate(solution.chosen))


def test_that_enumeration_handles_a_non_monotone_utility_table() -> None:
    problem = replace(
        make_random_problem(5, n_locations=6, poses_per_location=2, n_samples=40),
        utility=np.array([0.0, 2.0, 1.0, 4.0, 3.0]),
    )
    cp = compile_problem(problem)
    for n in (2, 3):
        assert enumerate_optimum(cp, n).utility == pytest.approx(brute_force(problem, n))
    with pytest.raises(BeaconnavError, match="never decreases"):
        solve_exact(cp, 4)


def test_that_fewer_useful_candidates_than_beacons_still_places_every_beacon() -> None:
    problem = random_problem(23, 20, 40)
    covers = np.zeros_like(problem.covers)
    covers[:2] = problem.covers[:2]
    sparse = replace(problem, covers=covers)
    solution = solve(sparse, 4, "exact")
    assert len(solution.chosen) == 4
    assert len(set(sparse.candidate_location[solution.chosen].tolist())) == 4
    assert solution.utility == pytest.approx(brute_force(sparse, 4))


def test_that_a_sample_between_two_beacons_is_not_well_seen_in_the_milp() -> None:
    # Sample 0 lies on the segment between poses 0 and 1, so both half-plane rows are hit by
    # two beacons; it still needs a third covering beacon to be well-seen (class 2 here).
    problem = PlacementProblem(
        candidate_xy=np.array([[-1.0, 0.0], [1.0, 0.0], [0.0, 5.0], [5.0, 5.0]]),
        candidate_theta_deg=np.array([0.0, 180.0, 270.0, 270.0]),
        covers=np.array([[1, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=bool),
        sample_xy=np.array([[0.0, 0.0], [0.0, 3.0], [5.0, 3.0]]),
        sample_weight=np.array([1.0, 1.0, 1.0]),
        utility=np.array([0.0, 1.0, 2.0, 3.0, 5.0]),
        candidate_location=np.arange(4, dtype=np.int64),
    )
    result = milp_optimum(compile_problem(problem), 4)
    assert result.utility == pytest.approx(problem.evaluate([0, 1, 2, 3])) == 4.0
    assert result.upper_bound == pytest.approx(4.0)
