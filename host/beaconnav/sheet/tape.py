"""Two tape-measure distances per beacon, from wall corners an installer can find on site.

A beacon's position is pinned by its distances to two fixed points: a corner of the walls
(``FloorPlan.corner_xy``) that is visible from the beacon, so a tape can be stretched straight
between them. Of the visible corners within :data:`MAX_TAPE_M`, the pair chosen minimises the
position error the two tapes leave,

    err = sqrt(sigma(d1)^2 + sigma(d2)^2) / |sin(alpha)|,

where ``alpha`` is the angle between the two tape lines at the beacon and
``sigma(d) = TAPE_SIGMA0_M + TAPE_SIGMA_PER_M * d`` models a tape read by one person (longer
tapes sag and drift). Lines meeting at near 0 or 180 degrees are ill conditioned: a millimetre
along the tape moves the fix far across it. A pair with ``alpha`` outside
:data:`MIN_ANGLE_DEG` .. 180 - :data:`MIN_ANGLE_DEG` is never chosen; a beacon without such a
pair gets a warning on the sheet instead.

Two circles meet twice: the second crossing is the beacon mirrored in the line through the two
corners. A pair whose second crossing lies in free space (where an installer could take it)
scores :data:`AMBIGUITY_PENALTY` times worse, and the sheet says so if it is still chosen.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from beaconnav._types import BoolArray, FloatArray
from beaconnav.geometry import line_of_sight, walls_near
from beaconnav.maps.floorplan import FloorPlan

#: Longest tape considered first (a common 8 m tape measure) ...
MAX_TAPE_M = 8.0
#: ... and, where no pair is within that, a surveyor's long tape.
LONG_TAPE_M = 20.0
#: Corners closer than this are the beacon's own mounting corner, not a reference.
MIN_TAPE_M = 0.3
#: The two tape lines must meet at between this and 180 minus this degrees.
MIN_ANGLE_DEG = 30.0
TAPE_SIGMA0_M = 0.002
TAPE_SIGMA_PER_M = 0.001
#: Factor on the score of a pair whose second crossing lies in free space.
AMBIGUITY_PENALTY = 1.5
#: Sight lines stop this far short of both ends: a corner lies on the walls that make it, and
#: a beacon on a wall corner too, and touching a wall counts as blocked.
END_CLEARANCE_M = 0.02


@dataclass(frozen=True)
class Tape:
    corner_xy: tuple[float, float]
    distance_m: float


@dataclass(frozen=True)
class TapePair:
    tapes: tuple[Tape, Tape]
    angle_deg: float  # between the two tape lines at the beacon
    error_m: float  # the selection score above, for the chosen pair
    mirror_xy: tuple[float, float]
    mirror_in_free_space: bool


def _tape_sigma_m(distance_m: FloatArray) -> FloatArray:
    return np.asarray(TAPE_SIGMA0_M + TAPE_SIGMA_PER_M * distance_m, dtype=np.float64)


def visible_corners(
    plan: FloorPlan, beacon_xy: tuple[float, float], max_tape_m: float = MAX_TAPE_M
) -> FloatArray:
    """Corners (n, 2) within tape reach and in line of sight of ``beacon_xy``."""
    here = np.asarray(beacon_xy, dtype=np.float64)
    corners = np.asarray(plan.corner_xy, dtype=np.float64).reshape(-1, 2)
    if corners.shape[0] == 0:
        return corners
    offset = corners - here
    distance = np.hypot(offset[:, 0], offset[:, 1])
    near = (distance >= MIN_TAPE_M) & (distance <= max_tape_m)
    corners, offset, distance = corners[near], offset[near], distance[near]
    if corners.shape[0] == 0:
        return corners
    unit = offset / distance[:, None]
    local_walls = walls_near(plan.walls, here, max_tape_m)
    visible = np.zeros(corners.shape[0], dtype=np.bool_)
    # Each tape line runs between two points just off its ends, both of which must be in free
    # space or on its edge: a tape laid along a wall face (from a beacon in a room's corner to
    # the next corner along the wall) has free floor on one side only.
    starts = here + END_CLEARANCE_M * unit
    ends = corners - END_CLEARANCE_M * unit
    step_m = 0.5 * plan.resolution_m
    for index in range(corners.shape[0]):
        if not line_of_sight(starts[index], ends[index : index + 1], local_walls)[0]:
            continue
        # Walls are the edges of free space: a line that never crosses one may still run
        # through solid wall (entering at a corner). Every point along it must be free floor
        # or on its edge.
        count = max(2, int(np.ceil(float(distance[index]) / step_m)) + 1)
        along = np.linspace(0.0, 1.0, count)[:, None]
        points = starts[index] + along * (ends[index] - starts[index])
        directions = np.repeat(unit[index : index + 1], count, axis=0)
        visible[index] = bool(np.all(_free_or_edge(plan, points, directions)))
    return np.asarray(corners[visible], dtype=np.float64)


def _free_or_edge(plan: FloorPlan, points: FloatArray, unit: FloatArray) -> BoolArray:
    """Free at the point, or a hair to either side of the tape line through it."""
    side = END_CLEARANCE_M * np.stack([-unit[:, 1], unit[:, 0]], axis=1)
    return np.asarray(
        plan.is_free_point(points)
        | plan.is_free_point(points + side)
        | plan.is_free_point(points - side)
    )


def best_tape_pair(
    plan: FloorPlan, beacon_xy: tuple[float, float], max_tape_m: float = MAX_TAPE_M
) -> TapePair | None:
    """The best-conditioned pair of visible corners within ``max_tape_m``, or None."""
    corners = visible_corners(plan, beacon_xy, max_tape_m)
    if corners.shape[0] < 2:
        return None
    here = np.asarray(beacon_xy, dtype=np.float64)
    offset = corners - here
    distance = np.hypot(offset[:, 0], offset[:, 1])
    unit = offset / distance[:, None]
    sigma = _tape_sigma_m(distance)
    sine = np.abs(unit[:, None, 0] * unit[None, :, 1] - unit[:, None, 1] * unit[None, :, 0])
    with np.errstate(divide="ignore"):
        error = np.sqrt(sigma[:, None] ** 2 + sigma[None, :] ** 2) / sine
    error[sine < math.sin(math.radians(MIN_ANGLE_DEG))] = np.inf
    np.fill_diagonal(error, np.inf)
    # Between pairs of similar conditioning, prefer one whose second crossing is not open floor.
    first_index, second_index = np.nonzero(np.isfinite(error))
    if first_index.size:
        mirrors = _reflect_many(here, corners[first_index], corners[second_index])
        ambiguous = plan.is_free_point(mirrors)
        error[first_index[ambiguous], second_index[ambiguous]] *= AMBIGUITY_PENALTY
    first, second = np.unravel_index(int(np.argmin(error)), error.shape)
    if not math.isfinite(float(error[first, second])):
        return None
    # Deterministic order: the nearer corner first.
    if distance[second] < distance[first]:
        first, second = second, first
    cosine = float(np.clip(np.dot(unit[first], unit[second]), -1.0, 1.0))
    mirror = _reflect(here, corners[first], corners[second])
    return TapePair(
        tapes=(
            Tape((float(corners[first, 0]), float(corners[first, 1])), float(distance[first])),
            Tape((float(corners[second, 0]), float(corners[second, 1])), float(distance[second])),
        ),
        angle_deg=math.degrees(math.acos(cosine)),
        error_m=float(error[first, second]),
        mirror_xy=(float(mirror[0]), float(mirror[1])),
        mirror_in_free_space=bool(plan.is_free_point(mirror.reshape(1, 2))[0]),
    )


def _reflect_many(point: FloatArray, a: FloatArray, b: FloatArray) -> FloatArray:
    """``point`` mirrored in each line through ``a[i]`` and ``b[i]`` (n, 2)."""
    direction = b - a
    direction = direction / np.hypot(direction[:, 0], direction[:, 1])[:, None]
    along = np.sum((point - a) * direction, axis=1)
    foot = a + along[:, None] * direction
    return np.asarray(2.0 * foot - point, dtype=np.float64)


def _reflect(point: FloatArray, a: FloatArray, b: FloatArray) -> FloatArray:
    """``point`` mirrored in the line through ``a`` and ``b``."""
    mirrored: FloatArray = _reflect_many(point, a.reshape(1, 2), b.reshape(1, 2))[0]
    return mirrored
