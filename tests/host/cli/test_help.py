"""`beaconnav --help` lists every command on one line; every command's --help ends with an
example that names it; shell completion answers for commands and their options."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from beaconnav.cli import COMMANDS


def help_text(*args: str) -> str:
    env = {**os.environ, "COLUMNS": "80"}
    result = subprocess.run(
        [sys.executable, "-m", "beaconnav", *args, "--help"],
        capture_output=True,
        text=True,
        check=True,
        env=env,
        timeout=120,
    )
    return result.stdout


def test_that_the_top_help_gives_each_command_one_line() -> None:
    lines = help_text().splitlines()
    start = lines.index("  COMMAND") + 1
    listed = lines[start : start + len(COMMANDS)]
    assert [line.split()[0] for line in listed] == list(COMMANDS)
    # The next line already belongs to the options: no command's help wrapped.
    assert lines[start + len(COMMANDS)] == ""


@pytest.mark.parametrize("name", list(COMMANDS))
def test_that_every_command_help_ends_with_an_example_of_itself(name: str) -> None:
    text = help_text(name)
    assert "\nexample:\n" in text
    example = text.split("\nexample:\n", 1)[1]
    assert example.lstrip().startswith(f"beaconnav {name} ")


def completions(line: str, tmp_path: Path) -> list[str]:
    """What argcomplete offers for ``line``, as bash's completion hook asks for it."""
    answer = tmp_path / "completions.txt"
    env = {
        **os.environ,
        "_ARGCOMPLETE": "1",
        "_ARGCOMPLETE_IFS": "\n",
        "_ARGCOMPLETE_STDOUT_FILENAME": str(answer),
        "COMP_LINE": line,
        "COMP_POINT": str(len(line)),
    }
    subprocess.run(
        [sys.executable, "-m", "beaconnav"], env=env, capture_output=True, timeout=120, check=True
    )
    return [word.strip() for word in answer.read_text(encoding="utf-8").split("\n") if word]


def test_that_completion_offers_commands_and_a_command_s_options(tmp_path: Path) -> None:
    assert completions("beaconnav sh", tmp_path) == ["sheet"]
    options = completions("beaconnav sheet --pa", tmp_path)
    assert "--paper" in options and "--path" in options
