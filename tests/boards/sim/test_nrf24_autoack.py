"""The nRF24L01+ model's auto-ack, retransmit and NO_ACK behaviour (hardware/sim/nrf24.c) as
RF24 1.5.0 drives it: a probe image (tests/boards/probes/rf24_autoack_probe.cpp) on the robot's
pins calls RF24::write() with auto-ack on, to an address nobody listens on and to a probe
receiver on a beacon's pins, with and without the NO_ACK (multicast) flag, on genuine radios
and on clones (scene `clone_radios`), which invert NO_ACK when dynamic payloads are on.

The beacon and robot images use none of this (auto-ack off, static payloads: tests/boards/
test_radio_adapter_sim.py); these are the behaviours the issue says would break them otherwise.
"""

from __future__ import annotations

import subprocess
from pathlib import Path

import pytest

from tests.boards.scripts import REPO_ROOT

ARD_US = 750  # setRetries(2, 5)
RETRANSMITS = 5


def build(avr_out: Path, board: str, directory: Path, *defines: str) -> Path:
    """The probe with the board's own compile flags and its compiled RF24, SPI and core."""
    flags = (avr_out / board / "flags.txt").read_text().split()
    # flags.txt ends in LINK_FLAGS cut at its comma ("-Wl"): the link flag is given whole here.
    flags = [f for f in flags if f not in ("-MMD", "-MP", "-Wl")] + ["-Wl,--gc-sections"]
    elf = directory / f"{board}-probe.elf"
    subprocess.run(
        [
            "avr-g++",
            *flags,
            *[f"-D{d}" for d in defines],
            "-o",
            str(elf),
            "tests/boards/probes/rf24_autoack_probe.cpp",
            str(avr_out / board / "third_party" / "RF24.cpp.o"),
            str(avr_out / board / "third_party" / "SPI.cpp.o"),
            str(avr_out / board / "libcore.a"),
        ],
        cwd=REPO_ROOT,
        check=True,
        capture_output=True,
    )
    return elf


def run(
    sim_binary: Path, avr_out: Path, directory: Path, *, clone: bool, dynamic: bool
) -> dict[str, tuple[bool, int, int]]:
    defines = ["PROBE_DYNAMIC"] if dynamic else []
    ptx = build(avr_out, "robot", directory, "PROBE_PTX", *defines)
    prx = build(avr_out, "beacon", directory, *defines)
    scene = directory / "scene.yaml"
    scene.write_text(
        f"clone_radios: {'true' if clone else 'false'}\n"
        "beacons: [{id: 1, x: 1.0, y: 0.0}]\n"
        "trajectory: [{t: 0, x: 0, y: 0}]\n"
    )
    out = directory / "uart.txt"
    proc = subprocess.run(
        [
            str(sim_binary),
            *("--scene", str(scene), "--duration-s", "0.5"),
            *("--robot-elf", str(ptx), "--beacon-elf", str(prx), "--frames-out", str(out)),
        ],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    # The probe receiver does not answer the simulator's BEACON_CONFIG (exit status 1 says so);
    # anything else is a failure.
    problems = [
        line
        for line in proc.stderr.splitlines()
        if line.startswith("beaconnav-sim:")
        and "BEACON_CONFIG not acknowledged" not in line
        and "simulated s in" not in line
    ]
    assert proc.returncode in (0, 1) and not problems, proc.stderr
    lines = out.read_text().splitlines()
    assert lines[-1] == "done", lines
    results = {}
    for line in lines[:-1]:
        what, ok, arc, took_us = line.split()
        results[what] = (ok == "1", int(arc), int(took_us))
    return results


@pytest.fixture(scope="module")
def genuine(sim_binary: Path, avr_out: Path, tmp_path_factory: pytest.TempPathFactory) -> dict:
    return run(sim_binary, avr_out, tmp_path_factory.mktemp("genuine"), clone=False, dynamic=True)


@pytest.fixture(scope="module")
def clone(sim_binary: Path, avr_out: Path, tmp_path_factory: pytest.TempPathFactory) -> dict:
    return run(sim_binary, avr_out, tmp_path_factory.mktemp("clone"), clone=True, dynamic=True)


def test_that_a_write_nobody_acks_ends_in_max_rt_after_every_retransmit(genuine: dict) -> None:
    ok, arc, took_us = genuine["nobody"]
    assert not ok and arc == RETRANSMITS
    # Six packets, each after ARD, then the last ARD: MAX_RT.
    assert (RETRANSMITS + 1) * ARD_US <= took_us <= (RETRANSMITS + 1) * (ARD_US + 600)


def test_that_a_listening_receiver_acks_at_once(genuine: dict) -> None:
    ok, arc, took_us = genuine["listener"]
    assert ok and arc == 0
    # 130 us settle, the packet, 130 us turn-around, the ACK: well under one ARD.
    assert took_us < ARD_US


def test_that_no_ack_writes_succeed_without_an_ack_and_sooner(genuine: dict) -> None:
    for what in ("nobody_noack", "listener_noack"):
        ok, arc, took_us = genuine[what]
        assert ok and arc == 0
        assert took_us < genuine["listener"][2]


def test_that_clones_invert_no_ack_with_dynamic_payloads(clone: dict) -> None:
    # A plain write asks for no ACK on a clone: nobody needs to answer.
    assert clone["nobody"][0] and clone["nobody"][1] == 0
    # A NO_ACK write asks for one: to nobody it ends in MAX_RT, to a receiver it is timed
    # after the ACK (the ~86 mm error the issue names for a PING).
    ok, arc, _ = clone["nobody_noack"]
    assert not ok and arc == RETRANSMITS
    assert clone["listener_noack"][0]
    assert clone["listener_noack"][2] > clone["listener"][2]


def test_that_clones_behave_like_genuine_radios_with_static_payloads(
    sim_binary: Path, avr_out: Path, tmp_path: Path
) -> None:
    results = run(sim_binary, avr_out, tmp_path, clone=True, dynamic=False)
    assert not results["nobody"][0] and results["nobody"][1] == RETRANSMITS
    assert results["listener"][0]
