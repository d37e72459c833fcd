"""``beaconnav routes``: route heat maps and the route paper's min-max sensor placement."""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np

from beaconnav.cli.argtypes import (
    add_budget_arguments,
    finite_non_negative_float,
    finite_positive_float,
    int_in,
    seed,
    with_budget,
)
from beaconnav.errors import BeaconnavError
from beaconnav.fileio import check_run_files

#: Bounds of the command-line counts (the scenario file's trips share the first).
MAX_TRIPS = 100_000
MAX_ITERATIONS = 10_000_000
MAX_SENSORS = 100_000


def register(subparsers: Any) -> None:
    parser = subparsers.add_parser(
        "routes",
        description="Route-based placement (Montelo & Chen). A scenario file (examples/ward/"
        "ward-scenario.yaml) adds to a floor plan the points of interest, static obstacles "
        "with their material and areas where dynamic obstacles move. 'heatmap' runs A* trips "
        "between random points of interest, dropping the dynamic obstacles anew for every "
        "trip, and writes the route heat map P_i (PNG, and .npz for place --heatmap). 'place' "
        "chooses sensor locations by simulated annealing on the min-max objective J = max "
        "d_ij / (1 + C sum_k (v_ik - v_jk)^2), pairs weighted by the heat map, under the cost "
        "budget G and full coverage, with detection p = exp(-beta d) x obstacle "
        "transmissions (0 through walls).",
    )
    commands = parser.add_subparsers(dest="routes_command", required=True)
    heat = commands.add_parser("heatmap", help="A* trips -> the route heat map")
    heat.add_argument("--scenario", required=True, help="scenario YAML")
    heat.add_argument("--png", help="write the heat map picture here")
    heat.add_argument("--out", help="write the heat map (.npz) here, for place --heatmap")
    heat.add_argument("--trips", type=int_in(1, MAX_TRIPS), help="override the scenario's trips")
    heat.add_argument("--seed", type=seed, help="override the scenario's seed")
    add_budget_arguments(heat, "max_cells")
    heat.set_defaults(func=with_budget(run_heatmap))
    place = commands.add_parser("place", help="min-max placement by simulated annealing")
    place.add_argument("--scenario", required=True, help="scenario YAML")
    place.add_argument(
        "--sensors", type=int_in(1, MAX_SENSORS), help="number of sensors (default: G / c)"
    )
    place.add_argument(
        "--budget", type=finite_positive_float, help="total cost limit G (default: none)"
    )
    place.add_argument("--heatmap", help="heat map .npz (default: run the scenario's trips)")
    place.add_argument(
        "--start",
        choices=("lattice", "random"),
        default="lattice",
        help="search start: candidates nearest a triangular lattice of side sqrt(3) r, or random",
    )
    place.add_argument(
        "--iterations", type=int_in(1, MAX_ITERATIONS), default=3000, help="annealing steps"
    )
    place.add_argument(
        "--flip-weight-m",
        type=finite_non_negative_float,
        default=0.0,
        help="noise-resilience term (Dulman et al.): add this many metres to J times the "
        "heat-weighted share of route cells heard by < 3 sensors or with resilience below "
        "--flip-threshold-m (default 0: off)",
    )
    place.add_argument("--flip-threshold-m", type=finite_non_negative_float, default=0.1)
    place.add_argument("--seed", type=seed, default=0, help="random seed 0..2^32-1")
    place.add_argument("--out", required=True, help="deployment.yaml to write")
    place.add_argument("--png", help="write the heat map with the chosen sensors here")
    add_budget_arguments(place, "max_cells")
    place.set_defaults(func=with_budget(run_place))


def scenario_input_files(path: str) -> dict[str, list[Path]]:
    """The files reading a scenario touches: itself, its map YAML and the map's image."""
    from beaconnav.errors import InputFileError
    from beaconnav.maps.mapio import map_input_files
    from beaconnav.yamlio import load_located_yaml

    files = {"--scenario": [Path(path)]}
    try:
        located = load_located_yaml(path, "scenario file")
    except InputFileError:
        return files  # loading it reports the problem properly later
    map_name = located.data.get("map") if isinstance(located.data, dict) else None
    if isinstance(map_name, str) and map_name:
        files["the scenario's map"] = map_input_files(located.path.parent / map_name)
    return files


def run_heatmap(args: argparse.Namespace) -> int:
    if not args.png and not args.out:
        raise BeaconnavError("give --png and/or --out")
    check_run_files(
        scenario_input_files(args.scenario),
        {"--png": (args.png, "png"), "--out": (args.out, "heatmap")},
    )
    from beaconnav.placement.inputs import writing
    from beaconnav.placement.mobility.heatmap import route_heatmap, save_heatmap
    from beaconnav.placement.mobility.scenario import load_scenario

    scenario = load_scenario(args.scenario)
    heat, _ = route_heatmap(scenario, trips=args.trips, seed=args.seed)
    if args.out:
        with writing(args.out):
            save_heatmap(heat, args.out)
    if args.png:
        with writing(args.png):
            _heat_png(scenario, heat, args.png, f"{args.scenario}: route heat map", None)
    visited = int(np.sum(heat.visits > 0))
    print(
        f"{heat.trips - heat.failed_trips} of {heat.trips} trips routed; {visited} of "
        f"{int(heat.navigable.sum())} navigable cells visited; busiest cell on "
        f"{100 * heat.visits.max() / max(1, heat.trips - heat.failed_trips):.0f} % of the trips"
        + "".join(f" -> {path}" for path in (args.out, args.png) if path)
    )
    return 0


def _heat_png(scenario: Any, heat: Any, path: str, title: str, sensors: Any) -> None:
    from beaconnav.placement.grid_render import write_grid_png

    values = np.where(heat.navigable, heat.probability, np.nan)
    write_grid_png(
        scenario.plan,
        values,
        path,
        title=title,
        label="P_i (share of visits)",
        colour_map="YlOrRd",
        clip_quantile=None,
        values_bounds=heat.bounds,
        polylines=[o.polygon for o in scenario.obstacles]
        + [a.polygon for a in scenario.dynamic_areas],
        points_xy=scenario.poi_xy,
        beacon_xy=sensors,
    )


def run_place(args: argparse.Namespace) -> int:
    check_run_files(
        {**scenario_input_files(args.scenario), "--heatmap": args.heatmap},
        {"--out": (args.out, "deployment"), "--png": (args.png, "png")},
    )
    from beaconnav.deployment import Beacon, CoverageModel, Deployment, save_deployment
    from beaconnav.placement.inputs import relative_to, writing
    from beaconnav.placement.mobility.heatmap import load_heatmap, route_heatmap, sensor_field
    from beaconnav.placement.mobility.minmax import (
        anneal,
        flip_term,
        lattice_start,
        route_problem,
    )
    from beaconnav.placement.mobility.scenario import load_scenario

    scenario = load_scenario(args.scenario)
    field = sensor_field(scenario)
    if args.heatmap:
        heat = load_heatmap(args.heatmap)
        if heat.visits.shape != field.shape or not math.isclose(heat.grid_m, field.grid_m):
            raise BeaconnavError(
                f"{args.heatmap}: a {heat.visits.shape} grid of {heat.grid_m:g} m, but "
                f"{args.scenario} makes {field.shape} cells of {field.grid_m:g} m"
            )
    else:
        heat, _ = route_heatmap(scenario, field)
    problem = route_problem(scenario, field, heat)
    if args.budget is not None and not (math.isfinite(args.budget) and args.budget > 0):
        raise BeaconnavError(f"--budget must be a positive number, not {args.budget}")
    n = args.sensors
    if n is None:
        if args.budget is None:
            raise BeaconnavError("give --sensors or --budget")
        n = math.floor(args.budget / float(problem.cost.min()) + 1e-9)
    if not 1 <= n <= problem.m:
        raise BeaconnavError(f"--sensors {n}: there are {problem.m} candidate locations")
    start = lattice_start(problem, n, scenario.sensors.range_m) if args.start == "lattice" else None
    for option, value in (
        ("--flip-weight-m", args.flip_weight_m),
        ("--flip-threshold-m", args.flip_threshold_m),
    ):
        if not (math.isfinite(value) and value >= 0):
            raise BeaconnavError(f"{option} must be a number >= 0, not {value}")
    extra = flip_term(problem, args.flip_threshold_m) if args.flip_weight_m > 0 else None
    result = anneal(
        problem, n, args.budget, start, args.iterations, args.seed, extra, args.flip_weight_m
    )
    chosen = result.chosen
    out = Path(args.out)
    beacons = [
        Beacon(id=i + 1, x=float(x), y=float(y), theta_deg=0.0)
        for i, (x, y) in enumerate(problem.candidate_xy[chosen])
    ]
    deployment = Deployment(
        beacons=beacons,
        model=CoverageModel(coverage="disc", max_range_m=scenario.sensors.range_m),
        score={
            "objective": "route-minmax",
            "j_m": result.score.j_m,
            "uncovered_cells": result.score.uncovered,
            "mean_spread_m": result.score.spread_m,
            "cost": float(problem.cost[chosen].sum()),
            "budget": args.budget,
            "start": args.start,
            "flip_weight_m": float(args.flip_weight_m),
            "flip_risk_share": None if extra is None else float(extra(chosen)),
            "seed": int(args.seed),
        },
        map_file=relative_to(scenario.map_file, out.parent),
        heatmap_file=relative_to(Path(args.heatmap), out.parent) if args.heatmap else None,
    )
    with writing(out):
        save_deployment(out, deployment)
    if args.png:
        with writing(args.png):
            _heat_png(
                scenario,
                heat,
                args.png,
                f"{n} sensors, J = {result.score.j_m:.2f} m",
                problem.candidate_xy[chosen],
            )
    coverage = "every navigable cell covered"
    if result.score.uncovered:
        coverage = f"{result.score.uncovered} navigable cells NOT covered"
        print(
            f"beaconnav routes place: warning: full coverage (constraint 6) not reached with "
            f"{n} sensors: {result.score.uncovered} navigable cells unheard",
            file=sys.stderr,
        )
    print(
        f"placed {n} sensors (cost {problem.cost[chosen].sum():g}"
        f"{'' if args.budget is None else f' of G = {args.budget:g}'}): J = "
        f"{result.score.j_m:.3f} m, {coverage}; {result.evaluations} evaluations -> {out}"
    )
    return 0
