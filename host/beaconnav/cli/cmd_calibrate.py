"""`beaconnav calibrate`: the robot's range offset and scale from taped distances.

    beaconnav calibrate --port /dev/ttyACM0 --beacon 3 --distances-mm 500,1500,3000

With the robot's SRF04 at each taped distance from the beacon in turn (the command asks, Enter
goes on), it records ranges with the calibration switched off, fits offset and scale by least
squares (``beaconnav.calibration``; a range more than --outlier-mm from its distance's median is
a room reflection and left out), stores them on the board (CALIBRATION, ACKed after the
EEPROM save), and records at every distance again to show the error left (the mean of the
ranges within --outlier-mm of that distance's median: a reflection is left out there too).
Nothing is stored when the board refuses a value, and the board keeps the calibration it had
only if the very first request is refused: during the run it measures with none. It ends by
storing the firmware's default gates with the fit. The beacon must be in the robot's schedule
(CONFIG beacon_ids).

    beaconnav calibrate --port /dev/ttyACM0 --from-deployment deployment.yaml \\
        --board-offset-us 12.5 --board-scale 1.0 --temperature-c 21

hands the host's residual over to the board instead (one owner per correction): the
deployment's calibration block (estimated by ``localize --calibrate`` or ``smooth``, on top of
what the board applied) is composed with the board's current offset and scale (what the last
calibrate stored: give both), the result is sent as CALIBRATION with the firmware's default
gates, and only once the board ACKs it (stored in EEPROM) is the block replaced, atomically,
by what is left: the per-beacon differences the board's one offset cannot hold and the wire's
rounding, or nothing. A refused or unanswered request leaves board and file as they were, so
the correction is never applied twice.
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import TYPE_CHECKING

from beaconnav.calibration import (
    STAND_OUTLIER_MM,
    BoardCalibration,
    Gates,
    calibration_fields,
    hand_over_residual,
    run_calibration,
    wire_rounded,
)
from beaconnav.cli.argtypes import finite_float, finite_positive_float, float_in, int_in
from beaconnav.cli.cmd_configure import add_port_arguments, open_board
from beaconnav.errors import BeaconnavError
from beaconnav.fileio import check_run_files, write_text_atomic
from beaconnav.protocol.constants import (
    ANALOG_BANDGAP_MAX_mV,
    ANALOG_BANDGAP_MIN_mV,
    ANALOG_BANDGAP_NOMINAL_mV,
    SOUND_DEFAULT_TEMPERATURE_cC,
    SOUND_TEMPERATURE_MAX_cC,
    SOUND_TEMPERATURE_MIN_cC,
)
from beaconnav.protocol.sound import speed_of_sound_mps

if TYPE_CHECKING:
    from beaconnav.deployment import RangeCalibration

#: Below these the residual left after a hand-over is the wire's rounding: dropped.
NEGLIGIBLE_SCALE = 1e-4
NEGLIGIBLE_OFFSET_M = 5e-4


def _distances(text: str) -> list[float]:
    try:
        values = [float(part) for part in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a comma-separated list of mm") from None
    if len(values) < 2 or len(set(values)) < 2 or not all(0 < v < 65535 for v in values):
        raise argparse.ArgumentTypeError(
            f"{text!r}: give two or more different distances in mm (0 < d < 65535)"
        )
    return values


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    parser = subparsers.add_parser(
        "calibrate",
        description=(
            "Fit the robot board's time-of-flight offset and range scale from ranges at two or "
            "more taped distances from one beacon, store them on the board, and verify."
        ),
    )
    add_port_arguments(parser)
    parser.add_argument("--beacon", type=int_in(1, 254), help="beacon id (taped distances)")
    parser.add_argument("--distances-mm", type=_distances, help="taped distances, e.g. 500,1500")
    parser.add_argument("--samples", type=int_in(3, 1000), default=20, help="ranges per distance")
    parser.add_argument(
        "--bandgap-mv",
        type=int_in(ANALOG_BANDGAP_MIN_mV, ANALOG_BANDGAP_MAX_mV),
        default=ANALOG_BANDGAP_NOMINAL_mV,
        help=f"this board's bandgap for AVCC ({ANALOG_BANDGAP_NOMINAL_mV}; CALIBRATION stores it "
        "too: give the board's own value if it was calibrated)",
    )
    parser.add_argument(
        "--timeout-s",
        type=finite_positive_float,
        default=10.0,
        help="longest wait for the ranges at one distance (10)",
    )
    parser.add_argument(
        "--outlier-mm",
        type=float_in(1.0, 1000.0),
        default=STAND_OUTLIER_MM,
        help=f"leave out of the fit and of the verification a range this far from its "
        f"distance's median: a reflection taken when the direct burst was missed "
        f"({STAND_OUTLIER_MM:g})",
    )
    parser.add_argument("--json-out", help="write the fit and the verification as JSON here")
    handover = parser.add_argument_group(
        "hand the host's residual over to the board (instead of taped distances)"
    )
    handover.add_argument(
        "--from-deployment",
        metavar="DEPLOYMENT",
        help="deployment.yaml whose calibration block (the host's residual) the board takes "
        "over; rewritten with what is left once the board ACKs",
    )
    handover.add_argument(
        "--board-offset-us",
        type=finite_float,
        help="the offset the board runs with now (what calibrate stored; 0 if never); not "
        "needed when the block records it (what a hand-over left)",
    )
    handover.add_argument(
        "--board-scale",
        type=finite_positive_float,
        help="the scale the board runs with now (what calibrate stored; 1 if never); not "
        "needed when the block records it",
    )
    handover.add_argument(
        "--temperature-c",
        type=_temperature_c,
        default=SOUND_DEFAULT_TEMPERATURE_cC / 100.0,
        help="air temperature of the run the residual was estimated from: converts its range "
        f"offset to time ({SOUND_DEFAULT_TEMPERATURE_cC / 100.0:g})",
    )
    parser.set_defaults(func=run)


def _temperature_c(text: str) -> float:
    low, high = SOUND_TEMPERATURE_MIN_cC / 100.0, SOUND_TEMPERATURE_MAX_cC / 100.0
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not low <= value <= high:
        raise argparse.ArgumentTypeError(f"{text!r}: give a temperature in {low:g}..{high:g} C")
    return value


def _ask(distance_mm: float) -> None:
    print(
        f"beaconnav calibrate: put the robot's SRF04 {distance_mm:g} mm from the beacon, "
        "facing it, then press Enter",
        file=sys.stderr,
    )
    if not sys.stdin.readline():
        raise BeaconnavError("stdin closed before the robot was placed")


def run(args: argparse.Namespace) -> int:
    if args.from_deployment is not None:
        return run_handover(args)
    if args.beacon is None or args.distances_mm is None:
        raise BeaconnavError("give --beacon and --distances-mm (or --from-deployment)")
    # The port is a device, never a file this run replaces.
    check_run_files({"--port": args.port}, {"--json-out": (args.json_out, "json")})
    with open_board(args) as link:
        result = run_calibration(
            link,
            args.beacon,
            args.distances_mm,
            samples_per_distance=args.samples,
            place_robot=_ask,
            gates=Gates(),
            bandgap_mV=args.bandgap_mv,
            timeout_s=args.timeout_s,
            outlier_mm=args.outlier_mm,
        )
    report = {
        "offset_us": result.sent.offset_us,
        "scale": result.sent.scale,
        "fit_rms_mm": result.fit.rms_mm(),
        "outliers_dropped": result.outliers_dropped,
        "verify_outliers_dropped": result.verify_outliers_dropped,
        "verify_error_mm": dict(
            zip((str(d) for d in args.distances_mm), result.verify_errors_mm, strict=True)
        ),
    }
    text = json.dumps(report, indent=2)
    if args.json_out:
        write_text_atomic(args.json_out, text + "\n")
    print(text)
    return 0


HANDED_OVER = "left after calibrate --from-deployment"


def _left_by(estimated_by: str | None) -> str:
    """Who estimated what a hand-over leaves: the first estimator, named once."""
    if estimated_by is None or estimated_by.startswith(HANDED_OVER):
        return estimated_by or HANDED_OVER
    return f"{HANDED_OVER} ({estimated_by})"


def _board_now(args: argparse.Namespace, residual: RangeCalibration) -> BoardCalibration:
    """The board calibration the residual is on top of: the one the block records (what the
    last hand-over sent) or, for a residual estimated on a board the host knows nothing about,
    --board-offset-us/--board-scale. Given both, they must agree: a residual handed over on
    top of the wrong calibration would undo what the board took over before."""
    recorded = (
        None
        if residual.board_offset_us is None or residual.board_scale is None
        else BoardCalibration(offset_us=residual.board_offset_us, scale=residual.board_scale)
    )
    given = (
        None
        if args.board_offset_us is None or args.board_scale is None
        else BoardCalibration(offset_us=args.board_offset_us, scale=args.board_scale)
    )
    if recorded is None:
        if given is None:
            raise BeaconnavError(
                "--from-deployment needs --board-offset-us and --board-scale: the calibration "
                "the board runs with now (what the last calibrate stored), which the residual "
                "is on top of"
            )
        return given
    if given is not None and wire_rounded(given) != wire_rounded(recorded):
        raise BeaconnavError(
            f"{args.from_deployment}: calibration.board: this residual is on top of offset "
            f"{recorded.offset_us:g} us, scale {recorded.scale:.6f} (what the last hand-over "
            f"sent), not the --board-offset-us {given.offset_us:g} / --board-scale "
            f"{given.scale:.6f} given; if the board was calibrated since, the residual no "
            "longer applies: estimate it again (localize --calibrate --write-calibration)"
        )
    return recorded


def run_handover(args: argparse.Namespace) -> int:
    """--from-deployment: the board takes over the host's residual; the block is cleared on ACK."""
    from dataclasses import replace

    from beaconnav.deployment import (
        RangeCalibration,
        load_deployment,
        render_deployment,
        save_deployment,
    )

    if args.beacon is not None or args.distances_mm is not None:
        raise BeaconnavError("--from-deployment hands over a residual: no --beacon/--distances-mm")
    if (args.board_offset_us is None) != (args.board_scale is None):
        raise BeaconnavError(
            "--from-deployment needs --board-offset-us and --board-scale together (or neither, "
            "when the deployment's calibration block records the board's calibration)"
        )
    check_run_files(
        {"--port": args.port, "--from-deployment": args.from_deployment},
        {"--json-out": (args.json_out, "json")},
    )
    deployment = load_deployment(args.from_deployment)
    residual = deployment.calibration
    if residual is None:
        raise BeaconnavError(
            f"{args.from_deployment}: no calibration block, nothing to hand over (already "
            "handed over, or never estimated: localize --calibrate --write-calibration)"
        )
    board = _board_now(args, residual)
    speed_mm_per_us = speed_of_sound_mps(args.temperature_c) / 1000.0  # m/s -> mm/us
    handover = hand_over_residual(
        board,
        residual.range_scale,
        dict(residual.range_offsets_m),
        deployment.beacon_ids(),
        speed_mm_per_us,
    )
    offsets = {
        i: v for i, v in handover.remaining_offsets_m.items() if abs(v) >= NEGLIGIBLE_OFFSET_M
    }
    left: RangeCalibration | None = None
    if offsets or abs(handover.remaining_scale - 1.0) >= NEGLIGIBLE_SCALE:
        left = RangeCalibration(
            range_scale=handover.remaining_scale,
            range_offsets_m=offsets,
            estimated_by=_left_by(residual.estimated_by),
            # What the board now runs with: a later hand-over is on top of it.
            board_offset_us=handover.sent.offset_us,
            board_scale=handover.sent.scale,
        )
    updated = replace(deployment, calibration=left)
    # Rendered and validated before anything is sent: once the board ACKs, writing the file
    # is all that is left to do.
    text = render_deployment(updated)
    with open_board(args) as link:
        ack = link.send("CALIBRATION", calibration_fields(handover.sent, Gates(), args.bandgap_mv))
    if not ack.ok:
        raise BeaconnavError(
            f"the board refused the CALIBRATION: {ack.describe()}; it keeps what it had and "
            f"{args.from_deployment} is unchanged"
        )
    save_deployment(args.from_deployment, updated, text)
    report = {
        "sent": {"offset_us": handover.sent.offset_us, "scale": handover.sent.scale},
        "was": {"offset_us": board.offset_us, "scale": board.scale},
        "residual_handed_over": residual.to_dict(),
        "common_offset_m": handover.common_offset_m,
        "left_in_deployment": None if left is None else left.to_dict(),
    }
    text = json.dumps(report, indent=2)
    if args.json_out:
        write_text_atomic(args.json_out, text + "\n")
    print(text)
    return 0
