"""Position from ranges alone: weighted least squares (Gauss-Newton) and the area centroid.

``laterate`` minimises sum_i w_i (z_i - |p - b_i|)^2 with w_i = 1 / sigma_i^2, starting from a
given point; ``laterate_all`` starts from several points and returns every distinct minimum,
because with (nearly) collinear beacons there are two: the position and its mirror image in
the beacon line (Dulman et al., *A Geometrical Perspective on Localization*, the "flip").

GDOP here is the 2-D geometric dilution of precision sqrt(trace((H^T H)^-1)) with H the unit
vectors from the beacons to the solution: 1.0 for four beacons at the corners of a square
seen from its centre, and unbounded as the beacons line up with the robot.

``area_centroid`` is the radio-only estimator: the centroid of the region covered by every
beacon that was heard (and, optionally, by none that timed out), found by grid sampling.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from beaconnav._types import FloatArray
from beaconnav.geometry.anchors import gdop as geometry_gdop
from beaconnav.localize.coverage import BeaconTable, Visibility
from beaconnav.localize.maps import LocalizerMap, raster_centres


@dataclass(frozen=True)
class LaterationResult:
    x_m: float
    y_m: float
    residual_rms_m: float
    cost: float
    covariance: FloatArray
    gdop: float
    iterations: int
    converged: bool
    n_ranges: int


def _predicted(
    point: FloatArray, anchors_xy: FloatArray, height_m: FloatArray
) -> tuple[FloatArray, FloatArray]:
    delta = point[None, :] - anchors_xy
    distance = np.sqrt(np.sum(delta * delta, axis=1) + height_m * height_m)
    distance = np.maximum(distance, 1e-9)
    return distance, delta / distance[:, None]


def gdop(point_xy: Sequence[float] | FloatArray, anchors_xy: FloatArray) -> float:
    """2-D GDOP at ``point_xy`` for beacons at ``anchors_xy`` (``inf`` when degenerate)."""
    return float(geometry_gdop(np.asarray(point_xy, dtype=np.float64), anchors_xy)[0])


def laterate(
    ranges_m: FloatArray,
    anchors_xy: FloatArray,
    sigma_m: FloatArray | float = 0.01,
    height_m: FloatArray | None = None,
    start_xy: Sequence[float] | None = None,
    max_iterations: int = 50,
    tolerance_m: float = 1e-9,
) -> LaterationResult:
    """Weighted Gauss-Newton (Levenberg-damped) from ``start_xy`` (default: anchor centroid)."""
    ranges = np.asarray(ranges_m, dtype=np.float64)
    anchors = np.asarray(anchors_xy, dtype=np.float64)
    heights = np.zeros(len(ranges)) if height_m is None else np.asarray(height_m, np.float64)
    weights = 1.0 / np.broadcast_to(np.asarray(sigma_m, dtype=np.float64), ranges.shape) ** 2
    point = (
        anchors.mean(axis=0) + 1e-3
        if start_xy is None
        else np.asarray(start_xy, dtype=np.float64).copy()
    )
    damping = 1e-6
    predicted, unit = _predicted(point, anchors, heights)
    residual = ranges - predicted
    cost = float(np.sum(weights * residual * residual))
    converged = False
    iterations = 0
    for iterations in range(1, max_iterations + 1):  # noqa: B007 - reported below
        normal = unit.T @ (weights[:, None] * unit)
        gradient = unit.T @ (weights * residual)
        try:
            step = np.linalg.solve(normal + damping * np.eye(2) * np.trace(normal), gradient)
        except np.linalg.LinAlgError:
            break
        candidate = point + step
        cand_predicted, cand_unit = _predicted(candidate, anchors, heights)
        cand_residual = ranges - cand_predicted
        cand_cost = float(np.sum(weights * cand_residual * cand_residual))
        if cand_cost <= cost:
            point, predicted, unit, residual, cost = (
                candidate,
                cand_predicted,
                cand_unit,
                cand_residual,
                cand_cost,
            )
            damping = max(damping / 10.0, 1e-12)
            if float(np.hypot(*step)) < tolerance_m:
                converged = True
                break
        else:
            damping *= 10.0
            if damping > 1e6:
                converged = True  # no step lowers the cost: a minimum to machine precision
                break
    normal = unit.T @ (weights[:, None] * unit)
    covariance: FloatArray
    if np.linalg.cond(normal) < 1e12:
        covariance = np.asarray(np.linalg.inv(normal), dtype=np.float64)
    else:
        covariance = np.full((2, 2), math.inf)
    return LaterationResult(
        x_m=float(point[0]),
        y_m=float(point[1]),
        residual_rms_m=float(math.sqrt(np.mean(residual * residual))),
        cost=cost,
        covariance=covariance,
        gdop=gdop(point, anchors),
        iterations=iterations,
        converged=converged,
        n_ranges=len(ranges),
    )


def laterate_all(
    ranges_m: FloatArray,
    anchors_xy: FloatArray,
    sigma_m: FloatArray | float = 0.01,
    height_m: FloatArray | None = None,
    max_residual_rms_m: float | None = None,
    starts: int = 8,
) -> list[LaterationResult]:
    """Every distinct least-squares minimum from ``starts`` start points, best first.

    ``max_residual_rms_m`` keeps only solutions whose ranges agree that well.
    """
    anchors = np.asarray(anchors_xy, dtype=np.float64)
    centre = anchors.mean(axis=0)
    spread = max(float(np.max(np.asarray(ranges_m))), 0.5)
    angles = np.arange(starts) * (2.0 * math.pi / starts)
    start_points = [centre + 1e-3] + [
        centre + spread * np.array([math.cos(a), math.sin(a)]) for a in angles
    ]
    found: list[LaterationResult] = []
    for start in start_points:
        result = laterate(ranges_m, anchors, sigma_m, height_m, start_xy=start)
        if max_residual_rms_m is not None and result.residual_rms_m > max_residual_rms_m:
            continue
        duplicate = any(
            math.hypot(result.x_m - other.x_m, result.y_m - other.y_m) < 1e-3 for other in found
        )
        if not duplicate:
            found.append(result)
    found.sort(key=lambda r: r.cost)
    return found


@dataclass(frozen=True)
class CentroidResult:
    x_m: float
    y_m: float
    area_m2: float
    covariance: FloatArray


def area_centroid(
    visibility: Visibility,
    heard: Sequence[int],
    not_heard: Sequence[int] = (),
    area: LocalizerMap | None = None,
    cell_m: float = 0.05,
) -> CentroidResult | None:
    """Centroid of the cells every ``heard`` beacon covers (indices into the beacon table).

    None when no cell is covered by all of them (an impossible combination for this
    deployment, e.g. a beacon heard through a gap the model does not know about).
    """
    beacons: BeaconTable = visibility.beacons
    region = beacons.default_area() if area is None else area
    centres, _origin, _shape = raster_centres(region, cell_m)
    keep = region.is_free(centres)
    x = centres[:, 0]
    y = centres[:, 1]
    for index in heard:
        keep &= visibility.visible(index, x, y)
    for index in not_heard:
        keep &= ~visibility.visible(index, x, y)
    if not keep.any():
        return None
    chosen = centres[keep]
    mean = chosen.mean(axis=0)
    covariance = np.cov(chosen.T) if len(chosen) > 1 else np.eye(2) * (cell_m * cell_m / 12.0)
    return CentroidResult(
        x_m=float(mean[0]),
        y_m=float(mean[1]),
        area_m2=float(len(chosen) * cell_m * cell_m),
        covariance=np.asarray(covariance, dtype=np.float64),
    )
