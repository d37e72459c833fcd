"""The motion model's heavy tail (LocalizerConfig.odometry_slip_probability): which particles
slip, by how much and in which direction, and that it lets the ranges undo an odometry failure
that the Gaussian model alone cannot."""

from __future__ import annotations

import math

import numpy as np
import pytest
from localize_helpers import ring_deployment

from beaconnav.localize.coverage import BeaconTable
from beaconnav.localize.filter import DEFAULT_SLIP_PROBABILITY, LocalizerConfig, ParticleFilter
from beaconnav.localize.maps import BoxMap
from beaconnav.localize.motion import OdometryNoise
from beaconnav.localize.sensor import RangeNoise

AREA = BoxMap(-2.0, -2.0, 12.0, 12.0)
CORNERS = [(0.0, 0.0), (10.0, 0.0), (10.0, 10.0), (0.0, 10.0)]


def _filter(
    particles: int, odometry: OdometryNoise, seed: int = 5, **config: object
) -> ParticleFilter:
    deployment = ring_deployment(CORNERS, centre=(5.0, 5.0), coverage="disc", max_range_m=20.0)
    settings = LocalizerConfig(
        n_particles=particles,
        ranges=RangeNoise(sigma0_m=0.3, sigma_per_m=0.0, z_max_m=30.0),
        odometry=odometry,
        **config,  # type: ignore[arg-type]
    )
    return ParticleFilter(
        BeaconTable.from_deployment(deployment), AREA, settings, np.random.default_rng(seed)
    )


EXACT = OdometryNoise(alpha1=0.0, alpha2=0.0, alpha3=0.0, alpha4=0.0)


def test_that_a_share_of_the_particles_slips_along_the_direction_of_travel() -> None:
    pf = _filter(40_000, EXACT, odometry_slip_probability=0.05, odometry_slip_sigma=0.5)
    heading = math.radians(30.0)
    pf.init_poses(np.tile([5.0, 5.0, heading], (pf.n, 1)))
    pf.predict((2.0, 0.0, 0.0))  # 2 m straight ahead, exact odometry apart from the slip
    along = (pf.state[0] - 5.0) * math.cos(heading) + (pf.state[1] - 5.0) * math.sin(heading)
    across = -(pf.state[0] - 5.0) * math.sin(heading) + (pf.state[1] - 5.0) * math.cos(heading)
    slipped = np.abs(along - 2.0) > 1e-5  # (the motion model's trig is single precision)
    # Binomial(40000, 0.05) is 2000 +- 44; a particle drawn twice slips once.
    assert 1800 < slipped.sum() < 2150
    assert np.abs(across).max() < 1e-5  # only the translation slips, not sideways
    assert np.all(pf.state[2] == pytest.approx(heading))
    # N(0, (0.5 x 2 m)^2) along the direction of travel.
    assert (along[slipped] - 2.0).std() == pytest.approx(1.0, rel=0.08)
    assert abs((along[slipped] - 2.0).mean()) < 0.1


def test_that_turning_in_place_or_a_zero_probability_never_slips() -> None:
    pf = _filter(5_000, EXACT, odometry_slip_probability=0.05)
    pf.init_poses(np.tile([5.0, 5.0, 0.0], (pf.n, 1)))
    pf.predict((0.0, 0.0, 1.0))
    assert np.all(pf.state[0] == 5.0) and np.all(pf.state[1] == 5.0)
    # Off, the prediction is the Gaussian model's, draw for draw.
    rng_state = np.random.default_rng(9).bit_generator.state
    off = _filter(5_000, OdometryNoise(), odometry_slip_probability=0.0)
    off.rng.bit_generator.state = rng_state
    on = _filter(5_000, OdometryNoise(), odometry_slip_probability=0.05)
    on.rng.bit_generator.state = rng_state
    start = np.tile([5.0, 5.0, 0.0], (5_000, 1))
    off.init_poses(start)
    on.init_poses(start)
    from beaconnav.localize.motion import sample_motion

    expected = off.state.copy()
    sample_motion(expected, (1.0, 0.0, 0.1), off.config.odometry, np.random.default_rng(3))
    off.rng = np.random.default_rng(3)
    on.rng = np.random.default_rng(3)
    off.predict((1.0, 0.0, 0.1))
    on.predict((1.0, 0.0, 0.1))
    assert np.array_equal(off.state, expected)
    assert not np.array_equal(on.state, expected)


def _error_after_a_slip(slip_probability: float) -> list[float]:
    """A robot stops while its odometry reports 1.5 m more (a wheel slipping), then stands
    still ranging to 4 beacons (sigma 0.3 m, 2 updates a second): the error per update."""
    odometry = OdometryNoise(alpha1=0.02, alpha2=0.001, alpha3=0.002, alpha4=0.001)
    pf = _filter(5_000, odometry, odometry_slip_probability=slip_probability)
    truth = [2.0, 5.0]
    pf.init_gaussian((truth[0], truth[1], 0.0), np.diag([0.05**2, 0.05**2, 0.001]))
    noise = np.random.default_rng(17)

    def ranges() -> None:
        for index in range(len(pf.beacons)):
            true_m = math.hypot(truth[0] - pf.beacons.x_m[index], truth[1] - pf.beacons.y_m[index])
            pf.update_range(index, true_m + 0.3 * float(noise.standard_normal()))

    for _ in range(20):  # drive 2 m along x, tracking well
        truth[0] += 0.1
        pf.predict((0.1, 0.0, 0.0))
        ranges()
        pf.finish_update(0.0)
    errors = []
    for step in range(20):
        truth[0] += 0.0  # standing still ...
        pf.predict((0.5 if step < 3 else 0.0, 0.0, 0.0))  # ... while odometry says 1.5 m
        ranges()
        estimate = pf.finish_update(0.0)
        errors.append(math.hypot(estimate.x_m - truth[0], estimate.y_m - truth[1]))
    return errors


def test_that_with_slips_the_ranges_undo_an_odometry_failure_within_seconds() -> None:
    gaussian = _error_after_a_slip(0.0)
    robust = _error_after_a_slip(0.05)
    # Both start (almost) as far off as the odometry went wrong...
    assert gaussian[0] > 0.5 and robust[0] > 0.5
    # ... but only with slipped particles in the set do the ranges bring it back (within
    # 17 updates = 8.5 s); the Gaussian model's cloud (a few cm wide) is stuck where it went.
    assert max(robust[-3:]) < 0.3
    assert min(gaussian[-3:]) > 2.0 * max(robust[-3:])


def test_that_slips_are_on_by_default_only_when_the_filter_calibrates() -> None:
    assert LocalizerConfig().slip_probability == 0.0
    assert LocalizerConfig(calibrate=True).slip_probability == DEFAULT_SLIP_PROBABILITY > 0.0
    assert LocalizerConfig(odometry_slip_probability=0.02).slip_probability == 0.02
    assert LocalizerConfig(calibrate=True, odometry_slip_probability=0.0).slip_probability == 0.0
    with pytest.raises(ValueError, match="odometry_slip_probability"):
        LocalizerConfig(odometry_slip_probability=1.5)
