"""hardware/bom.csv: well-formed, and every module the wiring tables connect is on it."""

from __future__ import annotations

import csv

import pytest

from tests.boards.scripts import REPO_ROOT

BOM = REPO_ROOT / "hardware" / "bom.csv"
COLUMNS = ["board", "part", "quantity", "example_supplier", "example_supplier_part_number", "note"]
# Wiring-table "modules" that are not separate purchases: parts of the board itself, or
# passives and supplies the BOM lists under their own part names.
NOT_A_BOM_PART = {
    "beacon": {"FTDI header", "supply divider", "status LED", "battery"},
    "robot": {"on-board LED", "USB-UART (on board)", "A0 pull-down 100k"},
}


def bom_rows() -> list[dict[str, str]]:
    with BOM.open(newline="") as handle:
        reader = csv.DictReader(handle)
        assert reader.fieldnames == COLUMNS
        return list(reader)


def test_that_every_row_names_a_board_a_part_and_a_positive_quantity() -> None:
    rows = bom_rows()
    assert rows
    for row in rows:
        assert row["board"] in NOT_A_BOM_PART, row
        assert row["part"].strip(), row
        assert row["quantity"].isdigit() and int(row["quantity"]) > 0, row
        assert row["example_supplier"].strip(), row


@pytest.mark.parametrize("board", sorted(NOT_A_BOM_PART))
def test_that_every_wired_module_is_in_the_bom_of_its_board(board: str) -> None:
    with (REPO_ROOT / "hardware" / board / "wiring.csv").open(newline="") as handle:
        modules = {row["module"] for row in csv.DictReader(handle)}
    parts = [row["part"].lower() for row in bom_rows() if row["board"] == board]
    for module in sorted(modules - NOT_A_BOM_PART[board]):
        assert any(module.lower() in part for part in parts), f"{board}: {module} not in bom.csv"


def test_that_the_main_board_of_each_kind_is_listed_once() -> None:
    rows = bom_rows()
    assert sum("Pro Mini" in r["part"] for r in rows if r["board"] == "beacon") == 1
    assert sum("ATmega2560" in r["part"] for r in rows if r["board"] == "robot") == 1


def test_that_the_isp_programmer_the_optiboot_burn_needs_is_listed() -> None:
    # The beacon cannot recover from a watchdog reset with its stock bootloader
    # (docs/firmware.md); burning Optiboot needs an ISP programmer.
    assert any("ISP programmer" in row["part"] for row in bom_rows() if row["board"] == "beacon")
