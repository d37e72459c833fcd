"""The world's range-noise model and odometry readings, drawn many times."""

from __future__ import annotations

import math

import numpy as np
import pytest

from beaconnav.motion import OdometryNoise, decompose, variances
from beaconnav.sim.noise import (
    PingOutcome,
    RangeDraws,
    SimRangeNoise,
    odometry_readings,
    received_ranges,
)

COUNT = 50_000


def test_that_odometry_readings_have_the_models_spread() -> None:
    noise = OdometryNoise(alpha1=0.05, alpha2=0.01, alpha3=0.02, alpha4=0.01)
    true = np.tile([0.2, 0.05, 0.3], (COUNT, 1))

    readings = odometry_readings(true, noise, np.random.default_rng(1))

    parts = np.array([decompose(*row) for row in readings.tolist()])
    expected = variances(*decompose(0.2, 0.05, 0.3), noise)
    assert parts.mean(axis=0) == pytest.approx(decompose(0.2, 0.05, 0.3), abs=3e-3)
    assert parts.var(axis=0) == pytest.approx(expected, rel=0.05)


def test_that_noiseless_odometry_reads_the_true_increment() -> None:
    true = np.array([[0.1, 0.0, 0.0], [0.0, 0.0, 0.5], [-0.2, 0.01, -0.1]])
    readings = odometry_readings(true, OdometryNoise(0.0, 0.0, 0.0, 0.0), np.random.default_rng(2))
    assert readings == pytest.approx(true)


def _draw(noise: SimRangeNoise, true_m: float = 2.0) -> tuple[np.ndarray, np.ndarray]:
    draws = RangeDraws.draw(COUNT, noise, np.random.default_rng(3))
    return received_ranges(np.full(COUNT, true_m), np.ones(COUNT, bool), noise, draws, 6.0)


def test_that_clean_ranges_have_sigma0_plus_k_times_range() -> None:
    measured, outcome = _draw(SimRangeNoise(sigma0_m=0.01, sigma_per_m=0.005), true_m=4.0)
    assert np.all(outcome == PingOutcome.CLEAN)
    assert float(np.mean(measured)) == pytest.approx(4.0, abs=1e-3)
    assert float(np.std(measured)) == pytest.approx(0.01 + 0.005 * 4.0, rel=0.03)


def test_that_outliers_are_uniform_over_the_window_and_nlos_only_longer() -> None:
    noise = SimRangeNoise(sigma0_m=0.0, nlos_prob=0.2, nlos_mean_m=0.4, outlier_prob=0.1)
    measured, outcome = _draw(noise)

    outliers = measured[outcome == PingOutcome.OUTLIER]
    nlos_excess = measured[outcome == PingOutcome.NLOS] - 2.0
    assert len(outliers) / COUNT == pytest.approx(0.1, abs=0.01)
    assert len(nlos_excess) / COUNT == pytest.approx(0.2, abs=0.01)
    assert float(outliers.min()) >= 0.0 and float(outliers.max()) <= 6.0
    assert float(np.mean(outliers)) == pytest.approx(3.0, abs=0.1)
    assert float(nlos_excess.min()) >= 0.0
    assert float(np.mean(nlos_excess)) == pytest.approx(0.4, rel=0.05)
    assert np.all(measured[outcome == PingOutcome.CLEAN] == 2.0)


def test_that_dropped_and_unreachable_pings_have_no_range() -> None:
    noise = SimRangeNoise(dropout=0.3)
    draws = RangeDraws.draw(COUNT, noise, np.random.default_rng(4))
    reachable = np.arange(COUNT) % 2 == 0

    measured, outcome = received_ranges(np.full(COUNT, 1.0), reachable, noise, draws, 6.0)

    assert np.all(outcome[~reachable] == PingOutcome.NOT_VISIBLE)
    assert float(np.mean(outcome[reachable] == PingOutcome.DROPPED)) == pytest.approx(0.3, abs=0.01)
    lost = outcome >= PingOutcome.DROPPED
    assert np.all(np.isnan(measured[lost])) and not np.any(np.isnan(measured[~lost]))
    assert math.isclose(float(np.mean(measured[~lost])), 1.0, abs_tol=1e-3)
