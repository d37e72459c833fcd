"""Draw each board's wiring from its wiring table: hardware/<board>/wiring.csv -> wiring.svg + .md.

    python hardware/draw_wiring.py            # rewrite the drawings and tables
    python hardware/draw_wiring.py --check    # exit 1 if a committed output is out of date

The SVG is written by hand (no plotting library) so the output is byte-for-byte reproducible and
`--check` (run by tests/boards/test_drawings.py) can insist the committed drawing matches the
table. The table itself is checked against the firmware's pins.h by tests/boards/test_pins.py.
"""

from __future__ import annotations

import argparse
import csv
import sys
from dataclasses import dataclass
from pathlib import Path
from xml.sax.saxutils import escape

HARDWARE_DIR = Path(__file__).resolve().parent

BOARDS = {
    "beacon": "Beacon: Arduino Pro Mini 5 V / 16 MHz (ATmega328P)",
    "robot": "Robot board: Seeeduino Mega (ATmega2560, 16 MHz)",
}
COLUMNS = ["signal", "board_pin", "mcu_pin", "module", "module_pin", "note"]

ROW_H = 18
HEADER_H = 24
MARGIN = 20
BOARD_W = 230
MODULE_W = 250
WIRE_PITCH = 7
MODULE_GAP = 14
POWER_COLOURS = {"VCC": "#c0392b", "RAW": "#e67e22", "GND": "#2c3e50"}
SIGNAL_COLOURS = ["#2471a3", "#1e8449", "#8e44ad", "#b9770e", "#117a65", "#5d6d7e"]


class WiringError(Exception):
    """A wiring table that cannot be drawn; reported as one line naming the file."""


@dataclass(frozen=True)
class Wire:
    signal: str
    board_pin: str
    mcu_pin: str
    module: str
    module_pin: str
    note: str


def read_wiring(path: Path) -> list[Wire]:
    try:
        with path.open(newline="", encoding="utf-8") as handle:
            reader = csv.DictReader(handle)
            if reader.fieldnames != COLUMNS:
                raise WiringError(f"{path}: header must be {','.join(COLUMNS)}")
            wires = []
            for line_no, row in enumerate(reader, start=2):
                if any(row.get(name) is None for name in COLUMNS):
                    raise WiringError(f"{path}:{line_no}: expected {len(COLUMNS)} columns")
                wire = Wire(**{name: row[name].strip() for name in COLUMNS})
                if not wire.signal or not wire.board_pin or not wire.module:
                    raise WiringError(
                        f"{path}:{line_no}: signal, board_pin and module are required"
                    )
                wires.append(wire)
    except OSError as error:
        raise WiringError(f"{path}: cannot read: {error.strerror}") from None
    if not wires:
        raise WiringError(f"{path}: no wires")
    return wires


def wire_colour(wire: Wire, modules: list[str]) -> str:
    if wire.signal in POWER_COLOURS:
        return POWER_COLOURS[wire.signal]
    return SIGNAL_COLOURS[modules.index(wire.module) % len(SIGNAL_COLOURS)]


def render_svg(board: str, wires: list[Wire]) -> str:
    board_pins: list[str] = []
    for wire in wires:
        if wire.board_pin not in board_pins:
            board_pins.append(wire.board_pin)
    modules: list[str] = []
    for wire in wires:
        if wire.module not in modules:
            modules.append(wire.module)

    title_h = 40
    board_x = MARGIN
    board_y = title_h + MARGIN
    channel_x = board_x + BOARD_W + 20
    module_x = channel_x + WIRE_PITCH * (len(wires) + 1) + 20
    width = module_x + MODULE_W + MARGIN

    pin_y = {pin: board_y + HEADER_H + ROW_H * i + ROW_H // 2 for i, pin in enumerate(board_pins)}
    board_h = HEADER_H + ROW_H * len(board_pins)

    module_top: dict[str, int] = {}
    wire_y: list[int] = []
    y = board_y
    for module in modules:
        module_top[module] = y
        rows = [w for w in wires if w.module == module]
        y += HEADER_H + ROW_H * len(rows) + MODULE_GAP
    module_rows: dict[str, int] = dict.fromkeys(modules, 0)
    for wire in wires:
        index = module_rows[wire.module]
        module_rows[wire.module] += 1
        wire_y.append(module_top[wire.module] + HEADER_H + ROW_H * index + ROW_H // 2)
    height = max(board_y + board_h, y) + 30

    out = [
        '<?xml version="1.0" encoding="UTF-8"?>',
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" '
        f'viewBox="0 0 {width} {height}" font-family="DejaVu Sans, Arial, sans-serif" '
        'font-size="11">',
        f'<rect x="0" y="0" width="{width}" height="{height}" fill="#ffffff"/>',
        f'<text x="{MARGIN}" y="26" font-size="15" font-weight="bold">'
        f"{escape(BOARDS[board])}</text>",
    ]
    # The board, one row per pin used.
    out.append(
        f'<rect x="{board_x}" y="{board_y}" width="{BOARD_W}" height="{board_h}" '
        'fill="#eaf2f8" stroke="#1b4f72" stroke-width="1.5" rx="4"/>'
    )
    out.append(
        f'<text x="{board_x + 8}" y="{board_y + 16}" font-weight="bold">{escape(board)} board'
        "</text>"
    )
    mcu_of = {w.board_pin: w.mcu_pin for w in wires if w.mcu_pin}
    for pin in board_pins:
        label = pin if pin not in mcu_of else f"{pin}  ({mcu_of[pin]})"
        out.append(
            f'<text x="{board_x + BOARD_W - 8}" y="{pin_y[pin] + 4}" text-anchor="end">'
            f"{escape(label)}</text>"
        )
    # The modules, one row per wire that reaches them.
    for module in modules:
        rows = [w for w in wires if w.module == module]
        top = module_top[module]
        box_h = HEADER_H + ROW_H * len(rows)
        out.append(
            f'<rect x="{module_x}" y="{top}" width="{MODULE_W}" height="{box_h}" '
            'fill="#fdfefe" stroke="#566573" stroke-width="1.2" rx="4"/>'
        )
        out.append(
            f'<text x="{module_x + 8}" y="{top + 16}" font-weight="bold">{escape(module)}</text>'
        )
    for index, wire in enumerate(wires):
        y_module = wire_y[index]
        label = wire.module_pin or wire.signal
        if wire.signal.startswith("BN_PIN_"):
            label = f"{label}  [{wire.signal[len('BN_PIN_') :]}]"
        out.append(f'<text x="{module_x + 8}" y="{y_module + 4}">{escape(label)}</text>')
    # Wires: out of the board, down or up a channel of their own, into the module.
    for index, wire in enumerate(wires):
        x_turn = channel_x + WIRE_PITCH * (index + 1)
        y_board = pin_y[wire.board_pin]
        y_module = wire_y[index]
        colour = wire_colour(wire, modules)
        out.append(
            f'<polyline points="{board_x + BOARD_W},{y_board} {x_turn},{y_board} '
            f'{x_turn},{y_module} {module_x},{y_module}" fill="none" stroke="{colour}" '
            'stroke-width="1.6"/>'
        )
        out.append(f'<circle cx="{board_x + BOARD_W}" cy="{y_board}" r="2.5" fill="{colour}"/>')
        out.append(f'<circle cx="{module_x}" cy="{y_module}" r="2.5" fill="{colour}"/>')
    out.append(
        f'<text x="{MARGIN}" y="{height - 10}" font-size="9" fill="#707b7c">Generated by '
        f"hardware/draw_wiring.py from hardware/{board}/wiring.csv; do not edit.</text>"
    )
    out.append("</svg>")
    return "\n".join(out) + "\n"


def render_markdown(board: str, wires: list[Wire]) -> str:
    def cell(text: str) -> str:
        return text.replace("|", "\\|") or " "

    lines = [
        f"# {BOARDS[board]}: wiring",
        "",
        "Generated by `hardware/draw_wiring.py` from `wiring.csv`; do not edit. The firmware's",
        f"pin map is `hardware/{board}/pins.h` (checked against this table by",
        "`tests/boards/test_pins.py`). Drawing: [wiring.svg](wiring.svg).",
        "",
        "| signal (pins.h) | board pin | MCU pin | module | module pin | note |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for wire in wires:
        row = [
            wire.signal,
            wire.board_pin,
            wire.mcu_pin,
            wire.module,
            wire.module_pin,
            wire.note,
        ]
        lines.append("| " + " | ".join(cell(value) for value in row) + " |")
    return "\n".join(lines) + "\n"


def outputs(board: str) -> dict[Path, str]:
    wires = read_wiring(HARDWARE_DIR / board / "wiring.csv")
    return {
        HARDWARE_DIR / board / "wiring.svg": render_svg(board, wires),
        HARDWARE_DIR / board / "wiring.md": render_markdown(board, wires),
    }


def write_atomic(path: Path, text: str) -> None:
    temporary = path.with_name(path.name + ".tmp")
    temporary.write_text(text, encoding="utf-8")
    temporary.replace(path)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="fail if an output is out of date")
    args = parser.parse_args(argv)
    try:
        rendered = {path: text for board in BOARDS for path, text in outputs(board).items()}
    except WiringError as error:
        sys.stderr.write(f"draw_wiring.py: error: {error}\n")
        return 1
    stale = []
    for path, text in rendered.items():
        current = path.read_text(encoding="utf-8") if path.exists() else None
        if current == text:
            continue
        if args.check:
            stale.append(path.relative_to(HARDWARE_DIR.parent))
        else:
            write_atomic(path, text)
            sys.stdout.write(f"wrote {path.relative_to(HARDWARE_DIR.parent)}\n")
    if stale:
        names = ", ".join(str(path) for path in stale)
        sys.stderr.write(
            f"draw_wiring.py: error: out of date: {names} (run python hardware/draw_wiring.py)\n"
        )
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
