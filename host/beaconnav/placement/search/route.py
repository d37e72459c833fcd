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

try:  # numba is a pinned dependency; a venv not yet re-installed still works, slower
    from beaconnav.placement.search.route_kernel import add_rows, trajectories

    COMPILED = True
except ImportError:  # pragma: no cover - only before `tools/install-deps.sh` has run
    COMPILED = False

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


def _trajectory_numpy(rp: RouteProblem, info: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Prior covariance (s, 6) and error (s,) of one placement's information (s, 3): the
    numpy reference of :func:`.route_kernel.trajectories`."""
    s = rp.covers.shape[1]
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
    return prior, sigma


def dominated_poses(covers: BoolArray, location: IntArray) -> BoolArray:
    """Poses another pose at the same mounting point makes redundant for the route objective.

    Two headings at one mounting point give the same range information at every sample both
    hear (same position, same range: ``route_problem``'s ``info`` depends on nothing else), so
    pose ``i`` is dominated when another pose ``j`` there hears every sample ``i`` hears (and
    more, or the same samples and ``j < i``: of equal poses the first stays). Swapping ``i``
    for ``j`` in any placement adds information and hears no less, so it never makes the
    error (the covariance recursion is monotone in the information), its quantile, the mean,
    a blind stretch or any dead-beacon case worse. Only for such monotone keys: not for the
    flip-risk term (``--flip-weight-m``), which more beacons heard can make worse.
    Poses that hear nothing are left to the caller (they are never moved to anyway).
    """
    covers = np.asarray(covers, dtype=bool)
    location = np.asarray(location, dtype=np.int64)
    dominated = np.zeros(covers.shape[0], dtype=bool)
    heard = np.flatnonzero(covers.any(axis=1))
    if heard.size == 0:
        return dominated
    order = heard[np.argsort(location[heard], kind="stable")]
    cuts = np.flatnonzero(np.diff(location[order])) + 1
    for group in np.split(order, cuts):
        if group.size < 2:
            continue
        sub = covers[group].astype(np.int32)
        common = sub @ sub.T
        size = np.diag(common)
        subset = common == size[:, None]  # subset[i, j]: i hears nothing j does not
        equal = subset & subset.T
        lower = group[None, :] < group[:, None]  # lower[i, j]: j comes first
        beaten = subset & (~equal | lower)
        np.fill_diagonal(beaten, False)
        dominated[group[beaten.any(axis=1)]] = True
    return dominated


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
        compiled: bool = True,
        movable: BoolArray | None = None,
    ) -> None:
        self.rp = rp
        self.compiled = bool(compiled) and COMPILED
        self.location = location
        self.conflict = conflict
        self.max_blind_m = max_blind_m
        self.robust = int(robust)
        self.chosen = [int(c) for c in chosen]
        # The poses moves may go to: those that hear the route (or the caller's subset).
        self.useful: BoolArray = np.asarray(rp.first_heard < rp.covers.shape[1], dtype=bool)
        if movable is not None:
            self.useful &= np.asarray(movable, dtype=bool)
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
        if self.compiled:
            priors, sigmas = trajectories(
                info[None, :, :], rp.initial, rp.step_m, rp.heading_rad, rp.process
            )
            prior, sigma = priors[0], sigmas[0]
        else:
            prior, sigma = _trajectory_numpy(rp, info)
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
        """Keys of b rows (see :meth:`_keys_numpy`), by the compiled recursion unless
        ``self.compiled`` is false.

        A swap row (base ``g``, minus ``r``, plus ``a``) is the placement "base ``g`` without
        ``r``" (a derived base, its recursion run once for all ``a``) plus ``a``, which
        differs from the derived base only from ``a``'s first heard sample on; before that
        the derived base's cached prior, error and sums stand for the row. A row whose
        derived base already passes the cutoff before that sample is pruned without any
        recursion (the numpy version prunes it too, having run it).
        """
        if not self.compiled or self.rp.quantile < 1.0:
            # A quantile needs every e_j of a row: the numpy recursion keeps them.
            return self._keys_numpy(base, removed, added, first, cutoff)
        rp = self.rp
        b = base.size
        k, s = rp.covers.shape
        if b == 0:
            empty = np.zeros(0)
            return empty, empty, empty
        pair = base * (k + 1) + removed
        pairs, derived = np.unique(pair, return_inverse=True)
        pair_base, pair_removed = pairs // (k + 1), pairs % (k + 1)
        base_info = np.stack([self.bases[int(g)].info for g in pair_base])  # (m, s, 3)
        real = pair_removed < k
        if real.any():
            base_info[real] = base_info[real] - rp.info[pair_removed[real]]
        prior = np.empty((pairs.size, s, 6))
        sigma = np.empty((pairs.size, s))
        for i in np.flatnonzero(~real):
            prior[i] = self.bases[int(pair_base[i])].prior
            sigma[i] = self.bases[int(pair_base[i])].sigma
        if real.any():
            prior[real], sigma[real] = trajectories(
                base_info[real], rp.initial, rp.step_m, rp.heading_rad, rp.process
            )
        e = sigma * rp.weight[None, :]
        zero = np.zeros((pairs.size, 1))
        prefix_worst = np.concatenate([zero, np.maximum.accumulate(e, axis=1)], axis=1)
        prefix_sum = np.concatenate([zero, np.cumsum(e * rp.length_m[None, :], axis=1)], axis=1)
        prefix_plain = np.concatenate([zero, np.cumsum(e, axis=1)], axis=1)
        first_heard = np.append(rp.first_heard, s)
        worst, length_sum, plain_sum, pruned = add_rows(
            np.ascontiguousarray(derived.reshape(-1), dtype=np.int64),
            np.ascontiguousarray(added, dtype=np.int64),
            np.ascontiguousarray(first_heard[added], dtype=np.int64),
            base_info,
            prior,
            prefix_worst,
            prefix_sum,
            prefix_plain,
            rp.info,
            rp.step_m,
            rp.heading_rad,
            rp.process,
            rp.weight,
            rp.length_m,
            math.inf if cutoff is None else float(cutoff),
        )
        total = float(rp.length_m.sum())
        mean = length_sum / total if total > 0 else plain_sum / s
        worst[pruned] = np.inf
        mean[pruned] = np.inf
        violation = self._blind_violation(base, removed, added)
        self.evaluations += b
        return violation, worst, mean

    def _blind_violation(self, base: IntArray, removed: IntArray, added: IntArray) -> FloatArray:
        """Metres by which each move's longest blind stretch passes ``--max-blind-m`` (or 0)."""
        rp = self.rp
        if self.max_blind_m is None:
            return np.zeros(base.size)
        counts = np.stack([x.count for x in self.bases]).astype(np.int8)[base]
        counts -= rp.covers_i8[removed]
        counts += rp.covers_i8[added]
        longest = longest_blind_m(counts > 0, rp.length_m)
        return np.maximum(0.0, longest - self.max_blind_m)

    def _keys_numpy(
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
        violation = self._blind_violation(base, removed, added)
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
    compiled: bool = True,
    skip_dominated: bool = True,
) -> tuple[list[int], Key, int]:
    """(best placement, its key, move evaluations). ``starts``: placements to improve first
    (e.g. a MILP's feasible one), before the randomised greedy starts. ``compiled``: the
    recursion of :mod:`.route_kernel` (false: the numpy reference, for tests).
    ``skip_dominated``: moves never go to a pose :func:`dominated_poses` calls redundant (the
    key is monotone; starts given may hold such poses, the first swap scan replaces them)."""
    cfg = settings or RouteSearchSettings()
    best: list[int] = []
    best_key: Key = (math.inf, math.inf, math.inf)
    evaluations = 0
    seeds = list(starts or [])
    total = len(seeds) + cfg.max_starts
    movable = ~dominated_poses(rp.covers, location) if skip_dominated else None

    def new_state(chosen: list[int]) -> RouteState:
        return RouteState(rp, chosen, location, conflict, max_blind_m, robust, compiled, movable)

    for start in range(total):
        if start < len(seeds):
            state = new_state(seeds[start])
        else:
            state = new_state([])
            greedy(state, n, rng, cfg.rcl_size)
        key = improve(state, deadline)
        evaluations += state.evaluations
        for _ in range(cfg.kicks_per_start):
            if deadline is not None and time.perf_counter() >= deadline:
                break
            trial = new_state(state.chosen)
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
