"""Fault tolerance: each objective again with every single beacon dead."""

from __future__ import annotations

import numpy as np
import pytest

from beaconnav.placement.faults import loss_summary, single_beacon_losses
from beaconnav.placement.route_model import route_problem, score_placement
from tests.host.placement.support import random_problem


def test_that_each_loss_rescores_without_that_beacon_and_names_what_goes_blind() -> None:
    problem = random_problem(7, 40, 80)
    assert problem.sample_length_m is not None
    rp = route_problem(
        problem.covers, problem.candidate_xy, problem.sample_xy, np.ones(80),
        problem.sample_length_m, 3,
    )  # fmt: skip
    chosen = [int(c) for c in np.argsort(-problem.covers.sum(axis=1))[:12:4]]
    losses = single_beacon_losses(problem, rp, chosen)
    assert [loss.position for loss in losses] == [0, 1, 2]
    full = problem.evaluate(chosen)
    for loss, dead in zip(losses, chosen, strict=True):
        rest = [c for c in chosen if c != dead]
        assert loss.utility == pytest.approx(problem.evaluate(rest))
        assert loss.utility_loss == pytest.approx(full - loss.utility)
        assert loss.worst_m == pytest.approx(score_placement(rp, rest).worst_m)
        others = problem.covers[rest].any(axis=0)
        only = problem.covers[dead] & ~others
        assert loss.newly_blind_m == pytest.approx(float(problem.sample_length_m[only].sum()))
    summary = loss_summary(losses)
    assert summary["utility"]["worst"] == min(loss.utility for loss in losses)
    assert summary["longest_blind_m"]["worst"] == max(loss.longest_blind_m for loss in losses)
    assert summary["worst_m"]["mean"] == pytest.approx(np.mean([x.worst_m for x in losses]))
