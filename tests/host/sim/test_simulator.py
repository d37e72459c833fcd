"""The simulator: deterministic from its seed, real frames, noise as configured."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from beaconnav.deployment import load_deployment
from beaconnav.errors import BeaconnavError
from beaconnav.ingest import MemorySource, OdometryEvent, RangeEvent, StatusEvent, TimeoutEvent
from beaconnav.protocol import FINGERPRINT, StreamDecoder
from beaconnav.protocol._spec import TimeoutReason
from beaconnav.protocol.constants import (
    TIMING_MIN_CYCLE_US,
    TIMING_PING_FLOOR_US,
    TIMING_RECEIVER_TRIGGER_INTERVAL_US,
    TIMING_SLOT_MAX_US,
    TIMING_SLOT_MIN_US,
)
from beaconnav.sim import (
    Kidnap,
    OdometryNoise,
    PingOutcome,
    SimConfig,
    SimRangeNoise,
    World,
    WorldRun,
    load_world,
    simulate,
)
from beaconnav.sim.schedule import board_cycle_us
from beaconnav.sim.trajectory import Trajectory


def _run(room: dict[str, Path], use_map: bool = True, **config: object) -> WorldRun:
    deployment = load_deployment(room["deployment"])
    world = load_world(room["path"], room["map"] if use_map else None)
    return simulate(deployment, world, SimConfig(**config))  # type: ignore[arg-type]


def _events(result: WorldRun) -> list[object]:
    source = MemorySource([result.wire()])
    events = list(source)
    assert source.stats.errors == {}
    return events


def _ranges_against_truth(
    room: dict[str, Path], **config: object
) -> tuple[np.ndarray, list[RangeEvent]]:
    """(measured - true range in mm, the range events) for a map-less run."""
    result = _run(room, use_map=False, **config)
    ranges = [e for e in _events(result) if isinstance(e, RangeEvent)]
    deployment = load_deployment(room["deployment"])
    beacons = deployment.by_id()
    world = load_world(room["path"])
    truth = Trajectory.along(world.polyline_xy, 0.3, 90.0).poses_at(
        np.array([e.t_s for e in ranges])
    )
    true_mm = np.array(
        [
            math.hypot(p[0] - beacons[e.beacon_id].x, p[1] - beacons[e.beacon_id].y) * 1000
            for p, e in zip(truth, ranges, strict=True)
        ]
    )
    return np.array([e.range_m * 1000 for e in ranges]) - true_mm, ranges


def test_that_the_same_seed_gives_the_same_bytes_and_another_seed_does_not(
    room: dict[str, Path],
) -> None:
    noisy = SimRangeNoise(sigma0_m=0.01, nlos_prob=0.1, dropout=0.1, outlier_prob=0.1)
    first = _run(room, seed=5, ranges=noisy)
    again = _run(room, seed=5, ranges=noisy)
    other = _run(room, seed=6, ranges=noisy)

    assert first.wire() == again.wire()
    assert first.truth_lines() == again.truth_lines()
    assert other.wire() != first.wire()
    # The true motion does not depend on the noise.
    assert np.array_equal(other.true_poses, first.true_poses)
    assert other.markers == first.markers


def test_that_every_frame_decodes_and_the_first_is_a_status_with_our_fingerprint(
    room: dict[str, Path],
) -> None:
    result = _run(room, seed=1)

    decoder = StreamDecoder()
    frames = decoder.feed(result.wire())
    assert decoder.errors.total() == 0
    assert frames[0].type == "STATUS"
    assert frames[0].fields["protocol_fingerprint"] == FINGERPRINT
    assert len(frames) == result.frame_counts.total()
    events = _events(result)
    assert len(events) == len(frames)
    assert sum(isinstance(e, StatusEvent) for e in events) == math.floor(result.duration_s) + 1


def test_that_pings_go_round_robin_one_per_slot(room: dict[str, Path]) -> None:
    result = _run(room, seed=1, slot_us=55_000)

    pings = [e for e in _events(result) if isinstance(e, RangeEvent | TimeoutEvent)]

    assert [e.beacon_id for e in pings[:9]] == [11, 12, 13, 14, 11, 12, 13, 14, 11]
    assert np.allclose(np.diff([e.t_s for e in pings]), 0.055)
    assert [e.seq for e in pings[:5]] == [0, 1, 2, 3, 4]


def test_that_a_beacon_behind_a_wall_is_not_heard(room: dict[str, Path]) -> None:
    # Beacon 14 at (2, 4) is within range of the last leg, (7, 3) -> (5, 3), but every sight
    # line to it crosses the wall stub x = 4, y 2.5..4.
    with_walls = _run(room, seed=2)
    without = _run(room, use_map=False, seed=2)

    def heard_by_14(result: WorldRun) -> list[float]:
        return [e.t_s for e in _events(result) if isinstance(e, RangeEvent) and e.beacon_id == 14]

    last_leg_t = with_walls.duration_s - 2.0 / 0.3
    assert [t for t in heard_by_14(without) if t > last_leg_t + 0.5]
    assert not [t for t in heard_by_14(with_walls) if t > last_leg_t + 0.5]
    assert heard_by_14(with_walls)  # the first leg, in the open, is heard


def test_that_a_dead_beacon_only_ever_times_out(room: dict[str, Path]) -> None:
    result = _run(room, seed=3, ranges=SimRangeNoise(dead_beacons=(12,)))

    events = _events(result)

    assert not [e for e in events if isinstance(e, RangeEvent) and e.beacon_id == 12]
    timeouts = [e for e in events if isinstance(e, TimeoutEvent) and e.beacon_id == 12]
    assert timeouts and all(e.reason == TimeoutReason.NO_BURST for e in timeouts)


def test_that_a_dead_beacon_not_in_the_deployment_is_refused(room: dict[str, Path]) -> None:
    with pytest.raises(BeaconnavError, match="dead beacon 99 is not in the deployment"):
        _run(room, ranges=SimRangeNoise(dead_beacons=(99,)))


def test_that_full_dropout_leaves_only_timeouts(room: dict[str, Path]) -> None:
    result = _run(room, seed=3, ranges=SimRangeNoise(dropout=1.0))

    assert result.frame_counts["RANGE"] == 0
    assert result.ping_counts["dropped"] > 0


def test_that_range_jitter_has_the_configured_sigma(room: dict[str, Path]) -> None:
    residual_mm, _ = _ranges_against_truth(room, seed=4, ranges=SimRangeNoise(sigma0_m=0.01))

    assert len(residual_mm) > 500
    assert abs(float(np.mean(residual_mm))) < 1.5
    assert float(np.std(residual_mm)) == pytest.approx(10.0, rel=0.1)


def test_that_without_noise_ranges_are_exact_to_the_wire_resolution(room: dict[str, Path]) -> None:
    residual_mm, _ = _ranges_against_truth(room, seed=4, ranges=SimRangeNoise(sigma0_m=0.0))

    assert float(np.max(np.abs(residual_mm))) <= 1 / 32 + 1e-6  # half of 1/16 mm


def test_that_nlos_ranges_are_only_ever_longer(room: dict[str, Path]) -> None:
    residual_mm, _ = _ranges_against_truth(
        room, seed=4, ranges=SimRangeNoise(sigma0_m=0.0, nlos_prob=0.3, nlos_mean_m=0.2)
    )

    assert float(np.min(residual_mm)) >= -0.05
    long_share = float(np.mean(residual_mm > 1.0))
    assert long_share == pytest.approx(0.3, abs=0.05)
    assert float(np.mean(residual_mm[residual_mm > 1.0])) == pytest.approx(200.0, rel=0.15)


def test_that_outliers_appear_at_the_configured_rate(room: dict[str, Path]) -> None:
    residual_mm, _ = _ranges_against_truth(
        room, seed=4, ranges=SimRangeNoise(sigma0_m=0.0, outlier_prob=0.2)
    )

    assert float(np.mean(np.abs(residual_mm) > 1.0)) == pytest.approx(0.2, abs=0.05)


def test_that_noiseless_odometry_integrates_to_the_truth(room: dict[str, Path]) -> None:
    result = _run(room, seed=1, odometry=OdometryNoise(0.0, 0.0, 0.0, 0.0))
    x, y, theta = 1.0, 1.0, None
    truth = [e for e in map(json.loads, result.truth_lines()) if {"x", "theta_deg"} <= set(e)]
    theta = math.radians(truth[0]["theta_deg"])
    for event in _events(result):
        if isinstance(event, OdometryEvent):
            x += event.dx_m * math.cos(theta) - event.dy_m * math.sin(theta)
            y += event.dx_m * math.sin(theta) + event.dy_m * math.cos(theta)
            theta += event.dtheta_rad

    end = truth[-1]
    assert (x, y) == pytest.approx((end["x"], end["y"]), abs=0.01)
    assert math.degrees(theta) % 360 == pytest.approx(end["theta_deg"] % 360, abs=0.2)


def test_that_noisy_odometry_drifts_but_stays_plausible(room: dict[str, Path]) -> None:
    result = _run(room, seed=1)
    dx = [e.dx_m for e in _events(result) if isinstance(e, OdometryEvent)]

    assert sum(dx) == pytest.approx(6 + 2 + 2, rel=0.05)  # the route is 10 m long


def test_that_truth_has_poses_and_one_marker_per_waypoint_in_time_order(
    room: dict[str, Path],
) -> None:
    result = _run(room, seed=1)
    header, *entries = [json.loads(line) for line in result.truth_lines()]

    assert set(header) == {"world"}
    markers = [e for e in entries if "waypoint" in e]
    poses = [e for e in entries if "theta_deg" in e]
    assert [m["waypoint"] for m in markers] == [0, 1, 2, 3]
    assert (markers[1]["x"], markers[1]["y"]) == (7.0, 1.0)
    assert markers[-1]["t"] == pytest.approx(result.duration_s, abs=1e-5)
    times = [e["t"] for e in entries]
    assert times == sorted(times)
    assert set(poses[0]) == {"t", "x", "y", "theta_deg"}


def test_that_robot_time_survives_the_32_bit_clock_wrap(room: dict[str, Path]) -> None:
    wrapped = _run(room, seed=1, clock_start_us=(1 << 32) - 5_000_000)
    plain = _run(room, seed=1)

    source = MemorySource([wrapped.wire()])
    wrapped_times = [e.t_s for e in source]

    assert source.stats.clock_wraps == 1
    assert wrapped_times == [e.t_s for e in MemorySource([plain.wire()])]
    assert wrapped.events() == list(MemorySource([wrapped.wire()]))


def test_that_the_robot_turns_on_the_spot_between_segments() -> None:
    trajectory = Trajectory.along(np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]]), 0.5, 90.0)

    poses = trajectory.poses_at(np.array([1.0, 2.0, 2.5, 3.0, 4.0, 99.0]))

    assert trajectory.duration_s == pytest.approx(2.0 + 1.0 + 2.0)
    assert poses[0] == pytest.approx([0.5, 0.0, 0.0])
    assert poses[2] == pytest.approx([1.0, 0.0, math.radians(45)])
    assert poses[4] == pytest.approx([1.0, 0.5, math.radians(90)])
    assert poses[5] == pytest.approx([1.0, 1.0, math.radians(90)])


def test_that_a_zero_length_path_is_refused() -> None:
    deployment_world = World(np.array([[1.0, 1.0], [1.0, 1.0]]), (0, 1))
    from beaconnav.deployment import Beacon, Deployment

    with pytest.raises(BeaconnavError, match="zero length"):
        simulate(Deployment([Beacon(1, 0.0, 0.0, 0.0)]), deployment_world, SimConfig())


def _many_beacons(room: dict[str, Path], count: int) -> None:
    """Rewrite the room's deployment with ``count`` beacons, ids 21.., along the bottom wall."""
    lines = [
        "format: beaconnav-deployment",
        "version: 1",
        "model: {coverage: disc, max_range_m: 6.0}",
        "beacons:",
    ]
    lines += [f"  - {{id: {21 + i}, x: {0.5 * i}, y: 0.0, theta_deg: 90}}" for i in range(count)]
    room["deployment"].write_text("\n".join(lines) + "\n")


def test_that_a_slot_shorter_than_the_boards_minimum_cycle_or_trigger_interval_is_stretched(
    room: dict[str, Path],
) -> None:
    # The spec's derived minimum cycle (tests/protocol/test_constants.py pins how it is made).
    result = _run(room, seed=1, slot_us=TIMING_SLOT_MIN_US)

    pings = [e for e in _events(result) if isinstance(e, RangeEvent | TimeoutEvent)]

    # The SRF04's trigger interval is longer than one ping's radio and sound: it sets the cycle.
    assert TIMING_MIN_CYCLE_US == TIMING_RECEIVER_TRIGGER_INTERVAL_US > TIMING_PING_FLOOR_US
    assert np.allclose(np.diff([e.t_s for e in pings]), TIMING_MIN_CYCLE_US / 1e6)
    assert board_cycle_us(TIMING_MIN_CYCLE_US - 1) == TIMING_MIN_CYCLE_US
    assert board_cycle_us(TIMING_MIN_CYCLE_US + 1) == TIMING_MIN_CYCLE_US + 1


@pytest.mark.parametrize("slot_us", [TIMING_SLOT_MIN_US - 1, TIMING_SLOT_MAX_US + 1, 0])
def test_that_a_slot_outside_the_config_range_is_refused(
    room: dict[str, Path], slot_us: int
) -> None:
    with pytest.raises(BeaconnavError, match=rf"{TIMING_SLOT_MIN_US}\.\.{TIMING_SLOT_MAX_US}"):
        _run(room, slot_us=slot_us)


@pytest.mark.parametrize("clock_start_us", [-1, 1 << 32])
def test_that_a_clock_start_outside_32_bits_is_refused(
    room: dict[str, Path], clock_start_us: int
) -> None:
    with pytest.raises(BeaconnavError, match="clock_start_us"):
        _run(room, clock_start_us=clock_start_us)


def test_that_only_the_first_8_of_more_beacons_are_pinged_with_a_warning(
    room: dict[str, Path], caplog: pytest.LogCaptureFixture
) -> None:
    _many_beacons(room, 10)
    with caplog.at_level("WARNING", logger="beaconnav.sim.simulator"):
        result = _run(room, use_map=False, seed=1)

    pinged = {e.beacon_id for e in _events(result) if isinstance(e, RangeEvent | TimeoutEvent)}

    assert pinged == set(range(21, 29))
    assert "leaving out [29, 30]" in caplog.text


def test_that_a_chosen_schedule_is_pinged_in_its_order(room: dict[str, Path]) -> None:
    result = _run(room, seed=1, schedule=(13, 11))

    pings = [e for e in _events(result) if isinstance(e, RangeEvent | TimeoutEvent)]

    assert [e.beacon_id for e in pings[:5]] == [13, 11, 13, 11, 13]


@pytest.mark.parametrize(
    ("schedule", "problem"),
    [((11, 99), "not in the deployment"), ((), "1..8"), ((11, 11), "twice")],
)
def test_that_a_schedule_a_board_cannot_run_is_refused(
    room: dict[str, Path], schedule: tuple[int, ...], problem: str
) -> None:
    with pytest.raises(BeaconnavError, match=problem):
        _run(room, schedule=schedule)


def test_that_the_events_are_exactly_what_a_replay_of_the_bytes_yields(
    room: dict[str, Path],
) -> None:
    noisy = SimRangeNoise(
        sigma0_m=0.01, sigma_per_m=0.01, nlos_prob=0.1, dropout=0.1, outlier_prob=0.1
    )
    result = _run(room, seed=7, ranges=noisy, clock_start_us=(1 << 32) - 3_000_000)

    events = result.events()

    assert events == _events(result)
    ranges = [e for e in events if isinstance(e, RangeEvent)]
    assert len(ranges) > 100
    heard = result.pings.reported == -1
    assert [e.range_m for e in ranges] == result.pings.range_m[heard].tolist()
    clean = result.pings.clean()
    error_m = result.pings.range_m[clean] - result.pings.true_range_m[clean]
    assert np.all(np.abs(error_m) < 5 * (0.01 + 0.01 * result.pings.true_range_m[clean]))


def test_that_the_truth_records_the_noise_parameters_and_every_ping(
    room: dict[str, Path],
) -> None:
    noise = SimRangeNoise(sigma0_m=0.012, sigma_per_m=0.003, dropout=0.2, dead_beacons=(12,))
    result = _run(room, seed=8, ranges=noise, schedule=(11, 12, 13), slot_us=60_000)
    header, *entries = [json.loads(line) for line in result.truth_lines()]
    pings = [e for e in entries if "ping" in e]
    events = [e for e in result.events() if isinstance(e, RangeEvent | TimeoutEvent)]

    world = header["world"]
    assert world["range_noise"]["sigma0_m"] == 0.012
    assert world["range_noise"]["sigma_per_m"] == 0.003
    assert world["range_noise"]["dead_beacons"] == [12]
    assert world["odometry_noise"] == {
        "alpha1": 0.02,
        "alpha2": 0.002,
        "alpha3": 0.01,
        "alpha4": 0.002,
    }
    assert (world["schedule"], world["cycle_us"], world["seed"]) == ([11, 12, 13], 60_000, 8)
    assert [(p["t"], p["ping"], p["seq"]) for p in pings] == [
        (e.t_s, e.beacon_id, e.seq) for e in events
    ]
    assert {p["outcome"] for p in pings if p["ping"] == 12} == {"dead"}
    assert {p["outcome"] for p in pings} >= {"clean", "dropped", "dead"}
    for ping, event in zip(pings, events, strict=True):
        assert (ping["reported"] == "RANGE") == isinstance(event, RangeEvent)


def test_that_the_range_sigma_grows_with_the_range(room: dict[str, Path]) -> None:
    result = _run(room, use_map=False, seed=9, ranges=SimRangeNoise(sigma0_m=0.0, sigma_per_m=0.02))
    heard = result.pings.reported == -1
    true_m = result.pings.true_range_m[heard]

    relative = (result.pings.range_m[heard] - true_m) / true_m

    assert heard.sum() > 500
    assert float(np.std(relative)) == pytest.approx(0.02, rel=0.1)
    assert np.all(result.pings.outcome[heard] == PingOutcome.CLEAN)


def test_that_ranges_are_slant_ranges_from_the_mounting_height(room: dict[str, Path]) -> None:
    # Beacon 11 hangs at 2.0 m, the receiver is at 0.5 m: 1.5 m of height difference.
    result = _run(
        room, use_map=False, seed=1, receiver_height_m=0.5, ranges=SimRangeNoise(sigma0_m=0.0)
    )
    pings = result.pings
    from_11 = (pings.beacon_id == 11) & (pings.reported == -1)
    planar = np.hypot(pings.pose[from_11, 0], pings.pose[from_11, 1])

    assert np.allclose(pings.range_m[from_11], np.hypot(planar, 1.5), atol=1e-4)
    from_12 = (pings.beacon_id == 12) & (pings.reported == -1)  # no height: planar range
    planar_12 = np.hypot(pings.pose[from_12, 0] - 8.0, pings.pose[from_12, 1])
    assert np.allclose(pings.range_m[from_12], planar_12, atol=1e-4)


def test_that_nlos_and_outliers_are_exclusive_kinds_at_their_rates(room: dict[str, Path]) -> None:
    noise = SimRangeNoise(sigma0_m=0.0, nlos_prob=0.3, outlier_prob=0.2)
    outcome = _run(room, use_map=False, seed=10, ranges=noise).pings.outcome
    reached = outcome <= PingOutcome.OUTLIER

    kinds = outcome[reached]
    assert float(np.mean(kinds == PingOutcome.NLOS)) == pytest.approx(0.3, abs=0.04)
    assert float(np.mean(kinds == PingOutcome.OUTLIER)) == pytest.approx(0.2, abs=0.04)
    with pytest.raises(BeaconnavError, match="at most 1"):
        _run(room, ranges=SimRangeNoise(nlos_prob=0.6, outlier_prob=0.5))


def test_that_a_kidnap_moves_the_truth_but_not_the_odometry(room: dict[str, Path]) -> None:
    plain = _run(room, use_map=False, seed=11)
    kidnapped = _run(room, use_map=False, seed=11, kidnap=Kidnap(at_s=5.0, offset_m=(0.0, 1.5)))
    times = plain.odometry_t_us / 1e6

    shift = kidnapped.true_poses - plain.true_poses
    assert np.all(shift[times < 5.0] == 0.0)
    assert np.allclose(shift[times >= 5.0], [0.0, 1.5, 0.0])
    odometry = [e for e in kidnapped.events() if isinstance(e, OdometryEvent)]
    assert odometry == [e for e in plain.events() if isinstance(e, OdometryEvent)]
    assert kidnapped.poses_at([4.9, 5.1])[:, 1] - plain.poses_at([4.9, 5.1])[:, 1] == pytest.approx(
        [0.0, 1.5]
    )


def test_that_the_ping_sequence_number_wraps_at_16_bits_as_on_the_wire(
    room: dict[str, Path],
) -> None:
    # 66,000 pings: a slow crawl along one metre, one odometry tick a second.
    deployment = load_deployment(room["deployment"])
    world = World.through([(1.0, 1.0), (2.0, 1.0)])
    result = simulate(deployment, world, SimConfig(seed=1, speed_mps=1 / 3300, odometry_hz=1.0))

    seq = result.pings.seq

    assert len(seq) > 65_536
    assert seq[65_535] == 65_535 and seq[65_536] == 0
    assert np.all(np.diff(seq)[np.diff(seq) != 1] == -65_535)
