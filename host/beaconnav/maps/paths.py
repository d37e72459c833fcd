"""Path files: waypoints the robot visits in order, routed through free space and sampled.

Format (YAML)::

    format: beaconnav-path          # optional
    version: 1                      # optional
    sample_spacing_m: 0.1           # optional; else the model's sample_spacing_m
    weight_radius_m: 0.5            # optional, default 0.5: reach of a waypoint's weight
    default_weight: 1.0             # optional: w(x) away from weighted waypoints
    clearance_m: 0.0                # optional: keep the route this far from walls
    waypoints:
      - {x: 1.0, y: 2.0}
      - {x: 6.5, y: 2.0, weight: 3, radius_m: 1.0}

Routing: between consecutive waypoints the route is the shortest 8-connected path over free
grid cells (diagonal steps may not cut a blocked corner; cells closer than ``clearance_m`` to a
non-free cell are blocked), found with Dijkstra from ``scipy.sparse.csgraph``. The route runs
waypoint -> centres of the cells on the grid path between the waypoints' own cells -> next
waypoint (straight pieces stay inside free, traversable cells).

Sampling: the route of length L is cut into pieces of ``sample_spacing_m`` (the last one
shorter); each piece is represented by the point at its middle with ``ds`` = its length (the
midpoint rule for the paper's integral).

Weight w(x): a waypoint with ``weight`` w_k and radius r_k (``radius_m``, else
``weight_radius_m``) applies w_k to every sample whose distance *along the route* from where the
route passes the waypoint is at most r_k. A sample's weight is the largest of ``default_weight``
and the weights of the waypoints that reach it (so a weight only ever raises importance; to
make most of a route matter less, lower ``default_weight``). Waypoints without ``weight`` add
nothing. (Distance along the route, not straight-line, so a weight never leaks
through a wall to a corridor the route visits later.)
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from scipy import ndimage
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from beaconnav._types import BoolArray, FloatArray, IntArray
from beaconnav.errors import BeaconnavError, InputFileError
from beaconnav.fileio import write_text_atomic
from beaconnav.limits import check_size
from beaconnav.maps.floorplan import FloorPlan
from beaconnav.yamlio import load_located_yaml, validate

DEFAULT_WEIGHT_RADIUS_M = 0.5

PATH_SCHEMA: dict[str, Any] = {
    "type": "object",
    "required": ["waypoints"],
    "additionalProperties": False,
    "properties": {
        "format": {"const": "beaconnav-path"},
        "version": {"const": 1},
        "name": {"type": "string"},
        "sample_spacing_m": {"type": "number", "exclusiveMinimum": 0},
        "weight_radius_m": {"type": "number", "minimum": 0},
        "default_weight": {"type": "number", "minimum": 0},
        "clearance_m": {"type": "number", "minimum": 0},
        "waypoints": {
            "type": "array",
            "minItems": 2,
            "items": {
                "type": "object",
                "required": ["x", "y"],
                "additionalProperties": False,
                "properties": {
                    "x": {"type": "number"},
                    "y": {"type": "number"},
                    "weight": {"type": "number", "minimum": 0},
                    "radius_m": {"type": "number", "minimum": 0},
                    "label": {"type": "string"},
                },
            },
        },
    },
}


@dataclass(frozen=True)
class Waypoint:
    x: float
    y: float
    weight: float | None = None
    radius_m: float | None = None
    label: str | None = None


@dataclass
class PathSpec:
    waypoints: list[Waypoint]
    sample_spacing_m: float | None = None
    weight_radius_m: float = DEFAULT_WEIGHT_RADIUS_M
    default_weight: float = 1.0
    clearance_m: float = 0.0
    source: Path | None = None
    #: Line of each waypoint in the source file, for errors.
    waypoint_lines: list[int | None] = field(default_factory=list)

    @property
    def name(self) -> str:
        return str(self.source) if self.source is not None else "path"


@dataclass(frozen=True)
class SampledPath:
    spec: PathSpec
    polyline_xy: FloatArray  # (p, 2) the route
    waypoint_arc_m: FloatArray  # (n_waypoints,) where the route passes each waypoint
    sample_xy: FloatArray  # (s, 2)
    sample_length_m: FloatArray  # (s,) ds
    sample_w: FloatArray  # (s,) w(x), without ds
    sample_spacing_m: float

    @property
    def length_m(self) -> float:
        return float(np.sum(self.sample_length_m))

    @property
    def sample_weight(self) -> FloatArray:
        """w(x_j) * ds_j, the objective's per-sample weight."""
        return np.asarray(self.sample_w * self.sample_length_m, dtype=np.float64)


def load_path(path: str | Path) -> PathSpec:
    located = load_located_yaml(path, "path file")
    validate(located, PATH_SCHEMA)
    data = located.data
    waypoints = [
        Waypoint(
            x=float(entry["x"]),
            y=float(entry["y"]),
            weight=None if entry.get("weight") is None else float(entry["weight"]),
            radius_m=None if entry.get("radius_m") is None else float(entry["radius_m"]),
            label=entry.get("label"),
        )
        for entry in data["waypoints"]
    ]
    return PathSpec(
        waypoints=waypoints,
        sample_spacing_m=data.get("sample_spacing_m"),
        weight_radius_m=float(data.get("weight_radius_m", DEFAULT_WEIGHT_RADIUS_M)),
        default_weight=float(data.get("default_weight", 1.0)),
        clearance_m=float(data.get("clearance_m", 0.0)),
        source=located.path,
        waypoint_lines=[located.line_of(("waypoints", i)) for i in range(len(waypoints))],
    )


def path_text(spec: PathSpec) -> str:
    data: dict[str, Any] = {"format": "beaconnav-path", "version": 1}
    if spec.sample_spacing_m is not None:
        data["sample_spacing_m"] = float(spec.sample_spacing_m)
    data["weight_radius_m"] = float(spec.weight_radius_m)
    data["default_weight"] = float(spec.default_weight)
    data["clearance_m"] = float(spec.clearance_m)
    waypoints = []
    for point in spec.waypoints:
        entry: dict[str, Any] = {"x": round(point.x, 6), "y": round(point.y, 6)}
        if point.weight is not None:
            entry["weight"] = float(point.weight)
        if point.radius_m is not None:
            entry["radius_m"] = float(point.radius_m)
        if point.label is not None:
            entry["label"] = point.label
        waypoints.append(entry)
    data["waypoints"] = waypoints
    header = "# beaconnav path: waypoints visited in order (metres, map frame).\n"
    return header + yaml.safe_dump(data, sort_keys=False, default_flow_style=None)


def save_path(spec: PathSpec, path: str | Path) -> None:
    write_text_atomic(path, path_text(spec))


def _grid_graph(plan: FloorPlan, traversable: BoolArray) -> coo_matrix:
    """8-connected graph over traversable cells (no corner cutting), weights in metres."""
    rows, cols = traversable.shape
    index = np.arange(rows * cols).reshape(rows, cols)
    sources: list[IntArray] = []
    targets: list[IntArray] = []
    weights: list[FloatArray] = []
    res = plan.resolution_m
    for d_row, d_col in ((0, 1), (1, 0), (1, 1), (1, -1)):
        row_lo, row_hi = 0, rows - d_row
        col_lo, col_hi = max(0, -d_col), cols - max(0, d_col)
        here = traversable[row_lo:row_hi, col_lo:col_hi]
        there = traversable[row_lo + d_row : row_hi + d_row, col_lo + d_col : col_hi + d_col]
        ok = here & there
        if d_row and d_col:
            # Both orthogonal neighbours must be open: no squeezing past a wall corner.
            ok &= traversable[row_lo + d_row : row_hi + d_row, col_lo:col_hi]
            ok &= traversable[row_lo:row_hi, col_lo + d_col : col_hi + d_col]
        a = index[row_lo:row_hi, col_lo:col_hi][ok]
        b = index[row_lo + d_row : row_hi + d_row, col_lo + d_col : col_hi + d_col][ok]
        step = res * (np.sqrt(2.0) if d_row and d_col else 1.0)
        sources += [a, b]
        targets += [b, a]
        weights += [np.full(a.shape, step), np.full(a.shape, step)]
    n = rows * cols
    return coo_matrix(
        (np.concatenate(weights), (np.concatenate(sources), np.concatenate(targets))),
        shape=(n, n),
    )


def _where(spec: PathSpec, index: int) -> tuple[Path | str, int | None]:
    line = spec.waypoint_lines[index] if index < len(spec.waypoint_lines) else None
    return (spec.source or "path"), line


def route_path(plan: FloorPlan, spec: PathSpec) -> FloatArray:
    """The route polyline (p, 2) through all waypoints; InputFileError on a bad waypoint."""
    return route_with_waypoints(plan, spec)[0]


def route_with_waypoints(plan: FloorPlan, spec: PathSpec) -> tuple[FloatArray, IntArray]:
    """The route polyline and, per waypoint, the index of its vertex in the polyline."""
    points = np.array([[p.x, p.y] for p in spec.waypoints], dtype=np.float64)
    for i, point in enumerate(points):
        where, line = _where(spec, i)
        if not np.all(np.isfinite(point)):
            raise InputFileError(where, f"waypoint {i} has a non-finite coordinate", line)
    free = plan.free
    distance_m = ndimage.distance_transform_edt(np.pad(free, 1, constant_values=False))[1:-1, 1:-1]
    # Distance from a cell centre to the nearest blocked cell's edge.
    clearance_m = (distance_m - 0.5) * plan.resolution_m
    traversable = free & (clearance_m >= spec.clearance_m - 1e-9)
    rows, cols = plan.world_to_cell(points)
    inside = plan.in_bounds(points)
    for i in range(len(points)):
        where, line = _where(spec, i)
        x, y = points[i]
        if not inside[i]:
            x0, y0, x1, y1 = plan.bounds
            raise InputFileError(
                where,
                f"waypoint {i} ({x:g}, {y:g}) is off the map {plan.name} "
                f"(x {x0:g}..{x1:g}, y {y0:g}..{y1:g})",
                line,
            )
        if not free[rows[i], cols[i]]:
            raise InputFileError(
                where, f"waypoint {i} ({x:g}, {y:g}) is inside a wall or unknown space", line
            )
        if not traversable[rows[i], cols[i]]:
            raise InputFileError(
                where,
                f"waypoint {i} ({x:g}, {y:g}) is closer than clearance_m {spec.clearance_m:g} "
                "to a wall",
                line,
            )
    graph = _grid_graph(plan, traversable).tocsr()
    n_cols = plan.shape[1]
    node = rows * n_cols + cols
    polyline: list[FloatArray] = [points[:1]]
    waypoint_vertex = [0]
    n_vertices = 1
    for i in range(len(points) - 1):
        # One source as a list (scipy-stubs type only array-like indices): one row per source.
        _, predecessor_rows = dijkstra(graph, indices=[int(node[i])], return_predecessors=True)
        predecessors = predecessor_rows[0]
        target = int(node[i + 1])
        chain = [target]
        while chain[-1] != node[i]:
            previous = int(predecessors[chain[-1]])
            if previous < 0:
                where, line = _where(spec, i + 1)
                raise InputFileError(
                    where,
                    f"waypoint {i + 1} ({points[i + 1][0]:g}, {points[i + 1][1]:g}) cannot be "
                    f"reached from waypoint {i} through free space",
                    line,
                )
            chain.append(previous)
        chain.reverse()
        # The waypoints stand in for the centres of their own cells: going to a waypoint's
        # cell centre and back would add a detour of up to a cell.
        cells = np.asarray(chain[1:-1])
        polyline.append(plan.cell_to_world(cells // n_cols, cells % n_cols))
        polyline.append(points[i + 1 : i + 2])
        n_vertices += len(cells) + 1
        waypoint_vertex.append(n_vertices - 1)
    route = np.concatenate(polyline)
    keep = np.ones(len(route), dtype=bool)
    keep[1:] = np.any(np.diff(route, axis=0) != 0, axis=1)
    # A dropped duplicate vertex maps to the identical vertex kept just before it.
    new_index = np.cumsum(keep) - 1
    return (
        np.asarray(route[keep], dtype=np.float64),
        np.asarray(new_index[waypoint_vertex], dtype=np.int64),
    )


def sample_path(plan: FloorPlan, spec: PathSpec, default_spacing_m: float = 0.1) -> SampledPath:
    """Route ``spec`` on ``plan`` and sample it (rules in the module docstring)."""
    spacing = float(spec.sample_spacing_m or default_spacing_m)
    if not spacing > 0:
        raise BeaconnavError(f"{spec.name}: sample_spacing_m must be > 0")
    route, waypoint_vertex = route_with_waypoints(plan, spec)
    step = np.hypot(*np.diff(route, axis=0).T)
    arc = np.concatenate([[0.0], np.cumsum(step)])
    length = float(arc[-1])
    if length <= 0:
        raise InputFileError(spec.source or "path", "the path has zero length")
    check_size(
        length / spacing,
        f"{length:.1f} m of route at sample spacing {spacing:g} m, in samples,",
        "max_samples",
        spec.name,
    )
    n = int(np.ceil(length / spacing - 1e-9))
    starts = np.arange(n) * spacing
    ends = np.minimum(starts + spacing, length)
    middle = (starts + ends) / 2
    sample_x = np.interp(middle, arc, route[:, 0])
    sample_y = np.interp(middle, arc, route[:, 1])
    sample_xy = np.stack([sample_x, sample_y], axis=1)
    waypoint_arc = arc[waypoint_vertex]
    weights = np.full(n, spec.default_weight)
    for i, point in enumerate(spec.waypoints):
        if point.weight is None:
            continue
        radius = spec.weight_radius_m if point.radius_m is None else point.radius_m
        near = np.abs(middle - waypoint_arc[i]) <= radius + 1e-12
        weights[near] = np.maximum(weights[near], point.weight)
    return SampledPath(
        spec=spec,
        polyline_xy=route,
        waypoint_arc_m=waypoint_arc,
        sample_xy=np.asarray(sample_xy, dtype=np.float64),
        sample_length_m=np.asarray(ends - starts, dtype=np.float64),
        sample_w=np.asarray(weights, dtype=np.float64),
        sample_spacing_m=spacing,
    )
