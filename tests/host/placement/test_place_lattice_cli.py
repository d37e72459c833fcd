"""``beaconnav place --strategy lattice`` on an open hall."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from beaconnav.cli import main
from beaconnav.deployment import load_deployment

HALL = """\
format: beaconnav-floorplan
version: 1
resolution_m: 0.25
walls:
  - [[0, 0], [30, 0], [30, 20], [0, 20], [0, 0]]
free:
  - [[0, 0], [30, 0], [30, 20], [0, 20]]
"""


def _place(tmp_path: Path, *extra: str) -> tuple[int, Path]:
    hall = tmp_path / "hall.yaml"
    hall.write_text(HALL)
    out = tmp_path / "deployment.yaml"
    status = main(
        [
            "place",
            "--map",
            str(hall),
            "--strategy",
            "lattice",
            "--max-range-m",
            "5",
            "--out",
            str(out),
            *extra,
        ]
    )
    return status, out


def test_that_a_two_layer_lattice_covers_an_open_hall_twice(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    status, out = _place(tmp_path, "--lattice-layers", "2")
    assert status == 0
    deployment = load_deployment(out)
    assert deployment.model.coverage == "disc"
    assert deployment.score is not None
    assert deployment.score["covered_by_1"] == pytest.approx(1.0)
    assert deployment.score["covered_by_2"] == pytest.approx(1.0)
    xy = np.array([[b.x, b.y] for b in deployment.beacons])
    layer_one = xy[[b.label == "lattice layer 1" for b in deployment.beacons]]
    distance = np.hypot(*(layer_one[:, None] - layer_one[None]).transpose(2, 0, 1))
    # Lattice side sqrt(3) R between the points that did not move into free space.
    at_side = np.isclose(distance, np.sqrt(3.0) * 5.0, atol=1e-5)
    assert int(np.triu(at_side).sum()) >= 4
    assert distance[np.triu_indices(len(layer_one), 1)].min() > 0.5 * 5.0
    assert "2-layer triangular lattice" in capsys.readouterr().out


def test_that_search_still_needs_a_path(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    hall = tmp_path / "hall.yaml"
    hall.write_text(HALL)
    status = main(
        ["place", "--map", str(hall), "--beacons", "3", "--out", str(tmp_path / "d.yaml")]
    )
    assert status == 1
    assert "--path is needed" in capsys.readouterr().err
    assert not (tmp_path / "d.yaml").exists()
