"""``--min-spacing-m``: which mounting points may not both hold a beacon.

Beacons stacked a few centimetres apart add no geometry (three at one corner facing the same
way make a sample "well-heard" while every range comes from one point), and on pixel maps
neighbouring lattice corners are 5 cm apart. Every solver (the paper's five, ``best``,
``exact``, the route search and the blind-stretch MILP) takes the same conflict matrix:
``conflict[p, q]`` is True when mounting points ``p`` and ``q`` are closer than the spacing
or are the same point (the diagonal: at most one beacon per mounting point).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from beaconnav._types import BoolArray, FloatArray, IntArray


def spacing_conflicts(location_xy: FloatArray, min_spacing_m: float) -> BoolArray:
    """``conflict[p, q]``: points ``p`` and ``q`` are closer than ``min_spacing_m`` (or the
    same point). Dense (L, L); pairs come from a k-d tree, not an L x L distance matrix."""
    from scipy.spatial import cKDTree

    points = np.asarray(location_xy, dtype=np.float64).reshape(-1, 2)
    n = points.shape[0]
    conflict = np.eye(n, dtype=np.bool_)
    if n > 1 and min_spacing_m > 0:
        # query_pairs includes distances == r; "closer than" excludes them.
        pairs = cKDTree(points).query_pairs(float(min_spacing_m), output_type="ndarray")
        if pairs.size:
            gap = np.hypot(*(points[pairs[:, 0]] - points[pairs[:, 1]]).T)
            pairs = pairs[gap < min_spacing_m]
            conflict[pairs[:, 0], pairs[:, 1]] = True
            conflict[pairs[:, 1], pairs[:, 0]] = True
    return conflict


def same_point_conflicts(location: IntArray) -> BoolArray:
    """The conflict matrix of "one beacon per mounting point" alone."""
    n_locations = int(np.max(location)) + 1 if np.size(location) else 0
    return np.eye(n_locations, dtype=np.bool_)


def blocked_poses(location: IntArray, conflict: BoolArray, chosen: Sequence[int]) -> BoolArray:
    """(k,) poses that may not join ``chosen``: at a point conflicting with a chosen one."""
    if len(chosen) == 0:
        return np.zeros(location.shape[0], dtype=np.bool_)
    used = location[np.asarray(chosen, dtype=np.int64)]
    near: BoolArray = np.asarray(conflict[used].any(axis=0), dtype=np.bool_)
    return np.asarray(near[location], dtype=np.bool_)


def packing(location: IntArray, conflict: BoolArray, enough: int | None = None) -> int:
    """How many beacons fit on the candidates' mounting points at the spacing, by the
    min-degree greedy packing (a lower bound on the most that fit), stopping at ``enough``."""
    points = np.unique(np.asarray(location, dtype=np.int64))
    sub = conflict[np.ix_(points, points)]
    alive = np.ones(points.size, dtype=np.bool_)
    degree = sub.sum(axis=1).astype(np.int64)
    placed = 0
    while alive.any() and (enough is None or placed < enough):
        pick = int(np.argmin(np.where(alive, degree, np.iinfo(np.int64).max)))
        placed += 1
        gone = alive & sub[pick]
        alive &= ~gone
        degree -= sub[:, gone].sum(axis=1)
    return placed


def violations(location: IntArray, conflict: BoolArray, chosen: Sequence[int]) -> int:
    """Pairs of chosen poses whose mounting points conflict (0 for a valid placement)."""
    used = location[np.asarray(list(chosen), dtype=np.int64)]
    sub = conflict[np.ix_(used, used)]
    return int(np.triu(sub, 1).sum())


__all__ = ["blocked_poses", "packing", "same_point_conflicts", "spacing_conflicts", "violations"]
