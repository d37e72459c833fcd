"""mypy may skip type checking (ignore_missing_imports) only for packages with no type
information: neither a py.typed marker nor an installed stub package (PEP 561)."""

from __future__ import annotations

import importlib.util
import site
import tomllib
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[1]


def has_type_information(package: str) -> bool:
    spec = importlib.util.find_spec(package)
    locations = list(spec.submodule_search_locations or []) if spec is not None else []
    if any((Path(location) / "py.typed").is_file() for location in locations):
        return True
    # A stub package (scipy-stubs, types-pyserial, ...) installs a <package>-stubs/ folder.
    return any((Path(d) / f"{package}-stubs").is_dir() for d in site.getsitepackages())


def skipped_packages() -> list[str]:
    config = tomllib.loads((REPO_ROOT / "pyproject.toml").read_text())
    skipped: list[str] = []
    for override in config["tool"]["mypy"].get("overrides", []):
        if override.get("ignore_missing_imports"):
            modules = override["module"]
            for module in [modules] if isinstance(modules, str) else modules:
                skipped.append(module.removesuffix(".*"))
    return skipped


def test_that_the_check_sees_py_typed_and_stub_packages() -> None:
    assert has_type_information("matplotlib")  # ships py.typed
    assert has_type_information("scipy")  # scipy-stubs
    assert has_type_information("serial")  # types-pyserial
    assert not has_type_information("cobs")


def test_that_mypy_skips_only_packages_without_type_information() -> None:
    assert [p for p in skipped_packages() if has_type_information(p)] == []
