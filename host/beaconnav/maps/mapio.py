"""Load or save a map in either format; the format is told by the YAML's keys."""

from __future__ import annotations

from pathlib import Path

from beaconnav.errors import InputFileError
from beaconnav.maps.floorplan import FloorPlan
from beaconnav.maps.plain import read_plain_map, write_plain_map
from beaconnav.maps.ros import read_ros_map, write_ros_map
from beaconnav.yamlio import load_located_yaml

MAP_FORMATS = ("ros", "plain")


def load_map(path: str | Path) -> FloorPlan:
    """A ROS map_server YAML (has ``image``) or a plain floor plan (has ``walls``)."""
    located = load_located_yaml(path, "map file")
    data = located.data
    if not isinstance(data, dict):
        raise InputFileError(located.path, "map file must be a YAML mapping")
    if "image" in data:
        return read_ros_map(located)
    if "walls" in data or data.get("format") == "beaconnav-floorplan":
        return read_plain_map(located)
    raise InputFileError(
        located.path,
        "not a map: expected a ROS map_server YAML (image, resolution, origin) "
        "or a beaconnav floor plan (walls, free)",
    )


def map_input_files(path: str | Path | None) -> list[Path]:
    """The files reading map ``path`` touches: the YAML and, for a ROS map, its image.

    For the output policy's "never overwrite an input" check, before any work: a YAML that
    cannot be read yields just itself (loading it reports the problem properly later).
    """
    if path is None:
        return []
    files = [Path(path)]
    try:
        located = load_located_yaml(path, "map file")
    except InputFileError:
        return files
    image = located.data.get("image") if isinstance(located.data, dict) else None
    if isinstance(image, str) and image:
        files.append(located.path.parent / image)
    return files


def save_map(plan: FloorPlan, path: str | Path, map_format: str = "ros") -> None:
    """Write ``plan``: ``ros`` writes ``path`` + a PGM beside it; ``plain`` one YAML."""
    if map_format == "ros":
        write_ros_map(plan, path)
    elif map_format == "plain":
        write_plain_map(plan, path)
    else:
        raise ValueError(f"unknown map format {map_format!r} (known: {', '.join(MAP_FORMATS)})")
