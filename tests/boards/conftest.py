"""Shared fixture for the build tests: one AVR build of both images per session."""

from __future__ import annotations

import subprocess
from pathlib import Path

import pytest

from tests.boards.scripts import REPO_ROOT


@pytest.fixture(scope="session")
def avr_out(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """build/avr-like output of `make -f firmware/avr.mk all`, in a private directory."""
    out = tmp_path_factory.mktemp("avr")
    subprocess.run(
        ["make", "--no-print-directory", "-j2", "-f", "firmware/avr.mk", f"OUT={out}", "all"],
        cwd=REPO_ROOT,
        check=True,
        capture_output=True,
    )
    return out


@pytest.fixture(scope="session")
def sim_binary(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """hardware/sim's beaconnav-sim, built by its own makefile (`make sim`) privately."""
    out = tmp_path_factory.mktemp("sim")
    subprocess.run(
        ["make", "--no-print-directory", "-f", "hardware/sim/sim.mk", f"SIM_OUT={out}", "sim"],
        cwd=REPO_ROOT,
        check=True,
        capture_output=True,
    )
    return out / "beaconnav-sim"
