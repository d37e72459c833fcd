"""The bundled large floor and warehouse are exactly what their make_*.py scripts write."""

from __future__ import annotations

import importlib.util
from pathlib import Path

FLOOR = Path(__file__).parents[3] / "examples" / "floor"


def test_that_the_floor_example_regenerates_byte_for_byte(tmp_path: Path) -> None:
    spec = importlib.util.spec_from_file_location("make_floor", FLOOR / "make_floor.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    module.main(tmp_path)
    for name in ("floor.yaml", "floor.pgm", "floor-route.yaml"):
        assert (tmp_path / name).read_bytes() == (FLOOR / name).read_bytes(), name


WAREHOUSE = Path(__file__).parents[3] / "examples" / "warehouse"


def test_that_the_warehouse_example_regenerates_byte_for_byte(tmp_path: Path) -> None:
    spec = importlib.util.spec_from_file_location("make_warehouse", WAREHOUSE / "make_warehouse.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    module.main(tmp_path)
    for name in ("warehouse.yaml", "warehouse.pgm", "warehouse-route.yaml"):
        assert (tmp_path / name).read_bytes() == (WAREHOUSE / name).read_bytes(), name
