"""hardware/<board>/wiring.csv and the firmware's hardware/<board>/pins.h describe the same pins,
and each pin's MCU port is the one the Arduino core's variant table gives for that pin number."""

from __future__ import annotations

import csv
import re
from dataclasses import dataclass
from pathlib import Path

import pytest

from tests.boards.scripts import REPO_ROOT

VARIANTS_DIR = Path("/usr/share/arduino/hardware/arduino/avr/variants")
BOARD_VARIANT = {"beacon": "eightanaloginputs", "robot": "mega"}
POWER_SIGNALS = {"VCC", "GND", "RAW"}

PIN_DEFINE = re.compile(r"^#define (BN_PIN_\w+) +(\d+) +// P([A-L]\d)(?:/[A-Z0-9]+)?: \S.*$")


@dataclass(frozen=True)
class PinDefine:
    name: str
    arduino_pin: int
    port: str  # e.g. PB0


def read_pins_h(board: str) -> dict[str, PinDefine]:
    defines = {}
    for line in (REPO_ROOT / "hardware" / board / "pins.h").read_text().splitlines():
        if not line.startswith("#define BN_PIN_"):
            continue
        match = PIN_DEFINE.match(line)
        assert match, f"pins.h line not in the one-pin-per-line form: {line!r}"
        name, number, port = match.groups()
        assert name not in defines, f"{name} defined twice"
        defines[name] = PinDefine(name, int(number), "P" + port)
    return defines


def read_wiring(board: str) -> list[dict[str, str]]:
    with (REPO_ROOT / "hardware" / board / "wiring.csv").open(newline="") as handle:
        return list(csv.DictReader(handle))


def strip_comments(text: str) -> str:
    return re.sub(r"//[^\n]*", "", re.sub(r"/\*.*?\*/", "", text, flags=re.DOTALL))


def variant_source(variant: str) -> str:
    text = (VARIANTS_DIR / variant / "pins_arduino.h").read_text()
    # eightanaloginputs only adds A6/A7 on top of ../standard/pins_arduino.h.
    for included in re.findall(r'#include "\.\./(\w+)/pins_arduino\.h"', text):
        text += variant_source(included)
    return text


def variant_ports(variant: str) -> tuple[dict[int, str], int]:
    """Arduino pin number -> port name (PB0), from the core's PROGMEM tables; and PIN_A0."""
    source = strip_comments(variant_source(variant))

    def table(name: str) -> str:
        match = re.search(name + r"\[\] = \{(.*?)\};", source, re.DOTALL)
        assert match, f"{name} not found in the {variant} variant"
        return match.group(1)

    ports = re.findall(r"\bP([A-L])\b", table("digital_pin_to_port_PGM"))
    bits = re.findall(r"_BV\(\s*(\d)\s*\)", table("digital_pin_to_bit_mask_PGM"))
    assert ports and len(ports) == len(bits)
    a0 = re.search(r"#define PIN_A0\s+\((\d+)\)", source)
    assert a0
    pin_ports = {
        pin: f"P{port}{bit}" for pin, (port, bit) in enumerate(zip(ports, bits, strict=True))
    }
    return pin_ports, int(a0.group(1))


def arduino_pin_number(board_pin: str, a0: int) -> int:
    match = re.fullmatch(r"([DA])(\d+)", board_pin)
    assert match, f"board pin {board_pin!r} is neither Dn nor An"
    kind, number = match.group(1), int(match.group(2))
    return number if kind == "D" else a0 + number


@pytest.mark.parametrize("board", sorted(BOARD_VARIANT))
def test_that_every_pin_in_pins_h_is_wired_in_the_table(board: str) -> None:
    wired = {row["signal"] for row in read_wiring(board)}
    missing = set(read_pins_h(board)) - wired
    assert not missing, f"{board}: pins.h pins with no wire in wiring.csv: {sorted(missing)}"


@pytest.mark.parametrize("board", sorted(BOARD_VARIANT))
def test_that_every_signal_wire_in_the_table_is_a_pin_in_pins_h(board: str) -> None:
    defines = read_pins_h(board)
    for row in read_wiring(board):
        if row["signal"] in POWER_SIGNALS:
            continue
        assert row["signal"] in defines, f"{board}: {row['signal']} is not in pins.h"


@pytest.mark.parametrize("board", sorted(BOARD_VARIANT))
def test_that_table_and_pins_h_agree_on_pin_number_and_port(board: str) -> None:
    defines = read_pins_h(board)
    _, a0 = variant_ports(BOARD_VARIANT[board])
    for row in read_wiring(board):
        define = defines.get(row["signal"])
        if define is None:
            continue
        assert arduino_pin_number(row["board_pin"], a0) == define.arduino_pin, row
        assert row["mcu_pin"] == define.port, row


@pytest.mark.parametrize("board", sorted(BOARD_VARIANT))
def test_that_each_port_is_what_the_arduino_variant_maps_the_pin_to(board: str) -> None:
    ports, _ = variant_ports(BOARD_VARIANT[board])
    for define in read_pins_h(board).values():
        assert ports[define.arduino_pin] == define.port, (
            f"{board}: {define.name} = pin {define.arduino_pin} is "
            f"{ports[define.arduino_pin]} in the Arduino core, pins.h says {define.port}"
        )


@pytest.mark.parametrize("board", sorted(BOARD_VARIANT))
def test_that_no_two_signals_share_a_pin(board: str) -> None:
    numbers = [define.arduino_pin for define in read_pins_h(board).values()]
    assert len(numbers) == len(set(numbers))


def test_that_the_timer_bound_pins_are_the_capture_and_compare_pins() -> None:
    beacon = read_pins_h("beacon")
    robot = read_pins_h("robot")
    # ATmega328P: ICP1 = PB0, OC1A = PB1. ATmega2560: ICP4 = PL0, ICP5 = PL1.
    assert beacon["BN_PIN_NRF24_IRQ"].port == "PB0"
    assert beacon["BN_PIN_SRF04_TRIG"].port == "PB1"
    assert robot["BN_PIN_NRF24_IRQ"].port == "PL0"
    assert robot["BN_PIN_SRF04_ECHO"].port == "PL1"


# Pins the firmware drives or reads with digitalWrite()/digitalRead(): on a PWM pin those calls
# clear the pin's timer COM bits with an unprotected read-modify-write of TCCRnA, which would race
# the compare/capture code that owns the board's timing timers.
ARDUINO_IO_PINS = {
    "beacon": ["BN_PIN_NRF24_CE", "BN_PIN_NRF24_CSN", "BN_PIN_NRF24_IRQ", "BN_PIN_STATUS_LED"],
    "robot": [
        "BN_PIN_NRF24_CE",
        "BN_PIN_NRF24_CSN",
        "BN_PIN_NRF24_IRQ",
        "BN_PIN_STATUS_LED",
        "BN_PIN_MCP2515_CS",
        "BN_PIN_SRF04_TRIG",
    ],
}
TIMING_TIMERS = {"beacon": ("TIMER1",), "robot": ("TIMER4", "TIMER5")}


def variant_timers(variant: str) -> list[str]:
    """Arduino pin number -> PWM timer (TIMER1A, NOT_ON_TIMER, ...), for the ATmega328P/2560."""
    lines = []
    skipping = False
    # The table has `#if defined(__AVR_ATmega8__) ... #else ... #endif` branches: keep #else.
    for line in variant_source(variant).splitlines():
        stripped = line.strip()
        if stripped.startswith("#if defined(__AVR_ATmega8__)"):
            skipping = True
            continue
        if skipping and stripped.startswith("#else"):
            skipping = False
            continue
        if stripped.startswith("#endif"):
            skipping = False
            continue
        if not skipping:
            lines.append(line)
    source = strip_comments("\n".join(lines))
    match = re.search(r"digital_pin_to_timer_PGM\[\] = \{(.*?)\};", source, re.DOTALL)
    assert match
    return re.findall(r"\b(NOT_ON_TIMER|TIMER\d[A-C]?)\b", match.group(1))


@pytest.mark.parametrize("board", sorted(BOARD_VARIANT))
def test_that_no_pin_used_through_digital_io_is_a_pwm_pin_of_a_timing_timer(board: str) -> None:
    timers = variant_timers(BOARD_VARIANT[board])
    ports, _ = variant_ports(BOARD_VARIANT[board])
    assert len(timers) == len(ports)
    defines = read_pins_h(board)
    for name in ARDUINO_IO_PINS[board]:
        timer = timers[defines[name].arduino_pin]
        assert not timer.startswith(TIMING_TIMERS[board]), f"{board}: {name} is on {timer}"


def test_that_the_timer_table_parser_sees_the_known_pwm_pins() -> None:
    beacon = variant_timers("eightanaloginputs")
    robot = variant_timers("mega")
    assert beacon[9] == "TIMER1A" and beacon[10] == "TIMER1B" and beacon[3] == "TIMER2B"
    assert robot[46] == "TIMER5A" and robot[6] == "TIMER4A" and robot[49] == "NOT_ON_TIMER"


def test_that_a_malformed_pins_line_is_rejected() -> None:
    assert PIN_DEFINE.match("#define BN_PIN_X 7  // PD7: fine")
    assert not PIN_DEFINE.match("#define BN_PIN_X 7")  # no comment
    assert not PIN_DEFINE.match("#define BN_PIN_X 7  // just words")  # no port
