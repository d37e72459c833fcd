"""The events every range source yields, decoded and timestamped.

Robot time ``t_s`` is the board's 32-bit microsecond clock, unwrapped (it wraps every
71.6 minutes) and converted to seconds since the first frame of the session. ``host_time_s``
is when the host received the bytes (``time.time()`` or the recording's stamp), None when the
source has no host clock (a raw byte file).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any


@dataclass(frozen=True)
class RangeEvent:
    t_s: float
    beacon_id: int
    seq: int
    range_m: float
    tof_us: float
    temperature_cC: int
    flags: int
    host_time_s: float | None = None
    #: This range's own noise (standard deviation), overriding the configured model; None:
    #: use the model. External sources (``--ranges`` files with a ``sigma_m`` column) set it.
    sigma_m: float | None = None


@dataclass(frozen=True)
class TimeoutEvent:
    """A ping that got no burst: evidence that the beacon is not heard from here."""

    t_s: float
    beacon_id: int
    seq: int
    reason: int
    host_time_s: float | None = None


@dataclass(frozen=True)
class OdometryEvent:
    """Motion since the previous odometry event, in the robot frame at the previous pose."""

    t_s: float
    dx_m: float
    dy_m: float
    dtheta_rad: float
    host_time_s: float | None = None


@dataclass(frozen=True)
class StatusEvent:
    t_s: float | None
    fields: dict[str, Any] = field(default_factory=dict)
    host_time_s: float | None = None


@dataclass(frozen=True)
class LogEvent:
    t_s: float | None
    level: int
    text: str
    host_time_s: float | None = None


Event = RangeEvent | TimeoutEvent | OdometryEvent | StatusEvent | LogEvent
