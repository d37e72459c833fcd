"""A deployment sheet of the bundled office, written once for the tests that read it."""

from __future__ import annotations

from pathlib import Path

import pytest

from beaconnav.cli import main
from tests.host.sheet.support import BEACONS, MAP, ROUTE, write_deployment


@pytest.fixture(scope="module")
def office_sheet(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The output directory of `beaconnav sheet` for BEACONS on the office."""
    base = tmp_path_factory.mktemp("office-sheet")
    deployment = write_deployment(base / "in.yaml", BEACONS)
    out = base / "sheet"
    status = main(
        [
            "sheet",
            "--deployment",
            str(deployment),
            "--map",
            str(MAP),
            "--path",
            str(ROUTE),
            "--out",
            str(out),
        ]
    )
    assert status == 0
    return out
