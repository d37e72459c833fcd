"""How long the `beaconnav` command takes to start: `beaconnav --help`, `beaconnav decode --help`.

Writes bench/results/cli_start.md. Run alone with ``python -m bench.bench_cli_start``.

Each command is run as a new process through the installed console script (what a user types),
RUNS times; the wall time from spawn to exit is taken (median, min, max) and the CPU time the
process used (user + system, median), which a loaded shared machine inflates much less.
Two baselines stand beside it: the bare interpreter (`python -c pass`, the floor no CLI can go
under) and importing every command module (what the CLI cost when it registered every command
eagerly, before the lazy COMMANDS table). Target (issue 8): under 0.3 s for both commands.
"""

from __future__ import annotations

import os
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

from bench.machine import machine
from bench.notes import write_results

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "bench" / "results" / "cli_start.md"
RUNS = 21
TARGET_S = 0.3

_EAGER = (
    "import importlib\nfrom beaconnav.cli import COMMANDS\n"
    "for command in COMMANDS.values():\n    importlib.import_module(command.module)\n"
)


def _children_cpu_s() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def start_times_s(argv: list[str], runs: int = RUNS) -> tuple[list[float], list[float]]:
    """Wall and CPU times of `runs` fresh processes of argv (after one untimed warm-up run)."""
    subprocess.run(argv, check=True, capture_output=True)
    wall, cpu = [], []
    for _ in range(runs):
        cpu_before = _children_cpu_s()
        started = time.perf_counter()
        subprocess.run(argv, check=True, capture_output=True)
        wall.append(time.perf_counter() - started)
        cpu.append(_children_cpu_s() - cpu_before)
    return wall, cpu


def main() -> None:
    script = str(Path(sys.executable).parent / "beaconnav")
    cases = [
        ("`beaconnav --help`", [script, "--help"], True),
        ("`beaconnav decode --help`", [script, "decode", "--help"], True),
        ("baseline: `python -c pass`", [sys.executable, "-c", "pass"], False),
        ("baseline: import every command module (eager)", [sys.executable, "-c", _EAGER], False),
    ]
    load_start = os.getloadavg()[0]
    rows = []
    for label, argv, targeted in cases:
        wall, cpu = start_times_s(argv)
        median = statistics.median(wall)
        verdict = f"< {TARGET_S} s: " + ("met" if median < TARGET_S else "MISSED")
        rows.append(
            f"| {label} | {median * 1e3:.0f} ms | {min(wall) * 1e3:.0f} ms "
            f"| {max(wall) * 1e3:.0f} ms | {statistics.median(cpu) * 1e3:.0f} ms "
            f"| {verdict if targeted else ''} |"
        )
    load_end = os.getloadavg()[0]
    lines = [
        "# CLI start time",
        "",
        f"New process each run, median of {RUNS} runs after one warm-up "
        f"(`python -m bench.bench_cli_start`). Machine: {machine()}; 1-minute load average "
        f"{load_start:.2f} at the start and "
        f"{load_end:.2f} at the end (a shared machine: wall times grow with the load, CPU "
        "times much less).",
        "",
        "| command | wall median | wall min | wall max | CPU median | target (wall median) |",
        "| --- | --- | --- | --- | --- | --- |",
        *rows,
        "",
        "`beaconnav --help` imports no command module; `beaconnav decode --help` imports only "
        "`beaconnav.cli.cmd_decode` (the protocol codec), never scipy, matplotlib, highspy, "
        "shapely or networkx (tests/host/cli/test_commands.py checks that, not the time).",
        "",
    ]
    write_results(RESULTS, "\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
