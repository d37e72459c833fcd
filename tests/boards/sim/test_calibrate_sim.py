"""`beaconnav calibrate` against the simulated robot over its pty (beaconnav-sim --pty-link).

The scene injects an offset and a scale the board cannot know: every beacon's SRF04 sends its
burst `trigger_delay_us` after the trigger (a time-of-flight offset) and the robot's SRF04
detects it `threshold_us_per_m` x range after it arrives (a range scale). The robot stands on a
taped line at 0.5 m and 1.5 m from the beacon in the order calibrate asks for them (measure at
500 and 1500, verify at 1500 and 500); the test answers each prompt once the simulated robot
stands there (it follows --truth-out, so a slow host only makes the run longer). calibrate must
recover the injected offset and scale and the board must then report corrected ranges.
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

from beaconnav.protocol.constants import SOUND_DEFAULT_TEMPERATURE_cC
from beaconnav.protocol.sound import speed_of_sound_mps
from tests.boards.sim.simrun import (
    read_run,
    run_sim,
    start_realtime_sim,
    static_scene,
    truth_time_s,
)

TRIGGER_DELAY_US = 100.0
THRESHOLD_US_PER_M = 20.0
TEMPERATURE_C = SOUND_DEFAULT_TEMPERATURE_cC / 100.0
C_MM_PER_US = speed_of_sound_mps(TEMPERATURE_C) / 1000.0
#: range_mm = c * (tof - offset) * scale is right when offset = the burst delay and
#: scale = 1 / (1 + c * threshold): the detection delay grows with range.
EXPECTED_OFFSET_US = TRIGGER_DELAY_US
EXPECTED_SCALE = 1.0 / (1.0 + C_MM_PER_US * THRESHOLD_US_PER_M / 1000.0)

NEAR_M, FAR_M = 0.5, 1.5
#: (taped distance mm, hold from s, hold to s): calibrate's prompts in order.
HOLDS = [(500.0, 0.3, 2.4), (1500.0, 2.7, 5.6), (1500.0, 2.7, 5.6), (500.0, 5.9, 8.0)]
DURATION_S = 8.0
#: calibrate needs this long at one distance after Enter (0.5 s settle, 5 ranges at 50 ms).
NEEDED_S = 1.0


def scene() -> dict[str, object]:
    def at(t: float, x_m: float) -> dict[str, float]:
        return {"t": t, "x": x_m, "y": 0.0, "theta_deg": 180.0}

    return static_scene(
        [{"id": 1, "x": 0.0, "y": 0.0, "theta_deg": 0.0}],
        temperature_c=TEMPERATURE_C,
        robot={"schedule": [1, 0, 0, 0, 0, 0, 0, 0]},
        trajectory=[
            at(0.0, NEAR_M),
            at(2.4, NEAR_M),
            at(2.7, FAR_M),
            at(5.6, FAR_M),
            at(5.9, NEAR_M),
            at(DURATION_S, NEAR_M),
        ],
        noise={
            "jitter_us": 0,
            "nlos_extra_us": 0,
            "dropout": 0,
            "radio_loss": 0,
            "trigger_delay_us": TRIGGER_DELAY_US,
            "threshold_us_per_m": THRESHOLD_US_PER_M,
        },
    )


def test_that_calibrate_on_the_pty_recovers_the_injected_offset_and_scale(
    sim_binary: Path, avr_out: Path, tmp_path: Path
) -> None:
    sim, link = start_realtime_sim(sim_binary, avr_out, scene(), tmp_path, DURATION_S)
    truth_file, report = tmp_path / "truth.jsonl", tmp_path / "calibration.json"
    calibrate = subprocess.Popen(
        [
            *(sys.executable, "-m", "beaconnav", "calibrate", "--port", str(link)),
            *("--beacon", "1", "--distances-mm", "500,1500", "--samples", "5"),
            *("--json-out", str(report)),
        ],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    said: list[str] = []
    try:
        assert calibrate.stdin is not None and calibrate.stderr is not None
        holds = iter(HOLDS)
        for line in calibrate.stderr:
            said.append(line)
            if "put the robot's SRF04" not in line:
                continue
            distance_mm, hold_from_s, hold_to_s = next(holds)
            assert f" {distance_mm:g} mm " in line, line
            while truth_time_s(truth_file) < hold_from_s:
                assert sim.poll() is None, "the simulator ended before the robot was placed"
                time.sleep(0.05)
            now_s = truth_time_s(truth_file)
            assert now_s < hold_to_s - NEEDED_S, (
                f"the host asked for {distance_mm:g} mm at simulated {now_s:.2f} s, too late "
                f"for the hold that ends at {hold_to_s} s"
            )
            calibrate.stdin.write("\n")
            calibrate.stdin.flush()
        out, _ = calibrate.communicate(timeout=120)
        _, sim_err = sim.communicate(timeout=600)
    finally:
        for proc in (calibrate, sim):
            if proc.poll() is None:
                proc.kill()
    assert calibrate.returncode == 0, "".join(said)
    assert sim.returncode == 0, sim_err
    result = json.loads(report.read_text())
    assert json.loads(out) == result
    assert abs(result["offset_us"] - EXPECTED_OFFSET_US) <= 2.0, result
    assert abs(result["scale"] - EXPECTED_SCALE) <= 5e-4, result
    assert result["fit_rms_mm"] < 1.0, result
    assert all(abs(e) <= 2.0 for e in result["verify_error_mm"].values()), result

    # The board itself now reports corrected ranges: after calibrate's last CALIBRATION was
    # acknowledged, every range from the robot standing at 0.5 m is within 2 mm of it.
    run = read_run(tmp_path)
    types = [f.type for f in run.frames]
    last_ack = len(types) - 1 - types[::-1].index("ACK")
    acks = [f.fields for f in run.frames if f.type == "ACK"]
    # The simulator's own CONFIG (the schedule), then measuring, fitted and final CALIBRATION.
    assert [a["result"] for a in acks] == [0, 0, 0, 0], acks
    after = [f.fields["range_mm"] for f in run.frames[last_ack + 1 :] if f.type == "RANGE"]
    assert len(after) >= 5, f"only {len(after)} ranges after the final CALIBRATION"
    assert max(abs(r - NEAR_M * 1000.0) for r in after) <= 2.0, after
    # ...where without calibration the same board said 1 + c * threshold * 0.5 m + c * delay
    # more (36 mm at 0.5 m): the first ranges of the run, before any CALIBRATION.
    measuring_ack = [i for i, kind in enumerate(types) if kind == "ACK"][1]
    before = [f.fields["range_mm"] for f in run.frames[:measuring_ack] if f.type == "RANGE"]
    assert before and min(before) > NEAR_M * 1000.0 + 30.0, before


def test_that_the_robot_held_at_half_a_metre_ranges_it_alike_on_every_ping(
    sim_binary: Path, avr_out: Path, tmp_path: Path
) -> None:
    # Fixture: the scene above with the robot held at 0.5 m, flat out, no host (the board's own
    # gates). Its 184th ping (9.2 s) is one where the robot's core went to sleep one cycle
    # before the simulator's stop: the board ran on 944 us to its next timer, the radio's TX_DS
    # fired that late, and the range came out 322 mm short (the firmware's jitter gate turned
    # it into a RANGE_TIMEOUT here; with calibrate's measuring gates it was a RANGE, and one
    # such range among the 5 verification ranges failed the verify by 64 mm on a loaded host,
    # where the host's timing moves the pings against the board's timers).
    held = scene()
    held["trajectory"] = [{"t": 0.0, "x": NEAR_M, "y": 0.0, "theta_deg": 180.0}]
    # Test
    run = run_sim(sim_binary, avr_out, held, tmp_path, 9.6)
    # Assert: every ping a range, all alike (the simulator's exit status 0 also says no board
    # ran past its stop).
    ranges = [r["range_mm"] for r in run.of_type("RANGE")]
    assert len(ranges) >= 185 and not run.of_type("RANGE_TIMEOUT"), run.of_type("RANGE_TIMEOUT")
    assert max(ranges) - min(ranges) <= 0.5, (min(ranges), max(ranges))
