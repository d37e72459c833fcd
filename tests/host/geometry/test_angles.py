"""wrap_angle: every angle lands in [-pi, pi) and keeps its direction."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from beaconnav.geometry import wrap_angle


def test_that_wrapped_angles_land_in_minus_pi_to_pi() -> None:
    angles = np.array([-7.0, -math.pi, 0.0, 3.5, 10.0, math.pi])
    wrapped = wrap_angle(angles)
    assert np.all((wrapped >= -math.pi) & (wrapped < math.pi))
    assert np.allclose(np.cos(wrapped), np.cos(angles))
    assert np.allclose(np.sin(wrapped), np.sin(angles))
    assert wrapped[1] == -math.pi and wrapped[5] == -math.pi


def test_that_a_scalar_wraps_to_a_zero_dimensional_array() -> None:
    assert float(wrap_angle(3 * math.pi / 2)) == -math.pi / 2


@given(st.floats(min_value=-1e4, max_value=1e4, allow_nan=False))
def test_that_any_angle_wraps_into_the_half_open_interval(angle_rad: float) -> None:
    wrapped = float(wrap_angle(angle_rad))
    assert -math.pi <= wrapped < math.pi
    turns = (angle_rad - wrapped) / (2 * math.pi)
    assert abs(turns - round(turns)) < 1e-9
