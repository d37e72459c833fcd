"""The one interface every range source implements (python-can's ``BusABC`` is the model).

A source turns bytes from somewhere (a serial port, a CAN bus, a file, memory) into decoded,
timestamped events (``beaconnav.ingest.events``). Subclasses implement ``_receive``; the base
class converts frames to events, keeps ``stats`` and gives iteration and ``with`` support::

    with SerialSource("/dev/ttyACM0", known_beacon_ids=deployment.beacon_ids()) as source:
        for event in source:
            ...
        print(source.stats.summary())
"""

from __future__ import annotations

import logging
from abc import ABC, abstractmethod
from collections import deque
from collections.abc import Callable, Collection, Iterable, Iterator, Mapping
from dataclasses import dataclass
from types import TracebackType
from typing import TYPE_CHECKING, Any

from beaconnav import interrupts
from beaconnav.ingest.convert import DecoderErrorTracker, FrameConverter, SourceStats
from beaconnav.ingest.events import Event

if TYPE_CHECKING:
    from beaconnav.ingest.recorder import Recorder
    from beaconnav.protocol import Frame

log = logging.getLogger(__name__)

#: (frame, host receive time in seconds or None)
Received = tuple["Frame", float | None]


class RangeSource(ABC):
    """Yields decoded, timestamped events; ``close()`` releases the port / bus / file.

    ``poll(timeout_s)`` returns the events that arrived within ``timeout_s`` (possibly none);
    iterating yields events until a finite source (replay, memory) is exhausted or the
    source is closed. Live sources never end by themselves.
    """

    #: How long one step of ``__iter__`` waits for data before checking ``closed`` again.
    poll_timeout_s: float = 0.1

    def __init__(
        self,
        *,
        known_beacon_ids: Collection[int] | None = None,
        expected_fingerprint: int | None = None,
    ) -> None:
        self.stats = SourceStats()
        self._converter = FrameConverter(self.stats, known_beacon_ids, expected_fingerprint)
        self._closed = False
        self._exhausted = False

    @abstractmethod
    def _receive(self, timeout_s: float | None) -> list[Received] | None:
        """Frames that arrived within ``timeout_s`` ([] if none); None once a finite source
        has nothing more to give."""

    def _close(self) -> None:  # noqa: B027 - optional hook, most sources override it
        """Release resources; called once by ``close()``."""

    def tolerate_foreign_fingerprint(self) -> None:
        """Count a STATUS with another protocol fingerprint instead of failing (recorders)."""
        self._converter.refuse_foreign_fingerprint = False

    @property
    def closed(self) -> bool:
        return self._closed

    @property
    def exhausted(self) -> bool:
        """True once a finite source has delivered everything."""
        return self._exhausted

    def poll(self, timeout_s: float | None = None) -> list[Event]:
        if self._closed or self._exhausted:
            return []
        # Recording, decoding and counting a chunk is one step: a stopping signal waits for
        # it, so the summary printed on the way out describes every byte recorded. Sources
        # mark their blocking waits with ``interrupts.allowed()``.
        with interrupts.deferred():
            received = self._receive(timeout_s)
            if received is None:
                self._exhausted = True
                return []
            events: list[Event] = []
            for frame, host_time_s in received:
                event = self._converter.convert(frame, host_time_s)
                if event is not None:
                    events.append(event)
            return events

    def __iter__(self) -> Iterator[Event]:
        while not (self._closed or self._exhausted):
            yield from self.poll(self.poll_timeout_s)

    def close(self) -> None:
        if not self._closed:
            self._closed = True
            self._close()

    def __enter__(self) -> RangeSource:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        self.close()


class HostLinkStream:
    """Host-link bytes -> frames, with error counting and optional recording.

    Shared by the serial, replay and memory sources so that all three decode a byte stream
    the same way (which is what makes a replayed recording reproduce the live events).
    """

    def __init__(self, stats: SourceStats, recorder: Recorder | None = None) -> None:
        from beaconnav.protocol import StreamDecoder

        self._decoder_type = StreamDecoder
        self._decoder = StreamDecoder()
        self._stats = stats
        self._errors = DecoderErrorTracker(stats)
        self._recorder = recorder

    def feed(self, data: bytes, host_time_ns: int | None) -> list[Received]:
        if not data:
            return []
        if self._recorder is not None and host_time_ns is not None:
            self._recorder.write_host_link(data, host_time_ns)
        self._stats.bytes += len(data)
        frames = list(self._decoder.feed(data))
        self._errors.update(self._decoder.errors)
        host_time_s = None if host_time_ns is None else host_time_ns / 1e9
        return [(frame, host_time_s) for frame in frames]

    def finish(self) -> list[Received]:
        """End of the stream: an unfinished frame at the end is counted as an error."""
        frames = list(self._decoder.feed(b"\x00"))
        self._errors.update(self._decoder.errors)
        return [(frame, None) for frame in frames]

    def restart(self, host_time_ns: int | None) -> None:
        """Forget a partial frame (the link dropped); a recording marks the restart too."""
        if self._recorder is not None and host_time_ns is not None:
            self._recorder.write_restart(host_time_ns)
        self._decoder = self._decoder_type()
        self._errors.restart()


@dataclass(frozen=True)
class Backoff:
    """Exponential back-off between reconnect attempts: initial_s, initial_s*factor, ... max_s."""

    initial_s: float = 0.1
    factor: float = 2.0
    max_s: float = 5.0

    def delays(self) -> Iterator[float]:
        delay_s = self.initial_s
        while True:
            yield delay_s
            delay_s = min(self.max_s, delay_s * self.factor)


class MemorySource(RangeSource):
    """Host-link bytes held in memory: for tests (python-can's ``VirtualBus`` role).

    Give chunks up front and/or ``push()`` them later; ``end()`` marks the end of the stream
    (a source built from ``chunks`` with ``ended=True`` ends after them). Each chunk may carry
    a host receive time in ns.
    """

    def __init__(
        self,
        chunks: Iterable[bytes | tuple[bytes, int | None]] = (),
        *,
        ended: bool = True,
        known_beacon_ids: Collection[int] | None = None,
        expected_fingerprint: int | None = None,
    ) -> None:
        super().__init__(
            known_beacon_ids=known_beacon_ids, expected_fingerprint=expected_fingerprint
        )
        self._stream = HostLinkStream(self.stats)
        self._queue: deque[tuple[bytes, int | None]] = deque()
        for chunk in chunks:
            if isinstance(chunk, tuple):
                self.push(chunk[0], chunk[1])
            else:
                self.push(chunk)
        self._ended = ended

    @classmethod
    def from_frames(
        cls,
        frames: Iterable[tuple[str, Mapping[str, Any]]],
        *,
        known_beacon_ids: Collection[int] | None = None,
        expected_fingerprint: int | None = None,
    ) -> MemorySource:
        """Encode ``(type, fields)`` pairs with the real codec: the test shortcut."""
        from beaconnav.protocol import encode_frame

        wire = b"".join(encode_frame(kind, dict(fields)) for kind, fields in frames)
        return cls(
            [wire], known_beacon_ids=known_beacon_ids, expected_fingerprint=expected_fingerprint
        )

    def push(self, data: bytes, host_time_ns: int | None = None) -> None:
        self._queue.append((bytes(data), host_time_ns))

    def end(self) -> None:
        self._ended = True

    def _receive(self, timeout_s: float | None) -> list[Received] | None:
        if not self._queue:
            return None if self._ended else []
        data, host_time_ns = self._queue.popleft()
        return self._stream.feed(data, host_time_ns)


SleepFunction = Callable[[float], None]
ClockFunction = Callable[[], float]
NsClockFunction = Callable[[], int]
