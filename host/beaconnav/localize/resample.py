"""Resampling: systematic (default), stratified and residual, all O(n) and vectorised.

Each takes normalised weights and returns the indices of the particles to keep (any output
count, so KLD-sampling can ask for fewer or more). The cumulative sum is forced to end at
exactly 1 and indices are clipped: floating-point round-off can never index past the end.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from beaconnav._types import FloatArray, IndexArray
from beaconnav.localize import kernels


def normalise_log_weights(log_weights: FloatArray) -> FloatArray:
    """exp(log_w - max), normalised: never all zero, never overflowing."""
    finite = np.where(np.isfinite(log_weights), log_weights, -np.inf)
    peak = np.max(finite)
    if not np.isfinite(peak):
        return np.full(len(log_weights), 1.0 / len(log_weights))
    weights = np.exp(finite - peak)
    normalised: FloatArray = weights / weights.sum()
    return normalised


def effective_sample_size(weights: FloatArray) -> float:
    return float(1.0 / np.einsum("i,i", weights, weights))


def _cumulative(weights: FloatArray) -> FloatArray:
    cumulative = np.cumsum(weights)
    cumulative /= cumulative[-1]
    cumulative[-1] = 1.0
    return cumulative


def _pick(weights: FloatArray, positions: FloatArray) -> IndexArray:
    indices = np.searchsorted(_cumulative(weights), positions, side="right")
    clipped: IndexArray = np.minimum(indices, len(weights) - 1).astype(np.intp)
    return clipped


def systematic(weights: FloatArray, count: int, rng: np.random.Generator) -> IndexArray:
    """Positions (u + j) / count; particle i gets the positions in [c_{i-1}, c_i).

    Counted, not searched: the number of positions below c_i is ceil(c_i * count - u)
    (clipped to [0, count]), so the copies per particle sum to exactly ``count``.
    """
    offset = rng.random()
    indices: IndexArray = np.empty(count, dtype=np.intp)
    kernels.systematic_indices(weights, offset, indices)
    return indices


def stratified(weights: FloatArray, count: int, rng: np.random.Generator) -> IndexArray:
    positions = (rng.random(count) + np.arange(count)) / count
    return _pick(weights, positions)


def residual(weights: FloatArray, count: int, rng: np.random.Generator) -> IndexArray:
    """floor(count * w) copies of each particle, the rest drawn systematically from the rest."""
    scaled = weights * count
    copies = np.floor(scaled).astype(np.intp)
    deterministic = np.repeat(np.arange(len(weights), dtype=np.intp), copies)
    remaining = count - len(deterministic)
    if remaining <= 0:
        return deterministic[:count]
    leftover = scaled - copies
    total = leftover.sum()
    if total <= 0.0:
        leftover = np.full(len(weights), 1.0)
    rest = systematic(leftover / leftover.sum(), remaining, rng)
    return np.concatenate((deterministic, rest))


Resampler = Callable[[FloatArray, int, np.random.Generator], IndexArray]

RESAMPLERS: dict[str, Resampler] = {
    "systematic": systematic,
    "stratified": stratified,
    "residual": residual,
}
