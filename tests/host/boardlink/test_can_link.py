"""`beaconnav configure` / `calibrate` over CAN (--can-interface/--can-channel), against a fake
robot_can board on a python-can ``virtual`` bus: requests go out as the serial frame cut into
CAN frames on the spec's request stream id, the ACK (and STATUS, RANGE) come back as the spec's
CAN parts. The firmware side of the same wire is tested in tests/firmware/test_host_link
(CanRequestTest)."""

from __future__ import annotations

import itertools
import json
import sys

import can
import pytest
from fake_board import FakeBoard
from test_cmd_configure import _Tape

from beaconnav.boardlink import CanBoardPort
from beaconnav.cli import main
from beaconnav.protocol import StreamDecoder, encode_frame
from beaconnav.protocol.can import (
    CAN_MAX_DATA,
    ID_SPAN,
    REQUEST_STREAM_OFFSET,
    CanDecoder,
    encode_can,
    encode_can_request,
)

_channels = itertools.count()
CONFIG_FIELDS = ["action=1", "temperature_override_cC=-32768", "slot_us=0", "beacon_ids=3,5"]


def channel() -> str:
    """A virtual bus of the test's own (python-can's virtual channels are process-wide)."""
    return f"beaconnav-test-{next(_channels)}"


def can_args(name: str, *more: str) -> list[str]:
    return ["--can-interface", "virtual", "--can-channel", name, *more]


def test_that_a_request_is_its_serial_frame_cut_into_can_frames_on_the_request_id() -> None:
    fields = {
        "token": 9,
        "action": 1,
        "temperature_override_cC": -32768,
        "slot_us": 0,
        "beacon_ids": [3, 5, 0, 0, 0, 0, 0, 0],
    }
    frames = encode_can_request("CONFIG", fields, base_id=0x240)
    assert {can_id for can_id, _ in frames} == {0x240 + REQUEST_STREAM_OFFSET}
    assert all(len(data) <= CAN_MAX_DATA for _, data in frames)
    assert b"".join(data for _, data in frames) == encode_frame("CONFIG", fields)
    (decoded,) = StreamDecoder().feed(b"".join(data for _, data in frames))
    assert decoded.type == "CONFIG" and decoded.fields["beacon_ids"][1] == 5
    # The request stream id is inside the span a base id must leave room for, and no CAN part
    # of a robot message uses it: a CAN recording of the bus skips the host's requests.
    assert REQUEST_STREAM_OFFSET < ID_SPAN
    assert CanDecoder(base_id=0x240).feed(*frames[0]) is None


def test_that_only_requests_to_the_robot_go_on_the_request_stream() -> None:
    with pytest.raises(ValueError, match="not a request the robot takes over CAN"):
        encode_can_request("BEACON_CONFIG", {"token": 1, "beacon_id": 3, "latency_trim_us": 0})


def test_that_the_ack_comes_back_as_its_can_part() -> None:
    ack = {"token": 0x1234, "result": 2, "field_index": 4}
    ((can_id, data),) = encode_can("ACK", ack, base_id=0x180)
    frame = CanDecoder(base_id=0x180).feed(can_id, data)
    assert frame is not None and frame.type == "ACK" and dict(frame.fields) == ack


def test_that_the_can_port_hands_boardlink_the_robots_messages_as_serial_frames() -> None:
    name = channel()
    with can.Bus(interface="virtual", channel=name) as robot:
        port = CanBoardPort(can.Bus(interface="virtual", channel=name))
        port.timeout = 0.5
        for can_id, data in encode_can("ACK", {"token": 7, "result": 0, "field_index": 255}):
            robot.send(can.Message(arbitration_id=can_id, data=data, is_extended_id=False))
        # Someone else's traffic: an extended frame and an id outside the protocol's.
        robot.send(can.Message(arbitration_id=0x180, data=b"\x01", is_extended_id=True))
        robot.send(can.Message(arbitration_id=0x7FF, data=b"\x01", is_extended_id=False))
        assert port.in_waiting > 0
        (frame,) = StreamDecoder().feed(port.read(port.in_waiting))
        assert frame.type == "ACK" and frame.fields["token"] == 7
        port.write(encode_frame("CONFIG", {"token": 1, "action": 3, "temperature_override_cC": 0,
                                           "slot_us": 0, "beacon_ids": [1] + [0] * 7}))  # fmt: skip
        received = [robot.recv(0.5) for _ in range(3)]
        assert all(m is not None and m.arbitration_id == 0x180 + REQUEST_STREAM_OFFSET
                   for m in received)  # fmt: skip
        port.close()


def test_that_configure_over_can_sends_config_and_reports_the_ack(
    capsys: pytest.CaptureFixture[str],
) -> None:
    name = channel()
    with FakeBoard(kind="robot", can_channel=name) as board:
        status = main(["configure", *can_args(name), "CONFIG", *CONFIG_FIELDS])
        out = capsys.readouterr().out
    assert status == 0
    assert json.loads(out) == {"request": "CONFIG", "token": 1, "result": "OK"}
    assert board.applied[0]["beacon_ids"] == [3, 5, 0, 0, 0, 0, 0, 0]
    assert board.can_request_frames and all(len(f) <= 8 for f in board.can_request_frames)


def test_that_a_refusal_over_can_names_the_field(capsys: pytest.CaptureFixture[str]) -> None:
    name = channel()
    fields = [
        "offset_us=0",
        "scale=3",
        "min_range_mm=100",
        "max_range_mm=6000",
        "max_jitter_mm=0",
        "max_speed_mm_per_s=0",
        "median_window=1",
        "bandgap_mV=1100",
    ]
    with FakeBoard(kind="robot", can_channel=name) as board:
        status = main(["configure", *can_args(name), "CALIBRATION", *fields])
    err = capsys.readouterr().err
    assert status == 1
    assert err.count("\n") == 1
    assert "CALIBRATION refused by the board: BAD_VALUE (field scale)" in err
    assert board.applied == []


def test_that_a_board_with_another_base_id_is_not_found(capsys: pytest.CaptureFixture[str]) -> None:
    name = channel()
    with FakeBoard(kind="robot", can_channel=name, can_base_id=0x300) as board:
        status = main(
            ["configure", *can_args(name, "--boot-wait-s", "0.5"), "CONFIG", *CONFIG_FIELDS]
        )
    err = capsys.readouterr().err
    assert status == 1 and err.count("\n") == 1
    assert "no STATUS from the robot on CAN virtual" in err
    assert board.applied == []


def test_that_the_base_id_option_reaches_a_board_with_another_base_id() -> None:
    name = channel()
    with FakeBoard(kind="robot", can_channel=name, can_base_id=0x300) as board:
        status = main(
            ["configure", *can_args(name, "--can-base-id", "0x300"), "CONFIG", *CONFIG_FIELDS]
        )
    assert status == 0 and len(board.applied) == 1


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--can-interface", "virtual", "--can-channel", "x", "--port", "loop://"],
         "give the board as --port, or as --can-interface and --can-channel"),
        ([], "give the board as --port, or as --can-interface and --can-channel"),
        (["--can-interface", "virtual"], "--can-interface and --can-channel go together"),
        (["--can-channel", "x"], "--can-interface and --can-channel go together"),
    ],
)  # fmt: skip
def test_that_the_way_to_the_board_is_checked_first(
    args: list[str], message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    status = main(["configure", *args, "CONFIG", *CONFIG_FIELDS])
    err = capsys.readouterr().err
    assert status == 1 and err.count("\n") == 1 and message in err


def test_that_beacon_config_over_can_is_refused_before_anything_is_sent(
    capsys: pytest.CaptureFixture[str],
) -> None:
    name = channel()
    with FakeBoard(kind="robot", can_channel=name) as board:
        status = main(
            ["configure", *can_args(name), "BEACON_CONFIG", "beacon_id=3", "latency_trim_us=0"]
        )
    err = capsys.readouterr().err
    assert status == 1 and err.count("\n") == 1
    assert "beacons have no CAN; use --port" in err
    assert board.can_request_frames == []


def test_that_an_unknown_can_interface_is_one_line(capsys: pytest.CaptureFixture[str]) -> None:
    status = main(
        ["configure", "--can-interface", "no-such-bus", "--can-channel", "x", "CONFIG",
         *CONFIG_FIELDS]
    )  # fmt: skip
    err = capsys.readouterr().err
    assert status == 1 and err.count("\n") == 1
    assert "cannot open CAN interface no-such-bus channel x" in err


def test_that_calibrate_over_can_recovers_the_injected_offset_and_scale(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    name = channel()
    with FakeBoard(true_offset_us=-25.0, true_scale=0.99, can_channel=name) as board:
        monkeypatch.setattr(sys, "stdin", _Tape(board, [800.0, 2400.0]))
        status = main(
            [
                "calibrate",
                *can_args(name),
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
    assert [a["type"] for a in board.applied].count("CALIBRATION") >= 2
