"""``beaconnav maps``: random maps as in the placement paper, pictures, format conversion."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from beaconnav.cli.argtypes import (
    add_budget_arguments,
    float_in,
    int_in,
    seed,
    with_budget,
)
from beaconnav.errors import BeaconnavError
from beaconnav.fileio import check_run_files
from beaconnav.limits import check_size
from beaconnav.maps.mapio import MAP_FORMATS, load_map, map_input_files, save_map
from beaconnav.maps.paths import load_path, sample_path, save_path
from beaconnav.maps.random_map import RandomMapSpec, generate_random_map
from beaconnav.placement.candidates import MountingPoint, save_mounting_points
from beaconnav.placement.inputs import add_wall_arguments, walls_from_arguments, writing

#: Hallway cells of a random map, per side (the paper's maps are about 14 x 9).
MAX_GRID_CELLS = 1000


def register(subparsers: Any) -> None:
    parser = subparsers.add_parser("maps", description=__doc__)
    actions = parser.add_subparsers(dest="maps_command", metavar="ACTION")
    actions.required = True

    random_parser = actions.add_parser(
        "random",
        help="a random hallway map + path (+ candidates) as in the paper",
        description="Writes DIR/map.yaml + DIR/map.pgm (ROS map), DIR/path.yaml and "
        "DIR/candidates.yaml (the hallway wall corners).",
    )
    random_parser.add_argument("--seed", type=seed, required=True)
    random_parser.add_argument("--out", required=True, help="output directory")
    defaults = RandomMapSpec()
    random_parser.add_argument(
        "--cols", type=int_in(2, MAX_GRID_CELLS), default=defaults.cols, help="hallway cells"
    )
    random_parser.add_argument(
        "--rows", type=int_in(1, MAX_GRID_CELLS), default=defaults.rows, help="hallway cells"
    )
    random_parser.add_argument(
        "--cell-m", type=float_in(0.01, 100.0), default=defaults.cell_m, help="hallway cell, m"
    )
    random_parser.add_argument(
        "--resolution-m",
        type=float_in(0.001, 10.0),
        default=defaults.resolution_m,
        help="map pixel, m",
    )
    add_budget_arguments(random_parser, "max_cells", "max_samples")
    random_parser.set_defaults(func=with_budget(run_random))

    show = actions.add_parser("show", help="draw a map (and a path) to a PNG")
    show.add_argument("--map", required=True)
    show.add_argument("--path")
    show.add_argument("--candidates", action="store_true", help="mark wall-corner candidates")
    show.add_argument("--png", required=True)
    add_wall_arguments(show)
    add_budget_arguments(show, "max_cells", "max_samples")
    show.set_defaults(func=with_budget(run_show))

    convert = actions.add_parser("convert", help="rewrite a map as ROS or plain YAML")
    convert.add_argument("--map", required=True)
    convert.add_argument("--out", required=True)
    convert.add_argument("--format", choices=MAP_FORMATS, required=True)
    add_budget_arguments(convert, "max_cells")
    convert.set_defaults(func=with_budget(run_convert))


def run_random(args: argparse.Namespace) -> int:
    if args.cols < 2 or args.rows < 1 or args.cell_m <= 0 or args.resolution_m <= 0:
        raise BeaconnavError("random maps need --cols >= 2, --rows >= 1 and positive sizes")
    per_cell = args.cell_m / args.resolution_m
    if abs(per_cell - round(per_cell)) > 1e-9:
        raise BeaconnavError("--cell-m must be a whole number of --resolution-m cells")
    spec = RandomMapSpec(
        cols=args.cols, rows=args.rows, cell_m=args.cell_m, resolution_m=args.resolution_m
    )
    margin = 2 * spec.margin_cells
    check_size(
        (args.cols * per_cell + margin) * (args.rows * per_cell + margin),
        f"a {args.cols} x {args.rows} hallway map at {per_cell:g} px per cell, in pixels,",
        "max_cells",
    )
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise BeaconnavError(f"{out}: cannot write: it exists and is not a directory")
    check_run_files(
        {},
        {
            "map.yaml": (out / "map.yaml", "map"),
            "map.pgm": (out / "map.pgm", "pgm"),
            "path.yaml": (out / "path.yaml", "path"),
            "candidates.yaml": (out / "candidates.yaml", "candidates"),
        },
        creates=out,
    )
    generated = generate_random_map(args.seed, spec)
    points = [MountingPoint(float(x), float(y)) for x, y in generated.plan.corner_xy]
    # The one directory this command promises to create; its parent must exist, so a typo
    # in --out cannot scatter new directories.
    if not out.parent.is_dir():
        raise BeaconnavError(f"{out}: directory {out.parent} does not exist")
    with writing(out):
        out.mkdir(exist_ok=True)
        save_map(generated.plan, out / "map.yaml", "ros")
        save_path(generated.path, out / "path.yaml")
        save_mounting_points(points, out / "candidates.yaml")
    sampled = sample_path(generated.plan, generated.path)
    print(
        f"wrote {out}/map.yaml (+ map.pgm), path.yaml ({sampled.length_m:.1f} m, "
        f"{len(generated.path.waypoints)} waypoints), candidates.yaml ({len(points)} corners)"
    )
    return 0


def run_show(args: argparse.Namespace) -> int:
    from beaconnav.placement.candidates import corner_candidates
    from beaconnav.placement.render import render_png

    check_run_files(
        {"--map": map_input_files(args.map), "--path": args.path}, {"--png": (args.png, "png")}
    )
    plan = load_map(args.map)
    sampled = sample_path(plan, load_path(args.path)) if args.path else None
    walls = walls_from_arguments(args)
    corners = (
        corner_candidates(
            plan, min_wall_area_m2=walls.min_wall_area_m2, tolerance_m=walls.tolerance_m
        ).location_xy
        if args.candidates
        else None
    )
    render_png(
        plan,
        Path(args.png),
        sample_xy=None if sampled is None else sampled.sample_xy,
        polyline_xy=None if sampled is None else sampled.polyline_xy,
        candidate_xy=corners,
        title=str(args.map),
    )
    print(f"wrote {args.png}")
    return 0


def run_convert(args: argparse.Namespace) -> int:
    out = Path(args.out)
    image = out.with_suffix(".pgm") if args.format == "ros" else None
    if image is not None and image == out:
        raise BeaconnavError(
            f"--out {out}: a ROS map's YAML needs a name other than its image {image.name} "
            "(use .yaml)"
        )
    check_run_files(
        {"--map": map_input_files(args.map)},
        {"--out": (out, "map"), "--out image": (image, "pgm")},
    )
    plan = load_map(args.map)
    with writing(args.out):
        save_map(plan, args.out, args.format)
    print(f"wrote {args.out} ({args.format})")
    return 0
