"""One suite, every transport: the same frames in give the same events out.

python-can runs one test class against several interfaces; this is the same idea for
RangeSource: memory, raw replay, recording replay, a serial pty and a virtual CAN bus.
"""

from __future__ import annotations

import dataclasses
import os
import signal
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import can
import pytest
from ingest_helpers import session_frames, wire

from beaconnav.cli.signals import signals_as_exceptions
from beaconnav.errors import Terminated
from beaconnav.ingest import MemorySource, RangeSource, Recorder, ReplaySource
from beaconnav.ingest.can_source import CanSource
from beaconnav.ingest.events import Event
from beaconnav.ingest.serial_source import SerialSource
from beaconnav.ingest.source import Received
from beaconnav.protocol.can import encode_can

FRAMES = session_frames(30, start_us=(1 << 32) - 300_000)  # crosses the clock wrap
KNOWN_IDS = [1, 2, 3]  # beacon 4 is "not in the deployment"


def _drain(source: RangeSource, wanted: int) -> list[Event]:
    events: list[Event] = []
    give_up = time.monotonic() + 5.0
    while len(events) < wanted and not source.exhausted and time.monotonic() < give_up:
        events += source.poll(0.02)
    return events


def _memory(tmp_path: Path) -> tuple[RangeSource, Callable[[], None]]:
    return MemorySource([wire(FRAMES)], known_beacon_ids=KNOWN_IDS), lambda: None


def _raw_replay(tmp_path: Path) -> tuple[RangeSource, Callable[[], None]]:
    path = tmp_path / "run.bin"
    path.write_bytes(wire(FRAMES))
    return ReplaySource(path, known_beacon_ids=KNOWN_IDS), lambda: None


def _recording_replay(tmp_path: Path) -> tuple[RangeSource, Callable[[], None]]:
    path = tmp_path / "run.bnrec"
    with Recorder(path) as recorder:
        data = wire(FRAMES)
        for k, start in enumerate(range(0, len(data), 40)):
            recorder.write_host_link(data[start : start + 40], 10**18 + k * 1000)
    return ReplaySource(path, known_beacon_ids=KNOWN_IDS), lambda: None


def _serial_pty(tmp_path: Path) -> tuple[RangeSource, Callable[[], None]]:
    robot_fd, host_fd = os.openpty()
    source = SerialSource(os.ttyname(host_fd), known_beacon_ids=KNOWN_IDS)
    os.write(robot_fd, wire(FRAMES))

    def cleanup() -> None:
        os.close(robot_fd)
        os.close(host_fd)

    return source, cleanup


def _virtual_can(tmp_path: Path) -> tuple[RangeSource, Callable[[], None]]:
    channel = f"conformance-{tmp_path.name}"
    robot = can.Bus(interface="virtual", channel=channel)
    source = CanSource("virtual", channel, known_beacon_ids=KNOWN_IDS)
    for kind, fields in FRAMES:
        for arbitration_id, data in encode_can(kind, fields, base_id=source.base_id):
            robot.send(can.Message(arbitration_id=arbitration_id, data=data, is_extended_id=False))
    return source, robot.shutdown


TRANSPORTS: dict[str, Callable[[Path], tuple[RangeSource, Callable[[], None]]]] = {
    "memory": _memory,
    "raw_replay": _raw_replay,
    "recording_replay": _recording_replay,
    "serial_pty": _serial_pty,
    "virtual_can": _virtual_can,
}


def _without_host_time(event: Event) -> Any:
    return dataclasses.replace(event, host_time_s=None)


@pytest.fixture(params=sorted(TRANSPORTS))
def transport(request: pytest.FixtureRequest, tmp_path: Path) -> Any:
    source, cleanup = TRANSPORTS[request.param](tmp_path)
    yield request.param, source
    source.close()
    cleanup()


def test_that_every_transport_yields_the_same_events(transport: tuple[str, RangeSource]) -> None:
    name, source = transport
    reference = list(MemorySource([wire(FRAMES)], known_beacon_ids=KNOWN_IDS))

    events = _drain(source, len(reference))

    assert [_without_host_time(e) for e in events] == reference, name
    assert source.stats.clock_wraps == 1
    assert source.stats.unknown_beacon_ids.total() > 0
    assert source.stats.errors.keys() <= {"unknown_beacon"}


def test_that_a_closed_source_yields_nothing_more(transport: tuple[str, RangeSource]) -> None:
    _, source = transport
    with source:
        first = _drain(source, 3)
    assert first

    assert source.closed
    assert source.poll(0.0) == []
    assert list(source) == []


class _SignalledMidChunk(MemorySource):
    """SIGTERM lands after the chunk is read (and would be recorded), before it is counted."""

    def _receive(self, timeout_s: float | None) -> list[Received] | None:
        received = super()._receive(timeout_s)
        if received:
            os.kill(os.getpid(), signal.SIGTERM)  # handled before the next bytecode
        return received


def test_that_a_source_counts_the_chunk_in_flight_before_a_sigterm_stops_it() -> None:
    frames = session_frames(6)
    source = _SignalledMidChunk([wire(frames)])
    with signals_as_exceptions(), pytest.raises(Terminated):
        source.poll(0.0)
    assert sum(source.stats.frames.values()) == len(frames)
