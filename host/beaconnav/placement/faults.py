"""Fault tolerance of a deployment: every objective again with each single beacon dead.

:func:`single_beacon_losses` re-scores a placement without each of its beacons in turn, with
both objectives: the placement paper's utility (:class:`~beaconnav.placement.problem
.PlacementProblem`) and the route objective (:mod:`beaconnav.placement.route_model`: predicted
worst and mean error, longest blind stretch). ``newly_blind_m`` is the route length that only
this beacon hears: what goes blind when it dies ("if beacon 4 dies, 12 m of the route go
blind"). :func:`loss_summary` gives, per objective, the worst and the mean over the single
losses. The dead beacon stays in the ping schedule (a board keeps pinging it and waits its
slot out), so the survivors' ping rate does not change.

Used by ``beaconnav evaluate`` and offered to the deployment sheet.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from beaconnav.placement.problem import PlacementProblem
from beaconnav.placement.route_model import RouteProblem, score_placement


@dataclass(frozen=True)
class BeaconLoss:
    position: int  # index of the lost beacon in ``chosen``
    utility: float  # the paper's objective without it
    utility_loss: float
    worst_m: float  # route objective without it
    mean_m: float
    longest_blind_m: float
    newly_blind_m: float  # route heard by this beacon only

    def to_json_dict(self) -> dict[str, Any]:
        return asdict(self)


def single_beacon_losses(
    problem: PlacementProblem, rp: RouteProblem, chosen: Sequence[int]
) -> list[BeaconLoss]:
    """One :class:`BeaconLoss` per beacon of ``chosen`` (a placement of ``problem``'s poses)."""
    index = [int(c) for c in chosen]
    full = problem.evaluate(index) if index else 0.0
    counts = problem.covers[index].sum(axis=0) if index else np.zeros(problem.s, dtype=np.int64)
    lengths = rp.length_m
    losses: list[BeaconLoss] = []
    for position, pose in enumerate(index):
        rest = index[:position] + index[position + 1 :]
        utility = problem.evaluate(rest) if rest else 0.0
        route = score_placement(rp, rest)
        only_here = problem.covers[pose] & (counts == 1)
        losses.append(
            BeaconLoss(
                position=position,
                utility=float(utility),
                utility_loss=float(full - utility),
                worst_m=route.worst_m,
                mean_m=route.mean_m,
                longest_blind_m=route.longest_blind_m,
                newly_blind_m=float(lengths[only_here].sum()),
            )
        )
    return losses


def loss_summary(losses: Sequence[BeaconLoss]) -> dict[str, dict[str, float | None]]:
    """Worst and mean over the single-beacon losses, per objective field."""
    fields = ("utility", "worst_m", "mean_m", "longest_blind_m", "newly_blind_m")
    # "worst" is the lowest utility but the highest error or blind length.
    lowest_is_worst = {"utility"}
    summary: dict[str, dict[str, float | None]] = {}
    for name in fields:
        values = np.array([getattr(loss, name) for loss in losses], dtype=np.float64)
        if values.size == 0:
            summary[name] = {"worst": None, "mean": None}
            continue
        worst = values.min() if name in lowest_is_worst else values.max()
        summary[name] = {"worst": float(worst), "mean": float(values.mean())}
    return summary
