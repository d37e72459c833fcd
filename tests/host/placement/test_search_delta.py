"""The compiled objective and the delta evaluator agree with the reference evaluate()."""

from __future__ import annotations

import numpy as np
import pytest

from beaconnav.placement.problem import PlacementProblem
from beaconnav.placement.search.compiled import compile_problem
from beaconnav.placement.search.delta import SwapState
from beaconnav.placement.search.paper import random_placement
from tests.host.placement.support import random_problem
from tests.host.placement.test_search_support import make_random_problem, point_in_hull_lp


def problems() -> list[object]:
    return [
        random_problem(0, 36, 150),
        random_problem(1, 36, 150, poses_per_location=2),
        make_random_problem(2, n_locations=12, poses_per_location=2, n_samples=50),
    ]


@pytest.mark.parametrize("index", range(3))
def test_that_the_delta_evaluator_equals_evaluate_for_random_moves(index: int) -> None:
    problem = problems()[index]
    for merge in (True, False):
        cp = compile_problem(problem, merge_samples=merge)  # type: ignore[arg-type]
        rng = np.random.default_rng(index)
        k = cp.n_candidates
        slow_reference = index == 2  # its evaluate() solves an LP per crowded sample
        for _ in range(4 if slow_reference else 12):
            n = int(rng.integers(1, 7))
            state = SwapState(cp, random_placement(n, cp.location, rng))
            assert state.value == pytest.approx(problem.evaluate(state.chosen))  # type: ignore[attr-defined]
            swaps = state.swap_values()
            adds = state.add_values()
            for _ in range(6 if slow_reference else 15):
                r, a = int(rng.integers(n)), int(rng.integers(k))
                moved = list(state.chosen)
                moved[r] = a
                locations = cp.location[moved]
                if len(set(locations.tolist())) < n or a in state.chosen:
                    assert swaps[r, a] == -np.inf
                else:
                    assert swaps[r, a] == pytest.approx(problem.evaluate(moved))  # type: ignore[attr-defined]
                added = [*state.chosen, a]
                if len(set(cp.location[added].tolist())) == n + 1:
                    assert adds[a] == pytest.approx(problem.evaluate(added))  # type: ignore[attr-defined]
                else:
                    assert adds[a] == -np.inf
            # applying a move keeps the incremental counts right
            r, a = np.unravel_index(int(np.argmax(swaps)), swaps.shape)
            if np.isfinite(swaps[r, a]):
                state.swap(int(r), int(a))
                assert state.value == pytest.approx(swaps[r, a])


def test_that_merging_samples_keeps_the_objective_and_shrinks_the_problem() -> None:
    problem = random_problem(3, 40, 400)
    merged, plain = compile_problem(problem), compile_problem(problem, merge_samples=False)
    assert merged.n_samples < plain.n_samples == 400
    rng = np.random.default_rng(3)
    for _ in range(20):
        chosen = random_placement(5, merged.location, rng)
        assert merged.utility_of(chosen) == pytest.approx(problem.evaluate(chosen))
        assert plain.utility_of(chosen) == pytest.approx(problem.evaluate(chosen))


def single_sample_problem(
    beacons_xy: np.ndarray, sample_xy: tuple[float, float]
) -> PlacementProblem:
    k = beacons_xy.shape[0]
    return PlacementProblem(
        candidate_xy=beacons_xy,
        candidate_theta_deg=np.zeros(k),
        covers=np.ones((k, 1), dtype=bool),
        sample_xy=np.array([sample_xy]),
        sample_weight=np.array([1.0]),
        utility=np.array([0.0, 1.0, 2.0, 3.0, 5.0]),
        candidate_location=np.arange(k, dtype=np.int64),
    )


@pytest.mark.parametrize("seed", range(8))
def test_that_the_half_plane_rows_decide_well_seen_like_the_convex_hull(seed: int) -> None:
    rng = np.random.default_rng(seed)
    beacons = rng.uniform(-1, 1, (9, 2))
    problem = single_sample_problem(beacons, (0.1, -0.05))
    cp = compile_problem(problem)
    for _ in range(25):
        n = int(rng.integers(3, 7))
        chosen = sorted(rng.choice(9, n, replace=False).tolist())
        inside = point_in_hull_lp(np.array([0.1, -0.05]), beacons[chosen])
        assert cp.classes_of(chosen)[0] == (4 if inside else 3)
        assert problem.classes(chosen)[0] == (4 if inside else 3)


@pytest.mark.parametrize(
    ("beacons", "expected"),
    [
        ([(-1.0, 0.0), (1.0, 0.0), (0.0, 5.0)], 4),  # sample on an edge: closed hull
        ([(1.0, 0.0), (2.0, 0.0), (0.0, 1.0)], 3),  # two beacons on one ray from the sample
        ([(0.0, 0.0), (3.0, 1.0), (3.0, 2.0)], 4),  # a beacon exactly at the sample
        ([(1.0, 1.0), (2.0, 1.0), (1.0, 2.0)], 3),  # all in one open half-plane
    ],
)
def test_that_well_seen_handles_degenerate_hulls_like_the_definition(
    beacons: list[tuple[float, float]], expected: int
) -> None:
    problem = single_sample_problem(np.array(beacons), (0.0, 0.0))
    assert compile_problem(problem).classes_of([0, 1, 2])[0] == expected
    assert problem.classes([0, 1, 2])[0] == expected
