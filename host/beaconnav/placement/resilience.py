"""The noise-resilience term of ``place``'s route objective (Dulman et al., MELT'08).

A route sample is **at flip risk** when a range-only fix there is not safely unique: fewer than
3 chosen beacons hear it, or the noise resilience of the beacons that do
(:func:`beaconnav.geometry.anchors.point_resilience`: the worst mirror line of two of them
against the best third) is below ``sigmas`` times the range noise sigma0 + k r at the
sample's mean distance to them (the sheet's flip-risk zones, :mod:`.layers`, use the same
rule). There noise of that size can flip the fix to its mirror image, a jump the covariance
recursion of :mod:`.route_model` does not see (it assumes the filter tracks).

The term is the share of the route at risk, weighted by ``w(x) ds`` (0 = none, 1 = all).
``place --flip-weight-m W`` adds ``W`` times it to the predicted worst error: a placement
whose whole route is at risk pays ``W`` metres.

:class:`FlipRisk` evaluates it for a placement and, incrementally, for every single swap of
a placement (a swap changes only the samples the two beacons hear; each (sample, anchor set)
is decided once and cached, and the new sets of a whole swap scan are evaluated together,
grouped by anchor set so that each group is one vectorised resilience call).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from beaconnav._types import BoolArray, FloatArray, IntArray
from beaconnav.placement.layers import resilience_of

#: Range noise this many sigmas can flip a fix (the sheet's flip-risk zones use the same).
FLIP_SIGMAS = 3.0


class FlipRisk:
    """The flip-risk share of the route for placements of candidate poses."""

    def __init__(
        self,
        covers: BoolArray,
        candidate_xy: FloatArray,
        sample_xy: FloatArray,
        weight: FloatArray,
        sigma0_m: float,
        sigma_per_m: float,
        sigmas: float = FLIP_SIGMAS,
    ) -> None:
        self.covers = np.asarray(covers, dtype=bool)  # (k, s)
        self.candidate_xy = np.asarray(candidate_xy, dtype=np.float64).reshape(-1, 2)
        self.sample_xy = np.asarray(sample_xy, dtype=np.float64).reshape(-1, 2)
        w = np.asarray(weight, dtype=np.float64).reshape(-1)
        total = float(w.sum())
        self.weight = w / total if total > 0 else np.zeros_like(w)
        self.sigma0_m = float(sigma0_m)
        self.sigma_per_m = float(sigma_per_m)
        self.sigmas = float(sigmas)
        self._cache: dict[tuple[int, tuple[int, ...]], bool] = {}
        self.evaluations = 0

    def _decide(self, wanted: set[tuple[int, tuple[int, ...]]]) -> None:
        """Fill the cache for (sample, anchor set) pairs, one resilience call per set."""
        by_set: dict[tuple[int, ...], list[int]] = {}
        for sample, anchors in wanted:
            if (sample, anchors) in self._cache:
                continue
            if len(anchors) < 3:
                self._cache[(sample, anchors)] = True
                continue
            by_set.setdefault(anchors, []).append(sample)
        for anchors, samples in by_set.items():
            index = np.asarray(samples, dtype=np.int64)
            points = self.sample_xy[index]
            anchor_xy = self.candidate_xy[np.asarray(anchors, dtype=np.int64)]
            distance = np.hypot(*(points[:, None, :] - anchor_xy[None, :, :]).transpose(2, 0, 1))
            threshold = self.sigmas * (self.sigma0_m + self.sigma_per_m * distance.mean(axis=1))
            risk = resilience_of(points, anchor_xy) < threshold
            self.evaluations += len(samples)
            for sample, at_risk in zip(samples, risk.tolist(), strict=True):
                self._cache[(sample, anchors)] = bool(at_risk)

    def _heard_sets(self, chosen: Sequence[int], samples: IntArray) -> list[tuple[int, ...]]:
        if not len(chosen):
            return [()] * len(samples)
        ordered = np.asarray(sorted(int(c) for c in chosen), dtype=np.int64)
        heard = self.covers[np.ix_(ordered, samples)]  # (n, len(samples))
        return [tuple(ordered[heard[:, i]].tolist()) for i in range(len(samples))]

    def risk(self, chosen: Sequence[int]) -> BoolArray:
        """(s,) which samples are at flip risk with the beacons ``chosen``."""
        samples = np.arange(self.sample_xy.shape[0])
        sets = self._heard_sets(chosen, samples)
        wanted = {(int(j), anchors) for j, anchors in zip(samples, sets, strict=True)}
        self._decide(wanted)
        return np.array(
            [self._cache[(int(j), anchors)] for j, anchors in zip(samples, sets, strict=True)],
            dtype=bool,
        )

    def share(self, chosen: Sequence[int]) -> float:
        """The weighted share of the route at flip risk (0..1)."""
        return float(np.sum(self.weight[self.risk(chosen)]))

    def swap_shares(self, chosen: Sequence[int], r_idx: IntArray, a_idx: IntArray) -> FloatArray:
        """The share for each move: ``chosen[r_idx[i]]`` replaced by candidate ``a_idx[i]``."""
        base = [int(c) for c in chosen]
        base_risk = self.risk(base)
        base_share = float(np.sum(self.weight[base_risk]))
        moves: list[tuple[IntArray, list[tuple[int, ...]]]] = []
        wanted: set[tuple[int, tuple[int, ...]]] = set()
        for r, a in zip(np.asarray(r_idx).tolist(), np.asarray(a_idx).tolist(), strict=True):
            removed = base[int(r)]
            affected = np.flatnonzero(self.covers[removed] | self.covers[int(a)])
            placement = [*base[: int(r)], int(a), *base[int(r) + 1 :]]
            sets = self._heard_sets(placement, affected)
            moves.append((affected, sets))
            wanted.update(zip(affected.tolist(), sets, strict=True))
        self._decide(wanted)
        shares = np.empty(len(moves))
        for i, (affected, sets) in enumerate(moves):
            new_risk = np.array(
                [
                    self._cache[(j, anchors)]
                    for j, anchors in zip(affected.tolist(), sets, strict=True)
                ],
                dtype=bool,
            )
            w = self.weight[affected]
            shares[i] = (
                base_share - float(np.sum(w[base_risk[affected]])) + float(np.sum(w[new_risk]))
            )
        return shares


__all__ = ["FLIP_SIGMAS", "FlipRisk"]
