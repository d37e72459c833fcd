"""The range likelihood: what a range (or a missing range) says about where the robot is.

For a particle at predicted range ``r`` (3-D when the beacon's ``height_m`` and the robot's
receiver height are known) a measured range ``z`` has the density

    p(z | detected) = w_hit  * N(z; r, sigma(r)^2)    sigma(r) = hypot(sigma0_m + sigma_per_m * r,
                                                                  scale_sigma * r)
                    + w_nlos * Exp(z - r; tail_scale_sigmas * sigma_hit(r))   z >= r only
                    + w_rand * U(z; 0, z_max_m)          the floor: no range has zero weight

The tail (wall echoes, multipath: always longer than the straight path) scales with sigma, so
one configuration suits ultrasound (sigma ~1 cm, echoes ~0.1-0.3 m longer) and radio ranging at
tens of metres (sigma ~0.3 m, biases of metres) alike: a bias of a few tail scales is unlikely,
not impossible, and never collapses the particle set. Ranges beyond ``z_max_m`` are not
weighed at all (the runner counts them as out of range).

``scale_sigma`` is the range scale error of an uncalibrated sensor (0.05: ranges several
percent long or short, as uncalibrated radio time of flight is). A scale error is not an echo:
it makes *every* range long (or short) in proportion, and explained by the one-sided tail those
ranges would hardly pull at all, so the filter settles where the shorter, negative residuals
allow (metres off on the real Plaza runs). Counted as noise growing with the range, it keeps
the ranges in the Gaussian core, where they pull in proportion to their residual.
Self-calibration estimates the scale instead (:meth:`RangeNoise.hit_sigma_at`: the sigma
without it, ``sigma_hit(r) = sigma0_m + sigma_per_m * r``). The tail's scale is always taken
from ``sigma_hit``: an echo's excess path does not grow with a calibration error, and a tail
widened with the scale error would be so flat that the long ranges of a larger scale error
than ``scale_sigma`` allows hide in it again.

and a detection happens with probability ``p_detect_visible`` where the beacon is visible from
the particle (coverage model, walls) and ``p_detect_hidden`` where it is not. So

    p(range z | x) = p_detect(x) * p(z | detected)      p(timeout | x) = 1 - p_detect(x)

A timeout is evidence too: it pulls the particles out of the beacon's coverage. A dead beacon
would keep doing that, so the runner stops believing a beacon's timeouts after a run of them
that the filter itself considers unlikely (see ``runner``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from beaconnav._types import BoolArray, Float32Array, FloatArray, Int32Array
from beaconnav.localize import kernels
from beaconnav.protocol.constants import RANGE_CAPTURE_MAX_MM

_SQRT_2PI = math.sqrt(2.0 * math.pi)
#: The density given to a range outside 0..z_max_m (which the model says cannot occur).
OUT_OF_RANGE_DENSITY = 1e-12
OUT_OF_RANGE_LOG_DENSITY = math.log(OUT_OF_RANGE_DENSITY)


@dataclass(frozen=True)
class RangeNoise:
    sigma0_m: float = 0.01
    sigma_per_m: float = 0.002
    w_hit: float = 0.88
    w_nlos: float = 0.06
    #: Scale of the long-range tail in units of sigma at the measured range.
    tail_scale_sigmas: float = 10.0
    w_rand: float = 0.06
    # The longest range a board reports (protocol constants range.capture_max_mm).
    z_max_m: float = RANGE_CAPTURE_MAX_MM / 1000.0
    p_detect_visible: float = 0.95
    p_detect_hidden: float = 0.1
    #: 1-sigma range scale error (a fraction) that nothing estimates: noise in quadrature.
    scale_sigma: float = 0.0

    def sigma(self, range_m: FloatArray) -> FloatArray:
        sigma: FloatArray = self.sigma0_m + self.sigma_per_m * range_m
        if self.scale_sigma > 0.0:
            sigma = np.hypot(sigma, self.scale_sigma * range_m)
        return sigma

    def sigma_at(self, range_m: float) -> float:
        """sigma(range_m) with the scale error (a filter or smoother that does not estimate
        the scale)."""
        return max(math.hypot(self.hit_sigma_at(range_m), self.scale_sigma * range_m), 1e-6)

    def hit_sigma_at(self, range_m: float) -> float:
        """sigma(range_m) without the scale error (one that estimates the scale)."""
        return max(self.sigma0_m + self.sigma_per_m * range_m, 1e-6)

    def outlier_density(self) -> float:
        """Density of the uniform outlier component: a range explained no better than this
        carries no information."""
        return self.w_rand / self.z_max_m


def range_log_likelihood(
    measured_m: float, predicted_m: FloatArray, visible: BoolArray, noise: RangeNoise
) -> FloatArray:
    """log p(range measured_m | particle) for every particle."""
    sigma = np.maximum(noise.sigma(predicted_m), 1e-6)
    residual = measured_m - predicted_m
    z = residual / sigma
    density = (noise.w_hit / _SQRT_2PI) * np.exp(-0.5 * z * z) / sigma
    if noise.w_nlos > 0.0:
        # Only positive residuals; clipping at 0 keeps exp() from overflowing on the others.
        hit_sigma = np.maximum(noise.sigma0_m + noise.sigma_per_m * predicted_m, 1e-6)
        scale = noise.tail_scale_sigmas * hit_sigma
        tail = np.exp(-np.maximum(residual, 0.0) / scale)
        density += (noise.w_nlos / scale) * tail * (residual >= 0.0)
    in_range = 0.0 <= measured_m <= noise.z_max_m
    floor = noise.w_rand / noise.z_max_m if in_range else OUT_OF_RANGE_DENSITY
    density += floor
    detect = np.where(visible, noise.p_detect_visible, noise.p_detect_hidden)
    log_likelihood: FloatArray = np.log(density * detect)
    return log_likelihood


def miss_log_likelihood(visible: BoolArray, noise: RangeNoise) -> FloatArray:
    """log p(timeout | particle): unlikely where the beacon is visible, likely where not."""
    log_miss: FloatArray = np.where(
        visible, math.log(1.0 - noise.p_detect_visible), math.log(1.0 - noise.p_detect_hidden)
    )
    return log_miss


class RangeLikelihoodTable:
    """The same mixture, tabulated over the residual ``z - r``: the particle filter's hot path.

    Evaluating the mixture costs two ``exp`` and a ``log`` per particle and beacon; a table
    lookup costs one ``take``. Two documented approximations make that possible:

    * sigma is taken at the measured range, sigma(z), not at each particle's predicted range
      (they differ by ``sigma_per_m * |z - r|``, a fraction of a percent near the peak);
    * the residual is rounded to a grid of sigma / ``steps_per_sigma`` (log-likelihood error
      at most (|z - r| / sigma) / (2 * steps_per_sigma): 0.05 at three sigma).

    Tables are cached per sigma, quantised to 1 %; residuals beyond the table take its end
    values (the outlier floor: the Gaussian is e^-50 down at -10 sigma, the tail e^-15 down
    at +15 scales). A range's own sigma (``sigma_m``) replaces the model's.

    The tail's scale is taken at sigma_hit(z) too (not sigma_hit(r)), for the same reason; a
    range's own sigma sets it as well.
    """

    def __init__(self, noise: RangeNoise, steps_per_sigma: int = 32) -> None:
        self.noise = noise
        self.steps_per_sigma = steps_per_sigma
        self._cache: dict[tuple[int, int], tuple[FloatArray, float, float, Float32Array]] = {}

    def _table(
        self, sigma_m: float, tail_sigmas: float
    ) -> tuple[FloatArray, float, float, Float32Array]:
        """The table for sigma_m (quantised to 1 %) and a tail of tail_sigmas of it (to 0.1 %
        of a sigma): log density, its lowest residual, 1 / step, and the core's share of the
        density (w_hit N / the mixture) at each residual."""
        key = (round(math.log(sigma_m) / math.log(1.01)), round(1000.0 * tail_sigmas))
        cached = self._cache.get(key)
        if cached is not None:
            return cached
        sigma = 1.01 ** key[0]
        step = sigma / self.steps_per_sigma
        low = -10.0 * sigma
        tail_scale = key[1] / 1000.0 * sigma
        high = 10.0 * sigma + (15.0 * tail_scale if self.noise.w_nlos > 0 else 0)
        residuals = low + step * np.arange(math.ceil((high - low) / step) + 1)
        noise = self.noise
        z = residuals / sigma
        core = (noise.w_hit / _SQRT_2PI) * np.exp(-0.5 * z * z) / sigma
        density = core.copy()
        if noise.w_nlos > 0.0:
            tail = np.exp(-np.maximum(residuals, 0.0) / tail_scale)
            density += (noise.w_nlos / tail_scale) * tail * (residuals >= 0.0)
        density += noise.w_rand / noise.z_max_m
        table = np.log(density)
        if len(self._cache) > 256:
            self._cache.clear()
        entry = (table, low, 1.0 / step, (core / density).astype(np.float32))
        self._cache[key] = entry
        return entry

    def log_likelihood(
        self,
        measured_m: float,
        predicted_m: FloatArray | Float32Array,
        sigma_m: float | None = None,
        excess_scale: float = 0.0,
    ) -> FloatArray:
        """log p(z | detected) per particle (without the detection probability).

        ``predicted_m`` is overwritten (it is scratch space the caller no longer needs).
        ``excess_scale``: a further range scale error (a fraction) in quadrature with sigma,
        the echo tail's scale left as it was (the filter's adapted one).
        """
        return self.lookup(measured_m, predicted_m, sigma_m, excess_scale)[0]

    def _entry(
        self, measured_m: float, sigma_m: float | None, excess_scale: float
    ) -> tuple[FloatArray, float, float, Float32Array] | None:
        """The table for a range (None for one outside 0..z_max_m)."""
        noise = self.noise
        if not 0.0 <= measured_m <= noise.z_max_m:
            return None
        if sigma_m is None:
            sigma = noise.sigma_at(measured_m)
            hit_sigma = noise.hit_sigma_at(measured_m)
        else:
            sigma = hit_sigma = max(sigma_m, 1e-6)
        if excess_scale > 0.0:
            sigma = math.hypot(sigma, excess_scale * measured_m)
        return self._table(sigma, noise.tail_scale_sigmas * hit_sigma / sigma)

    def lookup(
        self,
        measured_m: float,
        predicted_m: FloatArray | Float32Array,
        sigma_m: float | None = None,
        excess_scale: float = 0.0,
    ) -> tuple[FloatArray, CoreShare | None]:
        """:meth:`log_likelihood`, and where each particle's residual fell in the table (to
        weigh the core's share of the range later, :class:`CoreShare`; None for a range
        outside 0..z_max_m, which no particle's core explains)."""
        entry = self._entry(measured_m, sigma_m, excess_scale)
        if entry is None:
            return np.full(len(predicted_m), OUT_OF_RANGE_LOG_DENSITY), None
        table, low, inv_step, core = entry
        rows = np.empty(len(predicted_m), dtype=np.int32)
        kernels.table_rows(predicted_m, measured_m, low, inv_step, len(table) - 1, rows)
        looked_up: FloatArray = table.take(rows)
        return looked_up, CoreShare(rows, core)

    def add_lookup(
        self,
        log_w: FloatArray,
        measured_m: float,
        xy32: tuple[Float32Array, Float32Array],
        beacon_xy_m: tuple[float, float],
        height_sq_m2: float,
        sigma_m: float | None = None,
        excess_scale: float = 0.0,
    ) -> CoreShare | None:
        """:meth:`lookup` added to ``log_w`` in place, the predicted ranges computed on the
        way from the particles' single-precision positions ``xy32`` and the beacon's
        position (and squared height above the receiver): the filter's hot path, one pass
        over the particles (:func:`.kernels.add_range_rows`)."""
        entry = self._entry(measured_m, sigma_m, excess_scale)
        if entry is None:
            log_w += OUT_OF_RANGE_LOG_DENSITY
            return None
        table, low, inv_step, core = entry
        rows = np.empty(len(log_w), dtype=np.int32)
        kernels.add_range_rows(
            xy32[0], xy32[1], *beacon_xy_m, height_sq_m2, measured_m, low, inv_step,
            table, log_w, rows,
        )  # fmt: skip
        return CoreShare(rows, core)


class CoreShare:
    """One range's residual per particle, as rows of its likelihood table: the share of the
    range's likelihood that the sensor's core (the Gaussian hit) explains at each particle,
    w_hit N / the mixture, is looked up only when asked (:meth:`mean`, once per range at the
    end of an update, against the posterior weights), not on the hot path."""

    __slots__ = ("rows", "table")

    def __init__(self, rows: Int32Array, table: Float32Array) -> None:
        self.rows = rows
        self.table = table

    def mean(self, weights: Float32Array) -> float:
        """The core's share of the range averaged over the particles with ``weights``
        (normalised): below 1/2, the tail (echo, outlier) explains it more than the core."""
        return float(kernels.weighted_share(weights, self.rows, self.table))
