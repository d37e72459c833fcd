"""The runner: bad input is counted, never fatal; global start; dead beacons; kidnap."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from localize_helpers import ring_deployment_8, world_run

from beaconnav.ingest.events import Event, OdometryEvent, RangeEvent, StatusEvent, TimeoutEvent
from beaconnav.localize.filter import LocalizerConfig, PoseEstimate
from beaconnav.localize.runner import Localizer, RunStats, run_localizer
from beaconnav.protocol import TimeoutReason
from beaconnav.sim import Kidnap, SimRangeNoise, WorldRun

SQUARE_ROUTE = [(1.0, 1.0), (3.0, 1.0), (3.0, 3.0), (1.0, 3.0), (1.0, 1.0)]
CONFIG = LocalizerConfig(n_particles=2000)


def _range(t_s: float, beacon_id: int, range_m: float) -> RangeEvent:
    return RangeEvent(t_s, beacon_id, 0, range_m, 0.0, 2000, 0)


def _errors(run: WorldRun, estimates: list[PoseEstimate]) -> np.ndarray:
    truth = run.poses_at([e.t_s for e in estimates])
    return np.hypot(
        [e.x_m for e in estimates] - truth[:, 0], [e.y_m for e in estimates] - truth[:, 1]
    )


def test_that_nan_unknown_ids_and_time_going_back_are_counted_not_fatal() -> None:
    deployment = ring_deployment_8()
    events: list[Event] = [
        _range(0.00, 1, 2.0),
        _range(0.01, 99, 2.0),  # not in the deployment
        _range(0.02, 2, float("nan")),
        OdometryEvent(0.03, float("nan"), 0.0, 0.0),
        _range(0.04, 3, -1.0),  # negative range
        _range(0.05, 4, 2.0),
        _range(0.01, 5, 2.0),  # back in time
        TimeoutEvent(0.005, 6, 0, 1),  # back in time
        StatusEvent(None, {}),
        OdometryEvent(float("inf"), 0.0, 0.0, 0.0),
        TimeoutEvent(0.055, 7, 0, int(TimeoutReason.RADIO_TX_FAILED)),  # says nothing
        _range(0.06, 1, 2.0),
    ]
    stats = RunStats()
    estimates = list(run_localizer(events, deployment, config=CONFIG, seed=1, stats=stats))
    assert stats.unknown_beacon_ids == {99: 1}
    assert stats.non_finite == 3
    assert stats.invalid_ranges == 1
    assert stats.time_backwards == 2
    assert stats.ranges_used == 3
    assert stats.timeouts_without_evidence == {"RADIO_TX_FAILED": 1}
    assert stats.timeouts_used == 0
    assert len(estimates) == stats.updates == 3  # one update per range arrival time
    assert all(math.isfinite(e.x_m) and math.isfinite(e.y_m) for e in estimates)
    assert "unknown beacon ids 99 (1x)" in stats.summary()


def test_that_an_unknown_start_is_found_by_lateration_and_tracked() -> None:
    deployment = ring_deployment_8()
    run = world_run(deployment, SQUARE_ROUTE, seed=2)
    stats = RunStats()
    estimates = list(run_localizer(run.events(), deployment, config=CONFIG, seed=3, stats=stats))
    assert stats.initialisations["lateration"] == 1
    errors = _errors(run, estimates)
    times = np.array([e.t_s for e in estimates])
    # Lateration gives the position at once; the heading needs a few seconds of driving.
    settled = errors[times > 5.0]
    assert settled.max() < 0.1
    assert np.median(settled) < 0.01


def test_that_a_dead_beacon_is_presumed_dead_and_tracking_survives() -> None:
    deployment = ring_deployment_8()
    run = world_run(deployment, SQUARE_ROUTE, seed=4, ranges=SimRangeNoise(dead_beacons=(3,)))
    stats = RunStats()
    start = tuple(run.true_poses[0])
    estimates = list(
        run_localizer(
            run.events(), deployment, config=CONFIG, seed=5, stats=stats, initial_pose=start
        )
    )
    assert stats.presumed_dead == {3}
    assert stats.dead_beacon_timeouts_ignored[3] > 0
    assert _errors(run, estimates).max() < 0.05


def test_that_a_kidnapped_robot_is_found_again() -> None:
    deployment = ring_deployment_8()
    run = world_run(deployment, SQUARE_ROUTE, seed=6, kidnap=Kidnap(at_s=8.0, offset_m=(0.0, 2.0)))
    stats = RunStats()
    start = tuple(run.true_poses[0])
    estimates = list(
        run_localizer(
            run.events(), deployment, config=CONFIG, seed=7, stats=stats, initial_pose=start
        )
    )
    times = np.array([e.t_s for e in estimates])
    errors = _errors(run, estimates)
    before = errors[times < 8.0]
    # Tracked before the kidnap: the largest error (5.2 cm) is where the robot stops at (3, 1)
    # and turns on the spot at 90 deg/s; elsewhere a few range sigmas.
    assert before.max() < 0.06
    assert np.percentile(before, 95) < 0.02
    assert errors[(times > 8.0) & (times < 9.0)].max() > 1.0  # it really was lost
    assert stats.injected_particles > 0
    found = errors[times > 13.0]  # found again within 5 s
    assert found.max() < 0.1
    assert np.median(found) < 0.02


def _outlier_burst(events: list[Event], first: int, count: int, seed: int) -> list[Event]:
    """Every other one of ``count`` ranges from the ``first``-th on made 0.8-1.5 m wrong."""
    rng = np.random.default_rng(seed)
    ranges = [k for k, e in enumerate(events) if isinstance(e, RangeEvent)]
    burst = list(events)
    for k in ranges[first : first + count : 2]:
        event = burst[k]
        assert isinstance(event, RangeEvent)
        error_m = float(rng.choice([-1.0, 1.0])) * rng.uniform(0.8, 1.5)
        burst[k] = replace(event, range_m=event.range_m + error_m)
    return burst


def test_that_an_outlier_burst_while_tracking_does_not_inject() -> None:
    # Half of 16 ranges in a row (from 8 beacons) 0.8-1.5 m wrong while the filter tracks:
    # the lost test fires and the likelihood averages drop enough to replace particles, but
    # the set explains every good range and no annulus candidate explains more, so nothing
    # is injected. (Before, the annuli of the outliers put injected particles up to 1.6 m off
    # and the estimate jumped 140 mm on this run.)
    deployment = ring_deployment_8()
    run = world_run(deployment, SQUARE_ROUTE, seed=6)
    events = _outlier_burst(run.events(), first=120, count=16, seed=8)
    localizer = Localizer(deployment, None, CONFIG, seed=7, initial_pose=tuple(run.true_poses[0]))
    estimates, would_inject = [], 0
    for event in events:
        estimate = localizer.feed(event)
        if estimate is not None:
            estimates.append(estimate)
            pf = localizer.filter
            would_inject += pf.inject_fraction() >= pf.config.min_inject_fraction
    assert would_inject >= 3  # the burst looks like a kidnap to the averages
    assert localizer.stats.injected_particles == 0
    assert _errors(run, estimates).max() < 0.02


def test_that_outliers_fitting_one_wrong_place_do_not_outvote_the_good_ranges() -> None:
    # A robot standing still, ranged by 4 of the 8 beacons in turn (each twice in the lost
    # test's 8 updates). Then 3 ranges in a row are outliers that all fit one wrong place
    # P, 2 m off, which also lies on the 4th beacon's circle (world seed 104 of
    # bench/results/localize.md had this: 3 outliers crossing near a good range). The lost
    # test fires and the averages ask for particles, but judged on every range of those 8
    # updates the set explains 5 and P as many, not more: nothing is drawn. Judged on the
    # latest range per beacon, P explained 4 to the set's 1: 1005 particles went there and
    # the estimate jumped 345 mm.
    deployment = ring_deployment_8()
    where = {b.id: (b.x, b.y) for b in deployment.beacons}
    truth = (1.6, 2.2)
    pivot = where[7]
    turn = math.radians(50.0)
    dx, dy = truth[0] - pivot[0], truth[1] - pivot[1]
    wrong = (
        pivot[0] + math.cos(turn) * dx - math.sin(turn) * dy,
        pivot[1] + math.sin(turn) * dx + math.cos(turn) * dy,
    )
    rng = np.random.default_rng(1)
    events: list[Event] = []
    for k in range(260):
        t_s = 0.05 * (k + 1)
        beacon = (1, 3, 5, 7)[k % 4]
        at = wrong if 204 <= k < 207 else truth  # beacons 1, 3, 5 of the 52nd round
        true_m = math.hypot(at[0] - where[beacon][0], at[1] - where[beacon][1])
        events.append(OdometryEvent(t_s - 0.001, 0.0, 0.0, 0.0))
        events.append(_range(t_s, beacon, true_m + 0.01 * float(rng.standard_normal())))
    localizer = Localizer(deployment, None, CONFIG, seed=7, initial_pose=(*truth, 0.0))
    errors, would_inject = [], 0
    for event in events:
        estimate = localizer.feed(event)
        if estimate is not None:
            errors.append(math.hypot(estimate.x_m - truth[0], estimate.y_m - truth[1]))
            pf = localizer.filter
            would_inject += pf.inject_fraction() >= pf.config.min_inject_fraction
    assert would_inject >= 3  # the burst looks like a kidnap to the lost test and averages
    assert localizer.stats.injected_particles == 0
    assert max(errors[100:]) < 0.02


def test_that_a_kidnapped_robot_is_found_again_within_10_updates() -> None:
    # Carried 2 m without odometry: after 10 updates (0.5 s of pings) the estimate is
    # within 5 cm of the truth and stays there, on the median of three filter seeds (one
    # run in five, on main at 3dee3ca as with the runner's odometry split, comes back to
    # 4-7 cm and lingers there for 95-212 updates: filter seeds 10-19, 13 and 14 / 12 and 15).
    deployment = ring_deployment_8()
    run = world_run(deployment, SQUARE_ROUTE, seed=6, kidnap=Kidnap(at_s=8.0, offset_m=(0.0, 2.0)))
    found_after = []
    for filter_seed in (7, 8, 9):
        estimates = list(
            run_localizer(
                run.events(),
                deployment,
                config=CONFIG,
                seed=filter_seed,
                initial_pose=tuple(run.true_poses[0]),
            )
        )
        times = np.array([e.t_s for e in estimates])
        after = _errors(run, estimates)[times > 8.0]
        assert after[0] > 1.0  # it really was lost
        still_lost = np.flatnonzero(after >= 0.05)
        found_after.append(still_lost[-1] + 1)
    assert np.median(found_after) <= 10


def test_that_a_range_between_two_odometry_readings_gets_the_share_of_the_step_before_it() -> None:
    from beaconnav.deployment import Beacon, CoverageModel, Deployment
    from beaconnav.localize.maps import BoxMap
    from beaconnav.localize.motion import OdometryNoise

    # Straight along x at 1 m/s, odometry every 0.2 s; one beacon abeam of where the robot is
    # at 1.1 s, so its range (exact there) says nothing about the along-track position.
    deployment = Deployment(
        beacons=[Beacon(1, 1.1, 5.0, 0.0), Beacon(2, 1.9, 5.0, 0.0)],
        model=CoverageModel(coverage="disc", max_range_m=50.0),
    )
    quiet = OdometryNoise(alpha1=1e-6, alpha2=1e-6, alpha3=1e-6, alpha4=1e-6)
    config = LocalizerConfig(n_particles=500, odometry=quiet)
    localizer = Localizer(
        deployment,
        BoxMap(-10.0, -10.0, 10.0, 10.0),
        config,
        seed=3,
        initial_pose=(0.0, 0.0, 0.0),
        initial_covariance=np.diag([1e-6, 1e-6, 1e-8]),
    )
    estimates: list[PoseEstimate] = []
    events: list[Event] = [OdometryEvent(0.2 * k, 0.2, 0.0, 0.0) for k in range(1, 6)]
    events += [_range(1.1, 1, 5.0), OdometryEvent(1.2, 0.2, 0.0, 0.0)]
    events += [OdometryEvent(0.2 * k, 0.2, 0.0, 0.0) for k in range(7, 10)]
    events += [_range(1.9, 2, 5.0)]  # abeam beacon 2, 0.1 s after the reading at 1.8 s
    events += [OdometryEvent(2.0, 0.2, 0.0, 0.0)]
    for event in events:
        estimate = localizer.feed(event)
        if estimate is not None:
            estimates.append(estimate)
    last = localizer.finish()
    assert last is not None
    estimates.append(last)
    assert [e.t_s for e in estimates] == [1.1, 1.9]
    # At the reading before (1.0 / 1.8 s) or after (1.2 / 2.0 s) they would be 0.1 m off.
    assert [e.x_m for e in estimates] == [
        pytest.approx(1.1, abs=0.01),
        pytest.approx(1.9, abs=0.01),
    ]
    # Nothing of the split steps is lost: odometry-only to 2.0 s ends where the robot is.
    assert localizer.coast(2.0).x_m == pytest.approx(2.0, abs=0.01)
