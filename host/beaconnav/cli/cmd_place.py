"""``beaconnav place``: choose beacon poses that maximise the path utility; write a deployment."""

from __future__ import annotations

import argparse
import contextlib
import logging
import math
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from beaconnav._types import BoolArray
from beaconnav.cli.argtypes import (
    add_budget_arguments,
    add_engine_arguments,
    finite_float,
    finite_non_negative_float,
    finite_positive_float,
    float_in,
    non_negative_int,
    seed,
    whole_number,
    with_budget,
)
from beaconnav.deployment import Beacon, Deployment, save_deployment
from beaconnav.engine import EngineChoice, check_choice
from beaconnav.errors import BeaconnavError
from beaconnav.fileio import check_run_files
from beaconnav.maps.mapio import map_input_files
from beaconnav.placement.build import check_problem_memory, heard_problem
from beaconnav.placement.candidates import Candidates, CornerCounts
from beaconnav.placement.decompose import DEFAULT_BOUND_S, DEFAULT_REGION_M
from beaconnav.placement.inputs import (
    Inputs,
    add_model_arguments,
    add_wall_arguments,
    candidates_for,
    load_inputs,
    model_from_arguments,
    problem_for,
    relative_to,
    walls_from_arguments,
    writing,
)
from beaconnav.placement.problem import PlacementProblem, class_fractions
from beaconnav.placement.route_model import RouteModel, check_max_blind, route_problem
from beaconnav.placement.search import ROUTE_ALGORITHMS, Solution
from beaconnav.placement.spacing import spacing_conflicts

logger = logging.getLogger(__name__)

#: A share in (0, 1]: --quantile, --p-clean.
_share = float_in(0.0, 1.0, low_open=True)

ALGORITHMS = ("hc", "sa", "cd", "gh", "bf", "exact", "best")
OBJECTIVES = ("route", "paper")
DEFAULT_MIN_SPACING_M = 0.3
MAX_BEACON_ID = 254
MAX_SCHEDULED_BEACONS = 8  # CONFIG beacon_ids (protocol/spec.yaml) has 8 slots


def register(subparsers: Any) -> None:
    parser = subparsers.add_parser(
        "place",
        description="Builds the placement problem (candidate poses at wall corners or from "
        "--candidates, coverage with line of sight, path samples) and searches it. The default "
        "objective (route) minimises the robot's predicted worst position error along the "
        "route in the path file's order (odometry between range fixes, the board's ping "
        "schedule, range-dependent noise; docs/placement.md); --max-blind-m bounds the longest "
        "stretch of route without a range. --objective paper is the placement paper's coverage "
        "utility: hc/sa/cd/gh/bf are its algorithms, exact proves optimality (or reports the "
        "gap reached within --time-limit). best runs the strongest search; with the route "
        "objective, exact first solves the blind-stretch constraint as a MILP (proves it "
        "infeasible, or starts the search from a feasible placement). --strategy lattice "
        "instead lays disc beacons on a triangular lattice of side sqrt(3)*R over the free space "
        "(open areas; Lasla et al.): one layer covers everything once, --lattice-layers 2 adds "
        "the second layer shifted to cut every first-layer cell into three equal parts "
        "(--second-layer three) or four (four); --path and --beacons are not used. --start "
        "lattice starts the search from such a lattice instead (snapped to the candidates). "
        "--flip-weight-m adds the noise-resilience term (flip risk along the route) to the "
        "route objective.",
    )
    parser.add_argument("--map", help="ROS map YAML or plain floor plan YAML (one floor)")
    parser.add_argument(
        "--site",
        help="site YAML (floors with map, route and beacons, or a global budget split across "
        "floors; --objective paper): writes one deployment per floor into the --out directory",
    )
    parser.add_argument("--path", help="path YAML (waypoints); needed by --strategy search")
    parser.add_argument(
        "--beacons", type=whole_number, help="number of beacons N; needed by --strategy search"
    )
    parser.add_argument(
        "--strategy",
        choices=("search", "lattice"),
        default="search",
        help="search the path's candidate poses (default) or lay a triangular lattice",
    )
    parser.add_argument(
        "--lattice-layers",
        type=whole_number,
        choices=(1, 2),
        default=1,
        help="layers of the lattice (--strategy lattice, --start lattice); default 1",
    )
    parser.add_argument(
        "--second-layer",
        choices=("three", "four"),
        default="three",
        help="the 2-TLA's second layer: cuts every first-layer cell into three equal parts "
        "(the paper's best) or four",
    )
    parser.add_argument(
        "--start",
        choices=("greedy", "lattice"),
        default="greedy",
        help="search starts (best, exact): randomised greedy (default), or also a triangular "
        "lattice of side sqrt(3)*R (R = --max-range-m, --lattice-layers) over the route's "
        "bounding box, snapped to the nearest candidate mounting points, improved first",
    )
    parser.add_argument(
        "--heatmap",
        help="route heat map .npz (beaconnav routes heatmap): weights each path sample by how "
        "often trips cross its cell; the samples keep the path file's order",
    )
    parser.add_argument("--algorithm", choices=ALGORITHMS, default="best")
    parser.add_argument("--seed", type=seed, default=0, help="random seed 0..2^32-1")
    parser.add_argument(
        "--time-limit", type=finite_positive_float, default=None, help="seconds (default: none)"
    )
    parser.add_argument("--candidates", help="candidate mounting points YAML")
    parser.add_argument(
        "--out", required=True, help="deployment.yaml to write (with --site: a directory)"
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    route = parser.add_argument_group("objective")
    route.add_argument(
        "--objective",
        choices=OBJECTIVES,
        default=None,
        help="route: predicted worst position error along the ordered route (the default); "
        "paper: the placement paper's coverage-class utility (the default for the paper's "
        "algorithms hc/sa/cd/gh/bf)",
    )
    route.add_argument(
        "--max-blind-m",
        type=finite_positive_float,
        default=None,
        help="route objective: no stretch of route longer than this without a beacon heard",
    )
    route.add_argument(
        "--min-spacing-m",
        type=finite_non_negative_float,
        default=DEFAULT_MIN_SPACING_M,
        help="no two beacons closer than this, with every algorithm and objective (default "
        "%(default)s m; stacked beacons add no geometry)",
    )
    route.add_argument(
        "--robust",
        type=non_negative_int,
        default=0,
        metavar="K",
        help="route objective: optimise the worst case over any K dead beacons (default 0)",
    )
    route.add_argument(
        "--quantile",
        type=_share,
        default=RouteModel.quantile,
        help="route objective: minimise this quantile (by route length) of the weighted "
        "error instead of the worst (default %(default)s = the worst)",
    )
    route.add_argument(
        "--flip-weight-m",
        type=finite_float,  # >= 0 checked in run (one line naming the option)
        default=0.0,
        metavar="W",
        help="route objective: add W metres x the share of the route (by length and weight) "
        "at flip risk to the predicted worst error. A spot is at flip risk when fewer than 3 "
        "beacons hear it, or when range noise of 3 sigma could flip the fix to its mirror image "
        "in the line of two beacons (Dulman et al.'s noise resilience; the sheet's flip-risk "
        "zones): the error prediction assumes the filter tracks and does not see such jumps. "
        "W = 0.05 trades 5 cm of worst error for the whole route at risk (default 0: off)",
    )
    route.add_argument(
        "--speed-mps",
        type=finite_positive_float,
        default=RouteModel.speed_mps,
        help="robot speed on the route",
    )
    route.add_argument(
        "--range-sigma-m",
        type=finite_non_negative_float,
        default=RouteModel.range_sigma0_m,
        help="range noise at 0 m (default %(default)s, the localiser's SRF04 preset)",
    )
    route.add_argument(
        "--range-sigma-per-m",
        type=finite_non_negative_float,
        default=RouteModel.range_sigma_per_m,
        help="range noise growth per metre (default %(default)s)",
    )
    route.add_argument(
        "--p-clean",
        type=_share,
        default=RouteModel.p_clean,
        help="share of heard pings that give a usable range (default %(default)s)",
    )
    large = parser.add_argument_group(
        "large floors (--objective paper): regions solved in parallel on Dask, stitched, "
        "improved by swaps over the whole floor, bounded by the floor's MILP (docs/engine.md)"
    )
    large.add_argument(
        "--region-m",
        type=finite_positive_float,
        default=None,
        help="split the floor into square regions of this side (metres) and solve them in "
        f"parallel (e.g. {DEFAULT_REGION_M:g}); without it the floor is one problem",
    )
    large.add_argument(
        "--overlap-m",
        type=finite_non_negative_float,
        default=None,
        help="samples this close to a region also count in its objective (default: the "
        "coverage model's reach, --max-range-m)",
    )
    large.add_argument(
        "--bound-time",
        type=finite_positive_float,
        default=None,
        help="seconds for the global bound (the floor's MILP from the stitched placement; "
        f"default: what --time-limit leaves, else {DEFAULT_BOUND_S:g})",
    )
    add_engine_arguments(large, "in-process below 16 regions, else one per CPU")
    add_model_arguments(parser)
    add_wall_arguments(parser)
    add_budget_arguments(parser, "max_cells", "max_samples", "max_memory_mb")
    parser.set_defaults(func=with_budget(run))


class ProgressBar:
    """The solver's ``progress(fraction_done)`` callback, shown with tqdm on stderr."""

    STEPS = 1000

    def __init__(self, description: str, enabled: bool) -> None:
        from tqdm import tqdm

        # disable=None: tqdm turns itself off when stderr is not a terminal.
        self._bar = tqdm(
            total=self.STEPS,
            desc=description,
            bar_format="{desc}: {percentage:3.0f}%|{bar}| {elapsed}<{remaining}",
            disable=None if enabled else True,
        )
        self._done = 0

    def __call__(self, fraction_done: float) -> None:
        done = min(self.STEPS, max(0, round(float(fraction_done) * self.STEPS)))
        if done > self._done:
            self._bar.update(done - self._done)
            self._done = done

    def close(self) -> None:
        self._bar.close()


@contextlib.contextmanager
def stage(description: str, enabled: bool) -> Iterator[ProgressBar]:
    """A progress bar for one stage of the command, closed (at 100 %) when it ends."""
    bar = ProgressBar(description, enabled)
    try:
        yield bar
        bar(1.0)
    finally:
        bar.close()


def route_model_from_arguments(args: argparse.Namespace) -> RouteModel:
    check_max_blind(args.max_blind_m)
    model = RouteModel(
        speed_mps=float(args.speed_mps),
        range_sigma0_m=float(args.range_sigma_m),
        range_sigma_per_m=float(args.range_sigma_per_m),
        p_clean=float(args.p_clean),
        quantile=float(args.quantile),
    )
    try:
        model.check()
    except ValueError as error:
        raise BeaconnavError(str(error)) from None
    return model


def run(args: argparse.Namespace) -> int:
    if args.site is not None:
        if args.start != "greedy" or args.flip_weight_m:
            raise BeaconnavError(
                "--start lattice and --flip-weight-m are options of one floor's search, not of "
                "--site"
            )
        from beaconnav.cli.place_site import run_site

        return run_site(args)
    if args.map is None:
        raise BeaconnavError("give --map (one floor) or --site (a site file of floors)")
    if args.strategy == "lattice":
        from beaconnav.cli.place_lattice import run_lattice

        return run_lattice(args)
    for option, value in (("--path", args.path), ("--beacons", args.beacons)):
        if value is None:
            raise BeaconnavError(f"{option} is needed with --strategy search")
    check_run_files(
        {
            "--map": map_input_files(args.map),
            "--path": args.path,
            "--candidates": args.candidates,
            "--heatmap": args.heatmap,
        },
        {"--out": (args.out, "deployment")},
    )
    model = model_from_arguments(args)
    engine = EngineChoice(scheduler=args.scheduler, workers=args.workers)
    if args.region_m is None:
        for option, value in (
            ("--overlap-m", args.overlap_m),
            ("--bound-time", args.bound_time),
            ("--scheduler", args.scheduler),
            ("--workers", args.workers),
        ):
            if value is not None:
                raise BeaconnavError(f"{option} is used with --region-m (a decomposed floor)")
    else:
        if args.objective == "route":
            raise BeaconnavError(
                "--region-m decomposes the additive paper objective (--objective paper); the "
                "route objective is a worst case along the whole route (docs/engine.md)"
            )
        if args.start == "lattice":
            raise BeaconnavError(
                "--start lattice starts one search over the whole floor; --region-m solves "
                "regions apart"
            )
        args.objective = "paper"
        check_choice(engine)  # an unreachable scheduler: one line now, not after the build
    if args.objective is None:
        args.objective = "route" if args.algorithm in ROUTE_ALGORITHMS else "paper"
    if args.objective == "route":
        route_model_from_arguments(args)  # refuse bad options before any work
        if args.algorithm not in ROUTE_ALGORITHMS:
            raise BeaconnavError(
                f"--algorithm {args.algorithm} searches the paper's objective: use "
                f"--objective paper, or {' / '.join(ROUTE_ALGORITHMS)} for the route objective"
            )
    if not (math.isfinite(args.flip_weight_m) and args.flip_weight_m >= 0):
        raise BeaconnavError(f"--flip-weight-m must be a number >= 0, not {args.flip_weight_m}")
    if args.flip_weight_m > 0 and args.objective != "route":
        raise BeaconnavError("--flip-weight-m is a term of the route objective (--objective route)")
    if args.start == "lattice" and args.algorithm not in ("best", "exact"):
        raise BeaconnavError(
            f"--start lattice starts the local search of best or exact, not {args.algorithm} "
            "(the paper's algorithms start as the paper says)"
        )
    if args.robust and (args.objective != "route" or args.robust >= args.beacons):
        raise BeaconnavError(
            f"--robust {args.robust} needs the route objective and fewer dead beacons than "
            f"--beacons {args.beacons}"
        )
    if args.beacons < 1:
        raise BeaconnavError(f"--beacons must be at least 1, not {args.beacons}")
    if args.beacons > MAX_BEACON_ID:
        raise BeaconnavError(f"--beacons {args.beacons}: beacon ids only go up to {MAX_BEACON_ID}")
    if args.time_limit is not None and not (math.isfinite(args.time_limit) and args.time_limit > 0):
        raise BeaconnavError(
            f"--time-limit must be a positive number of seconds, not {args.time_limit}"
        )
    started = time.perf_counter()
    inputs = load_inputs(args.map, args.path, model, args.sample_spacing_m)
    inputs.walls = walls_from_arguments(args)
    if args.heatmap:
        from dataclasses import replace

        from beaconnav.placement.mobility.heatmap import load_heatmap
        from beaconnav.placement.mobility.weights import weighted_by_heatmap

        heat = load_heatmap(args.heatmap)
        inputs = replace(inputs, path=weighted_by_heatmap(inputs.path, heat, args.heatmap))
    source = args.candidates or f"the wall corners of {args.map}"
    counts = CornerCounts()
    progress = not args.no_progress
    # Mounting points out of every pose's reach of the route can only be filler: dropped
    # before their headings are even looked at (on SLAM maps most corners are far away).
    with stage("place: candidates", progress) as bar:
        candidates = candidates_for(
            inputs, args.candidates, near_route=True, counts=counts, progress=bar
        )
    if int(np.unique(candidates.location).size) < args.beacons:
        candidates = candidates_for(inputs, args.candidates)  # all of them, filler included
    n_locations = int(np.unique(candidates.location).size)
    if args.beacons > n_locations:
        raise BeaconnavError(
            f"--beacons {args.beacons} is more than the {n_locations} candidate mounting points "
            f"({candidates.k} poses) from {source}"
        )
    # Poses that hear no path sample are dropped from the sparse coverage before any dense
    # matrix is built (and the memory of the rest is checked first), unless too few are left.
    route = args.objective == "route"
    if route:
        from beaconnav.placement.search import route as route_search_module

        if not route_search_module.COMPILED:  # a venv set up before numba was a dependency
            print(
                "beaconnav place: warning: numba is not installed, so the route search runs "
                "its numpy reference (several times slower); run tools/install-deps.sh",
                file=sys.stderr,
            )
    with stage("place: coverage", progress) as bar:
        heard, pruned = heard_problem(
            inputs.plan, inputs.path, inputs.model, candidates, route, bar, args.beacons
        )
    if pruned is not None:
        candidates, problem = heard, pruned
    else:  # fewer useful mounting points than beacons: the rest go anywhere (filler)
        candidates = candidates_for(inputs, args.candidates)
        check_problem_memory(candidates.k, inputs.path.sample_xy.shape[0], 0, route)
        problem = problem_for(inputs, candidates)
    found = (
        f"{counts.grid_corners} grid corners, {counts.on_real_walls} on real walls, "
        f"{counts.simplified} after staircase simplification, {counts.near_route} near the "
        f"route -> {counts.poses} poses, {problem.k} hear the route"
        if args.candidates is None
        else f"{problem.k} poses from {args.candidates} hear the route"
    )
    # After the input checks, so a refused request still prints exactly one line.
    if args.beacons > MAX_SCHEDULED_BEACONS:
        print(
            f"beaconnav place: warning: --beacons {args.beacons}: a robot board pings at most "
            f"{MAX_SCHEDULED_BEACONS} beacons per CONFIG schedule",
            file=sys.stderr,
        )
    built_s = time.perf_counter() - started
    logger.info("built problem in %.3f s", built_s)

    from beaconnav.placement.search import solve, solve_route

    conflict = spacing_conflicts(candidates.location_xy, args.min_spacing_m)
    starts: list[list[int]] | None = None
    if args.start == "lattice":
        from beaconnav.placement.lattice import lattice_start_poses

        start = lattice_start_poses(
            problem.sample_xy,
            problem.candidate_xy,
            candidates.location,
            problem.covers,
            args.beacons,
            float(inputs.model.max_range_m),
            args.lattice_layers,
            args.second_layer,
            conflict,
        )
        if len(start) == args.beacons:
            starts = [start]
        else:
            print(
                f"beaconnav place: warning: --start lattice: the lattice reaches only "
                f"{len(start)} mounting points far enough apart; greedy starts only",
                file=sys.stderr,
            )
    bar = ProgressBar(f"place: {args.algorithm}", enabled=progress)
    route_entry: dict[str, Any] | None = None
    try:
        if args.objective == "route":
            route_model = route_model_from_arguments(args)
            flip = None
            if args.flip_weight_m > 0:
                from beaconnav.placement.resilience import FlipRisk

                flip = FlipRisk(
                    problem.covers,
                    problem.candidate_xy,
                    problem.sample_xy,
                    inputs.path.sample_w * inputs.path.sample_length_m,
                    route_model.range_sigma0_m,
                    route_model.range_sigma_per_m,
                )
            rp = route_problem(
                problem.covers,
                problem.candidate_xy,
                problem.sample_xy,
                inputs.path.sample_w,
                inputs.path.sample_length_m,
                args.beacons,
                route_model,
            )
            routed = solve_route(
                problem,
                rp,
                args.beacons,
                args.algorithm,
                seed=args.seed,
                max_blind_m=args.max_blind_m,
                conflict=conflict,
                time_limit_s=args.time_limit,
                progress=bar,
                robust=args.robust,
                starts=starts,
                flip=flip,
                flip_weight_m=args.flip_weight_m,
            )
            if args.max_blind_m is not None and not routed.meets_max_blind:
                print(
                    f"beaconnav place: warning: --max-blind-m {args.max_blind_m:g}: the best "
                    f"placement found leaves {routed.longest_blind_m:.2f} m unheard "
                    "(try --algorithm exact to decide whether any placement can)",
                    file=sys.stderr,
                )
            route_entry = {
                "worst_m": routed.worst_m,
                "mean_m": routed.mean_m,
                "quantile": route_model.quantile,
                "longest_blind_m": routed.longest_blind_m,
                "max_blind_m": args.max_blind_m,
                "robust": args.robust,
                "min_spacing_m": args.min_spacing_m,
                "speed_mps": route_model.speed_mps,
                "range_sigma0_m": route_model.range_sigma0_m,
                "range_sigma_per_m": route_model.range_sigma_per_m,
                "p_clean": route_model.p_clean,
                "flip_weight_m": args.flip_weight_m,
                "flip_risk_share": routed.flip_share,
            }
            solution = Solution(
                chosen=routed.chosen,
                utility=problem.evaluate(routed.chosen),
                upper_bound=None,
                gap=None,
                algorithm=routed.algorithm,
                runtime_s=routed.runtime_s,
                evaluations=routed.evaluations,
            )
        elif args.region_m is not None:
            solution = solve_on_regions(problem, args, engine, conflict)
        else:
            solution = solve(
                problem,
                args.beacons,
                args.algorithm,
                seed=args.seed,
                time_limit_s=args.time_limit,
                progress=bar,
                starts=starts,
                conflict=conflict,
            )
    finally:
        bar.close()
    out = Path(args.out)
    deployment = placed_deployment(
        inputs, candidates, problem, solution, args.seed, args.objective, out, route_entry
    )
    if args.heatmap:
        deployment.heatmap_file = relative_to(Path(args.heatmap), out.parent)
    score: dict[str, Any] = deployment.score or {}
    score["start"] = args.start
    utility, fractions = float(score["utility"]), score["class_fractions"]
    beacons = deployment.beacons
    upper_bound, gap = score["upper_bound"], score["gap"]
    with writing(out):
        save_deployment(out, deployment)
    bound = "" if upper_bound is None else f", upper bound {upper_bound:.4f} (gap {gap:.2%})"
    if route_entry is not None:
        bound += (
            f"; predicted worst error {100 * route_entry['worst_m']:.1f} cm "
            f"(mean {100 * route_entry['mean_m']:.1f} cm), longest blind stretch "
            f"{route_entry['longest_blind_m']:.2f} m"
        )
        if route_entry["flip_risk_share"] is not None:
            bound += f", {100 * route_entry['flip_risk_share']:.1f} % of the route at flip risk"
    if solution.timed_out:
        bound += f" (stopped at --time-limit {args.time_limit:g} s: best found so far)"
    print(
        f"placed {len(beacons)} beacons with {solution.algorithm}: utility {utility:.4f}{bound}; "
        f"well-seen {fractions['well_seen']:.1%} of {inputs.path.length_m:.1f} m; "
        f"{candidates.k} poses x {problem.s} samples built in {built_s:.2f} s ({found}), "
        f"search {solution.runtime_s:.2f} s -> {out}"
    )
    return 0


def placed_deployment(
    inputs: Inputs,
    candidates: Candidates,
    problem: PlacementProblem,
    solution: Solution,
    seed: int,
    objective: str,
    out: Path,
    route_entry: dict[str, Any] | None = None,
) -> Deployment:
    """The deployment file's content for a solution: beacons numbered 1.. in pose order, the
    score (utility by the reference objective, class fractions, bound), map and path relative
    to where ``out`` is written."""
    chosen = sorted(int(i) for i in solution.chosen)
    utility = problem.evaluate(chosen)
    if not math.isclose(utility, float(solution.utility), rel_tol=1e-9, abs_tol=1e-9):
        logger.warning(
            "solver reported utility %.9g but the reference objective gives %.9g",
            solution.utility,
            utility,
        )
    beacons = [
        Beacon(
            id=number,
            x=float(candidates.xy[pose, 0]),
            y=float(candidates.xy[pose, 1]),
            theta_deg=float(candidates.theta_deg[pose]),
            label=candidates.labels[pose] if candidates.labels else None,
        )
        for number, pose in enumerate(chosen, start=1)
    ]
    return Deployment(
        beacons=beacons,
        model=inputs.model,
        score={
            "utility": float(utility),
            "class_fractions": class_fractions(problem, chosen),
            "algorithm": str(solution.algorithm),
            "seed": int(seed),
            "upper_bound": None if solution.upper_bound is None else float(solution.upper_bound),
            "gap": None if solution.gap is None else float(solution.gap),
            "runtime_s": float(solution.runtime_s),
            "objective": objective,
            **({"route": route_entry} if route_entry is not None else {}),
        },
        map_file=relative_to(inputs.map_file, out.parent),
        path_file=relative_to(inputs.path_file, out.parent),
    )


def solve_on_regions(
    problem: PlacementProblem,
    args: argparse.Namespace,
    engine: EngineChoice,
    conflict: BoolArray,
) -> Solution:
    """``--region-m``: :func:`beaconnav.placement.decompose.solve_decomposed`, each region's
    result printed to stderr as it finishes; then ``--min-spacing-m`` is restored over the
    whole floor (:func:`beaconnav.placement.search.respace`: the regions are solved apart, so
    beacons of two regions can end up closer than the spacing)."""
    from beaconnav.placement.decompose import Region, RegionResult, solve_decomposed
    from beaconnav.placement.exact import relative_gap
    from beaconnav.placement.search import respace

    def streamed(region: Region, result: RegionResult) -> None:
        bound = "" if result.upper_bound is None else f", bound {result.upper_bound:.3f}"
        print(
            f"region {region.index + 1}: {result.n_beacons} beacons, utility "
            f"{result.utility:.3f}{bound} ({result.runtime_s:.1f} s)",
            file=sys.stderr,
            flush=True,
        )

    overlap_m = args.overlap_m if args.overlap_m is not None else args.max_range_m
    decomposed = solve_decomposed(
        problem,
        args.beacons,
        region_m=args.region_m,
        overlap_m=overlap_m,
        algorithm=args.algorithm,
        seed=args.seed,
        time_limit_s=args.time_limit,
        bound_time_s=args.bound_time,
        engine=engine,
        progress=not args.no_progress,
        on_region=streamed,
    )
    times = decomposed.timings_s
    print(
        f"{len(decomposed.regions)} regions in {times['regions_s']:.1f} s "
        f"({engine.describe(len(decomposed.regions))}); stitched "
        f"{decomposed.stitched_utility:.3f}, "
        f"{decomposed.swaps} swaps over the floor ({times['swaps_s']:.1f} s) -> "
        f"{decomposed.utility:.3f}; bound {decomposed.upper_bound:.3f} "
        f"({times['bound_s']:.1f} s)",
        file=sys.stderr,
    )
    chosen, utility, gap = decomposed.chosen, decomposed.utility, decomposed.gap
    spaced = respace(problem, chosen, args.beacons, conflict)
    if spaced != chosen:
        utility = float(problem.evaluate(spaced))
        # The floor's bound ignores the spacing, which only removes placements: still a bound.
        if decomposed.upper_bound is not None:
            gap = relative_gap(utility, max(decomposed.upper_bound, utility))
        print(
            f"--min-spacing-m {args.min_spacing_m:g}: stitched beacons closer than that "
            f"re-placed over the floor -> {utility:.3f}",
            file=sys.stderr,
        )
        chosen = spaced
    return Solution(
        chosen=chosen,
        utility=utility,
        upper_bound=decomposed.upper_bound,
        gap=gap,
        algorithm=f"regions+{args.algorithm}",
        runtime_s=times["total_s"],
        evaluations=0,
    )
