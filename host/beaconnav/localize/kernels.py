"""The particle filter's per-particle loops compiled with numba: the hot path of an update.

numpy evaluates an expression such as "range from a beacon, index into the likelihood table,
add to the log-weight" one operation at a time, each a pass over all particles with a new
temporary array; at 10,000 particles the passes and temporaries cost more than the arithmetic.
Each kernel here is one loop that does the whole expression per particle, written without
branches in the loop body so that LLVM vectorises it.

What stays in numpy, on purpose: the float32 sine and cosine (numpy's are SIMD; a compiled
scalar loop calls libm once per particle and is slower, measured), random draws (the
filter's ``Generator`` stays the one source of randomness) and anything done once per update.

Each kernel is the only implementation of its step (the filter, the tests and the benchmark
call these); ``tests/host/localize/test_kernels.py`` compares each with the numpy expression
it replaced. ``cache=True`` keeps the machine code beside the module: only the first run on a
machine pays the compilation (a few seconds).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, TypeVar, cast

import numba
import numpy as np

from beaconnav._types import Float32Array, FloatArray, Int32Array

F = TypeVar("F", bound=Callable[..., Any])

_TWO_PI = 2.0 * math.pi
_INV_TWO_PI = 1.0 / _TWO_PI


def _compiled(function: F) -> F:
    # fastmath lets LLVM reorder sums (vectorised reductions): differences in the last bits.
    return cast(F, numba.njit(cache=True, nogil=True, fastmath=True)(function))


def _exact(function: F) -> F:
    # No fastmath: the same operations in the same order as the numpy it replaced.
    return cast(F, numba.njit(cache=True, nogil=True)(function))


@_compiled
def _wrapped(angle_rad: float) -> float:
    """``angles.wrap_angle`` for one value: into [-pi, pi)."""
    # np.floor, not math.floor: numba's math.floor returns an int, which stops vectorising.
    wrapped = angle_rad - _TWO_PI * float(np.floor(angle_rad * _INV_TWO_PI + 0.5))
    # One rounding from an odd multiple of pi the floor can pick the neighbouring turn.
    wrapped = wrapped - _TWO_PI if wrapped >= math.pi else wrapped
    return wrapped + _TWO_PI if wrapped < -math.pi else wrapped


@_compiled
def _table_row(base: Any, predicted_m: Any, inv_step: Any, last_row: Any) -> np.int32:
    """The table row of a residual: ``base - predicted_m * inv_step`` (``base`` is
    (measured - the table's lowest residual) / step + 1/2) truncated and clamped to
    0..last_row, all in the arguments' own precision (the one rule for both lookups)."""
    return np.int32(min(max(base - predicted_m * inv_step, base * 0), last_row))


@_compiled
def add_range_rows(
    x32: Float32Array,
    y32: Float32Array,
    beacon_x_m: float,
    beacon_y_m: float,
    height_sq_m2: float,
    measured_m: float,
    low_m: float,
    inv_step: float,
    table: FloatArray,
    log_w: FloatArray,
    rows: Int32Array,
) -> None:
    """One range's likelihood lookup (``sensor.RangeLikelihoodTable``) for every particle.

    Per particle: the predicted range r from the beacon (float32, see ``filter.xy32``), the
    table row of the residual ``measured - r`` rounded to the nearest step and clamped to the
    table's ends, that row's log-likelihood added to ``log_w`` and the row kept in ``rows``
    (int32, for the core's share at the end of the update).
    """
    f32 = np.float32
    last = f32(table.shape[0] - 1)
    scale = f32(inv_step)
    base = f32((measured_m - low_m) * inv_step + 0.5)
    bx, by, h2 = f32(beacon_x_m), f32(beacon_y_m), f32(height_sq_m2)
    # Two loops: the first vectorises (the gather in the second would keep it from it).
    for i in range(x32.shape[0]):
        dx = x32[i] - bx
        dy = y32[i] - by
        rows[i] = _table_row(base, math.sqrt(dx * dx + dy * dy + h2), scale, last)
    for i in range(x32.shape[0]):
        log_w[i] += table[rows[i]]


@_compiled
def table_rows(
    predicted_m: Any,
    measured_m: float,
    low_m: float,
    inv_step: float,
    last_row: int,
    rows: Int32Array,
) -> None:
    """The table rows of :func:`add_range_rows` for given predicted ranges (any float type)."""
    last = float(last_row)
    base = (measured_m - low_m) * inv_step + 0.5
    for i in range(predicted_m.shape[0]):
        rows[i] = _table_row(base, predicted_m[i], inv_step, last)


@_compiled
def weighted_share(weights32: Float32Array, rows: Int32Array, share: Float32Array) -> float:
    """``sum_i weights32[i] * share[rows[i]]`` (``sensor.CoreShare.mean``)."""
    total = 0.0
    for i in range(rows.shape[0]):
        total += weights32[i] * share[rows[i]]
    return total


@_exact
def systematic_indices(weights: FloatArray, offset: float, out: Any) -> None:
    """``resample.systematic``'s counting in one pass: ``out`` (the output count long) gets
    particle i once for each position (offset + j) / count in [c_(i-1), c_i), c the
    cumulative weights normalised to end at exactly 1 (the running sum divided by the
    total, as numpy's sequential cumsum computes it)."""
    count = out.shape[0]
    n = weights.shape[0]
    total = 0.0
    for i in range(n):
        total += weights[i]
    running = 0.0
    written = 0
    for i in range(n):
        running += weights[i]
        below = 1.0 if i == n - 1 else running / total
        edge = int(min(max(math.ceil(below * count - offset), 0), count))
        while written < edge:
            out[written] = i
            written += 1


@_compiled
def normalise(log_w: FloatArray, weights: FloatArray) -> tuple[float, float]:
    """Subtract the peak from ``log_w`` in place, write the normalised weights (each an
    exp in single precision: see ``filter._normalise``); returns (peak, sum of the weights
    before normalising)."""
    peak = -np.inf
    for i in range(log_w.shape[0]):
        peak = max(peak, log_w[i])
    total = 0.0
    for i in range(log_w.shape[0]):
        shifted = log_w[i] - peak
        log_w[i] = shifted
        weight = np.float64(math.exp(np.float32(shifted)))
        weights[i] = weight
        total += weight
    inv_total = 1.0 / total
    for i in range(log_w.shape[0]):
        weights[i] *= inv_total
    return peak, total


@_compiled
def weighted_moments(
    weights: FloatArray, x_m: FloatArray, y_m: FloatArray, theta_rad: FloatArray, mean_theta: float
) -> tuple[float, float, FloatArray, float]:
    """The weighted mean of x and y, the covariance (3 x 3; heading deviations from
    ``mean_theta``, wrapped) and the sum of squared weights."""
    sum_x = sum_y = sum_w2 = 0.0
    for i in range(weights.shape[0]):
        w = weights[i]
        sum_x += w * x_m[i]
        sum_y += w * y_m[i]
        sum_w2 += w * w
    cxx = cxy = cxt = cyy = cyt = ctt = 0.0
    for i in range(weights.shape[0]):
        w = weights[i]
        dx = x_m[i] - sum_x
        dy = y_m[i] - sum_y
        dt = _wrapped(theta_rad[i] - mean_theta)
        cxx += w * dx * dx
        cxy += w * dx * dy
        cxt += w * dx * dt
        cyy += w * dy * dy
        cyt += w * dy * dt
        ctt += w * dt * dt
    covariance = np.empty((3, 3))
    covariance[0, 0] = cxx
    covariance[0, 1] = covariance[1, 0] = cxy
    covariance[0, 2] = covariance[2, 0] = cxt
    covariance[1, 1] = cyy
    covariance[1, 2] = covariance[2, 1] = cyt
    covariance[2, 2] = ctt
    return sum_x, sum_y, covariance, sum_w2


@_compiled
def extremes(x: Any, y: Any) -> tuple[Any, Any, Any, Any]:
    """Smallest and largest x, then y, in their own precision (``Visibility.cell_box``;
    numpy's argmin / argmax are slower than one vectorised pass for all four)."""
    x_low = x_high = x[0]
    y_low = y_high = y[0]
    for i in range(x.shape[0]):
        x_low = min(x_low, x[i])
        x_high = max(x_high, x[i])
        y_low = min(y_low, y[i])
        y_high = max(y_high, y[i])
    return x_low, x_high, y_low, y_high


@_compiled
def raster_cells(x: Any, y: Any, scale: Any, rows: int, cols: int, out: Any) -> None:
    """``coverage.Visibility.cells``: the flat index of each point's cell in the raster
    padded by one cell (``rows`` x ``cols`` inside the padding), points outside it in the
    border. ``scale`` is (1 / cell, 1 - origin_x / cell, 1 - origin_y / cell) in the points'
    own precision, so that the arithmetic is too (monotonic in x and y: the cells of the
    extremes bound every point's)."""
    zero = scale[0] * 0
    col_high = zero + (cols + 1)
    row_high = zero + (rows + 1)
    for i in range(x.shape[0]):
        col = min(max(x[i] * scale[0] + scale[1], zero), col_high)
        row = min(max(y[i] * scale[0] + scale[2], zero), row_high)
        out[i] = np.intp(row) * (cols + 2) + np.intp(col)


@_compiled
def gather(table: Float32Array, picks: Any, out: Float32Array) -> None:
    """``out[i] = table[picks[i]]`` (numpy's ``take`` first converts the picks to intp)."""
    for i in range(picks.shape[0]):
        out[i] = table[picks[i]]


#: Below this distance from a reference angle (radians), sine and cosine come from their
#: Taylor series to the 13th / 12th power: truncation error under 1e-15 (the float32 trig
#: the filter used before rounds at 6e-8), at a dozen multiply-adds.
NEAR_RAD = 0.5
#: The series' Horner factors from the inside out: sin's 1 / ((2k)(2k + 1)) and cos's
#: 1 / ((2k - 1)(2k)) for k = 5 .. 1, after the innermost 1 / (12 * 13) and 1 / (11 * 12).
_SIN_COS_FACTORS = tuple(
    (1.0 / (2 * k * (2 * k + 1)), 1.0 / ((2 * k - 1) * 2 * k)) for k in range(5, 0, -1)
)
_INV_156 = 1.0 / 156.0
_INV_132 = 1.0 / 132.0


@_compiled
def _sin_cos_small(d: float) -> tuple[float, float]:
    """sin(d), cos(d) for |d| <= NEAR_RAD (Horner form of the Taylor series)."""
    d2 = d * d
    sin_d = 1.0 - d2 * _INV_156
    cos_d = 1.0 - d2 * _INV_132
    for inverse_sin, inverse_cos in _SIN_COS_FACTORS:
        sin_d = 1.0 - d2 * inverse_sin * sin_d
        cos_d = 1.0 - d2 * inverse_cos * cos_d
    return d * sin_d, cos_d


@_compiled
def _turned(difference_rad: float) -> float:
    """A difference of angles less than 3 pi apart, into [-pi, pi) by at most one turn
    (cheaper than :func:`_wrapped`; any other difference stays out of [-pi, pi), so that
    :func:`_near` refuses it)."""
    d = difference_rad - _TWO_PI if difference_rad >= math.pi else difference_rad
    return d + _TWO_PI if d < -math.pi else d


@_compiled
def _near(angles_rad: FloatArray, reference_rad: float) -> bool:
    """Is every angle within NEAR_RAD of the reference, as :func:`_turned` sees it?"""
    farthest = 0.0
    for i in range(angles_rad.shape[0]):
        farthest = max(farthest, abs(_turned(angles_rad[i] - reference_rad)))
    return farthest <= NEAR_RAD


@_compiled
def sin_cos_near(angles_rad: FloatArray, sin_out: FloatArray, cos_out: FloatArray) -> bool:
    """sin and cos of every angle by the angle-addition formula around the first angle,
    sin(a + d) = sin a cos d + cos a sin d, with d's from :func:`_sin_cos_small`: two libm
    calls instead of one per angle (numpy's vectorised float32 trig was the costliest step
    of a prediction). False, and nothing written, unless every angle is within NEAR_RAD
    of the first (a set of particles that does not agree on its heading: the caller falls
    back to numpy)."""
    if angles_rad.shape[0] == 0:
        return True
    reference = angles_rad[0]
    if not _near(angles_rad, reference):
        return False
    sin_ref, cos_ref = math.sin(reference), math.cos(reference)
    for i in range(angles_rad.shape[0]):
        sin_d, cos_d = _sin_cos_small(_turned(angles_rad[i] - reference))
        sin_out[i] = sin_ref * cos_d + cos_ref * sin_d
        cos_out[i] = cos_ref * cos_d - sin_ref * sin_d
    return True


@_compiled
def circular_mean_near(weights: FloatArray, angles_rad: FloatArray) -> tuple[bool, float]:
    """The weighted circular mean atan2(sum w sin, sum w cos) of the angles, computed around
    the first angle a: a + atan2(sum w sin d, sum w cos d) for d = angle - a (the same
    number: the circular mean turns with its angles), the d's sine and cosine from
    :func:`_sin_cos_small`. (False, 0) unless every angle is within NEAR_RAD of the first."""
    if angles_rad.shape[0] == 0:
        return True, 0.0
    reference = angles_rad[0]
    if not _near(angles_rad, reference):
        return False, 0.0
    sum_sin = sum_cos = 0.0
    for i in range(angles_rad.shape[0]):
        sin_d, cos_d = _sin_cos_small(_turned(angles_rad[i] - reference))
        sum_sin += weights[i] * sin_d
        sum_cos += weights[i] * cos_d
    return True, _wrapped(reference + math.atan2(sum_sin, sum_cos))


@_compiled
def motion_headings(
    theta_rad: FloatArray,
    rot1_draws: Float32Array,
    rot1_sd_rad: float,
    rot1_rad: float,
    heading_rad: FloatArray,
) -> None:
    """First step of ``motion.sample_motion``: each particle's heading after the noisy first
    rotation (the draws scaled in single precision, as all the motion noise)."""
    sd = np.float32(rot1_sd_rad)
    for i in range(theta_rad.shape[0]):
        heading_rad[i] = theta_rad[i] + rot1_draws[i] * sd + rot1_rad


@_compiled
def motion_advance(
    state: FloatArray,
    heading_rad: FloatArray,
    draws: Float32Array,
    sd: FloatArray,
    mean: FloatArray,
    cos_heading: Any,
    sin_heading: Any,
    x32: Float32Array,
    y32: Float32Array,
) -> None:
    """The rest of ``motion.sample_motion`` in one pass: translate along the heading by the
    noisy translation, turn by the noisy second rotation, wrap; leave the single-precision
    positions in ``x32`` / ``y32`` (``filter.xy32``). ``draws`` is (3, n) (rows rot1,
    trans, rot2; the first used by :func:`motion_headings`), ``sd`` and ``mean`` are
    (rot1, trans, rot2)."""
    f32 = np.float32
    sd_trans, mean_trans = f32(sd[1]), f32(mean[1])
    sd_rot2, mean_rot2 = f32(sd[2]), f32(mean[2])
    for i in range(state.shape[1]):
        trans = draws[1, i] * sd_trans + mean_trans
        x = state[0, i] + trans * cos_heading[i]
        y = state[1, i] + trans * sin_heading[i]
        state[0, i] = x
        state[1, i] = y
        x32[i] = f32(x)
        y32[i] = f32(y)
        state[2, i] = _wrapped(heading_rad[i] + (draws[2, i] * sd_rot2 + mean_rot2))
