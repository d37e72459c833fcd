"""``beaconnav place --site site.yaml --out DIR``: every floor of a site placed, a global budget
split optimally across floors (:mod:`beaconnav.placement.site`), the solves on the engine.

Writes ``DIR/<floor>.yaml`` (one deployment per floor), all or none, and prints one line per
floor and the site's total. The objective is the paper's additive utility, so the site's
utility is the sum of its floors'.
"""

from __future__ import annotations

import argparse
import os
import sys
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from beaconnav.deployment import dump_deployment
from beaconnav.engine import EngineChoice, check_choice, run_tasks
from beaconnav.errors import BeaconnavError
from beaconnav.fileio import check_run_files, write_files_atomic
from beaconnav.maps.mapio import map_input_files
from beaconnav.placement.build import heard_candidates
from beaconnav.placement.candidates import Candidates
from beaconnav.placement.decompose import RegionResult, RegionTask, solve_region
from beaconnav.placement.inputs import Inputs, candidates_for, load_inputs, problem_for
from beaconnav.placement.problem import PlacementProblem
from beaconnav.placement.search import Solution
from beaconnav.placement.site import Site, load_site, split_budget


@dataclass(frozen=True)
class FloorProblem:
    inputs: Inputs
    candidates: Candidates
    problem: PlacementProblem

    @property
    def mounting_points(self) -> int:
        return int(np.unique(self.problem.candidate_location).size)


def check_site_arguments(args: argparse.Namespace) -> None:
    for option, value in (
        ("--map", args.map),
        ("--path", args.path),
        ("--beacons", args.beacons),
        ("--candidates", args.candidates),
        ("--region-m", args.region_m),
        ("--heatmap", args.heatmap),
    ):
        if value is not None:
            raise BeaconnavError(f"{option} is given per floor in the site file with --site")
    if args.objective == "route":
        raise BeaconnavError(
            "--site plans the additive paper objective (--objective paper): a site's utility "
            "is the sum of its floors'"
        )
    if args.strategy != "search":
        raise BeaconnavError("--site places by search (--strategy search)")


def outputs(site: Site, out_dir: Path) -> dict[str, Path]:
    return {floor.name: out_dir / f"{floor.name}.yaml" for floor in site.floors}


def floor_problem(
    floor_map: Path, floor_path: Path, candidates_file: Path | None, args: argparse.Namespace
) -> FloorProblem:
    from beaconnav.placement.inputs import model_from_arguments, walls_from_arguments

    inputs = load_inputs(floor_map, floor_path, model_from_arguments(args), args.sample_spacing_m)
    inputs.walls = walls_from_arguments(args)
    candidates = candidates_for(inputs, candidates_file)
    heard = heard_candidates(inputs.plan, candidates, inputs.model, inputs.path.sample_xy)
    if heard.k:
        candidates = heard
    return FloorProblem(inputs, candidates, problem_for(inputs, candidates))


def run_site(args: argparse.Namespace) -> int:
    from beaconnav.cli.cmd_place import placed_deployment

    check_site_arguments(args)
    site = load_site(args.site)
    out_dir = Path(args.out)
    if out_dir.exists() and not out_dir.is_dir():
        raise BeaconnavError(f"--out {out_dir}: with --site it names a directory, not a file")
    files = outputs(site, out_dir)
    inputs_read: dict[str, object] = {"--site": args.site}
    for floor in site.floors:
        inputs_read[f"floor {floor.name} map"] = map_input_files(floor.map_file)
        inputs_read[f"floor {floor.name} path"] = floor.path_file
        inputs_read[f"floor {floor.name} candidates"] = floor.candidates_file
    check_run_files(
        inputs_read,  # type: ignore[arg-type]
        {f"--out {name}": (file, "deployment") for name, file in files.items()},
        creates=out_dir,
    )
    engine = EngineChoice(scheduler=args.scheduler, workers=args.workers)
    check_choice(engine)
    floors = [floor_problem(f.map_file, f.path_file, f.candidates_file, args) for f in site.floors]
    for floor, built in zip(site.floors, floors, strict=True):
        if floor.beacons is not None and floor.beacons > built.mounting_points:
            raise BeaconnavError(
                f"{site.source}: floor {floor.name!r}: {floor.beacons} beacons but only "
                f"{built.mounting_points} mounting points hear its route"
            )
    sharing = site.sharing
    spare = site.shared_budget - len(sharing)  # beacons beyond one per sharing floor
    tasks: list[RegionTask] = []
    for index, (floor, built) in enumerate(zip(site.floors, floors, strict=True)):
        budgets = (
            [floor.beacons]
            if floor.beacons is not None
            else range(1, min(built.mounting_points, 1 + spare) + 1)
        )
        for b in budgets:
            tasks.append(
                RegionTask(
                    index,
                    built.problem,
                    np.arange(built.problem.k, dtype=np.int64),
                    b,
                    args.algorithm,
                    int(args.seed),
                    args.time_limit,
                )
            )
    results = run_tasks(solve_region, tasks, engine, progress=not args.no_progress, label="floors")
    by_floor: dict[int, dict[int, RegionResult]] = {}
    for result in results:
        by_floor.setdefault(result.index, {})[result.n_beacons] = result
    chosen_budget = {i: f.beacons for i, f in enumerate(site.floors) if f.beacons is not None}
    bound_parts: list[float | None] = [by_floor[i][b].upper_bound for i, b in chosen_budget.items()]
    if sharing:
        values = [{b: r.utility for b, r in by_floor[i].items()} for i in sharing]
        split, _ = split_budget(values, site.shared_budget)
        chosen_budget.update(dict(zip(sharing, split, strict=True)))
        bounds = [{b: r.upper_bound for b, r in by_floor[i].items()} for i in sharing]
        if all(u is not None for floor_bounds in bounds for u in floor_bounds.values()):
            known = [{b: float(u or 0.0) for b, u in fb.items()} for fb in bounds]
            bound_parts.append(split_budget(known, site.shared_budget)[1])
        else:
            bound_parts.append(None)
    # The site's bound: own floors' bounds + the DP over the sharing floors' bounds.
    site_bound = (
        None if any(u is None for u in bound_parts) else sum(float(u or 0.0) for u in bound_parts)
    )
    texts: dict[str | os.PathLike[str], str | bytes] = {}
    total = 0.0
    for index, (floor, built) in enumerate(zip(site.floors, floors, strict=True)):
        result = by_floor[index][chosen_budget[index]]
        gap = None
        if result.upper_bound is not None:
            from beaconnav.placement.exact import relative_gap

            gap = relative_gap(result.utility, result.upper_bound)
        solution = Solution(
            chosen=result.chosen,
            utility=result.utility,
            upper_bound=result.upper_bound,
            gap=gap,
            algorithm=args.algorithm,
            runtime_s=result.runtime_s,
            evaluations=0,
        )
        target = files[floor.name]
        deployment = placed_deployment(
            built.inputs, built.candidates, built.problem, solution, args.seed, "paper", target
        )
        texts[str(target)] = dump_deployment(
            replace(deployment, name=f"{site.name} / {floor.name}")
        )
        total += result.utility
        share = " (its own budget)" if floor.beacons is not None else ""
        bound = "" if result.upper_bound is None else f", bound {result.upper_bound:.3f}"
        print(
            f"floor {floor.name}: {chosen_budget[index]} beacons{share}, utility "
            f"{result.utility:.3f}{bound} -> {target}"
        )
    made = not out_dir.exists()
    out_dir.mkdir(parents=True, exist_ok=True)
    try:
        write_files_atomic(texts)
    except BaseException:
        if made:
            out_dir.rmdir()  # nothing written: not even the directory
        raise
    bound_text = ""
    if site_bound is not None:
        gap = 0.0 if site_bound <= 0 else max(0.0, (site_bound - total) / site_bound)
        bound_text = f", upper bound {site_bound:.3f} (gap {gap:.2%})"
    beacons = sum(chosen_budget.values())
    print(
        f"site {site.name}: {beacons} beacons on {len(site.floors)} floors, utility "
        f"{total:.3f}{bound_text}; {len(tasks)} floor solves on {engine.describe(len(tasks))}",
        file=sys.stdout,
    )
    return 0
