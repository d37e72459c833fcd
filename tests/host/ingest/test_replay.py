"""Replay of raw byte files and recordings: same events, fast or at the recorded pace."""

from __future__ import annotations

import os
import time
from pathlib import Path

import pytest
from ingest_helpers import session_frames, wire

from beaconnav.errors import InputFileError
from beaconnav.ingest import MemorySource, Recorder, ReplaySource, read_recording
from beaconnav.ingest.events import Event
from beaconnav.ingest.serial_source import SerialSource


class FakeClock:
    """A monotonic clock that only moves when the code under test sleeps."""

    def __init__(self) -> None:
        self.now_s = 100.0
        self.sleeps: list[float] = []

    def __call__(self) -> float:
        return self.now_s

    def sleep(self, seconds: float) -> None:
        self.sleeps.append(seconds)
        self.now_s += seconds


def test_that_a_raw_byte_file_replays_to_the_events_of_its_frames(tmp_path: Path) -> None:
    frames = session_frames(50)
    path = tmp_path / "run.bin"
    path.write_bytes(wire(frames))

    replayed = list(ReplaySource(path))

    assert replayed == list(MemorySource([wire(frames)]))
    assert len(replayed) == len(frames)
    assert all(event.host_time_s is None for event in replayed)


def test_that_real_time_replay_of_a_raw_file_follows_robot_time(tmp_path: Path) -> None:
    path = tmp_path / "run.bin"
    path.write_bytes(wire(session_frames(20, step_us=30_000)))
    clock = FakeClock()

    events = list(ReplaySource(path, realtime=True, sleep=clock.sleep, clock=clock))

    span_s = max(e.t_s for e in events if e.t_s is not None)
    assert clock.now_s - 100.0 == pytest.approx(span_s)
    assert all(delay > 0 for delay in clock.sleeps)


def test_that_real_time_replay_at_double_speed_takes_half_the_time(tmp_path: Path) -> None:
    path = tmp_path / "run.bin"
    path.write_bytes(wire(session_frames(20, step_us=30_000)))
    clock = FakeClock()

    list(ReplaySource(path, realtime=True, speed=2.0, sleep=clock.sleep, clock=clock))

    assert clock.now_s - 100.0 == pytest.approx(19 * 0.030 / 2 + 0.000001 / 2)


def test_that_fast_replay_never_sleeps(tmp_path: Path) -> None:
    path = tmp_path / "run.bin"
    path.write_bytes(wire(session_frames(20)))
    clock = FakeClock()

    list(ReplaySource(path, sleep=clock.sleep, clock=clock))

    assert clock.sleeps == []


def _record_live_serial_session(path: Path) -> list[Event]:
    robot_fd, host_fd = os.openpty()
    stamps = iter(range(1_700_000_000_000_000_000, 1_800_000_000_000_000_000, 7_000_000))
    try:
        expected = len(session_frames(60))
        frames = wire(session_frames(60))
        with SerialSource(
            os.ttyname(host_fd), recorder=Recorder(path), host_clock_ns=lambda: next(stamps)
        ) as source:
            events: list[Event] = []
            for start in range(0, len(frames), 50):  # chunks that cut frames in half
                os.write(robot_fd, frames[start : start + 50])
                time.sleep(0.002)
                events += source.poll(0.01)
            give_up = time.monotonic() + 60.0  # a bound, not a pace: loaded machines are slow
            while len(events) < expected and time.monotonic() < give_up:
                events += source.poll(0.05)
    finally:
        os.close(robot_fd)
        os.close(host_fd)
    assert len(events) == expected
    return events


def test_that_replaying_a_recording_reproduces_the_live_events_exactly(tmp_path: Path) -> None:
    path = tmp_path / "live.bnrec"
    live = _record_live_serial_session(path)

    replayed = list(ReplaySource(path))

    assert replayed == live  # dataclass equality: every field, host_time_s included


def test_that_real_time_replay_of_a_recording_follows_host_receive_times(tmp_path: Path) -> None:
    path = tmp_path / "live.bnrec"
    live = _record_live_serial_session(path)
    clock = FakeClock()

    list(ReplaySource(path, realtime=True, sleep=clock.sleep, clock=clock))

    stamps = [e.host_time_s for e in live if e.host_time_s is not None]
    assert clock.now_s - 100.0 == pytest.approx(max(stamps) - min(stamps))


def test_that_a_torn_recording_replays_its_intact_part_and_says_so(tmp_path: Path) -> None:
    path = tmp_path / "live.bnrec"
    live = _record_live_serial_session(path)
    records, _ = read_recording(path)
    last_chunk_s = records[-1].host_time_s
    with open(path, "r+b") as handle:
        handle.truncate(path.stat().st_size - 3)

    source = ReplaySource(path)
    replayed = list(source)

    # Only the frames completed by the torn last chunk are gone.
    assert replayed == [event for event in live if event.host_time_s != last_chunk_s]
    assert source.stats.errors["recording_truncated_tail"] == 1


def test_that_a_missing_replay_file_is_named(tmp_path: Path) -> None:
    with pytest.raises(InputFileError, match=r"nothing\.bin: replay file does not exist"):
        ReplaySource(tmp_path / "nothing.bin")
