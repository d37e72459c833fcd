"""Events from a CAN bus (python-can): any interface python-can supports.

``CanSource("socketcan", "can0")``, ``CanSource("slcan", "/dev/ttyACM1", bitrate=500000)``,
``CanSource("pcan", "PCAN_USBBUS1")``; tests use ``CanSource("virtual", "test")``. Frames are
decoded by ``beaconnav.protocol.can.CanDecoder`` with a configurable base id. A bus that
fails (adapter unplugged) is shut down and reopened with exponential back-off.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable, Collection, Iterator
from typing import Any

import can

from beaconnav import interrupts
from beaconnav.errors import BeaconnavError
from beaconnav.ingest.can_frames import CanFrameStream, default_base_id
from beaconnav.ingest.recorder import (
    CAN_FLAG_ERROR,
    CAN_FLAG_EXTENDED,
    CAN_FLAG_REMOTE,
    Recorder,
    session_meta,
)
from beaconnav.ingest.source import Backoff, RangeSource, Received, SleepFunction

log = logging.getLogger(__name__)

#: How many already-queued messages one poll drains after the first.
_DRAIN_LIMIT = 64


def message_flags(message: can.Message) -> int:
    return (
        (CAN_FLAG_EXTENDED if message.is_extended_id else 0)
        | (CAN_FLAG_REMOTE if message.is_remote_frame else 0)
        | (CAN_FLAG_ERROR if message.is_error_frame else 0)
    )


class CanSource(RangeSource):
    """Protocol frames from a python-can bus; ``bus_kwargs`` go to ``can.Bus`` unchanged."""

    def __init__(
        self,
        interface: str,
        channel: str | int,
        *,
        base_id: int | None = None,
        bitrate: int | None = None,
        bus_kwargs: dict[str, Any] | None = None,
        recorder: Recorder | None = None,
        known_beacon_ids: Collection[int] | None = None,
        expected_fingerprint: int | None = None,
        backoff: Backoff | None = None,
        sleep: SleepFunction = time.sleep,
        host_clock_ns: Callable[[], int] = time.time_ns,
        bus_factory: Callable[..., Any] = can.Bus,
    ) -> None:
        super().__init__(
            known_beacon_ids=known_beacon_ids, expected_fingerprint=expected_fingerprint
        )
        self.interface = interface
        self.channel = channel
        self.base_id = default_base_id() if base_id is None else base_id
        self._bus_kwargs = dict(bus_kwargs or {})
        if bitrate is not None:
            self._bus_kwargs["bitrate"] = bitrate
        self._recorder = recorder
        self._backoff = backoff or Backoff()
        self._delays: Iterator[float] = self._backoff.delays()
        self._sleep = sleep
        self._host_clock_ns = host_clock_ns
        self._bus_factory = bus_factory
        self._stream = CanFrameStream(self.stats, self.base_id, recorder)
        try:
            self._bus: Any | None = self._open()
        except (can.CanError, OSError, ValueError, ImportError) as error:
            raise BeaconnavError(
                f"cannot open CAN interface {interface} channel {channel}: {error}"
            ) from None
        if recorder is not None:
            recorder.write_meta(
                session_meta(
                    "can", interface=interface, channel=str(channel), can_base_id=self.base_id
                )
            )

    def _open(self) -> Any:
        return self._bus_factory(interface=self.interface, channel=self.channel, **self._bus_kwargs)

    def _receive(self, timeout_s: float | None) -> list[Received] | None:
        if self._recorder is not None:
            self._recorder.maybe_sync()
        if self._bus is None and not self._reconnect():
            return []
        bus = self._bus
        assert bus is not None
        received: list[Received] = []
        try:
            with interrupts.allowed():  # the blocking wait; a signal stops us here
                message = bus.recv(timeout_s)
            drained = 0
            while message is not None:
                received.extend(
                    self._stream.feed(
                        message.arbitration_id,
                        bytes(message.data),
                        message_flags(message),
                        self._host_clock_ns(),
                    )
                )
                drained += 1
                message = bus.recv(0.0) if drained < _DRAIN_LIMIT else None
        except (can.CanError, OSError) as error:
            log.warning(
                "CAN bus %s/%s failed (%s); reconnecting", self.interface, self.channel, error
            )
            self._shutdown_bus()
            self._delays = self._backoff.delays()
        return received

    def _reconnect(self) -> bool:
        with interrupts.allowed():
            self._sleep(next(self._delays))
        try:
            self._bus = self._open()
        except (can.CanError, OSError, ValueError) as error:
            log.debug("reopening CAN bus failed: %s", error)
            return False
        self.stats.reconnects += 1
        log.warning("CAN bus %s/%s back", self.interface, self.channel)
        return True

    def _shutdown_bus(self) -> None:
        bus, self._bus = self._bus, None
        if bus is not None:
            try:
                bus.shutdown()
            except (can.CanError, OSError) as error:
                log.debug("CAN shutdown: %s", error)

    def _close(self) -> None:
        self._shutdown_bus()
        if self._recorder is not None:
            self._recorder.close()
