"""The robot's range calibration from ranges at taped distances: offset and scale.

The firmware turns a raw time of flight into a range as

    range_mm = c(T) * (tof_us - offset_us) * scale          (firmware/lib/ranging)

and reports, in every RANGE, ``tof_us`` after subtracting its current offset and ``range_mm``
after its current scale, with c(T) at the temperature it used. So from each RANGE the raw time
of flight and the speed of sound it was converted with are known exactly, whatever calibration
the board ran:

    raw_tof_us = tof_us + offset_used_us,   c_i = range_mm / (tof_us * scale_used)

With the robot at taped distances d_i, the fit is the linear least-squares problem

    d_i = scale * c_i * raw_tof_i  -  (scale * offset) * c_i

in the unknowns scale and scale * offset (columns c_i * raw_tof_i and -c_i). Two distinct
distances at least: one distance cannot tell an offset from a scale.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from beaconnav.boardlink import BoardLink
from beaconnav.errors import BeaconnavError
from beaconnav.protocol.constants import RANGE_CAPTURE_MAX_MM


@dataclass(frozen=True)
class RangeSample:
    """One RANGE frame taken with the robot at a taped distance."""

    true_mm: float
    tof_us: float  # RANGE.tof_us: raw time of flight minus the board's offset at the time
    range_mm: float  # RANGE.range_mm: with the board's scale at the time


@dataclass(frozen=True)
class BoardCalibration:
    offset_us: float
    scale: float


@dataclass(frozen=True)
class CalibrationFit:
    offset_us: float
    scale: float
    #: fitted range minus taped distance, per sample (mm)
    residuals_mm: tuple[float, ...]

    def rms_mm(self) -> float:
        return float(np.sqrt(np.mean(np.square(self.residuals_mm))))


def fit_offset_scale(samples: Sequence[RangeSample], used: BoardCalibration) -> CalibrationFit:
    """Least-squares offset and scale; raises BeaconnavError when the samples cannot fix them."""
    distances = {round(s.true_mm, 3) for s in samples}
    if len(distances) < 2:
        raise BeaconnavError(
            "calibration needs ranges at two or more different distances "
            f"(got {len(distances)}): one distance cannot separate offset and scale"
        )
    if any(s.tof_us <= 0 or s.range_mm <= 0 for s in samples):
        raise BeaconnavError("calibration got a range with a non-positive time of flight")
    true = np.array([s.true_mm for s in samples])
    tof = np.array([s.tof_us for s in samples])
    c = np.array([s.range_mm for s in samples]) / (tof * used.scale)  # mm/us per sample
    raw = tof + used.offset_us
    design = np.column_stack([c * raw, -c])
    (scale, scale_offset), *_ = np.linalg.lstsq(design, true, rcond=None)
    if not scale > 0:
        raise BeaconnavError(
            f"calibration fit gave a scale of {scale:.4f}: the ranges do not grow "
            "with the taped distances (wrong beacon, or the robot did not move?)"
        )
    residuals = design @ np.array([scale, scale_offset]) - true
    return CalibrationFit(
        offset_us=float(scale_offset / scale),
        scale=float(scale),
        residuals_mm=tuple(float(r) for r in residuals),
    )


#: A sample further than this from its stand's median range is left out of the fit. An SRF04
#: that misses the direct burst takes a room reflection instead, 0.1-0.3 m long
#: (bench/results/srf04_model.md): one such range pulls a least-squares fit by millimetres,
#: while the direct ranges at one stand spread by a few mm only.
STAND_OUTLIER_MM = 20.0


def drop_stand_outliers(
    samples: Sequence[RangeSample], tolerance_mm: float = STAND_OUTLIER_MM
) -> tuple[list[RangeSample], int]:
    """The samples within tolerance_mm of their stand's median range, and how many were left
    out. The median keeps at least half of every stand, so each distance stays in the fit."""
    kept: list[RangeSample] = []
    for stand_mm in sorted({s.true_mm for s in samples}):
        stand = [s for s in samples if s.true_mm == stand_mm]
        median_mm = float(np.median([s.range_mm for s in stand]))
        kept += [s for s in stand if abs(s.range_mm - median_mm) <= tolerance_mm]
    return kept, len(samples) - len(kept)


# ---------------------------------------------------------------------------------------------
# The procedure against a live robot board (beaconnav calibrate)


@dataclass(frozen=True)
class Gates:
    """CALIBRATION's gate fields (firmware RangeGates); the defaults are the firmware's."""

    min_range_mm: int = 100
    max_range_mm: int = RANGE_CAPTURE_MAX_MM
    max_jitter_mm: int = 150
    max_speed_mm_per_s: int = 2000
    median_window: int = 1


#: While measuring, nothing may be filtered away or replaced by a median: a jitter gate would
#: refuse the first range at a new distance.
MEASURING_GATES = Gates(min_range_mm=1, max_range_mm=65535, max_jitter_mm=0, median_window=1)
UNIT = BoardCalibration(offset_us=0.0, scale=1.0)


def calibration_fields(cal: BoardCalibration, gates: Gates, bandgap_mV: int) -> dict[str, object]:
    return {
        "offset_us": cal.offset_us,
        "scale": cal.scale,
        "min_range_mm": gates.min_range_mm,
        "max_range_mm": gates.max_range_mm,
        "max_jitter_mm": gates.max_jitter_mm,
        "max_speed_mm_per_s": gates.max_speed_mm_per_s,
        "median_window": gates.median_window,
        "bandgap_mV": bandgap_mV,
    }


@dataclass(frozen=True)
class CalibrationRun:
    fit: CalibrationFit
    sent: BoardCalibration  # as the board stores it (wire-rounded)
    #: per taped distance: mean range after calibration minus the distance (mm), measured again
    verify_errors_mm: tuple[float, ...]
    #: samples left out of the fit as reflections (drop_stand_outliers)
    outliers_dropped: int = 0
    #: verification ranges left out of verify_errors_mm by the same rule
    verify_outliers_dropped: int = 0


def _collect(
    link: BoardLink, beacon_id: int, count: int, timeout_s: float, true_mm: float
) -> list[RangeSample]:
    samples: list[RangeSample] = []
    for frame in link.frames(timeout_s):
        if frame.type == "RANGE" and frame.fields["beacon_id"] == beacon_id:
            samples.append(
                RangeSample(true_mm, float(frame.fields["tof_us"]), float(frame.fields["range_mm"]))
            )
            if len(samples) == count:
                return samples
    raise BeaconnavError(
        f"only {len(samples)} of {count} ranges from beacon {beacon_id} within {timeout_s:g} s "
        f"at {true_mm:g} mm: is the beacon on, in the robot's schedule and in line of sight?"
    )


def _settle(link: BoardLink, settle_s: float) -> None:
    """Drops everything that arrives for settle_s: pings measured before the robot stood still."""
    link.discard_pending()
    for _ in link.frames(settle_s):
        pass


def _send(link: BoardLink, fields: dict[str, object], what: str) -> None:
    ack = link.send("CALIBRATION", fields)
    if not ack.ok:
        raise BeaconnavError(
            f"the board refused the {what} CALIBRATION: {ack.describe()}; it keeps what it had"
        )


def run_calibration(
    link: BoardLink,
    beacon_id: int,
    distances_mm: Sequence[float],
    *,
    samples_per_distance: int,
    place_robot: Callable[[float], None],
    gates: Gates,
    bandgap_mV: int,
    timeout_s: float,
    settle_s: float = 0.5,
    outlier_mm: float = STAND_OUTLIER_MM,
) -> CalibrationRun:
    """Measure at each distance with a unit calibration, fit, store the fit on the board, and
    measure at every distance again with it. ``place_robot(d)`` returns once the robot stands
    at d (the CLI asks the person; tests move a simulated robot); ranges that arrive in the
    settle_s after it (measured while the robot was still being moved) are dropped, and so are
    ranges more than outlier_mm from their stand's median (reflections), before the fit and
    before each verification mean alike: one reflection among the verification ranges would
    otherwise report the stored calibration tens of mm off."""
    if len(set(distances_mm)) < 2:
        raise BeaconnavError("give two or more different --distances-mm")
    _send(link, calibration_fields(UNIT, MEASURING_GATES, bandgap_mV), "measuring")
    samples: list[RangeSample] = []
    for distance in distances_mm:
        place_robot(distance)
        _settle(link, settle_s)
        samples += _collect(link, beacon_id, samples_per_distance, timeout_s, distance)
    kept, dropped = drop_stand_outliers(samples, outlier_mm)
    fit = fit_offset_scale(kept, UNIT)
    sent = BoardCalibration(
        offset_us=round(fit.offset_us * 16) / 16, scale=round(fit.scale * 65536) / 65536
    )
    _send(link, calibration_fields(sent, MEASURING_GATES, bandgap_mV), "fitted")
    errors = []
    verify_dropped = 0
    for distance in reversed(distances_mm):
        place_robot(distance)
        _settle(link, settle_s)
        again = _collect(link, beacon_id, samples_per_distance, timeout_s, distance)
        kept_again, dropped_again = drop_stand_outliers(again, outlier_mm)
        verify_dropped += dropped_again
        errors.append(float(np.mean([s.range_mm for s in kept_again])) - distance)
    # The user's gates go on last, so a mistake in them cannot spoil the measurement.
    _send(link, calibration_fields(sent, gates, bandgap_mV), "final")
    return CalibrationRun(
        fit=fit,
        sent=sent,
        verify_errors_mm=tuple(reversed(errors)),
        outliers_dropped=dropped,
        verify_outliers_dropped=verify_dropped,
    )


# ---------------------------------------------------------------------------------------------
# Handing the host's residual (the deployment's calibration block) over to the board


@dataclass(frozen=True)
class Handover:
    """What a board is sent for a host residual, and the residual that is left after it."""

    sent: BoardCalibration  # wire-rounded: what the board will store
    #: The residual on top of ``sent``: ``measured = scale * true + offsets_m[id]`` (exact,
    #: including what the wire's rounding and the per-beacon part leave).
    remaining_scale: float
    remaining_offsets_m: dict[int, float]
    common_offset_m: float  # the part of the residual offsets the board now applies


def wire_rounded(cal: BoardCalibration) -> BoardCalibration:
    """As the board stores it: offset_us in 1/16 us, scale in 1/65536 (CALIBRATION)."""
    return BoardCalibration(
        offset_us=round(cal.offset_us * 16) / 16, scale=round(cal.scale * 65536) / 65536
    )


def hand_over_residual(
    board: BoardCalibration,
    residual_scale: float,
    residual_offsets_m: dict[int, float],
    beacon_ids: Sequence[int],
    speed_mm_per_us: float,
) -> Handover:
    """The board calibration that applies the host residual itself, and what is left.

    The board reports ``m = c (tof - offset_b) scale_b``; the residual says
    ``m = s_h * true + o_h[id]``. The board has one offset for every beacon, so it takes the
    scale and the offset common to all of ``beacon_ids`` (their mean residual offset, 0 for a
    beacon the block does not name) converted to time with the speed of sound ``c``:

        scale' = scale_b / s_h,   offset' = offset_b + o_common / (c * scale_b)

    Rounded to the wire, the board then reports ``m' = (scale'/scale_b) m + c scale'
    (offset_b - offset')``, so the residual left is ``m' = (scale' s_h / scale_b) true +
    (scale'/scale_b) o_h[id] + c scale' (offset_b - offset')``: the per-beacon differences
    plus the wire's rounding, never the part the board took over.
    """
    if not residual_scale > 0 or not speed_mm_per_us > 0 or not board.scale > 0:
        raise BeaconnavError("residual scale, board scale and speed of sound must be > 0")
    ids = list(beacon_ids)
    common_m = float(np.mean([residual_offsets_m.get(i, 0.0) for i in ids])) if ids else 0.0
    wanted = BoardCalibration(
        offset_us=board.offset_us + common_m * 1000.0 / (speed_mm_per_us * board.scale),
        scale=board.scale / residual_scale,
    )
    sent = wire_rounded(wanted)
    if not (-10000.0 <= sent.offset_us <= 10000.0 and 0.5 <= sent.scale <= 2.0):
        raise BeaconnavError(
            f"the composed calibration (offset {sent.offset_us:g} us, scale {sent.scale:.6f}) "
            "is outside what CALIBRATION takes (offset -10000..10000 us, scale 0.5..2.0)"
        )
    ratio = sent.scale / board.scale
    shift_m = speed_mm_per_us * sent.scale * (board.offset_us - sent.offset_us) / 1000.0
    remaining = {i: ratio * residual_offsets_m.get(i, 0.0) + shift_m for i in ids}
    for i, offset in residual_offsets_m.items():
        remaining.setdefault(i, ratio * offset + shift_m)
    return Handover(sent, ratio * residual_scale, remaining, common_m)
