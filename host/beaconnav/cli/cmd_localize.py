"""`beaconnav localize`: run the particle filter on a live or recorded range stream.

    beaconnav localize --deployment deployment.yaml --replay run.bin --out poses.jsonl --plot
    beaconnav localize --deployment deployment.yaml --port /dev/ttyACM0 --record run.rec \\
        --out poses.jsonl
    beaconnav localize --deployment site.yaml --ranges ranges.csv --odometry odom.csv \\
        --initial-pose -34.2,45.3,64 --rate-hz 10 --out poses.jsonl

``--ranges`` reads ``t_s,beacon_id,range_m[,sigma_m]`` rows (CSV with a header or JSON lines,
any order); ``--odometry`` cumulative poses or increments (see ``beaconnav.ingest.external``).
Poses carry ``t`` in the inputs' clock.

Each output line is one update: ``{"t": s, "x": m, "y": m, "theta_deg": d, "cov": [[3x3]],
"ess": n, "multimodal": bool}`` (``cov`` over x_m, y_m, theta_rad). The file is written
atomically when the run ends (end of a replay, or Ctrl-C on a live source: then only with
--keep-partial, and the exit status is still 130). A run that yields no pose exits 1 with the
reason and writes nothing.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np

from beaconnav.cli.argtypes import (
    add_budget_arguments,
    add_engine_arguments,
    allow_negative_values,
    finite_float,
    finite_non_negative_float,
    finite_positive_float,
    int_in,
    seed,
    with_budget,
)
from beaconnav.deployment import Deployment, check_beacons_on_map, load_deployment
from beaconnav.engine import LOCAL_CLUSTER_MIN_TASKS
from beaconnav.errors import BeaconnavError, Terminated
from beaconnav.fileio import atomic_write, check_run_files
from beaconnav.ingest.bag import DEFAULT_BEACON_PATTERN
from beaconnav.ingest.options import add_source_arguments, open_source_from_args
from beaconnav.limits import check_size
from beaconnav.localize.area_fix import (
    AREA_MODES,
    AreaFallback,
    AreaFixSettings,
    drive_with_area_fix,
)
from beaconnav.localize.filter import LocalizerConfig, PoseEstimate
from beaconnav.localize.maps import FloorPlanMap, LocalizerMap
from beaconnav.localize.resample import RESAMPLERS
from beaconnav.localize.runner import (
    UPDATE_POLICIES,
    Localizer,
    RunnerOptions,
    RunStats,
    drive,
)
from beaconnav.localize.settings import (
    PRESETS,
    Nested,
    build,
    defaults,
    load_settings_file,
    merge,
    render,
)

#: What runs a --recordings job without --scheduler / --workers (beaconnav.engine's rule).
FOLDER_ENGINE_DEFAULT = f"in-process below {LOCAL_CLUSTER_MIN_TASKS} recordings, else one per CPU"


def _pose(text: str) -> tuple[float, float, float]:
    parts = text.split(",")
    try:
        x, y, theta_deg = (float(p) for p in parts)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"{text!r} is not X,Y,THETA_DEG (three numbers separated by commas)"
        ) from None
    if not all(math.isfinite(v) for v in (x, y, theta_deg)):
        raise argparse.ArgumentTypeError(f"{text!r} has a non-finite number")
    return x, y, math.radians(theta_deg)


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    parser = subparsers.add_parser(
        "localize",
        description=(
            "Estimate the robot's pose from beacon ranges, timeouts and odometry with a "
            "particle filter; one JSON line per update."
        ),
    )
    add_run_arguments(parser)
    area = parser.add_argument_group("radio-only fallback (circle-based area localisation)")
    area.add_argument(
        "--area-fix",
        choices=AREA_MODES,
        default="off",
        help="the centroid of the region every beacon heard in the last --area-window-s "
        "covers (and every beacon that timed out does not; Lasla et al.): 'lost' uses it "
        "where the filter has no consistent fix (multi-modal, or spread over "
        "--area-lost-spread-m) and the region is tighter; 'always' for every pose (the "
        'radio-only estimator). Such poses carry "estimator": "area" (default off)',
    )
    area.add_argument(
        "--area-window-s",
        type=finite_float,  # > 0 checked with the other area-fix settings
        default=AreaFixSettings.window_s,
        help="ranges and timeouts this recent count (default %(default)s s)",
    )
    area.add_argument(
        "--area-lost-spread-m",
        type=finite_float,
        default=AreaFixSettings.lost_spread_m,
        help="'lost': a filter spread sqrt(P_xx + P_yy) above this is no fix (default "
        "%(default)s m)",
    )
    folder = parser.add_argument_group(
        "a folder of recordings (localised in parallel on Dask; beaconnav.cli.localize_folder)"
    )
    folder.add_argument(
        "--recordings",
        metavar="DIR",
        help="localise every DIR/NAME.bin (instead of one source) into --out-dir/NAME.poses.jsonl",
    )
    folder.add_argument("--out-dir", metavar="DIR", help="with --recordings: where the poses go")
    add_engine_arguments(folder, FOLDER_ENGINE_DEFAULT)
    parser.set_defaults(func=with_budget(run))


def add_run_arguments(parser: argparse.ArgumentParser) -> None:
    """Inputs, outputs and filter settings (shared with ``beaconnav smooth``)."""
    defaults = LocalizerConfig()
    parser.add_argument("--deployment", help="deployment.yaml (the beacons; required to run)")
    parser.add_argument("--map", help="floor plan (ROS map_server or plain YAML): walls block")
    source = add_source_arguments(parser)
    source.add_argument(
        "--ranges",
        help="ranges file: t_s,beacon_id,range_m[,sigma_m] (CSV with header or JSON lines)",
    )
    source.add_argument("--bag", help="ROS 1 or ROS 2 bag (sensor_msgs/Range, nav_msgs/Odometry)")
    source.add_argument("--range-topic", help="--bag: the sensor_msgs/Range topic")
    source.add_argument("--odom-topic", help="--bag: the nav_msgs/Odometry topic (optional)")
    source.add_argument(
        "--beacon-frame-pattern",
        default=DEFAULT_BEACON_PATTERN,
        help="--bag: regular expression whose first group is the beacon id in a Range's "
        f"frame_id (default {DEFAULT_BEACON_PATTERN})",
    )
    parser.add_argument(
        "--odometry",
        help=(
            "odometry file: t_s,x_m,y_m,theta_rad (cumulative), t_s,distance_m,dtheta_rad or "
            "t_s,dx_m,dy_m,dtheta_rad (increments), CSV or JSON lines; or JSON lines "
            "{t, x, y, theta}; same clock as the ranges"
        ),
    )
    parser.add_argument(
        "--rate-hz",
        type=finite_positive_float,
        help="also write odometry-only poses at this rate through gaps in the ranges",
    )
    parser.add_argument(
        "--particles",
        type=int_in(1, 2**62),
        help="particle count (default from the settings; at most --max-particles)",
    )
    parser.add_argument("--seed", type=seed, default=0, help="random seed 0..2^32-1 (default 0)")
    parser.add_argument("--out", help="poses JSON-lines file to write (required to run)")
    parser.add_argument("--record", help="record every received byte here (live sources)")
    parser.add_argument(
        "--mcap",
        help="also write the poses (PoseWithCovarianceStamped) and beacons (markers) as MCAP",
    )
    parser.add_argument("--plot", action="store_true", help="write a PNG next to --out")
    parser.add_argument(
        "--keep-partial",
        action="store_true",
        help="on Ctrl-C / SIGTERM, still write the poses so far (default: no output)",
    )
    tuning = parser.add_argument_group("filter")
    tuning.add_argument(
        "--config", help="filter settings YAML (see --print-config for every parameter)"
    )
    tuning.add_argument(
        "--sensor", choices=sorted(PRESETS), help="preset for the ranging sensor (below --config)"
    )
    tuning.add_argument(
        "--print-config",
        action="store_true",
        help="print the merged settings (defaults < --sensor < --config < flags) and exit",
    )
    tuning.add_argument("--resampler", choices=sorted(RESAMPLERS))
    tuning.add_argument("--kld", action="store_true", help="adapt the particle count (KLD)")
    tuning.add_argument(
        "--calibrate",
        action="store_true",
        help="estimate the range scale and per-beacon offsets with the pose",
    )
    tuning.add_argument(
        "--write-calibration",
        help="with --calibrate: write the deployment with the estimate in its calibration block",
    )
    tuning.add_argument(
        "--update-policy",
        choices=UPDATE_POLICIES,
        help="one update per range arrival time (default), per odometry step, or until a "
        "beacon repeats",
    )
    tuning.add_argument(
        "--initial-pose",
        type=_pose,
        help="X,Y,THETA_DEG start pose (default: global initialisation)",
    )
    tuning.add_argument(
        "--range-sigma-m",
        type=finite_non_negative_float,
        help=f"range noise sigma at 0 m (default {defaults.ranges.sigma0_m:g})",
    )
    tuning.add_argument(
        "--range-sigma-per-m",
        type=finite_non_negative_float,
        help=f"range noise growth per metre (default {defaults.ranges.sigma_per_m:g})",
    )
    tuning.add_argument(
        "--receiver-height-m",
        type=finite_float,
        help="height of the robot's receiver (with beacon height_m: slant ranges)",
    )
    allow_negative_values(parser)
    add_budget_arguments(parser, "max_cells", "max_particles")


def load_localizer_map(
    path: str | None, deployment: Deployment | None = None
) -> LocalizerMap | None:
    """The floor plan for line of sight; a deployment's beacons must lie on it."""
    if path is None:
        return None
    from beaconnav.maps.mapio import load_map

    plan = load_map(path)
    if deployment is not None:
        check_beacons_on_map(deployment, plan.bounds, plan.name)
    return FloorPlanMap(plan)


def settings_from_args(args: argparse.Namespace) -> Nested:
    """defaults < --sensor preset < --config file < flags, as nested settings."""
    layers: list[Nested] = []
    if args.sensor is not None:
        layers.append(PRESETS[args.sensor])
    if args.config is not None:
        layers.append(load_settings_file(args.config))
    flags: Nested = {}
    for value, section, name in (
        (args.range_sigma_m, "ranges", "sigma0_m"),
        (args.range_sigma_per_m, "ranges", "sigma_per_m"),
        (args.particles, "filter", "n_particles"),
        (args.resampler, "filter", "resampler"),
        (args.receiver_height_m, "filter", "receiver_height_m"),
        (True if args.kld else None, "filter", "kld"),
        (True if getattr(args, "calibrate", False) else None, "filter", "calibrate"),
        (args.update_policy, "runner", "update_policy"),
        (args.rate_hz, "runner", "rate_hz"),
    ):
        if value is not None:
            flags.setdefault(section, {})[name] = value
    layers.append(flags)
    return merge(defaults(), *layers)


def config_from_args(
    args: argparse.Namespace, deployment: Deployment
) -> tuple[LocalizerConfig, RunnerOptions]:
    return build(settings_from_args(args), deployment.model.max_range_m)


def checked_config(
    args: argparse.Namespace, deployment: Deployment
) -> tuple[LocalizerConfig, RunnerOptions]:
    """The filter settings of the command line, refused when they cannot run."""
    config, options = config_from_args(args, deployment)
    check_size(config.n_particles, "the particle count", "max_particles")
    if not config.ranges.sigma0_m > 0:
        # A zero sigma makes every range likelihood 0 or infinite: numpy warnings, then nonsense.
        raise BeaconnavError(
            "ranges.sigma0_m (--range-sigma-m) must be > 0; the range noise cannot be zero"
        )
    return config, options


class _FileSource:
    """Ranges from a file, dressed as a source for :func:`run` (context manager + summary)."""

    def __init__(self, summary: str) -> None:
        self._summary = summary
        self.stats = self

    def summary(self) -> str:
        return self._summary

    def __enter__(self) -> _FileSource:
        return self

    def __exit__(self, *exc: object) -> None:
        return None


def _events(args: argparse.Namespace, deployment: Deployment) -> tuple[Any, Iterable[Any]]:
    from beaconnav.ingest import merge_odometry
    from beaconnav.ingest.external import read_odometry, read_ranges

    chosen = [args.port, args.can_interface, args.replay, args.ranges, args.bag]
    if sum(value is not None for value in chosen) > 1:
        raise BeaconnavError(
            "give exactly one of --port, --can-interface, --replay, --ranges or --bag"
        )
    if args.bag is None and (args.range_topic is not None or args.odom_topic is not None):
        raise BeaconnavError("--range-topic and --odom-topic need --bag")
    source: Any
    events: Iterable[Any]
    if args.ranges is not None:
        ranges = read_ranges(args.ranges)
        source = _FileSource(ranges.summary())
        events = ranges.events
    elif args.bag is not None:
        from beaconnav.ingest.bag import read_bag

        if args.range_topic is None:
            raise BeaconnavError("--bag needs --range-topic (the sensor_msgs/Range topic)")
        bag = read_bag(args.bag, args.range_topic, args.odom_topic, args.beacon_frame_pattern)
        source = _FileSource(bag.summary())
        events = bag.events
    else:
        source = open_source_from_args(
            args, known_beacon_ids=deployment.beacon_ids(), record=args.record
        )
        events = source
    if args.odometry is not None:
        try:
            odometry = read_odometry(args.odometry)
        except BaseException:
            source.__exit__(None, None, None)
            raise
        events = merge_odometry(events, odometry.events)
    return source, events


def run_input_files(args: argparse.Namespace) -> dict[str, Any]:
    """Every file a run reads, by option (for the output policy; shared with ``smooth``)."""
    from beaconnav.maps.mapio import map_input_files

    return {
        "--deployment": args.deployment,
        "--map": map_input_files(args.map),
        "--replay": args.replay,
        "--ranges": args.ranges,
        "--bag": args.bag,
        "--odometry": args.odometry,
        "--config": args.config,
    }


def _check_files(args: argparse.Namespace) -> None:
    """The output policy (docs/input-output-policy.md), before any work."""
    png = Path(args.out).with_suffix(".png") if args.plot else None
    inputs = run_input_files(args)
    calibration = getattr(args, "write_calibration", None)
    check_run_files(
        inputs,
        {
            "--out": (args.out, "poses"),
            "--plot": (png, "png"),
            "--mcap": (args.mcap, "mcap"),
            "--write-calibration": (calibration, "deployment"),
        },
    )
    if args.record is not None:
        # A recording is appended to, never replaced: it must not be any other file of the run.
        others = {
            **inputs,
            "--out": args.out,
            "--plot": png,
            "--mcap": args.mcap,
            "--write-calibration": calibration,
        }
        check_run_files(others, {"--record": (args.record, "recording")})


def run(args: argparse.Namespace) -> int:
    if getattr(args, "recordings", None) is not None and not args.print_config:
        from beaconnav.cli.localize_folder import run_folder

        return run_folder(args)
    for option in ("out_dir", "scheduler", "workers"):
        if getattr(args, option, None) is not None:
            flag = "--" + option.replace("_", "-")
            raise BeaconnavError(f"{flag} applies to --recordings DIR (a folder of recordings)")
    if args.print_config:
        settings = settings_from_args(args)
        if args.deployment is not None:
            reach = load_deployment(args.deployment).model.max_range_m
            config, _options = build(settings, reach)
            settings["ranges"]["z_max_m"] = config.ranges.z_max_m
        print(render(settings), end="")
        return 0
    if args.deployment is None or args.out is None:
        raise BeaconnavError("--deployment and --out are required (except with --print-config)")
    _check_files(args)
    if getattr(args, "write_calibration", None) is not None and not args.calibrate:
        raise BeaconnavError("--write-calibration needs --calibrate")
    deployment = load_deployment(args.deployment)
    config, options = checked_config(args, deployment)
    area_settings = AreaFixSettings(
        mode=getattr(args, "area_fix", "off"),
        window_s=getattr(args, "area_window_s", AreaFixSettings.window_s),
        lost_spread_m=getattr(args, "area_lost_spread_m", AreaFixSettings.lost_spread_m),
    )
    try:
        area_settings.check()
    except ValueError as error:
        raise BeaconnavError(f"--area-fix: {error}") from None
    area = load_localizer_map(args.map, deployment)
    source, events = _events(args, deployment)
    stats = RunStats()
    out = Path(args.out)
    estimates: list[PoseEstimate] = []
    written = 0
    interrupted: BaseException | None = None
    fallback: AreaFallback | None = None
    try:
        with source, atomic_write(out, "w") as handle:
            try:
                localizer = Localizer(
                    deployment,
                    area,
                    config,
                    seed=args.seed,
                    stats=stats,
                    initial_pose=args.initial_pose,
                    options=options,
                )
                if area_settings.mode != "off":
                    fallback = AreaFallback(localizer, area_settings)
                for estimate in (
                    drive(localizer, events)
                    if fallback is None
                    else drive_with_area_fix(localizer, events, fallback)
                ):
                    handle.write(json_line(estimate))
                    written += 1
                    if args.plot or args.mcap is not None:
                        estimates.append(estimate)
            except (KeyboardInterrupt, Terminated) as stop:
                # Outputs are whole or absent: the poses so far only when asked for.
                _report(source, stats)
                if not args.keep_partial or written == 0:
                    print(
                        f"beaconnav localize: interrupted after {written} poses; {out} not "
                        "written (--keep-partial keeps the poses so far)",
                        file=sys.stderr,
                    )
                    raise
                interrupted = stop
                print(
                    f"beaconnav localize: interrupted; --keep-partial: the {written} poses so "
                    f"far go to {out}",
                    file=sys.stderr,
                )
            if written == 0:
                raise BeaconnavError(
                    f"no poses: {_no_poses_reason(args, source, stats)}; {out} not written"
                )
    except ValueError as error:
        raise BeaconnavError(str(error)) from None
    if interrupted is None:
        _report(source, stats)
    used = "" if fallback is None else f" ({fallback.used} from the area fix)"
    print(f"wrote {written} poses to {out}{used}")
    if config.calibrate:
        _report_calibration(args, deployment, localizer)
    if args.mcap is not None:
        from beaconnav.localize.mcap_out import write_mcap

        in_mcap = write_mcap(Path(args.mcap), estimates, deployment)
        print(f"wrote {in_mcap} poses to {args.mcap}")
    if args.plot:
        png = out.with_suffix(".png")
        plot_run(png, estimates, deployment)
        print(f"wrote {png}")
    if interrupted is not None:
        raise interrupted
    return 0


def _report(source: Any, stats: RunStats) -> None:
    print(f"beaconnav localize: source: {source.stats.summary()}", file=sys.stderr)
    print(f"beaconnav localize: filter: {stats.summary()}", file=sys.stderr)


def _no_poses_reason(args: argparse.Namespace, source: Any, stats: RunStats) -> str:
    counters = source.stats
    where = args.replay or args.port or args.can_channel or args.ranges or args.bag or "source"
    if not hasattr(counters, "frames"):  # --ranges / --bag: the reader's own summary
        if stats.unknown_beacon_ids:
            ids = ", ".join(str(i) for i in sorted(stats.unknown_beacon_ids))
            return (
                f"{counters.summary()}; every range is from a beacon not in "
                f"{args.deployment} (ids {ids})"
            )
        return str(counters.summary())
    if counters.bytes == 0:
        return f"{where} gave no bytes"
    if sum(counters.frames.values()) == 0:
        return f"no valid frames in {counters.bytes} bytes from {where}"
    if counters.frames.get("RANGE", 0) == 0:
        return f"{where} has no RANGE frames"
    if counters.unknown_beacon_ids:
        return (
            f"every RANGE frame is from a beacon not in {args.deployment} "
            f"(ids {', '.join(str(i) for i in sorted(counters.unknown_beacon_ids))})"
        )
    return "the filter made no update from these frames"


def _report_calibration(
    args: argparse.Namespace, deployment: Deployment, localizer: Localizer
) -> None:
    from beaconnav.deployment import RangeCalibration, save_deployment
    from beaconnav.localize.calibration import compose

    mean, covariance = localizer.filter.calibration_estimate()
    ids = [int(i) for i in localizer.beacons.ids]
    offsets = {beacon_id: float(mean[1 + k]) for k, beacon_id in enumerate(ids)}
    scale_sigma = math.sqrt(max(float(covariance[0, 0]), 0.0))
    print(
        f"beaconnav localize: calibration (residual on top of the deployment's block): range "
        f"scale {mean[0]:.5f} +- {scale_sigma:.5f}, offsets "
        + ", ".join(f"{i}: {o:+.3f} m" for i, o in offsets.items()),
        file=sys.stderr,
    )
    if args.write_calibration is not None:
        residual = RangeCalibration(float(mean[0]), offsets, scale_sigma)
        deployment.calibration = compose(
            deployment.calibration, residual, "beaconnav localize --calibrate"
        )
        save_deployment(args.write_calibration, deployment)
        print(f"wrote the calibration into {args.write_calibration}")


def json_line(estimate: PoseEstimate) -> str:
    from beaconnav.localize.folder import pose_line

    return pose_line(estimate)


def plot_run(path: Path, estimates: list[PoseEstimate], deployment: Deployment) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, (top, bottom) = plt.subplots(
        2, 1, figsize=(7, 8), gridspec_kw={"height_ratios": [3, 1]}
    )
    xs = np.array([e.x_m for e in estimates])
    ys = np.array([e.y_m for e in estimates])
    flagged = np.array([e.multimodal for e in estimates], dtype=bool)
    for beacon in deployment.beacons:
        top.plot(beacon.x, beacon.y, "s", color="tab:blue")
        top.annotate(str(beacon.id), (beacon.x, beacon.y), fontsize=8)
    top.plot(xs, ys, "-", color="tab:orange", lw=1, label="estimate")
    if flagged.any():
        top.plot(xs[flagged], ys[flagged], "x", color="tab:red", label="multi-modal")
    top.set_aspect("equal")
    top.set_xlabel("x (m)")
    top.set_ylabel("y (m)")
    top.legend(loc="best", fontsize=8)
    times = np.array([e.t_s for e in estimates])
    sigma_mm = np.array(
        [1000.0 * math.sqrt(max(e.covariance[0][0] + e.covariance[1][1], 0.0)) for e in estimates]
    )
    bottom.plot(times, sigma_mm, color="tab:green")
    bottom.set_xlabel("t (s)")
    bottom.set_ylabel("position sigma (mm)")
    figure.tight_layout()
    with atomic_write(path, "wb") as handle:
        figure.savefig(handle, format="png", dpi=100)
    plt.close(figure)
