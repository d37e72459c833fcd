"""Candidate beacon poses: mounting points x headings, wall-facing headings discarded.

Default (paper, section V): every wall corner of the map (``FloorPlan.corner_xy``; on grid
maps only real ones, :mod:`beaconnav.maps.walls`) with
``orientations`` evenly spaced headings (16: 0, 22.5, ..., 337.5 degrees). A heading is
*wall-facing* -- and discarded -- unless the start of its beam axis is in free space: both probe
points at half a cell along ``theta +/- 2 degrees`` must be free and in line of sight. At an
inside room corner that keeps the headings strictly inside the room's 90 degrees; at a wall's
tip, those strictly inside the free 270 degrees. Headings along a wall are discarded.

A user candidates file lists mounting points instead::

    format: beaconnav-candidates     # optional
    mounting_points:
      - {x: 1.0, y: 0.0}                       # all non-wall-facing headings
      - {x: 4.0, y: 2.5, theta_deg: [90, 135]}  # exactly these headings
      - {x: 7.0, y: 0.0, theta_deg: 90, label: "door frame"}

Poses at one mounting point share a ``location`` id; at most one beacon goes on a point.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from beaconnav._types import BoolArray, FloatArray, IntArray
from beaconnav.errors import InputFileError
from beaconnav.fileio import write_text_atomic
from beaconnav.geometry import SIGHT_LINE_NUDGE_M, beacon_sight_clear, walls_near
from beaconnav.maps.floorplan import FloorPlan
from beaconnav.maps.walls import MIN_WALL_AREA_M2, wall_corners
from beaconnav.yamlio import load_located_yaml, validate

#: Angular offset of the two probes either side of the beam axis.
PROBE_SPREAD_DEG = 2.0

CANDIDATES_SCHEMA: dict[str, Any] = {
    "type": "object",
    "required": ["mounting_points"],
    "additionalProperties": False,
    "properties": {
        "format": {"const": "beaconnav-candidates"},
        "version": {"const": 1},
        "mounting_points": {
            "type": "array",
            "items": {
                "type": "object",
                "required": ["x", "y"],
                "additionalProperties": False,
                "properties": {
                    "x": {"type": "number"},
                    "y": {"type": "number"},
                    "theta_deg": {
                        "oneOf": [
                            {"type": "number"},
                            {"type": "array", "items": {"type": "number"}, "minItems": 1},
                        ]
                    },
                    "label": {"type": "string"},
                },
            },
        },
    },
}


@dataclass(frozen=True)
class Candidates:
    """Candidate poses: ``xy`` (k, 2), ``theta_deg`` (k,), ``location`` (k,) ids into
    ``location_xy`` (L, 2)."""

    xy: FloatArray
    theta_deg: FloatArray
    location: IntArray
    location_xy: FloatArray
    labels: list[str | None] = field(default_factory=list)

    @property
    def k(self) -> int:
        return int(self.xy.shape[0])


@dataclass(frozen=True)
class MountingPoint:
    x: float
    y: float
    theta_deg: tuple[float, ...] | None = None
    label: str | None = None


def headings(orientations: int) -> FloatArray:
    return np.arange(orientations, dtype=np.float64) * (360.0 / orientations)


def open_headings(plan: FloorPlan, point_xy: FloatArray, theta_deg: FloatArray) -> BoolArray:
    """Which headings at ``point_xy`` are not wall-facing (rule in the module docstring)."""
    probe_m = 0.5 * plan.resolution_m
    # Only walls within a probe's reach matter (beacon_sight_clear narrows these per heading).
    local_walls = walls_near(plan.walls, point_xy, probe_m + SIGHT_LINE_NUDGE_M)
    keep = np.ones(theta_deg.shape, dtype=np.bool_)
    for i, theta in enumerate(theta_deg):
        angles = np.radians(theta + np.array([-PROBE_SPREAD_DEG, PROBE_SPREAD_DEG]))
        probes = point_xy + probe_m * np.stack([np.cos(angles), np.sin(angles)], axis=1)
        keep[i] = bool(
            np.all(plan.is_free_point(probes))
            and np.all(beacon_sight_clear(point_xy, float(theta), probes, local_walls))
        )
    return keep


def candidates_from_points(
    plan: FloorPlan,
    points: list[MountingPoint],
    orientations: int,
    progress: Callable[[float], None] | None = None,
) -> Candidates:
    step = max(1, len(points) // 200)
    xy: list[FloatArray] = []
    theta: list[float] = []
    location: list[int] = []
    labels: list[str | None] = []
    location_xy: list[tuple[float, float]] = []
    for number, point in enumerate(points):
        if progress is not None and number % step == 0:
            progress(number / len(points))
        here = np.array([point.x, point.y], dtype=np.float64)
        if point.theta_deg is not None:
            chosen = np.asarray(point.theta_deg, dtype=np.float64) % 360.0
        else:
            every = headings(orientations)
            chosen = every[open_headings(plan, here, every)]
        if chosen.size == 0:
            continue
        location_id = len(location_xy)
        location_xy.append((point.x, point.y))
        for value in chosen:
            xy.append(here)
            theta.append(float(value))
            location.append(location_id)
            labels.append(point.label)
    return Candidates(
        xy=np.asarray(xy, dtype=np.float64).reshape(-1, 2),
        theta_deg=np.asarray(theta, dtype=np.float64),
        location=np.asarray(location, dtype=np.int64),
        location_xy=np.asarray(location_xy, dtype=np.float64).reshape(-1, 2),
        labels=labels,
    )


@dataclass(frozen=True)
class Reach:
    """Mounting points farther than ``reach_m`` from every ``sample_xy`` hear nothing: they
    are dropped before any heading or coverage is computed."""

    sample_xy: FloatArray
    reach_m: float


def near_samples(point_xy: FloatArray, reach: Reach) -> BoolArray:
    """Which points have a sample within ``reach.reach_m`` (a k-d tree query)."""
    from scipy.spatial import cKDTree

    if point_xy.shape[0] == 0 or reach.sample_xy.shape[0] == 0:
        return np.zeros(point_xy.shape[0], dtype=bool)
    distance, _ = cKDTree(reach.sample_xy).query(
        point_xy, k=1, distance_upper_bound=reach.reach_m * (1 + 1e-9) + 1e-9
    )
    return np.asarray(np.isfinite(distance), dtype=bool)


@dataclass
class CornerCounts:
    """Mounting points left after each step of :func:`corner_candidates` (for the log and
    the benchmark: "candidates before/after")."""

    grid_corners: int = 0
    on_real_walls: int = 0
    simplified: int = 0
    near_route: int = 0
    poses: int = 0


def corner_candidates(
    plan: FloorPlan,
    orientations: int = 16,
    min_wall_area_m2: float = MIN_WALL_AREA_M2,
    reach: Reach | None = None,
    counts: CornerCounts | None = None,
    tolerance_m: float | None = None,
    progress: Callable[[float], None] | None = None,
) -> Candidates:
    """The paper's candidates: wall corners x headings, wall-facing headings discarded. On grid
    maps only the corners :func:`beaconnav.maps.walls.wall_corners` keeps (real walls
    bordering known free space, no specks, staircases simplified); with ``reach``, only those
    within reach of the route. ``counts`` (optional) receives the numbers left after each
    step."""
    counts = counts if counts is not None else CornerCounts()
    corner_xy = plan.corner_xy
    counts.grid_corners = counts.on_real_walls = counts.simplified = int(corner_xy.shape[0])
    if plan.wall_polylines is None and corner_xy.size:
        walls = wall_corners(plan, min_wall_area_m2, tolerance_m)
        corner_xy = walls.xy
        counts.on_real_walls, counts.simplified = walls.on_real_walls, walls.simplified
    if reach is not None:
        corner_xy = corner_xy[near_samples(corner_xy, reach)]
    counts.near_route = int(corner_xy.shape[0])
    points = [MountingPoint(float(x), float(y)) for x, y in corner_xy]
    candidates = candidates_from_points(plan, points, orientations, progress)
    counts.poses = candidates.k
    return candidates


def load_mounting_points(path: str | Path, plan: FloorPlan | None = None) -> list[MountingPoint]:
    """Read a candidates file; points off the map (if ``plan`` is given) are an error."""
    located = load_located_yaml(path, "candidates file")
    validate(located, CANDIDATES_SCHEMA)
    points = []
    for index, entry in enumerate(located.data["mounting_points"]):
        raw = entry.get("theta_deg")
        theta = None if raw is None else tuple(float(v) for v in np.atleast_1d(raw))
        point = MountingPoint(float(entry["x"]), float(entry["y"]), theta, entry.get("label"))
        if plan is not None:
            x0, y0, x1, y1 = plan.bounds
            if not (x0 <= point.x <= x1 and y0 <= point.y <= y1):
                raise located.error(
                    ("mounting_points", index),
                    f"mounting_points[{index}] ({point.x:g}, {point.y:g}) is off the map "
                    f"(x {x0:g}..{x1:g}, y {y0:g}..{y1:g})",
                )
        points.append(point)
    if not points:
        raise InputFileError(located.path, "candidates file lists no mounting points")
    return points


def load_candidates(path: str | Path, plan: FloorPlan, orientations: int = 16) -> Candidates:
    candidates = candidates_from_points(plan, load_mounting_points(path, plan), orientations)
    if candidates.k == 0:
        raise InputFileError(
            path, "no candidate poses: every heading at every mounting point faces a wall"
        )
    return candidates


def candidates_text(points: list[MountingPoint]) -> str:
    entries = []
    for point in points:
        entry: dict[str, Any] = {"x": round(point.x, 6), "y": round(point.y, 6)}
        if point.theta_deg is not None:
            entry["theta_deg"] = [float(v) for v in point.theta_deg]
        if point.label is not None:
            entry["label"] = point.label
        entries.append(entry)
    data = {"format": "beaconnav-candidates", "version": 1, "mounting_points": entries}
    header = "# beaconnav candidate mounting points (metres, map frame).\n"
    return header + yaml.safe_dump(data, sort_keys=False, default_flow_style=None)


def save_mounting_points(points: list[MountingPoint], path: str | Path) -> None:
    write_text_atomic(path, candidates_text(points))
