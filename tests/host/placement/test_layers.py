"""Anchor-geometry map layers and flip-risk zones over a floor plan."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from beaconnav.cli import main
from beaconnav.deployment import Beacon, CoverageModel, Deployment, save_deployment
from beaconnav.geometry import DiscCoverage
from beaconnav.maps.floorplan import floor_plan_from_text
from beaconnav.placement.layers import anchor_layer, flip_risk_zones

ROOM = floor_plan_from_text("\n".join(["." * 20] * 12), resolution_m=0.5)  # 10 m x 6 m
DISC = DiscCoverage(max_range_m=20.0)
THETA = np.zeros(3)
TRIANGLE = np.array([[1.0, 1.0], [9.0, 1.0], [5.0, 5.5]])
NEAR_LINE = np.array([[1.0, 3.0], [5.0, 3.2], [9.0, 3.0]])


def test_that_gdop_and_crb_are_defined_wherever_two_beacons_are_heard() -> None:
    gdop = anchor_layer(ROOM, TRIANGLE[:2], THETA[:2], DISC, "gdop")
    assert not np.isnan(gdop.values[ROOM.free]).any()
    crb = anchor_layer(ROOM, TRIANGLE, THETA, DISC, "crb", 0.01, 0.0)
    assert np.nanmin(crb.values) >= 0.01 / np.sqrt(3.0) * np.sqrt(2.0) - 1e-9


def test_that_resilience_needs_three_beacons() -> None:
    two = anchor_layer(ROOM, TRIANGLE[:2], THETA[:2], DISC, "resilience")
    assert np.all(np.isnan(two.values))
    three = anchor_layer(ROOM, TRIANGLE, THETA, DISC, "resilience")
    assert np.all(np.isfinite(three.values[ROOM.free]))


def test_that_nearly_collinear_beacons_give_larger_flip_risk_zones() -> None:
    spread = flip_risk_zones(ROOM, TRIANGLE, THETA, DISC, threshold_m=0.3)
    lined_up = flip_risk_zones(ROOM, NEAR_LINE, THETA, DISC, threshold_m=0.3)
    assert lined_up.area_m2 > 3.0 * spread.area_m2
    assert lined_up.area_m2 == pytest.approx(lined_up.mask.sum() * 0.25)


def test_that_evaluate_writes_a_layer_png_and_its_numbers(tmp_path: Path) -> None:
    plain = tmp_path / "room.yaml"
    plain.write_text(
        "format: beaconnav-floorplan\nresolution_m: 0.25\n"
        "walls:\n  - [[0, 0], [10, 0], [10, 6], [0, 6], [0, 0]]\n"
        "free:\n  - [[0, 0], [10, 0], [10, 6], [0, 6]]\n"
    )
    route = tmp_path / "route.yaml"
    route.write_text("waypoints:\n  - {x: 1, y: 2}\n  - {x: 9, y: 4}\n")
    deployment = tmp_path / "deployment.yaml"
    save_deployment(
        deployment,
        Deployment(
            beacons=[
                Beacon(id=i + 1, x=x, y=y, theta_deg=0.0) for i, (x, y) in enumerate(NEAR_LINE)
            ],
            model=CoverageModel(coverage="disc", max_range_m=12.0),
        ),
    )
    png = tmp_path / "resilience.png"
    numbers = tmp_path / "scores.json"
    args = ["evaluate", "--map", str(plain), "--path", str(route), "--deployment", str(deployment)]
    status = main(
        [*args, "--layer", "resilience", "--layer-png", str(png), "--json-out", str(numbers)]
    )
    assert status == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    layer = json.loads(numbers.read_text())["layer"]
    assert layer["name"] == "resilience" and layer["flip_risk_area_m2"] > 0
    assert main([*args, "--layer", "gdop"]) == 1
