"""Signals, with real processes: SIGINT -> 130, SIGTERM -> 143, outputs whole or absent.

Each test starts ``python -m beaconnav`` (memory-capped), waits until the command is really
under way (its SIGTERM handler is installed, or its temporary output file exists), signals
it and waits a bounded time for it to end. Then: the exit status, no traceback, no temporary
file, and the output either absent or whole.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import time
from collections.abc import Callable
from pathlib import Path

import pytest

from tests.hostile.harness import beaconnav_command, capped_preexec, leftovers

#: Bounded waits: for the command to get under way, and for it to stop once signalled.
START_TIMEOUT_S = 120.0
STOP_TIMEOUT_S = 15.0


def _start(argv: list[str], cwd: Path) -> subprocess.Popen[str]:
    return subprocess.Popen(
        beaconnav_command(*argv),
        cwd=cwd,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=capped_preexec(),  # type: ignore[arg-type]
    )


def _handles_sigterm(pid: int) -> bool:
    """True once the process catches SIGTERM: beaconnav's main() is running the command."""
    try:
        status = Path(f"/proc/{pid}/status").read_text(encoding="ascii")
    except OSError:
        return False
    caught = next(line for line in status.splitlines() if line.startswith("SigCgt:"))
    return bool(int(caught.split()[1], 16) & (1 << (signal.SIGTERM - 1)))


def _cpu_seconds(pid: int) -> float:
    """User + system CPU time the process has used so far (0 once it is gone)."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text(encoding="ascii").rsplit(")", 1)[1].split()
    except OSError:
        return 0.0
    # Fields 14 and 15 of proc(5), counted after the command name: utime and stime in ticks.
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def _wait_until(process: subprocess.Popen[str], ready: Callable[[], bool]) -> None:
    deadline = time.monotonic() + START_TIMEOUT_S
    while not ready():
        if process.poll() is not None:
            _out, err = process.communicate()
            raise AssertionError(f"ended before it was signalled ({process.returncode}): {err}")
        if time.monotonic() > deadline:
            process.kill()
            raise AssertionError("did not get under way")
        time.sleep(0.02)


def _signal_and_wait(process: subprocess.Popen[str], signum: int) -> tuple[int, str, str]:
    process.send_signal(signum)
    try:
        out, err = process.communicate(timeout=STOP_TIMEOUT_S)
    except subprocess.TimeoutExpired:
        process.kill()
        out, err = process.communicate()
        raise AssertionError(
            f"still running {STOP_TIMEOUT_S:g} s after the signal: {err}"
        ) from None
    return process.returncode, out, err


def _temp_output_exists(root: Path, name: str) -> Callable[[], bool]:
    return lambda: any(root.glob(f".{name}.*.tmp"))


def _realtime_localize(*extra: str) -> list[str]:
    return ["localize", "--deployment", "deployment.yaml", "--replay", "run.bin", "--realtime",
            "--particles", "50", "--out", "p.jsonl", *extra]  # fmt: skip


@pytest.mark.parametrize(("signum", "status"), [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_that_a_signalled_localize_leaves_no_poses_and_no_temp_file(
    world: Path, signum: int, status: int
) -> None:
    process = _start(_realtime_localize(), world)
    _wait_until(process, lambda: _handles_sigterm(process.pid))
    _wait_until(process, _temp_output_exists(world, "p.jsonl"))
    time.sleep(1.0)  # into the replay

    code, _out, err = _signal_and_wait(process, signum)

    assert code == status, err
    assert "Traceback" not in err
    assert "p.jsonl not written (--keep-partial keeps the poses so far)" in err
    assert not (world / "p.jsonl").exists()
    assert leftovers(world) == []


def _temp_output_has_data(root: Path, name: str) -> Callable[[], bool]:
    """The temporary output has had a buffer written out: dozens of poses are in hand."""

    def ready() -> bool:
        try:
            return any(p.stat().st_size > 0 for p in root.glob(f".{name}.*.tmp"))
        except OSError:
            return False

    return ready


def test_that_keep_partial_writes_whole_poses_so_far_and_still_exits_130(world: Path) -> None:
    process = _start(_realtime_localize("--keep-partial"), world)
    # Poses in hand, however slowly the loaded machine got there (a fixed wait found none).
    _wait_until(process, _temp_output_has_data(world, "p.jsonl"))

    code, out, err = _signal_and_wait(process, signal.SIGINT)

    assert code == 130, err
    assert "Traceback" not in err
    lines = (world / "p.jsonl").read_text().splitlines()
    assert lines, err
    assert all({"t", "x", "y", "cov"} <= json.loads(line).keys() for line in lines)
    assert f"wrote {len(lines)} poses to p.jsonl" in out
    assert leftovers(world) == []


def test_that_sigterm_leaves_an_earlier_poses_file_as_it_was(world: Path) -> None:
    before = (world / "poses.jsonl").read_bytes()
    argv = _realtime_localize()
    argv[argv.index("p.jsonl")] = "poses.jsonl"
    process = _start(argv, world)
    _wait_until(process, _temp_output_exists(world, "poses.jsonl"))

    code, _out, err = _signal_and_wait(process, signal.SIGTERM)

    assert code == 143, err
    assert (world / "poses.jsonl").read_bytes() == before
    assert leftovers(world) == []


@pytest.mark.parametrize(("signum", "status"), [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_that_a_signalled_simulate_writes_neither_output(
    world: Path, signum: int, status: int
) -> None:
    # 8 m at 2 cm/s: about 400 s of simulated run, several seconds of work.
    argv = ["simulate", "--map", "plan.yaml", "--path", "route.yaml", "--deployment",
            "deployment.yaml", "--speed-mps", "0.02", "--out", "s.bin",
            "--truth", "s.jsonl"]  # fmt: skip
    process = _start(argv, world)
    _wait_until(process, lambda: _handles_sigterm(process.pid))
    time.sleep(0.5)

    code, _out, err = _signal_and_wait(process, signum)

    assert code == status, err
    assert "Traceback" not in err
    assert not (world / "s.bin").exists() and not (world / "s.jsonl").exists()
    assert leftovers(world) == []


@pytest.fixture
def hard_placement(world: Path) -> list[str]:
    """A placement HiGHS needs tens of seconds for: the paper objective's exact MILP (19 s of
    CPU measured; the default route objective's search is done in about 4 s, too soon)."""
    from beaconnav.cli import main

    assert main(["maps", "random", "--seed", "3", "--out", str(world / "rnd"), "--cols", "24",
                 "--rows", "16"]) == 0  # fmt: skip
    return ["place", "--map", "rnd/map.yaml", "--path", "rnd/path.yaml", "--candidates",
            "rnd/candidates.yaml", "--beacons", "8", "--algorithm", "exact", "--objective",
            "paper", "--orientations", "24", "--no-progress", "--out",
            "placed-new.yaml"]  # fmt: skip


@pytest.mark.parametrize(("signum", "status"), [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_that_an_exact_placement_stops_promptly_inside_highs(
    world: Path, hard_placement: list[str], signum: int, status: int
) -> None:
    process = _start(hard_placement, world)
    _wait_until(process, lambda: _handles_sigterm(process.pid))
    # The problem is built in well under a second of CPU: after 4 s of it, HiGHS is solving
    # (CPU time, not a wall-clock sleep: a loaded machine may give the process little of it).
    _wait_until(process, lambda: _cpu_seconds(process.pid) > 4.0)

    code, _out, err = _signal_and_wait(process, signum)

    assert code == status, err
    # HiGHS stops at its next interrupt callback (milliseconds). A solve that ignored the
    # signal would need the rest of its ~19 s of CPU, far beyond STOP_TIMEOUT_S of wall time,
    # so _signal_and_wait would have failed.
    assert "Traceback" not in err
    assert not (world / "placed-new.yaml").exists()
    assert leftovers(world) == []
