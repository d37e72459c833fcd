"""Our heuristic ("best"): randomised greedy starts + best-improvement swap search + a kick.

Each start builds a placement greedily, one beacon at a time, choosing at random among the
``rcl_size`` best additions (a GRASP construction). The placement is then improved by
best-improvement single swaps (all n × k swaps scored at once by the delta evaluator) until
no swap helps. Then a "kick": ``kick_size`` random beacons are re-placed at random and the
search runs again; the kicked result is kept if it is better (iterated local search). The
run stops after ``max_starts`` starts, or earlier at the time limit.

Why so many randomised starts: on these maps the 3-beacon optimum is often a well-seen
triangle in a part of the path no single-beacon move leads to (the optimum and a good local
optimum can share no beacon), so diversity of starts matters more than deeper descent.

Reproducible from the seed as long as the time limit does not cut the run short.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from beaconnav.placement.search.compiled import CompiledProblem
from beaconnav.placement.search.delta import SwapState
from beaconnav.placement.spacing import blocked_poses

ProgressFn = Callable[[float], None]
#: Improvements smaller than this (relative) are float noise, not progress.
IMPROVEMENT_EPS = 1e-9


@dataclass(frozen=True)
class LocalSearchSettings:
    # Tuned on 40 random maps (3 beacons) against the certified optimum, and checked at
    # 8, 16 and 20 beacons against the MILP: see docs/placement-search.md.
    max_starts: int = 40
    kicks_per_start: int = 1
    kick_size: int = 2
    rcl_size: int = 20


def greedy_start(cp: CompiledProblem, n: int, rng: np.random.Generator, rcl_size: int) -> SwapState:
    state = SwapState(cp, [])
    for _ in range(n):
        values = state.add_values()
        finite = np.flatnonzero(np.isfinite(values))
        if finite.size == 0:
            break
        if rcl_size <= 1:
            top = finite[values[finite] == values[finite].max()]
        else:
            order = finite[np.argsort(-values[finite], kind="stable")]
            top = order[: min(rcl_size, order.size)]
        state.add(int(top[int(rng.integers(top.size))]))
    return state


def improve(state: SwapState) -> float:
    """Best-improvement swaps until none helps; returns the final value."""
    value = state.value
    while True:
        values = state.swap_values()
        flat = int(np.argmax(values))
        r, a = divmod(flat, values.shape[1])
        if values[r, a] <= value + IMPROVEMENT_EPS * max(1.0, abs(value)):
            return value
        state.swap(r, a)
        value = float(values[r, a])


def kick(state: SwapState, rng: np.random.Generator, kick_size: int) -> None:
    """Re-place ``kick_size`` random beacons at random free mounting points."""
    cp = state.cp
    n = len(state.chosen)
    for r in rng.choice(n, size=min(kick_size, n), replace=False):
        others = [c for i, c in enumerate(state.chosen) if i != r]
        allowed = ~blocked_poses(cp.location, cp.conflict, others)
        allowed[state.chosen] = False
        options = np.flatnonzero(allowed)
        if options.size:
            state.swap(int(r), int(options[int(rng.integers(options.size))]))


def local_search(
    cp: CompiledProblem,
    n: int,
    rng: np.random.Generator,
    settings: LocalSearchSettings | None = None,
    deadline: float | None = None,
    progress: ProgressFn | None = None,
    starts: list[list[int]] | None = None,
) -> tuple[list[int], float, int]:
    """(best placement, its utility, move evaluations). ``starts``: placements to improve
    first (e.g. a lattice layout), each in place of one randomised greedy start."""
    cfg = settings or LocalSearchSettings()
    best: list[int] = []
    best_value = -math.inf
    evaluations = 0
    seeds = list(starts or [])
    for start in range(cfg.max_starts):
        if start < len(seeds):
            state = SwapState(cp, [int(c) for c in seeds[start]])
        else:
            state = greedy_start(cp, n, rng, cfg.rcl_size)
        value = improve(state)
        evaluations += state.evaluations
        for _ in range(cfg.kicks_per_start):
            trial = SwapState(cp, state.chosen)
            kick(trial, rng, cfg.kick_size)
            trial_value = improve(trial)
            evaluations += trial.evaluations
            if trial_value > value + IMPROVEMENT_EPS * max(1.0, abs(value)):
                state, value = trial, trial_value
        if value > best_value:
            best, best_value = list(state.chosen), value
        if progress is not None:
            progress((start + 1) / cfg.max_starts)
        if deadline is not None and time.perf_counter() >= deadline:
            break
    return best, best_value, evaluations
