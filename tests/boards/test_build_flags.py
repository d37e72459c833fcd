"""firmware/build_flags.py: the one source of build flags for avr.mk and platformio.ini."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

from tests.boards.scripts import REPO_ROOT, load_script

build_flags = load_script("firmware/build_flags.py")

ARDUINO_BOARDS_TXT = Path("/usr/share/arduino/hardware/arduino/avr/boards.txt")
# PlatformIO board id -> the boards.txt prefix of the same board in the Arduino AVR core.
BOARDS_TXT_PREFIX = {
    "beacon": ("pro", "pro.menu.cpu.16MHzatmega328"),
    "robot": ("mega", "mega.menu.cpu.atmega2560"),
    "robot_1280": ("mega", "mega.menu.cpu.atmega1280"),
    "robot_can": ("mega", "mega.menu.cpu.atmega2560"),
}


def run(*args: str, env: dict[str, str] | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "firmware/build_flags.py", *args],
        cwd=REPO_ROOT,
        capture_output=True,
        text=True,
        env=env,
    )


def boards_txt() -> dict[str, str]:
    entries = {}
    for line in ARDUINO_BOARDS_TXT.read_text().splitlines():
        if "=" in line and not line.startswith("#"):
            key, value = line.split("=", 1)
            entries[key.strip()] = value.strip()
    return entries


@pytest.mark.parametrize("env", sorted(BOARDS_TXT_PREFIX))
def test_that_the_chip_facts_match_the_arduino_core_board_definition(env: str) -> None:
    entries = boards_txt()
    board, cpu = BOARDS_TXT_PREFIX[env]
    target = build_flags.TARGETS[env]
    assert target.mcu == entries[f"{cpu}.build.mcu"]
    f_cpu = entries.get(f"{cpu}.build.f_cpu", entries.get(f"{board}.build.f_cpu"))
    assert f"{target.f_cpu}L" == f_cpu
    arduino_board = entries.get(f"{cpu}.build.board", entries[f"{board}.build.board"])
    assert target.arduino_board == arduino_board
    assert target.variant == entries[f"{board}.build.variant"]


def test_that_the_beacon_id_comes_from_the_environment_and_defaults_to_one() -> None:
    assert "-DBEACON_ID=1" in build_flags.common_flags("beacon", {})
    assert "-DBEACON_ID=7" in build_flags.common_flags("beacon", {"BEACON_ID": "7"})
    assert not [f for f in build_flags.common_flags("robot", {"BEACON_ID": "7"}) if "BEACON" in f]


@pytest.mark.parametrize("bad", ["0", "255", "-3", "seven", ""])
def test_that_a_bad_beacon_id_is_one_clear_line_and_a_non_zero_exit(bad: str) -> None:
    result = run("beacon", env={"BEACON_ID": bad, "PATH": "/usr/bin:/bin"})
    assert result.returncode == 2
    assert result.stdout == ""
    assert result.stderr.count("\n") == 1
    assert result.stderr.startswith("build_flags.py: error: BEACON_ID=")


def test_that_an_unknown_env_is_refused_with_the_known_ones_named() -> None:
    result = run("uno")
    assert result.returncode == 2
    assert "unknown env 'uno'" in result.stderr and "beacon" in result.stderr


def test_that_the_native_env_has_no_chip_facts() -> None:
    result = run("native", "--target")
    assert result.returncode == 2
    assert "not an AVR image" in result.stderr


def cmake_text() -> str:
    return (REPO_ROOT / "tests" / "firmware" / "CMakeLists.txt").read_text()


def test_that_avr_and_native_builds_use_the_same_cxx_standard() -> None:
    match = re.search(r"set\(CMAKE_CXX_STANDARD (\d+)\)", cmake_text())
    assert match
    standard = match.group(1)
    assert f"-std=gnu++{standard}" in build_flags.common_flags("beacon", {})
    assert f"-std=gnu++{standard}" in build_flags.common_flags("robot", {})
    assert f"-std=c++{standard}" in build_flags.common_flags("native", {})


def test_that_the_avr_warnings_are_a_subset_of_the_native_test_warnings() -> None:
    match = re.search(r"set\(STRICT_FLAGS ([^)]*)\)", cmake_text())
    assert match
    native_strict = set(match.group(1).split())
    assert set(build_flags.STRICT_FLAGS) <= native_strict
    assert "-Werror" in build_flags.STRICT_FLAGS


def test_that_the_robot_images_differ_only_by_the_can_define() -> None:
    robot = build_flags.common_flags("robot", {})
    robot_can = build_flags.common_flags("robot_can", {})
    assert [f for f in robot_can if f not in robot] == ["-DBN_HOST_LINK_CAN=1"]
    assert set(robot) <= set(robot_can)


def test_that_the_radio_channel_and_address_come_from_the_environment_for_every_board() -> None:
    site = {"RADIO_CHANNEL": "81", "RADIO_ADDRESS": "Site2"}
    for env in ("beacon", "robot", "robot_1280", "robot_can"):
        assert "-DBN_RADIO_CHANNEL=76" in build_flags.common_flags(env, {})
        assert "-DBN_RADIO_ADDRESS_BYTES=0x42,0x4E,0x41,0x56,0x31" in build_flags.common_flags(
            env, {}
        )
        flags = build_flags.common_flags(env, site)
        assert "-DBN_RADIO_CHANNEL=81" in flags
        assert "-DBN_RADIO_ADDRESS_BYTES=0x53,0x69,0x74,0x65,0x32" in flags


@pytest.mark.parametrize(
    ("name", "bad"),
    [
        ("RADIO_CHANNEL", "84"),  # 2.484 GHz: outside the ISM band
        ("RADIO_CHANNEL", "100"),
        ("RADIO_CHANNEL", "-1"),
        ("RADIO_CHANNEL", "0x10"),
        ("RADIO_ADDRESS", "BNAV"),
        ("RADIO_ADDRESS", "BNAV12"),
        ("RADIO_ADDRESS", "BN-V1"),
        ("RADIO_ADDRESS", "AAAAA"),
    ],
)
def test_that_a_bad_radio_setting_is_one_clear_line_and_a_non_zero_exit(
    name: str, bad: str
) -> None:
    result = run("robot", env={name: bad, "PATH": "/usr/bin:/bin"})
    assert result.returncode == 2
    assert result.stdout == ""
    assert result.stderr.count("\n") == 1
    assert result.stderr.startswith(f"build_flags.py: error: {name}=")


def test_that_the_1280_robot_differs_from_the_2560_robot_only_in_chip_facts() -> None:
    assert build_flags.common_flags("robot_1280", {}) == build_flags.common_flags("robot", {})
    assert build_flags.TARGETS["robot_1280"].mcu == "atmega1280"
