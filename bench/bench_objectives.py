"""Placement objectives side by side: the paper's utility vs the route objective (issue 12).

For each map (the bundled office, the paper's random hallway maps, and the real ROS maps in
examples/maps/: the Willow Garage office laser-SLAM map, the TurtleBot3 world SLAM map, the
AWS small-house SLAM map, the nav2 warehouse) and each objective, ``beaconnav place`` places
N beacons; then ``beaconnav evaluate`` gives the paper's utility, the route's unheard
fraction and longest blind stretch, and the worst single-beacon loss; and, where ``--runs``
> 0, the robot drives the route in the one simulated world (``beaconnav simulate``: the
demo's noise, 5 % outliers, 5 % NLOS, beacon 3 dead) and the particle filter localises it
from the byte stream (``beaconnav localize``, docked start), scored against the truth
(``beaconnav score``): the same simulator and filter as ``make demo``.

Every ``beaconnav`` command runs as a child process, so its CPU seconds (user + system) are
its own (``os.wait4``), not the bench's or other people's. The results file is rewritten
after every row (a long run that is stopped keeps the rows it finished) and each row carries
the 1-minute load average when it ended. Results: bench/results/objectives.md.

    python -m bench.bench_objectives [--random-maps 2] [--runs 1] [--jobs N] [--only WORD]
        [--route-time-limit S] [--route-time-limit-on WORD=S] [--out FILE]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import shlex
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from beaconnav.maps.mapio import save_map
from beaconnav.maps.paths import save_path
from beaconnav.maps.random_map import generate_random_map

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "bench" / "results" / "objectives.md"
REAL_MAPS = ROOT / "examples" / "maps"
#: Beacons on the real maps: 8, not the 16 of bench_real_maps, so that the route objective's
#: searches (and their blind/robust variants) fit a run on a shared 2-core machine.
REAL_BEACONS = 8


@dataclass(frozen=True)
class Case:
    """One map of the table: where its files are, how many beacons, what place adds."""

    label: str
    map_file: Path
    route: Path
    beacons: int
    #: place arguments for this map only (the warehouse's staircase tolerance)
    place_extra: tuple[str, ...] = ()
    #: why place_extra is there (for the results file's header)
    note: str = ""


#: (label, folder/stem in examples/maps, place arguments for this map, why)
REAL: tuple[tuple[str, str, tuple[str, ...], str], ...] = (
    ("TurtleBot3 world (SLAM)", "turtlebot3-world/turtlebot3_world", (), ""),
    ("Willow Garage (laser SLAM)", "willow-garage/willow", (), ""),
    ("AWS small house (SLAM)", "aws-small-house/small_house", (), ""),
    (
        "nav2 warehouse",
        "nav2-warehouse/warehouse",
        ("--staircase-tolerance-m", "0.03"),
        "the drawn warehouse at 0.03 m/cell: with the default 0.1 m staircase tolerance no "
        "candidate pose hears a 17.9 m stretch of its route (bench/results/real_maps.md, "
        "docs/placement.md), with one cell it can be heard",
    ),
)

#: (label, place arguments): the paper's certified optimum, the route objective as `place`
#: runs it by default, with the blind-stretch constraint, and made robust to one dead beacon
#: (what the demo uses).
OBJECTIVES: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("paper (exact)", ("--objective", "paper", "--algorithm", "exact", "--time-limit", "60")),
    ("route (default, best)", ("--algorithm", "best")),
    ("route, blind <= 3 m", ("--algorithm", "exact", "--max-blind-m", "3")),
    (
        "route, blind <= 3 m, robust 1",
        ("--algorithm", "exact", "--max-blind-m", "3", "--robust", "1"),
    ),
)


@dataclass(frozen=True)
class Usage:
    """One child process: its own CPU seconds (user + system), wall seconds, peak RSS, and
    what it printed on stdout."""

    cpu_s: float
    wall_s: float
    peak_rss_mb: float
    stdout: str = ""


def child(argv: Sequence[str]) -> Usage:
    """Run ``beaconnav ARGV`` as a child process; raise RuntimeError with its error line."""
    command = [sys.executable, "-m", "beaconnav", *argv]
    with tempfile.TemporaryFile("w+") as stdout, tempfile.TemporaryFile("w+") as stderr:
        wall = time.perf_counter()
        process = subprocess.Popen(command, stdout=stdout, stderr=stderr, text=True)
        # wait4: this child's own rusage (peak RSS in KiB on Linux).
        _, status, usage = os.wait4(process.pid, 0)
        process.returncode = os.waitstatus_to_exitcode(status)
        wall_s = time.perf_counter() - wall
        stdout.seek(0)
        stderr.seek(0)
        printed, error = stdout.read(), stderr.read().strip()
    if process.returncode != 0:
        last = error.splitlines()[-1] if error else f"exit status {process.returncode}"
        prefix = f"beaconnav {argv[0]}:"
        raise RuntimeError(last if last.startswith(prefix) else f"{prefix} {last}")
    return Usage(usage.ru_utime + usage.ru_stime, wall_s, usage.ru_maxrss / 1024.0, printed)


#: What ``place`` prints when its search stopped at ``--time-limit`` (cli/cmd_place.py).
STOPPED = "stopped at --time-limit"


def initial_pose(route: Path) -> str:
    waypoints = yaml.safe_load(route.read_text(encoding="utf-8"))["waypoints"]
    (x0, y0), (x1, y1) = ((w["x"], w["y"]) for w in waypoints[:2])
    return f"{x0},{y0},{math.degrees(math.atan2(y1 - y0, x1 - x0)):.1f}"


Runner = Callable[[Sequence[str]], Usage]


def measure(
    case: Case, extra: Sequence[str], runs: int, work: Path, runner: Runner = child
) -> dict[str, Any]:
    """Place, evaluate and (``runs`` times) simulate + localise + score one placement."""
    deployment = work / "deployment.yaml"
    base = ["--map", str(case.map_file), "--path", str(case.route)]
    placed = runner(
        [
            "place",
            *base,
            "--beacons",
            str(case.beacons),
            "--seed",
            "1",
            "--no-progress",
            *case.place_extra,
            *extra,
            "--out",
            str(deployment),
        ]
    )
    score = yaml.safe_load(deployment.read_text(encoding="utf-8")).get("score", {})
    report = work / "evaluate.json"
    runner(["evaluate", *base, "--deployment", str(deployment), "--json-out", str(report)])
    numbers = json.loads(report.read_text(encoding="utf-8"))
    rmse: list[float] = []
    simulate_cpu_s: list[float] = []
    localize_cpu_s: list[float] = []
    for seed in range(1, runs + 1):
        stream, truth = work / f"run-{seed}.bin", work / f"truth-{seed}.jsonl"
        poses, scored = work / f"poses-{seed}.jsonl", work / f"score-{seed}.json"
        simulated = runner(
            [
                "simulate",
                *base,
                "--deployment",
                str(deployment),
                "--seed",
                str(seed),
                "--jitter-mm",
                "10",
                "--outlier-prob",
                "0.05",
                "--nlos-prob",
                "0.05",
                "--dead-beacon",
                "3",
                "--out",
                str(stream),
                "--truth",
                str(truth),
            ]
        )
        localized = runner(
            [
                "localize",
                "--deployment",
                str(deployment),
                "--map",
                str(case.map_file),
                "--replay",
                str(stream),
                "--initial-pose",
                initial_pose(case.route),
                "--seed",
                str(seed),
                "--out",
                str(poses),
            ]
        )
        runner(
            [
                "score",
                "--truth",
                str(truth),
                "--poses",
                str(poses),
                "--deployment",
                str(deployment),
                "--map",
                str(case.map_file),
                "--json-out",
                str(scored),
            ]
        )
        rmse.append(float(json.loads(scored.read_text(encoding="utf-8"))["rmse_m"]))
        simulate_cpu_s.append(simulated.cpu_s)
        localize_cpu_s.append(localized.cpu_s)
    faults = numbers["faults"]["summary"]
    gap = score.get("gap")
    return {
        "utility": numbers["utility"],
        "unheard": numbers["class_fractions"]["0"],
        "longest_blind_m": numbers["route"]["longest_blind_m"],
        "worst_single_loss_blind_m": faults["longest_blind_m"]["worst"],
        "predicted_worst_cm": 100 * numbers["route"]["worst_m"],
        "rmse_m": rmse,
        "gap": None if gap is None else float(gap),
        "place_cpu_s": placed.cpu_s,
        "place_wall_s": placed.wall_s,
        "place_peak_rss_mb": placed.peak_rss_mb,
        "stopped_at_time_limit": STOPPED in placed.stdout,
        "simulate_cpu_s": simulate_cpu_s,
        "localize_cpu_s": localize_cpu_s,
        "load_1min": os.getloadavg()[0],
    }


def cases(random_maps: int, work: Path, only: Sequence[str] | None = None) -> list[Case]:
    """The office, ``random_maps`` random hallway maps (written into ``work``), the real maps;
    only those whose label contains a word of ``only`` (all without it)."""
    office = ROOT / "examples" / "office"
    found = [Case("office", office / "office.yaml", office / "office-route.yaml", 8)]
    for seed in range(random_maps):
        label = f"random map {seed}"
        if only and not any(word in label for word in only):
            continue
        generated = generate_random_map(seed)
        folder = work / f"random-{seed}"
        folder.mkdir()
        save_map(generated.plan, folder / "map.yaml")
        save_path(generated.path, folder / "route.yaml")
        found.append(Case(label, folder / "map.yaml", folder / "route.yaml", 6))
    for label, stem, place_extra, note in REAL:
        folder, name = REAL_MAPS / Path(stem).parent, Path(stem).name
        map_file, route = folder / f"{name}.yaml", folder / f"{name}-route.yaml"
        found.append(Case(label, map_file, route, REAL_BEACONS, place_extra, note))
    return [case for case in found if not only or any(word in case.label for word in only)]


def _seconds(values: Sequence[float]) -> str:
    return ", ".join(f"{value:.0f}" for value in values)


def row(case: Case, objective: str, m: dict[str, Any]) -> str:
    """One table row: the measured numbers, or the reason the row failed."""
    if "error" in m:
        return f"| {case.label} | {case.beacons} | {objective} | failed: {m['error']} |" + (
            " |" * 9
        )
    rmse = ", ".join(f"{value:.3f}" for value in m["rmse_m"]) or "not run"
    gap = "" if m["gap"] is None else f" (gap {100 * m['gap']:.1f} %)"
    if m["stopped_at_time_limit"]:
        gap += " (stopped at the time limit)"
    runs = (
        f"{_seconds(m['simulate_cpu_s'])} / {_seconds(m['localize_cpu_s'])}" if m["rmse_m"] else ""
    )
    return (
        f"| {case.label} | {case.beacons} | {objective} | {m['utility']:.2f} | "
        f"{100 * m['unheard']:.1f} % | {m['longest_blind_m']:.2f} | "
        f"{m['worst_single_loss_blind_m']:.2f} | {m['predicted_worst_cm']:.1f} | {rmse} | "
        f"{m['place_cpu_s']:.0f} / {m['place_wall_s']:.0f}{gap} | "
        f"{m['place_peak_rss_mb']:.0f} | {runs} | {m['load_1min']:.1f} |"
    )


TABLE_HEADER = (
    "| map | beacons | objective | utility | unheard | longest blind (m) "
    "| worst blind, 1 dead (m) | predicted worst (cm) | RMSE per run (m) "
    "| place CPU / wall (s) | place peak RSS (MB) | simulate / localize CPU per run (s) "
    "| load |\n" + "| --- " * 13 + "|"
)


@dataclass
class Report:
    """The results file, rewritten whole (atomically) after every row; rows in table order
    (``add`` may come in any order when rows run in parallel)."""

    out: Path
    command: str
    chosen: list[Case]
    total_rows: int
    rows: dict[int, str] = field(default_factory=dict)
    lock: threading.Lock = field(default_factory=threading.Lock)

    def text(self, finished: bool) -> str:
        notes = [
            f"- {case.label}: `{' '.join(case.place_extra)}`, {case.note}."
            for case in self.chosen
            if case.place_extra
        ]
        status = (
            f"Finished: {len(self.rows)} rows, 1-minute load average at the end "
            f"{os.getloadavg()[0]:.1f} on {os.cpu_count()} cores."
            if finished
            else f"**Run in progress: {len(self.rows)} of {self.total_rows} rows written.**"
        )
        return (
            "# Placement objectives side by side (bench/bench_objectives.py)\n\n"
            f"`{self.command}`. RMSE: the one simulated world and the particle filter, as "
            "`make demo` (beacon 3 dead, 5 % outliers, 5 % NLOS, 1 cm jitter, docked start), "
            "seeds 1..runs. Every beaconnav command is a child process: CPU seconds (user + "
            "system) and peak RSS are its own; wall seconds carry the machine's other work "
            "(load: the 1-minute load average when the row ended). The real maps get "
            f"{REAL_BEACONS} beacons (the office 8, the random maps 6).\n"
            + ("\nPer-map place arguments:\n" + "\n".join(notes) + "\n" if notes else "")
            + f"\n{status}\n\n{TABLE_HEADER}\n"
            + "".join(self.rows[index] + "\n" for index in sorted(self.rows))
        )

    def add(self, index: int, line: str) -> None:
        with self.lock:
            self.rows[index] = line
            self.write(finished=False)

    def write(self, finished: bool) -> None:
        self.out.parent.mkdir(parents=True, exist_ok=True)
        partial = self.out.with_name(self.out.name + ".partial")
        partial.write_text(self.text(finished), encoding="utf-8")
        os.replace(partial, self.out)


def time_limits(default: float | None, per_map: Sequence[str]) -> Callable[[str], float | None]:
    """The route runs' ``--time-limit`` for a map label: the first ``WORD=SECONDS`` of
    ``per_map`` whose word the label contains, else ``default``."""
    pairs: list[tuple[str, float]] = []
    for entry in per_map:
        word, _, seconds = entry.rpartition("=")
        if not word:
            raise SystemExit(f"--route-time-limit-on: expected WORD=SECONDS, not {entry!r}")
        pairs.append((word, float(seconds)))
    return lambda label: next((s for word, s in pairs if word in label), default)


def parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--random-maps", type=int, default=2)
    parser.add_argument("--runs", type=int, default=1, help="simulated runs per placement")
    parser.add_argument("--out", default=str(RESULTS))
    parser.add_argument(
        "--route-time-limit",
        type=float,
        default=None,
        help="place --time-limit (s, wall clock: place has no CPU-time limit) for the route "
        "objective's runs (default none: every search runs to its end)",
    )
    parser.add_argument(
        "--route-time-limit-on",
        action="append",
        default=[],
        metavar="WORD=SECONDS",
        help="--route-time-limit for the maps whose label contains WORD (repeatable)",
    )
    parser.add_argument(
        "--only", action="append", help="only maps whose label contains this (repeatable)"
    )
    parser.add_argument(
        "--jobs", type=int, default=1, help="rows measured at the same time (default 1)"
    )
    return parser


#: The options `make bench` (bench/run_all.py) runs this bench with, the ones of the committed
#: results: every route search has a (wall-clock) time limit, so the run finishes.
MAKE_BENCH_ARGS: tuple[str, ...] = (
    "--random-maps", "2", "--runs", "3", "--jobs", "2", "--route-time-limit", "600",
)  # fmt: skip


def main(argv: list[str] | None = None, runner: Runner = child) -> None:
    args = parser().parse_args(argv)
    limit_for = time_limits(args.route_time_limit, args.route_time_limit_on)
    command = "python -m bench.bench_objectives " + shlex.join(
        sys.argv[1:] if argv is None else argv
    )
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        chosen = cases(args.random_maps, work, args.only)
        tasks: list[tuple[int, Case, str, list[str]]] = []
        for case in chosen:
            limit = limit_for(case.label)
            for objective, extra in OBJECTIVES:
                arguments = list(extra)
                if limit is not None and "--time-limit" not in arguments:
                    arguments += ["--time-limit", f"{limit:g}"]
                tasks.append((len(tasks), case, objective, arguments))
        report = Report(Path(args.out), command.strip(), chosen, len(tasks))
        report.write(finished=False)

        def one(task: tuple[int, Case, str, list[str]]) -> None:
            index, case, objective, arguments = task
            folder = work / f"row-{index}"
            folder.mkdir()
            try:
                result = measure(case, arguments, args.runs, folder, runner)
            except RuntimeError as error:
                result = {"error": str(error).replace("|", "/")}
            report.add(index, row(case, objective, result))
            print(f"{case.label} / {objective}: {json.dumps(result)}", flush=True)

        with ThreadPoolExecutor(max_workers=max(1, args.jobs)) as pool:
            list(pool.map(one, tasks))
        report.write(finished=True)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
