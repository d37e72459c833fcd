"""The odometry motion model shared by the simulated world and the localiser."""

from __future__ import annotations

import math

import pytest

from beaconnav.motion import OdometryNoise, compose, decompose, recompose, variances


def test_that_driving_backwards_is_a_negative_translation_not_a_half_turn() -> None:
    assert decompose(-0.5, 0.0, 0.0) == pytest.approx((0.0, -0.5, 0.0))


def test_that_a_turn_on_the_spot_is_all_rot2() -> None:
    assert decompose(0.0, 0.0, 3 * math.pi / 2) == pytest.approx((0.0, 0.0, -math.pi / 2))


@pytest.mark.parametrize(
    "increment", [(0.3, 0.1, 0.2), (-0.2, 0.05, -0.1), (0.0, 0.4, 1.0), (0.01, -0.3, -2.0)]
)
def test_that_recompose_undoes_decompose(increment: tuple[float, float, float]) -> None:
    dx, dy, dtheta = recompose(*decompose(*increment))
    assert (dx, dy) == pytest.approx(increment[:2])
    assert math.remainder(dtheta - increment[2], 2 * math.pi) == pytest.approx(0.0, abs=1e-12)


def test_that_composed_increments_equal_moving_twice() -> None:
    first = (1.0, 0.0, math.pi / 2)
    second = (1.0, 0.0, 0.0)
    assert compose(first, second) == pytest.approx((1.0, 1.0, math.pi / 2))


def test_that_the_variances_follow_the_alphas() -> None:
    noise = OdometryNoise(alpha1=0.1, alpha2=0.2, alpha3=0.3, alpha4=0.4)
    assert variances(0.5, 2.0, -1.0, noise) == pytest.approx(
        (0.1 * 0.25 + 0.2 * 4.0, 0.3 * 4.0 + 0.4 * (0.25 + 1.0), 0.1 * 1.0 + 0.2 * 4.0)
    )


def test_that_a_negative_or_non_finite_alpha_is_refused() -> None:
    with pytest.raises(ValueError, match="alpha3"):
        OdometryNoise(alpha3=-0.1).check()
    with pytest.raises(ValueError, match="alpha1"):
        OdometryNoise(alpha1=math.nan).check()
