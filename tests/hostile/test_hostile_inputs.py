"""Every row of the hostile table (cases.py): the promised exit, one clear line, nothing lost.

For each case: the exit status is the promised one; stderr is exactly the promised number of
lines (one for a refusal) and matches the case's pattern, which names the file, field or
limit; there is no traceback; every file that existed is byte-for-byte intact (unless the case
says the command replaces it); nothing is created but what the case names; no temporary file
is left behind. Each case runs in a forked child whose address space is capped, so a
regression that tries to allocate gigabytes fails here instead of swapping.
"""

from __future__ import annotations

import argparse
import re
from collections.abc import Iterator
from pathlib import Path

import pytest

from beaconnav.cli import COMMANDS, build_parser
from tests.hostile.cases import ALL_CASES, Case
from tests.hostile.harness import Snapshot, leftovers, run_capped


@pytest.mark.parametrize("case", ALL_CASES, ids=[c.id for c in ALL_CASES])
def test_hostile_case(case: Case, world: Path) -> None:
    for name, content in case.files.items():
        path = world / name
        if isinstance(content, bytes):
            path.write_bytes(content)
        else:
            path.write_text(content, encoding="utf-8")
    if case.setup is not None:
        case.setup(world)
    before = Snapshot(world)

    outcome = run_capped(case.argv, world, file_size_limit=case.file_size_limit)

    context = f"stdout:\n{outcome.stdout[-2000:]}\nstderr:\n{outcome.stderr[-4000:]}"
    assert "Traceback" not in outcome.stderr, context
    assert outcome.status == case.status, context
    if case.lines is not None:
        assert len(outcome.stderr_lines) == case.lines, context
    if case.err:
        assert any(re.search(case.err, line) for line in outcome.stderr_lines), context
    if case.status != 0 and case.lines == 1:
        assert outcome.stderr_lines[0].startswith("beaconnav"), context
    changed = [c for c in before.changed() if c.split()[0] not in case.changes]
    assert changed == [], context
    created = [n for n in before.new_files() if n not in case.creates]
    assert created == [], context
    for name in case.creates:
        assert (world / name).exists(), f"{name} was not created\n{context}"
    for name in case.changes:
        assert (world / name).exists(), f"{name} is gone\n{context}"
    assert leftovers(world) == [], context


def test_that_the_table_has_at_least_150_distinct_cases() -> None:
    ids = [c.id for c in ALL_CASES]
    assert len(set(ids)) == len(ids), "case ids must be unique"
    assert len(ids) >= 150


def _parsers(parser: argparse.ArgumentParser) -> Iterator[argparse.ArgumentParser]:
    yield parser
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                yield from _parsers(sub)


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_that_no_option_of_the_command_parses_a_number_with_plain_int_or_float(
    command: str,
) -> None:
    # A plain int() takes 4000 digits and float() takes nan and inf: every number goes through
    # a bounded parse (beaconnav.cli.argtypes / beaconnav.limits), whoever adds the option.
    plain = [
        f"{parser.prog} {'/'.join(action.option_strings) or action.dest}"
        for parser in _parsers(build_parser(command))
        for action in parser._actions
        if action.type in (int, float)
    ]
    assert plain == []
