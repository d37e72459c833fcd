"""`beaconnav record`: save everything a serial port or CAN bus sends, crash-safely.

    beaconnav record --port /dev/ttyACM0 --out run.bnrec [--duration-s 600]

The recording (format in ``docs/ingest.md``) replays with ``--replay run.bnrec`` to exactly
the events seen live. Ctrl-C (exit 130) or SIGTERM (exit 143) ends the recording cleanly, every
record received is kept; a killed process loses at most the last second. A board speaking
another protocol fingerprint is recorded anyway (counted, warned about once).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from beaconnav.cli.argtypes import finite_positive_float
from beaconnav.deployment import load_deployment
from beaconnav.errors import BeaconnavError, Terminated
from beaconnav.fileio import check_run_files
from beaconnav.ingest.options import add_source_arguments, open_source_from_args


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    parser = subparsers.add_parser(
        "record",
        description=(
            "Append every byte (or CAN frame) received, with its host receive time, to a "
            "recording; decode it on the way to report frames and errors."
        ),
    )
    add_source_arguments(parser, replay=False)
    parser.add_argument("--out", required=True, help="recording file to write")
    parser.add_argument("--append", action="store_true", help="continue an existing recording")
    parser.add_argument(
        "--duration-s", type=finite_positive_float, default=None, help="stop after this long"
    )
    parser.add_argument("--deployment", help="count frames from beacons not in this deployment")
    parser.set_defaults(func=run, replay=None, realtime=False)


def run(args: argparse.Namespace) -> int:
    out = Path(args.out)
    check_run_files({"--deployment": args.deployment}, {"--out": (out, "recording")})
    known = load_deployment(args.deployment).beacon_ids() if args.deployment else None
    if out.exists() and out.stat().st_size > 0 and not args.append:
        raise BeaconnavError(f"{out} exists; use --append to continue it or choose another name")
    stop_at = None if args.duration_s is None else time.monotonic() + args.duration_s
    source = open_source_from_args(
        args, known_beacon_ids=known, record=str(out), record_append=args.append
    )
    source.tolerate_foreign_fingerprint()
    stopped: BaseException | None = None
    try:
        with source:
            while stop_at is None or time.monotonic() < stop_at:
                source.poll(0.1)
    except (KeyboardInterrupt, Terminated) as signal_:
        # Every record is on disk already (one write each): the recording is whole up to here.
        stopped = signal_
    print(f"beaconnav record: {out}: {source.stats.summary()}", file=sys.stderr)
    if stopped is not None:
        raise stopped
    return 0
