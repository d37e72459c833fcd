"""Real walls of a grid map: where a beacon can hang (cleaning for SLAM maps).

A laser-SLAM map is not a drawing: single occupied cells float in the middle of hallways
(noise specks, a chair leg), every wall not aligned with the grid is a pixel staircase whose
every step is a "corner" of the grid (1 or 3 free cells around a lattice vertex), and free
space ends at unknown cells where nothing was seen. Taken as is, the paper's corner rule
turns a 600 x 600 px map into ~100k candidate poses, most of them on noise.

:func:`wall_corners` keeps the corners an installer would use:

1. **Speck removal** (``scipy.ndimage``): occupied 8-connected blobs smaller than
   ``min_wall_area_m2`` are not walls; free 4-connected islands smaller than that (SLAM
   noise inside unknown space) are not rooms, and holes in free space smaller than that
   (a speck surrounded by free cells) are filled, *for finding corners only* (line of sight
   still uses every occupied cell, which is the cautious side).
2. **Staircase simplification**: the cleaned free space becomes one polygon (its cells'
   union, so every vertex is a lattice vertex), simplified by Douglas-Peucker
   (``shapely.simplify``, topology kept) with ``tolerance_m`` (default
   ``STAIRCASE_TOLERANCE_M``, at least one cell): a rotated straight wall keeps its two ends,
   a real corner stays a vertex.
3. **Real walls bordering known free space**: a grid corner of the original map is kept if
   it lies within ``sqrt(2) * tolerance`` of a simplified vertex (both corners of a wall tip
   stay) and one of its four cells is free and one belongs to a real wall (not unknown, not a
   speck).

Plain (drawn) floor plans keep their polyline vertices; this module is for grids.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from beaconnav._types import BoolArray, FloatArray
from beaconnav.maps.floorplan import OCCUPIED, FloorPlan, _row_runs

#: Occupied blobs (and free islands, and holes in free space) smaller than this (m^2) are
#: noise specks, not walls or rooms: 20 cells at 0.05 m, 5 at 0.1 m.
MIN_WALL_AREA_M2 = 0.05
#: Douglas-Peucker tolerance of the staircase simplification (at least one cell): a wall
#: that wanders less than this off a straight line is straight.
STAIRCASE_TOLERANCE_M = 0.1


@dataclass(frozen=True)
class WallCleaning:
    """The cleaning parameters (``place`` / ``maps show``: ``--min-wall-area-m2``,
    ``--staircase-tolerance-m``)."""

    min_wall_area_m2: float = MIN_WALL_AREA_M2
    tolerance_m: float | None = None  # None: STAIRCASE_TOLERANCE_M


@dataclass(frozen=True)
class WallCorners:
    """Mounting points (n, 2) and how many grid corners each cleaning step left."""

    xy: FloatArray
    grid_corners: int  # every lattice vertex with 1 or 3 free cells around it
    on_real_walls: int  # ... of those, bordering free space and a real wall
    simplified: int  # ... of those, near a vertex of the simplified free space


def real_wall_cells(plan: FloorPlan, min_wall_area_m2: float = MIN_WALL_AREA_M2) -> BoolArray:
    """Occupied cells in 8-connected blobs of at least ``min_wall_area_m2``."""
    from scipy import ndimage

    occupied = plan.cell_state == OCCUPIED
    labels, count = ndimage.label(occupied, structure=np.ones((3, 3), dtype=bool))
    area_cells = np.bincount(labels.ravel(), minlength=count + 1)
    big = area_cells * plan.resolution_m**2 >= min_wall_area_m2
    big[0] = False
    return np.asarray(big[labels], dtype=bool)


def cleaned_free(plan: FloorPlan, min_area_m2: float = MIN_WALL_AREA_M2) -> BoolArray:
    """Free space without small islands and with small holes filled (see module docstring)."""
    from scipy import ndimage

    min_cells = min_area_m2 / plan.resolution_m**2
    free = plan.free
    labels, count = ndimage.label(free)  # 4-connected: what the robot can drive through
    area = np.bincount(labels.ravel(), minlength=count + 1)
    keep = area >= min_cells
    keep[0] = False
    free = keep[labels]
    # Holes: not-free 8-connected components (a wall ring is one) not touching the border.
    holes, n_holes = ndimage.label(~free, structure=np.ones((3, 3), dtype=bool))
    hole_area = np.bincount(holes.ravel(), minlength=n_holes + 1)
    small = hole_area < min_cells
    small[0] = False
    border = np.unique(np.concatenate([holes[0], holes[-1], holes[:, 0], holes[:, -1]]))
    small[border] = False
    return np.asarray(free | small[holes], dtype=bool)


def corners_on_real_walls(
    plan: FloorPlan, corner_xy: FloatArray, real_wall: BoolArray
) -> BoolArray:
    """Which lattice vertices ``corner_xy`` have a free cell and a ``real_wall`` cell among
    their four cells."""
    free = plan.free
    rows, cols = plan.shape
    ox, oy = plan.origin_xy
    vertex_col = np.rint((corner_xy[:, 0] - ox) / plan.resolution_m).astype(np.int64)
    vertex_row = np.rint((corner_xy[:, 1] - oy) / plan.resolution_m).astype(np.int64)
    has_free = np.zeros(corner_xy.shape[0], dtype=bool)
    has_wall = np.zeros(corner_xy.shape[0], dtype=bool)
    for d_row in (-1, 0):
        for d_col in (-1, 0):
            r, c = vertex_row + d_row, vertex_col + d_col
            inside = (r >= 0) & (r < rows) & (c >= 0) & (c < cols)
            rr, cc = np.where(inside, r, 0), np.where(inside, c, 0)
            has_free |= inside & free[rr, cc]
            has_wall |= inside & real_wall[rr, cc]
    return np.asarray(has_free & has_wall, dtype=bool)


def simplified_vertices(free: BoolArray, plan: FloorPlan, tolerance_m: float) -> FloatArray:
    """Vertices (m, 2) of the free space ``free`` as a polygon simplified by Douglas-Peucker."""
    import shapely

    res = plan.resolution_m
    ox, oy = plan.origin_xy
    boxes = [
        shapely.box(ox + start * res, oy + row * res, ox + end * res, oy + (row + 1) * res)
        for row, starts, ends in _row_runs(free)
        for start, end in zip(starts, ends, strict=True)
    ]
    if not boxes:
        return np.zeros((0, 2))
    area = shapely.union_all(boxes, grid_size=res / 1000.0)
    simple = shapely.simplify(area, tolerance_m, preserve_topology=True)
    rings = shapely.get_rings(shapely.get_parts(simple))
    xy = shapely.get_coordinates(rings)
    return np.asarray(xy, dtype=np.float64).reshape(-1, 2)


def wall_corners(
    plan: FloorPlan,
    min_wall_area_m2: float = MIN_WALL_AREA_M2,
    tolerance_m: float | None = None,
) -> WallCorners:
    """The grid corners an installer would mount a beacon on (module docstring)."""
    from scipy.spatial import cKDTree

    corner_xy = plan.corner_xy
    real = real_wall_cells(plan, min_wall_area_m2)
    on_wall = corner_xy[corners_on_real_walls(plan, corner_xy, real)]
    if on_wall.shape[0] == 0:
        return WallCorners(on_wall.reshape(0, 2), int(corner_xy.shape[0]), 0, 0)
    tolerance = max(
        plan.resolution_m, STAIRCASE_TOLERANCE_M if tolerance_m is None else float(tolerance_m)
    )
    vertices = simplified_vertices(cleaned_free(plan, min_wall_area_m2), plan, tolerance)
    if vertices.shape[0] == 0:
        kept = on_wall[:0]
    else:
        # The simplification moves a corner by at most the tolerance along either axis: the
        # corners of a wall tip as thick as the tolerance both stay.
        reach = math.hypot(tolerance, tolerance) * 1.001
        distance, _ = cKDTree(vertices).query(on_wall, k=1, distance_upper_bound=reach)
        kept = on_wall[np.isfinite(distance)]
    return WallCorners(
        xy=np.asarray(kept, dtype=np.float64).reshape(-1, 2),
        grid_corners=int(corner_xy.shape[0]),
        on_real_walls=int(on_wall.shape[0]),
        simplified=int(kept.shape[0]),
    )


__all__ = [
    "MIN_WALL_AREA_M2",
    "STAIRCASE_TOLERANCE_M",
    "WallCleaning",
    "WallCorners",
    "cleaned_free",
    "corners_on_real_walls",
    "real_wall_cells",
    "simplified_vertices",
    "wall_corners",
]
