"""Large floors: split into regions, solve the regions in parallel, stitch, improve, bound.

For the paper's additive utility (``--objective paper``): ``f(S) = sum_j w_j u(class_j(S))``.

1. **Regions** (:func:`grid_regions`): a grid of ``region_m`` squares over the path samples.
   Each sample is *owned* by the one cell it lies in; a region's sub-problem sees its owned
   samples plus every sample within ``overlap_m`` of the cell (the overlap), and the
   candidates that cover an owned sample. Beacons near a border therefore count for both
   sides: their coverage of the neighbour's samples is in the region's objective.
2. **Budget** (:func:`allocate_budget`): the beacons are shared out in proportion to each
   region's owned sample weight (largest remainders), never more than a region has
   mounting points.
3. **Region solves**: every region's sub-problem goes through the ordinary solver
   (:func:`beaconnav.placement.search.solve`, any algorithm) as one task on the engine
   (:func:`beaconnav.engine.run_tasks`: in-process, a LocalCluster or ``--scheduler``).
   A region's seed is child ``r`` of ``SeedSequence(seed)``, fixed before submission.
4. **Stitch** (:func:`stitch`): the union of the region placements in the whole floor's
   indices; two regions that chose the same candidate or the same mounting point keep one
   beacon, and freed beacons are added back greedily (best single addition, the delta
   evaluator of :mod:`beaconnav.placement.search.delta`).
5. **Global improvement** (:func:`improve_globally`): best-improvement swaps over the whole
   floor (every chosen beacon x every candidate, the delta evaluator), until no swap helps or
   the time is up. Beacons move between regions here, which corrects the budget split.
6. **Global bound** (:func:`global_bound`): the whole floor's MILP
   (:func:`beaconnav.placement.exact.solve_exact`, HiGHS), started from the stitched
   placement and stopped at its time limit. Its dual bound is at least as tight as the LP
   relaxation and valid for every placement of ``n`` beacons; when the MILP finds a better
   placement on the way, that one is returned. The argument, and why the sum of region
   bounds is not used, is in ``docs/engine.md`` ("Decomposed placement").

The min-max route objective is not decomposed here (``docs/engine.md`` says which
certificate could hold and why none is given).

Same seed, same placement, wherever the regions run, as long as no time limit cuts a step
short (the region solvers' ``best`` stops at its deadline, the swap pass at its own).
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field

import numpy as np

from beaconnav._types import IntArray
from beaconnav.engine import IN_PROCESS, EngineChoice, run_tasks
from beaconnav.errors import BeaconnavError
from beaconnav.placement.problem import PlacementProblem
from beaconnav.placement.search import solve
from beaconnav.placement.search.compiled import CompiledProblem, compile_problem
from beaconnav.placement.search.delta import SwapState
from beaconnav.placement.search.local import IMPROVEMENT_EPS

log = logging.getLogger(__name__)

#: Default region side: a few coverage reaches, so most of a region's beacons are interior.
DEFAULT_REGION_M = 20.0
#: Shares of ``time_limit_s``: the region solves (all waves together), the end of the swap
#: pass (cumulative), and the least the swap pass and the bound each get even when the
#: whole floor's compile ran late (then the run overruns the limit by at most those).
REGION_SHARE, SWAP_END_SHARE, MIN_STEP_SHARE = 0.35, 0.8, 0.1
#: Bound time without a total time limit.
DEFAULT_BOUND_S = 60.0


@dataclass(frozen=True)
class Region:
    """One grid cell: its box, owned samples, the samples its sub-problem sees, candidates."""

    index: int
    box: tuple[float, float, float, float]  # x0, y0, x1, y1 of the cell (metres)
    owned: IntArray  # samples lying in the cell
    samples: IntArray  # owned + overlap samples (what the sub-problem scores)
    candidates: IntArray  # candidates covering an owned sample

    def mounting_points(self, problem: PlacementProblem) -> int:
        return int(np.unique(problem.candidate_location[self.candidates]).size)


@dataclass(frozen=True)
class RegionTask:
    """A region's sub-problem and budget (pickled to the worker that solves it)."""

    index: int
    problem: PlacementProblem
    candidates: IntArray  # sub-problem candidate i is candidate candidates[i] of the floor
    n_beacons: int
    algorithm: str
    seed: int
    time_limit_s: float | None


@dataclass(frozen=True)
class RegionResult:
    index: int
    chosen: list[int]  # the floor's candidate indices
    n_beacons: int
    utility: float  # of the region's sub-problem (owned + overlap samples)
    upper_bound: float | None
    runtime_s: float


@dataclass
class DecomposedSolution:
    chosen: list[int]
    utility: float
    upper_bound: float
    gap: float
    regions: list[Region]
    region_results: list[RegionResult]
    stitched_utility: float  # after stitching, before the swap pass
    swaps: int
    timings_s: dict[str, float] = field(default_factory=dict)
    bound_proven_optimal: bool = False


def grid_regions(problem: PlacementProblem, region_m: float, overlap_m: float) -> list[Region]:
    """Grid cells of ``region_m`` over the samples' bounding box; cells that own no sample or
    whose owned samples no candidate covers are left out (they add u0 for any placement)."""
    if not (math.isfinite(region_m) and region_m > 0):
        raise BeaconnavError(f"the region size must be a positive number of metres, not {region_m}")
    if not (math.isfinite(overlap_m) and overlap_m >= 0):
        raise BeaconnavError(f"the region overlap must be >= 0 metres, not {overlap_m}")
    xy = problem.sample_xy
    low = xy.min(axis=0)
    cells = np.floor((xy - low) / region_m).astype(np.int64)
    n_cols = int(cells[:, 0].max()) + 1
    cell_id = cells[:, 1] * n_cols + cells[:, 0]
    covers = problem.covers
    regions: list[Region] = []
    for cid in np.unique(cell_id):
        owned = np.flatnonzero(cell_id == cid)
        candidates = np.flatnonzero(covers[:, owned].any(axis=1))
        if candidates.size == 0:
            continue
        cx, cy = int(cid % n_cols), int(cid // n_cols)
        x0, y0 = float(low[0] + cx * region_m), float(low[1] + cy * region_m)
        box = (x0, y0, x0 + region_m, y0 + region_m)
        near = (
            (xy[:, 0] >= box[0] - overlap_m)
            & (xy[:, 0] < box[2] + overlap_m)
            & (xy[:, 1] >= box[1] - overlap_m)
            & (xy[:, 1] < box[3] + overlap_m)
        )
        samples = np.union1d(owned, np.flatnonzero(near))
        regions.append(Region(len(regions), box, owned, samples, candidates))
    return regions


def allocate_budget(problem: PlacementProblem, regions: list[Region], n_beacons: int) -> list[int]:
    """Beacons per region, in proportion to owned sample weight (largest remainders), capped
    at each region's mounting points; what a cap frees goes to the others the same way."""
    weight = np.array([problem.sample_weight[r.owned].sum() for r in regions], dtype=np.float64)
    cap = np.array([r.mounting_points(problem) for r in regions], dtype=np.int64)
    budget = np.zeros(len(regions), dtype=np.int64)
    left = n_beacons
    while left > 0:
        open_ = budget < cap
        if not open_.any():
            break
        share = np.where(open_, weight, 0.0)
        if share.sum() <= 0:
            share = open_.astype(np.float64)
        ideal = left * share / share.sum()
        give = np.minimum(np.floor(ideal).astype(np.int64), cap - budget)
        if give.sum() == 0:  # hand out the remainders one at a time, largest first
            order = np.argsort(-(ideal - np.floor(ideal)), kind="stable")
            for r in order:
                if open_[r] and left > 0:
                    budget[r] += 1
                    left -= 1
            continue
        budget += give
        left -= int(give.sum())
    return [int(b) for b in budget]


def sub_problem(
    problem: PlacementProblem, candidates: IntArray, samples: IntArray
) -> PlacementProblem:
    """The floor's problem restricted to some candidates and samples (same objective)."""
    lengths = problem.sample_length_m
    return PlacementProblem(
        candidate_xy=problem.candidate_xy[candidates],
        candidate_theta_deg=problem.candidate_theta_deg[candidates],
        covers=problem.covers[np.ix_(candidates, samples)],
        sample_xy=problem.sample_xy[samples],
        sample_weight=problem.sample_weight[samples],
        utility=problem.utility,
        candidate_location=problem.candidate_location[candidates],
        sample_length_m=None if lengths is None else lengths[samples],
    )


def solve_region(task: RegionTask) -> RegionResult:
    """One region's placement with the ordinary solver (an engine task: pure in its inputs)."""
    if task.n_beacons == 0:
        return RegionResult(task.index, [], 0, float(task.problem.evaluate([])), None, 0.0)
    solution = solve(
        task.problem, task.n_beacons, task.algorithm, task.seed, task.time_limit_s, None
    )
    chosen = [int(task.candidates[i]) for i in solution.chosen]
    return RegionResult(
        task.index,
        chosen,
        task.n_beacons,
        float(solution.utility),
        solution.upper_bound,
        float(solution.runtime_s),
    )


def stitch(cp: CompiledProblem, results: list[RegionResult], n_beacons: int) -> list[int]:
    """The union of the region placements, one beacon per mounting point, topped up to
    ``n_beacons`` by best single additions."""
    chosen: list[int] = []
    used: set[int] = set()
    for result in results:
        for pose in result.chosen:
            point = int(cp.location[pose])
            if point not in used:
                chosen.append(pose)
                used.add(point)
    state = SwapState(cp, chosen)
    while len(state.chosen) < n_beacons:
        values = state.add_values()
        if not np.isfinite(values).any():
            break
        state.add(int(np.argmax(values)))
    return list(state.chosen)


def improve_globally(
    cp: CompiledProblem, chosen: list[int], deadline: float | None = None
) -> tuple[list[int], int]:
    """Best-improvement single swaps over the whole floor until none helps (or the deadline).
    Returns the placement and the number of swaps made."""
    state = SwapState(cp, chosen)
    value = state.value
    swaps = 0
    while deadline is None or time.perf_counter() < deadline:
        values = state.swap_values()
        r, a = divmod(int(np.argmax(values)), values.shape[1])
        if values[r, a] <= value + IMPROVEMENT_EPS * max(1.0, abs(value)):
            break
        state.swap(r, a)
        value = float(values[r, a])
        swaps += 1
    return list(state.chosen), swaps


def global_bound(
    cp: CompiledProblem, chosen: list[int], n_beacons: int, time_limit_s: float
) -> tuple[list[int], float, float, bool]:
    """(placement, its utility, upper bound, proven optimal): the whole floor's MILP from
    ``chosen``, stopped at ``time_limit_s``; its dual bound holds for every placement."""
    from beaconnav.placement.exact import solve_exact

    result = solve_exact(cp, n_beacons, time_limit_s, chosen)
    value = cp.utility_of(chosen)
    if result.utility > value:
        chosen, value = list(result.chosen), float(result.utility)
    return chosen, value, max(float(result.upper_bound), value), result.proven


def _timed_compile(problem: PlacementProblem) -> tuple[CompiledProblem, float]:
    started = time.perf_counter()
    return compile_problem(problem), time.perf_counter() - started


def solve_decomposed(
    problem: PlacementProblem,
    n_beacons: int,
    *,
    region_m: float = DEFAULT_REGION_M,
    overlap_m: float = 0.0,
    algorithm: str = "best",
    seed: int = 0,
    time_limit_s: float | None = None,
    bound_time_s: float | None = None,
    engine: EngineChoice | None = None,
    progress: bool = True,
    on_region: Callable[[Region, RegionResult], None] | None = None,
) -> DecomposedSolution:
    """Regions -> parallel region solves -> stitch -> global swaps -> global bound."""
    from beaconnav.placement.exact import relative_gap
    from beaconnav.placement.search import check_request

    check_request(problem, n_beacons, algorithm)
    engine = engine or EngineChoice()
    started = time.perf_counter()
    timings: dict[str, float] = {}
    regions = grid_regions(problem, region_m, overlap_m)
    if not regions:
        raise BeaconnavError("no candidate covers any path sample: nothing to decompose")
    budget = allocate_budget(problem, regions, n_beacons)
    seeds = np.random.SeedSequence(seed).spawn(len(regions))
    region_time = None
    if time_limit_s is not None:
        # Regions run in waves of (workers) at a time: give each its share of the wave.
        workers = 1 if engine.describe(len(regions)) == IN_PROCESS else engine.local_workers()
        waves = math.ceil(len(regions) / workers)
        region_time = max(0.5, REGION_SHARE * time_limit_s / waves)
    tasks = [
        RegionTask(
            index=region.index,
            problem=sub_problem(problem, region.candidates, region.samples),
            candidates=region.candidates,
            n_beacons=budget[region.index],
            algorithm=algorithm,
            seed=int(seeds[region.index].generate_state(1)[0]),
            time_limit_s=region_time,
        )
        for region in regions
    ]
    timings["split_s"] = time.perf_counter() - started

    def streamed(index: int, result: RegionResult) -> None:
        if on_region is not None:
            on_region(regions[index], result)

    # The whole floor's compiled form (for the swaps and the bound) is built in a thread of
    # this process while the engine's workers solve the regions: the client only waits then.
    with ThreadPoolExecutor(max_workers=1, thread_name_prefix="compile") as pool:
        compiling = pool.submit(_timed_compile, problem)
        solve_started = time.perf_counter()
        results = run_tasks(
            solve_region, tasks, engine, progress=progress, label="regions", on_result=streamed
        )
        timings["regions_s"] = time.perf_counter() - solve_started
        stitch_started = time.perf_counter()
        cp, timings["compile_s"] = compiling.result()
    chosen = stitch(cp, results, n_beacons)
    stitched_utility = cp.utility_of(chosen)
    timings["stitch_s"] = time.perf_counter() - stitch_started

    swap_started = time.perf_counter()
    deadline = None
    if time_limit_s is not None:
        deadline = max(
            started + SWAP_END_SHARE * time_limit_s,
            time.perf_counter() + MIN_STEP_SHARE * time_limit_s,
        )
    chosen, swaps = improve_globally(cp, chosen, deadline)
    timings["swaps_s"] = time.perf_counter() - swap_started

    bound_started = time.perf_counter()
    if bound_time_s is None:
        bound_time_s = (
            DEFAULT_BOUND_S
            if time_limit_s is None
            else max(MIN_STEP_SHARE * time_limit_s, time_limit_s - (time.perf_counter() - started))
        )
    chosen, _, bound, proven = global_bound(cp, chosen, n_beacons, bound_time_s)
    timings["bound_s"] = time.perf_counter() - bound_started
    utility = float(problem.evaluate(chosen))
    bound = max(bound, utility)
    timings["total_s"] = time.perf_counter() - started
    log.info(
        "decomposed: %d regions, stitched %.4f, after %d swaps %.4f, bound %.4f",
        len(regions),
        stitched_utility,
        swaps,
        utility,
        bound,
    )
    return DecomposedSolution(
        chosen=sorted(int(c) for c in chosen),
        utility=utility,
        upper_bound=bound,
        gap=relative_gap(utility, bound),
        regions=regions,
        region_results=results,
        stitched_utility=float(stitched_utility),
        swaps=swaps,
        timings_s=timings,
        bound_proven_optimal=proven,
    )
