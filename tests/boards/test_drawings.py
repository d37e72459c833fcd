"""The committed wiring drawings and tables are what hardware/draw_wiring.py makes from the CSVs."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from tests.boards.scripts import REPO_ROOT, load_script

draw_wiring = load_script("hardware/draw_wiring.py")


def test_that_the_committed_drawings_match_the_wiring_tables() -> None:
    result = subprocess.run(
        [sys.executable, "hardware/draw_wiring.py", "--check"],
        cwd=REPO_ROOT,
        capture_output=True,
        text=True,
    )
    assert result.returncode == 0, result.stderr


@pytest.mark.parametrize("board", sorted(draw_wiring.BOARDS))
def test_that_every_wire_and_module_appears_in_the_drawing(board: str) -> None:
    wires = draw_wiring.read_wiring(REPO_ROOT / "hardware" / board / "wiring.csv")
    svg = draw_wiring.render_svg(board, wires)
    assert svg.count("<polyline ") == len(wires)
    for wire in wires:
        assert draw_wiring.escape(wire.module) in svg


def test_that_a_changed_table_changes_the_drawing() -> None:
    wires = draw_wiring.read_wiring(REPO_ROOT / "hardware" / "beacon" / "wiring.csv")
    moved = [wires[0].__class__(**{**wires[0].__dict__, "board_pin": "D6"}), *wires[1:]]
    assert draw_wiring.render_svg("beacon", moved) != draw_wiring.render_svg("beacon", wires)


def test_that_a_table_with_a_wrong_header_is_one_error_naming_the_file(tmp_path: Path) -> None:
    bad = tmp_path / "wiring.csv"
    bad.write_text("pin,where\nD7,CE\n")
    with pytest.raises(draw_wiring.WiringError, match=r"wiring\.csv: header must be"):
        draw_wiring.read_wiring(bad)


def test_that_a_row_without_its_module_is_an_error_with_its_line(tmp_path: Path) -> None:
    bad = tmp_path / "wiring.csv"
    bad.write_text(",".join(draw_wiring.COLUMNS) + "\nBN_PIN_X,D7,PD7,,CE,\n")
    with pytest.raises(draw_wiring.WiringError, match=r"wiring\.csv:2: "):
        draw_wiring.read_wiring(bad)
