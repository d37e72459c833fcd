"""Decoded protocol frames -> timestamped events (units converted, robot clock unwrapped).

One :class:`FrameConverter` per session: it owns the robot-clock unwrapper, checks the board's
protocol fingerprint and keeps the counters every source reports (:class:`SourceStats`).
"""

from __future__ import annotations

import logging
import math
from collections import Counter
from collections.abc import Collection, Mapping
from dataclasses import dataclass, field
from typing import Any

from beaconnav.errors import BeaconnavError
from beaconnav.ingest.events import (
    Event,
    LogEvent,
    OdometryEvent,
    RangeEvent,
    StatusEvent,
    TimeoutEvent,
)
from beaconnav.protocol import FINGERPRINT
from beaconnav.protocol.history import judge_fingerprint

log = logging.getLogger(__name__)

CLOCK_MODULUS_US = 1 << 32
_HALF_CLOCK_US = 1 << 31

#: A board reset restarts its clock near zero. After this many consecutive frames that are all
#: "backwards" but consistent with each other, the converter accepts the new clock instead of
#: dropping the rest of the session.
CLOCK_RESTART_FRAMES = 8


@dataclass
class SourceStats:
    """What a source has seen so far; ``summary()`` is the one-line report a CLI prints."""

    bytes: int = 0
    frames: Counter[str] = field(default_factory=Counter)
    errors: Counter[str] = field(default_factory=Counter)
    events: int = 0
    reconnects: int = 0
    clock_wraps: int = 0
    clock_restarts: int = 0
    unknown_beacon_ids: Counter[int] = field(default_factory=Counter)

    def summary(self) -> str:
        frames = sum(self.frames.values())
        parts = [f"{self.bytes} bytes", f"{frames} frames", f"{self.events} events"]
        if self.errors:
            detail = ", ".join(f"{kind} {count}" for kind, count in sorted(self.errors.items()))
            parts.append(f"errors: {detail}")
        else:
            parts.append("no errors")
        if self.unknown_beacon_ids:
            ids = ", ".join(
                f"{beacon_id} ({count}x)"
                for beacon_id, count in sorted(self.unknown_beacon_ids.items())
            )
            parts.append(f"beacon ids not in the deployment: {ids}")
        if self.reconnects:
            parts.append(f"{self.reconnects} reconnects")
        if self.clock_wraps:
            parts.append(f"{self.clock_wraps} clock wraps")
        if self.clock_restarts:
            parts.append(f"{self.clock_restarts} board clock restarts")
        return "; ".join(parts)


class DecoderErrorTracker:
    """Copies the growth of a decoder's cumulative ``errors`` Counter into ``SourceStats``."""

    def __init__(self, stats: SourceStats) -> None:
        self._stats = stats
        self._seen: Counter[str] = Counter()

    def update(self, decoder_errors: Mapping[str, int]) -> None:
        for kind, count in decoder_errors.items():
            grown = count - self._seen[kind]
            if grown > 0:
                self._stats.errors[kind] += grown
                self._seen[kind] = count

    def restart(self) -> None:
        """Call when the decoder is replaced by a fresh one (its counters start at zero)."""
        self._seen.clear()


class ClockUnwrapper:
    """The board's 32-bit microsecond clock -> seconds since the first stamped frame.

    A step forward of less than half the clock period is taken as forward time (so a wrap at
    2^32 us is just a small step); anything else is time going backwards: the caller drops that
    frame. A run of :data:`CLOCK_RESTART_FRAMES` consistent backwards frames is a board reset:
    the clock is re-anchored so that robot time keeps increasing.
    """

    def __init__(self, stats: SourceStats) -> None:
        self._stats = stats
        self._last_raw_us: int | None = None
        self._unwrapped_us = 0
        self._pending_raw_us: list[int] = []

    def to_seconds(self, raw_us: int) -> float | None:
        raw_us %= CLOCK_MODULUS_US
        if self._last_raw_us is None:
            self._last_raw_us = raw_us
            return 0.0
        step_us = (raw_us - self._last_raw_us) % CLOCK_MODULUS_US
        if step_us < _HALF_CLOCK_US:
            if raw_us < self._last_raw_us:
                self._stats.clock_wraps += 1
            self._advance(raw_us, step_us)
            return self._unwrapped_us / 1e6
        return self._backwards(raw_us)

    def _advance(self, raw_us: int, step_us: int) -> None:
        self._unwrapped_us += step_us
        self._last_raw_us = raw_us
        self._pending_raw_us.clear()

    def _backwards(self, raw_us: int) -> float | None:
        self._stats.errors["time_backwards"] += 1
        pending = self._pending_raw_us
        if pending and (raw_us - pending[-1]) % CLOCK_MODULUS_US >= _HALF_CLOCK_US:
            pending.clear()
        pending.append(raw_us)
        if len(pending) < CLOCK_RESTART_FRAMES:
            return None
        # The board restarted: continue robot time 1 us after the last accepted frame, so the
        # frames of the new run keep their spacing and time never goes backwards.
        self._stats.clock_restarts += 1
        log.warning(
            "robot clock went back from %d us to %d us for %d frames: board restarted, "
            "re-anchoring robot time",
            self._last_raw_us,
            pending[0],
            len(pending),
        )
        self._unwrapped_us += 1 + (raw_us - pending[0]) % CLOCK_MODULUS_US
        self._last_raw_us = raw_us
        pending.clear()
        return self._unwrapped_us / 1e6


def _fingerprint_text(value: int) -> str:
    return f"0x{value:08x}"


class FrameConverter:
    """Turns ``beaconnav.protocol.Frame`` objects into events; one instance per session.

    ``known_beacon_ids``: the deployment's ids; frames naming another beacon are counted in
    ``stats.unknown_beacon_ids`` and dropped. ``expected_fingerprint`` defaults to this host's
    ``beaconnav.protocol.FINGERPRINT``.
    """

    def __init__(
        self,
        stats: SourceStats,
        known_beacon_ids: Collection[int] | None = None,
        expected_fingerprint: int | None = None,
    ) -> None:
        if expected_fingerprint is None:
            expected_fingerprint = int(FINGERPRINT)
        self.stats = stats
        self.expected_fingerprint = expected_fingerprint
        self._known_ids = None if known_beacon_ids is None else frozenset(known_beacon_ids)
        self._clock = ClockUnwrapper(stats)
        #: False for a recorder: a board with another protocol is exactly what one records
        #: to look at later, so its STATUS is counted and warned about once, not fatal.
        self.refuse_foreign_fingerprint = True
        #: Who made the recording being read ("beaconnav 0.1.0", from its metadata), for messages.
        self.written_by: str | None = None
        self._older_seen: set[int] = set()

    def convert(self, frame: Any, host_time_s: float | None = None) -> Event | None:
        """One frame -> one event, or None when the frame is counted and dropped."""
        kind: str = frame.type
        fields: dict[str, Any] = frame.fields
        self.stats.frames[kind] += 1
        event = self._convert(kind, fields, host_time_s)
        if event is not None:
            self.stats.events += 1
        return event

    def _foreign_fingerprint(self, board: int) -> str | None:
        """None when this host reads a board that sends ``board`` (an earlier release whose
        frames are laid out as this host's: beaconnav.protocol.history); else what is wrong."""
        if self.expected_fingerprint != FINGERPRINT:  # a caller's own expectation: exact match
            return (
                f"protocol fingerprint {_fingerprint_text(board)}, this host expects "
                f"{_fingerprint_text(self.expected_fingerprint)}: update firmware or host"
            )
        verdict = judge_fingerprint(board, self.written_by)
        if not verdict.readable:
            return verdict.describe
        if board not in self._older_seen:
            self._older_seen.add(board)
            log.info("board speaks %s: read as usual", verdict.describe)
        return None

    def _known(self, beacon_id: int) -> bool:
        if self._known_ids is None or beacon_id in self._known_ids:
            return True
        if beacon_id not in self.stats.unknown_beacon_ids:
            log.warning("frame from beacon id %d, which is not in the deployment", beacon_id)
        self.stats.unknown_beacon_ids[beacon_id] += 1
        self.stats.errors["unknown_beacon"] += 1
        return False

    def _robot_time(self, fields: dict[str, Any]) -> float | None:
        return self._clock.to_seconds(int(fields["t_us"]))

    def _convert(
        self, kind: str, fields: dict[str, Any], host_time_s: float | None
    ) -> Event | None:
        if kind == "RANGE":
            beacon_id = int(fields["beacon_id"])
            range_mm = float(fields["range_mm"])
            if not math.isfinite(range_mm):
                self.stats.errors["non_finite"] += 1
                return None
            t_s = self._robot_time(fields)
            if t_s is None or not self._known(beacon_id):
                return None
            return RangeEvent(
                t_s=t_s,
                beacon_id=beacon_id,
                seq=int(fields["seq"]),
                range_m=range_mm / 1000.0,
                tof_us=float(fields["tof_us"]),
                temperature_cC=int(fields["temperature_cC"]),
                flags=int(fields["flags"]),
                host_time_s=host_time_s,
            )
        if kind == "RANGE_TIMEOUT":
            beacon_id = int(fields["beacon_id"])
            t_s = self._robot_time(fields)
            if t_s is None or not self._known(beacon_id):
                return None
            return TimeoutEvent(
                t_s=t_s,
                beacon_id=beacon_id,
                seq=int(fields["seq"]),
                reason=int(fields["reason"]),
                host_time_s=host_time_s,
            )
        if kind == "ODOMETRY":
            t_s = self._robot_time(fields)
            if t_s is None:
                return None
            return OdometryEvent(
                t_s=t_s,
                dx_m=float(fields["dx_mm"]) / 1000.0,
                dy_m=float(fields["dy_mm"]) / 1000.0,
                dtheta_rad=float(fields["dtheta_mrad"]) / 1000.0,
                host_time_s=host_time_s,
            )
        if kind == "STATUS":
            board = int(fields["protocol_fingerprint"])
            if board != self.expected_fingerprint:
                problem = self._foreign_fingerprint(board)
                if problem is not None:
                    self.stats.errors["fingerprint_mismatch"] += 1
                    if not self.refuse_foreign_fingerprint:
                        if self.stats.errors["fingerprint_mismatch"] == 1:
                            log.warning(
                                "board speaks %s: recording anyway (read it with a matching "
                                "beaconnav)",
                                problem,
                            )
                        return None
                    raise BeaconnavError(f"board speaks {problem}")
            return StatusEvent(t_s=None, fields=dict(fields), host_time_s=host_time_s)
        if kind == "LOG":
            return LogEvent(
                t_s=None,
                level=int(fields["level"]),
                text=str(fields["text"]),
                host_time_s=host_time_s,
            )
        # CONFIG / ACK / BEACON_CONFIG are requests and replies, not observations (they are
        # still counted in stats.frames).
        return None
