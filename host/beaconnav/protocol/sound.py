"""Speed of sound from the spec's constants (``constants.sound`` in protocol/spec.yaml).

The one Python c(T): the simulator's physics and anything on the host that turns a time of
flight into a distance use it. The firmware evaluates the same formula in Q32 integers
(firmware/lib/ranging/bn_ranging.h); the two agree to < 1 mm/s (tests/protocol/test_constants.py).
"""

from __future__ import annotations

import math

from beaconnav.protocol.constants import SOUND_SPEED_0C_MM_PER_S, SOUND_ZERO_CELSIUS_cC


def speed_of_sound_mps(temperature_c: float) -> float:
    """c(T) = c0 * sqrt(1 + T / T0) in m/s, for T in degrees Celsius (dry air)."""
    zero_celsius_c = SOUND_ZERO_CELSIUS_cC / 100.0
    return SOUND_SPEED_0C_MM_PER_S / 1000.0 * math.sqrt(1.0 + temperature_c / zero_celsius_c)
