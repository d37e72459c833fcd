"""The SRF04 module model and the scene's acoustics (hardware/sim/srf04.c, acoustics.c, README.md
"SRF04 model"), each non-ideal effect switched on alone in a static scene and seen through the
real images: what the robot reports, compared with what the model says should happen.

The ideal module (every effect off) is tests/boards/sim/test_static_scene.py.
"""

from __future__ import annotations

import math
import re
import statistics
from pathlib import Path
from typing import Any

import pytest

from beaconnav.protocol import TimeoutReason
from beaconnav.protocol.constants import SOUND_DEFAULT_TEMPERATURE_cC
from beaconnav.protocol.sound import speed_of_sound_mps
from tests.boards.sim.simrun import SimRun, run_sim, static_scene

#: c(T) in mm/us at the scene's temperature (the firmware reads it from the TMP36 here)
SOUND_MM_PER_US = speed_of_sound_mps(SOUND_DEFAULT_TEMPERATURE_cC / 100.0) / 1000.0
BURST_US = 200.0  # 8 cycles of 40 kHz


def beacon(beacon_id: int, distance_m: float, off_axis_deg: float = 0.0) -> dict[str, Any]:
    """A beacon on the robot's +x axis, its transducer turned off_axis_deg away from the robot."""
    return {"id": beacon_id, "x": distance_m, "y": 0.0, "theta_deg": 180.0 + off_axis_deg}


def schedule(*ids: int) -> dict[str, Any]:
    return {"schedule": [*ids, *[0] * (8 - len(ids))]}


def scene(beacons: list[dict[str, Any]], noise: dict[str, Any], **extra: Any) -> dict[str, Any]:
    s = static_scene(beacons, **extra)
    s["noise"].update(noise)
    return s


def errors_mm(run: SimRun, beacon_id: int, distance_m: float) -> list[float]:
    return [
        r["range_mm"] - 1000 * distance_m
        for r in run.of_type("RANGE")
        if r["beacon_id"] == beacon_id
    ]


def stats(run: SimRun, board: str) -> dict[str, int]:
    line = re.search(rf"^  {board} .*$", run.stderr, re.MULTILINE)
    assert line, run.stderr
    srf04 = line.group(0).split("| srf04 ")[1].split(" |")[0].split()
    return {srf04[i]: int(srf04[i + 1]) for i in range(0, len(srf04), 2)}


def crossing_us(amplitude: float, ring_up_us: float) -> float:
    """srf04.c's threshold crossing, re-derived: A (1 - exp(-t / tau)) = 1."""
    return -ring_up_us * math.log(1 - 1 / amplitude)


AMPLITUDE = {"ring_up_us": 100.0, "detect_range_m": 8.0}


def test_that_a_weaker_burst_crosses_the_threshold_later(
    sim_binary: Path, avr_out: Path, tmp_path: Path
) -> None:
    run = run_sim(
        sim_binary,
        avr_out,
        scene([beacon(1, 1.0), beacon(2, 3.0)], AMPLITUDE, robot=schedule(1, 2)),
        tmp_path,
        1.3,
    )
    near, far = errors_mm(run, 1, 1.0), errors_mm(run, 2, 3.0)
    assert len(near) >= 8 and len(far) >= 8
    # Amplitude 8 at 1 m and 8/3 at 3 m: 13.4 us and 47.0 us after the arrival.
    expected_mm = SOUND_MM_PER_US * (crossing_us(8 / 3, 100) - crossing_us(8.0, 100))
    assert statistics.mean(far) - statistics.mean(near) == pytest.approx(expected_mm, abs=1.5)
    assert statistics.mean(near) == pytest.approx(SOUND_MM_PER_US * crossing_us(8.0, 100), abs=2.0)
    amplitudes = {line["burst"]["beacon_id"]: line["burst"]["amplitude"] for line in run.truth}
    assert amplitudes == {1: pytest.approx(8.0, abs=1e-3), 2: pytest.approx(8 / 3, abs=1e-3)}


def test_that_the_beam_pattern_weakens_and_then_loses_an_off_axis_beacon(
    sim_binary: Path, avr_out: Path, tmp_path: Path
) -> None:
    beacons = [beacon(1, 2.0), beacon(2, 2.0, off_axis_deg=30.0), beacon(3, 2.0, off_axis_deg=60.0)]
    run = run_sim(
        sim_binary,
        avr_out,
        scene(beacons, {**AMPLITUDE, "beam_half_angle_deg": 30.0}, robot=schedule(1, 2, 3)),
        tmp_path,
        1.3,
    )
    on_axis, half = errors_mm(run, 1, 2.0), errors_mm(run, 2, 2.0)
    # Amplitude 4 on the axis, 2 at the half angle; at 60 deg 4 / 16 = 0.25: never heard.
    expected_mm = SOUND_MM_PER_US * (crossing_us(2.0, 100) - crossing_us(4.0, 100))
    assert statistics.mean(half) - statistics.mean(on_axis) == pytest.approx(expected_mm, abs=1.5)
    lost = [f for f in run.of_type("RANGE_TIMEOUT") if f["beacon_id"] == 3]
    assert len(lost) >= 6 and not errors_mm(run, 3, 2.0)
    assert {f["reason"] for f in lost} == {TimeoutReason.NO_BURST}
    outcomes = {(line["burst"]["beacon_id"], line["burst"]["outcome"]) for line in run.truth}
    assert outcomes == {(1, "direct"), (2, "direct"), (3, "weak")}


def test_that_the_pic_trigger_delay_and_jitter_shift_and_spread_the_range(
    sim_binary: Path, avr_out: Path, tmp_path: Path
) -> None:
    noise = {"trigger_delay_us": 250.0, "trigger_jitter_us": 10.0}
    run = run_sim(
        sim_binary, avr_out, scene([beacon(1, 2.0)], noise, robot=schedule(1)), tmp_path, 2.0
    )
    errors = errors_mm(run, 1, 2.0)
    assert len(errors) >= 30
    # The beacon's burst leaves 250 us late (the robot's own delay only moves its listening
    # start): +86 mm until calibrated, spread by the beacon's jitter (10 us = 3.4 mm).
    assert statistics.mean(errors) == pytest.approx(250 * SOUND_MM_PER_US, abs=2.0)
    assert 2.0 <= statistics.stdev(errors) <= 5.0
    # Every TRIG the images send is long enough; none is ignored (the robot checks ECHO first).
    for board in ("robot", "beacon 1"):
        counts = stats(run, board)
        assert counts["triggers"] >= 30 and counts["short"] == 0 and counts["ignored"] == 0


def test_that_a_blocked_burst_ends_the_cycle_at_the_36_ms_timeout(
    sim_binary: Path, avr_out: Path, tmp_path: Path
) -> None:
    blocked = {**beacon(1, 2.0), "blocked": [[0.0, 100.0]]}
    run = run_sim(sim_binary, avr_out, scene([blocked], {}, robot=schedule(1)), tmp_path, 1.2)
    timeouts = run.of_type("RANGE_TIMEOUT")
    assert len(timeouts) >= 15 and not run.of_type("RANGE")
    counts = stats(run, "robot")
    assert counts["heard"] == 0 and counts["timeouts"] >= 15


@pytest.mark.parametrize("transmitter", ["covered", "fitted"])
def test_that_a_robot_transmitter_left_on_the_board_gives_a_wrong_range(
    sim_binary: Path, avr_out: Path, tmp_path: Path, transmitter: str
) -> None:
    """Why the build guide says desolder: the robot's own burst, under 10 dB of foam or not
    covered at all, echoes off the floor (0.35 m down and back) and is heard inside the capture
    window before any beacon farther than that: every beacon gets the same short range."""
    beacons = [beacon(1, 1.5), beacon(2, 3.0)]
    robot = {**schedule(1, 2), "transmitter": transmitter, "height_m": 0.35, "cover_db": 10.0}
    run = run_sim(sim_binary, avr_out, scene(beacons, AMPLITUDE, robot=robot), tmp_path, 1.3)
    ranges = run.of_type("RANGE")
    assert len(ranges) >= 16
    wrong = [r["range_mm"] for r in ranges]
    # About 0.2 m (195..216 mm here): what the floor echo's delay comes to, for both beacons.
    assert max(wrong) - min(wrong) <= 30.0
    assert max(wrong) < 400.0
    assert all(abs(e) > 500 for e in errors_mm(run, 1, 1.5) + errors_mm(run, 2, 3.0))


def test_that_a_floor_echo_before_the_capture_window_loses_every_ping(
    sim_binary: Path, avr_out: Path, tmp_path: Path
) -> None:
    """Lower down (0.2 m) the floor echo comes before the capture window opens: the module's
    one detection per trigger is spent on it, and no beacon is ever heard."""
    robot = {**schedule(1), "transmitter": "covered", "height_m": 0.2, "cover_db": 10.0}
    run = run_sim(
        sim_binary, avr_out, scene([beacon(1, 1.5)], AMPLITUDE, robot=robot), tmp_path, 1.0
    )
    timeouts = run.of_type("RANGE_TIMEOUT")
    assert not run.of_type("RANGE") and len(timeouts) >= 15
    assert {t["reason"] for t in timeouts} == {TimeoutReason.NO_BURST}
    assert stats(run, "robot")["heard"] >= 15


def test_that_with_the_transmitter_removed_the_same_scene_ranges_right(
    sim_binary: Path, avr_out: Path, tmp_path: Path
) -> None:
    beacons = [beacon(1, 1.5), beacon(2, 3.0)]
    robot = {**schedule(1, 2), "transmitter": "removed", "height_m": 0.35}
    run = run_sim(sim_binary, avr_out, scene(beacons, AMPLITUDE, robot=robot), tmp_path, 1.3)
    for beacon_id, distance_m in ((1, 1.5), (2, 3.0)):
        errors = errors_mm(run, beacon_id, distance_m)
        expected = SOUND_MM_PER_US * crossing_us(8 / distance_m, 100)
        assert len(errors) >= 8
        assert all(abs(e - expected) <= 2.0 for e in errors), errors


def test_that_the_room_echo_tail_is_heard_when_the_direct_path_is_blocked(
    sim_binary: Path, avr_out: Path, tmp_path: Path
) -> None:
    tail = {"echo_tail_ms": 3.0, "echo_tail_count": 8, "echo_tail_gain": 0.5}
    clear, blocked = beacon(1, 1.0), {**beacon(2, 2.0), "blocked": [[0.0, 100.0]]}
    run = run_sim(
        sim_binary,
        avr_out,
        scene([clear, blocked], {**AMPLITUDE, **tail}, robot=schedule(1, 2)),
        tmp_path,
        1.3,
    )
    # With the direct path there, it is heard first: the tail changes nothing.
    direct = errors_mm(run, 1, 1.0)
    assert len(direct) >= 8
    assert all(abs(e - SOUND_MM_PER_US * crossing_us(8.0, 100)) <= 2.0 for e in direct)
    # Without it, a reflection is taken: always too long, never too short.
    reflected = errors_mm(run, 2, 2.0)
    assert len(reflected) >= 5 and min(reflected) > 0
    assert statistics.mean(reflected) > 20


def test_that_a_reverberant_tail_outlasting_the_slot_reaches_the_next_cycle(
    sim_binary: Path, avr_out: Path, tmp_path: Path
) -> None:
    """The limit of the >= 50 ms between triggers: a tail that decays slowly (40 ms time
    constant) is still above the threshold when the next ping's cycle listens, and the
    reflection of the previous beacon's burst is taken as this beacon's: a short range. With
    a 4 ms tail (a furnished room at 40 kHz) the next cycle hears nothing of it."""
    beacons = [beacon(1, 1.0), beacon(2, 4.0)]
    slow = {"echo_tail_ms": 40.0, "echo_tail_count": 40, "echo_tail_gain": 1.0}
    run = run_sim(
        sim_binary,
        avr_out,
        scene(beacons, {**AMPLITUDE, **slow}, robot=schedule(1, 2)),
        tmp_path,
        1.3,
    )
    assert [e for e in errors_mm(run, 2, 4.0) if e < -50], errors_mm(run, 2, 4.0)
    fast = {**slow, "echo_tail_ms": 4.0}
    (tmp_path / "fast").mkdir()
    run = run_sim(
        sim_binary,
        avr_out,
        scene(beacons, {**AMPLITUDE, **fast}, robot=schedule(1, 2)),
        tmp_path / "fast",
        1.3,
    )
    for beacon_id, distance_m in ((1, 1.0), (2, 4.0)):
        expected = SOUND_MM_PER_US * crossing_us(8 / distance_m, 100)
        errors = errors_mm(run, beacon_id, distance_m)
        assert len(errors) >= 8 and all(abs(e - expected) <= 2.0 for e in errors), errors
