"""Host-link framing: ``COBS(payload || crc16_le) || 0x00`` with CRC-16/CCITT-FALSE.

The payload is one type byte followed by the message's fields, little-endian, as listed in
protocol/spec.yaml. Message layouts come from the generated ``_spec`` tables; this module only
knows how to pack a field list, so the spec stays the single source of truth.
"""

from __future__ import annotations

import collections
import math
import struct
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any

from cobs import cobs
from crc import Calculator, Crc16

from beaconnav.protocol import _spec
from beaconnav.protocol.defs import SCALAR_TYPES, FieldDef, MessageDef

#: CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF, no reflection, no final xor), catalogued as
#: CRC-16/IBM-3740 in the `crc` package.
_CRC16 = Calculator(Crc16.IBM_3740.value, optimized=True)

ERROR_KINDS = ("oversize", "cobs", "short", "crc", "unknown_type", "length", "value")


def crc16_ccitt_false(data: bytes) -> int:
    return int(_CRC16.checksum(data))


class FrameError(ValueError):
    """A frame that cannot be decoded; ``kind`` is one of ERROR_KINDS."""

    def __init__(self, kind: str, message: str) -> None:
        super().__init__(message)
        self.kind = kind


class EncodeError(ValueError):
    """Fields that do not fit the message definition (missing, extra, out of range)."""


@dataclass(frozen=True)
class Frame:
    type: str
    fields: dict[str, Any]

    def to_json_dict(self) -> dict[str, Any]:
        return {"type": self.type, **self.fields}


class _Layout:
    """Precomputed struct for one message (fixed part) plus an optional str tail."""

    def __init__(self, message: MessageDef) -> None:
        self.message = message
        fixed = [f for f in message.fields if not f.is_str]
        self.tail: FieldDef | None = next((f for f in message.fields if f.is_str), None)
        codes = "".join(
            (str(f.count) if f.count != 1 else "") + SCALAR_TYPES[f.type][0] for f in fixed
        )
        self.struct = struct.Struct("<" + codes)
        self.fixed_fields = fixed
        self.fixed_len = 1 + self.struct.size
        self.max_len = self.fixed_len + (self.tail.max_len if self.tail else 0)

    def pack_check(self, values: Mapping[str, Any]) -> None:
        """The checks ``pack`` makes besides value ranges: field names, counts, the text."""
        expected = set(self.message.field_names)
        given = set(values)
        if given != expected:
            missing = sorted(expected - given)
            extra = sorted(given - expected)
            raise EncodeError(f"{self.message.name}: missing fields {missing}, unknown {extra}")
        for f in self.fixed_fields:
            if f.count != 1 and len(list(values[f.name])) != f.count:
                raise EncodeError(f"{self.message.name}.{f.name}: needs {f.count} values")
        if self.tail is not None:
            text = values[self.tail.name]
            if not isinstance(text, str):
                raise EncodeError(f"{self.message.name}.{self.tail.name}: needs a string")
            encoded = text.encode("utf-8")
            if len(encoded) > self.tail.max_len:
                raise EncodeError(
                    f"{self.message.name}.{self.tail.name}: {len(encoded)} bytes > "
                    f"{self.tail.max_len}"
                )

    def pack(self, values: Mapping[str, Any]) -> bytes:
        self.pack_check(values)
        flat: list[int] = []
        for f in self.fixed_fields:
            raw = values[f.name]
            items = list(raw) if f.count != 1 else [raw]
            for item in items:
                flat.append(_to_wire_int(self.message.name, f, item))
        payload = bytes([self.message.type_id]) + self.struct.pack(*flat)
        if self.tail is not None:
            payload += values[self.tail.name].encode("utf-8")
        return payload

    def as_received(self, values: Mapping[str, Any]) -> dict[str, Any]:
        """``unpack(pack(values))`` field by field, without the bytes (see :func:`as_received`)."""
        self.pack_check(values)
        fields: dict[str, Any] = {}
        for f in self.message.fields:
            raw = values[f.name]
            if f.is_str:
                fields[f.name] = raw
            elif f.count != 1:
                fields[f.name] = [
                    _from_wire_int(f, _to_wire_int(self.message.name, f, item)) for item in raw
                ]
            else:
                fields[f.name] = _from_wire_int(f, _to_wire_int(self.message.name, f, raw))
        return fields

    def unpack(self, payload: bytes) -> dict[str, Any]:
        if not self.fixed_len <= len(payload) <= self.max_len:
            raise FrameError(
                "length",
                f"{self.message.name} payload is {len(payload)} bytes, expected "
                + (
                    f"{self.fixed_len}"
                    if self.fixed_len == self.max_len
                    else f"{self.fixed_len}..{self.max_len}"
                ),
            )
        flat = iter(self.struct.unpack_from(payload, 1))
        fields: dict[str, Any] = {}
        for f in self.message.fields:
            if f.is_str:
                raw = payload[self.fixed_len :]
                try:
                    fields[f.name] = raw.decode("utf-8")
                except UnicodeDecodeError:
                    raise FrameError("value", f"{self.message.name}.{f.name}: not UTF-8") from None
            elif f.count != 1:
                fields[f.name] = [_from_wire_int(f, next(flat)) for _ in range(f.count)]
            else:
                fields[f.name] = _from_wire_int(f, next(flat))
        return fields


def _to_wire_int(message: str, f: FieldDef, value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise EncodeError(f"{message}.{f.name}: {value!r} is not a number")
    if isinstance(value, float) and not math.isfinite(value):
        raise EncodeError(f"{message}.{f.name}: {value!r} is not finite")
    if f.frac_bits:
        scaled = round(value * (1 << f.frac_bits))
    elif isinstance(value, float):
        if not value.is_integer():
            raise EncodeError(f"{message}.{f.name}: {value!r} is not an integer")
        scaled = int(value)
    else:
        scaled = value
    _, _, lo, hi = SCALAR_TYPES[f.type]
    if not lo <= scaled <= hi:
        raise EncodeError(f"{message}.{f.name}: {value!r} outside {f.type} range")
    return int(scaled)


def _from_wire_int(f: FieldDef, raw: int) -> int | float:
    if f.frac_bits:
        return raw / (1 << f.frac_bits)
    return raw


LAYOUTS: dict[str, _Layout] = {name: _Layout(m) for name, m in _spec.MESSAGES.items()}
_HOST_BY_ID: dict[int, _Layout] = {
    layout.message.type_id: layout
    for layout in LAYOUTS.values()
    if layout.message.transport == "host_link"
}
#: Longest encoded frame without its delimiter: payload + CRC, plus COBS overhead.
MAX_ENCODED_LEN = _spec.HOST_LINK_MAX_PAYLOAD + 2 + 1 + (_spec.HOST_LINK_MAX_PAYLOAD + 2) // 254


def layout_for(type_name: str, transport: str) -> _Layout:
    layout = LAYOUTS.get(type_name)
    if layout is None or layout.message.transport != transport:
        names = sorted(n for n, lay in LAYOUTS.items() if lay.message.transport == transport)
        raise EncodeError(f"unknown {transport} message {type_name!r}; known: {', '.join(names)}")
    return layout


def encode_payload(type_name: str, fields: Mapping[str, Any]) -> bytes:
    """Type byte + packed fields, without CRC or COBS."""
    return layout_for(type_name, "host_link").pack(fields)


def as_received(type_name: str, fields: Mapping[str, Any]) -> Frame:
    """The frame a decoder returns for ``encode_frame(type_name, fields)``, without the bytes.

    Fixed-point fields come back rounded to their wire step and every value is range-checked
    as ``encode_frame`` would; nothing is packed. The simulated world builds its event output
    from these frames, so its events are exactly what a replay of its byte output yields.
    """
    return Frame(type_name, layout_for(type_name, "host_link").as_received(fields))


def frame_payload(payload: bytes) -> bytes:
    crc = crc16_ccitt_false(payload)
    return bytes(cobs.encode(payload + crc.to_bytes(2, "little"))) + b"\x00"


def encode_frame(type_name: str, fields: Mapping[str, Any]) -> bytes:
    """The full wire frame: COBS(payload || crc16_le) followed by the 0x00 delimiter."""
    return frame_payload(encode_payload(type_name, fields))


def decode_payload(payload: bytes) -> Frame:
    if not payload:
        raise FrameError("short", "empty payload")
    layout = _HOST_BY_ID.get(payload[0])
    if layout is None:
        raise FrameError("unknown_type", f"unknown message type 0x{payload[0]:02X}")
    return Frame(layout.message.name, layout.unpack(payload))


def decode_frame(wire: bytes) -> Frame:
    """Decode one frame (the trailing 0x00 is optional). Raises FrameError."""
    body = wire[:-1] if wire.endswith(b"\x00") else wire
    if b"\x00" in body:
        raise FrameError("cobs", "delimiter inside a frame")
    if len(body) > MAX_ENCODED_LEN:
        raise FrameError("oversize", f"frame of {len(body)} bytes > {MAX_ENCODED_LEN}")
    try:
        decoded = bytes(cobs.decode(body))
    except cobs.DecodeError as error:
        raise FrameError("cobs", f"bad COBS: {error}") from None
    if len(decoded) < 3:
        raise FrameError("short", f"{len(decoded)} bytes after COBS, need type + CRC")
    payload, crc_bytes = decoded[:-2], decoded[-2:]
    if crc16_ccitt_false(payload) != int.from_bytes(crc_bytes, "little"):
        raise FrameError("crc", "CRC mismatch")
    return decode_payload(payload)


@dataclass
class StreamDecoder:
    """Turns a byte stream into frames; survives any byte sequence.

    Bytes are collected up to each 0x00 delimiter, keeping at most MAX_ENCODED_LEN of them (a
    longer run cannot be one frame; its head is garbage). A chunk that does not decode whole is
    searched for a valid frame starting later in it, so garbage glued to the front of a frame
    (no delimiter between them) costs only the garbage. Errors are counted by kind in
    ``errors``; ``garbage_bytes`` counts bytes that belonged to no valid frame.
    """

    errors: collections.Counter[str] = field(default_factory=collections.Counter)
    frames: int = 0
    _buffer: bytearray = field(default_factory=bytearray)
    _overflowed: bool = False

    def feed(self, data: bytes | bytearray | Iterable[int]) -> list[Frame]:
        out: list[Frame] = []
        chunk = bytes(data)
        start = 0
        while True:
            end = chunk.find(b"\x00", start)
            piece = chunk[start:] if end < 0 else chunk[start:end]
            self._buffer += piece
            if len(self._buffer) > MAX_ENCODED_LEN:
                drop = len(self._buffer) - MAX_ENCODED_LEN
                del self._buffer[:drop]
                self.errors["garbage_bytes"] += drop
                self._overflowed = True
            if end < 0:
                return out
            frame = self._close_chunk()
            if frame is not None:
                out.append(frame)
            start = end + 1

    def _close_chunk(self) -> Frame | None:
        body = bytes(self._buffer)
        overflowed = self._overflowed
        self._buffer.clear()
        self._overflowed = False
        if not body:
            return None  # back-to-back delimiters are idle fill, not an error
        try:
            frame = decode_frame(body)
        except FrameError as error:
            first_kind = "oversize" if overflowed else error.kind
        else:
            self.frames += 1
            return frame
        for skip in range(1, len(body) - 2):
            try:
                frame = decode_frame(body[skip:])
            except FrameError:
                continue
            self.errors["garbage_bytes"] += skip
            self.errors["resync"] += 1
            self.frames += 1
            return frame
        self.errors[first_kind] += 1
        self.errors["garbage_bytes"] += len(body)
        return None

    def summary(self) -> str:
        kinds = ", ".join(f"{k} {v}" for k, v in sorted(self.errors.items()) if v)
        return f"{self.frames} frames, errors: {kinds or 'none'}"
