"""Line of sight against a floor plan's walls, and the one way a beacon's sight line is cast.

Walls are segments, a ``(w, 4)`` array of ``x0, y0, x1, y1`` in metres (what
``beaconnav.maps.FloorPlan.walls`` holds). A sight line is blocked when it crosses or touches
a wall (a line through a wall's end point is blocked); running exactly along a wall (parallel
overlap) is not.

Beacons are mounted on walls, usually on a wall corner, so a sight line that starts exactly at
the beacon would touch the wall it hangs on. :func:`beacon_sight_clear` therefore starts every
sight line :data:`SIGHT_LINE_NUDGE_M` in front of the beacon along its heading, keeps only the
walls that can matter, and casts the lines; every caller (placement, localiser, simulator,
evaluation) goes through it, or through :func:`beacon_covers` (shape and sight together).
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from beaconnav._types import BoolArray, FloatArray
from beaconnav.geometry.coverage import CoverageShape

#: Sight lines start this far (metres) in front of the beacon, off the wall it is mounted on.
SIGHT_LINE_NUDGE_M = 1e-4

#: Points per block in :func:`line_of_sight`: the test builds (points x walls) arrays, so large
#: rasters are cast in blocks to bound memory.
_CHUNK_POINTS = 4096

#: Below this many walls the prefilter (:func:`walls_near`) costs more than it saves.
_PREFILTER_MIN_WALLS = 64


def as_walls(walls: npt.ArrayLike) -> FloatArray:
    """``walls`` as a float ``(w, 4)`` array (an empty list gives ``(0, 4)``)."""
    array: FloatArray = np.asarray(walls, dtype=np.float64).reshape(-1, 4)
    return array


def walls_near(walls: npt.ArrayLike, centre_xy: npt.ArrayLike, radius_m: float) -> FloatArray:
    """Walls whose bounding box comes within ``radius_m`` of ``centre_xy`` (a cheap prefilter:
    every wall that meets the disc of ``radius_m`` about ``centre_xy`` is kept)."""
    segments = as_walls(walls)
    x, y = np.asarray(centre_xy, dtype=np.float64).reshape(2)
    x0, y0, x1, y1 = segments.T
    near = (np.minimum(x0, x1) <= x + radius_m) & (np.maximum(x0, x1) >= x - radius_m)
    near &= (np.minimum(y0, y1) <= y + radius_m) & (np.maximum(y0, y1) >= y - radius_m)
    kept: FloatArray = segments[near]
    return kept


def _clear_block(origin: FloatArray, points: FloatArray, walls: FloatArray) -> BoolArray:
    ray = points - origin  # (m, 2)
    wall_start = walls[:, :2]
    wall_dir = walls[:, 2:] - wall_start  # (w, 2)
    to_wall = wall_start - origin  # (w, 2)
    denom = ray[:, None, 0] * wall_dir[None, :, 1] - ray[:, None, 1] * wall_dir[None, :, 0]
    # t along the sight line, u along the wall: origin + t*ray == wall_start + u*wall_dir.
    t_num = to_wall[None, :, 0] * wall_dir[None, :, 1] - to_wall[None, :, 1] * wall_dir[None, :, 0]
    u_num = to_wall[None, :, 0] * ray[:, None, 1] - to_wall[None, :, 1] * ray[:, None, 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = t_num / denom
        u = u_num / denom
    crossing = (denom != 0) & (t >= 0) & (t <= 1) & (u >= 0) & (u <= 1)
    clear: BoolArray = ~crossing.any(axis=1)
    return clear


def line_of_sight(
    origin_xy: npt.ArrayLike, points_xy: npt.ArrayLike, walls: npt.ArrayLike
) -> BoolArray:
    """For each point (m, 2): True iff the segment origin->point crosses none of ``walls``.

    The raw segment test, no nudge: use :func:`beacon_sight_clear` for a beacon's sight lines.
    """
    points = np.asarray(points_xy, dtype=np.float64).reshape(-1, 2)
    segments = as_walls(walls)
    if segments.shape[0] == 0 or points.shape[0] == 0:
        return np.ones(points.shape[0], dtype=np.bool_)
    origin = np.asarray(origin_xy, dtype=np.float64).reshape(2)
    if points.shape[0] <= _CHUNK_POINTS:
        return _clear_block(origin, points, segments)
    clear = np.ones(points.shape[0], dtype=np.bool_)
    for start in range(0, points.shape[0], _CHUNK_POINTS):
        stop = start + _CHUNK_POINTS
        clear[start:stop] = _clear_block(origin, points[start:stop], segments)
    return clear


def sight_line_origin(beacon_xy: npt.ArrayLike, theta_deg: float) -> FloatArray:
    """Where a beacon's sight lines start: :data:`SIGHT_LINE_NUDGE_M` along its heading."""
    heading = math.radians(theta_deg)
    x, y = np.asarray(beacon_xy, dtype=np.float64).reshape(2)
    return np.array(
        [x + SIGHT_LINE_NUDGE_M * math.cos(heading), y + SIGHT_LINE_NUDGE_M * math.sin(heading)]
    )


def beacon_sight_clear(
    beacon_xy: npt.ArrayLike, theta_deg: float, points_xy: npt.ArrayLike, walls: npt.ArrayLike
) -> BoolArray:
    """For each point (m, 2): can a beacon mounted at ``beacon_xy``, heading ``theta_deg``,
    see it past ``walls``? Nudges the start off the mounting wall, keeps the walls within
    reach of the points, casts the sight lines."""
    points = np.asarray(points_xy, dtype=np.float64).reshape(-1, 2)
    segments = as_walls(walls)
    if points.shape[0] == 0 or segments.shape[0] == 0:
        return np.ones(points.shape[0], dtype=np.bool_)
    origin = sight_line_origin(beacon_xy, theta_deg)
    if segments.shape[0] >= _PREFILTER_MIN_WALLS:
        offsets = points - origin
        # Every sight line lies inside the disc about ``origin`` through its farthest point.
        reach_m = float(np.max(np.hypot(offsets[:, 0], offsets[:, 1])))
        segments = walls_near(segments, origin, reach_m)
    return line_of_sight(origin, points, segments)


def beacon_covers(
    shape: CoverageShape,
    beacon_xy: npt.ArrayLike,
    theta_deg: float,
    points_xy: npt.ArrayLike,
    walls: npt.ArrayLike,
) -> BoolArray:
    """For each point (m, 2): inside the beacon's coverage ``shape`` *and* in its line of
    sight (sight lines are cast only to the points the shape covers)."""
    points = np.asarray(points_xy, dtype=np.float64).reshape(-1, 2)
    covered = np.array(shape.covers(beacon_xy, theta_deg, points), dtype=np.bool_)
    if covered.any():
        covered[covered] = beacon_sight_clear(beacon_xy, theta_deg, points[covered], walls)
    return covered
