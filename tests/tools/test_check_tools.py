"""The tool table (tools/tools.txt): checked by `make test`, installed by install-deps.sh, and
complete: every program a makefile recipe, a $(shell ...) or a Python subprocess call runs is in
it, so a new tool cannot be used without the package that brings it on a fresh machine."""

from __future__ import annotations

import ast
import os
import re
import shlex
import stat
import subprocess
from pathlib import Path

import pytest

from tools import check_tools
from tools.check_tools import Tool, load_table, missing_lines, packages

REPO_ROOT = Path(__file__).resolve().parents[2]

# Shell keywords (and `exec`): the next word is still a command.
SHELL_KEYWORDS = frozenset(
    ["if", "then", "else", "elif", "fi", "do", "done", "while", "until", "!", "{", "}", "exec"]
)
# Bash builtins: run by the shell itself, no package needed.
SHELL_BUILTINS = frozenset(
    ["echo", "printf", "cd", "exit", "true", "false", "test", "[", "[[", "set", "export", ":"]
)
SEPARATORS = frozenset([";", "&&", "||", "|", "(", ")", "&", "\n"])
ASSIGNMENT = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*=")


def programs_in_command(command: str) -> set[str]:
    """The programs a shell command line starts (first word of each simple command)."""
    lexer = shlex.shlex(command.replace("\\\n", " "), posix=True, punctuation_chars=True)
    lexer.whitespace_split = True
    found: set[str] = set()
    at_start = True
    for token in lexer:
        if token in SEPARATORS:
            at_start = True
            continue
        if not at_start:
            continue
        if token in SHELL_KEYWORDS or ASSIGNMENT.match(token):
            continue  # the next word is still in command position
        at_start = False
        if token in SHELL_BUILTINS or token.startswith("$") or set(token) <= set("<>&0123456789"):
            continue
        if token.startswith("/"):
            found.add(Path(token).name)
        elif "/" not in token:
            found.add(token)
        # A relative path (tools/install-deps.sh, .venv/bin/ruff, build/fuzz/fuzz_stream) is
        # the project's own script, the venv's or a built artifact: no Debian package.
    return found


def make_dry_run_commands(
    tmp_path: Path, goals: list[str], makefile: Path | None = None
) -> list[str]:
    """Every command `make -n -B GOALS` would run, including the $(shell ...) calls made while
    the makefiles are read (captured by a logging SHELL) and every recursive make."""
    log = tmp_path / "shell.log"
    wrapper = tmp_path / "logging-shell"
    wrapper.write_text(
        '#!/bin/bash\nprintf "%s\\0" "${@: -1}" >> "$BN_SHELL_LOG"\nexec /bin/bash "$@"\n'
    )
    wrapper.chmod(wrapper.stat().st_mode | stat.S_IEXEC)
    command = ["make", "-n", "-B", "--no-print-directory", f"SHELL={wrapper}"]
    # avr.mk writes its flags files while it reads itself: into tmp_path, not build/avr.
    command.append(f"OUT={tmp_path / 'avr'}")
    if makefile is not None:
        command += ["-f", str(makefile)]
    result = subprocess.run(
        [*command, *goals],
        cwd=REPO_ROOT,
        env={**os.environ, "BN_SHELL_LOG": str(log)},
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert result.returncode == 0, result.stderr
    printed = result.stdout.replace("\\\n", " ").splitlines()
    shelled = log.read_text().split("\0") if log.exists() else []
    return [line for line in printed + shelled if line.strip()]


def programs_in_python(paths: list[Path]) -> dict[str, str]:
    """Programs named literally in subprocess calls and shutil.which, with where they are."""
    found: dict[str, str] = {}
    for path in paths:
        tree = ast.parse(path.read_text(), filename=str(path))
        for node in ast.walk(tree):
            if not isinstance(node, ast.Call) or not node.args:
                continue
            func = node.func
            if not (isinstance(func, ast.Attribute) and isinstance(func.value, ast.Name)):
                continue
            called = f"{func.value.id}.{func.attr}"
            first = node.args[0]
            if called == "shutil.which" and isinstance(first, ast.Constant):
                program = first.value
            elif called.startswith("subprocess.") and isinstance(first, ast.List | ast.Tuple):
                head = first.elts[0] if first.elts else None
                program = head.value if isinstance(head, ast.Constant) else None
            else:
                continue
            if isinstance(program, str) and "/" not in program:
                found.setdefault(program, f"{path.relative_to(REPO_ROOT)}:{node.lineno}")
    return found


def project_python_files() -> list[Path]:
    roots = ["host", "tests", "tools", "firmware", "hardware", "protocol", "bench"]
    files = [p for root in roots for p in (REPO_ROOT / root).rglob("*.py")]
    return sorted(p for p in files if "__pycache__" not in p.parts)


# ---------------------------------------------------------------------------- the table


def test_that_the_table_parses_and_names_each_tool_once() -> None:
    tools = load_table()
    assert len({tool.name for tool in tools}) == len(tools)
    assert {"avr-gcc", "clang++", "libclang-rt-14-dev", "socat", "cmake"} <= {t.name for t in tools}


def test_that_install_deps_installs_exactly_the_packages_of_the_table() -> None:
    script = (REPO_ROOT / "tools" / "install-deps.sh").read_text()
    (mapfile_line,) = [line for line in script.splitlines() if line.startswith("mapfile")]
    result = subprocess.run(
        ["bash", "-c", f'{mapfile_line}\nprintf "%s\\n" "${{APT_PACKAGES[@]}}"'],
        cwd=REPO_ROOT,
        capture_output=True,
        text=True,
        check=True,
    )
    assert result.stdout.split() == packages(load_table())
    assert "libclang-rt-14-dev" in result.stdout.split()


def test_that_a_missing_program_is_named_with_the_package_to_install() -> None:
    tools = [Tool("socat", "socat", "exe", "", 1), Tool("cmake", "cmake", "exe", "", 2)]
    present = {"cmake": "/usr/bin/cmake"}
    assert missing_lines(tools, which=present.get) == ["missing socat: apt-get install socat"]


def test_that_a_file_check_looks_for_a_matching_file(tmp_path: Path) -> None:
    (tmp_path / "lib" / "14.0.6").mkdir(parents=True)
    runtime = Tool("rt", "libclang-rt-14-dev", f"file:{tmp_path}/lib/*/libfuzzer.a", "", 1)
    assert missing_lines([runtime]) == ["missing rt: apt-get install libclang-rt-14-dev"]
    (tmp_path / "lib" / "14.0.6" / "libfuzzer.a").write_bytes(b"")
    assert missing_lines([runtime]) == []


def test_that_the_command_fails_loudly_for_a_missing_tool(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    table = tmp_path / "tools.txt"
    table.write_text("# comment\nsh  dash  exe  base\nbn-no-such-tool  bn-pkg  exe  nothing\n")
    assert check_tools.main(["--table", str(table)]) == 1
    err = capsys.readouterr().err
    assert "missing bn-no-such-tool: apt-get install bn-pkg\n" in err
    assert "missing sh" not in err


def test_that_a_malformed_table_line_is_named(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    table = tmp_path / "tools.txt"
    table.write_text("sh dash exe\ncmake cmake which:cmake\n")
    assert check_tools.main(["--table", str(table)]) == 2
    assert f"{table}:2: check must be" in capsys.readouterr().err


def test_that_every_tool_of_the_table_is_installed_here() -> None:
    # make test runs the same check first; here it is also a test of the table's own globs.
    assert missing_lines(load_table()) == []


# ---------------------------------------------------------------------------- no drift


def test_that_the_command_parser_finds_each_program_of_a_compound_line() -> None:
    line = (
        'echo "== x"; if [ -n "a" ]; then FOO=1 clang-format --dry-run a.cpp; fi && '
        "cd build && ctest -j2 2>&1 | tee log | grep -E '^(Done)' || { tail -3 log; exit 1; }"
    )
    assert programs_in_command(line) == {"clang-format", "ctest", "tee", "grep", "tail"}
    assert programs_in_command(".venv/bin/ruff check host >/dev/null; /usr/bin/avr-size x") == {
        "avr-size"
    }


def test_that_the_dry_run_sees_recipes_shell_calls_and_recursive_makes(tmp_path: Path) -> None:
    commands = make_dry_run_commands(tmp_path, ["test"])
    programs = set().union(*(programs_in_command(c) for c in commands))
    # a recipe, a recipe of a recursive make, a $(shell) in the Makefile and one in avr.mk
    assert {"cmake", "avr-objcopy", "clang++", "git", "python3"} <= programs


def test_that_a_program_missing_from_the_table_is_caught(tmp_path: Path) -> None:
    makefile = tmp_path / "drift.mk"
    makefile.write_text(
        "X := $(shell bn-probe-one --version)\nall:\n\t@bn-probe-two -o out && echo $(X)\n"
    )
    commands = make_dry_run_commands(tmp_path, ["all"], makefile=makefile)
    programs = set().union(*(programs_in_command(c) for c in commands))
    names = {tool.name for tool in load_table()}
    assert {"bn-probe-one", "bn-probe-two"} <= programs - names


def test_that_every_program_make_test_and_make_demo_run_is_in_the_table(tmp_path: Path) -> None:
    names = {tool.name for tool in load_table()}
    unlisted: dict[str, str] = {}
    for command in make_dry_run_commands(tmp_path, ["test", "demo", "fuzz", "bench"]):
        for program in programs_in_command(command) - names:
            unlisted.setdefault(program, command[:120])
    assert unlisted == {}, "add these to tools/tools.txt with their Debian package"


def test_that_every_program_the_python_code_runs_is_in_the_table() -> None:
    names = {tool.name for tool in load_table()}
    found = programs_in_python(project_python_files())
    assert {"socat", "gcc", "avr-gcc", "clang-format"} <= set(found)  # the scan sees them
    assert {p: where for p, where in found.items() if p not in names} == {}
