"""Beacon ids: any non-negative integer in a deployment; 1..254 only where ids reach a radio."""

from __future__ import annotations

from pathlib import Path

import pytest

from beaconnav.deployment import (
    Beacon,
    Deployment,
    check_radio_ids,
    load_deployment,
    save_deployment,
)
from beaconnav.errors import BeaconnavError, InputFileError


def test_that_a_deployment_names_beacons_by_any_non_negative_id(tmp_path: Path) -> None:
    path = tmp_path / "site.yaml"
    beacons = [Beacon(0, 0.0, 0.0, 0.0), Beacon(1000, 30.0, 0.0, 180.0)]
    save_deployment(path, Deployment(beacons=beacons))
    assert load_deployment(path).beacon_ids() == [0, 1000]


def test_that_a_negative_id_is_refused_with_its_field(tmp_path: Path) -> None:
    path = tmp_path / "site.yaml"
    save_deployment(path, Deployment(beacons=[Beacon(1, 0.0, 0.0, 0.0)]))
    path.write_text(path.read_text().replace("id: 1", "id: -1"))
    with pytest.raises(InputFileError, match="id"):
        load_deployment(path)


def test_that_ids_off_the_radio_are_refused_where_a_radio_needs_them() -> None:
    deployment = Deployment(beacons=[Beacon(0, 0.0, 0.0, 0.0), Beacon(7, 1.0, 0.0, 0.0)])
    with pytest.raises(BeaconnavError, match=r"beacon ids 0 cannot go on the radio \(ids 1..254\)"):
        check_radio_ids(deployment, "flash")
    check_radio_ids(Deployment(beacons=[Beacon(254, 0.0, 0.0, 0.0)]), "flash")
