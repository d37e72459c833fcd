"""The flip-risk term of the route objective: which samples are at risk, and swaps of it."""

from __future__ import annotations

import numpy as np
import pytest

from beaconnav.placement.resilience import FlipRisk
from tests.host.placement.support import random_problem

ANCHORS = np.array([[0.0, 0.0], [10.0, 0.0], [5.0, 8.0], [5.0, -8.0]])


def risk_of(samples: np.ndarray, chosen: list[int]) -> np.ndarray:
    covers = np.ones((len(ANCHORS), len(samples)), dtype=bool)
    flip = FlipRisk(covers, ANCHORS, samples, np.ones(len(samples)), 0.01, 0.002)
    return flip.risk(chosen)


def test_that_a_spot_heard_by_fewer_than_three_beacons_is_at_risk() -> None:
    assert risk_of(np.array([[5.0, 3.0]]), [0, 1]).tolist() == [True]


def test_that_a_spot_near_the_line_of_two_beacons_is_at_risk_and_inside_a_wide_triangle_not() -> (
    None
):
    # (5, 0.01) mirrors to (5, -0.01) in the line of beacons 0 and 1: beacon 2 sees ranges
    # 2 cm apart, less than 3 sigma of the range noise. (5, 3) is 6 m from its mirror.
    samples = np.array([[5.0, 0.01], [5.0, 3.0]])
    assert risk_of(samples, [0, 1, 2]).tolist() == [True, False]


def test_that_the_share_weighs_the_samples_at_risk() -> None:
    samples = np.array([[5.0, 0.01], [5.0, 3.0]])
    covers = np.ones((4, 2), dtype=bool)
    flip = FlipRisk(covers, ANCHORS, samples, np.array([1.0, 3.0]), 0.01, 0.002)
    assert flip.share([0, 1, 2]) == pytest.approx(0.25)
    assert flip.share([0, 1]) == pytest.approx(1.0)


def test_that_incremental_swap_shares_equal_recomputing_each_placement() -> None:
    problem = random_problem(5, 40, 60)
    flip = FlipRisk(
        problem.covers, problem.candidate_xy, problem.sample_xy, problem.sample_weight, 0.05, 0.01
    )
    chosen = [int(c) for c in np.argsort(-problem.covers.sum(axis=1))[:5]]
    r_idx = np.repeat(np.arange(5), 40)
    a_idx = np.tile(np.arange(40), 5)
    keep = ~np.isin(a_idx, chosen)
    r_idx, a_idx = r_idx[keep], a_idx[keep]
    shares = flip.swap_shares(chosen, r_idx, a_idx)
    fresh = FlipRisk(
        problem.covers, problem.candidate_xy, problem.sample_xy, problem.sample_weight, 0.05, 0.01
    )
    for share, r, a in zip(shares, r_idx, a_idx, strict=True):
        placement = list(chosen)
        placement[int(r)] = int(a)
        assert share == pytest.approx(fresh.share(placement), abs=1e-12)
    assert 0.0 < shares.min() < shares.max() <= 1.0
