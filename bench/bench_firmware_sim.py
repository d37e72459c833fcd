"""Firmware-in-the-loop simulator speed (hardware/sim's beaconnav-sim; goal >= 1x real time with
1 robot + 8 beacons) and what the real images deliver in it: ranges per second with 8 beacons at
the default 50 ms slot (goal >= 18), and the range error in an ideal scene.

Needs the images and the simulator (``make firmware sim``; built here if missing). Each case is
one run of ``SIM_SECONDS`` simulated seconds; the CPU time is the simulator process's own
(single-threaded, so it is the one-core figure even on a loaded machine), the wall time is
what this machine gave it at the time (its load average is written beside it).
Results go to ``bench/results/firmware_sim.md``.
"""

from __future__ import annotations

import math
import os
import resource
import subprocess
import tempfile
import time
from pathlib import Path
from typing import Any

import yaml

from beaconnav.protocol import StreamDecoder
from bench.machine import machine
from bench.notes import write_results

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "bench" / "results" / "firmware_sim.md"
SIM = ROOT / "build" / "sim" / "beaconnav-sim"
ROBOT_ELF = ROOT / "build" / "avr" / "robot" / "robot.elf"
BEACON_ELF = ROOT / "build" / "avr" / "beacon" / "beacon.elf"
SIM_SECONDS = 10.0


def _beacons(count: int) -> list[dict[str, Any]]:
    """``count`` beacons around the robot at 0.5 .. 3 m."""
    beacons = []
    for k in range(count):
        angle = 2 * math.pi * k / max(count, 1)
        distance_m = 0.5 + 2.5 * k / max(count - 1, 1)
        beacons.append(
            {
                "id": k + 1,
                "x": round(distance_m * math.cos(angle), 4),
                "y": round(distance_m * math.sin(angle), 4),
                "theta_deg": 0.0,
            }
        )
    return beacons


def _scene(count: int) -> dict[str, Any]:
    return {
        "temperature_c": 20.0,
        "seed": 1,
        "beacons": _beacons(count),
        "trajectory": [{"t": 0, "x": 0.0, "y": 0.0, "theta_deg": 0.0}],
        "noise": {"jitter_us": 0, "nlos_extra_us": 0, "dropout": 0, "radio_loss": 0},
    }


def _run(count: int, directory: Path) -> dict[str, Any]:
    scene = directory / f"scene-{count}.yaml"
    scene.write_text(yaml.safe_dump(_scene(count), sort_keys=False))
    frames = directory / f"frames-{count}.bin"
    command = [
        str(SIM),
        *("--scene", str(scene), "--duration-s", f"{SIM_SECONDS:g}"),
        *("--robot-elf", str(ROBOT_ELF), "--beacon-elf", str(BEACON_ELF)),
        *("--frames-out", str(frames), "--quiet"),
    ]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    started = time.perf_counter()
    subprocess.run(command, check=True)
    wall_s = time.perf_counter() - started
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu_s = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    decoded = list(StreamDecoder().feed(frames.read_bytes()))
    ranges = [f.fields for f in decoded if f.type == "RANGE"]
    geometry = {b["id"]: 1000 * math.hypot(b["x"], b["y"]) for b in _beacons(count)}
    errors = [abs(r["range_mm"] - geometry[r["beacon_id"]]) for r in ranges]
    first_t_us = min((r["t_us"] for r in ranges), default=0)
    last_t_us = max((r["t_us"] for r in ranges), default=0)
    span_s = (last_t_us - first_t_us) / 1e6
    return {
        "beacons": count,
        "cpu_s": cpu_s,
        "wall_s": wall_s,
        "ranges": len(ranges),
        "ranges_per_s": (len(ranges) - 1) / span_s if span_s > 0 else 0.0,
        "max_error_mm": max(errors, default=float("nan")),
        "command": " ".join(
            Path(part).name if part.startswith(str(ROOT)) else part for part in command
        ),
    }


def main() -> None:
    if not (SIM.exists() and ROBOT_ELF.exists() and BEACON_ELF.exists()):
        subprocess.run(["make", "--no-print-directory", "firmware", "sim"], cwd=ROOT, check=True)
    with tempfile.TemporaryDirectory() as tmp:
        rows = [_run(count, Path(tmp)) for count in (0, 2, 8)]
    load = os.getloadavg()
    lines = [
        "# Firmware-in-the-loop simulator speed",
        "",
        "`python -m bench.bench_firmware_sim` (part of `make bench`): hardware/sim's "
        f"beaconnav-sim, {SIM_SECONDS:g} simulated s per case, the real images "
        "(build/avr/robot/robot.elf, build/avr/beacon/beacon.elf), a static ideal scene "
        "(beacons 0.5..3 m from the robot, every noise 0), the robot's stored default schedule "
        "(beacons 1..8, 50 ms slot).",
        "",
        f"Machine: {machine()}; load average "
        f"{load[0]:.1f} / {load[1]:.1f} / {load[2]:.1f} during the run "
        "(shared: the wall figures depend on it, the CPU figures much less).",
        "",
        "| boards | simulated s per CPU s | simulated s per wall s | RANGE frames | "
        "ranges per s | max range error (mm) |",
        "|---|---|---|---|---|---|",
    ]
    for row in rows:
        lines.append(
            f"| robot + {row['beacons']} beacons | {SIM_SECONDS / row['cpu_s']:.2f} | "
            f"{SIM_SECONDS / row['wall_s']:.2f} | {row['ranges']} | "
            f"{row['ranges_per_s']:.1f} | {row['max_error_mm']:.2f} |"
        )
    lines += [
        "",
        "Ranges per second count RANGE frames between the first and the last one (with 8 "
        "beacons every ping is answered; the goal is >= 18 at the >= 50 ms slot). Goal for the "
        "speed: >= 1 simulated s per wall s with robot + 8 beacons.",
        "",
        "Commands (from a temporary directory):",
        "",
        *[f"    {row['command']}" for row in rows],
        "",
    ]
    write_results(RESULTS, "\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
