"""Decomposed placement on Dask (``beaconnav.placement.decompose``): the bundled warehouse with
150 beacons against the single-process solver given the same time, the region phase on 1 vs
2 worker processes, and how time grows with floor size.

Writes ``bench/results/decompose.md`` (+ ``decompose-scaling.png``). Run alone with
``python -m bench.bench_decompose [--parts warehouse,speedup,scaling]`` (``make
bench-decompose`` runs all three). Every row carries the load average before and after it:
the machine is shared and wall times under load are not those of an idle machine.

* warehouse: ``solve_decomposed`` (25 m regions, 3 m overlap, ``best`` per region, 2 worker
  processes, ``--time-limit`` T), then ``search.solve(..., "exact", time_limit_s=<the
  decomposed run's wall time>)`` on the whole floor in this process: objective, bound, gap.
* speedup: the region phase alone (``run_tasks(solve_region, ...)``, ``best`` without a time
  limit, so both runs do the same work and must give the same placements) on a LocalCluster
  of 1 and of 2 workers; cluster start-up included and also reported on its own; the serial
  steps (stitch, swaps, bound) once.
* scaling: generated warehouses of growing width (``WarehouseSpec``), beacons in proportion
  to route length; time per phase.
"""

from __future__ import annotations

import argparse
import os
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from beaconnav.deployment import CoverageModel
from beaconnav.engine import EngineChoice, run_tasks
from beaconnav.maps.paths import sample_path
from beaconnav.maps.synthetic import WarehouseSpec, generate_warehouse
from beaconnav.placement.build import build_problem, heard_candidates
from beaconnav.placement.candidates import corner_candidates
from beaconnav.placement.decompose import (
    RegionTask,
    allocate_budget,
    grid_regions,
    solve_decomposed,
    solve_region,
    sub_problem,
)
from beaconnav.placement.inputs import candidates_for, load_inputs, problem_for
from beaconnav.placement.problem import PlacementProblem
from beaconnav.placement.search import solve
from bench.machine import machine
from bench.notes import write_results
from bench.tasktime import (
    TABLE_HEADER,
    JobTimes,
    job_times,
    load_1min,
    speedup_line,
    table_row,
    timing,
)

ROOT = Path(__file__).resolve().parents[1]
RESULTS = Path(__file__).parent / "results" / "decompose.md"
PLOT = Path(__file__).parent / "results" / "decompose-scaling.png"
MAP = ROOT / "examples" / "warehouse" / "warehouse.yaml"
ROUTE = ROOT / "examples" / "warehouse" / "warehouse-route.yaml"
REGION_M, OVERLAP_M, SEED = 25.0, 3.0, 1


def load() -> str:
    return f"{os.getloadavg()[0]:.1f}"


def warehouse_problem() -> PlacementProblem:
    inputs = load_inputs(MAP, ROUTE, CoverageModel())
    candidates = heard_candidates(
        inputs.plan, candidates_for(inputs, None), inputs.model, inputs.path.sample_xy
    )
    return problem_for(inputs, candidates)


def part_warehouse(problem: PlacementProblem, beacons: int, time_limit_s: float) -> list[str]:
    before = load()
    decomposed = solve_decomposed(
        problem,
        beacons,
        region_m=REGION_M,
        overlap_m=OVERLAP_M,
        algorithm="best",
        seed=SEED,
        time_limit_s=time_limit_s,
        engine=EngineChoice(workers=2),
        progress=False,
    )
    wall = decomposed.timings_s["total_s"]
    middle = load()
    single = solve(problem, beacons, "exact", seed=SEED, time_limit_s=wall)
    after = load()
    t = decomposed.timings_s
    lines = [
        f"## Warehouse, {beacons} beacons ({problem.k} poses, {problem.s} samples)",
        "",
        f"Decomposed: {len(decomposed.regions)} regions of {REGION_M:g} m (overlap "
        f"{OVERLAP_M:g} m), `best` per region, 2 worker processes, `time_limit_s={time_limit_s:g}`."
        " Single process: `solve(problem, n, 'exact', time_limit_s=<decomposed wall time>)` "
        "(local-search warm start + the whole floor's MILP), in this process.",
        "",
        "| solver | utility | upper bound | gap | wall (s) | load before / after |",
        "| --- | --- | --- | --- | --- | --- |",
        f"| decomposed + swaps + MILP bound | {decomposed.utility:.3f} | "
        f"{decomposed.upper_bound:.3f} | {100 * decomposed.gap:.2f} % | {wall:.1f} | "
        f"{before} / {middle} |",
        f"| single-process exact, same time | {single.utility:.3f} | "
        f"{single.upper_bound or float('nan'):.3f} | {100 * (single.gap or float('nan')):.2f} % "
        f"| {single.runtime_s:.1f} | {middle} / {after} |",
        "",
        f"Decomposed phases (s): split {t['split_s']:.1f}, regions {t['regions_s']:.1f} "
        f"(cluster start included), whole-floor compile {t['compile_s']:.1f} (in a thread of "
        f"the client, during the region phase), stitch {t['stitch_s']:.1f} (includes waiting "
        "for the compile), "
        f"swaps {t['swaps_s']:.1f} ({decomposed.swaps} swaps: {decomposed.stitched_utility:.3f} "
        f"-> {decomposed.utility:.3f}), bound {t['bound_s']:.1f}.",
        "",
    ]
    return lines


def region_tasks(problem: PlacementProblem, beacons: int) -> list[RegionTask]:
    regions = grid_regions(problem, REGION_M, OVERLAP_M)
    budget = allocate_budget(problem, regions, beacons)
    seeds = np.random.SeedSequence(SEED).spawn(len(regions))
    return [
        RegionTask(
            r.index,
            sub_problem(problem, r.candidates, r.samples),
            r.candidates,
            budget[r.index],
            "best",
            int(seeds[r.index].generate_state(1)[0]),
            None,
        )
        for r in regions
    ]


def _noop(x: int) -> int:
    return x


def part_speedup(problem: PlacementProblem, beacons: int) -> list[str]:
    tasks = region_tasks(problem, beacons)
    jobs: dict[int, JobTimes] = {}
    startups: dict[int, float] = {}
    placements = []
    for workers in (1, 2):
        started = time.perf_counter()
        run_tasks(_noop, [0], EngineChoice(workers=workers), progress=False)
        startups[workers] = time.perf_counter() - started
        before = load_1min()
        started = time.perf_counter()
        timed = run_tasks(
            timing(solve_region), tasks, EngineChoice(workers=workers), progress=False
        )
        wall = time.perf_counter() - started
        placements.append([t.result.chosen for t in timed])
        jobs[workers] = job_times(workers, wall, timed, (before, load_1min()))
        print(table_row(jobs[workers]), flush=True)
    gross = jobs[1].wall_s / jobs[2].wall_s
    net = {w: replace(jobs[w], wall_s=jobs[w].wall_s - startups[w]) for w in (1, 2)}
    speedup = speedup_line(net[1], net[2], "region phase, cluster start-up excluded")
    print(speedup, flush=True)
    lines = [
        f"## Region phase: 1 vs 2 worker processes ({len(tasks)} regions, {beacons} beacons)",
        "",
        "`run_tasks(solve_region, tasks, EngineChoice(workers=w))`, `best` per region with no "
        "time limit (the same work in both runs). Cluster start-up: a separate one-task job "
        "on a fresh cluster of the same size, taken out of the speed-up. Each region's own CPU "
        "and wall time are measured in its worker (`bench/tasktime.py`): *core share* = a "
        "task's CPU / its wall (1.0 when it had a core to itself), *cores used* = the tasks' "
        "CPU per second of the job's wall time (at most the worker count).",
        "",
        TABLE_HEADER[0] + " cluster start-up (s) |",
        TABLE_HEADER[1] + " --- |",
        *(f"{table_row(jobs[w])} {startups[w]:.1f} |" for w in (1, 2)),
        "",
        f"{speedup}.",
        f"With start-up: {gross:.2f}x. Region placements identical with 1 and 2 workers: "
        f"{'yes' if placements[0] == placements[1] else 'NO'}.",
        "",
    ]
    return lines


def part_scaling(widths: list[float]) -> tuple[list[str], list[tuple[int, int, float]]]:
    lines = [
        "## Scaling: generated warehouses of growing width (60 m deep, seed 2)",
        "",
        "Beacons: one per 10 m of route, at most half the mounting points. "
        "`solve_decomposed` (25 m regions, `best`, 2 workers, "
        "bound 30 s).",
        "",
        "| width (m) | poses | samples | route (m) | beacons | regions | regions (s) | "
        "stitch (s) | swaps (s) | bound (s) | total (s) | gap | load before / after |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    points = []
    for width in widths:
        before = load()
        spec = replace(WarehouseSpec(), width_m=width, docks=max(2, round(width / 12.5)))
        warehouse = generate_warehouse(2, spec)
        sampled = sample_path(warehouse.plan, warehouse.path)
        model = CoverageModel()
        candidates = heard_candidates(
            warehouse.plan,
            corner_candidates(warehouse.plan, model.orientations),
            model,
            sampled.sample_xy,
        )
        problem = build_problem(warehouse.plan, sampled, model, candidates)
        points_heard = int(np.unique(problem.candidate_location).size)
        beacons = max(5, min(round(sampled.length_m / 10.0), points_heard // 2))
        result = solve_decomposed(
            problem,
            beacons,
            region_m=REGION_M,
            overlap_m=OVERLAP_M,
            seed=SEED,
            bound_time_s=30.0,
            engine=EngineChoice(workers=2),
            progress=False,
        )
        t = result.timings_s
        lines.append(
            f"| {width:g} | {problem.k} | {problem.s} | {sampled.length_m:.0f} | {beacons} | "
            f"{len(result.regions)} | {t['regions_s']:.1f} | {t['stitch_s']:.1f} | "
            f"{t['swaps_s']:.1f} | {t['bound_s']:.1f} | {t['total_s']:.1f} | "
            f"{100 * result.gap:.2f} % | {before} / {load()} |"
        )
        points.append((problem.k, beacons, t["total_s"] - t["bound_s"]))
    lines.append("")
    return lines, points


def plot(points: list[tuple[int, int, float]], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    k = [p[0] for p in points]
    seconds = [p[2] for p in points]
    figure, axes = plt.subplots(figsize=(5, 4))
    axes.loglog(k, seconds, "o-")
    for kk, n, s in points:
        axes.annotate(f"{n} beacons", (kk, s), textcoords="offset points", xytext=(4, -10))
    axes.set_xlabel("candidate poses")
    axes.set_ylabel("time without the bound (s)")
    axes.set_title("decomposed placement, 2 workers")
    axes.grid(True, which="both", alpha=0.3)
    figure.tight_layout()
    figure.savefig(path, dpi=100)


def scaling_points(results: Path) -> list[tuple[int, int, float]]:
    """(poses, beacons, total - bound seconds) of the scaling rows of a results file."""
    points = []
    in_scaling = False
    for line in results.read_text(encoding="utf-8").splitlines():
        if line.startswith("## "):
            in_scaling = line.startswith("## Scaling")
        cells = [c.strip() for c in line.strip("|").split("|")]
        if in_scaling and len(cells) == 13 and cells[1].isdigit():
            points.append((int(cells[1]), int(cells[4]), float(cells[10]) - float(cells[9])))
    return points


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--parts", default="warehouse,speedup,scaling")
    parser.add_argument("--beacons", type=int, default=150)
    parser.add_argument("--time-limit", type=float, default=300.0)
    parser.add_argument("--widths", default="35,70,140")
    parser.add_argument("--out", default=str(RESULTS))
    parser.add_argument(
        "--replot",
        metavar="FILES",
        help="measure nothing: redraw decompose-scaling.png from the scaling rows of these "
        "results files (comma-separated), e.g. decompose.md and a --widths 280 run's file",
    )
    args = parser.parse_args(argv)
    if args.replot is not None:
        points = sorted(p for f in args.replot.split(",") for p in scaling_points(Path(f)))
        plot(points, PLOT)
        print(f"wrote {PLOT} ({len(points)} points)")
        return
    parts = args.parts.split(",")
    started = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
    clock_s = time.perf_counter()
    lines = [
        "# Decomposed placement on Dask (bench/bench_decompose.py)",
        "",
        f"`python -m bench.bench_decompose --parts {args.parts} --beacons {args.beacons} "
        f"--time-limit {args.time_limit:g} --widths {args.widths}`, started {started}. "
        f"Machine: {machine()}. **Shared with other jobs**: the 1-minute load average "
        "before and after each row is given; wall times are under that load.",
        "",
    ]
    out = Path(args.out)

    def write(extra: list[str]) -> None:  # after every part, so a cut-short run keeps its rows
        lines.extend(extra)
        write_results(out, "\n".join(lines))

    problem = warehouse_problem() if {"warehouse", "speedup"} & set(parts) else None
    if "warehouse" in parts and problem is not None:
        write(part_warehouse(problem, args.beacons, args.time_limit))
    if "speedup" in parts and problem is not None:
        write(part_speedup(problem, args.beacons))
    if "scaling" in parts:
        scaling, points = part_scaling([float(w) for w in args.widths.split(",")])
        picture = PLOT if out == RESULTS else out.with_name(f"{out.stem}-scaling.png")
        plot(points, picture)
        write([*scaling, f"![time vs candidates]({picture.name})", ""])
    print(f"wrote {out} in {time.perf_counter() - clock_s:.0f} s")


if __name__ == "__main__":
    main()
