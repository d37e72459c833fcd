#!/usr/bin/env python3
"""Check that every external tool `make test` and `make demo` use is installed.

    python3 tools/check_tools.py             one line per missing tool, exit 1 if any is missing
    python3 tools/check_tools.py --packages  the Debian packages of tools/tools.txt, one a line

The table is tools/tools.txt (tools/install-deps.sh installs its packages). `make test` runs
this first, so a machine without, say, the libFuzzer runtime fails at once with
"missing libclang-rt-14-dev: apt-get install libclang-rt-14-dev" instead of a linker error
twenty minutes later. Only the standard library: it runs before the venv exists.
"""

from __future__ import annotations

import argparse
import glob
import shutil
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

TABLE = Path(__file__).resolve().with_name("tools.txt")


@dataclass(frozen=True)
class Tool:
    """One row of tools/tools.txt."""

    name: str
    package: str
    check: str  # "exe" or "file:GLOB"
    used_by: str
    line: int


class TableError(Exception):
    """tools/tools.txt does not parse; the message names the line."""


def load_table(path: Path = TABLE) -> list[Tool]:
    tools: list[Tool] = []
    for number, raw in enumerate(path.read_text().splitlines(), start=1):
        text = raw.strip()
        if not text or text.startswith("#"):
            continue
        fields = text.split(None, 3)
        if len(fields) < 3:
            raise TableError(f"{path}:{number}: expected 'name package check [used-by]'")
        name, package, check = fields[:3]
        if check != "exe" and not (check.startswith("file:/") and len(check) > len("file:/")):
            raise TableError(f"{path}:{number}: check must be 'exe' or 'file:/ABSOLUTE/GLOB'")
        tools.append(Tool(name, package, check, fields[3] if len(fields) > 3 else "", number))
    names = [tool.name for tool in tools]
    for tool in tools:
        if names.count(tool.name) > 1:
            raise TableError(f"{path}:{tool.line}: {tool.name} is listed more than once")
    return tools


def packages(tools: Sequence[Tool]) -> list[str]:
    """The Debian packages to install, each once, in table order."""
    return list(dict.fromkeys(tool.package for tool in tools))


def is_present(
    tool: Tool,
    which: Callable[[str], str | None] = shutil.which,
    matches: Callable[[str], list[str]] = glob.glob,
) -> bool:
    if tool.check == "exe":
        return which(tool.name) is not None
    return bool(matches(tool.check.removeprefix("file:")))


def missing_lines(
    tools: Sequence[Tool],
    which: Callable[[str], str | None] = shutil.which,
    matches: Callable[[str], list[str]] = glob.glob,
) -> list[str]:
    """One line per tool that is not installed, saying which package brings it."""
    return [
        f"missing {tool.name}: apt-get install {tool.package}"
        for tool in tools
        if not is_present(tool, which, matches)
    ]


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--packages", action="store_true", help="print the Debian packages")
    parser.add_argument("--table", type=Path, default=TABLE, help="the tool table (tools.txt)")
    args = parser.parse_args(argv)
    try:
        tools = load_table(args.table)
    except (OSError, TableError) as error:
        print(f"check_tools: {error}", file=sys.stderr)
        return 2
    if args.packages:
        print("\n".join(packages(tools)))
        return 0
    missing = missing_lines(tools)
    for line in missing:
        print(line, file=sys.stderr)
    if missing:
        print(
            f"check_tools: {len(missing)} of {len(tools)} tools missing (tools/tools.txt)",
            file=sys.stderr,
        )
        return 1
    print(f"check_tools: all {len(tools)} tools present (tools/tools.txt)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
