"""``beaconnav place --strategy lattice``: disc beacons on a 1- or 2-layer triangular lattice."""

from __future__ import annotations

import argparse
import math
from dataclasses import replace
from pathlib import Path

from beaconnav.deployment import Beacon, Deployment, save_deployment
from beaconnav.errors import BeaconnavError
from beaconnav.fileio import check_run_files
from beaconnav.maps.mapio import load_map, map_input_files
from beaconnav.placement.inputs import model_from_arguments, relative_to, writing
from beaconnav.placement.lattice import lattice_layout, tla_count_formula

MAX_BEACON_ID = 254


def run_lattice(args: argparse.Namespace) -> int:
    check_run_files({"--map": map_input_files(args.map)}, {"--out": (args.out, "deployment")})
    model = replace(model_from_arguments(args), coverage="disc")
    range_m = float(model.max_range_m)
    if not (math.isfinite(range_m) and range_m > 0):
        raise BeaconnavError(f"--max-range-m must be a positive number, not {range_m}")
    plan = load_map(args.map)
    layout = lattice_layout(plan, range_m, args.lattice_layers, args.second_layer)
    if len(layout.beacon_xy) > MAX_BEACON_ID:
        raise BeaconnavError(
            f"the lattice needs {len(layout.beacon_xy)} beacons; beacon ids only go up to "
            f"{MAX_BEACON_ID} (raise --max-range-m or split the site)"
        )
    beacons = [
        Beacon(id=number, x=float(x), y=float(y), theta_deg=0.0, label=f"lattice layer {layer}")
        for number, ((x, y), layer) in enumerate(
            zip(layout.beacon_xy, layout.layer, strict=True), start=1
        )
    ]
    out = Path(args.out)
    fractions = {f"covered_by_{k + 1}": float(f) for k, f in enumerate(layout.covered_fraction)}
    deployment = Deployment(
        beacons=beacons,
        model=model,
        score={
            "strategy": "lattice",
            "layers": int(args.lattice_layers),
            "second_layer": args.second_layer if args.lattice_layers == 2 else None,
            "dropped_lattice_points": layout.dropped,
            **fractions,
        },
        map_file=relative_to(Path(args.map), out.parent),
    )
    with writing(out):
        save_deployment(out, deployment)
    width, height = plan.size_m
    covered = ", ".join(
        f"{100 * f:.1f} % heard by >= {k + 1}" for k, f in enumerate(layout.covered_fraction)
    )
    print(
        f"placed {len(beacons)} beacons on a {args.lattice_layers}-layer triangular lattice "
        f"(side {math.sqrt(3) * range_m:.2f} m; formula ceil(2LW/(3 sqrt3 R^2)) = "
        f"{tla_count_formula(width, height, range_m)} per layer for the {width:g} x {height:g} m "
        f"map box); {layout.dropped} points without free space dropped; {covered} of the free "
        f"cells -> {out}"
    )
    return 0
