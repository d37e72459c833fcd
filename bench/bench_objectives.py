"""Placement objectives side by side: the paper's utility vs the route objective (issue 12).

For each map (the bundled office, the paper's random hallway maps, and the real ROS maps in
examples/maps/: the Willow Garage office laser-SLAM map, the TurtleBot3 world SLAM map, the
AWS small-house SLAM map, the nav2 warehouse) and each objective, ``beaconnav place`` places
N beacons; then ``beaconnav evaluate`` gives the paper's utility, the route's unheard
fraction and longest blind stretch, and the worst single-beacon loss; and, where ``--runs``
> 0, the robot drives the route in the one simulated world (``beaconnav simulate``: the
demo's noise, 5 % outliers, 5 % NLOS, beacon 3 dead) and the particle filter localises it
from the byte stream (``beaconnav localize``, docked start), scored against the truth
(``beaconnav score``): the same simulator and filter as ``make demo``. Results:
bench/results/objectives.md.

    python -m bench.bench_objectives [--random-maps 3] [--runs 3] [--out FILE]
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import math
import os
import tempfile
import time
from pathlib import Path
from typing import Any

import yaml

from beaconnav.cli import main as beaconnav
from beaconnav.maps.mapio import save_map
from beaconnav.maps.paths import save_path
from beaconnav.maps.random_map import generate_random_map

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "bench" / "results" / "objectives.md"
REAL_MAPS = ROOT / "examples" / "maps"
#: (label, folder/stem in examples/maps, beacons, simulated runs scale)
REAL: tuple[tuple[str, str, int, int], ...] = (
    ("Willow Garage (laser SLAM)", "willow-garage/willow", 8, 1),
    ("TurtleBot3 world (SLAM)", "turtlebot3-world/turtlebot3_world", 8, 1),
    ("AWS small house (SLAM)", "aws-small-house/small_house", 8, 1),
    ("nav2 warehouse", "nav2-warehouse/warehouse", 8, 0),
)

#: (label, place arguments): the paper's certified optimum, the route objective as `place`
#: runs it by default, with the blind-stretch constraint, and made robust to one dead beacon
#: (what the demo uses).
OBJECTIVES: tuple[tuple[str, list[str]], ...] = (
    ("paper (exact)", ["--objective", "paper", "--algorithm", "exact", "--time-limit", "60"]),
    ("route (default, best)", ["--algorithm", "best"]),
    ("route, blind <= 3 m", ["--algorithm", "exact", "--max-blind-m", "3"]),
    (
        "route, blind <= 3 m, robust 1",
        ["--algorithm", "exact", "--max-blind-m", "3", "--robust", "1"],
    ),
)


def run(argv: list[str]) -> None:
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        status = beaconnav(argv)
    if status != 0:
        raise RuntimeError(f"beaconnav {' '.join(argv)} failed with status {status}")


def initial_pose(route: Path) -> str:
    waypoints = yaml.safe_load(route.read_text(encoding="utf-8"))["waypoints"]
    (x0, y0), (x1, y1) = ((w["x"], w["y"]) for w in waypoints[:2])
    return f"{x0},{y0},{math.degrees(math.atan2(y1 - y0, x1 - x0)):.1f}"


def measure(
    map_file: Path, route: Path, beacons: int, extra: list[str], runs: int, work: Path
) -> dict[str, Any]:
    deployment = work / "deployment.yaml"
    started = time.process_time()
    wall = time.perf_counter()
    base = ["--map", str(map_file), "--path", str(route)]
    run(["place", *base, "--beacons", str(beacons), "--seed", "1", "--no-progress", *extra,
         "--out", str(deployment)])  # fmt: skip
    place_cpu_s = time.process_time() - started
    place_wall_s = time.perf_counter() - wall
    report = work / "evaluate.json"
    run(["evaluate", *base, "--deployment", str(deployment), "--json-out", str(report)])
    numbers = json.loads(report.read_text(encoding="utf-8"))
    rmse: list[float] = []
    for seed in range(1, runs + 1):
        stream, truth = work / f"run-{seed}.bin", work / f"truth-{seed}.jsonl"
        poses, score = work / f"poses-{seed}.jsonl", work / f"score-{seed}.json"
        run(["simulate", *base, "--deployment", str(deployment), "--seed", str(seed),
             "--jitter-mm", "10", "--outlier-prob", "0.05", "--nlos-prob", "0.05",
             "--dead-beacon", "3", "--out", str(stream), "--truth", str(truth)])  # fmt: skip
        run(["localize", "--deployment", str(deployment), "--map", str(map_file),
             "--replay", str(stream), "--initial-pose", initial_pose(route), "--seed",
             str(seed), "--out", str(poses)])  # fmt: skip
        run(["score", "--truth", str(truth), "--poses", str(poses), "--deployment",
             str(deployment), "--map", str(map_file), "--json-out", str(score)])  # fmt: skip
        rmse.append(float(json.loads(score.read_text(encoding="utf-8"))["rmse_m"]))
    faults = numbers["faults"]["summary"]
    return {
        "utility": numbers["utility"],
        "unheard": numbers["class_fractions"]["0"],
        "longest_blind_m": numbers["route"]["longest_blind_m"],
        "worst_single_loss_blind_m": faults["longest_blind_m"]["worst"],
        "predicted_worst_cm": 100 * numbers["route"]["worst_m"],
        "rmse_m": rmse,
        "place_cpu_s": place_cpu_s,
        "place_wall_s": place_wall_s,
    }


def cases(
    random_maps: int, work: Path, only: list[str] | None = None
) -> list[tuple[str, Path, Path, int, int]]:
    """(label, map, route, beacons, runs scale): office, random hallways, real maps."""
    office = ROOT / "examples" / "office"
    found = [("office", office / "office.yaml", office / "office-route.yaml", 8, 1)]
    for seed in range(random_maps):
        generated = generate_random_map(seed)
        folder = work / f"random-{seed}"
        folder.mkdir()
        save_map(generated.plan, folder / "map.yaml")
        save_path(generated.path, folder / "route.yaml")
        found.append((f"random map {seed}", folder / "map.yaml", folder / "route.yaml", 6, 1))
    for label, stem, beacons, scale in REAL:
        folder = REAL_MAPS / Path(stem).parent
        name = Path(stem).name
        found.append(
            (label, folder / f"{name}.yaml", folder / f"{name}-route.yaml", beacons, scale)
        )
    return [entry for entry in found if not only or any(word in entry[0] for word in only)]


def table(rows: list[tuple[str, str, dict[str, Any]]], runs: int) -> str:
    lines = [
        "| map | objective | utility | unheard | longest blind (m) | worst blind, 1 dead (m) "
        "| predicted worst (cm) | RMSE per run (m) | place CPU / wall (s) |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for label, objective, m in rows:
        rmse = ", ".join(f"{value:.3f}" for value in m["rmse_m"]) or "not run"
        lines.append(
            f"| {label} | {objective} | {m['utility']:.2f} | {100 * m['unheard']:.1f} % | "
            f"{m['longest_blind_m']:.2f} | {m['worst_single_loss_blind_m']:.2f} | "
            f"{m['predicted_worst_cm']:.1f} | {rmse} | {m['place_cpu_s']:.0f} / "
            f"{m['place_wall_s']:.0f} |"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--random-maps", type=int, default=3)
    parser.add_argument("--runs", type=int, default=3, help="simulated runs per placement")
    parser.add_argument("--out", default=str(RESULTS))
    parser.add_argument(
        "--route-time-limit",
        type=float,
        default=None,
        help="place --time-limit (s, wall clock) for the route objective's runs (default none)",
    )
    parser.add_argument(
        "--only", action="append", help="only maps whose label contains this (repeatable)"
    )
    args = parser.parse_args(argv)
    rows: list[tuple[str, str, dict[str, Any]]] = []
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        for label, map_file, route, beacons, scale in cases(args.random_maps, work, args.only):
            for objective, extra in OBJECTIVES:
                if args.route_time_limit is not None and "--time-limit" not in extra:
                    extra = [*extra, "--time-limit", f"{args.route_time_limit:g}"]
                folder = work / f"{label}-{objective}".replace(" ", "_").replace(",", "")
                folder.mkdir()
                try:
                    result = measure(map_file, route, beacons, extra, args.runs * scale, folder)
                except RuntimeError as error:
                    print(f"{label} / {objective}: {error}")
                    continue
                rows.append((label, objective, result))
                print(f"{label} / {objective}: {json.dumps(result)}", flush=True)
    text = (
        "# Placement objectives side by side (bench/bench_objectives.py)\n\n"
        f"`python -m bench.bench_objectives --random-maps {args.random_maps} --runs "
        f"{args.runs}"
        + (
            ""
            if args.route_time_limit is None
            else f" --route-time-limit {args.route_time_limit:g}"
        )
        + "`. RMSE: the one simulated world and the particle filter, as `make demo` "
        "(beacon 3 dead, 5 % outliers, 5 % NLOS, 1 cm jitter, docked start), seeds 1..runs. "
        "The warehouse: placement numbers only (no simulated runs). CPU seconds are the "
        "place command's own; wall time on a shared machine (1-minute load average at the "
        f"end {os.getloadavg()[0]:.1f} on 2 cores).\n\n" + table(rows, args.runs) + "\n"
    )
    Path(args.out).write_text(text, encoding="utf-8")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
