"""Certified optima for the placement problem: enumeration for n ≤ 3, a MILP (HiGHS) above.

Both work on the compiled problem (:mod:`beaconnav.placement.search.compiled`): path samples
merged by coverage signature, and the well-seen condition as "every half-plane row holds a
chosen beacon".

**Enumeration (n ≤ 3).** The utility splits into level indicators,
``u(class) = u0 + Δ1[c≥1] + Δ2[c≥2] + Δ3[c≥3] + Δs[seen]``, so the value of a pair or triple
is a combination of singleton, pair and triple weight sums (inclusion–exclusion). Pair sums
are one matrix product; triple sums and the well-seen term are accumulated sample by sample
over the triples of candidates that cover the sample (sparse: a sample is covered by a dozen
or two poses on real maps). Every triple at distinct mounting points is then scored at once,
one k × k slice per first member.

**MILP (any n).** Binary z_i per candidate; per merged sample j continuous level variables
y1 ≥ y2 ≥ y3 ≥ 0 with ``y1 + y2 + y3 ≤ Σ_{i covers j} z_i`` (y3 binary, since it gates the
well-seen term; y2 binary too unless the level increments are non-increasing, when the LP
already fills the lower levels first),
``ys ≤ y3`` and ``ys ≤ Σ_{i ∈ H} z_i`` for every half-plane row H of j (the linearised
convex-hull test). At most n beacons and at most one per mounting point. This needs a
utility table that never drops as coverage grows (checked); then extra beacons never hurt,
candidates whose coverage is contained in another pose's at the same mounting point can be
dropped, and unused beacons are put anywhere free afterwards.

The gap is ``(upper_bound − utility) / upper_bound`` (0 when the bound is 0).
"""

from __future__ import annotations

import logging
import math
import os
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from itertools import combinations
from typing import Any

import highspy
import numpy as np

from beaconnav._types import FloatArray, IntArray
from beaconnav.errors import BeaconnavError
from beaconnav.placement.search.compiled import CompiledProblem
from beaconnav.placement.spacing import blocked_poses

log = logging.getLogger(__name__)

#: Enumeration is used for n ≤ 3 while the sparse triple list stays below this many entries.
MAX_TRIPLE_ENTRIES = 30_000_000


@dataclass(frozen=True)
class ExactResult:
    chosen: list[int]
    utility: float
    upper_bound: float
    proven: bool
    evaluations: int
    method: str

    @property
    def gap(self) -> float:
        return relative_gap(self.utility, self.upper_bound)


def relative_gap(utility: float, upper_bound: float) -> float:
    if upper_bound <= 0:
        return 0.0
    return max(0.0, (upper_bound - utility) / upper_bound)


def _levels(cp: CompiledProblem) -> FloatArray:
    """(Δ1, Δ2, Δ3, Δs): utility increments of the level indicators."""
    u = cp.utility
    return np.array([u[1] - u[0], u[2] - u[1], u[3] - u[2], u[4] - u[3]])


def solve_exact(
    cp: CompiledProblem,
    n: int,
    time_limit_s: float | None = None,
    incumbent: Sequence[int] | None = None,
    progress: Callable[[float], None] | None = None,
) -> ExactResult:
    """The optimum for n beacons (or the best found and a bound, if the time limit hits)."""
    n_locations = int(np.unique(cp.location).size)
    if n > n_locations:
        raise BeaconnavError(
            f"cannot place {n} beacons: only {n_locations} mounting points are available"
        )
    if n <= 3:
        entries = _count_triple_entries(cp) if n == 3 else 0
        if entries <= MAX_TRIPLE_ENTRIES:
            return enumerate_optimum(cp, n, progress)
    if not cp.is_monotone():
        raise BeaconnavError(
            "the exact solver needs a utility table that never decreases with coverage "
            f"(got {cp.utility.tolist()}) for more than 3 beacons; use --algorithm best"
        )
    return milp_optimum(cp, n, time_limit_s, incumbent, progress)


# ------------------------------------------------------------------ enumeration (n <= 3)


def _count_triple_entries(cp: CompiledProblem) -> int:
    m = cp.covers.sum(axis=0)
    return int(np.sum(m * (m - 1) * (m - 2) // 6))


def _triple_sums(
    cp: CompiledProblem,
) -> tuple[IntArray, FloatArray, FloatArray]:
    """Sparse (a<b<c linear index, Σ w over samples all three cover, Σ w of those well-seen)."""
    k = cp.n_candidates
    keys: list[IntArray] = []
    w_all: list[FloatArray] = []
    w_seen: list[FloatArray] = []
    combos_by_size: dict[int, IntArray] = {}
    for j in range(cp.n_samples):
        members = np.flatnonzero(cp.covers[:, j])
        m = members.size
        if m < 3:
            continue
        local = combos_by_size.get(m)
        if local is None:
            local = np.asarray(list(combinations(range(m), 3)), dtype=np.int64)
            combos_by_size[m] = local
        trip = members[local]  # (t, 3), sorted since members is sorted
        keys.append((trip[:, 0] * k + trip[:, 1]) * k + trip[:, 2])
        w = cp.weight[j]
        w_all.append(np.full(trip.shape[0], w))
        if cp.never_seen[j]:
            w_seen.append(np.zeros(trip.shape[0]))
            continue
        rows = cp.row_members_t[:, cp.row_start[j] : cp.row_start[j + 1]]  # (k, r)
        hit = rows[trip[:, 0]] | rows[trip[:, 1]] | rows[trip[:, 2]]  # (t, r)
        w_seen.append(np.where(hit.all(axis=1), w, 0.0))
    if not keys:
        empty_f = np.zeros(0)
        return np.zeros(0, dtype=np.int64), empty_f, empty_f
    key = np.concatenate(keys)
    uniq, inv = np.unique(key, return_inverse=True)
    sum_all = np.bincount(inv, weights=np.concatenate(w_all), minlength=uniq.size)
    sum_seen = np.bincount(inv, weights=np.concatenate(w_seen), minlength=uniq.size)
    return (
        uniq.astype(np.int64),
        sum_all.astype(np.float64),
        sum_seen.astype(np.float64),
    )


def enumerate_optimum(
    cp: CompiledProblem, n: int, progress: Callable[[float], None] | None = None
) -> ExactResult:
    """Score every placement of n ≤ 3 poses at distinct mounting points; return the best."""
    k = cp.n_candidates
    d1, d2, d3, ds = _levels(cp)
    base = float(cp.utility[0] * cp.weight.sum())
    single = cp.covers_f @ cp.weight  # Σ w over samples a covers
    pair = (cp.covers_f * cp.weight) @ cp.covers_f.T  # Σ w over samples both cover
    loc = cp.location
    same_loc = cp.conflict[loc][:, loc]  # poses whose mounting points may not both be used
    if n == 1:
        values = base + d1 * single
        best = int(np.argmax(values))
        return ExactResult([best], float(values[best]), float(values[best]), True, k, "enumeration")
    if n == 2:
        values2 = base + d1 * (single[:, None] + single[None, :] - pair) + d2 * pair
        values2[same_loc | np.tri(k, dtype=bool)] = -np.inf  # keep a < b, distinct locations
        flat2 = int(np.argmax(values2))
        if not math.isfinite(float(values2.flat[flat2])):
            raise BeaconnavError("no two candidate poses are far enough apart")
        value = float(values2.flat[flat2])
        pair_best = [flat2 // k, flat2 % k]
        return ExactResult(pair_best, value, value, True, math.comb(k, 2), "enumeration")
    if n != 3:
        raise ValueError("enumerate_optimum handles n <= 3")
    keys, t_all, t_seen = _triple_sums(cp)
    first = keys // (k * k)
    bounds = np.searchsorted(first, np.arange(k + 1))
    best_value, evaluations = -math.inf, 0
    best_triple: list[int] = [0, 1, 2]
    upper = np.triu(np.ones((k, k), dtype=bool), 1)
    for a in range(k - 2):
        # values[b, c] for a < b < c
        pair_sum = pair[a][:, None] + pair[a][None, :] + pair  # M_ab + M_ac + M_bc
        trip = np.zeros(k * k)
        seen = np.zeros(k * k)
        lo, hi = bounds[a], bounds[a + 1]
        rest = keys[lo:hi] - a * k * k
        trip[rest] = t_all[lo:hi]
        seen[rest] = t_seen[lo:hi]
        trip_m, seen_m = trip.reshape(k, k), seen.reshape(k, k)
        at_least_1 = single[a] + single[:, None] + single[None, :] - pair_sum + trip_m
        at_least_2 = pair_sum - 2.0 * trip_m
        values = base + d1 * at_least_1 + d2 * at_least_2 + d3 * trip_m + ds * seen_m
        allowed = upper.copy()
        allowed[: a + 1, :] = False
        allowed &= ~same_loc
        allowed[same_loc[a], :] = False
        allowed[:, same_loc[a]] = False
        evaluations += int(allowed.sum())
        if not allowed.any():
            continue
        values[~allowed] = -np.inf
        flat = int(np.argmax(values))
        if values.flat[flat] > best_value:
            best_value = float(values.flat[flat])
            best_triple = [a, flat // k, flat % k]
        if progress is not None and a % 16 == 0:
            progress(a / k)
    if not math.isfinite(best_value):
        raise BeaconnavError(
            "no three candidate poses sit at three distinct mounting points far enough apart"
        )
    return ExactResult(best_triple, best_value, best_value, True, evaluations, "enumeration")


# ------------------------------------------------------------------ MILP


def _reduced_candidates(cp: CompiledProblem) -> IntArray:
    """Candidates that cover something and are not dominated at their own mounting point.

    Pose i is dominated by pose i' at the same point when i' covers every sample i covers
    (and, on a tie, i' has the lower index): with a monotone table, swapping i for i' never
    lowers the utility (positions are equal, so hull rows are unaffected).
    """
    cov = cp.covers
    keep: list[int] = []
    for loc in np.unique(cp.location):
        poses = np.flatnonzero((cp.location == loc) & cov.any(axis=1))
        if poses.size == 0:
            continue
        sub = cov[poses]  # (p, s)
        inter = sub.astype(np.int64) @ sub.T.astype(np.int64)
        size = sub.sum(axis=1)
        contains = inter == size[None, :]  # [a, b]: |a ∩ b| == |b|  ->  a ⊇ b
        for bi in range(poses.size):
            dominated = False
            for ai in range(poses.size):
                if ai == bi or not contains[ai, bi]:
                    continue
                if size[ai] > size[bi] or ai < bi:
                    dominated = True
                    break
            if not dominated:
                keep.append(int(poses[bi]))
    return np.asarray(sorted(keep), dtype=np.int64)


def milp_optimum(
    cp: CompiledProblem,
    n: int,
    time_limit_s: float | None = None,
    incumbent: Sequence[int] | None = None,
    progress: Callable[[float], None] | None = None,
) -> ExactResult:
    """Solve the MILP with HiGHS; proven optimal unless the time limit stops it first."""
    started = time.perf_counter()
    d1, d2, d3, ds = _levels(cp)
    base = float(cp.utility[0] * cp.weight.sum())
    cand = _reduced_candidates(cp)
    nz = cand.size
    col_of = {int(c): i for i, c in enumerate(cand)}
    covers = cp.covers[cand]  # (nz, s')
    samples = np.flatnonzero(covers.any(axis=0))
    ns = samples.size
    concave = d1 >= d2 >= d3
    # Columns: z (nz) | y1, y2, y3 (ns each) | ys (ns)
    y1 = nz + np.arange(ns)
    y2 = y1 + ns
    y3 = y2 + ns
    ys = y3 + ns
    n_cols = nz + 4 * ns
    w = cp.weight[samples]
    cost = np.concatenate([np.zeros(nz), d1 * w, d2 * w, d3 * w, ds * w])
    lower = np.zeros(n_cols)
    upper = np.ones(n_cols)

    rows = _Rows()
    add_row = rows.add
    inf = highspy.kHighsInf
    add_row(range(nz), [1.0] * nz, -inf, float(n))
    loc = cp.location[cand]
    points = np.unique(loc)
    at_point = {int(p): np.flatnonzero(loc == p).tolist() for p in points}
    for point in points:
        sharing = at_point[int(point)]
        if len(sharing) > 1:
            add_row(sharing, [1.0] * len(sharing), -inf, 1.0)
    # --min-spacing-m: at most one beacon on any two mounting points that are too close.
    near = np.triu(cp.conflict[np.ix_(points, points)], 1)
    for a_i, b_i in zip(*np.nonzero(near), strict=True):
        pair = at_point[int(points[a_i])] + at_point[int(points[b_i])]
        add_row(pair, [1.0] * len(pair), -inf, 1.0)
    for t, j in enumerate(samples):
        cov_cols = np.flatnonzero(covers[:, j])
        add_row(
            [int(y1[t]), int(y2[t]), int(y3[t]), *cov_cols.tolist()],
            [1.0, 1.0, 1.0, *([-1.0] * cov_cols.size)],
            -inf,
            0.0,
        )
        add_row([int(y2[t]), int(y1[t])], [1.0, -1.0], -inf, 0.0)
        add_row([int(y3[t]), int(y2[t])], [1.0, -1.0], -inf, 0.0)
        add_row([int(ys[t]), int(y3[t])], [1.0, -1.0], -inf, 0.0)
        if cp.never_seen[j] or ds == 0:
            upper[ys[t]] = 0.0
            continue
        for h in range(cp.row_start[j], cp.row_start[j + 1]):
            members = [
                col_of[int(c)] for c in np.flatnonzero(cp.row_members_t[:, h]) if int(c) in col_of
            ]
            add_row([int(ys[t]), *members], [1.0, *([-1.0] * len(members))], -inf, 0.0)

    highs = _new_highs(time_limit_s)
    highs.setOptionValue("mip_rel_gap", 1e-9)
    highs.setOptionValue("mip_abs_gap", 1e-9)
    highs.addVars(n_cols, lower, upper)
    # y3 gates the well-seen bonus (ys ≤ y3), so it must be integral even when the count part
    # is concave: with z integral and c = 2, a fractional y3 = 0.5 would fit y1 + y2 + y3 ≤ 2.
    integer_cols = list(range(nz))
    if not concave:
        integer_cols += y2.tolist()
    if not concave or ds != 0:
        integer_cols += y3.tolist()
    highs.changeColsIntegrality(
        len(integer_cols),
        np.asarray(integer_cols, dtype=np.int32),
        np.full(len(integer_cols), highspy.HighsVarType.kInteger),
    )
    highs.changeColsCost(n_cols, np.arange(n_cols, dtype=np.int32), cost)
    rows.add_to(highs)
    highs.changeObjectiveSense(highspy.ObjSense.kMaximize)
    if incumbent is not None:
        start = _start_solution(cp, list(incumbent), cand, col_of, samples, n_cols, ns)
        if start is not None:
            sol = highspy.HighsSolution()
            sol.col_value = start.tolist()
            sol.value_valid = True
            highs.setSolution(sol)
    if progress is not None:
        progress(0.0)
    _run_interruptibly(highs)
    info = highs.getInfo()
    status = highs.getModelStatus()
    col_value = np.asarray(highs.getSolution().col_value)
    has_solution = col_value.size == n_cols and bool(info.primal_solution_status)
    if not has_solution and incumbent is None:
        raise BeaconnavError(
            f"the MILP solver returned no solution ({highs.modelStatusToString(status)})"
        )
    if has_solution:
        chosen_cols = np.flatnonzero(col_value[:nz] > 0.5)
        chosen = _fill_free_locations(cp, [int(cand[c]) for c in chosen_cols], n)
    else:  # stopped before HiGHS accepted any point: the warm start is the answer
        chosen = list(incumbent or [])
    utility = cp.utility_of(chosen)
    from_milp = has_solution
    if incumbent is not None and cp.utility_of(list(incumbent)) > utility:
        # A time-limited solve can end on a worse point than the start it was given.
        chosen, utility, from_milp = list(incumbent), cp.utility_of(list(incumbent)), False
    model_value = float(info.objective_function_value) + base
    if from_milp and abs(model_value - utility) > 1e-6 * max(1.0, abs(utility)):
        log.warning(
            "MILP objective %.9g differs from the placement's utility %.9g", model_value, utility
        )
    bound = float(info.mip_dual_bound) + base
    proven = status == highspy.HighsModelStatus.kOptimal
    if proven or not math.isfinite(bound):
        bound = max(utility, bound) if math.isfinite(bound) else utility
    bound = max(bound, utility)
    if proven:
        bound = utility if relative_gap(utility, bound) < 1e-9 else bound
    if progress is not None:
        progress(1.0)
    log.debug(
        "MILP: %d candidates (of %d), %d merged samples, %d rows, %.2f s, status %s",
        nz,
        cp.n_candidates,
        ns,
        len(rows.lo),
        time.perf_counter() - started,
        highs.modelStatusToString(status),
    )
    return ExactResult(chosen, utility, bound, proven, int(info.mip_node_count), "milp")


#: How often the main thread looks up from a running HiGHS solve for Ctrl-C / SIGTERM.
INTERRUPT_POLL_S = 0.1
#: After asking HiGHS to stop, how long to wait for it before giving up on a clean stop.
STOP_WAIT_S = 10.0


def _run_interruptibly(highs: Any) -> None:
    """``highs.run()`` in highspy's solver thread, so Ctrl-C / SIGTERM stop it promptly.

    A plain ``run()`` holds the main thread inside C++ until HiGHS returns, so Python's
    signal handlers (KeyboardInterrupt, beaconnav's SIGTERM handler) wait for the whole
    solve. Here the main thread waits in short slices; a signal raised there asks HiGHS to
    stop through its user-interrupt callback, waits for the solver thread to finish, and
    re-raises, so the command unwinds (no output written) with exit status 130 / 143.
    """
    highs.HandleUserInterrupt = True
    thread = highs.startSolve()
    try:
        while not highs.wait(INTERRUPT_POLL_S)[0]:
            pass
    except BaseException:
        highs.cancelSolve()
        thread.join(STOP_WAIT_S)
        raise


class _Rows:
    """Constraint rows ``lo <= sum(coefs * x[cols]) <= hi``, gathered (sparse, row-wise) for
    one HiGHS ``addRows`` call."""

    def __init__(self) -> None:
        self.lo: list[float] = []
        self.hi: list[float] = []
        self.starts: list[int] = []
        self.index: list[int] = []
        self.value: list[float] = []

    def add(self, cols: Sequence[int], coefs: Sequence[float], lo: float, hi: float) -> None:
        self.starts.append(len(self.index))
        self.index.extend(int(c) for c in cols)
        self.value.extend(float(v) for v in coefs)
        self.lo.append(lo)
        self.hi.append(hi)

    def add_to(self, highs: Any) -> None:
        highs.addRows(
            len(self.lo),
            np.asarray(self.lo),
            np.asarray(self.hi),
            len(self.index),
            np.asarray(self.starts, dtype=np.int32),
            np.asarray(self.index, dtype=np.int32),
            np.asarray(self.value),
        )


def _new_highs(time_limit_s: float | None) -> Any:
    """A quiet, seeded, one-thread HiGHS instance with ``time_limit_s`` (None: no limit), made
    without the copyright banner it prints to stdout when created.

    The banner is written by the C++ library to file descriptor 1, where it would end up in a
    command's output (``--json``, pipes), so fd 1 points at /dev/null while it is made.
    """
    sys.stdout.flush()
    saved = os.dup(1)
    try:
        with open(os.devnull, "w") as devnull:
            os.dup2(devnull.fileno(), 1)
            highs = highspy.Highs()  # type: ignore[no-untyped-call]
    finally:
        os.dup2(saved, 1)
        os.close(saved)
    highs.setOptionValue("output_flag", False)
    highs.setOptionValue("random_seed", 0)
    highs.setOptionValue("threads", 1)
    if time_limit_s is not None:
        highs.setOptionValue("time_limit", max(0.01, float(time_limit_s)))
    return highs


def _start_solution(
    cp: CompiledProblem,
    chosen: list[int],
    cand: IntArray,
    col_of: dict[int, int],
    samples: IntArray,
    n_cols: int,
    ns: int,
) -> FloatArray | None:
    """A feasible MILP point for a placement (dominated poses mapped to their dominator)."""
    mapped: list[int] = []
    for c in chosen:
        if c in col_of:
            mapped.append(c)
            continue
        # replace by a kept pose at the same point that covers at least as much
        same = [int(x) for x in cand if cp.location[x] == cp.location[c]]
        better = [x for x in same if np.all(cp.covers[x] >= cp.covers[c])]
        if better:
            mapped.append(better[0])
    col = np.zeros(n_cols)
    for c in mapped:
        col[col_of[c]] = 1.0
    classes = cp.classes_of(mapped) if mapped else np.zeros(cp.n_samples, dtype=np.int64)
    nz = cand.size
    cls = classes[samples]
    col[nz : nz + ns] = cls >= 1
    col[nz + ns : nz + 2 * ns] = cls >= 2
    col[nz + 2 * ns : nz + 3 * ns] = cls >= 3
    col[nz + 3 * ns : nz + 4 * ns] = cls >= 4
    return col


def _fill_free_locations(cp: CompiledProblem, chosen: list[int], n: int) -> list[int]:
    """Extra beacons (when fewer than n help) go to the lowest-index free mounting points
    that conflict with no chosen one."""
    result = list(chosen)
    blocked = blocked_poses(cp.location, cp.conflict, result)
    for pose in range(cp.n_candidates):
        if len(result) >= n:
            break
        if not blocked[pose]:
            result.append(pose)
            blocked |= cp.conflict[cp.location[pose]][cp.location]
    if len(result) < n:
        raise BeaconnavError(
            f"cannot place {n} beacons: only {len(result)} mounting points are far enough apart"
        )
    return result
