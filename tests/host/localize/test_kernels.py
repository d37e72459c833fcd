"""The filter's compiled loops give what the numpy expressions they stand for give."""

from __future__ import annotations

import math

import numpy as np
import pytest
from localize_helpers import ring_deployment

from beaconnav.geometry import wrap_angle
from beaconnav.localize import kernels
from beaconnav.localize.coverage import BeaconTable, Visibility
from beaconnav.localize.maps import BoxMap
from beaconnav.localize.motion import OdometryNoise, decompose, sample_motion, standard_normal32
from beaconnav.localize.motion import variances as motion_variances
from beaconnav.localize.sensor import RangeLikelihoodTable, RangeNoise

N = 5_000


def _rng() -> np.random.Generator:
    return np.random.default_rng(11)


def _headings(centre_rad: float, spread_rad: float) -> np.ndarray:
    """Headings round ``centre_rad``, wrapped (a set round pi straddles the cut)."""
    return wrap_angle(centre_rad + _rng().uniform(-spread_rad, spread_rad, N))


# ------------------------------------------------------------------------------ ranges
def test_that_a_range_lookup_adds_each_particles_table_row_of_its_residual() -> None:
    rng = _rng()
    x32 = rng.normal(2.0, 0.3, N).astype(np.float32)
    y32 = rng.normal(1.0, 0.3, N).astype(np.float32)
    table = np.log(np.linspace(0.01, 1.0, 700))
    low_m, inv_step, measured_m, height_sq = -0.1, 3200.0, 2.05, 0.25
    log_w = rng.normal(0.0, 1.0, N)
    before = log_w.copy()
    rows = np.empty(N, dtype=np.int32)
    kernels.add_range_rows(
        x32, y32, 0.5, -0.2, height_sq, measured_m, low_m, inv_step, table, log_w, rows
    )
    # The definition: nearest step of the residual, clamped to the table's ends.
    predicted = np.sqrt((x32 - 0.5) ** 2 + (y32 + 0.2) ** 2 + height_sq)
    expected = np.clip(np.floor((measured_m - predicted - low_m) * inv_step + 0.5), 0, 699)
    # float32 rounding (and fused multiply-adds) may move a residual on a step's edge.
    assert np.abs(rows - expected).max() <= 1
    assert np.mean(rows == expected) > 0.99
    assert 0 < np.mean(rows == 0) < 1 and 0 < np.mean(rows == 699) < 1  # both ends reached
    np.testing.assert_allclose(log_w - before, table[rows], rtol=0, atol=1e-12)


def test_that_a_lookup_by_predicted_ranges_finds_the_rows_the_fused_one_does() -> None:
    rng = _rng()
    x32 = rng.normal(2.0, 0.05, N).astype(np.float32)
    y32 = np.zeros(N, dtype=np.float32)
    likelihood = RangeLikelihoodTable(RangeNoise(0.01, 0.0))
    log_w = np.zeros(N)
    share = likelihood.add_lookup(log_w, 2.0, (x32, y32), (0.0, 0.0), 0.0)
    looked_up, by_prediction = likelihood.lookup(2.0, np.abs(x32))
    assert share is not None and by_prediction is not None
    assert np.abs(share.rows - by_prediction.rows).max() <= 1
    assert np.mean(share.rows == by_prediction.rows) > 0.99
    np.testing.assert_allclose(log_w, looked_up, atol=0.1)


def test_that_a_range_beyond_the_sensors_reach_adds_the_same_small_density_everywhere() -> None:
    likelihood = RangeLikelihoodTable(RangeNoise())
    log_w = np.zeros(10)
    xy32 = (np.zeros(10, dtype=np.float32), np.zeros(10, dtype=np.float32))
    assert likelihood.add_lookup(log_w, 1e6, xy32, (0.0, 0.0), 0.0) is None
    assert np.all(log_w == math.log(1e-12))


def test_that_the_core_share_is_the_weighted_mean_of_its_table_at_the_rows() -> None:
    rng = _rng()
    rows = rng.integers(0, 50, N).astype(np.int32)
    share = rng.random(50).astype(np.float32)
    weights = rng.random(N).astype(np.float32)
    expected = float(np.dot(weights.astype(np.float64), share[rows].astype(np.float64)))
    assert kernels.weighted_share(weights, rows, share) == pytest.approx(expected, rel=1e-6)


# ------------------------------------------------------------------------------ weights
def test_that_normalising_shifts_the_log_weights_by_their_peak_and_sums_to_one() -> None:
    log_w = _rng().normal(-40.0, 5.0, N)
    original = log_w.copy()
    weights = np.empty(N)
    peak, total = kernels.normalise(log_w, weights)
    assert peak == original.max()
    np.testing.assert_array_equal(log_w, original - peak)
    expected = np.exp(original - peak)
    assert total == pytest.approx(expected.sum(), rel=1e-6)
    np.testing.assert_allclose(weights, expected / expected.sum(), rtol=1e-6, atol=1e-12)


def test_that_the_weighted_moments_are_numpys_with_heading_deviations_wrapped() -> None:
    rng = _rng()
    weights = rng.random(N)
    weights /= weights.sum()
    x, y = rng.normal(3.0, 0.2, N), rng.normal(-1.0, 0.1, N)
    theta = _headings(math.pi, 0.3)  # across the cut at +-pi
    mean_theta = -math.pi + 0.01
    mean_x, mean_y, covariance, sum_w2 = kernels.weighted_moments(weights, x, y, theta, mean_theta)
    assert mean_x == pytest.approx(float(weights @ x), rel=1e-12)
    assert mean_y == pytest.approx(float(weights @ y), rel=1e-12)
    deviations = np.vstack((x - mean_x, y - mean_y, wrap_angle(theta - mean_theta)))
    np.testing.assert_allclose(covariance, (deviations * weights) @ deviations.T, rtol=1e-9)
    assert sum_w2 == pytest.approx(float(weights @ weights), rel=1e-12)


# ------------------------------------------------------------------------------ angles
@pytest.mark.parametrize("centre_rad", [0.3, math.pi, -math.pi + 0.1, 2.0])
def test_that_sines_and_cosines_near_the_first_angle_are_numpys(centre_rad: float) -> None:
    angles = _headings(centre_rad, kernels.NEAR_RAD / 2)
    sines, cosines = np.empty(N), np.empty(N)
    assert kernels.sin_cos_near(angles, sines, cosines)
    np.testing.assert_allclose(sines, np.sin(angles), rtol=0, atol=1e-14)
    np.testing.assert_allclose(cosines, np.cos(angles), rtol=0, atol=1e-14)


def test_that_angles_too_far_apart_are_refused_and_nothing_written() -> None:
    angles = np.array([0.0, 0.1, kernels.NEAR_RAD + 0.01])
    sines, cosines = np.full(3, 7.0), np.full(3, 7.0)
    assert not kernels.sin_cos_near(angles, sines, cosines)
    assert np.all(sines == 7.0) and np.all(cosines == 7.0)
    assert not kernels.circular_mean_near(np.full(3, 1 / 3), angles)[0]
    # More than 3 pi apart: no single turn brings them near, so refused too (not wrong).
    assert not kernels.sin_cos_near(np.array([0.0, 4 * math.pi]), sines[:2], cosines[:2])


@pytest.mark.parametrize("centre_rad", [0.3, math.pi, -math.pi + 0.1])
def test_that_the_circular_mean_near_the_first_angle_is_the_atan2_of_weighted_sums(
    centre_rad: float,
) -> None:
    angles = _headings(centre_rad, kernels.NEAR_RAD / 2)
    weights = _rng().random(N)
    weights /= weights.sum()
    near, mean = kernels.circular_mean_near(weights, angles)
    assert near
    expected = math.atan2(float(weights @ np.sin(angles)), float(weights @ np.cos(angles)))
    assert float(wrap_angle(mean - expected)) == pytest.approx(0.0, abs=1e-12)
    assert -math.pi <= mean < math.pi


# ------------------------------------------------------------------------------ motion
def _reference_motion(
    state: np.ndarray, increment: tuple[float, float, float], noise: OdometryNoise, seed: int
) -> np.ndarray:
    """The odometry model in plain double-precision numpy, from the same draws."""
    rot1, trans, rot2 = decompose(*increment)
    sd = np.sqrt(motion_variances(rot1, trans, rot2, noise)).astype(np.float32)
    draws = standard_normal32(np.random.default_rng(seed), 3, state.shape[1])
    heading = state[2] + (draws[0] * sd[0]).astype(np.float64) + rot1
    moved_m = (draws[1] * sd[1] + np.float32(trans)).astype(np.float64)
    turn = (draws[2] * sd[2] + np.float32(rot2)).astype(np.float64)
    return np.vstack(
        (
            state[0] + moved_m * np.cos(heading),
            state[1] + moved_m * np.sin(heading),
            wrap_angle(heading + turn),
        )
    )


@pytest.mark.parametrize("spread_rad", [0.05, math.pi])  # tracking; a global start's headings
def test_that_a_prediction_moves_each_particle_as_the_odometry_model_says(
    spread_rad: float,
) -> None:
    rng = _rng()
    state = np.vstack(
        (rng.normal(1.0, 0.2, N), rng.normal(2.0, 0.2, N), _headings(3.0, spread_rad))
    )
    increment, noise = (0.05, 0.01, 0.2), OdometryNoise()
    expected = _reference_motion(state, increment, noise, seed=3)
    x32, y32 = sample_motion(state, increment, noise, np.random.default_rng(3))
    # float32 trig (the spread-out set) is good to 1e-7 of the step; the near path to 1e-15.
    np.testing.assert_allclose(state[:2], expected[:2], rtol=0, atol=1e-7)
    # The noise is scaled in single precision: rounding of 1e-9 rad either way.
    np.testing.assert_allclose(wrap_angle(state[2] - expected[2]), 0.0, atol=1e-8)
    assert np.all((state[2] >= -math.pi) & (state[2] < math.pi))
    np.testing.assert_array_equal(x32, state[0].astype(np.float32))
    np.testing.assert_array_equal(y32, state[1].astype(np.float32))


def test_that_normal_draws_come_from_the_quantile_table_the_raw_words_pick() -> None:
    table = np.linspace(-1.0, 1.0, 65536, dtype=np.float32)
    picks = _rng().integers(0, 65536, N).astype(np.uint16)
    out = np.empty(N, dtype=np.float32)
    kernels.gather(table, picks, out)
    np.testing.assert_array_equal(out, table[picks])


# ------------------------------------------------------------------------------ raster
@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_that_each_point_gets_its_cell_and_points_outside_the_border(dtype: type) -> None:
    beacons = BeaconTable.from_deployment(ring_deployment([(0.0, 0.0), (4.0, 3.0)]))
    visibility = Visibility(beacons, BoxMap(-0.5, -0.5, 4.5, 3.5), cell_m=0.1)
    x_min, y_min, x_max, y_max = visibility.area.bounds()
    rng = _rng()
    x = rng.uniform(x_min - 1.0, x_max + 1.0, N).astype(dtype)
    y = rng.uniform(y_min - 1.0, y_max + 1.0, N).astype(dtype)
    cells = visibility.cells(x, y)
    # The definition, in float64: column and row in the raster padded by one cell.
    col = np.clip((x - visibility.origin_xy[0]) / visibility.cell_m + 1, 0, visibility.cols + 1)
    row = np.clip((y - visibility.origin_xy[1]) / visibility.cell_m + 1, 0, visibility.rows + 1)
    expected = np.floor(row).astype(np.intp) * (visibility.cols + 2) + np.floor(col).astype(int)
    assert np.mean(cells == expected) > 0.99  # the rest on a cell's edge, one cell over
    width = visibility.cols + 2
    assert np.abs(cells // width - expected // width).max() <= 1
    row0, row1, col0, col1 = visibility.cell_box(x, y)
    assert (row0, row1) == (int((cells // width).min()), int((cells // width).max()))
    assert (col0, col1) == (int((cells % width).min()), int((cells % width).max()))


def test_that_the_extremes_are_the_smallest_and_largest_coordinates() -> None:
    rng = _rng()
    x, y = rng.normal(0, 1, N).astype(np.float32), rng.normal(5, 1, N).astype(np.float32)
    assert kernels.extremes(x, y) == (x.min(), x.max(), y.min(), y.max())


# ------------------------------------------------------------------------------ resampling
def test_that_systematic_indices_give_each_particle_its_counted_copies_in_order() -> None:
    rng = _rng()
    weights = rng.random(1_000) ** 6
    weights /= weights.sum()
    for count in (1, 37, 1_000, 5_000):
        offset = float(rng.random())
        out = np.empty(count, dtype=np.intp)
        kernels.systematic_indices(weights, offset, out)
        cumulative = np.cumsum(weights)
        cumulative /= cumulative[-1]
        cumulative[-1] = 1.0
        edges = np.clip(np.ceil(cumulative * count - offset), 0, count).astype(np.intp)
        expected = np.repeat(np.arange(1_000), np.diff(edges, prepend=0))
        np.testing.assert_array_equal(out, expected)
