"""``deployment.yaml``: the beacon table every part of beaconnav agrees on.

Written by ``beaconnav place``; read by the localiser, the simulator, the deployment sheets
and the firmware build (beacon ids). The JSON Schema lives in
``beaconnav/schemas/deployment.schema.json``; :func:`load_deployment` validates against it and
reports the file, line and field of the first problem.

Example::

    format: beaconnav-deployment
    version: 1
    map: {file: office.yaml}
    path: {file: office-route.yaml}
    heatmap: {file: heat.npz}   # optional: the route heat map the placement was weighted by
    model:
      coverage: triangle        # or disc
      half_angle_deg: 27.5      # SRF04: ~55 degree beam
      max_range_m: 3.0
      utility: {"0": 0, "1": 1, "2": 2, well_heard: 3, well_seen: 5}
      sample_spacing_m: 0.1
      orientations: 16
    beacons:
      - {id: 1, x: 0.0, y: 0.0, theta_deg: 45.0, height_m: 2.2}
    score: {utility: 12.5, algorithm: exact, seed: 1, upper_bound: 12.5, gap: 0.0}
    site: {radio_channel: 76, radio_address: BNAV1}   # optional; absent = firmware defaults
    calibration: {range_scale: 1.07, range_offsets_m: {"3": 0.05}}   # optional: host residual

Coordinates are metres in the map frame; ``theta_deg`` is the beam axis, counter-clockwise
from +x. Beacon ids are any non-negative integers (a survey's or another system's numbering
works as it is); only beacons a robot board drives over the radio need ids 1..254 (0 is "no
beacon" and 255 "broadcast" there), checked by :func:`check_radio_ids` where an id reaches a
radio (simulating board traffic, flashing, configuring, the sheet).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from enum import IntEnum
from importlib import resources
from pathlib import Path
from typing import Any

import yaml

from beaconnav.errors import BeaconnavError, InputFileError
from beaconnav.fileio import write_text_atomic
from beaconnav.protocol.constants import RANGE_COVERAGE_DEFAULT_MM
from beaconnav.yamlio import load_located_yaml, validate

FORMAT = "beaconnav-deployment"
VERSION = 1


class CoverageClass(IntEnum):
    """How well a path sample is covered (placement paper, section IV-C/D): the value is the
    class id (``PlacementProblem.classes``, index into ``PlacementProblem.utility``), ``key``
    its name in deployment files and JSON."""

    NONE = 0  #: no chosen beacon covers the sample
    ONE = 1  #: exactly one
    TWO = 2  #: exactly two
    WELL_HEARD = 3  #: three or more, sample outside the hull of their positions
    WELL_SEEN = 4  #: three or more, sample in the closed hull of their positions

    @property
    def key(self) -> str:
        return str(self.value) if self < CoverageClass.WELL_HEARD else self.name.lower()


#: The class keys in id order ("0", "1", "2", "well_heard", "well_seen").
CLASS_NAMES: tuple[str, ...] = tuple(cls.key for cls in CoverageClass)

#: Utility per coverage class, the placement paper's default table (0/1/2/3/5).
DEFAULT_UTILITY: dict[str, float] = dict(zip(CLASS_NAMES, (0.0, 1.0, 2.0, 3.0, 5.0), strict=True))

#: SRF04 defaults: Devantech gives the beam as about 55 degrees wide at the -6 dB points
#: (27.5 degrees either side of the axis) and ~3 m of range (the spec's
#: range.coverage_default_mm); sources in docs/placement.md.
DEFAULT_HALF_ANGLE_DEG = 27.5
DEFAULT_MAX_RANGE_M = RANGE_COVERAGE_DEFAULT_MM / 1000.0
DEFAULT_SAMPLE_SPACING_M = 0.1
DEFAULT_ORIENTATIONS = 16


#: Ids a beacon can carry on the radio.
RADIO_IDS = range(1, 255)


def check_radio_ids(deployment: Deployment, purpose: str) -> None:
    """Raise when a beacon id cannot go on the radio (outside 1..254)."""
    bad = [beacon.id for beacon in deployment.beacons if beacon.id not in RADIO_IDS]
    if bad:
        where = f"{deployment.source}: " if deployment.source is not None else ""
        listed = ", ".join(str(i) for i in bad)
        raise BeaconnavError(
            f"{where}beacon ids {listed} cannot go on the radio (ids 1..254), needed to {purpose}"
        )


def schema() -> dict[str, Any]:
    text = resources.files("beaconnav").joinpath("schemas/deployment.schema.json").read_text()
    loaded: dict[str, Any] = json.loads(text)
    return loaded


@dataclass(frozen=True)
class Beacon:
    id: int
    x: float
    y: float
    theta_deg: float
    height_m: float | None = None
    label: str | None = None


@dataclass(frozen=True)
class CoverageModel:
    coverage: str = "triangle"
    half_angle_deg: float = DEFAULT_HALF_ANGLE_DEG
    max_range_m: float = DEFAULT_MAX_RANGE_M
    utility: dict[str, float] = field(default_factory=lambda: dict(DEFAULT_UTILITY))
    sample_spacing_m: float = DEFAULT_SAMPLE_SPACING_M
    orientations: int = DEFAULT_ORIENTATIONS


@dataclass(frozen=True)
class Site:
    """Radio settings shared by a site's beacons and robot; ``None`` = the firmware default."""

    radio_channel: int | None = None
    radio_address: str | None = None


@dataclass(frozen=True)
class RangeCalibration:
    """What the host estimated on top of the board's own correction (one owner each).

    The board applies the offset/scale it was configured with; ranges arrive corrected by
    those. What is left, ``measured = range_scale * true + range_offsets_m[id]``, is this
    block: estimated by the filter or the smoother, read back by both (so it is applied once,
    by the host), and what ``calibrate`` would send to a board (the block is then cleared:
    the board owns it from then on).
    """

    range_scale: float = 1.0
    range_offsets_m: dict[int, float] = field(default_factory=dict)
    range_scale_sigma: float | None = None
    estimated_by: str | None = None
    #: The board calibration (offset in us, scale) these ranges were corrected with when the
    #: residual was estimated, when known: ``calibrate --from-deployment`` records what it sent
    #: beside what it leaves, so that a later hand-over is on top of the right one.
    board_offset_us: float | None = None
    board_scale: float | None = None

    def true_range_m(self, beacon_id: int, measured_m: float) -> float:
        return (measured_m - self.range_offsets_m.get(beacon_id, 0.0)) / self.range_scale

    def to_dict(self) -> dict[str, Any]:
        data: dict[str, Any] = {"range_scale": float(self.range_scale)}
        if self.range_scale_sigma is not None:
            data["range_scale_sigma"] = float(self.range_scale_sigma)
        if self.range_offsets_m:
            data["range_offsets_m"] = {
                str(k): float(v) for k, v in sorted(self.range_offsets_m.items())
            }
        if self.estimated_by is not None:
            data["estimated_by"] = self.estimated_by
        if self.board_offset_us is not None and self.board_scale is not None:
            data["board"] = {
                "offset_us": float(self.board_offset_us),
                "scale": float(self.board_scale),
            }
        return data


@dataclass
class Deployment:
    beacons: list[Beacon]
    model: CoverageModel = field(default_factory=CoverageModel)
    score: dict[str, Any] | None = None
    map_file: str | None = None
    path_file: str | None = None
    #: The route heat map (``beaconnav routes heatmap``) the placement was weighted by.
    heatmap_file: str | None = None
    name: str | None = None
    source: Path | None = None
    site: Site = field(default_factory=Site)
    calibration: RangeCalibration | None = None

    def beacon_ids(self) -> list[int]:
        return [beacon.id for beacon in self.beacons]

    def by_id(self) -> dict[int, Beacon]:
        return {beacon.id: beacon for beacon in self.beacons}

    def to_dict(self) -> dict[str, Any]:
        model: dict[str, Any] = {
            "coverage": self.model.coverage,
            "half_angle_deg": float(self.model.half_angle_deg),
            "max_range_m": float(self.model.max_range_m),
            "utility": {name: float(self.model.utility[name]) for name in CLASS_NAMES},
            "sample_spacing_m": float(self.model.sample_spacing_m),
            "orientations": int(self.model.orientations),
        }
        data: dict[str, Any] = {"format": FORMAT, "version": VERSION}
        if self.name is not None:
            data["name"] = self.name
        if self.map_file is not None:
            data["map"] = {"file": self.map_file}
        if self.path_file is not None:
            data["path"] = {"file": self.path_file}
        if self.heatmap_file is not None:
            data["heatmap"] = {"file": self.heatmap_file}
        data["model"] = model
        beacons = []
        for beacon in self.beacons:
            entry: dict[str, Any] = {
                "id": int(beacon.id),
                "x": round(float(beacon.x), 6),
                "y": round(float(beacon.y), 6),
                "theta_deg": round(float(beacon.theta_deg), 6),
            }
            if beacon.height_m is not None:
                entry["height_m"] = float(beacon.height_m)
            if beacon.label is not None:
                entry["label"] = beacon.label
            beacons.append(entry)
        data["beacons"] = beacons
        if self.score is not None:
            data["score"] = self.score
        site: dict[str, Any] = {}
        if self.site.radio_channel is not None:
            site["radio_channel"] = int(self.site.radio_channel)
        if self.site.radio_address is not None:
            site["radio_address"] = self.site.radio_address
        if site:
            data["site"] = site
        if self.calibration is not None:
            data["calibration"] = self.calibration.to_dict()
        return data


def load_deployment(path: str | Path) -> Deployment:
    """Read and validate a deployment file; raises InputFileError naming line and field."""
    located = load_located_yaml(path, "deployment file")
    validate(located, schema())
    data = located.data
    seen: dict[int, int] = {}
    beacons: list[Beacon] = []
    for index, entry in enumerate(data["beacons"]):
        beacon_id = int(entry["id"])
        if beacon_id in seen:
            raise located.error(
                ("beacons", index, "id"),
                f"field beacons[{index}].id: beacon id {beacon_id} is used twice "
                f"(first at beacons[{seen[beacon_id]}])",
            )
        seen[beacon_id] = index
        beacons.append(
            Beacon(
                id=beacon_id,
                x=float(entry["x"]),
                y=float(entry["y"]),
                theta_deg=float(entry["theta_deg"]),
                height_m=None if entry.get("height_m") is None else float(entry["height_m"]),
                label=entry.get("label"),
            )
        )
    raw_model = data["model"]
    utility = dict(DEFAULT_UTILITY)
    utility.update({key: float(value) for key, value in raw_model.get("utility", {}).items()})
    model = CoverageModel(
        coverage=raw_model["coverage"],
        half_angle_deg=float(raw_model.get("half_angle_deg", DEFAULT_HALF_ANGLE_DEG)),
        max_range_m=float(raw_model["max_range_m"]),
        utility=utility,
        sample_spacing_m=float(raw_model.get("sample_spacing_m", DEFAULT_SAMPLE_SPACING_M)),
        orientations=int(raw_model.get("orientations", DEFAULT_ORIENTATIONS)),
    )
    return Deployment(
        beacons=beacons,
        model=model,
        score=data.get("score"),
        map_file=(data.get("map") or {}).get("file"),
        path_file=(data.get("path") or {}).get("file"),
        heatmap_file=(data.get("heatmap") or {}).get("file"),
        name=data.get("name"),
        source=Path(path),
        calibration=_calibration(data.get("calibration")),
        site=Site(
            radio_channel=(data.get("site") or {}).get("radio_channel"),
            radio_address=(data.get("site") or {}).get("radio_address"),
        ),
    )


def check_beacons_on_map(
    deployment: Deployment, bounds: tuple[float, float, float, float], map_name: object
) -> None:
    """Refuse a deployment with a beacon outside the map's ``(x0, y0, x1, y1)``.

    The one such check, used by every command that reads a deployment together with a map.
    """
    where = deployment.source or "deployment"
    x0, y0, x1, y1 = bounds
    for index, beacon in enumerate(deployment.beacons):
        if not (x0 <= beacon.x <= x1 and y0 <= beacon.y <= y1):
            raise InputFileError(
                where,
                f"beacon {beacon.id} (beacons[{index}]) at ({beacon.x:g}, {beacon.y:g}) is off "
                f"the map {map_name} (x {x0:g}..{x1:g}, y {y0:g}..{y1:g})",
            )


def dump_deployment(deployment: Deployment) -> str:
    header = "# beaconnav deployment: where each beacon is mounted (metres, map frame).\n"
    return header + yaml.safe_dump(deployment.to_dict(), sort_keys=False, default_flow_style=None)


def render_deployment(deployment: Deployment) -> str:
    """The file's text, re-validated against the schema so we never emit one we cannot read."""
    text = dump_deployment(deployment)
    located_data = yaml.safe_load(text)
    import jsonschema

    jsonschema.validate(located_data, schema())
    return text


def save_deployment(path: str | Path, deployment: Deployment, text: str | None = None) -> None:
    """Write atomically (``text``: what :func:`render_deployment` gave for it, if at hand)."""
    write_text_atomic(path, render_deployment(deployment) if text is None else text)


def _calibration(data: dict[str, Any] | None) -> RangeCalibration | None:
    if data is None:
        return None
    board = data.get("board")
    return RangeCalibration(
        range_scale=float(data["range_scale"]),
        range_offsets_m={int(k): float(v) for k, v in (data.get("range_offsets_m") or {}).items()},
        range_scale_sigma=data.get("range_scale_sigma"),
        estimated_by=data.get("estimated_by"),
        board_offset_us=None if board is None else float(board["offset_us"]),
        board_scale=None if board is None else float(board["scale"]),
    )
