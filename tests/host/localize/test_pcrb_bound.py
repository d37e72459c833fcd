"""The PCRB that score reports is a bound: it uses the noise and the pings a run was made with,
and a filter whose model matches the data does not beat it (RMSE / PCRB >= 0.9 pooled)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from localize_helpers import ring_deployment_8, world_run

from beaconnav.localize.filter import LocalizerConfig
from beaconnav.localize.runner import Localizer
from beaconnav.localize.score import bound_for_truth, parse_truth, read_json_lines
from beaconnav.localize.sensor import RangeNoise
from beaconnav.motion import OdometryNoise
from beaconnav.sim import SimRangeNoise, WorldRun

ODOMETRY = OdometryNoise(alpha1=0.01, alpha2=0.001, alpha3=0.01, alpha4=0.001)
SIGMA_M = 0.02
ROUTE = [(1.0, 1.0), (3.0, 1.0), (3.0, 3.0), (1.0, 3.0), (1.0, 1.0)]
PRIOR = np.diag([0.05**2, 0.05**2, math.radians(5.0) ** 2])


def _truth(run: WorldRun, tmp_path: Path, name: str) -> object:
    path = tmp_path / name
    path.write_text(run.truth_text())
    return parse_truth(read_json_lines(path, "truth", ("t", "x", "y", "theta_deg")))


def test_that_a_matched_filter_does_not_beat_the_bound(tmp_path: Path) -> None:
    deployment = ring_deployment_8()
    squared_error = 0.0
    squared_bound = 0.0
    for seed in range(4):
        run = world_run(
            deployment, ROUTE, seed=seed, odometry=ODOMETRY, ranges=SimRangeNoise(SIGMA_M)
        )
        times, bound = bound_for_truth(_truth(run, tmp_path, f"t{seed}.jsonl"), deployment)  # type: ignore[arg-type]
        # The filter's model is the data's: Gaussian ranges of the same sigma, the same
        # odometry alphas, a prior drawn as the bound assumes (true start + N(0, PRIOR)).
        config = LocalizerConfig(
            n_particles=1000,
            ranges=RangeNoise(SIGMA_M, 0.0, w_hit=1.0, w_nlos=0.0, w_rand=1e-6, z_max_m=10.0),
            odometry=ODOMETRY,
            alpha_fast=0.0,
        )
        start = run.poses_at([0.0])[0] + np.random.default_rng(100 + seed).multivariate_normal(
            np.zeros(3), PRIOR
        )
        localizer = Localizer(
            deployment,
            config=config,
            seed=seed,
            initial_pose=(start[0], start[1], start[2]),
            initial_covariance=PRIOR,
        )
        for event in run.events():
            estimate = localizer.feed(event)
            if estimate is None:
                continue
            true = run.poses_at([estimate.t_s])[0]
            squared_error += (estimate.x_m - true[0]) ** 2 + (estimate.y_m - true[1]) ** 2
            squared_bound += float(np.interp(estimate.t_s, times, bound)) ** 2
    assert math.sqrt(squared_error / squared_bound) >= 0.9


def test_that_the_bound_counts_only_the_beacons_pinged_and_the_recorded_noise(
    tmp_path: Path,
) -> None:
    deployment = ring_deployment_8()
    run = world_run(deployment, ROUTE, seed=1, odometry=ODOMETRY, ranges=SimRangeNoise(SIGMA_M))
    truth = _truth(run, tmp_path, "truth.jsonl")
    _t, recorded = bound_for_truth(truth, deployment)  # type: ignore[arg-type]
    _t, half_sigma = bound_for_truth(truth, deployment, sigma0_m=SIGMA_M / 2)  # type: ignore[arg-type]
    assert float(np.mean(half_sigma)) < 0.8 * float(np.mean(recorded))
    _t, all_eight = bound_for_truth(truth, deployment, schedule=(1, 2, 3, 4, 5, 6, 7, 8))  # type: ignore[arg-type]
    _t, two = bound_for_truth(truth, deployment, schedule=(1, 2))  # type: ignore[arg-type]
    assert float(np.mean(two)) > 1.2 * float(np.mean(all_eight))
    # The recorded pings are the default schedule's (all eight, one per 50 ms slot).
    assert abs(float(np.mean(all_eight)) - float(np.mean(recorded))) < 0.05 * float(
        np.mean(recorded)
    )
