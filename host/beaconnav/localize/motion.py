"""Particles under the odometry motion model, and the model's Jacobians for the PCRB.

The model itself (``OdometryNoise``, ``decompose``, ``variances``, ``compose``) lives in
:mod:`beaconnav.motion`, shared with the simulated world, and ``wrap_angle`` in
:mod:`beaconnav.geometry`; both are re-exported here.
"""

from __future__ import annotations

import math

import numpy as np

from beaconnav._types import FloatArray
from beaconnav.geometry import wrap_angle
from beaconnav.motion import (
    OdometryNoise,
    accumulate,
    compose,
    decompose,
    increment_covariance,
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
    "variances",
    "wrap_angle",
]


def sample_motion(
    state: FloatArray,
    increment: tuple[float, float, float],
    noise: OdometryNoise,
    rng: np.random.Generator,
) -> None:
    """Move particles in place by a noisy increment; ``state`` is ``(3, n)``: x_m, y_m, theta."""
    rot1, trans, rot2 = decompose(*increment)
    var_rot1, var_trans, var_rot2 = variances(rot1, trans, rot2, noise)
    count = state.shape[1]
    # Noise in single precision: drawing it is the costliest step of an update and 1e-7
    # relative precision is plenty for noise; poses accumulate in double precision.
    f32 = np.float32
    draws = rng.standard_normal((3, count), dtype=f32)
    rot1_noise = draws[0]
    rot1_noise *= f32(math.sqrt(var_rot1))
    heading = state[2] + rot1_noise
    heading += rot1
    trans_hat = draws[1]
    trans_hat *= f32(math.sqrt(var_trans))
    trans_hat += f32(trans)
    # Single-precision trig: numpy's float32 cos/sin are vectorised and ~10x faster; the
    # 1e-7 relative error is far below any odometry noise.
    heading32 = heading.astype(f32)
    state[0] += trans_hat * np.cos(heading32)
    state[1] += trans_hat * np.sin(heading32)
    turn = draws[2]
    turn *= f32(math.sqrt(var_rot2))
    turn += f32(rot2)
    state[2] = wrap_angle(heading + turn)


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
    draws = factor @ rng.standard_normal((3, count), dtype=f32)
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
