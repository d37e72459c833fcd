"""Command-line options for choosing a range source, shared by ``localize`` and ``record``.

add_source_arguments(parser)                 # --port/--baud, --can-*, --replay/--realtime
source = open_source_from_args(args, known_beacon_ids=deployment.beacon_ids(),
                               record=args.record)
"""

from __future__ import annotations

import argparse
from collections.abc import Collection

from beaconnav.ingest import open_source
from beaconnav.ingest.source import RangeSource
from beaconnav.limits import MAX_BAUD, MAX_CAN_ID, MAX_DIGITS, int_in
from beaconnav.protocol.constants import LINK_HOST_BAUD

#: --baud: what pyserial and the kernel can mean by a baud rate.
baud_rate = int_in(1, MAX_BAUD)


def can_id(text: str) -> int:
    """A CAN identifier, decimal or 0x-hex: 0..2^29-1 (extended ids included)."""
    try:
        if len(text.strip()) > MAX_DIGITS:
            raise ValueError(text)
        value = int(text, 0)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text[:20]} is not a CAN id (e.g. 0x180)") from None
    if not 0 <= value <= MAX_CAN_ID:
        raise argparse.ArgumentTypeError(f"{text} is outside the CAN ids 0..0x{MAX_CAN_ID:X}")
    return value


def add_source_arguments(
    parser: argparse.ArgumentParser, replay: bool = True
) -> argparse._ArgumentGroup:
    """The source options; returns their group, for a command's own further sources."""
    group = parser.add_argument_group("range source (exactly one)")
    group.add_argument("--port", help="serial port or pyserial URL (/dev/ttyACM0, COM3, loop://)")
    group.add_argument(
        "--baud",
        type=baud_rate,
        default=LINK_HOST_BAUD,
        help=f"serial baud rate (default {LINK_HOST_BAUD})",
    )
    group.add_argument("--can-interface", help="python-can interface (socketcan, slcan, pcan, ...)")
    group.add_argument("--can-channel", help="python-can channel (can0, /dev/ttyACM1, ...)")
    group.add_argument("--can-base-id", type=can_id, default=None,
                       help="CAN base id (default: the protocol's)")  # fmt: skip
    if replay:
        group.add_argument("--replay", help="a recording or raw host-link byte file")
        group.add_argument(
            "--realtime",
            action="store_true",
            help="replay at the recorded pace instead of as fast as possible",
        )
    return group


def open_source_from_args(
    args: argparse.Namespace,
    *,
    known_beacon_ids: Collection[int] | None = None,
    record: str | None = None,
    record_append: bool = False,
) -> RangeSource:
    return open_source(
        port=args.port,
        baudrate=args.baud,
        can_interface=args.can_interface,
        can_channel=args.can_channel,
        can_base_id=args.can_base_id,
        replay=getattr(args, "replay", None),
        realtime=getattr(args, "realtime", False),
        record=record,
        record_append=record_append,
        known_beacon_ids=known_beacon_ids,
    )
