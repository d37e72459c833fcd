"""`beaconnav simulate`: drive a simulated robot along a path; write its host-link bytes.

    beaconnav simulate --map office.yaml --path route.yaml --deployment deployment.yaml \\
        --seed 1 --out run.bin --truth truth.jsonl --jitter-mm 10 --outlier-prob 0.1

``run.bin`` is what the robot board would have sent (replay it with ``--replay run.bin`` or
look at it with ``beaconnav decode run.bin``); ``truth.jsonl`` starts with the run's true
parameters ``{"world": {...}}`` (noise, schedule, cycle, seed) and has the true pose at every
odometry tick ``{"t", "x", "y", "theta_deg"}``, a marker ``{"t", "waypoint", "x", "y"}`` when
each waypoint is reached and one line per ping ``{"t", "ping": beacon_id, "seq", "outcome",
"reported", "true_range_m"}``. The world is ``beaconnav.sim``, the same one the benchmarks use.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

from beaconnav.cli.argtypes import (
    add_budget_arguments,
    finite_non_negative_float,
    finite_positive_float,
    float_in,
    int_in,
    non_negative_int,
    probability,
    seed,
    with_budget,
)
from beaconnav.deployment import (
    Deployment,
    check_beacons_on_map,
    check_radio_ids,
    load_deployment,
)
from beaconnav.errors import BeaconnavError
from beaconnav.fileio import check_run_files, write_files_atomic
from beaconnav.limits import MAX_ODOMETRY_HZ
from beaconnav.motion import OdometryNoise
from beaconnav.protocol.constants import (
    TIMING_DEFAULT_SLOT_US,
    TIMING_SLOT_MAX_US,
    TIMING_SLOT_MIN_US,
)
from beaconnav.sim.firmware import (
    DEFAULT_BEACON_ELF,
    DEFAULT_ROBOT_ELF,
    DEFAULT_SIM_BINARY,
    FirmwareTools,
)
from beaconnav.sim.noise import SimRangeNoise
from beaconnav.sim.schedule import (
    MAX_SCHEDULED_BEACONS,
    board_cycle_us,
    check_schedule,
    default_schedule,
)
from beaconnav.sim.simulator import CLOCK_MODULUS_US, SimConfig, simulate
from beaconnav.sim.world import World, world_from_plan, world_without_map


def _schedule(text: str) -> tuple[int, ...]:
    try:
        ids = tuple(int_in(1, 254)(part) for part in text.split(","))
    except (ValueError, argparse.ArgumentTypeError):
        raise argparse.ArgumentTypeError(
            f"{text!r} is not a list of beacon ids 1..254 separated by commas"
        ) from None
    if not 1 <= len(ids) <= MAX_SCHEDULED_BEACONS:
        raise argparse.ArgumentTypeError(
            f"{text!r}: a robot board schedules 1..{MAX_SCHEDULED_BEACONS} beacon ids"
        )
    return ids


def _slot_us(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number of us") from None
    if not TIMING_SLOT_MIN_US <= value <= TIMING_SLOT_MAX_US:
        raise argparse.ArgumentTypeError(
            f"{text} is outside the CONFIG range {TIMING_SLOT_MIN_US}..{TIMING_SLOT_MAX_US} us"
        )
    return value


def _clock_us(text: str) -> int:
    value = non_negative_int(text)
    if value >= CLOCK_MODULUS_US:
        raise argparse.ArgumentTypeError(f"{text} is not a 32-bit robot clock (0..2^32-1)")
    return value


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    defaults = SimConfig()
    noise = SimRangeNoise()
    odometry = OdometryNoise()
    parser = subparsers.add_parser(
        "simulate",
        description=(
            "Drive a simulated robot along a path among the deployment's beacons and write the "
            "raw host-link bytes the robot board would send (real frames: RANGE, "
            "RANGE_TIMEOUT, ODOMETRY, STATUS) and the true poses."
        ),
    )
    parser.add_argument("--map", help="floor plan (ROS map_server or plain YAML); walls block")
    parser.add_argument("--path", required=True, help="path file (waypoints, visited in order)")
    parser.add_argument("--deployment", required=True, help="deployment.yaml (the beacons)")
    parser.add_argument("--seed", type=seed, default=0, help="random seed 0..2^32-1 (default 0)")
    parser.add_argument("--out", required=True, help="raw host-link byte file to write")
    parser.add_argument("--truth", required=True, help="truth JSON-lines file to write")
    parser.add_argument(
        "--scene-out",
        help="also write the run as a scene for the firmware-in-the-loop simulator "
        "(hardware/sim: the real images instead of this world's model of the board)",
    )
    group = parser.add_argument_group("range noise")
    group.add_argument(
        "--jitter-mm",
        type=finite_non_negative_float,
        default=noise.sigma0_m * 1000.0,
        help="Gaussian range noise sigma at zero range, sigma0 "
        f"(default {noise.sigma0_m * 1000.0:g})",
    )
    group.add_argument(
        "--jitter-per-m",
        type=finite_non_negative_float,
        default=noise.sigma_per_m,
        help="growth of the range sigma with range: sigma = sigma0 + k * range "
        f"(k, mm per mm; default {noise.sigma_per_m:g})",
    )
    group.add_argument(
        "--nlos-prob",
        type=probability,
        default=noise.nlos_prob,
        help="probability of a longer, non-line-of-sight range (default 0)",
    )
    group.add_argument(
        "--nlos-mean-mm",
        type=finite_positive_float,
        default=noise.nlos_mean_m * 1000.0,
        help=f"mean extra length of an NLOS range (default {noise.nlos_mean_m * 1000.0:g})",
    )
    group.add_argument(
        "--dropout",
        type=probability,
        default=noise.dropout,
        help="probability that a heard ping is lost anyway (default 0)",
    )
    group.add_argument(
        "--outlier-prob",
        type=probability,
        default=noise.outlier_prob,
        help="probability of a range uniform over the capture window (default 0); "
        "nlos-prob + outlier-prob <= 1",
    )
    group.add_argument(
        "--dead-beacon",
        type=int_in(1, 254),
        action="append",
        default=[],
        metavar="ID",
        help="a beacon that never answers (repeatable)",
    )
    group = parser.add_argument_group("odometry and motion")
    group.add_argument(
        "--alpha",
        type=finite_non_negative_float,
        nargs=4,
        metavar=("A1", "A2", "A3", "A4"),
        default=[odometry.alpha1, odometry.alpha2, odometry.alpha3, odometry.alpha4],
        help="odometry noise alpha1..alpha4 (default: the localiser's)",
    )
    group.add_argument(
        "--speed-mps",
        type=finite_positive_float,
        default=defaults.speed_mps,
        help=f"driving speed (default {defaults.speed_mps:g})",
    )
    group.add_argument(
        "--turn-rate-dps",
        type=finite_positive_float,
        default=defaults.turn_rate_dps,
        help=f"turn-on-the-spot rate (default {defaults.turn_rate_dps:g})",
    )
    group.add_argument(
        "--odometry-hz",
        type=float_in(0.0, MAX_ODOMETRY_HZ, low_open=True),
        default=defaults.odometry_hz,
        help=f"ODOMETRY frames per second, at most {MAX_ODOMETRY_HZ:g} "
        f"(default {defaults.odometry_hz:g})",
    )
    group.add_argument(
        "--slot-us",
        type=_slot_us,
        default=TIMING_DEFAULT_SLOT_US,
        help=f"time per ping slot, {TIMING_SLOT_MIN_US}..{TIMING_SLOT_MAX_US} as in CONFIG; a "
        "slot shorter than the board's minimum cycle is stretched to it, as the board does "
        f"(default {TIMING_DEFAULT_SLOT_US}, the spec's default_slot_us)",
    )
    group.add_argument(
        "--schedule",
        type=_schedule,
        default=None,
        metavar="ID,ID,...",
        help=f"the beacon ids the robot pings in turn (at most {MAX_SCHEDULED_BEACONS}, as in "
        f"CONFIG; default: the deployment's first {MAX_SCHEDULED_BEACONS})",
    )
    group.add_argument(
        "--receiver-height-m",
        type=finite_non_negative_float,
        default=None,
        help="robot receiver height: with beacon height_m gives slant ranges",
    )
    group.add_argument(
        "--clock-start-us",
        type=_clock_us,
        default=0,
        help="robot clock at the start, 0..2^32-1 (to exercise its 2^32 us wrap)",
    )
    group = parser.add_argument_group(
        "firmware in the loop (hardware/sim/README.md; build with `make firmware sim`)"
    )
    group.add_argument(
        "--firmware",
        action="store_true",
        help="run the route through the real robot and beacon images in the firmware simulator "
        "and read the robot over its pty: --out gets what the host read, --truth the world's "
        "poses with the firmware's pings",
    )
    group.add_argument(
        "--odometry-out",
        help="--firmware: the world's odometry (the board sends none) as a CSV for "
        "`beaconnav localize --odometry`, in the clock of --out",
    )
    group.add_argument(
        "--sim-binary",
        default=str(DEFAULT_SIM_BINARY),
        help=f"--firmware: the simulator (default {DEFAULT_SIM_BINARY}, from `make sim`)",
    )
    group.add_argument(
        "--robot-elf",
        default=str(DEFAULT_ROBOT_ELF),
        help=f"--firmware: robot image (default {DEFAULT_ROBOT_ELF}, from `make firmware`)",
    )
    group.add_argument(
        "--beacon-elf",
        default=str(DEFAULT_BEACON_ELF),
        help=f"--firmware: beacon image (default {DEFAULT_BEACON_ELF}, from `make firmware`)",
    )
    add_budget_arguments(parser, "max_cells", "max_samples", "max_duration_s")
    parser.set_defaults(func=with_budget(run))


def _scene_text(deployment: Deployment, world: World, config: SimConfig) -> str:
    import yaml

    from beaconnav.sim.scene import firmware_scene, scene_duration_s, scene_notes

    for note in scene_notes(config):
        print(f"beaconnav simulate: --scene-out: {note}", file=sys.stderr)
    scene = firmware_scene(deployment, world, config)
    header = (
        "# beaconnav-sim scene (hardware/sim/README.md), written by beaconnav simulate.\n"
        f"# Run it: build/sim/beaconnav-sim --scene FILE --duration-s {scene_duration_s(scene):g}\n"
    )
    return header + yaml.safe_dump(scene, sort_keys=False, default_flow_style=None)


def run(args: argparse.Namespace) -> int:
    from beaconnav.maps.mapio import load_map, map_input_files
    from beaconnav.maps.paths import load_path

    check_run_files(
        {"--deployment": args.deployment, "--path": args.path, "--map": map_input_files(args.map)},
        {
            "--out": (args.out, "host-link"),
            "--truth": (args.truth, "truth"),
            "--scene-out": (args.scene_out, "scene"),
            "--odometry-out": (args.odometry_out, "csv"),
        },
    )
    tools = None
    if args.firmware:
        tools = FirmwareTools(Path(args.sim_binary), Path(args.robot_elf), Path(args.beacon_elf))
        tools.check()
    elif args.odometry_out is not None:
        raise BeaconnavError("--odometry-out needs --firmware (the world's stream has odometry)")
    deployment = load_deployment(args.deployment)
    check_radio_ids(deployment, "simulate a robot board's radio traffic")
    spec = load_path(args.path)
    if args.map is not None:
        plan = load_map(args.map)
        check_beacons_on_map(deployment, plan.bounds, plan.name)
        world = world_from_plan(plan, spec)
    else:
        world = world_without_map(spec)
    ids = deployment.beacon_ids()
    if args.schedule is not None:
        schedule = tuple(args.schedule)
        try:
            check_schedule(schedule, ids)
        except BeaconnavError as error:
            raise BeaconnavError(f"--schedule: {error}") from None
    else:
        schedule = default_schedule(ids)
        if len(ids) > MAX_SCHEDULED_BEACONS:
            left_out = ", ".join(str(i) for i in ids[MAX_SCHEDULED_BEACONS:])
            print(
                f"beaconnav simulate: warning: {args.deployment} has {len(ids)} beacons but a "
                f"robot board pings at most {MAX_SCHEDULED_BEACONS}; scheduling "
                f"{','.join(str(i) for i in schedule)} and leaving out {left_out} "
                "(choose with --schedule)",
                file=sys.stderr,
            )
    cycle_us = board_cycle_us(args.slot_us)
    if cycle_us != args.slot_us:
        print(
            f"beaconnav simulate: --slot-us {args.slot_us} is shorter than the board's minimum "
            f"cycle; stretched to {cycle_us} us, as the board does",
            file=sys.stderr,
        )
    config = SimConfig(
        seed=args.seed,
        speed_mps=args.speed_mps,
        turn_rate_dps=args.turn_rate_dps,
        slot_us=args.slot_us,
        odometry_hz=args.odometry_hz,
        receiver_height_m=args.receiver_height_m,
        clock_start_us=args.clock_start_us,
        schedule=schedule,
        ranges=SimRangeNoise(
            sigma0_m=args.jitter_mm / 1000.0,
            sigma_per_m=args.jitter_per_m,
            nlos_prob=args.nlos_prob,
            nlos_mean_m=args.nlos_mean_mm / 1000.0,
            dropout=args.dropout,
            outlier_prob=args.outlier_prob,
            dead_beacons=tuple(args.dead_beacon),
        ),
        odometry=OdometryNoise(*args.alpha),
    )
    if tools is not None:
        return _run_firmware(args, deployment, world, config, tools)
    started = time.perf_counter()
    result = simulate(deployment, world, config)
    wire = result.wire()
    elapsed_s = time.perf_counter() - started
    outputs: dict[str | os.PathLike[str], str | bytes] = {
        args.out: wire,
        args.truth: result.truth_text(),
    }
    if args.scene_out is not None:
        outputs[args.scene_out] = _scene_text(deployment, world, config)
    # All or none: a run without its truth (or the reverse) is useless and misleading.
    write_files_atomic(outputs)
    print(
        f"beaconnav simulate: {result.summary()}; {len(wire)} bytes to {args.out}; "
        f"{elapsed_s:.2f} s ({result.duration_s / max(elapsed_s, 1e-9):.0f}x real time)",
        file=sys.stderr,
    )
    return 0


def _run_firmware(
    args: argparse.Namespace,
    deployment: Deployment,
    world: World,
    config: SimConfig,
    tools: FirmwareTools,
) -> int:
    from beaconnav.sim.firmware import run_firmware
    from beaconnav.sim.scene import scene_notes

    for note in scene_notes(config):
        print(f"beaconnav simulate: --firmware: {note}", file=sys.stderr)
    run = run_firmware(deployment, world, config, tools)
    outputs: dict[str | os.PathLike[str], str | bytes] = {
        args.out: run.wire,
        args.truth: run.truth_text,
    }
    if args.odometry_out is not None:
        outputs[args.odometry_out] = run.odometry_csv
    if args.scene_out is not None:
        outputs[args.scene_out] = _scene_text(deployment, world, config)
    write_files_atomic(outputs)
    print(
        f"beaconnav simulate: --firmware: {run.summary()}; {len(run.wire)} bytes to {args.out}",
        file=sys.stderr,
    )
    return 0
