# ruff: noqa: E501 - the templates read best as one document per line
"""Shared fuzz logic for the input loaders (deployment, maps, paths, candidates, JSON lines).

The promise under test is the input policy's: whatever the bytes, a loader returns a value or
raises :class:`~beaconnav.errors.BeaconnavError` (one line naming the file), within the size
budgets. Any other exception (KeyError, OverflowError, RecursionError, MemoryError, a Pillow
error nobody caught) is a crash for the fuzzer.

Pure random bytes rarely make YAML with the right keys, so besides raw input the harness
splices fuzzed text into valid documents: a number replaced by anything, YAML syntax
(anchors, aliases, merge keys, flow brackets) inserted at any point, a map image's bytes.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

from beaconnav.errors import BeaconnavError

#: Valid documents with one ``@`` where fuzzed text goes.
TEMPLATES: dict[str, str] = {
    "deployment": (
        "format: beaconnav-deployment\nversion: 1\nmodel: {coverage: triangle, "
        "half_angle_deg: 27.5, max_range_m: @}\nbeacons:\n  - {id: 1, x: 1.0, y: 2.0, "
        "theta_deg: 45, height_m: 2.2}\n  - {id: 2, x: 3.0, y: 1.0, theta_deg: 90}\n"
    ),
    "plain-map": (
        "format: beaconnav-floorplan\nversion: 1\nresolution_m: 0.1\nwalls:\n"
        "  - [[0, 0], [4, 0], [4, @], [0, 3], [0, 0]]\nfree:\n  - [[0, 0], [4, 0], [4, 3], [0, 3]]\n"
    ),
    "ros-map": "image: img.pgm\nresolution: @\norigin: [0.0, 0.0, 0.0]\nnegate: 0\n",
    "path": (
        "sample_spacing_m: 0.5\nwaypoints:\n  - {x: 0.5, y: 0.5}\n  - {x: @, y: 2.5, weight: 2}\n"
    ),
    "candidates": "mounting_points:\n  - {x: 0.1, y: 0.1, theta_deg: [0, @]}\n  - {x: 3.9, y: 0.1}\n",
    "truth": '{"t": 0, "x": 1, "y": 1, "theta_deg": 0}\n{"t": @, "x": 2, "y": 1, "theta_deg": 0}\n',
    "poses": '{"t": 0, "x": 1, "y": 1}\n{"t": 1, "x": @, "y": 1}\n',
    "odometry": '{"t": 0, "x": 0, "y": 0, "theta": 0}\n{"t": 0.1, "x": @, "y": 0, "theta": 0}\n',
    "scenario": (
        "format: beaconnav-scenario\nversion: 1\nmap: plan.yaml\ntrips: 5\n"
        "points_of_interest: [{x: 1, y: 1}, {x: @, y: 2}]\nsensors: {range_m: 3, spacing_m: 1}\n"
    ),
    "filter-config": "filter:\n  n_particles: 500\nranges:\n  sigma0_m: @\nrunner: {rate_hz: 5}\n",
}
KINDS = tuple(TEMPLATES)

#: Tokens the fuzzer may splice in: the syntax an attacker reaches for first.
TOKENS = ("&a ", "*a", "<<: ", "[", "]", "{", "}", ": ", "- ", "\n", "!!python/object ", "'",
          '"', "9" * 400, "1.0e+400", ".nan", "-.inf", "~", "\t", "#", "? ", "|", ">")  # fmt: skip

#: A small valid 8-bit PGM: 4 x 3, free in the middle.
PGM = b"P5\n4 3\n255\n" + bytes([0, 0, 0, 0, 0, 254, 254, 0, 0, 0, 0, 0])


def _loader(kind: str) -> Callable[[Path], Any]:
    if kind == "deployment":
        from beaconnav.deployment import load_deployment

        return load_deployment
    if kind in ("plain-map", "ros-map"):
        from beaconnav.maps.mapio import load_map

        return load_map
    if kind == "path":
        from beaconnav.maps.paths import load_path

        return load_path
    if kind == "candidates":
        from beaconnav.maps.floorplan import floor_plan_from_text
        from beaconnav.placement.candidates import load_candidates

        plan = floor_plan_from_text("#####\n#...#\n#...#\n#####", resolution_m=1.0)
        return lambda path: load_candidates(path, plan, 4)
    if kind in ("truth", "poses"):
        from beaconnav.localize.score import parse_poses, parse_truth, read_json_lines

        def read_scored(path: Path) -> Any:
            if kind == "truth":
                return parse_truth(read_json_lines(path, "truth", ("t", "x", "y", "theta_deg")))
            return parse_poses(read_json_lines(path, "poses", ("t", "x", "y")))

        return read_scored
    if kind == "odometry":
        from beaconnav.ingest import read_odometry_jsonl

        return read_odometry_jsonl
    if kind == "scenario":
        from beaconnav.placement.mobility.scenario import load_scenario

        return load_scenario
    if kind == "filter-config":
        from beaconnav.localize.settings import build, load_settings_file

        return lambda path: build(load_settings_file(path), 10.0)
    raise ValueError(kind)


class Workspace:
    """One temporary directory reused for every input (files rewritten in place)."""

    def __init__(self) -> None:
        self.root = Path(tempfile.mkdtemp(prefix="bn-fuzz-loaders-"))
        # The floor plan a fuzzed scenario names (4 x 3 m of free space).
        (self.root / "plan.yaml").write_text(
            "format: beaconnav-floorplan\nversion: 1\nresolution_m: 0.1\n"
            "walls: [[[0, 0], [4, 0], [4, 3], [0, 3], [0, 0]]]\n"
            "free: [[[0, 0], [4, 0], [4, 3], [0, 3]]]\n"
        )

    def write(self, name: str, data: bytes) -> Path:
        path = self.root / name
        path.write_bytes(data)
        return path


def check_loader_input(
    workspace: Workspace, kind: str, document: bytes, image: bytes | None = None
) -> None:
    """Load ``document`` as ``kind``: a value or a BeaconnavError, nothing else."""
    path = workspace.write("input.yaml", document)
    image_path = workspace.root / "img.pgm"
    if image is not None:
        image_path.write_bytes(image)
    elif image_path.exists():
        os.unlink(image_path)
    try:
        _loader(kind)(path)
    except BeaconnavError as error:
        text = str(error)
        assert "\n" not in text.strip(), f"error is not one line: {text!r}"
        assert text, "empty error message"


def spliced(kind: str, value: str, token: str, position: int) -> bytes:
    """The template for ``kind`` with ``value`` as its number and ``token`` inserted."""
    text = TEMPLATES[kind].replace("@", value)
    position = position % (len(text) + 1)
    return (text[:position] + token + text[position:]).encode("utf-8", "surrogatepass")
