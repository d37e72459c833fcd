"""Where a beacon can be heard: the deployment's coverage shape, and walls when a map is given.

The shape (``deployment.model``: triangle or disc) and the sight lines are
:mod:`beaconnav.geometry`'s, the same as placement and the simulator use. Coverage and walls
are evaluated once per beacon on a raster (``visibility_cell_m``) and looked up per particle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import cast

import numpy as np

from beaconnav._types import BoolArray, Float32Array, FloatArray, IndexArray, IntArray, UInt8Array
from beaconnav.deployment import Deployment
from beaconnav.geometry import CoverageShape, beacon_covers, shape_for
from beaconnav.localize import kernels
from beaconnav.localize.maps import BoxMap, LocalizerMap, raster_centres


@dataclass(frozen=True)
class BeaconTable:
    """The deployment's beacons as arrays, indexed 0..n-1 (``index_of`` maps ids)."""

    ids: IntArray
    x_m: FloatArray
    y_m: FloatArray
    theta_deg: FloatArray
    height_m: FloatArray
    shape: CoverageShape

    @classmethod
    def from_deployment(cls, deployment: Deployment) -> BeaconTable:
        beacons = deployment.beacons
        return cls(
            ids=np.array([b.id for b in beacons], dtype=np.int64),
            x_m=np.array([b.x for b in beacons], dtype=np.float64),
            y_m=np.array([b.y for b in beacons], dtype=np.float64),
            theta_deg=np.array([b.theta_deg for b in beacons], dtype=np.float64),
            height_m=np.array(
                [0.0 if b.height_m is None else b.height_m for b in beacons], dtype=np.float64
            ),
            shape=shape_for(deployment.model),
        )

    def __len__(self) -> int:
        return len(self.ids)

    @property
    def max_range_m(self) -> float:
        """Radius about a beacon that holds its whole coverage shape."""
        return self.shape.reach_m

    def index_of(self) -> dict[int, int]:
        return {int(beacon_id): index for index, beacon_id in enumerate(self.ids)}

    def positions(self) -> FloatArray:
        return np.column_stack((self.x_m, self.y_m))

    def position(self, index: int) -> tuple[float, float]:
        return (float(self.x_m[index]), float(self.y_m[index]))

    def covers(self, index: int, x_m: FloatArray, y_m: FloatArray) -> BoolArray:
        """Geometric coverage of beacon ``index`` at points (no walls)."""
        return self.shape.covers(
            self.position(index), float(self.theta_deg[index]), np.column_stack((x_m, y_m))
        )

    def heard(
        self, index: int, x_m: FloatArray, y_m: FloatArray, area: LocalizerMap | None = None
    ) -> BoolArray:
        """Coverage of beacon ``index`` at points, and line of sight past ``area``'s walls."""
        points = np.column_stack((x_m, y_m))
        walls = area.walls if area is not None else ()
        return beacon_covers(
            self.shape, self.position(index), float(self.theta_deg[index]), points, walls
        )

    def default_area(self, margin_m: float | None = None) -> BoxMap:
        """The rectangle around all beacons grown by the coverage range: the map-less world."""
        margin = self.max_range_m if margin_m is None else margin_m
        return BoxMap(
            float(self.x_m.min() - margin),
            float(self.y_m.min() - margin),
            float(self.x_m.max() + margin),
            float(self.y_m.max() + margin),
        )


#: Largest raster (cells, with the border) for which :meth:`Visibility.visible_in_box` keeps
#: summed-area tables (4 bytes a cell per beacon).
BOX_TABLE_MAX_CELLS = 1_000_000


class Visibility:
    """Beacon visibility (coverage model, and walls when a map is given) on a raster.

    The raster covers the map bounds (or the rectangle around the beacons) with a one-cell
    border that is neither free nor visible, so particles that wander off the world are
    implausible rather than an indexing error. The filter computes each particle's cell once
    per prediction (:meth:`cells`) and then needs one ``take`` per beacon and measurement.
    """

    def __init__(
        self,
        beacons: BeaconTable,
        area: LocalizerMap | None = None,
        cell_m: float = 0.05,
        max_cells: int = 2_000_000,
    ) -> None:
        self.beacons = beacons
        self.area: LocalizerMap = area if area is not None else beacons.default_area()
        x_min, y_min, x_max, y_max = self.area.bounds()
        cell_m = max(cell_m, math.sqrt((x_max - x_min) * (y_max - y_min) / max_cells))
        centres, origin, (rows, cols) = raster_centres(self.area, cell_m)
        self.cell_m = cell_m
        self.origin_xy = origin
        self.rows = rows
        self.cols = cols
        x = centres[:, 0]
        y = centres[:, 1]
        self._visible = np.zeros((len(beacons), (rows + 2) * (cols + 2)), dtype=np.uint8)
        for index in range(len(beacons)):
            self._visible[index] = self._padded(beacons.heard(index, x, y, self.area))
        self._free = self._padded(self.area.is_free(centres)).astype(bool)
        self._log_tables: dict[tuple[float, float], Float32Array] = {}
        self._box_tables: dict[int, IntArray] = {}

    def log_probability_raster(self, if_hidden: float, if_visible: float) -> Float32Array:
        """Per beacon and cell: ``log(if_visible)`` where visible, ``log(if_hidden)`` elsewhere.

        The filter's detection / miss terms as one ``take`` per measurement (float32: the
        values are O(1) logs, single precision is plenty).
        """
        key = (if_hidden, if_visible)
        table = self._log_tables.get(key)
        if table is None:
            logs = np.log(np.array([if_hidden, if_visible], dtype=np.float64)).astype(np.float32)
            table = logs[self._visible]
            self._log_tables[key] = table
        return table

    def _padded(self, values: BoolArray) -> UInt8Array:
        grid = np.zeros((self.rows + 2, self.cols + 2), dtype=np.uint8)
        grid[1:-1, 1:-1] = values.reshape(self.rows, self.cols)
        flat: UInt8Array = grid.ravel()
        return flat

    def cells(self, x_m: FloatArray | Float32Array, y_m: FloatArray | Float32Array) -> IndexArray:
        """Flat raster index per point (the border cell for points outside the raster)."""
        inv = 1.0 / self.cell_m
        scale = np.array(
            [inv, 1.0 - self.origin_xy[0] * inv, 1.0 - self.origin_xy[1] * inv], dtype=x_m.dtype
        )
        flat: IndexArray = np.empty(len(x_m), dtype=np.intp)
        kernels.raster_cells(x_m, y_m, scale, self.rows, self.cols, flat)
        return flat

    def cell_box(
        self, x_m: FloatArray | Float32Array, y_m: FloatArray | Float32Array
    ) -> tuple[int, int, int, int]:
        """First and last row and column (padded raster, inclusive) of the points' cells:
        :meth:`cells` is monotonic in x and y, so the cells of the extremes bound them all
        (computed by :meth:`cells` itself, in the points' precision)."""
        x_low, x_high, y_low, y_high = kernels.extremes(x_m, y_m)
        corners_x = cast("FloatArray | Float32Array", np.array([x_low, x_high], dtype=x_m.dtype))
        corners_y = cast("FloatArray | Float32Array", np.array([y_low, y_high], dtype=y_m.dtype))
        low, high = (int(c) for c in self.cells(corners_x, corners_y))
        width = self.cols + 2
        return low // width, high // width, low % width, high % width

    def _box_holds(self, key: int, box: tuple[int, int, int, int]) -> bool | None:
        """True if every cell of ``box`` (from :meth:`cell_box`) is set in raster ``key``
        (a beacon index, or -1 for free space), False if none is, None if some are: four
        lookups in the raster's summed-area table (made on first use; None for rasters
        larger than ``BOX_TABLE_MAX_CELLS``, whose tables would cost too much memory)."""
        table = self._box_tables.get(key)
        if table is None:
            if (self.rows + 2) * (self.cols + 2) > BOX_TABLE_MAX_CELLS:
                return None
            raster = self._free if key < 0 else self._visible[key]
            grid = raster.reshape(self.rows + 2, self.cols + 2).astype(np.int32)
            table = np.zeros((self.rows + 3, self.cols + 3), dtype=np.int32)
            np.cumsum(np.cumsum(grid, axis=0), axis=1, out=table[1:, 1:])
            self._box_tables[key] = table
        row0, row1, col0, col1 = box
        count = int(
            table[row1 + 1, col1 + 1]
            - table[row0, col1 + 1]
            - table[row1 + 1, col0]
            + table[row0, col0]
        )
        if count == 0:
            return False
        if count == (row1 - row0 + 1) * (col1 - col0 + 1):
            return True
        return None

    def visible_in_box(self, index: int, box: tuple[int, int, int, int]) -> bool | None:
        """Beacon ``index`` visible from every cell of ``box`` (True), from none (False)?"""
        return self._box_holds(index, box)

    def free_in_box(self, box: tuple[int, int, int, int]) -> bool | None:
        """Every cell of ``box`` free (True), none (False), or some (None)?"""
        return self._box_holds(-1, box)

    def visible_cells(self, index: int, cells: IndexArray) -> UInt8Array:
        looked_up: UInt8Array = self._visible[index].take(cells)
        return looked_up

    def visible(self, index: int, x_m: FloatArray, y_m: FloatArray) -> BoolArray:
        as_bool: BoolArray = self.visible_cells(index, self.cells(x_m, y_m)).astype(bool)
        return as_bool

    def free_cells(self, cells: IndexArray) -> BoolArray:
        looked_up: BoolArray = self._free.take(cells)
        return looked_up

    def free(self, x_m: FloatArray, y_m: FloatArray) -> BoolArray:
        return self.free_cells(self.cells(x_m, y_m))
