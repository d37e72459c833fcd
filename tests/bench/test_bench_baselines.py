"""bench/bench_baselines.py: the posterior Cramer-Rao bound printed beside the methods
(:func:`attainability`) and the range fit that gives the real runs' noise (:func:`range_fit`)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from beaconnav.localize.score import parse_truth, read_json_lines, run_bound
from beaconnav.sim import SimConfig, SimRangeNoise, World, simulate
from bench import bench_baselines as bench


def test_the_bound_is_the_one_beaconnav_score_computes_from_the_simulated_truth(
    tmp_path: Path,
) -> None:
    # Same world as simulated("clean", 0, ...), its truth written and read back as `score`
    # does: the bound from the ranges the methods get must be the bound from the truth's own
    # pings and recorded noise, the start known exactly.
    data = bench.simulated("clean", 0, tmp_path)
    run = simulate(
        bench.room(),
        World.through([(1.0, 1.0), *bench.LOOP * 3]),
        SimConfig(seed=0, odometry=bench.SIM_ODOMETRY, ranges=SimRangeNoise(sigma0_m=0.01)),
    )
    path = tmp_path / "truth.jsonl"
    path.write_text(run.truth_text())
    truth = parse_truth(read_json_lines(path, "truth", ("t", "x", "y", "theta_deg")))
    recorded = run_bound(truth, bench.room(), prior_sigma=(0.0, 0.0, 0.0))
    ours = bench.attainability(data, draws=0)
    assert ours is not None
    heard = recorded.bound_m[np.isin(recorded.times_s, ours.times_s)]
    assert len(ours.times_s) == recorded.informing_pings == len(heard)
    np.testing.assert_allclose(ours.bound_m, heard, rtol=2e-3, atol=1e-6)


def test_a_range_gap_puts_the_bound_s_peak_at_the_gap_s_end(tmp_path: Path) -> None:
    # 40-70 s without ranges: the bound grows as dead reckoning's until the first range back,
    # several times its RMS over the run (no efficient estimator has max < 3x RMSE there),
    # while without the gap it stays within a small factor of its RMS.
    gap = bench.attainability(bench.simulated("30 s gap in the ranges", 0, tmp_path), draws=8)
    clean = bench.attainability(bench.simulated("clean", 0, tmp_path), draws=8)
    assert gap is not None and clean is not None
    peak_t = float(gap.times_s[int(np.argmax(gap.bound_m))])
    assert 70.0 <= peak_t < 70.5
    assert gap.peak_m / gap.rms_m > 3.0
    assert clean.peak_m / clean.rms_m < 2.0
    assert np.all(gap.efficient_max_m >= gap.efficient_rmse_m)
    assert np.all(np.isin(gap.times_s, clean.times_s))
    assert not np.any((gap.times_s > 40.0) & (gap.times_s < 70.0))
    # Fed the run's own noise, the efficient estimator's largest error is at the gap's end too.
    assert gap.realised_squared_m2 is not None
    assert 70.0 <= float(gap.times_s[int(np.argmax(gap.realised_squared_m2))]) < 70.5


def test_the_efficient_estimator_fed_the_clean_world_s_own_noise_is_as_far_off_as_the_bound(
    tmp_path: Path,
) -> None:
    # The simulated data are the bound model's own draws: one run's RMSE of the estimator fed
    # them is the bound's RMS to within one run's spread (0.65-1.40 is an efficient
    # estimator's 5-95 % on the demo world); a frame or sign wrong in the odometry or range
    # errors read off the data would be many times that.
    clean = bench.attainability(bench.simulated("clean", 0, tmp_path), draws=0)
    assert clean is not None and clean.realised_squared_m2 is not None
    own_rmse_m = math.sqrt(float(clean.realised_squared_m2.mean()))
    assert 0.8 < own_rmse_m / clean.rms_m < 1.25


def test_attainability_line_pools_runs_as_the_method_rows_are() -> None:
    def run(bound_m: list[float], rmse: list[float], worst: list[float]) -> bench.Attainability:
        return bench.Attainability(
            np.arange(len(bound_m), dtype=np.float64),
            np.array(bound_m),
            np.array(rmse),
            np.array(worst),
            "",
        )

    # RMS of [3, 4] and [0, 5]: sqrt(12.5) and sqrt(12.5) -> pooled 3.54 mm; peak 5 mm.
    first = run([0.003, 0.004], [0.002, 0.004], [0.006, 0.008])
    second = run([0.0, 0.005], [0.002, 0.002], [0.004, 0.010])
    line = bench.attainability_line([first, second])
    assert "bound: RMS 3.5 mm" in line
    assert f"peak / RMS {0.005 / math.sqrt(12.5e-6):.1f}" in line
    # Draw 0: max 6 mm over RMSE 2 mm = 3.0; draw 1: 10 mm over sqrt(10) mm = 3.16 (the 95th
    # percentile between them 3.15).
    assert "max / RMSE 3.1 (3.0-3.2, 5-95 % of 2 draws)" in line
    assert "own noise" not in line
    # With the runs' own noise, pooled as the rows are: mean squared 4 and 1 mm^2 per run,
    # RMSE sqrt(2.5) = 1.6 mm; the largest error over both sqrt(8) = 2.8 mm.
    first_own = bench.Attainability(
        first.times_s,
        first.bound_m,
        first.efficient_rmse_m,
        first.efficient_max_m,
        "",
        np.array([0.0, 8e-6]),
    )
    second_own = bench.Attainability(
        second.times_s,
        second.bound_m,
        second.efficient_rmse_m,
        second.efficient_max_m,
        "",
        np.array([1e-6, 1e-6]),
    )
    line = bench.attainability_line([first_own, second_own])
    assert line.endswith("; on this data's own noise RMSE 1.6 mm, max 2.8 mm, max / RMSE 1.8")
    # Not every run has it: not printed.
    assert "own noise" not in bench.attainability_line([first_own, second])


def test_range_fit_recovers_a_scale_an_offset_and_the_spread() -> None:
    rng = np.random.default_rng(3)
    t = np.linspace(0.0, 100.0, 4001)
    truth = np.column_stack((t, 20.0 * np.cos(t / 15.0), 12.0 * np.sin(t / 10.0), 0.0 * t))
    deployment = bench.room()
    ids = np.array([b.id for b in deployment.beacons])[rng.integers(0, 8, 3000)]
    when = rng.uniform(-5.0, 105.0, 3000)
    where = {b.id: (b.x, b.y) for b in deployment.beacons}
    x = np.interp(when, t, truth[:, 1])
    y = np.interp(when, t, truth[:, 2])
    distance = np.hypot(x - [where[i][0] for i in ids], y - [where[i][1] for i in ids])
    ranges = 1.07 * distance + 0.03 + 0.5 * rng.standard_normal(3000)
    # Ranges outside the truth's span are left out, whatever they say.
    ranges[(when < 0.0) | (when > 100.0)] = 1e6
    scale, offset_m, spread_m = bench.range_fit(truth, deployment, when, ids, ranges)
    assert scale == pytest.approx(1.07, abs=0.005)
    assert offset_m == pytest.approx(0.03, abs=0.06)
    assert spread_m == pytest.approx(0.5, rel=0.05)


def test_the_goals_line_says_of_each_goal_whether_it_is_met_and_how_the_max_compares() -> None:
    def run(rmse: list[float], worst: list[float]) -> bench.Attainability:
        zeros = np.zeros(len(rmse))
        return bench.Attainability(zeros, zeros, np.array(rmse), np.array(worst), "")

    # An efficient estimator's max / RMSE over these 3 draws: 2.5, 3.0, 3.5 (5-95 %: 2.55-3.45,
    # printed 2.5-3.5).
    efficient = [run([0.002, 0.002, 0.002], [0.005, 0.006, 0.007])]
    # RMSE 1.0x iSAM2 (met), max 3.2 RMSE: not met, but within what the efficient one has.
    line = bench.goals_line(0.004, 0.0128, 0.004, efficient)
    assert line.startswith("RMSE / iSAM2 1.00 (goal <= 1.1: met); max / RMSE 3.2 (goal < 3: not")
    assert "; within the 2.5-3.5 (5-95 %) of an efficient estimator" in line
    # 1.2x iSAM2 (not met) and max 5 RMSE: worse than an efficient estimator.
    line = bench.goals_line(0.0048, 0.024, 0.004, efficient)
    assert "RMSE / iSAM2 1.20 (goal <= 1.1: not met)" in line
    assert "max / RMSE 5.0 (goal < 3: not met; above the 2.5-3.5" in line
    # max 2.0 RMSE: the goal met, below the efficient range; no bound: no comparison.
    assert "(goal < 3: met; below the" in bench.goals_line(0.004, 0.008, 0.004, efficient)
    assert bench.goals_line(0.004, 0.008, 0.004, None).endswith("(goal < 3: met)")
    # Fed the data's own noise the efficient estimator's largest error was 6.4 mm: a filter's
    # 12.8 mm is twice it.
    zeros = np.zeros(2)
    own = bench.Attainability(
        zeros, zeros, np.array([0.002]), np.array([0.005]), "", np.array([0.0064**2, 1e-6])
    )
    line = bench.goals_line(0.004, 0.0128, 0.004, [own])
    assert line.endswith("; max 2.00x the efficient estimator's on this data)")


@pytest.mark.parametrize("kind", ["clean", "30 s gap in the ranges"])
def test_the_filter_s_largest_error_is_the_one_the_data_s_own_noise_forces(
    kind: str, tmp_path: Path
) -> None:
    # "Never diverging", as a run can show it: the uncalibrated filter's largest error is no
    # more than a little above the largest error of the efficient estimator fed the same
    # run's odometry and ranges (measured: 13.05 / 12.90 mm at the same update on the clean
    # world, 98.3 / 97.3 mm at the gap's end), not a multiple of its RMSE, which across a gap
    # no estimator can keep below 3.
    data = bench.simulated(kind, 0, tmp_path)
    times, poses, _note = bench._filter(data, False, 0)
    _rmse_m, worst_m = bench._errors(data, times, poses)
    own = bench.attainability(data, draws=0)
    assert own is not None and own.realised_squared_m2 is not None
    own_worst_m = math.sqrt(float(own.realised_squared_m2.max()))
    assert worst_m < 1.2 * own_worst_m
