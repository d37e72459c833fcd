"""Talking *to* a board over its serial host link: send a request, wait for its ACK.

The boards take three requests (protocol/spec.yaml, host_to_robot / host_to_beacon): CONFIG and
CALIBRATION on the robot board, BEACON_CONFIG on a beacon's FTDI header. Each carries a token;
the board answers with ACK{token, result, field_index} only once it knows the outcome (applied
and, for CALIBRATION / BEACON_CONFIG, stored), and a refused request changes nothing on the
board. The board is the one judge of values (its ranges are in the firmware); this module only
checks that the values fit the wire types, and turns ``field_index`` back into the field's name.

Opening a board's USB serial port resets it (Arduino auto-reset through DTR), and its
bootloader listens for an upload first: a request sent in that time reaches the bootloader, not
the firmware. ``BoardLink.wait_until_booted`` waits for the robot's first STATUS frame, or for
``boot_wait_s`` on a beacon (which sends nothing on its own).

Over CAN (the robot_can image), :class:`CanBoardPort` is the port: a request goes out as its
serial frame cut into CAN frames on the spec's request stream id, and what the robot sends as
CAN parts (ACK, STATUS, RANGE, ...) is reassembled and handed to BoardLink as serial frames, so
BoardLink and everything above it work unchanged. Opening a CAN bus resets nothing: the robot's
next STATUS (once a second) shows it is there. Beacons have no CAN: BEACON_CONFIG goes over a
beacon's serial port only.
"""

from __future__ import annotations

import time
from collections import deque
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass
from typing import Any, Protocol

from beaconnav.errors import BeaconnavError
from beaconnav.protocol import MESSAGES, EncodeError, Frame, StreamDecoder, encode_frame
from beaconnav.protocol.can import CanDecoder, request_stream_frames

#: The requests a board answers with an ACK, and the board that takes each.
REQUEST_BOARD = {"CONFIG": "robot", "CALIBRATION": "robot", "BEACON_CONFIG": "beacon"}
#: ACK.result names (spec enum ACK_RESULT).
ACK_RESULTS = {0: "OK", 1: "BAD_LENGTH", 2: "BAD_VALUE", 3: "UNSUPPORTED"}
NO_FIELD = 255
#: Arduino auto-reset: the bootloader's wait plus the firmware's set-up, with margin.
DEFAULT_BOOT_WAIT_S = 2.5
DEFAULT_ACK_TIMEOUT_S = 2.0
#: One read's longest wait; waits for an ACK or for ranges are counted on the clock.
READ_TIMEOUT_S = 0.02
PORT_LOST_S = 1.0


class BytePort(Protocol):
    """What BoardLink needs of a port: pyserial's Serial has it."""

    timeout: float | None

    @property
    def in_waiting(self) -> int: ...

    def read(self, size: int = 1) -> bytes: ...

    def write(self, data: bytes) -> int | None: ...

    def close(self) -> None: ...


class CanBoardPort:
    """A BytePort over a python-can bus (``can.BusABC``: socketcan, slcan, pcan, ``virtual``
    in tests). Writes are whole serial frames (BoardLink writes one request at a time); reads
    return the robot's CAN messages re-framed as serial bytes."""

    def __init__(self, bus: Any, base_id: int | None = None) -> None:
        self._bus = bus
        self._decoder = CanDecoder() if base_id is None else CanDecoder(base_id=base_id)
        self.base_id = int(self._decoder.base_id)
        self._buffer = bytearray()
        self.timeout: float | None = None

    @property
    def in_waiting(self) -> int:
        self._drain(0.0)
        return len(self._buffer)

    def read(self, size: int = 1) -> bytes:
        if not self._buffer:
            self._drain(self.timeout)
        out = bytes(self._buffer[:size])
        del self._buffer[:size]
        return out

    def write(self, data: bytes) -> int:
        import can

        for arbitration_id, chunk in request_stream_frames(bytes(data), self.base_id):
            message = can.Message(arbitration_id=arbitration_id, data=chunk, is_extended_id=False)
            try:
                self._bus.send(message, timeout=PORT_LOST_S)
            except can.CanError as error:
                raise BeaconnavError(f"CAN send failed: {error}") from None
        return len(data)

    def close(self) -> None:
        self._bus.shutdown()

    def _drain(self, timeout_s: float | None) -> None:
        import can

        try:
            message = self._bus.recv(timeout_s)
            while message is not None:
                if not (
                    message.is_extended_id or message.is_remote_frame or message.is_error_frame
                ):
                    frame = self._decoder.feed(message.arbitration_id, bytes(message.data))
                    if frame is not None:
                        self._buffer += encode_frame(frame.type, frame.fields)
                message = self._bus.recv(0.0)
        except can.CanError as error:
            raise OSError(f"CAN receive failed: {error}") from None


@dataclass(frozen=True)
class Ack:
    token: int
    result: str  # ACK_RESULTS value
    field: str | None  # the refused field's name, None when the board named none

    @property
    def ok(self) -> bool:
        return self.result == "OK"

    def describe(self) -> str:
        return self.result if self.field is None else f"{self.result} (field {self.field})"


def request_fields(type_name: str, fields: Mapping[str, Any], token: int) -> dict[str, Any]:
    """The request's fields with its token, checked against the wire types; raises
    BeaconnavError naming the request and field."""
    if type_name not in REQUEST_BOARD:
        raise BeaconnavError(
            f"{type_name} is not a request a board takes (one of {', '.join(REQUEST_BOARD)})"
        )
    complete = {"token": token, **fields}
    try:
        encode_frame(type_name, complete)
    except EncodeError as error:
        raise BeaconnavError(str(error)) from None
    return complete


def field_name(type_name: str, index: int) -> str | None:
    if index == NO_FIELD:
        return None
    names = MESSAGES[type_name].field_names
    return names[index] if 0 <= index < len(names) else f"#{index}"


class BoardLink:
    """Frames in and out over one port, which it owns (``with BoardLink(port) as link``, or
    ``close()``). Frames that are not the awaited ACK are kept, in order, for ``frames()`` (a
    calibration reads the RANGE frames the robot keeps sending)."""

    def __init__(
        self,
        port: BytePort,
        *,
        clock: Callable[[], float] = time.monotonic,
        first_token: int = 1,
    ) -> None:
        self._port = port
        # Set once: pyserial reconfigures the port (tcsetattr) on every change of its timeout.
        self._port.timeout = READ_TIMEOUT_S
        self._clock = clock
        self._decoder = StreamDecoder()
        self._pending: deque[Frame] = deque()
        self._next_token = first_token & 0xFFFF
        self._read_failing_since: float | None = None

    def __enter__(self) -> BoardLink:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        self._port.close()

    def _read_frames(self) -> list[Frame]:
        data = b""
        try:
            # What has arrived, or wait (READ_TIMEOUT_S at most) for one byte, then whatever
            # came with it. One read at a time, and what each returned is kept before the next:
            # pyserial's read loops until it has `size` bytes, and an error in a later pass of
            # that loop loses the bytes of the earlier ones.
            data = bytes(self._port.read(max(1, self._port.in_waiting)))
            if data and self._port.in_waiting:
                data += bytes(self._port.read(self._port.in_waiting))
        except OSError as error:  # pyserial's SerialException is one
            # A pty (and, rarely, a USB CDC port) can report data ready and then hand out none
            # (pyserial: "device reports readiness to read but returned no data"). Once is a
            # race in the tty layer; for PORT_LOST_S on end the port is gone.
            now = self._clock()
            if self._read_failing_since is None:
                self._read_failing_since = now
            if now - self._read_failing_since > PORT_LOST_S:
                raise BeaconnavError(f"serial port lost: {error}") from None
            if not data:
                time.sleep(READ_TIMEOUT_S)
        else:
            self._read_failing_since = None
        return self._decoder.feed(data) if data else []

    def _poll(self, deadline: float) -> Iterator[Frame]:
        while True:
            while self._pending:
                yield self._pending.popleft()
            left = deadline - self._clock()
            if left <= 0:
                return
            self._pending.extend(self._read_frames())

    def wait_until_booted(self, boot_wait_s: float = DEFAULT_BOOT_WAIT_S) -> Frame | None:
        """Until the first STATUS (the robot's firmware is up) or boot_wait_s; returns it."""
        deadline = self._clock() + boot_wait_s
        kept: list[Frame] = []
        for frame in self._poll(deadline):
            if frame.type == "STATUS":
                self._pending.extendleft(reversed(kept))
                return frame
            kept.append(frame)
        self._pending.extend(kept)
        return None

    def send(
        self,
        type_name: str,
        fields: Mapping[str, Any],
        timeout_s: float = DEFAULT_ACK_TIMEOUT_S,
    ) -> Ack:
        """Sends one request and waits for the ACK with its token. Raises BeaconnavError when
        none comes within timeout_s (the board did not answer: nothing is known to have
        changed)."""
        token = self._next_token
        self._next_token = (self._next_token + 1) & 0xFFFF or 1
        wire = encode_frame(type_name, request_fields(type_name, fields, token))
        self._port.write(wire)
        deadline = self._clock() + timeout_s
        others: list[Frame] = []
        for frame in self._poll(deadline):
            if frame.type == "ACK" and frame.fields["token"] == token:
                self._pending.extendleft(reversed(others))
                return Ack(
                    token=token,
                    result=ACK_RESULTS.get(frame.fields["result"], str(frame.fields["result"])),
                    field=field_name(type_name, frame.fields["field_index"]),
                )
            others.append(frame)
        self._pending.extend(others)
        raise BeaconnavError(
            f"no ACK for {type_name} (token {token}) within {timeout_s:g} s: is this the "
            f"{REQUEST_BOARD[type_name]} board, running this protocol?"
        )

    def frames(self, timeout_s: float) -> Iterator[Frame]:
        """Every frame that arrives within timeout_s (kept ones first)."""
        yield from self._poll(self._clock() + timeout_s)

    def discard_pending(self) -> None:
        """Forget frames received so far (and bytes still in the decoder's window are kept)."""
        self._pending.clear()

    @property
    def errors(self) -> int:
        return int(self._decoder.errors.total())
