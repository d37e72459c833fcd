"""`beaconnav simulate --firmware`: the world's route through the real images, read by the host
over the simulated robot's pty, then localised and scored as the demo does (`make demo-sim`
runs the office route this way)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from beaconnav.cli import main
from beaconnav.protocol import StreamDecoder
from tests.boards.sim.test_world_scene import DEPLOYMENT, PATH
from tests.worlds import STUB_ROOM_MAP

TOLERANCE_MM = 5.0


def write_inputs(directory: Path) -> list[str]:
    for name, text in (("map", STUB_ROOM_MAP), ("path", PATH), ("deployment", DEPLOYMENT)):
        (directory / f"{name}.yaml").write_text(text)
    return [
        *("--map", str(directory / "map.yaml"), "--path", str(directory / "path.yaml")),
        *("--deployment", str(directory / "deployment.yaml")),
    ]


def test_that_simulate_firmware_runs_the_route_through_the_images_and_it_localises(
    sim_binary: Path, avr_out: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    inputs = write_inputs(tmp_path)
    run, truth, odometry = tmp_path / "run.bin", tmp_path / "truth.jsonl", tmp_path / "odom.csv"
    status = main(
        [
            "simulate",
            "--firmware",
            *inputs,
            *("--speed-mps", "0.8", "--jitter-mm", "0", "--seed", "1"),
            *("--sim-binary", str(sim_binary)),
            *("--robot-elf", str(avr_out / "robot" / "robot.elf")),
            *("--beacon-elf", str(avr_out / "beacon" / "beacon.elf")),
            *("--out", str(run), "--truth", str(truth), "--odometry-out", str(odometry)),
        ]
    )
    err = capsys.readouterr().err
    assert status == 0, err
    assert "bytes the robot sent" in err
    decoder = StreamDecoder()
    frames = list(decoder.feed(run.read_bytes()))
    ranges = [f.fields for f in frames if f.type == "RANGE"]
    assert len(ranges) >= 20
    rows = [json.loads(line) for line in truth.read_text().splitlines()]
    assert rows[0]["world"]["firmware"] is True
    pings = [r for r in rows if "ping" in r]
    # Each RANGE the firmware sent is one "reported" ping of the truth, with its true range.
    reported = [p for p in pings if p["reported"] == "RANGE"]
    assert len(reported) == len(ranges)
    for ping, got in zip(reported, ranges, strict=True):
        assert ping["ping"] == got["beacon_id"]
        assert abs(ping["true_range_m"] * 1000 - got["range_mm"]) <= TOLERANCE_MM
    # Beacon 14 is behind the wall stub all along (the world's line of sight in the scene).
    assert {p["outcome"] for p in pings if p["ping"] == 14} == {"not_visible"}
    assert 14 not in {r["beacon_id"] for r in ranges}

    poses, score = tmp_path / "poses.jsonl", tmp_path / "score.json"
    status = main(
        [
            *("localize", "--deployment", str(tmp_path / "deployment.yaml")),
            *("--map", str(tmp_path / "map.yaml"), "--replay", str(run)),
            *("--odometry", str(odometry), "--initial-pose", "4.6,3.0,0", "--seed", "1"),
            *("--out", str(poses)),
        ]
    )
    assert status == 0, capsys.readouterr().err
    status = main(
        [
            *("score", "--truth", str(truth), "--poses", str(poses)),
            *("--deployment", str(tmp_path / "deployment.yaml"), "--json-out", str(score)),
        ]
    )
    assert status == 0, capsys.readouterr().err
    result = json.loads(score.read_text())
    # Measured: RMSE 0.013 m, p95 0.018 m along this 1.8 m leg (ideal ranges, the default
    # odometry noise).
    assert result["rmse_m"] < 0.10, result


@pytest.mark.parametrize(
    ("option", "target"),
    [
        ("--sim-binary", "make sim"),
        ("--robot-elf", "make firmware"),
        ("--beacon-elf", "make firmware"),
    ],
)
def test_that_simulate_firmware_without_the_simulator_or_images_says_what_builds_them(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], option: str, target: str
) -> None:
    inputs = write_inputs(tmp_path)
    others = {"--sim-binary": "beaconnav-sim", "--robot-elf": "robot", "--beacon-elf": "beacon"}
    present = []
    for other, name in others.items():
        if other != option:
            (tmp_path / name).write_text("")
            (tmp_path / name).chmod(0o755)
            present += [other, str(tmp_path / name)]
    missing = tmp_path / "missing"
    out, truth = tmp_path / "run.bin", tmp_path / "truth.jsonl"
    status = main(
        [
            *("simulate", "--firmware", *inputs, *present, option, str(missing)),
            *("--out", str(out), "--truth", str(truth)),
        ]
    )
    err = capsys.readouterr().err.strip().splitlines()
    assert status == 1
    assert len(err) == 1 and f"{missing} is missing: build it with `{target}`" in err[0], err
    assert not out.exists() and not truth.exists()


def test_that_a_dead_beacons_missing_config_ack_is_no_simulator_failure() -> None:
    from beaconnav.sim.firmware import _sim_failures

    stderr = (
        "beaconnav-sim: beacon 3: BEACON_CONFIG not acknowledged\n"
        "beaconnav-sim: beacon 4: BEACON_CONFIG refused\n"
        "beaconnav-sim: 3.300 simulated s in 6.8 wall s (0.49x), 5 boards\n"
        "  robot      radio tx 58 rx 58\n"
    )
    assert _sim_failures(stderr, {3}) == (["beacon 4: BEACON_CONFIG refused"], [])
    assert _sim_failures(stderr, {3, 4})[0] == ["beacon 4: BEACON_CONFIG refused"]
    assert _sim_failures(stderr, set())[0] == [
        "beacon 3: BEACON_CONFIG not acknowledged",
        "beacon 4: BEACON_CONFIG refused",
    ]
