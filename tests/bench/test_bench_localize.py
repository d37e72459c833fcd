"""bench/bench_localize.py: where the accuracy rows' largest error is, and the largest once the
drawn start is forgotten."""

from __future__ import annotations

from beaconnav.sim import SimRangeNoise
from bench import bench_localize as bench


def test_the_accuracy_row_says_where_its_largest_error_is_and_the_largest_after_the_start() -> None:
    # World seed 101 starts 10.6 cm from the truth (a draw of the 5 cm prior): its first
    # estimate is its largest error, and from 1 s on the filter is within a few RMSE.
    row = bench.accuracy("clean", SimRangeNoise(sigma0_m=0.01), seeds=2, particles=2000)
    seed, t_s = row.worst_at
    assert seed in (100, 101)
    assert t_s < bench.SETTLED_S
    assert row.max_settled_m < row.max_error_m
    assert row.max_settled_m < 5.0 * row.rmse_m
