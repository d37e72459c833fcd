"""`beaconnav score`: RMSE, p95, per-waypoint error, error / PCRB and the plot."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from localize_helpers import square_deployment

from beaconnav.cli import main
from beaconnav.deployment import save_deployment


def _write_lines(path: Path, rows: list[object]) -> Path:
    path.write_text("".join((r if isinstance(r, str) else json.dumps(r)) + "\n" for r in rows))
    return path


@pytest.fixture
def files(tmp_path: Path) -> tuple[Path, Path]:
    truth = [{"t": 0.1 * k, "x": 1.0 + 0.02 * k, "y": 2.0, "theta_deg": 0.0} for k in range(101)]
    truth.insert(0, {"t": 0.0, "waypoint": 0})
    truth.append({"t": 10.0, "waypoint": 1, "x": 3.0, "y": 2.0})
    # Estimates 30 mm to the left of the truth, except one 130 mm off at t = 5 s.
    poses: list[object] = [
        {"t": 0.5 * k, "x": 1.0 + 0.1 * k, "y": 2.03 + (0.1 if k == 10 else 0.0)} for k in range(21)
    ]
    poses.append("this is not json")
    poses.append('{"t": 3.0, "x": NaN, "y": 1.0}')
    return _write_lines(tmp_path / "truth.jsonl", truth), _write_lines(tmp_path / "p.jsonl", poses)


def test_that_the_score_reports_rmse_p95_and_waypoint_errors(
    files: tuple[Path, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    truth, poses = files
    report = tmp_path / "score.json"
    args = ["score", "--truth", str(truth), "--poses", str(poses)]
    assert main([*args, "--json-out", str(report)]) == 0
    scores = json.loads(report.read_text())
    expected_rmse = ((20 * 0.03**2 + 0.13**2) / 21) ** 0.5
    assert scores["n_poses"] == 21
    assert scores["rmse_m"] == pytest.approx(expected_rmse)
    assert scores["max_m"] == pytest.approx(0.13)
    assert [w["error_m"] for w in scores["waypoints"]] == pytest.approx([0.03, 0.03])
    captured = capsys.readouterr()
    assert "RMSE: " in captured.out and "p95: " in captured.out
    assert "2 lines skipped" in captured.err


def test_that_json_prints_what_json_out_writes(
    files: tuple[Path, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    truth, poses = files
    report = tmp_path / "score.json"
    args = ["score", "--truth", str(truth), "--poses", str(poses)]
    assert main([*args, "--json", "--json-out", str(report)]) == 0
    assert json.loads(capsys.readouterr().out) == json.loads(report.read_text())


def test_that_a_deployment_adds_error_over_pcrb_and_a_plot(
    files: tuple[Path, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    truth, poses = files
    deployment = tmp_path / "deployment.yaml"
    save_deployment(deployment, square_deployment())
    png = tmp_path / "score.png"
    report = tmp_path / "score.json"
    status = main(
        [
            "score",
            "--truth",
            str(truth),
            "--poses",
            str(poses),
            "--deployment",
            str(deployment),
            "--png",
            str(png),
            "--json-out",
            str(report),
        ]
    )
    assert status == 0
    scores = json.loads(report.read_text())
    assert 0.0 < scores["pcrb_rms_m"] < 0.02
    assert scores["error_over_pcrb"] == pytest.approx(scores["rmse_m"] / scores["pcrb_rms_m"])
    # The spread one run of an estimator that attains the bound would have, around 1.
    low, median, high = scores["efficient_error_over_pcrb_5_50_95"]
    assert 0.0 < low < median < high and low < 1.0 < high
    out = capsys.readouterr().out
    assert "RMSE / PCRB" in out and "an estimator that attains the bound" in out
    assert png.read_bytes()[:4] == b"\x89PNG"


def test_that_poses_outside_the_truth_time_are_an_error_not_a_traceback(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    truth = _write_lines(tmp_path / "t.jsonl", [{"t": 0.0, "x": 0, "y": 0, "theta_deg": 0}])
    poses = _write_lines(tmp_path / "p.jsonl", [{"t": 50.0, "x": 0, "y": 0}])
    assert main(["score", "--truth", str(truth), "--poses", str(poses)]) == 1
    assert "beaconnav score: error:" in capsys.readouterr().err


@pytest.mark.parametrize("option", ["--json-out", "--png"])
def test_that_a_score_output_that_is_a_directory_is_one_line_not_a_traceback(
    files: tuple[Path, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str], option: str
) -> None:
    truth, poses = files
    taken = tmp_path / "taken"
    taken.mkdir()
    status = main(["score", "--truth", str(truth), "--poses", str(poses), option, str(taken)])
    assert status == 1
    error = capsys.readouterr().err.splitlines()[-1]
    assert error.startswith("beaconnav score: error: ") and "it is a directory" in error


def test_that_a_real_runs_odometry_noise_can_be_given_to_the_bound(
    files: tuple[Path, Path], tmp_path: Path
) -> None:
    truth, poses = files
    deployment = tmp_path / "deployment.yaml"
    save_deployment(deployment, square_deployment())

    def bound_m(*alpha: str) -> float:
        report = tmp_path / "score.json"
        args = ["score", "--truth", str(truth), "--poses", str(poses)]
        args += ["--deployment", str(deployment), "--schedule", "1,2", "--ping-period-s", "2"]
        assert main([*args, *alpha, "--json-out", str(report)]) == 0
        return float(json.loads(report.read_text())["pcrb_rms_m"])

    # Two beacons every 2 s: between pings the bound grows with the odometry's noise, so
    # ten times the alphas a real base was measured with must give a looser bound.
    default = bound_m()
    assert bound_m("--alpha", "0.02", "0.002", "0.01", "0.002") == pytest.approx(default)
    assert bound_m("--alpha", "0.2", "0.02", "0.1", "0.02") > 1.15 * default
