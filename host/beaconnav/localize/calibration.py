"""The deployment's range calibration applied to ranges (once, by the host), and composed.

``measured = scale * true + offset[id]`` (see :class:`beaconnav.deployment.RangeCalibration`).
Ranges that come in have been corrected by the board's own configuration; the deployment's
block is the host's residual on top. :func:`correct_ranges` applies the block to a stream so
the filter and the smoother see corrected ranges; :func:`compose` stacks a newly estimated
residual onto the block it was estimated on top of, so that writing the result back never
applies a correction twice.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from dataclasses import replace

from beaconnav.deployment import RangeCalibration
from beaconnav.ingest.events import Event, RangeEvent


def correct_ranges(
    events: Iterable[Event], calibration: RangeCalibration | None
) -> Iterator[Event]:
    if calibration is None:
        yield from events
        return
    scale = calibration.range_scale
    for event in events:
        if isinstance(event, RangeEvent):
            corrected = calibration.true_range_m(event.beacon_id, event.range_m)
            sigma = None if event.sigma_m is None else event.sigma_m / scale
            yield replace(event, range_m=max(corrected, 0.0), sigma_m=sigma)
        else:
            yield event


def compose(
    applied: RangeCalibration | None, residual: RangeCalibration, estimated_by: str
) -> RangeCalibration:
    """The one block equivalent to ``applied`` followed by ``residual``.

    measured = s0 * m1 + o0 and m1 = s1 * true + o1 give s = s0 s1, o = s0 o1 + o0.
    """
    if applied is None:
        return replace(residual, estimated_by=estimated_by)
    # Both are on top of the board calibration the applied block records (if any).
    scale = applied.range_scale * residual.range_scale
    ids = set(applied.range_offsets_m) | set(residual.range_offsets_m)
    offsets = {
        i: applied.range_scale * residual.range_offsets_m.get(i, 0.0)
        + applied.range_offsets_m.get(i, 0.0)
        for i in ids
    }
    sigma = (
        None
        if residual.range_scale_sigma is None
        else applied.range_scale * residual.range_scale_sigma
    )
    return RangeCalibration(
        scale,
        offsets,
        sigma,
        estimated_by,
        board_offset_us=applied.board_offset_us,
        board_scale=applied.board_scale,
    )


def distort_ranges(events: Iterable[Event], calibration: RangeCalibration) -> Iterator[Event]:
    """The forward model: ranges as a sensor with this (mis)calibration would report them
    (``scale * range + offset``); for benchmarks and tests built on the simulated world."""
    for event in events:
        if isinstance(event, RangeEvent):
            offset = calibration.range_offsets_m.get(event.beacon_id, 0.0)
            yield replace(event, range_m=max(calibration.range_scale * event.range_m + offset, 0.0))
        else:
            yield event
