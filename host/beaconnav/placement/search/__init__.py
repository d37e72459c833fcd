"""Search over beacon placements: the paper's algorithms, our heuristic, certified optima.

``solve(problem, n_beacons, algorithm, seed, time_limit_s, progress)`` is the one entry point
(the ``beaconnav place`` command calls it). Algorithms:

==========  ==================================================================================
``hc``      paper's hill climbing (random moves, restart after 10 % of T = (k − n)·n unchanged)
``sa``      paper's simulated annealing (its temperature rule; see :mod:`.paper`)
``cd``      paper's coordinate descent (best pose for a random beacon, until T evaluations)
``gh``      paper's greedy heuristic (one beacon at a time, each at its best pose)
``bf``      paper's brute force (every placement, plain objective; slow by design)
``best``    ours: randomised greedy starts + best-improvement swaps + a kick, all with the
            delta evaluator (:mod:`.local`); no bound (use ``exact`` for one)
``exact``   certified optimum (:mod:`beaconnav.placement.exact`): enumeration for n ≤ 3,
            MILP (HiGHS) otherwise, warm-started from ``best``'s placement (same seed), so
            never worse than ``best``; with a time limit (``best`` gets at most half), the
            best found plus a proven bound
==========  ==================================================================================

The paper's algorithms call ``problem.evaluate`` (the plain objective), as the paper did; they
are the baselines. A time limit stops every algorithm: the paper's five at the first evaluation
after the deadline, returning the best placement evaluated so far (GH's partial placement
filled up with random poses at unused mounting points) with ``timed_out`` set.
Every algorithm respects one beacon per mounting point and the mounting points' conflict
matrix (``--min-spacing-m``, :mod:`beaconnav.placement.spacing`), and every
:class:`Solution` carries its utility and, where one is known, an upper bound and the gap.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from beaconnav._types import BoolArray
from beaconnav.errors import BeaconnavError
from beaconnav.placement.resilience import FlipRisk
from beaconnav.placement.route_model import RouteProblem, score_placement
from beaconnav.placement.search.compiled import (
    CompiledProblem,
    PlacementProblemLike,
    compile_problem,
    validate_problem,
)
from beaconnav.placement.search.local import LocalSearchSettings, local_search
from beaconnav.placement.search.paper import PAPER_ALGORITHMS, OutOfTime, random_placement
from beaconnav.placement.search.route import fill_placement, route_search
from beaconnav.placement.spacing import packing, same_point_conflicts

log = logging.getLogger(__name__)

ALGORITHMS: tuple[str, ...] = ("hc", "sa", "cd", "gh", "bf", "exact", "best")
#: ``best`` gives the blind-stretch MILP at most this long to find its feasible start.
BEST_MILP_S = 10.0
#: The algorithms that search the route objective (``--objective route``).
ROUTE_ALGORITHMS: tuple[str, ...] = ("best", "exact")

__all__ = [
    "ALGORITHMS",
    "ROUTE_ALGORITHMS",
    "RouteSolution",
    "Solution",
    "compile_problem",
    "respace",
    "solve",
    "solve_route",
]


@dataclass
class Solution:
    chosen: list[int]  # candidate pose indices, one per beacon, distinct mounting points
    utility: float
    upper_bound: float | None  # proven bound on the optimum, when known
    gap: float | None  # (upper_bound − utility) / upper_bound, when a bound is known
    algorithm: str
    runtime_s: float
    # plain-objective calls (paper algorithms), single-beacon move evaluations (best), or
    # placements scored / branch-and-bound nodes plus the warm start's moves (exact)
    evaluations: int
    # the paper's algorithms only: stopped at the time limit before their own end, so the
    # placement is the best found so far (and brute force's value is no longer a proof)
    timed_out: bool = False


def check_request(problem: PlacementProblemLike, n_beacons: int, algorithm: str) -> None:
    if algorithm not in ALGORITHMS:
        raise BeaconnavError(
            f"unknown placement algorithm {algorithm!r}; choose one of {', '.join(ALGORITHMS)}"
        )
    validate_problem(problem)
    if n_beacons < 1:
        raise BeaconnavError(f"the number of beacons must be at least 1, not {n_beacons}")
    n_locations = int(np.unique(np.asarray(problem.candidate_location)).size)
    if n_beacons > n_locations:
        raise BeaconnavError(
            f"cannot place {n_beacons} beacons: the candidates offer only {n_locations} "
            "mounting points (one beacon per mounting point)"
        )


def solve(
    problem: PlacementProblemLike,
    n_beacons: int,
    algorithm: str = "best",
    seed: int = 0,
    time_limit_s: float | None = None,
    progress: Callable[[float], None] | None = None,
    starts: list[list[int]] | None = None,
    conflict: BoolArray | None = None,
) -> Solution:
    """Place ``n_beacons`` beacons on ``problem`` with ``algorithm`` (see module docstring).

    ``starts`` (``best`` and ``exact`` only): placements the local search improves first, e.g.
    a lattice layout snapped to the candidates (``place --start lattice``).
    ``conflict`` (L, L): mounting points that may not both hold a beacon
    (:func:`beaconnav.placement.spacing.spacing_conflicts`; default: the same point only).
    Every algorithm keeps it."""
    check_request(problem, n_beacons, algorithm)
    if starts and algorithm in PAPER_ALGORITHMS:
        raise BeaconnavError(
            f"the paper's algorithm {algorithm} starts as the paper says: a start placement "
            "needs best or exact"
        )
    started = time.perf_counter()
    rng = np.random.default_rng(seed)
    location = np.asarray(problem.candidate_location, dtype=np.int64)
    if conflict is None:
        conflict = same_point_conflicts(location)
    room = packing(location, conflict, enough=n_beacons)
    if room < n_beacons:
        raise BeaconnavError(
            f"cannot place {n_beacons} beacons: at the minimum spacing a packing of the "
            f"candidates' mounting points finds room for only {room} (lower --min-spacing-m)"
        )
    if algorithm in PAPER_ALGORITHMS:
        deadline = None if time_limit_s is None else started + time_limit_s
        algorithm_fn = PAPER_ALGORITHMS[algorithm]
        try:
            run = algorithm_fn(problem, n_beacons, rng, progress, deadline, conflict)
        except OutOfTime as stop:
            run = stop.budgeted
        timed_out = run.out_of_time
        chosen = list(run.best)
        if not chosen and not timed_out:
            # T = (k − n)·n can be 0: every pose is needed, nothing to search
            run.deadline = None
            run(fill_placement([], location, conflict, n_beacons))
            chosen = list(run.best)
        if len(chosen) < n_beacons:  # cut short before a full placement was evaluated
            try:
                chosen += random_placement(
                    n_beacons - len(chosen), location, rng, avoid=chosen, conflict=conflict
                )
            except ValueError:  # the random draws boxed themselves in: lowest index first
                chosen = fill_placement(chosen, location, conflict, n_beacons)
        if timed_out:
            log.warning(
                "%s stopped at the time limit (%.3g s) after %d evaluations; "
                "returning the best placement found so far",
                algorithm,
                time_limit_s,
                run.count,
            )
        bound = run.best_value if algorithm == "bf" and not timed_out else None
        return Solution(
            chosen=chosen,
            utility=float(problem.evaluate(chosen)),
            upper_bound=bound,
            gap=0.0 if bound is not None else None,
            algorithm=algorithm,
            runtime_s=time.perf_counter() - started,
            evaluations=run.count,
            timed_out=timed_out,
        )
    cp = compile_problem(problem, conflict=conflict)
    if algorithm == "best":
        return _best(problem, cp, n_beacons, rng, time_limit_s, progress, started, starts)
    return _exact(problem, cp, n_beacons, rng, time_limit_s, progress, started, starts)


def _best(
    problem: PlacementProblemLike,
    cp: CompiledProblem,
    n: int,
    rng: np.random.Generator,
    time_limit_s: float | None,
    progress: Callable[[float], None] | None,
    started: float,
    starts: list[list[int]] | None = None,
) -> Solution:
    deadline = None if time_limit_s is None else started + time_limit_s
    chosen, _, evaluations = local_search(
        cp, n, rng, LocalSearchSettings(), deadline, progress, starts
    )
    return Solution(
        chosen=chosen,
        utility=float(problem.evaluate(chosen)),
        upper_bound=None,
        gap=None,
        algorithm="best",
        runtime_s=time.perf_counter() - started,
        evaluations=evaluations,
    )


def _exact(
    problem: PlacementProblemLike,
    cp: CompiledProblem,
    n: int,
    rng: np.random.Generator,
    time_limit_s: float | None,
    progress: Callable[[float], None] | None,
    started: float,
    starts: list[list[int]] | None = None,
) -> Solution:
    from beaconnav.placement.exact import relative_gap, solve_exact

    incumbent: list[int] | None = None
    evaluations = 0
    if n > 3 or starts:
        # Warm start: exactly what ``best`` finds with the same seed (the same settings and
        # random stream), so ``exact`` never returns less than ``best`` does. With a time
        # limit, ``best`` gets at most half of it and the MILP the rest.
        deadline = None if time_limit_s is None else started + 0.5 * time_limit_s
        incumbent, _, evaluations = local_search(
            cp, n, rng, LocalSearchSettings(), deadline, starts=starts
        )
    remaining = (
        None if time_limit_s is None else max(0.05, time_limit_s - (time.perf_counter() - started))
    )
    result = solve_exact(cp, n, remaining, incumbent, progress)
    chosen = result.chosen
    utility = float(problem.evaluate(chosen))
    if incumbent is not None and float(problem.evaluate(incumbent)) > utility:
        chosen, utility = incumbent, float(problem.evaluate(incumbent))
    # Proven: the bound is the optimum itself (the compiled and the reference objective can
    # differ in the last bits because merged samples sum their weights in another order).
    bound = utility if result.proven else max(result.upper_bound, utility)
    return Solution(
        chosen=chosen,
        utility=utility,
        upper_bound=bound,
        gap=relative_gap(utility, bound),
        algorithm="exact",
        runtime_s=time.perf_counter() - started,
        evaluations=evaluations + result.evaluations,
    )


def respace(
    problem: PlacementProblemLike, chosen: list[int], n_beacons: int, conflict: BoolArray
) -> list[int]:
    """``chosen`` made to keep ``conflict`` (``--min-spacing-m``) for a solver that does not
    (``place --region-m``: regions are solved apart and stitched): the beacons are kept in
    order of their own utility while they conflict with none kept, the freed beacons go
    greedily to the best allowed poses, then best-improvement swaps (which keep ``conflict``)
    run over the whole floor. A placement that already keeps it comes back unchanged."""
    from beaconnav.placement.search.delta import SwapState
    from beaconnav.placement.search.local import improve
    from beaconnav.placement.spacing import violations

    location = np.asarray(problem.candidate_location, dtype=np.int64)
    if violations(location, conflict, chosen) == 0:
        return list(chosen)
    room = packing(location, conflict, enough=n_beacons)
    if room < n_beacons:
        raise BeaconnavError(
            f"cannot place {n_beacons} beacons: at the minimum spacing a packing of the "
            f"candidates' mounting points finds room for only {room} (lower --min-spacing-m)"
        )
    cp = compile_problem(problem, conflict=conflict)
    alone = [float(problem.evaluate([c])) for c in chosen]
    kept: list[int] = []
    for pose in [chosen[i] for i in np.argsort(alone, kind="stable")[::-1]]:
        if not conflict[location[pose], location[np.asarray(kept, dtype=np.int64)]].any():
            kept.append(int(pose))
    state = SwapState(cp, kept)
    while len(state.chosen) < n_beacons:
        values = state.add_values()
        if not np.isfinite(values).any():
            break
        state.add(int(np.argmax(values)))
    if len(state.chosen) < n_beacons:  # boxed in by the greedy order: lowest index first
        state = SwapState(cp, fill_placement(state.chosen, location, conflict, n_beacons))
    improve(state)
    return list(state.chosen)


@dataclass
class RouteSolution:
    """A placement for the localisation-aware objective (:mod:`beaconnav.placement.route_model`)."""

    chosen: list[int]
    worst_m: float
    mean_m: float
    longest_blind_m: float
    algorithm: str
    runtime_s: float
    evaluations: int
    #: ``--max-blind-m``: the smallest longest blind stretch any placement can reach, when the
    #: MILP proved it (``exact``), and whether the returned placement meets the constraint.
    min_blind_bound_m: float | None = None
    meets_max_blind: bool = True
    #: The share of the route at flip risk (:mod:`beaconnav.placement.resilience`), when a
    #: ``FlipRisk`` was given.
    flip_share: float | None = None


def solve_route(
    problem: PlacementProblemLike,
    rp: RouteProblem,
    n_beacons: int,
    algorithm: str = "best",
    seed: int = 0,
    max_blind_m: float | None = None,
    conflict: BoolArray | None = None,
    time_limit_s: float | None = None,
    progress: Callable[[float], None] | None = None,
    robust: int = 0,
    starts: list[list[int]] | None = None,
    flip: FlipRisk | None = None,
    flip_weight_m: float = 0.0,
) -> RouteSolution:
    """Place ``n_beacons`` for the route objective (:mod:`.route`'s local search).

    With ``max_blind_m``, the blind-stretch MILP (:mod:`beaconnav.placement.blind`, with
    ``robust`` dead beacons) first finds a placement that meets it, which the search starts
    from and never gives up, or proves that none exists (BeaconnavError); ``exact`` gives the
    MILP all the time it needs (or the time limit), ``best`` at most ``BEST_MILP_S``.

    ``starts``: further placements the search improves first (a lattice layout).
    ``flip`` with ``flip_weight_m`` > 0: the noise-resilience term joins the key
    (:mod:`.resilient`: worst error + W x flip-risk share), searched from the route optimum."""
    if algorithm not in ROUTE_ALGORITHMS:
        raise BeaconnavError(
            f"--objective route is searched with {' or '.join(ROUTE_ALGORITHMS)}, not "
            f"{algorithm!r} (the paper's algorithms need --objective paper)"
        )
    check_request(problem, n_beacons, "best")
    started = time.perf_counter()
    deadline = None if time_limit_s is None else started + time_limit_s
    location = np.asarray(problem.candidate_location, dtype=np.int64)
    if conflict is None:
        conflict = same_point_conflicts(location)
    rng = np.random.default_rng(seed)
    given = [list(start) for start in (starts or [])]
    starts = []
    bound: float | None = None
    if max_blind_m is not None:
        from beaconnav.placement.blind import solve_blind

        # exact: as long as it takes (or the time limit); best: a bounded share of the time.
        remaining = None if deadline is None else max(0.05, deadline - time.perf_counter())
        if algorithm == "best":
            remaining = min(remaining or BEST_MILP_S, BEST_MILP_S)
        feasible = solve_blind(rp, location, conflict, n_beacons, max_blind_m, remaining, robust)
        bound = feasible.min_blind_bound_m
        if feasible.proven_infeasible:
            plural = "beacon" if n_beacons == 1 else "beacons"
            raise BeaconnavError(
                f"--max-blind-m {max_blind_m:g}: no placement of {n_beacons} {plural} leaves "
                "every stretch of the route that short without a range (proven by the MILP); "
                "allow a longer stretch or more beacons"
            )
        if feasible.chosen is not None:
            starts.append(feasible.chosen)
    starts += given
    chosen, key, evaluations = route_search(
        rp,
        location,
        conflict,
        n_beacons,
        rng,
        max_blind_m=max_blind_m,
        deadline=deadline,
        progress=progress,
        starts=starts,
        robust=robust,
    )
    if len(chosen) < n_beacons:  # fewer useful poses than beacons: the rest anywhere free
        chosen = fill_placement(chosen, location, conflict, n_beacons)
    flip_share: float | None = None
    if flip is not None and flip_weight_m > 0:
        from beaconnav.placement.search.resilient import resilient_descent

        resilient = resilient_descent(
            rp, chosen, location, conflict, flip, flip_weight_m, max_blind_m, robust, deadline
        )
        chosen, key, flip_share = resilient.chosen, resilient.key, resilient.flip_share
        evaluations += resilient.evaluations
    elif flip is not None:
        flip_share = flip.share(chosen)
    score = score_placement(rp, chosen)
    return RouteSolution(
        chosen=chosen,
        worst_m=score.worst_m,
        mean_m=score.mean_m,
        longest_blind_m=score.longest_blind_m,
        algorithm=algorithm,
        runtime_s=time.perf_counter() - started,
        evaluations=evaluations,
        min_blind_bound_m=bound,
        meets_max_blind=key[0] <= 1e-9,
        flip_share=flip_share,
    )
