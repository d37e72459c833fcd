"""Monte-Carlo evaluation on Dask: the same seeded runs of the office deployment on a
LocalCluster of 1 and of 2 worker processes (wall time, CPU time, load), and a check that
both give identical per-run results.

Writes ``bench/results/dask.md``. Run alone with ``python -m bench.bench_dask [--runs N]``.

The deployment is ``beaconnav place`` on the bundled office (8 beacons, seed 1, its default
objective), placed once before the timed part. CPU time is this process plus its reaped
children (the worker processes, counted when the cluster closes). The machine is shared
with other work: the load average is reported next to every number, and wall-time speed-up
on a loaded 2-core machine is not the speed-up on an idle one.
"""

from __future__ import annotations

import argparse
import os
import platform
import tempfile
import time
from pathlib import Path

from beaconnav.cli import main as beaconnav
from beaconnav.deployment import load_deployment
from beaconnav.engine import EngineChoice, run_tasks
from beaconnav.localize.filter import LocalizerConfig
from beaconnav.localize.maps import FloorPlanMap
from beaconnav.maps.mapio import load_map
from beaconnav.montecarlo import RunResult, one_run, run_tasks_for, summarise
from beaconnav.sim.world import load_world
from bench.notes import with_notes

ROOT = Path(__file__).resolve().parents[1]
RESULTS = Path(__file__).parent / "results" / "dask.md"
OFFICE = ROOT / "examples" / "office" / "office.yaml"
ROUTE = ROOT / "examples" / "office" / "office-route.yaml"
PARTICLES = 1000
SEED = 1


def _cpu_s() -> float:
    times = os.times()
    return times.user + times.system + times.children_user + times.children_system


def timed(tasks: list, workers: int) -> tuple[list[RunResult], float, float, tuple[float, float]]:  # type: ignore[type-arg]
    load_before = os.getloadavg()[0]
    wall0, cpu0 = time.perf_counter(), _cpu_s()
    results = run_tasks(one_run, tasks, EngineChoice(workers=workers), label=f"{workers} workers")
    wall, cpu = time.perf_counter() - wall0, _cpu_s() - cpu0
    return results, wall, cpu, (load_before, os.getloadavg()[0])


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=100)
    parser.add_argument("--out", default=str(RESULTS))
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        deployment_file = Path(tmp) / "office-deployment.yaml"
        status = beaconnav(
            ["place", "--map", str(OFFICE), "--path", str(ROUTE), "--beacons", "8",
             "--seed", str(SEED), "--out", str(deployment_file)]
        )  # fmt: skip
        if status != 0:
            raise RuntimeError("beaconnav place failed on the office")
        deployment = load_deployment(deployment_file)
    tasks = run_tasks_for(
        deployment,
        load_world(ROUTE, OFFICE),
        args.runs,
        SEED,
        localizer_map=FloorPlanMap(load_map(OFFICE)),
        localizer=LocalizerConfig(n_particles=PARTICLES),
    )
    rows = []
    outcomes = {}
    for workers in (1, 2):
        results, wall, cpu, load = timed(tasks, workers)
        outcomes[workers] = results
        rows.append((workers, wall, cpu, load))
        print(f"{workers} workers: wall {wall:.1f} s, cpu {cpu:.1f} s, load {load}", flush=True)
    identical = outcomes[1] == outcomes[2]
    summary = summarise(outcomes[1])
    wall_1, wall_2 = rows[0][1], rows[1][1]
    lines = [
        "# Monte-Carlo on Dask: 1 vs 2 worker processes (bench/bench_dask.py)",
        "",
        f"`python -m bench.bench_dask --runs {args.runs}`: {args.runs} seeded runs of the office "
        f"deployment (`beaconnav place`, 8 beacons, seed {SEED}), each simulated, localised "
        f"({PARTICLES} particles, the office map) and scored; a LocalCluster of 1 and of 2 "
        "worker processes (one thread each), cluster start-up included.",
        "",
        f"Machine: {os.cpu_count()} CPUs, {platform.machine()}, Python "
        f"{platform.python_version()}. **Shared with other jobs while measured**: the load "
        "average (1 min) before and after each row is in the table; the numbers are under "
        "that load, not on an idle machine.",
        "",
        "| workers | wall (s) | CPU (s, this process + workers) | load before / after |",
        "| --- | --- | --- | --- |",
    ]
    for workers, wall, cpu, (before, after) in rows:
        lines.append(f"| {workers} | {wall:.1f} | {cpu:.1f} | {before:.1f} / {after:.1f} |")
    rmse = summary["rmse_m"]
    lines += [
        "",
        f"Speed-up 2 vs 1 workers (wall): {wall_1 / wall_2:.2f}x.",
        f"Per-run results identical with 1 and 2 workers: {'yes' if identical else 'NO'}.",
        "",
        f"The deployment's numbers over the {summary['runs']} runs: RMSE median "
        f"{rmse['median']:.3f} m, p90 {rmse['p90']:.3f} m, max {rmse['max']:.3f} m; "
        f"longest blind stretch max {summary['longest_blind_m']['max']:.2f} m.",
        "",
    ]
    out = Path(args.out)
    out.write_text(with_notes(out, "\n".join(lines)), encoding="utf-8")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
