"""Regenerate the bundled warehouse: ``warehouse.yaml`` + ``.pgm`` + ``warehouse-route.yaml``.

The map and the route are :func:`beaconnav.maps.synthetic.generate_warehouse` with seed 1 and
the default :class:`~beaconnav.maps.synthetic.WarehouseSpec` (100 m x 60 m at 0.1 m/cell,
eight dock doors, rack rows cut into segments, a cross aisle, columns, an office; the route is a
serpentine through every aisle plus five dock-to-aisle picking trips). ``beaconnav maps
warehouse`` draws others (another seed, size or rack layout).

Run from the repository root: ``.venv/bin/python examples/warehouse/make_warehouse.py``.
"""

from __future__ import annotations

from pathlib import Path

from beaconnav.maps.paths import save_path
from beaconnav.maps.ros import write_ros_map
from beaconnav.maps.synthetic import generate_warehouse

SEED = 1
HERE = Path(__file__).resolve().parent


def main(out_dir: Path = HERE) -> None:
    warehouse = generate_warehouse(SEED)
    write_ros_map(warehouse.plan, out_dir / "warehouse.yaml")
    save_path(warehouse.path, out_dir / "warehouse-route.yaml")


if __name__ == "__main__":
    main()
