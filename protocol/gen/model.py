"""Load and check protocol/spec.yaml into a small typed model, and compute its fingerprint."""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

SPEC_PATH = Path(__file__).resolve().parent.parent / "spec.yaml"

# type name -> (size in bytes, signed, C type, struct code)
SCALARS: dict[str, tuple[int, bool, str, str]] = {
    "u8": (1, False, "uint8_t", "B"),
    "u16": (2, False, "uint16_t", "H"),
    "u32": (4, False, "uint32_t", "I"),
    "i8": (1, True, "int8_t", "b"),
    "i16": (2, True, "int16_t", "h"),
    "i32": (4, True, "int32_t", "i"),
}
TRANSPORTS = ("radio", "host_link")
CONSTANT_GROUPS = ("timing", "sound", "range", "link", "analog")
# Name suffix -> unit, longest first (a constant's name must end in one of these).
UNITS: tuple[tuple[str, str], ...] = (
    ("_mm_per_s", "mm/s"),
    ("_baud", "baud"),
    ("_us", "us"),
    ("_mm", "mm"),
    ("_cC", "cC (0.01 C)"),
    ("_mV", "mV"),
)
# Units whose case is part of their meaning keep it in the generated symbol (mV is not MV).
CASED_UNITS = ("_cC", "_mV")


class SpecError(ValueError):
    pass


def python_symbol(constant: Constant) -> str:
    """GROUP_NAME in upper case except the unit, which keeps its case (SOUND_..._TEMPERATURE_cC)."""
    name = constant.name
    keep = next((unit for unit in CASED_UNITS if name.endswith(unit)), "")
    stem = name[: len(name) - len(keep)]
    return f"{constant.group}_{stem}".upper() + keep


@dataclass(frozen=True)
class Field:
    name: str
    type: str
    count: int = 1
    frac_bits: int = 0
    max_len: int = 0
    doc: str = ""

    @property
    def is_str(self) -> bool:
        return self.type == "str"

    @property
    def size(self) -> int:
        """Fixed wire size (a str field's is 0: it takes the rest of the payload)."""
        return 0 if self.is_str else SCALARS[self.type][0] * self.count

    @property
    def c_name(self) -> str:
        return f"{self.name}_q{self.frac_bits}" if self.frac_bits else self.name

    def canonical(self) -> list[Any]:
        return [self.name, self.type, self.count, self.frac_bits, self.max_len]


@dataclass(frozen=True)
class Message:
    name: str
    transport: str
    type_id: int
    direction: str
    fields: tuple[Field, ...]
    doc: str = ""

    @property
    def fixed_len(self) -> int:
        """Payload length including the type byte, without any str tail."""
        return 1 + sum(f.size for f in self.fields)

    @property
    def max_len(self) -> int:
        return self.fixed_len + sum(f.max_len for f in self.fields if f.is_str)

    def field(self, name: str) -> Field:
        for candidate in self.fields:
            if candidate.name == name:
                return candidate
        raise KeyError(name)

    def canonical(self) -> list[Any]:
        return [self.transport, self.name, self.type_id, [f.canonical() for f in self.fields]]


@dataclass(frozen=True)
class CanPart:
    offset: int
    fields: tuple[str, ...]


@dataclass(frozen=True)
class CanMapping:
    message: str
    key: tuple[str, ...]
    parts: tuple[CanPart, ...]


@dataclass(frozen=True)
class Constant:
    """One value of the spec's `constants` section (or a derived one), e.g. timing.guard_us."""

    group: str
    name: str
    value: int
    doc: str

    @property
    def unit(self) -> str:
        """The unit the name ends in (`_us` -> us, `_cC` -> cC, `_mm_per_s` -> mm/s)."""
        for suffix, unit in UNITS:
            if self.name.endswith(suffix):
                return unit
        raise SpecError(f"constants.{self.group}.{self.name}: the name does not end in a unit")


@dataclass
class Spec:
    protocol_version: int
    messages: dict[str, Message]
    max_payload: dict[str, int]
    can_default_base_id: int
    can: dict[str, CanMapping]
    can_request_stream_offset: int
    constants: list[Constant]
    derived: list[Constant]
    bitfields: dict[str, dict[str, int]]
    enums: dict[str, dict[str, int]]
    fingerprint: int = 0
    source_text: str = field(default="", repr=False)

    def by_transport(self, transport: str) -> list[Message]:
        return [m for m in self.messages.values() if m.transport == transport]

    def constant(self, group: str, name: str) -> int:
        for candidate in self.constants + self.derived:
            if candidate.group == group and candidate.name == name:
                return candidate.value
        raise KeyError(f"{group}.{name}")


def _field(raw: dict[str, Any], where: str) -> Field:
    unknown = set(raw) - {"name", "type", "count", "frac_bits", "max_len", "doc"}
    if unknown:
        raise SpecError(f"{where}: unknown keys {sorted(unknown)}")
    ftype = raw["type"]
    if ftype != "str" and ftype not in SCALARS:
        raise SpecError(f"{where}: unknown type {ftype!r}")
    result = Field(
        name=str(raw["name"]),
        type=ftype,
        count=int(raw.get("count", 1)),
        frac_bits=int(raw.get("frac_bits", 0)),
        max_len=int(raw.get("max_len", 0)),
        doc=" ".join(str(raw.get("doc", "")).split()),
    )
    if result.is_str and result.max_len <= 0:
        raise SpecError(f"{where}: str field needs max_len")
    if result.frac_bits and (result.count != 1 or result.is_str):
        raise SpecError(f"{where}: frac_bits only on scalar fields")
    return result


def load_spec(path: Path = SPEC_PATH) -> Spec:
    text = path.read_text(encoding="utf-8")
    raw = yaml.safe_load(text)
    messages: dict[str, Message] = {}
    max_payload: dict[str, int] = {}
    ids: dict[tuple[str, int], str] = {}
    for transport in TRANSPORTS:
        section = raw[transport]
        max_payload[transport] = int(section["max_payload"])
        for name, body in section["messages"].items():
            if name in messages:
                raise SpecError(f"message {name} defined twice")
            fields = tuple(_field(f, f"{name}.fields[{i}]") for i, f in enumerate(body["fields"]))
            if len({f.name for f in fields}) != len(fields):
                raise SpecError(f"{name}: duplicate field names")
            strs = [i for i, f in enumerate(fields) if f.is_str]
            if strs and strs != [len(fields) - 1]:
                raise SpecError(f"{name}: a str field must be the last one")
            message = Message(
                name=name,
                transport=transport,
                type_id=int(body["id"]),
                direction=str(body["direction"]),
                fields=fields,
                doc=" ".join(str(body.get("doc", "")).split()),
            )
            key = (transport, message.type_id)
            if key in ids:
                raise SpecError(
                    f"{name}: type id {message.type_id:#04x} already used by {ids[key]}"
                )
            ids[key] = name
            if message.max_len > max_payload[transport]:
                raise SpecError(
                    f"{name}: payload {message.max_len} B exceeds {transport} maximum "
                    f"{max_payload[transport]} B"
                )
            messages[name] = message

    can_raw = raw["can"]
    can: dict[str, CanMapping] = {}
    offsets: set[int] = set()
    for name, body in can_raw["messages"].items():
        if name not in messages or messages[name].transport != "host_link":
            raise SpecError(f"can: {name} is not a host-link message")
        message = messages[name]
        parts = tuple(
            CanPart(int(p["offset"]), tuple(str(x) for x in p["fields"])) for p in body["parts"]
        )
        key = tuple(str(k) for k in body.get("key", []))
        covered: set[str] = set()
        for part in parts:
            if part.offset in offsets:
                raise SpecError(f"can: offset {part.offset} used twice")
            offsets.add(part.offset)
            size = 0
            for fname in part.fields:
                try:
                    fdef = message.field(fname)
                except KeyError:
                    raise SpecError(f"can: {name} has no field {fname}") from None
                if fdef.is_str:
                    raise SpecError(f"can: {name}.{fname}: str fields cannot go on CAN")
                size += fdef.size
                covered.add(fname)
            if size > 8:
                raise SpecError(f"can: {name} part at offset {part.offset} is {size} B > 8")
            if part is not parts[0] and not set(key) <= set(part.fields):
                raise SpecError(f"can: {name} part at offset {part.offset} lacks key {key}")
        missing = {f.name for f in message.fields} - covered
        if missing:
            raise SpecError(f"can: {name} does not carry {sorted(missing)}")
        can[name] = CanMapping(name, key, parts)
    request_stream_offset = int(can_raw["request_stream_offset"])
    if request_stream_offset in offsets:
        raise SpecError(f"can: request_stream_offset {request_stream_offset} is a message's offset")

    constants = _constants(raw.get("constants"))
    hl = raw["host_link"]
    spec = Spec(
        protocol_version=int(raw["protocol_version"]),
        messages=messages,
        max_payload=max_payload,
        can_default_base_id=int(can_raw["default_base_id"]),
        can=can,
        can_request_stream_offset=request_stream_offset,
        constants=constants,
        derived=[],
        bitfields={k: dict(v) for k, v in hl.get("bitfields", {}).items()},
        enums={k: dict(v) for k, v in hl.get("enums", {}).items()},
        source_text=text,
    )
    from protocol.gen.derived import derive  # derived values need the loaded constants

    spec.derived = derive(spec)
    spec.fingerprint = fingerprint(spec)
    return spec


def _constants(raw: Any) -> list[Constant]:
    if not isinstance(raw, dict) or set(raw) != set(CONSTANT_GROUPS):
        raise SpecError(f"constants: needs exactly the groups {list(CONSTANT_GROUPS)}")
    constants: list[Constant] = []
    for group in CONSTANT_GROUPS:
        for name, body in raw[group].items():
            where = f"constants.{group}.{name}"
            if not isinstance(body, dict) or set(body) != {"value", "doc"}:
                raise SpecError(f"{where}: needs exactly `value` and `doc`")
            value = body["value"]
            if not isinstance(value, int) or isinstance(value, bool):
                raise SpecError(f"{where}: value must be an integer, not {value!r}")
            doc = " ".join(str(body["doc"]).split())
            if not doc:
                raise SpecError(f"{where}: doc is empty")
            constant = Constant(group, str(name), value, doc)
            _ = constant.unit  # refuses a name without a unit
            constants.append(constant)
    return constants


def fingerprint(spec: Spec) -> int:
    """32-bit hash of everything that decides the bytes on a wire (like MAVLink's CRC_EXTRA).

    Docs and comments are left out, so rewording a description does not break compatibility;
    a renamed field, a changed type or id, a moved CAN field, a renumbered enum value or flag
    bit, or a new message does. The `constants` section is not in it (spec.yaml says why):
    those values are behaviour, pinned by the firmware and host tests, not the meaning of bytes.
    """
    canonical = {
        "version": spec.protocol_version,
        "max_payload": spec.max_payload,
        "messages": [m.canonical() for m in spec.messages.values()],
        # What the values mean is part of the contract too: a renumbered reason or flag bit
        # would be misread as silently as a moved field.
        "enums": spec.enums,
        "bitfields": spec.bitfields,
        "can": [
            [c.message, list(c.key), [[p.offset, list(p.fields)] for p in c.parts]]
            for c in spec.can.values()
        ],
        "can_request_stream_offset": spec.can_request_stream_offset,
    }
    digest = hashlib.sha256(json.dumps(canonical, separators=(",", ":")).encode()).digest()
    return int.from_bytes(digest[:4], "big")
