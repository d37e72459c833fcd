"""The search entry point: reproducibility, the one-beacon-per-point rule, clear errors."""

from __future__ import annotations

import itertools
from dataclasses import replace

import numpy as np
import pytest

from beaconnav.errors import BeaconnavError
from beaconnav.placement.search import ALGORITHMS, solve
from beaconnav.placement.search.paper import budget
from tests.host.placement.support import random_problem
from tests.host.placement.test_search_support import make_random_problem

FAST = [a for a in ALGORITHMS if a != "bf"]


def brute_force_optimum(problem, n: int) -> float:  # type: ignore[no-untyped-def]
    best = -np.inf
    for combo in itertools.combinations(range(problem.covers.shape[0]), n):
        if len(set(problem.candidate_location[list(combo)].tolist())) == n:
            best = max(best, problem.evaluate(list(combo)))
    return float(best)


@pytest.mark.parametrize("algorithm", FAST)
def test_that_each_algorithm_gives_the_same_placement_for_the_same_seed(algorithm: str) -> None:
    problem = random_problem(3, 40, 120)
    first = solve(problem, 4, algorithm, seed=11)
    again = solve(problem, 4, algorithm, seed=11)
    assert first.chosen == again.chosen
    assert first.utility == again.utility


def test_that_random_algorithms_depend_on_the_seed() -> None:
    problem = random_problem(4, 60, 150)
    placements = {tuple(solve(problem, 3, "hc", seed=s).chosen) for s in range(6)}
    assert len(placements) > 1


@pytest.mark.parametrize("algorithm", ALGORITHMS)
def test_that_no_algorithm_puts_two_beacons_on_one_mounting_point(algorithm: str) -> None:
    problem = random_problem(5, 16 if algorithm == "bf" else 48, 80, poses_per_location=4)
    for n in (2, 3) if algorithm == "bf" else (3, 6):
        solution = solve(problem, n, algorithm, seed=2)
        assert len(solution.chosen) == n
        locations = problem.candidate_location[solution.chosen]
        assert len(set(locations.tolist())) == n
        assert solution.utility == pytest.approx(problem.evaluate(solution.chosen))


@pytest.mark.parametrize("seed", range(3))
@pytest.mark.parametrize("n", [1, 2, 3])
def test_that_brute_force_finds_the_optimum_of_a_small_problem(seed: int, n: int) -> None:
    problem = make_random_problem(seed, n_locations=6, poses_per_location=2, n_samples=40)
    solution = solve(problem, n, "bf")
    assert solution.utility == pytest.approx(brute_force_optimum(problem, n))
    assert solution.gap == 0.0


def test_that_the_paper_budget_is_k_minus_n_times_n_evaluations() -> None:
    problem = random_problem(6, 40, 80)
    k, n = 40, 3
    big_t = budget(k, n)
    assert big_t == (k - n) * n
    hc = solve(problem, n, "hc", seed=1)
    # T − 1 moves plus one evaluation per (re)start; a restart needs 10 % of T idle moves.
    assert big_t - 1 <= hc.evaluations <= big_t + 11
    sa = solve(problem, n, "sa", seed=1)
    assert sa.evaluations == big_t  # initial placement + T − 1 moves
    cd = solve(problem, n, "cd", seed=1)
    assert big_t <= cd.evaluations < big_t + k


def test_that_greedy_and_best_beat_a_random_placement_on_average() -> None:
    problem = random_problem(7, 80, 200)
    rng = np.random.default_rng(0)
    random_values = []
    for _ in range(20):
        locs = rng.choice(20, 4, replace=False)
        random_values.append(problem.evaluate([int(loc) * 4 for loc in locs]))
    assert solve(problem, 4, "gh").utility > np.mean(random_values)
    assert solve(problem, 4, "best").utility >= solve(problem, 4, "gh").utility


def test_that_progress_is_reported_between_zero_and_one() -> None:
    problem = random_problem(8, 30, 60)
    for algorithm in ("hc", "best", "exact"):
        seen: list[float] = []
        solve(problem, 3, algorithm, seed=0, progress=seen.append)
        assert seen and all(0.0 <= f <= 1.0 for f in seen)


def test_that_more_beacons_than_mounting_points_is_a_clear_error() -> None:
    problem = random_problem(9, 8, 30, poses_per_location=4)  # 2 mounting points
    with pytest.raises(BeaconnavError, match="only 2 mounting points"):
        solve(problem, 3, "best")


def test_that_zero_candidates_is_a_clear_error() -> None:
    problem = random_problem(9, 8, 30)
    empty = replace(
        problem,
        candidate_xy=np.zeros((0, 2)),
        candidate_theta_deg=np.zeros(0),
        covers=np.zeros((0, 30), dtype=bool),
        candidate_location=np.zeros(0, dtype=np.int64),
    )
    with pytest.raises(BeaconnavError, match="zero candidate"):
        solve(empty, 1, "exact")


def test_that_an_unknown_algorithm_is_a_clear_error() -> None:
    with pytest.raises(BeaconnavError, match="unknown placement algorithm"):
        solve(random_problem(9, 8, 30), 1, "magic")


@pytest.mark.parametrize("algorithm", ALGORITHMS)
def test_that_needing_every_pose_places_every_pose(algorithm: str) -> None:
    problem = random_problem(10, 5, 40, poses_per_location=1)  # T = (k − n)·n = 0
    solution = solve(problem, 5, algorithm, seed=0)
    assert sorted(solution.chosen) == [0, 1, 2, 3, 4]
    assert solution.utility == pytest.approx(problem.evaluate([0, 1, 2, 3, 4]))


@pytest.mark.parametrize("algorithm", ["hc", "sa", "cd", "gh", "bf"])
def test_that_a_paper_algorithm_stops_at_the_time_limit_with_the_best_found_so_far(
    algorithm: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    from beaconnav.placement.search import paper

    # A clock that advances 1 s per reading: the deadline passes after a few evaluations,
    # whatever the machine's speed.
    readings = itertools.count()
    monkeypatch.setattr(paper.time, "perf_counter", lambda: float(next(readings)))
    problem = random_problem(6, 40, 120)
    full = solve(problem, 4, algorithm, seed=3)

    cut = solve(problem, 4, algorithm, seed=3, time_limit_s=0.5)

    assert cut.timed_out and not full.timed_out
    assert cut.evaluations < full.evaluations
    assert len(cut.chosen) == 4
    assert len(set(problem.candidate_location[cut.chosen].tolist())) == 4
    assert cut.utility == pytest.approx(problem.evaluate(cut.chosen))
    assert cut.upper_bound is None  # a brute force cut short proves nothing


def test_that_a_generous_time_limit_changes_nothing() -> None:
    problem = random_problem(7, 40, 120)
    free = solve(problem, 3, "cd", seed=5)
    limited = solve(problem, 3, "cd", seed=5, time_limit_s=3600.0)
    assert limited.chosen == free.chosen and not limited.timed_out
