"""Sheet -> ``sheet.html`` (one self-contained page), ``sheet.pdf`` (WeasyPrint) and CSV.

The HTML has no external resource of any kind: styles are inline, the plan is inline SVG,
fonts are the reader's own (DejaVu Sans first). The PDF is the same template with print
styles: the plan on landscape pages at a stated scale (1:100 when the floor fits one page,
else an overview at the largest standard scale that fits, then 1:100 tiles with overlap),
followed by the tables.
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from beaconnav import __version__
from beaconnav.deployment import CoverageClass
from beaconnav.placement.render import CLASS_STYLE
from beaconnav.sheet.analysis import MIN_LISTED_BLIND_M, BeaconLoss, RouteAnalysis
from beaconnav.sheet.model import Sheet, fmt_bound, fmt_m, fmt_percent
from beaconnav.sheet.svg import HEAT_COLOURS, STRIP_FACTOR, Window, plan_svg

CLASS_LABELS = tuple(CLASS_STYLE[c][1] for c in CoverageClass)
CLASS_COLOURS = tuple(CLASS_STYLE[c][0] for c in CoverageClass)

#: Printable area of a landscape page (mm): paper minus the margins of print.css, minus room
#: for the page's heading and the caption line.
PAPERS: dict[str, tuple[str, float, float]] = {
    "a4": ("A4 landscape", 297.0 - 20.0, 210.0 - 22.0 - 16.0),
    "letter": ("letter landscape", 279.4 - 20.0, 215.9 - 22.0 - 16.0),
}
#: Scale of the tiles (1:TILE_SCALE): 1 cm on paper is 1 m on the floor.
TILE_SCALE = 100
STANDARD_SCALES = (50, 100, 200, 250, 500, 1000, 2000)
#: Tiles overlap by this much (m) so that nothing near a cut is lost.
TILE_OVERLAP_M = 1.0
#: Text height on printed plans (mm on paper), whatever the scale.
PRINT_MARK_MM = 3.0
MAX_BLIND_ROWS = 12


@dataclass(frozen=True)
class MapPage:
    title: str
    svg: str


def _relative(path: Path | None, out_dir: Path | None) -> str | None:
    if path is None:
        return None
    for base in (out_dir, Path.cwd()):
        if base is None:
            continue
        try:
            return str(path.resolve().relative_to(base.resolve()))
        except ValueError:
            continue
    return str(path)


def _tape_cell(row: Any, index: int) -> str:
    from html import escape

    if row.tapes is None:
        return "–"
    tape = row.tapes.tapes[index]
    cx, cy = tape.corner_xy
    angle = f"<br><span class='small'>lines at {row.tapes.angle_deg:.0f}°</span>" if index else ""
    return (
        f"<span class='tape-m'>{tape.distance_m:.2f} m</span><br>"
        f"<span class='small'>from corner ({escape(fmt_m(cx))}, {escape(fmt_m(cy))})</span>{angle}"
    )


def radio_address(sheet: Sheet, beacon_id: int) -> str:
    """The id a PING carries, on the site's pipe address (one address for the whole site)."""
    return f"0x{beacon_id:02X}"


def configure_command(beacon_id: int) -> str:
    """The serial alternative to reflashing: a BEACON_CONFIG over the beacon's FTDI port.

    The trim stays 0 (the factory value): a beacon's latency trim is measured on the bench
    after mounting, not planned, so the sheet never guesses one."""
    return (
        "beaconnav configure --port /dev/ttyUSB0 BEACON_CONFIG "
        f"beacon_id={beacon_id} latency_trim_us=0"
    )


def _model_text(sheet: Sheet) -> str:
    model = sheet.deployment.model
    if model.coverage == "triangle":
        return (
            f"triangle beam, ±{model.half_angle_deg:g}° about the axis, "
            f"{model.max_range_m:g} m sides"
        )
    return f"disc, {model.max_range_m:g} m"


def _loss_text(route: RouteAnalysis, worst: BeaconLoss) -> str:
    if route.objective == "paper":
        share = (
            f" ({100.0 * worst.utility_loss / route.utility:.1f} %)" if route.utility > 0 else ""
        )
        return (
            f"beacon {worst.beacon_id}: utility −{worst.utility_loss:.3f}{share}, heard "
            f"{fmt_percent(worst.heard_fraction)}, "
            f"well-seen {fmt_percent(worst.well_seen_fraction)}"
        )
    return (
        f"beacon {worst.beacon_id}: predicted worst error {fmt_bound(worst.worst_error_m)} "
        f"(now {fmt_bound(route.predicted.worst_m)}), longest blind stretch "
        f"{worst.longest_blind_m:.1f} m (now {route.predicted.longest_blind_m:.1f} m), heard "
        f"{fmt_percent(worst.heard_fraction)}"
    )


def _totals(sheet: Sheet) -> list[tuple[str, str]]:
    totals: list[tuple[str, str]] = []
    score = sheet.deployment.score or {}
    route = sheet.route
    if route is not None:
        totals.append(
            (
                "objective (route)",
                f"predicted worst position error {fmt_bound(route.predicted.worst_m)} "
                f"(weighted by the route's weights), mean {fmt_bound(route.predicted.mean_m)}, "
                f"longest stretch without a range {route.predicted.longest_blind_m:.1f} m",
            )
        )
        totals.append(
            (
                "objective (paper)",
                f"utility {route.utility:.3f} (∫ w·u ds along {route.length_m:.1f} m)",
            )
        )
    if score.get("algorithm"):
        planned = f"{score['algorithm']}, objective {score.get('objective', 'paper')}"
        if score.get("upper_bound") is not None:
            planned += f", upper bound {float(score['upper_bound']):.3f}"
        if score.get("gap") is not None:
            planned += f", gap {100.0 * float(score['gap']):.2f} %"
        max_blind = (score.get("route") or {}).get("max_blind_m")
        if max_blind is not None:
            planned += f", no blind stretch over {float(max_blind):g} m"
        totals.append(("planned with", planned))
    if route is not None:
        totals.append(("route heard (≥ 1 beacon)", fmt_percent(route.heard_fraction)))
        totals.append(("route well-seen", fmt_percent(route.well_seen_fraction)))
        totals.append(
            (
                "route by class",
                ", ".join(
                    f"{label} {fmt_percent(route.fractions[name])}"
                    for label, name in zip(
                        CLASS_LABELS, ("0", "1", "2", "well_heard", "well_seen"), strict=True
                    )
                ),
            )
        )
        worst = route.worst_loss
        if worst is not None:
            totals.append(("worst single-beacon loss", _loss_text(route, worst)))
        percentiles = route.accuracy_percentiles_m()
        if percentiles is not None:
            totals.append(
                (
                    "predicted accuracy",
                    f"median {fmt_bound(percentiles[0])}, 95 % {fmt_bound(percentiles[1])} "
                    "(RMS position error predicted along the route: the placement's "
                    "route model, odometry between range fixes)",
                )
            )
        longest = route.blind[0].length_m if route.blind else 0.0
        totals.append(("longest blind stretch", f"{longest:.1f} m"))
    totals.append(
        (
            "flip-risk zones",
            f"{sheet.flip_risk_area_m2:.1f} m² of floor (3+ beacons heard, a mirror fix "
            "within 3 σ of range noise; placement.layers)",
        )
    )
    heat = sheet.heat
    if heat is not None:
        totals.append(
            (
                "route heat map",
                f"{heat.trips} trips; the busiest cell has {100 * heat.probability.max():.1f} % "
                f"of the visits; {100 * sheet.heat_at_flip_risk:.1f} % of the visits fall in "
                "flip-risk zones",
            )
        )
    return totals


def context(sheet: Sheet, out_dir: Path | None, pdf: bool, paper: str = "a4") -> dict[str, Any]:
    rows = []
    for row in sheet.rows:
        beacon = row.beacon
        rows.append(
            {
                "id": row.id,
                "address": radio_address(sheet, row.id),
                "x": fmt_m(beacon.x),
                "y": fmt_m(beacon.y),
                "theta": f"{row.theta_deg:.1f}",
                "words": row.words,
                "mounting": f"on {'an' if row.mounting.kind[0] in 'aeiou' else 'a'} "
                f"{row.mounting.kind}",
                "height": "–" if beacon.height_m is None else f"{beacon.height_m:.2f} m",
                "tapes": [_tape_cell(row, 0), _tape_cell(row, 1)],
                "warnings": row.warnings,
                "notes": row.notes,
                "flash_pio": row.flash_pio,
                "flash_configure": configure_command(row.id),
            }
        )
    route = sheet.route
    losses = []
    blind = []
    blind_more = None
    if route is not None:
        worst = route.worst_loss
        for loss in route.losses:
            losses.append(
                {
                    "id": loss.beacon_id,
                    "utility": f"{loss.utility:.3f}",
                    "loss": f"{loss.utility_loss:.3f}",
                    "heard": fmt_percent(loss.heard_fraction),
                    "well_seen": fmt_percent(loss.well_seen_fraction),
                    "worst_error": fmt_bound(loss.worst_error_m),
                    "blind": f"{loss.longest_blind_m:.1f} m",
                    "worst": worst is not None and loss.beacon_id == worst.beacon_id,
                }
            )
        listed = [b for b in route.blind if b.length_m >= MIN_LISTED_BLIND_M]
        for stretch in listed[:MAX_BLIND_ROWS]:
            blind.append(
                {
                    "start": f"({fmt_m(stretch.start_xy[0])}, {fmt_m(stretch.start_xy[1])})",
                    "end": f"({fmt_m(stretch.end_xy[0])}, {fmt_m(stretch.end_xy[1])})",
                    "length": f"{stretch.length_m:.1f} m",
                }
            )
        hidden = len(route.blind) - len(blind)
        if hidden > 0:
            blind_more = (
                f"and {hidden} shorter stretches (under {MIN_LISTED_BLIND_M:g} m or beyond "
                f"the first {MAX_BLIND_ROWS})"
            )
    return {
        "version": __version__,
        "sheet": sheet,
        "pdf": pdf,
        "page_size": PAPERS[paper][0],
        "files": {
            "deployment": _relative(sheet.deployment_file, out_dir),
            "map": _relative(sheet.map_file, out_dir),
            "path": _relative(sheet.path_file, out_dir),
            "bom": _relative(sheet.bom_file, out_dir),
            "heatmap": _relative(sheet.heatmap_file, out_dir),
        },
        "heat_colours": HEAT_COLOURS,
        "map_pages": map_pages(sheet, paper) if pdf else [screen_map(sheet)],
        "class_legend": list(zip(CLASS_COLOURS, CLASS_LABELS, strict=True)),
        "rows": rows,
        "flash_note": (
            "Once per beacon, before the first upload: burn the Optiboot bootloader with an ISP "
            "programmer (pio run -e beacon_isp -t bootloader; docs/firmware.md). BEACON_ID only "
            "seeds an empty EEPROM (firmware/build_flags.py): a beacon that was given an id over "
            "serial keeps it when reflashed. The robot board and every beacon need the same "
            "radio channel and address. Label each beacon with its id."
        ),
        "model_text": _model_text(sheet),
        "totals": _totals(sheet),
        "losses": losses,
        "blind": blind,
        "blind_more": blind_more,
        "bom": sheet.bom,
    }


def screen_map(sheet: Sheet) -> MapPage:
    x0, y0, x1, y1 = sheet.plan.bounds
    window = Window(x0, y0, x1, y1)
    step = 1.0 if max(window.width_m, window.height_m) <= 30 else 5.0
    return MapPage(
        title="Floor plan",
        svg=plan_svg(sheet, window, grid_step_m=step, scale_text=f"grid {step:g} m"),
    )


def _print_mark_m(scale: int) -> float:
    return PRINT_MARK_MM * scale / 1000.0


def _scale_fits(window: Window, scale: int, area_mm: tuple[float, float]) -> bool:
    height_m = window.height_m + STRIP_FACTOR * _print_mark_m(scale)
    return window.width_m * 1000.0 / scale <= area_mm[0] and height_m * 1000.0 / scale <= area_mm[1]


def _printed(sheet: Sheet, window: Window, scale: int, title: str, element_id: str) -> MapPage:
    size = _print_mark_m(scale)
    width_mm = window.width_m * 1000.0 / scale
    height_mm = (window.height_m + STRIP_FACTOR * size) * 1000.0 / scale
    step = 1.0 if scale <= 100 else 5.0
    return MapPage(
        title=title,
        svg=plan_svg(
            sheet,
            window,
            grid_step_m=step,
            width=f"{width_mm:.2f}mm",
            height=f"{height_mm:.2f}mm",
            scale_text=f"1:{scale} when printed at 100 % · grid {step:g} m",
            element_id=element_id,
            mark_m=size,
        ),
    )


def map_pages(sheet: Sheet, paper: str) -> list[MapPage]:
    _, area_w, area_h = PAPERS[paper]
    area = (area_w, area_h)
    x0, y0, x1, y1 = sheet.plan.bounds
    whole = Window(x0, y0, x1, y1)
    if _scale_fits(whole, TILE_SCALE, area):
        return [_printed(sheet, whole, TILE_SCALE, f"Floor plan, 1:{TILE_SCALE}", "plan")]
    overview_scale = next(
        (s for s in STANDARD_SCALES if _scale_fits(whole, s, area)), STANDARD_SCALES[-1]
    )
    pages = [
        _printed(sheet, whole, overview_scale, f"Floor plan overview, 1:{overview_scale}", "plan")
    ]
    # Tiles: the largest window that fits at 1:100 with its strip, stepped with overlap.
    tile_w = area_w * TILE_SCALE / 1000.0
    tile_h = area_h * TILE_SCALE / 1000.0 - STRIP_FACTOR * _print_mark_m(TILE_SCALE)
    columns = max(1, math.ceil((whole.width_m - TILE_OVERLAP_M) / (tile_w - TILE_OVERLAP_M)))
    rows = max(1, math.ceil((whole.height_m - TILE_OVERLAP_M) / (tile_h - TILE_OVERLAP_M)))
    step_x = (whole.width_m - tile_w) / (columns - 1) if columns > 1 else 0.0
    step_y = (whole.height_m - tile_h) / (rows - 1) if rows > 1 else 0.0
    count = columns * rows
    number = 0
    for row in range(rows - 1, -1, -1):  # north (top) row first, as the plan reads
        for column in range(columns):
            number += 1
            tx0 = x0 + column * step_x
            ty0 = y0 + row * step_y
            window = Window(tx0, ty0, min(tx0 + tile_w, x1), min(ty0 + tile_h, y1))
            label = f"{chr(ord('A') + rows - 1 - row)}{column + 1}"
            title = (
                f"Tile {label} ({number} of {count}), 1:{TILE_SCALE}: "
                f"x {window.x0:.1f}–{window.x1:.1f} m, y {window.y0:.1f}–{window.y1:.1f} m"
            )
            pages.append(_printed(sheet, window, TILE_SCALE, title, f"tile-{label}"))
    return pages


def _environment() -> Any:
    import jinja2

    return jinja2.Environment(
        loader=jinja2.PackageLoader("beaconnav.sheet", "templates"),
        autoescape=jinja2.select_autoescape(["html", "j2"], default_for_string=True),
        undefined=jinja2.StrictUndefined,
        keep_trailing_newline=True,
    )


def render_html(sheet: Sheet, out_dir: Path | None = None) -> str:
    template = _environment().get_template("sheet.html.j2")
    text: str = template.render(**context(sheet, out_dir, pdf=False))
    return text


def render_pdf(sheet: Sheet, out_dir: Path | None = None, paper: str = "a4") -> bytes:
    import logging

    from PIL import ImageFile

    # Importing WeasyPrint sets Pillow's process-wide LOAD_TRUNCATED_IMAGES, which would let a
    # truncated map image load silently in the same process (the demo reads maps after this):
    # put it back as it was.
    truncated_before = ImageFile.LOAD_TRUNCATED_IMAGES
    try:
        import weasyprint

        # WeasyPrint logs every unsupported CSS property at WARNING; the sheet's CSS is ours.
        logging.getLogger("weasyprint").setLevel(logging.ERROR)
        logging.getLogger("fontTools").setLevel(logging.ERROR)
        template = _environment().get_template("sheet.html.j2")
        html = template.render(**context(sheet, out_dir, pdf=True, paper=paper))
        data: bytes = weasyprint.HTML(string=html, base_url=None).write_pdf()
    finally:
        ImageFile.LOAD_TRUNCATED_IMAGES = truncated_before
    return data


CSV_COLUMNS = (
    "id",
    "radio_address",
    "x_m",
    "y_m",
    "theta_deg",
    "orientation",
    "height_m",
    "tape1_corner_x_m",
    "tape1_corner_y_m",
    "tape1_m",
    "tape2_corner_x_m",
    "tape2_corner_y_m",
    "tape2_m",
    "tape_angle_deg",
    "flash_command",
    "warnings",
)


def render_csv(sheet: Sheet) -> str:
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(CSV_COLUMNS)
    for row in sheet.rows:
        beacon = row.beacon
        tapes: list[str] = []
        if row.tapes is None:
            tapes = [""] * 7
        else:
            for tape in row.tapes.tapes:
                tapes += [
                    f"{tape.corner_xy[0]:.3f}",
                    f"{tape.corner_xy[1]:.3f}",
                    f"{tape.distance_m:.3f}",
                ]
            tapes.append(f"{row.tapes.angle_deg:.1f}")
        writer.writerow(
            [
                beacon.id,
                radio_address(sheet, beacon.id),
                f"{beacon.x:.3f}",
                f"{beacon.y:.3f}",
                f"{row.theta_deg:.1f}",
                row.words,
                "" if beacon.height_m is None else f"{beacon.height_m:.3f}",
                *tapes,
                row.flash_pio,
                " | ".join(row.warnings),
            ]
        )
    return buffer.getvalue()


def sheet_json(sheet: Sheet) -> dict[str, Any]:
    """The sheet's numbers for scripts (``beaconnav sheet --json`` / ``--json-out``)."""
    score = sheet.deployment.score or {}
    result: dict[str, Any] = {
        "beacons": sheet.beacon_count,
        "flip_risk_area_m2": sheet.flip_risk_area_m2,
        "heatmap": None
        if sheet.heat is None
        else {
            "file": str(sheet.heatmap_file),
            "trips": sheet.heat.trips,
            "busiest_cell_share": float(sheet.heat.probability.max()),
            "share_in_flip_risk_zones": sheet.heat_at_flip_risk,
        },
        "planned": {key: score.get(key) for key in ("algorithm", "utility", "upper_bound", "gap")},
        "warnings": [*sheet.warnings]
        + [f"beacon {row.id}: {warning}" for row in sheet.rows for warning in row.warnings],
        "tapes": {
            str(row.id): None
            if row.tapes is None
            else {
                "corners_xy": [list(tape.corner_xy) for tape in row.tapes.tapes],
                "distances_m": [tape.distance_m for tape in row.tapes.tapes],
                "angle_deg": row.tapes.angle_deg,
            }
            for row in sheet.rows
        },
    }
    route = sheet.route
    if route is None:
        result["route"] = None
        return result
    worst = route.worst_loss
    percentiles = route.accuracy_percentiles_m()
    result["route"] = {
        "length_m": route.length_m,
        "utility": route.utility,
        "class_fractions": route.fractions,
        "heard_fraction": route.heard_fraction,
        "well_seen_fraction": route.well_seen_fraction,
        "longest_blind_m": route.blind[0].length_m if route.blind else 0.0,
        "predicted_worst_error_m": route.predicted.worst_m,
        "predicted_mean_error_m": route.predicted.mean_m,
        "worst_single_beacon_loss": None
        if worst is None
        else {
            "beacon_id": worst.beacon_id,
            "predicted_worst_error_m": worst.worst_error_m,
            "longest_blind_m": worst.longest_blind_m,
            "utility_loss": worst.utility_loss,
            "utility_loss_fraction": worst.utility_loss / route.utility
            if route.utility > 0
            else None,
            "heard_fraction": worst.heard_fraction,
            "well_seen_fraction": worst.well_seen_fraction,
        },
        "predicted_error_m": None
        if percentiles is None
        else {"median": percentiles[0], "p95": percentiles[1]},
    }
    return result
