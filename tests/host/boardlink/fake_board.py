"""A board on the far side of a TCP socket (pyserial opens ``socket://127.0.0.1:PORT`` like a
serial port), or with ``can_channel`` on a python-can ``virtual`` bus (the robot_can board:
requests on the request stream id, everything it sends as the spec's CAN parts), for the
configure / calibrate tests: it sends STATUS now
and then, answers CONFIG / CALIBRATION / BEACON_CONFIG with ACKs, and (robot) keeps sending RANGE
frames for a simulated beacon at a distance the test sets, converted as the firmware converts:
range = c * (tof - offset) * scale, with a true offset and scale of its own that a calibration
must find.

This is a test double, not a second firmware: its one value check (CALIBRATION.scale in
0.5..2.0, BEACON_CONFIG.beacon_id 1..254) exists so that the host's handling of a refusal can
be tested; the real checks are the firmware's (tests/firmware/test_host_link).
"""

from __future__ import annotations

import contextlib
import socket
import threading
import time
from dataclasses import dataclass, field

import can
import numpy as np

from beaconnav.protocol import FINGERPRINT, StreamDecoder, encode_frame
from beaconnav.protocol.can import CAN_MAX_DATA, REQUEST_STREAM_OFFSET, encode_can

SPEED_MM_PER_US = 0.3432  # 20 degC


@dataclass
class FakeBoard:
    kind: str = "robot"  # "robot" or "beacon"
    true_offset_us: float = 0.0
    true_scale: float = 1.0
    beacon_id: int = 3
    #: 50 ranges/s (the robot makes 20/s): quick tests, and a byte rate a loaded host keeps up with.
    range_period_s: float = 0.02
    #: The robot sends STATUS every second; quicker here.
    status_period_s: float = 0.2
    jitter_us: float = 0.0
    #: Every this many ranges one is a room reflection 180 mm long (0: none).
    reflection_every: int = 0
    seed: int = 1
    #: What the board runs with (CALIBRATION sets it) and the last applied requests.
    offset_us: float = 0.0
    scale: float = 1.0
    distance_mm: float | None = None
    applied: list[dict[str, object]] = field(default_factory=list)
    answer: bool = True  # False: never ACKs (a dead or foreign board)
    #: A python-can virtual channel: the board is on that CAN bus instead of a socket.
    can_channel: str | None = None
    can_base_id: int = 0x180
    #: CAN frames the board received on its request stream id (data bytes each).
    can_request_frames: list[bytes] = field(default_factory=list)

    def __post_init__(self) -> None:
        # A socket, not a pty: under load a pty here lost and mangled bytes between the two
        # threads (CRC errors, frames cut), which a test of the host's logic must not depend on.
        self._server = socket.create_server(("127.0.0.1", 0))
        self._server.setblocking(False)
        self.port = f"socket://127.0.0.1:{self._server.getsockname()[1]}"
        self._conn: socket.socket | None = None
        self._stop = threading.Event()
        self._lock = threading.Lock()
        self._rng = np.random.default_rng(self.seed)
        self._seq = 0
        self._bus: can.BusABC | None = None
        if self.can_channel is not None:
            self._bus = can.Bus(interface="virtual", channel=self.can_channel)
        self._thread = threading.Thread(
            target=self._run if self._bus is None else self._run_can, daemon=True
        )

    def __enter__(self) -> FakeBoard:
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join(timeout=2)
        if self._conn is not None:
            self._conn.close()
        self._server.close()
        if self._bus is not None:
            self._bus.shutdown()

    def place(self, distance_mm: float) -> None:
        with self._lock:
            self.distance_mm = distance_mm

    def _status(self) -> dict[str, object]:
        return {
            "uptime_ms": 1,
            "fw_version": 1,
            "reset_cause": 1,
            "flags": 2,
            "protocol_fingerprint": FINGERPRINT,
            "rx_crc_errors": 0,
            "rx_cobs_errors": 0,
            "rx_length_errors": 0,
            "rx_unknown_type": 0,
            "radio_tx_failures": 0,
            "range_timeouts": 0,
        }

    def _write(self, data: bytes) -> None:
        """Writes the whole frame, waiting while the socket is full."""
        view = memoryview(data)
        while view and self._conn is not None and not self._stop.is_set():
            try:
                view = view[self._conn.send(view) :]
            except BlockingIOError:
                time.sleep(0.001)
            except OSError:
                return  # the host closed the port

    def _send(self, frame_type: str, fields: dict[str, object]) -> None:
        """One frame to the host: serial bytes on the socket, or its CAN parts (a LOG has none:
        the robot sends LOG over serial only)."""
        if self._bus is None:
            self._write(encode_frame(frame_type, fields))
            return
        if frame_type == "LOG":
            return
        for arbitration_id, data in encode_can(frame_type, fields, base_id=self.can_base_id):
            self._bus.send(
                can.Message(arbitration_id=arbitration_id, data=data, is_extended_id=False)
            )

    def _ack(self, token: int, result: int, field_index: int = 255) -> None:
        self._send("ACK", {"token": token, "result": result, "field_index": field_index})

    def _handle(self, frame_type: str, fields: dict[str, object]) -> None:
        if not self.answer:
            return
        token = int(fields["token"])  # type: ignore[call-overload]
        wanted = "beacon" if frame_type == "BEACON_CONFIG" else "robot"
        if wanted != self.kind:
            self._ack(token, 3)
            return
        if frame_type == "CALIBRATION":
            if not 0.5 <= float(fields["scale"]) <= 2.0:  # type: ignore[arg-type]
                self._ack(token, 2, 2)
                return
            with self._lock:
                self.offset_us = float(fields["offset_us"])  # type: ignore[arg-type]
                self.scale = float(fields["scale"])  # type: ignore[arg-type]
            # As firmware/robot/main.cpp does before the ACK: the AVCC it computes with the new
            # bandgap (this board's AVCC is 5.000 V with a 1.100 V bandgap).
            avcc_mV = round(5000 * int(fields["bandgap_mV"]) / 1100)  # type: ignore[call-overload]
            text = f"AVCC, bandgap (mV): {avcc_mV} {fields['bandgap_mV']}"
            self._send("LOG", {"level": 1, "text": text})
        if frame_type == "BEACON_CONFIG" and not 1 <= int(fields["beacon_id"]) <= 254:  # type: ignore[call-overload]
            self._ack(token, 2, 1)
            return
        self.applied.append({"type": frame_type, **fields})
        self._ack(token, 0)

    def _range(self) -> dict[str, object] | None:
        with self._lock:
            if self.kind != "robot" or self.distance_mm is None:
                return None
            raw_tof_us = (
                self.distance_mm / (SPEED_MM_PER_US * self.true_scale) + self.true_offset_us
            )
            raw_tof_us += float(self._rng.normal(0.0, self.jitter_us)) if self.jitter_us else 0.0
            self._seq += 1
            if self.reflection_every and self._seq % self.reflection_every == 0:
                raw_tof_us += 180.0 / (SPEED_MM_PER_US * self.true_scale)
            tof_us = raw_tof_us - self.offset_us
            range_mm = SPEED_MM_PER_US * tof_us * self.scale
        return {
            "t_us": self._seq * 50000,
            "beacon_id": self.beacon_id,
            "seq": self._seq & 0xFFFF,
            "tof_us": tof_us,
            "range_mm": range_mm,
            "temperature_cC": 2000,
            "flags": 4,
        }

    def _tick(self, now: float, next_status: float, next_range: float) -> tuple[float, float]:
        if self.kind == "robot" and now >= next_status:
            next_status = now + self.status_period_s
            self._send("STATUS", self._status())
        if now >= next_range:
            next_range = now + self.range_period_s
            fields = self._range()
            if fields is not None:
                self._send("RANGE", fields)
        return next_status, next_range

    def _run_can(self) -> None:
        assert self._bus is not None
        decoder = StreamDecoder()
        request_id = self.can_base_id + REQUEST_STREAM_OFFSET
        next_range = next_status = time.monotonic()
        while not self._stop.is_set():
            message = self._bus.recv(0.001)
            while message is not None:
                if message.arbitration_id == request_id and len(message.data) <= CAN_MAX_DATA:
                    self.can_request_frames.append(bytes(message.data))
                    for frame in decoder.feed(bytes(message.data)):
                        self._handle(frame.type, dict(frame.fields))
                message = self._bus.recv(0.0)
            next_status, next_range = self._tick(time.monotonic(), next_status, next_range)

    def _run(self) -> None:
        decoder = StreamDecoder()
        # Like a board that the opening of its port resets: nothing is sent before the host
        # connects.
        while self._conn is None and not self._stop.is_set():
            with contextlib.suppress(BlockingIOError):
                self._conn, _ = self._server.accept()
                self._conn.setblocking(False)
            time.sleep(0.001)
        next_range = next_status = time.monotonic()
        while not self._stop.is_set():
            data = b""
            with contextlib.suppress(BlockingIOError, OSError):
                data = self._conn.recv(256) if self._conn is not None else b""
            for frame in decoder.feed(data):
                self._handle(frame.type, dict(frame.fields))
            next_status, next_range = self._tick(time.monotonic(), next_status, next_range)
            time.sleep(0.001)
