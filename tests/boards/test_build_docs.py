"""The builder's guide (hardware/BUILD.md, hardware/README.md) gives the code's numbers and pins.

A builder follows these pages with a scope probe in one hand: a pin, a delay or a fuse that
drifted from the firmware sends them to the wrong place. So the numbers they quote are read
back here and compared with where the code keeps them (pin maps, spec constants, platformio.ini,
the host's defaults), and each section of docs/firmware.md they point to must exist.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from platformio.project.config import ProjectConfig

from beaconnav.boardlink import DEFAULT_BOOT_WAIT_S
from beaconnav.protocol.constants import (
    TIMING_BEACON_BURST_LATENCY_US,
    TIMING_RECEIVER_TRIGGER_INTERVAL_US,
    TIMING_TRIGGER_PULSE_US,
)
from tests.boards.scripts import REPO_ROOT

BUILD = (REPO_ROOT / "hardware" / "BUILD.md").read_text(encoding="utf-8")
README = (REPO_ROOT / "hardware" / "README.md").read_text(encoding="utf-8")
FIRMWARE_DOC = (REPO_ROOT / "docs" / "firmware.md").read_text(encoding="utf-8")
BOM = (REPO_ROOT / "hardware" / "bom.csv").read_text(encoding="utf-8")


def pins(board: str) -> dict[str, int]:
    text = (REPO_ROOT / "hardware" / board / "pins.h").read_text(encoding="utf-8")
    return {
        name: int(value.rstrip("UL"))
        for name, value in re.findall(r"^#define BN_(\w+) (\d+)U?L?", text, re.MULTILINE)
    }


def one(pattern: str, text: str = BUILD) -> re.Match[str]:
    found = list(re.finditer(pattern, text))
    assert len(found) == 1, f"{pattern!r}: {len(found)} matches"
    return found[0]


def flat(text: str) -> str:
    return " ".join(text.split())  # sentences wrap across lines


def test_that_the_scope_checks_probe_the_pins_the_firmware_uses() -> None:
    beacon, robot = pins("beacon"), pins("robot")
    guide = flat(BUILD)
    match = one(r"nRF24 IRQ \(beacon D(\d+)\), CH2 on Trigger \(D(\d+)\)", guide)
    assert (int(match[1]), int(match[2])) == (beacon["PIN_NRF24_IRQ"], beacon["PIN_SRF04_TRIG"])
    match = one(r"robot's nRF24 IRQ \(D(\d+)\), CH2 on its SRF04 Echo \(D(\d+)\)", guide)
    assert (int(match[1]), int(match[2])) == (robot["PIN_NRF24_IRQ"], robot["PIN_SRF04_ECHO"])
    match = one(r"SRF04 receiver \(Trigger D(\d+), Echo D(\d+)\)", guide)
    assert (int(match[1]), int(match[2])) == (robot["PIN_SRF04_TRIG"], robot["PIN_SRF04_ECHO"])
    assert int(one(r"≥ 10 µs on D(\d+)", guide)[1]) == robot["PIN_SRF04_TRIG"]


def test_that_the_scope_checks_expect_the_specs_timing() -> None:
    guide = flat(BUILD)
    match = one(r"Trigger must rise (\d+) µs after the IRQ edge .*? high for (\d+) µs", guide)
    assert int(match[1]) == TIMING_BEACON_BURST_LATENCY_US
    assert int(match[2]) == TIMING_TRIGGER_PULSE_US
    spacing_ms = int(one(r"Trigger pulses on D\d+ are at least (\d+) ms apart", guide)[1])
    assert spacing_ms * 1000 == TIMING_RECEIVER_TRIGGER_INTERVAL_US
    trigger_ms = int(one(r"Triggers are at least (\d+) ms apart", flat(README))[1])
    assert trigger_ms * 1000 == TIMING_RECEIVER_TRIGGER_INTERVAL_US


def test_that_the_supply_divider_is_the_one_in_the_beacons_pin_map() -> None:
    beacon = pins("beacon")
    top_k, bottom_k = (
        int(beacon["SUPPLY_DIVIDER_TOP_OHM"] / 1000),
        int(beacon["SUPPLY_DIVIDER_BOTTOM_OHM"] / 1000),
    )
    match = one(r"supply divider \((\d+) kΩ RAW→A0, (\d+) kΩ A0→GND\)", flat(BUILD))
    assert (int(match[1]), int(match[2])) == (top_k, bottom_k)
    match = one(r"the divider \((\d+) kΩ / (\d+) kΩ\)", flat(README))
    assert (int(match[1]), int(match[2])) == (top_k, bottom_k)
    ratio = (top_k + bottom_k) // bottom_k
    assert f"A0 = RAW / {ratio}" in flat(BUILD)


def test_that_the_fuses_and_programmer_are_platformios() -> None:
    config = ProjectConfig(str(REPO_ROOT / "platformio.ini"))
    efuse = one(r"efuse `(0x[0-9A-F]{2})`", flat(README))[1]
    assert efuse == config.get("env:beacon", "board_bootloader.efuse")
    programmer = config.get("env:beacon_isp", "upload_protocol")
    assert programmer == "usbasp"
    assert "USBasp ISP programmer" in BOM and "the USBasp ISP programmer" in BUILD
    assert f"-e {'beacon_isp'} -t bootloader" in BUILD


def test_that_the_host_waits_as_long_after_opening_the_port_as_the_guide_says() -> None:
    seconds = float(one(r"\(`--boot-wait-s`, ([\d.]+) s\)", flat(BUILD))[1])
    assert seconds == DEFAULT_BOOT_WAIT_S


@pytest.mark.parametrize(
    "section",
    sorted(set(re.findall(r'docs/firmware\.md,? "([^"]+)"', flat(BUILD + README)))),
)
def test_that_each_section_of_docs_firmware_the_guide_points_to_exists(section: str) -> None:
    headings = re.findall(r"^#+ (.+)$", FIRMWARE_DOC, re.MULTILINE)
    assert any(heading.startswith(section) for heading in headings), section


def test_that_the_guide_points_to_some_sections() -> None:
    # The parametrised test above must have something to check.
    assert len(set(re.findall(r'docs/firmware\.md,? "([^"]+)"', flat(BUILD + README)))) >= 3


def test_that_every_file_the_hardware_readme_lists_exists() -> None:
    rows = [line for line in README.splitlines() if line.startswith("| `")]
    listed = [name for row in rows for name in re.findall(r"`([^`]+)`", row.split(" | ")[0])]
    assert len(listed) >= 8
    for name in listed:
        assert (REPO_ROOT / "hardware" / Path(name)).exists(), name
