"""A route scenario: the floor plan plus what moves in it (Montelo & Chen, route-based placement).

Format (YAML)::

    format: beaconnav-scenario
    version: 1
    map: office.yaml              # plain floor plan or ROS map, relative to this file;
                                  # its walls block robots and sight (doors are its gaps)
    grid_m: 0.25                  # routing / sensor-field cell (default 0.25)
    points_of_interest:           # trips run between these (at least 2)
      - {x: 1.0, y: 2.0, label: desk}
    obstacles:                    # static: block robots; a sight line through one is
      - {polygon: [[x, y], ...], material: furniture}        # attenuated (partial occlusion)
    dynamic_areas:                # per trip, ``count`` objects of ``size_m`` are dropped at
      - {polygon: [[x, y], ...], size_m: [1.6, 0.8], count: 2}  # random free spots inside
    materials: {furniture: 0.3}   # transmission of a sight line crossing that material
    trips: 200                    # A* trips (random pair of points of interest each)
    reuse: 0.5                    # 0..<1: how much a much-used cell lowers its step cost
    seed: 0
    sensors:                      # the sensor model (route paper's detection model)
      range_m: 6.0                # detection radius r_k
      beta_per_m: 0.15            # P(detect) = exp(-beta d) x transmissions (0 through walls)
      cost: 1.0                   # c_k, the same for every candidate ...
      cost_areas: [{polygon: [[x, y], ...], cost: 3.0}]   # ... except inside these
      spacing_m: 1.0              # candidate locations: free cells on this lattice

Units are metres. Dynamic obstacles block robots only (they come and go; the paper's
occlusion is for the static plan).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from beaconnav._types import FloatArray
from beaconnav.errors import InputFileError
from beaconnav.maps.floorplan import FloorPlan
from beaconnav.maps.mapio import load_map
from beaconnav.protocol.constants import RANGE_CAPTURE_MAX_MM
from beaconnav.yamlio import load_located_yaml, validate

_POINT = {"type": "array", "items": {"type": "number"}, "minItems": 2, "maxItems": 2}
_POLYGON = {"type": "array", "items": _POINT, "minItems": 3}
SCENARIO_SCHEMA: dict[str, Any] = {
    "type": "object",
    "required": ["map", "points_of_interest"],
    "additionalProperties": False,
    "properties": {
        "format": {"const": "beaconnav-scenario"},
        "version": {"const": 1},
        "name": {"type": "string"},
        "map": {"type": "string"},
        "grid_m": {"type": "number", "exclusiveMinimum": 0},
        "points_of_interest": {
            "type": "array",
            "minItems": 2,
            "items": {
                "type": "object",
                "required": ["x", "y"],
                "additionalProperties": False,
                "properties": {
                    "x": {"type": "number"},
                    "y": {"type": "number"},
                    "label": {"type": "string"},
                },
            },
        },
        "obstacles": {
            "type": "array",
            "items": {
                "type": "object",
                "required": ["polygon"],
                "additionalProperties": False,
                "properties": {"polygon": _POLYGON, "material": {"type": "string"}},
            },
        },
        "dynamic_areas": {
            "type": "array",
            "items": {
                "type": "object",
                "required": ["polygon", "size_m"],
                "additionalProperties": False,
                "properties": {
                    "polygon": _POLYGON,
                    "size_m": {
                        "type": "array",
                        "items": {"type": "number", "exclusiveMinimum": 0},
                        "minItems": 2,
                        "maxItems": 2,
                    },
                    "count": {"type": "integer", "minimum": 0, "maximum": 100},
                },
            },
        },
        "materials": {
            "type": "object",
            "additionalProperties": {"type": "number", "minimum": 0, "maximum": 1},
        },
        "trips": {"type": "integer", "minimum": 1, "maximum": 100000},
        "reuse": {"type": "number", "minimum": 0, "exclusiveMaximum": 1},
        "seed": {"type": "integer", "minimum": 0},
        "sensors": {
            "type": "object",
            "additionalProperties": False,
            "properties": {
                "range_m": {"type": "number", "exclusiveMinimum": 0},
                "beta_per_m": {"type": "number", "minimum": 0},
                "cost": {"type": "number", "exclusiveMinimum": 0},
                "cost_areas": {
                    "type": "array",
                    "items": {
                        "type": "object",
                        "required": ["polygon", "cost"],
                        "additionalProperties": False,
                        "properties": {
                            "polygon": _POLYGON,
                            "cost": {"type": "number", "exclusiveMinimum": 0},
                        },
                    },
                },
                "spacing_m": {"type": "number", "exclusiveMinimum": 0},
            },
        },
    },
}

#: Transmission of a material a scenario does not list.
DEFAULT_TRANSMISSION = 0.5


@dataclass(frozen=True)
class Obstacle:
    polygon: FloatArray  # (p, 2)
    transmission: float


@dataclass(frozen=True)
class DynamicArea:
    polygon: FloatArray
    size_m: tuple[float, float]
    count: int


@dataclass(frozen=True)
class SensorModel:
    # Detection radius r_k: by default the farthest a board hears a beacon (the spec's capture
    # range, protocol constants range.capture_max_mm).
    range_m: float = RANGE_CAPTURE_MAX_MM / 1000.0
    beta_per_m: float = 0.15
    cost: float = 1.0
    cost_areas: tuple[tuple[FloatArray, float], ...] = ()
    spacing_m: float = 1.0


@dataclass(frozen=True)
class Scenario:
    plan: FloorPlan
    map_file: Path
    grid_m: float
    poi_xy: FloatArray  # (p, 2)
    poi_labels: list[str | None]
    obstacles: list[Obstacle]
    dynamic_areas: list[DynamicArea]
    trips: int = 200
    reuse: float = 0.5
    seed: int = 0
    sensors: SensorModel = field(default_factory=SensorModel)
    source: Path | None = None

    @property
    def name(self) -> str:
        return str(self.source) if self.source is not None else "scenario"


def load_scenario(path: str | Path) -> Scenario:
    """Read and check a scenario file; errors name the file, the line and the field."""
    located = load_located_yaml(path, "scenario file")
    validate(located, SCENARIO_SCHEMA)
    data = located.data
    source = located.path
    try:
        map_file = (source.parent / data["map"]).resolve()
        found = map_file.is_file()
    except OSError as error:  # a name too long, a loop of links (found by make fuzz)
        raise InputFileError(
            source, f"map: {data['map']}: {error.strerror or error}", located.line_of(("map",))
        ) from None
    if not found:
        raise InputFileError(source, f"map: {data['map']} not found", located.line_of(("map",)))
    plan = load_map(map_file)
    materials: dict[str, float] = {k: float(v) for k, v in (data.get("materials") or {}).items()}
    obstacles = []
    for index, entry in enumerate(data.get("obstacles") or []):
        material = entry.get("material")
        if material is not None and material not in materials:
            raise InputFileError(
                source,
                f"obstacles[{index}].material {material!r} is not in materials",
                located.line_of(("obstacles", index, "material")),
            )
        transmission = DEFAULT_TRANSMISSION if material is None else materials[material]
        obstacles.append(Obstacle(np.asarray(entry["polygon"], dtype=np.float64), transmission))
    dynamic = [
        DynamicArea(
            polygon=np.asarray(entry["polygon"], dtype=np.float64),
            size_m=(float(entry["size_m"][0]), float(entry["size_m"][1])),
            count=int(entry.get("count", 1)),
        )
        for entry in data.get("dynamic_areas") or []
    ]
    poi = np.array([[p["x"], p["y"]] for p in data["points_of_interest"]], dtype=np.float64)
    free = plan.is_free_point(poi)
    for bad in np.flatnonzero(~free):
        index = int(bad)
        raise InputFileError(
            source,
            f"points_of_interest[{index}] ({poi[index, 0]:g}, {poi[index, 1]:g}) is not in "
            f"the free space of {data['map']}",
            located.line_of(("points_of_interest", index)),
        )
    sensor_data = data.get("sensors") or {}
    sensors = SensorModel(
        range_m=float(sensor_data.get("range_m", SensorModel.range_m)),
        beta_per_m=float(sensor_data.get("beta_per_m", SensorModel.beta_per_m)),
        cost=float(sensor_data.get("cost", SensorModel.cost)),
        cost_areas=tuple(
            (np.asarray(area["polygon"], dtype=np.float64), float(area["cost"]))
            for area in sensor_data.get("cost_areas") or []
        ),
        spacing_m=float(sensor_data.get("spacing_m", SensorModel.spacing_m)),
    )
    return Scenario(
        plan=plan,
        map_file=map_file,
        grid_m=float(data.get("grid_m", 0.25)),
        poi_xy=poi,
        poi_labels=[p.get("label") for p in data["points_of_interest"]],
        obstacles=obstacles,
        dynamic_areas=dynamic,
        trips=int(data.get("trips", 200)),
        reuse=float(data.get("reuse", 0.5)),
        seed=int(data.get("seed", 0)),
        sensors=sensors,
        source=source,
    )
