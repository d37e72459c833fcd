"""The generated C, Python and docs must be what protocol/spec.yaml generates today."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
import yaml

from beaconnav.protocol import FINGERPRINT, constants
from protocol.gen.model import load_spec, python_symbol
from protocol.gen.outputs import generated_files

ROOT = Path(__file__).resolve().parents[2]


def test_that_every_generated_file_matches_the_spec() -> None:
    spec = load_spec()
    stale = [
        relative
        for relative, text in generated_files(spec).items()
        if (ROOT / relative).read_text(encoding="utf-8") != text
    ]
    assert stale == [], f"run `make generate`: {stale} drifted from protocol/spec.yaml"


def test_that_the_python_fingerprint_is_the_specs() -> None:
    assert load_spec().fingerprint == FINGERPRINT


def test_that_a_one_byte_change_to_a_message_changes_the_fingerprint_and_the_code(
    tmp_path: Path,
) -> None:
    text = (ROOT / "protocol" / "spec.yaml").read_text(encoding="utf-8")
    changed = text.replace(
        "- {name: dtheta_mrad, type: i16}", "- {name: dtheta_mrad, type: i32}", 1
    )
    assert changed != text
    spec_path = tmp_path / "spec.yaml"
    spec_path.write_text(changed, encoding="utf-8")
    original, modified = load_spec(), load_spec(spec_path)
    assert modified.fingerprint != original.fingerprint
    old_files, new_files = generated_files(original), generated_files(modified)
    for relative in (
        "host/beaconnav/protocol/_spec.py",
        "firmware/lib/protocol/bn_protocol.h",
        "firmware/lib/protocol/bn_protocol.cpp",
    ):
        assert old_files[relative] != new_files[relative], relative


def test_that_rewording_a_doc_string_keeps_the_fingerprint(tmp_path: Path) -> None:
    text = (ROOT / "protocol" / "spec.yaml").read_text(encoding="utf-8")
    changed = text.replace("One measured range.", "One range, as measured.", 1)
    spec_path = tmp_path / "spec.yaml"
    spec_path.write_text(changed, encoding="utf-8")
    assert load_spec(spec_path).fingerprint == load_spec().fingerprint


@pytest.mark.parametrize(
    ("old", "new", "problem"),
    [
        ("id: 0x02\n", "id: 0x01\n", "already used"),
        ("{name: level, type: u8,", "{name: level, type: u9,", "unknown type"),
        ("{offset: 2, fields: [seq, range_mm]}", "{offset: 2, fields: [seq]}", "does not carry"),
    ],
)
def test_that_an_inconsistent_spec_is_refused(
    tmp_path: Path, old: str, new: str, problem: str
) -> None:
    from protocol.gen.model import SpecError

    text = (ROOT / "protocol" / "spec.yaml").read_text(encoding="utf-8")
    assert old in text
    spec_path = tmp_path / "spec.yaml"
    spec_path.write_text(text.replace(old, new, 1), encoding="utf-8")
    with pytest.raises(SpecError, match=problem):
        load_spec(spec_path)


def test_that_renumbering_an_enum_value_changes_the_fingerprint(tmp_path: Path) -> None:
    text = (ROOT / "protocol" / "spec.yaml").read_text(encoding="utf-8")
    changed = text.replace("      TOO_NEAR: 1\n", "      TOO_NEAR: 7\n", 1)
    assert changed != text
    spec_path = tmp_path / "spec.yaml"
    spec_path.write_text(changed, encoding="utf-8")
    assert load_spec(spec_path).fingerprint != load_spec().fingerprint


def _spec_with(tmp_path: Path, change: Callable[[dict[str, Any]], None]) -> Path:
    raw = yaml.safe_load((ROOT / "protocol" / "spec.yaml").read_text(encoding="utf-8"))
    change(raw)
    spec_path = tmp_path / "spec.yaml"
    spec_path.write_text(yaml.safe_dump(raw, sort_keys=False), encoding="utf-8")
    return spec_path


def test_that_every_constant_is_in_the_c_header_the_python_module_and_the_docs() -> None:
    spec = load_spec()
    files = generated_files(spec)
    header = files["firmware/lib/protocol/bn_constants.h"]
    module = files["host/beaconnav/protocol/constants.py"]
    readme = files["protocol/README.md"]
    assert len(spec.constants) >= 20 and len(spec.derived) == 4
    for constant in spec.constants + spec.derived:
        symbol = python_symbol(constant)
        literal = f"{constant.value}UL" if constant.value >= 0 else f"({constant.value}L)"
        assert f"#define BN_{symbol} {literal}\n" in header, symbol
        assert f"\n{symbol}: Final = {constant.value}\n" in module, symbol
        assert f"| `{constant.group}.{constant.name}` | `BN_{symbol}` / `{symbol}` | " in readme
    assert spec.constant("timing", "min_cycle_us") == constants.TIMING_MIN_CYCLE_US


def test_that_changing_a_constant_changes_the_generated_constants_but_not_the_fingerprint(
    tmp_path: Path,
) -> None:
    def longer_guard(raw: dict[str, Any]) -> None:
        raw["constants"]["timing"]["guard_us"]["value"] += 2000
        raw["constants"]["timing"]["default_slot_us"]["value"] += 2000  # still fits the cycle

    original, modified = load_spec(), load_spec(_spec_with(tmp_path, longer_guard))
    # Not in the fingerprint (spec.yaml says why) ...
    assert modified.fingerprint == original.fingerprint
    # ... but in every generated view of it, and the derived cycle follows.
    old_files, new_files = generated_files(original), generated_files(modified)
    for relative in (
        "firmware/lib/protocol/bn_constants.h",
        "host/beaconnav/protocol/constants.py",
        "protocol/README.md",
    ):
        assert old_files[relative] != new_files[relative], relative
    assert (
        old_files["firmware/lib/protocol/bn_protocol.h"]
        == (new_files["firmware/lib/protocol/bn_protocol.h"])
    )
    floor = ("timing", "ping_floor_us")
    assert modified.constant(*floor) == original.constant(*floor) + 2000
    assert modified.constant("timing", "min_cycle_us") == max(
        modified.constant(*floor), modified.constant("timing", "receiver_trigger_interval_us")
    )


def test_that_a_colder_design_temperature_lengthens_the_derived_cycle(tmp_path: Path) -> None:
    def colder(raw: dict[str, Any]) -> None:
        raw["constants"]["sound"]["design_temperature_cC"]["value"] = -3000
        raw["constants"]["timing"]["default_slot_us"]["value"] = 60000  # still fits the cycle

    original, modified = load_spec(), load_spec(_spec_with(tmp_path, colder))
    assert modified.constant("sound", "design_speed_mm_per_s") < original.constant(
        "sound", "design_speed_mm_per_s"
    )
    floor = ("timing", "ping_floor_us")
    assert modified.constant(*floor) > original.constant(*floor)


def test_that_renumbering_a_log_level_changes_the_fingerprint(tmp_path: Path) -> None:
    def swapped(raw: dict[str, Any]) -> None:
        raw["host_link"]["enums"]["LOG_LEVEL"]["ERROR"] = 4

    assert load_spec(_spec_with(tmp_path, swapped)).fingerprint != load_spec().fingerprint


def _set(group: str, name: str, body: Any) -> Callable[[dict[str, Any]], None]:
    def change(raw: dict[str, Any]) -> None:
        raw["constants"][group][name] = body

    return change


def _drop_group(raw: dict[str, Any]) -> None:
    del raw["constants"]["link"]


def _drop_guard(raw: dict[str, Any]) -> None:
    del raw["constants"]["timing"]["guard_us"]


@pytest.mark.parametrize(
    ("change", "problem"),
    [
        (_set("timing", "guard", {"value": 1, "doc": "x"}), "does not end in a unit"),
        (_set("timing", "guard_us", {"value": 1.5, "doc": "x"}), "must be an integer"),
        (_set("timing", "guard_us", {"value": 1}), "exactly `value` and `doc`"),
        (_set("timing", "default_slot_us", {"value": 20000, "doc": "x"}), "shorter than the"),
        (_set("timing", "slot_max_us", {"value": 70000, "doc": "x"}), "<= 65535"),
        (_set("range", "coverage_default_mm", {"value": 7000, "doc": "x"}), "exceeds"),
        (_set("sound", "design_temperature_cC", {"value": -5000, "doc": "x"}), "outside"),
        (_drop_group, "needs exactly the groups"),
        (_drop_guard, "constants.timing.guard_us is missing"),
    ],
)
def test_that_a_bad_constants_section_is_refused(
    tmp_path: Path, change: Callable[[dict[str, Any]], None], problem: str
) -> None:
    from protocol.gen.model import SpecError

    with pytest.raises(SpecError, match=problem):
        load_spec(_spec_with(tmp_path, change))
