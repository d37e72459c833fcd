"""A beacon's heading in words an installer can act on.

"Facing the corridor (map NE), 30° left of the wall normal": the heading relative to the wall
(or corner) the beacon is mounted on, and what it points at.

The mounting is read from the map's walls: the walls that leave the beacon's point split the
directions around it into sectors; a sector is open when a probe :data:`PROBE_RADIUS_M` out
along its middle is free and in sight. (A beacon on no wall's line is probed all around in
steps of :data:`PROBE_STEP_DEG` instead.) The widest open sector is the free space in front
of the mounting; its width says what the beacon is on (about 180 degrees: a flat wall; 90: an
inside corner; 270: an outside corner such as a door jamb; 360: the end of a thin wall). The
heading is told against the nearest of the mounting's face normals (and, at a corner, its
bisector). "Left" and "right" are as seen by someone standing at the
beacon and looking along that reference direction (left = counter-clockwise on the plan).
Map compass words take +y as north: a ROS map has no true north, and the sheet says so.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from beaconnav._types import FloatArray
from beaconnav.geometry import (
    CoverageShape,
    beacon_covers,
    beacon_sight_clear,
    walls_near,
    wrap_angle,
)
from beaconnav.maps.floorplan import FloorPlan
from beaconnav.maps.paths import Waypoint

PROBE_RADIUS_M = 0.15
PROBE_STEP_DEG = 5.0
#: A wall passes through a point closer than this (m).
TOUCH_M = 1e-6
#: Offsets smaller than this (degrees) read as "along" the reference direction.
ALONG_DEG = 2.5

COMPASS = ("E", "NE", "N", "NW", "W", "SW", "S", "SE")


@dataclass(frozen=True)
class Mounting:
    kind: str  # wall, inside corner, outside corner, wall end, free-standing, enclosed
    reference_deg: float | None  # wall normal / corner bisector, CCW from +x
    open_width_deg: float


def wrap_deg(angle_deg: float) -> float:
    """Into [-180, 180) (:func:`beaconnav.geometry.wrap_angle` in degrees)."""
    return math.degrees(float(wrap_angle(math.radians(angle_deg))))


def compass_word(theta_deg: float) -> str:
    return COMPASS[round((theta_deg % 360.0) / 45.0) % 8]


def _is_open(plan: FloorPlan, here: FloatArray, angle_deg: float, walls: FloatArray) -> bool:
    direction = np.array([math.cos(math.radians(angle_deg)), math.sin(math.radians(angle_deg))])
    probe = (here + PROBE_RADIUS_M * direction).reshape(1, 2)
    return bool(
        plan.is_free_point(probe)[0] and beacon_sight_clear(here, angle_deg, probe, walls)[0]
    )


def _wall_directions(walls: FloatArray, here: FloatArray) -> list[float]:
    """Directions (degrees) in which walls leave ``here``: from segments that end at it or
    pass through it."""
    directions: list[float] = []
    for x0, y0, x1, y1 in walls:
        a, b = np.array([x0, y0]), np.array([x1, y1])
        length = float(np.hypot(*(b - a)))
        if length == 0.0:
            continue
        along = float(np.dot(here - a, b - a)) / length
        d, r = b - a, here - a
        across = abs(float(d[0] * r[1] - d[1] * r[0])) / length
        if across > TOUCH_M or along < -TOUCH_M or along > length + TOUCH_M:
            continue
        for end in (a, b):
            if float(np.hypot(*(end - here))) > TOUCH_M:
                directions.append(math.degrees(math.atan2(end[1] - here[1], end[0] - here[0])))
    return sorted({round(d % 360.0, 6) for d in directions})


def mounting_at(plan: FloorPlan, beacon_xy: tuple[float, float]) -> Mounting:
    here = np.asarray(beacon_xy, dtype=np.float64)
    local_walls = walls_near(plan.walls, here, 2 * PROBE_RADIUS_M)
    directions = _wall_directions(local_walls, here)
    if len(directions) >= 2:
        # Sectors between consecutive walls leaving the point; probe each sector's middle.
        best: tuple[float, float] | None = None
        for i, start in enumerate(directions):
            end = directions[(i + 1) % len(directions)]
            width = (end - start) % 360.0 or 360.0
            middle = (start + width / 2.0) % 360.0
            if _is_open(plan, here, middle, local_walls) and (best is None or width > best[0]):
                best = (width, middle)
        if best is None:
            return Mounting("enclosed", None, 0.0)
        return _classified(*best)
    # Not on a wall's corner or face: probe all around.
    count = round(360.0 / PROBE_STEP_DEG)
    open_ = np.array([_is_open(plan, here, i * PROBE_STEP_DEG, local_walls) for i in range(count)])
    if not np.any(open_):
        return Mounting("enclosed", None, 0.0)
    if np.all(open_):
        return Mounting("free-standing", None, 360.0)
    # Widest circular run of open directions.
    start_of_closed = int(np.flatnonzero(~open_)[0])
    rolled = np.roll(open_, -start_of_closed)
    best_start, best_length, run_start = 0, 0, -1
    for i, is_open in enumerate(np.concatenate([rolled, [False]])):
        if is_open and run_start < 0:
            run_start = i
        elif not is_open and run_start >= 0:
            if i - run_start > best_length:
                best_start, best_length = run_start, i - run_start
            run_start = -1
    width = best_length * PROBE_STEP_DEG
    middle = (start_of_closed + best_start + (best_length - 1) / 2.0) * PROBE_STEP_DEG
    return _classified(width, middle % 360.0)


def _classified(width_deg: float, middle_deg: float) -> Mounting:
    if width_deg < 135.0:
        kind = "inside corner"
    elif width_deg <= 225.0:
        kind = "wall"
    elif width_deg <= 315.0:
        kind = "outside corner"
    else:
        kind = "wall end"
    return Mounting(kind, middle_deg, width_deg)


def facing_target(
    beacon_xy: tuple[float, float],
    theta_deg: float,
    waypoints: Sequence[Waypoint],
    shape: CoverageShape,
    plan: FloorPlan,
) -> str | None:
    """The label of the nearest labelled waypoint inside the beam and in sight, if any."""
    here = np.asarray(beacon_xy, dtype=np.float64)
    labelled = [w for w in waypoints if w.label]
    if not labelled:
        return None
    points = np.array([[w.x, w.y] for w in labelled], dtype=np.float64)
    inside = beacon_covers(shape, here, theta_deg, points, plan.walls)
    if not np.any(inside):
        return None
    distance = np.hypot(*(points - here).T)
    distance[~inside] = np.inf
    return labelled[int(np.argmin(distance))].label


def _reference(theta_deg: float, mounting: Mounting) -> tuple[float, str]:
    """The direction the heading is told against, and its name: the nearest of the
    mounting's face normals (and, at corners, the bisector)."""
    assert mounting.reference_deg is not None
    middle = mounting.reference_deg
    if mounting.kind == "wall":
        return middle, "the wall normal"
    if mounting.kind == "inside corner":
        return middle, "the corner's bisector"
    if mounting.kind == "outside corner":
        faces = [(middle, "the corner's bisector")] + [
            (middle + turn, f"the {compass_word(middle + turn)}-facing face's normal")
            for turn in (45.0, -45.0)
        ]
    else:  # the end of a thin wall
        faces = [(middle, "the wall end's normal")] + [
            (middle + turn, f"the {compass_word(middle + turn)}-facing side's normal")
            for turn in (90.0, -90.0)
        ]
    return min(faces, key=lambda face: abs(wrap_deg(theta_deg - face[0])))


def describe(theta_deg: float, mounting: Mounting, target: str | None) -> str:
    compass = compass_word(theta_deg)
    facing = f"facing {target} (map {compass})" if target else f"facing map {compass}"
    if mounting.reference_deg is None:
        where = "inside a wall" if mounting.kind == "enclosed" else "no wall within"
        return f"{facing}; {where} {PROBE_RADIUS_M:g} m"
    reference_deg, reference = _reference(theta_deg, mounting)
    offset = wrap_deg(theta_deg - reference_deg)
    if abs(offset) < ALONG_DEG:
        return f"{facing}, along {reference}"
    side = "left" if offset > 0 else "right"
    return f"{facing}, {abs(offset):.0f}° {side} of {reference}"
