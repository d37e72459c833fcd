"""Events from the robot board's USB serial host link (pyserial).

Any port name ``serial.serial_for_url`` understands works: ``/dev/ttyACM0``, ``COM3``,
``loop://``, ``socket://host:port``, ``rfc2217://...``. When the port disappears (cable pulled,
pty closed) the source logs it, keeps every frame that had already arrived and tries to reopen
the port with exponential back-off until it is back (or ``give_up_after_s`` passes).
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable, Collection, Iterator
from typing import Any

import serial

from beaconnav import interrupts
from beaconnav.errors import BeaconnavError
from beaconnav.ingest.recorder import Recorder, session_meta
from beaconnav.ingest.source import (
    Backoff,
    ClockFunction,
    HostLinkStream,
    RangeSource,
    Received,
    SleepFunction,
)
from beaconnav.protocol.constants import LINK_HOST_BAUD

log = logging.getLogger(__name__)

PortOpener = Callable[..., Any]


def _open_with_pyserial(port: str, baudrate: int, timeout: float) -> Any:
    return serial.serial_for_url(port, baudrate=baudrate, timeout=timeout)


class SerialSource(RangeSource):
    """Host-link frames from a serial port.

    ``read_timeout_s`` bounds one read; ``backoff`` spaces reconnect attempts; ``sleep``,
    ``clock`` (monotonic s) and ``host_clock_ns`` (receive stamps) are injectable for tests, as
    is ``open_port(port, baudrate, timeout)``. The first open must succeed (a wrong port name is
    a user error, reported at once); later losses are retried.
    """

    def __init__(
        self,
        port: str,
        *,
        baudrate: int = LINK_HOST_BAUD,
        read_timeout_s: float = 0.1,
        recorder: Recorder | None = None,
        known_beacon_ids: Collection[int] | None = None,
        expected_fingerprint: int | None = None,
        backoff: Backoff | None = None,
        give_up_after_s: float | None = None,
        sleep: SleepFunction = time.sleep,
        clock: ClockFunction = time.monotonic,
        host_clock_ns: Callable[[], int] = time.time_ns,
        open_port: PortOpener = _open_with_pyserial,
    ) -> None:
        super().__init__(
            known_beacon_ids=known_beacon_ids, expected_fingerprint=expected_fingerprint
        )
        self.port_name = port
        self.baudrate = baudrate
        self.read_timeout_s = read_timeout_s
        self._recorder = recorder
        self._backoff = backoff or Backoff()
        self._give_up_after_s = give_up_after_s
        self._sleep = sleep
        self._clock = clock
        self._host_clock_ns = host_clock_ns
        self._open_port = open_port
        self._stream = HostLinkStream(self.stats, recorder)
        self._delays: Iterator[float] = self._backoff.delays()
        self._lost_at: float | None = None
        self._attempts = 0
        try:
            self._port: Any | None = self._open()
        except (serial.SerialException, OSError, ValueError) as error:
            raise BeaconnavError(f"cannot open serial port {port}: {error}") from None
        if recorder is not None:
            recorder.write_meta(session_meta("serial", port=port, baudrate=baudrate))

    def _open(self) -> Any:
        return self._open_port(self.port_name, self.baudrate, self.read_timeout_s)

    @property
    def connected(self) -> bool:
        return self._port is not None

    def _receive(self, timeout_s: float | None) -> list[Received] | None:
        if self._recorder is not None:
            self._recorder.maybe_sync()
        if self._port is None and not self._reconnect():
            return []
        port = self._port
        assert port is not None
        try:
            if timeout_s is not None and timeout_s != port.timeout:
                port.timeout = timeout_s
            waiting = port.in_waiting
            if waiting:  # already here: read without blocking, inside the poll's step
                data = bytes(port.read(waiting))
            else:
                with interrupts.allowed():  # wait for the first byte; a signal stops us here
                    data = bytes(port.read(1))
        except (serial.SerialException, OSError) as error:
            self._lose(error)
            return []
        return self._stream.feed(data, self._host_clock_ns()) if data else []

    def _lose(self, error: BaseException) -> None:
        log.warning("serial port %s lost (%s); reconnecting", self.port_name, error)
        self._close_port()
        self._lost_at = self._clock()
        self._attempts = 0
        self._delays = self._backoff.delays()
        # A frame cut by the loss must not be glued to the first bytes after reconnecting.
        self._stream.restart(self._host_clock_ns())

    def _reconnect(self) -> bool:
        lost_at = self._lost_at if self._lost_at is not None else self._clock()
        if self._give_up_after_s is not None and self._clock() - lost_at > self._give_up_after_s:
            raise BeaconnavError(
                f"serial port {self.port_name} has been gone for more than "
                f"{self._give_up_after_s:g} s; giving up"
            )
        with interrupts.allowed():
            self._sleep(next(self._delays))
        self._attempts += 1
        try:
            self._port = self._open()
        except (serial.SerialException, OSError, ValueError) as error:
            log.debug("reopening %s failed (attempt %d): %s", self.port_name, self._attempts, error)
            return False
        self.stats.reconnects += 1
        log.warning(
            "serial port %s back after %.1f s (%d attempts)",
            self.port_name,
            self._clock() - lost_at,
            self._attempts,
        )
        self._lost_at = None
        return True

    def _close_port(self) -> None:
        port, self._port = self._port, None
        if port is not None:
            try:
                port.close()
            except (serial.SerialException, OSError) as error:
                log.debug("closing %s: %s", self.port_name, error)

    def _close(self) -> None:
        self._close_port()
        if self._recorder is not None:
            self._recorder.close()
