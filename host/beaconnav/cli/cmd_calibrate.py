"""`beaconnav calibrate`: the robot's range offset and scale from taped distances.

    beaconnav calibrate --port /dev/ttyACM0 --beacon 3 --distances-mm 500,1500,3000

With the robot's SRF04 at each taped distance from the beacon in turn (the command asks, Enter
goes on), it records ranges with the calibration switched off, fits offset and scale by least
squares (``beaconnav.calibration``), stores them on the board (CALIBRATION, ACKed after the
EEPROM save), and records at every distance again to show the error left. Nothing is stored
when the board refuses a value, and the board keeps the calibration it had only if the very
first request is refused: during the run it measures with none. It ends by storing the
firmware's default gates with the fit. The beacon must be in the robot's schedule (CONFIG
beacon_ids).
"""

from __future__ import annotations

import argparse
import json
import sys

from beaconnav.calibration import Gates, run_calibration
from beaconnav.cli.argtypes import finite_positive_float, int_in
from beaconnav.cli.cmd_configure import add_port_arguments, open_board
from beaconnav.errors import BeaconnavError
from beaconnav.fileio import check_run_files, write_text_atomic
from beaconnav.protocol.constants import (
    ANALOG_BANDGAP_MAX_mV,
    ANALOG_BANDGAP_MIN_mV,
    ANALOG_BANDGAP_NOMINAL_mV,
)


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
    parser.add_argument("--beacon", type=int_in(1, 254), required=True, help="beacon id")
    parser.add_argument(
        "--distances-mm", type=_distances, required=True, help="taped distances, e.g. 500,1500"
    )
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
    parser.add_argument("--json-out", help="write the fit and the verification as JSON here")
    parser.set_defaults(func=run)


def _ask(distance_mm: float) -> None:
    print(
        f"beaconnav calibrate: put the robot's SRF04 {distance_mm:g} mm from the beacon, "
        "facing it, then press Enter",
        file=sys.stderr,
    )
    if not sys.stdin.readline():
        raise BeaconnavError("stdin closed before the robot was placed")


def run(args: argparse.Namespace) -> int:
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
        )
    report = {
        "offset_us": result.sent.offset_us,
        "scale": result.sent.scale,
        "fit_rms_mm": result.fit.rms_mm(),
        "verify_error_mm": dict(
            zip((str(d) for d in args.distances_mm), result.verify_errors_mm, strict=True)
        ),
    }
    text = json.dumps(report, indent=2)
    if args.json_out:
        write_text_atomic(args.json_out, text + "\n")
    print(text)
    return 0
