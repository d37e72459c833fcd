"""Which protocol fingerprints this host reads, for boards and recordings of older releases.

A board's STATUS carries the fingerprint its firmware was built with. The same fingerprint means
the same wire; a *different* one may still mean the same bytes for everything a board sends
(the fingerprint also changes with host-to-board requests and new enum values), so the
generator keeps every past fingerprint with the layout of a board's frames
(protocol/history.json, protocol/gen/history.py) and works out which ones this host still reads.
"""

from __future__ import annotations

from dataclasses import dataclass

from beaconnav.protocol._history import PAST_FINGERPRINTS
from beaconnav.protocol._spec import FINGERPRINT
from beaconnav.protocol.defs import PastFingerprint


@dataclass(frozen=True)
class Verdict:
    readable: bool
    describe: str  # "protocol fingerprint 0x... (...)": for a log line or an error


def _hex(value: int) -> str:
    return f"0x{value:08x}"


def _name(value: int) -> str:
    return f"protocol fingerprint {_hex(value)}"


def judge_fingerprint(value: int, written_by: str | None = None) -> Verdict:
    """Whether this host reads frames of a board that sends ``value``; ``written_by`` names the
    software that made a recording (its metadata), for the message."""
    origin = f", recorded by {written_by}" if written_by else ""
    if value == FINGERPRINT:
        return Verdict(True, f"{_name(value)} (this host's{origin})")
    past: PastFingerprint | None = PAST_FINGERPRINTS.get(value)
    if past is None:
        return Verdict(
            False,
            f"{_name(value)}{origin}, one no beaconnav this host knows of has spoken; this "
            f"host {_hex(FINGERPRINT)}: update firmware or host",
        )
    since = (
        f"beaconnav as of commit {past.first_commit}"
        if past.first_commit
        else "an earlier beaconnav"
    )
    if past.unreadable_because is None:
        return Verdict(
            True,
            f"{_name(value)} ({since}{origin}; every frame a board sends is laid out as on "
            f"this host's {_hex(FINGERPRINT)})",
        )
    return Verdict(
        False,
        f"{_name(value)} ({since}{origin}): {past.unreadable_because} "
        f"({_hex(FINGERPRINT)}); read it with that version",
    )


def readable_fingerprints() -> frozenset[int]:
    return frozenset(
        {FINGERPRINT}
        | {value for value, past in PAST_FINGERPRINTS.items() if past.unreadable_because is None}
    )
