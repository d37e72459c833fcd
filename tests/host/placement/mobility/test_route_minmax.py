"""The route paper's detection model, min-max objective and annealing."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from beaconnav.placement.mobility.heatmap import route_heatmap, sensor_field
from beaconnav.placement.mobility.minmax import (
    RouteProblem,
    anneal,
    detection_probability,
    flip_term,
    lattice_start,
    minmax_exact,
    minmax_value,
    positioning_error,
    route_problem,
    uniform_grid,
)
from beaconnav.placement.mobility.scenario import Scenario, load_scenario
from tests.host.placement.mobility.support import write_scenario


@pytest.fixture(scope="module")
def problem_and_scenario(tmp_path_factory: pytest.TempPathFactory) -> tuple[RouteProblem, Scenario]:
    scenario = load_scenario(write_scenario(tmp_path_factory.mktemp("rooms")))
    field = sensor_field(scenario)
    heat, _ = route_heatmap(scenario, field)
    return route_problem(scenario, field, heat), scenario


def test_that_detection_decays_with_distance_is_zero_through_walls_and_dimmed_by_furniture(
    tmp_path: Path,
) -> None:
    scenario = load_scenario(write_scenario(tmp_path))
    sensor = np.array([[2.0, 3.0]])
    targets = np.array([[2.0, 3.0], [4.0, 3.0], [7.0, 4.5], [7.5, 0.5], [6.0, 3.0]])
    p = detection_probability(scenario, sensor, targets)[:, 0]
    assert p[0] == pytest.approx(1.0)
    assert p[1] == pytest.approx(math.exp(-0.2 * 2.0))
    assert p[2] == 0.0  # through the wall x = 5 (and beyond 4 m)
    assert p[4] == pytest.approx(math.exp(-0.2 * 4.0))  # through the door
    far = detection_probability(scenario, np.array([[6.5, 0.5]]), np.array([[8.5, 2.5]]))
    near = math.exp(-0.2 * math.hypot(2.0, 2.0))
    assert far[0, 0] == pytest.approx(0.25 * near)  # across the table (transmission 0.25)


def test_that_the_grouped_objective_is_formula_1_in_the_limit_of_large_c(
    problem_and_scenario: tuple[RouteProblem, Scenario],
) -> None:
    problem, _ = problem_and_scenario
    chosen = np.array([3, 10, 17, 25])
    grouped = minmax_value(problem, chosen).j_m
    diameter = float(np.ptp(problem.cell_xy, axis=0).max()) * 2
    assert minmax_exact(problem, chosen, 1e9) == pytest.approx(grouped, abs=diameter / 1e9)
    assert minmax_exact(problem, chosen, 0.0) >= grouped  # C = 0: plain weighted diameter


def test_that_annealing_reaches_full_coverage_within_budget_and_beats_its_start(
    problem_and_scenario: tuple[RouteProblem, Scenario],
) -> None:
    problem, scenario = problem_and_scenario
    start = lattice_start(problem, 6, scenario.sensors.range_m)
    before = minmax_value(problem, start)
    result = anneal(problem, 6, budget=8.0, start=start, iterations=400, seed=1)
    assert result.score.uncovered == 0
    assert float(problem.cost[result.chosen].sum()) <= 8.0
    assert result.score.key() <= before.key()
    assert len(set(result.chosen.tolist())) == 6


def test_that_more_sensors_fix_positions_better_than_few(
    problem_and_scenario: tuple[RouteProblem, Scenario],
) -> None:
    problem, _ = problem_and_scenario
    few = positioning_error(problem, uniform_grid(problem, 2), np.random.default_rng(0))
    many = positioning_error(problem, uniform_grid(problem, 12), np.random.default_rng(0))
    assert many < few


def test_that_the_flip_term_steers_the_search_to_fewer_flip_risk_cells(
    problem_and_scenario: tuple[RouteProblem, Scenario],
) -> None:
    problem, scenario = problem_and_scenario
    term = flip_term(problem, 0.3)
    start = lattice_start(problem, 8, scenario.sensors.range_m)
    plain = anneal(problem, 8, None, start, 300, seed=2)
    steered = anneal(problem, 8, None, start, 300, seed=2, extra=term, extra_weight_m=50.0)
    assert term(steered.chosen) < term(plain.chosen)
    assert steered.score.uncovered == 0
