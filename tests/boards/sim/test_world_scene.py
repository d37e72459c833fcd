"""The one simulated world drives the firmware simulator: `beaconnav simulate --scene-out`
writes the scene (line of sight and coverage from beaconnav.geometry), beaconnav-sim runs the
real images through it. A beacon hidden behind a wall or out of coverage is never ranged; every
range the robot reports is the true flight distance of its burst."""

from __future__ import annotations

from pathlib import Path

from beaconnav.cli import main
from tests.boards.sim.simrun import SimRun, run_sim
from tests.worlds import STUB_ROOM_MAP

# Along y = 3 the stub at x = 4 hides beacon 14 at (2, 3.9) all along, and beacon 11 at (0, 0)
# until x = 4.8; beacon 11's 6 m disc ends at x = 5.2.
PATH = """\
format: beaconnav-path
version: 1
clearance_m: 0.2
waypoints:
  - {x: 4.6, y: 3.0}
  - {x: 6.4, y: 3.0}
"""
DEPLOYMENT = """\
format: beaconnav-deployment
version: 1
model: {coverage: disc, max_range_m: 6.0}
beacons:
  - {id: 11, x: 0.0, y: 0.0, theta_deg: 45}
  - {id: 12, x: 8.0, y: 0.0, theta_deg: 135}
  - {id: 13, x: 8.0, y: 3.6, theta_deg: -135}
  - {id: 14, x: 2.0, y: 3.9, theta_deg: -90}
"""
TOLERANCE_MM = 5.0


def test_that_the_firmware_ranges_what_the_world_lets_it_hear(
    sim_binary: Path, avr_out: Path, tmp_path: Path
) -> None:
    for name, text in (("map", STUB_ROOM_MAP), ("path", PATH), ("deployment", DEPLOYMENT)):
        (tmp_path / f"{name}.yaml").write_text(text)
    scene_file = tmp_path / "scene.yaml"
    args = ["simulate", "--map", str(tmp_path / "map.yaml"), "--path", str(tmp_path / "path.yaml")]
    args += ["--deployment", str(tmp_path / "deployment.yaml"), "--speed-mps", "0.8"]
    args += ["--out", str(tmp_path / "w.bin"), "--truth", str(tmp_path / "w.jsonl")]
    assert main([*args, "--jitter-mm", "0", "--scene-out", str(scene_file)]) == 0

    run = run_sim_on_file(sim_binary, avr_out, scene_file, tmp_path, 3.0)
    ranges = run.of_type("RANGE")
    ranged = {r["beacon_id"] for r in ranges}
    assert 14 not in ranged  # behind the wall stub all along
    assert {12, 13} <= ranged
    # Every burst that reached the robot is one RANGE, with the burst's true flight distance.
    for beacon_id in (11, 12, 13):
        heard = [
            line["burst"]["range_mm"]
            for line in run.truth
            if line["burst"]["beacon_id"] == beacon_id and line["burst"]["outcome"] == "direct"
        ]
        got = [r["range_mm"] for r in ranges if r["beacon_id"] == beacon_id]
        assert len(got) == len(heard), beacon_id
        assert all(abs(a - b) <= TOLERANCE_MM for a, b in zip(got, heard, strict=True))
    # Beacon 11 is heard only in between: first the stub is in the way, then the robot leaves
    # its 6 m disc.
    outcomes_11 = [
        line["burst"]["outcome"] for line in run.truth if line["burst"]["beacon_id"] == 11
    ]
    assert outcomes_11[0] == "blocked" and outcomes_11[-1] == "blocked"
    assert "direct" in outcomes_11
    outcomes_14 = {
        line["burst"]["outcome"] for line in run.truth if line["burst"]["beacon_id"] == 14
    }
    assert outcomes_14 == {"blocked"}


def run_sim_on_file(
    binary: Path, avr_out: Path, scene_file: Path, directory: Path, duration_s: float
) -> SimRun:
    import yaml

    scene = yaml.safe_load(scene_file.read_text())
    return run_sim(binary, avr_out, scene, directory, duration_s)
