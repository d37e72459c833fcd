"""beaconnav.calibration: the least-squares fit recovers an injected offset and scale, and the
whole procedure against a (fake) robot board stores a calibration that makes its ranges match
the tape."""

from __future__ import annotations

import pytest
import serial
from fake_board import SPEED_MM_PER_US, FakeBoard

from beaconnav.boardlink import BoardLink
from beaconnav.calibration import (
    UNIT,
    BoardCalibration,
    Gates,
    RangeSample,
    drop_stand_outliers,
    fit_offset_scale,
    run_calibration,
)
from beaconnav.errors import BeaconnavError
from beaconnav.protocol.constants import LINK_HOST_BAUD


def open_link(board: FakeBoard) -> BoardLink:
    return BoardLink(serial.serial_for_url(board.port, baudrate=LINK_HOST_BAUD, timeout=0.1))


def samples_for(
    distances_mm: list[float], offset_us: float, scale: float, used: BoardCalibration
) -> list[RangeSample]:
    out = []
    for d in distances_mm:
        raw = d / (SPEED_MM_PER_US * scale) + offset_us
        tof = raw - used.offset_us
        out.append(RangeSample(d, tof, SPEED_MM_PER_US * tof * used.scale))
    return out


@pytest.mark.parametrize("used", [UNIT, BoardCalibration(offset_us=20.0, scale=0.98)])
def test_that_the_fit_recovers_offset_and_scale_whatever_calibration_the_board_ran(
    used: BoardCalibration,
) -> None:
    fit = fit_offset_scale(samples_for([500, 1000, 2000, 3000], 37.25, 1.012, used), used)
    assert fit.offset_us == pytest.approx(37.25, abs=1e-6)
    assert fit.scale == pytest.approx(1.012, rel=1e-9)
    assert fit.rms_mm() < 1e-6


def test_that_a_room_reflection_at_one_stand_is_left_out_and_the_fit_stays_exact() -> None:
    # Fixture: five clean ranges per stand; at the 1 m stand one range is a reflection 180 mm
    # long (the SRF04 missed the direct burst and took an echo).
    clean = samples_for([500] * 5 + [1000] * 5 + [2000] * 5, 37.25, 1.012, UNIT)
    echo = RangeSample(1000, clean[5].tof_us + 180 / SPEED_MM_PER_US, clean[5].range_mm + 180)
    samples = [*clean, echo]
    # Test
    kept, dropped = drop_stand_outliers(samples)
    # Assert: only the reflection goes; with it the fit is millimetres off, without it exact.
    assert dropped == 1 and echo not in kept and len(kept) == len(clean)
    assert fit_offset_scale(samples, UNIT).rms_mm() > 10.0
    assert fit_offset_scale(kept, UNIT).offset_us == pytest.approx(37.25, abs=1e-6)


def test_that_one_distance_is_refused_because_it_cannot_separate_offset_and_scale() -> None:
    with pytest.raises(BeaconnavError, match="two or more different distances"):
        fit_offset_scale(samples_for([1000, 1000], 10.0, 1.0, UNIT), UNIT)


def test_that_calibrating_a_robot_recovers_its_offset_and_scale_and_verifies_within_a_mm() -> None:
    # Fixture: a robot whose times of flight are 40 us late and whose ranges are 1.5 % short,
    # with 2 us of jitter.
    with (
        FakeBoard(true_offset_us=40.0, true_scale=1.015, jitter_us=2.0) as board,
        open_link(board) as link,
    ):
        assert link.wait_until_booted(2.0) is not None
        # Test
        run = run_calibration(
            link,
            board.beacon_id,
            [500.0, 1500.0, 3000.0],
            samples_per_distance=10,
            place_robot=board.place,
            gates=Gates(),
            bandgap_mV=1100,
            timeout_s=5.0,
            settle_s=0.1,
        )
        # Assert: offset and scale found, stored, and the ranges now match the tape.
        assert run.fit.offset_us == pytest.approx(40.0, abs=1.0)
        assert run.fit.scale == pytest.approx(1.015, rel=2e-3)
        assert board.offset_us == run.sent.offset_us and board.scale == run.sent.scale
        assert all(abs(error) < 1.0 for error in run.verify_errors_mm)
        assert board.applied[-1]["max_jitter_mm"] == Gates().max_jitter_mm  # user's gates last


def test_that_a_reflection_among_the_verification_ranges_is_left_out_of_the_verify_error() -> None:
    # Fixture: an exact robot (no jitter) whose every 4th range is a reflection 180 mm long: each
    # stand of 8 ranges has 2, at whatever point of the run it starts.
    with (
        FakeBoard(true_offset_us=40.0, true_scale=1.015, reflection_every=4) as board,
        open_link(board) as link,
    ):
        assert link.wait_until_booted(2.0) is not None
        # Test
        run = run_calibration(
            link,
            board.beacon_id,
            [500.0, 1500.0],
            samples_per_distance=8,
            place_robot=board.place,
            gates=Gates(),
            bandgap_mV=1100,
            timeout_s=5.0,
            settle_s=0.1,
        )
    # Assert: 2 reflections per stand out of the fit and out of the verification, which is
    # then as exact as the wire's rounding (with them in, 45 mm: 180 mm / 4).
    assert (run.outliers_dropped, run.verify_outliers_dropped) == (4, 4)
    assert run.fit.rms_mm() < 1e-6
    assert all(abs(error) < 0.5 for error in run.verify_errors_mm), run.verify_errors_mm


def test_that_a_fit_the_board_refuses_leaves_the_board_as_it_was() -> None:
    # Ranges 2.5 times too short need a scale of 2.5: the board's 0.5..2.0 check refuses it;
    # the board keeps the measuring calibration (unit) and the error says which field.
    with FakeBoard(true_scale=2.5) as board, open_link(board) as link:
        link.wait_until_booted(2.0)
        with pytest.raises(
            BeaconnavError,
            match=r"refused the fitted CALIBRATION: BAD_VALUE \(field scale\)",
        ):
            run_calibration(
                link,
                board.beacon_id,
                [500.0, 1500.0],
                samples_per_distance=5,
                place_robot=board.place,
                gates=Gates(),
                bandgap_mV=1100,
                timeout_s=5.0,
                settle_s=0.1,
            )
        assert (board.offset_us, board.scale) == (0.0, 1.0)
