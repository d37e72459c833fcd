"""The plain YAML floor plan: wall polylines and free-space polygons in metres.

Example::

    format: beaconnav-floorplan
    version: 1
    resolution_m: 0.05          # grid used for routing paths (default 0.05)
    walls:                      # polylines that block sound and robots
      - [[0, 0], [10, 0], [10, 6], [0, 6], [0, 0]]
      - [[4, 0], [4, 2.5]]
    free:                       # where the robot may drive: rings, or {outer, holes}
      - [[0, 0], [10, 0], [10, 6], [0, 6]]
      - {outer: [[12, 0], [15, 0], [15, 3], [12, 3]], holes: [[[13, 1], [14, 1], [14, 2]]]}

The routing grid covers the bounding box of all coordinates plus one cell. A cell is occupied
if a wall touches it (its square grown by 1 µm, so a wall lying exactly on a cell edge blocks
both neighbours), free if its centre lies in a free polygon, unknown otherwise. Walls stay
exact line segments for line of sight; wall polyline vertices are the candidate corners.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import shapely
import yaml

from beaconnav.errors import InputFileError
from beaconnav.fileio import write_text_atomic
from beaconnav.limits import check_size
from beaconnav.maps.floorplan import FREE, OCCUPIED, UNKNOWN, FloorPlan
from beaconnav.yamlio import LocatedYaml, validate

_POINT = {"type": "array", "items": {"type": "number"}, "minItems": 2, "maxItems": 2}
_RING = {"type": "array", "items": _POINT, "minItems": 3}
PLAIN_MAP_SCHEMA: dict[str, Any] = {
    "type": "object",
    "required": ["walls", "free"],
    "additionalProperties": False,
    "properties": {
        "format": {"const": "beaconnav-floorplan"},
        "version": {"const": 1},
        "name": {"type": "string"},
        "resolution_m": {"type": "number", "exclusiveMinimum": 0},
        "walls": {"type": "array", "items": {"type": "array", "items": _POINT, "minItems": 2}},
        "free": {
            "type": "array",
            "minItems": 1,
            "items": {
                "oneOf": [
                    _RING,
                    {
                        "type": "object",
                        "required": ["outer"],
                        "additionalProperties": False,
                        "properties": {"outer": _RING, "holes": {"type": "array", "items": _RING}},
                    },
                ]
            },
        },
    },
}

DEFAULT_RESOLUTION_M = 0.05
#: Cells are grown by this much before the wall test, so edge-aligned walls still block.
_WALL_GROW_M = 1e-6


def read_plain_map(located: LocatedYaml) -> FloorPlan:
    validate(located, PLAIN_MAP_SCHEMA)
    data = located.data
    resolution_m = float(data.get("resolution_m", DEFAULT_RESOLUTION_M))
    polylines = [np.asarray(line, dtype=np.float64) for line in data["walls"]]
    polygons: list[dict[str, Any]] = []
    for index, entry in enumerate(data["free"]):
        ring = entry if isinstance(entry, list) else entry["outer"]
        holes = [] if isinstance(entry, list) else list(entry.get("holes") or [])
        shape = shapely.Polygon(ring, holes)
        if not shape.is_valid or shape.area <= 0:
            raise located.error(
                ("free", index),
                f"field free[{index}]: polygon is not valid ({shapely.is_valid_reason(shape)})",
            )
        polygons.append(
            {"outer": [list(map(float, p)) for p in ring], "holes": [list(h) for h in holes]}
        )
    try:
        return plain_floor_plan(polylines, polygons, resolution_m, located.path)
    except ValueError as error:
        raise InputFileError(located.path, str(error)) from None


def plain_floor_plan(
    polylines: list[np.ndarray],
    polygons: list[dict[str, Any]],
    resolution_m: float,
    source: Path | None = None,
) -> FloorPlan:
    """Rasterise polylines + polygons into a FloorPlan (rules in the module docstring)."""
    free_area = shapely.union_all(
        [shapely.Polygon(p["outer"], p.get("holes") or []) for p in polygons]
    )
    coordinates = [free_area.bounds[:2], free_area.bounds[2:]]
    coordinates += [point for line in polylines for point in line]
    everything = np.asarray(coordinates, dtype=np.float64).reshape(-1, 2)
    low = everything.min(axis=0) - resolution_m
    high = everything.max(axis=0) + resolution_m
    cols_f, rows_f = np.ceil((high - low) / resolution_m)
    # Floats first: a coordinate typo must be refused, not overflow an int or allocate.
    check_size(
        float(cols_f) * float(rows_f),
        f"the routing grid of {high[0] - low[0]:.1f} x {high[1] - low[1]:.1f} m at "
        f"{resolution_m:g} m/cell, in cells,",
        "max_cells",
        str(source or "floor plan"),
    )
    cols, rows = int(cols_f), int(rows_f)
    col_index, row_index = np.meshgrid(np.arange(cols), np.arange(rows))
    centre_x = low[0] + (col_index + 0.5) * resolution_m
    centre_y = low[1] + (row_index + 0.5) * resolution_m
    state = np.full((rows, cols), UNKNOWN, dtype=np.int8)
    state[shapely.contains_xy(free_area, centre_x, centre_y)] = FREE
    wall_lines = [shapely.LineString(line) for line in polylines if len(line) >= 2]
    if wall_lines:
        half = resolution_m / 2 + _WALL_GROW_M
        cells = shapely.box(
            centre_x.ravel() - half,
            centre_y.ravel() - half,
            centre_x.ravel() + half,
            centre_y.ravel() + half,
        )
        tree = shapely.STRtree(wall_lines)
        hit_cells, _ = tree.query(cells, predicate="intersects")
        state.reshape(-1)[np.unique(hit_cells)] = OCCUPIED
    segments = [
        np.concatenate([line[:-1], line[1:]], axis=1) for line in polylines if len(line) >= 2
    ]
    walls = np.concatenate(segments) if segments else np.zeros((0, 4))
    walls = walls[np.any(walls[:, :2] != walls[:, 2:], axis=1)]
    corners = np.unique(np.concatenate(polylines), axis=0) if polylines else np.zeros((0, 2))
    return FloorPlan(
        cell_state=state,
        resolution_m=resolution_m,
        origin_xy=(float(low[0]), float(low[1])),
        walls=np.asarray(walls, dtype=np.float64),
        corner_xy=np.asarray(corners, dtype=np.float64),
        source=source,
        wall_polylines=polylines,
        free_polygons=polygons,
    )


def plain_map_text(plan: FloorPlan) -> str:
    """The plain YAML for ``plan``; a grid map is written as its wall segments and the union
    of its free cells (lossless for the free area, one polyline per wall run)."""
    if plan.wall_polylines is not None and plan.free_polygons is not None:
        walls = [line.tolist() for line in plan.wall_polylines]
        free = [
            {"outer": p["outer"], "holes": p["holes"]} if p.get("holes") else p["outer"]
            for p in plan.free_polygons
        ]
    else:
        walls = [[[w[0], w[1]], [w[2], w[3]]] for w in np.round(plan.walls, 9).tolist()]
        free = []
        area = plan.free_area
        parts = list(area.geoms) if hasattr(area, "geoms") else [area]
        for part in parts:
            outer = np.round(np.asarray(part.exterior.coords)[:-1], 9).tolist()
            holes = [np.round(np.asarray(ring.coords)[:-1], 9).tolist() for ring in part.interiors]
            free.append({"outer": outer, "holes": holes} if holes else outer)
    data = {
        "format": "beaconnav-floorplan",
        "version": 1,
        "resolution_m": float(plan.resolution_m),
        "walls": walls,
        "free": free,
    }
    return "# beaconnav floor plan: walls (polylines) and free space (polygons), metres.\n" + (
        yaml.safe_dump(data, sort_keys=False, default_flow_style=None)
    )


def write_plain_map(plan: FloorPlan, path: str | Path) -> None:
    write_text_atomic(path, plain_map_text(plan))
