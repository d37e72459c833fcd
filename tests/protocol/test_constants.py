"""The generated constants: the Python side of the minimum cycle and of c(T).

The firmware pins the same things in tests/firmware (test_robot_scheduler: the constexpr
minimum cycle equals the generated one; test_ranging: its c(T) is the textbook value).
"""

from __future__ import annotations

import pytest

from beaconnav.protocol import constants as k
from beaconnav.protocol.sound import speed_of_sound_mps
from protocol.gen.derived import speed_of_sound_mm_per_s

SOUND = {
    "speed_0c_mm_per_s": k.SOUND_SPEED_0C_MM_PER_S,
    "zero_celsius_cC": k.SOUND_ZERO_CELSIUS_cC,
}


def test_that_the_speed_of_sound_at_twenty_degrees_is_the_textbook_value() -> None:
    # Independent reference: 343.2 m/s for dry air at 20 C (e.g. Kaye & Laby), not the spec's c0.
    assert speed_of_sound_mps(20.0) == pytest.approx(343.2, abs=0.3)


@pytest.mark.parametrize(
    "temperature_cC",
    range(k.SOUND_TEMPERATURE_MIN_cC, k.SOUND_TEMPERATURE_MAX_cC + 1, 250),
)
def test_that_the_floating_point_and_the_firmwares_integer_speed_agree(
    temperature_cC: int,
) -> None:
    board_mm_per_s = speed_of_sound_mm_per_s(temperature_cC, **SOUND)
    exact_mm_per_s = speed_of_sound_mps(temperature_cC / 100.0) * 1000.0
    # rounded down twice (the square root, then the Q32 product): never above, at most 1 mm/s below
    assert 0.0 <= exact_mm_per_s - board_mm_per_s <= 1.0 + 1e-6


def test_that_the_design_speed_is_c_at_the_design_temperature() -> None:
    exact_mm_per_s = speed_of_sound_mps(k.SOUND_DESIGN_TEMPERATURE_cC / 100.0) * 1000.0
    assert 0.0 <= exact_mm_per_s - k.SOUND_DESIGN_SPEED_MM_PER_S <= 1.0 + 1e-6


def test_that_the_ping_floor_is_its_parts_with_the_window_at_the_design_temperature() -> None:
    # The capture window in exact arithmetic; the board rounds c down to whole mm/ms, so its
    # window is up to 0.4 % longer, never shorter.
    design_mm_per_us = speed_of_sound_mps(k.SOUND_DESIGN_TEMPERATURE_cC / 100.0) / 1000.0
    window_us = k.RANGE_CAPTURE_MAX_MM / design_mm_per_us
    parts_us = (
        k.TIMING_TX_ALLOWANCE_US
        + k.TIMING_BEACON_BURST_LATENCY_US
        + k.TIMING_CAPTURE_MARGIN_US
        + k.TIMING_CAPTURE_SETTLE_US
        + k.TIMING_GUARD_US
    )
    assert window_us <= k.TIMING_DESIGN_CAPTURE_WINDOW_US - k.TIMING_CAPTURE_MARGIN_US
    assert parts_us + window_us <= k.TIMING_PING_FLOOR_US < parts_us + window_us * 1.004
    assert (
        parts_us - k.TIMING_CAPTURE_MARGIN_US + k.TIMING_DESIGN_CAPTURE_WINDOW_US
    ) == k.TIMING_PING_FLOOR_US


def test_that_the_minimum_cycle_is_the_ping_floor_but_never_below_the_trigger_interval() -> None:
    expected_us = max(k.TIMING_PING_FLOOR_US, k.TIMING_RECEIVER_TRIGGER_INTERVAL_US)
    assert expected_us == k.TIMING_MIN_CYCLE_US


def test_that_the_default_slot_fits_the_minimum_cycle_and_the_config_range() -> None:
    assert k.TIMING_MIN_CYCLE_US <= k.TIMING_DEFAULT_SLOT_US
    assert k.TIMING_SLOT_MIN_US <= k.TIMING_DEFAULT_SLOT_US <= k.TIMING_SLOT_MAX_US <= 0xFFFF
