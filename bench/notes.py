"""Hand-written notes in a results file survive re-running its benchmark.

A results file is the benchmark's output followed, optionally, by a section that starts with a
line ``## Changes`` (why the numbers moved, written by whoever changed them). A re-run
replaces the measured part and keeps that section.
"""

from __future__ import annotations

from pathlib import Path

MARKER = "## Changes"


def with_notes(path: Path, generated: str) -> str:
    """``generated`` plus the ``## Changes`` section of the current ``path`` (if any)."""
    try:
        old = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        return generated
    start = old.find("\n" + MARKER)
    if start < 0:
        return generated
    return generated.rstrip("\n") + "\n" + old[start:]
