"""beaconnav score --runs: every recording of a folder localised and scored against its truth,
the same numbers in-process and on a LocalCluster of two workers; a recording without its truth
is one line naming it."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from beaconnav.cli import main
from tests.host.cli.test_evaluate_montecarlo import OFFICE, ROUTE, office_deployment


def recorded_folder(tmp_path: Path, runs: int) -> tuple[Path, str]:
    folder = tmp_path / "runs"
    folder.mkdir()
    deployment = office_deployment(tmp_path)
    for seed in range(1, runs + 1):
        argv = ["simulate", "--map", OFFICE, "--path", ROUTE, "--deployment", deployment,
                "--seed", str(seed), "--out", str(folder / f"run{seed}.bin"),
                "--truth", str(folder / f"run{seed}.truth.jsonl")]  # fmt: skip
        assert main(argv) == 0
    return folder, deployment


def score_runs(folder: Path, deployment: str, out: Path, *extra: str) -> list[str]:
    return ["score", "--runs", str(folder), "--deployment", deployment, "--map", OFFICE,
            "--particles", "300", "--seed", "2", "--json-out", str(out), *extra]  # fmt: skip


def test_a_folder_of_recordings_is_scored_alike_in_process_and_on_two_workers(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    folder, deployment = recorded_folder(tmp_path, 2)
    here, there = tmp_path / "here.json", tmp_path / "there.json"
    assert main(score_runs(folder, deployment, here)) == 0
    printed = capsys.readouterr().out
    assert "run1.bin: rmse" in printed and "run2.bin: rmse" in printed
    assert "2 recordings on in this process: RMSE median" in printed
    assert main(score_runs(folder, deployment, there, "--workers", "2")) == 0
    summary = json.loads(here.read_text())
    assert summary["recordings"] == 2
    assert 0.0 < summary["rmse_m"]["median"] < 1.0  # docked start, 8 beacons: localised
    assert json.loads(there.read_text()) == summary


def test_a_recording_without_its_truth_is_named(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    folder, deployment = recorded_folder(tmp_path, 1)
    (folder / "run1.truth.jsonl").rename(folder / "elsewhere.txt")
    capsys.readouterr()  # what simulate printed
    assert main(score_runs(folder, deployment, tmp_path / "s.json")) == 1
    error = capsys.readouterr().err.strip()
    assert "run1.bin has no truth file (run1.truth.jsonl or run1.jsonl)" in error
    assert "\n" not in error
    assert not (tmp_path / "s.json").exists()
