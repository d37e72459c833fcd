"""``beaconnav evaluate --monte-carlo N``: N seeded simulate + localise runs of a deployment,
on the engine ``--scheduler`` / ``--workers`` choose (:mod:`beaconnav.engine`)."""

from __future__ import annotations

import argparse
import functools
import json
import sys
from typing import Any

from beaconnav import limits
from beaconnav.cli.argtypes import add_engine_arguments, int_in, seed
from beaconnav.deployment import load_deployment
from beaconnav.engine import LOCAL_CLUSTER_MIN_TASKS, EngineChoice, run_tasks
from beaconnav.errors import BeaconnavError
from beaconnav.fileio import write_text_atomic
from beaconnav.limits import check_size
from beaconnav.localize.filter import LocalizerConfig
from beaconnav.localize.maps import FloorPlanMap
from beaconnav.maps.mapio import load_map
from beaconnav.montecarlo import RunResult, RunTask, one_run, run_tasks_for, summarise
from beaconnav.sim.trajectory import Trajectory
from beaconnav.sim.world import load_world

#: Upper bound on --monte-carlo (each run is seconds of CPU).
MAX_RUNS = 100_000


def add_arguments(parser: argparse.ArgumentParser) -> None:
    group = parser.add_argument_group(
        "Monte-Carlo (simulate + localise seeded runs; the engine is Dask)"
    )
    group.add_argument(
        "--monte-carlo",
        type=int_in(1, MAX_RUNS),
        metavar="N",
        help="simulate and localise N seeded runs of the deployment along the path; report the "
        "RMSE distribution, the worst run and blind stretches (the longest drive with no range)",
    )
    group.add_argument("--seed", type=seed, default=0, help="job seed 0..2^32-1 (default 0)")
    group.add_argument(
        "--particles", type=int_in(100, 1_000_000), default=2000, help="filter particles"
    )
    group.add_argument(
        "--global-start",
        action="store_true",
        help="start the filter with no pose (lateration) instead of docked at the route's start",
    )
    add_engine_arguments(
        group, f"in-process below {LOCAL_CLUSTER_MIN_TASKS} runs, else one per CPU"
    )


def one_run_within(budget: limits.Budget, task: RunTask) -> RunResult:
    """One run under the command's size budget (module level: Dask pickles it by name)."""
    with limits.using(budget):
        return one_run(task)


def run_monte_carlo(args: argparse.Namespace) -> int:
    deployment = load_deployment(args.deployment)
    world = load_world(args.path, args.map)
    localizer_map = FloorPlanMap(load_map(args.map))
    tasks = run_tasks_for(
        deployment,
        world,
        args.monte_carlo,
        args.seed,
        localizer_map=localizer_map,
        localizer=LocalizerConfig(n_particles=args.particles),
        docked_start=not args.global_start,
    )
    # Every run drives the same route: its simulated time is known before any run starts.
    try:
        route_s = Trajectory.along(
            world.polyline_xy, tasks[0].sim.speed_mps, tasks[0].sim.turn_rate_dps
        ).duration_s
    except ValueError as error:
        raise BeaconnavError(f"cannot drive the path: {error}") from None
    check_size(route_s, "each simulated run, in seconds,", "max_duration_s")
    choice = EngineChoice(scheduler=args.scheduler, workers=args.workers)
    stream = not args.json

    def streamed(index: int, result: RunResult) -> None:
        if stream:
            print(
                f"run {index:4d}  rmse {result.rmse_m:.3f} m  max {result.max_error_m:.3f} m  "
                f"blind {result.longest_blind_m:.2f} m",
                flush=True,
            )

    print(f"{len(tasks)} runs: {choice.describe(len(tasks))}", file=sys.stderr)
    # The run's budget goes with each task: a Dask worker process has only the defaults.
    within = functools.partial(one_run_within, limits.current())
    results = run_tasks(within, tasks, choice, label="monte-carlo", on_result=streamed)
    summary: dict[str, Any] = {"seed": args.seed, "deployment": args.deployment}
    summary.update(summarise(results))
    text = json.dumps(summary)
    if args.json_out:
        write_text_atomic(args.json_out, text + "\n")
    if args.json:
        print(text)
        return 0
    rmse = summary["rmse_m"]
    worst = summary["worst_run"]
    blind = summary["longest_blind_m"]
    print(
        f"rmse over {summary['runs']} runs: median {rmse['median']:.3f} m, mean "
        f"{rmse['mean']:.3f} m, p90 {rmse['p90']:.3f} m, "
        f"range {rmse['min']:.3f}..{rmse['max']:.3f} m"
    )
    print(
        f"worst run {worst['run']} (world seed {worst['world_seed']}): rmse "
        f"{worst['rmse_m']:.3f} m, max error {worst['max_error_m']:.3f} m"
    )
    print(f"longest blind stretch: median {blind['median']:.2f} m, max {blind['max']:.2f} m")
    if args.json_out:
        print(f"wrote {args.json_out}")
    return 0
