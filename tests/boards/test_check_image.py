"""firmware/check_image.py fails an image that is over budget or links the heap."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from tests.boards.scripts import REPO_ROOT


def build_elf(tmp_path: Path, source: str) -> Path:
    c_file = tmp_path / "image.c"
    c_file.write_text(source)
    elf = tmp_path / "image.elf"
    subprocess.run(
        ["avr-gcc", "-mmcu=atmega328p", "-Os", "-o", str(elf), str(c_file)],
        check=True,
        capture_output=True,
    )
    return elf


def check(elf: Path, *limits: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "firmware/check_image.py", str(elf), "--name", "test", *limits],
        cwd=REPO_ROOT,
        capture_output=True,
        text=True,
    )


PLAIN = "volatile unsigned char buffer[64];\nint main(void) { buffer[0] = 1; return 0; }\n"
HEAP = (
    "#include <stdlib.h>\nvolatile unsigned char* p;\nint main(void) { p = malloc(8); return 0; }\n"
)


@pytest.fixture(scope="module")
def plain_elf(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return build_elf(tmp_path_factory.mktemp("plain"), PLAIN)


def test_that_an_image_within_budget_passes_and_reports_its_sizes(plain_elf: Path) -> None:
    result = check(plain_elf, "--flash-max", "16384", "--ram-max", "1024")
    assert result.returncode == 0, result.stderr
    assert "test: flash " in result.stdout and "static RAM 64 / 1024 B" in result.stdout


def test_that_an_image_over_its_flash_budget_fails(plain_elf: Path) -> None:
    result = check(plain_elf, "--flash-max", "16", "--ram-max", "1024")
    assert result.returncode == 1
    assert "flash" in result.stderr and "exceeds its budget of 16 B" in result.stderr


def test_that_an_image_over_its_ram_budget_fails(plain_elf: Path) -> None:
    result = check(plain_elf, "--flash-max", "16384", "--ram-max", "32", "--kind", "chip")
    assert result.returncode == 1
    assert "static RAM 64 B exceeds its chip of 32 B" in result.stderr


def test_that_an_image_linking_malloc_fails(tmp_path: Path) -> None:
    elf = build_elf(tmp_path, HEAP)
    result = check(elf, "--flash-max", "16384", "--ram-max", "1024")
    assert result.returncode == 1
    assert "links dynamic allocation: " in result.stderr and "malloc" in result.stderr


def test_that_a_file_that_is_not_an_elf_is_one_clear_error(tmp_path: Path) -> None:
    junk = tmp_path / "junk.elf"
    junk.write_bytes(b"not an elf")
    result = check(junk, "--flash-max", "16384", "--ram-max", "1024")
    assert result.returncode == 1
    assert result.stderr.startswith("check_image.py: error:") and result.stderr.count("\n") == 1


def test_that_a_missing_interrupt_handler_fails_and_a_present_one_passes(tmp_path: Path) -> None:
    with_isr = build_elf(
        tmp_path,
        "#include <avr/interrupt.h>\nvolatile unsigned char n;\nISR(TIMER1_CAPT_vect) { n++; }\n"
        "int main(void) { return 0; }\n",
    )
    limits = ["--flash-max", "16384", "--ram-max", "1024"]
    # TIMER1_CAPT is vector 10 on the ATmega328P; 11 (TIMER1_COMPA) has no handler here.
    assert check(with_isr, *limits, "--require-vector", "10").returncode == 0
    result = check(with_isr, *limits, "--require-vector", "10", "--require-vector", "11")
    assert result.returncode == 1
    assert "no handler for interrupt vector(s) 11" in result.stderr


def build_with_stack_usage(tmp_path: Path, source: str) -> tuple[Path, Path]:
    """ELF plus the directory of its -fstack-usage files, laid out as avr.mk does (own/)."""
    own = tmp_path / "out" / "own"
    own.mkdir(parents=True)
    c_file = own / "image.c"
    c_file.write_text(source)
    obj = own / "image.c.o"
    subprocess.run(
        ["avr-gcc", "-mmcu=atmega328p", "-Os", "-fstack-usage", "-c", str(c_file), "-o", str(obj)],
        check=True,
        capture_output=True,
    )
    elf = tmp_path / "image.elf"
    subprocess.run(
        ["avr-gcc", "-mmcu=atmega328p", "-o", str(elf), str(obj)], check=True, capture_output=True
    )
    return elf, tmp_path / "out"


BIG_FRAME = (
    "volatile char sink;\n"
    "__attribute__((noinline)) void fill(char c) { volatile char buf[200]; buf[c] = c;"
    " sink = buf[3]; }\n"
    "int main(void) { fill(5); return 0; }\n"
)
VLA_FRAME = (
    "volatile char sink; volatile unsigned char n = 9;\n"
    "__attribute__((noinline)) void fill(unsigned char len) { volatile char buf[len];"
    " buf[0] = 1; sink = buf[0]; }\n"
    "int main(void) { fill(n); return 0; }\n"
)


def test_that_a_stack_frame_over_its_limit_fails_and_is_named(tmp_path: Path) -> None:
    elf, su_dir = build_with_stack_usage(tmp_path, BIG_FRAME)
    limits = ["--flash-max", "16384", "--ram-max", "1024", "--stack-usage-dir", str(su_dir)]
    assert check(elf, *limits, "--frame-max", "256").returncode == 0
    result = check(elf, *limits, "--frame-max", "128")
    assert result.returncode == 1
    assert "stack frame(s) over 128 B: fill" in result.stderr
    assert "largest stack frames: fill" in result.stdout


def test_that_an_unbounded_stack_frame_fails(tmp_path: Path) -> None:
    elf, su_dir = build_with_stack_usage(tmp_path, VLA_FRAME)
    result = check(
        elf,
        "--flash-max",
        "16384",
        "--ram-max",
        "1024",
        "--stack-usage-dir",
        str(su_dir),
        "--frame-max",
        "1024",
    )
    assert result.returncode == 1
    assert "has dynamic stack frames: fill" in result.stderr


def test_that_a_directory_without_stack_usage_files_is_one_clear_error(
    plain_elf: Path, tmp_path: Path
) -> None:
    result = check(
        plain_elf,
        "--flash-max",
        "16384",
        "--ram-max",
        "1024",
        "--stack-usage-dir",
        str(tmp_path),
        "--frame-max",
        "128",
    )
    assert result.returncode == 1
    assert result.stderr.startswith("check_image.py: error:") and "no *.su files" in result.stderr
