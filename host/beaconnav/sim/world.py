"""Where the simulated robot drives: a path file, routed on a map when one is given.

Thin adapter over ``beaconnav.maps``: with a map, ``route_path`` finds the route through free
space (a chain of grid-cell centres), which is simplified leg by leg (Douglas-Peucker, well
under one cell) so the robot drives straight lines instead of turning at every cell; without
a map the robot drives straight from waypoint to waypoint.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import shapely

from beaconnav._types import FloatArray
from beaconnav.maps.floorplan import FloorPlan
from beaconnav.maps.mapio import load_map
from beaconnav.maps.paths import PathSpec, load_path, route_path

#: Simplification tolerance in grid cells: the simplified route stays within half a cell of
#: the grid route (cell centres, which keep the path file's clearance from walls).
SIMPLIFY_CELLS = 0.5
#: Route points this many cells from a leg's waypoints are dropped (see ``simplify_route``).
STUB_CELLS = 2.0


@dataclass(frozen=True)
class World:
    """The route (polyline through the waypoints), where each waypoint is on it, and walls."""

    polyline_xy: FloatArray
    waypoint_vertex: tuple[int, ...]
    walls: FloatArray = field(default_factory=lambda: np.zeros((0, 4)))

    @classmethod
    def through(
        cls, waypoints: Sequence[tuple[float, float]], walls: FloatArray | None = None
    ) -> World:
        """Straight from waypoint to waypoint (no routing), optionally among ``walls``."""
        points = np.asarray(waypoints, dtype=np.float64).reshape(-1, 2)
        return cls(
            polyline_xy=points,
            waypoint_vertex=tuple(range(len(points))),
            walls=np.zeros((0, 4)) if walls is None else np.asarray(walls, dtype=np.float64),
        )


def _waypoint_vertices(route: FloatArray, spec: PathSpec) -> list[int]:
    vertices = []
    cursor = 0
    for point in spec.waypoints:
        hits = np.flatnonzero((route[cursor:, 0] == point.x) & (route[cursor:, 1] == point.y))
        cursor += int(hits[0]) if hits.size else 0
        vertices.append(cursor)
    return vertices


def simplify_route(
    route: FloatArray, vertices: list[int], tolerance_m: float, stub_m: float
) -> tuple[FloatArray, list[int]]:
    """Simplify each waypoint-to-waypoint leg; waypoints stay vertices.

    The grid route steps from a waypoint to the centre of its own cell first; those stubs
    (closer than ``stub_m`` to the leg's ends) are dropped so the robot does not start by
    turning towards a point a few centimetres away.
    """
    pieces: list[FloatArray] = [route[:1]]
    new_vertices = [0]
    for start, end in itertools.pairwise(vertices):
        leg = route[start : end + 1]
        if len(leg) > 2:
            inner = leg[1:-1]
            far = (np.hypot(*(inner - leg[0]).T) >= stub_m) & (
                np.hypot(*(inner - leg[-1]).T) >= stub_m
            )
            leg = np.concatenate([leg[:1], inner[far], leg[-1:]])
        if len(leg) > 2:
            leg = np.asarray(shapely.LineString(leg).simplify(tolerance_m).coords)
        if len(leg) > 1:
            pieces.append(leg[1:])
        new_vertices.append(new_vertices[-1] + max(len(leg) - 1, 0))
    return np.concatenate(pieces), new_vertices


def world_from_plan(plan: FloorPlan, spec: PathSpec) -> World:
    route = route_path(plan, spec)
    vertices = _waypoint_vertices(route, spec)
    polyline, vertices = simplify_route(
        route, vertices, SIMPLIFY_CELLS * plan.resolution_m, STUB_CELLS * plan.resolution_m
    )
    return World(polyline_xy=polyline, waypoint_vertex=tuple(vertices), walls=plan.walls)


def world_without_map(spec: PathSpec) -> World:
    return World.through([(p.x, p.y) for p in spec.waypoints])


def load_world(path_file: str | Path, map_file: str | Path | None = None) -> World:
    spec = load_path(path_file)
    if map_file is None:
        return world_without_map(spec)
    return world_from_plan(load_map(map_file), spec)
