"""Where many independent tasks run: in this process, on a local Dask cluster, or on an
existing Dask cluster (``dask.distributed``; we do not schedule work ourselves).

:func:`run_tasks` maps one module-level function over a list of inputs and returns the
results in input order, whichever worker finished first. Which engine runs them:

* ``scheduler`` given (``--scheduler tcp://host:8786``, else the ``DASK_SCHEDULER_ADDRESS``
  environment variable): that cluster. Its workers must be able to import ``beaconnav`` (the
  same version). An address that does not answer within :data:`CONNECT_TIMEOUT_S` is one
  :class:`~beaconnav.errors.BeaconnavError` line, raised before anything is computed.
* ``workers`` given, or at least :data:`LOCAL_CLUSTER_MIN_TASKS` tasks: a ``LocalCluster``
  of worker *processes* (one thread each: our tasks are numpy/Python loops that hold the
  GIL), ``workers`` of them or one per CPU of this machine.
* otherwise (a small job, e.g. the office): in this process, one task after another, so a
  handful of runs pays no cluster start-up (about a second per worker process).

Determinism is the caller's part and is simple: every task's inputs (its seed included,
from ``numpy.random.SeedSequence(seed).spawn(n)``) are fixed before submission, so a result
cannot depend on which worker ran it or when. A worker lost mid-job: the scheduler reruns
its tasks elsewhere (Dask's ``allowed-failures``), and a task that raised is retried
``retries`` times; being pure functions of their inputs, the reruns give the same results.

Progress for the whole job goes to stderr (tqdm); ``on_result(index, result)`` is called as
each task finishes (``as_completed``), so callers can stream results.
"""

from __future__ import annotations

import os
import sys
import uuid
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, TypeVar

from beaconnav.errors import BeaconnavError

T = TypeVar("T")
R = TypeVar("R")

#: From this many tasks on, with no scheduler and no --workers, a LocalCluster runs them.
#: Below it the cluster's start-up (a worker process imports numpy, scipy and beaconnav:
#: about 1-2 s each on the shared 2-core machine) costs more than the parallelism saves.
LOCAL_CLUSTER_MIN_TASKS = 16
#: How long a given scheduler address may take to answer.
CONNECT_TIMEOUT_S = 5.0
SCHEDULER_ENV = "DASK_SCHEDULER_ADDRESS"
#: What :meth:`EngineChoice.describe` says of a job that runs in this process.
IN_PROCESS = "in this process"


@dataclass(frozen=True)
class EngineChoice:
    """What the user asked for (``--scheduler``, ``--workers``)."""

    scheduler: str | None = None
    workers: int | None = None

    def resolved_scheduler(self) -> str | None:
        return self.scheduler or os.environ.get(SCHEDULER_ENV) or None

    def describe(self, n_tasks: int) -> str:
        address = self.resolved_scheduler()
        if address is not None:
            return f"dask scheduler {address}"
        if self.workers is not None or n_tasks >= LOCAL_CLUSTER_MIN_TASKS:
            return f"dask LocalCluster, {self.local_workers()} worker processes"
        return IN_PROCESS

    def local_workers(self) -> int:
        return self.workers if self.workers is not None else max(1, os.cpu_count() or 1)


def run_tasks(
    function: Callable[[T], R],
    inputs: Sequence[T],
    choice: EngineChoice = EngineChoice(),
    *,
    retries: int = 2,
    progress: bool = True,
    label: str = "tasks",
    on_result: Callable[[int, R], None] | None = None,
) -> list[R]:
    """``[function(x) for x in inputs]``, on the engine ``choice`` selects (module docstring)."""
    address = _checked_address(choice)
    local = choice.workers is not None or len(inputs) >= LOCAL_CLUSTER_MIN_TASKS
    if address is None and not local:
        return _in_process(function, inputs, progress, label, on_result)
    return _on_dask(function, inputs, choice, address, retries, progress, label, on_result)


def _progress_bar(total: int, progress: bool, label: str) -> Any:
    from tqdm import tqdm

    return tqdm(total=total, desc=label, unit="task", file=sys.stderr, disable=not progress)


def _in_process(
    function: Callable[[T], R],
    inputs: Sequence[T],
    progress: bool,
    label: str,
    on_result: Callable[[int, R], None] | None,
) -> list[R]:
    results: list[R] = []
    with _progress_bar(len(inputs), progress, label) as bar:
        for index, item in enumerate(inputs):
            result = function(item)
            results.append(result)
            if on_result is not None:
                on_result(index, result)
            bar.update(1)
    return results


def connect(address: str) -> Any:
    """A ``distributed.Client`` on ``address``, or one clear line when it does not answer."""
    from distributed import Client

    try:
        return Client(address, timeout=CONNECT_TIMEOUT_S)  # type: ignore[no-untyped-call]
    except (OSError, TimeoutError, ValueError) as error:
        reason = str(error).splitlines()[0] if str(error) else type(error).__name__
        raise BeaconnavError(
            f"dask scheduler {address} did not answer within {CONNECT_TIMEOUT_S:g} s "
            f"(--scheduler / {SCHEDULER_ENV}): {reason}"
        ) from None


def check_workers(client: Any, address: str) -> None:
    """Refuse a cluster whose workers cannot import beaconnav (or have another version):
    Dask itself only logs, on the worker, that it could not unpickle a task, drops that
    worker, and the job waits for ever. Workers that join after this check are not checked."""
    import beaconnav

    def installed() -> str:  # nested: it goes to the workers by value, not by module name
        import importlib

        try:
            module = importlib.import_module("beaconnav")
        except ImportError as error:
            return f"error: {str(error) or type(error).__name__}"
        return str(getattr(module, "__version__", "unknown"))

    answers: dict[str, str] = client.run(installed)
    for worker, answer in sorted(answers.items()):
        if answer.startswith("error: "):
            raise BeaconnavError(
                f"dask worker {worker} (scheduler {address}) cannot import beaconnav "
                f"({answer.removeprefix('error: ')}): install beaconnav "
                f"{beaconnav.__version__} on every worker"
            )
        if answer != beaconnav.__version__:
            raise BeaconnavError(
                f"dask worker {worker} (scheduler {address}) has beaconnav {answer}, this "
                f"client {beaconnav.__version__}: install the same version on every worker"
            )


def check_choice(choice: EngineChoice) -> None:
    """Refuse a bad choice before any work: ``--workers`` below 1 or with a scheduler, or a
    scheduler that does not answer (one line within :data:`CONNECT_TIMEOUT_S`). Commands that
    compute for long before their tasks start call this first."""
    address = _checked_address(choice)
    if address is not None:
        connect(address).close()


def _checked_address(choice: EngineChoice) -> str | None:
    """The scheduler address (or None), after refusing options that contradict each other."""
    if choice.workers is not None and choice.workers < 1:
        raise BeaconnavError(f"--workers must be >= 1 (got {choice.workers})")
    address = choice.resolved_scheduler()
    if address is not None and choice.workers is not None:
        raise BeaconnavError(
            f"--workers sizes a local cluster; the scheduler {address} has its own workers "
            "(drop --workers or the scheduler address)"
        )
    return address


def _on_dask(
    function: Callable[[T], R],
    inputs: Sequence[T],
    choice: EngineChoice,
    address: str | None,
    retries: int,
    progress: bool,
    label: str,
    on_result: Callable[[int, R], None] | None,
) -> list[R]:
    from contextlib import ExitStack

    from distributed import LocalCluster, as_completed

    results: list[Any] = [None] * len(inputs)
    with ExitStack() as stack:
        if address is not None:
            client = stack.enter_context(connect(address))
            check_workers(client, address)
        else:
            cluster = stack.enter_context(
                LocalCluster(  # type: ignore[no-untyped-call]
                    n_workers=choice.local_workers(),
                    threads_per_worker=1,
                    processes=True,
                    dashboard_address=None,
                    silence_logs=40,  # logging.ERROR: worker chatter would bury the progress
                )
            )
            client = stack.enter_context(cluster.get_client())
        # One key per input: the job's random token (two jobs on one shared scheduler must
        # never share a key: Dask would hand one job the other's result) and the index, so
        # results go back to their place whatever order they finish in. The token names
        # tasks only; it is in no task's inputs, so results do not depend on it.
        token = uuid.uuid4().hex[:12]
        keys = [f"{label}-{token}-{index}" for index in range(len(inputs))]
        futures = client.map(function, list(inputs), key=keys, retries=retries, pure=False)
        index_of = {future.key: index for index, future in enumerate(futures)}
        with _progress_bar(len(inputs), progress, label) as bar:
            finished = as_completed(futures, with_results=True)  # type: ignore[no-untyped-call]
            for future, result in finished:
                index = index_of[future.key]
                results[index] = result
                if on_result is not None:
                    on_result(index, result)
                bar.update(1)
    return results
