"""Events from a file: a recording (``beaconnav.ingest.recorder``) or raw host-link bytes.

A recording is replayed chunk by chunk exactly as the live source received it, so the events
(including ``host_time_s``) are the same ones the live session produced. A raw byte file
(``beaconnav simulate --out``, a capture with ``cat /dev/ttyACM0 > run.bin``) has no host
clock: ``host_time_s`` is None and real-time pacing follows the frames' robot time.

``realtime=False`` delivers as fast as possible; ``realtime=True`` sleeps so events come out
at the recorded pace (scaled by ``speed``). ``sleep`` and ``clock`` are injectable.
"""

from __future__ import annotations

import logging
import os
import time
from collections.abc import Collection, Iterator
from pathlib import Path

from beaconnav.errors import InputFileError
from beaconnav.ingest.can_frames import CanFrameStream, default_base_id
from beaconnav.ingest.events import Event
from beaconnav.ingest.recorder import (
    KIND_CAN,
    KIND_HOST_LINK,
    KIND_META,
    KIND_RESTART,
    ReadStats,
    Record,
    is_recording,
    read_recording,
)
from beaconnav.ingest.source import (
    ClockFunction,
    HostLinkStream,
    RangeSource,
    Received,
    SleepFunction,
)

log = logging.getLogger(__name__)

#: Real-time replay never sleeps longer than this for one gap: a jump of the recorded clock
#: (host clock set, board restarted) is skipped with a warning instead of slept through.
MAX_REPLAY_SLEEP_S = 5.0


class ReplaySource(RangeSource):
    """Replays ``path``; ``can_base_id`` overrides the base id stored in a CAN recording."""

    def __init__(
        self,
        path: str | os.PathLike[str],
        *,
        realtime: bool = False,
        speed: float = 1.0,
        known_beacon_ids: Collection[int] | None = None,
        expected_fingerprint: int | None = None,
        can_base_id: int | None = None,
        sleep: SleepFunction = time.sleep,
        clock: ClockFunction = time.monotonic,
    ) -> None:
        super().__init__(
            known_beacon_ids=known_beacon_ids, expected_fingerprint=expected_fingerprint
        )
        if speed <= 0:
            raise ValueError("replay speed must be > 0")
        self.path = Path(path)
        self.realtime = realtime
        self.speed = speed
        self._sleep = sleep
        self._clock = clock
        self._can_base_id = can_base_id
        self._host_link = HostLinkStream(self.stats)
        self._can: CanFrameStream | None = None
        self._anchor: tuple[float, float] | None = None  # (wall clock, event time)
        #: Gaps of the recorded clock longer than MAX_REPLAY_SLEEP_S (or backwards) skipped.
        self.clock_jumps = 0
        self._last_stamp = 0.0
        self.read_stats = ReadStats()
        try:
            self.is_recording = is_recording(self.path)
        except FileNotFoundError:
            raise InputFileError(self.path, "replay file does not exist") from None
        except OSError as error:
            raise InputFileError(self.path, f"cannot read replay file: {error.strerror}") from None
        self._units: Iterator[list[Received]]
        if self.is_recording:
            records, self.read_stats = read_recording(self.path)
            for problem, count in self.read_stats.problems.items():
                self.stats.errors[f"recording_{problem}"] += count
            if self.read_stats.problems:
                log.warning("%s: %s", self.path, self.read_stats.summary())
            self._units = self._from_records(records)
        else:
            self._units = self._from_raw(self.path.read_bytes())

    def _can_stream(self, meta_base_id: int | None = None) -> CanFrameStream:
        if self._can is None:
            base_id = self._can_base_id
            if base_id is None:
                base_id = default_base_id() if meta_base_id is None else meta_base_id
            self._can = CanFrameStream(self.stats, base_id, None)
        return self._can

    def _from_records(self, records: list[Record]) -> Iterator[list[Received]]:
        for record in records:
            if record.kind == KIND_HOST_LINK:
                yield self._host_link.feed(record.payload, record.host_time_ns)
            elif record.kind == KIND_CAN:
                try:
                    arbitration_id, flags, data = record.can_frame()
                except ValueError:
                    self.stats.errors["recording_bad_can"] += 1
                    continue
                yield self._can_stream().feed(arbitration_id, data, flags, record.host_time_ns)
            elif record.kind == KIND_RESTART:
                self._host_link.restart(None)
            elif record.kind == KIND_META:
                try:
                    meta = record.meta()
                except ValueError:  # not UTF-8 JSON: counted, the data records still replay
                    self.stats.errors["recording_bad_meta"] += 1
                    continue
                version = meta.get("beaconnav")
                if isinstance(version, str) and self._converter.written_by is None:
                    self._converter.written_by = f"beaconnav {version}"
                if meta.get("transport") == "can" and self._can is None:
                    base = meta.get("can_base_id")
                    self._can_stream(int(base) if isinstance(base, int) else None)

    def _from_raw(self, data: bytes) -> Iterator[list[Received]]:
        # One delimiter-terminated piece at a time, so real-time pacing applies per frame. The
        # stream decoder gives the same frames however its input is split.
        start = 0
        while start < len(data):
            end = data.find(b"\x00", start)
            end = len(data) if end < 0 else end + 1
            yield self._host_link.feed(data[start:end], None)
            start = end
        if data and not data.endswith(b"\x00"):
            yield self._host_link.finish()

    def _receive(self, timeout_s: float | None) -> list[Received] | None:
        return next(self._units, None)

    def poll(self, timeout_s: float | None = None) -> list[Event]:
        events = super().poll(timeout_s)
        if self.realtime and events:
            self._pace(events[0])
        return events

    def _pace(self, event: Event) -> None:
        stamp = event.host_time_s if self.is_recording else event.t_s
        if stamp is None:
            return
        now = self._clock()
        if self._anchor is None:
            self._anchor = (now, stamp)
            self._last_stamp = stamp
            return
        wall0, stamp0 = self._anchor
        step_s = (stamp - self._last_stamp) / self.speed
        self._last_stamp = stamp
        if not -MAX_REPLAY_SLEEP_S <= step_s <= MAX_REPLAY_SLEEP_S:
            self.clock_jumps += 1
            if self.clock_jumps == 1:
                log.warning(
                    "%s: the recorded clock jumps by %.3g s; real-time replay skips gaps "
                    "longer than %g s instead of waiting",
                    self.path,
                    step_s * self.speed,
                    MAX_REPLAY_SLEEP_S,
                )
            self._anchor = (now, stamp)
            return
        delay_s = wall0 + (stamp - stamp0) / self.speed - now
        if delay_s > 0:
            self._sleep(delay_s)
