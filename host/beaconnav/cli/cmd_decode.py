"""`beaconnav decode [FILE|-]`: raw host-link bytes in, one JSON object per valid frame out."""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import stat
import sys
from collections.abc import Iterator

from beaconnav.errors import BeaconnavError, InputFileError, Terminated
from beaconnav.protocol import FINGERPRINT, StreamDecoder
from beaconnav.protocol.history import judge_fingerprint

#: One read's worth: os.read returns whatever has arrived (up to this), so a live stream is
#: decoded and printed as it comes instead of after 64 KiB.
CHUNK_BYTES = 4096


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    parser = subparsers.add_parser(
        "decode",
        description=(
            "Read raw host-link bytes (a capture of the robot board's serial output, a pipe, "
            "or the serial device itself) and print one JSON object per valid frame, as the "
            "bytes arrive. A summary of frames and errors goes to stderr. Exit status: 0 when "
            "at least one frame was decoded, 1 when none was or the device went away (after "
            "printing every frame read), 130/143 on Ctrl-C / SIGTERM (after the same)."
        ),
    )
    parser.add_argument(
        "file", nargs="?", default="-", help="byte file, device, FIFO, or - for stdin"
    )
    parser.set_defaults(func=run)


class _Counts:
    def __init__(self) -> None:
        self.bytes = 0
        self.warned = False


def _print_frames(chunk: bytes, decoder: StreamDecoder, counts: _Counts, live: bool) -> None:
    out = sys.stdout
    for frame in decoder.feed(chunk):
        fingerprint = frame.fields.get("protocol_fingerprint", FINGERPRINT)
        if frame.type == "STATUS" and fingerprint != FINGERPRINT and not counts.warned:
            # decode still prints what it can: it is the tool for looking at such a board. A
            # fingerprint of an earlier release with the same frames is only noted.
            verdict = judge_fingerprint(fingerprint)
            if verdict.readable:
                note = f"note: the board speaks {verdict.describe}: decoded as usual"
            else:
                note = f"warning: the board speaks {verdict.describe}; fields may be misread"
            print(f"beaconnav decode: {note}", file=sys.stderr)
            counts.warned = True
        out.write(json.dumps(frame.to_json_dict(), separators=(", ", ": ")) + "\n")
        if live:
            out.flush()  # a live reader sees each frame as soon as it is decoded
    out.flush()


def _decode_fd(fd: int, name: str, decoder: StreamDecoder, counts: _Counts) -> None:
    live = not stat.S_ISREG(os.fstat(fd).st_mode)
    tty = os.isatty(fd)
    while True:
        try:
            chunk = os.read(fd, CHUNK_BYTES)
        except OSError as error:
            # A serial adapter unplugged, a pty whose other side closed: EIO and friends.
            # Everything read so far is printed already; say how much, and fail.
            raise BeaconnavError(
                f"{name}: read failed after {counts.bytes} bytes ({decoder.summary()}): "
                f"{error.strerror or error}"
            ) from None
        if not chunk:
            if tty:
                # A raw tty never ends by itself: end of file is the device hanging up.
                raise BeaconnavError(
                    f"{name}: the device hung up after {counts.bytes} bytes ({decoder.summary()})"
                )
            break
        counts.bytes += len(chunk)
        _print_frames(chunk, decoder, counts, live)
    # Bytes after the last delimiter are an unfinished frame: report them, do not guess.
    decoder.feed(b"\x00")


def _open(path: str) -> int:
    # O_NOCTTY: opening a tty must never make it our controlling terminal (a session leader
    # would then die of SIGHUP when the device goes away).
    flags = os.O_RDONLY | os.O_NOCTTY | getattr(os, "O_CLOEXEC", 0)
    try:
        fd = os.open(path, flags)
    except FileNotFoundError:
        raise InputFileError(path, "no such file") from None
    except OSError as error:
        raise InputFileError(path, f"cannot read: {error.strerror}") from None
    if stat.S_ISDIR(os.fstat(fd).st_mode):
        os.close(fd)
        raise InputFileError(path, "cannot read: it is a directory")
    return fd


@contextlib.contextmanager
def _raw_tty(fd: int) -> Iterator[None]:
    """A tty delivers bytes unchanged (no line editing, no CR/LF mapping) while we read."""
    if not os.isatty(fd):
        yield
        return
    import termios
    import tty

    saved = termios.tcgetattr(fd)
    tty.setraw(fd, termios.TCSANOW)  # not TCSAFLUSH: bytes already received are data too
    try:
        yield
    finally:
        # An unplugged device has no settings left to restore (EIO): nothing to do then.
        with contextlib.suppress(termios.error, OSError):
            termios.tcsetattr(fd, termios.TCSANOW, saved)


def run(args: argparse.Namespace) -> int:
    from beaconnav.cli import CLOSED_STREAMS

    if "stdout" in CLOSED_STREAMS:
        raise BeaconnavError("stdout is closed: nowhere to write the decoded frames")
    decoder = StreamDecoder()
    counts = _Counts()
    name = "stdin" if args.file == "-" else args.file
    if args.file == "-":
        if "stdin" in CLOSED_STREAMS:
            raise BeaconnavError("stdin is closed: give a file to decode")
        fd, owned = sys.stdin.fileno(), False
    else:
        fd, owned = _open(args.file), True
    try:
        with _raw_tty(fd):
            _decode_fd(fd, name, decoder, counts)
    except (KeyboardInterrupt, Terminated):
        print(f"beaconnav decode: {name}: {decoder.summary()} (stopped)", file=sys.stderr)
        raise
    finally:
        if owned:
            os.close(fd)
    if decoder.frames == 0:
        raise BeaconnavError(
            f"{name}: no valid frame in {counts.bytes} bytes ({decoder.summary()})"
        )
    print(f"beaconnav decode: {decoder.summary()}", file=sys.stderr)
    return 0
