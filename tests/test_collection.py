"""Every test file on disk is collected: a folder pytest skips by name must not hide tests.

pytest's default `norecursedirs` skips any directory called `build` (and `dist`, `venv`, dot
folders, ...). `tests/build/` once held 83 tests that `make test` never ran; this guard runs the
same collection `make test` runs and names each test file it did not reach.
"""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[1]

# pytest's default `python_files`; the project does not change it.
TEST_FILE_GLOBS = ("test_*.py", "*_test.py")

# With -qq, `pytest --collect-only` prints one "path/to/test_x.py: N" line per collected file.
_COUNT_LINE = re.compile(r"^(?P<path>\S+\.py): (?P<count>\d+)$")


def files_named_as_tests(root: Path, tests_dir: str = "tests") -> set[Path]:
    """Every file under root/tests_dir that pytest's file patterns would take as a test file."""
    found: set[Path] = set()
    for pattern in TEST_FILE_GLOBS:
        found.update(p.relative_to(root) for p in (root / tests_dir).rglob(pattern))
    return {p for p in found if "__pycache__" not in p.parts}


def collected_test_files(root: Path) -> set[Path]:
    """Test files that `pytest --collect-only`, run in root with root's own config, collected."""
    proc = subprocess.run(
        [sys.executable, "-m", "pytest", "--collect-only", "-qq", "-p", "no:cacheprovider"],
        cwd=root,
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    # 0: collected; 5: nothing collected (then every file on disk is reported as missed).
    if proc.returncode not in (0, 5):
        raise AssertionError(f"pytest --collect-only failed ({proc.returncode}):\n{proc.stdout}")
    files: set[Path] = set()
    for line in proc.stdout.splitlines():
        match = _COUNT_LINE.match(line.strip())
        if match and int(match["count"]) > 0:
            files.add(Path(match["path"]))
    return files


def uncollected_test_files(root: Path, tests_dir: str = "tests") -> list[str]:
    """Test files under root/tests_dir that exist on disk but that pytest did not collect."""
    missed = files_named_as_tests(root, tests_dir) - collected_test_files(root)
    return sorted(p.as_posix() for p in missed)


def test_that_every_test_file_in_the_repository_is_collected() -> None:
    assert uncollected_test_files(REPO_ROOT) == []


def test_that_the_repository_really_has_test_files_to_compare() -> None:
    on_disk = files_named_as_tests(REPO_ROOT)
    assert Path("tests/test_collection.py") in on_disk
    assert any(p.parts[:2] == ("tests", "boards") for p in on_disk)


def _write_project(root: Path, files: dict[str, str]) -> None:
    # An ini file of its own so that pytest does not look further up for a config.
    (root / "pytest.ini").write_text("[pytest]\n")
    for name, text in files.items():
        path = root / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)


def test_that_a_folder_named_build_is_reported_as_not_collected(tmp_path: Path) -> None:
    _write_project(
        tmp_path,
        {
            "tests/unit/test_seen.py": "def test_seen():\n    pass\n",
            "tests/build/test_hidden.py": "def test_hidden():\n    pass\n",
        },
    )
    assert uncollected_test_files(tmp_path) == ["tests/build/test_hidden.py"]


def test_that_a_test_file_with_no_test_in_it_is_reported(tmp_path: Path) -> None:
    _write_project(
        tmp_path,
        {
            "tests/test_seen.py": "def test_seen():\n    pass\n",
            "tests/test_empty.py": "def helper():\n    pass\n",
        },
    )
    assert uncollected_test_files(tmp_path) == ["tests/test_empty.py"]


def test_that_a_tree_where_everything_is_collected_reports_nothing(tmp_path: Path) -> None:
    _write_project(
        tmp_path,
        {
            "tests/boards/test_a.py": "def test_a():\n    pass\n",
            "tests/unit/b_test.py": "def test_b():\n    pass\n",
        },
    )
    assert uncollected_test_files(tmp_path) == []
