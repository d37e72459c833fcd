"""Incremental (delta) evaluation of single-beacon moves over a compiled problem.

The state keeps, for the current placement S, the covering count of every merged sample and
the number of chosen members of every half-plane row. From those, the value of *every* move
of one kind comes out of a handful of array operations:

* ``add_values``: the utility of S ∪ {a} for all k candidates a at once. Adding a raises the
  count of the samples a covers by one (a sparse-ish matrix product of per-sample gains), and
  makes a sample well-seen exactly when a lies in every row that S leaves empty, which is an
  AND of bitmasks over those rows.
* ``swap_values``: the utility of S − {r} + {a} for all n × k pairs (r, a): the n states
  S − {r} are a batch for ``add_values``.

Moves that would put two beacons at one mounting point come back as ``-inf``.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from beaconnav._types import BoolArray, FloatArray, IntArray
from beaconnav.placement.search.compiled import CompiledProblem
from beaconnav.placement.spacing import blocked_poses

ALL_ONES = np.uint64(0xFFFFFFFFFFFFFFFF)


def _ranges(start: IntArray, length: IntArray) -> IntArray:
    """Concatenation of arange(start[i], start[i] + length[i]) over i."""
    offsets = np.cumsum(length) - length
    result: IntArray = (
        np.arange(int(length.sum())) - np.repeat(offsets, length) + np.repeat(start, length)
    )
    return result


def closing_gains(
    cp: CompiledProblem,
    row_counts: IntArray,
    state_idx: IntArray,
    j_idx: IntArray,
    weight: FloatArray,
    out_idx: IntArray,
    n_out: int,
) -> FloatArray:
    """Σ over pairs p of weight[p] · [a closes sample j_idx[p]'s hull in state state_idx[p]].

    A candidate closes the hull of j in a state iff it lies in every row of j that the state
    leaves empty: an AND of those rows' bitmasks. Only the candidates covering j can be in its
    rows, so only their bits are tested. Returns (n_out, k), pair p added to row out_idx[p].
    """
    k = cp.n_candidates
    result = np.zeros(n_out * k)
    if j_idx.size == 0:
        return result.reshape(n_out, k)
    lo = cp.row_start[j_idx]
    lengths = cp.row_start[j_idx + 1] - lo
    pair_of_row = np.repeat(np.arange(j_idx.size), lengths)
    row_idx = _ranges(lo, lengths)
    empty = row_counts[state_idx[pair_of_row], row_idx] == 0
    pair_start = np.cumsum(lengths) - lengths
    n_words = cp.n_words
    closing = np.empty((j_idx.size, n_words), dtype=np.uint64)
    for w in range(n_words):  # 1-D reduceat per word is much faster than 2-D
        word_bits = np.where(empty, cp.row_bits_t[w, row_idx], ALL_ONES)
        closing[:, w] = np.bitwise_and.reduceat(word_bits, pair_start)
    c_lo = cp.cover_start[j_idx]
    c_len = cp.cover_start[j_idx + 1] - c_lo
    pair_of_c = np.repeat(np.arange(j_idx.size), c_len)
    cand = cp.cover_index[_ranges(c_lo, c_len)]
    word = closing.ravel()[pair_of_c * n_words + (cand >> 6)]
    hit = ((word >> (cand & 63).astype(np.uint64)) & np.uint64(1)).astype(bool)
    hit_pairs = pair_of_c[hit]
    result += np.bincount(
        out_idx[hit_pairs] * k + cand[hit], weights=weight[hit_pairs], minlength=n_out * k
    )
    return result.reshape(n_out, k)


def _levels(
    cp: CompiledProblem, counts: IntArray, row_counts: IntArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Per state and sample: (utility now, gain if a covering pose is added but leaves the
    hull open, extra gain if it also closes the hull), the last two weighted."""
    unsat = cp.unsatisfied_per_sample(row_counts == 0)  # includes never-seen samples
    u_base = cp.class_utility(counts, unsat)
    raised = counts + 1
    u_plain = cp.class_utility(raised, unsat)
    u_closed = cp.class_utility(raised, np.broadcast_to(cp.never_seen, raised.shape))
    return u_base, (u_plain - u_base) * cp.weight, (u_closed - u_plain) * cp.weight


def add_values(
    cp: CompiledProblem, counts: IntArray, row_counts: IntArray
) -> tuple[FloatArray, FloatArray]:
    """For a batch of b base states, (value of base, value of base ∪ {a} for every a).

    ``counts`` is (b, s') covering counts, ``row_counts`` (b, m) chosen members per row.
    Returns ((b,), (b, k)); the caller masks candidates that are not allowed.
    """
    u_base, gain, bonus = _levels(cp, counts, row_counts)
    base_value = u_base @ cp.weight
    values = base_value[:, None] + np.asarray(cp.covers_csr @ gain.T).T
    b_idx, j_idx = np.nonzero(bonus)
    values += closing_gains(
        cp, row_counts, b_idx, j_idx, bonus[b_idx, j_idx], b_idx, counts.shape[0]
    )
    return base_value, values


def swap_values(
    cp: CompiledProblem,
    chosen: IntArray,
    counts: IntArray,
    row_counts: IntArray,
) -> FloatArray:
    """Value of S − {chosen[r]} + {a} for all r, a (unmasked), shape (n, k).

    The n states S − {r} differ from S only at the samples r covers, so the hull-closing
    term is computed once for S and corrected per r on those samples alone.
    """
    n = chosen.size
    removed_covers = cp.covers[chosen]  # (n, s'): r covers j
    counts_b = counts[None, :] - removed_covers
    rows_b = row_counts[None, :] - cp.row_members_t[chosen]
    u_base, gain, bonus = _levels(cp, counts_b, rows_b)
    values: FloatArray = (u_base @ cp.weight)[:, None] + np.asarray(cp.covers_csr @ gain.T).T
    _, _, bonus_s = _levels(cp, counts[None, :], row_counts[None, :])
    bonus_s = bonus_s[0]
    j_s = np.flatnonzero(bonus_s)
    zeros = np.zeros(j_s.size, dtype=np.int64)
    shared = closing_gains(cp, row_counts[None, :], zeros, j_s, bonus_s[j_s], zeros, 1)
    values += shared
    # Undo S's term and add S − {r}'s on the samples r covers.
    b_old, j_old = np.nonzero(removed_covers & (bonus_s != 0)[None, :])
    values -= closing_gains(
        cp, row_counts[None, :], np.zeros_like(b_old), j_old, bonus_s[j_old], b_old, n
    )
    b_new, j_new = np.nonzero(removed_covers & (bonus != 0))
    values += closing_gains(cp, rows_b, b_new, j_new, bonus[b_new, j_new], b_new, n)
    return values


class SwapState:
    """A placement with incremental counts; evaluates and applies single-beacon moves."""

    def __init__(self, cp: CompiledProblem, chosen: Sequence[int]) -> None:
        self.cp = cp
        self.chosen: list[int] = [int(c) for c in chosen]
        idx = np.asarray(self.chosen, dtype=np.int64)
        self.counts: IntArray = cp.covers[idx].sum(axis=0).astype(np.int64)
        self.row_counts: IntArray = cp.row_members_t[idx].sum(axis=0).astype(np.int64)
        self.evaluations = 0

    @property
    def value(self) -> float:
        unsat = self.cp.unsatisfied_per_sample(self.row_counts == 0)
        return float(self.cp.class_utility(self.counts, unsat) @ self.cp.weight)

    def _blocked_by(self, members: Sequence[int]) -> BoolArray:
        """Candidates already chosen or at a mounting point one of ``members`` uses or is
        too close to (``cp.conflict``)."""
        cp = self.cp
        blocked = blocked_poses(cp.location, cp.conflict, list(members))
        blocked[self.chosen] = True
        return blocked

    def add_values(self) -> FloatArray:
        """Value of S ∪ {a} for every candidate a (-inf where not allowed)."""
        _, values = add_values(self.cp, self.counts[None, :], self.row_counts[None, :])
        out: FloatArray = values[0]
        blocked = self._blocked_by(self.chosen)
        out[blocked] = -np.inf
        self.evaluations += int((~blocked).sum())
        return out

    def swap_values(self) -> FloatArray:
        """Value of S − {chosen[r]} + {a}, shape (n, k) (-inf where not allowed)."""
        cp = self.cp
        idx = np.asarray(self.chosen, dtype=np.int64)
        values = swap_values(cp, idx, self.counts, self.row_counts)
        # near[r, a]: a's mounting point conflicts with chosen[r]'s; a may replace r only if
        # it conflicts with none of the others.
        near = cp.conflict[cp.location[idx]][:, cp.location]  # (n, k)
        others = near.sum(axis=0)[None, :] - near
        blocked = others > 0
        blocked[:, idx] = True
        values[blocked] = -np.inf
        self.evaluations += int((~blocked).sum())
        return values

    def add(self, a: int) -> None:
        self.chosen.append(int(a))
        self.counts += self.cp.covers[a]
        self.row_counts += self.cp.row_members_t[a]

    def remove_at(self, r: int) -> int:
        a = self.chosen.pop(r)
        self.counts -= self.cp.covers[a]
        self.row_counts -= self.cp.row_members_t[a]
        return a

    def swap(self, r: int, a: int) -> None:
        old = self.chosen[r]
        self.chosen[r] = int(a)
        self.counts += self.cp.covers[a].astype(np.int64) - self.cp.covers[old]
        self.row_counts += self.cp.row_members_t[a].astype(np.int64) - self.cp.row_members_t[old]
