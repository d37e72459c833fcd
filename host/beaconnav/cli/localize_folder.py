"""``beaconnav localize --recordings DIR --out-dir OUT``: localise every recording in a folder,
in parallel on the engine (``--scheduler`` / ``--workers``, :mod:`beaconnav.engine`).

Each ``DIR/NAME.bin`` is one task (:func:`beaconnav.localize.folder.localize_replay`) with the
same filter settings and the same ``--seed`` as ``beaconnav localize --replay DIR/NAME.bin``
would use, so ``OUT/NAME.poses.jsonl`` is the file that command writes, wherever the task ran.
Each poses file is written (atomically) as soon as its recording finishes, with one line
on stdout; a recording that cannot be localised is one line on stderr naming it, and the
others go on. Exit status: 0 when every recording gave poses; 1 when any failed (its poses
file is not written, the others are), after a last line naming the failed ones.
"""

from __future__ import annotations

import argparse
import functools
import sys
from pathlib import Path

from beaconnav import limits
from beaconnav.engine import EngineChoice, check_choice, run_tasks
from beaconnav.errors import BeaconnavError
from beaconnav.fileio import check_run_files, write_text_atomic
from beaconnav.localize.folder import (
    ReplayResult,
    ReplayTask,
    localize_replay,
    recording_stem,
    recordings_in,
)

POSES_SUFFIX = ".poses.jsonl"

#: Options of one run that a folder job does not take (option -> what it is for).
ONE_RUN_ONLY = {
    "out": "--out (one run; a folder writes --out-dir/NAME.poses.jsonl)",
    "port": "--port (a live source)",
    "can_interface": "--can-interface (a live source)",
    "replay": "--replay (one recording)",
    "ranges": "--ranges (one ranges file)",
    "bag": "--bag (one ROS bag)",
    "odometry": "--odometry (one run's odometry)",
    "record": "--record (a live source)",
    "mcap": "--mcap (one run)",
    "write_calibration": "--write-calibration (one run)",
}
ONE_RUN_FLAGS = {
    "plot": "--plot",
    "calibrate": "--calibrate",
    "keep_partial": "--keep-partial",
    "realtime": "--realtime",
}


def _refuse_one_run_options(args: argparse.Namespace) -> None:
    for option, what in ONE_RUN_ONLY.items():
        if getattr(args, option, None) is not None:
            raise BeaconnavError(f"--recordings localises a folder; drop {what}")
    for option, flag in ONE_RUN_FLAGS.items():
        if getattr(args, option, False):
            raise BeaconnavError(f"--recordings localises a folder; drop {flag} (one run)")
    if getattr(args, "area_fix", "off") != "off":
        raise BeaconnavError("--recordings localises a folder; --area-fix is for one run")


def run_folder(args: argparse.Namespace) -> int:
    from beaconnav.cli.cmd_localize import checked_config, load_localizer_map
    from beaconnav.deployment import load_deployment
    from beaconnav.maps.mapio import map_input_files

    _refuse_one_run_options(args)
    if args.deployment is None or args.out_dir is None:
        raise BeaconnavError("--recordings needs --deployment and --out-dir")
    recordings = recordings_in(Path(args.recordings), "--recordings")
    out_dir = Path(args.out_dir)
    if not out_dir.is_dir():
        raise BeaconnavError(f"--out-dir {out_dir}: not a directory (create it first)")
    outputs = {r: out_dir / f"{recording_stem(r)}{POSES_SUFFIX}" for r in recordings}
    check_run_files(
        {
            "--deployment": args.deployment,
            "--map": map_input_files(args.map),
            "--config": args.config,
            "--recordings": recordings,
        },
        {f"--out-dir ({path.name})": (path, "poses") for path in outputs.values()},
    )
    engine = EngineChoice(scheduler=args.scheduler, workers=args.workers)
    check_choice(engine)
    deployment = load_deployment(args.deployment)
    config, options = checked_config(args, deployment)
    localizer_map = load_localizer_map(args.map, deployment)
    tasks = [
        ReplayTask(
            index=index,
            recording=str(recording),
            deployment=deployment,
            localizer_map=localizer_map,
            config=config,
            options=options,
            seed=args.seed,
            initial_pose=args.initial_pose,
            budget=limits.current(),
        )
        for index, recording in enumerate(recordings)
    ]
    print(
        f"beaconnav localize: {len(tasks)} recordings on {engine.describe(len(tasks))}",
        file=sys.stderr,
    )
    failed: list[str] = []
    written = functools.partial(_write_result, outputs=outputs, failed=failed)
    run_tasks(localize_replay, tasks, engine, label="recordings", on_result=written)
    if failed:
        raise BeaconnavError(
            f"{len(failed)} of {len(tasks)} recordings failed ({', '.join(sorted(failed))}); "
            f"the other {len(tasks) - len(failed)} were written to {out_dir}"
        )
    print(f"wrote {len(tasks)} poses files to {out_dir}")
    return 0


def _write_result(
    index: int, result: ReplayResult, *, outputs: dict[Path, Path], failed: list[str]
) -> None:
    """As each recording finishes: its poses file and one line (stdout), or its error (stderr)."""
    recording = Path(result.recording)
    if result.error is not None:
        failed.append(recording.name)
        print(f"beaconnav localize: {recording}: {result.error}", file=sys.stderr, flush=True)
        return
    out = outputs[recording]
    write_text_atomic(out, result.poses_jsonl)
    print(f"{recording.name}: {result.poses} poses -> {out}", flush=True)
