"""Where fresh particles come from: the annuli around the beacons heard recently.

Augmented MCL (Thrun et al., *Probabilistic Robotics*, table 8.3) replaces part of the set
when the short-term average likelihood drops below the long-term one. Drawing those particles
uniformly over the map wastes nearly all of them on a large map, and a uniform draw that
happens to land while tracking is good drags the estimate away. Here they are drawn where the
recent ranges put the robot:

1. candidates on the annulus of one recent range (a beacon, radius = the horizontal range,
   width = its sigma), each beacon's annulus in turn;
2. each candidate weighted by how well it explains *all* recent ranges (the Gaussian part of
   the range model with sigma widened by how far the robot may have moved since the range
   was taken, taken relative to the peak of the range's own Gaussian so that an old, widened
   range counts for less than a fresh one, plus a floor so one bad range cannot veto a
   candidate), and by the map's free space;
3. ``count`` of them resampled by weight, any heading.

With three or more consistent ranges the weight concentrates where the annuli cross (the
lateration solutions, both of a mirror pair); with one or two it spreads along the arcs, which
is exactly what those ranges know. Only with no recent range at all does it fall back to
uniform free space.

Given the current set (``incumbent``, a weighted sample of its positions), a candidate is
kept only if it explains the ranges being judged (the runner's: every range of the updates
that the filter's lost test looked at, not only the latest per beacon) clearly better than
the set does: its score (the same robust sum) above the sample's median score by ``margin``
(by default one range's worth, log(1 / floor): a candidate must explain at least one more
fresh range than the set). While the set tracks, a burst of outliers leaves it explaining
every good range, and a place where the outliers' annuli happen to meet (with one good
range's, say) must explain more of the judged ranges than the good ones the set explains:
the burst has to outnumber the good ranges of the same updates. Judged on the latest range
per beacon, a beacon's good range followed by its outlier counted as the outlier alone, and
3 outliers crossing near one good range 1.8 m off outvoted the set (bench/results/
localize.md, world seed 104). After a kidnap the set explains none of the new ranges and the
candidates near the truth all of them. With no candidate left the draw is empty.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from beaconnav._types import FloatArray
from beaconnav.localize.coverage import BeaconTable
from beaconnav.localize.maps import FreeSpaceSampler
from beaconnav.localize.resample import systematic


@dataclass(frozen=True)
class RecentRange:
    index: int
    range_m: float
    sigma_m: float
    t_s: float


def consistency_scores(
    points: FloatArray,
    recent: Sequence[RecentRange],
    now_s: float,
    beacons: BeaconTable,
    height_m: FloatArray | None = None,
    motion_m_per_s: float = 0.5,
    floor: float = 1e-3,
) -> FloatArray:
    """How well each of ``points`` (``(m, 2)``) explains all ``recent`` ranges: the sum over
    them of log(exp(-z^2 / 2) sigma / sigma_w + floor), z the range's residual in sigma_w,
    its sigma widened by the motion possible since it was taken (the robust likelihood
    relative to the peak of the range's own Gaussian). 0 per fresh range explained,
    log(sigma / sigma_w) per older one (it says less: its annulus is wider, and a random
    outlier falls in it more often), about log(floor) per range not explained."""
    log_weight = np.zeros(len(points))
    for r in recent:
        height = 0.0 if height_m is None else float(height_m[r.index])
        sigma = math.hypot(r.sigma_m, motion_m_per_s * max(now_s - r.t_s, 0.0))
        dx = points[:, 0] - beacons.x_m[r.index]
        dy = points[:, 1] - beacons.y_m[r.index]
        z = (r.range_m - np.sqrt(dx * dx + dy * dy + height * height)) / sigma
        # The Gaussian's density relative to its peak at the range's own sigma: a range
        # widened by its age says less about where the robot is now, and counts for less.
        log_weight += np.log(np.exp(-0.5 * z * z) * (r.sigma_m / sigma) + floor)
    return log_weight


def annulus_poses(
    recent: Sequence[RecentRange],
    now_s: float,
    beacons: BeaconTable,
    free_space: FreeSpaceSampler,
    count: int,
    rng: np.random.Generator,
    height_m: FloatArray | None = None,
    motion_m_per_s: float = 0.5,
    candidates_per_particle: int = 4,
    floor: float = 1e-3,
    incumbent: FloatArray | None = None,
    judged: Sequence[RecentRange] | None = None,
    margin: float | None = None,
) -> FloatArray:
    """``(count, 3)`` poses drawn from the annuli of ``recent`` ranges (see module doc);
    ``(0, 3)`` when ``incumbent`` (``(k, 2)`` positions of the current set, drawn by weight)
    explains the ``judged`` ranges (default: ``recent``) as well as any candidate."""
    if not recent:
        xy = free_space.sample(count, rng)
        return np.column_stack((xy, rng.uniform(-math.pi, math.pi, count)))
    total = max(candidates_per_particle * count, 2000)
    centres = np.array([[beacons.x_m[r.index], beacons.y_m[r.index]] for r in recent])
    heights = np.array(
        [0.0 if height_m is None else float(height_m[r.index]) for r in recent], dtype=np.float64
    )
    measured = np.array([r.range_m for r in recent])
    horizontal = np.sqrt(np.maximum(measured * measured - heights * heights, 0.0))
    age = np.maximum(now_s - np.array([r.t_s for r in recent]), 0.0)
    sigma = np.hypot(np.array([r.sigma_m for r in recent]), motion_m_per_s * age)
    which = rng.integers(0, len(recent), total)
    radius = np.abs(horizontal[which] + sigma[which] * rng.standard_normal(total))
    bearing = rng.uniform(-math.pi, math.pi, total)
    points = centres[which] + radius[:, None] * np.column_stack((np.cos(bearing), np.sin(bearing)))
    log_weight = consistency_scores(points, recent, now_s, beacons, height_m, motion_m_per_s, floor)
    free = free_space.area.is_free(points)
    if not free.any():
        if incumbent is not None:
            return np.zeros((0, 3))
        xy = free_space.sample(count, rng)
        return np.column_stack((xy, rng.uniform(-math.pi, math.pi, count)))
    log_weight[~free] = -np.inf
    if incumbent is not None and len(incumbent):
        basis = recent if judged is None else judged
        held = consistency_scores(incumbent, basis, now_s, beacons, height_m, motion_m_per_s, floor)
        needed = float(np.median(held)) + (math.log(1.0 / floor) if margin is None else margin)
        if judged is not None:
            scores = consistency_scores(
                points, basis, now_s, beacons, height_m, motion_m_per_s, floor
            )
        else:
            scores = log_weight
        log_weight[scores <= needed] = -np.inf
        if not np.isfinite(log_weight).any():
            return np.zeros((0, 3))
    weights = np.exp(log_weight - np.max(log_weight))
    weights /= weights.sum()
    chosen = points[systematic(weights, count, rng)]
    # A little spread so copies of one candidate do not stay identical.
    chosen += rng.normal(0.0, 0.25 * float(np.min(sigma)), chosen.shape)
    return np.column_stack((chosen, rng.uniform(-math.pi, math.pi, count)))
