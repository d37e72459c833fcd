"""Faults in the simulated world, through the real images (hardware/sim's beaconnav-sim): a
lossy radio channel, clone radios, a beacon switched off mid-run. Whatever happens, the robot
never reports a wrong range: a ping that cannot be timed is a RANGE_TIMEOUT."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import pytest

from beaconnav.protocol import TimeoutReason
from tests.boards.sim.simrun import SimRun, run_sim, static_scene

BEACONS = [
    {"id": 1, "x": 1.0, "y": 0.0, "theta_deg": 180.0},
    {"id": 2, "x": 0.0, "y": -2.5, "theta_deg": 90.0},
]
TOLERANCE_MM = 5.0
SCHEDULE = {"schedule": [1, 2, 0, 0, 0, 0, 0, 0], "power_on_s": 0.1}


def geometric_mm(beacon_id: int) -> float:
    beacon = next(b for b in BEACONS if b["id"] == beacon_id)
    return 1000.0 * math.hypot(beacon["x"], beacon["y"])


def assert_no_wrong_range(run: SimRun) -> None:
    errors = [r["range_mm"] - geometric_mm(r["beacon_id"]) for r in run.of_type("RANGE")]
    assert errors and max(abs(e) for e in errors) <= TOLERANCE_MM, errors


def scene(**extra: Any) -> dict[str, Any]:
    return static_scene(BEACONS, robot=SCHEDULE, **extra)


def test_that_the_scene_schedule_reaches_the_robot_as_config(
    sim_binary: Path, avr_out: Path, tmp_path: Path
) -> None:
    run = run_sim(sim_binary, avr_out, scene(), tmp_path, 1.2)
    assert [(a["token"], a["result"]) for a in run.of_type("ACK")] == [(0x5200, 0)]
    assert {r["beacon_id"] for r in run.of_type("RANGE")} == {1, 2}
    assert_no_wrong_range(run)


@pytest.fixture(scope="module")
def lossy_run(sim_binary: Path, avr_out: Path, tmp_path_factory: pytest.TempPathFactory) -> SimRun:
    lossy = scene()
    lossy["noise"]["radio_loss"] = 0.2
    lossy["seed"] = 7
    return run_sim(sim_binary, avr_out, lossy, tmp_path_factory.mktemp("lossy"), 3.0)


def test_that_20_percent_radio_loss_never_gives_a_wrong_range(lossy_run: SimRun) -> None:
    assert_no_wrong_range(lossy_run)


def test_that_a_lost_ping_is_reported_as_a_range_timeout(lossy_run: SimRun) -> None:
    timeouts = lossy_run.of_type("RANGE_TIMEOUT")
    ranges = lossy_run.of_type("RANGE")
    pings = len(timeouts) + len(ranges)
    # ~56 pings at 50 ms; each PING is lost with probability 0.2 (seeded: the count is fixed).
    assert 0.05 * pings <= len(timeouts) <= 0.4 * pings
    assert {t["reason"] for t in timeouts} == {TimeoutReason.NO_BURST}
    # Every ping is accounted for: consecutive sequence numbers, a RANGE or a RANGE_TIMEOUT each.
    seqs = sorted(f["seq"] for f in timeouts + ranges)
    assert seqs == list(range(seqs[0], seqs[0] + pings))
    # Timed-out pings are the ones whose burst never happened.
    bursts = len(lossy_run.truth)
    assert bursts == len(ranges)


def test_that_clone_radios_still_range_correctly(
    sim_binary: Path, avr_out: Path, tmp_path: Path
) -> None:
    # Si24R1-style clones invert NO_ACK with dynamic payloads; the firmware uses neither
    # auto-ack nor dynamic payloads, so nothing depends on the bit.
    run = run_sim(sim_binary, avr_out, scene(clone_radios=True), tmp_path, 1.5)
    assert len(run.of_type("RANGE")) >= 20
    assert not run.of_type("RANGE_TIMEOUT")
    assert_no_wrong_range(run)


def test_that_a_beacon_switched_off_times_out_while_the_other_continues(
    sim_binary: Path, avr_out: Path, tmp_path: Path
) -> None:
    off_at_s = 1.0
    run = run_sim(
        sim_binary,
        avr_out,
        scene(events=[{"t": off_at_s, "beacon": 2, "action": "off"}]),
        tmp_path,
        2.2,
    )
    assert_no_wrong_range(run)
    # Robot clock: t_us counts from the robot's power-on, 0.1 s after the beacons'.
    off_robot_us = (off_at_s - SCHEDULE["power_on_s"]) * 1e6
    after = [f for f in run.frames if f.type in ("RANGE", "RANGE_TIMEOUT")]
    after = [f for f in after if f.fields["t_us"] > off_robot_us + 1000]
    beacon_2 = [f for f in after if f.fields["beacon_id"] == 2]
    beacon_1 = [f for f in after if f.fields["beacon_id"] == 1]
    assert len(beacon_2) >= 10 and {f.type for f in beacon_2} == {"RANGE_TIMEOUT"}
    assert len(beacon_1) >= 10 and {f.type for f in beacon_1} == {"RANGE"}
    before = [f for f in run.of_type("RANGE") if f["beacon_id"] == 2 and f["t_us"] < off_robot_us]
    assert len(before) >= 8
