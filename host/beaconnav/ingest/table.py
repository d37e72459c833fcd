"""Rows of numbers from a CSV file with a header or from JSON lines, told apart by content.

The external-data readers (``--ranges``, ``--odometry`` increments) accept either form::

    t_s,beacon_id,range_m            {"t_s": 0.25, "beacon_id": 3, "range_m": 4.125}
    0.25,3,4.125

A file whose first non-blank character is ``{`` is JSON lines; anything else is CSV whose first
non-blank line is the header. Reading is strict: the first malformed row ends the read with an
:class:`~beaconnav.errors.InputFileError` naming the file, the line and the field, because a
half-read file would silently give a different trajectory.
"""

from __future__ import annotations

import csv
import json
import math
import os
from collections.abc import Collection, Sequence
from dataclasses import dataclass
from pathlib import Path

from beaconnav.errors import InputFileError

#: Bigger magnitudes are not measurements (and lose integer precision as floats).
MAX_MAGNITUDE = 2.0**53


@dataclass(frozen=True)
class Table:
    path: Path
    #: "csv" or "jsonl"
    form: str
    #: Field names of the header (CSV) or of the first row (JSON lines).
    columns: tuple[str, ...]
    #: (line number, values by field name) per data row, in file order.
    rows: list[tuple[int, dict[str, float]]]


def read_text(path: str | os.PathLike[str], what: str) -> tuple[Path, str]:
    source = Path(path)
    try:
        # utf-8-sig: a spreadsheet's CSV export starts with a byte-order mark, which would
        # otherwise stick to the first column's name.
        return source, source.read_text(encoding="utf-8-sig")
    except FileNotFoundError:
        raise InputFileError(source, f"{what} file does not exist") from None
    except IsADirectoryError:
        raise InputFileError(source, f"{what} file is a directory") from None
    except UnicodeDecodeError:
        raise InputFileError(source, f"{what} file is not UTF-8 text") from None
    except OSError as error:
        raise InputFileError(source, f"cannot read {what} file: {error.strerror}") from None


def _number(path: Path, line: int, name: str, value: object) -> float:
    if isinstance(value, str):
        text = value.strip()
        try:
            number = float(text)
        except ValueError:
            raise InputFileError(path, f"field {name!r} is not a number ({text!r})", line) from None
    elif isinstance(value, int | float) and not isinstance(value, bool):
        number = float(value)
    else:
        raise InputFileError(path, f"field {name!r} is not a number ({value!r})", line)
    if not math.isfinite(number) or abs(number) > MAX_MAGNITUDE:
        raise InputFileError(path, f"field {name!r} is not a finite number ({value!r})", line)
    return number


def read_table(
    path: str | os.PathLike[str],
    what: str,
    required: Sequence[str],
    optional: Collection[str] = (),
) -> Table:
    """Every row of the file as numbers; fields beyond ``required`` + ``optional`` are ignored."""
    source, text = read_text(path, what)
    lines = text.splitlines()
    first = next((i for i, line in enumerate(lines) if line.strip()), None)
    if first is None:
        raise InputFileError(source, f"{what} file is empty")
    wanted = (*required, *(name for name in optional if name not in required))
    rows: list[tuple[int, dict[str, float]]] = []
    if lines[first].lstrip().startswith("{"):
        columns: tuple[str, ...] = ()
        for number, line in enumerate(lines, start=1):
            if not line.strip():
                continue
            try:
                data = json.loads(line)
            except json.JSONDecodeError as error:
                raise InputFileError(source, f"not JSON ({error.msg})", number) from None
            if not isinstance(data, dict):
                raise InputFileError(source, "not a JSON object", number)
            if not columns:
                columns = tuple(str(key) for key in data)
            rows.append((number, _row(source, number, data, required, wanted)))
        return Table(source, "jsonl", columns, rows)
    header = next(csv.reader([lines[first]]))
    columns = tuple(name.strip() for name in header)
    twice = sorted({name for name in columns if columns.count(name) > 1})
    if twice:
        raise InputFileError(
            source, f"CSV header names {', '.join(repr(n) for n in twice)} twice", first + 1
        )
    missing = [name for name in required if name not in columns]
    if missing:
        raise InputFileError(
            source,
            f"CSV header has no {', '.join(repr(m) for m in missing)} "
            f"(it has {', '.join(columns)}; expected {','.join(required)})",
            first + 1,
        )
    for offset, record in enumerate(csv.reader(lines[first + 1 :])):
        number = first + 2 + offset
        if not record or not "".join(record).strip():
            continue
        if len(record) != len(columns):
            raise InputFileError(
                source, f"{len(record)} fields where the header has {len(columns)}", number
            )
        data = {name: value for name, value in zip(columns, record, strict=True) if value.strip()}
        rows.append((number, _row(source, number, data, required, wanted)))
    return Table(source, "csv", columns, rows)


def _row(
    path: Path,
    line: int,
    data: dict[str, object],
    required: Sequence[str],
    wanted: Sequence[str],
) -> dict[str, float]:
    values: dict[str, float] = {}
    for name in wanted:
        if name not in data or data[name] is None:
            if name in required:
                raise InputFileError(path, f"field {name!r} is missing", line)
            continue
        values[name] = _number(path, line, name, data[name])
    return values


def detect_columns(path: str | os.PathLike[str], what: str) -> tuple[str, tuple[str, ...]]:
    """("csv" | "jsonl", field names) from the header or the first JSON object."""
    source, text = read_text(path, what)
    for number, line in enumerate(text.splitlines(), start=1):
        if not line.strip():
            continue
        if line.lstrip().startswith("{"):
            try:
                data = json.loads(line)
            except json.JSONDecodeError as error:
                raise InputFileError(source, f"not JSON ({error.msg})", number) from None
            if not isinstance(data, dict):
                raise InputFileError(source, "not a JSON object", number)
            return "jsonl", tuple(str(key) for key in data)
        return "csv", tuple(name.strip() for name in next(csv.reader([line])))
    raise InputFileError(source, f"{what} file is empty")
