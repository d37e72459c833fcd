"""Codec behaviour beyond the vectors: error kinds, validation, independent reference check."""

from __future__ import annotations

import pytest

from beaconnav.protocol import (
    EncodeError,
    FrameError,
    StreamDecoder,
    crc16_ccitt_false,
    decode_frame,
    encode_frame,
    encode_payload,
)
from beaconnav.protocol.codec import frame_payload

RANGE = {
    "t_us": 1,
    "beacon_id": 3,
    "seq": 7,
    "tof_us": 2915.5,
    "range_mm": 1000.25,
    "temperature_cC": 2150,
    "flags": 0,
}


def reference_cobs_decode(data: bytes) -> bytes:
    """Textbook COBS decoding, written independently of the `cobs` package."""
    out = bytearray()
    i = 0
    while i < len(data):
        code = data[i]
        assert code != 0
        out += data[i + 1 : i + code]
        i += code
        if code != 0xFF and i < len(data):
            out.append(0)
    return bytes(out)


def reference_crc16(data: bytes) -> int:
    crc = 0xFFFF
    for byte in data:
        crc ^= byte << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1021) & 0xFFFF if crc & 0x8000 else (crc << 1) & 0xFFFF
    return crc


def test_that_the_crc_is_ccitt_false() -> None:
    assert crc16_ccitt_false(b"123456789") == 0x29B1 == reference_crc16(b"123456789")


def test_that_a_frame_decodes_with_an_independent_cobs_and_crc() -> None:
    wire = encode_frame("RANGE", RANGE)
    assert wire.endswith(b"\x00") and b"\x00" not in wire[:-1]
    raw = reference_cobs_decode(wire[:-1])
    payload, crc = raw[:-2], int.from_bytes(raw[-2:], "little")
    assert reference_crc16(payload) == crc
    assert payload[0] == 0x01


@pytest.mark.parametrize(
    ("wire", "kind"),
    [
        (b"\x05\x01\x02\x00", "cobs"),
        (b"\x02\x01\x00", "short"),
        (frame_payload(b"\xee\x01\x02"), "unknown_type"),
        (frame_payload(b"\x01\x02\x03"), "length"),
    ],
)
def test_that_each_malformed_frame_is_rejected_with_its_kind(wire: bytes, kind: str) -> None:
    with pytest.raises(FrameError) as caught:
        decode_frame(wire)
    assert caught.value.kind == kind


def test_that_a_corrupted_crc_is_counted_and_the_next_frame_survives() -> None:
    good = encode_frame("RANGE", RANGE)
    payload = encode_payload("RANGE", RANGE)
    bad_crc = (crc16_ccitt_false(payload) ^ 1).to_bytes(2, "little")
    from cobs import cobs

    corrupted = cobs.encode(payload + bad_crc) + b"\x00"
    decoder = StreamDecoder()
    frames = decoder.feed(corrupted + good)
    assert len(frames) == 1
    assert decoder.errors["crc"] == 1


def test_that_a_long_run_without_delimiters_counts_as_oversize() -> None:
    decoder = StreamDecoder()
    assert decoder.feed(b"\x55" * 1000 + b"\x00") == []
    assert decoder.errors["oversize"] == 1
    assert len(decoder.feed(encode_frame("RANGE", RANGE))) == 1


@pytest.mark.parametrize(
    ("fields", "message"),
    [
        ({**RANGE, "beacon_id": 256}, "outside u8"),
        ({**RANGE, "temperature_cC": 1.5}, "not an integer"),
        ({**RANGE, "tof_us": float("nan")}, "not finite"),
        ({k: v for k, v in RANGE.items() if k != "seq"}, "missing fields ['seq']"),
        ({**RANGE, "extra": 1}, "unknown ['extra']"),
    ],
)
def test_that_encoding_bad_fields_says_which(fields: dict[str, object], message: str) -> None:
    with pytest.raises(EncodeError, match=message.replace("[", r"\[").replace("]", r"\]")):
        encode_frame("RANGE", fields)


def test_that_fixed_point_fields_round_to_the_nearest_sixteenth() -> None:
    fields = {**RANGE, "range_mm": 1000.03}
    assert decode_frame(encode_frame("RANGE", fields)).fields["range_mm"] == 1000.0


def test_that_every_golden_vector_passes_an_independent_cobs_and_crc_check() -> None:
    import json
    from pathlib import Path

    from beaconnav.protocol import MESSAGES

    ids = {m.type_id: name for name, m in MESSAGES.items() if m.transport == "host_link"}
    vectors_dir = Path(__file__).resolve().parents[2] / "protocol" / "vectors"
    count = 0
    for path in sorted(vectors_dir.glob("*.json")):
        for vector in json.loads(path.read_text(encoding="utf-8")):
            wire = bytes.fromhex(vector["wire_hex"])
            assert wire[-1] == 0 and 0 not in wire[:-1], vector["name"]
            raw = reference_cobs_decode(wire[:-1])
            payload, crc = raw[:-2], int.from_bytes(raw[-2:], "little")
            assert reference_crc16(payload) == crc, vector["name"]
            assert ids[payload[0]] == vector["type"], vector["name"]
            count += 1
    assert count >= 19


def test_that_range_and_odometry_vectors_have_the_documented_byte_layout() -> None:
    """Field offsets and endianness written out by hand from protocol/README.md, independent
    of the generated tables (the vectors themselves were produced by the Python encoder)."""
    import json
    import struct
    from pathlib import Path

    vectors_dir = Path(__file__).resolve().parents[2] / "protocol" / "vectors"
    layouts = {
        # type byte, t_us u32, beacon_id u8, seq u16, tof_us u32/16, range_mm u32/16,
        # temperature_cC i16, flags u8
        "range.json": (
            "<BIBHIIhB",
            ["t_us", "beacon_id", "seq", "tof_us", "range_mm", "temperature_cC", "flags"],
            0x01,
        ),
        "odometry.json": ("<BIhhh", ["t_us", "dx_mm", "dy_mm", "dtheta_mrad"], 0x03),
        "range_timeout.json": ("<BIBHB", ["t_us", "beacon_id", "seq", "reason"], 0x02),
    }
    for filename, (layout, names, type_id) in layouts.items():
        for vector in json.loads((vectors_dir / filename).read_text(encoding="utf-8")):
            raw = reference_cobs_decode(bytes.fromhex(vector["wire_hex"])[:-1])[:-2]
            assert len(raw) == struct.calcsize(layout), vector["name"]
            type_byte, *values = struct.unpack(layout, raw)
            assert type_byte == type_id
            fields = dict(zip(names, values, strict=True))
            for fixed_point in ("tof_us", "range_mm"):
                if fixed_point in fields:
                    fields[fixed_point] = fields[fixed_point] / 16
            assert fields == vector["fields"], vector["name"]


def _host_link_vectors() -> list[dict[str, object]]:
    import json
    from pathlib import Path

    folder = Path(__file__).resolve().parents[2] / "protocol" / "vectors"
    return [v for path in sorted(folder.glob("*.json")) for v in json.loads(path.read_text())]


@pytest.mark.parametrize("vector", _host_link_vectors(), ids=lambda v: str(v["name"]))
def test_that_as_received_gives_what_decoding_the_encoded_frame_gives(
    vector: dict[str, object],
) -> None:
    from beaconnav.protocol import as_received

    kind, fields = str(vector["type"]), dict(vector["fields"])  # type: ignore[call-overload]

    assert as_received(kind, fields) == decode_frame(encode_frame(kind, fields))


def test_that_as_received_rounds_fixed_point_to_the_wire_step_and_checks_ranges() -> None:
    from beaconnav.protocol import as_received

    received = as_received("RANGE", {**RANGE, "range_mm": 1000.05, "tof_us": 2915.49})

    assert received.fields["range_mm"] == 1000.0625  # 1000 + 1/16
    assert received.fields["tof_us"] == 2915.5
    assert received == decode_frame(encode_frame("RANGE", received.fields))
    with pytest.raises(EncodeError, match="seq"):
        as_received("RANGE", {**RANGE, "seq": 65536})
    with pytest.raises(EncodeError, match="missing fields"):
        as_received("RANGE", {k: v for k, v in RANGE.items() if k != "flags"})
