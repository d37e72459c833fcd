"""The placement objective compiled for fast search: merged samples and half-plane bitsets.

A placement problem (``beaconnav.placement.problem.PlacementProblem``) describes, for k
candidate poses and s path samples, which candidate covers which sample. Search needs the
objective many thousands of times, so :func:`compile_problem` turns the geometry into pure
set logic once:

* **Well-seen as set cover of half-planes.** A sample x is in the convex hull of the covering
  beacons iff every closed half-plane through x holds one of them. Only finitely many
  half-planes matter: for every candidate a that covers x, the closed half-plane whose
  boundary is just past a's direction (counter-clockwise) holds exactly the covering
  candidates whose direction from x is in the half-open arc (θ_a, θ_a + π]. x is well-seen
  by a chosen set S (with ≥ 3 covering members) iff every such "row" meets S. The proof is in
  ``docs/placement-search.md``. These rows are also the MILP's linearisation.
* **Merged samples.** Samples with the same coverage column and the same rows behave the same
  for every placement, so they become one sample whose weight is the sum.
* **Bitsets.** Each row is a bitmask over the k candidates (``uint64`` words), so "which
  candidate completes the hull" is an AND of words, not geometry.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
import scipy.sparse

from beaconnav._types import BoolArray, FloatArray, IntArray, UInt64Array
from beaconnav.deployment import CoverageClass
from beaconnav.errors import BeaconnavError
from beaconnav.placement.spacing import same_point_conflicts

#: Directions from a sample closer than this (radians) count as the same direction; a sample
#: exactly on the segment between two beacons (directions π apart) is inside their hull.
ANGLE_TOLERANCE_RAD = 1e-9
#: A candidate closer than this to a sample sits on it and lies in every half-plane through it.
SAME_POINT_TOLERANCE_M = 1e-9


class PlacementProblemLike(Protocol):
    """What search reads from ``beaconnav.placement.problem.PlacementProblem``."""

    @property
    def candidate_xy(self) -> FloatArray: ...
    @property
    def covers(self) -> BoolArray: ...
    @property
    def sample_xy(self) -> FloatArray: ...
    @property
    def sample_weight(self) -> FloatArray: ...
    @property
    def utility(self) -> FloatArray: ...
    @property
    def candidate_location(self) -> IntArray: ...

    def evaluate(self, chosen: Sequence[int]) -> float: ...


@dataclass(frozen=True)
class CompiledProblem:
    """The objective as arrays over merged samples (index j) and half-plane rows (index h)."""

    n_candidates: int
    n_words: int  # uint64 words per candidate bitmask
    covers: BoolArray  # (k, s') candidate i covers merged sample j
    covers_f: FloatArray  # same as float, for matrix products
    covers_csr: Any  # scipy.sparse CSR (k, s') float: sparse products avoid BLAS threading cost
    weight: FloatArray  # (s',) summed w(x)·ds of the merged samples
    utility: FloatArray  # (5,)
    location: IntArray  # (k,) mounting point id per candidate
    never_seen: BoolArray  # (s',) no placement can make this sample well-seen
    row_sample: IntArray  # (m,) merged sample of each half-plane row, sorted
    row_bits: UInt64Array  # (m, n_words) candidates in the row's half-plane
    row_bits_t: UInt64Array  # (n_words, m) the same, word-major
    row_members_t: BoolArray  # (k, m) candidate i lies in row h
    row_start: IntArray  # (s'+1,) rows of sample j are row_start[j]:row_start[j+1]
    cover_start: IntArray  # (s'+1,) covering candidates of j: cover_index[start:end]
    cover_index: IntArray  # (nnz,) candidate ids, grouped by merged sample
    n_original_samples: int
    #: (L, L) mounting points that may not both hold a beacon (:mod:`..spacing`); the
    #: diagonal alone is "one beacon per mounting point".
    conflict: BoolArray

    @property
    def n_samples(self) -> int:
        return int(self.weight.shape[0])

    @property
    def n_rows(self) -> int:
        return int(self.row_sample.shape[0])

    def utility_of(self, chosen: Sequence[int]) -> float:
        """The objective for one placement (same value as ``problem.evaluate``)."""
        return float(self.utilities_of(np.asarray([list(chosen)], dtype=np.int64))[0])

    def utilities_of(self, chosen_sets: IntArray) -> FloatArray:
        """The objective for a batch of placements, shape (b, n) -> (b,)."""
        counts = self.covers[chosen_sets].sum(axis=1)  # (b, s')
        row_counts = self.row_members_t[chosen_sets].sum(axis=1)  # (b, m)
        unsat = self.unsatisfied_per_sample(row_counts == 0)
        return self.class_utility(counts, unsat) @ self.weight

    def unsatisfied_per_sample(self, unsat_rows: BoolArray) -> BoolArray:
        """(…, m) unsatisfied rows -> (…, s') sample has an unsatisfied row or can't be seen."""
        csum = np.zeros((*unsat_rows.shape[:-1], unsat_rows.shape[-1] + 1), dtype=np.int64)
        np.cumsum(unsat_rows, axis=-1, out=csum[..., 1:])
        per_sample = csum[..., self.row_start[1:]] - csum[..., self.row_start[:-1]]
        result: BoolArray = (per_sample > 0) | self.never_seen
        return result

    def class_utility(self, counts: IntArray, unsatisfied: BoolArray) -> FloatArray:
        """Utility per sample from covering counts and "some half-plane is empty"."""
        cls = np.minimum(counts, CoverageClass.WELL_HEARD)
        cls = np.where(
            (cls == CoverageClass.WELL_HEARD) & ~unsatisfied, CoverageClass.WELL_SEEN, cls
        )
        result: FloatArray = self.utility[cls]
        return result

    def classes_of(self, chosen: Sequence[int]) -> IntArray:
        """Class per merged sample (0..4) for one placement."""
        idx = np.asarray(list(chosen), dtype=np.int64)
        counts = self.covers[idx].sum(axis=0)
        unsat = self.unsatisfied_per_sample(self.row_members_t[idx].sum(axis=0) == 0)
        cls = np.minimum(counts, CoverageClass.WELL_HEARD)
        result: IntArray = np.where(
            (cls == CoverageClass.WELL_HEARD) & ~unsat, CoverageClass.WELL_SEEN, cls
        )
        return result

    def is_monotone(self) -> bool:
        """Utility never drops when a sample gains coverage (0 ≤ u0 ≤ … ≤ well-seen)."""
        return bool(np.all(np.diff(self.utility) >= 0))


def bits_to_bool(bits: UInt64Array, n_candidates: int) -> BoolArray:
    """(…, W) uint64 little-endian bitmasks -> (…, k) bool."""
    as_bytes = np.ascontiguousarray(bits).view(np.uint8)
    unpacked = np.unpackbits(as_bytes, axis=-1, bitorder="little")
    result: BoolArray = unpacked[..., :n_candidates].astype(bool)
    return result


def bool_to_bits(mask: BoolArray, n_words: int) -> UInt64Array:
    """(…, k) bool -> (…, W) uint64 little-endian bitmasks."""
    k = mask.shape[-1]
    padded = np.zeros((*mask.shape[:-1], n_words * 64), dtype=bool)
    padded[..., :k] = mask
    packed = np.packbits(padded, axis=-1, bitorder="little")
    result: UInt64Array = np.ascontiguousarray(packed).view(np.uint64)
    return result


def validate_problem(problem: PlacementProblemLike) -> None:
    """Reject problems search cannot work on, with one clear sentence."""
    k = int(problem.candidate_xy.shape[0])
    if k == 0:
        raise BeaconnavError("the placement problem has zero candidate beacon poses")
    covers = np.asarray(problem.covers)
    if covers.ndim != 2 or covers.shape[0] != k:
        raise BeaconnavError(f"covers must be a (k={k}, s) matrix, got shape {covers.shape}")
    s = covers.shape[1]
    if problem.sample_xy.shape != (s, 2) or problem.sample_weight.shape != (s,):
        raise BeaconnavError("sample_xy and sample_weight do not match the covers matrix")
    for name, arr in (
        ("candidate_xy", problem.candidate_xy),
        ("sample_xy", problem.sample_xy),
        ("sample_weight", problem.sample_weight),
        ("utility", problem.utility),
    ):
        if not np.all(np.isfinite(np.asarray(arr, dtype=float))):
            raise BeaconnavError(f"the placement problem's {name} contains NaN or infinity")
    if np.asarray(problem.utility).shape != (5,):
        raise BeaconnavError("the utility table must have five entries (0, 1, 2, heard, seen)")


def compile_problem(
    problem: PlacementProblemLike,
    merge_samples: bool = True,
    conflict: BoolArray | None = None,
) -> CompiledProblem:
    """Build the merged-sample, half-plane-row form of ``problem`` (see module docstring).

    ``merge_samples=False`` keeps one compiled sample per path sample (for benchmarks).
    ``conflict`` (L, L): mounting points that may not both hold a beacon (``--min-spacing-m``;
    default: only the same point).
    """
    validate_problem(problem)
    location = np.asarray(problem.candidate_location, dtype=np.int64)
    if conflict is None:
        conflict = same_point_conflicts(location)
    conflict = np.asarray(conflict, dtype=bool)
    n_points = int(location.max()) + 1 if location.size else 0
    if conflict.shape != (n_points, n_points):
        raise BeaconnavError(
            f"the spacing conflict matrix is {conflict.shape}, not one row and column per "
            f"mounting point ({n_points})"
        )
    covers = np.asarray(problem.covers, dtype=bool)
    cand_xy = np.asarray(problem.candidate_xy, dtype=np.float64)
    sample_xy = np.asarray(problem.sample_xy, dtype=np.float64)
    weight = np.asarray(problem.sample_weight, dtype=np.float64)
    k, s = covers.shape
    n_words = max(1, math.ceil(k / 64))

    # Samples nobody covers contribute u0 for every placement; keep one merged sample for them
    # through the generic path (their rows are empty), which merging does automatically.
    cand_idx, samp_idx = np.nonzero(covers)  # every (a, j) with a covering j
    # Direction of each candidate seen from each sample, only where it covers.
    dx = cand_xy[:, 0][:, None] - sample_xy[:, 0][None, :]
    dy = cand_xy[:, 1][:, None] - sample_xy[:, 1][None, :]
    at_point = np.hypot(dx, dy) < SAME_POINT_TOLERANCE_M
    theta = np.arctan2(dy, dx)

    # Row for pair (a, j): candidates i covering j with (θ_i − θ_a) mod 2π in (tol, π + tol],
    # plus any candidate sitting on the sample. Pairs whose a sits on the sample give no row.
    keep = ~at_point[cand_idx, samp_idx]
    pa, pj = cand_idx[keep], samp_idx[keep]
    rows_bool = np.zeros((pa.shape[0], k), dtype=bool)
    chunk = 4096
    for lo in range(0, pa.shape[0], chunk):
        ca, cj = pa[lo : lo + chunk], pj[lo : lo + chunk]
        diff = np.mod(theta[:, cj].T - theta[ca, cj][:, None], 2.0 * math.pi)  # (c, k)
        in_arc = (diff > ANGLE_TOLERANCE_RAD) & (diff <= math.pi + ANGLE_TOLERANCE_RAD)
        # Directions within tolerance of θ_a just below 2π are the same direction as a.
        in_arc &= diff < 2.0 * math.pi - ANGLE_TOLERANCE_RAD
        rows_bool[lo : lo + chunk] = (in_arc | at_point[:, cj].T) & covers[:, cj].T
    row_bits_all = bool_to_bits(rows_bool, n_words)

    # Group rows per original sample, deduplicate, and drop rows that contain another row of
    # the same sample (a superset row is implied by its subset).
    order = np.argsort(pj, kind="stable")
    pj_sorted, bits_sorted = pj[order], row_bits_all[order]
    starts = np.searchsorted(pj_sorted, np.arange(s + 1))
    cover_bits = bool_to_bits(covers.T, n_words)  # (s, W)

    groups: dict[bytes, int] = {}
    merged_weight: list[float] = []
    merged_cover: list[BoolArray] = []
    merged_never: list[bool] = []
    merged_rows: list[UInt64Array] = []
    for j in range(s):
        rows = bits_sorted[starts[j] : starts[j + 1]]
        never = False
        if rows.shape[0]:
            rows = np.unique(rows, axis=0)
            if np.any(~rows.any(axis=1)):
                never = True  # an empty half-plane: covering beacons all on one side
                rows = rows[:0]
            elif rows.shape[0] > 1:
                rows = _minimal_rows(rows)
        key = cover_bits[j].tobytes() + (b"N" if never else b"Y") + rows.tobytes()
        if not merge_samples:
            key += j.to_bytes(8, "little")
        g = groups.get(key)
        if g is None:
            groups[key] = len(merged_weight)
            merged_weight.append(float(weight[j]))
            merged_cover.append(covers[:, j])
            merged_never.append(never)
            merged_rows.append(rows)
        else:
            merged_weight[g] += float(weight[j])

    n_merged = len(merged_weight)
    row_sample = np.concatenate(
        [np.full(r.shape[0], g, dtype=np.int64) for g, r in enumerate(merged_rows)]
        or [np.zeros(0, dtype=np.int64)]
    )
    row_bits = (
        np.concatenate(merged_rows, axis=0)
        if merged_rows
        else np.zeros((0, n_words), dtype=np.uint64)
    ).astype(np.uint64)
    row_start = np.searchsorted(row_sample, np.arange(n_merged + 1)).astype(np.int64)
    covers_m = np.stack(merged_cover, axis=1) if merged_cover else np.zeros((k, 0), dtype=bool)
    members = bits_to_bool(row_bits, k)  # (m, k)
    cov_sample, cov_cand = np.nonzero(covers_m.T)  # sorted by merged sample
    return CompiledProblem(
        n_candidates=k,
        n_words=n_words,
        covers=covers_m,
        covers_f=covers_m.astype(np.float64),
        covers_csr=scipy.sparse.csr_array(covers_m.astype(np.float64)),
        weight=np.asarray(merged_weight, dtype=np.float64),
        utility=np.asarray(problem.utility, dtype=np.float64),
        location=np.asarray(problem.candidate_location, dtype=np.int64),
        never_seen=np.asarray(merged_never, dtype=bool),
        row_sample=row_sample,
        row_bits=row_bits,
        row_bits_t=np.ascontiguousarray(row_bits.T),
        row_members_t=np.ascontiguousarray(members.T),
        row_start=row_start,
        cover_start=np.searchsorted(cov_sample, np.arange(n_merged + 1)).astype(np.int64),
        cover_index=cov_cand.astype(np.int64),
        n_original_samples=s,
        conflict=conflict,
    )


def _minimal_rows(rows: UInt64Array) -> UInt64Array:
    """Keep the rows that contain no other (distinct) row of the same sample."""
    # r_a ⊇ r_b  iff  r_b & ~r_a == 0 in every word.
    contains = np.all((rows[None, :, :] & ~rows[:, None, :]) == 0, axis=2)  # [a, b]: a ⊇ b
    np.fill_diagonal(contains, False)
    keep = ~contains.any(axis=1)
    result: UInt64Array = rows[keep]
    return result
