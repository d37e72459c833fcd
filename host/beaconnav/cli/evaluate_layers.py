"""``beaconnav evaluate --layer crb|gdop|resilience``: the anchor-geometry map of a deployment."""

from __future__ import annotations

import argparse
import math
from typing import Any

import numpy as np

from beaconnav.deployment import Deployment
from beaconnav.errors import BeaconnavError
from beaconnav.geometry import shape_for
from beaconnav.maps.floorplan import FloorPlan
from beaconnav.placement.grid_render import write_grid_png
from beaconnav.placement.inputs import writing
from beaconnav.placement.layers import anchor_layer, flip_risk_zones

LABELS = {
    "crb": "CRB on the position error (m)",
    "gdop": "GDOP",
    "resilience": "noise resilience: range error that flips the fix (m)",
}


def write_layer(
    args: argparse.Namespace, plan: FloorPlan, deployment: Deployment
) -> dict[str, Any]:
    for option, value in (("--sigma0-m", args.sigma0_m), ("--sigma-per-m", args.sigma_per_m)):
        if not (math.isfinite(value) and value >= 0):
            raise BeaconnavError(f"{option} must be a number >= 0, not {value}")
    if args.sigma0_m == 0 and args.sigma_per_m == 0 and args.layer == "crb":
        raise BeaconnavError("--layer crb needs range noise: --sigma0-m or --sigma-per-m > 0")
    shape = shape_for(deployment.model)
    beacon_xy = np.array([[b.x, b.y] for b in deployment.beacons], dtype=np.float64)
    theta = np.array([b.theta_deg for b in deployment.beacons], dtype=np.float64)
    layer = anchor_layer(plan, beacon_xy, theta, shape, args.layer, args.sigma0_m, args.sigma_per_m)
    zones = flip_risk_zones(plan, beacon_xy, theta, shape, args.sigma0_m, args.sigma_per_m)
    free = plan.free
    finite = layer.values[np.isfinite(layer.values)]
    with writing(args.layer_png):
        write_grid_png(
            plan,
            layer.values,
            args.layer_png,
            title=f"{args.deployment}: {args.layer} (hatched: flip-risk zones)",
            label=LABELS[args.layer],
            beacon_xy=beacon_xy,
            zones=zones.mask,
            colour_map="viridis_r" if args.layer == "resilience" else "magma",
            clip_quantile=None if args.layer == "resilience" else 0.95,
        )
    return {
        "name": args.layer,
        "unit": layer.unit,
        "median": float(np.median(finite)) if finite.size else math.nan,
        "defined_fraction": float(finite.size / max(1, int(free.sum()))),
        "flip_risk_area_m2": zones.area_m2,
        "flip_risk_fraction": float(zones.mask.sum() / max(1, int(free.sum()))),
    }
