"""`beaconnav simulate --scene-out`: the run as a scene for the firmware simulator
(hardware/sim), with line of sight and coverage from the one world's geometry."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from beaconnav.cli import main
from beaconnav.deployment import load_deployment
from beaconnav.fileio import sniff_kind
from beaconnav.geometry import beacon_covers, shape_for
from beaconnav.maps.mapio import load_map
from beaconnav.sim.noise import SimRangeNoise
from beaconnav.sim.scene import DRIVE_START_S, SCENE_FORMAT, scene_notes
from beaconnav.sim.simulator import SimConfig


def _simulate(room: dict[str, Path], tmp_path: Path, *extra: str) -> dict:
    scene_file = tmp_path / "scene.yaml"
    status = main(
        [
            "simulate",
            "--map", str(room["map"]),
            "--path", str(room["path"]),
            "--deployment", str(room["deployment"]),
            "--out", str(tmp_path / "run.bin"),
            "--truth", str(tmp_path / "truth.jsonl"),
            "--scene-out", str(scene_file),
            *extra,
        ]
    )  # fmt: skip
    assert status == 0
    assert sniff_kind(scene_file) == "scene"
    scene: dict = yaml.safe_load(scene_file.read_text())
    return scene


def _in(intervals: list[list[float]], t: float) -> bool:
    return any(lo <= t < hi for lo, hi in intervals)


def test_that_the_scene_blocks_a_beacon_exactly_where_the_world_cannot_hear_it(
    room: dict[str, Path], tmp_path: Path
) -> None:
    scene = _simulate(room, tmp_path, "--speed-mps", "1.0")
    assert scene["format"] == SCENE_FORMAT
    deployment = load_deployment(room["deployment"])
    plan = load_map(room["map"])
    trajectory = scene["trajectory"]
    times = np.array([p["t"] for p in trajectory])
    xy = np.array([[p["x"], p["y"]] for p in trajectory])
    # Check halfway between trajectory points, away from the visibility sampling's edges.
    mid_t = (times[1:] + times[:-1]) / 2
    mid_xy = (xy[1:] + xy[:-1]) / 2
    checked = 0
    for beacon, entry in zip(deployment.beacons, scene["beacons"], strict=True):
        assert entry["id"] == beacon.id
        covers = beacon_covers(
            shape_for(deployment.model), (beacon.x, beacon.y), beacon.theta_deg, mid_xy, plan.walls
        )
        blocked = entry.get("blocked", [])
        for t, heard in zip(mid_t.tolist(), covers.tolist(), strict=True):
            edge = any(abs(t - bound) < 0.02 for interval in blocked for bound in interval)
            if t < DRIVE_START_S or edge:
                continue
            assert _in(blocked, t) == (not heard), (beacon.id, t)
            checked += 1
    assert checked > 100
    # The room's wall stub hides beacon 14 from part of the route: something is blocked.
    assert any(entry.get("blocked") for entry in scene["beacons"])
    assert len(scene["walls"]) == len(plan.walls)


def test_that_the_scene_carries_the_runs_schedule_temperature_and_dead_beacons(
    room: dict[str, Path], tmp_path: Path
) -> None:
    scene = _simulate(
        room, tmp_path, "--schedule", "12,13", "--dead-beacon", "13", "--dropout", "0.1"
    )
    assert scene["robot"]["schedule"] == [12, 13, 0, 0, 0, 0, 0, 0]
    assert scene["temperature_c"] == pytest.approx(SimConfig().temperature_cC / 100)
    assert scene["events"] == [{"t": 0.0, "beacon": 13, "action": "off"}]
    assert scene["noise"]["dropout"] == pytest.approx(0.1)


def test_that_what_a_scene_cannot_carry_is_named() -> None:
    config = SimConfig(ranges=SimRangeNoise(nlos_prob=0.1, outlier_prob=0.05))
    notes = scene_notes(config)
    assert any("--nlos-prob" in note for note in notes)
    assert any("--outlier-prob" in note for note in notes)
    assert scene_notes(SimConfig()) == []
