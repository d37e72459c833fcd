"""``beaconnav place`` / ``evaluate`` / ``maps`` on the bundled office, and bad input."""

from __future__ import annotations

import json
import math
import re
import shutil
from pathlib import Path

import pytest
import yaml

from beaconnav.cli import main
from beaconnav.deployment import load_deployment
from tests.worlds import OPEN_ROOM_MAP

OFFICE = Path(__file__).parents[3] / "examples" / "office"
MAP = str(OFFICE / "office.yaml")
ROUTE = str(OFFICE / "office-route.yaml")


def place(tmp_path: Path, *extra: str, out: str = "deployment.yaml") -> int:
    return main(
        [
            "place",
            "--map",
            MAP,
            "--path",
            ROUTE,
            "--out",
            str(tmp_path / out),
            "--no-progress",
            *extra,
        ]
    )


def test_that_place_then_evaluate_agree_on_the_office(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert place(tmp_path, "--beacons", "4", "--algorithm", "gh", "--seed", "3") == 0
    deployment = load_deployment(tmp_path / "deployment.yaml")
    assert len(deployment.beacons) == 4 and deployment.score is not None
    assert deployment.score["algorithm"] == "gh" and deployment.score["seed"] == 3
    assert deployment.map_file is not None
    assert (tmp_path / deployment.map_file).resolve() == Path(MAP).resolve()
    capsys.readouterr()
    status = main(
        [
            "evaluate",
            "--map",
            MAP,
            "--path",
            ROUTE,
            "--deployment",
            str(tmp_path / "deployment.yaml"),
            "--json",
            "--json-out",
            str(tmp_path / "classes.json"),
            "--png",
            str(tmp_path / "classes.png"),
        ]
    )
    assert status == 0
    report = json.loads(capsys.readouterr().out)
    assert json.loads((tmp_path / "classes.json").read_text()) == report
    assert list(report) == ["utility", "path_length_m", "class_fractions", "route", "faults"]
    assert [entry["beacon_id"] for entry in report["faults"]["single_beacon"]] == [1, 2, 3, 4]
    assert list(report["class_fractions"]) == ["0", "1", "2", "well_heard", "well_seen"]
    assert sum(report["class_fractions"].values()) == pytest.approx(1.0)
    assert report["utility"] == pytest.approx(deployment.score["utility"], rel=1e-12)
    assert report["utility"] > 0 and 20.0 < report["path_length_m"] < 30.0
    assert (tmp_path / "classes.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_that_the_exact_placement_carries_its_bound_and_beats_greedy(tmp_path: Path) -> None:
    assert (
        place(
            tmp_path,
            "--beacons",
            "3",
            "--algorithm",
            "exact",
            "--objective",
            "paper",
            out="exact.yaml",
        )
        == 0
    )
    assert place(tmp_path, "--beacons", "3", "--algorithm", "gh", out="gh.yaml") == 0
    exact = load_deployment(tmp_path / "exact.yaml").score
    greedy = load_deployment(tmp_path / "gh.yaml").score
    assert exact is not None and greedy is not None
    assert exact["gap"] == 0.0 and exact["upper_bound"] == pytest.approx(exact["utility"])
    assert exact["utility"] >= greedy["utility"] - 1e-9


def test_that_a_random_map_from_the_cli_can_be_placed_on(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["maps", "random", "--seed", "7", "--out", str(tmp_path / "r")]) == 0
    written = sorted(p.name for p in (tmp_path / "r").iterdir())
    assert written == ["candidates.yaml", "map.pgm", "map.yaml", "path.yaml"]
    status = main(
        [
            "place",
            "--map",
            str(tmp_path / "r" / "map.yaml"),
            "--path",
            str(tmp_path / "r" / "path.yaml"),
            "--candidates",
            str(tmp_path / "r" / "candidates.yaml"),
            "--beacons",
            "3",
            "--algorithm",
            "gh",
            "--out",
            str(tmp_path / "d.yaml"),
            "--no-progress",
        ]
    )
    assert status == 0
    assert (
        main(
            [
                "maps",
                "show",
                "--map",
                str(tmp_path / "r" / "map.yaml"),
                "--path",
                str(tmp_path / "r" / "path.yaml"),
                "--png",
                str(tmp_path / "m.png"),
            ]
        )
        == 0
    )
    assert (tmp_path / "m.png").exists()


def broken_inputs(tmp_path: Path, case: str) -> tuple[list[str], str]:
    """Arguments for ``place`` with one bad input, and the message expected."""
    route = ROUTE
    map_file = MAP
    extra: list[str] = ["--beacons", "3"]
    if case == "image missing":
        shutil.copy(OFFICE / "office.yaml", tmp_path / "office.yaml")
        map_file = str(tmp_path / "office.yaml")
        expected = r"office\.yaml:1: map image .*office\.pgm does not exist"
    elif case == "image mismatched":
        shutil.copy(OFFICE / "office.yaml", tmp_path / "office.yaml")
        (tmp_path / "office.pgm").write_bytes(b"P5\n2 2\n255\n\x00\x00")  # truncated
        map_file = str(tmp_path / "office.yaml")
        expected = r"office\.pgm: not a PGM/PNG image"
    elif case == "path through a wall":
        data = yaml.safe_load(Path(ROUTE).read_text())
        data["waypoints"][2] = {"x": 5.0, "y": 8.0}  # inside the wall between two offices
        (tmp_path / "route.yaml").write_text(yaml.safe_dump(data))
        route = str(tmp_path / "route.yaml")
        expected = r"route\.yaml:\d+: waypoint 2 \(5, 8\) is inside a wall"
    elif case == "path off the map":
        data = yaml.safe_load(Path(ROUTE).read_text())
        data["waypoints"][0] = {"x": -3.0, "y": 1.0}
        (tmp_path / "route.yaml").write_text(yaml.safe_dump(data))
        route = str(tmp_path / "route.yaml")
        expected = r"route\.yaml:\d+: waypoint 0 \(-3, 1\) is off the map"
    elif case == "nan coordinate":
        text = Path(ROUTE).read_text().replace("{x: 3.45, y: 3.3}", "{x: .nan, y: 3.3}")
        (tmp_path / "route.yaml").write_text(text)
        route = str(tmp_path / "route.yaml")
        expected = r"route\.yaml:\d+: field waypoints\[1\]\.x: nan is not a finite number"
    elif case == "more beacons than candidates":
        extra = ["--beacons", "57"]
        expected = r"--beacons 57 is more than the 56 candidate mounting points"
    elif case == "zero candidates":
        (tmp_path / "c.yaml").write_text("mounting_points:\n  - {x: 5.0, y: 8.0}\n")
        extra += ["--candidates", str(tmp_path / "c.yaml")]
        expected = r"c\.yaml: no candidate poses"
    else:
        raise AssertionError(case)
    return ["place", "--map", map_file, "--path", route, *extra], expected


@pytest.mark.parametrize(
    "case",
    [
        "image missing",
        "image mismatched",
        "path through a wall",
        "path off the map",
        "nan coordinate",
        "more beacons than candidates",
        "zero candidates",
    ],
)
def test_that_bad_input_gives_one_line_naming_the_file_and_writes_nothing(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], case: str
) -> None:
    arguments, expected = broken_inputs(tmp_path, case)
    out = tmp_path / "out" / "deployment.yaml"
    out.parent.mkdir()
    assert main([*arguments, "--out", str(out), "--no-progress"]) == 1
    error = capsys.readouterr().err
    assert error.count("\n") == 1 and error.startswith("beaconnav place: error: ")
    assert re.search(expected, error), error
    assert list(out.parent.iterdir()) == []


def test_that_evaluate_names_a_beacon_off_the_map(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "d.yaml").write_text(
        "format: beaconnav-deployment\nversion: 1\n"
        "model: {coverage: triangle, max_range_m: 3.0}\n"
        "beacons:\n  - {id: 1, x: 3.0, y: 4.0, theta_deg: 45}\n"
        "  - {id: 2, x: 30.0, y: 4.0, theta_deg: 45}\n"
    )
    status = main(
        [
            "evaluate",
            "--map",
            MAP,
            "--path",
            ROUTE,
            "--deployment",
            str(tmp_path / "d.yaml"),
            "--json",
        ]
    )
    captured = capsys.readouterr()
    assert status == 1 and captured.out == ""
    assert re.fullmatch(
        r"beaconnav evaluate: error: .*d\.yaml: beacon 2 \(beacons\[1\]\) at \(30, 4\) is off "
        r"the map .*\n",
        captured.err,
    )


def test_that_evaluate_writes_no_picture_when_the_deployment_is_missing(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    status = main(
        [
            "evaluate",
            "--map",
            MAP,
            "--path",
            ROUTE,
            "--deployment",
            str(tmp_path / "none.yaml"),
            "--png",
            str(tmp_path / "x.png"),
        ]
    )
    assert status == 1 and "none.yaml: deployment file does not exist" in capsys.readouterr().err
    assert not (tmp_path / "x.png").exists()


def test_that_an_unwritable_output_is_one_line_not_a_traceback(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "taken").write_text("a file, not a directory")
    assert main(["maps", "random", "--seed", "1", "--out", str(tmp_path / "taken")]) == 1
    error = capsys.readouterr().err
    assert error.count("\n") == 1 and "taken: cannot write" in error


def test_that_maps_convert_writes_a_plain_floor_plan_that_reads_back(tmp_path: Path) -> None:
    assert (
        main(
            [
                "maps",
                "convert",
                "--map",
                MAP,
                "--out",
                str(tmp_path / "plain.yaml"),
                "--format",
                "plain",
            ]
        )
        == 0
    )
    from beaconnav.maps.mapio import load_map

    plain = load_map(tmp_path / "plain.yaml")
    assert plain.free_polygons is not None
    assert plain.free_area.area == pytest.approx(load_map(MAP).free.sum() * 0.05**2)


def test_that_placing_more_beacons_than_a_board_schedules_warns_in_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # The time limit only keeps the test short; the warning is what is checked.
    assert place(tmp_path, "--beacons", "9", "--algorithm", "gh", "--time-limit", "0.5") == 0
    warnings = [line for line in capsys.readouterr().err.splitlines() if "warning" in line]
    assert warnings == [
        "beaconnav place: warning: --beacons 9: a robot board pings at most 8 beacons per "
        "CONFIG schedule"
    ]
    assert len(load_deployment(tmp_path / "deployment.yaml").beacons) == 9


def test_that_the_default_objective_is_the_route_and_meets_the_blind_limit(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert place(tmp_path, "--beacons", "3", "--max-blind-m", "8", "--seed", "2") == 0
    score = load_deployment(tmp_path / "deployment.yaml").score
    assert score is not None and score["objective"] == "route"
    route = score["route"]
    assert route["longest_blind_m"] <= 8.0 and route["max_blind_m"] == 8.0
    assert 0 < route["mean_m"] <= route["worst_m"]
    assert "predicted worst error" in capsys.readouterr().out


def test_that_a_paper_algorithm_is_refused_for_the_route_objective(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    status = place(tmp_path, "--beacons", "2", "--algorithm", "gh", "--objective", "route")
    error = capsys.readouterr().err
    assert status == 1 and error.count("\n") == 1 and "--objective paper" in error
    assert not (tmp_path / "deployment.yaml").exists()


def test_that_an_impossible_blind_limit_is_proven_and_refused_by_exact(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    status = place(tmp_path, "--beacons", "1", "--algorithm", "exact", "--max-blind-m", "0.5")
    error = capsys.readouterr().err
    assert status == 1 and "no placement of 1 beacon" in error
    assert not (tmp_path / "deployment.yaml").exists()


def test_that_robust_placement_keeps_the_blind_limit_with_any_beacon_dead(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert place(tmp_path, "--beacons", "4", "--robust", "1", "--max-blind-m", "10") == 0
    capsys.readouterr()
    status = main(
        [
            "evaluate",
            "--map",
            MAP,
            "--path",
            ROUTE,
            "--deployment",
            str(tmp_path / "deployment.yaml"),
            "--json",
        ]
    )
    assert status == 0
    faults = json.loads(capsys.readouterr().out)["faults"]
    assert len(faults["single_beacon"]) == 4
    assert faults["summary"]["longest_blind_m"]["worst"] <= 10.0


def test_that_robust_needs_fewer_dead_beacons_than_beacons(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert place(tmp_path, "--beacons", "2", "--robust", "2") == 1
    assert "--robust 2" in capsys.readouterr().err


def test_that_no_two_beacons_are_closer_than_the_minimum_spacing(tmp_path: Path) -> None:
    assert place(tmp_path, "--beacons", "6", "--min-spacing-m", "1.5", "--seed", "4") == 0
    beacons = load_deployment(tmp_path / "deployment.yaml").beacons
    for i, a in enumerate(beacons):
        for b in beacons[i + 1 :]:
            assert ((a.x - b.x) ** 2 + (a.y - b.y) ** 2) ** 0.5 >= 1.5


ROOM_ROUTE = "waypoints:\n  - {x: 1.0, y: 1.0}\n  - {x: 7.0, y: 1.0}\n  - {x: 7.0, y: 4.0}\n"
ROOM_CANDIDATES = "mounting_points:\n" + "".join(
    f"  - {{x: {x}, y: {y}}}\n" for x, y in ((0.1, 0.1), (4, 0.1), (7.9, 0.1), (0.1, 4.9),
                                            (4, 4.9), (7.9, 4.9), (0.1, 2.5), (7.9, 2.5))
)  # fmt: skip


def place_in_room(tmp_path: Path, *extra: str) -> int:
    (tmp_path / "room.yaml").write_text(OPEN_ROOM_MAP)
    (tmp_path / "route.yaml").write_text(ROOM_ROUTE)
    (tmp_path / "candidates.yaml").write_text(ROOM_CANDIDATES)
    return main(
        [
            "place",
            "--map",
            str(tmp_path / "room.yaml"),
            "--path",
            str(tmp_path / "route.yaml"),
            "--candidates",
            str(tmp_path / "candidates.yaml"),
            "--coverage",
            "disc",
            "--max-range-m",
            "6",
            "--beacons",
            "3",
            "--no-progress",
            "--out",
            str(tmp_path / "placed.yaml"),
            *extra,
        ]
    )


def test_that_place_starts_from_a_lattice_and_weighs_the_flip_risk(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert place_in_room(tmp_path, "--start", "lattice", "--flip-weight-m", "0.05") == 0
    score = load_deployment(tmp_path / "placed.yaml").score
    assert score is not None and score["start"] == "lattice"
    share = score["route"]["flip_risk_share"]
    assert score["route"]["flip_weight_m"] == 0.05 and 0.0 <= share <= 1.0
    assert f"{100 * share:.1f} % of the route at flip risk" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (
            ("--flip-weight-m", "0.1", "--objective", "paper"),
            "--flip-weight-m is a term of the route",
        ),
        (("--flip-weight-m", "-1"), "--flip-weight-m must be a number >= 0"),
        (("--start", "lattice", "--objective", "paper", "--algorithm", "gh"), "--start lattice"),
        (("--start", "lattice", "--region-m", "4"), "--start lattice starts one search"),
    ],
)
def test_that_the_resilience_and_lattice_options_refuse_what_they_cannot_do(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], extra: tuple[str, ...], message: str
) -> None:
    assert place_in_room(tmp_path, *extra) == 1
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "placed.yaml").exists()


def test_that_the_one_floor_search_options_are_refused_with_a_site(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    argv = ["place", "--site", str(tmp_path / "site.yaml"), "--out", str(tmp_path / "out")]
    assert main([*argv, "--start", "lattice"]) == 1
    assert "options of one floor's search, not of --site" in capsys.readouterr().err


def test_that_place_with_regions_keeps_the_minimum_spacing(tmp_path: Path) -> None:
    floor = Path(__file__).parents[3] / "examples" / "floor"

    def closest_m(spacing: str) -> float:
        out = tmp_path / f"d{spacing}.yaml"
        argv = ["place", "--map", str(floor / "floor.yaml"), "--path",
                str(floor / "floor-route.yaml"), "--beacons", "6", "--region-m", "20",
                "--algorithm", "best", "--bound-time", "5", "--sample-spacing-m", "0.5",
                "--seed", "0", "--min-spacing-m", spacing, "--no-progress",
                "--out", str(out)]  # fmt: skip
        assert main(argv) == 0
        xy = [(b.x, b.y) for b in load_deployment(out).beacons]
        return min(math.dist(a, b) for i, a in enumerate(xy) for b in xy[i + 1 :])

    assert closest_m("0") < 0.3  # the stitched regions put two beacons closer: teeth
    assert closest_m("0.3") >= 0.3
    assert closest_m("4") >= 4.0


@pytest.mark.parametrize("compiled", [True, False])
def test_that_place_warns_once_when_the_route_search_runs_without_numba(
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
    compiled: bool,
) -> None:
    from beaconnav.placement.search import route

    monkeypatch.setattr(route, "COMPILED", compiled)
    assert place(tmp_path, "--beacons", "2", "--seed", "1") == 0
    warnings = [line for line in capsys.readouterr().err.splitlines() if "numba" in line]
    assert len(warnings) == (0 if compiled else 1)
    if warnings:
        assert warnings[0].startswith("beaconnav place: warning: numba is not installed")
