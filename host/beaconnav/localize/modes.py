"""Is the posterior one cloud or two? The mirror-image ambiguity as a cheap test.

With (nearly) collinear beacons the ranges fit the true position and its mirror image in the
beacon line equally well (Dulman et al., *A Geometrical Perspective on Localization*), and a
particle filter holds both. The test: draw a few thousand equally weighted samples, project
them on the cloud's principal axis, split them where the between-class variance is largest
(Otsu's criterion on the sorted projections) and call the posterior multi-modal when both
parts carry real mass and lie further apart than their own spreads explain. One Gaussian or
a uniform box never passes: their halves are closer than ``separation_sigmas`` times the
halves' spread.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from beaconnav._types import FloatArray
from beaconnav.localize.resample import systematic


@dataclass(frozen=True)
class ModeTest:
    multimodal: bool
    separation_m: float
    minor_mass: float


def detect_two_modes(
    points_xy: FloatArray,
    weights: FloatArray,
    rng: np.random.Generator,
    samples: int = 2000,
    min_mass: float = 0.1,
    min_separation_m: float = 0.1,
    separation_sigmas: float = 3.0,
) -> ModeTest:
    chosen = points_xy[systematic(weights, samples, rng)]
    centred = chosen - chosen.mean(axis=0)
    covariance = np.einsum("ji,jk->ik", centred, centred) / len(chosen)
    _values, vectors = np.linalg.eigh(covariance)
    projection = np.sort(centred @ vectors[:, -1])
    count = len(projection)
    # Otsu on sorted values: split after k samples, maximise k (n - k) (mean_hi - mean_lo)^2.
    prefix = np.cumsum(projection)
    total = prefix[-1]
    k = np.arange(1, count)
    mean_lo = prefix[:-1] / k
    mean_hi = (total - prefix[:-1]) / (count - k)
    between = k * (count - k) * (mean_hi - mean_lo) ** 2
    split = int(np.argmax(between)) + 1
    low = projection[:split]
    high = projection[split:]
    minor_mass = min(len(low), len(high)) / count
    separation = float(high.mean() - low.mean())
    spread = float(low.std() + high.std())
    multimodal = (
        minor_mass >= min_mass
        and separation >= min_separation_m
        and separation >= separation_sigmas * spread
    )
    return ModeTest(multimodal=multimodal, separation_m=separation, minor_mass=minor_mass)
