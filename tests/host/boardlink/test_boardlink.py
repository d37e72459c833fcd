"""beaconnav.boardlink: a request goes out, the ACK with its token comes back, refusals name
the field; against a fake board on a socket (opened with pyserial, as the CLI opens a port)."""

from __future__ import annotations

import pytest
import serial
from fake_board import FakeBoard

from beaconnav.boardlink import BoardLink, request_fields
from beaconnav.errors import BeaconnavError
from beaconnav.protocol.constants import LINK_HOST_BAUD


def open_link(board: FakeBoard) -> BoardLink:
    return BoardLink(serial.serial_for_url(board.port, baudrate=LINK_HOST_BAUD, timeout=0.1))


def test_that_a_robot_is_seen_booting_and_a_calibration_is_acked_ok() -> None:
    with FakeBoard(kind="robot") as board, open_link(board) as link:
        status = link.wait_until_booted(2.0)
        assert status is not None and status.type == "STATUS"
        fields = {
            "offset_us": -12.5,
            "scale": 1.01,
            "min_range_mm": 100,
            "max_range_mm": 6000,
            "max_jitter_mm": 150,
            "max_speed_mm_per_s": 2000,
            "median_window": 1,
            "bandgap_mV": 1090,
        }
        ack = link.send("CALIBRATION", fields)
        assert ack.ok and ack.field is None
        assert board.offset_us == -12.5 and board.applied[-1]["bandgap_mV"] == 1090


def test_that_a_refused_field_comes_back_by_name() -> None:
    with FakeBoard(kind="beacon") as board, open_link(board) as link:
        ack = link.send("BEACON_CONFIG", {"beacon_id": 0, "latency_trim_us": 0})
        assert not ack.ok
        assert (ack.result, ack.field) == ("BAD_VALUE", "beacon_id")
        assert board.applied == []


def test_that_a_request_for_the_other_board_is_unsupported() -> None:
    with FakeBoard(kind="beacon") as board, open_link(board) as link:
        ack = link.send(
            "CALIBRATION",
            {
                "offset_us": 0,
                "scale": 1,
                "min_range_mm": 100,
                "max_range_mm": 6000,
                "max_jitter_mm": 0,
                "max_speed_mm_per_s": 0,
                "median_window": 1,
                "bandgap_mV": 1100,
            },
        )
        assert ack.result == "UNSUPPORTED"


def test_that_a_board_that_never_answers_is_a_clear_error() -> None:
    with (
        FakeBoard(kind="beacon", answer=False) as board,
        open_link(board) as link,
        pytest.raises(BeaconnavError, match="no ACK for BEACON_CONFIG"),
    ):
        link.send("BEACON_CONFIG", {"beacon_id": 3, "latency_trim_us": 0}, 0.3)


@pytest.mark.parametrize(
    ("type_name", "fields", "message"),
    [
        ("RANGE", {}, "not a request a board takes"),
        ("BEACON_CONFIG", {"beacon_id": 300, "latency_trim_us": 0}, "beacon_id: 300 outside u8"),
        ("BEACON_CONFIG", {"beacon_id": 3}, "missing fields"),
    ],
)
def test_that_values_that_do_not_fit_the_wire_are_refused_before_sending(
    type_name: str, fields: dict[str, object], message: str
) -> None:
    with pytest.raises(BeaconnavError, match=message):
        request_fields(type_name, fields, token=1)
