"""`beaconnav configure` and `beaconnav calibrate` from the command line, against a fake board
on a socket port: the result on stdout, refusals and bad input as one line and exit 1 (usage
errors: exit 2)."""

from __future__ import annotations

import json
import sys

import pytest
from fake_board import FakeBoard

from beaconnav.cli import main


def test_that_configure_sends_a_beacon_config_and_reports_ack_ok(
    capsys: pytest.CaptureFixture[str],
) -> None:
    with FakeBoard(kind="beacon") as board:
        status = main(
            [
                "configure",
                "--port",
                board.port,
                "--boot-wait-s",
                "0",
                "BEACON_CONFIG",
                "beacon_id=7",
                "latency_trim_us=-12",
            ]
        )
        out = capsys.readouterr().out
    assert status == 0
    assert json.loads(out)["result"] == "OK"
    assert board.applied == [
        {"type": "BEACON_CONFIG", "token": 1, "beacon_id": 7, "latency_trim_us": -12}
    ]


def test_that_configure_pads_an_array_field_and_waits_for_the_robot_to_boot() -> None:
    with FakeBoard(kind="robot") as board:
        status = main(
            [
                "configure",
                "--port",
                board.port,
                "CONFIG",
                "action=1",
                "temperature_override_cC=-32768",
                "slot_us=0",
                "beacon_ids=3,5",
            ]
        )
    assert status == 0
    assert board.applied[0]["beacon_ids"] == [3, 5, 0, 0, 0, 0, 0, 0]


def test_that_configure_shows_the_avcc_a_calibration_makes_the_board_compute(
    capsys: pytest.CaptureFixture[str],
) -> None:
    # What a builder reads to find the board's bandgap: the AVCC it computes with bandgap_mV.
    fields = [
        "offset_us=0",
        "scale=1",
        "min_range_mm=100",
        "max_range_mm=6000",
        "max_jitter_mm=0",
        "max_speed_mm_per_s=0",
        "median_window=1",
        "bandgap_mV=1067",
    ]
    with FakeBoard(kind="robot") as board:
        status = main(
            ["configure", "--port", board.port, "--boot-wait-s", "0", "CALIBRATION", *fields]
        )
    err = capsys.readouterr().err
    assert status == 0
    assert "board says: AVCC, bandgap (mV): 4850 1067" in err


def test_that_a_refused_request_names_the_field_and_exits_1(
    capsys: pytest.CaptureFixture[str],
) -> None:
    with FakeBoard(kind="beacon") as board:
        status = main(
            [
                "configure",
                "--port",
                board.port,
                "--boot-wait-s",
                "0",
                "BEACON_CONFIG",
                "beacon_id=0",
                "latency_trim_us=0",
            ]
        )
    err = capsys.readouterr().err
    assert status == 1
    assert err.count("\n") == 1
    assert "BEACON_CONFIG refused by the board: BAD_VALUE (field beacon_id)" in err


@pytest.mark.parametrize(
    ("fields", "message"),
    [
        (["beacon_id=3"], "missing fields ['latency_trim_us']"),
        (["beacon_id=3", "latency_trim_us=0", "colour=red"], "has no field 'colour'"),
        (["beacon_id=three", "latency_trim_us=0"], "beacon_id='three' is not a number"),
        (["beacon_id", "latency_trim_us=0"], "give fields as NAME=VALUE"),
        (["beacon_id=3", "latency_trim_us=40000"], "latency_trim_us: 40000 outside i16"),
    ],
)
def test_that_bad_fields_are_one_line_and_nothing_is_sent(
    fields: list[str], message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    with FakeBoard(kind="beacon") as board:
        status = main(
            ["configure", "--port", board.port, "--boot-wait-s", "0", "BEACON_CONFIG", *fields]
        )
    err = capsys.readouterr().err
    assert status == 1
    assert err.count("\n") == 1 and message in err
    assert board.applied == []


def test_that_an_unopenable_port_is_one_line(
    tmp_path: object, capsys: pytest.CaptureFixture[str]
) -> None:
    status = main(
        [
            "configure",
            "--port",
            "/dev/does-not-exist",
            "BEACON_CONFIG",
            "beacon_id=3",
            "latency_trim_us=0",
        ]
    )
    assert status == 1
    assert "cannot open serial port /dev/does-not-exist" in capsys.readouterr().err


class _Tape:
    """stdin for `calibrate`: each Enter puts the fake robot at the next taped distance."""

    def __init__(self, board: FakeBoard, distances_mm: list[float]) -> None:
        self._board = board
        self._steps = distances_mm + distances_mm[::-1]  # measure, then verify in reverse

    def readline(self) -> str:
        self._board.place(self._steps.pop(0))
        return "\n"


def test_that_calibrate_recovers_the_injected_offset_and_scale(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    with FakeBoard(true_offset_us=-25.0, true_scale=0.99) as board:
        monkeypatch.setattr(sys, "stdin", _Tape(board, [800.0, 2400.0]))
        status = main(
            [
                "calibrate",
                "--port",
                board.port,
                "--beacon",
                str(board.beacon_id),
                "--distances-mm",
                "800,2400",
                "--samples",
                "10",
            ]
        )
        captured = capsys.readouterr()
    assert status == 0, captured.err
    report = json.loads(captured.out)
    assert report["offset_us"] == pytest.approx(-25.0, abs=0.1)
    assert report["scale"] == pytest.approx(0.99, rel=1e-3)
    assert all(abs(e) < 1.0 for e in report["verify_error_mm"].values())


@pytest.mark.parametrize("distances", ["1000", "1000,1000", "0,500", "a,b"])
def test_that_calibrate_refuses_distances_that_cannot_fit_both_unknowns(
    distances: str, capsys: pytest.CaptureFixture[str]
) -> None:
    with pytest.raises(SystemExit) as stop:
        main(["calibrate", "--port", "loop://", "--beacon", "3", "--distances-mm", distances])
    assert stop.value.code == 2
    assert "--distances-mm" in capsys.readouterr().err
