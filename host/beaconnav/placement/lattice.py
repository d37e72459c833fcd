"""Triangular-lattice anchor layouts (Lasla, Younis, Ouadjaout, Badache, ICC 2015).

* **1-TLA**: disc beacons of range R on a triangular lattice of side sqrt(3) R (rows along x,
  sqrt(3) R apart in a row, rows 1.5 R apart, every other row shifted by half a side): the
  thinnest covering of the plane by discs. Over an L x W area the paper counts
  m = ceil(2 L W / (3 sqrt(3) R^2)) (``tla_count_formula``): the area divided by the area of
  one lattice cell (a hexagon of side R, 3 sqrt(3)/2 R^2). A real layout also needs the
  lattice points whose hexagon only partly overlaps the area, along its four edges
  (``triangular_lattice`` keeps every lattice point whose hexagon meets the area), which is
  why the paper's simulation uses "about 42" for 100 m x 100 m, R = 10 m, not 39.
* **2-TLA**: a second lattice, the first one shifted. ``SECOND_LAYER_OFFSETS``: ``three``
  shifts it by (0, R), onto every other vertex of the first layer's hexagons, which cuts each
  first-layer hexagon into three equal rhombi (the paper's optimum, E[X] = sqrt(3)/2 R^2);
  ``four`` shifts it by (0, 1.5 R), the best four-way cut (two pieces of 5 sqrt(3)/8 R^2, two
  of sqrt(3)/8 R^2; E[X] = 13 / (8 sqrt(3)) R^2).
* ``hexagon_expected_area``: E[X] = sum x_i^2 / T inside one first-layer hexagon, the pieces
  measured by sampling (the paper's hexagon approximation of the discs).

* ``snap_to_candidates`` / ``lattice_start_poses``: a lattice as a search's start, each
  lattice point at the nearest candidate mounting point (``place --start lattice``, and the
  route min-max annealing's start).

Coordinates in metres; the lattice origin is the area's lower-left corner plus ``offset_xy``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from beaconnav._types import BoolArray, FloatArray, IntArray
from beaconnav.errors import BeaconnavError
from beaconnav.geometry import DiscCoverage, beacon_covers
from beaconnav.maps.floorplan import FloorPlan

SQRT3 = math.sqrt(3.0)

#: 2-TLA shifts in units of R.
SECOND_LAYER_OFFSETS: dict[str, tuple[float, float]] = {
    "three": (0.0, 1.0),
    "four": (0.0, 1.5),
}


def tla_count_formula(length_m: float, width_m: float, range_m: float) -> int:
    """The paper's equation (1): ceil(2 L W / (3 sqrt(3) R^2))."""
    return math.ceil(2.0 * length_m * width_m / (3.0 * SQRT3 * range_m * range_m) - 1e-12)


def hexagon_xy(centre_xy: npt.ArrayLike, range_m: float) -> FloatArray:
    """The lattice cell (Voronoi hexagon, circumradius R, a vertex straight up) (6, 2)."""
    centre = np.asarray(centre_xy, dtype=np.float64).reshape(2)
    angles = np.deg2rad(90.0 + 60.0 * np.arange(6))
    return np.asarray(
        centre + range_m * np.stack([np.cos(angles), np.sin(angles)], axis=1), dtype=np.float64
    )


def triangular_lattice(
    bounds: tuple[float, float, float, float],
    range_m: float,
    offset_xy: tuple[float, float] = (0.0, 0.0),
) -> FloatArray:
    """Lattice points (n, 2) of side sqrt(3) R whose hexagon cell meets the rectangle.

    The hexagons (side R) tile the plane and each lies inside its beacon's disc, so the
    kept beacons cover every point of the rectangle.
    """
    if not range_m > 0:
        raise ValueError(f"range_m must be > 0, not {range_m}")
    x_min, y_min, x_max, y_max = bounds
    side = SQRT3 * range_m
    row_step = 1.5 * range_m
    ox = x_min + offset_xy[0]
    oy = y_min + offset_xy[1]
    first_row = math.floor((y_min - range_m - oy) / row_step) - 1
    last_row = math.ceil((y_max + range_m - oy) / row_step) + 1
    points: list[tuple[float, float]] = []
    half = side / 2.0
    for row in range(first_row, last_row + 1):
        y = oy + row * row_step
        shift = half if row % 2 else 0.0
        first_col = math.floor((x_min - side - ox - shift) / side) - 1
        last_col = math.ceil((x_max + side - ox - shift) / side) + 1
        for col in range(first_col, last_col + 1):
            x = ox + shift + col * side
            if _hexagon_meets_box(x, y, range_m, bounds):
                points.append((x, y))
    return np.asarray(points, dtype=np.float64).reshape(-1, 2)


def _hexagon_meets_box(
    x: float, y: float, range_m: float, bounds: tuple[float, float, float, float]
) -> bool:
    """A pointy-top hexagon (circumradius R) and the box share interior (touching is not)."""
    x_min, y_min, x_max, y_max = bounds
    half_width = SQRT3 / 2.0 * range_m
    eps = 1e-9 * max(1.0, range_m)
    if x + half_width <= x_min + eps or x - half_width >= x_max - eps:
        return False
    if y + range_m <= y_min + eps or y - range_m >= y_max - eps:
        return False
    # Separating axes of the hexagon's slanted edges (normals at 60 and 120 deg; the
    # apothem sqrt(3)/2 R is the hexagon's half extent along them).
    corners = np.array([[x_min, y_min], [x_max, y_min], [x_max, y_max], [x_min, y_max]])
    for normal in (np.array([0.5, SQRT3 / 2.0]), np.array([-0.5, SQRT3 / 2.0])):
        projection = (corners - np.array([x, y])) @ normal
        if projection.min() >= half_width - eps or projection.max() <= -half_width + eps:
            return False
    return True


def prune_redundant(
    points_xy: FloatArray,
    bounds: tuple[float, float, float, float],
    range_m: float,
    check_spacing_m: float | None = None,
) -> FloatArray:
    """Drop lattice points whose disc is not needed to cover the rectangle.

    Coverage is checked on a raster of the rectangle (its edges included) with spacing
    ``check_spacing_m`` (default R / 20); points are tried from the farthest outside the
    rectangle inwards and dropped when every raster point stays covered without them.
    """
    spacing = range_m / 20.0 if check_spacing_m is None else check_spacing_m
    x_min, y_min, x_max, y_max = bounds
    xs = np.linspace(x_min, x_max, max(2, math.ceil((x_max - x_min) / spacing) + 1))
    ys = np.linspace(y_min, y_max, max(2, math.ceil((y_max - y_min) / spacing) + 1))
    grid = np.stack(np.meshgrid(xs, ys), axis=-1).reshape(-1, 2)
    reach2 = (range_m * (1.0 + 1e-6)) ** 2
    covers = np.sum((grid[None, :, :] - points_xy[:, None, :]) ** 2, axis=2) <= reach2
    count = covers.sum(axis=0)
    if np.any(count == 0):
        raise ValueError("the lattice does not cover the rectangle")
    centre = np.array([(x_min + x_max) / 2.0, (y_min + y_max) / 2.0])
    half = np.array([(x_max - x_min) / 2.0, (y_max - y_min) / 2.0])
    outside = np.max(np.abs(points_xy - centre) - half, axis=1)
    keep = np.ones(len(points_xy), dtype=bool)
    for index in np.argsort(-outside, kind="stable"):
        if np.all(count[covers[index]] >= 2):
            keep[index] = False
            count -= covers[index]
    return np.asarray(points_xy[keep], dtype=np.float64)


def two_layer_lattice(
    bounds: tuple[float, float, float, float],
    range_m: float,
    pattern: str | tuple[float, float] = "three",
    offset_xy: tuple[float, float] = (0.0, 0.0),
) -> tuple[FloatArray, FloatArray]:
    """(first layer, second layer): the second shifted by ``pattern`` (a name of
    ``SECOND_LAYER_OFFSETS`` or a shift in units of R)."""
    shift = SECOND_LAYER_OFFSETS[pattern] if isinstance(pattern, str) else pattern
    first = triangular_lattice(bounds, range_m, offset_xy)
    second_offset = (offset_xy[0] + shift[0] * range_m, offset_xy[1] + shift[1] * range_m)
    second = triangular_lattice(bounds, range_m, second_offset)
    return first, second


def hexagon_expected_area(
    shift: tuple[float, float], range_m: float, samples: int, rng: np.random.Generator
) -> tuple[float, FloatArray]:
    """E[X] and the piece areas (sorted, descending) when the second layer, shifted by
    ``shift`` (units of R) from the first, cuts the first layer's hexagon around the origin.

    Each point belongs to its nearest second-layer beacon (the hexagons are Voronoi cells),
    so the pieces are the hexagon's intersections with the second layer's cells. By
    stationarity every first-layer hexagon is cut the same way, so E[X] over the whole area
    equals sum x_i^2 / hexagon area.
    """
    hexagon_area = 1.5 * SQRT3 * range_m * range_m
    # Uniform points in the hexagon: rejection from its bounding box.
    half_width = SQRT3 / 2.0 * range_m
    points = np.empty((0, 2))
    while len(points) < samples:
        box = rng.uniform([-half_width, -range_m], [half_width, range_m], size=(samples, 2))
        inside = _inside_hexagon(box, range_m)
        points = np.concatenate([points, box[inside]])
    points = points[:samples]
    second = triangular_lattice(
        (-2 * range_m, -2 * range_m, 2 * range_m, 2 * range_m),
        range_m,
        (2 * range_m + shift[0] * range_m, 2 * range_m + shift[1] * range_m),
    )
    distance2 = np.sum((points[:, None, :] - second[None, :, :]) ** 2, axis=2)
    nearest = np.argmin(distance2, axis=1)
    counts = np.bincount(nearest, minlength=len(second))
    pieces = counts[counts > 0] / samples * hexagon_area
    expected = float(np.sum(pieces * pieces) / hexagon_area)
    return expected, np.sort(pieces)[::-1]


def _inside_hexagon(points: FloatArray, range_m: float) -> BoolArray:
    x = np.abs(points[:, 0])
    y = np.abs(points[:, 1])
    half_width = SQRT3 / 2.0 * range_m
    return np.asarray((x <= half_width) & (y <= range_m - x / SQRT3), dtype=np.bool_)


@dataclass(frozen=True)
class LatticeLayout:
    """Beacon positions of a lattice over a floor plan and how well they cover it."""

    beacon_xy: FloatArray  # (n, 2)
    layer: IntArray  # (n,) 1 or 2
    moved_m: FloatArray  # (n,) how far each point moved to reach free space
    dropped: int  # lattice points with no free space within R
    covered_fraction: FloatArray  # (layers,) free cells heard by >= 1, >= 2 beacons


def lattice_layout(
    plan: FloorPlan,
    range_m: float,
    layers: int = 1,
    pattern: str | tuple[float, float] = "three",
    offset_xy: tuple[float, float] = (0.0, 0.0),
) -> LatticeLayout:
    """A 1- or 2-TLA over the bounding box of ``plan``'s free space, for open areas.

    A lattice point outside free space moves to the nearest free cell centre within R
    (else it is dropped). Coverage is the one disc model with line of sight past the walls.
    """
    if layers not in (1, 2):
        raise BeaconnavError(f"a lattice has 1 or 2 layers, not {layers}")
    free_rows, free_cols = np.nonzero(plan.free)
    if free_rows.size == 0:
        raise BeaconnavError(f"{plan.name}: no free space to cover")
    centres = plan.cell_to_world(free_rows, free_cols)
    half = plan.resolution_m / 2.0
    bounds = (
        float(centres[:, 0].min() - half),
        float(centres[:, 1].min() - half),
        float(centres[:, 0].max() + half),
        float(centres[:, 1].max() + half),
    )
    first, second = two_layer_lattice(bounds, range_m, pattern, offset_xy)
    parts = [prune_redundant(first, bounds, range_m)]
    if layers == 2:
        parts.append(prune_redundant(second, bounds, range_m))
    points = np.concatenate(parts)
    layer = np.concatenate(
        [np.full(len(part), i + 1, dtype=np.int64) for i, part in enumerate(parts)]
    )
    inside = plan.is_free(points)
    moved = np.zeros(len(points))
    keep = np.ones(len(points), dtype=bool)
    for index in np.flatnonzero(~inside):
        distance = np.hypot(*(centres - points[index]).T)
        nearest = int(np.argmin(distance))
        if distance[nearest] <= range_m:
            moved[index] = distance[nearest]
            points[index] = centres[nearest]
        else:
            keep[index] = False
    points, layer, moved = points[keep], layer[keep], moved[keep]
    shape = DiscCoverage(max_range_m=range_m)
    heard = np.zeros(len(centres), dtype=np.int64)
    for xy in points:
        heard += beacon_covers(shape, xy, 0.0, centres, plan.walls)
    fractions = np.array([np.mean(heard >= k) for k in range(1, layers + 1)])
    return LatticeLayout(
        beacon_xy=np.asarray(points, dtype=np.float64),
        layer=layer,
        moved_m=moved,
        dropped=int(np.sum(~keep)),
        covered_fraction=fractions,
    )


def snap_to_candidates(
    points_xy: npt.ArrayLike,
    candidate_xy: npt.ArrayLike,
    n: int,
    location: npt.ArrayLike | None = None,
    preference: npt.ArrayLike | None = None,
    conflict: npt.ArrayLike | None = None,
) -> IntArray:
    """A lattice layout as ``n`` candidate poses: a search's start (Lasla et al.'s lattice
    where the candidates allow it).

    Each lattice point takes the nearest candidate mounting point (``location``: the mounting
    point of each pose, default one per pose), in lattice order, skipping points already
    taken or in ``conflict`` (location x location) with one taken; at a mounting point the
    pose with the highest ``preference`` (e.g. route samples it covers; ties: the lowest
    index). Too many: a spread-out subset in farthest-point order from the first; too few:
    padded with the mounting point farthest from those taken.
    """
    xy = np.asarray(candidate_xy, dtype=np.float64).reshape(-1, 2)
    k = xy.shape[0]
    loc = np.arange(k) if location is None else np.asarray(location, dtype=np.int64).reshape(k)
    pref = np.zeros(k) if preference is None else np.asarray(preference, dtype=np.float64)
    n_loc = int(loc.max()) + 1 if k else 0
    clash = np.eye(n_loc, dtype=bool) if conflict is None else np.asarray(conflict, dtype=bool)
    # One representative pose per mounting point: the most preferred, then the lowest index.
    order = np.lexsort((np.arange(k), -pref))
    pose_of = np.full(n_loc, -1, dtype=np.int64)
    for pose in order[::-1]:
        pose_of[loc[pose]] = pose
    places = np.flatnonzero(pose_of >= 0)
    place_xy = xy[pose_of[places]]
    points = np.asarray(points_xy, dtype=np.float64).reshape(-1, 2)
    picked: list[int] = []  # mounting points
    if places.size and points.size:
        distance = np.hypot(*(points[:, None, :] - place_xy[None]).transpose(2, 0, 1))
        for nearest in np.argmin(distance, axis=1):
            place = int(places[nearest])
            if not clash[place, picked].any():
                picked.append(place)
    if not picked and places.size:
        picked = [int(places[0])]

    def gaps(taken: list[int]) -> FloatArray:
        taken_xy = xy[pose_of[taken]]
        far = np.min(np.hypot(*(place_xy[:, None, :] - taken_xy[None]).transpose(2, 0, 1)), axis=1)
        far[clash[np.ix_(places, np.asarray(taken, dtype=np.int64))].any(axis=1)] = -1.0
        return np.asarray(far, dtype=np.float64)

    while len(picked) < n:
        far = gaps(picked)
        best = int(np.argmax(far))
        if far[best] < 0:
            break  # every mounting point left conflicts with one taken
        picked.append(int(places[best]))
    if len(picked) > n:
        keep = [picked[0]]
        rest = picked[1:]
        while len(keep) < n:
            rest_xy = xy[pose_of[rest]]
            far = np.min(
                np.hypot(*(rest_xy[:, None, :] - xy[pose_of[keep]][None]).transpose(2, 0, 1)),
                axis=1,
            )
            keep.append(rest.pop(int(np.argmax(far))))
        picked = keep
    return np.asarray(pose_of[picked], dtype=np.int64)


def lattice_start_poses(
    sample_xy: npt.ArrayLike,
    candidate_xy: npt.ArrayLike,
    location: npt.ArrayLike,
    covers: npt.ArrayLike,
    n: int,
    range_m: float,
    layers: int = 1,
    pattern: str | tuple[float, float] = "three",
    conflict: npt.ArrayLike | None = None,
) -> list[int]:
    """``place --start lattice``: a 1- or 2-TLA of range ``range_m`` over the bounding box of
    the route samples, snapped to the candidate poses (:func:`snap_to_candidates`; at each
    mounting point the pose that covers the most samples). Fewer than ``n`` poses when the
    conflicts leave too few mounting points."""
    if layers not in (1, 2):
        raise BeaconnavError(f"a lattice has 1 or 2 layers, not {layers}")
    samples = np.asarray(sample_xy, dtype=np.float64).reshape(-1, 2)
    bounds = (
        float(samples[:, 0].min()),
        float(samples[:, 1].min()),
        float(samples[:, 0].max()),
        float(samples[:, 1].max()),
    )
    first, second = two_layer_lattice(bounds, range_m, pattern)
    points = first if layers == 1 else np.concatenate([first, second])
    heard = np.asarray(covers, dtype=bool).sum(axis=1)
    poses = snap_to_candidates(points, candidate_xy, n, location, heard, conflict)
    return [int(pose) for pose in poses]
