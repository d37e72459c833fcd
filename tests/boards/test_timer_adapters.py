"""The boards' real timer adapters (firmware/beacon/beacon_timer1.cpp, firmware/robot/
robot_timers.cpp), linked into small probe images and run in simavr with pins driven at known
CPU cycles: what they timestamp and the pulses they make, measured in cycles (16 per us).

simavr models the input capture and output compare units but not everything (not the shared
prescaler halt, nor the capture noise canceller), so the tolerances are one 0.5 us tick, plus
simavr's start skew between the robot's two timers.
"""

from __future__ import annotations

import subprocess
from pathlib import Path

import pytest

from beaconnav.protocol.constants import TIMING_BEACON_BURST_LATENCY_US, TIMING_TRIGGER_PULSE_US
from tests.boards.scripts import REPO_ROOT, compile_simavr_tool, load_script

build_flags = load_script("firmware/build_flags.py")
ARDUINO_AVR = Path("/usr/share/arduino/hardware/arduino/avr")
CYCLES_PER_US = 16
LATENCY_US = TIMING_BEACON_BURST_LATENCY_US
PULSE_US = TIMING_TRIGGER_PULSE_US


@pytest.fixture(scope="module")
def harness(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return compile_simavr_tool("simavr_pins.c", tmp_path_factory.mktemp("simavr"))


def build_probe(board: str, source: str, avr_out: Path, directory: Path) -> Path:
    target = build_flags.TARGETS[board]
    modules = ["hal", "protocol"]
    command = [
        "avr-g++",
        f"-mmcu={target.mcu}",
        f"-DF_CPU={target.f_cpu}L",
        "-DARDUINO=10807",
        f"-DARDUINO_{target.arduino_board}",
        "-DARDUINO_ARCH_AVR",
        "-Os",
        "-flto",
        "-fno-exceptions",
        "-fno-threadsafe-statics",
        *build_flags.common_flags(board, {}),
        *build_flags.STRICT_FLAGS,
        f"-I{ARDUINO_AVR / 'cores' / 'arduino'}",
        f"-I{ARDUINO_AVR / 'variants' / target.variant}",
        f"-I{ARDUINO_AVR / 'libraries' / 'SPI' / 'src'}",
        f"-I{next(avr_out.glob('rf24-*'))}",
        "-Ifirmware/lib",
        *[f"-Ifirmware/lib/{module}" for module in modules],
        f"-Ifirmware/{board}",
        "-o",
        str(directory / f"{board}_probe.elf"),
        str(REPO_ROOT / "tests" / "boards" / "probes" / source),
        *[str(path) for path in sorted((REPO_ROOT / "firmware" / board).glob("*_timer*.cpp"))],
        "-Wl,--gc-sections",
        str(avr_out / board / "libcore.a"),
    ]
    subprocess.run(command, cwd=REPO_ROOT, check=True, capture_output=True)
    return directory / f"{board}_probe.elf"


def simulate(
    harness: Path, elf: Path, mcu: str, directory: Path, drives: list[str], watch: list[str]
) -> tuple[list[list[str]], dict[str, list[tuple[int, int]]]]:
    uart, pins = directory / "uart.txt", directory / "pins.txt"
    command = [str(harness), str(elf), mcu, "0.2", str(uart), str(pins)]
    for drive in drives:
        command += ["drive", drive]
    for pin in watch:
        command += ["watch", pin]
    subprocess.run(command, check=True, capture_output=True, timeout=60)
    lines = [line.split() for line in uart.read_text().splitlines()]
    changes: dict[str, list[tuple[int, int]]] = {pin: [] for pin in watch}
    for fields in (line.split() for line in pins.read_text().splitlines()):
        if fields[0] in changes:  # "drive ..." lines log the harness's own inputs
            name, level, cycle = fields
            changes[name].append((int(level), int(cycle)))
    return lines, changes


def test_that_the_beacon_raises_trig_800_us_after_the_radio_irq_for_10_us(
    harness: Path, avr_out: Path, tmp_path: Path
) -> None:
    elf = build_probe("beacon", "beacon_timer_probe.cpp", avr_out, tmp_path)
    irq_cycles = [1_600_000, 2_400_003]  # IRQ falls (PB0 = ICP1) at 100 ms and ~150 ms
    drives = ["0:B:0:1"]
    for cycle in irq_cycles:
        drives += [f"{cycle}:B:0:0", f"{cycle + 1600}:B:0:1"]
    lines, changes = simulate(harness, elf, "atmega328p", tmp_path, drives, ["B:1"])
    reports = [line for line in lines if line[0] == "irq"]
    assert [line[3] for line in reports] == ["1", "1"]  # both bursts armed
    rises = [cycle for level, cycle in changes["B:1"] if level == 1]
    falls = [cycle for level, cycle in changes["B:1"] if level == 0 and cycle > rises[0]]
    assert len(rises) == len(irq_cycles) and len(falls) == len(irq_cycles)
    for irq, rise, fall in zip(irq_cycles, rises, falls, strict=True):
        assert abs((rise - irq) - LATENCY_US * CYCLES_PER_US) <= 8  # one 0.5 us tick
        assert abs((fall - rise) - PULSE_US * CYCLES_PER_US) <= 4  # compare-made: exact
    # The captured IRQ times are 50 ms apart on the adapter's us clock, as they were driven.
    first, second = (int(line[1]) * 16 + int(line[2]) for line in reports)
    assert abs((second - first) - (irq_cycles[1] - irq_cycles[0])) <= 8


def test_that_the_robot_times_an_echo_against_the_radio_irq_on_one_time_base(
    harness: Path, avr_out: Path, tmp_path: Path
) -> None:
    elf = build_probe("robot", "robot_timer_probe.cpp", avr_out, tmp_path)
    tx_done, echo_rise, arrival = 800_000, 810_000, 900_001  # cycles; arm() runs at ~20 ms
    drives = [
        "0:L:0:1",  # IRQ (PL0 = ICP4) idle high
        "0:L:1:0",  # ECHO (PL1 = ICP5) idle low, so arm() is not refused as busy
        f"{tx_done}:L:0:0",
        f"{tx_done + 1600}:L:0:1",
        f"{echo_rise}:L:1:1",
        f"{arrival}:L:1:0",
    ]
    lines, changes = simulate(harness, elf, "atmega2560", tmp_path, drives, ["L:2"])
    assert ["armed", "0"] in lines
    irq = next(line for line in lines if line[0] == "irq")
    echo = next(line for line in lines if line[0] == "arrival")
    assert sum(1 for line in lines if line[0] == "arrival") == 1  # the rising edge is not one
    tof_q4 = (int(echo[1]) * 16 + int(echo[2])) - (int(irq[1]) * 16 + int(irq[2]))
    # 16 cycles = 16 q4 = 1 us. Allowed: one 0.5 us tick (8) plus the ~9 cycles by which simavr
    # starts Timer 5 after Timer 4 (it does not model the GTCCR prescaler halt that starts them
    # together on the chip). A wrong prescaler or time base would be off by thousands.
    assert abs(tof_q4 - (arrival - tx_done)) <= 8 + 16
    # arm() pulsed TRIG (PL2) for at least the SRF04's 10 us minimum.
    trig = changes["L:2"]
    rise = next(cycle for level, cycle in trig if level == 1)
    fall = next(cycle for level, cycle in trig if level == 0 and cycle > rise)
    assert PULSE_US * CYCLES_PER_US <= fall - rise <= (PULSE_US + 1) * CYCLES_PER_US


def test_that_the_robot_refuses_to_arm_while_echo_is_still_high(
    harness: Path, avr_out: Path, tmp_path: Path
) -> None:
    elf = build_probe("robot", "robot_timer_probe.cpp", avr_out, tmp_path)
    # ECHO high from an earlier unanswered cycle when arm() runs; it falls at 100 ms.
    drives = ["0:L:0:1", "0:L:1:1", "1600000:L:1:0"]
    lines, changes = simulate(harness, elf, "atmega2560", tmp_path, drives, ["L:2"])
    assert ["armed", "1"] in lines  # counted as a busy arm
    assert not [line for line in lines if line[0] == "arrival"]  # the late fall is not a burst
    assert all(level == 0 for level, _ in changes["L:2"])  # and no TRIG pulse was sent
