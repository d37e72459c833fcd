"""Shapes of the generated protocol tables (see ``_spec.py``, generated from protocol/spec.yaml)."""

from __future__ import annotations

from dataclasses import dataclass

# type name -> (struct code, size in bytes, min, max)
SCALAR_TYPES: dict[str, tuple[str, int, int, int]] = {
    "u8": ("B", 1, 0, 0xFF),
    "u16": ("H", 2, 0, 0xFFFF),
    "u32": ("I", 4, 0, 0xFFFFFFFF),
    "i8": ("b", 1, -0x80, 0x7F),
    "i16": ("h", 2, -0x8000, 0x7FFF),
    "i32": ("i", 4, -0x80000000, 0x7FFFFFFF),
}


@dataclass(frozen=True)
class FieldDef:
    name: str
    type: str
    count: int = 1
    frac_bits: int = 0
    max_len: int = 0

    @property
    def is_str(self) -> bool:
        return self.type == "str"


@dataclass(frozen=True)
class MessageDef:
    name: str
    transport: str  # "host_link" or "radio"
    type_id: int
    direction: str
    fields: tuple[FieldDef, ...]

    @property
    def field_names(self) -> tuple[str, ...]:
        return tuple(f.name for f in self.fields)


@dataclass(frozen=True)
class CanPartDef:
    offset: int
    fields: tuple[str, ...]


@dataclass(frozen=True)
class CanDef:
    message: str
    key: tuple[str, ...]
    parts: tuple[CanPartDef, ...]


@dataclass(frozen=True)
class PastFingerprint:
    """A protocol fingerprint boards have sent (protocol/history.json), as this host sees it."""

    fingerprint: int
    protocol_version: int
    first_commit: str | None  # the commit whose generated code first carried it, if known
    unreadable_because: str | None  # None: this host reads every frame such a board sends
