"""The world's route through the firmware-in-the-loop simulator instead of the world's model of
the board (``beaconnav simulate --firmware``).

The world writes the scene (:func:`beaconnav.sim.scene.firmware_scene`: the route, the
beacons, line of sight and coverage as blocked intervals, the noise a scene can carry);
hardware/sim's ``beaconnav-sim`` runs the real robot and beacon images through it flat out;
the host reads the robot's USB serial port from the simulator's pty with pyserial, as it reads
a board. What it read is the run's host-link bytes. The firmware sends no odometry (the robot's
base does, on another link), so the world's odometry readings go to a separate file in the
same clock; the truth is the world's (poses, waypoint markers) plus one ping line per burst the
firmware sent, from the simulator's own truth.

Clocks: a replay's t is seconds since its first time-stamped frame (``beaconnav.ingest``).
The robot board is powered ``ROBOT_POWER_ON_S`` into the scene and the route starts at
``DRIVE_START_S``, so the world's t = 0 is robot clock ``DRIVE_START_S - ROBOT_POWER_ON_S``;
every time written here is moved to the replay's clock.
"""

from __future__ import annotations

import json
import logging
import os
import subprocess
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from beaconnav.deployment import Deployment
from beaconnav.errors import BeaconnavError
from beaconnav.ingest.convert import FrameConverter, SourceStats
from beaconnav.protocol import Frame, StreamDecoder
from beaconnav.protocol.constants import LINK_HOST_BAUD
from beaconnav.sim.scene import (
    DRIVE_START_S,
    ROBOT_POWER_ON_S,
    firmware_scene,
    scene_duration_s,
)
from beaconnav.sim.simulator import SimConfig, WorldRun, simulate
from beaconnav.sim.world import World

log = logging.getLogger(__name__)

#: Where `make sim` and `make firmware` put them (relative to the repository's top).
DEFAULT_SIM_BINARY = Path("build/sim/beaconnav-sim")
DEFAULT_ROBOT_ELF = Path("build/avr/robot/robot.elf")
DEFAULT_BEACON_ELF = Path("build/avr/beacon/beacon.elf")
#: Longest wait for the simulator's pty to appear.
PTY_WAIT_S = 60.0
#: A RANGE's t_us is when the robot sent the ping; its beacon bursts within this much after.
BURST_AFTER_PING_US = 20000.0


@dataclass(frozen=True)
class FirmwareTools:
    sim_binary: Path = DEFAULT_SIM_BINARY
    robot_elf: Path = DEFAULT_ROBOT_ELF
    beacon_elf: Path = DEFAULT_BEACON_ELF

    def check(self) -> None:
        """One clear line for the first missing piece, naming the make target that builds it."""
        for path, what, target in (
            (self.sim_binary, "the firmware simulator", "make sim"),
            (self.robot_elf, "the robot image", "make firmware"),
            (self.beacon_elf, "the beacon image", "make firmware"),
        ):
            if not path.is_file():
                raise BeaconnavError(
                    f"{what} {path} is missing: build it with `{target}` (in the repository)"
                )
        if not os.access(self.sim_binary, os.X_OK):
            raise BeaconnavError(f"the firmware simulator {self.sim_binary} is not executable")


@dataclass(frozen=True)
class FirmwareRun:
    #: what the host read from the robot's pty
    wire: bytes
    #: the robot's bytes as the simulator saw them leave its UART (--frames-out)
    sent: bytes
    truth_text: str
    #: the world's odometry readings, CSV ``t_s,dx_m,dy_m,dtheta_rad`` in the replay's clock
    odometry_csv: str
    scene: dict[str, Any]
    sim_stderr: str
    simulated_s: float
    wall_s: float

    def summary(self) -> str:
        frames = list(StreamDecoder().feed(self.wire))
        counts: dict[str, int] = {}
        for frame in frames:
            counts[frame.type] = counts.get(frame.type, 0) + 1
        shown = ", ".join(f"{kind} {count}" for kind, count in sorted(counts.items()))
        same = "all" if self.wire == self.sent else f"{len(self.wire)} of {len(self.sent)}"
        return (
            f"{self.simulated_s:.1f} s simulated on the real images in {self.wall_s:.1f} s wall; "
            f"frames read over the pty: {shown}; {same} bytes the robot sent"
        )


def _read_pty(
    link: Path, sim: subprocess.Popen[str], on_bytes: Callable[[bytes], None] | None
) -> bytes:
    import serial

    give_up = time.monotonic() + PTY_WAIT_S
    while not link.exists():
        if sim.poll() is not None:
            return b""
        if time.monotonic() > give_up:
            raise BeaconnavError(f"the firmware simulator made no pty at {link}")
        time.sleep(0.005)
    try:
        port = serial.serial_for_url(str(link), baudrate=LINK_HOST_BAUD, timeout=0.05)
    except (serial.SerialException, OSError) as error:
        raise BeaconnavError(f"cannot open the simulator's pty {link}: {error}") from None
    chunks: list[bytes] = []
    try:
        while True:
            done = sim.poll() is not None
            try:
                data = port.read(4096)
            except (serial.SerialException, OSError):
                break  # the simulator closed its end
            if data:
                chunks.append(data)
                if on_bytes is not None:
                    on_bytes(data)
            elif done:
                break
    finally:
        port.close()
    return b"".join(chunks)


def _sim_failures(stderr: str, dead_beacons: set[int]) -> tuple[list[str], list[str]]:
    """(the simulator's lines that make it exit 1, all its other lines but the speed report).
    A dead beacon's failure is not one: switched off from the start, it never takes its
    BEACON_CONFIG."""
    failures, others = [], []
    for line in stderr.splitlines():
        if not line.startswith("beaconnav-sim: ") or " simulated s in " in line:
            continue
        text = line.removeprefix("beaconnav-sim: ")
        beacon, _, what = text.partition(": ")
        number = beacon.removeprefix("beacon ")
        if what.startswith("BEACON_CONFIG "):
            if (
                what == "BEACON_CONFIG not acknowledged"
                and number.isdigit()
                and (int(number) in dead_beacons)
            ):
                continue
            failures.append(text)
        elif "queued in the past" in text:
            failures.append(text)
        else:
            others.append(text)
    return failures, others


def _replay_origin_us(frames: list[Frame]) -> float:
    """The robot clock (us) of a replay's t = 0: its first time-stamped frame."""
    converter = FrameConverter(SourceStats())
    for frame in frames:
        event = converter.convert(frame)
        t_s = getattr(event, "t_s", None)
        if t_s is not None and "t_us" in frame.fields:
            return float(frame.fields["t_us"]) - float(t_s) * 1e6
    raise BeaconnavError("the simulated robot sent no time-stamped frame over its pty")


def _ping_lines(frames: list[Frame], bursts: list[dict[str, Any]], origin_us: float) -> list[str]:
    """One truth ping line per burst of a scheduled beacon: what happened to it acoustically
    (the simulator's outcome) and what the robot reported for it (a RANGE it sent)."""
    ranged: dict[int, list[float]] = {}
    for frame in frames:
        if frame.type == "RANGE":
            ranged.setdefault(int(frame.fields["beacon_id"]), []).append(
                float(frame.fields["t_us"])
            )
    outcome_names = {"direct": "clean", "nlos": "nlos", "blocked": "not_visible"}
    lines = []
    for line in bursts:
        burst = line["burst"]
        beacon_id, clock_us = int(burst["beacon_id"]), float(line["robot_clock_us"])
        reported = any(
            0.0 <= clock_us - sent_us <= BURST_AFTER_PING_US
            for sent_us in ranged.get(beacon_id, [])
        )
        lines.append(
            json.dumps(
                {
                    "t": round((clock_us - origin_us) / 1e6, 6),
                    "ping": beacon_id,
                    "outcome": outcome_names.get(burst["outcome"], burst["outcome"]),
                    "reported": "RANGE" if reported else "TIMEOUT",
                    "true_range_m": round(float(burst["range_mm"]) / 1000.0, 6),
                }
            )
        )
    return lines


def _shifted_world_truth(world_run: WorldRun, shift_s: float, pings: list[str]) -> str:
    """The world's truth (header, poses, waypoint markers; not its own pings) in the replay's
    clock, with the firmware's pings, in time order."""
    lines = world_run.truth_lines()
    header = json.loads(lines[0])
    header["world"]["firmware"] = True
    entries: list[tuple[float, str]] = []
    for text in lines[1:]:
        row = json.loads(text)
        if "ping" in row:
            continue
        row["t"] = round(float(row["t"]) + shift_s, 6)
        entries.append((row["t"], json.dumps(row)))
    entries += [(float(json.loads(text)["t"]), text) for text in pings]
    entries.sort(key=lambda item: item[0])
    return "".join(text + "\n" for text in [json.dumps(header), *(t for _, t in entries)])


def _odometry_csv(world_run: WorldRun, shift_s: float) -> str:
    rows = ["t_s,dx_m,dy_m,dtheta_rad"]
    for frame in world_run.frames():
        if frame.type != "ODOMETRY":
            continue
        fields = frame.fields
        t_s = (int(fields["t_us"]) - world_run.config.clock_start_us) / 1e6 + shift_s
        rows.append(
            f"{t_s:.6f},{float(fields['dx_mm']) / 1000.0:.6f},"
            f"{float(fields['dy_mm']) / 1000.0:.6f},{float(fields['dtheta_mrad']) / 1000.0:.6f}"
        )
    return "\n".join(rows) + "\n"


def run_firmware(
    deployment: Deployment,
    world: World,
    config: SimConfig,
    tools: FirmwareTools,
    *,
    pty_link: Path | None = None,
    on_bytes: Callable[[bytes], None] | None = None,
) -> FirmwareRun:
    """Drive ``world``'s route once through the firmware simulator (see the module doc)."""
    import yaml

    tools.check()
    if config.clock_start_us != 0:
        raise BeaconnavError("--firmware: the board's clock starts at 0 (no --clock-start-us)")
    # The world's run first: it checks the run's size against the budgets before the scene
    # samples the route.
    world_run = simulate(deployment, world, config)
    scene = firmware_scene(deployment, world, config)
    duration_s = scene_duration_s(scene)
    with tempfile.TemporaryDirectory(prefix="beaconnav-fil-") as tmp:
        directory = Path(tmp)
        link = pty_link if pty_link is not None else directory / "robot.tty"
        if link.exists() or link.is_symlink():
            raise BeaconnavError(f"--pty-link {link} exists already")
        scene_file = directory / "scene.yaml"
        scene_file.write_text(yaml.safe_dump(scene, sort_keys=False), encoding="utf-8")
        frames_file, truth_file = directory / "frames.bin", directory / "truth.jsonl"
        argv = [
            str(tools.sim_binary),
            *("--scene", str(scene_file), "--duration-s", f"{duration_s:g}"),
            *("--robot-elf", str(tools.robot_elf), "--beacon-elf", str(tools.beacon_elf)),
            *("--pty-link", str(link)),
            *("--frames-out", str(frames_file), "--truth-out", str(truth_file)),
        ]
        started = time.perf_counter()
        with open(directory / "stderr.txt", "w+", encoding="utf-8") as stderr:
            sim = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=stderr, text=True)
            try:
                wire = _read_pty(link, sim, on_bytes)
                status = sim.wait()
            finally:
                if sim.poll() is None:
                    sim.kill()
                    sim.wait()
                if pty_link is not None and link.is_symlink():
                    link.unlink()
            stderr.seek(0)
            sim_stderr = stderr.read()
        wall_s = time.perf_counter() - started
        failures, others = _sim_failures(sim_stderr, set(config.ranges.dead_beacons))
        if status != 0 and (failures or status != 1):
            shown = "; ".join(failures or others) or f"exit status {status}"
            raise BeaconnavError(f"the firmware simulator failed: {shown}")
        sent = frames_file.read_bytes()
        bursts = [json.loads(line) for line in truth_file.read_text().splitlines()]
    frames = list(StreamDecoder().feed(wire))
    origin_us = _replay_origin_us(frames)
    shift_s = (DRIVE_START_S - ROBOT_POWER_ON_S) - origin_us / 1e6
    truth_text = _shifted_world_truth(world_run, shift_s, _ping_lines(frames, bursts, origin_us))
    return FirmwareRun(
        wire=wire,
        sent=sent,
        truth_text=truth_text,
        odometry_csv=_odometry_csv(world_run, shift_s),
        scene=scene,
        sim_stderr=sim_stderr,
        simulated_s=duration_s,
        wall_s=wall_s,
    )
