"""Route heat maps: A* trips between points of interest, obstacles sampled per trip."""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest

from beaconnav.errors import InputFileError
from beaconnav.geometry import line_of_sight
from beaconnav.placement.mobility.heatmap import (
    load_heatmap,
    route_heatmap,
    save_heatmap,
    sensor_field,
)
from beaconnav.placement.mobility.scenario import load_scenario
from tests.host.placement.mobility.support import SCENARIO, write_scenario


def test_that_every_trip_goes_through_the_door_and_never_through_a_wall(tmp_path: Path) -> None:
    scenario = load_scenario(write_scenario(tmp_path))
    field = sensor_field(scenario)
    heat, routes = route_heatmap(scenario, field)
    centres = field.centres()
    assert heat.trips == 30 and heat.failed_trips == 0 and len(routes) == 30
    for route in routes:
        xy = centres[route]
        for a, b in itertools.pairwise(xy):
            assert line_of_sight(a, b[None], scenario.plan.walls)[0]
        crosses = (xy[:-1, 0] - 5.0) * (xy[1:, 0] - 5.0) < 0
        assert np.all(np.abs(xy[:-1][crosses][:, 1] - 3.0) < 0.6)
    assert heat.probability.sum() == pytest.approx(1.0)
    assert np.all(heat.visits[~field.navigable] == 0)


def test_that_dynamic_obstacles_make_trips_differ_and_the_seed_repeats_them(
    tmp_path: Path,
) -> None:
    scenario = load_scenario(write_scenario(tmp_path))
    first, _ = route_heatmap(scenario)
    again, _ = route_heatmap(scenario)
    other, _ = route_heatmap(scenario, seed=99)
    assert np.array_equal(first.visits, again.visits)
    assert not np.array_equal(first.visits, other.visits)


def test_that_a_heat_map_file_round_trips_and_a_bad_one_is_named(tmp_path: Path) -> None:
    scenario = load_scenario(write_scenario(tmp_path))
    heat, _ = route_heatmap(scenario, trips=5)
    save_heatmap(heat, tmp_path / "heat.npz")
    loaded = load_heatmap(tmp_path / "heat.npz")
    assert np.array_equal(loaded.visits, heat.visits) and loaded.grid_m == heat.grid_m
    (tmp_path / "bad.npz").write_bytes(b"not a zip")
    with pytest.raises(InputFileError, match=r"bad\.npz"):
        load_heatmap(tmp_path / "bad.npz")


def test_that_a_point_of_interest_in_a_wall_is_refused_with_its_line(tmp_path: Path) -> None:
    bad = SCENARIO.replace("{x: 9.0, y: 3.0, label: c}", "{x: 12.0, y: 3.0, label: c}")
    with pytest.raises(InputFileError, match=r"points_of_interest\[2\]") as error:
        load_scenario(write_scenario(tmp_path, bad))
    assert error.value.line == 8
