"""beaconnav localize --recordings: every recording of a folder localised (one poses file each,
the same file `localize --replay` writes with the same seed); a bad recording is named on one
line, the others are still written and the exit status is 1. The same job on a LocalCluster
and on a dask-scheduler + dask-worker pair: tests/host/test_engine.py."""

from __future__ import annotations

from pathlib import Path

import pytest

from beaconnav.cli import main
from tests.host.cli.test_evaluate_montecarlo import OFFICE
from tests.host.cli.test_score_runs import recorded_folder


def localize_folder(folder: Path, deployment: str, out_dir: Path, *extra: str) -> list[str]:
    return ["localize", "--recordings", str(folder), "--deployment", deployment, "--map", OFFICE,
            "--particles", "300", "--seed", "2", "--out-dir", str(out_dir), *extra]  # fmt: skip


def recordings_with_a_bad_one(tmp_path: Path) -> tuple[Path, str]:
    """run1.bin, run2.bin (simulated office runs) and bad.bin (bytes that hold no frame)."""
    folder, deployment = recorded_folder(tmp_path, 2)
    (folder / "bad.bin").write_bytes(bytes(range(1, 200)) * 3)
    return folder, deployment


def test_a_folder_gives_each_recordings_own_poses_and_names_the_bad_one(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    folder, deployment = recordings_with_a_bad_one(tmp_path)
    out_dir = tmp_path / "poses"
    out_dir.mkdir()
    capsys.readouterr()
    assert main(localize_folder(folder, deployment, out_dir)) == 1
    printed = capsys.readouterr()
    assert "run1.bin: " in printed.out and "run2.bin: " in printed.out
    errors = printed.err.strip().splitlines()
    assert any(str(folder / "bad.bin") in line and "no poses" in line for line in errors)
    assert errors[-1] == (
        f"beaconnav localize: error: 1 of 3 recordings failed (bad.bin); the other 2 were "
        f"written to {out_dir}"
    )
    assert sorted(p.name for p in out_dir.iterdir()) == ["run1.poses.jsonl", "run2.poses.jsonl"]
    alone = tmp_path / "alone.jsonl"
    single = ["localize", "--replay", str(folder / "run2.bin"), "--deployment", deployment,
              "--map", OFFICE, "--particles", "300", "--seed", "2",
              "--out", str(alone)]  # fmt: skip
    assert main(single) == 0
    assert (out_dir / "run2.poses.jsonl").read_bytes() == alone.read_bytes()
    assert alone.stat().st_size > 0


def test_a_folder_of_good_recordings_exits_0(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    folder, deployment = recorded_folder(tmp_path, 1)
    out_dir = tmp_path / "poses"
    out_dir.mkdir()
    assert main(localize_folder(folder, deployment, out_dir)) == 0
    assert f"wrote 1 poses files to {out_dir}" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (("--out", "x.jsonl"), "--recordings localises a folder; drop --out"),
        (("--plot",), "--recordings localises a folder; drop --plot (one run)"),
    ],
)
def test_one_run_options_are_refused_with_a_folder(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], extra: tuple[str, ...], message: str
) -> None:
    (tmp_path / "runs").mkdir()
    (tmp_path / "out").mkdir()
    argv = localize_folder(tmp_path / "runs", "d.yaml", tmp_path / "out", *extra)
    assert main(argv) == 1
    assert message in capsys.readouterr().err


def test_a_missing_out_dir_and_engine_options_without_a_folder_are_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    folder, deployment = recorded_folder(tmp_path, 1)
    capsys.readouterr()
    assert main(localize_folder(folder, deployment, tmp_path / "nowhere")) == 1
    error = capsys.readouterr().err.strip()
    assert error.endswith("nowhere: not a directory (create it first)")
    assert "\n" not in error
    one = ["localize", "--replay", str(folder / "run1.bin"), "--deployment", deployment,
           "--out", str(tmp_path / "p.jsonl"), "--workers", "2"]  # fmt: skip
    assert main(one) == 1
    assert "--workers applies to --recordings DIR" in capsys.readouterr().err
    assert not (tmp_path / "p.jsonl").exists()
