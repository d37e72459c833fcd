"""The one map type every part of placement uses: an occupancy grid plus wall segments.

Grid convention: ``free[row, col]`` with row 0 at the *bottom* (``y = origin_y``) so that
``row`` grows with ``y`` (a ROS image is stored top row first; the readers flip it). Cell
``(row, col)`` covers ``[origin_x + col*res, origin_x + (col+1)*res) x
[origin_y + row*res, origin_y + (row+1)*res)``. ``cell_state`` holds ``FREE``, ``OCCUPIED`` or
``UNKNOWN`` per cell; anything not free is an obstacle for routing.

Walls (``walls``: (w, 4) array of ``x0, y0, x1, y1`` in metres) block line of sight. For grid
maps they are the boundaries between free and not-free cells (merged into straight runs);
for plain YAML floor plans they are the drawn polylines.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from beaconnav._types import BoolArray, FloatArray, Int8Array, IntArray

FREE, OCCUPIED, UNKNOWN = 0, 1, 2


@dataclass
class FloorPlan:
    cell_state: Int8Array
    resolution_m: float
    origin_xy: tuple[float, float]
    walls: FloatArray
    #: Wall corners: candidate mounting points (grid: lattice vertices where a 2x2 block of
    #: cells has exactly 1 or 3 free cells; plain maps: polyline vertices).
    corner_xy: FloatArray
    source: Path | None = None
    #: Plain-format geometry, kept so that a plain map writes back as drawn.
    wall_polylines: list[FloatArray] | None = None
    free_polygons: list[dict[str, Any]] | None = None
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def free(self) -> BoolArray:
        return np.asarray(self.cell_state == FREE)

    @property
    def shape(self) -> tuple[int, int]:
        rows, cols = self.cell_state.shape
        return int(rows), int(cols)

    @property
    def size_m(self) -> tuple[float, float]:
        rows, cols = self.shape
        return cols * self.resolution_m, rows * self.resolution_m

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """``(x_min, y_min, x_max, y_max)`` of the grid in metres."""
        width, height = self.size_m
        return (
            self.origin_xy[0],
            self.origin_xy[1],
            self.origin_xy[0] + width,
            self.origin_xy[1] + height,
        )

    def known_bounds(self, margin_m: float = 0.5) -> tuple[float, float, float, float]:
        """``(x_min, y_min, x_max, y_max)`` of the cells that are not unknown, widened by
        ``margin_m`` and clipped to the grid: what a picture shows (a SLAM map is mostly
        unknown padding). The whole grid when every cell is unknown."""
        rows, cols = np.nonzero(self.cell_state != UNKNOWN)
        if rows.size == 0:
            return self.bounds
        res, (ox, oy) = self.resolution_m, self.origin_xy
        x0, y0, x1, y1 = self.bounds
        return (
            max(x0, ox + cols.min() * res - margin_m),
            max(y0, oy + rows.min() * res - margin_m),
            min(x1, ox + (cols.max() + 1) * res + margin_m),
            min(y1, oy + (rows.max() + 1) * res + margin_m),
        )

    @property
    def name(self) -> str:
        return str(self.source) if self.source is not None else "map"

    def world_to_cell(self, xy: npt.ArrayLike) -> tuple[IntArray, IntArray]:
        """(rows, cols) of the cells containing ``xy`` (n, 2); may be out of range."""
        points = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
        cols = np.floor((points[:, 0] - self.origin_xy[0]) / self.resolution_m).astype(np.int64)
        rows = np.floor((points[:, 1] - self.origin_xy[1]) / self.resolution_m).astype(np.int64)
        return rows, cols

    def cell_to_world(self, rows: npt.ArrayLike, cols: npt.ArrayLike) -> FloatArray:
        """Centres (n, 2) of cells ``(rows, cols)``."""
        row_array = np.asarray(rows, dtype=np.float64).reshape(-1)
        col_array = np.asarray(cols, dtype=np.float64).reshape(-1)
        x = self.origin_xy[0] + (col_array + 0.5) * self.resolution_m
        y = self.origin_xy[1] + (row_array + 0.5) * self.resolution_m
        return np.stack([x, y], axis=1)

    def in_bounds(self, xy: npt.ArrayLike) -> BoolArray:
        rows, cols = self.world_to_cell(xy)
        n_rows, n_cols = self.shape
        return np.asarray((rows >= 0) & (rows < n_rows) & (cols >= 0) & (cols < n_cols))

    def is_free(self, xy: npt.ArrayLike) -> BoolArray:
        """True where a point lies in a free cell (False off the map)."""
        rows, cols = self.world_to_cell(xy)
        inside = self.in_bounds(xy)
        result = np.zeros(rows.shape, dtype=np.bool_)
        result[inside] = self.cell_state[rows[inside], cols[inside]] == FREE
        return result

    def is_free_point(self, xy: npt.ArrayLike) -> BoolArray:
        """Free-space test at full precision: the drawn free polygons for plain maps (walls
        are lines there, handled by line of sight), the grid otherwise."""
        if self.free_polygons is None:
            return self.is_free(xy)
        import shapely

        points = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
        return np.asarray(shapely.contains_xy(self.free_area, points[:, 0], points[:, 1]))

    @cached_property
    def free_area(self) -> Any:
        """Free space as a shapely geometry (plain maps: the polygons; grids: the cells)."""
        import shapely

        if self.free_polygons is not None:
            polygons = [
                shapely.Polygon(entry["outer"], entry.get("holes") or [])
                for entry in self.free_polygons
            ]
            return shapely.union_all(polygons)
        return shapely.union_all(free_cell_boxes(self))


def free_cell_boxes(plan: FloorPlan) -> list[Any]:
    """Free cells as shapely boxes, one per horizontal run of free cells."""
    import shapely

    boxes = []
    res = plan.resolution_m
    ox, oy = plan.origin_xy
    for row, starts, ends in _row_runs(plan.free):
        for start, end in zip(starts, ends, strict=True):
            boxes.append(
                shapely.box(ox + start * res, oy + row * res, ox + end * res, oy + (row + 1) * res)
            )
    return boxes


def _row_runs(mask: BoolArray) -> list[tuple[int, IntArray, IntArray]]:
    """Per row: starts and (exclusive) ends of runs of True."""
    runs = []
    for row in range(mask.shape[0]):
        padded = np.concatenate([[False], mask[row], [False]]).astype(np.int8)
        change = np.diff(padded)
        starts = np.flatnonzero(change == 1)
        ends = np.flatnonzero(change == -1)
        if starts.size:
            runs.append((row, starts, ends))
    return runs


def grid_walls(free: BoolArray, resolution_m: float, origin_xy: tuple[float, float]) -> FloatArray:
    """Boundaries between free and not-free cells as merged straight segments (w, 4).

    Outside the grid counts as not free, so free cells on the border get a wall too.
    """
    padded = np.pad(free, 1, constant_values=False)
    segments: list[FloatArray] = []
    # Horizontal lattice line y = row: between padded rows ``row`` and ``row + 1``.
    horizontal = padded[:-1, 1:-1] != padded[1:, 1:-1]  # (rows + 1, cols)
    for line, starts, ends in _row_runs(horizontal):
        segments.append(
            np.stack(
                [starts, np.full(starts.shape, line), ends, np.full(ends.shape, line)], axis=1
            ).astype(np.float64)
        )
    # Vertical lattice line x = col.
    vertical = padded[1:-1, :-1] != padded[1:-1, 1:]  # (rows, cols + 1)
    for line, starts, ends in _row_runs(vertical.T):
        segments.append(
            np.stack(
                [np.full(starts.shape, line), starts, np.full(ends.shape, line), ends], axis=1
            ).astype(np.float64)
        )
    if not segments:
        return np.zeros((0, 4))
    lattice = np.concatenate(segments)
    scale = np.array([resolution_m] * 4)
    offset = np.array([origin_xy[0], origin_xy[1], origin_xy[0], origin_xy[1]])
    return np.asarray(lattice * scale + offset, dtype=np.float64)


def grid_corners(
    free: BoolArray, resolution_m: float, origin_xy: tuple[float, float]
) -> FloatArray:
    """Lattice vertices where exactly 1 or 3 of the 4 surrounding cells are free (n, 2).

    One free cell: an inside corner of a room; three: the tip of a wall. Two diagonal free
    cells (a pinch point) are not mounting points.
    """
    padded = np.pad(free, 1, constant_values=False).astype(np.int8)
    count = padded[:-1, :-1] + padded[:-1, 1:] + padded[1:, :-1] + padded[1:, 1:]
    rows, cols = np.nonzero((count == 1) | (count == 3))
    x = origin_xy[0] + cols * resolution_m
    y = origin_xy[1] + rows * resolution_m
    return np.stack([x, y], axis=1).astype(np.float64)


def floor_plan_from_grid(
    cell_state: Int8Array,
    resolution_m: float,
    origin_xy: tuple[float, float],
    source: Path | None = None,
) -> FloorPlan:
    """A FloorPlan whose walls and corners are extracted from the grid."""
    free = cell_state == FREE
    return FloorPlan(
        cell_state=np.asarray(cell_state, dtype=np.int8),
        resolution_m=float(resolution_m),
        origin_xy=(float(origin_xy[0]), float(origin_xy[1])),
        walls=grid_walls(free, resolution_m, origin_xy),
        corner_xy=grid_corners(free, resolution_m, origin_xy),
        source=source,
    )


def floor_plan_from_text(
    text: str, resolution_m: float = 1.0, origin_xy: tuple[float, float] = (0.0, 0.0)
) -> FloorPlan:
    """A grid map drawn in characters, top line = top of the map: ``#`` occupied, ``.`` free,
    ``?`` unknown. Handy for tests and small examples."""
    lines = [line.strip() for line in text.strip().splitlines() if line.strip()]
    if not lines or len({len(line) for line in lines}) != 1:
        raise ValueError("a text map needs equally long, non-empty lines")
    codes = {"#": OCCUPIED, ".": FREE, "?": UNKNOWN}
    try:
        state = np.array([[codes[ch] for ch in line] for line in reversed(lines)], dtype=np.int8)
    except KeyError as error:
        raise ValueError(f"unknown map character {error}") from None
    return floor_plan_from_grid(state, resolution_m, origin_xy)
