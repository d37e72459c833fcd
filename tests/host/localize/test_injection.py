"""Injection's proposal: annulus candidates, and when the current set needs none."""

from __future__ import annotations

import math

import numpy as np
import pytest
from localize_helpers import ring_deployment_8

from beaconnav.localize.coverage import BeaconTable
from beaconnav.localize.injection import RecentRange, annulus_poses, consistency_scores
from beaconnav.localize.maps import BoxMap, FreeSpaceSampler

TRUTH = (1.4, 2.3)
NOW_S = 1.0
BEACONS = BeaconTable.from_deployment(ring_deployment_8())
FREE = FreeSpaceSampler(BoxMap(0.0, 0.0, 4.0, 4.0))


def _ranges(
    outliers: dict[int, float], where: dict[int, tuple[float, float]] | None = None
) -> list[RecentRange]:
    """One range from each of the 8 beacons, 50 ms apart up to now, exact from the truth
    (or from ``where[index]``) but for ``outliers`` (beacon index -> error in m)."""
    ranges = []
    for index in range(8):
        x_m, y_m = (where or {}).get(index, TRUTH)
        true_m = math.hypot(x_m - BEACONS.x_m[index], y_m - BEACONS.y_m[index])
        t_s = NOW_S - 0.05 * (7 - index)
        ranges.append(RecentRange(index, true_m + outliers.get(index, 0.0), 0.01, t_s))
    return ranges


def _set_at(x_m: float, y_m: float, seed: int) -> np.ndarray:
    return np.random.default_rng(seed).normal((x_m, y_m), 0.01, (256, 2))


def test_that_without_the_current_set_the_annuli_crossing_is_where_particles_go() -> None:
    poses = annulus_poses(_ranges({}), NOW_S, BEACONS, FREE, 500, np.random.default_rng(1))
    assert poses.shape == (500, 3)
    off = np.hypot(poses[:, 0] - TRUTH[0], poses[:, 1] - TRUTH[1])
    assert np.median(off) < 0.05


def test_that_a_set_explaining_every_good_range_gets_no_particles_from_outliers() -> None:
    # 3 of the 8 ranges 0.9-1.4 m wrong: the set on the truth explains the other 5, and no
    # candidate explains more, so nothing is drawn (the set is not lost).
    ranges = _ranges({1: 1.2, 4: -0.9, 6: 1.4})
    rng = np.random.default_rng(2)
    held = _set_at(*TRUTH, seed=3)
    assert annulus_poses(ranges, NOW_S, BEACONS, FREE, 500, rng, incumbent=held).shape == (0, 3)


def test_that_a_set_far_from_the_ranges_gets_particles_where_they_agree() -> None:
    # The set 2 m away (a kidnap) explains none of the ranges: candidates near the truth
    # explain all of them and are drawn.
    rng = np.random.default_rng(4)
    held = _set_at(TRUTH[0] + 2.0, TRUTH[1], seed=5)
    poses = annulus_poses(_ranges({}), NOW_S, BEACONS, FREE, 500, rng, incumbent=held)
    assert poses.shape == (500, 3)
    off = np.hypot(poses[:, 0] - TRUTH[0], poses[:, 1] - TRUTH[1])
    assert np.median(off) < 0.05


def test_that_only_the_judged_ranges_decide_whether_to_draw() -> None:
    # The first 4 ranges were taken before a kidnap, where the set still is (odometry
    # carried it on from there), the last 4 after it; all 8 draw annuli. Judged on the first
    # 4, which the set explains, nothing is drawn; judged on the 4 since (as the runner
    # does after a kidnap: the updates the lost test saw), the candidates at the truth win.
    before = (TRUTH[0] + 2.0, TRUTH[1])
    ranges = _ranges({}, where={index: before for index in range(4)})
    held = _set_at(*before, seed=6)
    rng = np.random.default_rng(7)
    kept = annulus_poses(ranges, NOW_S, BEACONS, FREE, 500, rng, incumbent=held, judged=ranges[:4])
    assert kept.shape == (0, 3)
    poses = annulus_poses(ranges, NOW_S, BEACONS, FREE, 500, rng, incumbent=held, judged=ranges[4:])
    assert len(poses) == 500
    off = np.hypot(poses[:, 0] - TRUTH[0], poses[:, 1] - TRUTH[1])
    assert np.median(off) < 0.1


def test_that_a_range_widened_by_its_age_counts_for_less_than_a_fresh_one() -> None:
    # Explained exactly, a fresh range scores 0 and one taken 0.3 s ago (sigma 1 cm widened
    # by 0.5 m/s x 0.3 s to 15 cm) log(1 / 15): its annulus is 15x wider, so an outlier
    # lands in it 15x as often. Unexplained, both score about log(floor).
    fresh = RecentRange(0, 2.0, 0.01, NOW_S)
    old = RecentRange(1, 2.0, 0.01, NOW_S - 0.3)
    scores = []
    for heard in (fresh, old):
        # A point on the range's circle (its beacon 2 m away, straight up).
        on_circle = np.array([[BEACONS.x_m[heard.index], BEACONS.y_m[heard.index] + 2.0]])
        scores.append(float(consistency_scores(on_circle, [heard], NOW_S, BEACONS)[0]))
    widened = math.hypot(0.01, 0.5 * 0.3)
    assert scores[0] == pytest.approx(math.log(1.0 + 1e-3))
    assert scores[1] == pytest.approx(math.log(0.01 / widened + 1e-3))
    far = np.array([[BEACONS.x_m[0], BEACONS.y_m[0]]])  # the beacon: 2 m off its circle
    assert float(consistency_scores(far, [fresh], NOW_S, BEACONS)[0]) == pytest.approx(
        math.log(1e-3)
    )
