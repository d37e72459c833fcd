"""The GTSAM smoother: batch, iSAM2 and fixed-lag on a recorded run, the as-built survey,
calibration."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from localize_helpers import ring_deployment_8, world_run

from beaconnav.cli import main
from beaconnav.deployment import RangeCalibration, load_deployment
from beaconnav.ingest import merge_odometry
from beaconnav.ingest.external import read_odometry, read_ranges
from beaconnav.localize.calibration import distort_ranges
from beaconnav.localize.coverage import BeaconTable
from beaconnav.localize.sensor import RangeNoise
from beaconnav.localize.smoother import (
    SmootherOptions,
    build_nodes,
    consistent_beacons,
    dead_reckoning,
    smooth_batch,
    smooth_fixed_lag,
    smooth_isam2,
)
from beaconnav.motion import OdometryNoise
from beaconnav.sim import SimRangeNoise

FIXTURES = Path(__file__).parent / "fixtures"
DEPLOYMENT = FIXTURES / "external-deployment.yaml"
START = np.array([-19.0, -9.0, 0.0])
NOISE = RangeNoise(sigma0_m=0.02, sigma_per_m=0.0, z_max_m=10.0)


def _fixture_nodes() -> tuple[BeaconTable, list[object]]:
    beacons = BeaconTable.from_deployment(load_deployment(DEPLOYMENT))
    events = merge_odometry(
        read_ranges(FIXTURES / "external-ranges.csv").events,
        read_odometry(FIXTURES / "external-odometry.csv").events,
    )
    nodes, skipped = build_nodes(events, beacons, NOISE, OdometryNoise())
    assert skipped == 0
    return beacons, nodes  # type: ignore[return-value]


def _rmse(times: np.ndarray, poses: np.ndarray) -> float:
    truth = np.loadtxt(FIXTURES / "external-truth.csv", delimiter=",", skiprows=1)
    x = np.interp(times, truth[:, 0], truth[:, 1])
    y = np.interp(times, truth[:, 0], truth[:, 2])
    return float(np.sqrt(np.mean((poses[:, 0] - x) ** 2 + (poses[:, 1] - y) ** 2)))


def test_that_batch_and_isam2_track_the_fixture_far_better_than_dead_reckoning() -> None:
    beacons, nodes = _fixture_nodes()
    initial = dead_reckoning((-19.0, -9.0, 0.0), nodes)  # type: ignore[arg-type]
    times = np.array([n.t_s for n in nodes])  # type: ignore[attr-defined]
    batch = smooth_batch(nodes, beacons, initial)  # type: ignore[arg-type]
    causal = smooth_isam2(nodes, beacons, START)  # type: ignore[arg-type]
    assert batch.error_after < batch.error_before
    assert _rmse(batch.times_s, batch.poses) < 0.03
    assert _rmse(causal.times_s, causal.poses) < 0.04
    assert _rmse(times, initial) > 3 * _rmse(batch.times_s, batch.poses)


def test_that_the_fixed_lag_smoother_tracks_the_fixture_about_as_well_as_batch() -> None:
    beacons, nodes = _fixture_nodes()
    times = np.array([n.t_s for n in nodes])  # type: ignore[attr-defined]
    lagged = smooth_fixed_lag(nodes, beacons, START, lag_s=2.0)  # type: ignore[arg-type]
    assert np.array_equal(lagged.times_s, times)
    assert _rmse(lagged.times_s, lagged.poses) < 0.03
    with pytest.raises(ValueError, match="lag_s"):
        smooth_fixed_lag(nodes, beacons, START, lag_s=0.0)  # type: ignore[arg-type]


def test_that_smooth_offers_the_fixed_lag_method(tmp_path: Path) -> None:
    out = tmp_path / "lagged.jsonl"
    status = main(
        [
            "smooth",
            "--deployment",
            str(DEPLOYMENT),
            "--ranges",
            str(FIXTURES / "external-ranges.csv"),
            "--odometry",
            str(FIXTURES / "external-odometry.csv"),
            "--initial-pose=-19,-9,0",
            "--method",
            "fixed-lag",
            "--lag-s",
            "3",
            "--out",
            str(out),
        ]
    )
    assert status == 0
    rows = [json.loads(line) for line in out.read_text().splitlines()]
    assert len(rows) == 151
    poses = np.array([[row["x"], row["y"]] for row in rows])
    assert _rmse(np.array([row["t"] for row in rows]), poses) < 0.03


def test_that_the_survey_finds_a_beacon_mounted_0_4_m_from_the_plan(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    text = DEPLOYMENT.read_text()
    assert "{id: 3, x: -16.0, y: -6.0" in text
    moved = tmp_path / "as-planned.yaml"
    moved.write_text(text.replace("{id: 3, x: -16.0, y: -6.0", "{id: 3, x: -15.6, y: -6.0"))
    report = tmp_path / "survey.json"
    out = tmp_path / "smoothed.jsonl"
    status = main(
        [
            "smooth",
            "--deployment",
            str(moved),
            "--ranges",
            str(FIXTURES / "external-ranges.csv"),
            "--odometry",
            str(FIXTURES / "external-odometry.csv"),
            "--initial-pose=-19,-9,0",
            "--survey",
            "--survey-out",
            str(report),
            "--out",
            str(out),
        ]
    )
    assert status == 0
    assert "survey: 1 beacons more than 0.3 m off: 3" in capsys.readouterr().err
    rows = {row["id"]: row for row in json.loads(report.read_text())}
    assert [i for i, row in rows.items() if row["flagged"]] == [3]
    assert rows[3]["estimated"] == pytest.approx([-16.0, -6.0], abs=0.1)
    assert len(out.read_text().splitlines()) == 151


EXAMPLE = Path(__file__).parents[3] / "examples" / "office"
#: The 8 beacons `make demo` places for the office route (place --algorithm exact --seed 1).
DEMO_BEACONS = [
    (1, 3.3, 2.2, 112.5),
    (2, 3.7, 2.2, 112.5),
    (3, 13.4, 4.0, 135.0),
    (4, 14.85, 4.0, 202.5),
    (5, 9.4, 4.2, 135.0),
    (6, 12.5, 4.2, 90.0),
    (7, 7.9, 5.8, 225.0),
    (8, 10.1, 6.0, 22.5),
]


def _demo_site(path: Path, beacons: list[tuple[int, float, float, float]]) -> Path:
    rows = "\n".join(f"- {{id: {i}, x: {x}, y: {y}, theta_deg: {t}}}" for i, x, y, t in beacons)
    path.write_text(
        "format: beaconnav-deployment\nversion: 1\n"
        "model: {coverage: triangle, half_angle_deg: 27.5, max_range_m: 3.0}\n"
        f"beacons:\n{rows}\n"
    )
    return path


def test_that_the_survey_of_a_demo_run_flags_only_the_misplaced_beacon(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The demo's run (its robot drives before the first range, one beacon dead, 5 %
    outliers and 5 % NLOS): the survey once flagged 7 of 8 beacons there because the start
    pose's prior sat on the first range's pose, metres along the route."""
    planned = _demo_site(tmp_path / "planned.yaml", DEMO_BEACONS)
    run, truth = tmp_path / "run.bin", tmp_path / "truth.jsonl"
    common = ["--map", str(EXAMPLE / "office.yaml")]
    simulate = [
        *("simulate", *common, "--path", str(EXAMPLE / "office-route.yaml")),
        *("--deployment", str(planned), "--seed", "1", "--jitter-mm", "10"),
        *("--outlier-prob", "0.05", "--nlos-prob", "0.05", "--dead-beacon", "3"),
        *("--out", str(run), "--truth", str(truth)),
    ]
    assert main(simulate) == 0

    def survey(site: Path) -> dict[int, dict[str, object]]:
        report = tmp_path / "survey.json"
        status = main(
            [
                *("smooth", "--deployment", str(site), *common, "--replay", str(run)),
                *("--initial-pose=1.2,1.2,43", "--survey", "--survey-out", str(report)),
                *("--out", str(tmp_path / "smoothed.jsonl")),
            ]
        )
        assert status == 0
        return {row["id"]: row for row in json.loads(report.read_text())}

    assert not [i for i, row in survey(planned).items() if row["flagged"]]
    capsys.readouterr()
    # Beacon 5 was mounted 0.35 m from where the plan says.
    moved = [(i, x - 0.35 if i == 5 else x, y, t) for i, x, y, t in DEMO_BEACONS]
    rows = survey(_demo_site(tmp_path / "as-planned.yaml", moved))
    assert [i for i, row in rows.items() if row["flagged"]] == [5]
    assert rows[5]["estimated"] == pytest.approx([9.4, 4.2], abs=0.1)


def test_that_the_smoother_calibrates_seven_percent_long_ranges(tmp_path: Path) -> None:
    odometry = OdometryNoise(alpha1=0.001, alpha2=0.0001, alpha3=0.0001, alpha4=0.0001)
    loop = [(3.0, 1.0), (3.0, 3.0), (1.0, 3.0), (1.0, 1.0)]
    deployment = ring_deployment_8()
    run = world_run(
        deployment,
        [(1.0, 1.0)] + loop * 2,
        seed=4,
        odometry=odometry,
        ranges=SimRangeNoise(sigma0_m=0.01),
    )
    offsets = {1: 0.05, 2: -0.03, 4: 0.08}
    events = list(distort_ranges(run.events(), RangeCalibration(1.07, offsets)))
    beacons = BeaconTable.from_deployment(deployment)
    noise = RangeNoise(sigma0_m=0.01, sigma_per_m=0.0, z_max_m=10.0)
    nodes, _skipped = build_nodes(events, beacons, noise, odometry)
    start = run.poses_at([0.0])[0]
    initial = dead_reckoning((start[0], start[1], start[2]), nodes)
    result = smooth_batch(nodes, beacons, initial, SmootherOptions(calibrate=True))
    assert abs(result.scale - 1.07) < 0.01 * 1.07
    estimated = dict(zip(beacons.ids.tolist(), result.offsets_m.tolist(), strict=True))
    for beacon_id in range(1, 9):
        assert estimated[beacon_id] == pytest.approx(offsets.get(beacon_id, 0.0), abs=0.03)
    truth = run.poses_at(result.times_s)
    errors = np.hypot(result.poses[:, 0] - truth[:, 0], result.poses[:, 1] - truth[:, 1])
    assert float(np.sqrt(np.mean(errors * errors))) < 0.02
    assert math.isfinite(result.error_after)


def _smooth_from_a_global_start(tmp_path: Path, *extra: str) -> tuple[int, Path]:
    out = tmp_path / "smoothed.jsonl"
    status = main(
        [
            *("smooth", "--deployment", str(DEPLOYMENT)),
            *("--ranges", str(FIXTURES / "external-ranges.csv")),
            *("--odometry", str(FIXTURES / "external-odometry.csv")),
            *("--out", str(out), *extra),
        ]
    )
    return status, out


def test_that_a_survey_without_a_start_pose_is_not_held_where_the_filter_first_guessed(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # Without --initial-pose the filter's first estimate (the mean of a cloud over the map,
    # 1.2 m off here) once got a given start's 5 cm prior: the whole survey, beacons and
    # poses, shifted there (RMSE 1.13 m). The prior is now as loose as the filter was.
    status, out = _smooth_from_a_global_start(tmp_path, "--survey")
    assert status == 0
    assert "survey: 0 beacons more than 0.3 m off" in capsys.readouterr().err
    rows = [json.loads(line) for line in out.read_text().splitlines()]
    times = np.array([r["t"] for r in rows])
    poses = np.array([(r["x"], r["y"]) for r in rows])
    assert _rmse(times, poses) < 0.3


@pytest.mark.parametrize("method", ["isam2", "fixed-lag"])
def test_that_a_causal_survey_without_a_start_pose_is_refused_in_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], method: str
) -> None:
    status, out = _smooth_from_a_global_start(tmp_path, "--survey", "--method", method)
    assert status == 1
    err = capsys.readouterr().err.strip().splitlines()
    expected = f"--survey with --method {method} needs --initial-pose (or use --method batch)"
    assert err == [f"beaconnav smooth: error: {expected}"]
    assert not out.exists()


def test_that_a_survey_without_a_start_pose_holds_the_frame_with_the_beacons_that_agree(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # Beacon 3 of 4 mounted 0.4 m from the plan, no --initial-pose. With every beacon's prior
    # (and the filter's first guess) holding the frame, the moved one dragged the others:
    # beacon 2 came out 0.22 m from where it is and the path 0.13 m RMSE off.
    moved = tmp_path / "as-planned.yaml"
    moved.write_text(
        DEPLOYMENT.read_text().replace("{id: 3, x: -16.0, y: -6.0", "{id: 3, x: -15.6, y: -6.0")
    )
    report = tmp_path / "survey.json"
    out = tmp_path / "smoothed.jsonl"
    status = main(
        [
            *("smooth", "--deployment", str(moved)),
            *("--ranges", str(FIXTURES / "external-ranges.csv")),
            *("--odometry", str(FIXTURES / "external-odometry.csv")),
            *("--survey", "--survey-out", str(report), "--out", str(out)),
        ]
    )
    assert status == 0
    assert "survey: 1 beacons more than 0.3 m off: 3" in capsys.readouterr().err
    rows = {row["id"]: row for row in json.loads(report.read_text())}
    assert rows[3]["estimated"] == pytest.approx([-16.0, -6.0], abs=0.05)
    for beacon_id in (1, 2, 4):
        assert rows[beacon_id]["moved_m"] < 0.05
    smoothed = [json.loads(line) for line in out.read_text().splitlines()]
    times = np.array([r["t"] for r in smoothed])
    assert _rmse(times, np.array([(r["x"], r["y"]) for r in smoothed])) < 0.03


def test_that_isam2_from_a_global_start_is_not_held_at_the_filters_first_guess(
    tmp_path: Path,
) -> None:
    # Without --initial-pose iSAM2 once started at the filter's first estimate (1.2 m off
    # here, the mean of a cloud over the map) with a given start's 5 cm prior: the first
    # poses were held there, 0.6-1 m off. The prior is now as loose as the filter was.
    status, out = _smooth_from_a_global_start(tmp_path, "--method", "isam2")
    assert status == 0
    rows = [json.loads(line) for line in out.read_text().splitlines()]
    times = np.array([r["t"] for r in rows])
    poses = np.array([(r["x"], r["y"]) for r in rows])
    assert _rmse(times, poses) < 0.05  # was 0.17 m


def test_that_the_consistent_beacons_are_the_majority_that_a_rigid_motion_brings_home() -> None:
    deployed = np.array([[0.0, 0.0], [4.0, 0.0], [4.0, 4.0], [0.0, 4.0], [2.0, 5.0]])
    angle = math.radians(3.0)
    rotation = np.array([[math.cos(angle), -math.sin(angle)], [math.sin(angle), math.cos(angle)]])
    where = deployed.copy()
    where[2] += (0.4, 0.0)  # mounted 0.4 m from the plan
    # The fit's frame: turned by 3 degrees and shifted 0.3 m from the deployment's.
    estimated = (where - (0.3, -0.2)) @ rotation
    keep, r, t = consistent_beacons(estimated, deployed, 0.15)
    assert keep == [0, 1, 3, 4]
    assert np.allclose(estimated @ r.T + t, where, atol=1e-9)
    # Half of them moved (each its own way): no majority, nothing dropped.
    scattered = deployed + np.array([[0.0, 0.0], [0.5, 0.0], [0.0, 0.6], [-0.7, 0.0], [0.0, 0.0]])
    assert consistent_beacons(scattered, deployed, 0.15)[0] == [0, 1, 2, 3, 4]
