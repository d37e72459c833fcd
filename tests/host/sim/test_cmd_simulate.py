"""`beaconnav simulate` end to end: files written whole, bad input one clear line."""

from __future__ import annotations

import itertools
import json
from pathlib import Path

import pytest

from beaconnav.cli import main
from beaconnav.ingest import RangeEvent, ReplaySource
from beaconnav.protocol.constants import TIMING_MIN_CYCLE_US, TIMING_SLOT_MIN_US


def _args(room: dict[str, Path], out: Path, truth: Path, *extra: str) -> list[str]:
    return [
        "simulate",
        "--map", str(room["map"]),
        "--path", str(room["path"]),
        "--deployment", str(room["deployment"]),
        "--out", str(out),
        "--truth", str(truth),
        *extra,
    ]  # fmt: skip


def test_that_simulate_writes_a_replayable_run_and_its_truth(
    room: dict[str, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out, truth = tmp_path / "run.bin", tmp_path / "truth.jsonl"

    status = main(
        _args(
            room,
            out,
            truth,
            "--seed",
            "7",
            "--jitter-mm",
            "5",
            "--dead-beacon",
            "13",
            "--dead-beacon",
            "12",
            "--outlier-prob",
            "0.05",
        )
    )

    assert status == 0
    source = ReplaySource(out, known_beacon_ids=[11, 12, 13, 14])
    events = list(source)
    assert source.stats.errors == {}
    assert {e.beacon_id for e in events if isinstance(e, RangeEvent)} == {11, 14}
    lines = [json.loads(line) for line in truth.read_text().splitlines()]
    assert sum("waypoint" in line for line in lines) == 4
    assert "x real time" in capsys.readouterr().err


def test_that_the_same_command_twice_writes_identical_files(
    room: dict[str, Path], tmp_path: Path
) -> None:
    first = (tmp_path / "a.bin", tmp_path / "a.jsonl")
    second = (tmp_path / "b.bin", tmp_path / "b.jsonl")

    assert main(_args(room, *first, "--seed", "3", "--nlos-prob", "0.2")) == 0
    assert main(_args(room, *second, "--seed", "3", "--nlos-prob", "0.2")) == 0

    assert first[0].read_bytes() == second[0].read_bytes()
    assert first[1].read_text() == second[1].read_text()


def test_that_a_bad_deployment_is_one_line_and_no_file_is_written(
    room: dict[str, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    room["deployment"].write_text(room["deployment"].read_text().replace("id: 12", "id: 11"))
    out, truth = tmp_path / "run.bin", tmp_path / "truth.jsonl"

    status = main(_args(room, out, truth))

    err = capsys.readouterr().err.strip().splitlines()
    assert status == 1
    assert len(err) == 1
    assert err[0].startswith("beaconnav simulate: error: ")
    assert "deployment.yaml:" in err[0] and "used twice" in err[0]
    assert not out.exists() and not truth.exists()


def test_that_a_waypoint_inside_a_wall_is_named(
    room: dict[str, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    room["path"].write_text(
        room["path"].read_text().replace("{x: 5.0, y: 3.0}", "{x: 4.0, y: 3.0}")
    )

    status = main(_args(room, tmp_path / "run.bin", tmp_path / "t.jsonl"))

    err = capsys.readouterr().err
    assert status == 1
    assert "room-path.yaml" in err and "waypoint 3" in err


def test_that_an_unknown_dead_beacon_is_refused(
    room: dict[str, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    status = main(_args(room, tmp_path / "run.bin", tmp_path / "t.jsonl", "--dead-beacon", "5"))

    assert status == 1
    assert "dead beacon 5 is not in the deployment" in capsys.readouterr().err


def test_that_a_failing_truth_file_leaves_no_run_file_either(
    room: dict[str, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out, truth = tmp_path / "run.bin", tmp_path / "truth.jsonl"
    truth.mkdir()

    status = main(_args(room, out, truth))

    err = capsys.readouterr().err.strip().splitlines()
    assert status == 1
    assert err[-1].startswith("beaconnav simulate: error: ") and "truth.jsonl" in err[-1]
    assert not out.exists()
    assert [p.name for p in tmp_path.iterdir() if p.name.endswith(".tmp")] == []


def test_that_an_output_in_a_missing_directory_is_named_and_not_created(
    room: dict[str, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    status = main(_args(room, tmp_path / "typo" / "run.bin", tmp_path / "truth.jsonl"))

    assert status == 1
    assert "does not exist" in capsys.readouterr().err
    assert not (tmp_path / "typo").exists() and not (tmp_path / "truth.jsonl").exists()


@pytest.mark.parametrize(
    "extra",
    [
        ["--slot-us", "4999"],
        ["--slot-us", "65001"],
        ["--clock-start-us", "-1"],
        ["--clock-start-us", str(1 << 32)],
        ["--schedule", "11,12,13,14,15,16,17,18,19"],
        ["--schedule", "11,x"],
        ["--seed", "-1"],
        ["--speed-mps", "inf"],
    ],
)
def test_that_values_no_board_could_run_are_usage_errors(
    room: dict[str, Path], tmp_path: Path, extra: list[str]
) -> None:
    with pytest.raises(SystemExit) as stop:
        main(_args(room, tmp_path / "run.bin", tmp_path / "t.jsonl", *extra))
    assert stop.value.code == 2
    assert not (tmp_path / "run.bin").exists()


def test_that_a_short_slot_is_stretched_and_says_so(
    room: dict[str, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "run.bin"
    slot = str(TIMING_SLOT_MIN_US)
    assert main(_args(room, out, tmp_path / "t.jsonl", "--slot-us", slot)) == 0
    assert f"stretched to {TIMING_MIN_CYCLE_US} us" in capsys.readouterr().err
    pings = [e for e in ReplaySource(out) if isinstance(e, RangeEvent)]
    gaps_us = {
        round((b.t_s - a.t_s) * 1e6) % TIMING_MIN_CYCLE_US for a, b in itertools.pairwise(pings)
    }
    assert gaps_us == {0}


def test_that_more_than_8_beacons_warns_and_names_those_left_out(
    room: dict[str, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    beacons = "".join(
        f"  - {{id: {21 + i}, x: {0.5 * i}, y: 0.0, theta_deg: 90}}\n" for i in range(10)
    )
    room["deployment"].write_text(
        "format: beaconnav-deployment\nversion: 1\n"
        "model: {coverage: disc, max_range_m: 6.0}\nbeacons:\n" + beacons
    )
    out = tmp_path / "run.bin"

    assert main(_args(room, out, tmp_path / "t.jsonl")) == 0

    err = capsys.readouterr().err
    assert "warning:" in err and "leaving out 29, 30" in err and "--schedule" in err
    heard = {e.beacon_id for e in ReplaySource(out) if isinstance(e, RangeEvent)}
    assert heard and heard <= set(range(21, 29))


def test_that_a_schedule_pings_only_the_chosen_beacons(
    room: dict[str, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "run.bin"
    assert main(_args(room, out, tmp_path / "t.jsonl", "--schedule", "12,13")) == 0
    assert "warning" not in capsys.readouterr().err
    heard = {e.beacon_id for e in ReplaySource(out) if isinstance(e, RangeEvent)}
    assert heard == {12, 13}

    assert main(_args(room, out, tmp_path / "t.jsonl", "--schedule", "12,99")) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--schedule" in err and "99" in err
