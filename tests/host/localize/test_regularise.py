"""Regularised resampling after a collapse (LocalizerConfig.regularise_below_ess): when, what it
keeps (the weighted mean and covariance) and what it gives back (a pose of its own to every
copy), and that a two-mode or a lost belief is left alone."""

from __future__ import annotations

import math

import numpy as np
import pytest
from localize_helpers import ring_deployment

from beaconnav.localize.coverage import BeaconTable
from beaconnav.localize.filter import LocalizerConfig, ParticleFilter
from beaconnav.localize.maps import BoxMap
from beaconnav.localize.sensor import RangeNoise

AREA = BoxMap(-2.0, -2.0, 12.0, 12.0)
CORNERS = [(0.0, 0.0), (10.0, 0.0), (10.0, 10.0), (0.0, 10.0)]
START = (5.0, 4.0, 0.5)
SPREAD = np.diag([0.04**2, 0.02**2, math.radians(2.0) ** 2])


def _filter(seed: int = 3, **config: object) -> ParticleFilter:
    deployment = ring_deployment(CORNERS, centre=(5.0, 5.0), coverage="disc", max_range_m=20.0)
    settings = LocalizerConfig(
        n_particles=4000,
        ranges=RangeNoise(sigma0_m=0.01, sigma_per_m=0.0, z_max_m=30.0),
        **config,  # type: ignore[arg-type]
    )
    pf = ParticleFilter(
        BeaconTable.from_deployment(deployment), AREA, settings, np.random.default_rng(seed)
    )
    pf.init_gaussian(START, SPREAD)
    return pf


def _collapse(pf: ParticleFilter, survivors: int) -> None:
    """Weights as after a very informative range: ``survivors`` particles (chosen by the
    filter's own generator) share all the weight."""
    keep = pf.rng.choice(pf.n, survivors, replace=False)
    pf.log_w = np.full(pf.n, -1e3)
    pf.log_w[keep] = pf.rng.normal(0.0, 0.3, survivors)


def _weighted(pf: ParticleFilter) -> tuple[np.ndarray, np.ndarray]:
    w = pf.weights()
    mean = pf.state @ w
    deviations = pf.state - mean[:, None]
    return mean, (deviations * w) @ deviations.T


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_a_collapsed_set_gets_distinct_poses_with_its_mean_and_covariance(seed: int) -> None:
    pf = _filter(seed)
    _collapse(pf, 60)
    mean, covariance = _weighted(pf)
    estimate = pf.finish_update(1.0)
    assert estimate.ess < 0.2 * 4000
    assert pf.resample_count == 1
    # Every copy has a pose of its own (plain resampling leaves 60 distinct ones).
    assert len(np.unique(pf.state[2])) == pf.n
    after_mean = pf.state.mean(axis=1)
    after = np.cov(pf.state)
    sd = np.sqrt(np.diag(covariance))
    # The mean within what 60 survivors' spread allows, the covariance within 25 %.
    np.testing.assert_array_less(np.abs(after_mean - mean), 0.5 * sd)
    np.testing.assert_allclose(np.sqrt(np.diag(after)), sd, rtol=0.25)


def test_without_a_collapse_or_with_it_off_resampling_keeps_exact_copies() -> None:
    mild = _filter(4)
    mild.log_w = mild.rng.normal(0.0, 1.0, mild.n)  # ESS ~ 20-50 % of the set: resampled
    assert 0.2 * 4000 <= mild.finish_update(1.0).ess < 0.5 * 4000
    assert mild.resample_count == 1
    assert len(np.unique(mild.state[2])) < 0.8 * mild.n
    off = _filter(5, regularise_below_ess=0.0)
    _collapse(off, 60)
    off.finish_update(1.0)
    assert len(np.unique(off.state[2])) == 60


def test_a_two_mode_belief_is_not_blurred_into_one() -> None:
    pf = _filter(6)
    # Half the set 1 m away along x, weight spread over 100 particles in each part.
    pf.state[0, : pf.n // 2] += 1.0
    keep = np.concatenate((np.arange(100), pf.n // 2 + np.arange(100)))
    pf.log_w = np.full(pf.n, -1e3)
    pf.log_w[keep] = 0.0
    estimate = pf.finish_update(1.0)
    assert estimate.multimodal
    assert len(np.unique(pf.state[2])) == 200
    # No particle left between the modes.
    assert not np.any((pf.state[0] > START[0] + 0.3) & (pf.state[0] < START[0] + 0.7))


def test_a_lost_belief_is_resampled_plainly() -> None:
    # Ranges the belief could not explain, from two beacons, in the recent updates: its
    # covariance is no kernel for where the robot is, so the copies stay copies.
    pf = _filter(7)
    for beacons in ({0}, {1}, {0}):
        pf._consistency.append((True, frozenset(beacons)))
    assert pf.lost()
    _collapse(pf, 60)
    pf.finish_update(1.0)
    assert pf.resample_count == 1
    assert len(np.unique(pf.state[2])) == 60
