"""Shared by ``place`` and ``evaluate``: model options, loading inputs, deployment <-> poses."""

from __future__ import annotations

import argparse
import contextlib
import math
import os
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from beaconnav.deployment import (
    CLASS_NAMES,
    DEFAULT_HALF_ANGLE_DEG,
    DEFAULT_MAX_RANGE_M,
    DEFAULT_ORIENTATIONS,
    DEFAULT_SAMPLE_SPACING_M,
    DEFAULT_UTILITY,
    CoverageModel,
    Deployment,
    check_beacons_on_map,
)
from beaconnav.errors import BeaconnavError, InputFileError
from beaconnav.geometry import COVERAGE_SHAPES, shape_for
from beaconnav.limits import MAX_ABS_COORDINATE_M, MAX_ORIENTATIONS, float_in, int_in
from beaconnav.maps.floorplan import OCCUPIED, FloorPlan
from beaconnav.maps.mapio import load_map
from beaconnav.maps.paths import PathSpec, SampledPath, load_path, sample_path
from beaconnav.maps.walls import MIN_WALL_AREA_M2, STAIRCASE_TOLERANCE_M, WallCleaning
from beaconnav.placement.build import build_problem
from beaconnav.placement.candidates import (
    Candidates,
    CornerCounts,
    Reach,
    corner_candidates,
    load_candidates,
)
from beaconnav.placement.problem import PlacementProblem


def add_model_arguments(parser: argparse.ArgumentParser) -> None:
    group = parser.add_argument_group("coverage model (defaults: SRF04, docs/placement.md)")
    group.add_argument("--coverage", choices=COVERAGE_SHAPES, default="triangle")
    group.add_argument(
        "--half-angle-deg", type=float_in(0.0, 180.0, low_open=True), default=DEFAULT_HALF_ANGLE_DEG
    )
    group.add_argument("--max-range-m", type=_positive_metres, default=DEFAULT_MAX_RANGE_M)
    group.add_argument(
        "--utility",
        default=",".join(f"{DEFAULT_UTILITY[name]:g}" for name in CLASS_NAMES),
        help="utility of classes 0,1,2,well-heard,well-seen (default %(default)s)",
    )
    group.add_argument(
        "--sample-spacing-m",
        type=_positive_metres,
        default=None,
        help=f"path sample spacing (default: the path file's, else {DEFAULT_SAMPLE_SPACING_M})",
    )
    group.add_argument(
        "--orientations",
        type=int_in(1, MAX_ORIENTATIONS),
        default=DEFAULT_ORIENTATIONS,
        help=f"beam headings tried per mounting point, 1..{MAX_ORIENTATIONS} "
        f"(default {DEFAULT_ORIENTATIONS})",
    )


#: The largest speck area and staircase tolerance the wall-cleaning flags take.
MAX_WALL_AREA_M2 = 1000.0
MAX_STAIRCASE_TOLERANCE_M = 10.0


def add_wall_arguments(parser: argparse.ArgumentParser) -> None:
    """``--min-wall-area-m2`` / ``--staircase-tolerance-m``: :mod:`beaconnav.maps.walls`."""
    group = parser.add_argument_group(
        "wall cleaning (grid maps: where the wall-corner candidates may be; docs/placement.md)"
    )
    group.add_argument(
        "--min-wall-area-m2",
        type=float_in(0.0, MAX_WALL_AREA_M2),
        default=MIN_WALL_AREA_M2,
        help="occupied blobs, free islands and holes in free space smaller than this are "
        "SLAM noise specks, not walls or rooms: no beacon on them (line of sight still "
        f"stops at every occupied cell). 0 keeps every speck (default {MIN_WALL_AREA_M2:g})",
    )
    group.add_argument(
        "--staircase-tolerance-m",
        type=float_in(0.0, MAX_STAIRCASE_TOLERANCE_M),
        default=None,
        help="Douglas-Peucker tolerance that straightens the pixel staircases of rotated "
        "walls: only the grid corners within sqrt(2) x this of a vertex of the simplified "
        f"free space stay (at least one cell; default {STAIRCASE_TOLERANCE_M:g})",
    )


def walls_from_arguments(args: argparse.Namespace) -> WallCleaning:
    return WallCleaning(float(args.min_wall_area_m2), args.staircase_tolerance_m)


#: A length in metres: finite, > 0 and no bigger than any coordinate may be.
_positive_metres = float_in(0.0, MAX_ABS_COORDINATE_M, low_open=True)


def model_from_arguments(args: argparse.Namespace) -> CoverageModel:
    try:
        values = [float(part) for part in str(args.utility).split(",")]
    except ValueError:
        values = []
    if len(values) != 5 or not all(math.isfinite(v) for v in values):
        raise BeaconnavError(
            f"--utility needs five finite numbers like 0,1,2,3,5, not {args.utility!r}"
        )
    for name, value in (
        ("--half-angle-deg", args.half_angle_deg),
        ("--max-range-m", args.max_range_m),
    ):
        if not math.isfinite(value) or value <= 0:
            raise BeaconnavError(f"{name} must be a positive number, not {value}")
    if not 1 <= args.orientations <= MAX_ORIENTATIONS:
        raise BeaconnavError(
            f"--orientations must be 1..{MAX_ORIENTATIONS}, not {args.orientations}"
        )
    spacing = args.sample_spacing_m
    if spacing is not None and not (math.isfinite(spacing) and spacing > 0):
        raise BeaconnavError(f"--sample-spacing-m must be a positive number, not {spacing}")
    model = CoverageModel(
        coverage=args.coverage,
        half_angle_deg=float(args.half_angle_deg),
        max_range_m=float(args.max_range_m),
        utility=dict(zip(CLASS_NAMES, values, strict=True)),
        sample_spacing_m=float(spacing) if spacing is not None else DEFAULT_SAMPLE_SPACING_M,
        orientations=int(args.orientations),
    )
    shape_for(model)  # rejects e.g. a triangle with half_angle_deg >= 90
    return model


@dataclass
class Inputs:
    plan: FloorPlan
    spec: PathSpec
    path: SampledPath
    model: CoverageModel  # sample_spacing_m is the one actually used
    map_file: Path
    path_file: Path
    walls: WallCleaning = field(default_factory=WallCleaning)  # how grid maps' corners are found


def load_inputs(
    map_file: str | Path,
    path_file: str | Path,
    model: CoverageModel,
    spacing_override_m: float | None = None,
) -> Inputs:
    plan = load_map(map_file)
    spec = load_path(path_file)
    if spacing_override_m is not None:
        spec.sample_spacing_m = spacing_override_m
    sampled = sample_path(plan, spec, model.sample_spacing_m)
    used = replace(model, sample_spacing_m=sampled.sample_spacing_m)
    return Inputs(plan, spec, sampled, used, Path(map_file), Path(path_file))


def candidates_for(
    inputs: Inputs,
    candidates_file: str | Path | None,
    near_route: bool = False,
    counts: CornerCounts | None = None,
    progress: Callable[[float], None] | None = None,
) -> Candidates:
    """The user's mounting points, or the map's real wall corners (``near_route``: only those
    within the coverage shape's reach of a path sample; ``counts`` gets the numbers)."""
    if candidates_file is not None:
        return load_candidates(candidates_file, inputs.plan, inputs.model.orientations)
    reach = Reach(inputs.path.sample_xy, shape_for(inputs.model).reach_m) if near_route else None
    candidates = corner_candidates(
        inputs.plan,
        inputs.model.orientations,
        min_wall_area_m2=inputs.walls.min_wall_area_m2,
        reach=reach,
        counts=counts,
        tolerance_m=inputs.walls.tolerance_m,
        progress=progress,
    )
    if candidates.k == 0:
        hint = ""
        if inputs.plan.wall_polylines is None:
            occupied = int(np.count_nonzero(inputs.plan.cell_state == OCCUPIED))
            free = int(np.count_nonzero(inputs.plan.free))
            if occupied < 0.05 * free:
                # A SLAM map whose walls are grey (occupancy probabilities below the YAML's
                # occupied_thresh) has free space ending at "unknown": no real wall to mount on.
                hint = (
                    f"; only {occupied} cells are occupied against {free} free: if the walls "
                    "in the image are grey, lower occupied_thresh in the map YAML"
                )
        raise InputFileError(
            inputs.map_file,
            "no candidate beacon poses (no wall corner with a heading into free space)"
            f"{hint}; give mounting points with --candidates",
        )
    return candidates


def problem_for(inputs: Inputs, candidates: Candidates) -> PlacementProblem:
    return build_problem(inputs.plan, inputs.path, inputs.model, candidates)


def deployment_candidates(deployment: Deployment, plan: FloorPlan) -> Candidates:
    """One candidate per deployed beacon, each its own mounting point."""
    check_beacons_on_map(deployment, plan.bounds, plan.name)
    n = len(deployment.beacons)
    return Candidates(
        xy=np.array([[b.x, b.y] for b in deployment.beacons], dtype=np.float64).reshape(n, 2),
        theta_deg=np.array([b.theta_deg for b in deployment.beacons], dtype=np.float64),
        location=np.arange(n, dtype=np.int64),
        location_xy=np.array([[b.x, b.y] for b in deployment.beacons], dtype=np.float64).reshape(
            n, 2
        ),
        labels=[b.label for b in deployment.beacons],
    )


def relative_to(target: Path, directory: Path) -> str:
    """``target`` as written in a file inside ``directory`` (relative when possible)."""
    try:
        return os.path.relpath(target.resolve(), directory.resolve())
    except ValueError:  # different drive on Windows
        return str(target.resolve())


@contextlib.contextmanager
def writing(path: str | Path) -> Iterator[None]:
    """Turn an OS error while writing ``path`` into one clear line."""
    try:
        yield
    except OSError as error:
        raise BeaconnavError(f"{path}: cannot write: {error.strerror or error}") from None
