"""The circle-based area fix as the radio-only fallback of the localiser."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from localize_helpers import SQUARE_4, ring_deployment, world_run

from beaconnav.cli import main
from beaconnav.deployment import save_deployment
from beaconnav.ingest.events import RangeEvent, TimeoutEvent
from beaconnav.localize.area_fix import AreaEstimate, AreaFallback, AreaFixSettings
from beaconnav.localize.filter import PoseEstimate
from beaconnav.localize.lateration import area_centroid
from beaconnav.localize.runner import Localizer
from beaconnav.protocol import TimeoutReason

DEPLOYMENT = ring_deployment(SQUARE_4, max_range_m=3.0)  # discs of 3 m at a 4 m square's corners


def fallback(mode: str) -> AreaFallback:
    return AreaFallback(Localizer(DEPLOYMENT), AreaFixSettings(mode=mode, window_s=1.0))


def heard(beacon_id: int, t_s: float) -> RangeEvent:
    return RangeEvent(t_s, beacon_id, 0, 2.0, 5800.0, 2000, 0)


def estimate(t_s: float, spread_m: float = 0.02, multimodal: bool = False) -> PoseEstimate:
    covariance = np.diag([spread_m**2 / 2, spread_m**2 / 2, 0.01])
    return PoseEstimate(t_s, 1.0, 1.0, 0.3, covariance, 100.0, multimodal, 500)


def test_that_the_area_fix_is_the_centroid_of_what_the_heard_beacons_cover() -> None:
    area = fallback("always")
    area.observe(heard(1, 0.5))
    area.observe(heard(2, 0.6))
    pose = area.apply(estimate(1.0))
    expected = area_centroid(area.visibility, [0, 1], [], area.area, 0.1)
    assert expected is not None and isinstance(pose, AreaEstimate)
    assert (pose.x_m, pose.y_m) == pytest.approx((expected.x_m, expected.y_m))
    assert pose.x_m == pytest.approx(2.0, abs=0.06)  # the lens of beacons (0, 0) and (4, 0)
    assert pose.covariance[:2, :2] == pytest.approx(expected.covariance)
    assert pose.theta_rad == 0.3  # the heading stays the filter's
    line = pose.to_json_dict()
    assert line["estimator"] == "area" and line["area_m2"] == pytest.approx(expected.area_m2)
    json.dumps(line)


def test_that_a_missed_beacon_cuts_its_disc_out_of_the_region() -> None:
    area = fallback("always")
    area.observe(heard(1, 0.5))
    area.observe(heard(2, 0.5))
    both = area.fix(1.0)
    area.observe(TimeoutEvent(0.7, 4, 1, int(TimeoutReason.NO_BURST)))
    without = area.fix(1.0)
    assert both is not None and without is not None
    assert without.area_m2 < both.area_m2
    # Beacon 4 is at (0, 4): the region left lies further from it.
    assert np.hypot(without.x_m, without.y_m - 4.0) > np.hypot(both.x_m, both.y_m - 4.0)
    # A failed radio trigger says nothing about where the robot is.
    area.observe(TimeoutEvent(0.8, 3, 2, int(TimeoutReason.RADIO_TX_FAILED)))
    assert area.fix(1.0) == without


def test_that_ranges_older_than_the_window_give_no_fix() -> None:
    area = fallback("always")
    area.observe(heard(1, 0.5))
    late = estimate(5.0)
    assert area.apply(late) is late


def test_that_lost_mode_keeps_a_tight_filter_fix_and_replaces_a_multimodal_one() -> None:
    area = fallback("lost")
    for beacon_id in (1, 2, 3):
        area.observe(heard(beacon_id, 0.9))
    tight = estimate(1.0)
    assert area.apply(tight) is tight
    assert isinstance(area.apply(estimate(1.0, multimodal=True)), AreaEstimate)
    assert isinstance(area.apply(estimate(1.0, spread_m=3.0)), AreaEstimate)
    assert area.used == 2


def test_that_bad_settings_are_refused() -> None:
    with pytest.raises(ValueError, match="window_s"):
        AreaFixSettings(mode="always", window_s=0.0).check()
    with pytest.raises(ValueError, match="mode"):
        AreaFixSettings(mode="sometimes").check()


def test_that_localize_area_fix_always_writes_area_poses_near_the_truth(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    deployment = ring_deployment([(0.0, 0.0), (4.0, 0.0), (4.0, 4.0), (0.0, 4.0)], max_range_m=3.5)
    run = world_run(deployment, [(1.0, 1.0), (3.0, 1.0)], seed=1)
    save_deployment(tmp_path / "deployment.yaml", deployment)
    (tmp_path / "run.bin").write_bytes(run.wire())
    out = tmp_path / "poses.jsonl"
    argv = ["localize", "--deployment", str(tmp_path / "deployment.yaml"), "--replay"]
    argv += [str(tmp_path / "run.bin"), "--particles", "200", "--out", str(out)]
    assert main([*argv, "--area-fix", "always"]) == 0
    lines = [json.loads(line) for line in out.read_text().splitlines()]
    area = [line for line in lines if line.get("estimator") == "area"]
    assert len(area) >= len(lines) // 2
    assert f"({len(area)} from the area fix)" in capsys.readouterr().out
    truth = np.column_stack((run.odometry_t_us / 1e6, run.true_poses))
    errors = []
    for line in area:
        k = int(np.argmin(np.abs(truth[:, 0] - line["t"])))
        errors.append(math.hypot(line["x"] - truth[k, 1], line["y"] - truth[k, 2]))
    # Radio only: the robot is somewhere in the region, about a metre across here.
    assert float(np.median(errors)) < 1.0
    assert main([*argv, "--area-fix", "always", "--area-window-s", "0"]) == 1
    assert "--area-fix: area fix window_s must be a positive number" in capsys.readouterr().err
