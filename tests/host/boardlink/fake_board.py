"""A board on the far side of a TCP socket (pyserial opens ``socket://127.0.0.1:PORT`` like a
serial port), for the configure / calibrate tests: it sends STATUS now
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

import numpy as np

from beaconnav.protocol import FINGERPRINT, StreamDecoder, encode_frame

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
    seed: int = 1
    #: What the board runs with (CALIBRATION sets it) and the last applied requests.
    offset_us: float = 0.0
    scale: float = 1.0
    distance_mm: float | None = None
    applied: list[dict[str, object]] = field(default_factory=list)
    answer: bool = True  # False: never ACKs (a dead or foreign board)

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
        self._thread = threading.Thread(target=self._run, daemon=True)

    def __enter__(self) -> FakeBoard:
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join(timeout=2)
        if self._conn is not None:
            self._conn.close()
        self._server.close()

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

    def _ack(self, token: int, result: int, field_index: int = 255) -> None:
        ack = {"token": token, "result": result, "field_index": field_index}
        self._write(encode_frame("ACK", ack))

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
            self._write(encode_frame("LOG", {"level": 1, "text": text}))
        if frame_type == "BEACON_CONFIG" and not 1 <= int(fields["beacon_id"]) <= 254:  # type: ignore[call-overload]
            self._ack(token, 2, 1)
            return
        self.applied.append({"type": frame_type, **fields})
        self._ack(token, 0)

    def _range(self) -> bytes | None:
        with self._lock:
            if self.kind != "robot" or self.distance_mm is None:
                return None
            raw_tof_us = (
                self.distance_mm / (SPEED_MM_PER_US * self.true_scale) + self.true_offset_us
            )
            raw_tof_us += float(self._rng.normal(0.0, self.jitter_us)) if self.jitter_us else 0.0
            tof_us = raw_tof_us - self.offset_us
            range_mm = SPEED_MM_PER_US * tof_us * self.scale
        self._seq += 1
        return encode_frame(
            "RANGE",
            {
                "t_us": self._seq * 50000,
                "beacon_id": self.beacon_id,
                "seq": self._seq & 0xFFFF,
                "tof_us": tof_us,
                "range_mm": range_mm,
                "temperature_cC": 2000,
                "flags": 4,
            },
        )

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
            now = time.monotonic()
            if self.kind == "robot" and now >= next_status:
                next_status = now + self.status_period_s
                self._write(encode_frame("STATUS", self._status()))
            if now >= next_range:
                next_range = now + self.range_period_s
                wire = self._range()
                if wire is not None:
                    self._write(wire)
            time.sleep(0.001)
