"""The posterior Cramer-Rao bound: the static case is the summed Fisher information."""

from __future__ import annotations

import math

import numpy as np
import pytest
from localize_helpers import square_deployment

from beaconnav.geometry.anchors import range_information as anchors_range_information
from beaconnav.localize.coverage import BeaconTable
from beaconnav.localize.motion import OdometryNoise
from beaconnav.localize.pcrb import pcrb, position_bound_m, range_information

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
