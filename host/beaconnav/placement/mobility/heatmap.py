"""The route heat map (the paper's mobility model P_i): A* trips between points of interest.

The sensor field is a grid of ``grid_m`` cells over the floor plan; a cell is navigable when
its centre is free space and outside every static obstacle. Neighbouring cells (8-connected)
are joined when the straight step between their centres has line of sight past the walls and
the obstacle outlines (``beaconnav.geometry.line_of_sight``), so a route never cuts a wall.

Each trip: a random pair of points of interest, dynamic objects dropped at random spots of
their areas (cells under them blocked for this trip only), and the A* route
(``networkx.astar_path``, Euclidean heuristic) between the two. A cell's step cost is its
length times (1 - reuse * h), h the cell's visits so far over the most visited cell's: routes
people use become the ones they prefer (the paper's "weight to choose the path next time").
The heuristic is scaled by (1 - reuse), so it stays admissible. P_i = visits_i / sum visits.

Heat map files (``.npz``, no pickles): ``format`` = "beaconnav-heatmap", ``visits`` (rows,
cols), ``navigable`` (rows, cols), ``grid_m``, ``origin_xy``.
"""

from __future__ import annotations

import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from beaconnav._types import BoolArray, FloatArray, IntArray
from beaconnav.errors import BeaconnavError, InputFileError
from beaconnav.fileio import write_bytes_atomic
from beaconnav.geometry import line_of_sight
from beaconnav.limits import check_size
from beaconnav.placement.mobility.scenario import Scenario

HEATMAP_FORMAT = "beaconnav-heatmap"


@dataclass(frozen=True)
class SensorField:
    """The scenario's grid: cell centres, navigable cells and the step graph."""

    grid_m: float
    origin_xy: tuple[float, float]
    shape: tuple[int, int]
    navigable: BoolArray  # (rows, cols)
    obstacle_walls: FloatArray  # (w, 4) outlines of the static obstacles

    def centres(self) -> FloatArray:
        rows, cols = self.shape
        xs = self.origin_xy[0] + (np.arange(cols) + 0.5) * self.grid_m
        ys = self.origin_xy[1] + (np.arange(rows) + 0.5) * self.grid_m
        grid_x, grid_y = np.meshgrid(xs, ys)
        return np.stack([grid_x.ravel(), grid_y.ravel()], axis=1)

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        rows, cols = self.shape
        x0, y0 = self.origin_xy
        return (x0, y0, x0 + cols * self.grid_m, y0 + rows * self.grid_m)


def polygon_walls(polygons: list[FloatArray]) -> FloatArray:
    """Closed outlines of polygons as wall segments (w, 4)."""
    segments = [np.concatenate([p, np.roll(p, -1, axis=0)], axis=1) for p in polygons]
    return np.concatenate(segments) if segments else np.zeros((0, 4))


def inside_any(points: FloatArray, polygons: list[FloatArray]) -> BoolArray:
    import shapely

    inside = np.zeros(len(points), dtype=bool)
    for polygon in polygons:
        inside |= shapely.contains_xy(shapely.Polygon(polygon), points[:, 0], points[:, 1])
    return inside


def sensor_field(scenario: Scenario) -> SensorField:
    plan = scenario.plan
    x0, y0, x1, y1 = plan.bounds
    grid = scenario.grid_m
    cols = max(1, int(np.ceil((x1 - x0) / grid - 1e-9)))
    rows = max(1, int(np.ceil((y1 - y0) / grid - 1e-9)))
    check_size(
        rows * cols, f"a {rows} x {cols} sensor field, in cells,", "max_cells", scenario.name
    )
    field = SensorField(
        grid, (x0, y0), (rows, cols), np.zeros((rows, cols), bool), np.zeros((0, 4))
    )
    centres = field.centres()
    polygons = [o.polygon for o in scenario.obstacles]
    navigable = plan.is_free_point(centres) & ~inside_any(centres, polygons)
    return SensorField(
        grid_m=grid,
        origin_xy=(x0, y0),
        shape=(rows, cols),
        navigable=navigable.reshape(rows, cols),
        obstacle_walls=polygon_walls(polygons),
    )


def step_graph(scenario: Scenario, field: SensorField) -> Any:
    """networkx Graph over navigable cells (node = flat index), edge attribute ``length``."""
    import networkx as nx

    rows, cols = field.shape
    centres = field.centres()
    walls = np.concatenate([scenario.plan.walls, field.obstacle_walls])
    flat = field.navigable.ravel()
    graph: nx.Graph[int] = nx.Graph()
    graph.add_nodes_from(int(i) for i in np.flatnonzero(flat))
    index = np.arange(rows * cols).reshape(rows, cols)
    for d_row, d_col in ((0, 1), (1, 0), (1, 1), (1, -1)):
        col_lo, col_hi = max(0, -d_col), cols - max(0, d_col)
        a = index[0 : rows - d_row, col_lo:col_hi].ravel()
        b = index[d_row:rows, col_lo + d_col : col_hi + d_col].ravel()
        ok = flat[a] & flat[b]
        a, b = a[ok], b[ok]
        length = field.grid_m * (np.sqrt(2.0) if d_row and d_col else 1.0)
        clear = _steps_clear(centres[a], centres[b], walls)
        graph.add_edges_from(
            (int(u), int(v), {"length": length}) for u, v in zip(a[clear], b[clear], strict=True)
        )
    return graph


def _steps_clear(start: FloatArray, end: FloatArray, walls: FloatArray) -> BoolArray:
    """Line of sight per step (start_i -> end_i), with the one line-of-sight test."""
    clear = np.ones(len(start), dtype=bool)
    if len(walls) == 0 or len(start) == 0:
        return clear
    # line_of_sight takes one origin: one call per step (a few thousand, once per scenario).
    for i in range(len(start)):
        clear[i] = bool(line_of_sight(start[i], end[i : i + 1], walls)[0])
    return clear


def _drop_objects(
    scenario: Scenario, centres: FloatArray, rng: np.random.Generator
) -> tuple[BoolArray, list[FloatArray]]:
    """One trip's dynamic objects: blocked cells and the objects' outlines."""
    import shapely

    blocked = np.zeros(len(centres), dtype=bool)
    outlines: list[FloatArray] = []
    for area in scenario.dynamic_areas:
        region = shapely.Polygon(area.polygon)
        x_min, y_min, x_max, y_max = region.bounds
        for _ in range(area.count):
            for _attempt in range(50):
                width, height = area.size_m if rng.random() < 0.5 else area.size_m[::-1]
                x = rng.uniform(x_min, x_max - width) if x_max - x_min > width else x_min
                y = rng.uniform(y_min, y_max - height) if y_max - y_min > height else y_min
                box = shapely.box(x, y, x + width, y + height)
                if region.contains(box):
                    blocked |= shapely.contains_xy(box, centres[:, 0], centres[:, 1])
                    outlines.append(np.asarray(box.exterior.coords[:-1], dtype=np.float64))
                    break
    return blocked, outlines


@dataclass(frozen=True)
class HeatMap:
    visits: FloatArray  # (rows, cols) trips that crossed each cell
    navigable: BoolArray
    grid_m: float
    origin_xy: tuple[float, float]
    trips: int = 0
    failed_trips: int = 0

    @property
    def probability(self) -> FloatArray:
        """P_i: visits over the sum of visits (0 where never visited)."""
        total = float(self.visits.sum())
        return np.asarray(self.visits / total if total > 0 else self.visits, dtype=np.float64)

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        rows, cols = self.visits.shape
        x0, y0 = self.origin_xy
        return (x0, y0, x0 + cols * self.grid_m, y0 + rows * self.grid_m)

    def at(self, points_xy: FloatArray) -> FloatArray:
        """P at points (0 off the grid)."""
        rows, cols = self.visits.shape
        col = np.floor((points_xy[:, 0] - self.origin_xy[0]) / self.grid_m).astype(np.int64)
        row = np.floor((points_xy[:, 1] - self.origin_xy[1]) / self.grid_m).astype(np.int64)
        inside = (row >= 0) & (row < rows) & (col >= 0) & (col < cols)
        values = np.zeros(len(points_xy))
        values[inside] = self.probability[row[inside], col[inside]]
        return values


def route_heatmap(
    scenario: Scenario,
    field: SensorField | None = None,
    trips: int | None = None,
    seed: int | None = None,
) -> tuple[HeatMap, list[IntArray]]:
    """Run the trips; the heat map and each trip's route (flat cell indices)."""
    import networkx as nx

    field = sensor_field(scenario) if field is None else field
    graph = step_graph(scenario, field)
    centres = field.centres()
    rng = np.random.default_rng(scenario.seed if seed is None else seed)
    n_trips = scenario.trips if trips is None else trips
    flat_nav = field.navigable.ravel()
    nav_index = np.flatnonzero(flat_nav)
    if nav_index.size == 0:
        raise BeaconnavError(f"{scenario.name}: no navigable cell at grid_m {field.grid_m:g}")
    poi_cells = []
    for xy in scenario.poi_xy:
        distance = np.hypot(*(centres[nav_index] - xy).T)
        poi_cells.append(int(nav_index[int(np.argmin(distance))]))
    visits = np.zeros(len(centres))
    reuse = scenario.reuse
    grid = field.grid_m
    routes: list[IntArray] = []
    failed = 0

    def heuristic(u: int, v: int) -> float:
        return float((1.0 - reuse) * np.hypot(*(centres[u] - centres[v])))

    for _trip in range(n_trips):
        start, goal = rng.choice(len(poi_cells), size=2, replace=False)
        source, target = poi_cells[int(start)], poi_cells[int(goal)]
        blocked, _ = _drop_objects(scenario, centres, rng)
        blocked[[source, target]] = False
        most = max(1.0, float(visits.max()))
        heat = visits / most

        def weight(u: int, v: int, data: dict[str, Any], heat: FloatArray = heat) -> float:
            return float(data["length"] * (1.0 - reuse * 0.5 * (heat[u] + heat[v])))

        view = nx.restricted_view(graph, [int(i) for i in np.flatnonzero(blocked & flat_nav)], [])
        try:
            route = nx.astar_path(view, source, target, heuristic=heuristic, weight=weight)
        except (nx.NetworkXNoPath, nx.NodeNotFound):
            failed += 1
            continue
        cells = np.unique(np.asarray(route, dtype=np.int64))
        visits[cells] += 1.0
        routes.append(np.asarray(route, dtype=np.int64))
    if failed == n_trips:
        raise BeaconnavError(
            f"{scenario.name}: no trip found a route between its points of interest "
            f"at grid_m {grid:g}"
        )
    rows, cols = field.shape
    return (
        HeatMap(
            visits=visits.reshape(rows, cols),
            navigable=field.navigable,
            grid_m=grid,
            origin_xy=field.origin_xy,
            trips=n_trips,
            failed_trips=failed,
        ),
        routes,
    )


def save_heatmap(heat: HeatMap, path: str | Path) -> None:
    import io

    buffer = io.BytesIO()
    np.savez_compressed(
        buffer,
        format=np.array(HEATMAP_FORMAT),
        visits=heat.visits,
        navigable=heat.navigable,
        grid_m=np.array(heat.grid_m),
        origin_xy=np.array(heat.origin_xy, dtype=np.float64),
        trips=np.array([heat.trips, heat.failed_trips], dtype=np.int64),
    )
    write_bytes_atomic(path, buffer.getvalue())


def _check_array_sizes(source: Path) -> None:
    """Every array of the file within the cell budget, from its header, before any is read
    (a few kilobytes of zeros can claim a 10^10-cell grid)."""
    with zipfile.ZipFile(source) as archive:
        for info in archive.infolist():
            with archive.open(info) as member:
                version = np.lib.format.read_magic(member)
                if version == (1, 0):
                    shape, _, _ = np.lib.format.read_array_header_1_0(member)
                else:
                    shape, _, _ = np.lib.format.read_array_header_2_0(member)
            cells = 1
            for length in shape:
                cells *= int(length)
            check_size(cells, f"its {info.filename} array, in cells,", "max_cells", str(source))


def load_heatmap(path: str | Path) -> HeatMap:
    """Read a heat map file; InputFileError naming the file and the field when it is not one."""
    source = Path(path)
    try:
        _check_array_sizes(source)
        with np.load(source, allow_pickle=False) as data:
            fields = {key: data[key] for key in data.files}
    except FileNotFoundError:
        raise InputFileError(source, "heat map file not found") from None
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as error:
        raise InputFileError(source, f"not a heat map (.npz) file: {error}") from None
    if str(fields.get("format", "")) != HEATMAP_FORMAT:
        raise InputFileError(source, f"format: not {HEATMAP_FORMAT!r}")
    for key in ("visits", "navigable", "grid_m", "origin_xy"):
        if key not in fields:
            raise InputFileError(source, f"{key}: missing")
    visits = np.asarray(fields["visits"], dtype=np.float64)
    navigable = np.asarray(fields["navigable"], dtype=bool)
    grid_m = float(fields["grid_m"])
    origin = np.asarray(fields["origin_xy"], dtype=np.float64).reshape(-1)
    if visits.ndim != 2 or navigable.shape != visits.shape:
        raise InputFileError(source, "visits: must be a 2-D grid the shape of navigable")
    if not (np.all(np.isfinite(visits)) and np.all(visits >= 0)):
        raise InputFileError(source, "visits: must be finite and >= 0")
    if not (np.isfinite(grid_m) and grid_m > 0) or origin.shape != (2,):
        raise InputFileError(source, "grid_m / origin_xy: a positive cell size and an (x, y)")
    trips = np.asarray(fields.get("trips", np.array([0, 0])), dtype=np.int64).reshape(-1)
    return HeatMap(
        visits=visits,
        navigable=navigable,
        grid_m=grid_m,
        origin_xy=(float(origin[0]), float(origin[1])),
        trips=int(trips[0]) if trips.size else 0,
        failed_trips=int(trips[1]) if trips.size > 1 else 0,
    )
