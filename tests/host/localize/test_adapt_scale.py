"""The uncalibrated filter widens its range noise by the scale error that the innovations
show (LocalizerConfig.adapt_scale_*), and never on data that the configured noise explains."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from localize_helpers import ring_deployment_8, world_run

from beaconnav.deployment import RangeCalibration
from beaconnav.ingest.events import Event
from beaconnav.localize.calibration import distort_ranges
from beaconnav.localize.filter import LocalizerConfig
from beaconnav.localize.runner import Localizer
from beaconnav.localize.sensor import RangeNoise
from beaconnav.motion import OdometryNoise
from beaconnav.sim import SimRangeNoise, WorldRun

ODOMETRY = OdometryNoise(alpha1=0.005, alpha2=0.0005, alpha3=0.0004, alpha4=0.0005)
#: What the user says (a 1 cm sensor, no scale term), as bench_baselines tells its worlds.
TOLD = RangeNoise(sigma0_m=0.01, sigma_per_m=0.0, z_max_m=10.0)
LOOP = [(3.0, 1.0), (3.0, 3.0), (1.0, 3.0), (1.0, 1.0)]


def _run(seed: int, ranges: SimRangeNoise | None = None) -> WorldRun:
    return world_run(
        ring_deployment_8(),
        [(1.0, 1.0)] + LOOP * 2,
        seed=seed,
        odometry=ODOMETRY,
        ranges=SimRangeNoise(sigma0_m=0.01) if ranges is None else ranges,
    )


def _track(
    run: WorldRun, events: list[Event], adapt: bool, filter_seed: int = 0
) -> tuple[float, list[float]]:
    """RMSE (m) of the uncalibrated filter's estimates, and its adapted scale per update."""
    config = LocalizerConfig(
        n_particles=1000, ranges=TOLD, odometry=ODOMETRY, odometry_slip_probability=0.0
    )
    if not adapt:
        config = replace(config, adapt_scale_sigmas=0.0)
    start = run.poses_at([0.0])[0]
    localizer = Localizer(
        ring_deployment_8(),
        config=config,
        seed=filter_seed,
        initial_pose=(start[0], start[1], start[2]),
    )
    errors, scales = [], []
    for event in events:
        estimate = localizer.feed(event)
        if estimate is not None:
            true = run.poses_at([estimate.t_s])[0]
            errors.append(math.hypot(estimate.x_m - true[0], estimate.y_m - true[1]))
            scales.append(localizer.filter.adapted_scale_sigma)
    return float(np.sqrt(np.mean(np.square(errors)))), scales


def test_that_ranges_five_percent_long_widen_the_noise_and_the_filter_tracks_twice_as_close() -> (
    None
):
    # Told sigma 1 cm, the ranges are 5-20 cm long (5 % of 1-4 m): with that sigma the set
    # collapses on every update onto whichever pose splits the bias between the beacons it
    # heard last. One run's RMSE moves with the particles' own draws (adapted / plain:
    # 41 / 168, 55 / 104, 36 / 102 mm on filter seeds 0-2), so they are pooled.
    run = _run(seed=1)
    events = list(distort_ranges(run.events(), RangeCalibration(1.05, {})))
    adapted, plain = [], []
    for filter_seed in (0, 1, 2):
        adapted_rmse, scales = _track(run, events, adapt=True, filter_seed=filter_seed)
        plain_rmse, plain_scales = _track(run, events, adapt=False, filter_seed=filter_seed)
        adapted.append(adapted_rmse)
        plain.append(plain_rmse)
        assert not any(plain_scales)
        # Taken up within the first second and kept: the robust RMS of ranges 5 % long.
        late = scales[len(scales) // 4 :]
        assert min(late) > 0.0
        assert 0.05 < float(np.median(late)) < 0.1
    assert math.hypot(*adapted) < math.hypot(*plain) / 2.0


@pytest.mark.parametrize(
    "ranges",
    [
        SimRangeNoise(sigma0_m=0.01),
        SimRangeNoise(sigma0_m=0.01, outlier_prob=0.05, nlos_prob=0.1, nlos_mean_m=0.3),
    ],
    ids=["clean", "outliers and NLOS echoes"],
)
def test_that_ranges_the_configured_noise_explains_never_widen_it(ranges: SimRangeNoise) -> None:
    run = _run(seed=0, ranges=ranges)
    adapted_rmse, scales = _track(run, run.events(), adapt=True)
    plain_rmse, _scales = _track(run, run.events(), adapt=False)
    assert not any(scales)
    assert adapted_rmse == plain_rmse
