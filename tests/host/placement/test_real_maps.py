"""Placement on a real SLAM map (examples/maps/turtlebot3-world): cleaning, pruning, memory."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
import yaml

from beaconnav.cli import main as beaconnav
from beaconnav.deployment import CoverageModel
from beaconnav.errors import BeaconnavError
from beaconnav.limits import Budget, using
from beaconnav.maps.mapio import load_map
from beaconnav.maps.paths import load_path, sample_path
from beaconnav.placement.build import heard_problem
from beaconnav.placement.candidates import CornerCounts, Reach, corner_candidates

ROOT = Path(__file__).resolve().parents[3]
TB3 = ROOT / "examples" / "maps" / "turtlebot3-world"
MAP, ROUTE = TB3 / "turtlebot3_world.yaml", TB3 / "turtlebot3_world-route.yaml"


def test_that_cleaning_and_the_route_leave_a_fraction_of_the_slam_maps_corners() -> None:
    plan = load_map(MAP)
    sampled = sample_path(plan, load_path(ROUTE))
    counts = CornerCounts()
    candidates = corner_candidates(plan, 16, reach=Reach(sampled.sample_xy, 3.0), counts=counts)
    assert counts.grid_corners > counts.on_real_walls > counts.simplified >= counts.near_route
    assert counts.simplified < 0.6 * counts.grid_corners  # the diagonal walls' staircases
    kept, problem = heard_problem(plan, sampled, CoverageModel(), candidates)
    assert problem is not None
    assert 0 < problem.k == kept.k <= candidates.k
    assert bool(problem.covers.any(axis=1).all())  # every pose left hears the route


def test_that_a_problem_over_the_memory_budget_is_refused_before_it_is_built() -> None:
    plan = load_map(MAP)
    sampled = sample_path(plan, load_path(ROUTE))
    candidates = corner_candidates(plan, 16)
    with using(Budget(max_memory_mb=1)), pytest.raises(BeaconnavError) as refused:
        heard_problem(plan, sampled, CoverageModel(), candidates, route=True)
    assert "over the limit of 1 (raise it with --max-memory-mb" in str(refused.value)


def place_counts(out: Path, capsys: pytest.CaptureFixture[str], *extra: str) -> list[int]:
    """``place`` on the SLAM map: the mounting points left after each cleaning step."""
    argv = ["place", "--map", str(MAP), "--path", str(ROUTE), "--beacons", "4", "--objective",
            "paper", "--algorithm", "gh", "--no-progress", "--out", str(out), *extra]  # fmt: skip
    capsys.readouterr()
    assert beaconnav(argv) == 0
    found = re.search(
        r"(\d+) grid corners, (\d+) on real walls, (\d+) after staircase simplification",
        capsys.readouterr().out,
    )
    assert found is not None
    return [int(n) for n in found.groups()]


def test_that_place_on_the_slam_map_keeps_beacons_apart_and_takes_the_cleaning_flags(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "d.yaml"
    grid, real, simple = place_counts(out, capsys)
    beacons = yaml.safe_load(out.read_text(encoding="utf-8"))["beacons"]
    xy = np.array([[b["x"], b["y"]] for b in beacons])
    gaps = np.hypot(*(xy[:, None, :] - xy[None, :, :]).transpose(2, 0, 1))
    assert gaps[np.triu_indices(len(beacons), 1)].min() >= 0.3
    # The flags reach the cleaning: another tolerance keeps other corners (fewer vertices,
    # each keeping the corners within sqrt(2) x tolerance); a speck size of 0 keeps every blob.
    coarse = place_counts(out, capsys, "--staircase-tolerance-m", "0.4")
    assert coarse[:2] == [grid, real] and coarse[2] != simple
    specks = place_counts(out, capsys, "--min-wall-area-m2", "0")
    assert specks[0] == grid and specks[1] >= real


def test_that_a_slam_map_with_grey_walls_is_refused_with_the_threshold_to_change(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    willow = ROOT / "examples" / "maps" / "willow-garage"
    # The publisher's thresholds: the walls of this gmapping map are grey, under 0.65.
    text = (willow / "willow.yaml").read_text(encoding="utf-8")
    (tmp_path / "willow.yaml").write_text(
        re.sub(r"occupied_thresh: .*", "occupied_thresh: 0.65", text), encoding="utf-8"
    )
    (tmp_path / "willow.pgm").write_bytes((willow / "willow.pgm").read_bytes())
    argv = ["place", "--map", str(tmp_path / "willow.yaml"), "--path",
            str(willow / "willow-route.yaml"), "--beacons", "4", "--no-progress", "--out",
            str(tmp_path / "d.yaml")]  # fmt: skip
    assert beaconnav(argv) == 1
    error = capsys.readouterr().err.strip()
    assert error.count("\n") == 0 and "lower occupied_thresh in the map YAML" in error
    assert not (tmp_path / "d.yaml").exists()
