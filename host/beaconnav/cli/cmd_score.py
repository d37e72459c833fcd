"""`beaconnav score`: how far a localisation run was from the truth.

    beaconnav score --truth truth.jsonl --poses poses.jsonl --deployment deployment.yaml \\
        --png score.png

Prints RMSE, p95 and max error, the error at each waypoint (the placement paper's Fig. 8)
and, with ``--deployment``, the run's RMSE over the posterior Cramer-Rao bound for that
path and geometry (see ``beaconnav.localize.score`` for the modelled ping schedule).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from beaconnav.cli.argtypes import (
    add_budget_arguments,
    add_engine_arguments,
    finite_non_negative_float,
    finite_positive_float,
    int_in,
    non_negative_int,
    with_budget,
)
from beaconnav.deployment import load_deployment
from beaconnav.engine import LOCAL_CLUSTER_MIN_TASKS
from beaconnav.errors import BeaconnavError
from beaconnav.fileio import atomic_write, check_run_files, write_text_atomic
from beaconnav.localize.motion import OdometryNoise
from beaconnav.localize.score import (
    DEFAULT_PING_PERIOD_S,
    DEFAULT_PRIOR_SIGMA,
    Score,
    Truth,
    parse_poses,
    parse_truth,
    read_json_lines,
    run_bound,
    score_run,
)

#: Runs of an estimator that attains the bound, drawn for the spread of RMSE / PCRB.
EFFICIENT_DRAWS = 300

#: What runs a --runs job without --scheduler / --workers (beaconnav.engine's rule).
ENGINE_DEFAULT = f"in-process below {LOCAL_CLUSTER_MIN_TASKS} recordings, else one per CPU"


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    parser = subparsers.add_parser(
        "score",
        description="Score a localisation run (poses.jsonl) against a truth file.",
    )
    parser.add_argument("--truth", help="truth JSON lines (poses + waypoints)")
    parser.add_argument("--poses", help="localiser output JSON lines")
    folder = parser.add_argument_group(
        "a folder of recordings (localised and scored in parallel on Dask)"
    )
    folder.add_argument(
        "--runs",
        metavar="DIR",
        help="localise every DIR/NAME.bin with --deployment and score it against "
        "DIR/NAME.truth.jsonl (or NAME.jsonl) instead of --truth/--poses",
    )
    folder.add_argument(
        "--particles", type=int_in(100, 1_000_000), default=2000, help="filter particles"
    )
    folder.add_argument("--seed", type=non_negative_int, default=0, help="filter seed")
    add_engine_arguments(folder, ENGINE_DEFAULT)
    parser.add_argument("--deployment", help="deployment.yaml: adds error / PCRB")
    parser.add_argument("--map", help="floor plan for the bound's line of sight")
    parser.add_argument("--png", help="plot of path, estimate and error")
    parser.add_argument(
        "--json", action="store_true", help="print the scores as one JSON object (no report)"
    )
    parser.add_argument("--json-out", metavar="FILE", help="write the scores as JSON to FILE")
    parser.add_argument(
        "--ping-period-s",
        type=finite_positive_float,
        help=f"bound: one beacon per slot (default {DEFAULT_PING_PERIOD_S:g} s, the board's); "
        "given, it (like --schedule) replaces a simulated truth's recorded pings",
    )
    parser.add_argument(
        "--schedule",
        type=_schedule,
        help="bound: beacon ids the board pinged in turn, e.g. 3,1,2 (real runs; a simulated "
        "truth records its pings; default: the deployment's first 8)",
    )
    parser.add_argument(
        "--range-sigma-m",
        type=finite_non_negative_float,
        help="bound: sigma at 0 m (default: the truth's recorded noise, else 0.01)",
    )
    parser.add_argument(
        "--range-sigma-per-m",
        type=finite_non_negative_float,
        help="bound: sigma growth per metre (default: the truth's recorded noise, else 0.002)",
    )
    parser.add_argument(
        "--alpha",
        type=finite_non_negative_float,
        nargs=4,
        metavar=("A1", "A2", "A3", "A4"),
        help="bound: the odometry's noise alpha1..alpha4 (real runs; default: the truth's "
        "recorded noise, else the localiser's)",
    )
    parser.add_argument(
        "--prior-sigma",
        type=_prior_sigma,
        default=DEFAULT_PRIOR_SIGMA,
        metavar="X_M,Y_M,THETA_DEG",
        help="bound: how far the true start may be from the localiser's (default "
        f"{','.join(f'{v:g}' for v in DEFAULT_PRIOR_SIGMA)}, the localiser's prior around "
        "--initial-pose; 0,0,0 when the start was known exactly, e.g. a docked robot)",
    )
    add_budget_arguments(parser, "max_cells", "max_samples", "max_duration_s")
    parser.set_defaults(func=with_budget(run))


def _prior_sigma(text: str) -> tuple[float, float, float]:
    parts = text.split(",")
    try:
        values = [float(part) for part in parts]
    except ValueError:
        values = []
    if len(values) != 3 or not all(0.0 <= v <= 1e6 for v in values):
        raise argparse.ArgumentTypeError(
            f"{text!r} is not X_M,Y_M,THETA_DEG (three numbers >= 0, e.g. 0.05,0.05,5)"
        )
    return values[0], values[1], values[2]


def _schedule(text: str) -> tuple[int, ...]:
    try:
        ids = tuple(int(part) for part in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a list of beacon ids (3,1,2)") from None
    if not ids or any(i < 0 for i in ids):
        raise argparse.ArgumentTypeError(f"{text!r}: beacon ids are non-negative integers")
    return ids


def run(args: argparse.Namespace) -> int:
    from beaconnav.maps.mapio import map_input_files

    if args.runs is not None:
        from beaconnav.cli.score_runs import run_folder

        return run_folder(args)
    if args.truth is None or args.poses is None:
        raise BeaconnavError("give --truth and --poses (one run), or --runs DIR (a folder)")

    check_run_files(
        {
            "--truth": args.truth,
            "--poses": args.poses,
            "--deployment": args.deployment,
            "--map": map_input_files(args.map),
        },
        {"--json-out": (args.json_out, "json"), "--png": (args.png, "png")},
    )
    truth_lines = read_json_lines(args.truth, "truth", ("t", "x", "y", "theta_deg"))
    pose_lines = read_json_lines(args.poses, "poses", ("t", "x", "y"))
    for lines in (truth_lines, pose_lines):
        if lines.problems:
            print(f"beaconnav score: {lines.summary()}", file=sys.stderr)
    truth = parse_truth(truth_lines)
    estimates = parse_poses(pose_lines)
    bound = None
    deployment = None
    if args.deployment is not None:
        if args.ping_period_s is not None and not args.ping_period_s > 0:
            raise BeaconnavError("--ping-period-s must be > 0")
        deployment = load_deployment(args.deployment)
        from beaconnav.cli.cmd_localize import load_localizer_map

        bound = run_bound(
            truth,
            deployment,
            load_localizer_map(args.map, deployment),
            schedule=args.schedule,
            ping_period_s=args.ping_period_s,
            sigma0_m=args.range_sigma_m,
            sigma_per_m=args.range_sigma_per_m,
            odometry=None if args.alpha is None else OdometryNoise(*args.alpha),
            prior_sigma=args.prior_sigma,
            draws=EFFICIENT_DRAWS,
        )
    try:
        score = score_run(truth, estimates, bound)
    except ValueError as error:
        raise BeaconnavError(f"{args.poses}: {error}") from None
    numbers = json.dumps(score.to_json_dict(), indent=2) + "\n"
    if args.json_out is not None:
        write_text_atomic(args.json_out, numbers)
    if args.png is not None:
        plot_score(Path(args.png), truth, estimates, score, deployment)
    if args.json:
        print(numbers, end="")
        return 0
    print(report(score))
    if args.png is not None:
        print(f"wrote {args.png}")
    return 0


def report(score: Score) -> str:
    lines = [
        f"poses scored: {score.n_poses}",
        f"RMSE: {1000 * score.rmse_m:.1f} mm   p95: {1000 * score.p95_m:.1f} mm   "
        f"max: {1000 * score.max_m:.1f} mm",
    ]
    if score.pcrb_rms_m is not None:
        ratio = score.error_over_pcrb
        lines.append(
            f"PCRB (rms): {1000 * score.pcrb_rms_m:.1f} mm   RMSE / PCRB: "
            + ("n/a" if ratio is None else f"{ratio:.2f}")
        )
    if score.efficient_ratio is not None:
        low, median, high = score.efficient_ratio
        lines.append(
            f"an estimator that attains the bound would have, over this run, RMSE / PCRB "
            f"{low:.2f}-{high:.2f} (5-95 %, median {median:.2f}; {EFFICIENT_DRAWS} draws)"
        )
    for note in score.bound_leaves_out:
        lines.append(f"the bound leaves out {note}")
    if score.waypoints:
        lines.append("waypoint  t (s)     error (mm)")
        for w in score.waypoints:
            error = "no estimate yet" if w.error_m is None else f"{1000 * w.error_m:.1f}"
            lines.append(f"{w.waypoint:>8}  {w.t_s:8.2f}  {error}")
    return "\n".join(lines)


def plot_score(
    path: Path, truth: Truth, estimates: np.ndarray, score: Score, deployment: object
) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, (top, middle) = plt.subplots(
        2, 1, figsize=(7, 8), gridspec_kw={"height_ratios": [3, 1]}
    )
    top.plot(truth.poses[:, 1], truth.poses[:, 2], "-", color="black", lw=1, label="truth")
    top.plot(estimates[:, 1], estimates[:, 2], "-", color="tab:orange", lw=1, label="estimate")
    beacons = getattr(deployment, "beacons", None) or []
    for beacon in beacons:
        top.plot(beacon.x, beacon.y, "s", color="tab:blue")
    for _t, index, x, y in truth.markers:
        if x is not None and y is not None:
            top.annotate(str(index), (x, y), fontsize=9, color="tab:green")
    top.set_aspect("equal")
    top.legend(loc="best", fontsize=8)
    top.set_xlabel("x (m)")
    top.set_ylabel("y (m)")
    middle.plot(score.times_s, 1000 * score.errors_m, color="tab:red", lw=1, label="error")
    if score.bound_m is not None:
        middle.plot(score.times_s, 1000 * score.bound_m, color="tab:blue", lw=1, label="PCRB")
    middle.set_xlabel("t (s)")
    middle.set_ylabel("error (mm)")
    middle.legend(loc="best", fontsize=8)
    figure.tight_layout()
    with atomic_write(path, "wb") as handle:
        figure.savefig(handle, format="png", dpi=100)
    plt.close(figure)
