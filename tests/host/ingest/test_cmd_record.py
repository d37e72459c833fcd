"""`beaconnav record` on a pty: what it saved replays to the frames that were sent."""

from __future__ import annotations

import os
import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from types import SimpleNamespace

import pytest
from ingest_helpers import session_frames, wire

from beaconnav.cli import cmd_record, main
from beaconnav.errors import BeaconnavError
from beaconnav.ingest import ReplaySource, read_recording
from beaconnav.ingest.recorder import FILE_HEADER, KIND_HOST_LINK

#: --duration-s of a test recording: only a hang guard (the clock below ends it).
GUARD_S = "60"


@pytest.fixture
def pty_port() -> Iterator[tuple[int, str]]:
    robot_fd, host_fd = os.openpty()
    yield robot_fd, os.ttyname(host_fd)
    os.close(robot_fd)
    os.close(host_fd)


def _send_later(robot_fd: int, data: bytes, recording: Path) -> threading.Thread:
    """Write once the recorder has opened the port (pyserial flushes input on open): the
    source writes its metadata record right after opening."""
    already = recording.stat().st_size if recording.exists() else 0

    def send() -> None:
        give_up = time.monotonic() + 60.0
        while time.monotonic() < give_up:
            if recording.exists() and recording.stat().st_size > max(already, len(FILE_HEADER)):
                break
            time.sleep(0.005)
        os.write(robot_fd, data)

    thread = threading.Thread(target=send)
    thread.start()
    return thread


def _recorded_bytes(path: Path) -> int:
    try:
        records, _ = read_recording(path)
    except (BeaconnavError, OSError, ValueError):
        return 0  # not there yet, or a record half written
    return sum(len(r.payload) for r in records if r.kind == KIND_HOST_LINK)


@pytest.fixture
def ends_when_recorded(monkeypatch: pytest.MonkeyPatch) -> Callable[[Path, int], None]:
    """``record --duration-s``'s clock: real time until the recording holds ``total`` bytes of
    host link, then past any deadline. The run ends as a timed recording does, as soon as
    everything sent is recorded however loaded the machine is, never in the middle of it (a
    fixed 2 s window was too short under load); the duration is then only a hang guard."""

    def arm(path: Path, total: int) -> None:
        def monotonic() -> float:
            now = time.monotonic()
            return now + 1e6 if _recorded_bytes(path) >= total else now

        monkeypatch.setattr(cmd_record, "time", SimpleNamespace(monotonic=monotonic))

    return arm


def test_that_a_recording_replays_to_the_frames_sent(
    pty_port: tuple[int, str],
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    ends_when_recorded: Callable[[Path, int], None],
) -> None:
    robot_fd, port = pty_port
    out = tmp_path / "run.bnrec"
    frames = session_frames(25)
    ends_when_recorded(out, len(wire(frames)))
    sender = _send_later(robot_fd, wire(frames), out)

    status = main(["record", "--port", port, "--out", str(out), "--duration-s", GUARD_S])
    sender.join()

    assert status == 0
    assert len(list(ReplaySource(out))) == len(frames)
    records, _ = read_recording(out)
    assert records[0].meta()["transport"] == "serial"
    assert f"{len(frames)} frames" in capsys.readouterr().err


def test_that_an_existing_recording_is_kept_unless_appending(
    pty_port: tuple[int, str],
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    ends_when_recorded: Callable[[Path, int], None],
) -> None:
    robot_fd, port = pty_port
    out = tmp_path / "run.bnrec"
    first = session_frames(5)
    ends_when_recorded(out, len(wire(first)))
    sender = _send_later(robot_fd, wire(first), out)
    assert main(["record", "--port", port, "--out", str(out), "--duration-s", GUARD_S]) == 0
    sender.join()

    refused = main(["record", "--port", port, "--out", str(out), "--duration-s", "0.1"])
    assert refused == 1
    assert "exists; use --append" in capsys.readouterr().err

    second = wire(session_frames(3, start_us=900_000))
    ends_when_recorded(out, len(wire(first)) + len(second))
    sender = _send_later(robot_fd, second, out)
    args = ["record", "--port", port, "--out", str(out), "--duration-s", GUARD_S, "--append"]
    assert main(args) == 0
    sender.join()
    assert len(list(ReplaySource(out))) == len(first) + 1 + 3 + 1


def test_that_a_missing_port_is_one_clear_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "r.bnrec"
    status = main(["record", "--port", "/nonexistent/ttyACM7", "--out", str(out)])

    err = capsys.readouterr().err.strip().splitlines()
    assert status == 1
    assert err == [err[0]] and "cannot open serial port /nonexistent/ttyACM7" in err[0]
    assert not out.exists()  # no empty recording left behind
