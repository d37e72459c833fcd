"""Route analysis: blind stretches, single-beacon losses and the predicted accuracy."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np

from beaconnav.sheet.analysis import blind_stretches
from beaconnav.sheet.model import build_sheet
from tests.host.sheet.support import BEACONS, MAP, ROUTE, write_deployment


def test_that_blind_stretches_are_runs_of_class_zero_longest_first() -> None:
    xy = np.column_stack([np.arange(8.0), np.zeros(8)])
    classes = np.array([0, 0, 1, 0, 0, 0, 4, 0], dtype=np.int64)
    stretches = blind_stretches(xy, classes, np.full(8, 0.5))
    assert [s.length_m for s in stretches] == [1.5, 1.0, 0.5]
    assert stretches[0].start_xy == (3.0, 0.0) and stretches[0].end_xy == (5.0, 0.0)


def test_that_the_worst_loss_follows_the_objective_the_deployment_was_planned_with(
    tmp_path: Path,
) -> None:
    deployment = write_deployment(tmp_path / "in.yaml", BEACONS)
    sheet = build_sheet(deployment, MAP, ROUTE, None)
    route = sheet.route
    assert route is not None and len(route.losses) == len(BEACONS)
    # No score in the file: ranked by the route model's predicted worst error ...
    assert route.worst_loss == max(route.losses, key=lambda x: x.worst_error_m)
    # ... unless a blind-stretch limit was planned for: breaking it ranks first.
    strict = replace(route, max_blind_m=0.0)
    assert strict.worst_loss == max(
        route.losses, key=lambda x: (x.longest_blind_m, x.worst_error_m)
    )
    assert np.all(np.isfinite(route.accuracy_m)) and route.accuracy_m.shape == (
        route.sample_xy.shape[0],
    )
    paper = replace(route, objective="paper")
    assert paper.worst_loss == max(route.losses, key=lambda x: x.utility_loss)
