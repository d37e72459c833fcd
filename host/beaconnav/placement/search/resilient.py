"""The route objective plus the noise-resilience term (``place --flip-weight-m W``).

The key of a placement becomes (blind-stretch violation, worst weighted error + W x flip-risk
share, mean error): :mod:`beaconnav.placement.resilience` says which route samples are at
flip risk. The search: the route search's best placement (:mod:`.route`, which already had
the lattice or MILP starts), then best-improvement single swaps on the combined key until no
swap helps. Each scan scores every allowed swap: the route part with the route search's
incremental recursion (``RouteState.swap_moves``), the flip part incrementally
(``FlipRisk.swap_shares``).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from beaconnav._types import BoolArray, IntArray
from beaconnav.placement.resilience import FlipRisk
from beaconnav.placement.route_model import RouteProblem, best_of, better
from beaconnav.placement.search.route import Key, RouteState

#: Swap scans at most (each is n x k moves); the descent usually stops far earlier.
MAX_ROUNDS = 100


@dataclass(frozen=True)
class ResilientResult:
    chosen: list[int]
    key: Key  # (violation, worst + W share, mean)
    flip_share: float
    rounds: int
    evaluations: int


def resilient_descent(
    rp: RouteProblem,
    chosen: list[int],
    location: IntArray,
    conflict: BoolArray,
    flip: FlipRisk,
    weight_m: float,
    max_blind_m: float | None = None,
    robust: int = 0,
    deadline: float | None = None,
) -> ResilientResult:
    """Best-improvement swaps from ``chosen`` on the combined key."""
    state = RouteState(rp, chosen, location, conflict, max_blind_m, robust)
    share = flip.share(state.chosen)
    current: Key = (state.key[0], state.key[1] + weight_m * share, state.key[2])
    rounds = 0
    while rounds < MAX_ROUNDS:
        if deadline is not None and time.perf_counter() >= deadline:
            break
        r_idx, a_idx, (violation, worst, mean) = state.swap_moves()
        if r_idx.size == 0:
            break
        shares = flip.swap_shares(state.chosen, r_idx, a_idx)
        total = worst + weight_m * shares
        best = best_of(violation, total, mean)
        key: Key = (float(violation[best]), float(total[best]), float(mean[best]))
        rounds += 1
        if not better(key, current):
            break
        state.swap(int(r_idx[best]), int(a_idx[best]))
        current, share = key, float(shares[best])
    return ResilientResult(
        chosen=list(state.chosen),
        key=current,
        flip_share=float(np.clip(share, 0.0, 1.0)),
        rounds=rounds,
        evaluations=state.evaluations + flip.evaluations,
    )


__all__ = ["MAX_ROUNDS", "ResilientResult", "resilient_descent"]
