"""Range ingest: sources of decoded, timestamped events, recordings and odometry files.

``open_source`` picks a source from command-line style options; see ``docs/ingest.md``.
"""

from __future__ import annotations

from collections.abc import Collection

from beaconnav.errors import BeaconnavError
from beaconnav.ingest.convert import FrameConverter, SourceStats
from beaconnav.ingest.events import (
    Event,
    LogEvent,
    OdometryEvent,
    RangeEvent,
    StatusEvent,
    TimeoutEvent,
)
from beaconnav.ingest.odometry_file import OdometryFile, merge_odometry, read_odometry_jsonl
from beaconnav.ingest.recorder import Recorder, read_recording
from beaconnav.ingest.replay import ReplaySource
from beaconnav.ingest.source import Backoff, MemorySource, RangeSource
from beaconnav.protocol.constants import LINK_HOST_BAUD

__all__ = [
    "Backoff",
    "Event",
    "FrameConverter",
    "LogEvent",
    "MemorySource",
    "OdometryEvent",
    "OdometryFile",
    "RangeEvent",
    "RangeSource",
    "Recorder",
    "ReplaySource",
    "SourceStats",
    "StatusEvent",
    "TimeoutEvent",
    "merge_odometry",
    "open_source",
    "read_odometry_jsonl",
    "read_recording",
]


def open_source(
    *,
    port: str | None = None,
    baudrate: int = LINK_HOST_BAUD,
    can_interface: str | None = None,
    can_channel: str | None = None,
    can_base_id: int | None = None,
    replay: str | None = None,
    realtime: bool = False,
    record: str | None = None,
    record_append: bool = False,
    known_beacon_ids: Collection[int] | None = None,
) -> RangeSource:
    """Exactly one of ``port``, ``can_interface`` (+ ``can_channel``) or ``replay``.

    ``record`` names a recording file for live sources, started afresh or, with
    ``record_append``, continued (replaying into a recording is refused: the file already is
    one).
    """
    chosen = [
        name
        for name, value in (("port", port), ("can", can_interface), ("replay", replay))
        if value is not None
    ]
    if len(chosen) != 1:
        raise BeaconnavError("give exactly one of --port, --can-interface or --replay")
    if replay is not None:
        if record is not None:
            raise BeaconnavError("--record only applies to a live --port or --can-interface")
        return ReplaySource(
            replay, realtime=realtime, known_beacon_ids=known_beacon_ids, can_base_id=can_base_id
        )
    recorder = Recorder(record, append=record_append) if record is not None else None
    try:
        if port is not None:
            from beaconnav.ingest.serial_source import SerialSource

            return SerialSource(
                port, baudrate=baudrate, recorder=recorder, known_beacon_ids=known_beacon_ids
            )
        if can_channel is None:
            raise BeaconnavError("--can-interface needs --can-channel")
        from beaconnav.ingest.can_source import CanSource

        return CanSource(
            str(can_interface),
            can_channel,
            base_id=can_base_id,
            recorder=recorder,
            known_beacon_ids=known_beacon_ids,
        )
    except BaseException:
        if recorder is not None:
            recorder.close()
            if not record_append:
                # Nothing was received: leave no empty recording behind.
                recorder.path.unlink(missing_ok=True)
        raise
