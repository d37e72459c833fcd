"""The particle filter: the mirror-image flag, KLD particle counts, estimates."""

from __future__ import annotations

import math
import statistics

import numpy as np
import pytest
from localize_helpers import ring_deployment

from beaconnav.localize.coverage import BeaconTable
from beaconnav.localize.filter import LocalizerConfig, ParticleFilter, SortedWindow
from beaconnav.localize.maps import BoxMap
from beaconnav.localize.sensor import RangeNoise

AREA = BoxMap(-1.0, -3.0, 5.0, 3.0)


def _filter(points: list[tuple[float, float]], **config: object) -> ParticleFilter:
    deployment = ring_deployment(points, centre=(2.0, 0.0), coverage="disc", max_range_m=8.0)
    settings = LocalizerConfig(
        n_particles=20_000, ranges=RangeNoise(sigma0_m=0.05, sigma_per_m=0.0), **config
    )  # type: ignore[arg-type]
    pf = ParticleFilter(
        BeaconTable.from_deployment(deployment), AREA, settings, np.random.default_rng(11)
    )
    pf.init_uniform()
    return pf


def _observe(pf: ParticleFilter, truth: tuple[float, float], updates: int = 3) -> None:
    rng = np.random.default_rng(12)
    for _ in range(updates):
        for index in range(len(pf.beacons)):
            true_range = math.hypot(
                truth[0] - pf.beacons.x_m[index], truth[1] - pf.beacons.y_m[index]
            )
            pf.update_range(index, true_range + 0.01 * rng.standard_normal())


def test_that_two_beacons_leave_a_mirror_image_and_the_filter_says_so() -> None:
    pf = _filter([(0.0, 0.0), (4.0, 0.0)])
    _observe(pf, (1.0, 1.5), updates=1)
    estimate = pf.finish_update(0.0)
    assert estimate.multimodal
    # The mean sits between the two images, which is why the flag matters.
    assert abs(estimate.y_m) < 1.0


def test_that_a_third_beacon_off_the_line_removes_the_ambiguity() -> None:
    pf = _filter([(0.0, 0.0), (4.0, 0.0), (2.0, 2.8)])
    _observe(pf, (1.0, 1.5), updates=1)
    estimate = pf.finish_update(0.0)
    assert not estimate.multimodal
    assert math.hypot(estimate.x_m - 1.0, estimate.y_m - 1.5) < 0.05


def test_that_a_uniform_cloud_is_not_called_multi_modal() -> None:
    pf = _filter([(0.0, 0.0), (4.0, 0.0)])
    assert not pf.finish_update(0.0).multimodal


def test_that_the_estimate_averages_heading_on_the_circle() -> None:
    pf = _filter([(0.0, 0.0), (4.0, 0.0)])
    poses = np.zeros((1000, 3))
    poses[:, 2] = np.where(np.arange(1000) % 2 == 0, math.pi - 0.1, -math.pi + 0.1)
    pf.init_poses(poses)
    estimate = pf.estimate(0.0)
    assert abs(abs(estimate.theta_rad) - math.pi) < 1e-9
    assert estimate.covariance[2, 2] < 0.011


def test_that_kld_sampling_needs_few_particles_for_a_tight_cloud_and_many_for_a_wide_one() -> None:
    pf = _filter([(0.0, 0.0), (4.0, 0.0)], kld=True, kld_min_particles=100)
    rng = np.random.default_rng(13)
    tight = np.column_stack(
        (
            rng.normal(1.0, 0.01, 50_000),
            rng.normal(1.0, 0.01, 50_000),
            rng.normal(0.0, 0.01, 50_000),
        )
    )
    wide = np.column_stack(
        (
            rng.uniform(-1, 5, 50_000),
            rng.uniform(-3, 3, 50_000),
            rng.uniform(-math.pi, math.pi, 50_000),
        )
    )
    assert 100 <= pf.kld_count(tight) < 1000
    assert pf.kld_count(wide) > 10_000


def test_that_kld_resampling_changes_the_particle_count() -> None:
    pf = _filter(
        [(0.0, 0.0), (4.0, 0.0), (2.0, 2.8)],
        kld=True,
        kld_min_particles=200,
        kld_max_particles=20_000,
    )
    _observe(pf, (1.0, 1.5), updates=2)
    pf.finish_update(0.0)
    assert 200 <= pf.n < 20_000


def test_that_a_timeout_moves_weight_out_of_the_beacons_coverage() -> None:
    deployment = ring_deployment([(0.0, 0.0)], centre=(1.0, 0.0), coverage="disc", max_range_m=2.0)
    pf = ParticleFilter(
        BeaconTable.from_deployment(deployment),
        AREA,
        LocalizerConfig(n_particles=5000),
        np.random.default_rng(14),
    )
    pf.init_uniform()
    before = pf.probability_visible(0)
    returned = pf.update_miss(0)
    after = pf.probability_visible(0)
    assert returned == before
    noise = pf.config.ranges
    odds = (1 - noise.p_detect_visible) / (1 - noise.p_detect_hidden)
    expected = before * odds / (before * odds + (1 - before))
    assert after == pytest.approx(expected, rel=1e-6)
    assert after < before / 10


def _tracked(**config: object) -> ParticleFilter:
    """A filter tracking (1, 1.5) with four beacons, one range per update (as a radio does)."""
    deployment = ring_deployment(
        [(0.0, 0.0), (4.0, 0.0), (4.0, 2.8), (0.0, 2.8)],
        centre=(2.0, 0.0),
        coverage="disc",
        max_range_m=8.0,
    )
    settings = LocalizerConfig(
        n_particles=2000, ranges=RangeNoise(sigma0_m=0.05, sigma_per_m=0.0), **config
    )  # type: ignore[arg-type]
    pf = ParticleFilter(
        BeaconTable.from_deployment(deployment), AREA, settings, np.random.default_rng(11)
    )
    pf.init_gaussian((1.0, 1.5, 0.0), np.diag([0.02**2, 0.02**2, 0.01]))
    return pf


def _range_update(pf: ParticleFilter, index: int, offset_m: float = 0.0) -> int:
    true_range = math.hypot(1.0 - pf.beacons.x_m[index], 1.5 - pf.beacons.y_m[index])
    pf.update_range(index, true_range + offset_m)
    return pf.finish_update(0.0).injected


def test_that_one_biased_beacon_does_not_inject_but_a_kidnap_does() -> None:
    # Every fourth range 2 m long (one biased beacon): plain augmented MCL (gate 0) takes the
    # drop of the likelihood average for a kidnap; the gate needs two beacons disagreeing.
    for gate, expect_injection in ((3, False), (0, True)):
        pf = _tracked(inject_min_inconsistent=gate)
        assert sum(_range_update(pf, k % 4) for k in range(200)) == 0
        injected = sum(_range_update(pf, k % 4, 2.0 if k % 4 == 2 else 0.0) for k in range(48))
        assert (injected > 0) == expect_injection
    # Ranges from every beacon disagreeing with the belief (a kidnap): injection.
    pf = _tracked()
    assert sum(_range_update(pf, k % 4) for k in range(200)) == 0
    assert sum(_range_update(pf, k % 4, offset_m=2.0) for k in range(12)) > 0


def test_that_an_update_with_only_timeouts_never_injects() -> None:
    # A timeout has no annulus to draw from: injecting then meant a uniform draw over the
    # map, and between two range updates of a filter that looked lost for a moment (an
    # outlier burst) it put 1616 particles anywhere and the estimate 1.3 m off
    # (bench_localize, outlier row, world seed 114).
    pf = _tracked()
    assert sum(_range_update(pf, k % 4) for k in range(200)) == 0
    for k in range(12):  # every beacon 2 m off (a kidnap), until a range would inject
        _range_update(pf, k % 4, offset_m=2.0)
        if pf.inject_fraction() >= pf.config.min_inject_fraction:
            break
    assert pf.inject_fraction() >= pf.config.min_inject_fraction
    pf.update_miss(0)
    assert pf.finish_update(0.0).injected == 0


def _long_term_average(start: tuple[float, float], covariance: np.ndarray, seed: int) -> float:
    """w_slow after 400 one-range updates of a static robot at (1, 1.5), with process noise."""
    deployment = ring_deployment(
        [(0.0, 0.0), (4.0, 0.0), (4.0, 2.8), (0.0, 2.8)],
        centre=(2.0, 0.0),
        coverage="disc",
        max_range_m=8.0,
    )
    settings = LocalizerConfig(n_particles=2000, ranges=RangeNoise(sigma0_m=0.01, sigma_per_m=0.0))
    pf = ParticleFilter(
        BeaconTable.from_deployment(deployment), AREA, settings, np.random.default_rng(seed)
    )
    pf.init_gaussian((start[0], start[1], 0.0), covariance)
    noise = np.random.default_rng(100 + seed)
    process = np.diag([0.003**2, 0.003**2, 0.01**2])
    for k in range(400):
        pf.predict((0.0, 0.0, 0.0), process)
        index = k % 4
        true_range = math.hypot(1.0 - pf.beacons.x_m[index], 1.5 - pf.beacons.y_m[index])
        pf.update_range(index, true_range + 0.01 * float(noise.standard_normal()))
        pf.finish_update(0.0)
    return pf.w_slow


@pytest.mark.parametrize("seed", range(4))
def test_that_the_likelihood_averages_do_not_depend_on_how_well_the_start_was_known(
    seed: int,
) -> None:
    # The long-term average is what injection compares the short one with. Seeded from the
    # first update alone, a start known exactly (every particle on the truth: the best the
    # set ever explains a range) left it above anything tracking sees later, so every burst
    # of outliers looked like a kidnap (injection, and the estimate dragged off); a start
    # far off left it so low that injection could not fire for 1 / alpha_slow ranges.
    exact = _long_term_average((1.0, 1.5), np.zeros((3, 3)), seed)
    prior = _long_term_average((1.0, 1.5), np.diag([0.02**2, 0.02**2, 0.01]), seed)
    off = _long_term_average((1.1, 1.4), np.diag([0.05**2, 0.05**2, 0.01]), seed)
    assert max(exact, prior, off) < 1.05 * min(exact, prior, off)


def test_that_a_sorted_window_has_the_median_of_its_last_values_after_each_one() -> None:
    rng = np.random.default_rng(4)
    window = SortedWindow(20)
    values = [float(v) for v in rng.integers(0, 6, 200)]  # ties: removing a repeated value
    for count, value in enumerate(values, start=1):
        window.append(value)
        recent = values[max(0, count - 20) : count]
        assert len(window) == len(recent)
        assert window.median() == statistics.median(recent)
    window.clear()
    window.append(2.5)
    assert window.median() == 2.5
