"""Values derived from the spec's `constants`, with the firmware's integer arithmetic.

The robot firmware computes the same numbers as constexpr (firmware/lib/ranging/bn_sound.h,
firmware/lib/robot_scheduler/bn_robot_scheduler.h) and a static_assert plus a native test pin
that they equal what is generated from here, so C++ and Python cannot drift. The arithmetic is
the firmware's on purpose (Q32 speed from one integer square root, travel time in whole mm/ms
rounded up): the derived minimum cycle is then the exact number of microseconds the board runs.
"""

from __future__ import annotations

from math import isqrt
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from protocol.gen.model import Constant, Spec

# What the derivations and the generated code read (the spec may hold more).
REQUIRED: tuple[tuple[str, str], ...] = (
    ("timing", "beacon_burst_latency_us"),
    ("timing", "tx_allowance_us"),
    ("timing", "capture_margin_us"),
    ("timing", "capture_settle_us"),
    ("timing", "guard_us"),
    ("timing", "receiver_trigger_interval_us"),
    ("timing", "default_slot_us"),
    ("timing", "slot_min_us"),
    ("timing", "slot_max_us"),
    ("sound", "speed_0c_mm_per_s"),
    ("sound", "zero_celsius_cC"),
    ("sound", "design_temperature_cC"),
    ("sound", "default_temperature_cC"),
    ("sound", "temperature_min_cC"),
    ("sound", "temperature_max_cC"),
    ("range", "capture_max_mm"),
    ("range", "coverage_default_mm"),
)
# (mm/s)^2 -> (mm/us)^2
_US_PER_S_SQUARED = 10**12


def squared_speed_per_kelvin_q64(speed_0c_mm_per_s: int, zero_celsius_cC: int) -> int:
    """K = round(c0^2 * 2^64 / (T0 * 10^12)): k_q32(T)^2 = K * (T0 + T), c in mm/us as Q32."""
    numerator = speed_0c_mm_per_s**2 << 64
    denominator = zero_celsius_cC * _US_PER_S_SQUARED
    return (numerator + denominator // 2) // denominator


def speed_of_sound_mm_per_s(
    temperature_cC: int, *, speed_0c_mm_per_s: int, zero_celsius_cC: int
) -> int:
    """c(T) in mm/s rounded down, exactly as the firmware's speed_of_sound_mm_per_s()."""
    k = squared_speed_per_kelvin_q64(speed_0c_mm_per_s, zero_celsius_cC)
    mm_per_us_q32 = isqrt(k * (zero_celsius_cC + temperature_cC))
    return (mm_per_us_q32 * 1_000_000) >> 32


def travel_time_us(range_mm: int, speed_mm_per_s: int) -> int:
    """The firmware's travel_time_us(): whole mm/ms rounded down, time rounded up."""
    speed_mm_per_ms = max(1, speed_mm_per_s // 1000)
    return -(-range_mm * 1000 // speed_mm_per_ms)


def capture_window_us(spec: Spec, speed_mm_per_s: int) -> int:
    """The robot's capture window for the spec's capture range at this speed of sound."""
    return travel_time_us(spec.constant("range", "capture_max_mm"), speed_mm_per_s) + (
        spec.constant("timing", "capture_margin_us")
    )


def ping_cycle_floor_us(spec: Spec, speed_mm_per_s: int) -> int:
    """The firmware's ping_cycle_floor_us() for the default schedule (spec range and guard):
    one ping's radio and sound, TX allowance + burst latency + window + settle + guard."""
    return (
        spec.constant("timing", "tx_allowance_us")
        + spec.constant("timing", "beacon_burst_latency_us")
        + capture_window_us(spec, speed_mm_per_s)
        + spec.constant("timing", "capture_settle_us")
        + spec.constant("timing", "guard_us")
    )


def min_cycle_us(spec: Spec, speed_mm_per_s: int) -> int:
    """The firmware's minimum cycle: the ping's floor, but never below the receiver's trigger
    interval."""
    return max(
        ping_cycle_floor_us(spec, speed_mm_per_s),
        spec.constant("timing", "receiver_trigger_interval_us"),
    )


def derive(spec: Spec) -> list[Constant]:
    from protocol.gen.model import Constant, SpecError

    def c(group: str, name: str) -> int:
        try:
            return spec.constant(group, name)
        except KeyError:
            raise SpecError(f"constants.{group}.{name} is missing") from None

    for group, name in REQUIRED:
        c(group, name)  # a missing one is a SpecError naming it, before any arithmetic
    design_cC = c("sound", "design_temperature_cC")
    for name in ("design_temperature_cC", "default_temperature_cC"):
        if (
            not c("sound", "temperature_min_cC")
            <= c("sound", name)
            <= c("sound", "temperature_max_cC")
        ):
            raise SpecError(
                f"constants.sound.{name} is outside temperature_min_cC..temperature_max_cC"
            )
    speed = speed_of_sound_mm_per_s(
        design_cC,
        speed_0c_mm_per_s=c("sound", "speed_0c_mm_per_s"),
        zero_celsius_cC=c("sound", "zero_celsius_cC"),
    )
    window_us = capture_window_us(spec, speed)
    floor_us = ping_cycle_floor_us(spec, speed)
    cycle_us = min_cycle_us(spec, speed)
    default_slot_us = c("timing", "default_slot_us")
    if not c("timing", "slot_min_us") <= default_slot_us <= c("timing", "slot_max_us") <= 0xFFFF:
        raise SpecError(
            "constants.timing: needs slot_min_us <= default_slot_us <= slot_max_us <= 65535 "
            "(CONFIG.slot_us is a u16)"
        )
    if default_slot_us < cycle_us:
        raise SpecError(
            f"constants.timing.default_slot_us {default_slot_us} is shorter than the minimum "
            f"cycle {cycle_us} us it derives"
        )
    if c("range", "coverage_default_mm") > c("range", "capture_max_mm"):
        raise SpecError("constants.range.coverage_default_mm exceeds capture_max_mm")
    return [
        Constant(
            "sound",
            "design_speed_mm_per_s",
            speed,
            "Derived: c(design_temperature_cC), rounded down as the firmware does.",
        ),
        Constant(
            "timing",
            "design_capture_window_us",
            window_us,
            "Derived: capture window at the design temperature, capture_max_mm / "
            "design_speed (whole mm/ms, rounded up) + capture_margin_us.",
        ),
        Constant(
            "timing",
            "ping_floor_us",
            floor_us,
            "Derived: one ping's radio and sound at the design temperature, tx_allowance_us + "
            "beacon_burst_latency_us + design_capture_window_us + capture_settle_us + guard_us.",
        ),
        Constant(
            "timing",
            "min_cycle_us",
            cycle_us,
            "Derived: the robot's minimum time per ping with the default schedule at any "
            "temperature above the design one, max(ping_floor_us, receiver_trigger_interval_us). "
            "A shorter CONFIG.slot_us is stretched to it.",
        ),
    ]
