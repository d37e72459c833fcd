"""Self-calibration: a range scale and per-beacon offsets estimated with the pose, written into
the deployment's one calibration block, and never applied twice."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from localize_helpers import ring_deployment_8, world_run

from beaconnav.deployment import Deployment, RangeCalibration, load_deployment, save_deployment
from beaconnav.ingest.events import Event, OdometryEvent, RangeEvent
from beaconnav.localize.calibration import compose, correct_ranges, distort_ranges
from beaconnav.localize.filter import LocalizerConfig
from beaconnav.localize.runner import Localizer
from beaconnav.localize.sensor import RangeNoise
from beaconnav.motion import OdometryNoise
from beaconnav.sim import SimRangeNoise, WorldRun

#: Odometry better than 1 % per step (the premise: odometry carries the metric scale).
GOOD_ODOMETRY = OdometryNoise(alpha1=0.001, alpha2=0.0001, alpha3=0.0001, alpha4=0.0001)
OFFSETS_M = {1: 0.05, 2: -0.03, 3: 0.0, 4: 0.08, 5: -0.05, 6: 0.02, 7: 0.0, 8: 0.04}
SEVEN_PERCENT_LONG = RangeCalibration(1.07, OFFSETS_M)
#: The simulated odometry has no slips, and the calibrating filter is told so (as the bench
#: tells it): its heavy-tailed motion model is another matter than calibration.
NO_SLIPS: dict[str, Any] = {"odometry_slip_probability": 0.0}


def _run(loops: int, seed: int = 1, ranges: SimRangeNoise | None = None) -> WorldRun:
    loop = [(3.0, 1.0), (3.0, 3.0), (1.0, 3.0), (1.0, 1.0)]
    return world_run(
        ring_deployment_8(),
        [(1.0, 1.0)] + loop * loops,
        seed=seed,
        odometry=GOOD_ODOMETRY,
        ranges=SimRangeNoise(sigma0_m=0.01) if ranges is None else ranges,
    )


def _track(
    run: WorldRun,
    events: list[Event],
    calibrate: bool,
    scale_sigma: float = 0.0,
    told: Deployment | None = None,
    filter_seed: int = 2,
    **settings: Any,
) -> tuple[Localizer, float]:
    config = LocalizerConfig(
        n_particles=1000,
        calibrate=calibrate,
        ranges=RangeNoise(sigma0_m=0.01, sigma_per_m=0.0, z_max_m=10.0, scale_sigma=scale_sigma),
        odometry=GOOD_ODOMETRY,
        **settings,
    )
    start = run.poses_at([0.0])[0]
    deployment = ring_deployment_8() if told is None else told
    localizer = Localizer(
        deployment, config=config, seed=filter_seed, initial_pose=(start[0], start[1], start[2])
    )
    errors = []
    for event in events:
        estimate = localizer.feed(event)
        if estimate is not None and estimate.t_s > 20.0:
            true = run.poses_at([estimate.t_s])[0]
            errors.append(math.hypot(estimate.x_m - true[0], estimate.y_m - true[1]))
    return localizer, float(np.sqrt(np.mean(np.square(errors))))


def test_that_seven_percent_long_ranges_are_calibrated_to_within_one_percent() -> None:
    run = _run(loops=3)  # about 100 s of driving
    events = list(distort_ranges(run.events(), SEVEN_PERCENT_LONG))
    # Told the odometry has no slips (it has none). With slips on, 1000 particles: scale
    # 1.0762, RMSE 17.8 mm, beacon 7's offset -0.032 m (true 0; 7.0 mm and -0.007 m when
    # every offset was estimated all along with a 0.1 m prior).
    calibrated, calibrated_rmse = _track(run, events, calibrate=True, **NO_SLIPS)
    mean, covariance = calibrated.filter.calibration_estimate()
    assert abs(mean[0] - 1.07) < 0.01 * 1.07
    assert math.sqrt(covariance[0, 0]) < 0.01
    offsets = dict(zip(calibrated.beacons.ids.tolist(), mean[1:].tolist(), strict=True))
    for beacon_id, offset_m in OFFSETS_M.items():
        assert offsets[beacon_id] == pytest.approx(offset_m, abs=0.03)
    _plain, plain_rmse = _track(run, events, calibrate=False)
    assert calibrated_rmse < plain_rmse


@pytest.mark.parametrize("seed", [0, 1])
def test_that_one_sided_nlos_echoes_do_not_pull_the_scale_long(seed: int) -> None:
    # No scale error, but 10 % of the ranges are NLOS echoes (always long, 0.3 m on average)
    # and 5 % outliers: while theta is still vague an echo's excess is within the scale's
    # prior spread, and taking it as a plain hit pulled the scale long for good.
    nlos = SimRangeNoise(sigma0_m=0.01, nlos_prob=0.1, nlos_mean_m=0.3, outlier_prob=0.05)
    run = _run(loops=3, seed=seed, ranges=nlos)
    localizer, _rmse = _track(run, run.events(), calibrate=True)
    mean, _covariance = localizer.filter.calibration_estimate()
    assert abs(mean[0] - 1.0) < 0.005


@pytest.mark.parametrize("seed", [0, 1])
def test_that_with_nothing_to_calibrate_the_calibrating_filter_is_as_accurate_as_the_plain_one(
    seed: int,
) -> None:
    # No scale error, no offsets. Estimated all along (offset_zero_sigmas 0), the offsets
    # took up some pose error early on, which the set then tracked for good: 0.95x / 1.46x
    # the plain filter's RMSE on seeds 0 / 1. Offsets known to be near 0 are taken as 0:
    # 0.86x / 0.96x.
    run = _run(loops=3, seed=seed)
    events = run.events()
    calibrated, calibrated_rmse = _track(run, events, calibrate=True, **NO_SLIPS)
    _plain, plain_rmse = _track(run, events, calibrate=False)
    assert calibrated_rmse <= 1.1 * plain_rmse
    assert not calibrated.filter.offset_free.any()
    mean, _covariance = calibrated.filter.calibration_estimate()
    assert abs(mean[0] - 1.0) < 0.001


def _beacon_3_moved() -> Deployment:
    """The ring as the deployment says it is, beacon 3 written 0.35 m from where it is."""
    ring = ring_deployment_8()
    return replace(
        ring, beacons=[replace(b, x=b.x + 0.35) if b.id == 3 else b for b in ring.beacons]
    )


@pytest.mark.parametrize("seed", [0, 1])
def test_that_a_beacon_mounted_elsewhere_gets_no_offset_and_its_ranges_are_rejected(
    seed: int,
) -> None:
    # Beacon 3 is 0.35 m from where the deployment says: the error of its ranges depends on
    # where the robot is, which no offset holds. It must be left to the robust likelihood
    # (its ranges rejected), not bend the calibration and, through it, the pose. With every
    # offset estimated all along its offset took up -0.3 m, no range was rejected and the
    # RMSE was 3.5x / 3.4x the plain filter's (seeds 0 / 1); now 1.8x / 1.0x. One filter run's
    # ratio spreads 0.9-2.8 with the particles' own draws (filter seeds 2-5, both runs), so
    # the RMSEs are pooled over three filter seeds.
    run = _run(loops=3, seed=seed)
    told = _beacon_3_moved()
    events = run.events()
    calibrated_ms = plain_ms = 0.0
    for filter_seed in (2, 3, 4):
        calibrated, calibrated_rmse = _track(
            run, events, calibrate=True, told=told, filter_seed=filter_seed, **NO_SLIPS
        )
        _plain, plain_rmse = _track(
            run, events, calibrate=False, told=told, filter_seed=filter_seed
        )
        calibrated_ms += calibrated_rmse**2
        plain_ms += plain_rmse**2
        ids = calibrated.beacons.ids.tolist()
        assert not calibrated.filter.offset_free[ids.index(3)]
        assert calibrated.stats.ranges_rejected > 100
        mean, _covariance = calibrated.filter.calibration_estimate()
        assert abs(mean[0] - 1.0) < 0.002
    assert math.sqrt(calibrated_ms) <= 2.0 * math.sqrt(plain_ms)


@pytest.mark.parametrize("seed", [0, 3])
def test_that_a_beacon_mounted_elsewhere_never_gets_an_offset_that_takes_up_its_ranges(
    seed: int,
) -> None:
    # Beacon 3 is 0.35 m from where the deployment says: its residuals (-0.33 to -0.14 m here)
    # are no offset the host estimates (a residual of a few cm on the board's own). Its offset
    # was dropped only once its window of 30 ranges was full (11.75 s): on world 0 its residual
    # drifted within reach before that and the offset took up -0.161 m (10.5-11.75 s); on
    # world 3 the dropped offset was estimated again at 66 s from 30 residuals that held still
    # at -0.31 m. Now it is dropped once 10 of its residuals have a median beyond the drop
    # test's 3 sigmas (3.75 s), and an offset beyond 3 prior sigmas is never unlocked.
    run = _run(loops=3, seed=seed)
    told = _beacon_3_moved()
    config = LocalizerConfig(
        n_particles=1000,
        calibrate=True,
        ranges=RangeNoise(sigma0_m=0.01, sigma_per_m=0.0, z_max_m=10.0),
        odometry=GOOD_ODOMETRY,
        **NO_SLIPS,
    )
    start = run.poses_at([0.0])[0]
    localizer = Localizer(told, config=config, seed=2, initial_pose=(start[0], start[1], start[2]))
    column = 1 + localizer.beacons.ids.tolist().index(3)
    largest_m = 0.0
    fixed_at_s = math.inf
    for event in run.events():
        estimate = localizer.feed(event)
        largest_m = max(largest_m, abs(float(localizer.filter.calib_mean[column])))
        if estimate is not None and not localizer.filter.offset_free[column - 1]:
            fixed_at_s = min(fixed_at_s, estimate.t_s)
    assert largest_m < 0.05  # 0.017 / 0.019 m now; 0.161 / 0.319 m before
    assert fixed_at_s < 5.0
    assert not localizer.filter.offset_free[column - 1]


def test_that_correcting_undoes_distorting_and_blocks_compose() -> None:
    events: list[Event] = [
        RangeEvent(0.0, 4, 0, 2.0, math.nan, 0, 0),
        OdometryEvent(0.1, 0.1, 0.0, 0.0),
        RangeEvent(0.2, 9, 0, 3.0, math.nan, 0, 0, sigma_m=0.07),
    ]
    back = list(correct_ranges(distort_ranges(events, SEVEN_PERCENT_LONG), SEVEN_PERCENT_LONG))
    for before, after in zip(events, back, strict=True):
        if isinstance(before, RangeEvent):
            assert isinstance(after, RangeEvent)
            assert after.range_m == pytest.approx(before.range_m)
        else:
            assert after == before
    first = RangeCalibration(1.02, {4: 0.01})
    second = RangeCalibration(1.05, {4: 0.03, 9: -0.02})
    both = compose(first, second, "test")
    once = list(distort_ranges(distort_ranges(events, second), first))
    together = list(distort_ranges(events, both))
    for a, b in zip(once, together, strict=True):
        assert getattr(a, "range_m", 0.0) == pytest.approx(getattr(b, "range_m", 0.0))


def test_that_a_written_calibration_is_applied_once_by_the_next_run(tmp_path: Path) -> None:
    run = _run(loops=3)
    events = list(distort_ranges(run.events(), SEVEN_PERCENT_LONG))
    localizer, _rmse = _track(run, events, calibrate=True)
    mean, _cov = localizer.filter.calibration_estimate()
    ids = localizer.beacons.ids.tolist()
    estimated = RangeCalibration(float(mean[0]), dict(zip(ids, mean[1:].tolist(), strict=True)))
    deployment = replace(ring_deployment_8(), calibration=estimated)
    path = tmp_path / "site.yaml"
    save_deployment(path, deployment)
    calibrated_site = load_deployment(path)
    assert calibrated_site.calibration == estimated
    # The next run reads the block, corrects the ranges with it and finds (almost) nothing
    # left to correct: the residual scale is near 1, not near 1.07 again or 1.07^2.
    config = LocalizerConfig(
        n_particles=1000,
        calibrate=True,
        ranges=RangeNoise(sigma0_m=0.01, sigma_per_m=0.0, z_max_m=10.0),
        odometry=GOOD_ODOMETRY,
    )
    start = run.poses_at([0.0])[0]
    again = Localizer(calibrated_site, config=config, seed=3, initial_pose=tuple(start))
    for event in events:
        again.feed(event)
    residual, _cov = again.filter.calibration_estimate()
    assert abs(residual[0] - 1.0) < 0.005
    assert float(np.max(np.abs(residual[1:]))) < 0.02


def test_that_the_scale_error_is_noise_only_for_a_filter_that_does_not_estimate_it() -> None:
    # One owner per correction: with self-calibration the scale is a state, so the noise
    # model's scale_sigma must not widen its ranges too; without, it must.
    run = _run(loops=1)
    events = list(distort_ranges(run.events(), SEVEN_PERCENT_LONG))
    _a, calibrated = _track(run, events, calibrate=True)
    _b, calibrated_with_scale = _track(run, events, calibrate=True, scale_sigma=0.05)
    assert calibrated_with_scale == calibrated
    _c, plain = _track(run, events, calibrate=False)
    _d, plain_with_scale = _track(run, events, calibrate=False, scale_sigma=0.05)
    assert plain_with_scale != plain


def test_that_a_reestimated_block_keeps_the_board_calibration_it_is_on_top_of() -> None:
    handed_over = RangeCalibration(1.001, {4: 0.01}, board_offset_us=-27.75, board_scale=0.9338)
    again = compose(handed_over, RangeCalibration(1.002, {4: 0.002}), "localize --calibrate")
    assert (again.board_offset_us, again.board_scale) == (-27.75, 0.9338)
    assert compose(None, RangeCalibration(1.002), "filter").board_scale is None
