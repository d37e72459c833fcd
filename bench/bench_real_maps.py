"""Placement on real ROS maps (issue 12, part 3): time, peak memory, candidates, exact gaps.

For each map in examples/maps/ (the Willow Garage office laser-SLAM map, 566 x 608 px: the
issue's "600 x 600 px laser map"; the nav2 warehouse, the TurtleBot3 world and the AWS small
house SLAM maps; sources and licences beside them) this runs ``beaconnav place`` as a child
process (so its CPU time and peak resident memory are the child's own ``os.wait4`` rusage):

* 16 beacons, the default (route) objective and ``best``: the goal is <= 2 min, <= 2 GB;
* 8 beacons, ``--objective paper --algorithm exact --time-limit 60``: proven, or the gap;
* 8 beacons, ``--objective paper --algorithm best``: exact must never be worse.

It reports the candidate counts after each cleaning step (from place's summary line), CPU
and wall seconds, peak RSS and the 1-minute load average when the run ended (the machine is
shared: wall time is CPU time stretched by the load). Results: bench/results/real_maps.md.

    python -m bench.bench_real_maps [--only WORD] [--out FILE]
"""

from __future__ import annotations

import argparse
import os
import re
import tempfile
from pathlib import Path
from typing import Any

import yaml

from bench.bench_objectives import child
from bench.machine import machine
from bench.notes import write_results

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "bench" / "results" / "real_maps.md"
MAPS = ROOT / "examples" / "maps"
#: (label, folder/stem under examples/maps)
REAL: tuple[tuple[str, str], ...] = (
    ("Willow Garage office (laser SLAM, 566 x 608 px, 0.1 m)", "willow-garage/willow"),
    ("TurtleBot3 world (SLAM, 384 x 384 px, 0.05 m)", "turtlebot3-world/turtlebot3_world"),
    ("AWS small house (SLAM, 500 x 500 px, 0.05 m)", "aws-small-house/small_house"),
    ("nav2 warehouse (1006 x 1674 px, 0.03 m)", "nav2-warehouse/warehouse"),
)
RUNS: tuple[tuple[str, int, list[str]], ...] = (
    ("route, best, 16", 16, []),
    ("paper, best, 8", 8, ["--objective", "paper", "--algorithm", "best"]),
    (
        "paper, exact 60 s, 8",
        8,
        ["--objective", "paper", "--algorithm", "exact", "--time-limit", "60"],
    ),
)
#: Extra runs per map (label word, run label, beacons, arguments): the drawn warehouse at 0.03
#: m/cell with the staircase tolerance at one cell (docs/placement.md, "blind stretches").
EXTRA: tuple[tuple[str, str, int, list[str]], ...] = (
    (
        "warehouse",
        "route, best, 16, --staircase-tolerance-m 0.03",
        16,
        ["--staircase-tolerance-m", "0.03"],
    ),
)
SUMMARY = re.compile(
    r"(?P<grid>\d+) grid corners, (?P<real>\d+) on real walls, (?P<simple>\d+) after staircase "
    r"simplification, (?P<near>\d+) near the route -> (?P<poses>\d+) poses, (?P<heard>\d+) hear"
)


def place(map_file: Path, route: Path, beacons: int, extra: list[str], out: Path) -> dict[str, Any]:
    """One ``beaconnav place`` child: its numbers, CPU / wall time and peak RSS."""
    argv = ["place", "--map", str(map_file), "--path", str(route), "--beacons", str(beacons),
            "--seed", "1", "--no-progress", *extra, "--out", str(out)]  # fmt: skip
    usage = child(argv)  # its own CPU, wall and peak RSS (os.wait4)
    out_text = usage.stdout
    score = yaml.safe_load(out.read_text(encoding="utf-8"))["score"]
    counts = SUMMARY.search(out_text)
    return {
        "cpu_s": usage.cpu_s,
        "wall_s": usage.wall_s,
        "peak_rss_mb": usage.peak_rss_mb,
        "utility": float(score["utility"]),
        "gap": score.get("gap"),
        "route": score.get("route"),
        "counts": counts.groupdict() if counts else {},
        "summary": out_text.strip(),
        "load_1min": os.getloadavg()[0],
    }


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", action="append", help="maps whose label contains this")
    parser.add_argument("--out", default=str(RESULTS))
    args = parser.parse_args(argv)
    lines = [
        "| map | run | mounting points: grid corners / real walls / simplified / near route "
        "| poses / heard | utility | gap | worst (cm) / longest blind (m) | CPU / wall (s) "
        "| peak RSS (MB) | load |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    with tempfile.TemporaryDirectory() as tmp:
        for label, stem in REAL:
            if args.only and not any(word in label for word in args.only):
                continue
            folder, name = MAPS / Path(stem).parent, Path(stem).name
            paper_best: float | None = None
            runs = [*RUNS, *((r, b, e) for word, r, b, e in EXTRA if word in label)]
            for run_label, beacons, extra in runs:
                out = Path(tmp) / f"{name}-{beacons}-{abs(hash(run_label))}.yaml"
                try:
                    m = place(folder / f"{name}.yaml", folder / f"{name}-route.yaml", beacons,
                              extra, out)  # fmt: skip
                except RuntimeError as error:
                    lines.append(f"| {label} | {run_label} | failed: {error} | | | | | | | |")
                    continue
                c = m["counts"]
                route = m["route"]
                route_text = (
                    f"{100 * route['worst_m']:.1f} / {route['longest_blind_m']:.2f}"
                    if route
                    else ""
                )
                gap = "" if m["gap"] is None else f"{100 * m['gap']:.2f} %"
                if run_label.startswith("paper, best"):
                    paper_best = m["utility"]
                elif run_label.startswith("paper, exact") and paper_best is not None:
                    # The goal: proven, or an honest gap, and never worse than the heuristic.
                    verdict = "proven" if m["gap"] == 0 else "gap"
                    sign = "never worse" if m["utility"] >= paper_best else "WORSE"
                    gap += f" ({verdict}; best {paper_best:.2f}: {sign})"
                lines.append(
                    f"| {label} | {run_label} | {c.get('grid')} / {c.get('real')} / "
                    f"{c.get('simple')} / {c.get('near')} | {c.get('poses')} / {c.get('heard')} "
                    f"| {m['utility']:.2f} | {gap} | {route_text} | {m['cpu_s']:.0f} / "
                    f"{m['wall_s']:.0f} | {m['peak_rss_mb']:.0f} | {m['load_1min']:.1f} |"
                )
                print(lines[-1], flush=True)
    load = os.getloadavg()[0]
    text = (
        "# Placement on real ROS maps (bench/bench_real_maps.py)\n\n"
        f"`python -m bench.bench_real_maps`. Machine: {machine()} (shared); load average at "
        f"the end {load:.1f}, so wall seconds carry other people's work; CPU seconds (user + "
        "system) and peak RSS (`ru_maxrss`) are each place child's own (`os.wait4`); load: "
        "the 1-minute load average when that run ended.\n\n" + "\n".join(lines) + "\n"
    )
    write_results(Path(args.out), text)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
