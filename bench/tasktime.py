"""CPU and wall time of each engine task, measured where it runs (in the worker process).

Wall-time speed-up on a shared, loaded machine mixes two things: how well the job spreads
over workers, and how much of a core each worker got. :func:`timed_call` measures each
task's own CPU seconds (``time.process_time`` in the worker) and wall seconds, so a bench can
report both: the CPU the tasks needed (the same work with 1 and 2 workers) and the share of a
core they got (CPU / wall of each task; 1.0 on an idle machine).
"""

from __future__ import annotations

import functools
import os
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Generic, TypeVar

import cloudpickle

T = TypeVar("T")
R = TypeVar("R")

# Workers import beaconnav, not bench: this module's functions go to them by value.
cloudpickle.register_pickle_by_value(sys.modules[__name__])


@dataclass(frozen=True)
class Timed(Generic[R]):
    result: R
    cpu_s: float  # this task's CPU time in the worker process (user + system)
    wall_s: float  # this task's wall time in the worker


def timed_call(function: Callable[[T], R], item: T) -> Timed[R]:
    wall0, cpu0 = time.perf_counter(), time.process_time()
    result = function(item)
    return Timed(result, time.process_time() - cpu0, time.perf_counter() - wall0)


def timing(function: Callable[[T], R]) -> Callable[[T], Timed[R]]:
    """``function`` as an engine task that also returns its own CPU and wall time."""
    return functools.partial(timed_call, function)


@dataclass(frozen=True)
class JobTimes:
    """One job on ``workers`` workers: its wall time and its tasks' own times."""

    workers: int
    wall_s: float
    task_cpu_s: float  # sum over tasks
    task_wall_s: float  # sum over tasks
    load_before: float
    load_after: float

    @property
    def core_share(self) -> float:
        """Mean share of a core a task got while running (CPU / wall; 1.0 when idle)."""
        return self.task_cpu_s / self.task_wall_s if self.task_wall_s > 0 else float("nan")

    @property
    def cores_used(self) -> float:
        """Task CPU per second of the job's wall time (at most ``workers``)."""
        return self.task_cpu_s / self.wall_s if self.wall_s > 0 else float("nan")


def job_times(
    workers: int, wall_s: float, timed: Sequence[Timed[object]], load: tuple[float, float]
) -> JobTimes:
    return JobTimes(
        workers,
        wall_s,
        sum(t.cpu_s for t in timed),
        sum(t.wall_s for t in timed),
        load[0],
        load[1],
    )


def load_1min() -> float:
    return os.getloadavg()[0]


TABLE_HEADER = [
    "| workers | wall (s) | tasks' CPU (s) | tasks' wall (s) | core share per task | cores used "
    "| load before / after |",
    "| --- | --- | --- | --- | --- | --- | --- |",
]


def table_row(job: JobTimes, wall_s: float | None = None) -> str:
    wall = job.wall_s if wall_s is None else wall_s
    return (
        f"| {job.workers} | {wall:.1f} | {job.task_cpu_s:.1f} | {job.task_wall_s:.1f} | "
        f"{job.core_share:.2f} | {job.cores_used:.2f} | {job.load_before:.1f} / "
        f"{job.load_after:.1f} |"
    )


def speedup_line(one: JobTimes, two: JobTimes, what: str) -> str:
    """The one line a bench prints and writes for 1 vs 2 workers."""
    return (
        f"Speed-up 2 vs 1 workers ({what}): {one.wall_s / two.wall_s:.2f}x wall; tasks' CPU "
        f"{one.task_cpu_s:.1f} s vs {two.task_cpu_s:.1f} s, core share per task "
        f"{one.core_share:.2f} vs {two.core_share:.2f}, cores used {one.cores_used:.2f} vs "
        f"{two.cores_used:.2f}, load {one.load_before:.1f} -> {two.load_after:.1f}"
    )
