"""The bill of materials for one deployment, from ``hardware/bom.csv``.

``bom.csv`` lists the parts of one beacon and of one robot board. A deployment of N beacons
needs every beacon row N times and every robot row once, except parts marked
``(shared tool)`` in their name (the FTDI adapter that flashes every beacon): those once.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

from beaconnav.errors import InputFileError

SHARED_MARK = "(shared tool)"
COLUMNS = ("board", "part", "quantity", "example_supplier", "example_supplier_part_number", "note")


@dataclass(frozen=True)
class BomLine:
    board: str
    part: str
    quantity: int
    supplier: str
    supplier_part: str
    note: str


def default_bom_path() -> Path:
    """``hardware/bom.csv`` of the source tree this package runs from (an editable install)."""
    return Path(__file__).resolve().parents[3] / "hardware" / "bom.csv"


def deployment_bom(bom_csv: Path, beacon_count: int) -> list[BomLine]:
    try:
        with bom_csv.open(newline="", encoding="utf-8") as handle:
            reader = csv.DictReader(handle)
            if tuple(reader.fieldnames or ()) != COLUMNS:
                raise InputFileError(bom_csv, f"header must be {','.join(COLUMNS)}")
            rows = list(reader)
    except OSError as error:
        raise InputFileError(bom_csv, f"cannot read: {error.strerror or error}") from None
    lines = []
    for number, row in enumerate(rows, start=2):
        board = row["board"]
        try:
            each = int(row["quantity"])
        except ValueError:
            raise InputFileError(
                bom_csv, f"quantity {row['quantity']!r} is not a number", number
            ) from None
        if board == "beacon":
            quantity = each if SHARED_MARK in row["part"] else each * beacon_count
        elif board == "robot":
            quantity = each
        else:
            raise InputFileError(bom_csv, f"board {board!r} is neither beacon nor robot", number)
        lines.append(
            BomLine(
                board=board,
                part=row["part"].replace(SHARED_MARK, "").strip(),
                quantity=quantity,
                supplier=row["example_supplier"],
                supplier_part=row["example_supplier_part_number"],
                note=row["note"],
            )
        )
    return lines
