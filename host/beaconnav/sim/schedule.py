"""The robot board's ping schedule, as the firmware runs it (firmware/lib/robot_scheduler).

A board pings the beacon ids of its CONFIG schedule in turn, one per cycle; the schedule holds
at most 8 ids. The cycle is the CONFIG ``slot_us`` (``TIMING_SLOT_MIN_US..TIMING_SLOT_MAX_US``;
the spec's ``TIMING_DEFAULT_SLOT_US`` when not set), stretched to the board's minimum cycle, the
spec's derived ``TIMING_MIN_CYCLE_US`` (one ping's radio and sound at the design temperature,
but never below the SRF04's trigger interval). Every ping, heard or not, advances the 16-bit
``seq``.
"""

from __future__ import annotations

from beaconnav.errors import BeaconnavError
from beaconnav.protocol.constants import (
    TIMING_MIN_CYCLE_US,
    TIMING_SLOT_MAX_US,
    TIMING_SLOT_MIN_US,
)

# CONFIG (protocol/spec.yaml): beacon_ids has 8 slots.
MAX_SCHEDULED_BEACONS = 8
SEQ_MODULUS = 1 << 16  # RANGE.seq / RANGE_TIMEOUT.seq are u16


def board_cycle_us(slot_us: int) -> int:
    """The cycle a board runs for CONFIG ``slot_us`` (RobotScheduler::cycle_us()): the slot,
    stretched to the minimum cycle, which the firmware's min_cycle_us() returns for the default
    schedule at any temperature above the design one (the simulated board keeps the spec's
    range and guard)."""
    if not TIMING_SLOT_MIN_US <= slot_us <= TIMING_SLOT_MAX_US:
        raise BeaconnavError(
            f"slot_us must be in {TIMING_SLOT_MIN_US}..{TIMING_SLOT_MAX_US} (the CONFIG range), "
            f"not {slot_us}"
        )
    return max(slot_us, TIMING_MIN_CYCLE_US)


def default_schedule(ids: list[int]) -> tuple[int, ...]:
    """What a board pings when nobody chooses: the first 8 beacons in deployment order."""
    return tuple(ids[:MAX_SCHEDULED_BEACONS])


def check_schedule(schedule: tuple[int, ...], ids: list[int]) -> None:
    if not 1 <= len(schedule) <= MAX_SCHEDULED_BEACONS:
        raise BeaconnavError(
            f"a schedule has 1..{MAX_SCHEDULED_BEACONS} beacon ids (CONFIG beacon_ids), "
            f"not {len(schedule)}"
        )
    unknown = [beacon_id for beacon_id in schedule if beacon_id not in ids]
    if unknown:
        raise BeaconnavError(f"scheduled beacon(s) {unknown} not in the deployment (ids: {ids})")
    if len(set(schedule)) != len(schedule):
        raise BeaconnavError(f"schedule {list(schedule)} names a beacon twice")
