"""Angle wrapping: the one ``wrap_angle`` (radians into ``[-pi, pi)``)."""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from beaconnav._types import FloatArray

_INV_TWO_PI = 1.0 / (2.0 * math.pi)


def wrap_angle(angle_rad: npt.ArrayLike) -> FloatArray:
    """Angles (radians, any shape; a scalar gives a 0-d array) into ``[-pi, pi)``.

    ``a - 2 pi floor(a / 2 pi + 1/2)``, computed in place on one new array: the particle
    filter wraps every particle's heading on each prediction, and numpy's float ``%`` is
    several times slower than ``floor``.
    """
    angles = np.asarray(angle_rad, dtype=np.float64)
    turns: FloatArray = np.multiply(angles, _INV_TWO_PI, out=np.empty_like(angles))
    turns += 0.5
    np.floor(turns, out=turns)
    turns *= -2.0 * math.pi
    turns += angles
    # Within one rounding of an odd multiple of pi the floor can pick the neighbouring turn;
    # fold those few back so the interval stays [-pi, pi).
    turns[turns >= math.pi] -= 2.0 * math.pi
    turns[turns < -math.pi] += 2.0 * math.pi
    return turns
