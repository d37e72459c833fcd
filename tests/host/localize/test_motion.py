"""The odometry motion model: moments of the sampled poses match the model's variances."""

from __future__ import annotations

import math

import numpy as np
import pytest

from beaconnav.geometry import wrap_angle
from beaconnav.localize.motion import (
    OdometryNoise,
    sample_motion,
    variances,
)

NOISE = OdometryNoise(alpha1=0.05, alpha2=0.01, alpha3=0.02, alpha4=0.01)


def _moved(increment: tuple[float, float, float], count: int = 200_000) -> np.ndarray:
    state = np.zeros((3, count))
    sample_motion(state, increment, NOISE, np.random.default_rng(7))
    return state


def test_that_a_straight_move_has_the_mean_and_spread_the_model_predicts() -> None:
    state = _moved((1.0, 0.0, 0.0))
    var_rot1, var_trans, var_rot2 = variances(0.0, 1.0, 0.0, NOISE)
    assert state[0].mean() == pytest.approx(1.0 * math.exp(-var_rot1 / 2), abs=3e-3)
    # Along-track spread is the translation noise; cross-track is trans * rot1 noise.
    assert state[0].var() == pytest.approx(var_trans, rel=0.05)
    assert state[1].var() == pytest.approx(var_rot1, rel=0.05)
    assert state[2].var() == pytest.approx(var_rot1 + var_rot2, rel=0.05)


def test_that_a_turn_on_the_spot_only_spreads_heading_and_a_little_position() -> None:
    state = _moved((0.0, 0.0, math.pi / 2))
    _var_rot1, var_trans, var_rot2 = variances(0.0, 0.0, math.pi / 2, NOISE)
    assert state[2].mean() == pytest.approx(math.pi / 2, abs=2e-3)
    assert state[2].var() == pytest.approx(var_rot2, rel=0.05)
    assert np.hypot(state[0], state[1]).mean() == pytest.approx(
        math.sqrt(2 * var_trans / math.pi), rel=0.05
    )


def test_that_particles_driving_backwards_stay_facing_forwards() -> None:
    state = _moved((-0.5, 0.0, 0.0), count=20_000)
    assert state[0].mean() == pytest.approx(-0.5, abs=5e-3)
    assert np.abs(wrap_angle(state[2])).max() < 0.5


def test_that_composed_steps_spread_like_the_steps_one_by_one_not_like_one_long_step() -> None:
    from beaconnav.localize.motion import accumulate, sample_composite
    from beaconnav.localize.runner import PendingMotion

    steps = [(0.05, 0.0, 0.02)] * 20  # a gentle 1 m arc in twenty odometry steps
    one_by_one = np.zeros((3, 20_000))
    rng = np.random.default_rng(3)
    for step in steps:
        sample_motion(one_by_one, step, NOISE, rng)
    increment, covariance = (0.0, 0.0, 0.0), np.zeros((3, 3))
    for step in steps:
        increment, covariance = accumulate(increment, covariance, step, NOISE)
    composed = np.zeros((3, 20_000))
    sample_composite(composed, increment, covariance, np.random.default_rng(4))
    assert composed.mean(axis=1) == pytest.approx(one_by_one.mean(axis=1), abs=0.01)
    assert composed.std(axis=1) == pytest.approx(one_by_one.std(axis=1), rel=0.1)
    # The old way, one step of the whole composite, spreads the heading ~sqrt(20)x wider.
    as_one = np.zeros((3, 20_000))
    sample_motion(as_one, increment, NOISE, np.random.default_rng(5))
    assert as_one[2].std() > 3.0 * one_by_one[2].std()
    # The runner keeps a lone step exact and cuts long composites into pieces.
    pending = PendingMotion()
    pending.add(steps[0], NOISE)
    assert pending.take() == [(steps[0], None)]
    for _ in range(100):  # 5 m
        pending.add(steps[0], NOISE)
    pieces = pending.take()
    assert len(pieces) >= 5
    assert all(piece[1] is not None for piece in pieces)
    assert pending.take() == []


def test_that_a_step_taken_in_two_shares_keeps_its_motion_and_its_noise() -> None:
    from beaconnav.ingest.external import arc_increment
    from beaconnav.localize.motion import compose, increment_covariance
    from beaconnav.localize.runner import PendingMotion

    step = arc_increment(0.4, 0.3)
    pending = PendingMotion()
    pending.add(step, NOISE, 1.0, 1.2)
    assert pending.take(0.9) == []  # nothing of it happened before its interval
    [(head, head_covariance)] = pending.take(1.05)
    assert head == pytest.approx(arc_increment(0.1, 0.075))  # a quarter of the arc
    [(tail, tail_covariance)] = pending.take()
    assert compose(head, tail) == pytest.approx(step)
    assert head_covariance is not None and tail_covariance is not None
    whole = increment_covariance(step, NOISE)
    assert np.trace(head_covariance) == pytest.approx(0.25 * np.trace(whole))
    assert np.trace(tail_covariance) == pytest.approx(0.75 * np.trace(whole))
    # A whole step stays exact (no covariance), as without times.
    pending.add(step, NOISE, 1.2, 1.4)
    assert pending.take(1.4) == [(step, None)]
