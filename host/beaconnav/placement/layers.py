"""Map layers of anchor geometry for a deployment: CRB, GDOP, noise resilience, flip-risk zones.

Per free cell of the floor plan, the beacons that *hear* it (the one coverage model and the
one line of sight: ``beaconnav.geometry.beacon_covers``) are its anchors, and the layer is
``beaconnav.geometry.anchors`` evaluated with them:

* ``crb``: sqrt(trace(J^-1)) in metres, ranges with sigma = sigma0 + k r (NaN below 2 anchors);
* ``gdop``: unitless (NaN below 2 anchors);
* ``resilience``: the noise-resilience margin in metres, min over mirror lines of the best
  third anchor's nr (Dulman et al.; NaN below 3 anchors, where a fix is ambiguous anyway).

``flip_risk_zones``: cells heard by at least 3 beacons whose resilience is below
``threshold_m`` (by default 3 sigma of the range noise at the cell's mean anchor distance):
there range noise of that size can flip the fix to the cell's mirror image. Returned as a
grid mask and as shapely polygons (for the sheet).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from beaconnav._types import BoolArray, FloatArray
from beaconnav.errors import BeaconnavError
from beaconnav.geometry import CoverageShape, beacon_covers
from beaconnav.geometry.anchors import crb_m, gdop, point_resilience
from beaconnav.maps.floorplan import FloorPlan, free_cell_boxes

LAYERS = ("crb", "gdop", "resilience")
#: Fewest anchors for which each layer is defined.
MIN_ANCHORS = {"crb": 2, "gdop": 2, "resilience": 3}
#: Beyond this many beacons hearing one cell, the resilience uses the nearest ones (cost is
#: cubic in the count).
MAX_RESILIENCE_ANCHORS = 6


@dataclass(frozen=True)
class LayerGrid:
    """One value per cell of ``plan`` (``(rows, cols)``, NaN where undefined or not free)."""

    name: str
    unit: str
    values: FloatArray
    anchors: FloatArray  # (rows, cols) number of beacons heard per cell


def heard_matrix(
    plan: FloorPlan,
    beacon_xy: FloatArray,
    theta_deg: FloatArray,
    shape: CoverageShape,
) -> tuple[FloatArray, BoolArray, tuple[Any, Any]]:
    """Free cell centres (m, 2), heard (m, n) and the cells' (rows, cols) indices."""
    rows, cols = np.nonzero(plan.free)
    centres = plan.cell_to_world(rows, cols)
    heard = np.zeros((len(centres), len(beacon_xy)), dtype=bool)
    for index in range(len(beacon_xy)):
        heard[:, index] = beacon_covers(
            shape, beacon_xy[index], float(theta_deg[index]), centres, plan.walls
        )
    return centres, heard, (rows, cols)


def anchor_layer(
    plan: FloorPlan,
    beacon_xy: FloatArray,
    theta_deg: FloatArray,
    shape: CoverageShape,
    name: str,
    sigma0_m: float = 0.01,
    sigma_per_m: float = 0.002,
) -> LayerGrid:
    """The layer ``name`` (one of ``LAYERS``) over ``plan``'s free cells."""
    if name not in LAYERS:
        raise BeaconnavError(f"unknown layer {name!r} (choose from {', '.join(LAYERS)})")
    beacon_xy = np.asarray(beacon_xy, dtype=np.float64).reshape(-1, 2)
    centres, heard, (rows, cols) = heard_matrix(plan, beacon_xy, theta_deg, shape)
    values = np.full(len(centres), np.nan)
    # Cells that hear the same beacons share one anchor set: evaluate group by group.
    keys, group = np.unique(np.packbits(heard, axis=1), axis=0, return_inverse=True)
    group = np.asarray(group).reshape(-1)
    for g in range(len(keys)):
        members = np.flatnonzero(group == g)
        anchors = np.flatnonzero(heard[members[0]])
        if len(anchors) < MIN_ANCHORS[name]:
            continue
        points = centres[members]
        if name == "crb":
            values[members] = crb_m(points, beacon_xy[anchors], sigma0_m, sigma_per_m)
        elif name == "gdop":
            values[members] = gdop(points, beacon_xy[anchors])
        else:
            values[members] = resilience_of(points, beacon_xy[anchors])
    grid = np.full(plan.shape, np.nan)
    grid[rows, cols] = values
    count = np.full(plan.shape, np.nan)
    count[rows, cols] = heard.sum(axis=1)
    unit = "" if name == "gdop" else "m"
    return LayerGrid(name=name, unit=unit, values=grid, anchors=count)


def resilience_of(points: FloatArray, anchors: FloatArray) -> FloatArray:
    """``point_resilience`` of ``points`` (m, 2) against one anchor set (n >= 3, 2), with at
    most the ``MAX_RESILIENCE_ANCHORS`` nearest anchors per point."""
    if len(anchors) <= MAX_RESILIENCE_ANCHORS:
        return point_resilience(points, anchors)
    distance = np.hypot(*(points[:, None, :] - anchors[None, :, :]).transpose(2, 0, 1))
    nearest = np.argsort(distance, axis=1)[:, :MAX_RESILIENCE_ANCHORS]
    return point_resilience(points, anchors[nearest])


@dataclass(frozen=True)
class FlipRiskZones:
    mask: BoolArray  # (rows, cols): cells at risk
    threshold_m: FloatArray  # (rows, cols): the threshold used per cell (NaN off the layer)
    resilience: LayerGrid
    polygons: Any  # shapely (Multi)Polygon of the cells at risk, metres

    @property
    def area_m2(self) -> float:
        return float(self.polygons.area)


def flip_risk_zones(
    plan: FloorPlan,
    beacon_xy: FloatArray,
    theta_deg: FloatArray,
    shape: CoverageShape,
    sigma0_m: float = 0.01,
    sigma_per_m: float = 0.002,
    sigmas: float = 3.0,
    threshold_m: float | None = None,
) -> FlipRiskZones:
    """Cells heard by >= 3 beacons whose resilience is below the threshold.

    The threshold is ``threshold_m`` if given, else ``sigmas`` times the range noise sigma at
    the mean distance from the cell to the beacons that hear it.
    """
    import shapely

    resilience = anchor_layer(plan, beacon_xy, theta_deg, shape, "resilience")
    beacon_xy = np.asarray(beacon_xy, dtype=np.float64).reshape(-1, 2)
    centres, heard, (rows, cols) = heard_matrix(plan, beacon_xy, theta_deg, shape)
    if threshold_m is None:
        distance = np.hypot(*(centres[:, None, :] - beacon_xy[None, :, :]).transpose(2, 0, 1))
        count = np.maximum(heard.sum(axis=1), 1)
        mean_distance = np.where(heard, distance, 0.0).sum(axis=1) / count
        per_cell = sigmas * (sigma0_m + sigma_per_m * mean_distance)
    else:
        per_cell = np.full(len(centres), float(threshold_m))
    threshold = np.full(plan.shape, np.nan)
    threshold[rows, cols] = per_cell
    values = resilience.values
    with np.errstate(invalid="ignore"):
        mask = np.asarray(np.isfinite(values) & (values < threshold), dtype=np.bool_)
    boxes = free_cell_boxes(_mask_plan(plan, mask))
    polygons = shapely.union_all(boxes) if boxes else shapely.Polygon()
    return FlipRiskZones(mask=mask, threshold_m=threshold, resilience=resilience, polygons=polygons)


def _mask_plan(plan: FloorPlan, mask: BoolArray) -> FloorPlan:
    """A copy of ``plan`` whose free cells are exactly ``mask`` (to reuse the cell boxes)."""
    from dataclasses import replace

    state = np.where(mask, 0, 1).astype(np.int8)
    return replace(plan, cell_state=state, free_polygons=None)


def flip_risk_term(
    points_xy: FloatArray,
    weight: FloatArray,
    heard: BoolArray,
    beacon_xy: FloatArray,
    threshold_m: float,
) -> float:
    """The objective term: the weighted share of ``points_xy`` at flip risk.

    A point is at risk when fewer than 3 beacons hear it (no unique fix) or its resilience
    (``point_resilience`` of the beacons that hear it) is below ``threshold_m``. ``heard``
    (m, n) says which of ``beacon_xy`` (n, 2) hear each point; 0 = no risk, 1 = all at risk.
    """
    total = float(np.sum(weight))
    if total <= 0:
        return 0.0
    risk = heard.sum(axis=1) < 3
    keys, group = np.unique(np.packbits(heard, axis=1), axis=0, return_inverse=True)
    group = np.asarray(group).reshape(-1)
    for g in range(len(keys)):
        members = np.flatnonzero(group == g)
        anchors = np.flatnonzero(heard[members[0]])
        if len(anchors) < 3:
            continue
        values = resilience_of(points_xy[members], beacon_xy[anchors])
        risk[members] = values < threshold_m
    return float(np.sum(weight[risk]) / total)
