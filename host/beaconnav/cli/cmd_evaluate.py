"""``beaconnav evaluate``: score a deployment on a map and path (utility, class fractions, PNG)."""

from __future__ import annotations

import argparse
import dataclasses
import json
from typing import Any

import numpy as np

from beaconnav.cli.argtypes import add_budget_arguments, finite_non_negative_float, with_budget
from beaconnav.deployment import CLASS_NAMES, load_deployment
from beaconnav.errors import BeaconnavError
from beaconnav.fileio import check_run_files, write_text_atomic
from beaconnav.geometry import shape_for
from beaconnav.maps.mapio import map_input_files
from beaconnav.placement.faults import loss_summary, single_beacon_losses
from beaconnav.placement.inputs import deployment_candidates, load_inputs, problem_for, writing
from beaconnav.placement.problem import class_fractions
from beaconnav.placement.route_model import (
    RouteModel,
    blind_stretches,
    route_problem,
    score_placement,
)

#: Route-model fields `place` records in the deployment's score.route (name in the file).
ROUTE_FIELDS = ("speed_mps", "range_sigma0_m", "range_sigma_per_m", "p_clean", "quantile")


def route_model_of(score: dict[str, Any] | None) -> RouteModel:
    """The route model `place` used (score.route), else the defaults."""
    recorded = (score or {}).get("route") or {}
    values: dict[str, Any] = {
        name: float(recorded[name]) for name in ROUTE_FIELDS if name in recorded
    }
    return dataclasses.replace(RouteModel(), **values)


def register(subparsers: Any) -> None:
    parser = subparsers.add_parser(
        "evaluate",
        description="Utility f = sum w(x) u(x) ds along the path and the fraction of path length "
        "in each coverage class (0, 1, 2, well-heard, well-seen), using the coverage model "
        "recorded in the deployment file (shape, range, utility table, sample spacing); the "
        "route objective (predicted worst and mean position error along the route in order, "
        "longest stretch without a range, with the route model recorded by `place`); and "
        "fault tolerance: every objective again with each single beacon dead (per beacon, "
        "worst and mean).",
    )
    parser.add_argument("--map", required=True, help="ROS map YAML or plain floor plan YAML")
    parser.add_argument("--path", required=True, help="path YAML (waypoints)")
    parser.add_argument("--deployment", required=True, help="deployment.yaml")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--json-out", metavar="FILE", help="write the same JSON object to FILE")
    parser.add_argument("--png", help="write a picture of the classes along the path")
    layers = parser.add_argument_group(
        "anchor-geometry layers (Dulman et al.): per free cell, from the beacons that hear it"
    )
    layers.add_argument(
        "--layer",
        choices=("crb", "gdop", "resilience"),
        help="crb: Cramer-Rao bound on the position error (m) for ranges with sigma = "
        "sigma0 + k*r; gdop: geometric dilution of precision; resilience: the smallest range "
        "error (m) that can flip the fix to its mirror image across two beacons' line "
        "(noise-resilience metric nr); flip-risk zones (resilience < 3 sigma) are hatched",
    )
    layers.add_argument("--layer-png", metavar="FILE", help="write the --layer map here")
    layers.add_argument(
        "--sigma0-m", type=finite_non_negative_float, default=0.01, help="range sigma at 0 m"
    )
    layers.add_argument(
        "--sigma-per-m",
        type=finite_non_negative_float,
        default=0.002,
        help="growth of range sigma per metre",
    )
    from beaconnav.cli.evaluate_montecarlo import add_arguments

    add_arguments(parser)
    add_budget_arguments(parser, "max_cells", "max_samples", "max_duration_s")
    parser.set_defaults(func=with_budget(run))


def evaluate_files(map_file: str, path_file: str, deployment_file: str) -> dict[str, Any]:
    deployment = load_deployment(deployment_file)
    # The deployment's model is authoritative, sample spacing included: it is what `place`
    # scored, even when the path file asks for another spacing.
    inputs = load_inputs(map_file, path_file, deployment.model, deployment.model.sample_spacing_m)
    candidates = deployment_candidates(deployment, inputs.plan)
    problem = problem_for(inputs, candidates)
    chosen = np.arange(candidates.k)
    rp = route_problem(
        problem.covers,
        problem.candidate_xy,
        problem.sample_xy,
        inputs.path.sample_w,
        inputs.path.sample_length_m,
        candidates.k,
        route_model_of(deployment.score),
    )
    route = score_placement(rp, chosen)
    heard = np.asarray(problem.covers.any(axis=0), dtype=bool)
    losses = single_beacon_losses(problem, rp, chosen.tolist())
    return {
        "route": route,
        "blind_stretches": blind_stretches(heard, rp.length_m),
        "losses": losses,
        "deployment": deployment,
        "inputs": inputs,
        "problem": problem,
        "classes": problem.classes(chosen),
        "utility": problem.evaluate(chosen),
        "fractions": class_fractions(problem, chosen),
    }


def run(args: argparse.Namespace) -> int:
    check_run_files(
        {
            "--map": map_input_files(args.map),
            "--path": args.path,
            "--deployment": args.deployment,
        },
        {
            "--png": (args.png, "png"),
            "--json-out": (args.json_out, "json"),
            "--layer-png": (args.layer_png, "png"),
        },
    )
    if (args.layer is None) != (args.layer_png is None):
        raise BeaconnavError("--layer and --layer-png go together")
    if args.monte_carlo is not None:
        if args.png or args.layer:
            raise BeaconnavError("--monte-carlo does not draw: drop --png / --layer")
        from beaconnav.cli.evaluate_montecarlo import run_monte_carlo

        return run_monte_carlo(args)
    result = evaluate_files(args.map, args.path, args.deployment)
    inputs = result["inputs"]
    deployment = result["deployment"]
    if args.png:
        from beaconnav.placement.render import render_png

        with writing(args.png):
            render_png(
                inputs.plan,
                args.png,
                sample_xy=inputs.path.sample_xy,
                sample_class=result["classes"],
                polyline_xy=inputs.path.polyline_xy,
                beacons=[(b.x, b.y, b.theta_deg) for b in deployment.beacons],
                shape=shape_for(deployment.model),
                title=f"{args.deployment}: utility {result['utility']:.3f}",
            )
    layer_numbers: dict[str, Any] | None = None
    if args.layer:
        from beaconnav.cli.evaluate_layers import write_layer

        layer_numbers = write_layer(args, inputs.plan, deployment)
    fractions = result["fractions"]
    route = result["route"]
    ids = [b.id for b in deployment.beacons]
    losses = result["losses"]
    payload: dict[str, Any] = {
        "utility": result["utility"],
        "path_length_m": inputs.path.length_m,
        "class_fractions": {name: fractions[name] for name in CLASS_NAMES},
        "route": {
            "worst_m": route.worst_m,
            "mean_m": route.mean_m,
            "longest_blind_m": route.longest_blind_m,
            "blind_fraction": route.blind_fraction,
        },
        "faults": {
            "single_beacon": [
                {"beacon_id": ids[loss.position], **loss.to_json_dict()} for loss in losses
            ],
            "summary": loss_summary(losses),
        },
    }
    if layer_numbers is not None:
        payload["layer"] = layer_numbers
    numbers = json.dumps(payload)
    if args.json_out:
        write_text_atomic(args.json_out, numbers + "\n")
    if args.json:
        print(numbers)
        return 0
    print(f"deployment   {args.deployment} ({len(deployment.beacons)} beacons)")
    print(f"utility      {result['utility']:.4f}")
    print(f"path length  {inputs.path.length_m:.2f} m ({inputs.path.sample_xy.shape[0]} samples)")
    for name in CLASS_NAMES:
        label = {"0": "0 beacons", "1": "1 beacon", "2": "2 beacons"}.get(name, name)
        print(f"  {label:<11} {100 * fractions[name]:6.2f} %")
    print(
        f"route        predicted error worst {100 * route.worst_m:.1f} cm, mean "
        f"{100 * route.mean_m:.1f} cm; longest stretch without a range "
        f"{route.longest_blind_m:.2f} m ({100 * route.blind_fraction:.1f} % of the route blind)"
    )
    if losses:
        print("one beacon dead:")
        for loss in sorted(losses, key=lambda item: -item.newly_blind_m):
            print(
                f"  if beacon {ids[loss.position]} dies, {loss.newly_blind_m:.1f} m of the route "
                f"go blind (longest {loss.longest_blind_m:.1f} m), utility "
                f"{loss.utility:.2f} (-{loss.utility_loss:.2f}), worst error "
                f"{100 * loss.worst_m:.1f} cm"
            )
        summary = loss_summary(losses)
        print(
            f"  over single losses: utility worst {summary['utility']['worst']:.2f} mean "
            f"{summary['utility']['mean']:.2f}; worst error worst "
            f"{100 * (summary['worst_m']['worst'] or 0):.1f} cm mean "
            f"{100 * (summary['worst_m']['mean'] or 0):.1f} cm; longest blind worst "
            f"{summary['longest_blind_m']['worst']:.1f} m"
        )
    if args.png:
        print(f"wrote {args.png}")
    if layer_numbers is not None:
        unit = layer_numbers["unit"]
        print(
            f"{args.layer:<12} median {layer_numbers['median']:.4g} {unit} over "
            f"{100 * layer_numbers['defined_fraction']:.1f} % of the free cells; flip-risk zones "
            f"{layer_numbers['flip_risk_area_m2']:.2f} m^2 -> {args.layer_png}"
        )
    return 0
