"""Load the repo's stand-alone build scripts (firmware/*.py, hardware/*.py) as modules.

They are run by make and PlatformIO as plain scripts, not installed, so the tests import them
from their paths.
"""

from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path
from types import ModuleType

REPO_ROOT = Path(__file__).resolve().parents[2]


def load_script(relative_path: str) -> ModuleType:
    path = REPO_ROOT / relative_path
    name = "bn_script_" + path.stem
    spec = importlib.util.spec_from_file_location(name, path)
    assert spec is not None and spec.loader is not None, path
    module = importlib.util.module_from_spec(spec)
    # dataclasses look the module up in sys.modules while the class body runs.
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


def compile_simavr_tool(source: str, directory: Path) -> Path:
    """Compile a tests/boards/*.c simavr harness for the host; returns the binary."""
    binary = directory / Path(source).stem
    subprocess.run(
        [
            "gcc",
            "-O1",
            "-Wall",
            "-Wextra",
            "-Werror",
            "-I",
            str(REPO_ROOT / "firmware" / "lib" / "protocol"),  # bn_constants.h
            "-o",
            str(binary),
            str(REPO_ROOT / "tests" / "boards" / source),
            "-lsimavr",
            "-lelf",
        ],
        check=True,
        capture_output=True,
    )
    return binary
