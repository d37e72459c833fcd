"""``--max-blind-m`` exactly: a covering MILP (HiGHS) over the route's windows.

"No stretch of route longer than L without a range" holds iff every window of consecutive
samples whose length exceeds L contains a sample some chosen beacon covers. It suffices to
take, for every first sample ``j``, the shortest such window ``W_j``; the constraint is then a
set-covering row ``sum_{i covers some sample of W_j} x_i >= 1`` (``>= K + 1`` to keep it with
any K beacons dead, ``--robust K``). With ``x_i`` binary per
candidate pose, at most ``n`` beacons, one per mounting point and none on two conflicting
mounting points (``conflict[p, q]``, e.g. closer than ``--min-spacing-m``), HiGHS either finds
a placement (the start of the route search, which keeps the constraint) or proves that none
exists. The objective, a tie-breaker only, maximises the covered route length.
"""

from __future__ import annotations

from dataclasses import dataclass

import highspy
import numpy as np

from beaconnav._types import BoolArray, IntArray
from beaconnav.placement.exact import _new_highs, _Rows, _run_interruptibly
from beaconnav.placement.route_model import RouteProblem
from beaconnav.placement.search.route import fill_placement


@dataclass(frozen=True)
class BlindResult:
    chosen: list[int] | None  # a feasible placement (None: none found in time)
    proven_infeasible: bool
    #: The constraint's L when a feasible placement was found (proven achievable), else None.
    min_blind_bound_m: float | None


def windows(length_m: np.ndarray, max_blind_m: float) -> list[tuple[int, int]]:
    """Shortest windows ``[j, e]`` (inclusive) longer than ``max_blind_m``, one per start."""
    ends = np.cumsum(length_m)
    begins = ends - length_m
    result: list[tuple[int, int]] = []
    for j in range(length_m.size):
        # first e with ends[e] - begins[j] > L
        e = int(np.searchsorted(ends, begins[j] + max_blind_m, side="right"))
        if e >= length_m.size:
            break
        result.append((j, e))
    return result


def solve_blind(
    rp: RouteProblem,
    location: IntArray,
    conflict: BoolArray,
    n: int,
    max_blind_m: float,
    time_limit_s: float | None = None,
    robust: int = 0,
) -> BlindResult:
    """A placement meeting ``max_blind_m`` even with any ``robust`` beacons dead (every window
    covered by ``robust + 1`` chosen beacons), or a proof that none exists."""
    covers = rp.covers
    useful = np.flatnonzero(covers.any(axis=1))
    prefix = np.zeros((useful.size, covers.shape[1] + 1), dtype=np.int32)
    np.cumsum(covers[useful], axis=1, out=prefix[:, 1:])
    inf = highspy.kHighsInf
    rows = _Rows()

    def add_row(cols: IntArray, lo: float, hi: float) -> None:
        rows.add(cols.tolist(), [1.0] * len(cols), lo, hi)

    add_row(np.arange(useful.size), -inf, float(n))
    for j, e in windows(rp.length_m, max_blind_m):
        cols = np.flatnonzero(prefix[:, e + 1] - prefix[:, j] > 0)
        if np.unique(location[useful[cols]]).size < robust + 1:
            return BlindResult(None, True, None)
        add_row(cols, float(robust + 1), inf)
    loc = location[useful]
    points = np.unique(loc)
    members = {int(p): np.flatnonzero(loc == p) for p in points}
    for p in points:
        if members[int(p)].size > 1:
            add_row(members[int(p)], -inf, 1.0)
    sub = conflict[np.ix_(points, points)]
    for a_i, b_i in zip(*np.nonzero(np.triu(sub, 1)), strict=True):
        pair = [members[int(points[a_i])], members[int(points[b_i])]]
        add_row(np.concatenate(pair), -inf, 1.0)
    highs = _new_highs(time_limit_s)
    k = useful.size
    highs.addVars(k, np.zeros(k), np.ones(k))
    highs.changeColsIntegrality(
        k, np.arange(k, dtype=np.int32), np.full(k, highspy.HighsVarType.kInteger)
    )
    heard_m = covers[useful].astype(np.float64) @ rp.length_m
    highs.changeColsCost(k, np.arange(k, dtype=np.int32), heard_m)
    highs.changeObjectiveSense(highspy.ObjSense.kMaximize)
    rows.add_to(highs)
    _run_interruptibly(highs)
    status = highs.getModelStatus()
    if status == highspy.HighsModelStatus.kInfeasible:
        return BlindResult(None, True, None)
    col = np.asarray(highs.getSolution().col_value)
    if col.size != k or not bool(highs.getInfo().primal_solution_status):
        return BlindResult(None, False, None)
    chosen = [int(useful[c]) for c in np.flatnonzero(col > 0.5)]
    return BlindResult(fill_placement(chosen, location, conflict, n), False, float(max_blind_m))
