"""External ranges and odometry files: both forms, any row order, strict about bad rows."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from beaconnav.errors import InputFileError
from beaconnav.ingest.external import arc_increment, odometry_form, read_odometry, read_ranges


def _write(path: Path, text: str) -> Path:
    path.write_text(text, encoding="utf-8")
    return path


def test_that_csv_and_json_lines_ranges_give_the_same_events(tmp_path: Path) -> None:
    csv_file = _write(tmp_path / "r.csv", "t_s,beacon_id,range_m\n0.5,0,2.25\n1.0,300,4.0\n")
    jsonl = _write(
        tmp_path / "r.jsonl",
        '{"t_s": 0.5, "beacon_id": 0, "range_m": 2.25}\n'
        '{"t_s": 1.0, "beacon_id": 300, "range_m": 4.0}\n',
    )
    from_csv = read_ranges(csv_file).events
    from_jsonl = read_ranges(jsonl).events
    assert [(e.t_s, e.beacon_id, e.range_m) for e in from_csv] == [(0.5, 0, 2.25), (1.0, 300, 4.0)]
    assert [(e.t_s, e.beacon_id, e.range_m) for e in from_jsonl] == [
        (e.t_s, e.beacon_id, e.range_m) for e in from_csv
    ]


def test_that_rows_out_of_order_are_sorted_and_counted(tmp_path: Path) -> None:
    path = _write(
        tmp_path / "r.csv",
        "t_s,beacon_id,range_m,sigma_m\n2.0,1,1.0,0.5\n1.0,2,1.5,\n3.0,3,2.0,0.25\n0.5,4,1,\n",
    )
    ranges = read_ranges(path)
    assert [e.t_s for e in ranges.events] == [0.5, 1.0, 2.0, 3.0]
    assert ranges.out_of_order == 2
    assert [e.sigma_m for e in ranges.events] == [None, None, 0.5, 0.25]
    assert "2 rows out of time order, sorted" in ranges.summary()


@pytest.mark.parametrize(
    ("text", "line", "field"),
    [
        ("t_s,beacon_id,range_m\n0.5,1,2.0\n0.6,1,abc\n", 3, "range_m"),
        ("t_s,beacon_id,range_m\n0.5,-1,2.0\n", 2, "beacon_id"),
        ("t_s,beacon_id,range_m\n0.5,1.5,2.0\n", 2, "beacon_id"),
        ("t_s,beacon_id,range_m\n0.5,1,-2.0\n", 2, "range_m"),
        ("t_s,beacon_id,range_m\nnan,1,2.0\n", 2, "t_s"),
        ('{"t_s": 1, "beacon_id": 2}\n', 1, "range_m"),
        ("t_s,beacon_id,range_m,sigma_m\n0.5,1,2.0,0\n", 2, "sigma_m"),
    ],
)
def test_that_a_malformed_row_names_file_line_and_field(
    tmp_path: Path, text: str, line: int, field: str
) -> None:
    path = _write(tmp_path / "bad.csv", text)
    with pytest.raises(InputFileError) as caught:
        read_ranges(path)
    assert caught.value.line == line
    assert f"'{field}'" in str(caught.value)
    assert str(path) in str(caught.value)


def test_that_a_csv_header_without_the_columns_says_what_it_has(tmp_path: Path) -> None:
    path = _write(tmp_path / "bad.csv", "time,id,r\n1,2,3\n")
    with pytest.raises(InputFileError, match="has time, id, r; expected t_s,beacon_id,range_m"):
        read_ranges(path)


def test_that_the_odometry_form_is_detected_from_the_header(tmp_path: Path) -> None:
    forms = {
        "cumulative": "t_s,x_m,y_m,theta_rad\n0,0,0,0\n",
        "robot_frame": "t_s,dx_m,dy_m,dtheta_rad\n0,0,0,0\n",
        "differential": "t_s,distance_m,dtheta_rad\n0,0,0\n",
        "legacy_jsonl": '{"t": 0, "x": 0, "y": 0, "theta": 0}\n',
    }
    for form, text in forms.items():
        assert odometry_form(_write(tmp_path / f"{form}.txt", text)) == form
    with pytest.raises(InputFileError, match="match no known form"):
        odometry_form(_write(tmp_path / "other.csv", "t,v,w\n0,0,0\n"))


def test_that_all_odometry_forms_describe_the_same_drive(tmp_path: Path) -> None:
    # A quarter circle of radius 1 m in 10 steps, starting at the origin facing +x.
    steps = 10
    turn = (math.pi / 2) / steps
    poses = [(math.sin(k * turn), 1.0 - math.cos(k * turn), k * turn) for k in range(steps + 1)]
    cumulative = "t_s,x_m,y_m,theta_rad\n" + "".join(
        f"{k * 0.1},{x!r},{y!r},{theta!r}\n" for k, (x, y, theta) in enumerate(poses)
    )
    differential = "t_s,distance_m,dtheta_rad\n" + "".join(
        f"{k * 0.1},{turn!r},{turn!r}\n" for k in range(1, steps + 1)
    )
    dx, dy, dtheta = arc_increment(turn, turn)
    robot = "t_s,dx_m,dy_m,dtheta_rad\n" + "".join(
        f"{k * 0.1},{dx!r},{dy!r},{dtheta!r}\n" for k in range(1, steps + 1)
    )
    legacy = "".join(
        json.dumps({"t": k * 0.1, "x": x, "y": y, "theta": theta}) + "\n"
        for k, (x, y, theta) in enumerate(poses)
    )
    readings = [
        read_odometry(_write(tmp_path / name, text))
        for name, text in [
            ("c.csv", cumulative),
            ("d.csv", differential),
            ("r.csv", robot),
            ("l.jsonl", legacy),
        ]
    ]
    for reading in readings:
        assert len(reading.events) == steps
        for event, expected in zip(reading.events, readings[0].events, strict=True):
            assert event.t_s == pytest.approx(expected.t_s)
            assert (event.dx_m, event.dy_m, event.dtheta_rad) == pytest.approx(
                (expected.dx_m, expected.dy_m, expected.dtheta_rad), abs=1e-12
            )


def test_that_odometry_going_back_in_time_is_an_error(tmp_path: Path) -> None:
    path = _write(tmp_path / "o.csv", "t_s,distance_m,dtheta_rad\n1,0.1,0\n0.5,0.1,0\n")
    with pytest.raises(InputFileError, match="back in time") as caught:
        read_odometry(path)
    assert caught.value.line == 3


def test_that_a_spreadsheets_byte_order_mark_does_not_hide_the_first_column(
    tmp_path: Path,
) -> None:
    plain = _write(tmp_path / "plain.csv", "t_s,beacon_id,range_m\n0.5,3,2.25\n")
    marked = tmp_path / "marked.csv"
    marked.write_bytes(b"\xef\xbb\xbf" + plain.read_bytes())
    assert read_ranges(marked).events == read_ranges(plain).events
    odometry = tmp_path / "odometry.csv"
    odometry.write_bytes(b"\xef\xbb\xbft_s,distance_m,dtheta_rad\n0.5,0.1,0\n")
    assert odometry_form(odometry) == "differential"
    assert len(read_odometry(odometry).events) == 1


def test_that_a_csv_header_naming_a_column_twice_is_an_error(tmp_path: Path) -> None:
    path = _write(tmp_path / "twice.csv", "t_s,beacon_id,range_m,range_m\n0.5,3,2.25,9\n")
    with pytest.raises(InputFileError, match="names 'range_m' twice") as caught:
        read_ranges(path)
    assert caught.value.line == 1


@pytest.mark.parametrize(
    ("bad_line", "line", "problem"),
    [
        ('{"t": 0.2, "x": NaN, "y": 0, "theta": 0}', 2, "field 'x' is nan"),
        ('{"t": 0.2, "x": 0.1, "y": 0}', 2, "field 'theta' is missing"),
        ('{"t": 0.2, "x": 0.1, "y": 0, "theta": ', 2, "not JSON"),
        ('{"t": 0.05, "x": 0.1, "y": 0, "theta": 0}', 2, "time goes back"),
    ],
)
def test_that_a_bad_line_of_the_older_odometry_form_is_an_error_as_in_every_other_form(
    tmp_path: Path, bad_line: str, line: int, problem: str
) -> None:
    text = '{"t": 0.1, "x": 0, "y": 0, "theta": 0}\n' + bad_line + "\n"
    text += '{"t": 0.3, "x": 0.2, "y": 0, "theta": 0}\n'
    path = _write(tmp_path / "odometry.jsonl", text)
    with pytest.raises(InputFileError, match=problem) as caught:
        read_odometry(path)
    assert caught.value.line == line
    assert str(path) in str(caught.value)
