"""Particles under the odometry motion model, and the model's Jacobians for the PCRB.

The model itself (``OdometryNoise``, ``decompose``, ``variances``, ``compose``) lives in
:mod:`beaconnav.motion`, shared with the simulated world, and ``wrap_angle`` in
:mod:`beaconnav.geometry`; both are re-exported here.
"""

from __future__ import annotations

import math

import numpy as np

from beaconnav._types import Float32Array, FloatArray
from beaconnav.geometry import wrap_angle
from beaconnav.localize import kernels
from beaconnav.motion import (
    OdometryNoise,
    accumulate,
    compose,
    decompose,
    increment_covariance,
    split_increment,
    variances,
)

__all__ = [
    "OdometryNoise",
    "accumulate",
    "compose",
    "decompose",
    "increment_covariance",
    "jacobians",
    "sample_composite",
    "sample_motion",
    "split_increment",
    "variances",
    "wrap_angle",
]


#: Standard normal quantiles at the midpoints of 2^16 equal-probability bins, scaled to unit
#: variance: a uniform 16-bit integer picks one, so a normal draw costs a quarter of a 64-bit
#: random word and one table lookup instead of numpy's ziggurat (4x faster for a particle
#: set's motion noise, the costliest step of an update). The draws are a discretisation of
#: N(0, 1) with steps of 4e-5 near 0 and truncated at 4.3 sigma (both far below what the
#: odometry model itself can claim).
def _quantile_table() -> Float32Array:
    from scipy.special import ndtri

    levels = ndtri((np.arange(65536, dtype=np.float64) + 0.5) / 65536.0)
    levels /= math.sqrt(float(np.mean(levels * levels)))
    table: Float32Array = levels.astype(np.float32)
    return table


_NORMAL_TABLE = _quantile_table()


def standard_normal32(rng: np.random.Generator, rows: int, count: int) -> Float32Array:
    """``(rows, count)`` float32 draws from (the 2^16-level discretisation of) N(0, 1)."""
    total = rows * count
    words = rng.bit_generator.random_raw((total + 3) // 4)
    picks = np.asarray(words, dtype=np.uint64).view(np.uint16)[:total]
    draws: Float32Array = np.empty(total, dtype=np.float32)
    kernels.gather(_NORMAL_TABLE, picks, draws)
    return draws.reshape(rows, count)


def sample_motion(
    state: FloatArray,
    increment: tuple[float, float, float],
    noise: OdometryNoise,
    rng: np.random.Generator,
) -> tuple[Float32Array, Float32Array]:
    """Move particles in place by a noisy increment; ``state`` is ``(3, n)``: x_m, y_m, theta.

    Returns the new positions in single precision (the measurement hot path's copies, made
    in the same pass)."""
    rot1, trans, rot2 = decompose(*increment)
    var_rot1, var_trans, var_rot2 = variances(rot1, trans, rot2, noise)
    count = state.shape[1]
    # Noise in single precision: drawing it is the costliest step of an update and 1e-7
    # relative precision is plenty for noise; poses accumulate in double precision.
    draws = standard_normal32(rng, 3, count)
    sd_rot1 = math.sqrt(var_rot1)
    heading = np.empty(count)
    kernels.motion_headings(state[2], draws[0], sd_rot1, rot1, heading)
    cos_h, sin_h = np.empty(count), np.empty(count)
    if not kernels.sin_cos_near(heading, sin_h, cos_h):
        # Headings more than NEAR_RAD from the first (a global start): numpy's float32 trig,
        # vectorised and ~10x faster than double; 1e-7 relative error is far below the noise.
        heading32 = heading.astype(np.float32)
        cos_h, sin_h = np.cos(heading32).astype(np.float64), np.sin(heading32).astype(np.float64)
    x32, y32 = np.empty(count, dtype=np.float32), np.empty(count, dtype=np.float32)
    sd = np.array([sd_rot1, math.sqrt(var_trans), math.sqrt(var_rot2)])
    mean = np.array([rot1, trans, rot2])
    kernels.motion_advance(state, heading, draws, sd, mean, cos_h, sin_h, x32, y32)
    return x32, y32


def sample_composite(
    state: FloatArray,
    increment: tuple[float, float, float],
    covariance: FloatArray,
    rng: np.random.Generator,
) -> None:
    """Move particles in place by several composed increments: ``increment`` plus Gaussian
    noise of ``covariance`` (from :func:`accumulate`), both in each particle's own frame."""
    count = state.shape[1]
    f32 = np.float32
    # A tiny jitter keeps the factorisation defined when a component has no noise.
    factor = np.linalg.cholesky(covariance + 1e-12 * np.eye(3)).astype(f32)
    draws = factor @ standard_normal32(rng, 3, count)
    dx = draws[0]
    dx += f32(increment[0])
    dy = draws[1]
    dy += f32(increment[1])
    heading32 = state[2].astype(f32)
    cos_h = np.cos(heading32)
    sin_h = np.sin(heading32)
    state[0] += cos_h * dx - sin_h * dy
    state[1] += sin_h * dx + cos_h * dy
    dtheta = draws[2]
    dtheta += f32(increment[2])
    state[2] = wrap_angle(state[2] + dtheta)


def jacobians(theta_rad: float, rot1: float, trans: float) -> tuple[FloatArray, FloatArray]:
    """``F = dg/dstate`` and ``V = dg/d(rot1, trans, rot2)`` of the motion, for the PCRB."""
    heading = theta_rad + rot1
    cos_h = math.cos(heading)
    sin_h = math.sin(heading)
    state = np.array([[1.0, 0.0, -trans * sin_h], [0.0, 1.0, trans * cos_h], [0.0, 0.0, 1.0]])
    control = np.array([[-trans * sin_h, cos_h, 0.0], [trans * cos_h, sin_h, 0.0], [1.0, 0.0, 1.0]])
    return state, control
