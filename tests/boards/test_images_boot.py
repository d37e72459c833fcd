"""Boot smoke tests: the real AVR images, built by firmware/avr.mk, run in simavr.

No radio, sensor or EEPROM content is attached, which is itself a useful fault: the robot must
say so on its host link and be reset by its watchdog, and the beacon must still answer
BEACON_CONFIG over its serial port. Frames are decoded with the host's protocol package, so this
also checks that both images speak the protocol the host expects (fingerprint, field layout).
"""

from __future__ import annotations

import subprocess
from pathlib import Path

import pytest

from beaconnav.protocol import FINGERPRINT, Frame, StreamDecoder, encode_frame
from beaconnav.protocol.constants import TIMING_DEFAULT_SLOT_US
from tests.boards.scripts import compile_simavr_tool, load_script

build_flags = load_script("firmware/build_flags.py")
FW_VERSION = (build_flags.FW_VERSION_MAJOR << 8) | build_flags.FW_VERSION_MINOR
POWER_ON, WATCHDOG = 0x01, 0x08  # STATUS.reset_cause bits (MCUSR PORF, WDRF)


@pytest.fixture(scope="module")
def images(avr_out: Path) -> Path:
    return avr_out


@pytest.fixture(scope="module")
def simulator(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return compile_simavr_tool("simavr_uart.c", tmp_path_factory.mktemp("simavr"))


def run_image(
    simulator: Path, elf: Path, mcu: str, seconds: float, tmp_path: Path, uart_in: bytes = b""
) -> list[Frame]:
    out = tmp_path / "uart.bin"
    command = [str(simulator), str(elf), mcu, str(seconds), str(out)]
    if uart_in:
        (tmp_path / "in.bin").write_bytes(uart_in)
        command.append(str(tmp_path / "in.bin"))
    subprocess.run(command, check=True, capture_output=True, timeout=60)
    decoder = StreamDecoder()
    frames = list(decoder.feed(out.read_bytes()))
    assert not decoder.errors, decoder.errors
    return frames


@pytest.mark.parametrize(("image", "mcu"), [("robot", "atmega2560"), ("robot_1280", "atmega1280")])
def test_that_the_robot_boots_and_reports_status_with_the_host_fingerprint(
    images: Path, simulator: Path, tmp_path: Path, image: str, mcu: str
) -> None:
    frames = run_image(simulator, images / image / f"{image}.elf", mcu, 1.2, tmp_path)
    statuses = [f.fields for f in frames if f.type == "STATUS"]
    assert len(statuses) == 2  # at boot and one second later
    first = statuses[0]
    assert first["protocol_fingerprint"] == FINGERPRINT
    assert first["fw_version"] == FW_VERSION
    assert first["reset_cause"] == POWER_ON
    # No radio: said once in a LOG, and every ping becomes a RANGE_TIMEOUT RADIO_TX_FAILED.
    assert frames[0].type == "LOG" and "nRF24" in frames[0].fields["text"]
    timeouts = [f.fields for f in frames if f.type == "RANGE_TIMEOUT"]
    assert timeouts and all(t["reason"] == 3 for t in timeouts)
    assert [t["beacon_id"] for t in timeouts[:8]] == [1, 2, 3, 4, 5, 6, 7, 8]
    assert statuses[1]["radio_tx_failures"] == statuses[1]["range_timeouts"] > 0


def test_that_the_capture_timer_clock_keeps_time_with_millis(
    images: Path, simulator: Path, tmp_path: Path
) -> None:
    # RANGE_TIMEOUT.t_us comes from Timer 5 (prescaler 8 + overflow count), STATUS.uptime_ms from
    # Arduino's Timer 0. Frames leave in order, so the pings around the 1 s STATUS must bracket
    # its uptime: a wrong prescaler or a lost overflow would be off by far more than a ping.
    frames = run_image(simulator, images / "robot" / "robot.elf", "atmega2560", 1.2, tmp_path)
    index = [i for i, f in enumerate(frames) if f.type == "STATUS"][1]
    uptime_us = frames[index].fields["uptime_ms"] * 1000
    before = [f.fields["t_us"] for f in frames[:index] if f.type == "RANGE_TIMEOUT"][-1]
    after = next(f.fields["t_us"] for f in frames[index:] if f.type == "RANGE_TIMEOUT")
    # Timer 5 starts in setup(), a fraction of a millisecond after millis() does; uptime_ms is
    # truncated to the millisecond. A RANGE_TIMEOUT carries its ping's start time but leaves
    # when the ping is given up, up to one scheduler cycle later.
    cycle_us = TIMING_DEFAULT_SLOT_US
    assert before <= uptime_us + 1000
    assert after >= uptime_us - cycle_us
    # Consecutive pings, one scheduler cycle apart (plus the main loop's poll latency).
    assert cycle_us <= after - before < cycle_us + 1000


def test_that_a_robot_whose_radio_never_sends_is_reset_by_the_watchdog_and_says_so(
    images: Path, simulator: Path, tmp_path: Path
) -> None:
    frames = run_image(simulator, images / "robot" / "robot.elf", "atmega2560", 3.0, tmp_path)
    causes = [f.fields["reset_cause"] for f in frames if f.type == "STATUS"]
    assert causes[0] == POWER_ON
    assert WATCHDOG in causes  # after the reset the marker left by the WDT interrupt shows


def test_that_the_beacon_answers_beacon_config_over_serial(
    images: Path, simulator: Path, tmp_path: Path
) -> None:
    requests = (
        encode_frame("BEACON_CONFIG", {"token": 77, "beacon_id": 9, "latency_trim_us": -12})
        + encode_frame("BEACON_CONFIG", {"token": 78, "beacon_id": 0, "latency_trim_us": 0})
        + encode_frame(
            "CONFIG",
            {
                "token": 79,
                "action": 3,
                "temperature_override_cC": -32768,
                "slot_us": 0,
                "beacon_ids": [1, 0, 0, 0, 0, 0, 0, 0],
            },
        )
    )
    frames = run_image(
        simulator, images / "beacon" / "beacon.elf", "atmega328p", 1.5, tmp_path, requests
    )
    acks = [(f.fields["token"], f.fields["result"], f.fields["field_index"]) for f in frames]
    # OK; BAD_VALUE on field 1 (beacon_id 0); UNSUPPORTED (a beacon takes no CONFIG).
    assert acks == [(77, 0, 255), (78, 2, 1), (79, 3, 255)]
