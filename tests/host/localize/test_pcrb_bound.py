"""The PCRB that score reports is a bound: it uses the model a run was made with (the noise,
the pings that were heard, the prior the start was drawn from), and a filter whose model
matches the data does not beat it on the benchmark worlds and the demo's: its RMSE / PCRB
pooled over a world's seeded runs is >= 0.9, or, where 0.9 is no statement over those runs,
at least what an estimator that attains the bound reaches in 99 % of its draws.

The floor: an efficient estimator's pooled RMSE / PCRB is itself random (one draw of the
noise per run). run_bound draws such estimators (the bound's Kalman filter along the truth,
Gaussian noise of the same information, EFFICIENT_DRAWS of them), and the test takes their
errors at the filter's own estimate times over the same runs: the floor is the 1 % quantile
of their pooled ratio, or 0.9 where that quantile is higher. Where the errors are many and
alike (the ring, the bench room clean and with outliers, the demo route) the floor is 0.9 or
within a few hundredths of it; where a few large correlated errors dominate (a 10 s gap's
end, make demo's unheard stretches) 0.9 is below the 1 % quantile unless there are very
many runs (the gap: ~70), and the world gets runs enough that its floor is at least 0.8.
The floor is computed, never chosen: a world with too few runs for it fails.

What it can catch is a bound that is wrong for the data (any estimator's error is above a
right one): a bound of 1.5 cm ranges for the clean room's 1 cm data is beaten (0.79 < 0.9,
checked). A filter told a smaller sigma than the data's does not beat the right bound, it is
worse (the clean room, told 5 mm: 1.37; 2.5 mm: 49).

What made ``make demo`` beat the bound 3x: the demo starts the robot docked, exactly where
``--initial-pose`` says, but the bound assumed the start was drawn from the localiser's
5 cm / 5 degree prior (that alone doubled it). What was left (0.66-0.74 on its three runs) was
not the walls and beam edges the demo's filter also uses: with both switched off the same
three runs give 0.70-0.81; over 15 runs the pooled ratio is 1.065 with them and 1.14 without.
Those three runs drew small errors: a third of the demo's route is unheard, so a run's RMSE is
a few stretches of dead reckoning and one run's ratio spreads 0.60-1.66 (an estimator that
attains the bound: 0.65-1.40). Hence many runs for the demo's world here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import pytest
from localize_helpers import RING_8, ring_deployment, ring_deployment_8, world_run

from beaconnav.deployment import Beacon, CoverageModel, Deployment
from beaconnav.ingest.events import RangeEvent
from beaconnav.localize.coverage import BeaconTable
from beaconnav.localize.filter import LocalizerConfig
from beaconnav.localize.pcrb import (
    RangeNoiseModel,
    pcrb_and_efficient_errors,
    position_bound_m,
    range_fisher_mixture,
)
from beaconnav.localize.runner import Localizer
from beaconnav.localize.score import Truth, parse_truth, read_json_lines, run_bound
from beaconnav.localize.sensor import RangeNoise
from beaconnav.motion import OdometryNoise, compose
from beaconnav.protocol.constants import RANGE_CAPTURE_MAX_MM
from beaconnav.sim import SimConfig, SimRangeNoise, World, WorldRun, simulate
from beaconnav.sim.noise import RangeDraws, odometry_readings, received_ranges

ODOMETRY = OdometryNoise(alpha1=0.01, alpha2=0.001, alpha3=0.01, alpha4=0.001)
SIGMA_M = 0.02
ROUTE = [(1.0, 1.0), (3.0, 1.0), (3.0, 3.0), (1.0, 3.0), (1.0, 1.0)]
PRIOR_SIGMA = (0.05, 0.05, 5.0)
PRIOR = np.diag([0.05**2, 0.05**2, math.radians(5.0) ** 2])
ROOT = Path(__file__).resolve().parents[3]
#: The demo's route and the beacons ``make demo`` places for it (place --seed 1), beacon 3 dead.
DEMO_ROUTE = ROOT / "examples" / "office" / "office-route.yaml"
DEMO_MAP = ROOT / "examples" / "office" / "office.yaml"
#: Their headings in ``make demo``'s deployment (triangles of 27.5 degrees reaching 3 m).
DEMO_HEADINGS_DEG = [112.5, 112.5, 135.0, 202.5, 135.0, 90.0, 225.0, 22.5]
DEMO_BEACONS = [
    (3.3, 2.2),
    (3.7, 2.2),
    (13.4, 4.0),
    (14.85, 4.0),
    (9.4, 4.2),
    (12.5, 4.2),
    (7.9, 5.8),
    (10.1, 6.0),
]


#: Runs of an estimator that attains the bound drawn per world (score's efficient draws).
EFFICIENT_DRAWS = 1000
#: The floor is the pooled RMSE / PCRB that an efficient estimator falls below in this share
#: of its draws over the world's runs (or 0.9, whichever is lower).
FLOOR_QUANTILE = 0.01
#: A floor this low says too little: the world needs more runs.
LEAST_FLOOR = 0.8
#: Runs of the gap world.
GAP_RUNS = 24

DEMO_WORLD = "make demo: office walls, triangles, docked start, outliers + NLOS + beacon 3 dead"


@dataclass(frozen=True)
class BoundWorld:
    """A benchmark world in which the filter's model matches the data."""

    deployment: Deployment
    world: World
    config: SimConfig
    filter: LocalizerConfig
    #: True: the start is drawn from the prior, as the bound's default assumes; False: the
    #: robot starts docked, exactly at the initial pose (the bound's prior is then zero).
    start_from_prior: bool = True
    seeds: tuple[int, ...] = (0, 1, 2, 3)
    #: Ranges removed from the events between these times (the bench's gap worlds).
    gaps_s: tuple[tuple[float, float], ...] = ()
    particles: int = 1000
    #: The floor plan the world's walls come from and the filter weighs (walls, sight lines).
    floor_plan: Path | None = None
    #: The test can fail: against a bound that takes the ranges' sigma for this (not the
    #: data's), the pooled ratio must be below the floor.
    mismatched_sigma0_m: float | None = None


def _gaussian_filter(sigma_m: float, odometry: OdometryNoise) -> LocalizerConfig:
    return LocalizerConfig(
        n_particles=1000,
        ranges=RangeNoise(sigma_m, 0.0, w_hit=1.0, w_nlos=0.0, w_rand=1e-6, z_max_m=10.0),
        odometry=odometry,
        alpha_fast=0.0,
    )


def _robust_filter() -> LocalizerConfig:
    # The default robust mixture, with the data's sigma (1 cm, not growing with the range).
    return LocalizerConfig(
        n_particles=1000, ranges=replace(RangeNoise(), sigma_per_m=0.0), alpha_fast=0.0
    )


def _bench_room() -> Deployment:
    # bench/bench_localize.py's room: triangles of 60 degrees reaching 6.5 m, aimed at the
    # centre, so every beacon hears the whole square route.
    return ring_deployment([(float(x), float(y)) for x, y in RING_8], coverage="triangle")


def _demo_deployment() -> Deployment:
    beacons = [Beacon(id=i + 1, x=x, y=y, theta_deg=0.0) for i, (x, y) in enumerate(DEMO_BEACONS)]
    # Discs as far as the capture window reaches (farther ranges are TOO_FAR timeouts).
    return Deployment(
        beacons=beacons,
        model=CoverageModel(coverage="disc", max_range_m=RANGE_CAPTURE_MAX_MM / 1000.0),
    )


def _demo_triangles() -> Deployment:
    # make demo's deployment: the beams' edges and the walls decide which pings are heard.
    beacons = [
        Beacon(id=i + 1, x=x, y=y, theta_deg=theta)
        for i, ((x, y), theta) in enumerate(zip(DEMO_BEACONS, DEMO_HEADINGS_DEG, strict=True))
    ]
    return Deployment(
        beacons=beacons,
        model=CoverageModel(coverage="triangle", half_angle_deg=27.5, max_range_m=3.0),
    )


def _worlds() -> dict[str, BoundWorld]:
    from beaconnav.sim import load_world

    room_route = World.through([(1.0, 1.0), *ROUTE[1:], *ROUTE[1:]])
    demo_noise = SimRangeNoise(0.01, outlier_prob=0.05, nlos_prob=0.05, dead_beacons=(3,))
    return {
        "ring, 2 cm Gaussian": BoundWorld(
            ring_deployment_8(),
            World.through(ROUTE),
            SimConfig(odometry=ODOMETRY, ranges=SimRangeNoise(SIGMA_M)),
            _gaussian_filter(SIGMA_M, ODOMETRY),
        ),
        "bench room, clean 1 cm": BoundWorld(
            _bench_room(),
            room_route,
            SimConfig(ranges=SimRangeNoise(0.01)),
            _gaussian_filter(0.01, OdometryNoise()),
            seeds=(0, 1, 2),
            # Measured: 1.03 against the right bound, 0.79 against this one (floor 0.9).
            mismatched_sigma0_m=0.015,
        ),
        "bench room, 5 % outliers + 10 % NLOS (robust filter)": BoundWorld(
            _bench_room(),
            room_route,
            SimConfig(ranges=SimRangeNoise(0.01, outlier_prob=0.05, nlos_prob=0.1)),
            _robust_filter(),
            seeds=(0, 1, 2),
        ),
        "bench room, two 10 s gaps in the ranges": BoundWorld(
            _bench_room(),
            room_route,
            SimConfig(ranges=SimRangeNoise(0.01)),
            _gaussian_filter(0.01, OdometryNoise()),
            # The pooled squared error is dominated by each gap's end, one draw of 10 s of dead
            # reckoning: with one gap per run an efficient estimator's pooled ratio over 8 runs
            # has its 1 % quantile at 0.71 (below 0.9 in 31 % of the draws), over 32 at 0.82
            # (0.9 would take ~70 runs). Two gaps per run give as many draws at half the cost:
            # over these 24 runs 0.84 (below 0.9 in 11 %).
            seeds=tuple(range(GAP_RUNS)),
            gaps_s=((15.0, 25.0), (40.0, 50.0)),
        ),
        "demo route and beacons, docked start, outliers + NLOS + beacon 3 dead": BoundWorld(
            _demo_deployment(),
            load_world(DEMO_ROUTE),
            SimConfig(ranges=demo_noise),
            _robust_filter(),
            start_from_prior=False,
            seeds=(1, 2, 3),
        ),
        # make demo itself: a third of the route is heard by no beacon, so a run's error is
        # mostly a few stretches of dead reckoning (one run's RMSE / PCRB spreads 0.6-1.7):
        # it takes many runs to pool.
        DEMO_WORLD: (
            BoundWorld(
                _demo_triangles(),
                load_world(DEMO_ROUTE, DEMO_MAP),
                SimConfig(ranges=demo_noise),
                _robust_filter(),
                start_from_prior=False,
                seeds=tuple(range(1, 13)),
                floor_plan=DEMO_MAP,
            )
        ),
    }


def _in_gap(t_s: float, gaps_s: tuple[tuple[float, float], ...]) -> bool:
    return any(start < t_s < end for start, end in gaps_s)


def _truth(
    run: WorldRun, tmp_path: Path, name: str, gaps_s: tuple[tuple[float, float], ...] = ()
) -> Truth:
    lines = run.truth_lines()
    if gaps_s:
        # The ranges the bench removes were not heard: say so in the truth's ping lines.
        import json

        edited = [lines[0]]
        for line in lines[1:]:
            row = json.loads(line)
            if "ping" in row and _in_gap(row["t"], gaps_s) and row["reported"] == "RANGE":
                row["reported"] = "NO_BURST"
            edited.append(json.dumps(row))
        lines = edited
    path = tmp_path / name
    path.write_text("".join(line + "\n" for line in lines))
    return parse_truth(read_json_lines(path, "truth", ("t", "x", "y", "theta_deg")))


@dataclass(frozen=True)
class Pooled:
    """A world's runs pooled: the filter's RMSE / PCRB, and that of an efficient estimator."""

    #: The filter's pooled RMSE / PCRB (the bound with the start's right prior).
    ratio: float
    #: The same against the bound of another model (:func:`_pooled`; else ``ratio``).
    other_model: float
    #: ``(EFFICIENT_DRAWS,)`` pooled RMSE / PCRB of estimators that attain the bound, over
    #: the same runs at the same estimate times (each draw one independent set of runs).
    efficient: np.ndarray
    #: The bound's squared position error summed over the estimates (the pooling's weight).
    squared_bound_m2: float

    def efficient_quantile(self, q: float) -> float:
        return float(np.quantile(self.efficient, q))


def _pooled(
    case: BoundWorld,
    tmp_path: Path,
    prior_sigma: tuple[float, float, float] | None = None,
    sigma0_m: float | None = None,
) -> Pooled:
    """The filter's runs pooled (:class:`Pooled`); ``other_model`` against the bound with
    ``prior_sigma`` and/or the range noise ``sigma0_m`` in place of the recorded one."""
    squared_error = 0.0
    squared_bound = 0.0
    squared_other = 0.0
    squared_efficient = np.zeros(EFFICIENT_DRAWS)
    right_prior = PRIOR_SIGMA if case.start_from_prior else (0.0, 0.0, 0.0)
    for seed in case.seeds:
        run = simulate(case.deployment, case.world, replace(case.config, seed=seed))
        truth = _truth(run, tmp_path, f"t{seed}.jsonl", case.gaps_s)
        right = run_bound(
            truth, case.deployment, prior_sigma=right_prior, draws=EFFICIENT_DRAWS, seed=seed
        )
        times, bound = right.times_s, right.bound_m
        other = bound
        if prior_sigma is not None or sigma0_m is not None:
            other = run_bound(
                truth,
                case.deployment,
                prior_sigma=right_prior if prior_sigma is None else prior_sigma,
                sigma0_m=sigma0_m,
            ).bound_m
        start = run.poses_at([0.0])[0]
        if case.start_from_prior:
            # The start the localiser is told is the truth plus a draw from its prior.
            start = start + np.random.default_rng(100 + seed).multivariate_normal(
                np.zeros(3), PRIOR
            )
        area = None
        if case.floor_plan is not None:
            from beaconnav.localize.maps import FloorPlanMap
            from beaconnav.maps.mapio import load_map

            area = FloorPlanMap(load_map(case.floor_plan))
        localizer = Localizer(
            case.deployment,
            area=area,
            config=case.filter,
            seed=seed,
            initial_pose=(start[0], start[1], start[2]),
            initial_covariance=PRIOR,
        )
        estimate_t_s = []
        for event in run.events():
            if isinstance(event, RangeEvent) and _in_gap(event.t_s, case.gaps_s):
                continue
            estimate = localizer.feed(event)
            if estimate is None:
                continue
            estimate_t_s.append(estimate.t_s)
            true = run.poses_at([estimate.t_s])[0]
            squared_error += (estimate.x_m - true[0]) ** 2 + (estimate.y_m - true[1]) ** 2
            squared_bound += float(np.interp(estimate.t_s, times, bound)) ** 2
            squared_other += float(np.interp(estimate.t_s, times, other)) ** 2
        # Each estimate's time takes the efficient errors of the latest ping before it (as
        # score does).
        at = np.clip(np.searchsorted(times, estimate_t_s, side="right") - 1, 0, None)
        squared_efficient += right.efficient_squared_m2[:, at].sum(axis=1)
    return Pooled(
        math.sqrt(squared_error / squared_bound),
        math.sqrt(squared_error / squared_other),
        np.sqrt(squared_efficient / squared_bound),
        squared_bound,
    )


@pytest.mark.parametrize("name", list(_worlds()))
def test_that_a_matched_filter_does_not_beat_the_bound(name: str, tmp_path: Path) -> None:
    case = _worlds()[name]
    pooled = _pooled(
        case,
        tmp_path,
        None if case.start_from_prior else PRIOR_SIGMA,
        sigma0_m=case.mismatched_sigma0_m,
    )
    ratio, other = pooled.ratio, pooled.other_model
    floor = min(0.9, pooled.efficient_quantile(FLOOR_QUANTILE))
    print(
        f"{name}: pooled RMSE / PCRB {ratio:.3f} (other model {other:.3f}); "
        f"floor {floor:.3f}, efficient median {pooled.efficient_quantile(0.5):.3f}, "
        f"P(efficient < 0.9) {float(np.mean(pooled.efficient < 0.9)):.3f}"
    )
    assert floor >= LEAST_FLOOR, f"{name}: floor {floor:.3f} over {len(case.seeds)} runs"
    assert ratio >= floor, f"{name}: RMSE / PCRB = {ratio:.3f} < {floor:.3f}"
    if case.mismatched_sigma0_m is not None:
        # A noise model the data do not match (1.5 cm for 1 cm ranges) is caught.
        assert other < floor, f"{other:.3f} >= {floor:.3f}"
    if not case.start_from_prior:
        # The demo's mismatch: a bound that assumes the start was drawn from the 5 cm /
        # 5 degree prior, for a robot that started docked, is much too large (measured: the
        # pooled ratio 1.67 drops to 0.81 here; in make demo 0.98 to 0.48).
        assert other < 0.75 * ratio


def test_that_the_bound_counts_only_the_beacons_pinged_and_the_recorded_noise(
    tmp_path: Path,
) -> None:
    deployment = ring_deployment_8()
    run = world_run(deployment, ROUTE, seed=1, odometry=ODOMETRY, ranges=SimRangeNoise(SIGMA_M))
    truth = _truth(run, tmp_path, "truth.jsonl")
    recorded = run_bound(truth, deployment).bound_m
    half_sigma = run_bound(truth, deployment, sigma0_m=SIGMA_M / 2).bound_m
    assert float(np.mean(half_sigma)) < 0.8 * float(np.mean(recorded))
    all_eight = run_bound(truth, deployment, schedule=(1, 2, 3, 4, 5, 6, 7, 8)).bound_m
    two = run_bound(truth, deployment, schedule=(1, 2)).bound_m
    assert float(np.mean(two)) > 1.2 * float(np.mean(all_eight))
    # The recorded pings are the default schedule's (all eight, one per 50 ms slot).
    assert abs(float(np.mean(all_eight)) - float(np.mean(recorded))) < 0.05 * float(
        np.mean(recorded)
    )
    docked = run_bound(truth, deployment, prior_sigma=(0.0, 0.0, 0.0)).bound_m
    assert float(docked[0]) == 0.0
    assert float(np.mean(docked)) < float(np.mean(recorded))


@pytest.mark.parametrize(
    "noise",
    [
        SimRangeNoise(0.01),
        SimRangeNoise(0.01, 0.005),
        SimRangeNoise(0.01, outlier_prob=0.2),
        SimRangeNoise(0.01, nlos_prob=0.3, nlos_mean_m=0.05),
        SimRangeNoise(0.02, 0.002, outlier_prob=0.05, nlos_prob=0.1),
    ],
)
def test_that_the_range_information_is_that_of_the_simulators_noise(
    noise: SimRangeNoise,
) -> None:
    """Fisher information = E[score^2]: the score of ranges drawn by the simulator's own
    noise (``received_ranges``), by central differences of the bound's mixture density."""
    from beaconnav.localize.pcrb import _mixture_density

    true_range_m = 2.5
    count = 200_000
    model = RangeNoiseModel.from_json_dict({**noise.to_json_dict(), "outlier_max_m": 6.0})
    draws = RangeDraws.draw(count, noise, np.random.default_rng(7))
    measured, _outcome = received_ranges(
        np.full(count, true_range_m), np.ones(count, dtype=bool), noise, draws, 6.0
    )
    step = 1e-4
    score = (
        np.log(_mixture_density(measured, true_range_m + step, model))
        - np.log(_mixture_density(measured, true_range_m - step, model))
    ) / (2 * step)
    expected = float(range_fisher_mixture(np.array([true_range_m]), model)[0])
    assert float(np.mean(score**2)) == pytest.approx(expected, rel=0.03)


def test_that_the_bound_without_ranges_is_the_simulators_dead_reckoning_spread() -> None:
    """The odometry part: the spread of poses dead-reckoned from the simulator's own readings
    (noise drawn per 50 Hz tick) is the bound's covariance with no range heard."""
    run = world_run(ring_deployment_8(), ROUTE[:3], seed=0, odometry=ODOMETRY)
    increments = run.true_increments[1:]
    rng = np.random.default_rng(3)
    ends = []
    for _ in range(300):
        pose = (0.0, 0.0, 0.0)
        for step in odometry_readings(increments, ODOMETRY, rng).tolist():
            pose = compose(pose, (step[0], step[1], step[2]))
        ends.append(pose)
    # Dead-reckoned in the start's frame; the bound's end covariance, rotated into it.
    truth = np.column_stack([run.odometry_t_us / 1e6, run.true_poses])
    beacons = BeaconTable.from_deployment(ring_deployment_8())
    times = np.array([0.0, float(truth[-1, 0])])
    bounds, _ = pcrb_and_efficient_errors(
        truth, times, [0, 0], [0.0, 0.0], beacons, ODOMETRY, RangeNoiseModel(), np.zeros((3, 3))
    )
    c, s = math.cos(truth[0, 3]), math.sin(truth[0, 3])
    rotation = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])
    expected = rotation @ bounds[-1] @ rotation.T
    empirical = np.cov(np.array(ends).T)
    assert np.trace(empirical[:2, :2]) == pytest.approx(np.trace(expected[:2, :2]), rel=0.2)
    assert empirical[2, 2] == pytest.approx(expected[2, 2], rel=0.2)
    assert float(position_bound_m(bounds)[-1]) > 0.0


def test_that_the_ring_bound_is_tight_once_the_filter_has_particles_enough(
    tmp_path: Path,
) -> None:
    """The ring's pooled RMSE / PCRB is about 1.9 with 1000 particles, a sample-size loss of
    the filter (precise odometry, 2 cm ranges from 8 beacons: 1000 particles cannot hold the
    narrow posterior), not slack in the bound: 5000 particles bring it to 1.10 (20000: 1.10)."""
    case = _worlds()["ring, 2 cm Gaussian"]
    case = replace(case, filter=replace(case.filter, n_particles=5000))
    ratio = _pooled(case, tmp_path).ratio
    assert 0.9 <= ratio <= 1.25, f"RMSE / PCRB = {ratio:.3f}"


def test_that_the_efficient_draws_have_the_bounds_spread(tmp_path: Path) -> None:
    """The draws of an estimator that attains the bound (score's spread of RMSE / PCRB over
    one run) have, at each ping, the bound's mean square position error; and score_run turns
    them into a 5-95 % range of one run's RMSE / PCRB around 1."""
    from beaconnav.localize.score import run_bound, score_run

    case = _worlds()[DEMO_WORLD]
    run = simulate(case.deployment, case.world, replace(case.config, seed=1))
    truth = _truth(run, tmp_path, "truth.jsonl")
    bound = run_bound(truth, case.deployment, prior_sigma=(0.0, 0.0, 0.0), draws=2000, seed=5)
    mean_square = bound.efficient_squared_m2.mean(axis=0)
    expected = bound.bound_m**2
    # Pooled over the run, and at the worst moment (the end of the longest unheard stretch).
    assert float(mean_square.mean()) == pytest.approx(float(expected.mean()), rel=0.05)
    worst = int(np.argmax(expected))
    assert float(mean_square[worst]) == pytest.approx(float(expected[worst]), rel=0.1)
    # A run's estimates on the ping times: its error is the efficient one of draw 0.
    truth_xy = truth.at(bound.times_s)
    estimates = np.column_stack(
        (bound.times_s, truth_xy[:, 0] + np.sqrt(bound.efficient_squared_m2[0]), truth_xy[:, 1])
    )
    score = score_run(truth, estimates, bound)
    assert score.efficient_ratio is not None
    low, median, high = score.efficient_ratio
    assert low < 1.0 < high and abs(median - 1.0) < 0.1
    assert score.error_over_pcrb is not None and low / 2 < score.error_over_pcrb < 2 * high
    assert any("pings that gave no range" in note for note in score.bound_leaves_out)
    assert not any("walls" in note for note in score.bound_leaves_out)  # no --map given


def test_that_score_says_how_far_the_walls_are_in_bound_sigmas(tmp_path: Path) -> None:
    """The map's walls only inform a filter where the posterior reaches them: score says how
    close (in the bound's sigmas) the nearest wall comes along the run."""
    from beaconnav.localize.maps import FloorPlanMap
    from beaconnav.localize.score import _wall_sigmas, bound_leaves_out, run_bound
    from beaconnav.maps.mapio import load_map

    poses = np.array([[0.0, 0.0, 0.0, 0.0], [1.0, 1.0, 0.0, 0.0], [2.0, 1.0, 0.4, 0.0]])
    straight = Truth(poses, [])
    bounds = np.tile(np.diag([0.01, 0.0, 0.0]), (3, 1, 1))  # 0.1 m everywhere
    wall = np.array([[0.0, 0.5, 1.0, 0.5]])  # 0.5 m from the first two poses, 0.1 m from the last
    sigmas, t_s = _wall_sigmas(straight, np.array([0.0, 1.0, 2.0]), bounds, wall) or (0.0, 0.0)
    assert (sigmas, t_s) == (pytest.approx(1.0), 2.0)

    case = _worlds()[DEMO_WORLD]
    run = simulate(case.deployment, case.world, replace(case.config, seed=1))
    truth = _truth(run, tmp_path, "truth.jsonl")
    area = FloorPlanMap(load_map(DEMO_MAP))
    bound = run_bound(truth, case.deployment, area, prior_sigma=(0.0, 0.0, 0.0))
    assert bound.wall_sigmas is not None and bound.wall_sigmas[0] > 3.0
    assert any("no wall comes closer than" in note for note in bound_leaves_out(bound))
