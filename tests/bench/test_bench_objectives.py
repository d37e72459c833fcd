"""bench/bench_objectives.py: which commands it runs, and the results file it writes row by row.

The beaconnav commands are replaced by a fake runner that writes the files each command
would write, so these tests check the bench's own logic (per-map place arguments, one row per
objective written as soon as it is measured, failed rows kept), not placement.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path

import pytest
import yaml

from bench import bench_objectives as bench


class FakeBeaconnav:
    """Stands in for ``beaconnav ARGV`` child processes; records every call."""

    def __init__(self, out: Path, fail_place_of: str | None = None) -> None:
        self.calls: list[list[str]] = []
        self.out = out
        self.fail_place_of = fail_place_of
        self.rows_seen_at_place: list[int] = []

    def __call__(self, argv: Sequence[str]) -> bench.Usage:
        argv = list(argv)
        self.calls.append(argv)
        value = {argv[i]: argv[i + 1] for i in range(1, len(argv) - 1) if argv[i].startswith("--")}
        if argv[0] == "place":
            # How many rows the results file held when this placement started.
            text = self.out.read_text(encoding="utf-8") if self.out.exists() else ""
            self.rows_seen_at_place.append(max(0, text.count("\n| ") - 2))  # header, ---
            if self.fail_place_of and self.fail_place_of in value["--map"]:
                raise RuntimeError("beaconnav place: error: too big | really")
            gap = 0.25 if value.get("--objective") == "paper" else None
            Path(value["--out"]).write_text(yaml.safe_dump({"score": {"gap": gap}}))
            stopped = gap is None and "--time-limit" in value and "--robust" not in value
            printed = "placed 6 beacons (stopped at --time-limit 5 s: best found so far)"
            return bench.Usage(12.0, 30.0, 100.0, printed if stopped else "placed 6 beacons")
        if argv[0] == "evaluate":
            numbers = {
                "utility": 3.5,
                "class_fractions": {"0": 0.125},
                "route": {"longest_blind_m": 2.5, "worst_m": 0.071},
                "faults": {"summary": {"longest_blind_m": {"worst": 4.0}}},
            }
            Path(value["--json-out"]).write_text(json.dumps(numbers))
        if argv[0] == "score":
            Path(value["--json-out"]).write_text(json.dumps({"rmse_m": 0.0215}))
        return bench.Usage(2.0 if argv[0] == "localize" else 1.0, 3.0, 50.0)


def test_every_map_and_objective_is_one_row_written_as_it_finishes(tmp_path: Path) -> None:
    out = tmp_path / "objectives.md"
    fake = FakeBeaconnav(out)
    bench.main(["--random-maps", "2", "--runs", "1", "--out", str(out)], runner=fake)
    text = out.read_text(encoding="utf-8")
    maps = ["office", "random map 0", "random map 1"] + [label for label, *_ in bench.REAL]
    rows = [line for line in text.splitlines() if line.startswith("| ") and "---" not in line]
    assert len(rows) == 1 + len(maps) * len(bench.OBJECTIVES)  # the header + one per row
    for label in maps:
        for objective, _ in bench.OBJECTIVES:
            assert any(f"| {label} |" in r and f"| {objective} |" in r for r in rows)
    # the file held every earlier row when each placement started
    assert fake.rows_seen_at_place == list(range(len(maps) * len(bench.OBJECTIVES)))
    assert "Finished: " in text and "in progress" not in text
    paper = next(r for r in rows if "| office |" in r and "paper (exact)" in r)
    assert "| 3.50 | 12.5 % | 2.50 | 4.00 | 7.1 | 0.021 | 12 / 30 (gap 25.0 %) |" in paper
    assert "| 1 / 2 |" in paper  # simulate / localize CPU of the one run


def test_real_maps_get_their_beacons_and_the_warehouse_its_staircase_tolerance(
    tmp_path: Path,
) -> None:
    out = tmp_path / "objectives.md"
    fake = FakeBeaconnav(out)
    bench.main(["--random-maps", "0", "--runs", "0", "--out", str(out), "--only", "e"], runner=fake)
    places = [call for call in fake.calls if call[0] == "place"]
    for call in places:
        beacons = call[call.index("--beacons") + 1]
        tolerance = "--staircase-tolerance-m" in call
        assert tolerance == ("warehouse" in call[call.index("--map") + 1])
        if "examples/maps" in call[call.index("--map") + 1]:
            assert beacons == str(bench.REAL_BEACONS)
    assert not any(call[0] == "simulate" for call in fake.calls)  # --runs 0
    text = out.read_text(encoding="utf-8")
    assert "--staircase-tolerance-m 0.03" in text  # the header says so
    assert "not run" in text


def test_a_failed_placement_is_a_row_and_the_run_goes_on(tmp_path: Path) -> None:
    out = tmp_path / "objectives.md"
    fake = FakeBeaconnav(out, fail_place_of="office")
    bench.main(["--random-maps", "1", "--runs", "1", "--out", str(out), "--only", "o"], runner=fake)
    rows = [line for line in out.read_text(encoding="utf-8").splitlines() if "| office |" in line]
    assert len(rows) == len(bench.OBJECTIVES)
    assert all("failed: beaconnav place: error: too big / really" in r for r in rows)
    assert all(r.count("|") == bench.TABLE_HEADER.splitlines()[0].count("|") for r in rows)
    assert any(
        "| random map 0 |" in line and "0.021" in line
        for line in out.read_text(encoding="utf-8").splitlines()
    )


def test_route_time_limit_goes_to_the_route_runs_only(tmp_path: Path) -> None:
    out = tmp_path / "objectives.md"
    fake = FakeBeaconnav(out)
    bench.main(
        [
            "--random-maps",
            "0",
            "--runs",
            "0",
            "--out",
            str(out),
            "--only",
            "office",
            "--route-time-limit",
            "5",
        ],
        runner=fake,
    )
    limits = [call[call.index("--time-limit") + 1] for call in fake.calls if call[0] == "place"]
    assert limits == ["60", "5", "5", "5"]


def test_child_reports_the_error_line_of_a_failed_command(tmp_path: Path) -> None:
    with pytest.raises(RuntimeError, match=r"^beaconnav evaluate: error: "):
        bench.child(
            [
                "evaluate",
                "--map",
                str(tmp_path / "missing.yaml"),
                "--path",
                str(tmp_path / "missing.yaml"),
                "--deployment",
                str(tmp_path / "d.yaml"),
            ]
        )


def test_per_map_time_limits_and_rows_stopped_at_them_say_so(tmp_path: Path) -> None:
    out = tmp_path / "objectives.md"
    fake = FakeBeaconnav(out)
    bench.main(
        [
            "--random-maps",
            "1",
            "--runs",
            "0",
            "--out",
            str(out),
            "--only",
            "o",
            "--route-time-limit-on",
            "random=7",
            "--jobs",
            "2",
        ],
        runner=fake,
    )
    limits = {
        (call[call.index("--map") + 1], call[call.index("--time-limit") + 1])
        for call in fake.calls
        if call[0] == "place" and "--time-limit" in call and "paper" not in call
    }
    assert {limit for _, limit in limits} == {"7"}
    assert all("random-0" in map_file for map_file, _ in limits)
    rows = [line for line in out.read_text(encoding="utf-8").splitlines() if "| random" in line]
    # in table order although two rows ran at a time
    assert [r.split(" | ")[2] for r in rows] == [objective for objective, _ in bench.OBJECTIVES]
    stopped = [r for r in rows if "(stopped at the time limit)" in r]
    assert [r.split(" | ")[2] for r in stopped] == ["route (default, best)", "route, blind <= 3 m"]
    office = [line for line in out.read_text(encoding="utf-8").splitlines() if "| office" in line]
    assert office and not any("stopped" in r for r in office)


def test_a_time_limit_needs_a_map_word() -> None:
    with pytest.raises(SystemExit, match="WORD=SECONDS"):
        bench.time_limits(None, ["=5"])
    assert bench.time_limits(3.0, ["Willow=600"])("Willow Garage (laser SLAM)") == 600.0
    assert bench.time_limits(3.0, ["Willow=600"])("office") == 3.0


def test_make_bench_runs_it_with_a_time_limit_on_every_route_search(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from bench import run_all

    out = tmp_path / "objectives.md"
    fake = FakeBeaconnav(out)
    seen: list[list[str]] = []
    real_main = bench.main

    def main(argv: list[str]) -> None:
        seen.append(argv)
        real_main([*argv, "--out", str(out)], runner=fake)

    monkeypatch.setattr(bench, "main", main)
    run_all.run(bench)
    assert seen == [list(bench.MAKE_BENCH_ARGS)]
    places = [call for call in fake.calls if call[0] == "place"]
    assert len(places) == (3 + len(bench.REAL)) * len(bench.OBJECTIVES)  # office, 2 random
    assert all("--time-limit" in call for call in places)
