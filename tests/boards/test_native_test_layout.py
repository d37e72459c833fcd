"""`pio test -e native` and `make native-tests` build the same GoogleTest suites, same files.

PlatformIO cannot run here (it would download its toolchain and GoogleTest), so this asks
PlatformIO's own code which suites it finds in test_dir and which source files it compiles
into each (``platformio.test.helpers.list_test_names`` and ``piotest.ConfigureTestTarget``'s
source filter, matched by ``platformio.fs.match_src_files``), and asks CMake the same through
its compile database. Both must agree, and each suite must get exactly one ``main()``: the
one PlatformIO's GoogleTest runner needs the project to supply (it links GoogleTest without
gtest_main).
"""

from __future__ import annotations

import ast
import json
import re
import shutil
import subprocess
import sys
import types
from pathlib import Path
from typing import Any

import pytest
from platformio import fs
from platformio.project.config import ProjectConfig
from platformio.test.helpers import list_test_names
from platformio.test.runners import base as runner_base
from platformio.test.runners.googletest import GoogletestTestRunner

from tests.boards.scripts import REPO_ROOT

TEST_DIR = REPO_ROOT / "tests" / "firmware"
MAIN = re.compile(r"^\s*int\s+main\s*\(", re.MULTILINE)
GTEST_CASE = re.compile(r"^TEST(_F|_P)?\(", re.MULTILINE)


def _piobuild_source_extensions() -> list[str]:
    """piobuild.SRC_BUILD_EXT, read from PlatformIO's file: piobuild imports SCons, which
    PlatformIO installs on first run and which is not here."""
    import platformio.builder.tools as tools

    tree = ast.parse((Path(tools.__file__).parent / "piobuild.py").read_text())
    lists: dict[str, list[str]] = {}
    for node in tree.body:
        if isinstance(node, ast.Assign) and isinstance(node.targets[0], ast.Name):
            name = node.targets[0].id
            if name.startswith("SRC_") and name.endswith("_EXT"):
                if isinstance(node.value, ast.List):
                    lists[name] = [ast.literal_eval(item) for item in node.value.elts]
                else:  # SRC_BUILD_EXT = SRC_C_EXT + SRC_CXX_EXT + SRC_ASM_EXT
                    parts = ast.unparse(node.value).split("+")
                    lists[name] = [ext for part in parts for ext in lists[part.strip()]]
    return lists["SRC_BUILD_EXT"]


class _SConsEnvironment(dict[str, Any]):
    """The part of a SCons environment piotest.ConfigureTestTarget touches."""

    def __init__(self, config: ProjectConfig, **values: Any) -> None:
        super().__init__(**values)
        self._config = config

    def Append(self, **values: list[str]) -> None:  # SCons' names
        for key, items in values.items():
            self[key] = [*self.get(key, []), *items]

    def Prepend(self, **values: list[str]) -> None:
        for key, items in values.items():
            self[key] = [*items, *self.get(key, [])]

    def GetProjectConfig(self) -> ProjectConfig:
        return self._config


class _NoRunner:
    @staticmethod
    def new(*_args: object) -> _NoRunner:
        return _NoRunner()

    def configure_build_env(self, env: _SConsEnvironment) -> _SConsEnvironment:
        return env


@pytest.fixture(scope="module")
def config() -> ProjectConfig:
    return ProjectConfig(str(REPO_ROOT / "platformio.ini"))


@pytest.fixture(scope="module")
def platformio_sources(config: ProjectConfig) -> dict[str, set[Path]]:
    """Each suite PlatformIO finds -> the source files `pio test -e native` compiles for it."""
    extensions = _piobuild_source_extensions()
    stub = types.ModuleType("platformio.builder.tools.piobuild")
    stub.SRC_BUILD_EXT = extensions
    saved = sys.modules.get(stub.__name__)
    sys.modules[stub.__name__] = stub
    try:
        from platformio.builder.tools import piotest

        # ConfigureTestTarget ends by building the env's test runner, whose constructor loads
        # (installs, if missing: a download) the platform, only to call its
        # configure_build_env: not done here. The test below pins that the GoogleTest runner's
        # hook is the base class's no-op, so it adds no sources.
        piotest.TestRunnerFactory = _NoRunner
        result = {}
        for name in list_test_names(config):
            env = _SConsEnvironment(config, PIOENV="native", PIOTEST_RUNNING_NAME=name)
            piotest.ConfigureTestTarget(env)
            src_filter = " ".join(env["PIOTEST_SRC_FILTER"]).replace("$PIOTEST_RUNNING_NAME", name)
            matched = fs.match_src_files(str(TEST_DIR), src_filter, extensions)
            result[name] = {TEST_DIR / path for path in matched}
        return result
    finally:
        sys.modules.pop(stub.__name__)
        if saved is not None:
            sys.modules[stub.__name__] = saved
        sys.modules.pop("platformio.builder.tools.piotest", None)


@pytest.fixture(scope="module")
def cmake_sources(tmp_path_factory: pytest.TempPathFactory) -> dict[str, set[Path]]:
    """Each test executable of tests/firmware/CMakeLists.txt -> its own source files."""
    if shutil.which("cmake") is None:
        pytest.fail("cmake is not installed (tools/tools.txt)")
    build = tmp_path_factory.mktemp("native-configure")
    subprocess.run(
        ["cmake", "-S", str(TEST_DIR), "-B", str(build)],
        check=True,
        capture_output=True,
        timeout=300,
    )
    result: dict[str, set[Path]] = {}
    for entry in json.loads((build / "compile_commands.json").read_text()):
        # The object's path names its target (older CMake has no "output" key).
        target = re.search(r"CMakeFiles/([^/]+)\.dir/", entry.get("output", entry["command"]))
        assert target, entry
        result.setdefault(target.group(1), set()).add(Path(entry["file"]).resolve())
    result.pop("bn_firmware")  # the firmware/lib modules, PlatformIO's lib_dir libraries
    return result


def test_that_the_googletest_runner_adds_no_sources_of_its_own(config: ProjectConfig) -> None:
    assert config.get("env:native", "test_framework") == "googletest"
    base = runner_base.TestRunnerBase
    assert GoogletestTestRunner.configure_build_env is base.configure_build_env
    # It links GoogleTest without gtest_main (the project's main() is the only one).
    assert all("googletest" in dep for dep in GoogletestTestRunner.EXTRA_LIB_DEPS)


def test_that_platformio_finds_every_test_directory_as_a_suite(
    platformio_sources: dict[str, set[Path]],
) -> None:
    directories = {path.name for path in TEST_DIR.glob("test_*") if path.is_dir()}
    assert set(platformio_sources) == directories
    assert len(directories) >= 8


def test_that_each_platformio_suite_has_exactly_one_main(
    platformio_sources: dict[str, set[Path]],
) -> None:
    for name, sources in platformio_sources.items():
        mains = [path.name for path in sources if MAIN.search(path.read_text())]
        assert mains == ["gtest_main.cpp"], name
        assert any(GTEST_CASE.search(path.read_text()) for path in sources), name


def test_that_cmake_builds_each_suite_from_the_files_platformio_compiles(
    platformio_sources: dict[str, set[Path]], cmake_sources: dict[str, set[Path]]
) -> None:
    # support/ holds headers only: PlatformIO reaches it as a library (lib_deps symlink://),
    # so a .cpp added there would be built by CMake alone and show up here.
    assert cmake_sources == platformio_sources
