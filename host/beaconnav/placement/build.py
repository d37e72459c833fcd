"""Build a PlacementProblem: coverage shape and line of sight for every pose x path sample."""

from __future__ import annotations

import logging
import math
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from beaconnav.deployment import CLASS_NAMES, CoverageModel
from beaconnav.errors import BeaconnavError
from beaconnav.geometry import (
    EDGE_TOLERANCE_M,
    SIGHT_LINE_NUDGE_M,
    beacon_covers,
    shape_for,
    walls_near,
)
from beaconnav.limits import check_size
from beaconnav.maps.floorplan import FloorPlan
from beaconnav.maps.paths import PathSpec, SampledPath, sample_path
from beaconnav.placement.candidates import Candidates, corner_candidates
from beaconnav.placement.problem import PlacementProblem

if TYPE_CHECKING:
    import scipy.sparse

logger = logging.getLogger(__name__)


ProgressFn = Callable[[float], None]


def coverage_sparse(
    plan: FloorPlan,
    candidates: Candidates,
    model: CoverageModel,
    sample_xy: np.ndarray,
    progress: ProgressFn | None = None,
) -> scipy.sparse.csr_array:
    """``covers[i, j]`` as a sparse (k, s) boolean matrix: pose ``i``'s shape contains sample
    ``j`` and nothing blocks the sight line (:func:`beaconnav.geometry.beacon_covers`). Only
    the covered pairs are stored, so a map with 100k poses far from the route costs their
    index arrays, not a k x s matrix. ``progress(fraction)`` after each mounting point."""
    import scipy.sparse

    shape = shape_for(model)
    n_points = candidates.location_xy.shape[0]
    rows: list[np.ndarray] = []
    cols: list[np.ndarray] = []
    poses_at = np.argsort(candidates.location, kind="stable")
    bounds = np.searchsorted(candidates.location[poses_at], np.arange(n_points + 1))
    step = max(1, n_points // 200)
    for location, location_xy in enumerate(candidates.location_xy):
        # Poses at one mounting point share the samples within reach (a cheap prefilter).
        offsets = sample_xy - location_xy
        near = np.hypot(offsets[:, 0], offsets[:, 1]) <= shape.reach_m + EDGE_TOLERANCE_M
        reachable = np.flatnonzero(near)
        if reachable.size:
            # ... and the walls within reach (beacon_covers narrows these further per pose).
            local_walls = walls_near(plan.walls, location_xy, shape.reach_m + SIGHT_LINE_NUDGE_M)
            for pose in poses_at[bounds[location] : bounds[location + 1]]:
                theta = float(candidates.theta_deg[pose])
                heard = beacon_covers(shape, location_xy, theta, sample_xy[reachable], local_walls)
                hit = reachable[heard]
                rows.append(np.full(hit.size, pose, dtype=np.int64))
                cols.append(hit)
        if progress is not None and (location % step == 0 or location == n_points - 1):
            progress((location + 1) / n_points)
    row = np.concatenate(rows) if rows else np.zeros(0, dtype=np.int64)
    col = np.concatenate(cols) if cols else np.zeros(0, dtype=np.int64)
    return scipy.sparse.csr_array(
        (np.ones(row.size, dtype=np.bool_), (row, col)),
        shape=(candidates.k, sample_xy.shape[0]),
    )


def coverage_matrix(
    plan: FloorPlan, candidates: Candidates, model: CoverageModel, sample_xy: np.ndarray
) -> np.ndarray:
    """:func:`coverage_sparse` as a dense (k, s) boolean array."""
    covers: np.ndarray = coverage_sparse(plan, candidates, model, sample_xy).toarray()
    return covers.astype(np.bool_)


#: Working memory of a built problem, in bytes, per (pose, sample) pair and per (pose,
#: covered pair): the paper objective's compiled form (angle arrays ~40 per pair; half-plane
#: rows, a bool per pose in every row, built and kept, ~4 per pose and covered pair), or the
#: route objective's range-information recursion (~150 per pair). Checked against peak RSS
#: minus the ~100 MB of the imported libraries on examples/maps (TurtleBot3 world, 868 poses
#: x 220 samples: paper `best` 100 MB used / 93 MB estimated, route 34 / 27 MB).
BYTES_PER_PAIR = 40
BYTES_PER_POSE_ROW = 4
ROUTE_BYTES_PER_PAIR = 150


def problem_memory_mb(k: int, s: int, covered_pairs: int, route: bool) -> float:
    """Estimated working memory (MB) of searching a k-pose, s-sample problem."""
    if route:
        return k * s * ROUTE_BYTES_PER_PAIR / 1e6
    return (k * s * BYTES_PER_PAIR + k * covered_pairs * BYTES_PER_POSE_ROW) / 1e6


def check_problem_memory(k: int, s: int, covered_pairs: int, route: bool) -> float:
    """Refuse (one line naming the limit and ``--max-memory-mb``) a problem whose estimated
    working memory is over the budget; returns the estimate."""
    estimate = problem_memory_mb(k, s, covered_pairs, route)
    check_size(
        max(1, math.ceil(estimate)),
        f"the working memory of the placement problem ({k} poses x {s} samples), in MB,",
        "max_memory_mb",
    )
    return estimate


def build_problem(
    plan: FloorPlan,
    path: PathSpec | SampledPath,
    model: CoverageModel | None = None,
    candidates: Candidates | None = None,
) -> PlacementProblem:
    """Candidates x samples coverage (shape + line of sight) for a map and a path.

    ``path`` may be a :class:`~beaconnav.maps.paths.PathSpec` (waypoints; routed and sampled
    here, every ``path.sample_spacing_m`` or else ``model.sample_spacing_m``) or an already
    sampled path. ``model`` defaults to the SRF04 triangle (``deployment.CoverageModel()``).
    ``candidates`` defaults to the map's wall corners x ``model.orientations`` headings with
    wall-facing headings discarded (paper, section V). Raises BeaconnavError if there are no
    candidates.
    """
    model = model or CoverageModel()
    sampled = (
        path if isinstance(path, SampledPath) else sample_path(plan, path, model.sample_spacing_m)
    )
    if candidates is None:
        candidates = corner_candidates(plan, model.orientations)
    if candidates.k == 0:
        raise BeaconnavError(
            f"{plan.name}: no candidate beacon poses (no wall corners with a heading into free "
            "space); give mounting points with --candidates"
        )
    if not np.all(np.isfinite(candidates.xy)) or not np.all(np.isfinite(candidates.theta_deg)):
        raise BeaconnavError("candidate poses must have finite coordinates and headings")
    covers = coverage_matrix(plan, candidates, model, sampled.sample_xy)
    logger.info(
        "placement problem: %d poses at %d points, %d samples over %.2f m, %.1f%% covered pairs",
        candidates.k,
        candidates.location_xy.shape[0],
        sampled.sample_xy.shape[0],
        sampled.length_m,
        100.0 * covers.mean() if covers.size else 0.0,
    )
    return PlacementProblem(
        candidate_xy=candidates.xy,
        candidate_theta_deg=candidates.theta_deg,
        covers=covers,
        sample_xy=sampled.sample_xy,
        sample_weight=sampled.sample_weight,
        utility=np.array([model.utility[name] for name in CLASS_NAMES], dtype=np.float64),
        candidate_location=candidates.location,
        sample_length_m=sampled.sample_length_m,
    )


def subset_candidates(candidates: Candidates, poses: np.ndarray) -> Candidates:
    """The candidate poses ``poses`` (indices), their mounting points renumbered."""
    poses = np.asarray(poses, dtype=np.int64)
    used, location = np.unique(candidates.location[poses], return_inverse=True)
    return Candidates(
        xy=candidates.xy[poses],
        theta_deg=candidates.theta_deg[poses],
        location=np.asarray(location, dtype=np.int64).reshape(-1),
        location_xy=candidates.location_xy[used],
        labels=[candidates.labels[i] for i in poses] if candidates.labels else [],
    )


def heard_candidates(
    plan: FloorPlan,
    candidates: Candidates,
    model: CoverageModel,
    sample_xy: np.ndarray,
    progress: ProgressFn | None = None,
) -> Candidates:
    """Only the poses that cover at least one path sample (see :func:`heard_problem`)."""
    return _heard(plan, candidates, model, sample_xy, progress)[0]


def _heard(
    plan: FloorPlan,
    candidates: Candidates,
    model: CoverageModel,
    sample_xy: np.ndarray,
    progress: ProgressFn | None,
) -> tuple[Candidates, scipy.sparse.csr_array]:
    from scipy.spatial import cKDTree

    shape = shape_for(model)
    if candidates.k == 0 or sample_xy.shape[0] == 0:
        return candidates, coverage_sparse(plan, candidates, model, sample_xy)
    tree = cKDTree(sample_xy)
    distance, _ = tree.query(candidates.location_xy, k=1)
    near_location = np.asarray(distance <= shape.reach_m + EDGE_TOLERANCE_M, dtype=bool)
    nearby = subset_candidates(candidates, np.flatnonzero(near_location[candidates.location]))
    covers = coverage_sparse(plan, nearby, model, sample_xy, progress)
    heard = np.flatnonzero(np.diff(covers.indptr) > 0)
    kept = subset_candidates(nearby, heard)
    logger.info(
        "candidates: %d poses, %d within reach of the route, %d cover a sample",
        candidates.k,
        nearby.k,
        kept.k,
    )
    return kept, covers[heard]


def heard_problem(
    plan: FloorPlan,
    sampled: SampledPath,
    model: CoverageModel,
    candidates: Candidates,
    route: bool = False,
    progress: ProgressFn | None = None,
    min_points: int = 1,
) -> tuple[Candidates, PlacementProblem | None]:
    """The problem over only the poses that cover at least one path sample, pruned before
    any dense matrix is built: first mounting points with no sample within the shape's reach
    (a k-d tree query), then poses whose shape and sight lines reach no sample (the sparse
    coverage). The working memory of the rest is checked against the budget
    (``--max-memory-mb``; ``route``: with the route objective's arrays) before it is built.
    The problem is None when the poses that hear the route sit at fewer than ``min_points``
    mounting points (the caller decides what else to use)."""
    kept, covers = _heard(plan, candidates, model, sampled.sample_xy, progress)
    if np.unique(kept.location).size < max(1, min_points):
        return kept, None
    check_problem_memory(kept.k, sampled.sample_xy.shape[0], int(covers.nnz), route)
    problem = PlacementProblem(
        candidate_xy=kept.xy,
        candidate_theta_deg=kept.theta_deg,
        covers=covers.toarray(),
        sample_xy=sampled.sample_xy,
        sample_weight=sampled.sample_weight,
        utility=np.array([model.utility[name] for name in CLASS_NAMES], dtype=np.float64),
        candidate_location=kept.location,
        sample_length_m=sampled.sample_length_m,
    )
    return kept, problem
