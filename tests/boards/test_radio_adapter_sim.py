"""The robot image's RF24 radio adapter against the simulator's register-level nRF24L01+ model
(hardware/sim/nrf24.c, the one model: hardware/sim's beaconnav-sim with a scene without
beacons): what it configures the radio to and how it sends PINGs. The ranging loop itself is
tested with beacons in tests/boards/sim/.
"""

from __future__ import annotations

import subprocess
from pathlib import Path

import pytest

from beaconnav.protocol import StreamDecoder
from beaconnav.protocol.radio import decode_radio
from tests.boards.scripts import load_script

build_flags = load_script("firmware/build_flags.py")


@pytest.fixture(scope="module")
def radio_run(
    avr_out: Path, sim_binary: Path, tmp_path_factory: pytest.TempPathFactory
) -> tuple[list, dict, list]:
    directory = tmp_path_factory.mktemp("nrf24")
    uart, events, scene = directory / "uart.bin", directory / "events.txt", directory / "s.yaml"
    scene.write_text("beacons: []\ntrajectory: [{t: 0, x: 0, y: 0}]\nrobot: {power_on_s: 0}\n")
    subprocess.run(
        [
            str(sim_binary),
            "--scene",
            str(scene),
            "--duration-s",
            "0.6",
            "--robot-elf",
            str(avr_out / "robot" / "robot.elf"),
            "--frames-out",
            str(uart),
            "--radio-log",
            str(events),
        ],
        check=True,
        capture_output=True,
        timeout=120,
    )
    sent, registers = [], {}
    for fields in (line.split() for line in events.read_text().splitlines()):
        if fields[0] == "tx":
            sent.append((bytes.fromhex(fields[2]), fields[3], fields[4]))
        elif fields[0] == "reg":
            registers[int(fields[1], 16)] = bytes.fromhex(fields[2])
    frames = list(StreamDecoder().feed(uart.read_bytes()))
    return sent, registers, frames


def test_that_the_radio_comes_up_without_the_not_answering_log(radio_run: tuple) -> None:
    _, _, frames = radio_run
    assert [f.type for f in frames][:1] == ["STATUS"]
    assert not [f for f in frames if f.type == "LOG"]


def test_that_every_ping_is_a_plain_payload_that_awaits_no_ack(radio_run: tuple) -> None:
    # Auto-ack is off, so nothing depends on the NO_ACK bit that clones invert.
    sent, _, _ = radio_run
    assert len(sent) >= 8
    assert {(mode, command) for _, mode, command in sent} == {("no_ack", "W_TX_PAYLOAD")}


def test_that_every_payload_is_padded_to_the_fixed_width(radio_run: tuple) -> None:
    sent, registers, _ = radio_run
    width = registers[0x12][0]  # RX_PW_P1
    assert width == 10  # the longest radio message (SYNC, BROADCAST)
    assert {len(payload) for payload, _, _ in sent} == {width}
    assert all(payload[5:] == bytes(width - 5) for payload, _, _ in sent)


def test_that_the_pings_are_protocol_pings_round_robin_over_the_default_beacons(
    radio_run: tuple,
) -> None:
    sent, _, _ = radio_run
    pings = [decode_radio(payload[:5]) for payload, _, _ in sent]  # PING is 5 bytes
    assert {ping.type for ping in pings} == {"PING"}
    assert [ping.fields["beacon_id"] for ping in pings[:8]] == [1, 2, 3, 4, 5, 6, 7, 8]
    assert [ping.fields["seq"] for ping in pings] == list(range(len(pings)))
    assert {ping.fields["robot_id"] for ping in pings} == {1}


def test_that_the_radio_registers_hold_the_documented_air_settings(radio_run: tuple) -> None:
    _, registers, _ = radio_run
    config = registers[0x00][0]
    assert config & 0x0C == 0x0C  # EN_CRC + CRCO: CRC-16
    assert config & 0x70 == 0x10  # only MAX_RT masked: TX_DS and RX_DR reach the IRQ pin
    assert config & 0x03 == 0x03  # powered up, listening (PRIM_RX) between pings
    assert registers[0x01][0] == 0x00  # EN_AA: auto-ack off on every pipe
    assert registers[0x04][0] == 0x00  # SETUP_RETR: no retransmits
    assert registers[0x05][0] == build_flags.RADIO_CHANNEL_DEFAULT
    assert registers[0x05][0] <= build_flags.RADIO_CHANNEL_MAX  # inside the ISM band
    assert registers[0x06][0] & 0x28 == 0x00  # RF_DR_LOW = RF_DR_HIGH = 0: 1 Mbit/s
    address = build_flags.RADIO_ADDRESS_DEFAULT.encode()
    assert registers[0x0B] == address  # RX_ADDR_P1
    assert registers[0x10] == address  # TX_ADDR
    assert registers[0x1C][0] == 0x00  # DYNPD: static payloads
    assert registers[0x1D][0] & 0x05 == 0x00  # FEATURE: no EN_DPL, no EN_DYN_ACK
