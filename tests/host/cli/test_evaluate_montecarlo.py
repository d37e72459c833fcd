"""beaconnav evaluate --monte-carlo: seeded runs of the office deployment, one summary; a
scheduler that does not answer is one line, a non-zero exit and nothing written."""

from __future__ import annotations

import json
import socket
from pathlib import Path

import pytest

from beaconnav.cli import main
from beaconnav.deployment import Beacon, CoverageModel, Deployment, save_deployment

REPO = Path(__file__).resolve().parents[3]
OFFICE = str(REPO / "examples/office/office.yaml")
ROUTE = str(REPO / "examples/office/office-route.yaml")


def office_deployment(tmp_path: Path) -> str:
    spots = [
        (0.3, 0.3, 45.0),
        (4.0, 0.3, 90.0),
        (3.0, 5.5, 0.0),
        (8.0, 4.6, 90.0),
        (12.0, 8.6, 270.0),
        (13.0, 4.6, 90.0),
        (14.5, 0.3, 135.0),
        (10.0, 0.3, 90.0),
    ]
    beacons = [Beacon(id=i + 1, x=x, y=y, theta_deg=t) for i, (x, y, t) in enumerate(spots)]
    model = CoverageModel(coverage="triangle", half_angle_deg=60.0, max_range_m=6.5)
    path = tmp_path / "deployment.yaml"
    save_deployment(path, Deployment(beacons=beacons, model=model, name="test office"))
    return str(path)


def evaluate(tmp_path: Path, *extra: str) -> list[str]:
    return [
        "evaluate",
        "--map",
        OFFICE,
        "--path",
        ROUTE,
        "--deployment",
        office_deployment(tmp_path),
        "--particles",
        "200",
        *extra,
    ]


def test_two_runs_report_the_rmse_distribution_worst_run_and_blind_stretches(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "mc.json"
    assert (
        main([*evaluate(tmp_path, "--monte-carlo", "2", "--seed", "3"), "--json-out", str(out)])
        == 0
    )
    summary = json.loads(out.read_text())
    assert summary["runs"] == 2
    per_run = [run["rmse_m"] for run in summary["per_run"]]
    assert summary["rmse_m"]["max"] == max(per_run)
    assert summary["worst_run"]["rmse_m"] == max(per_run)
    assert summary["longest_blind_m"]["max"] >= summary["longest_blind_m"]["median"] > 0.0
    printed = capsys.readouterr().out
    assert "run    0" in printed and "run    1" in printed  # streamed per run


def test_a_scheduler_that_does_not_answer_writes_nothing(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        address = f"tcp://127.0.0.1:{probe.getsockname()[1]}"
    out = tmp_path / "mc.json"
    argv = evaluate(tmp_path, "--monte-carlo", "2", "--scheduler", address, "--json-out", str(out))
    assert main(argv) != 0
    error = capsys.readouterr().err.strip().splitlines()
    assert any(address in line and "did not answer" in line for line in error)
    assert "Traceback" not in "\n".join(error)
    assert not out.exists()
