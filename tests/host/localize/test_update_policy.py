"""Updates: one per range arrival time (or per odometry step); out-of-range and rejected
ranges are counted apart from the used ones."""

from __future__ import annotations

import math

from localize_helpers import ring_deployment_8

from beaconnav.ingest.events import Event, OdometryEvent, RangeEvent
from beaconnav.localize.filter import LocalizerConfig
from beaconnav.localize.runner import RunnerOptions, RunStats, run_localizer
from beaconnav.localize.sensor import RangeNoise

CONFIG = LocalizerConfig(n_particles=500, ranges=RangeNoise(z_max_m=6.0))
START = (2.0, 2.0, 0.0)


def _range(t_s: float, beacon_id: int, range_m: float) -> RangeEvent:
    return RangeEvent(t_s, beacon_id, 0, range_m, math.nan, 0, 0)


def _centre_range(beacon_id: int) -> float:
    x, y = [(0, 0), (2, 0), (4, 0), (4, 2), (4, 4), (2, 4), (0, 4), (0, 2)][beacon_id - 1]
    return math.hypot(2.0 - x, 2.0 - y)


def test_that_a_beacon_pinged_twice_in_a_row_gives_one_update_per_range() -> None:
    order = [1, 1, 2, 2, 3, 3, 4, 4]
    events: list[Event] = [
        _range(0.05 * k, beacon, _centre_range(beacon)) for k, beacon in enumerate(order)
    ]
    for policy, expected in (("arrival", 8), ("repeat", 5)):
        stats = RunStats()
        estimates = list(
            run_localizer(
                events,
                ring_deployment_8(),
                config=CONFIG,
                stats=stats,
                initial_pose=START,
                options=RunnerOptions(update_policy=policy),
            )
        )
        assert len(estimates) == stats.updates == expected
        assert stats.ranges_used == 8


def test_that_ranges_with_one_stamp_share_an_update_and_odometry_policy_groups() -> None:
    events: list[Event] = [
        _range(0.0, 1, _centre_range(1)),
        _range(0.0, 3, _centre_range(3)),
        OdometryEvent(0.05, 0.0, 0.0, 0.0),
        _range(0.06, 5, _centre_range(5)),
        _range(0.07, 7, _centre_range(7)),
        OdometryEvent(0.10, 0.0, 0.0, 0.0),
    ]
    for policy, expected in (("arrival", 3), ("odometry", 2)):
        stats = RunStats()
        list(
            run_localizer(
                events,
                ring_deployment_8(),
                config=CONFIG,
                stats=stats,
                initial_pose=START,
                options=RunnerOptions(update_policy=policy),
            )
        )
        assert stats.updates == expected


def test_that_out_of_range_and_outlying_ranges_are_not_counted_as_used() -> None:
    events: list[Event] = [_range(0.05 * k, 1 + k % 8, _centre_range(1 + k % 8)) for k in range(16)]
    events.append(_range(0.85, 2, 40.0))  # beyond z_max: not weighed
    events.append(_range(0.90, 3, _centre_range(3) - 1.5))  # 1.5 m short: an outlier
    stats = RunStats()
    list(run_localizer(events, ring_deployment_8(), config=CONFIG, stats=stats, initial_pose=START))
    assert stats.ranges_out_of_range == 1
    assert stats.ranges_rejected == 1
    assert stats.ranges_used == 16
    summary = stats.summary()
    assert "16 ranges used, 1 rejected (weighed, but the outlier / echo tail" in summary
    assert "1 out of range (beyond z_max, not weighed)" in summary


def test_that_an_outlier_sharing_its_stamp_with_good_ranges_is_rejected_alone() -> None:
    # A source that ranges several beacons at once: one update per stamp. Each range is
    # judged on its own (the core's share of its likelihood under the posterior weights),
    # so the 4 m outlier among three good ranges is rejected and the three are used. (Judged
    # by the update's mean evidence, all four counted as used.)
    events: list[Event] = []
    for k in range(10):
        events += [_range(0.1 * k, beacon, _centre_range(beacon)) for beacon in (1, 3, 5, 7)]
    events += [_range(1.0, beacon, _centre_range(beacon)) for beacon in (2, 4, 6)]
    events.append(_range(1.0, 8, _centre_range(8) + 4.0))
    stats = RunStats()
    list(run_localizer(events, ring_deployment_8(), config=CONFIG, stats=stats, initial_pose=START))
    assert stats.updates == 11
    assert stats.ranges_rejected == 1
    assert stats.ranges_used == 43


def test_that_an_echo_is_rejected_and_a_range_a_sigma_off_is_used() -> None:
    # The echo tail explains a range 0.3 m long (30 sigmas) more than the core does; a range
    # 1.5 sigmas off is the core's. Counted alike with and without self-calibration (the
    # calibrated path has the core's share per particle directly, the plain one from its
    # likelihood table).
    for calibrate in (False, True):
        events: list[Event] = [
            _range(0.05 * k, 1 + k % 8, _centre_range(1 + k % 8)) for k in range(16)
        ]
        events.append(_range(0.85, 2, _centre_range(2) + 0.3))  # a wall echo
        events.append(_range(0.90, 3, _centre_range(3) + 0.015))
        stats = RunStats()
        config = LocalizerConfig(n_particles=500, ranges=CONFIG.ranges, calibrate=calibrate)
        list(
            run_localizer(
                events, ring_deployment_8(), config=config, stats=stats, initial_pose=START
            )
        )
        assert (stats.ranges_rejected, stats.ranges_used) == (1, 17), calibrate
