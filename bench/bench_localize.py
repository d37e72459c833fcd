"""Localiser benchmarks: update rate, accuracy against the PCRB, outliers + a dead beacon, kidnap.

Writes ``bench/results/localize.md``. Run alone with ``python -m bench.bench_localize``.

The simulated data come from the one simulated world, ``beaconnav.sim`` (the same as
``beaconnav simulate`` and the demo), as events (``WorldRun.events()``: exactly what a replay
of its host-link bytes yields, at the wire's resolution). The world runs the board's schedule
with a 50 ms slot (the SRF04's trigger interval, the shortest a board runs) and reports
odometry at 20 Hz, so every ping has one odometry increment
before it: the PCRB's steps are then the pings, with the world's true odometry noise per step.

Speed: one *update* is one odometry prediction, eight ranges and the end of the update
(estimate with covariance, ESS and the multi-modality test, resampling when the ESS falls
below n/2). The filter is single-threaded (no BLAS in the hot path), so updates per CPU
second is the one-core figure; wall-clock rates are reported too because the benchmark
machine is shared.
"""

from __future__ import annotations

import logging
import math
import os
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from beaconnav.deployment import Beacon, CoverageModel, Deployment
from beaconnav.ingest.events import RangeEvent, TimeoutEvent
from beaconnav.localize.coverage import BeaconTable, Visibility
from beaconnav.localize.filter import LocalizerConfig, ParticleFilter
from beaconnav.localize.lateration import area_centroid, laterate
from beaconnav.localize.pcrb import pcrb, position_bound_m
from beaconnav.localize.runner import RunStats, run_localizer
from beaconnav.localize.sensor import RangeNoise
from beaconnav.protocol.constants import TIMING_MIN_CYCLE_US
from beaconnav.sim import Kidnap, SimConfig, SimRangeNoise, World, WorldRun, simulate
from bench.machine import machine
from bench.notes import write_results

RESULTS = Path(__file__).parent / "results" / "localize.md"

#: 8 beacons on the walls of a 4 m x 4 m room, each aimed at the centre, 120-degree beams
#: reaching 6.5 m: the square route 1 m inside the walls is well seen all the way round.
ROOM_BEACONS = [(0, 0), (2, 0), (4, 0), (4, 2), (4, 4), (2, 4), (0, 4), (0, 2)]
_LOOP = [(3.0, 1.0), (3.0, 3.0), (1.0, 3.0), (1.0, 1.0)]
ROOM_ROUTE = [(1.0, 1.0), *_LOOP, *_LOOP]
PRIOR = np.diag([0.05**2, 0.05**2, math.radians(5.0) ** 2])
#: The world's schedule and motion for these benchmarks: one ping per minimum cycle (the
#: spec's derived TIMING_MIN_CYCLE_US, today the SRF04's 50 ms trigger interval: no board pings
#: faster), odometry at 20 Hz so each ping follows one odometry tick, 0.3 m/s, turns on the
#: spot at 1 rad/s.
SLOT_US = TIMING_MIN_CYCLE_US
#: Seeded runs per accuracy row. With 5 the RMSE / PCRB ratio moved by up to 6 % from one
#: block of 5 seeds to the next (0.996..1.058 and 1.020..1.089 over four blocks), more than
#: the effects compared here; 20 runs cost a few seconds.
SEEDS = 20
#: From this time on a run's start (drawn from the 5 cm / 5 degree prior) is forgotten: the
#: first estimates are as far off as the drawn start lets the first ranges put them.
SETTLED_S = 1.0
ODOMETRY_HZ = 20.0
TURN_RATE_DPS = math.degrees(1.0)


def world_run(
    deployment: Deployment, route: list[tuple[float, float]], seed: int, **config: object
) -> WorldRun:
    return simulate(
        deployment,
        World.through(route),
        SimConfig(
            seed=seed,
            slot_us=SLOT_US,
            odometry_hz=ODOMETRY_HZ,
            turn_rate_dps=TURN_RATE_DPS,
            **config,  # type: ignore[arg-type]
        ),
    )


def bound_along_pings(run: WorldRun, beacons: BeaconTable, prior: np.ndarray) -> np.ndarray:
    """Position PCRB at every ping, from the run's true poses, noise and clean ranges."""
    pings = run.pings
    count = len(pings.t_us)
    if not np.array_equal(run.odometry_t_us[:count], pings.t_us):
        raise ValueError("the bound's steps need one odometry tick per ping")
    index_of = beacons.index_of()
    clean = pings.clean()
    measured = [
        [index_of[int(b)]] if ok else [] for b, ok in zip(pings.beacon_id, clean, strict=True)
    ]
    noise = run.config.ranges
    bounds = pcrb(
        pings.pose,
        run.true_increments[:count],
        measured,
        beacons,
        run.config.odometry,
        noise.sigma0_m,
        noise.sigma_per_m,
        prior,
    )
    return position_bound_m(bounds)


def room_deployment() -> Deployment:
    beacons = [
        Beacon(id=i + 1, x=x, y=y, theta_deg=math.degrees(math.atan2(2.0 - y, 2.0 - x)))
        for i, (x, y) in enumerate(ROOM_BEACONS)
    ]
    model = CoverageModel(coverage="triangle", half_angle_deg=60.0, max_range_m=6.5)
    return Deployment(beacons=beacons, model=model, name="bench room")


def corridor_deployment() -> Deployment:
    """A 9 m x 3 m corridor, 4 beacons on each long wall aimed across it."""
    beacons = []
    for i, x in enumerate((0.0, 3.0, 6.0, 9.0)):
        beacons.append(Beacon(id=2 * i + 1, x=x, y=0.0, theta_deg=90.0))
        beacons.append(Beacon(id=2 * i + 2, x=x, y=3.0, theta_deg=270.0))
    model = CoverageModel(coverage="triangle", half_angle_deg=60.0, max_range_m=6.5)
    return Deployment(beacons=beacons, model=model, name="bench corridor")


# ------------------------------------------------------------------------------ speed
@dataclass
class SpeedResult:
    particles: int
    updates: int
    wall_rate: float
    cpu_rate: float


def measure_speed(particles: int, seconds: float = 3.0, calibrate: bool = False) -> SpeedResult:
    """Updates per second (predict + one round of ranges from all 8 room beacons); also used by
    bench_baselines for the cost of self-calibration (``calibrate``)."""
    deployment = room_deployment()
    beacons = BeaconTable.from_deployment(deployment)
    config = LocalizerConfig(
        n_particles=particles, ranges=RangeNoise(0.01, 0.0), calibrate=calibrate
    )
    pf = ParticleFilter(beacons, beacons.default_area(), config, np.random.default_rng(1))
    truth = [2.0, 1.0, 0.0]
    pf.init_gaussian((truth[0], truth[1], truth[2]), PRIOR)
    noise = np.random.default_rng(2)
    step = (0.012, 0.0, 0.012)  # 0.3 m/s at 25 Hz on a 1 m circle round the room's centre

    def update() -> None:
        heading = truth[2]
        truth[0] += step[0] * math.cos(heading)
        truth[1] += step[0] * math.sin(heading)
        truth[2] += step[2]
        pf.predict(step)
        for index in range(len(beacons)):
            true_range = math.hypot(truth[0] - beacons.x_m[index], truth[1] - beacons.y_m[index])
            pf.update_range(index, true_range + 0.01 * float(noise.standard_normal()))
        pf.finish_update(0.0)

    for _ in range(5):
        update()
    count = 0
    wall0, cpu0 = time.perf_counter(), time.process_time()
    while time.perf_counter() - wall0 < seconds:
        update()
        count += 1
    wall, cpu = time.perf_counter() - wall0, time.process_time() - cpu0
    return SpeedResult(particles, count, count / wall, count / cpu)


# ------------------------------------------------------------------------------ accuracy
@dataclass
class AccuracyResult:
    label: str
    rmse_m: float
    pcrb_m: float
    max_error_m: float
    p95_m: float
    updates: int
    seeds: int
    #: Per run: (world seed, RMSE, start offset from the truth in m and degrees).
    runs: list[tuple[int, float, float, float]]
    #: Where the largest error is: (world seed, t_s).
    worst_at: tuple[int, float] = (0, 0.0)
    #: The largest error from ``SETTLED_S`` on (the start's prior forgotten).
    max_settled_m: float = 0.0

    @property
    def ratio(self) -> float:
        return self.rmse_m / self.pcrb_m

    def worst_run(self) -> tuple[int, float, float, float]:
        return max(self.runs, key=lambda run: run[1])

    def median_run_rmse_m(self) -> float:
        return float(np.median([run[1] for run in self.runs]))


def accuracy(
    label: str,
    noise: SimRangeNoise,
    seeds: int = SEEDS,
    particles: int = 10_000,
) -> AccuracyResult:
    deployment = room_deployment()
    beacons = BeaconTable.from_deployment(deployment)
    config = LocalizerConfig(n_particles=particles, ranges=RangeNoise(noise.sigma0_m, 0.0))
    squared: list[float] = []
    bounds: list[float] = []
    worst = 0.0
    worst_at = (0, 0.0)
    settled = 0.0
    errors_all: list[float] = []
    runs: list[tuple[int, float, float, float]] = []
    for seed in range(seeds):
        rng = np.random.default_rng(100 + seed)
        run = world_run(deployment, ROOM_ROUTE, seed=100 + seed, ranges=noise)
        # The filter starts from a draw of the prior the bound assumes, not from the truth.
        start = run.true_poses[0] + rng.multivariate_normal(np.zeros(3), PRIOR)
        estimates = list(
            run_localizer(
                run.events(),
                deployment,
                config=config,
                seed=200 + seed,
                initial_pose=(float(start[0]), float(start[1]), float(start[2])),
                initial_covariance=PRIOR,
            )
        )
        bound = bound_along_pings(run, beacons, PRIOR)
        ping_t_us = run.pings.t_us
        run_squared: list[float] = []
        for estimate in estimates:
            # Each estimate is of the pose at its last ping.
            k = int(np.searchsorted(ping_t_us, round(estimate.t_s * 1e6)))
            truth = run.pings.pose[k]
            error = math.hypot(estimate.x_m - truth[0], estimate.y_m - truth[1])
            squared.append(error * error)
            run_squared.append(error * error)
            errors_all.append(error)
            bounds.append(float(bound[k] ** 2))
            if error > worst:
                worst, worst_at = error, (100 + seed, estimate.t_s)
            if estimate.t_s >= SETTLED_S:
                settled = max(settled, error)
        offset = start - run.true_poses[0]
        runs.append(
            (
                100 + seed,
                math.sqrt(float(np.mean(run_squared))),
                math.hypot(offset[0], offset[1]),
                math.degrees(offset[2]),
            )
        )
    return AccuracyResult(
        label=label,
        rmse_m=math.sqrt(float(np.mean(squared))),
        pcrb_m=math.sqrt(float(np.mean(bounds))),
        max_error_m=worst,
        p95_m=float(np.percentile(errors_all, 95)),
        updates=len(squared),
        seeds=seeds,
        runs=runs,
        worst_at=worst_at,
        max_settled_m=settled,
    )


# ------------------------------------------------------------------------------ comparison
@dataclass
class ComparisonResult:
    label: str
    rmse_m: float
    p95_m: float
    fixes: int


def static_estimators(noise: SimRangeNoise, seeds: int = SEEDS) -> list[ComparisonResult]:
    """Lateration and the area centroid on each round of 8 pings (no motion model)."""
    deployment = room_deployment()
    beacons = BeaconTable.from_deployment(deployment)
    visibility = Visibility(beacons)
    lateration_errors: list[float] = []
    centroid_errors: list[float] = []
    index_of = beacons.index_of()
    for seed in range(seeds):
        run = world_run(deployment, ROOM_ROUTE, seed=100 + seed, ranges=noise)
        rounds: dict[int, list[RangeEvent | TimeoutEvent]] = {}
        for event in run.events():
            if isinstance(event, RangeEvent | TimeoutEvent):
                k = round(event.t_s * 1e6 / run.cycle_us)
                rounds.setdefault(k // len(run.schedule), []).append(event)
        for pings in rounds.values():
            truth = run.poses_at([pings[-1].t_s])[0, :2]
            heard = [index_of[e.beacon_id] for e in pings if isinstance(e, RangeEvent)]
            missed = [index_of[e.beacon_id] for e in pings if isinstance(e, TimeoutEvent)]
            ranges = np.array([e.range_m for e in pings if isinstance(e, RangeEvent)])
            if len(heard) >= 3:
                fix = laterate(ranges, beacons.positions()[heard], noise.sigma0_m)
                lateration_errors.append(math.hypot(fix.x_m - truth[0], fix.y_m - truth[1]))
            centre = area_centroid(visibility, heard, missed)
            if centre is not None:
                centroid_errors.append(math.hypot(centre.x_m - truth[0], centre.y_m - truth[1]))
    results = []
    for label, errors in (
        ("lateration (Gauss-Newton) per round of 8 pings", lateration_errors),
        ("area centroid (radio only: who answered) per round", centroid_errors),
    ):
        array = np.array(errors)
        results.append(
            ComparisonResult(
                label,
                math.sqrt(float(np.mean(array * array))),
                float(np.percentile(array, 95)),
                len(array),
            )
        )
    return results


# ------------------------------------------------------------------------------ kidnap
@dataclass
class KidnapResult:
    seed: int
    recovered_after_s: float | None
    error_before_m: float
    error_after_recovery_m: float
    injected: int


#: Along the corridor and back; at 19 s (x = 7.2 m) the robot is carried 5 m back to x = 2.2 m
#: without odometry, then it finishes its route (turn on the spot, drive back 2 m).
CORRIDOR_ROUTE = [(1.5, 1.5), (7.5, 1.5), (5.5, 1.5)]
KIDNAP_AT_S = 19.0
RECOVERED_M = 0.05


def kidnap(seed: int, particles: int = 10_000) -> KidnapResult:
    deployment = corridor_deployment()
    kidnapping = Kidnap(at_s=KIDNAP_AT_S, offset_m=(-5.0, 0.0))
    run = world_run(deployment, CORRIDOR_ROUTE, seed=300 + seed, kidnap=kidnapping)
    config = LocalizerConfig(
        n_particles=particles, ranges=RangeNoise(run.config.ranges.sigma0_m, 0.0)
    )
    stats = RunStats()
    start = run.true_poses[0]
    estimates = list(
        run_localizer(
            run.events(),
            deployment,
            config=config,
            seed=400 + seed,
            stats=stats,
            initial_pose=(float(start[0]), float(start[1]), float(start[2])),
        )
    )
    times = np.array([e.t_s for e in estimates])
    truth = run.poses_at(times)
    errors = np.hypot(
        [e.x_m for e in estimates] - truth[:, 0], [e.y_m for e in estimates] - truth[:, 1]
    )
    after = times >= KIDNAP_AT_S
    bad = np.nonzero(after & (errors >= RECOVERED_M))[0]
    recovered: float | None
    if len(bad) == 0:
        recovered = 0.0
    elif bad[-1] + 1 < len(times):
        recovered = float(times[bad[-1] + 1] - KIDNAP_AT_S)
    else:
        recovered = None
    settled = after & (times >= KIDNAP_AT_S + (recovered if recovered is not None else 0.0))
    return KidnapResult(
        seed=seed,
        recovered_after_s=recovered,
        error_before_m=float(errors[~after].max()),
        error_after_recovery_m=float(errors[settled].max()) if settled.any() else math.nan,
        injected=stats.injected_particles,
    )


# ------------------------------------------------------------------------------ report
def main() -> None:
    # The kidnap makes the filter call beacons dead for a while (they "should" be heard from
    # where it wrongly thinks it is); that is expected here, not worth a warning per run.
    logging.getLogger("beaconnav.localize").setLevel(logging.ERROR)
    started = time.perf_counter()
    load = os.getloadavg()
    speeds = [measure_speed(10_000), measure_speed(100_000)]
    clean = accuracy("clean, sigma = 1 cm", SimRangeNoise(sigma0_m=0.01))
    rough = accuracy(
        "10 % outliers + beacon 3 dead",
        SimRangeNoise(sigma0_m=0.01, outlier_prob=0.1, dead_beacons=(3,)),
    )
    kidnaps = [kidnap(seed) for seed in range(5)]
    comparison = static_estimators(SimRangeNoise(sigma0_m=0.01))
    lines = [
        "# Localiser benchmarks (`bench/bench_localize.py`)",
        "",
        f"Machine: {machine(numpy=True)} (shared); load average at start {load[0]:.2f}. "
        f"Total bench time {time.perf_counter() - started:.0f} s.",
        "",
        "## Update rate (8 beacons; predict + 8 ranges + estimate + resample when due)",
        "",
        "| particles | updates timed | updates / CPU-second (one core) | updates / wall-second "
        "| target |",
        "| ---: | ---: | ---: | ---: | ---: |",
    ]
    targets = {10_000: 700, 100_000: 50}  # 700: issue 10, with the robust likelihood on
    for s in speeds:
        lines.append(
            f"| {s.particles:,} | {s.updates} | {s.cpu_rate:.0f} | {s.wall_rate:.0f} "
            f"| >= {targets[s.particles]} |"
        )
    lines += [
        "",
        "## Accuracy against the posterior Cramer-Rao bound",
        "",
        "Room 4 m x 4 m, 8 beacons (triangle coverage, 60-degree half angle, 6.5 m), square "
        "route 1 m inside the walls driven twice at 0.3 m/s, one ping per "
        f"{SLOT_US // 1000} ms round-robin (the simulated world, `beaconnav.sim`), "
        "odometry alphas 0.02/0.002/0.01/0.002, 10,000 particles, start drawn from the prior "
        "N(truth, diag(5 cm, 5 cm, 5 deg)^2) that the bound also assumes. RMSE and PCRB are "
        "root-mean-square over every update of "
        f"{clean.seeds} seeded runs.",
        "",
        "| run | updates | RMSE (mm) | p95 (mm) | max (mm) | PCRB rms (mm) | RMSE / PCRB |",
        "| --- | ---: | ---: | ---: | ---: | ---: | ---: |",
    ]
    for r in (clean, rough):
        lines.append(
            f"| {r.label} | {r.updates} | {1000 * r.rmse_m:.2f} | {1000 * r.p95_m:.2f} "
            f"| {1000 * r.max_error_m:.2f} | {1000 * r.pcrb_m:.2f} | {r.ratio:.3f} |"
        )
    lines += [
        "",
        f"- clean RMSE / PCRB = {clean.ratio:.3f} (target <= 1.3).",
        *[
            f"- {r.label}: median run RMSE {1000 * r.median_run_rmse_m():.2f} mm; worst run "
            f"world seed {w[0]}, RMSE {1000 * w[1]:.2f} mm, started {100 * w[2]:.1f} cm and "
            f"{w[3]:.1f} deg from the truth (the prior's sigmas: 5 cm, 5 deg)."
            for r in (clean, rough)
            for w in [r.worst_run()]
        ],
        f"- outliers + dead beacon: RMSE = {rough.rmse_m / clean.rmse_m:.2f} x clean "
        f"(target <= 2), largest error {1000 * rough.max_error_m:.1f} mm = "
        f"{rough.max_error_m / rough.rmse_m:.1f} x its RMSE (issue 10's no-divergence goal: "
        f"< 3x; {'met' if rough.max_error_m < 3.0 * rough.rmse_m else 'not met'}). "
        "The bound covers the Gaussian part of the noise only, so this run is compared with "
        "the clean one, not with the bound.",
        *[
            f"- {r.label}: the largest error is world seed {r.worst_at[0]}'s at t = "
            f"{r.worst_at[1]:.2f} s; from t = {SETTLED_S:g} s on (the drawn start forgotten) "
            f"the largest is {1000 * r.max_settled_m:.1f} mm = "
            f"{r.max_settled_m / r.rmse_m:.1f} x the row's RMSE."
            for r in (clean, rough)
        ],
        "",
        "For comparison, the same clean runs without a motion model (a fix per round of "
        f"8 pings, while the robot moves {0.3 * 8 * SLOT_US / 1e4:.0f} cm):",
        "",
        "| estimator | fixes | RMSE (mm) | p95 (mm) |",
        "| --- | ---: | ---: | ---: |",
    ]
    for c in comparison:
        lines.append(f"| {c.label} | {c.fixes} | {1000 * c.rmse_m:.1f} | {1000 * c.p95_m:.1f} |")
    lines += [
        "",
        "## Kidnap: teleported 5 m",
        "",
        "Corridor 9 m x 3 m, 4 beacons on each long wall aimed across (triangle, 60 degrees, "
        "6.5 m); at t = 19 s the robot is carried from x = 7.2 m to x = 2.2 m without "
        f"odometry. Recovered = the error stays below {1000 * RECOVERED_M:.0f} mm from then "
        "on. 10,000 particles.",
        "",
        "| seed | max error before (mm) | recovered after (s) | max error after recovery (mm) "
        "| particles injected |",
        "| ---: | ---: | ---: | ---: | ---: |",
    ]
    for k in kidnaps:
        recovered = "never" if k.recovered_after_s is None else f"{k.recovered_after_s:.2f}"
        lines.append(
            f"| {k.seed} | {1000 * k.error_before_m:.1f} | {recovered} "
            f"| {1000 * k.error_after_recovery_m:.1f} | {k.injected} |"
        )
    worst = [k.recovered_after_s for k in kidnaps]
    worst_text = (
        "not recovered in every run"
        if any(w is None for w in worst)
        else f"worst recovery {max(w for w in worst if w is not None):.2f} s"
    )
    lines += ["", f"- {worst_text} (target <= 10 s of simulated time).", ""]
    write_results(RESULTS, "\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
