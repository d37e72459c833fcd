"""Local search for the localisation-aware objective (:mod:`beaconnav.placement.route_model`).

The same scheme as ``best`` (:mod:`.local`): randomised greedy starts, best-improvement
single swaps, a kick, keep the best, but each move is scored by the covariance recursion
along the route. Moves are compared lexicographically by (blind-stretch violation, worst
weighted uncertainty, mean uncertainty).

**Incremental evaluation of a swap.** The recursion is causal: replacing beacon ``r`` by
``a`` changes nothing before the first sample either of them covers. The state keeps the
current placement's prior covariance at every sample; a swap scan sorts the n x k moves by
that first affected sample and starts each move's recursion there from the cached
covariance, so early samples are computed once, not n x k times.

Allowed moves respect one beacon per mounting point and the mounting points' conflict
matrix (``conflict[p, q]``: points ``p`` and ``q`` may not both hold a beacon, e.g. closer
than ``--min-spacing-m``).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from itertools import combinations

import numpy as np

from beaconnav._types import BoolArray, FloatArray, IntArray
from beaconnav.errors import BeaconnavError
from beaconnav.placement.route_model import (
    TIE_RTOL,
    RouteProblem,
    best_of,
    better,
    inverse_sym3,
    longest_blind_m,
    predict,
    route_scores,
)

Key = tuple[float, float, float]
ProgressFn = Callable[[float], None]


@dataclass(frozen=True)
class RouteSearchSettings:
    max_starts: int = 8
    kicks_per_start: int = 1
    kick_size: int = 2
    rcl_size: int = 3


@dataclass
class _Base:
    """One placement the moves start from: the current one minus the beacons in ``removed``
    (positions in ``chosen``), with its cached recursion."""

    removed: tuple[int, ...]
    info: FloatArray  # (s, 3)
    count: IntArray  # (s,)
    prior: FloatArray  # (s, 6) prior covariance at each sample
    sigma: FloatArray  # (s,)
    key: Key


class RouteState:
    """A placement with its cached recursion, for itself and, with ``robust`` K > 0, for
    every way of losing K of its beacons (the robust key is the worst of those: the largest
    violation and worst error, and the mean of their means)."""

    def __init__(
        self,
        rp: RouteProblem,
        chosen: list[int],
        location: IntArray,
        conflict: BoolArray,
        max_blind_m: float | None,
        robust: int = 0,
    ) -> None:
        self.rp = rp
        self.location = location
        self.conflict = conflict
        self.max_blind_m = max_blind_m
        self.robust = int(robust)
        self.chosen = [int(c) for c in chosen]
        self.useful: BoolArray = np.asarray(rp.first_heard < rp.covers.shape[1], dtype=bool)
        self.evaluations = 0
        self._refresh()

    def _dead(self) -> int:
        """Beacons lost in the robust key: K, but never all of them."""
        return max(0, min(self.robust, len(self.chosen) - 1))

    def _base(self, removed: tuple[int, ...]) -> _Base:
        rp = self.rp
        idx = np.asarray([c for i, c in enumerate(self.chosen) if i not in removed], np.int64)
        s = rp.covers.shape[1]
        info = rp.info[idx].sum(axis=0) if idx.size else np.zeros((s, 3))
        count = rp.covers[idx].sum(axis=0) if idx.size else np.zeros(s, dtype=np.int64)
        prior = np.empty((s, 6))
        sigma = np.empty(s)
        p = rp.initial.copy()[None, :]
        for j in range(s):
            if j > 0:
                p = predict(p, rp.step_m[j], rp.heading_rad[j], rp.process[j])
            prior[j] = p[0]
            if np.any(info[j]):
                y = inverse_sym3(p)
                y[:, 0] += info[j, 0]
                y[:, 1] += info[j, 1]
                y[:, 3] += info[j, 2]
                p = inverse_sym3(y)
            sigma[j] = math.sqrt(max(float(p[0, 0] + p[0, 3]), 0.0))
        worst, mean = route_scores(rp, sigma[None, :])
        violation = 0.0
        if self.max_blind_m is not None:
            longest = float(longest_blind_m((count > 0)[None, :], rp.length_m)[0])
            violation = max(0.0, longest - self.max_blind_m)
        return _Base(
            removed, info, count, prior, sigma, (violation, float(worst[0]), float(mean[0]))
        )

    def _refresh(self) -> None:
        subsets = list(combinations(range(len(self.chosen)), self._dead()))
        self.bases = [self._base(tuple(d)) for d in subsets]
        keys = np.array([b.key for b in self.bases])
        self.key: Key = (float(keys[:, 0].max()), float(keys[:, 1].max()), float(keys[:, 2].mean()))

    def allowed(self, others: list[int]) -> BoolArray:
        """Candidates that may join ``others`` (free, non-conflicting mounting points)."""
        # Poses that cover no sample are all worth the same (nothing): never moved to; the
        # caller tops a short placement up with them.
        ok: BoolArray = np.array(self.useful, dtype=bool)
        if others:
            used = self.location[np.asarray(others, dtype=np.int64)]
            blocked: BoolArray = np.asarray(self.conflict[used].any(axis=0), dtype=bool)
            ok &= ~blocked[self.location]
        ok[self.chosen] = False
        return ok

    def _keys(
        self,
        base: IntArray,
        removed: IntArray,
        added: IntArray,
        first: IntArray,
        cutoff: float | None = None,
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Keys of b rows: row i is ``self.bases[base[i]]`` minus candidate ``removed[i]`` plus
        ``added[i]`` (k: none), which differs from the base from sample ``first[i]`` on.

        The rows run together, sorted by ``first``: a row joins the recursion at its first
        changed sample with the base's cached prior there, so only what changes is computed.

        ``cutoff`` (the worst error a move must stay under to be better than the current
        placement; only for the plain worst, no blind-stretch constraint): a row whose
        weighted error has passed it is dropped from the recursion, its worst and mean
        reported as inf. The rows that stay get exactly the keys they get without it.
        """
        rp = self.rp
        b = base.size
        s = rp.covers.shape[1]
        order = np.lexsort((base, first))
        first_s, base_s = first[order], base[order]
        rem_s, add_s = removed[order], added[order]
        base_info = np.stack([x.info for x in self.bases], axis=1)  # (s, nb, 3)
        priors = np.stack([x.prior for x in self.bases], axis=1)  # (s, nb, 6)
        sigma_t = np.stack([x.sigma for x in self.bases], axis=1)[:, base_s]  # (s, b)
        p = np.empty((b, 6))
        active = 0
        start = int(first_s[0]) if b else s
        table = rp.info_by_sample
        # Working rows (sorted by first); pos: their column in sigma_t (sorted order).
        pos = np.arange(b)
        running = np.zeros(b)  # each working row's worst weighted error so far
        pruned = np.zeros(b, dtype=bool)  # by column
        for j in range(start, s):
            if j > start and active:
                p[:active] = predict(p[:active], rp.step_m[j], rp.heading_rad[j], rp.process[j])
            joined = int(np.searchsorted(first_s, j, side="right"))
            if joined > active:
                p[active:joined] = priors[j, base_s[active:joined]]
                active = joined
            rows = (
                base_info[j, base_s[:active]] - table[j, rem_s[:active]] + table[j, add_s[:active]]
            )
            if np.any(rows):
                y = inverse_sym3(p[:active])
                y[:, 0] += rows[:, 0]
                y[:, 1] += rows[:, 1]
                y[:, 3] += rows[:, 2]
                p[:active] = inverse_sym3(y)
            sig = np.sqrt(np.maximum(p[:active, 0] + p[:active, 3], 0.0))
            sigma_t[j, pos[:active]] = sig
            if cutoff is not None and active:
                np.maximum(running[:active], sig * rp.weight[j], out=running[:active])
                kill = running[:active] > cutoff
                if kill.any():
                    pruned[pos[:active][kill]] = True
                    keep = np.ones(first_s.size, dtype=bool)
                    keep[:active] = ~kill
                    p, first_s, base_s = p[keep], first_s[keep], base_s[keep]
                    rem_s, add_s, pos, running = rem_s[keep], add_s[keep], pos[keep], running[keep]
                    active -= int(kill.sum())
        worst, mean = route_scores(rp, sigma_t.T)
        worst[pruned] = np.inf
        mean[pruned] = np.inf
        inverse = np.empty_like(order)
        inverse[order] = np.arange(b)
        violation = np.zeros(b)
        if self.max_blind_m is not None:
            counts = np.stack([x.count for x in self.bases]).astype(np.int8)[base]
            counts -= rp.covers_i8[removed]
            counts += rp.covers_i8[added]
            longest = longest_blind_m(counts > 0, rp.length_m)
            violation = np.maximum(0.0, longest - self.max_blind_m)
        self.evaluations += b
        return violation, worst[inverse], mean[inverse]

    def add_moves(self) -> tuple[IntArray, tuple[FloatArray, FloatArray, FloatArray]]:
        """Nominal keys (no beacon lost) of adding each allowed candidate."""
        rp = self.rp
        nominal = self.bases[0] if self.bases[0].removed == () else self._base(())
        options = np.flatnonzero(self.allowed(self.chosen))
        saved, self.bases = self.bases, [nominal]
        try:
            none = np.full(options.size, rp.covers.shape[0], dtype=np.int64)
            keys = self._keys(
                np.zeros(options.size, dtype=np.int64), none, options, rp.first_heard[options]
            )
        finally:
            self.bases = saved
        return options, keys

    def swap_moves(
        self, prune: bool = False
    ) -> tuple[IntArray, IntArray, tuple[FloatArray, FloatArray, FloatArray]]:
        """Robust keys of replacing ``chosen[r]`` by ``a`` for every allowed (r, a).

        A move's placement loses K beacons either among the others (then it is a base that
        kept r, minus r plus a) or including a (then it is a base that lost r: unchanged).
        ``prune``: moves that cannot be better than the current placement (their error passes
        its worst somewhere) may get worst and mean inf instead of their keys (``_keys``);
        only without a blind-stretch constraint and with the plain worst (quantile 1).
        """
        rp = self.rp
        n = len(self.chosen)
        r_parts: list[IntArray] = []
        a_parts: list[IntArray] = []
        for r in range(n):
            others = self.chosen[:r] + self.chosen[r + 1 :]
            options = np.flatnonzero(self.allowed(others))
            r_parts.append(np.full(options.size, r, dtype=np.int64))
            a_parts.append(options)
        r_idx = np.concatenate(r_parts) if r_parts else np.zeros(0, dtype=np.int64)
        a_idx = np.concatenate(a_parts) if a_parts else np.zeros(0, dtype=np.int64)
        empty = np.zeros(0)
        if r_idx.size == 0:
            return r_idx, a_idx, (empty, empty, empty)
        kept = [[i for i, x in enumerate(self.bases) if r not in x.removed] for r in range(n)]
        lost = [[i for i, x in enumerate(self.bases) if r in x.removed] for r in range(n)]
        per_move = len(kept[0])
        # rows: move-major, then the bases that kept r
        move_of_row = np.repeat(np.arange(r_idx.size), per_move)
        base_of_row = np.asarray(kept, dtype=np.int64)[r_idx].reshape(-1)
        chosen = np.asarray(self.chosen, dtype=np.int64)
        rem = chosen[r_idx[move_of_row]]
        add = a_idx[move_of_row]
        first = np.minimum(rp.first_heard[rem], rp.first_heard[add])
        cutoff = None
        if prune and self.max_blind_m is None and rp.quantile >= 1.0:
            # better(): a worst above this (with no violation anywhere) never wins.
            cutoff = self.key[1] * (1 + TIE_RTOL) + 1e-15
        rows_v, rows_w, rows_m = self._keys(base_of_row, rem, add, first, cutoff)
        shape = (r_idx.size, per_move)
        v = rows_v.reshape(shape).max(axis=1)
        w = rows_w.reshape(shape).max(axis=1)
        m_sum = rows_m.reshape(shape).sum(axis=1)
        count = per_move
        if lost[0]:
            cached = np.array([[self.bases[i].key for i in lost[r]] for r in range(n)])  # (n, L, 3)
            v = np.maximum(v, cached[r_idx, :, 0].max(axis=1))
            w = np.maximum(w, cached[r_idx, :, 1].max(axis=1))
            m_sum = m_sum + cached[r_idx, :, 2].sum(axis=1)
            count += cached.shape[1]
        return r_idx, a_idx, (v, w, m_sum / count)

    def add(self, a: int) -> None:
        self.chosen.append(int(a))
        self._refresh()

    def swap(self, r: int, a: int) -> None:
        self.chosen[r] = int(a)
        self._refresh()


def _pick(
    keys: tuple[FloatArray, FloatArray, FloatArray], rng: np.random.Generator, rcl: int
) -> int:
    if rcl <= 1:
        return best_of(*keys)
    v, w, m = keys
    order = np.lexsort((m, w, v))
    top = order[: min(rcl, order.size)]
    return int(top[int(rng.integers(top.size))])


def greedy(state: RouteState, n: int, rng: np.random.Generator, rcl: int) -> None:
    while len(state.chosen) < n:
        options, keys = state.add_moves()
        if options.size == 0:
            break
        state.add(int(options[_pick(keys, rng, rcl)]))


def improve(state: RouteState, deadline: float | None = None) -> Key:
    while True:
        r_idx, a_idx, keys = state.swap_moves(prune=True)
        if r_idx.size == 0:
            return state.key
        best = best_of(*keys)
        key = (float(keys[0][best]), float(keys[1][best]), float(keys[2][best]))
        if not better(key, state.key):
            return state.key
        state.swap(int(r_idx[best]), int(a_idx[best]))
        if deadline is not None and time.perf_counter() >= deadline:
            return state.key


def kick(state: RouteState, rng: np.random.Generator, size: int) -> None:
    n = len(state.chosen)
    for r in rng.choice(n, size=min(size, n), replace=False):
        others = [c for i, c in enumerate(state.chosen) if i != r]
        options = np.flatnonzero(state.allowed(others))
        if options.size:
            state.chosen[int(r)] = int(options[int(rng.integers(options.size))])
    state._refresh()


def route_search(
    rp: RouteProblem,
    location: IntArray,
    conflict: BoolArray,
    n: int,
    rng: np.random.Generator,
    max_blind_m: float | None = None,
    settings: RouteSearchSettings | None = None,
    deadline: float | None = None,
    progress: ProgressFn | None = None,
    starts: list[list[int]] | None = None,
    robust: int = 0,
) -> tuple[list[int], Key, int]:
    """(best placement, its key, move evaluations). ``starts``: placements to improve first
    (e.g. a MILP's feasible one), before the randomised greedy starts."""
    cfg = settings or RouteSearchSettings()
    best: list[int] = []
    best_key: Key = (math.inf, math.inf, math.inf)
    evaluations = 0
    seeds = list(starts or [])
    total = len(seeds) + cfg.max_starts
    for start in range(total):
        if start < len(seeds):
            state = RouteState(rp, seeds[start], location, conflict, max_blind_m, robust)
        else:
            state = RouteState(rp, [], location, conflict, max_blind_m, robust)
            greedy(state, n, rng, cfg.rcl_size)
        key = improve(state, deadline)
        evaluations += state.evaluations
        for _ in range(cfg.kicks_per_start):
            if deadline is not None and time.perf_counter() >= deadline:
                break
            trial = RouteState(rp, state.chosen, location, conflict, max_blind_m, robust)
            kick(trial, rng, cfg.kick_size)
            trial_key = improve(trial, deadline)
            evaluations += trial.evaluations
            if better(trial_key, key):
                state, key = trial, trial_key
        if not best or better(key, best_key):
            best, best_key = list(state.chosen), key
        if progress is not None:
            progress((start + 1) / total)
        if deadline is not None and time.perf_counter() >= deadline:
            break
    return best, best_key, evaluations


def fill_placement(chosen: list[int], location: IntArray, conflict: BoolArray, n: int) -> list[int]:
    """Top up to ``n`` beacons at free, non-conflicting mounting points (lowest index first)."""
    result = list(chosen)
    for pose in range(location.size):
        if len(result) >= n:
            break
        used = location[np.asarray(result, dtype=np.int64)] if result else np.zeros(0, np.int64)
        if not conflict[used, location[pose]].any():
            result.append(pose)
    if len(result) < n:
        raise BeaconnavError(
            f"cannot place {n} beacons: only {len(result)} mounting points are far enough apart"
        )
    return result
