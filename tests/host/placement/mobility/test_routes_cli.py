"""``beaconnav routes heatmap / place`` and ``place --heatmap`` on the two-room scenario."""

from __future__ import annotations

from pathlib import Path

import pytest

from beaconnav.cli import main
from beaconnav.deployment import load_deployment
from tests.host.placement.mobility.support import write_scenario


def test_that_heatmap_then_place_writes_a_covering_deployment_within_budget(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    scenario = str(write_scenario(tmp_path))
    heat, png = tmp_path / "heat.npz", tmp_path / "heat.png"
    assert (
        main(["routes", "heatmap", "--scenario", scenario, "--out", str(heat), "--png", str(png)])
        == 0
    )
    assert png.read_bytes()[:4] == b"\x89PNG"
    out = tmp_path / "deployment.yaml"
    place = ["routes", "place", "--scenario", scenario, "--heatmap", str(heat), "--out", str(out)]
    assert main([*place, "--budget", "7", "--iterations", "300"]) == 0
    deployment = load_deployment(out)
    assert len(deployment.beacons) == 7
    assert deployment.score is not None and deployment.score["uncovered_cells"] == 0
    assert deployment.score["cost"] <= 7
    assert deployment.heatmap_file == "heat.npz"  # for the sheet, relative to the deployment
    assert "every navigable cell covered" in capsys.readouterr().out


def test_that_place_weights_its_path_with_the_heat_map(tmp_path: Path) -> None:
    scenario = str(write_scenario(tmp_path))
    heat = tmp_path / "heat.npz"
    assert main(["routes", "heatmap", "--scenario", scenario, "--out", str(heat)]) == 0
    route = tmp_path / "route.yaml"
    route.write_text("waypoints:\n  - {x: 1, y: 1}\n  - {x: 9, y: 3}\n")
    args = ["place", "--map", str(tmp_path / "rooms.yaml"), "--path", str(route), "--beacons", "2"]
    args += ["--objective", "paper", "--algorithm", "gh", "--no-progress"]
    assert main([*args, "--out", str(tmp_path / "plain.yaml")]) == 0
    assert main([*args, "--heatmap", str(heat), "--out", str(tmp_path / "heat.yaml")]) == 0
    plain = load_deployment(tmp_path / "plain.yaml").score
    weighted = load_deployment(tmp_path / "heat.yaml").score
    assert plain is not None and weighted is not None
    assert plain["utility"] != weighted["utility"]
    assert load_deployment(tmp_path / "plain.yaml").heatmap_file is None
    assert load_deployment(tmp_path / "heat.yaml").heatmap_file == "heat.npz"


def test_that_a_heat_map_of_another_grid_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    scenario = write_scenario(tmp_path)
    heat = tmp_path / "heat.npz"
    assert main(["routes", "heatmap", "--scenario", str(scenario), "--out", str(heat)]) == 0
    scenario.write_text(scenario.read_text().replace("grid_m: 0.5", "grid_m: 0.25"))
    out = tmp_path / "d.yaml"
    status = main(
        [
            "routes",
            "place",
            "--scenario",
            str(scenario),
            "--heatmap",
            str(heat),
            "--sensors",
            "3",
            "--out",
            str(out),
        ]
    )
    assert status == 1
    assert "heat.npz" in capsys.readouterr().err and not out.exists()
