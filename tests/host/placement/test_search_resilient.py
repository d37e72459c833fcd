"""The route objective with the flip-risk term: descent on the combined key."""

from __future__ import annotations

import numpy as np
import pytest

from beaconnav.placement.resilience import FlipRisk
from beaconnav.placement.route_model import route_problem, score_placement
from beaconnav.placement.search import solve_route
from beaconnav.placement.search.resilient import resilient_descent
from tests.host.placement.support import random_problem


def setup(seed: int):  # type: ignore[no-untyped-def]
    problem = random_problem(seed, 40, 60)
    assert problem.sample_length_m is not None
    rp = route_problem(
        problem.covers,
        problem.candidate_xy,
        problem.sample_xy,
        np.ones(problem.s),
        problem.sample_length_m,
        5,
    )
    flip = FlipRisk(
        problem.covers, problem.candidate_xy, problem.sample_xy, problem.sample_length_m, 0.05, 0.01
    )
    return problem, rp, flip


def test_that_the_descent_lowers_the_combined_key_from_its_start() -> None:
    problem, rp, flip = setup(5)
    start = [0, 4, 8, 12, 16]
    location = np.asarray(problem.candidate_location)
    conflict = np.eye(int(location.max()) + 1, dtype=bool)
    weight = 1.0
    before = score_placement(rp, start).worst_m + weight * flip.share(start)
    result = resilient_descent(rp, start, location, conflict, flip, weight)
    after = score_placement(rp, result.chosen).worst_m + weight * flip.share(result.chosen)
    assert result.key[1] == pytest.approx(after, rel=1e-12)
    assert after < before and result.rounds >= 1
    assert result.flip_share == pytest.approx(flip.share(result.chosen))


def test_that_a_heavy_flip_weight_buys_less_flip_risk_for_more_worst_error() -> None:
    problem, rp, flip = setup(7)
    plain = solve_route(problem, rp, 5, seed=1, flip=flip)
    heavy = solve_route(problem, rp, 5, seed=1, flip=flip, flip_weight_m=10.0)
    assert plain.flip_share is not None and heavy.flip_share is not None
    assert heavy.flip_share < plain.flip_share
    assert heavy.worst_m >= plain.worst_m * (1 - 1e-9)
