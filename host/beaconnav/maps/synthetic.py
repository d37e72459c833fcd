"""Synthetic floors drawn on an occupancy grid: a small drawing canvas and a warehouse generator.

:class:`Canvas` draws walls, blocks and doors in metres on a grid (the bundled floor example,
``examples/floor/make_floor.py``, is drawn with it). :func:`generate_warehouse` draws a random
warehouse for large-floor placement and benchmarks:

* a rectangular hall (``width_m`` x ``height_m``) with outer walls and a grid of building
  columns (``column_pitch_m``) in the open areas;
* along the south wall a dock apron (``apron_m`` deep) with ``docks`` dock doors, each a
  recess in the outer wall between two short dock walls;
* north of the apron the rack area: rows of racks running north-south (``rack_depth_m`` deep,
  aisles ``aisle_min_m``..``aisle_max_m`` wide, drawn at random), each row cut into rack
  segments of ``segment_min_m``..``segment_max_m`` by cross passages ``passage_m`` wide, and
  a main cross aisle (``cross_aisle_m``) at a random height through every row;
* columns stay off the apron's dock lane (the line the route drives along the docks);
* a walled office in the north-west corner with one door.

The route (:func:`warehouse_route`) is what a fleet drives in a shift, as one path: a
serpentine through every aisle (bottom to top, then the next aisle top to bottom), then
``trips`` picking trips, each from a random dock to the far end of a random aisle and back.

Everything random comes from ``numpy.random.default_rng(seed)``: the same seed and spec give
the same map and route.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from beaconnav._types import Int8Array
from beaconnav.maps.floorplan import FREE, OCCUPIED, FloorPlan, floor_plan_from_grid
from beaconnav.maps.paths import PathSpec, Waypoint


class Canvas:
    """An occupancy grid (row 0 at y = 0) drawn on in metres; starts all free."""

    def __init__(self, width_m: float, height_m: float, resolution_m: float) -> None:
        self.resolution_m = resolution_m
        cols, rows = round(width_m / resolution_m), round(height_m / resolution_m)
        self.state: Int8Array = np.full((rows, cols), FREE, dtype=np.int8)

    def _cell(self, metres: float) -> int:
        return round(metres / self.resolution_m)

    def block(self, x0: float, y0: float, x1: float, y1: float, value: int = OCCUPIED) -> None:
        """Fill the box [x0, x1) x [y0, y1) with ``value`` (occupied unless told)."""
        c0, c1 = self._cell(x0), self._cell(x1)
        r0, r1 = self._cell(y0), self._cell(y1)
        self.state[r0:r1, c0:c1] = value

    def clear(self, x0: float, y0: float, x1: float, y1: float) -> None:
        self.block(x0, y0, x1, y1, FREE)

    def outer_walls(self, wall_m: float) -> None:
        rows, cols = self.state.shape
        width_m, height_m = cols * self.resolution_m, rows * self.resolution_m
        self.block(0, 0, width_m, wall_m)
        self.block(0, height_m - wall_m, width_m, height_m)
        self.block(0, 0, wall_m, height_m)
        self.block(width_m - wall_m, 0, width_m, height_m)

    def plan(self) -> FloorPlan:
        return floor_plan_from_grid(self.state, self.resolution_m, (0.0, 0.0))


@dataclass(frozen=True)
class WarehouseSpec:
    width_m: float = 100.0
    height_m: float = 60.0
    resolution_m: float = 0.1
    wall_m: float = 0.3
    apron_m: float = 10.0
    docks: int = 8
    dock_width_m: float = 3.5
    dock_depth_m: float = 1.5
    rack_depth_m: float = 1.2
    aisle_min_m: float = 2.8
    aisle_max_m: float = 3.6
    segment_min_m: float = 6.0
    segment_max_m: float = 14.0
    passage_m: float = 1.6
    cross_aisle_m: float = 3.0
    column_pitch_m: float = 12.0
    column_m: float = 0.5
    office_m: tuple[float, float] = (12.0, 8.0)
    trips: int = 5
    sample_spacing_m: float = 0.25
    clearance_m: float = 0.4


@dataclass(frozen=True)
class Warehouse:
    plan: FloorPlan
    path: PathSpec
    aisle_x_m: tuple[float, ...]  # centre line of each aisle
    rack_y_m: tuple[float, float]  # the rack area's south and north ends
    dock_x_m: tuple[float, ...]  # centre of each dock door
    seed: int


def _rack_row(
    canvas: Canvas, rng: np.random.Generator, spec: WarehouseSpec, x: float, y0: float, y1: float
) -> None:
    """One rack row from y0 to y1 at x, cut into segments by cross passages."""
    y = y0
    while y < y1:
        length = float(rng.uniform(spec.segment_min_m, spec.segment_max_m))
        end = min(y1, y + length)
        if end - y >= 1.0:  # no stubs shorter than one bay
            canvas.block(x, y, x + spec.rack_depth_m, end)
        y = end + spec.passage_m


def generate_warehouse(seed: int, spec: WarehouseSpec | None = None) -> Warehouse:
    """A random warehouse map and its shift route for ``seed`` (module docstring)."""
    spec = spec or WarehouseSpec()
    rng = np.random.default_rng(seed)
    canvas = Canvas(spec.width_m, spec.height_m, spec.resolution_m)
    wall = spec.wall_m
    canvas.outer_walls(wall)
    # Docks: recesses in the south wall, each flanked by two short dock walls.
    dock_pitch = (spec.width_m - 2 * wall) / spec.docks
    docks: list[float] = []
    for d in range(spec.docks):
        centre = wall + (d + 0.5) * dock_pitch
        docks.append(centre)
        half = spec.dock_width_m / 2
        canvas.clear(centre - half, 0.0, centre + half, wall)  # the door (a recess in the map)
        canvas.block(centre - half - wall, 0.0, centre - half, spec.dock_depth_m)
        canvas.block(centre + half, 0.0, centre + half + wall, spec.dock_depth_m)
    canvas.block(0, 0, spec.width_m, 0.1)  # the map stays closed behind the dock doors
    # Office in the north-west corner, door on its east wall.
    office_w, office_h = spec.office_m
    top = spec.height_m - wall
    canvas.block(wall, top - office_h - wall, wall + office_w, top - office_h)
    canvas.block(wall + office_w, top - office_h - wall, wall + office_w + wall, top)
    canvas.clear(
        wall + office_w, top - office_h / 2 - 0.5, wall + office_w + wall, top - office_h / 2 + 0.5
    )
    # Racks: rows north-south between the apron and a back aisle, east of the office.
    rack_y0 = spec.apron_m
    rack_y1 = spec.height_m - wall - 4.0
    third = (rack_y1 - rack_y0) / 3.0  # the cross aisle somewhere in the middle third
    cross = float(rng.uniform(rack_y0 + third, rack_y1 - third - spec.cross_aisle_m))
    x = wall + office_w + wall + 3.0
    aisles: list[float] = []
    x_end = spec.width_m - wall - 3.0
    while x + spec.rack_depth_m <= x_end:
        _rack_row(canvas, rng, spec, x, rack_y0, cross)
        _rack_row(canvas, rng, spec, x, cross + spec.cross_aisle_m, rack_y1)
        aisle = float(rng.uniform(spec.aisle_min_m, spec.aisle_max_m))
        if x + spec.rack_depth_m + aisle + spec.rack_depth_m <= x_end:
            aisles.append(x + spec.rack_depth_m + aisle / 2)
        x += spec.rack_depth_m + aisle
    # Building columns on a grid, only where nothing else stands (open areas).
    half_col = spec.column_m / 2
    for cx in np.arange(spec.column_pitch_m, spec.width_m - 1.0, spec.column_pitch_m):
        for cy in np.arange(spec.column_pitch_m / 2, spec.height_m - 1.0, spec.column_pitch_m):
            c0, c1 = canvas._cell(cx - half_col - 1.0), canvas._cell(cx + half_col + 1.0)
            r0, r1 = canvas._cell(cy - half_col - 1.0), canvas._cell(cy + half_col + 1.0)
            on_drive = abs(cy - spec.apron_m / 2) < half_col + 1.5  # the apron's dock lane
            if not on_drive and np.all(canvas.state[r0:r1, c0:c1] == FREE):
                canvas.block(cx - half_col, cy - half_col, cx + half_col, cy + half_col)
    plan = canvas.plan()
    path = warehouse_route(rng, spec, aisles, (rack_y0, rack_y1), docks)
    return Warehouse(plan, path, tuple(aisles), (rack_y0, rack_y1), tuple(docks), seed)


def warehouse_route(
    rng: np.random.Generator,
    spec: WarehouseSpec,
    aisles: list[float],
    rack_y: tuple[float, float],
    docks: list[float],
) -> PathSpec:
    """Serpentine through every aisle, then ``spec.trips`` dock -> aisle end -> dock trips."""
    south = spec.apron_m / 2
    low, high = rack_y[0] + 1.0, rack_y[1] + 1.5
    waypoints = [Waypoint(docks[0], south, weight=2.0, radius_m=2.0, label="dock 1")]
    for i, x in enumerate(aisles):
        ends = (low, high) if i % 2 == 0 else (high, low)
        waypoints.append(Waypoint(x, ends[0], label=f"aisle {i + 1}"))
        waypoints.append(Waypoint(x, ends[1]))
    for _ in range(spec.trips):
        dock = int(rng.integers(len(docks)))
        aisle = int(rng.integers(len(aisles)))
        dock_point = Waypoint(
            docks[dock], south, weight=2.0, radius_m=2.0, label=f"dock {dock + 1}"
        )
        waypoints.append(dock_point)
        waypoints.append(Waypoint(aisles[aisle], high, label=f"pick, aisle {aisle + 1}"))
        waypoints.append(dock_point)
    return PathSpec(
        waypoints=waypoints,
        sample_spacing_m=spec.sample_spacing_m,
        weight_radius_m=0.5,
        default_weight=1.0,
        clearance_m=spec.clearance_m,
    )
