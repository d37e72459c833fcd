"""The posterior Cramer-Rao bound: the static case is the summed Fisher information."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
from localize_helpers import square_deployment

from beaconnav.geometry.anchors import range_information as anchors_range_information
from beaconnav.localize.coverage import BeaconTable
from beaconnav.localize.motion import OdometryNoise
from beaconnav.localize.pcrb import (
    RangeNoiseModel,
    RealisedNoise,
    _tick_process_noise,
    pcrb,
    pcrb_and_efficient_errors,
    position_bound_m,
    range_information,
)

BEACONS = BeaconTable.from_deployment(square_deployment())
PRIOR = np.diag([1.0, 1.0, 1.0])


def test_that_four_ranges_from_the_corners_of_a_square_give_sigma_squared_over_two() -> None:
    information = range_information(np.array([2.0, 2.0, 0.0]), [0, 1, 2, 3], BEACONS, 0.01, 0.0)
    assert information[:2, :2] == pytest.approx(np.eye(2) * 2.0 / 0.01**2)


def test_that_the_range_information_is_the_geometry_modules_term_in_the_xy_block() -> None:
    pose = np.array([1.0, 1.5, 0.3])
    heights = np.array([0.0, 1.5, 0.5, 2.0])
    information = range_information(pose, [0, 1, 3], BEACONS, 0.02, 0.01, heights)
    anchors = np.stack([BEACONS.x_m[[0, 1, 3]], BEACONS.y_m[[0, 1, 3]]], axis=1)
    term = anchors_range_information(pose[:2], anchors, 0.02, 0.01, heights[[0, 1, 3]])[0]
    assert information[:2, :2] == pytest.approx(term, rel=1e-12)
    assert not np.any(information[2]) and not np.any(information[:, 2])
    assert not np.any(range_information(pose, [], BEACONS, 0.02, 0.01))


def test_that_a_robot_standing_still_accumulates_information_step_by_step() -> None:
    steps = 5
    poses = np.tile([2.0, 2.0, 0.0], (steps, 1))
    bounds = pcrb(
        poses,
        np.zeros((steps, 3)),
        [[0, 1, 2, 3]] * steps,
        BEACONS,
        OdometryNoise(),
        0.01,
        0.0,
        PRIOR,
    )
    expected_xx = 1.0 / (1.0 + steps * 2.0 / 0.01**2)
    assert bounds[-1, 0, 0] == pytest.approx(expected_xx, rel=1e-9)


def test_that_driving_blind_grows_the_bound_and_ranges_shrink_it_again() -> None:
    count = 20
    poses = np.column_stack((np.linspace(1.0, 3.0, count), np.full(count, 2.0), np.zeros(count)))
    increments = np.zeros((count, 3))
    increments[1:, 0] = 2.0 / (count - 1)
    measured = [[0, 1, 2, 3]] + [[] for _ in range(count - 2)] + [[0, 1, 2, 3]]
    prior = np.diag([1e-4, 1e-4, math.radians(1.0) ** 2])
    bound = position_bound_m(
        pcrb(poses, increments, measured, BEACONS, OdometryNoise(), 0.01, 0.0, prior)
    )
    assert np.all(np.diff(bound[1:-1]) > 0)
    assert bound[-1] < bound[-2]


def _straight_run(seconds: float = 2.0) -> tuple[np.ndarray, np.ndarray, list[int]]:
    """A robot driving from (1.5, 2) along +x at 0.5 m/s, a tick every 0.1 s, and a ping of
    the square's beacons in turn at each tick after the first."""
    ticks = np.arange(0.0, seconds + 0.05, 0.1)
    truth = np.column_stack((ticks, 1.5 + ticks / 2.0, np.full_like(ticks, 2.0), 0 * ticks))
    pings = ticks[1:]
    return truth, pings, [k % 4 for k in range(len(pings))]


def _standing_run(seconds: float, ping_delay_s: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """A robot standing at (2, 1.5), a tick every 0.1 s, and a ping ``ping_delay_s`` after
    each tick but the first."""
    ticks = np.arange(0.0, seconds + 0.05, 0.1)
    truth = np.column_stack((ticks, np.full_like(ticks, 2.0), np.full_like(ticks, 1.5), 0 * ticks))
    return truth, ticks[1:] + ping_delay_s


def _bound_run(
    truth: np.ndarray,
    pings: np.ndarray,
    index: list[int],
    prior: np.ndarray | None = None,
    weights: list[float] | None = None,
    **options: Any,
) -> tuple[np.ndarray, np.ndarray]:
    """``pcrb_and_efficient_errors`` with these tests' square, default odometry noise and
    1 cm ranges, every ping heard unless ``weights`` says otherwise, the start known exactly
    unless ``prior`` is given."""
    return pcrb_and_efficient_errors(
        truth,
        pings,
        index,
        [1.0] * len(pings) if weights is None else weights,
        BEACONS,
        OdometryNoise(),
        RangeNoiseModel(sigma0_m=0.01, sigma_per_m=0.0),
        np.zeros((3, 3)) if prior is None else prior,
        **options,
    )


def _realised_errors(
    truth: np.ndarray,
    pings: np.ndarray,
    index: list[int],
    realised: RealisedNoise,
    weights: list[float] | None = None,
    draws: int = 0,
) -> tuple[np.ndarray, np.ndarray]:
    return _bound_run(
        truth,
        pings,
        index,
        weights=weights,
        draws=draws,
        rng=np.random.default_rng(5),
        realised=realised,
    )


def test_that_draws_told_a_start_covariance_start_at_the_truth_with_larger_first_errors() -> None:
    # A robot driving from (1.5, 2) to (2.5, 2), ranged by the square's beacons in turn. Told
    # 5 cm around a start known exactly, the draws' filter starts with no error but lets its
    # first ranges move it by their noise; the bounds returned stay those of the exact start.
    truth, pings, index = _straight_run()
    told = np.diag([0.05**2, 0.05**2, math.radians(5.0) ** 2])

    def run(draws_told: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
        return _bound_run(
            truth,
            pings,
            index,
            draws=400,
            rng=np.random.default_rng(3),
            draws_told_covariance=draws_told,
        )

    exact_bounds, exact = run(None)
    told_bounds, told_errors = run(told)
    np.testing.assert_array_equal(told_bounds, exact_bounds)
    # The first ping: ~1 cm (the range's noise, as a 5 cm prior lets it move the estimate)
    # against the exact start's ~5 mm (the first tick's odometry noise, which one range corrects
    # only along its beacon's direction).
    told_first_m = math.sqrt(told_errors[:, 0].mean())
    exact_first_m = math.sqrt(exact[:, 0].mean())
    assert 0.007 < told_first_m < 0.014
    assert told_first_m > 1.5 * exact_first_m
    # Two seconds on, the start's prior is forgotten: the told filter's error is the bound's.
    last_bound_m = math.sqrt(exact_bounds[-1, 0, 0] + exact_bounds[-1, 1, 1])
    assert math.sqrt(told_errors[:, -1].mean()) < 1.3 * last_bound_m


def test_that_an_efficient_estimator_fed_no_noise_stays_on_the_truth() -> None:
    truth, pings, index = _straight_run()
    silent = RealisedNoise(np.zeros((len(truth), 3)), np.zeros(len(pings)))
    _bounds, squared = _realised_errors(truth, pings, index, silent)
    assert squared.shape == (1, len(pings))
    assert not np.any(squared)


def test_that_one_tick_s_heading_error_swings_the_blind_path_sideways() -> None:
    # 10 mrad of heading from the first tick's reading and no range heard: after 1.9 m more
    # of straight driving the estimate is 19 mm to the side (and the tick's own step, 0.05 m,
    # adds nothing sideways: its error is in heading only).
    truth, pings, index = _straight_run()
    tick_error = np.zeros((len(truth), 3))
    tick_error[1, 2] = 0.01
    blind = RealisedNoise(tick_error, np.zeros(len(pings)))
    _bounds, squared = _realised_errors(truth, pings, index, blind, weights=[0.0] * len(pings))
    driven_m = float(truth[-1, 1] - truth[1, 1])
    assert math.sqrt(squared[0, -1]) == pytest.approx(0.01 * driven_m, rel=1e-9)


def test_that_ranges_2_cm_long_put_the_estimate_2_cm_farther_from_their_beacon() -> None:
    # A robot standing at (2, 1.5) with a 1 m prior, ranged 40 times by beacon 0 alone, every
    # range 2 cm long: the estimate ends 2 cm farther from the beacon along the line to it,
    # and nowhere across it (one beacon says nothing across).
    truth, pings = _standing_run(4.0)
    long = RealisedNoise(np.zeros((len(truth), 3)), np.full(len(pings), 0.02))
    _bounds, squared = _bound_run(truth, pings, [0] * len(pings), np.eye(3), realised=long)
    assert math.sqrt(squared[0, -1]) == pytest.approx(0.02, rel=1e-3)
    assert math.sqrt(squared[0, 0]) == pytest.approx(0.02, rel=0.05)


def test_that_ranges_agreeing_with_an_odometry_error_leave_it_where_it_is() -> None:
    # The first tick's reading puts the estimate 2 cm farther from beacon 0 (at the origin)
    # than the robot is; every range from it is 2 cm long, as from that estimate: each
    # innovation is zero, so the error stays 2 cm at every ping. (With the range's sign
    # reversed the first range would pull the estimate 4 cm's worth the other way.)
    truth, pings = _standing_run(2.0, ping_delay_s=0.01)
    tick_error = np.zeros((len(truth), 3))
    tick_error[1, :2] = 0.02 * np.array([0.8, 0.6])  # along the line from beacon 0
    agreeing = RealisedNoise(tick_error, np.full(len(pings), 0.02))
    _bounds, squared = _bound_run(truth, pings, [0] * len(pings), np.eye(3), realised=agreeing)
    np.testing.assert_allclose(np.sqrt(squared[0]), 0.02, rtol=1e-9)


def test_that_noise_drawn_from_the_model_gives_the_bound_s_errors_on_average() -> None:
    # Runs whose own noise is drawn from the model the bound is computed for: averaged over
    # them, the efficient estimator's squared error at each ping is the bound's (a sign or a
    # frame wrong in the realised recursion would leave it far off).
    truth, pings, index = _straight_run()
    tick_noise = _tick_process_noise(
        np.column_stack((truth[:, 1], truth[:, 2], truth[:, 3])), OdometryNoise()
    )
    rng = np.random.default_rng(11)
    runs = 300
    total = np.zeros(len(pings))
    bounds = np.zeros((len(pings), 3, 3))
    for _ in range(runs):
        tick_error = np.array(
            [rng.multivariate_normal(np.zeros(3), q + 1e-18 * np.eye(3)) for q in tick_noise]
        )
        realised = RealisedNoise(tick_error, 0.01 * rng.standard_normal(len(pings)))
        bounds, squared = _realised_errors(truth, pings, index, realised)
        total += squared[0]
    mean_squared = total / runs
    bound_squared = bounds[:, 0, 0] + bounds[:, 1, 1]
    assert float(mean_squared.mean() / bound_squared.mean()) == pytest.approx(1.0, abs=0.12)


def test_that_the_draws_are_the_same_with_or_without_the_realised_run() -> None:
    truth, pings, index = _straight_run()
    silent = RealisedNoise(np.zeros((len(truth), 3)), np.zeros(len(pings)))
    _b, with_realised = _realised_errors(truth, pings, index, silent, draws=50)
    _b, without = _bound_run(truth, pings, index, draws=50, rng=np.random.default_rng(5))
    np.testing.assert_array_equal(with_realised[:50], without)
