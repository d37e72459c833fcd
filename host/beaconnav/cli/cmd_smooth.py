"""`beaconnav smooth`: post-process a recorded run with GTSAM (batch, iSAM2 or fixed-lag).

    beaconnav smooth --deployment site.yaml --ranges ranges.csv --odometry odom.csv \\
        --out smoothed.jsonl [--method batch|isam2|fixed-lag [--lag-s 5]] \\
        [--survey --survey-out survey.json] [--calibrate --write-calibration site-calibrated.yaml]

Inputs are those of ``beaconnav localize`` (files, bags, replays; not live ports). Without
``--initial-pose`` the particle filter runs first and its poses start the optimisation.
Output: one JSON line per range time, ``{"t", "x", "y", "theta_deg"}``. ``batch`` uses the
whole run for every pose; ``isam2`` each pose as estimated when its ranges came in (causal);
``fixed-lag`` each pose ``--lag-s`` seconds later, with older poses marginalised (GTSAM's
IncrementalFixedLagSmoother: bounded memory, the on-line smoother).

``--survey`` (range-only SLAM, the as-built survey): beacon positions become unknowns with a
prior of ``--beacon-sigma-m`` around the deployment; beacons whose estimate is more than
``--survey-threshold-m`` from the deployment are flagged. ``--calibrate``: a range scale and
per-beacon offsets estimated with the path; ``--write-calibration FILE`` writes the
deployment with the result composed into its calibration block.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np

from beaconnav.cli.argtypes import finite_positive_float, with_budget
from beaconnav.cli.cmd_localize import (
    _events,
    add_run_arguments,
    config_from_args,
    load_localizer_map,
    run_input_files,
)
from beaconnav.deployment import Deployment, RangeCalibration, load_deployment, save_deployment
from beaconnav.errors import BeaconnavError
from beaconnav.fileio import check_run_files, write_files_atomic

#: A survey without --initial-pose: the first pose's prior only keeps the graph regular.
SURVEY_FREE_START_SIGMA_M = 100.0
SURVEY_FREE_START_SIGMA_RAD = 10.0


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    parser = subparsers.add_parser(
        "smooth",
        description=(
            "Smooth a recorded run with GTSAM: odometry between-factors, robust range factors; "
            "optionally beacon positions (as-built survey) and range calibration."
        ),
    )
    add_run_arguments(parser)
    group = parser.add_argument_group("smoother")
    group.add_argument("--method", choices=("batch", "isam2", "fixed-lag"), default="batch")
    group.add_argument(
        "--lag-s",
        type=finite_positive_float,
        default=5.0,
        help="--method fixed-lag: smoother lag in seconds (default 5)",
    )
    group.add_argument("--robust", choices=("huber", "cauchy", "none"), default="huber")
    group.add_argument(
        "--robust-k",
        type=finite_positive_float,
        default=1.345,
        help="kernel threshold in sigmas (default 1.345)",
    )
    group.add_argument("--survey", action="store_true", help="estimate beacon positions too")
    group.add_argument(
        "--beacon-sigma-m",
        type=finite_positive_float,
        default=1.0,
        help="--survey: prior sigma of a beacon around its deployed position (default 1 m)",
    )
    group.add_argument(
        "--survey-threshold-m",
        type=finite_positive_float,
        default=0.3,
        help="--survey: flag beacons further than this from the deployment (default 0.3 m)",
    )
    group.add_argument("--survey-out", help="--survey: write the per-beacon report (JSON)")
    parser.set_defaults(func=with_budget(run))


def _check_files(args: argparse.Namespace) -> None:
    """The output policy (docs/input-output-policy.md), before any work; localize's options
    that smooth has no use for are refused, not silently ignored."""
    for option, given in (
        ("--record", args.record is not None),
        ("--mcap", args.mcap is not None),
        ("--plot", args.plot),
        ("--keep-partial", args.keep_partial),
        ("--realtime", args.realtime),
    ):
        if given:
            raise BeaconnavError(f"{option} is a localize option; smooth does not use it")
    check_run_files(
        run_input_files(args),
        {
            "--out": (args.out, "smoothed"),
            "--survey-out": (args.survey_out, "json"),
            "--write-calibration": (args.write_calibration, "deployment"),
        },
    )


def _initial_values(
    args: argparse.Namespace, events: list[Any], deployment: Deployment, times: np.ndarray
) -> tuple[np.ndarray, tuple[float, float]] | None:
    """Start values at the node times: the particle filter's poses (no --initial-pose), and
    how well it knew the first one: (sigma_m, sigma_rad) from its covariance there."""
    if args.initial_pose is not None:
        return None
    from beaconnav.localize.runner import run_localizer

    config, options = config_from_args(args, deployment)
    area = load_localizer_map(args.map)
    estimates = list(run_localizer(events, deployment, area, config, args.seed, options=options))
    if not estimates:
        raise BeaconnavError("the particle filter produced no pose to start the smoother from")
    t = np.array([e.t_s for e in estimates])
    x = np.array([e.x_m for e in estimates])
    y = np.array([e.y_m for e in estimates])
    theta = np.unwrap(np.array([e.theta_rad for e in estimates]))
    poses = np.column_stack(
        (np.interp(times, t, x), np.interp(times, t, y), np.interp(times, t, theta))
    )
    # A global start's first estimate is the mean of a cloud over the whole map: a prior as
    # tight as a given start's would hold the whole run (and a survey's beacons) there.
    cov = np.asarray(estimates[0].covariance, dtype=np.float64)
    first = (
        math.sqrt(max(float(cov[0, 0]), float(cov[1, 1]), 0.0)),
        math.sqrt(max(float(cov[2, 2]), 0.0)),
    )
    return poses, first


def run(args: argparse.Namespace) -> int:
    from beaconnav.localize.calibration import compose, correct_ranges
    from beaconnav.localize.coverage import BeaconTable
    from beaconnav.localize.smoother import (
        SmootherOptions,
        build_nodes,
        dead_reckoning,
        smooth_batch,
        smooth_fixed_lag,
        smooth_isam2,
    )

    if args.deployment is None or args.out is None:
        raise BeaconnavError("--deployment and --out are required")
    if args.port is not None or args.can_interface is not None:
        raise BeaconnavError("smooth works on recorded runs: use --replay, --ranges or --bag")
    if args.write_calibration is not None and not args.calibrate:
        raise BeaconnavError("--write-calibration needs --calibrate")
    if args.survey_out is not None and not args.survey:
        raise BeaconnavError("--survey-out needs --survey")
    if args.survey and args.method != "batch" and args.initial_pose is None:
        # They build on the first pose: at a global start's first estimate (the filter's
        # mean over the map) the survey moved every beacon by metres.
        raise BeaconnavError(
            f"--survey with --method {args.method} needs --initial-pose (or use --method batch)"
        )
    _check_files(args)
    deployment = load_deployment(args.deployment)
    config, _options = config_from_args(args, deployment)
    source, stream = _events(args, deployment)
    with source:
        events = list(correct_ranges(stream, deployment.calibration))
    beacons = BeaconTable.from_deployment(deployment)
    nodes, skipped = build_nodes(
        events, beacons, config.ranges, config.odometry, calibrate=args.calibrate
    )
    if len(nodes) < 2:
        raise BeaconnavError("fewer than two range times in the run: nothing to smooth")
    times = np.array([node.t_s for node in nodes])
    from_filter = _initial_values(args, events, deployment, times)
    known = SmootherOptions()
    start_sigma = (known.start_sigma_m, known.start_sigma_rad)
    if from_filter is None:
        start = np.asarray(args.initial_pose, dtype=np.float64)
        initial = dead_reckoning((float(start[0]), float(start[1]), float(start[2])), nodes)
    else:
        initial, (sigma_m, sigma_rad) = from_filter
        start = initial[0]
        # The first pose's prior may be as loose as the filter was there (its first estimate
        # at a global start is the mean of a cloud over the map), for every method: iSAM2
        # and the fixed lag held at that first guess with a given start's 5 cm were a metre
        # off for seconds. (Starting iSAM2's new poses at the filter's was worse still: the
        # filter is poor there too.)
        start_sigma = (max(sigma_m, start_sigma[0]), max(sigma_rad, start_sigma[1]))
        if args.survey:
            # The filter's start came from the deployment's beacons, which the survey doubts:
            # the frame is theirs (the consistent majority's), not pulled to that first guess.
            start_sigma = (SURVEY_FREE_START_SIGMA_M, SURVEY_FREE_START_SIGMA_RAD)
    receiver = config.receiver_height_m
    heights = beacons.height_m - receiver if receiver is not None else None
    options = SmootherOptions(
        robust=args.robust,
        robust_k=args.robust_k,
        beacon_prior_sigma_m=args.beacon_sigma_m if args.survey else None,
        survey_inlier_m=args.survey_threshold_m / 2.0,
        calibrate=args.calibrate,
        start_sigma_m=start_sigma[0],
        start_sigma_rad=start_sigma[1],
    )
    if args.method == "batch":
        result = smooth_batch(nodes, beacons, initial, options, heights)
    elif args.method == "fixed-lag":
        result = smooth_fixed_lag(nodes, beacons, start, args.lag_s, options, heights)
    else:
        result = smooth_isam2(nodes, beacons, start, options, heights)
    lines = [
        json.dumps(
            {
                "t": round(float(t), 6),
                "x": round(float(x), 6),
                "y": round(float(y), 6),
                "theta_deg": round(math.degrees(float(theta)), 4),
            },
            separators=(",", ":"),
        )
        for t, (x, y, theta) in zip(result.times_s, result.poses, strict=True)
    ]
    outputs: list[tuple[Path, str]] = [(Path(args.out), "\n".join(lines) + "\n")]
    summary = [f"{len(nodes)} poses", f"{sum(len(n.ranges) for n in nodes)} ranges"]
    if skipped:
        summary.append(f"{skipped} ranges skipped (unknown beacon, out of range)")
    if args.survey:
        report = _survey(deployment, beacons, result.beacons_xy, args.survey_threshold_m)
        flagged = [b for b in report if b["flagged"]]
        summary.append(
            f"survey: {len(flagged)} beacons more than {args.survey_threshold_m:g} m off"
            + (
                ": " + ", ".join(f"{b['id']} ({b['moved_m']:.2f} m)" for b in flagged)
                if flagged
                else ""
            )
        )
        if args.survey_out is not None:
            outputs.append((Path(args.survey_out), json.dumps(report, indent=2) + "\n"))
    if args.calibrate:
        offsets = {int(beacons.ids[b]): float(result.offsets_m[b]) for b in range(len(beacons))}
        summary.append(
            f"calibration: range scale {result.scale:.5f}, offsets "
            + ", ".join(f"{i}: {o:+.3f} m" for i, o in sorted(offsets.items()))
        )
        if args.write_calibration is not None:
            residual = RangeCalibration(result.scale, offsets)
            deployment.calibration = compose(
                deployment.calibration, residual, f"beaconnav smooth {args.method}"
            )
    write_files_atomic({path: text for path, text in outputs})  # poses and survey: all or none
    if args.write_calibration is not None:
        save_deployment(args.write_calibration, deployment)
    print(f"beaconnav smooth: {', '.join(summary)}", file=sys.stderr)
    print(f"wrote {len(nodes)} poses to {args.out}")
    return 0


def _survey(
    deployment: Deployment, beacons: Any, estimated_xy: np.ndarray, threshold_m: float
) -> list[dict[str, Any]]:
    report = []
    for index, beacon in enumerate(deployment.beacons):
        x, y = (float(v) for v in estimated_xy[index])
        moved = math.hypot(x - beacon.x, y - beacon.y)
        report.append(
            {
                "id": beacon.id,
                "deployed": [beacon.x, beacon.y],
                "estimated": [round(x, 4), round(y, 4)],
                "moved_m": round(moved, 4),
                "flagged": moved > threshold_m,
            }
        )
    return report
