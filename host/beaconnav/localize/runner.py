"""Events in, pose estimates out: the localiser as a generator over a source's events.

``run_localizer`` turns range and timeout events into *updates*, by ``update_policy``:

* ``arrival`` (default): one update per measurement time; ranges stamped with the same time
  (a source that ranges several beacons at once) form one update;
* ``odometry``: one update per odometry step, holding every measurement up to it;
* ``repeat``: measurements grouped until a beacon repeats or ``batch_window_s`` has passed
  (the old behaviour, kept for comparison: a source that pings one beacon twice in a row gets
  updates of one or two ranges and lateration never sees three).

Within an update every measurement is applied at its place in the stream, after the odometry
up to its time, so ranges taken while driving are not smeared: an odometry event is the motion
since the previous one, and a measurement taken between two of them gets the share of that
step before it (linear in time, :class:`PendingMotion`), not the whole step or none of it. One
:class:`PoseEstimate` is yielded per update; with ``rate_hz`` the runner also yields
odometry-only estimates at that rate through gaps in the ranges, so a consumer always has a
recent pose. Estimates carry the inputs' clock (``t_s`` of the events).

Bad input never stops the run; it is counted in :class:`RunStats`:

* beacon ids the deployment does not know (``unknown_beacon_ids``);
* time going backwards (``time_backwards``): ranges and timeouts older than the newest event
  are dropped; odometry is still applied, the robot did move;
* NaN / infinite values and negative ranges (``non_finite``, ``invalid_ranges``);
* ranges beyond the noise model's ``z_max_m`` (``ranges_out_of_range``): not weighed;
* ranges that the robust mixture's tail (the uniform outlier floor and the echo tail)
  explains more than the sensor's core does (``ranges_rejected``): each range on its own,
  the core's share of its likelihood averaged under the update's posterior weights below
  1/2 (:attr:`~beaconnav.localize.filter.ParticleFilter.last_ranges_rejected`); weighed
  (the mixture keeps them harmless) but not counted as used; every other range is used;
* timeouts that carry no visibility information (radio trigger failed, burst too near,
  jitter gate: ``timeouts_without_evidence``);
* timeouts of a beacon that looks dead (``dead_beacon_timeouts_ignored``): after
  ``dead_beacon_timeouts`` timeouts in a row while the filter is sure the beacon is visible,
  its timeouts are no longer used as evidence until it answers again.

Initialisation: around ``initial_pose`` when given; otherwise uniform over the map's free
space (drawn from its list of free cells, so padded SLAM maps work) and, as soon as the latest
ranges of three or more beacons within ``lateration_window_s`` agree on a position
(lateration residual within ``lateration_agree_sigmas`` sigmas), re-initialised around the
lateration solutions (both of them when the geometry allows a mirror image).

Injection (augmented MCL, in the filter) draws from the annuli of the ranges heard within
``recent_window_s`` (:mod:`beaconnav.localize.injection`), never uniformly while ranges come in,
and only where a candidate explains every range of the updates the lost test judged clearly
better than the current set does: an outlier burst while tracking injects nothing unless its
outliers outnumber the good ranges of the same updates.
"""

from __future__ import annotations

import logging
import math
from collections import Counter, deque
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from beaconnav._types import FloatArray
from beaconnav.deployment import Deployment
from beaconnav.ingest.events import Event, OdometryEvent, RangeEvent, TimeoutEvent
from beaconnav.localize.calibration import correct_ranges
from beaconnav.localize.coverage import BeaconTable, Visibility
from beaconnav.localize.filter import (
    InjectionProposal,
    LocalizerConfig,
    ParticleFilter,
    PoseEstimate,
)
from beaconnav.localize.injection import RecentRange, annulus_poses
from beaconnav.localize.lateration import LaterationResult, laterate_all
from beaconnav.localize.maps import LocalizerMap
from beaconnav.localize.motion import (
    OdometryNoise,
    accumulate,
    increment_covariance,
    split_increment,
)
from beaconnav.localize.resample import systematic
from beaconnav.protocol import TimeoutReason

log = logging.getLogger(__name__)

#: Timeouts that say something about where the robot is: no burst arrived (out of the beam,
#: behind a wall) or it arrived later than the maximum range. A failed radio trigger (the
#: beacon never pinged), a burst too early to time, or one rejected by the jitter gate say
#: nothing about visibility; they are counted, not used.
MISS_REASONS = frozenset({int(TimeoutReason.NO_BURST), int(TimeoutReason.TOO_FAR)})


def _reason_name(reason: int) -> str:
    try:
        return TimeoutReason(reason).name
    except ValueError:
        return f"reason_{reason}"


@dataclass
class RunStats:
    events: Counter[str] = field(default_factory=Counter)
    ranges_used: int = 0
    ranges_rejected: int = 0
    ranges_out_of_range: int = 0
    timeouts_used: int = 0
    odometry_used: int = 0
    updates: int = 0
    unknown_beacon_ids: Counter[int] = field(default_factory=Counter)
    time_backwards: int = 0
    non_finite: int = 0
    invalid_ranges: int = 0
    dead_beacon_timeouts_ignored: Counter[int] = field(default_factory=Counter)
    timeouts_without_evidence: Counter[str] = field(default_factory=Counter)
    presumed_dead: set[int] = field(default_factory=set)
    initialisations: Counter[str] = field(default_factory=Counter)
    resamples: int = 0
    injected_particles: int = 0
    multimodal_updates: int = 0

    def summary(self) -> str:
        parts = [
            f"{self.updates} updates",
            f"{self.ranges_used} ranges used",
            f"{self.ranges_rejected} rejected (weighed, but the outlier / echo tail explains "
            "them more than the sensor's core)",
            f"{self.ranges_out_of_range} out of range (beyond z_max, not weighed)",
            f"{self.timeouts_used} timeouts",
            f"{self.odometry_used} odometry",
        ]
        problems: list[str] = []
        if self.unknown_beacon_ids:
            ids = ", ".join(f"{i} ({n}x)" for i, n in sorted(self.unknown_beacon_ids.items()))
            problems.append(f"unknown beacon ids {ids}")
        if self.time_backwards:
            problems.append(f"{self.time_backwards} events back in time")
        if self.non_finite:
            problems.append(f"{self.non_finite} non-finite values")
        if self.invalid_ranges:
            problems.append(f"{self.invalid_ranges} negative ranges")
        if self.dead_beacon_timeouts_ignored:
            ids = ", ".join(str(i) for i in sorted(self.dead_beacon_timeouts_ignored))
            problems.append(f"timeouts ignored from beacons presumed dead: {ids}")
        parts.append("; ".join(problems) if problems else "no bad input")
        if self.timeouts_without_evidence:
            kinds = ", ".join(
                f"{name} {count}" for name, count in sorted(self.timeouts_without_evidence.items())
            )
            parts.append(f"timeouts not used as evidence: {kinds}")
        if self.multimodal_updates:
            parts.append(f"{self.multimodal_updates} multi-modal updates")
        if self.injected_particles:
            parts.append(f"{self.injected_particles} particles injected")
        return ", ".join(parts)

    def to_json_dict(self) -> dict[str, Any]:
        return {
            "events": dict(self.events),
            "ranges_used": self.ranges_used,
            "ranges_rejected": self.ranges_rejected,
            "ranges_out_of_range": self.ranges_out_of_range,
            "timeouts_used": self.timeouts_used,
            "odometry_used": self.odometry_used,
            "updates": self.updates,
            "unknown_beacon_ids": {str(k): v for k, v in self.unknown_beacon_ids.items()},
            "time_backwards": self.time_backwards,
            "non_finite": self.non_finite,
            "invalid_ranges": self.invalid_ranges,
            "presumed_dead": sorted(self.presumed_dead),
            "timeouts_without_evidence": dict(self.timeouts_without_evidence),
            "initialisations": dict(self.initialisations),
            "resamples": self.resamples,
            "injected_particles": self.injected_particles,
            "multimodal_updates": self.multimodal_updates,
        }


UPDATE_POLICIES = ("arrival", "odometry", "repeat")


@dataclass(frozen=True)
class RunnerOptions:
    #: When an update ends: "arrival", "odometry" or "repeat" (module docstring).
    update_policy: str = "arrival"
    #: "repeat" policy only: the longest update.
    batch_window_s: float = 0.5
    #: Never call ranges "disagreeing" below this rms residual (robot motion within the window).
    lateration_min_agree_m: float = 0.1
    #: Std of particles drawn around a lateration solution, at least.
    lateration_spread_m: float = 0.05
    #: Global start: latest range per beacon within this window goes into lateration.
    lateration_window_s: float = 1.0
    #: Injection: ranges heard within this window define the annuli.
    recent_window_s: float = 2.0
    #: How fast the robot may move: widens the annuli of older ranges (injection) and, in a
    #: run without odometry, is the random walk the particles take between updates (std
    #: ``motion_m_per_s * dt`` per axis, heading ``NO_ODOMETRY_TURN_RAD_PER_S * dt``).
    motion_m_per_s: float = 0.5
    #: Odometry-only estimates through range gaps at this rate (None: only at updates).
    rate_hz: float | None = None

    def __post_init__(self) -> None:
        if self.update_policy not in UPDATE_POLICIES:
            raise ValueError(
                f"unknown update policy {self.update_policy!r}; choose one of {UPDATE_POLICIES}"
            )
        if self.rate_hz is not None and not self.rate_hz > 0.0:
            raise ValueError("rate_hz must be > 0")


_Item = tuple[str, Any, Any]

#: Odometry between two updates is composed into one prediction with the summed covariance of
#: its steps (see :func:`beaconnav.motion.accumulate`); a composite longer than this is cut
#: into pieces, so the first-order covariance stays good through long range gaps.
MOTION_PIECE_M = 1.0
MOTION_PIECE_RAD = 0.5
#: Heading random walk between updates of a run without odometry (rad per second).
NO_ODOMETRY_TURN_RAD_PER_S = 1.0
#: How many positions of the current set (drawn by weight) injection's candidates are
#: scored against (their median score, :func:`beaconnav.localize.injection.annulus_poses`).
INCUMBENT_SAMPLE = 256


_Piece = tuple[tuple[float, float, float], FloatArray | None]


class PendingMotion:
    """Odometry not yet applied to the particles, as timed steps, taken as pieces of composed
    steps.

    A piece of one whole step is applied with the exact motion model (covariance ``None``); a
    piece of several, or of a share of one, with the Gaussian of their summed covariances.
    Perturbing a composite as if it were one step would make its noise depend on how often
    ranges arrive (the model's variances grow with the square of a step).

    Each step covers the interval from the previous odometry event to its own time (an
    :class:`~beaconnav.ingest.events.OdometryEvent` is the motion since the previous one).
    ``take(until_s)`` hands out the motion up to ``until_s``: the steps that ended by then and,
    of a step that spans it, the share of its interval before it (constant velocities through
    the step: :func:`~beaconnav.motion.split_increment`, with that share of its covariance);
    the rest of the step stays pending with the rest of its covariance. So a range taken
    between two odometry readings is weighed where the robot was when it was taken, not where
    it was at the reading before (up to one odometry period, 0.2 s on Plaza1, earlier).
    """

    def __init__(self) -> None:
        #: (step, its covariance or None for a whole step, start s, end s), oldest first.
        self._steps: list[tuple[tuple[float, float, float], FloatArray | None, float, float]] = []
        self._noise: OdometryNoise | None = None

    def add(
        self,
        step: tuple[float, float, float],
        noise: OdometryNoise,
        t_start_s: float | None = None,
        t_end_s: float | None = None,
    ) -> None:
        """One odometry step over ``(t_start_s, t_end_s]``; without both (or with an empty
        interval) it is taken whole by the next :meth:`take` at or after ``t_end_s``."""
        end_s = -math.inf if t_end_s is None else t_end_s
        start_s = t_start_s if t_start_s is not None and t_start_s < end_s else end_s
        self._noise = noise
        self._steps.append((step, None, start_s, end_s))

    def take(self, until_s: float = math.inf) -> list[_Piece]:
        """The pieces of the motion up to ``until_s``, in order (all of it by default)."""
        taken: list[tuple[tuple[float, float, float], FloatArray | None]] = []
        while self._steps:
            step, covariance, start_s, end_s = self._steps[0]
            if end_s <= until_s:
                taken.append((step, covariance))
                self._steps.pop(0)
                continue
            if start_s < until_s and self._noise is not None:
                fraction = (until_s - start_s) / (end_s - start_s)
                whole = covariance
                if whole is None:
                    whole = increment_covariance(step, self._noise)
                head, tail = split_increment(step, fraction)
                c, s = math.cos(head[2]), math.sin(head[2])
                into_tail = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])
                taken.append((head, fraction * whole))
                self._steps[0] = (
                    tail,
                    (1.0 - fraction) * (into_tail @ whole @ into_tail.T),
                    until_s,
                    end_s,
                )
            break
        return self._pieces(taken)

    def _pieces(
        self, steps: list[tuple[tuple[float, float, float], FloatArray | None]]
    ) -> list[_Piece]:
        pieces: list[_Piece] = []
        increment: tuple[float, float, float] = (0.0, 0.0, 0.0)
        covariance: FloatArray = np.zeros((3, 3))
        count = 0
        lone: _Piece | None = None
        for step, step_covariance in steps:
            assert self._noise is not None  # steps only come through add()
            increment, covariance = accumulate(
                increment, covariance, step, self._noise, step_covariance
            )
            count += 1
            lone = (step, step_covariance)
            if (
                math.hypot(increment[0], increment[1]) > MOTION_PIECE_M
                or abs(increment[2]) > MOTION_PIECE_RAD
            ):
                pieces.append(lone if count == 1 and lone[1] is None else (increment, covariance))
                increment, covariance, count = (0.0, 0.0, 0.0), np.zeros((3, 3)), 0
        if count:
            assert lone is not None
            pieces.append(lone if count == 1 and lone[1] is None else (increment, covariance))
        return pieces


class Localizer:
    """The stateful core of :func:`run_localizer` (use it directly to feed events one by one)."""

    def __init__(
        self,
        deployment: Deployment,
        area: LocalizerMap | None = None,
        config: LocalizerConfig | None = None,
        seed: int | np.random.Generator = 0,
        stats: RunStats | None = None,
        initial_pose: tuple[float, float, float] | None = None,
        initial_covariance: FloatArray | None = None,
        options: RunnerOptions | None = None,
    ) -> None:
        self.config = config if config is not None else LocalizerConfig()
        self.options = options if options is not None else RunnerOptions()
        self.rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
        self.stats = stats if stats is not None else RunStats()
        self.beacons = BeaconTable.from_deployment(deployment)
        self.area: LocalizerMap = area if area is not None else self.beacons.default_area()
        visibility = Visibility(self.beacons, area, self.config.visibility_cell_m)
        self.filter = ParticleFilter(self.beacons, self.area, self.config, self.rng, visibility)
        self._index = self.beacons.index_of()
        receiver = self.config.receiver_height_m
        self._heights = self.beacons.height_m - receiver if receiver is not None else None
        if initial_pose is not None:
            covariance = (
                np.diag([0.05**2, 0.05**2, math.radians(5.0) ** 2])
                if initial_covariance is None
                else initial_covariance
            )
            self.filter.init_gaussian(initial_pose, covariance)
            self.stats.initialisations["prior"] += 1
            self._awaiting_lateration = False
        else:
            self.filter.init_uniform()
            self.stats.initialisations["uniform"] += 1
            self._awaiting_lateration = True
        self._motion = PendingMotion()
        #: Time of the latest odometry event (the next step starts there).
        self._odometry_t_s: float | None = None
        self._items: list[_Item] = []
        self._batch_beacons: set[int] = set()
        self._batch_start_s = 0.0
        self._batch_t_s = 0.0
        self._last_t_s = -math.inf
        self._misses_while_visible: Counter[int] = Counter()
        #: Latest range per beacon index (for lateration and the injection annuli).
        self._recent: dict[int, RecentRange] = {}
        #: Every range of the latest updates with ranges, as many updates as the filter's
        #: lost test sees (what injection's candidates are judged on), and the open update's.
        self._judged: deque[list[RecentRange]] = deque(maxlen=self.config.inject_window_updates)
        self._batch_ranges: list[RecentRange] = []
        self._z_max_m = self.config.ranges.z_max_m
        self._calibration = deployment.calibration
        #: Time of the last estimate handed out (rate_hz coasting starts after it).
        self.last_output_s = -math.inf
        #: Time of the last update (for the random walk of a run without odometry).
        self._last_update_s: float | None = None

    # ------------------------------------------------------------------ input
    def feed(self, event: Event) -> PoseEstimate | None:
        """Take one event; returns an estimate when it closed an update."""
        self.stats.events[type(event).__name__] += 1
        if isinstance(event, OdometryEvent):
            return self._odometry(event)
        if isinstance(event, RangeEvent | TimeoutEvent):
            return self._measurement(event)
        return None

    def finish(self) -> PoseEstimate | None:
        """End of stream: flush the open update."""
        return self._flush()

    def coast(self, t_s: float) -> PoseEstimate:
        """An estimate at ``t_s`` from odometry alone (closes any open update first)."""
        estimate = self._flush()
        for step, covariance in self._motion.take(t_s):
            self.filter.predict(step, covariance)
        if estimate is None or estimate.t_s < t_s:
            estimate = self.filter.estimate(t_s)
        self.last_output_s = max(self.last_output_s, estimate.t_s)
        return estimate

    def _odometry(self, event: OdometryEvent) -> PoseEstimate | None:
        values = (event.t_s, event.dx_m, event.dy_m, event.dtheta_rad)
        if not all(math.isfinite(v) for v in values):
            self.stats.non_finite += 1
            return None
        step = (event.dx_m, event.dy_m, event.dtheta_rad)
        # The step covers the time since the previous odometry event: a measurement taken
        # within it gets the share before it (PendingMotion.take).
        self._motion.add(step, self.config.odometry, self._odometry_t_s, event.t_s)
        self._odometry_t_s = max(event.t_s, self._odometry_t_s or -math.inf)
        if event.t_s < self._last_t_s:
            self.stats.time_backwards += 1
        else:
            self._last_t_s = event.t_s
        self.stats.odometry_used += 1
        if self.options.update_policy == "odometry" and self._has_measurement():
            return self._flush()
        return None

    def _has_measurement(self) -> bool:
        return any(item[0] in ("range", "timeout") for item in self._items)

    def _measurement(self, event: RangeEvent | TimeoutEvent) -> PoseEstimate | None:
        if not math.isfinite(event.t_s) or (
            isinstance(event, RangeEvent) and not math.isfinite(event.range_m)
        ):
            self.stats.non_finite += 1
            return None
        index = self._index.get(event.beacon_id)
        if index is None:
            self.stats.unknown_beacon_ids[event.beacon_id] += 1
            return None
        if event.t_s < self._last_t_s:
            self.stats.time_backwards += 1
            return None
        if isinstance(event, RangeEvent) and event.range_m < 0.0:
            self.stats.invalid_ranges += 1
            return None
        if isinstance(event, RangeEvent) and self._calibration is not None:
            # The deployment's calibration block: the host's residual, applied here once.
            event = next(correct_ranges([event], self._calibration))  # type: ignore[assignment]
        if isinstance(event, RangeEvent) and event.range_m > self._z_max_m:
            self.stats.ranges_out_of_range += 1
            return None
        if isinstance(event, TimeoutEvent) and event.reason not in MISS_REASONS:
            self.stats.timeouts_without_evidence[_reason_name(event.reason)] += 1
            return None
        self._last_t_s = event.t_s
        estimate = None
        if self._items and self._closes_update(index, event.t_s):
            estimate = self._flush()
        if not self._items:
            self._batch_start_s = event.t_s
        # The motion up to this measurement's time, taken when the update is applied (by
        # then the odometry step that spans this time has usually arrived).
        self._items.append(("motion", event.t_s, None))
        if isinstance(event, RangeEvent):
            self._items.append(("range", index, (event.range_m, event.sigma_m)))
            sigma_m = (
                event.sigma_m
                if event.sigma_m is not None
                else self.config.ranges.sigma_at(event.range_m)
            )
            heard = RecentRange(index, event.range_m, sigma_m, event.t_s)
            self._recent[index] = heard
            self._batch_ranges.append(heard)
        else:
            self._items.append(("timeout", index, None))
        self._batch_beacons.add(index)
        self._batch_t_s = event.t_s
        return estimate

    def _closes_update(self, index: int, t_s: float) -> bool:
        """Does a measurement at ``t_s`` from beacon ``index`` start a new update?"""
        has_measurement = self._has_measurement()
        policy = self.options.update_policy
        if policy == "arrival":
            return has_measurement and t_s > self._batch_t_s
        if policy == "odometry":
            return False  # odometry closes updates (see _odometry)
        return (
            index in self._batch_beacons or t_s - self._batch_start_s > self.options.batch_window_s
        )

    def _recent_ranges(self, window_s: float) -> list[RecentRange]:
        now = self._batch_t_s
        return [r for r in self._recent.values() if now - r.t_s <= window_s]

    # ------------------------------------------------------------------ one update
    def _flush(self) -> PoseEstimate | None:
        if not self._items:
            return None
        items: list[_Item] = []
        for item in self._items:
            if item[0] == "motion":
                items.extend(("odometry", step, cov) for step, cov in self._motion.take(item[1]))
            else:
                items.append(item)
        self._items = []
        self._batch_beacons = set()
        batch_ranges, self._batch_ranges = self._batch_ranges, []
        range_count = len(batch_ranges)
        solutions: list[LaterationResult] | None = None
        if self._awaiting_lateration and range_count:
            window = self._recent_ranges(self.options.lateration_window_s)
            if len(window) >= 3:
                solutions = self._laterate([(r.index, r.range_m) for r in window])
            if solutions:
                self.filter.init_poses(self._around(solutions, self.filter.n))
                self.stats.initialisations["lateration"] += 1
                self._awaiting_lateration = False
                self._judged.clear()  # the filter's lost test starts afresh too
                # The particles now sit where the ranges were taken: skip this batch's motion.
                items = [item for item in items if item[0] != "odometry"]
        pf = self.filter
        self._random_walk(items)
        for kind, first, second in items:
            if kind == "odometry":
                pf.predict(first, second)
            elif kind == "range":
                range_m, sigma_m = second
                pf.update_range(first, range_m, sigma_m)
                self._misses_while_visible[first] = 0
                if first in self._dead_indices():
                    beacon_id = int(self.beacons.ids[first])
                    self.stats.presumed_dead.discard(beacon_id)
                    log.info("beacon %d answers again", beacon_id)
            else:
                self._timeout(first)
        if range_count:
            self._judged.append(batch_ranges)
        proposal = self._proposal() if range_count else None
        before = pf.resample_count
        estimate = pf.finish_update(self._batch_t_s, proposal)
        # Each range on its own: one outlier among good ranges of the same update is
        # rejected, the good ones used (ParticleFilter.last_ranges_rejected).
        self.stats.ranges_rejected += pf.last_ranges_rejected
        self.stats.ranges_used += range_count - pf.last_ranges_rejected
        self.last_output_s = max(self.last_output_s, estimate.t_s)
        self.stats.updates += 1
        self.stats.resamples += pf.resample_count - before
        self.stats.injected_particles += estimate.injected
        if estimate.multimodal:
            self.stats.multimodal_updates += 1
        return estimate

    def _random_walk(self, items: list[_Item]) -> None:
        """Without any odometry the particles would never move: let them diffuse at the
        speed the robot may have (a constant-position model with process noise), so that
        the ranges, not injection, move the set. Nothing happens once odometry arrives."""
        previous = self._last_update_s
        self._last_update_s = self._batch_t_s
        if self.stats.odometry_used or previous is None:
            return
        dt_s = self._batch_t_s - previous
        if not dt_s > 0.0 or any(item[0] == "odometry" for item in items):
            return
        step_m = self.options.motion_m_per_s * dt_s
        turn_rad = NO_ODOMETRY_TURN_RAD_PER_S * dt_s
        self.filter.predict((0.0, 0.0, 0.0), np.diag([step_m**2, step_m**2, turn_rad**2]))

    def _dead_indices(self) -> set[int]:
        lookup = self._index
        return {lookup[i] for i in self.stats.presumed_dead if i in lookup}

    def _timeout(self, index: int) -> None:
        beacon_id = int(self.beacons.ids[index])
        if beacon_id in self.stats.presumed_dead:
            self.stats.dead_beacon_timeouts_ignored[beacon_id] += 1
            return
        p_visible = self.filter.update_miss(index)
        self.stats.timeouts_used += 1
        if p_visible > 0.9:
            self._misses_while_visible[index] += 1
            if self._misses_while_visible[index] >= self.config.dead_beacon_timeouts:
                self.stats.presumed_dead.add(beacon_id)
                log.warning(
                    "beacon %d timed out %d times where it should be heard: presumed dead, "
                    "ignoring its timeouts until it answers",
                    beacon_id,
                    self._misses_while_visible[index],
                )

    # ------------------------------------------------------------------ lateration
    def _laterate(self, ranges: list[tuple[int, float]]) -> list[LaterationResult]:
        latest: dict[int, float] = {}
        for index, range_m in ranges:
            latest[index] = range_m
        indices = np.array(sorted(latest), dtype=np.intp)
        measured = np.array([latest[i] for i in indices])
        noise = self.config.ranges
        sigma = noise.sigma0_m + noise.sigma_per_m * measured
        agree_m = max(
            self.config.lateration_agree_sigmas * float(np.sqrt(np.mean(sigma * sigma))),
            self.options.lateration_min_agree_m,
        )
        anchors = self.beacons.positions()
        heights = self._heights
        subsets = [np.arange(len(indices))]
        if len(indices) >= 4:
            # One outlier spoils the fit; try leaving each range out in turn as well.
            subsets += [np.delete(np.arange(len(indices)), k) for k in range(len(indices))]
        for subset in subsets:
            chosen = indices[subset]
            found = laterate_all(
                measured[subset],
                anchors[chosen],
                sigma[subset],
                None if heights is None else heights[chosen],
                max_residual_rms_m=agree_m,
            )
            inside = [s for s in found if bool(self.area.is_free(np.array([[s.x_m, s.y_m]]))[0])]
            if inside:
                best = inside[0].cost
                # Keep near-equal minima (the mirror image), drop clearly worse ones.
                return [s for s in inside if s.cost <= best + 9.0 + 0.5 * best]
        return []

    def _around(self, solutions: list[LaterationResult], count: int) -> FloatArray:
        spread = self.options.lateration_spread_m
        which = self.rng.integers(0, len(solutions), count)
        poses = np.empty((count, 3))
        for k, solution in enumerate(solutions):
            mask = which == k
            covariance = solution.covariance
            if not np.all(np.isfinite(covariance)):
                covariance = np.zeros((2, 2))
            covariance = 4.0 * covariance + spread * spread * np.eye(2)
            poses[mask, :2] = self.rng.multivariate_normal(
                [solution.x_m, solution.y_m], covariance, int(mask.sum())
            )
        poses[:, 2] = self.rng.uniform(-math.pi, math.pi, count)
        return poses

    def _proposal(self) -> InjectionProposal:
        recent = self._recent_ranges(self.options.recent_window_s)
        now_s = self._batch_t_s
        # The ranges the lost test judged, every one of them (not the latest per beacon):
        # candidates must explain more of them than the set does, so a burst of outliers
        # can outvote the set only by outnumbering the good ranges of the same updates.
        judged = [r for batch in self._judged for r in batch]

        def propose(count: int, rng: np.random.Generator) -> FloatArray:
            # Where the set is now (a weighted sample): candidates must explain the recent
            # ranges better than it does (injection's module doc).
            pf = self.filter
            held = pf.poses[systematic(pf.weights(), INCUMBENT_SAMPLE, rng), :2]
            return annulus_poses(
                recent,
                now_s,
                self.beacons,
                self.filter.free_space(),
                count,
                rng,
                height_m=self._heights,
                motion_m_per_s=self.options.motion_m_per_s,
                incumbent=held,
                judged=judged,
            )

        return propose


def run_localizer(
    events: Iterable[Event],
    deployment: Deployment,
    map: LocalizerMap | None = None,
    config: LocalizerConfig | None = None,
    seed: int | np.random.Generator = 0,
    stats: RunStats | None = None,
    initial_pose: tuple[float, float, float] | None = None,
    initial_covariance: FloatArray | None = None,
    options: RunnerOptions | None = None,
) -> Iterator[PoseEstimate]:
    """Yield one pose estimate per update; pass ``stats`` to read the counters afterwards."""
    localizer = Localizer(
        deployment,
        map,
        config,
        seed,
        stats,
        initial_pose=initial_pose,
        initial_covariance=initial_covariance,
        options=options,
    )
    yield from drive(localizer, events)


def drive(localizer: Localizer, events: Iterable[Event]) -> Iterator[PoseEstimate]:
    """Feed ``events`` to ``localizer``; yield its estimates (and the rate_hz poses in gaps)."""
    period_s = None if localizer.options.rate_hz is None else 1.0 / localizer.options.rate_hz
    for event in events:
        if (
            period_s is not None
            and event.t_s is not None
            and math.isfinite(localizer.last_output_s)
            and localizer.last_output_s + period_s < event.t_s
        ):
            # Every earlier event is in (ticks before them were handed out when they came):
            # close the open update, then coast through the gap up to this event.
            flushed = localizer.finish()
            if flushed is not None:
                yield flushed
            while localizer.last_output_s + period_s < event.t_s:
                yield localizer.coast(localizer.last_output_s + period_s)
        estimate = localizer.feed(event)
        if estimate is not None:
            yield estimate
    last = localizer.finish()
    if last is not None:
        yield last
