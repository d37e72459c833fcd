"""`beaconnav configure`: send one CONFIG, CALIBRATION or BEACON_CONFIG to a board, wait for its
ACK, report the result.

    beaconnav configure --port /dev/ttyUSB0 BEACON_CONFIG beacon_id=3 latency_trim_us=-12
    beaconnav configure --port /dev/ttyACM0 CONFIG action=1 temperature_override_cC=-32768 \\
        slot_us=0 beacon_ids=1,2,3
    beaconnav configure --can-interface socketcan --can-channel can0 CONFIG action=1 ...

Over CAN (a robot_can board) CONFIG and CALIBRATION go out on the spec's request stream id and
the ACK comes back as ACK's CAN part (beaconnav.boardlink.CanBoardPort); BEACON_CONFIG goes to
a beacon's serial port only (beacons have no CAN).

Every field of the request is given as NAME=VALUE (the token is chosen here); an array takes
comma-separated values, padded with zeros (beacon_ids: 0 = unused slot). Exit 0 on ACK OK; 1
with one line naming the field the board refused (it then keeps what it had), or when no ACK
comes. The board checks the values; this command only checks that they fit the wire.
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

import can
import serial

from beaconnav.boardlink import (
    DEFAULT_ACK_TIMEOUT_S,
    DEFAULT_BOOT_WAIT_S,
    REQUEST_BOARD,
    BoardLink,
    BytePort,
    CanBoardPort,
    request_fields,
)
from beaconnav.cli.argtypes import finite_non_negative_float, finite_positive_float, int_in
from beaconnav.errors import BeaconnavError
from beaconnav.ingest.options import baud_rate, can_id
from beaconnav.protocol import MESSAGES
from beaconnav.protocol.constants import LINK_HOST_BAUD


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    parser = subparsers.add_parser(
        "configure",
        description=(
            "Send one request to a board over its serial port (or the robot's CAN bus) and wait "
            "for its ACK: CONFIG or CALIBRATION to the robot board, BEACON_CONFIG to a beacon "
            "(FTDI header). Fields as NAME=VALUE; the board applies the request whole or not "
            "at all."
        ),
    )
    add_port_arguments(parser)
    parser.add_argument("request", choices=sorted(REQUEST_BOARD), help="the request to send")
    parser.add_argument("fields", nargs="*", metavar="NAME=VALUE", help="every field but token")
    parser.add_argument(
        "--timeout-s",
        type=finite_positive_float,
        default=DEFAULT_ACK_TIMEOUT_S,
        help=f"how long to wait for the ACK ({DEFAULT_ACK_TIMEOUT_S:g})",
    )
    parser.set_defaults(func=run)


def add_port_arguments(parser: argparse.ArgumentParser) -> None:
    group = parser.add_argument_group("the board (--port, or --can-interface and --can-channel)")
    group.add_argument("--port", help="serial port (any pyserial URL)")
    group.add_argument(
        "--baud", type=baud_rate, default=LINK_HOST_BAUD, help=f"baud rate ({LINK_HOST_BAUD})"
    )
    group.add_argument(
        "--can-interface", help="the robot over CAN: python-can interface (socketcan, slcan, ...)"
    )
    group.add_argument("--can-channel", help="python-can channel (can0, /dev/ttyACM1, ...)")
    group.add_argument(
        "--can-bitrate",
        type=int_in(10_000, 1_000_000),
        default=None,
        help="CAN bit rate, for interfaces that set it (the board: 500000)",
    )
    group.add_argument("--can-base-id", type=can_id, default=None,
                       help="CAN base id (default: the protocol's)")  # fmt: skip
    group.add_argument(
        "--boot-wait-s",
        type=finite_non_negative_float,
        default=DEFAULT_BOOT_WAIT_S,
        help="opening a serial port resets the board: wait for its first STATUS, or this long, "
        f"before sending ({DEFAULT_BOOT_WAIT_S:g}); over CAN the robot's STATUS must come in "
        "this time",
    )


def check_board_arguments(args: argparse.Namespace, request: str | None = None) -> None:
    """Exactly one way to the board; raises BeaconnavError naming the options."""
    over_can = args.can_interface is not None or args.can_channel is not None
    if over_can == (args.port is not None):
        raise BeaconnavError("give the board as --port, or as --can-interface and --can-channel")
    if over_can and (args.can_interface is None or args.can_channel is None):
        raise BeaconnavError("--can-interface and --can-channel go together")
    if over_can and request is not None and REQUEST_BOARD[request] != "robot":
        raise BeaconnavError(
            f"{request} goes to a beacon's serial port (its FTDI header): beacons have no CAN; "
            "use --port"
        )


def _open_port(args: argparse.Namespace) -> BytePort:
    if args.port is not None:
        try:
            return serial.serial_for_url(args.port, baudrate=args.baud, timeout=0.1)
        except (serial.SerialException, OSError, ValueError) as error:
            raise BeaconnavError(f"cannot open serial port {args.port}: {error}") from None
    where = f"CAN interface {args.can_interface} channel {args.can_channel}"
    kwargs = {} if args.can_bitrate is None else {"bitrate": args.can_bitrate}
    try:
        bus = can.Bus(interface=args.can_interface, channel=args.can_channel, **kwargs)
    except (can.CanError, OSError, ValueError, ImportError) as error:
        raise BeaconnavError(f"cannot open {where}: {error}") from None
    try:
        return CanBoardPort(bus, args.can_base_id)
    except ValueError as error:  # a base id leaving no room for the protocol's ids
        bus.shutdown()
        raise BeaconnavError(str(error)) from None


def open_board(args: argparse.Namespace) -> BoardLink:
    """The board's port, opened and past its auto-reset; the caller closes it (``with``)."""
    check_board_arguments(args)
    link = BoardLink(_open_port(args))
    try:
        status = link.wait_until_booted(args.boot_wait_s)
        if status is None and args.port is None and args.boot_wait_s > 0:
            raise BeaconnavError(
                f"no STATUS from the robot on CAN {args.can_interface} {args.can_channel} "
                f"within {args.boot_wait_s:g} s: is it a robot_can image on this bus, with "
                "this base id and bit rate?"
            )
    except BaseException:
        link.close()
        raise
    return link


def _value(text: str) -> Any:
    try:
        return int(text, 0)
    except ValueError:
        return float(text)


def parse_fields(request: str, items: list[str]) -> dict[str, Any]:
    """NAME=VALUE items for one request; raises BeaconnavError naming the bad item."""
    definitions = {f.name: f for f in MESSAGES[request].fields}
    fields: dict[str, Any] = {}
    for item in items:
        name, sep, text = item.partition("=")
        if not sep or not text:
            raise BeaconnavError(f"{item!r}: give fields as NAME=VALUE")
        definition = definitions.get(name)
        if definition is None or name == "token":
            known = ", ".join(n for n in definitions if n != "token")
            raise BeaconnavError(f"{request} has no field {name!r} to set (fields: {known})")
        try:
            if definition.count > 1:
                values = [_value(part) for part in text.split(",")]
                if len(values) > definition.count:
                    raise BeaconnavError(
                        f"{name}: {len(values)} values, {request}.{name} holds {definition.count}"
                    )
                fields[name] = values + [0] * (definition.count - len(values))
            else:
                fields[name] = _value(text)
        except ValueError:
            raise BeaconnavError(f"{name}={text!r} is not a number") from None
    return fields


def print_board_logs(link: BoardLink, command: str) -> None:
    """The LOG lines the board sent so far (after a CALIBRATION: the AVCC it now computes)."""
    for frame in link.frames(0.0):
        if frame.type == "LOG":
            print(f"beaconnav {command}: board says: {frame.fields['text']}", file=sys.stderr)


def run(args: argparse.Namespace) -> int:
    check_board_arguments(args, args.request)
    fields = parse_fields(args.request, args.fields)
    request_fields(args.request, fields, token=1)  # fits the wire? refused before the port opens
    with open_board(args) as link:
        ack = link.send(args.request, fields, args.timeout_s)
        print_board_logs(link, "configure")
    if not ack.ok:
        raise BeaconnavError(
            f"{args.request} refused by the board: {ack.describe()}; the board keeps what it had"
        )
    print(json.dumps({"request": args.request, "token": ack.token, "result": ack.result}))
    print(f"beaconnav configure: {args.request} applied (ACK OK)", file=sys.stderr)
    return 0
