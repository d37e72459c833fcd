"""The deployment's ``model`` section: only coverage shapes the geometry can build load."""

from __future__ import annotations

from pathlib import Path

import pytest

from beaconnav.deployment import Beacon, CoverageModel, Deployment, load_deployment, save_deployment
from beaconnav.errors import InputFileError
from beaconnav.geometry import TriangleCoverage, shape_for


def _saved(tmp_path: Path, half_angle_deg: float) -> Path:
    path = tmp_path / "deployment.yaml"
    save_deployment(path, Deployment(beacons=[Beacon(id=1, x=0.0, y=0.0, theta_deg=0.0)]))
    text = path.read_text(encoding="utf-8").replace(
        "half_angle_deg: 27.5", f"half_angle_deg: {half_angle_deg}"
    )
    path.write_text(text, encoding="utf-8")
    return path


@pytest.mark.parametrize("half_angle_deg", [90.0, 120.0, 180.0])
def test_that_a_half_angle_of_ninety_degrees_or_more_is_refused_naming_the_field(
    tmp_path: Path, half_angle_deg: float
) -> None:
    with pytest.raises(InputFileError, match="half_angle_deg"):
        load_deployment(_saved(tmp_path, half_angle_deg))


def test_that_a_half_angle_just_below_ninety_degrees_loads_as_a_triangle(tmp_path: Path) -> None:
    model = load_deployment(_saved(tmp_path, 89.9)).model
    assert shape_for(model) == TriangleCoverage(half_angle_deg=89.9, max_range_m=3.0)
    assert model == CoverageModel(half_angle_deg=89.9)
