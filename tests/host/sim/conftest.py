"""A small room for the simulator tests: 8 m x 4 m, one wall stub, four disc beacons."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.worlds import STUB_ROOM_MAP

ROOM_PATH = """\
format: beaconnav-path
version: 1
clearance_m: 0.2
waypoints:
  - {x: 1.0, y: 1.0}
  - {x: 7.0, y: 1.0}
  - {x: 7.0, y: 3.0}
  - {x: 5.0, y: 3.0}
"""

ROOM_DEPLOYMENT = """\
format: beaconnav-deployment
version: 1
model: {coverage: disc, max_range_m: 6.0}
beacons:
  - {id: 11, x: 0.0, y: 0.0, theta_deg: 45, height_m: 2.0}
  - {id: 12, x: 8.0, y: 0.0, theta_deg: 135}
  - {id: 13, x: 8.0, y: 4.0, theta_deg: -135}
  - {id: 14, x: 2.0, y: 4.0, theta_deg: -90}
"""


@pytest.fixture
def room(tmp_path: Path) -> dict[str, Path]:
    files = {
        "map": tmp_path / "room.yaml",
        "path": tmp_path / "room-path.yaml",
        "deployment": tmp_path / "deployment.yaml",
    }
    files["map"].write_text(STUB_ROOM_MAP)
    files["path"].write_text(ROOM_PATH)
    files["deployment"].write_text(ROOM_DEPLOYMENT)
    return files
