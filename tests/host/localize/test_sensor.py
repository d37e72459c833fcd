"""The range likelihood: peak, NLOS asymmetry, floor, and a timeout as evidence."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from beaconnav.localize.sensor import (
    RangeLikelihoodTable,
    RangeNoise,
    miss_log_likelihood,
    range_log_likelihood,
)
from beaconnav.localize.settings import PRESETS

NOISE = RangeNoise(sigma0_m=0.01, sigma_per_m=0.0)


def _log_likelihood(measured: float, predicted: np.ndarray) -> np.ndarray:
    return range_log_likelihood(measured, predicted, np.ones(len(predicted), bool), NOISE)


def test_that_the_likelihood_peaks_where_the_predicted_range_equals_the_measured_one() -> None:
    predicted = np.linspace(1.0, 3.0, 2001)
    assert predicted[np.argmax(_log_likelihood(2.0, predicted))] == 2.0


def test_that_a_long_range_is_more_plausible_than_an_equally_short_one() -> None:
    # NLOS echoes only ever add length: measured 2.2 m at a particle 2.0 m away is an echo;
    # measured 1.8 m is only the outlier floor.
    longer, shorter = _log_likelihood(2.0, np.array([1.8, 2.2]))
    assert longer > shorter + 1.0


def test_that_a_far_particle_keeps_a_finite_weight() -> None:
    far = _log_likelihood(2.0, np.array([50.0]))[0]
    assert math.isfinite(far)
    assert far >= math.log(NOISE.w_rand / NOISE.z_max_m * NOISE.p_detect_visible) - 1e-9


def test_that_a_range_from_a_beacon_that_cannot_be_heard_is_penalised() -> None:
    seen = range_log_likelihood(2.0, np.array([2.0]), np.array([True]), NOISE)[0]
    hidden = range_log_likelihood(2.0, np.array([2.0]), np.array([False]), NOISE)[0]
    assert seen - hidden == math.log(NOISE.p_detect_visible / NOISE.p_detect_hidden)


def test_that_a_timeout_favours_particles_the_beacon_cannot_see() -> None:
    seen, hidden = miss_log_likelihood(np.array([True, False]), NOISE)
    assert hidden - seen > 2.0


def test_that_the_tabulated_likelihood_matches_the_mixture_near_the_peak() -> None:
    noise = RangeNoise(sigma0_m=0.01, sigma_per_m=0.0)
    table = RangeLikelihoodTable(noise)
    predicted = np.linspace(1.9, 2.5, 601)
    exact = range_log_likelihood(2.0, predicted, np.ones(len(predicted), bool), noise)
    tabulated = table.log_likelihood(2.0, predicted.copy()) + math.log(noise.p_detect_visible)
    within_3_sigma = np.abs(predicted - 2.0) <= 0.03
    assert np.max(np.abs(exact - tabulated)[within_3_sigma]) < 0.06
    assert np.max(np.abs(exact - tabulated)) < 0.2


def _pull_per_m(noise: RangeNoise, measured_m: float, predicted_m: float) -> float:
    """d log p(z | r) / dr: how hard a range pulls a particle toward it (per metre)."""
    step_m = 1e-3
    around = np.array([predicted_m - step_m, predicted_m + step_m])
    low, high = range_log_likelihood(measured_m, around, np.ones(2, bool), noise)
    return float(high - low) / (2.0 * step_m)


def _huber_pull_per_m(residual_m: float, sigma_m: float, k: float = 1.345) -> float:
    """The same pull under a Huber kernel at k sigmas (the smoother's, GTSAM's usual k)."""
    return min(residual_m / sigma_m, k) / sigma_m


def test_that_the_radio_preset_lets_seven_percent_long_ranges_pull_as_huber_would() -> None:
    # Uncalibrated radio ranges run a few percent long (the real Plaza runs: 7 %, 2.8 m on
    # average). Every range long in proportion is a scale error, not an echo: explained by
    # the flat NLOS tail it would hardly pull, and the filter sits metres off.
    # The mixture's core is not all Gaussian (the tail and the floor share it): within 10 %.
    radio = RangeNoise(**PRESETS["radio"]["ranges"], z_max_m=150.0)
    without_scale = replace(radio, scale_sigma=0.0)
    for true_m in (10.0, 30.0, 60.0):
        measured = 1.07 * true_m
        huber = _huber_pull_per_m(measured - true_m, radio.sigma_at(measured))
        assert _pull_per_m(radio, measured, true_m) >= 0.9 * huber
        # Toward the measured range, and no further: the likelihood peaks where they agree.
        predicted = np.linspace(true_m, 1.14 * true_m, 2001)
        log_p = range_log_likelihood(measured, predicted, np.ones(len(predicted), bool), radio)
        assert abs(predicted[np.argmax(log_p)] - measured) < 0.1 * radio.sigma_at(measured)
    far = 60.0
    old = _pull_per_m(without_scale, 1.07 * far, far)
    assert old < 0.25 * _huber_pull_per_m(0.07 * far, without_scale.sigma_at(1.07 * far))


def test_that_the_scale_error_adds_in_quadrature_unless_it_is_estimated() -> None:
    noise = RangeNoise(sigma0_m=0.5, sigma_per_m=0.01, scale_sigma=0.05)
    assert noise.sigma_at(40.0) == math.hypot(0.9, 2.0)
    assert noise.sigma(np.array([40.0]))[0] == math.hypot(0.9, 2.0)
    assert noise.hit_sigma_at(40.0) == 0.5 + 0.01 * 40.0
    plain = replace(noise, scale_sigma=0.0)
    assert plain.sigma_at(40.0) == plain.hit_sigma_at(40.0) == 0.5 + 0.01 * 40.0
