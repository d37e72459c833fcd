"""`beaconnav configure` / `calibrate` over CAN (--can-interface/--can-channel), against a fake
robot_can board on a python-can ``virtual`` bus: requests go out as the serial frame cut into
CAN frames on the spec's request stream id, the ACK (and STATUS, RANGE) come back as the spec's
CAN parts. The firmware side of the same wire is tested in tests/firmware/test_host_link
(CanRequestTest)."""

from __future__ import annotations

import itertools
import json
import subprocess
import sys
import threading
import time
from pathlib import Path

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
from beaconnav.protocol.constants import ANALOG_BANDGAP_MAX_mV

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


# ---- against the firmware's own host link (firmware/lib/host_link, compiled natively)

HERE = Path(__file__).parent
REPO = HERE.parents[2]


@pytest.fixture(scope="module")
def robot_can_link(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """robot_can_link.cpp with every firmware/lib module, as the native tests compile them."""
    binary = tmp_path_factory.mktemp("robot_can_link") / "robot_can_link"
    lib = REPO / "firmware" / "lib"
    includes = [f"-I{d}" for d in sorted(lib.iterdir()) if d.is_dir()]
    sources = [str(p) for p in sorted(lib.glob("*/*.cpp"))]
    subprocess.run(
        ["g++", "-std=gnu++17", "-O1", "-Wall", "-Wextra", "-Werror", "-DBN_NATIVE=1",
         *includes, f"-I{lib}", f"-I{REPO / 'hardware'}", str(HERE / "robot_can_link.cpp"),
         *sources, "-o", str(binary)],
        check=True,
        capture_output=True,
    )  # fmt: skip
    return binary


class FirmwareOnBus:
    """The firmware's host link behind a python-can virtual bus: frames on the bus go to it as
    lines, its lines go on the bus, and a tick every 0.2 s makes it send STATUS."""

    def __init__(self, binary: Path, name: str) -> None:
        self._proc = subprocess.Popen(
            [str(binary)], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, bufsize=1
        )
        self._bus = can.Bus(interface="virtual", channel=name)
        self._stop = threading.Event()
        self.received: list[tuple[int, bytes]] = []  # what the host put on the bus
        self._threads = [
            threading.Thread(target=self._to_firmware, daemon=True),
            threading.Thread(target=self._from_firmware, daemon=True),
        ]

    def __enter__(self) -> FirmwareOnBus:
        for thread in self._threads:
            thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._threads[0].join(timeout=2)
        assert self._proc.stdin is not None
        self._proc.stdin.close()
        self._proc.wait(timeout=10)
        self._threads[1].join(timeout=2)
        self._bus.shutdown()

    def _to_firmware(self) -> None:
        assert self._proc.stdin is not None
        next_tick = 0.0
        while not self._stop.is_set():
            message = self._bus.recv(0.01)
            if message is not None:
                self.received.append((message.arbitration_id, bytes(message.data)))
                self._proc.stdin.write(f"{message.arbitration_id:03x} {message.data.hex()}\n")
            if time.monotonic() >= next_tick:
                next_tick = time.monotonic() + 0.2
                self._proc.stdin.write("tick\n")

    def _from_firmware(self) -> None:
        assert self._proc.stdout is not None
        for line in self._proc.stdout:
            can_id, data = line.split()
            self._bus.send(
                can.Message(arbitration_id=int(can_id, 16), data=bytes.fromhex(data),
                            is_extended_id=False)
            )  # fmt: skip


def test_that_configure_over_can_is_acked_by_the_firmwares_host_link(
    robot_can_link: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    name = channel()
    with FirmwareOnBus(robot_can_link, name) as firmware:
        status = main(["configure", *can_args(name), "CONFIG", *CONFIG_FIELDS])
    captured = capsys.readouterr()
    assert status == 0, captured.err
    assert json.loads(captured.out) == {"request": "CONFIG", "token": 1, "result": "OK"}
    assert {can_id for can_id, _ in firmware.received} == {0x180 + REQUEST_STREAM_OFFSET}


def test_that_the_firmware_refuses_a_calibration_over_can_naming_the_field(
    robot_can_link: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # The firmware's own check (bandgap_mV above the spec's maximum), not the fake board's.
    name = channel()
    fields = [
        "offset_us=-12.5",
        "scale=1.01",
        "min_range_mm=100",
        "max_range_mm=6000",
        "max_jitter_mm=0",
        "max_speed_mm_per_s=0",
        "median_window=3",
        f"bandgap_mV={ANALOG_BANDGAP_MAX_mV + 50}",
    ]
    with FirmwareOnBus(robot_can_link, name):
        status = main(["configure", *can_args(name), "CALIBRATION", *fields])
    err = capsys.readouterr().err
    assert status == 1 and err.count("\n") == 1
    assert "CALIBRATION refused by the board: BAD_VALUE (field bandgap_mV)" in err
