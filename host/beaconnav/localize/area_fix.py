"""Circle-based area localisation as the radio-only fallback (Lasla et al., ICC 2015).

The robot is somewhere in the region every beacon it has just heard covers (and, with
timeouts, that the beacons it just missed do not): the *area fix* is that region's centroid
(:func:`beaconnav.localize.lateration.area_centroid`, the one coverage model and line of sight
through the localiser's :class:`~beaconnav.localize.coverage.Visibility`), its covariance the
region's spread. It needs no range value, no odometry and no convergence, which makes it the
estimate to fall back on:

* ``lost``: where the particle filter has no consistent fix (its estimate is multi-modal, or
  its position spread sqrt(P_xx + P_yy) exceeds ``lost_spread_m``) and the area fix is
  tighter than the filter's spread, the pose is the area fix;
* ``always``: every pose is the area fix where there is one (the radio-only estimator, e.g. to
  compare with the filter, or for a robot without odometry).

Which beacons count: the latest event of each beacon within ``window_s`` before the pose's
time; a valid range means heard, a timeout that says the burst did not arrive
(``MISS_REASONS``) means not heard. The pose's heading stays the filter's. Area fixes are
marked in the output (``"estimator": "area"`` and the region's ``area_m2``).
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np

from beaconnav.ingest.events import Event, RangeEvent, TimeoutEvent
from beaconnav.localize.filter import PoseEstimate
from beaconnav.localize.lateration import CentroidResult, area_centroid
from beaconnav.localize.runner import MISS_REASONS, Localizer, drive

AREA_MODES = ("off", "lost", "always")


@dataclass(frozen=True)
class AreaFixSettings:
    mode: str = "off"
    window_s: float = 1.0
    lost_spread_m: float = 1.0
    cell_m: float = 0.1

    def check(self) -> None:
        if self.mode not in AREA_MODES:
            raise ValueError(f"area fix mode {self.mode!r}: choose one of {', '.join(AREA_MODES)}")
        for name in ("window_s", "lost_spread_m", "cell_m"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"area fix {name} must be a positive number, not {value}")


@dataclass(frozen=True)
class AreaEstimate(PoseEstimate):
    """A pose from the area fix (position and covariance), heading from the filter."""

    area_m2: float = 0.0

    def to_json_dict(self) -> dict[str, Any]:
        data = super().to_json_dict()
        data["estimator"] = "area"
        data["area_m2"] = round(self.area_m2, 4)
        return data


class AreaFallback:
    """Remembers recent ranges and timeouts; turns a filter estimate into an area fix."""

    def __init__(self, localizer: Localizer, settings: AreaFixSettings) -> None:
        settings.check()
        self.settings = settings
        self.visibility = localizer.filter.visibility
        self.area = localizer.area
        self.z_max_m = localizer.config.ranges.z_max_m
        self._index = localizer.beacons.index_of()
        self._events: deque[tuple[float, int, bool]] = deque()  # (t_s, beacon index, heard)
        self._cache: dict[tuple[tuple[int, ...], tuple[int, ...]], CentroidResult | None] = {}
        self.used = 0

    def observe(self, event: Event) -> None:
        if isinstance(event, RangeEvent):
            index = self._index.get(event.beacon_id)
            if index is None or not (
                math.isfinite(event.range_m) and 0.0 <= event.range_m <= self.z_max_m
            ):
                return
            self._events.append((event.t_s, index, True))
        elif isinstance(event, TimeoutEvent) and int(event.reason) in MISS_REASONS:
            index = self._index.get(event.beacon_id)
            if index is not None:
                self._events.append((event.t_s, index, False))
        else:
            return
        newest = self._events[-1][0]
        while self._events and self._events[0][0] < newest - 4.0 * self.settings.window_s:
            self._events.popleft()

    def fix(self, t_s: float) -> CentroidResult | None:
        """The area fix at ``t_s`` from the latest event of each beacon in the window."""
        latest: dict[int, tuple[float, bool]] = {}
        for when, index, heard in self._events:
            recent = t_s - self.settings.window_s <= when <= t_s
            if recent and (index not in latest or when >= latest[index][0]):
                latest[index] = (when, heard)
        heard_set = tuple(sorted(i for i, (_, h) in latest.items() if h))
        if not heard_set:
            return None
        missed = tuple(sorted(i for i, (_, h) in latest.items() if not h))
        key = (heard_set, missed)
        if key not in self._cache:
            self._cache[key] = area_centroid(
                self.visibility, heard_set, missed, self.area, self.settings.cell_m
            )
        return self._cache[key]

    def lost(self, estimate: PoseEstimate) -> bool:
        spread = math.sqrt(max(float(estimate.covariance[0][0] + estimate.covariance[1][1]), 0.0))
        return bool(estimate.multimodal) or spread > self.settings.lost_spread_m

    def apply(self, estimate: PoseEstimate) -> PoseEstimate:
        mode = self.settings.mode
        if mode == "off" or (mode == "lost" and not self.lost(estimate)):
            return estimate
        found = self.fix(estimate.t_s)
        if found is None:
            return estimate
        if mode == "lost":
            filter_spread = float(estimate.covariance[0][0] + estimate.covariance[1][1])
            if float(np.trace(found.covariance)) >= filter_spread and not estimate.multimodal:
                return estimate  # the region is no tighter than the filter's cloud
        covariance = np.array(estimate.covariance, dtype=np.float64, copy=True)
        covariance[:2, :] = 0.0
        covariance[:, :2] = 0.0
        covariance[:2, :2] = found.covariance
        covariance[2, 2] = float(estimate.covariance[2][2])
        self.used += 1
        return AreaEstimate(
            t_s=estimate.t_s,
            x_m=found.x_m,
            y_m=found.y_m,
            theta_rad=estimate.theta_rad,
            covariance=covariance,
            ess=estimate.ess,
            multimodal=estimate.multimodal,
            n_particles=estimate.n_particles,
            injected=estimate.injected,
            area_m2=found.area_m2,
        )


def drive_with_area_fix(
    localizer: Localizer, events: Iterable[Event], fallback: AreaFallback
) -> Iterator[PoseEstimate]:
    """:func:`beaconnav.localize.runner.drive`, each estimate passed through ``fallback``."""

    def observed() -> Iterator[Event]:
        for event in events:
            fallback.observe(event)
            yield event

    for estimate in drive(localizer, observed()):
        yield fallback.apply(estimate)


__all__ = ["AREA_MODES", "AreaEstimate", "AreaFallback", "AreaFixSettings", "drive_with_area_fix"]
