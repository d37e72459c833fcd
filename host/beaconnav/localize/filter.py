"""Particle filter over (x, y, theta): Monte Carlo localisation with range beacons.

State per particle: ``poses[i] = [x_m, y_m, theta_rad]`` and a log-weight. Weights stay in
the log domain; measurements add log-likelihoods and the maximum is subtracted before any
exponentiation (once per update), so a very likely range never overflows and a very
unlikely one never zeroes the set (the likelihood has a floor).

One *update* is: odometry prediction(s), one or more range / timeout measurements (each a
sequential importance-weighting step), then :meth:`ParticleFilter.finish_update`, which
reports the estimate (from the weighted set, before resampling) and resamples when the
effective sample size falls below ``resample_threshold * n`` or random particles are due.

Random injection is augmented MCL (Thrun et al., *Probabilistic Robotics*, table 8.3): short-
and long-term averages of the measurement likelihood, ``w_fast`` and ``w_slow``; when the short
one drops below the long one (a kidnap, or a wrong convergence), a fraction
``1 - w_fast / w_slow`` of the resampled set is replaced by fresh particles from the
injection proposal (the runner's: the annuli of the recent ranges). The average is taken per
range (the geometric mean over an update's ranges, the averages' rates applied per range) so
that it does not depend on how many beacons an update holds, and each range's likelihood is
taken relative to the peak of its Gaussian, 1 / (sqrt(2 pi) sigma), so that a long range with
a wide sigma and a short precise one count alike: a well-tracked robot has an average near
exp(-1/2) whatever it ranges to. The averages alone fire on noise when each update holds one
range (a radio source), so injection also needs the belief to be lost (:meth:`lost`): enough
recent updates whose ranges it explained no better than an outlier, from two beacons or more;
and the proposal may return fewer particles than asked, or none (the runner's draws only
candidates that explain the recent ranges better than the set does), which are all replaced.
Both averages start at 0 and are bias-corrected (divided by the weight gathered so far), so
neither depends on how well the start was known.

Self-calibration (``calibrate``): one Gaussian estimate of the range calibration theta =
(scale, offset of every beacon), measured = scale * d + offset_b + noise with d the
particle's (slant) distance, shared by the whole set. Each particle is weighted by the
range's likelihood with theta marginalised: the robust mixture around scale * d + offset_b
with the Gaussian's variance h P h^T + sigma^2 (h = (d, e_b)); the echo tail keeps the
range's own scale. Then theta takes one Kalman update from the range against the set's
distance before the range (the weighted mean over particles of the residual and of d,
each particle counted by the posterior probability that the range is a hit there, the
spread of d across the set added to the noise), moment-matched with "the range is no hit"
(theta unchanged) by the set's hit probability: an echo or an outlier barely moves theta,
and one that looked like a hit while theta was vague leaves its doubt in the covariance
(taken as a hit outright, NLOS echoes pulled the scale 0.4-0.9 % long for good on the
outliers world of bench/results/baselines.md).
The metric scale comes from odometry: ranges that disagree with how far the robot drove
pull the scale. This is the cheap form of the Rao-Blackwellised filter, which gives each
particle its own Kalman filter on theta ((1 + B)^2 numbers per particle updated per range:
an update cost 27x one without calibration; this adds a few vector operations per range).
It ignores the correlation between a particle's path and theta; measured against the
per-particle form on the Plaza runs and the simulated worlds it is as accurate (and, with
the echo tail kept at the range's scale, no longer drifts with NLOS echoes):
bench/results/baselines.md.

Offsets only where the data demand them. Shared by the set, theta cannot hold the
correlation between a particle's path and the offsets: estimated all along, the offsets took
up pose error early on (a scale and a common offset trading along the ranges' spread, NLOS
echoes, a beacon mounted elsewhere), and the set then tracked that for good (1.2-2.5x
iSAM2's RMSE on the simulated worlds with nothing to calibrate). So an offset estimated to
within ``offset_zero_sigmas`` range sigmas of 0 (known to half a sigma) is taken as 0:
theta conditioned on it, which also moves what correlates with it (the scale). A beacon's
offset is estimated again once the median of its recent residuals is far from 0 and their
spread small (a constant offset) and within a few prior sigmas (a larger one is no residual
on the board's offset); an estimated offset whose residuals spread widely, or whose recent
residuals stay far from 0 (its ranges rejected: the offset does not explain them), is dropped
(a beacon not where the deployment says: the error depends on where the robot is), and the
robust likelihood takes that beacon's ranges as outliers.

A scale error nobody configured (``adapt_scale_*``, the uncalibrated filter). Ranges a few
percent long make every range long in proportion; told a sigma far below that (1 cm for
ranges 5-20 cm long), the likelihood is 5-30 sigma peaked, no pose explains the ranges, the
set collapses on every update onto whichever pose splits the bias between the beacons it
heard last, and the injection's lost test fires on it (a model error, not a lost robot):
1.06-1.15x GTSAM iSAM2's RMSE on the simulated worlds told the same noise, 0.1-0.2 m off.
This is covariance matching (Mehra 1972) on a robust statistic of the innovations: their
median, so that outliers and NLOS echoes (a minority) do not move it, and only when they
are far beyond the configured sigma and of one sign across three beacons or more (what a
scale error does and a pose error does not), so that data the configured noise explains
never trigger it (the filter is then the same, draw for draw). The excess is taken as a
range scale error (sigma grows with the range): weighted so, ranges scaled by a common factor
are best explained near the true pose (a common relative error cannot be moved away), where
a constant sigma pulls towards the beacons whose ranges are shortest. Self-calibration
estimates the scale instead; a preset's ``scale_sigma`` covers what is expected.

KLD-sampling (Fox 2003) optionally adapts the particle count: the resampled set is as large
as needed for the KL divergence between sample and true posterior to stay below
``kld_epsilon`` with probability ``kld_quantile`` on a (x, y, theta) histogram.
"""

from __future__ import annotations

import bisect
import math
import statistics
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from scipy.special import ndtri

from beaconnav._types import BoolArray, Float32Array, FloatArray, IndexArray, UInt8Array
from beaconnav.geometry import wrap_angle
from beaconnav.localize import kernels
from beaconnav.localize.coverage import BeaconTable, Visibility
from beaconnav.localize.maps import FreeSpaceSampler, LocalizerMap
from beaconnav.localize.modes import detect_two_modes
from beaconnav.localize.motion import OdometryNoise, sample_composite, sample_motion
from beaconnav.localize.resample import RESAMPLERS
from beaconnav.localize.sensor import CoreShare, RangeLikelihoodTable, RangeNoise

InjectionProposal = Callable[[int, np.random.Generator], FloatArray]


@dataclass(frozen=True)
class LocalizerConfig:
    n_particles: int = 5000
    resampler: str = "systematic"
    resample_threshold: float = 0.5
    #: Regularised resampling after a collapse: when the effective sample size is below
    #: this fraction of the set and the belief is one cloud, the resampled copies are shrunk
    #: towards the weighted mean by sqrt(1 - h^2) and given Gaussian noise of h^2 times the
    #: weighted covariance, h the kernel bandwidth for that ESS (Musso, Oudjane, Le Gland
    #: 2001; the shrinkage of Liu and West 2001 keeps the mean and covariance). Without it
    #: the first ranges after a 30 s gap (ESS 82 of 5,000) leave copies of 391 poses, whose
    #: headings the motion noise of straight driving does not spread again: the cloud is
    #: narrower than the bound and wrong for seconds. Not while the belief is lost
    #: (:meth:`ParticleFilter.lost`): its covariance is then no kernel for the truth (a
    #: filter that lost track from its start, 1,000 particles, ended 1.8x farther off with
    #: it). At 0.1 it missed the first update's collapse from the start's prior (ESS 13 %
    #: of 1,000): a start 2.9 sigma off in heading kept no particle within 7 degrees of it
    #: and drifted 0.25 m off for 25 s with every range in the uniform floor
    #: (tests/host/localize/test_pcrb_bound.py's bench room, 10 s gap at 15-25 s, sim seed
    #: 8: RMSE 118 -> 7.3 mm at 0.2). 0: plain resampling.
    regularise_below_ess: float = 0.2
    odometry: OdometryNoise = field(default_factory=OdometryNoise)
    ranges: RangeNoise = field(default_factory=RangeNoise)
    #: Height of the robot's ultrasonic receiver; with the beacons' ``height_m`` it turns
    #: slant ranges into floor distances. None: ranges are taken as horizontal.
    receiver_height_m: float | None = None
    #: log-weight added to particles that the map says are inside walls.
    occupied_log_weight: float = math.log(1e-3)
    visibility_cell_m: float = 0.05
    # Augmented MCL (0 disables injection).
    #: Rates of the long- and short-term likelihood averages, per range.
    alpha_slow: float = 0.001
    alpha_fast: float = 0.05
    max_inject_fraction: float = 0.25
    #: Below this, 1 - w_fast / w_slow is noise of the likelihood average, not a kidnap.
    min_inject_fraction: float = 0.15
    #: Injection also needs the belief to have failed to explain at least
    #: ``inject_min_inconsistent`` of the last ``inject_window_updates`` updates with ranges
    #: (their ranges no likelier, per range, than twice the outlier floor), from two
    #: beacons or more: one range off, or one biased beacon, is not a
    #: kidnap. 0: the likelihood averages alone decide (plain augmented MCL).
    inject_window_updates: int = 8
    inject_min_inconsistent: int = 3
    # KLD-sampling.
    kld: bool = False
    kld_epsilon: float = 0.05
    kld_quantile: float = 0.99
    kld_bin_m: float = 0.05
    kld_bin_rad: float = math.radians(10.0)
    kld_min_particles: int = 500
    kld_max_particles: int = 100_000
    # Multi-modality test.
    mode_samples: int = 2000
    mode_min_mass: float = 0.1
    mode_min_separation_m: float = 0.1
    # Lateration: ranges "agree" when the fit's rms residual is within this many sigmas.
    lateration_agree_sigmas: float = 4.0
    #: Timeouts in a row from a beacon the filter thinks is visible before they are ignored.
    dead_beacon_timeouts: int = 6
    #: Heavy tail of the motion model: the chance that a prediction's translation (the
    #: odometry between two updates, at most runner.MOTION_PIECE_M) is wrong, for a
    #: particle: a wheel slipping as the robot stops, a reversal reported as forward travel.
    #: Such a particle's translation is off by N(0, (odometry_slip_sigma x its length)^2)
    #: along its direction of travel, so part of the set always covers an odometry failure
    #: that the Gaussian alphas call a 20-sigma event and the ranges pull the estimate back
    #: within seconds. None: DEFAULT_SLIP_PROBABILITY with self-calibration, 0 without it
    #: (uncalibrated, the odometry is what holds a range scale error off, and a looser
    #: motion model lets it in); 0: a Gaussian motion model. bench/results/baselines.md.
    odometry_slip_probability: float | None = None
    odometry_slip_sigma: float = 1.0
    # Self-calibration (range scale and per-beacon offsets, one estimate for the set).
    calibrate: bool = False
    scale_prior_sigma: float = 0.1
    #: The board applies the offset it was configured with, so the host's is a residual:
    #: a few centimetres (an SRF04 burst detected a cycle late is 8.6 mm). 0.1 let early
    #: NLOS echoes and a moved beacon's ranges into the offsets (bench/results/baselines.md).
    offset_prior_sigma_m: float = 0.03
    #: Offsets only where the data demand them (module doc). A beacon's estimated offset
    #: within ``offset_zero_sigmas`` range sigmas of 0, known to half a sigma, is taken as
    #: 0 (theta conditioned on it) and no longer estimated; such an offset is estimated again
    #: (prior 0 +- offset_prior_sigma_m) once the median of the beacon's last
    #: ``offset_window_ranges`` residuals is ``offset_unlock_sigmas`` sigmas or more from 0
    #: and their spread (1.4826 MAD) is within ``offset_spread_sigmas``: a constant offset.
    #: An estimated offset whose residuals spread by more than ``offset_drop_sigmas`` (a
    #: beacon mounted elsewhere than the deployment says: the error depends on where the
    #: robot is) is dropped (0, not estimated), and the robust likelihood takes its ranges
    #: as outliers. offset_zero_sigmas 0: every offset estimated all along.
    offset_zero_sigmas: float = 1.0
    offset_unlock_sigmas: float = 1.5
    offset_spread_sigmas: float = 1.5
    offset_drop_sigmas: float = 3.0
    offset_window_ranges: int = 30
    #: Range noise that the data show is larger than configured, in proportion to the range
    #: (uncalibrated filter only, ranges without their own sigma; module doc "A scale error
    #: nobody configured"). Each range's innovation is taken against the distance from the
    #: set's last estimate moved by the odometry since, before the range is weighed. When
    #: over the last ``adapt_scale_window_ranges`` ranges its robust RMS (median |z| /
    #: 0.6745) is ``adapt_scale_sigmas`` configured sigmas or more, and the innovations are of
    #: one sign (``adapt_scale_one_sign`` of them, and the median of every beacon heard, three
    #: or more: a pose error makes beacons on opposite sides long and short), the robust RMS of
    #: innovation / distance, at most ``adapt_scale_max``, is a range scale error added to
    #: sigma in quadrature (as ``ranges.scale_sigma``; the echo tail keeps the configured
    #: sigma). Once taken up it is re-estimated per range and kept while the innovations stay
    #: that large. 0: off.
    adapt_scale_sigmas: float = 5.0
    adapt_scale_window_ranges: int = 20
    adapt_scale_max: float = 0.25
    adapt_scale_one_sign: float = 0.7
    #: An estimated offset is also dropped, before its window is full, once the median of at
    #: least this many of its beacon's recent residuals (against the offset as estimated) is
    #: more than ``offset_drop_sigmas`` sigmas from 0: its ranges are rejected, so the offset
    #: does not explain them, and waiting for the full window let a moved beacon's offset
    #: absorb its ranges once their residual drifted within reach (bench "beacon 3 mounted
    #: 0.35 m off", world 0: -17 -> -161 mm at 10.5-11.75 s, the drop at 11.75 s).
    #: >= offset_window_ranges: only the full window's spread test.
    offset_drop_min_ranges: int = 10
    #: A fixed offset is estimated again only if the median that unlocks it is within this
    #: many ``offset_prior_sigma_m`` of 0: a larger one is no residual on the board's own
    #: offset but a beacon not where the deployment says, whose residuals held still for a
    #: window (tests/host/localize/test_calibration.py, world seed 3: -0.31 m taken up at 66 s).
    offset_unlock_max_prior_sigmas: float = 3.0

    @property
    def slip_probability(self) -> float:
        """``odometry_slip_probability`` with None resolved."""
        if self.odometry_slip_probability is not None:
            return self.odometry_slip_probability
        return DEFAULT_SLIP_PROBABILITY if self.calibrate else 0.0

    def __post_init__(self) -> None:
        if self.resampler not in RESAMPLERS:
            raise ValueError(
                f"unknown resampler {self.resampler!r}; choose one of {sorted(RESAMPLERS)}"
            )
        if self.n_particles < 1:
            raise ValueError("n_particles must be at least 1")
        slip = self.slip_probability
        if not 0.0 <= slip <= 1.0 or self.odometry_slip_sigma < 0.0:
            raise ValueError("odometry_slip_probability must be in [0, 1], slip sigma >= 0")
        if self.inject_window_updates < 1 or self.inject_min_inconsistent < 0:
            raise ValueError("inject_window_updates must be >= 1, inject_min_inconsistent >= 0")
        if self.offset_window_ranges < 2 or self.offset_zero_sigmas < 0.0:
            raise ValueError("offset_window_ranges must be >= 2, offset_zero_sigmas >= 0")
        if self.adapt_scale_window_ranges < 2 or self.adapt_scale_sigmas < 0.0:
            raise ValueError("adapt_scale_window_ranges must be >= 2, adapt_scale_sigmas >= 0")
        if self.adapt_scale_max < 0.0 or not 0.0 <= self.adapt_scale_one_sign <= 1.0:
            raise ValueError("adapt_scale_max must be >= 0, adapt_scale_one_sign in [0, 1]")
        if self.offset_drop_min_ranges < 1:
            raise ValueError("offset_drop_min_ranges must be >= 1")


#: median |N(0, 1)|: a median absolute value over it is a robust RMS.
_MAD_TO_SIGMA = 0.6744897501960817

#: odometry_slip_probability when it is None and the filter calibrates (Plaza1: max error
#: 1.74-1.98 -> 1.31-1.36 m, RMSE 0.38 -> 0.31 m; bench/results/baselines.md).
DEFAULT_SLIP_PROBABILITY = 0.05


def _log_pair(if_hidden: float, if_visible: float) -> tuple[float, float]:
    """(log if_hidden, log if_visible) rounded to single precision like the log rasters."""
    logs = np.log(np.array([if_hidden, if_visible], dtype=np.float64)).astype(np.float32)
    return float(logs[0]), float(logs[1])


@dataclass(frozen=True)
class PoseEstimate:
    t_s: float
    x_m: float
    y_m: float
    theta_rad: float
    covariance: FloatArray
    ess: float
    multimodal: bool
    n_particles: int
    injected: int = 0

    def to_json_dict(self) -> dict[str, Any]:
        return {
            "t": round(self.t_s, 6),
            "x": round(self.x_m, 6),
            "y": round(self.y_m, 6),
            "theta_deg": round(math.degrees(self.theta_rad), 4),
            "cov": [[float(f"{value:.6g}") for value in row] for row in self.covariance],
            "ess": round(self.ess, 2),
            "multimodal": self.multimodal,
        }


class SortedWindow:
    """The last ``size`` values, also kept sorted: the median of a window after each new
    value without sorting it again (a range's innovation, once per range)."""

    def __init__(self, size: int) -> None:
        self._values: deque[float] = deque(maxlen=size)
        self._sorted: list[float] = []

    def __len__(self) -> int:
        return len(self._values)

    def append(self, value: float) -> None:
        if len(self._values) == self._values.maxlen:
            del self._sorted[bisect.bisect_left(self._sorted, self._values[0])]
        self._values.append(value)
        bisect.insort(self._sorted, value)

    def clear(self) -> None:
        self._values.clear()
        self._sorted.clear()

    def median(self) -> float:
        """``statistics.median`` of the window (the mean of the middle two if even)."""
        middle, odd = divmod(len(self._sorted), 2)
        if odd:
            return self._sorted[middle]
        return (self._sorted[middle - 1] + self._sorted[middle]) / 2


class ParticleFilter:
    """``state`` is ``(3, n)`` (rows x_m, y_m, theta_rad: contiguous rows keep numpy fast);
    ``poses`` is the same data as ``(n, 3)``."""

    def __init__(
        self,
        beacons: BeaconTable,
        area: LocalizerMap,
        config: LocalizerConfig,
        rng: np.random.Generator,
        visibility: Visibility | None = None,
    ) -> None:
        self.beacons = beacons
        self.area = area
        self.config = config
        self.rng = rng
        self.visibility = (
            visibility
            if visibility is not None
            else Visibility(beacons, area, config.visibility_cell_m)
        )
        self._resample = RESAMPLERS[config.resampler]
        self._table = RangeLikelihoodTable(config.ranges)
        noise = config.ranges
        self._log_detect = self.visibility.log_probability_raster(
            noise.p_detect_hidden, noise.p_detect_visible
        )
        self._log_miss = self.visibility.log_probability_raster(
            1.0 - noise.p_detect_hidden, 1.0 - noise.p_detect_visible
        )
        # The rasters' two values (single precision, as the rasters hold them), by visibility.
        self._log_detect_values = _log_pair(noise.p_detect_hidden, noise.p_detect_visible)
        self._log_miss_values = _log_pair(1.0 - noise.p_detect_hidden, 1.0 - noise.p_detect_visible)
        receiver = config.receiver_height_m
        height = beacons.height_m - receiver if receiver is not None else 0.0 * beacons.height_m
        self._height_sq = height * height
        self.state = np.zeros((3, config.n_particles))
        #: Mean (1 + B) and covariance (1 + B, 1 + B) of the calibration (scale, offset of
        #: each beacon index), one for the whole set; empty unless ``config.calibrate``.
        self.calib_mean: FloatArray = np.zeros(0)
        self.calib_cov: FloatArray = np.zeros((0, 0))
        #: Per beacon index: is its offset estimated (``offset_zero_sigmas``), and its recent
        #: residuals against the calibrated distance to the set's mean.
        self.offset_free: BoolArray = np.zeros(0, dtype=bool)
        self._offset_residuals: list[deque[float]] = []
        if config.calibrate:
            self.calib_mean, self.calib_cov = self._calibration_prior()
        self.log_w = np.zeros(config.n_particles)
        self._log_sum = math.log(config.n_particles)
        #: A constant part of every log-weight not yet added to ``log_w`` (detection terms
        #: that are the same for the whole set): only the evidence sees it.
        self._log_w_offset = 0.0
        self._cells: IndexArray | None = None
        self._xy32: tuple[Float32Array, Float32Array] | None = None
        self._box: tuple[int, int, int, int] | None = None
        self._uniform: dict[int, float | None] = {}
        self.w_slow = 0.0
        self.w_fast = 0.0
        #: The averages before bias correction, and the ranges they have seen.
        self._w_slow_raw = 0.0
        self._w_fast_raw = 0.0
        self._ranges_averaged = 0
        self._batch_ranges = 0
        self._batch_miss_evidence = 0.0
        self._batch_log_sigma = 0.0
        self._batch_indices: set[int] = set()
        #: Per range of the open update, the core's share of its likelihood per particle
        #: (a table lookup deferred, or the calibrated path's array; None: out of 0..z_max).
        self._batch_core: list[CoreShare | Float32Array | None] = []
        #: Per recent update with ranges: (ranges inconsistent with the belief?, beacons).
        self._consistency: deque[tuple[bool, frozenset[int]]] = deque(
            maxlen=config.inject_window_updates
        )
        self.resample_count = 0
        self.injected_total = 0
        self._free_space: FreeSpaceSampler | None = None
        #: log p(z | earlier measurements) per range of the last finished update (the mean
        #: over its ranges; None when it had none): how well the belief explained them.
        self.last_range_evidence: float | None = None
        #: The set's estimate (x_m, y_m, theta_rad) of the last update moved by the odometry
        #: since (None before the first); the recent ranges' innovations against it, in
        #: configured sigmas and relative to the range; the extra scale error they show.
        self._tracked_pose: tuple[float, float, float] | None = None
        window = config.adapt_scale_window_ranges
        self._innovation_sigmas = SortedWindow(window)
        self._innovation_relative: deque[float] = deque(maxlen=window)
        self._innovation_beacons: deque[int] = deque(maxlen=window)
        self.adapted_scale_sigma = 0.0
        #: Ranges of the last finished update that the robust mixture's tail (echo or
        #: outlier) explains more than the sensor's core, under the posterior weights.
        self.last_ranges_rejected = 0

    # ------------------------------------------------------------------ initialisation
    @property
    def n(self) -> int:
        return int(self.state.shape[1])

    @property
    def poses(self) -> FloatArray:
        view: FloatArray = self.state.T
        return view

    def _calibration_prior(self) -> tuple[FloatArray, FloatArray]:
        """theta's prior (every offset estimated), and each beacon's residual window."""
        dimension = 1 + len(self.beacons)
        mean = np.zeros(dimension)
        mean[0] = 1.0
        variances = np.full(dimension, self.config.offset_prior_sigma_m**2)
        variances[0] = self.config.scale_prior_sigma**2
        self.offset_free = np.ones(len(self.beacons), dtype=bool)
        window = self.config.offset_window_ranges
        self._offset_residuals = [deque(maxlen=window) for _ in range(len(self.beacons))]
        return mean, np.diag(variances)

    def _select_offset(self, index: int, residual_m: float, sigma_m: float) -> None:
        """Offsets only where the data demand them (``offset_zero_sigmas``)."""
        cfg = self.config
        if cfg.offset_zero_sigmas <= 0.0:
            return
        column = 1 + index
        mean, cov = self.calib_mean, self.calib_cov
        recent = self._offset_residuals[index]
        recent.append(residual_m)
        full = len(recent) == cfg.offset_window_ranges
        median = spread = 0.0
        if (
            self.offset_free[index]
            and cfg.offset_drop_min_ranges <= len(recent)
            and not full
            and abs(statistics.median(recent)) > cfg.offset_drop_sigmas * sigma_m
        ):
            # Its ranges are not explained by the offset as estimated (they are rejected):
            # dropped now, before their residual drifts within reach and the offset takes
            # them up (a beacon mounted elsewhere; the full window's spread test comes later).
            self._fix_offset(index)
            return
        if full:
            # statistics, not numpy: on 30 values np.median costs ~40 us of overhead per call,
            # ~13x this, twice per range on the hot path.
            median = statistics.median(recent)
            spread = 1.4826 * statistics.median([abs(value - median) for value in recent])
        if self.offset_free[index]:
            variance = float(cov[column, column])
            if abs(mean[column]) <= cfg.offset_zero_sigmas * sigma_m and variance <= (
                0.25 * sigma_m * sigma_m
            ):
                # Take it as 0: theta conditioned on offset_b = 0 (a noiseless
                # pseudo-measurement), which also moves whatever correlates with it.
                gain = cov[:, column] / variance
                mean -= gain * mean[column]
                cov -= np.multiply.outer(gain, cov[column, :])
                self._fix_offset(index)
            elif full and spread > cfg.offset_drop_sigmas * sigma_m:
                # No constant offset explains it: dropped, not conditioned on (the offset it
                # had absorbed is no evidence about the scale).
                self._fix_offset(index)
        elif (
            full
            and abs(median) >= cfg.offset_unlock_sigmas * sigma_m
            and abs(median) <= cfg.offset_unlock_max_prior_sigmas * cfg.offset_prior_sigma_m
            and spread <= cfg.offset_spread_sigmas * sigma_m
        ):
            mean[column] += median
            cov[column, column] = cfg.offset_prior_sigma_m**2
            self.offset_free[index] = True
            recent.clear()

    def _fix_offset(self, index: int) -> None:
        """Offset ``index`` no longer estimated: 0, uncorrelated, zero variance."""
        column = 1 + index
        self.calib_mean[column] = 0.0
        self.calib_cov[column, :] = 0.0
        self.calib_cov[:, column] = 0.0
        self.offset_free[index] = False
        self._offset_residuals[index].clear()

    def _reset(self, poses: FloatArray) -> None:
        self.state = np.ascontiguousarray(np.asarray(poses, dtype=np.float64).T)
        if self.config.calibrate:
            self.calib_mean, self.calib_cov = self._calibration_prior()
        self.log_w = np.zeros(self.n)
        self._log_sum = math.log(self.n)
        self._log_w_offset = 0.0
        self._moved()
        self.w_slow = 0.0
        self.w_fast = 0.0
        self._w_slow_raw = 0.0
        self._w_fast_raw = 0.0
        self._ranges_averaged = 0
        self._consistency.clear()
        self._tracked_pose = None
        self._innovation_sigmas.clear()
        self._innovation_relative.clear()
        self._innovation_beacons.clear()
        self.adapted_scale_sigma = 0.0
        self._batch_core = []

    def init_gaussian(self, mean: tuple[float, float, float], covariance: FloatArray) -> None:
        poses = self.rng.multivariate_normal(np.asarray(mean), covariance, self.config.n_particles)
        poses[:, 2] = wrap_angle(poses[:, 2])
        self._reset(poses)
        self._tracked_pose = (float(mean[0]), float(mean[1]), float(mean[2]))

    def free_space(self) -> FreeSpaceSampler:
        if self._free_space is None:
            self._free_space = FreeSpaceSampler(self.area, self.config.visibility_cell_m)
        return self._free_space

    def uniform_poses(self, count: int) -> FloatArray:
        xy = self.free_space().sample(count, self.rng)
        theta = self.rng.uniform(-math.pi, math.pi, count)
        return np.column_stack((xy, theta))

    def init_uniform(self) -> None:
        """Global initialisation: uniform over the map's free space, any heading."""
        self._reset(self.uniform_poses(self.config.n_particles))

    def init_poses(self, poses: FloatArray) -> None:
        self._reset(poses)

    # ------------------------------------------------------------------ prediction
    def predict(
        self, increment: tuple[float, float, float], covariance: FloatArray | None = None
    ) -> None:
        """Apply one robot-frame odometry increment ``(dx_m, dy_m, dtheta_rad)``; with
        ``covariance``, several composed ones (see :func:`~beaconnav.motion.accumulate`)."""
        xy32 = None
        if covariance is None:
            xy32 = sample_motion(self.state, increment, self.config.odometry, self.rng)
        else:
            sample_composite(self.state, increment, covariance, self.rng)
        if self._tracked_pose is not None:
            x, y, theta = self._tracked_pose
            dx, dy, dtheta = increment
            cos, sin = math.cos(theta), math.sin(theta)
            self._tracked_pose = (x + cos * dx - sin * dy, y + sin * dx + cos * dy, theta + dtheta)
        self._moved()
        self._xy32 = xy32
        self._slip(increment)
        everywhere = self.visibility.free_in_box(self.cell_box())
        if everywhere is True:
            return  # every particle's cell is free
        if everywhere is False:
            self._log_w_offset += self.config.occupied_log_weight
            return
        free = self.visibility.free_cells(self.cells())
        if not free.all():
            self.log_w[~free] += self.config.occupied_log_weight

    def _slip(self, increment: tuple[float, float, float]) -> None:
        """The motion model's heavy tail (``odometry_slip_probability``): a share of the
        particles gets a translation error of ``odometry_slip_sigma`` times the increment's
        length along its direction of travel."""
        trans_m = math.hypot(increment[0], increment[1])
        probability = self.config.slip_probability
        if probability <= 0.0 or trans_m <= 0.0:
            return
        count = int(self.rng.binomial(self.n, probability))
        if count == 0:
            return
        chosen = self.rng.integers(0, self.n, count)  # one drawn twice slips once
        error = self.rng.standard_normal(count)
        error *= self.config.odometry_slip_sigma * trans_m
        direction = self.state[2, chosen] - increment[2] + math.atan2(increment[1], increment[0])
        self.state[0, chosen] += error * np.cos(direction)
        self.state[1, chosen] += error * np.sin(direction)
        if self._xy32 is not None:  # the motion's single-precision copies, where they moved
            self._xy32[0][chosen] = self.state[0, chosen]
            self._xy32[1][chosen] = self.state[1, chosen]

    def _moved(self) -> None:
        """The particles moved (or were replaced): forget what was derived from positions."""
        self._cells = None
        self._xy32 = None
        self._box = None
        self._uniform = {}

    def cell_box(self) -> tuple[int, int, int, int]:
        """The raster rows and columns the particles occupy (see ``Visibility.cell_box``)."""
        if self._box is None:
            x32, y32 = self.xy32()
            self._box = self.visibility.cell_box(x32, y32)
        return self._box

    def _detect_log(self, index: int) -> float | None:
        """log p(detect) of beacon ``index`` if it is one value for every particle (the set
        sits in cells that all see the beacon, or none does): one number instead of a lookup
        per particle. None when it varies."""
        if index not in self._uniform:
            visible = self.visibility.visible_in_box(index, self.cell_box())
            self._uniform[index] = None if visible is None else self._log_detect_values[visible]
        return self._uniform[index]

    def xy32(self) -> tuple[Float32Array, Float32Array]:
        """Single-precision copies of the particle positions for the measurement hot path.

        Made once per prediction and shared by every beacon of the update: differences of
        metres at 1e-7 relative precision are micrometres, far below any range noise, and
        float32 arithmetic is several times faster on large particle sets.
        """
        if self._xy32 is None:
            self._xy32 = (self.state[0].astype(np.float32), self.state[1].astype(np.float32))
        return self._xy32

    def cells(self) -> IndexArray:
        if self._cells is None:
            x32, y32 = self.xy32()
            self._cells = self.visibility.cells(x32, y32)
        return self._cells

    # ------------------------------------------------------------------ measurements
    def predicted_range(self, index: int) -> Float32Array:
        """Range from beacon ``index`` to every particle (float32, see :meth:`xy32`)."""
        x32, y32 = self.xy32()
        squared = x32 - np.float32(self.beacons.x_m[index])
        squared *= squared
        dy = y32 - np.float32(self.beacons.y_m[index])
        dy *= dy
        squared += dy
        if self._height_sq[index] != 0.0:
            squared += np.float32(self._height_sq[index])
        predicted: Float32Array = np.sqrt(squared, out=squared)
        return predicted

    def visible(self, index: int) -> UInt8Array:
        """1 where beacon ``index`` is visible from the particle, else 0."""
        return self.visibility.visible_cells(index, self.cells())

    def _add_detection(self, index: int) -> None:
        """Weight by p(detect) of beacon ``index`` (a constant goes to the offset)."""
        detect = self._detect_log(index)
        if detect is None:
            self.log_w += self._log_detect[index].take(self.cells())
        else:
            self._log_w_offset += detect

    def _add_log_likelihood(self, log_likelihood: FloatArray) -> None:
        """Weight by a likelihood. Normalisation (one exp over all particles) is left to
        :meth:`finish_update`: log-weights of a few updates cannot overflow a float64."""
        self.log_w += log_likelihood

    def _normalise(self) -> tuple[float, float, FloatArray]:
        """Subtract the maximum log-weight; returns log(sum of weights) before and after,
        and the normalised weights.

        One exponential, in single precision (4x faster; weights below e^-87 of the best
        particle's underflow to 0, which no estimate or resampling can tell from e^-87)."""
        offset = self._log_w_offset
        self._log_w_offset = 0.0
        weights = np.empty(self.n)
        peak, total = kernels.normalise(self.log_w, weights)  # log_w -= peak, in place
        if not math.isfinite(peak):
            # Cannot happen with the likelihood floor; recover rather than divide by zero.
            self.log_w = np.zeros(self.n)
            return math.log(self.n), math.log(self.n), np.full(self.n, 1.0 / self.n)
        log_sum = math.log(total)
        return peak + offset + log_sum, log_sum, weights

    def range_log_likelihood(
        self, index: int, range_m: float, sigma_m: float | None = None
    ) -> FloatArray:
        """log p(range | particle) for beacon ``index`` (tabulated mixture + detection);
        ``sigma_m`` replaces the noise model's sigma for this range."""
        log_likelihood = self._table.log_likelihood(range_m, self.predicted_range(index), sigma_m)
        detect = self._detect_log(index)
        if detect is None:
            log_likelihood += self._log_detect[index].take(self.cells())
        else:
            log_likelihood += detect
        return log_likelihood

    def update_range(self, index: int, range_m: float, sigma_m: float | None = None) -> None:
        """Weight by one range from beacon ``index``."""
        ranges = self.config.ranges
        if sigma_m is not None:
            sigma = sigma_m
        else:
            # Self-calibration estimates the scale: its hit sigma leaves the scale error out.
            sigma = (
                ranges.hit_sigma_at(range_m) if self.config.calibrate else ranges.sigma_at(range_m)
            )
        excess = 0.0
        if sigma_m is None and not self.config.calibrate and self.config.adapt_scale_sigmas > 0:
            excess = self.adapted_scale_sigma
            self._adapt_scale(index, range_m, sigma)
            if excess > 0.0:
                sigma = math.hypot(sigma, excess * range_m)
        if self.config.calibrate:
            self._add_log_likelihood(self._calibrated_update(index, range_m, sigma))
        else:
            beacon_xy = (float(self.beacons.x_m[index]), float(self.beacons.y_m[index]))
            core = self._table.add_lookup(
                self.log_w,
                range_m,
                self.xy32(),
                beacon_xy,
                float(self._height_sq[index]),
                sigma_m,
                excess,
            )
            self._batch_core.append(core)
            self._add_detection(index)
        self._batch_ranges += 1
        self._batch_log_sigma += math.log(max(sigma, 1e-6))
        self._batch_indices.add(index)

    def _adapt_scale(self, index: int, range_m: float, sigma_m: float) -> None:
        """Record this range's innovation against the tracked estimate and update
        ``adapted_scale_sigma`` from the window (``LocalizerConfig.adapt_scale_sigmas``)."""
        if self._tracked_pose is None:
            return
        x, y, _theta = self._tracked_pose
        distance = math.sqrt(
            (x - float(self.beacons.x_m[index])) ** 2
            + (y - float(self.beacons.y_m[index])) ** 2
            + float(self._height_sq[index])
        )
        residual = range_m - distance
        self._innovation_sigmas.append(abs(residual) / sigma_m)
        self._innovation_relative.append(residual / max(distance, 0.1))
        self._innovation_beacons.append(index)
        cfg = self.config
        window = self._innovation_relative
        if len(window) < cfg.adapt_scale_window_ranges:
            return
        scale = 0.0
        large = self._innovation_sigmas.median() / _MAD_TO_SIGMA >= cfg.adapt_scale_sigmas
        # Taken up when the innovations are of one sign (a scale error makes every range
        # long, or every one short); kept while they stay that large.
        if large and (self.adapted_scale_sigma > 0.0 or self._one_sign()):
            rms = math.sqrt(statistics.median([e * e for e in window])) / _MAD_TO_SIGMA
            scale = min(rms, cfg.adapt_scale_max)
        self.adapted_scale_sigma = scale

    def _one_sign(self) -> bool:
        """Are the window's innovations of one sign: that share of them, and the median of
        each beacon's (three beacons or more)? A pose error makes the ranges from beacons on
        opposite sides long and short; a scale error makes them all long, or all short."""
        window = self._innovation_relative
        longer = sum(1 for e in window if e > 0.0)
        if max(longer, len(window) - longer) < self.config.adapt_scale_one_sign * len(window):
            return False
        by_beacon: dict[int, list[float]] = {}
        for index, relative in zip(self._innovation_beacons, window, strict=True):
            by_beacon.setdefault(index, []).append(relative)
        if len(by_beacon) < 3:
            return False
        signs = {statistics.median(values) > 0.0 for values in by_beacon.values()}
        return len(signs) == 1

    def _calibrated_update(self, index: int, range_m: float, sigma_m: float) -> FloatArray:
        """Marginal log-likelihood per particle, and theta's Kalman update (module doc)."""
        noise = self.config.ranges
        # Single precision per particle (as the table path, see xy32); theta in double.
        f32 = np.float32
        distance = self.predicted_range(index)
        mean = self.calib_mean
        cov = self.calib_cov
        column = 1 + index
        # h P h^T for h = (d, e_b), per particle.
        hph = (f32(cov[0, 0]) * distance + f32(2.0 * cov[0, column])) * distance
        hph += f32(cov[column, column])
        measurement_var = sigma_m * sigma_m
        variance = hph + f32(measurement_var)
        residual = f32(range_m - mean[column]) - f32(mean[0]) * distance
        std = np.sqrt(variance)
        hit = np.exp(f32(-0.5) * residual * residual / variance)
        hit *= f32(noise.w_hit / math.sqrt(2.0 * math.pi))
        hit /= std
        density = hit + f32(noise.outlier_density())
        if noise.w_nlos > 0.0:
            # The echo tail keeps the range's own scale (tail_scale_sigmas * sigma): widened
            # by theta's vague prior it would flatten, and every echo would look like a hit
            # that pulls the scale up (echoes are only ever longer).
            tail_m = noise.tail_scale_sigmas * sigma_m
            tail = np.exp(np.maximum(residual, f32(0.0)) * f32(-1.0 / tail_m))
            tail *= f32(noise.w_nlos / tail_m)
            tail *= residual >= 0.0
            density += tail
        log_likelihood: FloatArray = np.log(density).astype(np.float64)
        # Weight of each particle in theta's update: its weight before this range times the
        # probability that the range is a hit there.
        weights = np.exp((self.log_w - float(np.max(self.log_w))).astype(f32))
        prior_sum = float(weights.sum())
        # The residual against the set before this range, outliers and all.
        self._select_offset(index, float(np.einsum("i,i", weights, residual)) / prior_sum, sigma_m)
        core_share = hit / density
        self._batch_core.append(core_share)
        weights *= core_share
        weights_sum = float(weights.sum())
        hit_probability = weights_sum / prior_sum
        if hit_probability > 1e-6:
            weights /= weights_sum
            residual_bar = float(np.einsum("i,i", weights, residual))
            d_bar = float(np.einsum("i,i", weights, distance))
            spread = distance - d_bar
            d_var = float(np.einsum("i,i", weights, spread * spread))
            ph = cov[:, 0] * d_bar + cov[:, column]
            # The Kalman update given that the range is a hit (the residual and d averaged
            # as a hit would have them), collapsed with "no hit" (theta unchanged) by the
            # hit probability: a Gaussian-sum moment match. While theta is vague an NLOS
            # echo's excess is within the scale's prior spread, so it looks like a hit;
            # taken as one outright, it shrank the covariance around a scale pulled long.
            # The mixture's spread term keeps that doubt for later ranges to settle.
            innovation_var = (
                float(ph[0] * d_bar + ph[column]) + measurement_var + mean[0] * mean[0] * d_var
            )
            step = ph * (residual_bar / innovation_var)
            mean += hit_probability * step
            cov -= hit_probability * np.multiply.outer(ph, ph) / innovation_var
            cov += hit_probability * (1.0 - hit_probability) * np.multiply.outer(step, step)
        detect = self._detect_log(index)
        if detect is None:
            log_likelihood += self._log_detect[index].take(self.cells())
        else:
            log_likelihood += detect
        return log_likelihood

    def calibration_estimate(self) -> tuple[FloatArray, FloatArray]:
        """Mean and covariance of theta = (scale, offset per beacon index)."""
        if not self.config.calibrate:
            raise ValueError("the filter does not calibrate (LocalizerConfig.calibrate)")
        return self.calib_mean.copy(), self.calib_cov.copy()

    def update_miss(self, index: int) -> float:
        """Weight by a timeout from beacon ``index``; returns P(visible) before it.

        The timeout's own evidence, log p(timeout | earlier measurements), is kept apart so
        that the augmented-MCL average stays a pure range likelihood: a miss is a
        probability, a range a density, and how many misses an update holds would otherwise
        make the average jump.
        """
        p_visible = self.probability_visible(index)
        noise = self.config.ranges
        p_miss = (1.0 - noise.p_detect_visible) * p_visible + (1.0 - noise.p_detect_hidden) * (
            1.0 - p_visible
        )
        self._batch_miss_evidence += math.log(max(p_miss, 1e-300))
        visible = self.visibility.visible_in_box(index, self.cell_box())
        if visible is None:
            self._add_log_likelihood(self._log_miss[index].take(self.cells()))
        else:
            self._log_w_offset += self._log_miss_values[visible]
        return p_visible

    def probability_visible(self, index: int) -> float:
        return float(np.einsum("i,i", self.weights(), self.visible(index).astype(np.float64)))

    # ------------------------------------------------------------------ estimate / resample
    def weights(self) -> FloatArray:
        shifted = self.log_w - float(np.max(self.log_w))
        weights: FloatArray = np.exp(shifted, out=shifted)
        weights /= float(weights.sum())
        return weights

    def estimate(self, t_s: float, weights: FloatArray | None = None) -> PoseEstimate:
        w = self.weights() if weights is None else weights
        x, y, theta = self.state
        near, mean_theta = kernels.circular_mean_near(w, theta)
        if not near:  # headings beyond kernels.NEAR_RAD of the first: float32 trig
            theta32 = theta.astype(np.float32)
            mean_theta = math.atan2(
                float(np.einsum("i,i", w, np.sin(theta32).astype(np.float64))),
                float(np.einsum("i,i", w, np.cos(theta32).astype(np.float64))),
            )
        mean_x, mean_y, covariance, sum_w2 = kernels.weighted_moments(w, x, y, theta, mean_theta)
        return PoseEstimate(
            t_s=t_s,
            x_m=mean_x,
            y_m=mean_y,
            theta_rad=mean_theta,
            covariance=covariance,
            ess=1.0 / sum_w2,  # resample.effective_sample_size
            multimodal=self._multimodal(w, covariance),
            n_particles=self.n,
        )

    def _multimodal(self, weights: FloatArray, covariance: FloatArray) -> bool:
        cfg = self.config
        # Two parts with masses m, 1 - m (m >= min_mass) whose means are D >= min_separation
        # apart put at least m (1 - m) D^2 of variance on the axis joining them, so a cloud
        # whose largest position variance is below that cannot pass the test: skip it (the
        # usual case while tracking, and the expensive part of an update otherwise).
        floor = cfg.mode_min_mass * (1.0 - cfg.mode_min_mass) * cfg.mode_min_separation_m**2
        a, b, c = float(covariance[0, 0]), float(covariance[0, 1]), float(covariance[1, 1])
        largest = 0.5 * (a + c) + math.hypot(0.5 * (a - c), b)  # of the 2x2 position block
        if largest < floor:
            return False
        return detect_two_modes(
            self.poses[:, :2],
            weights,
            self.rng,
            samples=cfg.mode_samples,
            min_mass=cfg.mode_min_mass,
            min_separation_m=cfg.mode_min_separation_m,
        ).multimodal

    @property
    def outlier_log_density(self) -> float:
        """log of twice the outlier floor: an update whose ranges' evidence log p(z | past)
        is below it (per range) was explained no better than by outliers (:meth:`lost`)."""
        return math.log(2.0 * self.config.ranges.outlier_density())

    def lost(self) -> bool:
        """Did the belief fail to explain enough recent ranges, from two beacons or more?"""
        needed = self.config.inject_min_inconsistent
        if needed == 0:
            return True
        bad = [beacons for inconsistent, beacons in self._consistency if inconsistent]
        return len(bad) >= needed and len(frozenset().union(*bad)) >= 2

    def inject_fraction(self) -> float:
        if self.config.alpha_fast <= 0.0 or self.w_slow <= 0.0 or not self.lost():
            return 0.0
        return min(self.config.max_inject_fraction, max(0.0, 1.0 - self.w_fast / self.w_slow))

    def _track_likelihood(self, evidence: float) -> None:
        """Update w_slow / w_fast from this update's evidence log p(ranges | past)."""
        ranges = self._batch_ranges
        range_evidence = evidence - self._batch_miss_evidence
        log_sigma = self._batch_log_sigma
        self._batch_ranges = 0
        self._batch_miss_evidence = 0.0
        self._batch_log_sigma = 0.0
        indices = frozenset(self._batch_indices)
        self._batch_indices = set()
        if ranges == 0:
            self.last_range_evidence = None
            return
        per_range = range_evidence / ranges
        self.last_range_evidence = per_range
        self._consistency.append((per_range < self.outlier_log_density, indices))
        relative = per_range + log_sigma / ranges + 0.5 * math.log(2.0 * math.pi)
        w_avg = math.exp(min(max(relative, -300.0), 300.0))
        # Exponential averages from 0, divided by the weight they have gathered (the
        # bias correction): early on each is the plain mean of the updates so far, later the
        # usual moving average. Seeded with the first update's value instead, w_slow kept
        # that one update for 1 / alpha_slow ranges: from a start known exactly (every
        # particle on the truth) it was above anything tracking sees later, so a burst of
        # outliers looked like a kidnap; from a start far off it was so low that a filter
        # holding a wrong heading could not inject.
        self._ranges_averaged += ranges
        self._w_slow_raw, self.w_slow = self._averaged(
            self._w_slow_raw, self.config.alpha_slow, ranges, w_avg
        )
        self._w_fast_raw, self.w_fast = self._averaged(
            self._w_fast_raw, self.config.alpha_fast, ranges, w_avg
        )

    def _averaged(self, raw: float, alpha: float, ranges: int, w_avg: float) -> tuple[float, float]:
        """(raw, bias-corrected) average after ``ranges`` more ranges at rate ``alpha``."""
        if alpha <= 0.0:
            # A rate of 0: the average never moves from the first update's value.
            value = w_avg if self._ranges_averaged == ranges else raw
            return value, value
        raw += (1.0 - (1.0 - alpha) ** ranges) * (w_avg - raw)
        return raw, raw / (1.0 - (1.0 - alpha) ** self._ranges_averaged)

    def _count_rejected(self, weights: FloatArray) -> int:
        """How many of the update's ranges the tail explains more than the core: the core's
        share of each range's likelihood (w_hit N / the mixture, per particle) averaged under
        the posterior ``weights`` below 1/2. Per range, so one outlier among good ranges of
        the same update is rejected alone; one lookup and one dot product per range."""
        shares, self._batch_core = self._batch_core, []
        if not shares:
            return 0
        weights32 = weights.astype(np.float32)
        rejected = 0
        for share in shares:
            if share is None:
                mean = 0.0
            elif isinstance(share, CoreShare):
                mean = share.mean(weights32)
            else:
                mean = float(np.einsum("i,i", weights32, share))
            rejected += mean < 0.5
        return rejected

    def _regularised(self, state: FloatArray, estimate: PoseEstimate) -> FloatArray:
        """Resampled ``state`` (3, n) moved as ``regularise_below_ess`` says: a Gaussian kernel
        around each copy, bandwidth h = (4 / (ESS (d + 2)))^(1 / (d + 4)) for d = 3 (optimal
        for a Gaussian density), the copies shrunk towards the mean so that the set keeps
        the weighted mean and covariance it had before resampling."""
        dimension = 3
        bandwidth2 = min((4.0 / (max(estimate.ess, 1.0) * (dimension + 2))) ** (2.0 / 7.0), 1.0)
        mean = np.array([[estimate.x_m], [estimate.y_m], [estimate.theta_rad]])
        deviations = state - mean
        deviations[2] = wrap_angle(deviations[2])
        values, vectors = np.linalg.eigh(estimate.covariance)
        root = vectors * np.sqrt(np.maximum(values, 0.0))
        noise = root @ self.rng.standard_normal((dimension, state.shape[1]))
        moved: FloatArray = mean + math.sqrt(1.0 - bandwidth2) * deviations
        moved += math.sqrt(bandwidth2) * noise
        return moved

    def kld_count(self, candidates: FloatArray) -> int:
        """Particles needed for the KLD bound, counting histogram bins as samples come in.

        ``candidates`` is ``(m, 3)`` in random order.
        """
        cfg = self.config
        keys_x = np.floor(candidates[:, 0] / cfg.kld_bin_m).astype(np.int64)
        keys_y = np.floor(candidates[:, 1] / cfg.kld_bin_m).astype(np.int64)
        keys_t = np.floor((candidates[:, 2] + math.pi) / cfg.kld_bin_rad).astype(np.int64)
        keys = (keys_x * 1_000_003 + keys_y) * 1_009 + keys_t
        _unique, first = np.unique(keys, return_index=True)
        first = np.sort(first)
        bins = np.arange(1, len(first) + 1, dtype=np.float64)
        dof = np.maximum(bins - 1.0, 1.0)
        z = float(ndtri(cfg.kld_quantile))
        term = 1.0 - 2.0 / (9.0 * dof) + np.sqrt(2.0 / (9.0 * dof)) * z
        needed = np.where(bins > 1, dof / (2.0 * cfg.kld_epsilon) * term**3, 1.0)
        # Fox: keep sampling while n < n_chi(k) or n < n_min; stop at the first n where neither.
        enough_at = np.maximum(np.maximum(first + 1, np.ceil(needed)), cfg.kld_min_particles)
        next_bin = np.append(first[1:], len(candidates))
        valid = enough_at <= next_bin
        count = int(enough_at[valid][0]) if valid.any() else len(candidates)
        return int(min(max(count, cfg.kld_min_particles), cfg.kld_max_particles))

    def finish_update(self, t_s: float, proposal: InjectionProposal | None = None) -> PoseEstimate:
        """End an update: report the estimate, then resample (and inject) when due."""
        log_sum_before, log_sum, weights = self._normalise()
        # log p(this update's measurements | the past): the chain rule over its measurements.
        self._track_likelihood(log_sum_before - self._log_sum)
        self.last_ranges_rejected = self._count_rejected(weights)
        estimate = self.estimate(t_s, weights)
        self._tracked_pose = (estimate.x_m, estimate.y_m, estimate.theta_rad)
        # Only an update with ranges can say where to inject (a timeout-only one has no
        # annuli: its proposal would be uniform over the map, while the set may be tracking).
        fraction = self.inject_fraction() if self.last_range_evidence is not None else 0.0
        injected = 0
        if fraction < self.config.min_inject_fraction:
            fraction = 0.0
        if estimate.ess < self.config.resample_threshold * self.n or fraction > 0.0:
            count = self.n
            if self.config.kld:
                picked = self._resample(weights, self.config.kld_max_particles, self.rng)
                candidates = self.poses[picked[self.rng.permutation(len(picked))]]
                count = self.kld_count(candidates)
            indices = self._resample(weights, count, self.rng)
            state = self.state.take(indices, axis=1)
            collapsed = estimate.ess < self.config.regularise_below_ess * self.n
            if collapsed and not estimate.multimodal and not self.lost():
                state = self._regularised(state, estimate)
            if fraction > 0.0:
                injected = int(self.rng.binomial(count, fraction))
                if injected:
                    fresh = (
                        proposal(injected, self.rng)
                        if proposal is not None
                        else self.uniform_poses(injected)
                    )
                    # The proposal may find nothing that explains the ranges better than
                    # the set does (then the set is not lost: nothing is replaced).
                    injected = len(fresh)
                    chosen = self.rng.integers(0, count, injected)
                    state[:, chosen] = fresh.T
            self.state = state
            self.log_w = np.zeros(count)
            log_sum = math.log(count)
            self._moved()
            self.resample_count += 1
            self.injected_total += injected
        # log(sum of weights) now: the reference for the next update's evidence.
        self._log_sum = log_sum
        if injected:
            estimate = replace(estimate, injected=injected)
        return estimate
