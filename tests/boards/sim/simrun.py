"""Run hardware/sim's beaconnav-sim on a scene and read back what it wrote."""

from __future__ import annotations

import json
import subprocess
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from beaconnav.protocol import Frame, StreamDecoder


@dataclass(frozen=True)
class SimRun:
    frames: list[Frame]
    truth: list[dict[str, Any]]
    stderr: str

    def of_type(self, frame_type: str) -> list[dict[str, Any]]:
        return [f.fields for f in self.frames if f.type == frame_type]


def static_scene(beacons: list[dict[str, Any]], **extra: Any) -> dict[str, Any]:
    """A robot standing at the origin among `beacons`, every non-ideal effect off."""
    scene: dict[str, Any] = {
        "temperature_c": 20.0,
        "seed": 1,
        "beacons": beacons,
        "trajectory": [{"t": 0.0, "x": 0.0, "y": 0.0, "theta_deg": 0.0}],
        "noise": {"jitter_us": 0, "nlos_extra_us": 0, "dropout": 0, "radio_loss": 0},
    }
    scene.update(extra)
    return scene


def run_sim(
    binary: Path,
    avr_out: Path,
    scene: dict[str, Any],
    directory: Path,
    duration_s: float,
    *extra_args: str,
) -> SimRun:
    scene_file = directory / "scene.yaml"
    scene_file.write_text(yaml.safe_dump(scene, sort_keys=False))
    frames_file, truth_file = directory / "frames.bin", directory / "truth.jsonl"
    proc = subprocess.run(
        [
            str(binary),
            "--scene",
            str(scene_file),
            "--duration-s",
            str(duration_s),
            "--robot-elf",
            str(avr_out / "robot" / "robot.elf"),
            "--beacon-elf",
            str(avr_out / "beacon" / "beacon.elf"),
            "--frames-out",
            str(frames_file),
            "--truth-out",
            str(truth_file),
            *extra_args,
        ],
        capture_output=True,
        text=True,
        timeout=600,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    decoder = StreamDecoder()
    frames = list(decoder.feed(frames_file.read_bytes()))
    assert not decoder.errors, decoder.errors
    truth = [json.loads(line) for line in truth_file.read_text().splitlines()]
    return SimRun(frames=frames, truth=truth, stderr=proc.stderr)


def start_realtime_sim(
    binary: Path,
    avr_out: Path,
    scene: dict[str, Any],
    directory: Path,
    duration_s: float,
) -> tuple[subprocess.Popen[str], Path]:
    """beaconnav-sim paced to the wall clock with the robot's UART as a pty; returns the
    process and the pty's path once it exists. Its frames and truth go to directory/
    frames.bin and truth.jsonl (flushed as the run goes on, see `truth_time_s`)."""
    scene_file, link = directory / "scene.yaml", directory / "robot.tty"
    scene_file.write_text(yaml.safe_dump(scene, sort_keys=False))
    sim = subprocess.Popen(
        [
            str(binary),
            *("--scene", str(scene_file), "--duration-s", str(duration_s)),
            *("--robot-elf", str(avr_out / "robot" / "robot.elf")),
            *("--beacon-elf", str(avr_out / "beacon" / "beacon.elf")),
            *("--pty-link", str(link), "--realtime"),
            *("--frames-out", str(directory / "frames.bin")),
            *("--truth-out", str(directory / "truth.jsonl")),
        ],
        stderr=subprocess.PIPE,
        text=True,
    )
    give_up = time.monotonic() + 120
    while not link.exists():
        if sim.poll() is not None or time.monotonic() > give_up:
            sim.kill()
            raise AssertionError(f"no pty from beaconnav-sim: {sim.communicate()[1]}")
        time.sleep(0.05)
    return sim, link


def truth_time_s(truth_file: Path) -> float:
    """The simulated time of the last complete --truth-out line so far (0 before the first)."""
    if not truth_file.exists():
        return 0.0
    lines = [line for line in truth_file.read_text().split("\n")[:-1] if line]
    return float(json.loads(lines[-1])["t"]) if lines else 0.0


def read_run(directory: Path) -> SimRun:
    """What a finished `start_realtime_sim` run wrote."""
    decoder = StreamDecoder()
    frames = list(decoder.feed((directory / "frames.bin").read_bytes()))
    assert not decoder.errors, decoder.errors
    lines = (directory / "truth.jsonl").read_text().splitlines()
    return SimRun(frames=frames, truth=[json.loads(line) for line in lines], stderr="")
