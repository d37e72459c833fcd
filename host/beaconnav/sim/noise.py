"""The world's one range-noise model and its odometry readings.

A ping whose burst reaches the robot (in coverage, no wall in between, beacon alive) is still
lost with probability ``dropout``. A received range is one of three kinds, drawn once per ping
with one uniform number:

    outlier  (probability outlier_prob):  z ~ U(0, outlier_max_m)
    NLOS     (probability nlos_prob):     z = r + N(0, sigma(r)^2) + Exp(mean nlos_mean_m)
    clean    (the rest):                  z = r + N(0, sigma(r)^2)

with ``sigma(r) = sigma0_m + sigma_per_m * r`` (the form the localiser's likelihood and the
PCRB assume) and ``r`` the true range: the slant range from the beacon's mounting height to
the robot's receiver when both heights are known, else the distance in the plane. An outlier
is an edge anywhere in the capture window, so ``outlier_max_m`` is the window's range.

Odometry readings follow :mod:`beaconnav.motion`: the true increment between two odometry
ticks is split into ``(rot1, trans, rot2)``, each part perturbed with the model's variances.
"""

from __future__ import annotations

import enum
import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from beaconnav._types import BoolArray, FloatArray, IntArray
from beaconnav.errors import BeaconnavError
from beaconnav.motion import OdometryNoise, decompose, recompose, variances


class PingOutcome(enum.IntEnum):
    """What physically happened to one ping (the truth; the frame says less)."""

    CLEAN = 0  # a range with Gaussian noise only
    NLOS = 1  # a range with Gaussian noise and a longer path
    OUTLIER = 2  # a spurious edge, uniform in the capture window
    DROPPED = 3  # would have been heard; lost anyway
    NOT_VISIBLE = 4  # outside the coverage shape or behind a wall
    DEAD = 5  # the beacon never answers


@dataclass(frozen=True)
class SimRangeNoise:
    sigma0_m: float = 0.01
    sigma_per_m: float = 0.0
    nlos_prob: float = 0.0
    nlos_mean_m: float = 0.3
    dropout: float = 0.0
    outlier_prob: float = 0.0
    dead_beacons: tuple[int, ...] = ()

    def check(self) -> None:
        for name in ("nlos_prob", "dropout", "outlier_prob"):
            value = getattr(self, name)
            if not 0.0 <= value <= 1.0:
                raise BeaconnavError(f"{name.replace('_', '-')} must be in 0..1, not {value:g}")
        if self.nlos_prob + self.outlier_prob > 1.0:
            raise BeaconnavError(
                f"nlos-prob + outlier-prob must be at most 1, not "
                f"{self.nlos_prob:g} + {self.outlier_prob:g}"
            )
        if not (self.sigma0_m >= 0.0 and self.sigma_per_m >= 0.0 and self.nlos_mean_m > 0.0):
            raise BeaconnavError("range sigma0 and sigma per m must be >= 0, NLOS mean > 0")

    def sigma_m(self, range_m: FloatArray) -> FloatArray:
        sigma: FloatArray = self.sigma0_m + self.sigma_per_m * range_m
        return sigma

    def to_json_dict(self) -> dict[str, Any]:
        entry = asdict(self)
        entry["dead_beacons"] = list(self.dead_beacons)
        return entry


@dataclass(frozen=True)
class RangeDraws:
    """One ping's worth of random numbers per ping, drawn in a fixed order."""

    dropped: BoolArray
    kind_u: FloatArray
    gaussian: FloatArray
    nlos_excess_m: FloatArray
    outlier_u: FloatArray

    @classmethod
    def draw(cls, count: int, noise: SimRangeNoise, rng: np.random.Generator) -> RangeDraws:
        return cls(
            dropped=rng.random(count) < noise.dropout,
            kind_u=rng.random(count),
            gaussian=rng.standard_normal(count),
            nlos_excess_m=rng.exponential(noise.nlos_mean_m, count),
            outlier_u=rng.random(count),
        )


def received_ranges(
    true_range_m: FloatArray,
    reachable: BoolArray,
    noise: SimRangeNoise,
    draws: RangeDraws,
    outlier_max_m: float,
) -> tuple[FloatArray, IntArray]:
    """(measured range in m, NaN where nothing was received; :class:`PingOutcome` per ping).

    ``reachable``: the burst can reach the robot (covered, no wall, beacon alive); the other
    pings come out NOT_VISIBLE (the caller tells DEAD apart).
    """
    is_outlier = draws.kind_u < noise.outlier_prob
    is_nlos = ~is_outlier & (draws.kind_u < noise.outlier_prob + noise.nlos_prob)
    measured = true_range_m + noise.sigma_m(true_range_m) * draws.gaussian
    measured = measured + np.where(is_nlos, draws.nlos_excess_m, 0.0)
    measured = np.where(is_outlier, draws.outlier_u * outlier_max_m, measured)
    outcome = np.where(
        is_outlier, PingOutcome.OUTLIER, np.where(is_nlos, PingOutcome.NLOS, PingOutcome.CLEAN)
    ).astype(np.int64)
    heard = reachable & ~draws.dropped
    outcome[reachable & draws.dropped] = PingOutcome.DROPPED
    outcome[~reachable] = PingOutcome.NOT_VISIBLE
    return np.where(heard, measured, math.nan), outcome


def odometry_readings(
    true_increments: FloatArray, noise: OdometryNoise, rng: np.random.Generator
) -> FloatArray:
    """(n, 3) noisy robot-frame ``(dx_m, dy_m, dtheta_rad)`` for true increments (n, 3)."""
    draws = rng.standard_normal((len(true_increments), 3))
    readings = np.empty_like(true_increments)
    for k, (dx_m, dy_m, dtheta_rad) in enumerate(true_increments.tolist()):
        rot1, trans, rot2 = decompose(dx_m, dy_m, dtheta_rad)
        var1, var_t, var2 = variances(rot1, trans, rot2, noise)
        readings[k] = recompose(
            rot1 + math.sqrt(var1) * draws[k, 0],
            trans + math.sqrt(var_t) * draws[k, 1],
            rot2 + math.sqrt(var2) * draws[k, 2],
        )
    return readings
