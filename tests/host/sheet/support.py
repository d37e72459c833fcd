"""Shared by the sheet tests: the office example and a small deployment on it."""

from __future__ import annotations

from pathlib import Path

import yaml

OFFICE = Path(__file__).parents[3] / "examples" / "office"
MAP = OFFICE / "office.yaml"
ROUTE = OFFICE / "office-route.yaml"
# Four beacons on door jambs and wall corners of the office (as `place` puts them).
BEACONS: list[dict[str, float]] = [
    {"id": 1, "x": 12.5, "y": 4.0, "theta_deg": 315.0},
    {"id": 2, "x": 13.4, "y": 4.0, "theta_deg": 135.0},
    {"id": 5, "x": 12.0, "y": 5.8, "theta_deg": 67.5},
    {"id": 7, "x": 12.0, "y": 6.0, "theta_deg": 67.5, "height_m": 2.1},
]


def write_deployment(path: Path, beacons: list[dict[str, float]]) -> Path:
    data = {
        "format": "beaconnav-deployment",
        "version": 1,
        "model": {"coverage": "triangle", "half_angle_deg": 27.5, "max_range_m": 3.0},
        "beacons": beacons,
    }
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return path
