"""Localise a folder of recordings: one engine task per recording (:mod:`beaconnav.engine`).

:func:`localize_replay` is a pure function of its :class:`ReplayTask` (the recording's bytes,
the deployment, the filter settings and the seed), so a recording gives the same poses in
this process, on a LocalCluster or on a remote cluster, and the same poses as
``beaconnav localize --replay FILE`` with the same settings and seed. A recording that cannot
be localised (unreadable, no valid frames, no pose) is a :class:`ReplayResult` with its
``error`` set, not an exception: one bad file does not cost the others their results.

The task reads the recording by its path: on a remote cluster the workers must see the
folder at the same path (as for ``beaconnav score --runs``).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

from beaconnav import limits
from beaconnav.deployment import Deployment
from beaconnav.errors import BeaconnavError
from beaconnav.localize.filter import LocalizerConfig, PoseEstimate
from beaconnav.localize.maps import LocalizerMap
from beaconnav.localize.runner import Localizer, RunnerOptions, RunStats, drive

#: What a recording in a folder is called (``beaconnav simulate --out``, ``record``).
RECORDING_SUFFIX = ".bin"


def recordings_in(folder: Path, option: str) -> list[Path]:
    """Every ``*.bin`` in ``folder``, sorted by name; one clear line when there is none."""
    if not folder.is_dir():
        raise BeaconnavError(f"{option} {folder}: not a directory")
    found = sorted(p for p in folder.glob(f"*{RECORDING_SUFFIX}") if p.is_file())
    if not found:
        raise BeaconnavError(f"{option} {folder}: no recordings (*{RECORDING_SUFFIX}) in it")
    return found


def recording_stem(recording: Path) -> str:
    return recording.name[: -len(RECORDING_SUFFIX)]


def pose_line(estimate: PoseEstimate) -> str:
    """One line of a poses file (``beaconnav localize --out``)."""
    return json.dumps(estimate.to_json_dict(), separators=(",", ":")) + "\n"


@dataclass(frozen=True)
class ReplayTask:
    """One recording to localise (pickled to the worker that runs it)."""

    index: int
    recording: str
    deployment: Deployment
    localizer_map: LocalizerMap | None
    config: LocalizerConfig
    options: RunnerOptions
    seed: int
    initial_pose: tuple[float, float, float] | None
    #: The command's size budget: a Dask worker process has only the defaults.
    budget: limits.Budget


@dataclass(frozen=True)
class ReplayResult:
    index: int
    recording: str
    poses_jsonl: str  # the poses file's text ("" when error is set)
    poses: int
    source: str  # what the replay read (frames, bytes, errors)
    filter: str  # what the filter did
    error: str | None = None


def localize_replay(task: ReplayTask) -> ReplayResult:
    """Replay and localise one recording; a problem with the recording is ``error``."""
    from beaconnav.ingest import open_source

    stats = RunStats()
    lines: list[str] = []
    summary = ""
    try:
        with (
            limits.using(task.budget),
            open_source(
                replay=task.recording, known_beacon_ids=task.deployment.beacon_ids()
            ) as source,
        ):
            localizer = Localizer(
                task.deployment,
                task.localizer_map,
                task.config,
                seed=task.seed,
                stats=stats,
                initial_pose=task.initial_pose,
                options=task.options,
            )
            lines.extend(pose_line(e) for e in drive(localizer, source))
            summary = source.stats.summary()
    except (BeaconnavError, ValueError, OSError) as error:
        reason = str(error).splitlines()[0] if str(error) else type(error).__name__
        return _failed(task, reason, summary, stats)
    if not lines:
        return _failed(task, f"no poses ({summary})", summary, stats)
    return ReplayResult(
        task.index, task.recording, "".join(lines), len(lines), summary, stats.summary()
    )


def _failed(task: ReplayTask, reason: str, summary: str, stats: RunStats) -> ReplayResult:
    return ReplayResult(task.index, task.recording, "", 0, summary, stats.summary(), reason)
