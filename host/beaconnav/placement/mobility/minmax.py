"""The route paper's detection model, min-max objective and simulated annealing.

Detection (Montelo & Chen, section II): a sensor at k detects a target at cell i with
probability p_ik = exp(-beta d_ik) times the transmission of every static obstacle the sight
line crosses, 0 through a wall (the one line of sight) or beyond the detection radius r_k.
v_ik = 1 when p_ik > 0: the sensor *can* detect the target (constraints (2)-(4)).

Objective (1): J = max over cell pairs (i, j) of d_ij / (1 + C sum_k (v_ik - v_jk)^2): with C
arbitrarily large only pairs that no sensor tells apart count, so J is the largest distance
between two cells with the same detection signature, the worst error of a signature-based
fix. Here each pair is weighted by the heat map, sqrt(P_i P_j) / max P, so the routes people
use weigh most (``minmax_value`` evaluates the C -> infinity limit group by group;
``minmax_exact`` evaluates formula (1) pair by pair for a finite C). Constraints: total cost
sum c_k y_k <= G (5) and full coverage (6), every navigable cell detectable by one sensor.

Search: simulated annealing over the chosen candidate set (swap one chosen for one unchosen
within the budget); the state is ranked by (uncovered cells, J, mean weighted group spread)
so the search first reaches full coverage, then lowers J; the mean breaks J's plateaus.

``positioning_error`` is the evaluation of the paper's Fig. 12: detections drawn from p_ik at
route cells (weighted by P_i), the fix is the maximum a posteriori cell (prior P, floored),
and the error its distance from the truth.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from beaconnav._types import BoolArray, FloatArray, IntArray
from beaconnav.errors import BeaconnavError
from beaconnav.geometry import line_of_sight
from beaconnav.placement.lattice import snap_to_candidates, triangular_lattice
from beaconnav.placement.layers import flip_risk_term
from beaconnav.placement.mobility.heatmap import HeatMap, SensorField, inside_any, polygon_walls
from beaconnav.placement.mobility.scenario import Scenario


@dataclass(frozen=True)
class RouteProblem:
    cell_xy: FloatArray  # (n, 2) navigable cell centres (the sensor field B)
    weight: FloatArray  # (n,) P_i / max P (heat), 0 for cells no trip crossed
    candidate_xy: FloatArray  # (m, 2) sensor locations A
    cost: FloatArray  # (m,) c_k
    probability: FloatArray  # (n, m) p_ik
    visible: BoolArray  # (n, m) v_ik

    @property
    def m(self) -> int:
        return int(self.candidate_xy.shape[0])


def candidate_locations(scenario: Scenario, field: SensorField) -> FloatArray:
    """Navigable cells nearest to the points of a square lattice of ``spacing_m``."""
    centres = field.centres()[field.navigable.ravel()]
    spacing = scenario.sensors.spacing_m
    x0, y0, x1, y1 = field.bounds
    xs = np.arange(x0 + spacing / 2, x1, spacing)
    ys = np.arange(y0 + spacing / 2, y1, spacing)
    lattice = np.stack(np.meshgrid(xs, ys), axis=-1).reshape(-1, 2)
    distance = np.hypot(*(lattice[:, None, :] - centres[None, :, :]).transpose(2, 0, 1))
    nearest = np.argmin(distance, axis=1)
    close = distance[np.arange(len(lattice)), nearest] <= spacing / 2
    return np.asarray(np.unique(centres[nearest[close]], axis=0), dtype=np.float64)


def detection_probability(
    scenario: Scenario, sensor_xy: FloatArray, target_xy: FloatArray
) -> FloatArray:
    """p (targets, sensors): exp(-beta d) x obstacle transmissions, 0 through walls / past r."""
    model = scenario.sensors
    walls = scenario.plan.walls
    obstacle_walls = [polygon_walls([o.polygon]) for o in scenario.obstacles]
    probability = np.zeros((len(target_xy), len(sensor_xy)))
    for k, origin in enumerate(sensor_xy):
        distance = np.hypot(*(target_xy - origin).T)
        p = np.exp(-model.beta_per_m * distance)
        p[distance > model.range_m] = 0.0
        reach = p > 0
        if len(walls):
            reach_index = np.flatnonzero(reach)
            clear = line_of_sight(origin, target_xy[reach_index], walls)
            p[reach_index[~clear]] = 0.0
        for obstacle, outline in zip(scenario.obstacles, obstacle_walls, strict=True):
            index = np.flatnonzero(p > 0)
            crossed = ~line_of_sight(origin, target_xy[index], outline)
            p[index[crossed]] *= obstacle.transmission
        probability[:, k] = p
    return probability


def route_problem(scenario: Scenario, field: SensorField, heat: HeatMap) -> RouteProblem:
    cells = field.centres()[field.navigable.ravel()]
    probability_heat = heat.probability[field.navigable]
    top = float(probability_heat.max())
    weight = probability_heat / top if top > 0 else np.ones(len(cells))
    candidates = candidate_locations(scenario, field)
    cost = np.full(len(candidates), scenario.sensors.cost)
    for polygon, area_cost in scenario.sensors.cost_areas:
        cost[inside_any(candidates, [polygon])] = area_cost
    probability = detection_probability(scenario, candidates, cells)
    return RouteProblem(
        cell_xy=cells,
        weight=np.asarray(weight, dtype=np.float64),
        candidate_xy=candidates,
        cost=cost,
        probability=probability,
        visible=probability > 0,
    )


@dataclass(frozen=True)
class MinMaxScore:
    uncovered: int
    j_m: float
    spread_m: float

    def key(self) -> tuple[int, float, float]:
        return (self.uncovered, self.j_m, self.spread_m)


def minmax_value(problem: RouteProblem, chosen: IntArray) -> MinMaxScore:
    """J (C -> infinity) for the chosen candidates, the uncovered cells and the mean spread.

    Cells of weight 0 (no trip crossed them) add 0 to every weighted pair, so only the
    weighted cells are compared; coverage counts every navigable cell.
    """
    visible = problem.visible[:, chosen]
    uncovered = int(np.sum(~visible.any(axis=1)))
    hot = np.flatnonzero(problem.weight > 0)
    group = _signature(visible[hot])
    order = np.argsort(group, kind="stable")
    bounds = np.flatnonzero(np.diff(group[order])) + 1
    worst = 0.0
    spread_sum = 0.0
    weight = problem.weight[hot]
    weight_sum = float(weight.sum()) or 1.0
    root = np.sqrt(weight)
    xy_all = problem.cell_xy[hot]
    for members in np.split(order, bounds):
        if len(members) < 2:
            continue
        xy = xy_all[members]
        delta = xy[:, None, :] - xy[None, :, :]
        distance = np.sqrt(np.sum(delta * delta, axis=2))
        weighted = distance * root[members][:, None] * root[members][None, :]
        worst = max(worst, float(weighted.max()))
        spread_sum += float(np.sum(weighted.max(axis=1) * weight[members]))
    return MinMaxScore(uncovered=uncovered, j_m=worst, spread_m=spread_sum / weight_sum)


def _signature(visible: BoolArray) -> IntArray:
    """One integer per row of ``visible`` that is equal exactly when the rows are."""
    n = visible.shape[1]
    if n <= 62:
        powers = np.left_shift(np.int64(1), np.arange(n, dtype=np.int64))
        return np.asarray(visible.astype(np.int64) @ powers, dtype=np.int64)
    _, group = np.unique(np.packbits(visible, axis=1), axis=0, return_inverse=True)
    return np.asarray(group, dtype=np.int64).reshape(-1)


def minmax_exact(problem: RouteProblem, chosen: IntArray, c: float) -> float:
    """Formula (1) pair by pair for a finite C (with the heat weights); O(n^2 m) memory."""
    visible = problem.visible[:, chosen].astype(np.float64)
    xy = problem.cell_xy
    distance = np.hypot(*(xy[:, None, :] - xy[None, :, :]).transpose(2, 0, 1))
    hamming = np.sum((visible[:, None, :] - visible[None, :, :]) ** 2, axis=2)
    root = np.sqrt(problem.weight)
    value = distance * root[:, None] * root[None, :] / (1.0 + c * hamming)
    return float(value.max())


@dataclass(frozen=True)
class AnnealResult:
    chosen: IntArray
    score: MinMaxScore
    start: IntArray
    evaluations: int


def lattice_start(problem: RouteProblem, n: int, range_m: float) -> IntArray:
    """Candidates nearest a triangular lattice of side sqrt(3) r (deduplicated, then trimmed
    or padded to ``n`` by farthest-point order): the covering lattice as a search start."""
    x_min, y_min = problem.cell_xy.min(axis=0)
    x_max, y_max = problem.cell_xy.max(axis=0)
    points = triangular_lattice((x_min, y_min, x_max, y_max), range_m)
    return snap_to_candidates(points, problem.candidate_xy, n)


def flip_term(problem: RouteProblem, threshold_m: float) -> Callable[[IntArray], float]:
    """The noise-resilience objective term for the route cells (``layers.flip_risk_term``):
    the heat-weighted share of route cells heard by < 3 sensors or with resilience below
    ``threshold_m``."""
    hot = np.flatnonzero(problem.weight > 0)

    def term(chosen: IntArray) -> float:
        return flip_risk_term(
            problem.cell_xy[hot],
            problem.weight[hot],
            problem.visible[np.ix_(hot, chosen)],
            problem.candidate_xy[chosen],
            threshold_m,
        )

    return term


def anneal(
    problem: RouteProblem,
    n: int,
    budget: float | None = None,
    start: IntArray | None = None,
    iterations: int = 3000,
    seed: int = 0,
    extra: Callable[[IntArray], float] | None = None,
    extra_weight_m: float = 0.0,
) -> AnnealResult:
    """Simulated annealing of ``n`` sensors, total cost <= ``budget`` (default: any).

    ``extra`` (e.g. ``flip_term``) adds ``extra_weight_m`` x its value to J in the
    acceptance test: a layout whose every route cell is at flip risk pays that many metres.
    """
    if not 1 <= n <= problem.m:
        raise BeaconnavError(f"{n} sensors but {problem.m} candidate locations")
    rng = np.random.default_rng(seed)
    cost = problem.cost
    limit = math.inf if budget is None else float(budget)
    if start is None:
        order = np.argsort(cost, kind="stable")
        state = np.sort(rng.permutation(order[: max(n, min(problem.m, 3 * n))])[:n])
    else:
        state = np.asarray(start, dtype=np.int64)
    if float(cost[state].sum()) > limit + 1e-9:
        cheapest = np.argsort(cost, kind="stable")[:n]
        if float(cost[cheapest].sum()) > limit + 1e-9:
            raise BeaconnavError(
                f"budget G = {limit:g} cannot pay for {n} sensors "
                f"(the cheapest {n} cost {cost[cheapest].sum():g})"
            )
        state = np.sort(cheapest)
    initial = state.copy()
    score = minmax_value(problem, state)
    use_extra = extra is not None and extra_weight_m > 0

    def penalty(chosen: IntArray) -> float:
        return extra_weight_m * extra(chosen) if use_extra and extra is not None else 0.0

    current_extra = penalty(state)
    best, best_score, best_total = state.copy(), score, score.j_m + current_extra
    scale = max(score.j_m, 1e-6)
    evaluations = 1
    for step in range(iterations):
        temperature = scale * 0.2 * (0.002 ** (step / max(1, iterations - 1)))
        out_pos = int(rng.integers(n))
        unchosen = np.setdiff1d(np.arange(problem.m), state, assume_unique=False)
        if unchosen.size == 0:
            break
        incoming = int(rng.choice(unchosen))
        candidate = state.copy()
        candidate[out_pos] = incoming
        if float(cost[candidate].sum()) > limit + 1e-9:
            continue
        new = minmax_value(problem, candidate)
        new_extra = penalty(candidate)
        evaluations += 1
        if new.uncovered != score.uncovered:
            accept = new.uncovered < score.uncovered or rng.random() < math.exp(
                -(new.uncovered - score.uncovered) * scale / max(temperature, 1e-12) * 0.1
            )
        else:
            delta = (new.j_m - score.j_m) + 0.25 * (new.spread_m - score.spread_m)
            delta += new_extra - current_extra
            accept = delta <= 0 or rng.random() < math.exp(-delta / max(temperature, 1e-12))
        if accept:
            state, score, current_extra = candidate, new, new_extra
            total = score.j_m + current_extra
            if (score.uncovered, total, score.spread_m) < (
                best_score.uncovered,
                best_total,
                best_score.spread_m,
            ):
                best, best_score, best_total = state.copy(), score, total
    return AnnealResult(
        chosen=np.sort(best), score=best_score, start=np.sort(initial), evaluations=evaluations
    )


def uniform_grid(problem: RouteProblem, n: int) -> IntArray:
    """The "manual" layout: an r x c grid (r c >= n, aspect of the floor) over the field's
    bounding box, each point on its nearest candidate, trimmed to ``n`` spread out."""
    x_min, y_min = problem.cell_xy.min(axis=0)
    x_max, y_max = problem.cell_xy.max(axis=0)
    width, height = max(x_max - x_min, 1e-9), max(y_max - y_min, 1e-9)
    cols = max(1, round(math.sqrt(n * width / height)))
    rows = max(1, math.ceil(n / cols))
    xs = x_min + (np.arange(cols) + 0.5) * width / cols
    ys = y_min + (np.arange(rows) + 0.5) * height / rows
    points = np.stack(np.meshgrid(xs, ys), axis=-1).reshape(-1, 2)
    return np.sort(snap_to_candidates(points, problem.candidate_xy, n))


def positioning_error(
    problem: RouteProblem, chosen: IntArray, rng: np.random.Generator, draws: int = 20
) -> float:
    """Mean position error (m) of the MAP fix from drawn detections, route cells weighted by P."""
    weights = problem.weight if np.any(problem.weight > 0) else np.ones(len(problem.cell_xy))
    on_route = np.flatnonzero(weights > 0)
    p = np.clip(problem.probability[:, chosen], 1e-4, 1.0 - 1e-4)
    log_hit = np.log(p)
    log_miss = np.log1p(-p)
    prior = np.log(np.maximum(weights, 1e-3))
    truth = np.repeat(on_route, draws)
    observed = rng.random((len(truth), len(chosen))) < problem.probability[truth][:, chosen]
    obs = observed.astype(np.float64)
    score = obs @ log_hit.T + (1.0 - obs) @ log_miss.T + prior[None, :]
    fix = np.argmax(score, axis=1)
    error = np.hypot(*(problem.cell_xy[fix] - problem.cell_xy[truth]).T)
    weight = weights[truth]
    errors = float(np.sum(error * weight))
    total = float(np.sum(weight))
    return errors / total
