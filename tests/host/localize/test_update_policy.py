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
    assert "1 rejected as outliers, 1 out of range" in stats.summary()
