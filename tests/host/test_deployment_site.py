"""The deployment's optional ``site`` section: radio channel and address of one installation."""

from __future__ import annotations

from pathlib import Path

import pytest

from beaconnav.deployment import Beacon, Deployment, Site, load_deployment, save_deployment
from beaconnav.errors import InputFileError
from tests.boards.scripts import load_script


def test_that_a_site_survives_a_save_and_load(tmp_path: Path) -> None:
    path = tmp_path / "deployment.yaml"
    deployment = Deployment(
        beacons=[Beacon(id=1, x=0.0, y=0.0, theta_deg=0.0)],
        site=Site(radio_channel=76, radio_address="SITE2"),
    )
    save_deployment(path, deployment)
    assert load_deployment(path).site == Site(radio_channel=76, radio_address="SITE2")


def test_that_a_deployment_without_a_site_uses_the_firmware_defaults(tmp_path: Path) -> None:
    path = tmp_path / "deployment.yaml"
    save_deployment(path, Deployment(beacons=[Beacon(id=1, x=0.0, y=0.0, theta_deg=0.0)]))
    assert "site" not in path.read_text(encoding="utf-8")
    assert load_deployment(path).site == Site()


def test_that_a_channel_outside_the_ism_band_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "deployment.yaml"
    save_deployment(path, Deployment(beacons=[Beacon(id=1, x=0.0, y=0.0, theta_deg=0.0)]))
    path.write_text(path.read_text(encoding="utf-8") + "site: {radio_channel: 100}\n")
    with pytest.raises(InputFileError, match="radio_channel"):
        load_deployment(path)


@pytest.mark.parametrize(
    "address", ["BNAV1", "SITE2", "abcde", "AAAAA", "BNAV", "BNAV12", "BN-V1", "BNÄV1"]
)
def test_that_the_schema_accepts_exactly_the_addresses_the_firmware_build_accepts(
    tmp_path: Path, address: str
) -> None:
    build_flags = load_script("firmware/build_flags.py")
    try:
        build_flags.radio_address_from_environment({"RADIO_ADDRESS": address})
        firmware_accepts = True
    except build_flags.FlagError:
        firmware_accepts = False
    path = tmp_path / "deployment.yaml"
    save_deployment(path, Deployment(beacons=[Beacon(id=1, x=0.0, y=0.0, theta_deg=0.0)]))
    path.write_text(
        path.read_text(encoding="utf-8") + f"site: {{radio_address: '{address}'}}\n",
        encoding="utf-8",
    )
    try:
        load_deployment(path)
        schema_accepts = True
    except InputFileError:
        schema_accepts = False
    assert schema_accepts == firmware_accepts
