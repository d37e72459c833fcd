"""`beaconnav calibrate --from-deployment`: the board takes over the host's residual (one owner
per correction). The deployment's calibration block is composed with the board's current
offset and scale, sent as CALIBRATION, and cleared (or reduced to what the board's one offset
cannot hold) only once the board ACKs, so the correction is never applied twice."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from fake_board import SPEED_MM_PER_US, FakeBoard

from beaconnav.calibration import BoardCalibration, hand_over_residual
from beaconnav.cli import main
from beaconnav.deployment import (
    Beacon,
    Deployment,
    RangeCalibration,
    load_deployment,
    save_deployment,
)
from beaconnav.protocol.sound import speed_of_sound_mps


def _reported_mm(
    true_mm: float, true_offset_us: float, true_scale: float, board: BoardCalibration, c: float
) -> float:
    """What a board with calibration ``board`` reports (the firmware's conversion)."""
    raw_tof_us = true_mm / (c * true_scale) + true_offset_us
    return c * (raw_tof_us - board.offset_us) * board.scale


@pytest.mark.parametrize("seed", range(5))
def test_that_the_board_reports_what_the_host_corrected_to_after_the_handover(seed: int) -> None:
    rng = np.random.default_rng(seed)
    c = 0.3432
    true_offset_us, true_scale = rng.uniform(-40, 40), rng.uniform(0.9, 1.1)
    board = BoardCalibration(offset_us=rng.uniform(-20, 20), scale=rng.uniform(0.95, 1.05))
    ids = [1, 2, 3, 4]
    # The host's residual on top of the board: measured = s_h * true + o_h[id]; per-beacon
    # offsets (e.g. each beacon's own latency) on top of the board's common one.
    s_h = board.scale / true_scale
    common_mm = c * board.scale * (true_offset_us - board.offset_us)
    own_m = {1: 0.012, 2: -0.004, 3: 0.0, 4: 0.020}
    residual = {i: (common_mm / 1000.0 + own_m[i]) for i in ids}
    handover = hand_over_residual(board, s_h, residual, ids, c)
    for true_mm in (400.0, 1800.0, 5000.0):
        for i in ids:
            # The board's range of a beacon whose own latency adds own_m[i]:
            measured = _reported_mm(true_mm, true_offset_us, true_scale, handover.sent, c)
            measured += own_m[i] * 1000.0 * handover.sent.scale / board.scale
            left = handover.remaining_scale * true_mm + handover.remaining_offsets_m[i] * 1000.0
            assert measured == pytest.approx(left, abs=1e-6)
    # The board took the common part: only each beacon's own offset about their mean is left
    # (in the new board's measure, which is scaled by sent / board).
    mean_own = float(np.mean(list(own_m.values())))
    ratio = handover.sent.scale / board.scale
    for i in ids:
        expected = ratio * (own_m[i] - mean_own)
        assert handover.remaining_offsets_m[i] == pytest.approx(expected, abs=2e-5)
    assert handover.remaining_scale == pytest.approx(1.0, abs=1e-4)


def _deployment(path: Path, calibration: RangeCalibration | None) -> Path:
    beacons = [Beacon(id=i, x=float(i), y=0.0, theta_deg=90.0) for i in (1, 2, 3)]
    save_deployment(path, Deployment(beacons=beacons, calibration=calibration))
    return path


def _handover_args(port: str, deployment: Path) -> list[str]:
    return [
        "calibrate",
        "--port",
        port,
        "--boot-wait-s",
        "0",
        "--from-deployment",
        str(deployment),
        "--board-offset-us",
        "0",
        "--board-scale",
        "1",
        "--temperature-c",
        "20",
    ]


def test_that_the_board_takes_the_residual_and_the_block_is_cleared_once_acked(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    c = speed_of_sound_mps(20.0) / 1000.0
    true_offset_us, true_scale = -25.0, 0.99
    # An uncalibrated board (offset 0, scale 1): the host estimated m = true / 0.99 - c * 25 us.
    residual = RangeCalibration(
        range_scale=1.0 / true_scale,
        range_offsets_m={i: c * true_offset_us / 1000.0 for i in (1, 2, 3)},
        estimated_by="filter",
    )
    deployment = _deployment(tmp_path / "deployment.yaml", residual)
    with FakeBoard(true_offset_us=true_offset_us, true_scale=true_scale) as board:
        status = main(_handover_args(board.port, deployment))
        captured = capsys.readouterr()
        assert status == 0, captured.err
        sent = [a for a in board.applied if a["type"] == "CALIBRATION"]
        assert len(sent) == 1
        now = BoardCalibration(board.offset_us, board.scale)
    assert now.offset_us == pytest.approx(true_offset_us, abs=1 / 16)
    assert now.scale == pytest.approx(true_scale, abs=2 / 65536)
    # The board's own ranges are now right (the fake board converts with 0.3432 mm/us) ...
    for true_mm in (500.0, 3000.0):
        reported = _reported_mm(true_mm, true_offset_us, true_scale, now, SPEED_MM_PER_US)
        assert reported == pytest.approx(true_mm, abs=1.0)
    # ... and the host no longer corrects them: the block is gone from the deployment.
    assert load_deployment(deployment).calibration is None
    report = json.loads(captured.out)
    assert report["left_in_deployment"] is None
    # A second hand-over has nothing to send: the correction cannot be applied twice.
    before = deployment.read_text()
    assert main(_handover_args("loop://", deployment)) == 1
    assert "nothing to hand over" in capsys.readouterr().err
    assert deployment.read_text() == before


def test_that_per_beacon_offsets_the_board_cannot_hold_stay_in_the_deployment(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    residual = RangeCalibration(range_scale=1.0, range_offsets_m={1: 0.03, 2: 0.01, 3: 0.02})
    deployment = _deployment(tmp_path / "deployment.yaml", residual)
    with FakeBoard() as board:
        assert main(_handover_args(board.port, deployment)) == 0, capsys.readouterr().err
        assert board.offset_us == pytest.approx(0.02e3 / (speed_of_sound_mps(20.0) / 1000), abs=0.1)
    left = load_deployment(deployment).calibration
    assert left is not None
    # Beacon 3's offset was the common one: nothing of it is left (below the wire's rounding).
    assert sorted(left.range_offsets_m) == [1, 2]
    assert left.range_offsets_m[1] == pytest.approx(0.01, abs=2e-4)
    assert left.range_offsets_m[2] == pytest.approx(-0.01, abs=2e-4)
    assert left.range_scale == pytest.approx(1.0)


def test_that_a_board_that_does_not_ack_leaves_the_deployment_as_it_was(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    residual = RangeCalibration(range_scale=1.05, range_offsets_m={1: 0.02})
    deployment = _deployment(tmp_path / "deployment.yaml", residual)
    before = deployment.read_text()
    with FakeBoard(answer=False) as board:
        assert main(_handover_args(board.port, deployment)) == 1
    err = capsys.readouterr().err
    assert "no ACK for CALIBRATION" in err and len(err.strip().splitlines()) == 1
    assert deployment.read_text() == before


def test_that_a_handover_without_the_boards_current_calibration_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    deployment = _deployment(tmp_path / "deployment.yaml", RangeCalibration(range_scale=1.05))
    args = _handover_args("loop://", deployment)
    without_scale = args[: args.index("--board-scale")] + args[args.index("--board-scale") + 2 :]
    assert main(without_scale) == 1
    assert "--board-scale" in capsys.readouterr().err


def test_that_a_second_handover_is_on_top_of_what_the_first_one_sent(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # Offsets the board's one offset cannot hold stay in the block, with what the board got.
    residual = RangeCalibration(
        range_scale=1.07, range_offsets_m={1: 0.03, 2: 0.01, 3: 0.02}, estimated_by="filter"
    )
    deployment = _deployment(tmp_path / "deployment.yaml", residual)
    with FakeBoard() as board:
        assert main(_handover_args(board.port, deployment)) == 0, capsys.readouterr().err
        first = BoardCalibration(board.offset_us, board.scale)
    left = load_deployment(deployment).calibration
    assert left is not None
    assert (left.board_offset_us, left.board_scale) == (first.offset_us, first.scale)
    assert left.estimated_by == "left after calibrate --from-deployment (filter)"
    # The board's stale values from before (0, 1) would send it scale ~1 and undo its 7 %:
    # refused in one line, nothing sent, the deployment as it was.
    before = deployment.read_text()
    with FakeBoard(offset_us=first.offset_us, scale=first.scale) as board:
        assert main(_handover_args(board.port, deployment)) == 1
        assert not [a for a in board.applied if a["type"] == "CALIBRATION"]
    err = capsys.readouterr().err
    assert "calibration.board" in err and len(err.strip().splitlines()) == 1
    assert deployment.read_text() == before
    # Without --board-*, the recorded calibration is the one the residual is on top of.
    args = _handover_args("", deployment)
    args = args[: args.index("--board-offset-us")] + args[args.index("--temperature-c") :]
    with FakeBoard(offset_us=first.offset_us, scale=first.scale) as board:
        args[args.index("--port") + 1] = board.port
        assert main(args) == 0, capsys.readouterr().err
        second = BoardCalibration(board.offset_us, board.scale)
    # The scale the board keeps is still the first hand-over's 1 / 1.07.
    assert second.scale == pytest.approx(first.scale, abs=2 / 65536)
    assert second.scale == pytest.approx(1 / 1.07, abs=2 / 65536)
    again = load_deployment(deployment).calibration
    assert again is None or again.estimated_by == "left after calibrate --from-deployment (filter)"
