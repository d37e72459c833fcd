"""Every protocol fingerprint beaconnav has spoken, and whether this host still reads its frames.

A board sends its fingerprint in STATUS, and a recording keeps the board's bytes as they came,
so a recording made a year ago carries the fingerprint of that year's firmware. The fingerprint
changes with *any* wire change, including ones that leave every frame a board sends exactly as
it was (a new host-to-board request such as CALIBRATION, a new enum). So this host keeps a
registry, ``protocol/history.json``, of every fingerprint with the layout of what a board sends
under it ("recorded layout": the robot-to-host messages, their CAN mapping, the payload limit,
the enum and flag values), and decides per fingerprint:

- readable: every message, field, CAN part and enum value of the old layout is the same in
  this host's spec (this spec may add messages and values): decode, replay and localize read
  the recording as if it were new;
- not readable: the first difference is named, and the host refuses with one line;
- unknown (not in the registry): refused too.

The registry is append-only and maintained by the generator: ``make generate`` adds the current
fingerprint when it is new (the entry has no ``first_commit`` until one is filled in by hand or
by ``--history-from-git``); ``make check-generated`` fails when it is missing. Entries for
fingerprints older than the registry came from ``python -m protocol.gen --history-from-git``,
which reads each committed spec.yaml and the fingerprint the generated code of that commit
carried (what its boards really sent: the fingerprint's own definition changed once).
"""

from __future__ import annotations

import json
import re
import subprocess
from pathlib import Path
from typing import Any

import yaml

ROOT = Path(__file__).resolve().parents[2]
HISTORY_PATH = ROOT / "protocol" / "history.json"
RECORDED_DIRECTION = "robot_to_host"
SPEC_RELATIVE = "protocol/spec.yaml"
GENERATED_PYTHON = "host/beaconnav/protocol/_spec.py"


def recorded_layout(raw: dict[str, Any]) -> dict[str, Any]:
    """What a board sends, from a raw spec.yaml of any version (their layout changed over time:
    enums and bitfields were read from host_link and from the top level)."""
    host_link = raw["host_link"]
    messages = {
        str(name): {
            "type_id": int(body["id"]),
            "fields": [
                [
                    str(f["name"]),
                    str(f["type"]),
                    int(f.get("count", 1)),
                    int(f.get("frac_bits", 0)),
                    int(f.get("max_len", 0)),
                ]
                for f in body["fields"]
            ],
        }
        for name, body in host_link["messages"].items()
        if body.get("direction") == RECORDED_DIRECTION
    }
    can = raw.get("can") or {}
    can_messages = {
        str(name): {
            "key": [str(k) for k in body.get("key", [])],
            "parts": [
                [int(part["offset"]), [str(f) for f in part["fields"]]] for part in body["parts"]
            ],
        }
        for name, body in (can.get("messages") or {}).items()
        if name in messages
    }
    values: dict[str, dict[str, int]] = {}
    for section in (raw, host_link):
        for kind in ("enums", "bitfields"):
            for name, entries in (section.get(kind) or {}).items():
                values[str(name)] = {str(k): int(v) for k, v in entries.items()}
    return {
        "max_payload": int(host_link["max_payload"]),
        "messages": messages,
        "can_default_base_id": int(can.get("default_base_id", 0)),
        "can": can_messages,
        "values": values,
    }


def unreadable_because(old: dict[str, Any], new: dict[str, Any]) -> str | None:
    """None when a host built from ``new`` reads every frame a board of ``old`` sends exactly
    as that board meant it; else the first difference, in a few words."""
    if old["max_payload"] > new["max_payload"]:
        return f"its payloads reach {old['max_payload']} bytes, this host's {new['max_payload']}"
    new_by_id = {m["type_id"]: name for name, m in new["messages"].items()}
    for name, message in old["messages"].items():
        if new_by_id.get(message["type_id"]) != name:
            return f"its type 0x{message['type_id']:02X} ({name}) is not this host's"
        if new["messages"][name]["fields"] != message["fields"]:
            return f"its {name} fields differ from this host's"
    if old["can_default_base_id"] != new["can_default_base_id"]:
        return "its CAN base id differs from this host's"
    for name, mapping in old["can"].items():
        if new["can"].get(name) != mapping:
            return f"its CAN mapping of {name} differs from this host's"
    for group, entries in old["values"].items():
        for entry, value in entries.items():
            if new["values"].get(group, {}).get(entry) != value:
                return f"its {group}.{entry} value differs from this host's"
    return None


def load_history(path: Path = HISTORY_PATH) -> list[dict[str, Any]]:
    if not path.exists():
        return []
    return list(json.loads(path.read_text(encoding="utf-8"))["fingerprints"])


def history_text(entries: list[dict[str, Any]]) -> str:
    body = {
        "about": (
            "Every protocol fingerprint beaconnav boards have sent, oldest first, with the "
            "layout of what a board sends under it. Maintained by `python -m protocol.gen` "
            "(protocol/gen/history.py); append-only."
        ),
        "fingerprints": entries,
    }
    text = json.dumps(body, indent=1)
    # One line per innermost list (a field, a CAN part's field names): a diff shows what changed.
    return re.sub(r"\[[^\[\]{}]*\]", lambda m: " ".join(m.group(0).split()), text) + "\n"


def with_current(
    entries: list[dict[str, Any]], fingerprint: int, layout: dict[str, Any], protocol_version: int
) -> list[dict[str, Any]]:
    """The registry with the current fingerprint in it (appended when new)."""
    text = f"0x{fingerprint:08X}"
    if any(entry["fingerprint"] == text for entry in entries):
        return entries
    return [
        *entries,
        {
            "fingerprint": text,
            "protocol_version": protocol_version,
            "first_commit": None,
            "recorded_layout": layout,
        },
    ]


def _git(*args: str) -> str:
    return subprocess.run(
        ["git", *args], cwd=ROOT, check=True, capture_output=True, text=True
    ).stdout


def _committed_fingerprint(commit: str) -> int | None:
    try:
        text = _git("show", f"{commit}:{GENERATED_PYTHON}")
    except subprocess.CalledProcessError:
        return None
    for line in text.splitlines():
        if line.startswith("FINGERPRINT = "):
            return int(line.split("=", 1)[1].strip(), 0)
    return None


def history_from_git() -> list[dict[str, Any]]:
    """One entry per fingerprint the committed generated code carried, oldest first."""
    entries: list[dict[str, Any]] = []
    seen: set[int] = set()
    commits = _git("log", "--reverse", "--format=%h", "--", SPEC_RELATIVE, GENERATED_PYTHON)
    for commit in commits.split():
        fingerprint = _committed_fingerprint(commit)
        if fingerprint is None or fingerprint in seen:
            continue
        raw = yaml.safe_load(_git("show", f"{commit}:{SPEC_RELATIVE}"))
        seen.add(fingerprint)
        entries.append(
            {
                "fingerprint": f"0x{fingerprint:08X}",
                "protocol_version": int(raw["protocol_version"]),
                "first_commit": commit,
                "recorded_layout": recorded_layout(raw),
            }
        )
    return entries


def _python_text(value: str | None) -> str:
    """A string literal in the quotes ruff format keeps (repr() picks single quotes)."""
    return "None" if value is None else json.dumps(value)


def emit_python_history(entries: list[dict[str, Any]], current: dict[str, Any]) -> str:
    """host/beaconnav/protocol/_history.py: the registry as the host reads it."""
    from protocol.gen.emit_python import HEADER

    out = [HEADER, '"""Past protocol fingerprints (protocol/history.json) and whether this host']
    out += ['reads the frames their boards send: see beaconnav.protocol.history."""', ""]
    out += ["from __future__ import annotations", ""]
    out += ["from beaconnav.protocol.defs import PastFingerprint", ""]
    out.append("PAST_FINGERPRINTS: dict[int, PastFingerprint] = {")
    for entry in entries:
        value = int(entry["fingerprint"], 16)
        reason = unreadable_because(entry["recorded_layout"], current)
        out.append(f"    0x{value:08X}: PastFingerprint(")
        out.append(f"        fingerprint=0x{value:08X},")
        out.append(f"        protocol_version={int(entry['protocol_version'])},")
        out.append(f"        first_commit={_python_text(entry['first_commit'])},")
        out.append(f"        unreadable_because={_python_text(reason)},")
        out.append("    ),")
    out.append("}")
    return "\n".join(out) + "\n"
