"""A stuck main loop injected into the real images (scene event `hang`): the watchdog resets
the board and it comes back ranging, through the bootloaders a builder burns (Optiboot on the
beacon, built by `make sim` from Debian's optiboot.c; the Mega 2560's stk500v2 from Debian's
arduino-core-avr) and without one; behind the Pro Mini's stock bootloader (ATmegaBOOT, no
WATCHDOG_MODS) the beacon instead resets inside the bootloader forever (docs/firmware.md,
"Bootloader: the beacon needs Optiboot")."""

from __future__ import annotations

import itertools
import re
import subprocess
from dataclasses import dataclass
from pathlib import Path

import pytest

from tests.boards.sim.simrun import SimRun, run_sim, static_scene

BOOTLOADERS = Path("/usr/share/arduino/hardware/arduino/avr/bootloaders")
STOCK_PRO_MINI = BOOTLOADERS / "atmega" / "ATmegaBOOT_168_atmega328.hex"
OPTIBOOT = BOOTLOADERS / "optiboot" / "optiboot_atmega328.hex"
MEGA_STK500V2 = BOOTLOADERS / "stk500v2" / "stk500boot_v2_mega2560.hex"
STOCK_MEGA_1280 = BOOTLOADERS / "atmega" / "ATmegaBOOT_168_atmega1280.hex"
BEACONS = [
    {"id": 1, "x": 1.0, "y": 0.0, "theta_deg": 180.0},
    {"id": 2, "x": 0.0, "y": 2.0, "theta_deg": -90.0},
]
ROBOT = {"schedule": [1, 2, 0, 0, 0, 0, 0, 0], "power_on_s": 0.1}
WATCHDOG = 0x08  # STATUS.reset_cause


def resets(run: SimRun, board: str) -> int:
    found = re.search(rf"^  {board} .*\| resets (\d+)$", run.stderr, re.MULTILINE)
    assert found, run.stderr
    return int(found.group(1))


def range_times_s(run: SimRun, beacon_id: int) -> list[float]:
    """Scene time of each RANGE for the beacon (robot clock + its power-on time), across the
    robot's own resets (its clock restarts at each)."""
    times, offset_s, last_us = [], ROBOT["power_on_s"], -1
    for frame in run.frames:
        if frame.type not in ("RANGE", "RANGE_TIMEOUT", "STATUS"):
            continue
        t_us = frame.fields.get("t_us", frame.fields.get("uptime_ms", 0) * 1000)
        if t_us < last_us:  # the robot restarted: its clock began again
            offset_s = times[-1] if times else offset_s
        last_us = t_us
        if frame.type == "RANGE" and frame.fields["beacon_id"] == beacon_id:
            times.append(offset_s + t_us / 1e6)
    return times


@dataclass(frozen=True)
class HangRun:
    run: SimRun
    beacon_hang_s: float


def optiboot(sim_binary: Path) -> Path:
    """The Optiboot image `make sim` builds beside the simulator (hardware/sim/sim.mk)."""
    return sim_binary.parent / "bootloaders" / "optiboot_atmega328.hex"


@pytest.fixture(scope="module", params=["no bootloader", "Optiboot and stk500v2"])
def hang(
    request: pytest.FixtureRequest,
    sim_binary: Path,
    avr_out: Path,
    tmp_path_factory: pytest.TempPathFactory,
) -> HangRun:
    if request.param == "no bootloader":
        beacon_hang_s, robot_hang_s, duration_s, args = 1.0, 2.6, 4.6, ()
    else:
        if not MEGA_STK500V2.exists():
            pytest.skip(f"{MEGA_STK500V2} (Debian arduino-core-avr) not installed")
        # Behind bootloaders the simulator talks to the boards 2 s after power-on, after the
        # bootloaders' upload wait (as a host does after opening the port), so later hangs. The
        # robot comes back about 0.84 s later than without one: stk500v2 calls the application
        # with EIND = 1 (eicall to 0x20000), the chip slides through erased flash back into the
        # bootloader, which now sees no WDRF and waits for an upload first (README).
        beacon_hang_s, robot_hang_s, duration_s = 3.5, 5.2, 8.2
        args = (
            "--beacon-bootloader",
            str(optiboot(sim_binary)),
            "--robot-bootloader",
            str(MEGA_STK500V2),
        )
    events = [
        {"t": beacon_hang_s, "beacon": 2, "action": "hang"},
        {"t": robot_hang_s, "robot": True, "action": "hang"},
    ]
    scene = static_scene(BEACONS, robot=ROBOT, events=events)
    directory = tmp_path_factory.mktemp("hang")
    return HangRun(run_sim(sim_binary, avr_out, scene, directory, duration_s, *args), beacon_hang_s)


def test_that_a_hung_beacon_is_reset_by_its_watchdog_and_ranges_again(hang: HangRun) -> None:
    hang_run = hang.run
    assert resets(hang_run, "beacon 2") == 1
    times = range_times_s(hang_run, 2)
    gaps = [b - a for a, b in itertools.pairwise(times)]
    # 100 ms between its pings while healthy; one gap of about the watchdog's 2 x 500 ms.
    assert max(gaps) > 0.8
    assert sum(gap > 0.3 for gap in gaps) == 1
    before = [t for t in times if t < hang.beacon_hang_s]
    assert len(before) >= 8 and len(times) - len(before) >= 8


def test_that_a_hung_robot_is_reset_by_its_watchdog_says_so_and_ranges_again(
    hang: HangRun,
) -> None:
    hang_run = hang.run
    assert resets(hang_run, "robot") == 1
    causes = [s["reset_cause"] for s in hang_run.of_type("STATUS")]
    assert causes[0] != WATCHDOG and causes[-1] == WATCHDOG
    uptimes = [s["uptime_ms"] for s in hang_run.of_type("STATUS")]
    restart = next(i for i in range(1, len(uptimes)) if uptimes[i] < uptimes[i - 1])
    after = hang_run.frames[
        [i for i, f in enumerate(hang_run.frames) if f.type == "STATUS"][restart] :
    ]
    assert len([f for f in after if f.type == "RANGE"]) >= 5


def test_that_behind_the_stock_pro_mini_bootloader_a_hung_beacon_resets_forever(
    sim_binary: Path, avr_out: Path, tmp_path: Path
) -> None:
    if not STOCK_PRO_MINI.exists():
        pytest.skip(f"{STOCK_PRO_MINI} (Debian arduino-core-avr) not installed")
    scene = static_scene(BEACONS, robot=ROBOT, events=[{"t": 3.5, "beacon": 2, "action": "hang"}])
    run = run_sim(
        sim_binary, avr_out, scene, tmp_path, 6.0, "--beacon-bootloader", str(STOCK_PRO_MINI)
    )
    # ATmegaBOOT leaves the watchdog running at its shortest timeout after a watchdog reset
    # and waits for an upload: reset after reset, the application never runs again.
    assert resets(run, "beacon 2") >= 50
    assert resets(run, "beacon 1") == 0
    times_2 = range_times_s(run, 2)
    assert times_2 and max(times_2) < 3.5
    assert max(range_times_s(run, 1)) > 5.5  # the other beacon goes on


def test_that_behind_the_stock_mega_1280_bootloader_a_hung_robot_resets_forever(
    sim_binary: Path, avr_out: Path, tmp_path: Path
) -> None:
    if not STOCK_MEGA_1280.exists():
        pytest.skip(f"{STOCK_MEGA_1280} (Debian arduino-core-avr) not installed")
    scene = static_scene(BEACONS, robot=ROBOT, events=[{"t": 3.0, "robot": True, "action": "hang"}])
    run = run_sim(
        sim_binary,
        avr_out,
        scene,
        tmp_path,
        5.5,
        "--robot-elf",
        str(avr_out / "robot_1280" / "robot_1280.elf"),
        "--robot-mcu",
        "atmega1280",
        "--robot-bootloader",
        str(STOCK_MEGA_1280),
    )
    # The same ATmegaBOOT without WATCHDOG_MODS as the Pro Mini's (docs/firmware.md): the
    # 1280 board ranges until the hang, then resets in its bootloader and never reports again.
    assert resets(run, "robot") >= 50
    statuses = run.of_type("STATUS")
    assert statuses and all(s["reset_cause"] != WATCHDOG for s in statuses)
    uptimes = [s["uptime_ms"] for s in statuses]
    assert uptimes == sorted(uptimes)  # no second start
    assert len(run.of_type("RANGE")) >= 10


def test_that_debians_optiboot_hex_is_refused_it_does_not_fit_the_328p(
    sim_binary: Path, avr_out: Path, tmp_path: Path
) -> None:
    # Debian's arduino-core-avr builds optiboot_atmega328.hex with its avr-gcc into 532 bytes:
    # its code runs over the version word at 0x7FFE and its last 20 bytes lie beyond the 328P's
    # 32 KB (0x8000..0x8013), so it cannot be the board's bootloader (avrdude refuses it too); a
    # builder burns the Arduino/PlatformIO Optiboot, the simulator the one `make sim` builds.
    if not OPTIBOOT.exists():
        pytest.skip(f"{OPTIBOOT} (Debian arduino-core-avr) not installed")
    scene = tmp_path / "scene.yaml"
    scene.write_text("beacons: [{id: 1, x: 1, y: 0}]\ntrajectory: [{t: 0, x: 0, y: 0}]\n")
    proc = subprocess.run(
        [
            str(sim_binary),
            "--scene",
            str(scene),
            "--duration-s",
            "0.1",
            "--robot-elf",
            str(avr_out / "robot" / "robot.elf"),
            "--beacon-elf",
            str(avr_out / "beacon" / "beacon.elf"),
            "--beacon-bootloader",
            str(OPTIBOOT),
        ],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert proc.returncode == 2
    assert "does not fit this chip's flash" in proc.stderr


def test_that_the_optiboot_make_sim_builds_fits_the_512_byte_boot_section(sim_binary: Path) -> None:
    data: dict[int, int] = {}
    for line in optiboot(sim_binary).read_text().splitlines():
        count, address, kind = int(line[1:3], 16), int(line[3:7], 16), int(line[7:9], 16)
        if kind == 0:
            data.update((address + i, int(line[9 + 2 * i : 11 + 2 * i], 16)) for i in range(count))
    # BOOTSZ = 11 (hfuse 0xDE): 256 words at 0x7E00, where BOOTRST starts the chip.
    assert min(data) == 0x7E00 and max(data) == 0x7FFF
    assert (data[0x7FFE], data[0x7FFF]) == (4, 4)  # Optiboot 4.4's version word
    code_end = max(a for a in data if a < 0x7FFE)
    assert code_end < 0x7FFE
