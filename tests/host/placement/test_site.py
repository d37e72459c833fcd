"""Sites: the site file is checked before any work (missing floors, budgets that cannot give
every floor a beacon), a global budget is split optimally, and each floor gets its deployment."""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest

from beaconnav.cli import main
from beaconnav.deployment import load_deployment
from beaconnav.errors import BeaconnavError, InputFileError
from beaconnav.maps.paths import save_path
from beaconnav.maps.random_map import RandomMapSpec, generate_random_map
from beaconnav.maps.ros import write_ros_map
from beaconnav.placement.site import load_site, split_budget

HEADER = "format: beaconnav-site\nversion: 1\n"


def two_floors(tmp_path: Path) -> str:
    lines = []
    for seed, name in ((1, "ground"), (2, "first")):
        floor = generate_random_map(seed, RandomMapSpec(cols=8, rows=4))
        write_ros_map(floor.plan, tmp_path / f"{name}.yaml")
        save_path(floor.path, tmp_path / f"{name}-route.yaml")
        lines.append(f"  - {{name: {name}, map: {name}.yaml, path: {name}-route.yaml}}")
    return "floors:\n" + "\n".join(lines) + "\n"


def write_site(tmp_path: Path, text: str) -> Path:
    site = tmp_path / "site.yaml"
    site.write_text(HEADER + text)
    return site


def test_a_floor_whose_map_is_missing_is_named_with_its_line(tmp_path: Path) -> None:
    site = write_site(
        tmp_path, two_floors(tmp_path).replace("first.yaml", "gone.yaml") + "beacons: 4\n"
    )
    with pytest.raises(
        InputFileError,
        match=r"site.yaml:.*floors\[1\]\.map: floor 'first': gone.yaml does not exist",
    ):
        load_site(site)


def test_a_global_budget_smaller_than_the_number_of_floors_is_refused(tmp_path: Path) -> None:
    site = write_site(tmp_path, two_floors(tmp_path) + "beacons: 1\n")
    with pytest.raises(InputFileError, match=r"field beacons: 1 beacons cannot give each of the 2"):
        load_site(site)


def test_a_floor_without_a_budget_needs_a_global_one(tmp_path: Path) -> None:
    site = write_site(tmp_path, two_floors(tmp_path))
    with pytest.raises(InputFileError, match="has no beacons and the site no global budget"):
        load_site(site)


def test_the_budget_split_is_the_best_of_every_split() -> None:
    rng = np.random.default_rng(4)
    for _ in range(20):
        values = [
            {b: float(v) for b, v in enumerate(np.cumsum(rng.uniform(0, 5, size=6)), start=1)}
            for _ in range(3)
        ]
        budget = int(rng.integers(3, 15))
        split, best = split_budget(values, budget)
        assert sum(split) <= budget and min(split) >= 1
        brute = max(
            sum(values[f][b] for f, b in enumerate(combo))
            for combo in itertools.product(range(1, 7), repeat=3)
            if sum(combo) <= budget
        )
        assert best == pytest.approx(brute)
        assert sum(values[f][b] for f, b in enumerate(split)) == pytest.approx(best)
    with pytest.raises(BeaconnavError, match="cannot give each of 3 floors"):
        split_budget(values, 2)


def test_place_site_splits_a_global_budget_and_writes_every_floor(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    site = write_site(tmp_path, two_floors(tmp_path) + "beacons: 5\nname: test site\n")
    out = tmp_path / "placed"
    argv = ["place", "--site", str(site), "--algorithm", "exact", "--orientations", "4",
            "--sample-spacing-m", "0.5", "--no-progress", "--out", str(out)]  # fmt: skip
    assert main(argv) == 0
    ground, first = (load_deployment(out / f"{name}.yaml") for name in ("ground", "first"))
    assert len(ground.beacons) + len(first.beacons) == 5
    assert ground.score is not None and first.score is not None
    total = ground.score["utility"] + first.score["utility"]
    printed = capsys.readouterr().out
    assert f"utility {total:.3f}" in printed
    assert "upper bound" in printed  # exact floors: the site carries a bound


def test_place_site_writes_nothing_when_a_scheduler_does_not_answer(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    site = write_site(tmp_path, two_floors(tmp_path) + "beacons: 3\n")
    out = tmp_path / "placed"
    argv = ["place", "--site", str(site), "--scheduler", "tcp://127.0.0.1:9", "--out", str(out)]
    assert main(argv) == 1
    assert not out.exists()
    assert "did not answer" in capsys.readouterr().err
