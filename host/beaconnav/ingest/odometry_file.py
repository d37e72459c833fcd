"""Odometry from a JSON-lines file, for robots whose base reports poses elsewhere.

Each line is a cumulative pose ``{"t": s, "x": m, "y": m, "theta": rad}`` in the odometry
frame, ``t`` in the same time base as the range source's ``t_s`` (seconds since the session's
first frame). Consecutive poses become :class:`OdometryEvent` increments in the robot frame
at the previous pose, the form ODOMETRY frames carry. Blank lines are skipped; a line that is
not JSON, lacks a field, holds NaN/inf or goes back in time is counted and reported with its
line number, and the next good pose continues from the last good one.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

from beaconnav.errors import InputFileError
from beaconnav.geometry import wrap_angle
from beaconnav.ingest.events import Event, OdometryEvent
from beaconnav.limits import is_bounded_number, loads_json

FIELDS = ("t", "x", "y", "theta")


@dataclass
class OdometryFile:
    path: Path
    events: list[OdometryEvent] = field(default_factory=list)
    #: (line number, problem) for every rejected line, in file order.
    problems: list[tuple[int, str]] = field(default_factory=list)

    def summary(self, limit: int = 5) -> str:
        text = f"{self.path}: {len(self.events)} odometry increments"
        if not self.problems:
            return text
        shown = "; ".join(f"line {line}: {problem}" for line, problem in self.problems[:limit])
        more = len(self.problems) - limit
        return (
            f"{text}, {len(self.problems)} bad lines skipped ({shown}"
            + (f"; and {more} more" if more > 0 else "")
            + ")"
        )


def _pose(line: str) -> tuple[float, float, float, float] | str:
    try:
        data = loads_json(line)
    except ValueError as error:
        return f"not JSON ({getattr(error, 'msg', error)})"
    if not isinstance(data, dict):
        return "not a JSON object"
    values: list[float] = []
    for name in FIELDS:
        if name not in data:
            return f"field {name!r} is missing"
        value = data[name]
        if isinstance(value, bool) or not isinstance(value, int | float):
            return f"field {name!r} is not a number ({value!r})"
        if isinstance(value, float) and not math.isfinite(value):
            return f"field {name!r} is {value} (not a finite number)"
        if not is_bounded_number(value):
            return f"field {name!r} is outside the accepted range +-2^53"
        values.append(float(value))
    return values[0], values[1], values[2], values[3]


def increments_from_poses(
    previous: tuple[float, float, float], current: tuple[float, float, float]
) -> tuple[float, float, float]:
    """(dx_m, dy_m, dtheta_rad) of ``current`` seen from the robot frame at ``previous``."""
    x0, y0, theta0 = previous
    x1, y1, theta1 = current
    cos0, sin0 = math.cos(theta0), math.sin(theta0)
    dx_world, dy_world = x1 - x0, y1 - y0
    return (
        cos0 * dx_world + sin0 * dy_world,
        -sin0 * dx_world + cos0 * dy_world,
        float(wrap_angle(theta1 - theta0)),
    )


def read_odometry_jsonl(path: str | os.PathLike[str]) -> OdometryFile:
    """Parse the file; InputFileError only when it cannot be read at all."""
    source = Path(path)
    try:
        text = source.read_text(encoding="utf-8-sig")
    except FileNotFoundError:
        raise InputFileError(source, "odometry file does not exist") from None
    except (OSError, UnicodeDecodeError) as error:
        raise InputFileError(source, f"cannot read odometry file: {error}") from None
    result = OdometryFile(source)
    last: tuple[float, float, float, float] | None = None
    for number, line in enumerate(text.splitlines(), start=1):
        if not line.strip():
            continue
        pose = _pose(line)
        if isinstance(pose, str):
            result.problems.append((number, pose))
            continue
        if last is not None and pose[0] < last[0]:
            result.problems.append((number, f"time goes back from {last[0]} s to {pose[0]} s"))
            continue
        if last is not None:
            dx_m, dy_m, dtheta_rad = increments_from_poses(last[1:], pose[1:])
            result.events.append(OdometryEvent(pose[0], dx_m, dy_m, dtheta_rad))
        last = pose
    return result


def merge_odometry(events: Iterable[Event], odometry: Iterable[OdometryEvent]) -> Iterator[Event]:
    """Interleave file odometry into a source's events by robot time.

    Every odometry increment up to a source event's ``t_s`` comes before it; events without a
    robot time (STATUS, LOG) pass straight through; increments after the last event follow at
    the end.
    """
    pending = iter(odometry)
    upcoming = next(pending, None)
    for event in events:
        if event.t_s is not None:
            while upcoming is not None and upcoming.t_s <= event.t_s:
                yield upcoming
                upcoming = next(pending, None)
        yield event
    while upcoming is not None:
        yield upcoming
        upcoming = next(pending, None)
