"""The odometry motion model (Thrun, Burgard, Fox: *Probabilistic Robotics*, ch. 5.4).

Physics shared by the simulated world (which draws odometry readings from it) and the
localiser (which samples particles from it and bounds its error with it), so it sits below
both: ``beaconnav.sim`` and ``beaconnav.localize`` import it, it imports neither.

An odometry increment measured in the robot frame at the previous pose is split into a
rotation ``rot1`` towards the direction of travel, a translation ``trans`` and a final
rotation ``rot2``. Each part is perturbed by zero-mean Gaussian noise with variance

* ``rot1``: alpha1 * rot1^2 + alpha2 * trans^2
* ``trans``: alpha3 * trans^2 + alpha4 * (rot1^2 + rot2^2)
* ``rot2``: alpha1 * rot2^2 + alpha2 * trans^2

(alpha1: rotation noise from rotation, alpha2: rotation from translation, alpha3: translation
from translation, alpha4: translation from rotation). A robot driving backwards would get
``rot1`` near 180 degrees and with it a huge rotation noise; such increments are modelled as
a negative translation instead.

Several increments composed into one (the odometry between two range updates, or through a
gap in the ranges) must not be perturbed as if they were one long step: the variances above
grow with the square of each step, so one 20 m step would get 20^2 the rotation noise of one
metre where twenty 1 m steps get 20. :func:`accumulate` composes steps and propagates
their covariance in the frame of the first (first order: each step's noise mapped through
the Jacobian of ``recompose``, the heading error so far through that of ``compose``), the
form both the particle filter and the smoother's between-factors use.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from beaconnav._types import FloatArray
from beaconnav.geometry import wrap_angle


@dataclass(frozen=True)
class OdometryNoise:
    """The alphas of the model (dimensionless variance gains)."""

    alpha1: float = 0.02
    alpha2: float = 0.002
    alpha3: float = 0.01
    alpha4: float = 0.002

    def check(self) -> None:
        for name in ("alpha1", "alpha2", "alpha3", "alpha4"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"odometry noise {name} must be finite and >= 0, not {value}")


def _wrap(angle_rad: float) -> float:
    return float(wrap_angle(angle_rad))


def decompose(dx_m: float, dy_m: float, dtheta_rad: float) -> tuple[float, float, float]:
    """Robot-frame increment -> ``(rot1_rad, trans_m, rot2_rad)``."""
    trans = math.hypot(dx_m, dy_m)
    if trans < 1e-9:
        return 0.0, 0.0, _wrap(dtheta_rad)
    rot1 = math.atan2(dy_m, dx_m)
    if abs(rot1) > math.pi / 2:
        # Driving backwards: a small turn and a negative translation, not a half turn.
        rot1 = _wrap(rot1 - math.pi)
        trans = -trans
    rot2 = _wrap(dtheta_rad - rot1)
    return rot1, trans, rot2


def recompose(rot1_rad: float, trans_m: float, rot2_rad: float) -> tuple[float, float, float]:
    """``(rot1, trans, rot2)`` -> robot-frame increment ``(dx_m, dy_m, dtheta_rad)``."""
    return trans_m * math.cos(rot1_rad), trans_m * math.sin(rot1_rad), rot1_rad + rot2_rad


def compose(
    first: tuple[float, float, float], second: tuple[float, float, float]
) -> tuple[float, float, float]:
    """Two robot-frame increments one after the other, as one increment (SE(2) product)."""
    dx1, dy1, dth1 = first
    dx2, dy2, dth2 = second
    cos1 = math.cos(dth1)
    sin1 = math.sin(dth1)
    return (dx1 + cos1 * dx2 - sin1 * dy2, dy1 + sin1 * dx2 + cos1 * dy2, dth1 + dth2)


def variances(
    rot1: float, trans: float, rot2: float, noise: OdometryNoise
) -> tuple[float, float, float]:
    """Noise variances of ``(rot1, trans, rot2)`` for one increment."""
    a1, a2, a3, a4 = noise.alpha1, noise.alpha2, noise.alpha3, noise.alpha4
    return (
        a1 * rot1 * rot1 + a2 * trans * trans,
        a3 * trans * trans + a4 * (rot1 * rot1 + rot2 * rot2),
        a1 * rot2 * rot2 + a2 * trans * trans,
    )


def increment_covariance(increment: tuple[float, float, float], noise: OdometryNoise) -> FloatArray:
    """Covariance of one noisy increment ``(dx_m, dy_m, dtheta_rad)`` in its own frame."""
    rot1, trans, rot2 = decompose(*increment)
    var = np.diag(variances(rot1, trans, rot2, noise))
    jacobian = np.array(
        [
            [-trans * math.sin(rot1), math.cos(rot1), 0.0],
            [trans * math.cos(rot1), math.sin(rot1), 0.0],
            [1.0, 0.0, 1.0],
        ]
    )
    covariance: FloatArray = jacobian @ var @ jacobian.T
    return covariance


def _arc_terms(omega: float) -> tuple[float, float]:
    """sin(w) / w and (1 - cos(w)) / w (their limits near w = 0)."""
    if abs(omega) < 1e-9:
        return 1.0 - omega * omega / 6.0, 0.5 * omega
    return math.sin(omega) / omega, (1.0 - math.cos(omega)) / omega


def _exp(vx: float, vy: float, omega: float) -> tuple[float, float, float]:
    """The increment of driving the body-frame twist ``(vx, vy, omega)`` for unit time."""
    a, b = _arc_terms(omega)
    return (a * vx - b * vy, b * vx + a * vy, omega)


def split_increment(
    increment: tuple[float, float, float], fraction: float
) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """``increment`` cut at ``fraction`` (0..1) of its interval, at constant velocities:
    ``(head, tail)`` with ``compose(head, tail) == increment``. A differential-drive arc
    (distance d, turn w) gives the arcs (f d, f w) and ((1 - f) d, (1 - f) w)."""
    dx, dy, omega = increment
    a, b = _arc_terms(omega)
    norm = a * a + b * b
    vx, vy = (a * dx + b * dy) / norm, (a * dy - b * dx) / norm  # the twist (log of SE(2))
    rest = 1.0 - fraction
    return (
        _exp(fraction * vx, fraction * vy, fraction * omega),
        _exp(rest * vx, rest * vy, rest * omega),
    )


def accumulate(
    pending: tuple[float, float, float],
    covariance: FloatArray,
    step: tuple[float, float, float],
    noise: OdometryNoise,
    step_covariance: FloatArray | None = None,
) -> tuple[tuple[float, float, float], FloatArray]:
    """``pending`` followed by ``step``, and the covariance of the composite (first order:
    ``pending``'s heading uncertainty swings the step's translation, and the step's own
    covariance is rotated into ``pending``'s start frame). ``step_covariance``: the step's
    own, when it is not a whole odometry step (a share of one, see :func:`split_increment`);
    None: from ``noise``."""
    c, s = math.cos(pending[2]), math.sin(pending[2])
    dx, dy = step[0], step[1]
    rotation = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    swing = np.array([[1.0, 0.0, -s * dx - c * dy], [0.0, 1.0, c * dx - s * dy], [0.0, 0.0, 1.0]])
    summed: FloatArray = (
        swing @ covariance @ swing.T
        + rotation
        @ (increment_covariance(step, noise) if step_covariance is None else step_covariance)
        @ rotation.T
    )
    return compose(pending, step), summed
