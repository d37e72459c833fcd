"""`beaconnav localize` on a small replay: one JSON line per update, close to the truth."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from localize_helpers import ring_deployment_8, world_run

from beaconnav.cli import main
from beaconnav.deployment import save_deployment
from beaconnav.protocol import encode_frame

ROUTE = [(1.0, 1.0), (3.0, 1.0), (3.0, 2.0)]


@pytest.fixture
def replay(tmp_path: Path) -> tuple[Path, Path, np.ndarray]:
    deployment = ring_deployment_8()
    run = world_run(deployment, ROUTE, seed=1)
    deployment_path = tmp_path / "deployment.yaml"
    save_deployment(deployment_path, deployment)
    wire = tmp_path / "run.bin"
    wire.write_bytes(run.wire())
    truth = np.column_stack((run.odometry_t_us / 1e6, run.true_poses))
    return deployment_path, wire, truth


def test_that_a_replay_gives_one_pose_line_per_update_near_the_truth(
    replay: tuple[Path, Path, np.ndarray], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    deployment, wire, truth = replay
    out = tmp_path / "poses.jsonl"
    status = main(
        [
            "localize",
            "--deployment",
            str(deployment),
            "--replay",
            str(wire),
            "--particles",
            "1500",
            "--seed",
            "2",
            "--out",
            str(out),
            "--plot",
        ]
    )
    assert status == 0
    lines = [json.loads(line) for line in out.read_text().splitlines()]
    assert len(lines) > 20
    assert set(lines[0]) == {"t", "x", "y", "theta_deg", "cov", "ess", "multimodal"}
    assert np.array(lines[0]["cov"]).shape == (3, 3)
    last = lines[-1]
    k = int(np.argmin(np.abs(truth[:, 0] - last["t"])))
    assert math.hypot(last["x"] - truth[k, 1], last["y"] - truth[k, 2]) < 0.05
    assert out.with_suffix(".png").read_bytes()[:4] == b"\x89PNG"
    assert "no bad input" in capsys.readouterr().err


def test_that_the_same_seed_gives_the_same_poses(
    replay: tuple[Path, Path, np.ndarray], tmp_path: Path
) -> None:
    deployment, wire, _truth = replay
    outputs = []
    for name in ("a.jsonl", "b.jsonl"):
        out = tmp_path / name
        main(
            [
                "localize",
                "--deployment",
                str(deployment),
                "--replay",
                str(wire),
                "--particles",
                "500",
                "--seed",
                "9",
                "--out",
                str(out),
            ]
        )
        outputs.append(out.read_bytes())
    assert outputs[0] == outputs[1]


def test_that_a_missing_deployment_is_one_error_line_and_no_output(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "poses.jsonl"
    status = main(
        [
            "localize",
            "--deployment",
            str(tmp_path / "nope.yaml"),
            "--replay",
            str(tmp_path / "run.bin"),
            "--out",
            str(out),
        ]
    )
    assert status == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("beaconnav localize: error:")
    assert "nope.yaml" in err[0]
    assert not out.exists()


def test_that_a_missing_replay_file_is_one_error_line_and_no_output(
    replay: tuple[Path, Path, np.ndarray], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    deployment, _wire, _truth = replay
    out = tmp_path / "poses.jsonl"
    status = main(
        [
            "localize",
            "--deployment",
            str(deployment),
            "--replay",
            str(tmp_path / "missing.bin"),
            "--out",
            str(out),
        ]
    )
    assert status == 1
    assert "missing.bin" in capsys.readouterr().err
    assert not out.exists()


def test_that_a_recording_of_the_same_bytes_reproduces_the_poses_bit_for_bit(
    replay: tuple[Path, Path, np.ndarray], tmp_path: Path
) -> None:
    from beaconnav.ingest import Recorder

    deployment, wire, _truth = replay
    data = wire.read_bytes()
    recording = tmp_path / "run.rec"
    with Recorder(recording) as recorder:
        # Arbitrary chunking, as a serial port would deliver it.
        for number, start in enumerate(range(0, len(data), 700)):
            recorder.write_host_link(data[start : start + 700], host_time_ns=number * 1_000_000)
    outputs = []
    for source, name in ((wire, "raw.jsonl"), (recording, "rec.jsonl")):
        out = tmp_path / name
        main(
            [
                "localize",
                "--deployment",
                str(deployment),
                "--replay",
                str(source),
                "--particles",
                "500",
                "--seed",
                "4",
                "--out",
                str(out),
            ]
        )
        outputs.append(out.read_bytes())
    assert outputs[0] == outputs[1]
    assert outputs[0]


def test_that_odometry_from_a_file_is_merged_with_the_ranges(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    deployment = ring_deployment_8()
    run = world_run(deployment, ROUTE, seed=3)
    deployment_path = tmp_path / "deployment.yaml"
    save_deployment(deployment_path, deployment)
    wire = tmp_path / "ranges.bin"
    # The board of a base that does not feed it odometry: everything but ODOMETRY frames.
    wire.write_bytes(
        b"".join(encode_frame(m.type, m.fields) for m in run.messages if m.type != "ODOMETRY")
    )
    odometry = tmp_path / "odometry.jsonl"
    lines = [
        json.dumps({"t": t_us / 1e6, "x": float(x), "y": float(y), "theta": float(theta)})
        for t_us, (x, y, theta) in zip(run.odometry_t_us.tolist(), run.true_poses, strict=True)
    ]
    odometry.write_text("\n".join(lines) + "\n")
    out = tmp_path / "poses.jsonl"
    status = main(
        [
            "localize",
            "--deployment",
            str(deployment_path),
            "--replay",
            str(wire),
            "--odometry",
            str(odometry),
            "--initial-pose",
            "1,1,0",
            "--particles",
            "1500",
            "--seed",
            "5",
            "--out",
            str(out),
        ]
    )
    assert status == 0
    poses = [json.loads(line) for line in out.read_text().splitlines()]
    truth = run.poses_at([p["t"] for p in poses])
    errors = [math.hypot(p["x"] - x, p["y"] - y) for p, (x, y, _) in zip(poses, truth, strict=True)]
    # From the docked start the file's odometry keeps the track within centimetres; ranges
    # alone (no odometry merged) stray by 0.17..0.44 m on this route (seeds 3..6).
    assert max(errors) < 0.03
    # The same file with one bad line: the run stops there, naming the line, and writes nothing.
    lines.insert(5, '{"t": 0.2, "x": NaN, "y": 0, "theta": 0}')
    odometry.write_text("\n".join(lines) + "\n")
    out.unlink()
    capsys.readouterr()
    status = main(
        [
            *("localize", "--deployment", str(deployment_path), "--replay", str(wire)),
            *("--odometry", str(odometry), "--initial-pose", "1,1,0", "--out", str(out)),
        ]
    )
    assert status == 1
    assert f"{odometry}:6: field 'x' is nan" in capsys.readouterr().err
    assert not out.exists()


@pytest.mark.parametrize("what", ["out", "plot"])
def test_that_an_output_that_is_a_directory_is_one_line_not_a_traceback(
    replay: tuple[Path, Path, np.ndarray],
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    what: str,
) -> None:
    deployment, wire, _ = replay
    out = tmp_path / "poses.jsonl"
    if what == "out":
        out.mkdir()
    else:
        out.with_suffix(".png").mkdir()
    argv = ["localize", "--deployment", str(deployment), "--replay", str(wire)]
    status = main([*argv, "--particles", "300", "--out", str(out), "--plot"])
    assert status == 1
    error = capsys.readouterr().err.splitlines()[-1]
    assert error.startswith("beaconnav localize: error: ") and "it is a directory" in error
