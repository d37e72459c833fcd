"""Live streams with real processes: bytes processed as they arrive, unplug survived, ttys.

A pipe or a pseudo-terminal stands in for the robot board's USB serial port: the test writes
frames into one end while ``beaconnav decode`` / ``record`` read the other, then pulls the plug
(closes the pty master) or signals the process. Every wait is bounded.
"""

from __future__ import annotations

import json
import os
import re
import select
import signal
import subprocess
import time
from pathlib import Path

import pytest

from beaconnav.ingest.recorder import KIND_HOST_LINK, read_recording
from beaconnav.protocol import FINGERPRINT, encode_frame
from tests.hostile.harness import beaconnav_command, capped_preexec, leftovers

VECTORS = Path(__file__).resolve().parents[2] / "protocol" / "vectors"
WAIT_S = 30.0


def _frames(root: Path, count: int) -> list[bytes]:
    """The first ``count`` frames of the bundled simulated run, one bytes object each."""
    wire = (root / "run.bin").read_bytes()
    pieces = [piece + b"\x00" for piece in wire.split(b"\x00")[:count]]
    assert len(pieces) == count
    return pieces


def _foreign_status() -> bytes:
    status = json.loads((VECTORS / "status.json").read_text())[0]
    fields = {**status["fields"], "protocol_fingerprint": (FINGERPRINT + 1) & 0xFFFFFFFF}
    return encode_frame("STATUS", fields)


def _read_lines(stream: object, count: int, timeout_s: float = WAIT_S) -> list[str]:
    """``count`` lines from a child's stdout, read from the fd (no buffering hides a line)."""
    fd = stream.fileno()  # type: ignore[attr-defined]
    data = b""
    deadline = time.monotonic() + timeout_s
    while data.count(b"\n") < count:
        left = deadline - time.monotonic()
        ready, _, _ = select.select([fd], [], [], max(left, 0))
        assert ready, f"{len(data.splitlines())} of {count} lines within {timeout_s:g} s"
        chunk = os.read(fd, 65536)
        assert chunk, "the stream ended"
        data += chunk
    return data.decode("latin-1").splitlines()


def _start(argv: list[str], cwd: Path, **options: object) -> subprocess.Popen[str]:
    """Text stdout / stderr; stdin (when piped) is wrapped for bytes by the caller."""
    return subprocess.Popen(  # type: ignore[call-overload, no-any-return]
        beaconnav_command(*argv),
        cwd=cwd,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        encoding="latin-1",  # stdin: bytes 0..255 one for one; stdout is ASCII JSON
        bufsize=1,
        preexec_fn=capped_preexec(),
        **options,
    )


def _finish(process: subprocess.Popen[str]) -> tuple[int, str, str]:
    try:
        out, err = process.communicate(timeout=WAIT_S)
    except subprocess.TimeoutExpired:
        process.kill()
        out, err = process.communicate()
        raise AssertionError(f"did not end: {err}") from None
    return process.returncode, out, err


def test_that_decode_prints_each_frame_while_the_pipe_is_still_open(world: Path) -> None:
    first, second = _frames(world, 2)
    process = _start(["decode", "-"], world, stdin=subprocess.PIPE)
    assert process.stdin is not None and process.stdout is not None
    process.stdin.write(first.decode("latin-1"))  # text pipe; bytes < 0x100 pass through
    process.stdin.flush()

    (line,) = _read_lines(process.stdout, 1)  # before the writer has closed its end

    assert json.loads(line)["type"] in {"STATUS", "ODOMETRY", "RANGE", "RANGE_TIMEOUT"}
    out, err = process.communicate(second.decode("latin-1"), timeout=WAIT_S)
    code = process.returncode
    assert code == 0, err
    assert len(out.splitlines()) == 1  # the second frame (the first was read above)


def test_that_decode_ctrl_c_keeps_every_printed_frame_and_exits_130(world: Path) -> None:
    frames = _frames(world, 5)
    process = _start(["decode", "-"], world, stdin=subprocess.PIPE)
    assert process.stdin is not None and process.stdout is not None
    process.stdin.write(b"".join(frames).decode("latin-1"))
    process.stdin.flush()
    printed = _read_lines(process.stdout, len(frames))

    process.send_signal(signal.SIGINT)
    code, out, err = _finish(process)

    assert code == 130, err
    assert len(printed) == 5 and out == ""
    assert "stdin: 5 frames, errors: none (stopped)" in err
    assert "Traceback" not in err


def _pty() -> tuple[int, str]:
    """A pseudo-terminal in raw mode (as a USB serial port is): master fd, slave name."""
    import tty

    master, slave = os.openpty()
    tty.setraw(slave)
    name = os.ttyname(slave)
    os.close(slave)
    return master, name


def _wait_until_open(process: subprocess.Popen[str], name: str) -> None:
    """Until the process has the tty open (bytes written before that would be lost)."""
    deadline = time.monotonic() + WAIT_S
    while True:
        assert process.poll() is None, process.communicate()
        assert time.monotonic() < deadline, f"{name} not opened within {WAIT_S:g} s"
        fds = Path(f"/proc/{process.pid}/fd")
        try:
            if any(os.readlink(fd) == name for fd in fds.iterdir()):
                return
        except OSError:
            pass  # an fd closed while listing
        time.sleep(0.02)


@pytest.mark.parametrize("session_leader", [False, True], ids=["child", "session-leader"])
def test_that_decode_survives_an_unplugged_tty_with_its_frames_printed(
    world: Path, session_leader: bool
) -> None:
    # As a session leader, a tty opened without O_NOCTTY would become the controlling
    # terminal, and closing the master would kill decode with SIGHUP before it printed a word.
    master, name = _pty()
    process = _start(["decode", name], world, start_new_session=session_leader)
    assert process.stdout is not None
    _wait_until_open(process, name)
    try:
        for frame in _frames(world, 3):
            os.write(master, frame)
        printed = _read_lines(process.stdout, 3)
    finally:
        os.close(master)  # the cable is pulled

    code, _out, err = _finish(process)

    assert code == 1, err  # not -SIGHUP
    assert len(printed) == 3
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1, err
    assert re.search(rf"{name}: (read failed|the device hung up) after", lines[0]), err
    assert "3 frames" in lines[0]


def test_that_decode_refuses_a_closed_stdin_in_one_line(world: Path) -> None:
    result = subprocess.run(
        beaconnav_command("decode", "-"),
        cwd=world,
        capture_output=True,
        text=True,
        timeout=WAIT_S,
        check=False,
        stdin=subprocess.DEVNULL,
        preexec_fn=lambda: os.close(0),
    )
    assert result.returncode == 1
    assert result.stderr == "beaconnav decode: error: stdin is closed: give a file to decode\n"


def test_that_decode_refuses_a_closed_stdout_in_one_line(world: Path) -> None:
    result = subprocess.run(
        beaconnav_command("decode", "run.bin"),
        cwd=world,
        stderr=subprocess.PIPE,
        text=True,
        timeout=WAIT_S,
        check=False,
        preexec_fn=lambda: os.close(1),
    )
    assert result.returncode == 1
    assert result.stderr == (
        "beaconnav decode: error: stdout is closed: nowhere to write the decoded frames\n"
    )


def test_that_localize_with_stdout_closed_still_writes_its_poses(world: Path) -> None:
    result = subprocess.run(
        beaconnav_command(
            "localize",
            "--deployment",
            "deployment.yaml",
            "--replay",
            "run.bin",
            "--particles",
            "50",
            "--out",
            "p.jsonl",
        ),
        cwd=world,
        stderr=subprocess.PIPE,
        text=True,
        timeout=WAIT_S * 4,
        check=False,
        preexec_fn=lambda: os.close(1),
    )
    assert result.returncode == 0, result.stderr
    assert "Traceback" not in result.stderr
    assert (world / "p.jsonl").read_text().count("\n") > 10


def test_that_record_keeps_recording_a_board_with_another_fingerprint(world: Path) -> None:
    master, name = _pty()
    process = _start(["record", "--port", name, "--out", "board.bnrec"], world)
    try:
        _wait_until_open(process, name)
        deadline = time.monotonic() + WAIT_S
        while _records(world / "board.bnrec") == 0:  # the session record: the port is set up
            assert time.monotonic() < deadline and process.poll() is None, "no session record"
            time.sleep(0.02)
        sent = _foreign_status() + b"".join(_frames(world, 20))
        os.write(master, sent)
        deadline = time.monotonic() + WAIT_S
        while _recorded_bytes(world / "board.bnrec") < len(sent):
            assert time.monotonic() < deadline, "the recording stopped growing"
            assert process.poll() is None, "record stopped at the foreign STATUS"
            time.sleep(0.05)
        process.send_signal(signal.SIGTERM)
        code, _out, err = _finish(process)
    finally:
        os.close(master)

    assert code == 143, err
    assert "Traceback" not in err
    assert "fingerprint_mismatch 1" in err
    assert _recorded_bytes(world / "board.bnrec") == len(sent)
    assert leftovers(world) == []


def _records(path: Path) -> int:
    try:
        return len(read_recording(path)[0])
    except Exception:
        return 0


def _recorded_bytes(path: Path) -> int:
    try:
        records, _stats = read_recording(path)
    except Exception:
        return 0
    return sum(len(r.payload) for r in records if r.kind == KIND_HOST_LINK)
