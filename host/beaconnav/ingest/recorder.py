"""Crash-safe recordings of everything a source received, with host receive times.

File layout: an 8-byte file header ``BNREC01\\n`` followed by records::

    magic  b"\\xbe\\xac"   2 bytes
    kind   u8             1 = host-link bytes, 2 = CAN frame, 3 = metadata (JSON), 4 = link restart
    time   i64 LE         host receive time, ns since the Unix epoch
    length u32 LE         payload length
    payload
    crc32  u32 LE         zlib.crc32 over kind, time, length and payload

Each record goes to the kernel with one ``os.write`` as soon as it arrives, so a killed
process loses nothing it had received; ``fsync`` runs at least every ``sync_interval_s``
(default 1 s) while data arrives, so a power cut loses at most the last second. A torn record
at the end (or one damaged in the middle) fails its length or CRC check and is skipped on
reading; the reader then looks for the next magic, so earlier and later records survive.

Recordings are appended to, not replaced, so they do not go through ``beaconnav.fileio``:
their crash safety is this format.
"""

from __future__ import annotations

import json
import os
import struct
import time
import zlib
from collections import Counter
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from beaconnav.errors import InputFileError

FILE_HEADER = b"BNREC01\n"
RECORD_MAGIC = b"\xbe\xac"
_HEADER = struct.Struct("<2sBqI")
_CRC = struct.Struct("<I")
_CAN_PREFIX = struct.Struct("<IB")
#: Larger than any chunk a source writes; a bigger length field means a damaged record.
MAX_PAYLOAD_BYTES = 1 << 20

KIND_HOST_LINK = 1
KIND_CAN = 2
KIND_META = 3
KIND_RESTART = 4
_KINDS = frozenset({KIND_HOST_LINK, KIND_CAN, KIND_META, KIND_RESTART})

CAN_FLAG_EXTENDED = 1
CAN_FLAG_REMOTE = 2
CAN_FLAG_ERROR = 4


def session_meta(transport: str, **details: Any) -> dict[str, Any]:
    """The metadata record a source writes first: what was recorded, from where."""
    from beaconnav import __version__
    from beaconnav.protocol import FINGERPRINT

    return {
        "transport": transport,
        "beaconnav": __version__,
        "protocol_fingerprint": int(FINGERPRINT),
        **details,
    }


def _record(kind: int, host_time_ns: int, payload: bytes) -> bytes:
    header = _HEADER.pack(RECORD_MAGIC, kind, host_time_ns, len(payload))
    crc = zlib.crc32(payload, zlib.crc32(header[2:]))
    return header + payload + _CRC.pack(crc)


class Recorder:
    """Append records to ``path``; ``meta`` (JSON-able) is written first.

    ``append=False`` starts a new file and refuses one that exists and is not empty (a
    recording is never truncated); ``append=True`` continues an existing recording (its header
    is checked) or starts one.
    """

    def __init__(
        self,
        path: str | os.PathLike[str],
        *,
        meta: dict[str, Any] | None = None,
        append: bool = False,
        sync_interval_s: float = 1.0,
        monotonic: Callable[[], float] = time.monotonic,
        host_clock_ns: Callable[[], int] = time.time_ns,
    ) -> None:
        self.path = Path(path)
        self.sync_interval_s = sync_interval_s
        self._monotonic = monotonic
        self._host_clock_ns = host_clock_ns
        self.records_written = 0
        self.bytes_written = 0
        self.syncs = 0
        flags = os.O_WRONLY | os.O_CREAT | os.O_APPEND | getattr(os, "O_BINARY", 0)
        existed = self.path.exists()
        if not append and existed and self.path.stat().st_size > 0:
            raise InputFileError(
                self.path,
                "exists; a recording is never replaced (continue it with `beaconnav record "
                "--append`, or choose another name)",
            )
        if append and existed and self.path.stat().st_size > 0:
            with open(self.path, "rb") as handle:
                if handle.read(len(FILE_HEADER)) != FILE_HEADER:
                    raise InputFileError(self.path, "exists and is not a beaconnav recording")
        try:
            self._fd: int | None = os.open(self.path, flags, 0o644)
        except OSError as error:
            raise InputFileError(self.path, f"cannot open recording: {error.strerror}") from None
        if os.fstat(self._fd).st_size == 0:
            self._write(FILE_HEADER)
        self._dirty = False
        self._last_sync = self._monotonic()
        self._sync(directory=not existed)
        if meta is not None:
            self.write_meta(meta)

    def _write(self, data: bytes) -> None:
        if self._fd is None:
            raise ValueError("recorder is closed")
        view = memoryview(data)
        while view:
            written = os.write(self._fd, view)
            view = view[written:]
        self.bytes_written += len(data)

    def _append(self, kind: int, host_time_ns: int | None, payload: bytes) -> None:
        stamp = self._host_clock_ns() if host_time_ns is None else host_time_ns
        self._write(_record(kind, stamp, payload))
        self.records_written += 1
        self._dirty = True
        self.maybe_sync()

    def write_host_link(self, data: bytes, host_time_ns: int | None = None) -> None:
        self._append(KIND_HOST_LINK, host_time_ns, bytes(data))

    def write_can(
        self, arbitration_id: int, data: bytes, flags: int = 0, host_time_ns: int | None = None
    ) -> None:
        self._append(KIND_CAN, host_time_ns, _CAN_PREFIX.pack(arbitration_id, flags) + bytes(data))

    def write_meta(self, meta: dict[str, Any], host_time_ns: int | None = None) -> None:
        self._append(KIND_META, host_time_ns, json.dumps(meta, sort_keys=True).encode("utf-8"))

    def write_restart(self, host_time_ns: int | None = None) -> None:
        self._append(KIND_RESTART, host_time_ns, b"")

    def maybe_sync(self) -> None:
        """fsync if data is waiting and the interval has passed; sources call this on every
        poll, so quiet periods still get their last bytes to disk."""
        if self._dirty and self._monotonic() - self._last_sync >= self.sync_interval_s:
            self._sync()

    def _sync(self, directory: bool = False) -> None:
        if self._fd is None:
            return
        os.fsync(self._fd)
        if directory:
            # A new file's directory entry must reach the disk too.
            dir_fd = os.open(self.path.parent, os.O_RDONLY)
            try:
                os.fsync(dir_fd)
            finally:
                os.close(dir_fd)
        self._dirty = False
        self._last_sync = self._monotonic()
        self.syncs += 1

    def close(self) -> None:
        if self._fd is not None:
            self._sync()
            os.close(self._fd)
            self._fd = None

    def __enter__(self) -> Recorder:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()


@dataclass(frozen=True)
class Record:
    kind: int
    host_time_ns: int
    payload: bytes

    @property
    def host_time_s(self) -> float:
        return self.host_time_ns / 1e9

    def can_frame(self) -> tuple[int, int, bytes]:
        """(arbitration_id, flags, data) of a KIND_CAN record."""
        if len(self.payload) < _CAN_PREFIX.size:
            raise ValueError("CAN record shorter than its id and flags")
        arbitration_id, flags = _CAN_PREFIX.unpack_from(self.payload)
        return arbitration_id, flags, self.payload[_CAN_PREFIX.size :]

    def meta(self) -> dict[str, Any]:
        loaded = json.loads(self.payload.decode("utf-8"))
        if not isinstance(loaded, dict):
            raise ValueError("metadata record is not a JSON object")
        return loaded


@dataclass
class ReadStats:
    records: int = 0
    problems: Counter[str] = field(default_factory=Counter)
    skipped_bytes: int = 0

    def summary(self) -> str:
        if not self.problems:
            return f"{self.records} records, intact"
        detail = ", ".join(f"{kind} {count}" for kind, count in sorted(self.problems.items()))
        return f"{self.records} records; {detail}; {self.skipped_bytes} bytes skipped"


def is_recording(path: str | os.PathLike[str]) -> bool:
    with open(path, "rb") as handle:
        return handle.read(len(FILE_HEADER)) == FILE_HEADER


def _parse_at(data: bytes, offset: int) -> tuple[Record, int] | str:
    """The record starting at ``offset`` and the offset after it, or why there is none."""
    end_of_header = offset + _HEADER.size
    if end_of_header > len(data):
        return "truncated"
    magic, kind, host_time_ns, length = _HEADER.unpack_from(data, offset)
    if magic != RECORD_MAGIC or kind not in _KINDS or length > MAX_PAYLOAD_BYTES:
        return "bad_header"
    end = end_of_header + length + _CRC.size
    if end > len(data):
        return "truncated"
    payload = data[end_of_header : end_of_header + length]
    (stored_crc,) = _CRC.unpack_from(data, end_of_header + length)
    if zlib.crc32(payload, zlib.crc32(data[offset + 2 : end_of_header])) != stored_crc:
        return "crc"
    return Record(kind, host_time_ns, payload), end


def iter_records(data: bytes, stats: ReadStats | None = None) -> Iterator[Record]:
    """Every intact record of a recording's bytes; damage is counted in ``stats``."""
    stats = stats if stats is not None else ReadStats()
    if not data.startswith(FILE_HEADER):
        # A file cut inside its own header holds no records yet; that is not an error.
        if FILE_HEADER.startswith(data):
            if data:
                stats.problems["truncated_tail"] += 1
            return
        raise ValueError("not a beaconnav recording (bad file header)")
    offset = len(FILE_HEADER)
    while offset < len(data):
        parsed = _parse_at(data, offset)
        if not isinstance(parsed, str):
            record, offset = parsed
            stats.records += 1
            yield record
            continue
        # Damage: look for the next record that parses. None -> the tail was torn.
        resume = data.find(RECORD_MAGIC, offset + 1)
        while resume != -1 and isinstance(_parse_at(data, resume), str):
            resume = data.find(RECORD_MAGIC, resume + 1)
        if resume == -1:
            stats.problems["truncated_tail" if parsed == "truncated" else "damaged_tail"] += 1
            stats.skipped_bytes += len(data) - offset
            return
        stats.problems["damaged_record"] += 1
        stats.skipped_bytes += resume - offset
        offset = resume


def read_recording(path: str | os.PathLike[str]) -> tuple[list[Record], ReadStats]:
    """All intact records of a recording file; InputFileError if it is not one."""
    source = Path(path)
    try:
        data = source.read_bytes()
    except FileNotFoundError:
        raise InputFileError(source, "recording does not exist") from None
    except OSError as error:
        raise InputFileError(source, f"cannot read recording: {error.strerror}") from None
    stats = ReadStats()
    try:
        records = list(iter_records(data, stats))
    except ValueError as error:
        raise InputFileError(source, str(error)) from None
    return records, stats
