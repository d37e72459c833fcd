"""Ranges and odometry recorded by something other than a beaconnav board.

``--ranges FILE``: one range per row, CSV with a header or JSON lines (see
:mod:`beaconnav.ingest.table`)::

    t_s,beacon_id,range_m[,sigma_m]

``t_s`` is any clock (seconds; poses come out in the same clock), ``beacon_id`` any
non-negative integer the deployment names (radio ids 1..254 only matter where an id reaches
a radio: flashing, configuring, the sheet), ``range_m`` the measured range and the optional
``sigma_m`` that range's own noise (it overrides the configured model). Rows may come in any
order: they are sorted by time (stable, so rows with equal times keep their order) and the
number of rows that were out of order is reported.

``--odometry FILE`` in CSV or JSON lines, its form detected from the header:

* ``t_s,x_m,y_m,theta_rad``: cumulative poses in the odometry frame;
* ``t_s,distance_m,dtheta_rad``: increments of a differential-drive robot (distance driven
  along the arc and the heading change since the previous row);
* ``t_s,dx_m,dy_m,dtheta_rad``: increments in the robot frame at the previous row's pose.

The older JSON-lines form ``{"t", "x", "y", "theta"}`` is read by
:func:`beaconnav.ingest.odometry_file.read_odometry_jsonl`; :func:`read_odometry` dispatches,
and is as strict in that form as in the others: its first bad line is an error. Times are in
the same clock as the ranges. A CSV may start with a byte-order mark (a spreadsheet's export);
a header that names a column twice is an error.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from pathlib import Path

from beaconnav.errors import InputFileError
from beaconnav.ingest.events import OdometryEvent, RangeEvent
from beaconnav.ingest.odometry_file import increments_from_poses, read_odometry_jsonl
from beaconnav.ingest.table import detect_columns, read_table

RANGE_FIELDS = ("t_s", "beacon_id", "range_m")

ODOMETRY_FORMS: dict[str, tuple[str, ...]] = {
    "cumulative": ("t_s", "x_m", "y_m", "theta_rad"),
    "robot_frame": ("t_s", "dx_m", "dy_m", "dtheta_rad"),
    "differential": ("t_s", "distance_m", "dtheta_rad"),
}


@dataclass
class ExternalRanges:
    path: Path
    events: list[RangeEvent] = field(default_factory=list)
    #: Rows whose time was earlier than the row before them (before sorting).
    out_of_order: int = 0

    def summary(self) -> str:
        note = (
            f"; {self.out_of_order} rows out of time order, sorted by t_s"
            if self.out_of_order
            else ""
        )
        return f"{self.path}: {len(self.events)} ranges{note}"


def read_ranges(path: str | os.PathLike[str]) -> ExternalRanges:
    """Every row as a :class:`RangeEvent`, sorted by time; malformed rows raise."""
    table = read_table(path, "ranges", RANGE_FIELDS, optional=("sigma_m",))
    events: list[RangeEvent] = []
    out_of_order = 0
    previous_t = -math.inf
    for line, row in table.rows:
        beacon = row["beacon_id"]
        if beacon < 0 or beacon != int(beacon):
            raise InputFileError(
                table.path, f"field 'beacon_id' is not a non-negative integer ({beacon:g})", line
            )
        if row["range_m"] < 0.0:
            raise InputFileError(
                table.path, f"field 'range_m' is negative ({row['range_m']:g})", line
            )
        sigma = row.get("sigma_m")
        if sigma is not None and not sigma > 0.0:
            raise InputFileError(table.path, f"field 'sigma_m' must be > 0 ({sigma:g})", line)
        if row["t_s"] < previous_t:
            out_of_order += 1
        previous_t = row["t_s"]
        events.append(
            RangeEvent(
                t_s=row["t_s"],
                beacon_id=int(beacon),
                # A file range has no radio sequence number or ultrasound fields.
                seq=0,
                range_m=row["range_m"],
                tof_us=math.nan,
                temperature_cC=0,
                flags=0,
                sigma_m=sigma,
            )
        )
    events.sort(key=lambda event: event.t_s)
    return ExternalRanges(table.path, events, out_of_order)


def arc_increment(distance_m: float, dtheta_rad: float) -> tuple[float, float, float]:
    """Robot-frame ``(dx_m, dy_m, dtheta_rad)`` of driving ``distance_m`` along a circular arc
    that turns by ``dtheta_rad``: the chord, pointing half-way through the turn."""
    half = 0.5 * dtheta_rad
    chord = distance_m * (math.sin(half) / half if abs(half) > 1e-9 else 1.0 - half * half / 6.0)
    return chord * math.cos(half), chord * math.sin(half), dtheta_rad


def odometry_form(path: str | os.PathLike[str]) -> str:
    """ "legacy_jsonl" or one of :data:`ODOMETRY_FORMS`, from the header / first object."""
    _form, columns = detect_columns(path, "odometry")
    present = set(columns)
    for name, fields in ODOMETRY_FORMS.items():
        if set(fields) <= present:
            return name
    if {"t", "x", "y", "theta"} <= present:
        return "legacy_jsonl"
    forms = "; ".join(",".join(fields) for fields in ODOMETRY_FORMS.values())
    raise InputFileError(
        path,
        f"odometry columns {', '.join(columns)} match no known form ({forms}; "
        'or JSON lines {"t", "x", "y", "theta"})',
    )


@dataclass
class ExternalOdometry:
    path: Path
    form: str
    events: list[OdometryEvent] = field(default_factory=list)

    def summary(self) -> str:
        return f"{self.path}: {len(self.events)} odometry steps ({self.form})"


def read_odometry(path: str | os.PathLike[str]) -> ExternalOdometry:
    """Odometry increments from any of the supported forms (see the module docstring)."""
    form = odometry_form(path)
    if form == "legacy_jsonl":
        legacy = read_odometry_jsonl(path)
        if legacy.problems:
            # As strict as every other form: a skipped pose would silently join the poses
            # on either side of it into one step.
            line, problem = legacy.problems[0]
            raise InputFileError(legacy.path, problem, line)
        return ExternalOdometry(legacy.path, form, legacy.events)
    fields = ODOMETRY_FORMS[form]
    table = read_table(path, "odometry", fields)
    events: list[OdometryEvent] = []
    last_t = -math.inf
    last_pose: tuple[float, float, float] | None = None
    for line, row in table.rows:
        t_s = row["t_s"]
        if t_s < last_t:
            # Increments only make sense in order; a cumulative log out of order is broken.
            raise InputFileError(
                table.path, f"field 't_s' goes back in time ({last_t:g} s to {t_s:g} s)", line
            )
        last_t = t_s
        if form == "cumulative":
            pose = (row["x_m"], row["y_m"], row["theta_rad"])
            if last_pose is not None:
                events.append(OdometryEvent(t_s, *increments_from_poses(last_pose, pose)))
            last_pose = pose
        elif form == "robot_frame":
            events.append(OdometryEvent(t_s, row["dx_m"], row["dy_m"], row["dtheta_rad"]))
        else:
            events.append(OdometryEvent(t_s, *arc_increment(row["distance_m"], row["dtheta_rad"])))
    return ExternalOdometry(table.path, form, events)
