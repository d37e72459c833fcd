"""What the localiser needs from a map, as a small protocol, plus a map-less stand-in.

The localiser asks a map three things: its extent, whether points are free space (particles
inside walls are implausible, global initialisation samples free space) and its walls (a wall
between a beacon and the robot means no range is expected; the sight lines are cast by
:func:`beaconnav.geometry.beacon_sight_clear`, as everywhere else). Anything with these
members works: a ``beaconnav.maps.FloorPlan`` through :class:`FloorPlanMap`, or the tiny fakes
the tests build.

Line of sight is asked once per beacon for the cells of a raster
(``beaconnav.localize.coverage.Visibility``), never per particle per update: that keeps
walls out of the hot loop.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from beaconnav._types import BoolArray, FloatArray
from beaconnav.maps.floorplan import FloorPlan


@runtime_checkable
class LocalizerMap(Protocol):
    """The part of a map the localiser uses (metres, map frame)."""

    def bounds(self) -> tuple[float, float, float, float]:
        """``(x_min_m, y_min_m, x_max_m, y_max_m)`` of the mapped area."""
        ...

    def is_free(self, points_xy: FloatArray) -> BoolArray:
        """For ``(n, 2)`` points: True where a robot may stand."""
        ...

    @property
    def walls(self) -> FloatArray:
        """Segments that block sight lines, ``(w, 4)``: ``x0, y0, x1, y1`` in metres."""
        ...


@dataclass(frozen=True)
class BoxMap:
    """An empty rectangle: what the localiser assumes when it is given no map."""

    x_min_m: float
    y_min_m: float
    x_max_m: float
    y_max_m: float

    def bounds(self) -> tuple[float, float, float, float]:
        return (self.x_min_m, self.y_min_m, self.x_max_m, self.y_max_m)

    def is_free(self, points_xy: FloatArray) -> BoolArray:
        x = points_xy[:, 0]
        y = points_xy[:, 1]
        inside: BoolArray = (
            (x >= self.x_min_m) & (x <= self.x_max_m) & (y >= self.y_min_m) & (y <= self.y_max_m)
        )
        return inside

    @property
    def walls(self) -> FloatArray:
        return np.zeros((0, 4), dtype=np.float64)


class FreeSpaceSampler:
    """Uniform draws from a map's free space through the list of its free cells.

    Rejection sampling over the bounds fails on ROS SLAM maps, whose free space can be a few
    per cent of a padded image; drawing a free cell first (each with equal probability), then
    a point inside it, costs the same on any map. Points that the map's exact test puts in a
    wall (a cell cut by a wall) are drawn again inside the same cell a few times and fall back
    to the cell centre, which the raster found free.
    """

    def __init__(
        self, area: LocalizerMap, cell_m: float = 0.05, max_cells: int = 1_000_000
    ) -> None:
        x_min, y_min, x_max, y_max = area.bounds()
        cell_m = max(cell_m, math.sqrt((x_max - x_min) * (y_max - y_min) / max_cells))
        centres, _origin, _shape = raster_centres(area, cell_m)
        self.area = area
        self.cell_m = cell_m
        self.centres: FloatArray = centres[area.is_free(centres)]
        if len(self.centres) == 0:
            raise ValueError("the map has no free space to place particles in")

    @property
    def free_area_m2(self) -> float:
        return float(len(self.centres)) * self.cell_m * self.cell_m

    def sample(self, count: int, rng: np.random.Generator, retries: int = 4) -> FloatArray:
        chosen = self.centres[rng.integers(0, len(self.centres), count)]
        half = 0.5 * self.cell_m
        points = chosen + rng.uniform(-half, half, (count, 2))
        bad = ~self.area.is_free(points)
        for _ in range(retries):
            if not bad.any():
                break
            points[bad] = chosen[bad] + rng.uniform(-half, half, (int(bad.sum()), 2))
            bad[bad] = ~self.area.is_free(points[bad])
        points[bad] = chosen[bad]
        return points


def raster_centres(
    area: LocalizerMap, cell_m: float
) -> tuple[FloatArray, tuple[float, float], tuple[int, int]]:
    """Cell centres ``(rows*cols, 2)`` of a raster over the map bounds, its origin and shape."""
    x_min, y_min, x_max, y_max = area.bounds()
    cols = max(1, int(np.ceil((x_max - x_min) / cell_m)))
    rows = max(1, int(np.ceil((y_max - y_min) / cell_m)))
    xs = x_min + (np.arange(cols) + 0.5) * cell_m
    ys = y_min + (np.arange(rows) + 0.5) * cell_m
    grid_x, grid_y = np.meshgrid(xs, ys)
    centres = np.column_stack((grid_x.ravel(), grid_y.ravel()))
    return centres, (x_min, y_min), (rows, cols)


class FloorPlanMap:
    """Adapter: a ``beaconnav.maps.FloorPlan`` (occupancy grid + wall segments) as a
    :class:`LocalizerMap`. Free space uses the plan's full-precision test; walls are the
    plan's wall segments."""

    def __init__(self, plan: FloorPlan) -> None:
        self.plan = plan

    def bounds(self) -> tuple[float, float, float, float]:
        x_min, y_min, x_max, y_max = self.plan.bounds
        return (float(x_min), float(y_min), float(x_max), float(y_max))

    def is_free(self, points_xy: FloatArray) -> BoolArray:
        free: BoolArray = np.asarray(self.plan.is_free_point(points_xy), dtype=bool)
        return free

    @property
    def walls(self) -> FloatArray:
        walls: FloatArray = np.asarray(self.plan.walls, dtype=np.float64).reshape(-1, 4)
        return walls
