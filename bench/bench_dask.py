"""Monte-Carlo evaluation on Dask: the same seeded runs of the office deployment on a
LocalCluster of 1 and of 2 worker processes (wall time, CPU time, load), and a check that
both give identical per-run results.

Writes ``bench/results/dask.md``. Run alone with ``python -m bench.bench_dask [--runs N]``.

The deployment is ``beaconnav place`` on the bundled office (8 beacons, seed 1, its default
objective), placed once before the timed part. Each run's own CPU and wall time are measured
in its worker (``bench.tasktime``), so the speed-up line also says how much of a core the
runs got: on a loaded 2-core machine the wall-time speed-up is not that of an idle one.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from dataclasses import replace
from pathlib import Path

from beaconnav.cli import main as beaconnav
from beaconnav.deployment import load_deployment
from beaconnav.engine import EngineChoice, run_tasks
from beaconnav.localize.filter import LocalizerConfig
from beaconnav.localize.maps import FloorPlanMap
from beaconnav.maps.mapio import load_map
from beaconnav.montecarlo import RunResult, RunTask, one_run, run_tasks_for, summarise
from beaconnav.sim.world import load_world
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
RESULTS = Path(__file__).parent / "results" / "dask.md"
OFFICE = ROOT / "examples" / "office" / "office.yaml"
ROUTE = ROOT / "examples" / "office" / "office-route.yaml"
PARTICLES = 1000
SEED = 1


def _noop(x: int) -> int:
    return x


def timed(tasks: list[RunTask], workers: int) -> tuple[list[RunResult], JobTimes, float]:
    """The job on a LocalCluster of ``workers``: results, its times (cluster start-up
    included in the wall time) and the start-up of such a cluster (a one-task job)."""
    started = time.perf_counter()
    run_tasks(_noop, [0], EngineChoice(workers=workers), progress=False)
    startup_s = time.perf_counter() - started
    load_before = load_1min()
    started = time.perf_counter()
    timed_results = run_tasks(
        timing(one_run), tasks, EngineChoice(workers=workers), label=f"{workers} workers"
    )
    wall_s = time.perf_counter() - started
    job = job_times(workers, wall_s, timed_results, (load_before, load_1min()))
    return [t.result for t in timed_results], job, startup_s


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=100)
    parser.add_argument("--out", default=str(RESULTS))
    args = parser.parse_args(argv)
    started_at = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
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
    jobs: dict[int, JobTimes] = {}
    startups: dict[int, float] = {}
    outcomes: dict[int, list[RunResult]] = {}
    for workers in (1, 2):
        outcomes[workers], jobs[workers], startups[workers] = timed(tasks, workers)
        print(table_row(jobs[workers]), flush=True)
    identical = outcomes[1] == outcomes[2]
    summary = summarise(outcomes[1])
    one, two = jobs[1], jobs[2]
    net_one = replace(one, wall_s=one.wall_s - startups[1])
    net_two = replace(two, wall_s=two.wall_s - startups[2])
    speedup = speedup_line(net_one, net_two, "the runs, cluster start-up excluded")
    lines = [
        "# Monte-Carlo on Dask: 1 vs 2 worker processes (bench/bench_dask.py)",
        "",
        f"`python -m bench.bench_dask --runs {args.runs}`, started {started_at}: {args.runs} "
        f"seeded runs of the office deployment (`beaconnav place`, 8 beacons, seed {SEED}), "
        f"each simulated, localised ({PARTICLES} particles, the office map) and scored; a "
        "LocalCluster of 1 and of 2 worker processes (one thread each).",
        "",
        f"Machine: {machine()}. The machine may be shared: the 1-minute load average "
        "before and after each job is in the table. A task's *core share* is its own CPU time "
        "(`time.process_time` in the worker) over its wall time: 1.0 when it had a core to "
        "itself, lower when other processes took turns on it. *Cores used*: the tasks' CPU per "
        "second of the job's wall time (at most the number of workers).",
        "",
        "Wall time includes the cluster's start-up; the start-up alone (a one-task job on a "
        "fresh cluster of the same size) is in the last column and is taken out of the "
        "speed-up.",
        "",
        TABLE_HEADER[0] + " cluster start-up (s) |",
        TABLE_HEADER[1] + " --- |",
        *(f"{table_row(jobs[w])} {startups[w]:.1f} |" for w in (1, 2)),
        "",
        f"{speedup}.",
        f"Per-run results identical with 1 and 2 workers: {'yes' if identical else 'NO'}.",
        "",
        f"The deployment's numbers over the {summary['runs']} runs: RMSE median "
        f"{summary['rmse_m']['median']:.3f} m, p90 {summary['rmse_m']['p90']:.3f} m, max "
        f"{summary['rmse_m']['max']:.3f} m; longest blind stretch max "
        f"{summary['longest_blind_m']['max']:.2f} m.",
        "",
    ]
    print(speedup, flush=True)
    out = Path(args.out)
    write_results(out, "\n".join(lines))
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
