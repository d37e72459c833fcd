"""The paper's five search algorithms (Allen et al., section IV-E), as printed.

These are the baselines: every step calls the plain objective ``problem.evaluate`` once per
placement looked at, as the paper did. n is the number of beacons, k the number of candidate
poses, and the budget is T = (k − n)·n objective evaluations (t counts evaluations, which is
what makes the paper's HC, SA, CD and GH runtimes in Fig. 5(d) comparable).

Where the printed text leaves something open, the choice is stated in the function and in
``docs/placement-search.md``:

* "a new random location for beacon i" is a uniformly drawn pose whose mounting point no
  other beacon uses, other than i's current pose (one beacon per mounting point);
* an initial random placement draws poses one at a time, uniformly among poses at mounting
  points not yet used;
* HC, SA and CD report the best placement they evaluated (the paper does not say; HC's
  restarts make "the last one" meaningless);
* SA's printed rule lost its minus signs in extraction; with them restored, a non-improving
  move is accepted with probability exp((f(B*) − f(Bᵗ))/τ), that probability is *stored in τ*
  (the paper's step 4.i assigns it to τ), and τ drops by 1/T every iteration; once τ ≤ 0 only
  improving moves are taken.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from itertools import combinations

import numpy as np

from beaconnav._types import BoolArray
from beaconnav.placement.search.compiled import PlacementProblemLike
from beaconnav.placement.spacing import blocked_poses, same_point_conflicts

ProgressFn = Callable[[float], None]


class OutOfTime(Exception):
    """Raised by :class:`Budgeted` once its deadline has passed; it keeps the best so far."""

    def __init__(self, budgeted: Budgeted) -> None:
        super().__init__("time limit reached")
        self.budgeted = budgeted


class Budgeted:
    """Counts evaluations of the plain objective, reports progress, enforces a deadline.

    With ``deadline`` (a ``time.perf_counter()`` value), the first evaluation that finishes
    after it raises :class:`OutOfTime`; ``best`` and ``best_value`` then hold the best
    placement evaluated so far (for GH possibly a partial one, fewer than n beacons).
    """

    def __init__(
        self,
        problem: PlacementProblemLike,
        total: int,
        progress: ProgressFn | None,
        deadline: float | None = None,
    ) -> None:
        self.problem = problem
        self.total = max(1, total)
        self.progress = progress
        self.deadline = deadline
        self.count = 0
        self.best_value = -math.inf
        self.best: list[int] = []
        self.out_of_time = False
        self._next_report = 0

    def __call__(self, placement: list[int]) -> float:
        value = float(self.problem.evaluate(placement))
        self.count += 1
        if value > self.best_value:
            self.best_value, self.best = value, list(placement)
        if self.progress is not None and self.count >= self._next_report:
            self.progress(min(1.0, self.count / self.total))
            self._next_report = self.count + max(1, self.total // 100)
        if self.deadline is not None and time.perf_counter() >= self.deadline:
            self.out_of_time = True
            raise OutOfTime(self)
        return value


def budget(k: int, n: int) -> int:
    """The paper's T = (k − n)·n."""
    return max(1, (k - n) * n)


def random_placement(
    n: int,
    location: np.ndarray,
    rng: np.random.Generator,
    avoid: list[int] | None = None,
    conflict: BoolArray | None = None,
) -> list[int]:
    """Poses drawn one at a time, uniformly among poses at still-unused mounting points that
    conflict with no chosen one (``conflict``: :mod:`beaconnav.placement.spacing`).

    Raises ValueError when the spacing leaves no room for ``n`` more beacons."""
    conflict = same_point_conflicts(location) if conflict is None else conflict
    chosen: list[int] = list(avoid or [])
    free = ~blocked_poses(location, conflict, chosen)
    start = len(chosen)
    while len(chosen) < start + n:
        options = np.flatnonzero(free)
        if options.size == 0:
            raise ValueError(f"no room for {n} beacons at the minimum spacing")
        pose = int(rng.choice(options))
        chosen.append(pose)
        free &= ~conflict[location[pose]][location]
    return chosen[start:]


def random_move(
    placement: list[int],
    location: np.ndarray,
    rng: np.random.Generator,
    conflict: BoolArray | None = None,
) -> list[int] | None:
    """Beacon i at random, moved to a random pose at a mounting point no other beacon uses
    (nor one conflicting with theirs)."""
    conflict = same_point_conflicts(location) if conflict is None else conflict
    i = int(rng.integers(len(placement)))
    allowed = ~blocked_poses(location, conflict, placement[:i] + placement[i + 1 :])
    allowed[placement[i]] = False
    options = np.flatnonzero(allowed)
    if options.size == 0:
        return None
    moved = list(placement)
    moved[i] = int(rng.choice(options))
    return moved


def hill_climb(
    problem: PlacementProblemLike,
    n: int,
    rng: np.random.Generator,
    progress: ProgressFn | None,
    deadline: float | None = None,
    conflict: BoolArray | None = None,
) -> Budgeted:
    """HC: random-move hill climbing, restart after 10% of T evaluations without change."""
    location = np.asarray(problem.candidate_location)
    conflict = same_point_conflicts(location) if conflict is None else conflict
    big_t = budget(location.shape[0], n)
    f = Budgeted(problem, big_t, progress, deadline)
    t = 1
    while t < big_t:
        current = random_placement(n, location, rng, conflict=conflict)
        current_value = f(current)
        no_change = 0
        while no_change < big_t * 0.10:
            candidate = random_move(current, location, rng, conflict)
            if candidate is None:
                return f  # a single feasible placement: nothing to search
            value = f(candidate)
            if current_value < value:
                current, current_value, no_change = candidate, value, 0
            else:
                no_change += 1
            t += 1
            if t >= big_t:
                break
    return f


def simulated_annealing(
    problem: PlacementProblemLike,
    n: int,
    rng: np.random.Generator,
    progress: ProgressFn | None,
    deadline: float | None = None,
    conflict: BoolArray | None = None,
) -> Budgeted:
    """SA: the HC move with the paper's temperature rule (see the module docstring)."""
    location = np.asarray(problem.candidate_location)
    conflict = same_point_conflicts(location) if conflict is None else conflict
    big_t = budget(location.shape[0], n)
    f = Budgeted(problem, big_t, progress, deadline)
    tau = 1.0
    t = 1
    current = random_placement(n, location, rng, conflict=conflict)
    current_value = f(current)
    while t < big_t:
        candidate = random_move(current, location, rng, conflict)
        if candidate is None:
            break
        value = f(candidate)
        if current_value < value:
            current, current_value = candidate, value
        elif tau > 0:
            tau = math.exp((value - current_value) / tau)
            if tau >= rng.random():
                current, current_value = candidate, value
        t += 1
        tau -= 1.0 / big_t
    return f


def _best_pose_for_slot(
    f: Budgeted,
    placement: list[int],
    slot: int,
    location: np.ndarray,
    rng: np.random.Generator,
    current_value: float | None,
    conflict: BoolArray,
) -> tuple[list[int], float]:
    """Exhaustively try every allowed pose for ``placement[slot]``; ties broken at random.

    With ``current_value`` given, the current pose is kept unless another is strictly better.
    """
    allowed = ~blocked_poses(location, conflict, placement[:slot] + placement[slot + 1 :])
    if slot < len(placement):
        allowed[placement[slot]] = False
    best_value = -math.inf
    best_poses: list[int] = []
    for pose in np.flatnonzero(allowed):
        trial = list(placement)
        if slot < len(trial):
            trial[slot] = int(pose)
        else:
            trial.append(int(pose))
        value = f(trial)
        if value > best_value:
            best_value, best_poses = value, [int(pose)]
        elif value == best_value:
            best_poses.append(int(pose))
    if current_value is not None and current_value >= best_value:
        return list(placement), current_value
    if not best_poses:
        return list(placement), -math.inf
    result = list(placement)
    pick = best_poses[int(rng.integers(len(best_poses)))]
    if slot < len(result):
        result[slot] = pick
    else:
        result.append(pick)
    return result, best_value


def coordinate_descent(
    problem: PlacementProblemLike,
    n: int,
    rng: np.random.Generator,
    progress: ProgressFn | None,
    deadline: float | None = None,
    conflict: BoolArray | None = None,
) -> Budgeted:
    """CD: random start; repeatedly move a random beacon to its best pose, until T evaluations.

    The current pose stays if no other pose is strictly better ("locally maximizing").
    """
    location = np.asarray(problem.candidate_location)
    conflict = same_point_conflicts(location) if conflict is None else conflict
    big_t = budget(location.shape[0], n)
    f = Budgeted(problem, big_t, progress, deadline)
    current = random_placement(n, location, rng, conflict=conflict)
    current_value = f(current)
    stuck: set[int] = set()  # slots with nowhere else to go since the last evaluation
    while f.count < big_t and len(stuck) < n:
        before = f.count
        slot = int(rng.integers(n))
        current, current_value = _best_pose_for_slot(
            f, current, slot, location, rng, current_value, conflict
        )
        # No pose to try: every other point is used or too close. Once that holds for every
        # beacon nothing can move again.
        stuck = stuck | {slot} if f.count == before else set()
    return f


def greedy(
    problem: PlacementProblemLike,
    n: int,
    rng: np.random.Generator,
    progress: ProgressFn | None,
    deadline: float | None = None,
    conflict: BoolArray | None = None,
) -> Budgeted:
    """GH: place beacons one at a time, each at the pose that maximises f given the earlier ones."""
    location = np.asarray(problem.candidate_location)
    conflict = same_point_conflicts(location) if conflict is None else conflict
    k = location.shape[0]
    f = Budgeted(problem, sum(k - i for i in range(n)), progress, deadline)
    placement: list[int] = []
    for slot in range(n):
        placement, _ = _best_pose_for_slot(f, placement, slot, location, rng, None, conflict)
    f.best, f.best_value = placement, float(problem.evaluate(placement))
    return f


def brute_force(
    problem: PlacementProblemLike,
    n: int,
    rng: np.random.Generator,
    progress: ProgressFn | None,
    deadline: float | None = None,
    conflict: BoolArray | None = None,
) -> Budgeted:
    """BF: every placement of n poses at distinct mounting points, plain objective each."""
    location = np.asarray(problem.candidate_location)
    conflict = same_point_conflicts(location) if conflict is None else conflict
    k = location.shape[0]
    f = Budgeted(problem, math.comb(k, n), progress, deadline)
    loc = [int(x) for x in location]
    for combo in combinations(range(k), n):
        points = [loc[c] for c in combo]
        if not any(conflict[p, q] for p, q in combinations(points, 2)):
            f(list(combo))
    return f


PAPER_ALGORITHMS: dict[str, Callable[..., Budgeted]] = {
    "hc": hill_climb,
    "sa": simulated_annealing,
    "cd": coordinate_descent,
    "gh": greedy,
    "bf": brute_force,
}
