"""The real robot and beacon images ranging each other in hardware/sim's beaconnav-sim: a
static scene with every non-ideal effect off, decoded with the host's own protocol decoder.

With an ideal SRF04 and ideal acoustics the firmware's default calibration must give the
geometric distance: every error left is the firmware's (timer capture, radio timing, speed of
sound at the TMP36 reading).
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from beaconnav.protocol import TimeoutReason
from tests.boards.sim.simrun import SimRun, run_sim, static_scene

BEACONS = [
    {"id": 1, "x": 0.3, "y": 0.0, "theta_deg": 180.0},
    {"id": 2, "x": 0.0, "y": 1.5, "theta_deg": -90.0},
    {"id": 3, "x": -2.0, "y": -2.2, "theta_deg": 45.0},
]
TOLERANCE_MM = 5.0


@pytest.fixture(scope="module")
def static_run(sim_binary: Path, avr_out: Path, tmp_path_factory: pytest.TempPathFactory) -> SimRun:
    return run_sim(
        sim_binary, avr_out, static_scene(BEACONS), tmp_path_factory.mktemp("static"), 2.2
    )


def geometric_mm(beacon_id: int) -> float:
    beacon = next(b for b in BEACONS if b["id"] == beacon_id)
    return 1000.0 * math.hypot(beacon["x"], beacon["y"])


def test_that_every_range_is_within_5_mm_of_the_geometry(static_run: SimRun) -> None:
    ranges = static_run.of_type("RANGE")
    assert {r["beacon_id"] for r in ranges} == {1, 2, 3}
    errors = [r["range_mm"] - geometric_mm(r["beacon_id"]) for r in ranges]
    assert max(abs(e) for e in errors) <= TOLERANCE_MM, errors


def test_that_each_beacon_is_ranged_on_every_round_robin_pass(static_run: SimRun) -> None:
    # The stored default schedule pings beacons 1..8 every 50 ms slot: in 2.1 s of ranging,
    # five passes. Beacons 1-3 answer each time; 4-8 are not in the scene.
    ranges = static_run.of_type("RANGE")
    for beacon_id in (1, 2, 3):
        assert len([r for r in ranges if r["beacon_id"] == beacon_id]) >= 5
    timeouts = static_run.of_type("RANGE_TIMEOUT")
    assert {t["beacon_id"] for t in timeouts} == {4, 5, 6, 7, 8}
    assert {t["reason"] for t in timeouts} == {TimeoutReason.NO_BURST}


def test_that_the_truth_file_has_every_burst_with_the_true_distances(static_run: SimRun) -> None:
    bursts = [line["burst"] for line in static_run.truth]
    assert {b["beacon_id"] for b in bursts} == {1, 2, 3}
    assert {b["outcome"] for b in bursts} == {"direct"}
    for line in static_run.truth:
        for beacon_id, distance_mm in line["distances_mm"].items():
            assert distance_mm == pytest.approx(geometric_mm(int(beacon_id)), abs=1e-3)
    # One burst per RANGE: the beacons fire only when pinged.
    assert len(bursts) == len(static_run.of_type("RANGE"))


def test_that_the_robot_reports_its_temperature_sensor_and_the_scene_temperature(
    static_run: SimRun,
) -> None:
    statuses = static_run.of_type("STATUS")
    assert statuses and all(s["flags"] & 0x04 for s in statuses)  # TEMPERATURE_SENSOR_OK
    temperatures = {r["temperature_cC"] for r in static_run.of_type("RANGE")}
    # TMP36 at 20 C (700 mV) through the 10-bit ADC against the bandgap-measured AVCC.
    assert all(abs(t - 2000) <= 25 for t in temperatures), temperatures
