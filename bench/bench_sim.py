"""Simulator speed (target: >= 100x real time) and ingest replay throughput.

Runs the simulated world (``beaconnav.sim.simulate``) on the bundled office map and route with
eight beacons on wall corners (SRF04 triangle model, the deployment defaults), with and without
the map's walls, in both output forms (host-link bytes, as ``beaconnav simulate`` writes them,
and ingest events, as the tests and benchmarks take them), then replays the produced byte
stream through ``ReplaySource``. Best of ``REPEATS`` wall-clock
runs on this machine; results go to ``bench/results/sim.md``.
"""

from __future__ import annotations

import math
import os
import tempfile
import time
from collections.abc import Callable
from functools import partial
from pathlib import Path
from typing import TypeVar

import numpy as np

from beaconnav.deployment import Beacon, CoverageModel, Deployment
from beaconnav.geometry import beacon_covers, shape_for
from beaconnav.ingest import Event, ReplaySource
from beaconnav.maps.mapio import load_map
from beaconnav.maps.paths import load_path, sample_path
from beaconnav.sim import SimConfig, SimRangeNoise, WorldRun, simulate
from beaconnav.sim.world import World, world_from_plan, world_without_map
from bench.machine import machine
from bench.notes import write_results

ROOT = Path(__file__).resolve().parent.parent
MAP = ROOT / "examples" / "office" / "office.yaml"
PATH = ROOT / "examples" / "office" / "office-route.yaml"
RESULTS = ROOT / "bench" / "results" / "sim.md"
REPEATS = 3
T = TypeVar("T")
BEACONS = 8


def _corner_deployment() -> Deployment:
    """Eight (corner, heading) poses picked greedily to hear as much of the route as possible.

    A stand-in for ``beaconnav place`` so the benchmark has a deployment that hears the route
    (what the numbers depend on is the mix of RANGE and RANGE_TIMEOUT frames).
    """
    plan = load_map(MAP)
    samples = sample_path(plan, load_path(PATH)).sample_xy
    model = CoverageModel()
    shape = shape_for(model)
    candidates: list[tuple[float, float, float, np.ndarray]] = []
    for x, y in plan.corner_xy:
        for k in range(16):
            theta = 22.5 * k
            heard = beacon_covers(shape, (x, y), theta, samples, plan.walls)
            candidates.append((float(x), float(y), theta, heard))
    counts = np.zeros(len(samples))
    beacons = []
    for number in range(1, BEACONS + 1):
        # Gain: new samples heard at all, then samples heard a second and third time.
        gains = [np.sum((heard & (counts < 3)) * (1.0 + (counts == 0))) for *_, heard in candidates]
        x, y, theta, heard = candidates[int(np.argmax(gains))]
        counts += heard
        beacons.append(Beacon(id=number, x=x, y=y, theta_deg=theta, height_m=2.2))
    return Deployment(beacons=beacons, model=model)


def _best_of(function: Callable[[], T], repeats: int) -> tuple[float, T]:
    """Best CPU time of ``repeats`` calls: single-threaded work, so CPU seconds are the one-core
    figure even when other processes share the cores (wall time is not)."""
    best = math.inf
    for _ in range(repeats):
        started = time.process_time()
        result = function()
        best = min(best, time.process_time() - started)
    return best, result


def _replay(path: Path) -> list[Event]:
    return list(ReplaySource(path))


def _as_bytes(deployment: Deployment, world: World, config: SimConfig) -> tuple[WorldRun, bytes]:
    run = simulate(deployment, world, config)
    return run, run.wire()


def _as_events(
    deployment: Deployment, world: World, config: SimConfig
) -> tuple[WorldRun, list[Event]]:
    run = simulate(deployment, world, config)
    return run, run.events()


def main() -> None:
    load = os.getloadavg()
    deployment = _corner_deployment()
    plan = load_map(MAP)
    spec = load_path(PATH)
    worlds = {"office map (walls)": world_from_plan(plan, spec), "no map": world_without_map(spec)}
    config = SimConfig(
        seed=1,
        ranges=SimRangeNoise(sigma0_m=0.01, nlos_prob=0.05, dropout=0.05, outlier_prob=0.05),
    )
    rows = []
    replay_rows = []
    for name, world in worlds.items():
        bytes_s, (sim, wire) = _best_of(partial(_as_bytes, deployment, world, config), REPEATS)
        events_s, (_, world_events) = _best_of(
            partial(_as_events, deployment, world, config), REPEATS
        )
        heard = sim.ping_counts["heard"] / max(1, sim.ping_counts.total())
        rows.append(
            f"| {name} | {sim.duration_s:.1f} | {bytes_s:.3f} | "
            f"**{sim.duration_s / bytes_s:.0f}x** | {events_s:.3f} | "
            f"**{sim.duration_s / events_s:.0f}x** | {sim.frame_counts.total()} | "
            f"{len(wire)} | {heard:.0%} |"
        )
        with tempfile.TemporaryDirectory() as scratch:
            run = Path(scratch) / "run.bin"
            run.write_bytes(wire)
            replay_s, events = _best_of(partial(_replay, run), REPEATS)
        if events != world_events:
            raise AssertionError(f"{name}: the events form differs from a replay of the bytes")
        replay_rows.append(
            f"| {name} | {len(events)} | {replay_s:.3f} | {len(events) / replay_s:,.0f} | "
            f"{sim.duration_s / replay_s:.0f}x |"
        )
    text = "\n".join(
        [
            "# Simulator and replay speed",
            "",
            f"`python -m bench.bench_sim`, best of {REPEATS} in CPU seconds (one core). "
            f"Machine: {machine()}; load average at start {load[0]:.2f}. "
            "Office example map and route, "
            f"{len(deployment.beacons)} beacons on wall corners (SRF04 triangle: "
            f"{deployment.model.half_angle_deg} deg half angle, {deployment.model.max_range_m} m), "
            f"slot {config.slot_us} us (cycle {sim.cycle_us} us), odometry "
            f"{config.odometry_hz:g} Hz, noise: sigma 10 mm, 5% NLOS, 5% dropout, 5% outliers. "
            "Target: >= 100x real time. Bytes: `simulate` + `WorldRun.wire()` (what "
            "`beaconnav simulate` writes); events: `simulate` + `WorldRun.events()` (no bytes; "
            "checked equal to the replay below).",
            "",
            "| world | simulated s | bytes: CPU s | speed | events: CPU s | speed | frames "
            "| bytes | pings heard |",
            "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |",
            *rows,
            "",
            "Replaying the produced byte file through `ReplaySource` (decode + events, fast mode):",
            "",
            "| world | events | CPU s | events/s | speed |",
            "| --- | ---: | ---: | ---: | ---: |",
            *replay_rows,
            "",
        ]
    )
    write_results(RESULTS, text)
    print(text)


if __name__ == "__main__":
    main()
