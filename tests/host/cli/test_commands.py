"""Lazy command registration: `beaconnav --help` lists every command from the COMMANDS table
without importing the heavy libraries, and each command's own module registers it."""

from __future__ import annotations

import argparse
import json
import pkgutil
import subprocess
import sys

import pytest

import beaconnav.cli
from beaconnav.cli import COMMANDS, build_parser, chosen_command, main

# Libraries that take a large share of a second to import; only commands that use them may.
HEAVY = ("scipy", "matplotlib", "highspy", "shapely", "networkx")


def heavy_modules_after(code: str) -> list[str]:
    """The heavy top-level packages in sys.modules after running code in a fresh interpreter."""
    probe = (
        f"{code}\nimport json, sys\n"
        f"print(json.dumps(sorted({{m.split('.')[0] for m in sys.modules}} & set({HEAVY!r}))))"
    )
    result = subprocess.run(
        [sys.executable, "-c", probe], capture_output=True, text=True, check=True, timeout=120
    )
    found: list[str] = json.loads(result.stdout.splitlines()[-1])
    return found


def subcommands(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    actions = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    return dict(actions[0].choices) if actions else {}


def test_that_the_probe_sees_a_heavy_import() -> None:
    assert heavy_modules_after("import scipy.linalg") == ["scipy"]


def test_that_the_top_parser_imports_no_heavy_library() -> None:
    assert heavy_modules_after("from beaconnav.cli import build_parser; build_parser()") == []


def test_that_decode_imports_no_heavy_library() -> None:
    code = "from beaconnav.cli import build_parser; build_parser('decode')"
    assert heavy_modules_after(code) == []
    assert heavy_modules_after("import beaconnav, beaconnav.cli.cmd_decode") == []


def test_that_help_lists_every_command_with_its_one_line_help(
    capsys: pytest.CaptureFixture[str],
) -> None:
    with pytest.raises(SystemExit) as exit_info:
        main(["--help"])
    assert exit_info.value.code == 0
    listing = " ".join(capsys.readouterr().out.split())  # argparse wraps long help lines
    for name, command in COMMANDS.items():
        assert f"{name} {command.help}" in listing


def test_that_every_command_module_is_in_the_table() -> None:
    modules = {
        f"beaconnav.cli.{info.name}"
        for info in pkgutil.iter_modules(beaconnav.cli.__path__)
        if info.name.startswith("cmd_")
    }
    assert modules == {command.module for command in COMMANDS.values()}


@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_that_each_command_module_registers_its_own_name_and_a_run_function(name: str) -> None:
    command_parser = subcommands(build_parser(name))[name]
    # A command runs `func`; one with actions of its own (maps) has it on each action.
    nested = subcommands(command_parser)
    runners = [p.get_default("func") for p in nested.values()] if nested else []
    assert callable(command_parser.get_default("func")) or (runners and all(map(callable, runners)))


def test_that_a_command_outside_the_table_or_with_its_own_help_is_refused() -> None:
    parser = build_parser()
    (subparsers,) = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    with pytest.raises(ValueError, match=r"not in beaconnav\.cli\.COMMANDS"):
        subparsers.add_parser("teleport")
    with pytest.raises(ValueError, match="belongs in COMMANDS"):
        subparsers.add_parser("decode", help="a second help text")


@pytest.mark.parametrize(
    ("argv", "command"),
    [
        ([], None),
        (["--version"], None),
        (["decode", "-"], "decode"),
        (["-h", "place"], "place"),
        (["score", "--truth", "decode"], "score"),
    ],
)
def test_that_the_chosen_command_is_the_first_word_that_is_not_a_flag(
    argv: list[str], command: str | None
) -> None:
    assert chosen_command(argv) == command


def test_that_an_unknown_command_is_one_usage_error(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exit_info:
        main(["teleport"])
    assert exit_info.value.code == 2
    assert "invalid choice: 'teleport'" in capsys.readouterr().err
