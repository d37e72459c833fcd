"""CAN mapping: host-link messages as classic 8-byte CAN frames with 11-bit identifiers.

A message is sent as one or more parts, ``id = base_id + offset`` (offsets from the spec), in
offset order. Later parts repeat the message's key fields so a receiver can pair them; the
:class:`CanDecoder` reassembles a message when its last part arrives.

Requests to the robot (CONFIG, CALIBRATION) are not split into parts: they travel as the serial
link's own frames, cut into CAN frames of up to 8 bytes on ``base_id +
CAN_REQUEST_STREAM_OFFSET`` (:func:`request_stream_frames`, :func:`encode_can_request`); the
frame's CRC-16 guards the whole request. The robot answers with ACK's CAN part.
"""

from __future__ import annotations

import collections
import struct
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from beaconnav.protocol import _spec
from beaconnav.protocol.codec import (
    LAYOUTS,
    EncodeError,
    Frame,
    _from_wire_int,
    _to_wire_int,
    encode_frame,
)
from beaconnav.protocol.defs import SCALAR_TYPES, CanDef, FieldDef

MAX_STANDARD_ID = 0x7FF


@dataclass(frozen=True)
class _Part:
    message: str
    index: int
    offset: int
    fields: tuple[FieldDef, ...]
    struct: struct.Struct


def _parts(mapping: CanDef) -> list[_Part]:
    message = LAYOUTS[mapping.message].message
    by_name = {f.name: f for f in message.fields}
    parts = []
    for index, part in enumerate(mapping.parts):
        fields = tuple(by_name[name] for name in part.fields)
        codes = "".join(SCALAR_TYPES[f.type][0] * f.count for f in fields)
        parts.append(_Part(mapping.message, index, part.offset, fields, struct.Struct("<" + codes)))
    return parts


_PARTS: dict[str, list[_Part]] = {name: _parts(m) for name, m in _spec.CAN.items()}
_BY_OFFSET: dict[int, _Part] = {p.offset: p for parts in _PARTS.values() for p in parts}
REQUEST_STREAM_OFFSET = _spec.CAN_REQUEST_STREAM_OFFSET
ID_SPAN = max(*_BY_OFFSET, REQUEST_STREAM_OFFSET) + 1
#: Data bytes of one classic CAN frame.
CAN_MAX_DATA = 8


def _check_base(base_id: int) -> None:
    if not 0 <= base_id <= MAX_STANDARD_ID - ID_SPAN + 1:
        raise ValueError(
            f"CAN base id 0x{base_id:X} leaves no room for {ID_SPAN} ids "
            f"below 0x{MAX_STANDARD_ID:X}"
        )


def encode_can(
    type_name: str, fields: Mapping[str, Any], base_id: int = _spec.CAN_DEFAULT_BASE_ID
) -> list[tuple[int, bytes]]:
    """``[(arbitration_id, data), ...]`` for one message, in the order they must be sent."""
    _check_base(base_id)
    if type_name not in _PARTS:
        raise EncodeError(f"{type_name} has no CAN mapping; mapped: {', '.join(sorted(_PARTS))}")
    LAYOUTS[type_name].pack(fields)  # validates names and ranges the same way as serial
    out = []
    for part in _PARTS[type_name]:
        flat = [_to_wire_int(type_name, f, fields[f.name]) for f in part.fields]
        out.append((base_id + part.offset, part.struct.pack(*flat)))
    return out


def request_stream_frames(
    wire: bytes, base_id: int = _spec.CAN_DEFAULT_BASE_ID
) -> list[tuple[int, bytes]]:
    """Serial-link wire bytes (whole frames) as CAN frames on the request stream id, in order."""
    _check_base(base_id)
    can_id = base_id + REQUEST_STREAM_OFFSET
    return [(can_id, wire[i : i + CAN_MAX_DATA]) for i in range(0, len(wire), CAN_MAX_DATA)]


def encode_can_request(
    type_name: str, fields: Mapping[str, Any], base_id: int = _spec.CAN_DEFAULT_BASE_ID
) -> list[tuple[int, bytes]]:
    """A host-to-robot request (CONFIG, CALIBRATION) as the CAN frames the robot reads."""
    layout = LAYOUTS.get(type_name)
    if layout is None or layout.message.direction != "host_to_robot":
        raise EncodeError(f"{type_name} is not a request the robot takes over CAN")
    return request_stream_frames(encode_frame(type_name, fields), base_id)


@dataclass
class CanDecoder:
    """Feed received CAN frames; returns a Frame when a message is complete."""

    base_id: int = _spec.CAN_DEFAULT_BASE_ID
    errors: collections.Counter[str] = field(default_factory=collections.Counter)
    frames: int = 0
    _pending: dict[str, tuple[int, dict[str, Any]]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        _check_base(self.base_id)

    def feed(self, arbitration_id: int, data: bytes) -> Frame | None:
        part = _BY_OFFSET.get(arbitration_id - self.base_id)
        if part is None:
            return None  # someone else's traffic on the bus
        if len(data) != part.struct.size:
            self.errors["length"] += 1
            return None
        values = dict(
            zip((f.name for f in part.fields), part.struct.unpack(bytes(data)), strict=True)
        )
        decoded = {f.name: _from_wire_int(f, values[f.name]) for f in part.fields}
        parts = _PARTS[part.message]
        key = _spec.CAN[part.message].key
        if part.index == 0:
            if part.message in self._pending:
                self.errors["incomplete"] += 1
            collected = decoded
        else:
            pending = self._pending.get(part.message)
            if pending is None or pending[0] != part.index - 1:
                self.errors["out_of_order"] += 1
                self._pending.pop(part.message, None)
                return None
            collected = pending[1]
            if any(collected[k] != decoded[k] for k in key):
                self.errors["key_mismatch"] += 1
                self._pending.pop(part.message, None)
                return None
            collected.update(decoded)
        if part.index == len(parts) - 1:
            self._pending.pop(part.message, None)
            message = LAYOUTS[part.message].message
            self.frames += 1
            return Frame(part.message, {name: collected[name] for name in message.field_names})
        self._pending[part.message] = (part.index, collected)
        return None
