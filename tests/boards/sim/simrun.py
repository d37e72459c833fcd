"""Run hardware/sim's beaconnav-sim on a scene and read back what it wrote."""

from __future__ import annotations

import json
import subprocess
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
