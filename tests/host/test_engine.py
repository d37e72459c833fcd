"""The engine: in-process, a real LocalCluster and a real dask-scheduler + dask-worker pair
give the same results (Monte-Carlo runs and decomposed placement); a worker lost mid-job is
retried with the same result; a scheduler that does not answer is one clear line within 10 s."""

from __future__ import annotations

import math
import os
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import cloudpickle
import numpy as np
import pytest

from beaconnav.deployment import Beacon, CoverageModel, Deployment
from beaconnav.engine import EngineChoice, check_choice, run_tasks
from beaconnav.errors import BeaconnavError
from beaconnav.localize.filter import LocalizerConfig
from beaconnav.maps.random_map import RandomMapSpec, generate_random_map
from beaconnav.montecarlo import RunResult, RunTask, one_run, run_tasks_for
from beaconnav.placement import decompose
from beaconnav.placement.build import build_problem
from beaconnav.placement.decompose import RegionResult, RegionTask, solve_decomposed, solve_region
from beaconnav.placement.problem import PlacementProblem
from beaconnav.sim import World

ROOM = [(0.0, 0.0), (4.0, 0.0), (4.0, 4.0), (0.0, 4.0)]


def small_job(runs: int = 4, seed: int = 7) -> list[RunTask]:
    beacons = [
        Beacon(id=i + 1, x=x, y=y, theta_deg=math.degrees(math.atan2(2.0 - y, 2.0 - x)))
        for i, (x, y) in enumerate(ROOM)
    ]
    model = CoverageModel(coverage="triangle", half_angle_deg=60.0, max_range_m=6.5)
    deployment = Deployment(beacons=beacons, model=model, name="test room")
    world = World.through([(1.0, 1.0), (3.0, 1.0), (3.0, 3.0)])
    return run_tasks_for(deployment, world, runs, seed, localizer=LocalizerConfig(n_particles=300))


def in_process(tasks: list[RunTask]) -> list[RunResult]:
    return run_tasks(one_run, tasks, EngineChoice(), progress=False)


def test_runs_depend_on_the_seed_and_their_index_only() -> None:
    four = in_process(small_job(runs=4))
    two = in_process(small_job(runs=2))
    assert four[:2] == two
    assert len({r.world_seed for r in four}) == 4
    other = in_process(small_job(runs=2, seed=8))
    assert other[0].rmse_m != four[0].rmse_m


def test_results_stream_as_they_finish_and_come_back_in_input_order() -> None:
    tasks = small_job(runs=3)
    seen: list[int] = []
    results = run_tasks(
        one_run, tasks, EngineChoice(), progress=False, on_result=lambda i, r: seen.append(i)
    )
    assert sorted(seen) == [0, 1, 2]
    assert [r.index for r in results] == [0, 1, 2]


def _kills_its_worker_once(item: tuple[str, RunTask]) -> RunResult:
    """Run 1's first attempt ends its worker process (as a crash or an OOM kill would)."""
    marker, task = item
    if task.index == 1 and not os.path.exists(marker):
        Path(marker).touch()
        os._exit(1)
    return one_run(task)


def test_a_local_cluster_of_two_worker_processes_that_loses_one_gives_the_in_process_results(
    tmp_path: Path,
) -> None:
    # The task function lives in this test module, which the workers cannot import: send it
    # by value.
    cloudpickle.register_pickle_by_value(sys.modules[__name__])
    tasks = small_job()
    marker = str(tmp_path / "worker-killed")
    items = [(marker, task) for task in tasks]
    on_cluster = run_tasks(_kills_its_worker_once, items, EngineChoice(workers=2), progress=False)
    assert Path(marker).exists()  # a worker was really lost mid-job
    assert on_cluster == in_process(tasks)


def _free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return int(probe.getsockname()[1])


def _venv_program(name: str) -> str:
    return str(Path(sys.executable).with_name(name))


@pytest.fixture(scope="module")
def scheduler_and_worker(tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    """One real scheduler + worker pair for this module's tests (starting one takes seconds)."""
    tmp_path = tmp_path_factory.mktemp("dask")
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    logs = [(tmp_path / "scheduler.log").open("w"), (tmp_path / "worker.log").open("w")]
    scheduler = subprocess.Popen(
        [
            _venv_program("dask"),
            "scheduler",
            "--host",
            "127.0.0.1",
            "--port",
            str(port),
            "--no-dashboard",
        ],
        stdout=logs[0],
        stderr=subprocess.STDOUT,
    )
    worker = subprocess.Popen(
        [
            _venv_program("dask"),
            "worker",
            address,
            "--nworkers",
            "1",
            "--nthreads",
            "1",
            "--no-nanny",
            "--no-dashboard",
            "--local-directory",
            str(tmp_path),
        ],
        stdout=logs[1],
        stderr=subprocess.STDOUT,
    )
    try:
        from distributed import Client

        deadline = time.monotonic() + 30.0
        with Client(address, timeout=30) as client:
            while not client.scheduler_info()["workers"]:
                assert time.monotonic() < deadline, (tmp_path / "worker.log").read_text()
                time.sleep(0.2)
        yield address
    finally:
        for process in (worker, scheduler):
            process.terminate()
        for process in (worker, scheduler):
            try:
                process.wait(timeout=10)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait(timeout=5)
        for log in logs:
            log.close()


def test_a_dask_scheduler_and_worker_pair_gives_the_in_process_results(
    scheduler_and_worker: str,
) -> None:
    tasks = small_job()
    on_cluster = run_tasks(
        one_run, tasks, EngineChoice(scheduler=scheduler_and_worker), progress=False
    )
    assert on_cluster == in_process(tasks)


def test_a_scheduler_that_does_not_answer_is_one_line_within_ten_seconds() -> None:
    address = f"tcp://127.0.0.1:{_free_port()}"  # nothing listens there
    started = time.monotonic()
    with pytest.raises(BeaconnavError, match="did not answer") as raised:
        run_tasks(one_run, small_job(runs=1), EngineChoice(scheduler=address), progress=False)
    assert time.monotonic() - started < 10.0
    assert address in str(raised.value)
    assert "\n" not in str(raised.value)


def test_workers_and_a_scheduler_together_are_refused_before_connecting() -> None:
    choice = EngineChoice(scheduler="tcp://127.0.0.1:1", workers=2)
    with pytest.raises(BeaconnavError, match="--workers sizes a local cluster"):
        run_tasks(one_run, small_job(runs=1), choice, progress=False)


def test_the_environment_names_the_scheduler(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("DASK_SCHEDULER_ADDRESS", "tcp://10.0.0.1:8786")
    assert EngineChoice().describe(1) == "dask scheduler tcp://10.0.0.1:8786"
    monkeypatch.delenv("DASK_SCHEDULER_ADDRESS")
    assert EngineChoice().describe(1) == "in this process"
    assert EngineChoice(workers=2).describe(1) == "dask LocalCluster, 2 worker processes"


def test_blind_stretches_are_measured_and_bounded_by_the_route() -> None:
    result = in_process(small_job(runs=1))[0]
    route_m = 4.0
    assert 0.0 < result.longest_blind_m < route_m
    assert result.ranges > 0
    assert np.isfinite(result.rmse_m)


# ------------------------------------------------------------------ decomposed placement


def _placement_job() -> tuple[PlacementProblem, dict[str, Any]]:
    hallway = generate_random_map(3, RandomMapSpec(cols=24, rows=6))
    problem = build_problem(hallway.plan, hallway.path, CoverageModel(orientations=8))
    options: dict[str, Any] = {
        "region_m": 6.0,
        "overlap_m": 3.0,
        "algorithm": "exact",
        "seed": 11,
        "bound_time_s": 5.0,
        "progress": False,
    }
    return problem, options


def _solves_its_region_unless_first_to_run_region_1(item: RegionTask) -> RegionResult:
    """Region 1's first attempt ends its worker process (as a crash or an OOM kill would)."""
    marker = os.environ["BEACONNAV_TEST_KILL_MARKER"]
    if item.index == 1 and not os.path.exists(marker):
        Path(marker).touch()
        os._exit(1)
    return solve_region(item)


def test_decomposed_placement_on_two_worker_processes_that_lose_one_equals_in_process(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    problem, options = _placement_job()
    here = solve_decomposed(problem, 7, **options)
    marker = tmp_path / "worker-killed"
    # Worker processes inherit the environment; the task function goes by value.
    monkeypatch.setenv("BEACONNAV_TEST_KILL_MARKER", str(marker))
    cloudpickle.register_pickle_by_value(sys.modules[__name__])
    monkeypatch.setattr(decompose, "solve_region", _solves_its_region_unless_first_to_run_region_1)
    there = solve_decomposed(problem, 7, engine=EngineChoice(workers=2), **options)
    assert marker.exists()  # a worker was really lost mid-job
    assert there.chosen == here.chosen
    assert [r.chosen for r in there.region_results] == [r.chosen for r in here.region_results]


def test_decomposed_placement_on_a_dask_scheduler_and_worker_pair_equals_in_process(
    scheduler_and_worker: str,
) -> None:
    problem, options = _placement_job()
    here = solve_decomposed(problem, 7, **options)
    there = solve_decomposed(
        problem, 7, engine=EngineChoice(scheduler=scheduler_and_worker), **options
    )
    assert there.chosen == here.chosen
    assert [r.chosen for r in there.region_results] == [r.chosen for r in here.region_results]


def test_an_unreachable_scheduler_is_refused_before_any_work() -> None:
    address = f"tcp://127.0.0.1:{_free_port()}"
    started = time.monotonic()
    with pytest.raises(BeaconnavError, match="did not answer"):
        check_choice(EngineChoice(scheduler=address))
    assert time.monotonic() - started < 10.0


# ------------------------------------------------------------------ a folder of recordings


@pytest.fixture(scope="module")
def recordings(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, str, dict[str, bytes]]:
    """Two office recordings and a bad one, localised in this process (the reference)."""
    from beaconnav.cli import main
    from tests.host.cli.test_localize_folder import localize_folder, recordings_with_a_bad_one

    tmp_path = tmp_path_factory.mktemp("recordings")
    folder, deployment = recordings_with_a_bad_one(tmp_path)
    here = tmp_path / "here"
    here.mkdir()
    assert main(localize_folder(folder, deployment, here)) == 1  # bad.bin failed
    return folder, deployment, {p.name: p.read_bytes() for p in here.iterdir()}


def _localized_on(engine: list[str], recordings: tuple[Path, str, dict[str, bytes]]) -> None:
    from beaconnav.cli import main
    from tests.host.cli.test_localize_folder import localize_folder

    folder, deployment, here = recordings
    there = folder.parent / f"there-{len(list(folder.parent.iterdir()))}"
    there.mkdir()
    assert main(localize_folder(folder, deployment, there, *engine)) == 1  # bad.bin again
    assert sorted(here) == ["run1.poses.jsonl", "run2.poses.jsonl"]
    assert {p.name: p.read_bytes() for p in there.iterdir()} == here


def test_a_folder_of_recordings_on_two_worker_processes_equals_in_process(
    recordings: tuple[Path, str, dict[str, bytes]],
) -> None:
    _localized_on(["--workers", "2"], recordings)


def test_a_folder_of_recordings_on_a_dask_scheduler_and_worker_pair_equals_in_process(
    recordings: tuple[Path, str, dict[str, bytes]], scheduler_and_worker: str
) -> None:
    _localized_on(["--scheduler", scheduler_and_worker], recordings)


def test_a_worker_that_cannot_import_beaconnav_is_one_line_naming_the_cause(
    tmp_path: Path,
) -> None:
    from distributed import LocalCluster

    blocker = tmp_path / "no_beaconnav.py"
    # A Dask preload runs in the worker at start: this worker is as if beaconnav were absent.
    blocker.write_text('import sys\n\nsys.modules["beaconnav"] = None\n', encoding="utf-8")
    with LocalCluster(  # type: ignore[no-untyped-call]
        n_workers=1,
        threads_per_worker=1,
        processes=True,
        dashboard_address=None,
        preload=[str(blocker)],
        silence_logs=40,
    ) as cluster:
        address = cluster.scheduler_address
        with pytest.raises(BeaconnavError, match="cannot import beaconnav") as raised:
            run_tasks(one_run, small_job(runs=1), EngineChoice(scheduler=address), progress=False)
    message = str(raised.value)
    assert "import of beaconnav halted" in message  # the worker's own reason
    assert "install beaconnav" in message
    assert "\n" not in message
