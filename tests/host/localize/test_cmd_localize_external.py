"""`beaconnav localize --ranges/--odometry`: external files in, poses in the files' clock."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from beaconnav.cli import main

FIXTURES = Path(__file__).parent / "fixtures"
DEPLOYMENT = FIXTURES / "external-deployment.yaml"
RANGES = FIXTURES / "external-ranges.csv"
ODOMETRY = FIXTURES / "external-odometry.csv"


def _truth() -> np.ndarray:
    return np.loadtxt(FIXTURES / "external-truth.csv", delimiter=",", skiprows=1)


def _run(tmp_path: Path, *extra: str) -> tuple[int, Path]:
    out = tmp_path / "poses.jsonl"
    status = main(
        [
            "localize",
            "--deployment",
            str(DEPLOYMENT),
            "--ranges",
            str(RANGES),
            "--odometry",
            str(ODOMETRY),
            "--particles",
            "2000",
            "--seed",
            "3",
            "--out",
            str(out),
            *extra,
        ]
    )
    return status, out


def _errors(out: Path) -> tuple[list[dict[str, float]], np.ndarray]:
    truth = _truth()
    poses = [json.loads(line) for line in out.read_text().splitlines()]
    times = np.array([p["t"] for p in poses])
    x = np.interp(times, truth[:, 0], truth[:, 1])
    y = np.interp(times, truth[:, 0], truth[:, 2])
    return poses, np.hypot(
        np.array([p["x"] for p in poses]) - x, [p["y"] - v for p, v in zip(poses, y, strict=True)]
    )


def test_that_a_ranges_file_in_any_order_is_tracked_in_its_own_clock(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    status, out = _run(tmp_path, "--initial-pose", "-19,-9,0")
    assert status == 0
    poses, errors = _errors(out)
    assert poses[0]["t"] >= 1000.0
    assert [p["t"] for p in poses] == sorted(p["t"] for p in poses)
    assert float(np.sqrt(np.mean(errors * errors))) < 0.06
    assert "rows out of time order, sorted by t_s" in capsys.readouterr().err


def test_that_a_negative_start_pose_parses_with_or_without_an_equals_sign(tmp_path: Path) -> None:
    for form in (["--initial-pose", "-19,-9,0"], ["--initial-pose=-19,-9,0"]):
        status, out = _run(tmp_path, *form)
        assert status == 0
        _poses, errors = _errors(out)
        assert errors[0] < 0.2


def test_that_a_global_start_finds_the_robot_from_the_file(tmp_path: Path) -> None:
    status, out = _run(tmp_path)
    assert status == 0
    poses, errors = _errors(out)
    late = errors[[p["t"] > 1005.0 for p in poses]]
    assert float(np.sqrt(np.mean(late * late))) < 0.1


def test_that_rate_hz_fills_range_gaps_with_poses(tmp_path: Path) -> None:
    # Drop every range between 1004 s and 1008 s: a 4 s gap.
    rows = RANGES.read_text().splitlines()
    kept = [rows[0]] + [r for r in rows[1:] if not 1004.0 < float(r.split(",")[0]) < 1008.0]
    gappy = tmp_path / "gappy.csv"
    gappy.write_text("\n".join(kept) + "\n")
    out = tmp_path / "poses.jsonl"
    common = ["localize", "--deployment", str(DEPLOYMENT), "--ranges", str(gappy)]
    common += ["--odometry", str(ODOMETRY), "--initial-pose=-19,-9,0", "--out", str(out)]
    assert main([*common, "--rate-hz", "5"]) == 0
    times = [json.loads(line)["t"] for line in out.read_text().splitlines()]
    in_gap = [t for t in times if 1004.0 < t < 1008.0]
    assert len(in_gap) >= 18  # 5 Hz through 4 s
    assert max(np.diff(times)) <= 0.2 + 1e-9
    assert main(common) == 0
    without = [json.loads(line)["t"] for line in out.read_text().splitlines()]
    assert not [t for t in without if 1004.0 < t < 1008.0]


def _refused_ranges(
    ranges: Path, text: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> str:
    """localize on a ranges file holding ``text``: exit 1, one error line (returned), no
    poses written."""
    ranges.write_text(text)
    out = tmp_path / "poses.jsonl"
    status = main(
        ["localize", "--deployment", str(DEPLOYMENT), "--ranges", str(ranges), "--out", str(out)]
    )
    assert status == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert not out.exists()
    return err[0]


def test_that_a_malformed_row_stops_with_one_line_and_writes_nothing(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = tmp_path / "bad.csv"
    text = "t_s,beacon_id,range_m\n1000.0,1,1.5\n1000.1,two,1.5\n"
    line = _refused_ranges(bad, text, tmp_path, capsys)
    assert f"{bad}:3: field 'beacon_id' is not a number" in line


def test_that_ranges_and_a_replay_together_are_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "poses.jsonl"
    status = main(
        [
            "localize",
            "--deployment",
            str(DEPLOYMENT),
            "--ranges",
            str(RANGES),
            "--replay",
            str(RANGES),
            "--out",
            str(out),
        ]
    )
    assert status == 1
    assert "exactly one of" in capsys.readouterr().err
    assert not out.exists()


def test_that_ranges_only_from_beacons_the_deployment_lacks_say_so_once(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    strangers = tmp_path / "strangers.csv"
    text = "t_s,beacon_id,range_m\n1000.0,41,1.5\n1000.1,42,1.5\n"
    line = _refused_ranges(strangers, text, tmp_path, capsys)
    assert f"every range is from a beacon not in {DEPLOYMENT} (ids 41, 42)" in line
    assert line.count(str(strangers)) == 1
