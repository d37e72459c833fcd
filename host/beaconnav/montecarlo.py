"""Monte-Carlo evaluation of a deployment: N seeded runs of the one simulated world
(:func:`beaconnav.sim.simulate`), each localised by the particle filter and scored against
its truth (:func:`beaconnav.localize.score.score_run`).

Each run is one task (:func:`one_run`, a pure function of its :class:`RunTask`), so the N
runs go to any engine (:func:`beaconnav.engine.run_tasks`) and give the same numbers
wherever they run. The per-run seeds come from ``numpy.random.SeedSequence(seed).spawn(n)``:
run ``i`` draws its world seed and its filter seed from child ``i`` only, so run ``i`` is the
same in a job of 10 runs and in a job of 1000, and no two runs share a stream.

The filter starts docked by default (at the run's true start pose with its default prior),
as ``make demo`` localises; ``docked_start=False`` starts it globally.

Blind stretch of a run: the longest distance the robot drove (along its true path) between
two consecutive ranges it received from any beacon (the start and the end of the run count
as ends of a stretch). It is measured from what the board reported in the simulated run,
so walls, coverage, dropouts and the ping schedule are all in it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from beaconnav.deployment import Deployment
from beaconnav.localize.filter import LocalizerConfig
from beaconnav.localize.maps import LocalizerMap
from beaconnav.localize.runner import run_localizer
from beaconnav.localize.score import Truth, score_run
from beaconnav.sim import SimConfig, World, WorldRun, simulate
from beaconnav.sim.simulator import REPORTED_RANGE


@dataclass(frozen=True)
class RunTask:
    """Everything one run needs (pickled to the worker that runs it)."""

    index: int
    world_seed: int
    filter_seed: int
    deployment: Deployment
    world: World
    sim: SimConfig
    localizer_map: LocalizerMap | None
    localizer: LocalizerConfig
    #: Start the filter where the robot really starts (docked: it knows its dock, with the
    #: filter's default prior, 5 cm / 5 degrees), as the demo does; False: a global start
    #: (lateration from the first ranges).
    docked_start: bool = True


@dataclass(frozen=True)
class RunResult:
    index: int
    world_seed: int
    rmse_m: float
    p95_m: float
    max_error_m: float
    longest_blind_m: float
    ranges: int
    duration_s: float

    def to_json_dict(self) -> dict[str, Any]:
        return {
            "run": self.index,
            "world_seed": self.world_seed,
            "rmse_m": self.rmse_m,
            "p95_m": self.p95_m,
            "max_error_m": self.max_error_m,
            "longest_blind_m": self.longest_blind_m,
            "ranges": self.ranges,
            "duration_s": self.duration_s,
        }


def run_tasks_for(
    deployment: Deployment,
    world: World,
    runs: int,
    seed: int,
    sim: SimConfig | None = None,
    localizer_map: LocalizerMap | None = None,
    localizer: LocalizerConfig | None = None,
    docked_start: bool = True,
) -> list[RunTask]:
    """The ``runs`` tasks of a job; run ``i``'s seeds depend on ``seed`` and ``i`` only."""
    if runs < 1:
        raise ValueError(f"--monte-carlo needs at least 1 run (got {runs})")
    base = sim if sim is not None else SimConfig()
    tasks = []
    for index, child in enumerate(np.random.SeedSequence(seed).spawn(runs)):
        world_seed, filter_seed = (int(v) for v in child.generate_state(2, dtype=np.uint32))
        tasks.append(
            RunTask(
                index=index,
                world_seed=world_seed,
                filter_seed=filter_seed,
                deployment=deployment,
                world=world,
                sim=_with_seed(base, world_seed),
                localizer_map=localizer_map,
                localizer=localizer if localizer is not None else LocalizerConfig(),
                docked_start=docked_start,
            )
        )
    return tasks


def _with_seed(config: SimConfig, seed: int) -> SimConfig:
    from dataclasses import replace

    return replace(config, seed=seed)


def longest_blind_m(run: WorldRun) -> float:
    """Longest true distance driven between consecutive reported ranges (module docstring)."""
    ticks_s = run.odometry_t_us / 1e6
    steps = np.hypot(np.diff(run.true_poses[:, 0]), np.diff(run.true_poses[:, 1]))
    travelled_m = np.concatenate(([0.0], np.cumsum(steps)))
    heard = run.pings.reported == REPORTED_RANGE
    at_s = np.concatenate(([ticks_s[0]], run.pings.t_s[heard], [ticks_s[-1]]))
    along_m = np.interp(at_s, ticks_s, travelled_m)
    return float(np.max(np.diff(along_m))) if len(along_m) > 1 else 0.0


def truth_of(run: WorldRun) -> Truth:
    t_s = run.odometry_t_us / 1e6
    poses = np.column_stack((t_s, run.true_poses))
    markers: list[tuple[float, int, float | None, float | None]] = [
        (t, i, x, y) for t, i, x, y in run.markers
    ]
    return Truth(poses=poses, markers=markers)


def one_run(task: RunTask) -> RunResult:
    """Simulate, localise and score one seeded run."""
    run = simulate(task.deployment, task.world, task.sim)
    start = run.true_poses[0]
    docked = (float(start[0]), float(start[1]), float(start[2]))
    estimates = np.array(
        [
            (e.t_s, e.x_m, e.y_m)
            for e in run_localizer(
                run.events(),
                task.deployment,
                task.localizer_map,
                task.localizer,
                seed=task.filter_seed,
                initial_pose=docked if task.docked_start else None,
            )
        ],
        dtype=np.float64,
    ).reshape(-1, 3)
    score = score_run(truth_of(run), estimates)
    return RunResult(
        index=task.index,
        world_seed=task.world_seed,
        rmse_m=score.rmse_m,
        p95_m=score.p95_m,
        max_error_m=score.max_m,
        longest_blind_m=longest_blind_m(run),
        ranges=int(np.count_nonzero(run.pings.reported == REPORTED_RANGE)),
        duration_s=float(run.duration_s),
    )


def rmse_distribution(rmse_m: list[float]) -> dict[str, float]:
    """Mean, median, p90, min and max of per-run RMSEs (the one summary of both kinds of job)."""
    rmse = np.asarray(rmse_m, dtype=np.float64)
    return {
        "mean": float(rmse.mean()),
        "median": float(np.median(rmse)),
        "p90": float(np.percentile(rmse, 90)),
        "min": float(rmse.min()),
        "max": float(rmse.max()),
    }


def summarise(results: list[RunResult]) -> dict[str, Any]:
    """RMSE distribution over the runs, the worst run, blind stretches."""
    blind = np.array([r.longest_blind_m for r in results])
    worst = max(results, key=lambda r: r.rmse_m)
    return {
        "runs": len(results),
        "rmse_m": rmse_distribution([r.rmse_m for r in results]),
        "worst_run": worst.to_json_dict(),
        "max_error_m": float(max(r.max_error_m for r in results)),
        "longest_blind_m": {"median": float(np.median(blind)), "max": float(blind.max())},
        "per_run": [r.to_json_dict() for r in results],
    }


# ------------------------------------------------------------------ a folder of recordings


@dataclass(frozen=True)
class RecordingTask:
    """One recorded run to localise and score against its truth (an engine task)."""

    index: int
    recording: str  # a recording or raw host-link byte file (beaconnav record / simulate)
    truth: str  # its truth JSON lines (beaconnav simulate --truth)
    deployment: Deployment
    localizer_map: LocalizerMap | None
    localizer: LocalizerConfig
    seed: int
    docked_start: bool = True


@dataclass(frozen=True)
class RecordingResult:
    index: int
    recording: str
    rmse_m: float
    p95_m: float
    max_error_m: float
    poses: int

    def to_json_dict(self) -> dict[str, Any]:
        return {
            "recording": self.recording,
            "rmse_m": self.rmse_m,
            "p95_m": self.p95_m,
            "max_error_m": self.max_error_m,
            "poses": self.poses,
        }


def localize_recording(task: RecordingTask) -> RecordingResult:
    """Replay, localise and score one recording (a pure function of the files and seed).

    The filter starts docked at the truth's first pose (as :func:`one_run`), unless
    ``docked_start`` is False."""
    from beaconnav.ingest import open_source
    from beaconnav.localize.score import parse_truth, read_json_lines

    truth = parse_truth(read_json_lines(task.truth, "truth", ("t", "x", "y", "theta_deg")))
    start = truth.poses[0, 1:4]
    docked = (float(start[0]), float(start[1]), float(start[2]))
    with open_source(
        replay=task.recording, known_beacon_ids=task.deployment.beacon_ids()
    ) as source:
        estimates = np.array(
            [
                (e.t_s, e.x_m, e.y_m)
                for e in run_localizer(
                    source,
                    task.deployment,
                    task.localizer_map,
                    task.localizer,
                    seed=task.seed,
                    initial_pose=docked if task.docked_start else None,
                )
            ],
            dtype=np.float64,
        ).reshape(-1, 3)
    score = score_run(truth, estimates)
    return RecordingResult(
        index=task.index,
        recording=task.recording,
        rmse_m=score.rmse_m,
        p95_m=score.p95_m,
        max_error_m=score.max_m,
        poses=int(estimates.shape[0]),
    )


def summarise_recordings(results: list[RecordingResult]) -> dict[str, Any]:
    """RMSE distribution over the recordings and the worst one."""
    worst = max(results, key=lambda r: r.rmse_m)
    return {
        "recordings": len(results),
        "rmse_m": rmse_distribution([r.rmse_m for r in results]),
        "worst": worst.to_json_dict(),
        "per_recording": [r.to_json_dict() for r in results],
    }
