"""LOG texts live in program memory (BN_FLASH_TEXT), not in RAM: avr-gcc copies every ordinary
string literal into .data at start-up, where it costs RAM for the whole run."""

from __future__ import annotations

import subprocess
from pathlib import Path

import pytest

# One LOG text per image, as firmware/<board>/main.cpp sends it.
LOG_TEXTS = {
    "robot": b"nRF24 not answering on SPI",
    "robot_1280": b"nRF24 not answering on SPI",
    "beacon": b"BEACON_CONFIG not saved: EEPROM write failed",
}


def section_bytes(elf: Path, section: str, tmp_path: Path) -> bytes:
    out = tmp_path / f"{section.strip('.')}.bin"
    subprocess.run(
        ["avr-objcopy", "-O", "binary", "-j", section, str(elf), str(out)],
        check=True,
        capture_output=True,
    )
    return out.read_bytes()


@pytest.mark.parametrize("image", sorted(LOG_TEXTS))
def test_that_the_log_text_is_in_flash_and_not_in_ram(
    avr_out: Path, image: str, tmp_path: Path
) -> None:
    elf = avr_out / image / f"{image}.elf"
    assert LOG_TEXTS[image] in section_bytes(elf, ".text", tmp_path)
    assert LOG_TEXTS[image] not in section_bytes(elf, ".data", tmp_path)
