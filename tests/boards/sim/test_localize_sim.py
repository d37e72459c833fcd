"""`beaconnav localize --port` on the simulated robot's pty tracks the robot as it drives.

Four beacons in the corners of a 4 m x 3 m room, the robot's receiver driven once round a
1.2 m x 0.6 m loop at 0.5 m/s by the scene, the real images ranging (ideal module and acoustics:
the error measured is the host's filter on the firmware's ranges, without odometry). localize
reads the pty live, as it reads a board, and records what it got; its poses are compared with
the simulator's --truth-out at the same robot clock.
"""

from __future__ import annotations

import itertools
import json
import math
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import yaml

from beaconnav.ingest import ReplaySource
from beaconnav.ingest.events import RangeEvent
from tests.boards.sim.simrun import read_run, start_realtime_sim, static_scene, truth_time_s

#: The robot stands at the first corner until DRIVE_FROM_S (so localize, started with the
#: simulator, is reading before it moves), then drives the loop once at SPEED_MPS.
LOOP_XY = [(1.4, 1.2), (2.6, 1.2), (2.6, 1.8), (1.4, 1.8), (1.4, 1.2)]
SPEED_MPS = 0.5
DRIVE_FROM_S = 1.0
DURATION_S = DRIVE_FROM_S + 3.6 / SPEED_MPS + 0.5
#: The error is judged while the robot drives, from this long after it set off: without
#: odometry (the board sends none) the filter holds on to the pose it rested at until its
#: injection of particles from the recent ranges takes over (measured: up to 0.51 m behind
#: in the first second, then tracking about 3 cm behind the robot at 0.5 m/s).
LET_GO_S = 1.5
MAX_ERROR_M = 0.15  # measured 0.049, RMS 0.033
RMS_ERROR_M = 0.05
BEACONS = [
    {"id": 1, "x": 0.0, "y": 0.0, "theta_deg": 45.0},
    {"id": 2, "x": 4.0, "y": 0.0, "theta_deg": 135.0},
    {"id": 3, "x": 4.0, "y": 3.0, "theta_deg": -135.0},
    {"id": 4, "x": 0.0, "y": 3.0, "theta_deg": -45.0},
]
#: The same beacons in the deployment file localize reads.
DEPLOYMENT = yaml.safe_dump(
    {
        "format": "beaconnav-deployment",
        "version": 1,
        "model": {"coverage": "disc", "max_range_m": 6.0},
        "beacons": BEACONS,
    },
    sort_keys=False,
)


def scene() -> dict[str, object]:
    points = [{"t": 0.0, "x": LOOP_XY[0][0], "y": LOOP_XY[0][1], "theta_deg": 0.0}]
    t = DRIVE_FROM_S
    for (x0, y0), (x1, y1) in itertools.pairwise(LOOP_XY):
        heading = math.degrees(math.atan2(y1 - y0, x1 - x0))
        points.append({"t": t, "x": x0, "y": y0, "theta_deg": heading})
        t += math.dist((x0, y0), (x1, y1)) / SPEED_MPS
        points.append({"t": t - 1e-3, "x": x1, "y": y1, "theta_deg": heading})
    return static_scene(BEACONS, robot={"schedule": [1, 2, 3, 4, 0, 0, 0, 0]}, trajectory=points)


def test_that_localize_on_the_pty_tracks_the_simulated_robot(
    sim_binary: Path, avr_out: Path, tmp_path: Path
) -> None:
    deployment, poses, recording = (
        tmp_path / "deployment.yaml",
        tmp_path / "poses.jsonl",
        tmp_path / "got.rec",
    )
    deployment.write_text(DEPLOYMENT)
    sim, link = start_realtime_sim(sim_binary, avr_out, scene(), tmp_path, DURATION_S)
    localize = subprocess.Popen(
        [
            *(sys.executable, "-m", "beaconnav", "localize", "--port", str(link)),
            *("--deployment", str(deployment), "--out", str(poses), "--record", str(recording)),
            *("--initial-pose", f"{LOOP_XY[0][0]},{LOOP_XY[0][1]},0"),
            *("--seed", "1", "--keep-partial"),
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        _, sim_err = sim.communicate(timeout=600)
        localize.send_signal(signal.SIGINT)
        _, localize_err = localize.communicate(timeout=120)
    finally:
        for proc in (localize, sim):
            if proc.poll() is None:
                proc.kill()
    assert sim.returncode == 0, sim_err
    assert localize.returncode == 130, localize_err  # Ctrl-C, --keep-partial: poses written
    assert truth_time_s(tmp_path / "truth.jsonl") > DURATION_S - 0.2

    # localize's t is seconds since the first stamped frame it read: find that frame's robot
    # clock through the first range it recorded (same seq and beacon in what the robot sent).
    run = read_run(tmp_path)
    first = next(e for e in ReplaySource(recording) if isinstance(e, RangeEvent))
    sent = next(
        f.fields
        for f in run.frames
        if f.type == "RANGE"
        and f.fields["seq"] == first.seq
        and f.fields["beacon_id"] == first.beacon_id
    )
    t0_us = sent["t_us"] - first.t_s * 1e6
    assert t0_us / 1e6 < DRIVE_FROM_S - 0.5, "localize started reading after the robot drove"
    # The truth: robot pose against the robot's clock (one line per burst).
    clock_us = np.array([line["robot_clock_us"] for line in run.truth])
    truth_xy = np.array([[line["robot"]["x"], line["robot"]["y"]] for line in run.truth])
    robot_on_s = run.truth[0]["t"] - clock_us[0] / 1e6

    estimates = [json.loads(line) for line in poses.read_text().splitlines()]
    errors = []
    for pose in estimates:
        at_us = t0_us + pose["t"] * 1e6
        if not DRIVE_FROM_S + LET_GO_S <= robot_on_s + at_us / 1e6 <= DURATION_S - 0.5:
            continue
        x = np.interp(at_us, clock_us, truth_xy[:, 0])
        y = np.interp(at_us, clock_us, truth_xy[:, 1])
        errors.append(math.hypot(pose["x"] - x, pose["y"] - y))
    assert len(errors) >= 50, (len(estimates), localize_err)
    rms = math.sqrt(float(np.mean(np.square(errors))))
    assert max(errors) <= MAX_ERROR_M and rms <= RMS_ERROR_M, (max(errors), rms)
