#!/usr/bin/env python3
"""The one source of build flags for the AVR images, read by both build routes.

PlatformIO (``platformio.ini``) runs ``python firmware/build_flags.py <env>`` for ``build_flags``
and ``... <env> --strict`` for ``build_src_flags``; the offline CI build (``firmware/avr.mk``)
runs the same commands, plus ``--target`` for the chip facts that PlatformIO takes from its
board definition. So both routes compile our code with the same defines and warnings.

Only the standard library is used: PlatformIO runs this with whatever ``python`` is on PATH.

``BEACON_ID`` (environment variable, default 1) is the beacon's id baked into the image; the
deployment sheet prints one per beacon: ``BEACON_ID=3 make firmware`` or
``BEACON_ID=3 pio run -e beacon``. It only seeds an empty EEPROM; an id stored over serial wins.

``RADIO_CHANNEL`` (0..83, default 76) and ``RADIO_ADDRESS`` (5 letters or digits, default
``BNAV1``) are the site's nRF24 channel and address, the same for the robot and every beacon of
one installation: two sites (or two robots' beacon sets) side by side use different ones. The
deployment sheet prints them next to ``BEACON_ID``.
"""

from __future__ import annotations

import argparse
import os
import sys
from dataclasses import dataclass, field

# Firmware version reported in STATUS/SYNC as major << 8 | minor.
FW_VERSION_MAJOR = 0
FW_VERSION_MINOR = 1

BEACON_ID_MIN = 1
BEACON_ID_MAX = 254  # 255 addresses every beacon (protocol/spec.yaml PING.beacon_id)

# nRF24L01+ channel n is 2400 + n MHz; the 2.4 GHz ISM band ends at 2483.5 MHz, and a 1 Mbit/s
# carrier is ~1 MHz wide, so channel 83 is the highest one inside the band.
RADIO_CHANNEL_MAX = 83
# 2.476 GHz: RF24's own default, clear of Bluetooth LE's advertising channels (2402, 2426,
# 2480 MHz); it overlaps Wi-Fi channels 11-13, which the short, CRC-checked PINGs tolerate.
RADIO_CHANNEL_DEFAULT = 76
RADIO_ADDRESS_LEN = 5  # nRF24 address width in bytes (SETUP_AW = 5)
RADIO_ADDRESS_DEFAULT = "BNAV1"

# Warnings for our own code (firmware/beacon, firmware/robot, firmware/lib). The Arduino core
# and RF24 are third-party and compiled without these.
STRICT_FLAGS = ["-Wall", "-Wextra", "-Werror", "-Wshadow"]

# Applied to every translation unit of an image, ours and third-party alike.
COMMON_FLAGS = [
    # Match the native test build (tests/firmware/CMakeLists.txt). avr-g++ 5.4 has no C++
    # standard library headers: use <stdint.h>, <string.h>, <math.h>, not <cstdint>.
    "-std=gnu++17",
    "-ffunction-sections",
    "-fdata-sections",
    "-Ihardware",
]


@dataclass(frozen=True)
class Target:
    """One firmware image: the chip facts PlatformIO gets from its board file, plus our defines."""

    mcu: str
    f_cpu: int
    arduino_board: str  # ARDUINO_<this> define, as the Arduino IDE's boards.txt sets it
    variant: str  # Arduino core variant directory (pin tables)
    defines: dict[str, str] = field(default_factory=dict)


ROBOT_DEFINES = {
    "BN_BOARD_ROBOT": "1",
    # The core's default 64-byte serial TX buffer holds one LOG frame; 128 holds a STATUS and
    # a few RANGE frames, so SerialLink::write (which never blocks) rarely has to refuse one.
    # A core-wide define: PlatformIO applies build_flags to the core too, as avr.mk does.
    "SERIAL_TX_BUFFER_SIZE": "128",
}

TARGETS: dict[str, Target] = {
    # Arduino Pro Mini 5 V / 16 MHz (ATmega328P); PlatformIO board pro16MHzatmega328.
    "beacon": Target(
        mcu="atmega328p",
        f_cpu=16_000_000,
        arduino_board="AVR_PRO",
        variant="eightanaloginputs",
        defines={"BN_BOARD_BEACON": "1"},
    ),
    # Seeeduino Mega 2560 / Arduino Mega 2560 (ATmega2560, 16 MHz); PlatformIO board
    # megaatmega2560.
    "robot": Target(
        mcu="atmega2560",
        f_cpu=16_000_000,
        arduino_board="AVR_MEGA2560",
        variant="mega",
        defines=ROBOT_DEFINES,
    ),
    # The original Seeeduino Mega (and Arduino Mega) carries an ATmega1280: half the flash,
    # the same pins, timers and vector numbers; PlatformIO board megaatmega1280.
    "robot_1280": Target(
        mcu="atmega1280",
        f_cpu=16_000_000,
        arduino_board="AVR_MEGA",
        variant="mega",
        defines=ROBOT_DEFINES,
    ),
    # The robot board with its host link on an MCP2515 CAN module as well as USB serial.
    "robot_can": Target(
        mcu="atmega2560",
        f_cpu=16_000_000,
        arduino_board="AVR_MEGA2560",
        variant="mega",
        defines={**ROBOT_DEFINES, "BN_HOST_LINK_CAN": "1"},
    ),
}


# The host build of the portable modules for `pio test -e native` (CI uses CMake with the same
# standard and define: tests/firmware/CMakeLists.txt).
NATIVE_FLAGS = ["-std=c++17", "-DBN_NATIVE=1", "-Ihardware"]

ENV_NAMES = [*TARGETS, "native"]


class FlagError(Exception):
    """A bad environment name or BEACON_ID; reported as one line."""


def beacon_id_from_environment(environ: dict[str, str]) -> int:
    raw = environ.get("BEACON_ID", "1").strip()
    try:
        beacon_id = int(raw, 0)
    except ValueError:
        raise FlagError(f"BEACON_ID={raw!r} is not an integer") from None
    if not BEACON_ID_MIN <= beacon_id <= BEACON_ID_MAX:
        raise FlagError(f"BEACON_ID={beacon_id} is outside {BEACON_ID_MIN}..{BEACON_ID_MAX}")
    return beacon_id


def radio_channel_from_environment(environ: dict[str, str]) -> int:
    raw = environ.get("RADIO_CHANNEL", str(RADIO_CHANNEL_DEFAULT)).strip()
    try:
        channel = int(raw, 10)
    except ValueError:
        raise FlagError(f"RADIO_CHANNEL={raw!r} is not an integer") from None
    if not 0 <= channel <= RADIO_CHANNEL_MAX:
        raise FlagError(
            f"RADIO_CHANNEL={channel} is outside 0..{RADIO_CHANNEL_MAX} "
            f"(2400 + {channel} MHz is outside the 2.4 GHz ISM band)"
        )
    return channel


def radio_address_from_environment(environ: dict[str, str]) -> bytes:
    raw = environ.get("RADIO_ADDRESS", RADIO_ADDRESS_DEFAULT).strip()
    if len(raw) != RADIO_ADDRESS_LEN or not (raw.isascii() and raw.isalnum()):
        raise FlagError(
            f"RADIO_ADDRESS={raw!r} must be {RADIO_ADDRESS_LEN} ASCII letters or digits"
        )
    if len(set(raw)) == 1:
        # One repeated byte is the kind of address the nRF24 datasheet warns noise can match.
        raise FlagError(f"RADIO_ADDRESS={raw!r} repeats one character: use a varied address")
    return raw.encode("ascii")


def radio_flags(environ: dict[str, str]) -> list[str]:
    """The site's channel and address as defines (bn_board_config.h uses them)."""
    channel = radio_channel_from_environment(environ)
    address = radio_address_from_environment(environ)
    return [
        f"-DBN_RADIO_CHANNEL={channel}",
        "-DBN_RADIO_ADDRESS_BYTES=" + ",".join(f"0x{byte:02X}" for byte in address),
    ]


def common_flags(env_name: str, environ: dict[str, str]) -> list[str]:
    """Defines and code-generation flags for every source file of the image."""
    if env_name == "native":
        return list(NATIVE_FLAGS)
    target = TARGETS[env_name]
    flags = list(COMMON_FLAGS)
    version = (FW_VERSION_MAJOR << 8) | FW_VERSION_MINOR
    flags.append(f"-DBN_FW_VERSION=0x{version:04X}")
    for name, value in target.defines.items():
        flags.append(f"-D{name}={value}")
    flags.extend(radio_flags(environ))
    if env_name == "beacon":
        flags.append(f"-DBEACON_ID={beacon_id_from_environment(environ)}")
    return flags


def target_flags(env_name: str) -> list[str]:
    """Chip facts for avr.mk (PlatformIO sets the same from board = ...)."""
    if env_name not in TARGETS:
        raise FlagError(f"env {env_name!r} is not an AVR image: it has no --target")
    target = TARGETS[env_name]
    return [
        f"MCU={target.mcu}",
        f"F_CPU={target.f_cpu}L",
        f"ARDUINO_BOARD={target.arduino_board}",
        f"VARIANT={target.variant}",
    ]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("env", help="one of: " + ", ".join(ENV_NAMES))
    part = parser.add_mutually_exclusive_group()
    part.add_argument("--strict", action="store_true", help="warning flags for our own code")
    part.add_argument("--target", action="store_true", help="MCU/F_CPU/board/variant for avr.mk")
    args = parser.parse_args(argv)
    if args.env not in ENV_NAMES:
        print(
            f"build_flags.py: error: unknown env {args.env!r} (known: {', '.join(ENV_NAMES)})",
            file=sys.stderr,
        )
        return 2
    try:
        if args.strict:
            flags = list(STRICT_FLAGS)
        elif args.target:
            flags = target_flags(args.env)
        else:
            flags = common_flags(args.env, dict(os.environ))
    except FlagError as error:
        print(f"build_flags.py: error: {error}", file=sys.stderr)
        return 2
    print(" ".join(flags))
    return 0


if __name__ == "__main__":
    sys.exit(main())
