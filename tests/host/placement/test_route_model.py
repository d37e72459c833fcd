"""The localisation-aware objective: covariance recursion, blind stretches, swap search."""

from __future__ import annotations

import numpy as np
import pytest

from beaconnav.geometry.anchors import range_information
from beaconnav.placement.blind import solve_blind, windows
from beaconnav.placement.route_model import (
    RouteModel,
    batch_keys,
    best_of,
    better,
    blind_stretches,
    longest_blind_m,
    route_problem,
    score_placement,
)
from beaconnav.placement.search.route import RouteState, dominated_poses, route_search
from tests.host.placement.support import random_problem


def rp_for(seed: int, n: int = 3, k: int = 40, s: int = 60):  # type: ignore[no-untyped-def]
    problem = random_problem(seed, k, s)
    assert problem.sample_length_m is not None
    rp = route_problem(
        problem.covers,
        problem.candidate_xy,
        problem.sample_xy,
        np.ones(problem.s),
        problem.sample_length_m,
        n,
    )
    return problem, rp


def test_that_the_longest_blind_stretch_is_the_longest_run_of_unheard_samples() -> None:
    heard = np.array([[True, False, False, True, False, False, False, True]])
    length = np.array([0.1, 0.2, 0.3, 0.1, 0.5, 0.5, 0.5, 0.1])
    assert longest_blind_m(heard, length)[0] == pytest.approx(1.5)
    assert blind_stretches(heard[0], length) == [
        (1, 2, pytest.approx(0.5)),
        (4, 6, pytest.approx(1.5)),
    ]
    assert longest_blind_m(np.ones((1, 8), dtype=bool), length)[0] == 0.0


def test_that_on_a_straight_route_the_error_grows_blind_and_drops_where_a_beacon_is_heard() -> None:
    samples = np.stack([np.arange(60) * 0.1, np.zeros(60)], axis=1)
    covers = np.zeros((1, 60), dtype=bool)
    covers[0, 20:40] = True
    rp = route_problem(covers, np.array([[3.0, 1.0]]), samples, np.ones(60), np.full(60, 0.1), 1)
    alone = score_placement(rp, []).sigma_m
    assert np.all(np.diff(alone) > 0)
    heard = score_placement(rp, [0]).sigma_m
    np.testing.assert_allclose(heard[:20], alone[:20])
    assert np.all(np.diff(heard[20:40]) < 0) or heard[39] < heard[19]
    assert np.all(heard[20:] < alone[20:])
    assert np.all(np.diff(heard[40:]) > 0)


def test_that_a_noisier_range_predicts_a_larger_error() -> None:
    problem = random_problem(2, 40, 60)
    assert problem.sample_length_m is not None
    args = (problem.covers, problem.candidate_xy, problem.sample_xy, np.ones(60))
    quiet = route_problem(*args, problem.sample_length_m, 3, RouteModel(range_sigma0_m=0.01))
    noisy = route_problem(*args, problem.sample_length_m, 3, RouteModel(range_sigma0_m=0.1))
    chosen = list(np.argsort(-problem.covers.sum(axis=1))[:3])
    assert score_placement(noisy, chosen).mean_m > score_placement(quiet, chosen).mean_m


def test_that_each_heard_ping_adds_the_geometry_modules_range_information() -> None:
    candidates = np.array([[0.0, 0.0], [4.0, 0.0], [0.0, 3.0]])
    samples = np.array([[1.0, 1.0], [1.2, 1.0], [1.4, 1.1]])
    covers = np.array([[True, True, True], [True, False, True], [False, True, True]])
    model = RouteModel(range_sigma0_m=0.02, range_sigma_per_m=0.01, p_clean=0.5)
    rp = route_problem(covers, candidates, samples, np.ones(3), np.full(3, 0.2), 3, model)

    def term(i: int, j: int) -> np.ndarray:
        block = range_information(samples[j : j + 1], candidates[i : i + 1], 0.02, 0.01)[0]
        return np.asarray(block[[0, 0, 1], [0, 1, 1]])

    for j in (1, 2):  # sample 0 is the start: no time has passed, no ping
        pings = rp.info[0, j, 0] / (0.5 * term(0, j)[0])
        assert pings > 0
        for i in range(3):
            expected = 0.5 * pings * term(i, j) if covers[i, j] else np.zeros(3)
            assert rp.info[i, j] == pytest.approx(expected, rel=1e-12)


def test_that_incremental_swap_keys_equal_recomputing_each_placement() -> None:
    problem, rp = rp_for(3)
    location = problem.candidate_location
    conflict = np.eye(int(location.max()) + 1, dtype=bool)
    chosen = [int(c) for c in np.flatnonzero(problem.covers.any(axis=1))[[0, 4, 9]]]
    state = RouteState(rp, chosen, location, conflict, max_blind_m=0.5)
    r_idx, a_idx, (violation, worst, mean) = state.swap_moves()
    members = np.array(chosen)[None, :].repeat(r_idx.size, axis=0)
    members[np.arange(r_idx.size), r_idx] = a_idx
    v_ref, w_ref, m_ref = batch_keys(rp, members, 0.5)
    np.testing.assert_allclose(worst, w_ref, rtol=1e-9)
    np.testing.assert_allclose(mean, m_ref, rtol=1e-9)
    np.testing.assert_allclose(violation, v_ref, atol=1e-12)


def test_that_the_blind_milp_meets_the_constraint_or_proves_it_cannot() -> None:
    problem, rp = rp_for(4)
    location = problem.candidate_location
    conflict = np.eye(int(location.max()) + 1, dtype=bool)
    feasible = solve_blind(rp, location, conflict, 4, 1.0)
    assert feasible.chosen is not None and not feasible.proven_infeasible
    assert score_placement(rp, feasible.chosen).longest_blind_m <= 1.0 + 1e-9
    assert len({int(location[c]) for c in feasible.chosen}) == 4
    # one beacon cannot leave no stretch longer than a sample unheard on this random walk
    impossible = solve_blind(rp, location, conflict, 1, 0.05)
    assert impossible.chosen is None and impossible.proven_infeasible


def test_that_windows_are_the_shortest_runs_longer_than_the_limit() -> None:
    length = np.full(10, 0.1)
    assert windows(length, 0.25) == [(j, j + 2) for j in range(8)]


def test_that_the_route_search_keeps_the_constraint_and_beats_its_start() -> None:
    problem, rp = rp_for(5, n=4)
    location = problem.candidate_location
    conflict = np.eye(int(location.max()) + 1, dtype=bool)
    start = solve_blind(rp, location, conflict, 4, 1.0).chosen
    assert start is not None
    chosen, key, _ = route_search(
        rp, location, conflict, 4, np.random.default_rng(0), max_blind_m=1.0, starts=[start]
    )
    found = score_placement(rp, chosen)
    first = score_placement(rp, start)
    assert key[0] == 0.0 and found.longest_blind_m <= 1.0 + 1e-9
    assert found.worst_m <= first.worst_m + 1e-12
    assert len({int(location[c]) for c in chosen}) == 4


def test_that_robust_swap_keys_are_the_worst_over_every_single_dead_beacon() -> None:
    problem, rp = rp_for(6, n=3)
    location = problem.candidate_location
    conflict = np.eye(int(location.max()) + 1, dtype=bool)
    chosen = [int(c) for c in np.flatnonzero(problem.covers.any(axis=1))[[1, 5, 8]]]
    state = RouteState(rp, chosen, location, conflict, max_blind_m=0.5, robust=1)
    r_idx, a_idx, (violation, worst, mean) = state.swap_moves()
    for move in range(0, r_idx.size, 7):
        placement = list(chosen)
        placement[int(r_idx[move])] = int(a_idx[move])
        survivors = np.array([[c for c in placement if c != dead] for dead in placement])
        v_ref, w_ref, m_ref = batch_keys(rp, survivors, 0.5)
        assert violation[move] == pytest.approx(v_ref.max(), abs=1e-12)
        assert worst[move] == pytest.approx(w_ref.max(), rel=1e-9)
        assert mean[move] == pytest.approx(m_ref.mean(), rel=1e-9)


@pytest.mark.parametrize("robust", [0, 1])
def test_that_pruned_swap_keys_drop_only_moves_that_cannot_beat_the_placement(robust: int) -> None:
    for seed in range(4):
        problem, rp = rp_for(seed, n=4)
        location = problem.candidate_location
        conflict = np.eye(int(location.max()) + 1, dtype=bool)
        chosen = [int(c) for c in np.flatnonzero(problem.covers.any(axis=1))[[0, 3, 7, 12]]]
        state = RouteState(rp, chosen, location, conflict, max_blind_m=None, robust=robust)
        r_full, a_full, (v_full, w_full, m_full) = state.swap_moves()
        r_cut, a_cut, (v_cut, w_cut, m_cut) = state.swap_moves(prune=True)
        assert r_cut.tolist() == r_full.tolist() and a_cut.tolist() == a_full.tolist()
        kept = np.isfinite(w_cut)
        assert 0 < kept.sum() < kept.size  # the test has teeth: some moves dropped, not all
        np.testing.assert_array_equal(w_cut[kept], w_full[kept])
        np.testing.assert_array_equal(m_cut[kept], m_full[kept])
        assert bool((w_full[~kept] > state.key[1]).all())  # none of them could win
        assert np.isinf(m_cut[~kept]).all()
        # ... so improve() takes the same move, if any move improves the placement.
        full = best_of(v_full, w_full, m_full)
        if better((v_full[full], w_full[full], m_full[full]), state.key):
            assert best_of(v_cut, w_cut, m_cut) == full


@pytest.mark.parametrize(("robust", "max_blind_m"), [(0, None), (0, 0.5), (1, None), (1, 0.5)])
def test_that_the_compiled_recursion_gives_the_numpy_references_keys(
    robust: int, max_blind_m: float | None
) -> None:
    for seed in range(3):
        problem, rp = rp_for(seed, n=4)
        location = problem.candidate_location
        conflict = np.eye(int(location.max()) + 1, dtype=bool)
        chosen = [int(c) for c in np.flatnonzero(problem.covers.any(axis=1))[[0, 3, 7, 12]]]
        fast = RouteState(rp, chosen, location, conflict, max_blind_m, robust)
        slow = RouteState(rp, chosen, location, conflict, max_blind_m, robust, compiled=False)
        assert fast.key == pytest.approx(slow.key, rel=1e-12, abs=1e-15)
        for prune in (False, True):
            r_fast, a_fast, keys_fast = fast.swap_moves(prune=prune)
            r_slow, a_slow, keys_slow = slow.swap_moves(prune=prune)
            assert r_fast.tolist() == r_slow.tolist() and a_fast.tolist() == a_slow.tolist()
            for got, want in zip(keys_fast, keys_slow, strict=True):
                assert np.isfinite(got).tolist() == np.isfinite(want).tolist()
                finite = np.isfinite(want)
                np.testing.assert_allclose(got[finite], want[finite], rtol=1e-10, atol=1e-15)
            assert best_of(*keys_fast) == best_of(*keys_slow)
        options_fast, adds_fast = fast.add_moves()
        options_slow, adds_slow = slow.add_moves()
        assert options_fast.tolist() == options_slow.tolist()
        for got, want in zip(adds_fast, adds_slow, strict=True):
            np.testing.assert_allclose(got, want, rtol=1e-10, atol=1e-15)


@pytest.mark.parametrize("robust", [0, 1])
def test_that_the_compiled_search_finds_the_numpy_searchs_placement(robust: int) -> None:
    for seed in range(3):
        problem, rp = rp_for(seed, n=4)
        location = problem.candidate_location
        conflict = np.eye(int(location.max()) + 1, dtype=bool)
        found = [
            route_search(
                rp,
                location,
                conflict,
                4,
                np.random.default_rng(seed),
                robust=robust,
                compiled=compiled,
            )
            for compiled in (True, False)
        ]
        assert found[0][0] == found[1][0]
        assert found[0][1] == pytest.approx(found[1][1], rel=1e-10, abs=1e-15)
        assert found[0][2] == found[1][2]  # the same number of moves scored


def test_that_a_heading_hearing_a_subset_of_another_at_its_point_is_dominated() -> None:
    covers = np.zeros((6, 5), dtype=bool)
    covers[0, [0, 1]] = True  # inside pose 1's samples
    covers[1, [0, 1, 2]] = True
    covers[2, [0, 1]] = True  # the same as pose 0: the first of equals stays... pose 1 wins
    covers[3, [3]] = True  # another mounting point: not compared with the first
    covers[4, [3]] = True  # equal to pose 3, later: dominated
    covers[5, [0, 1, 2, 3, 4]] = False  # hears nothing: left to the caller
    location = np.array([0, 0, 0, 1, 1, 1])
    assert dominated_poses(covers, location).tolist() == [True, False, True, False, True, False]


@pytest.mark.parametrize(("robust", "max_blind_m"), [(0, None), (1, None), (0, 0.5)])
def test_that_no_move_to_a_dominated_pose_beats_the_best_other_move(
    robust: int, max_blind_m: float | None
) -> None:
    dropped = 0
    for seed in range(4):
        problem, rp = rp_for(seed, n=4, k=60)
        location = problem.candidate_location
        conflict = np.eye(int(location.max()) + 1, dtype=bool)
        dominated = dominated_poses(problem.covers, location)
        dropped += int(dominated.sum())
        heard = np.flatnonzero(problem.covers.any(axis=1) & ~dominated)
        chosen = [int(c) for c in heard[[0, 3, 7, 12]]]
        every = RouteState(rp, chosen, location, conflict, max_blind_m, robust)
        some = RouteState(rp, chosen, location, conflict, max_blind_m, robust, movable=~dominated)
        r_all, a_all, keys_all = every.swap_moves()
        _, a_some, keys_some = some.swap_moves()
        assert not dominated[a_some].any() and dominated[a_all].any()
        best_all, best_some = best_of(*keys_all), best_of(*keys_some)
        assert keys_some[0][best_some] == pytest.approx(keys_all[0][best_all], abs=1e-12)
        assert keys_some[1][best_some] == pytest.approx(keys_all[1][best_all], rel=1e-9)
        # each move to a dominated pose is no better than the same slot's move to its dominator
        index = {(int(r), int(a)): m for m, (r, a) in enumerate(zip(r_all, a_all, strict=True))}
        covers = problem.covers
        for move in np.flatnonzero(dominated[a_all]):
            r, a = int(r_all[move]), int(a_all[move])
            at = np.flatnonzero((location == location[a]) & ~dominated)
            over = [int(j) for j in at if not (covers[a] & ~covers[j]).any()]
            assert over, "a dominated pose has a dominator at its point"
            if chosen[r] in over:  # swapping the dominator out for it: no better than staying
                other_key = every.key
            else:
                other = index[(r, over[0])]
                other_key = (keys_all[0][other], keys_all[1][other], keys_all[2][other])
            assert other_key[0] <= keys_all[0][move] + 1e-12
            assert other_key[1] <= keys_all[1][move] * (1 + 1e-9)
            assert other_key[2] <= keys_all[2][move] * (1 + 1e-9)
    assert dropped > 0  # the test has teeth
