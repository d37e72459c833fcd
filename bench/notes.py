"""Hand-written notes in a results file survive re-running its benchmark.

A results file is the benchmark's output followed, optionally, by a section that starts with a
line ``## Changes`` (why the numbers moved, written by whoever changed them). A re-run
replaces the measured part and keeps that section.
"""

from __future__ import annotations

from pathlib import Path

from beaconnav.fileio import write_text_atomic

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


def write_results(path: Path, text: str) -> None:
    """Write a benchmark's results file: ``text`` and the file's ``## Changes`` section, whole
    or not at all (``beaconnav.fileio.write_text_atomic``), its directory made if missing."""
    path.parent.mkdir(parents=True, exist_ok=True)
    write_text_atomic(path, with_notes(path, text))
