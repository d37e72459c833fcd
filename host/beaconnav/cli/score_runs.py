"""``beaconnav score --runs DIR``: localise every recording in a folder and score it against
its truth, in parallel on the engine (``--scheduler`` / ``--workers``, :mod:`beaconnav.engine`).

A recording ``DIR/NAME.bin`` (``beaconnav record``, or ``beaconnav simulate --out``) pairs with
its truth ``DIR/NAME.truth.jsonl``, else ``DIR/NAME.jsonl`` (``simulate --truth``). Each pair is
one task (:func:`beaconnav.montecarlo.localize_recording`): replayed, localised with the
deployment (and ``--map`` for line of sight), started docked at the truth's first pose, scored.
One line per recording as it finishes, then the RMSE distribution; ``--json-out`` writes it.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from beaconnav.deployment import load_deployment
from beaconnav.engine import EngineChoice, check_choice, run_tasks
from beaconnav.errors import BeaconnavError
from beaconnav.fileio import check_run_files, write_text_atomic
from beaconnav.localize.filter import LocalizerConfig
from beaconnav.localize.folder import recording_stem, recordings_in
from beaconnav.montecarlo import (
    RecordingResult,
    RecordingTask,
    localize_recording,
    summarise_recordings,
)

TRUTH_SUFFIXES = (".truth.jsonl", ".jsonl")


def pairs(folder: Path) -> list[tuple[Path, Path]]:
    """(recording, truth) for every recording in ``folder``, sorted by name."""
    found = []
    for recording in recordings_in(folder, "--runs"):
        stem = recording_stem(recording)
        truths = [folder / f"{stem}{suffix}" for suffix in TRUTH_SUFFIXES]
        truth = next((t for t in truths if t.is_file()), None)
        if truth is None:
            raise BeaconnavError(
                f"--runs {folder}: {recording.name} has no truth file ({truths[0].name} or "
                f"{truths[1].name})"
            )
        found.append((recording, truth))
    return found


def run_folder(args: argparse.Namespace) -> int:
    from beaconnav.cli.cmd_localize import load_localizer_map
    from beaconnav.maps.mapio import map_input_files

    if args.deployment is None:
        raise BeaconnavError("--runs needs --deployment (the beacons the runs were recorded with)")
    for option in ("truth", "poses", "png"):
        if getattr(args, option) is not None:
            raise BeaconnavError(f"--{option} scores one run; --runs scores a folder")
    found = pairs(Path(args.runs))
    check_run_files(
        {
            "--deployment": args.deployment,
            "--map": map_input_files(args.map),
            "--runs": [p for pair in found for p in pair],
        },
        {"--json-out": (args.json_out, "json")},
    )
    engine = EngineChoice(scheduler=args.scheduler, workers=args.workers)
    check_choice(engine)
    deployment = load_deployment(args.deployment)
    localizer_map = load_localizer_map(args.map, deployment)
    tasks = [
        RecordingTask(
            index=index,
            recording=str(recording),
            truth=str(truth),
            deployment=deployment,
            localizer_map=localizer_map,
            localizer=LocalizerConfig(n_particles=args.particles),
            seed=args.seed,
        )
        for index, (recording, truth) in enumerate(found)
    ]

    def streamed(index: int, result: RecordingResult) -> None:
        if not args.json:
            print(
                f"{Path(result.recording).name}: rmse {result.rmse_m:.3f} m  p95 "
                f"{result.p95_m:.3f} m  max {result.max_error_m:.3f} m  ({result.poses} poses)",
                flush=True,
            )

    results = run_tasks(
        localize_recording, tasks, engine, progress=True, label="recordings", on_result=streamed
    )
    summary = summarise_recordings(results)
    numbers = json.dumps(summary, indent=2) + "\n"
    if args.json_out is not None:
        write_text_atomic(args.json_out, numbers)
    if args.json:
        print(numbers, end="")
        return 0
    rmse = summary["rmse_m"]
    print(
        f"{len(results)} recordings on {engine.describe(len(tasks))}: RMSE median "
        f"{rmse['median']:.3f} m, p90 {rmse['p90']:.3f} m, max {rmse['max']:.3f} m "
        f"(worst: {Path(summary['worst']['recording']).name})"
    )
    return 0
