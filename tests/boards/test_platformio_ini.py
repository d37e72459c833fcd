"""platformio.ini, checked offline with PlatformIO's own config parser (never `pio run`)."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest
from platformio.project.config import ProjectConfig

from beaconnav.protocol.constants import LINK_HOST_BAUD
from tests.boards.scripts import REPO_ROOT

INI = REPO_ROOT / "platformio.ini"
AVR_ENVS = {
    "beacon": "pro16MHzatmega328",
    "robot": "megaatmega2560",
    "robot_1280": "megaatmega1280",
    "robot_can": "megaatmega2560",
}
OPTIBOOT = Path("/usr/share/arduino/hardware/arduino/avr/bootloaders/optiboot")
EXACT_VERSION = r"@\d+\.\d+\.\d+$"  # owner/name@1.2.3: one version, no range


@pytest.fixture(scope="module")
def config() -> ProjectConfig:
    return ProjectConfig(str(INI))


def avr_mk_variable(name: str) -> str:
    text = (REPO_ROOT / "firmware" / "avr.mk").read_text()
    match = re.search(rf"^{name} := (\S+)$", text, re.MULTILINE)
    assert match, f"{name} not set in firmware/avr.mk"
    return match.group(1)


def test_that_platformio_finds_no_errors_or_warnings_in_the_file() -> None:
    assert ProjectConfig.lint(str(INI)) == {"errors": [], "warnings": []}


def test_that_every_required_environment_exists(config: ProjectConfig) -> None:
    assert set(config.envs()) == {*AVR_ENVS, "beacon_isp", "native"}
    assert config.default_envs() == ["beacon", "robot"]


def test_that_the_directories_point_at_this_layout(config: ProjectConfig) -> None:
    # PlatformIO resolves the directories against the project directory.
    assert config.get("platformio", "src_dir") == str(REPO_ROOT / "firmware")
    assert config.get("platformio", "lib_dir") == str(REPO_ROOT / "firmware" / "lib")
    assert config.get("platformio", "test_dir") == str(REPO_ROOT / "tests" / "firmware")
    for option in ("src_dir", "lib_dir", "test_dir"):
        assert Path(config.get("platformio", option)).is_dir()


def test_that_the_serial_monitor_runs_at_the_specs_host_link_baud(config: ProjectConfig) -> None:
    # platformio.ini cannot include a generated value, so this is where the copy is pinned.
    for env in AVR_ENVS:
        assert config.get(f"env:{env}", "monitor_speed") == LINK_HOST_BAUD


@pytest.mark.parametrize(("env", "board"), sorted(AVR_ENVS.items()))
def test_that_each_avr_image_uses_its_board_and_the_arduino_framework(
    config: ProjectConfig, env: str, board: str
) -> None:
    section = f"env:{env}"
    assert config.get(section, "board") == board
    assert config.get(section, "framework") == ["arduino"]
    assert re.fullmatch(r"atmelavr" + EXACT_VERSION, config.get(section, "platform"))


@pytest.mark.parametrize("env", sorted(AVR_ENVS))
def test_that_rf24_is_pinned_to_the_version_ci_builds_from_the_pyrf24_sdist(
    config: ProjectConfig, env: str
) -> None:
    rf24 = [dep for dep in config.get(f"env:{env}", "lib_deps") if dep.startswith("nrf24/RF24")]
    assert rf24 == [f"nrf24/RF24@{avr_mk_variable('RF24_VERSION')}"]


def test_that_the_can_image_pins_one_mcp2515_library(config: ProjectConfig) -> None:
    deps = config.get("env:robot_can", "lib_deps")
    mcp = [dep for dep in deps if "mcp2515" in dep.lower()]
    assert len(mcp) == 1
    assert re.search(EXACT_VERSION, mcp[0])
    assert not [dep for dep in config.get("env:robot", "lib_deps") if "mcp2515" in dep.lower()]


@pytest.mark.parametrize("env", sorted(AVR_ENVS))
def test_that_build_flags_come_from_build_flags_py_for_the_same_env(
    config: ProjectConfig, env: str
) -> None:
    section = f"env:{env}"
    assert config.get(section, "build_flags") == [f"!python firmware/build_flags.py {env}"]
    assert config.get(section, "build_src_flags") == [
        f"!python firmware/build_flags.py {env} --strict"
    ]


@pytest.mark.parametrize("env", sorted([*AVR_ENVS, "beacon_isp", "native"]))
def test_that_every_dynamic_flag_command_runs_and_prints_flags(
    config: ProjectConfig, env: str
) -> None:
    section = f"env:{env}"
    commands = [
        line[1:].split()
        for option in ("build_flags", "build_src_flags")
        for line in config.get(section, option, [])
        if line.startswith("!")
    ]
    assert commands
    for command in commands:
        assert command[0] == "python"
        result = subprocess.run(
            [sys.executable, *command[1:]], cwd=REPO_ROOT, capture_output=True, text=True
        )
        assert result.returncode == 0, result.stderr
        flags = result.stdout.split()
        assert flags and all(flag.startswith("-") for flag in flags)


@pytest.mark.parametrize("env", sorted(AVR_ENVS))
def test_that_each_image_builds_its_own_entry_point_and_the_shared_adapters(
    config: ProjectConfig, env: str
) -> None:
    board_dir = "beacon" if env == "beacon" else "robot"
    src_filter = " ".join(config.get(f"env:{env}", "build_src_filter"))
    included = re.findall(r"\+<([^>]+)/>", src_filter)
    assert included == [board_dir, "boards"]
    main = (REPO_ROOT / "firmware" / board_dir / "main.cpp").read_text()
    assert "void setup()" in main and "void loop()" in main


def test_that_the_native_tests_use_googletest(config: ProjectConfig) -> None:
    assert config.get("env:native", "test_framework") == "googletest"
    assert re.fullmatch(r"native" + EXACT_VERSION, config.get("env:native", "platform"))


def test_that_the_beacon_uses_optiboot_at_its_baud_rate_with_the_4v3_brown_out(
    config: ProjectConfig,
) -> None:
    # The stock ATmegaBOOT never stops the watchdog: the beacon must boot through Optiboot.
    section = "env:beacon"
    hex_name = config.get(section, "board_bootloader.file")
    assert hex_name == "optiboot/optiboot_atmega328.hex"
    assert (OPTIBOOT.parent / hex_name).is_file()  # the same file in Debian's Arduino core
    makefile = (OPTIBOOT / "Makefile").read_text()
    assert "atmega328: CFLAGS += '-DLED_START_FLASHES=3' '-DBAUD_RATE=115200'" in makefile
    assert config.get(section, "upload_speed") == 115200
    assert config.get(section, "board_bootloader.hfuse") == "0xDE"  # 512-byte boot section
    assert config.get(section, "board_bootloader.efuse") == "0xFC"  # BOD 4.3 V
    assert config.get(section, "board_upload.maximum_size") == "32256"  # 32768 - 512


def test_that_the_isp_env_only_changes_the_uploader(config: ProjectConfig) -> None:
    assert config.get("env:beacon_isp", "upload_protocol") == "usbasp"
    for option in ("board", "board_bootloader.file", "build_flags", "build_src_filter"):
        assert config.get("env:beacon_isp", option) == config.get("env:beacon", option)
