"""firmware/boards/bn_tick_clock.h (the boards' 32-bit us clock from a 16-bit 2 MHz timer),
compiled for the host and compared with an exact model, including the 2^32 us wrap."""

from __future__ import annotations

import itertools
import subprocess
from pathlib import Path

import numpy as np
import pytest

from tests.boards.scripts import REPO_ROOT

TICKS_PER_OVERFLOW = 65536
OVERFLOWS_PER_WRAP = 2**32 * 2 // TICKS_PER_OVERFLOW  # the us clock wraps every 2^17 overflows


@pytest.fixture(scope="module")
def harness(tmp_path_factory: pytest.TempPathFactory) -> Path:
    binary = tmp_path_factory.mktemp("tick_clock") / "tick_clock_check"
    subprocess.run(
        [
            "g++",
            "-std=c++17",
            "-Wall",
            "-Wextra",
            "-Werror",
            "-Wconversion",
            "-fsanitize=undefined",
            "-fno-sanitize-recover=all",
            f"-I{REPO_ROOT / 'firmware' / 'boards'}",
            str(REPO_ROOT / "tests" / "boards" / "tick_clock_check.cpp"),
            "-o",
            str(binary),
        ],
        check=True,
        capture_output=True,
    )
    return binary


def run(harness: Path, cases: list[tuple[int, int, bool]]) -> list[tuple[int, int]]:
    text = "".join(f"{ovf} {ticks} {int(pending)}\n" for ovf, ticks, pending in cases)
    result = subprocess.run([str(harness)], input=text, capture_output=True, text=True, check=True)
    return [(int(a), int(b)) for a, b in (line.split() for line in result.stdout.splitlines())]


def model(overflows: int, ticks: int, pending: bool) -> tuple[int, int]:
    """The instant the sample was taken, in ticks since start, then in us modulo 2^32."""
    if pending and ticks < TICKS_PER_OVERFLOW // 2:
        overflows += 1  # the overflow happened before this sample; its interrupt had not run
    total_ticks = overflows * TICKS_PER_OVERFLOW + ticks
    return (total_ticks // 2) % 2**32, 8 if total_ticks % 2 else 0


def test_that_random_samples_match_the_model_including_the_pending_overflow_rule(
    harness: Path,
) -> None:
    rng = np.random.default_rng(20261214)
    cases = [
        (int(o), int(t), bool(p))
        for o, t, p in zip(
            rng.integers(0, 2**32, 2000),
            rng.integers(0, TICKS_PER_OVERFLOW, 2000),
            rng.integers(0, 2, 2000),
            strict=True,
        )
    ]
    assert run(harness, cases) == [model(*case) for case in cases]


def test_that_the_clock_wraps_at_two_to_the_32_microseconds(harness: Path) -> None:
    last = OVERFLOWS_PER_WRAP - 1
    cases = [(last, 65534, False), (last, 65535, False), (last + 1, 0, False), (last, 1, True)]
    assert run(harness, cases) == [(2**32 - 1, 0), (2**32 - 1, 8), (0, 0), (0, 8)]


def test_that_consecutive_ticks_across_an_overflow_never_go_backwards(harness: Path) -> None:
    # Counter runs 65534, 65535, 0 (TOV set, interrupt not yet run), 1, then the interrupt counts.
    cases = [(9, 65534, False), (9, 65535, False), (9, 0, True), (9, 1, True), (10, 2, False)]
    times = [us * 16 + frac for us, frac in run(harness, cases)]
    assert times == sorted(times)
    assert [b - a for a, b in itertools.pairwise(times)] == [8, 8, 8, 8]


def test_that_a_late_read_before_the_overflow_is_not_counted_twice(harness: Path) -> None:
    # A capture latched at tick 65535 but read after the overflow flag was set belongs to the
    # period before the overflow.
    assert run(harness, [(3, 65535, True)]) == [model(3, 65535, False)]
