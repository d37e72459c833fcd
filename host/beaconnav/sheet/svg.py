"""The floor plan as inline SVG: walls, route coloured by coverage class, beacons, tapes,
flip-risk zones and, when the sheet has one, the route heat map under them.

One function draws any window of the map (the whole floor for the page, a tile for print).
Coordinates are metres; SVG's y axis points down, so ``y`` is drawn as ``top - y``. Sizes of
marks and text scale with the window (:func:`mark_size_m`) so that the overview of a large
floor stays legible; a strip below the map carries the scale bar and the axes arrow.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from html import escape

import numpy as np

from beaconnav._types import BoolArray, IntArray
from beaconnav.deployment import CoverageClass
from beaconnav.maps.floorplan import OCCUPIED, UNKNOWN, FloorPlan
from beaconnav.placement.mobility.heatmap import HeatMap
from beaconnav.placement.render import CLASS_STYLE
from beaconnav.sheet.analysis import RouteAnalysis
from beaconnav.sheet.model import Sheet

CLASS_COLOURS = tuple(CLASS_STYLE[c][0] for c in CoverageClass)

#: Blind stretches at least this long get a label on the plan.
LABELLED_BLIND_M = 1.0
BEACON_COLOUR = "#0b3d91"
#: Height of the strip under the plan (scale bar, axes), in mark sizes.
STRIP_FACTOR = 4.0
TAPE_COLOUR = "#8e24aa"
FLIP_COLOUR = "#e377c2"
#: The heat map's levels, light (few trips) to dark (the busiest cells): ColorBrewer YlOrRd.
HEAT_COLOURS = ("#ffffb2", "#fecc5c", "#fd8d3c", "#f03b20", "#bd0026")


@dataclass(frozen=True)
class Window:
    x0: float
    y0: float
    x1: float
    y1: float

    @property
    def width_m(self) -> float:
        return self.x1 - self.x0

    @property
    def height_m(self) -> float:
        return self.y1 - self.y0


def mark_size_m(window: Window) -> float:
    """Text height on the plan (m): 0.25 m up to ~37 m wide windows, then 1/150 of it."""
    return max(0.25, max(window.width_m, window.height_m) / 150.0)


def _f(value: float) -> str:
    return f"{value:.3f}".rstrip("0").rstrip(".") or "0"


def _label(
    x: float,
    y: float,
    text: str,
    font_m: float,
    fill: str,
    *,
    anchor: str = "middle",
    bold: bool = False,
    css_class: str | None = None,
) -> str:
    """Text with a white halo, drawn as two elements (WeasyPrint ignores ``paint-order``)."""
    common = f'x="{_f(x)}" y="{_f(y)}" font-size="{_f(font_m)}" text-anchor="{anchor}"' + (
        ' font-weight="bold"' if bold else ""
    )
    label = f' class="{css_class}"' if css_class else ""
    return (
        f'<text {common} fill="white" stroke="white" stroke-width="{_f(0.25 * font_m)}" '
        f'stroke-linejoin="round" aria-hidden="true">{escape(text)}</text>'
        f'<text{label} {common} fill="{fill}">{escape(text)}</text>'
    )


def _rects(mask: BoolArray) -> list[tuple[int, int, int, int]]:
    """Cover ``mask`` (rows x cols, row 0 at the bottom) with rectangles
    ``(col0, row0, col1, row1)`` (exclusive ends): row runs, merged upwards when identical."""
    done: list[tuple[int, int, int, int]] = []
    active: dict[tuple[int, int], int] = {}
    for row in range(mask.shape[0] + 1):
        runs: set[tuple[int, int]] = set()
        if row < mask.shape[0]:
            padded = np.concatenate([[False], mask[row], [False]]).astype(np.int8)
            change = np.diff(padded)
            runs = set(
                zip(
                    np.flatnonzero(change == 1).tolist(),
                    np.flatnonzero(change == -1).tolist(),
                    strict=True,
                )
            )
        for run in list(active):
            if run not in runs:
                done.append((run[0], active.pop(run), run[1], row))
        for run in runs:
            active.setdefault(run, row)
    return done


def _cells_svg(
    plan: FloorPlan,
    window: Window,
    state: int | None,
    fill: str,
    mask: BoolArray | None = None,
    extra: str = "",
) -> str:
    """Grid cells in ``state`` (or where ``mask`` is set) as merged rectangles."""
    cells = mask if mask is not None else plan.cell_state == state
    return _grid_cells_svg(plan.origin_xy, plan.resolution_m, cells, window, fill, extra)


def _grid_cells_svg(
    origin_xy: tuple[float, float],
    cell_m: float,
    cells: BoolArray,
    window: Window,
    fill: str,
    extra: str = "",
) -> str:
    """The set cells of a grid (row 0 at ``origin_xy``'s y) as merged rectangles."""
    ox, oy = origin_xy
    parts = []
    for c0, r0, c1, r1 in _rects(cells):
        x0, x1 = ox + c0 * cell_m, ox + c1 * cell_m
        y0, y1 = oy + r0 * cell_m, oy + r1 * cell_m
        if x1 < window.x0 or x0 > window.x1 or y1 < window.y0 or y0 > window.y1:
            continue
        parts.append(
            f'<rect x="{_f(x0 - window.x0)}" y="{_f(window.y1 - y1)}" '
            f'width="{_f(x1 - x0)}" height="{_f(y1 - y0)}"/>'
        )
    return f'<g fill="{fill}" shape-rendering="crispEdges"{extra}>{"".join(parts)}</g>'


def heat_levels(heat: HeatMap) -> IntArray:
    """Each heat-map cell's colour level: 0 never visited, 1..len(HEAT_COLOURS) by P_i over
    the busiest cell's, in equal steps."""
    probability = heat.probability
    top = float(probability.max())
    if top <= 0:
        return np.zeros(probability.shape, dtype=np.int64)
    steps = len(HEAT_COLOURS)
    level = np.ceil(probability / top * steps).astype(np.int64)
    return np.asarray(np.clip(level, 0, steps), dtype=np.int64)


def _heat_svg(heat: HeatMap, window: Window) -> str:
    levels = heat_levels(heat)
    parts = [
        _grid_cells_svg(
            heat.origin_xy,
            heat.grid_m,
            levels == level,
            window,
            colour,
            f' class="heatmap heat-level-{level}" opacity="0.6"',
        )
        for level, colour in enumerate(HEAT_COLOURS, start=1)
        if bool(np.any(levels == level))
    ]
    return "".join(parts)


def _walls_svg(plan: FloorPlan, window: Window, stroke_m: float) -> str:
    """Drawn walls (plain maps have no occupied cells: their walls are lines)."""
    if plan.free_polygons is None:
        return ""
    parts = [
        f'<line x1="{_f(x0 - window.x0)}" y1="{_f(window.y1 - y0)}" '
        f'x2="{_f(x1 - window.x0)}" y2="{_f(window.y1 - y1)}"/>'
        for x0, y0, x1, y1 in plan.walls
    ]
    return f'<g stroke="#222" stroke-width="{_f(stroke_m)}">{"".join(parts)}</g>'


def _grid_svg(window: Window, step_m: float, size: float) -> tuple[str, str]:
    """Light lines every ``step_m``, darker ones and labels every 5 m (1 m grids) or every
    two steps (coarser grids)."""
    lines = []
    labels = []
    major = 5 * step_m if step_m < 5 else 2 * step_m

    def is_major(value: float) -> bool:
        return abs(value / major - round(value / major)) < 1e-6

    x = math.ceil(window.x0 / step_m) * step_m
    while x <= window.x1 + 1e-9:
        sx = x - window.x0
        colour = "#b9c3cf" if is_major(x) else "#e3e8ee"
        lines.append(
            f'<line x1="{_f(sx)}" y1="0" x2="{_f(sx)}" y2="{_f(window.height_m)}" '
            f'stroke="{colour}"/>'
        )
        if is_major(x):
            labels.append(
                _label(
                    sx + 0.15 * size,
                    window.height_m - 0.3 * size,
                    f"{x:g}",
                    0.6 * size,
                    "#4b5a6c",
                    anchor="start",
                )
            )
        x += step_m
    y = math.ceil(window.y0 / step_m) * step_m
    while y <= window.y1 + 1e-9:
        sy = window.y1 - y
        colour = "#b9c3cf" if is_major(y) else "#e3e8ee"
        lines.append(
            f'<line x1="0" y1="{_f(sy)}" x2="{_f(window.width_m)}" y2="{_f(sy)}" '
            f'stroke="{colour}"/>'
        )
        if is_major(y):
            labels.append(
                _label(0.3 * size, sy - 0.2 * size, f"{y:g}", 0.6 * size, "#4b5a6c", anchor="start")
            )
        y += step_m
    return (
        f'<g class="grid" stroke-width="{_f(0.05 * size)}">{"".join(lines)}</g>',
        f'<g class="grid-labels">{"".join(labels)}</g>',
    )


def _route_svg(route: RouteAnalysis, window: Window, size: float) -> str:
    parts = []
    line = " ".join(
        f"{_f(x - window.x0)},{_f(window.y1 - y)}" for x, y in route.polyline_xy.tolist()
    )
    parts.append(
        f'<polyline points="{line}" fill="none" stroke="#bbb" stroke-width="{_f(0.1 * size)}"/>'
    )
    classes = route.sample_class
    xy = route.sample_xy
    start = 0
    width = 0.45 * size
    for index in range(1, len(classes) + 1):
        if index == len(classes) or classes[index] != classes[start]:
            # Each run is drawn up to the next sample so that neighbouring runs join.
            stop = min(index, len(classes) - 1)
            points = xy[start : stop + 1]
            if points.shape[0] == 1:
                points = np.vstack([points, points])
            pts = " ".join(f"{_f(x - window.x0)},{_f(window.y1 - y)}" for x, y in points.tolist())
            parts.append(
                f'<polyline class="route-class-{int(classes[start])}" points="{pts}" '
                f'fill="none" stroke="{CLASS_COLOURS[int(classes[start])]}" '
                f'stroke-width="{_f(width)}" stroke-linecap="round" stroke-linejoin="round"/>'
            )
            start = index
    placed: list[tuple[float, float]] = []
    for stretch in route.blind:
        if stretch.length_m < LABELLED_BLIND_M:
            continue
        mx = (stretch.start_xy[0] + stretch.end_xy[0]) / 2.0
        my = (stretch.start_xy[1] + stretch.end_xy[1]) / 2.0
        # A route that comes back along a corridor would stack two labels: keep the first.
        if any(math.hypot(mx - px, my - py) < 6.0 * size for px, py in placed):
            continue
        placed.append((mx, my))
        parts.append(
            _label(
                mx - window.x0,
                window.y1 - my - 0.6 * size,
                f"blind {stretch.length_m:.1f} m",
                0.8 * size,
                CLASS_COLOURS[0],
                css_class="blind-label",
            )
        )
    return "".join(parts)


def _beacons_svg(sheet: Sheet, window: Window, size: float) -> str:
    """Three layers, so that no beam or tape line ever covers a marker: every beam, then every
    tape, then every marker."""
    beams: list[str] = []
    tapes: list[str] = []
    parts: list[str] = []
    for row in sheet.rows:
        beacon = row.beacon
        bx, by = beacon.x - window.x0, window.y1 - beacon.y
        theta = math.radians(beacon.theta_deg)
        outline = sheet.shape.outline_xy(np.array([beacon.x, beacon.y]), beacon.theta_deg)
        pts = " ".join(f"{_f(x - window.x0)},{_f(window.y1 - y)}" for x, y in outline.tolist())
        beams.append(
            f'<polygon class="beam" points="{pts}" fill="{BEACON_COLOUR}" '
            f'fill-opacity="0.06" stroke="{BEACON_COLOUR}" stroke-opacity="0.35" '
            f'stroke-width="{_f(0.03 * size)}"/>'
        )
        if row.tapes is not None:
            for tape in row.tapes.tapes:
                cx, cy = tape.corner_xy[0] - window.x0, window.y1 - tape.corner_xy[1]
                tapes.append(
                    f'<line class="tape" x1="{_f(bx)}" y1="{_f(by)}" x2="{_f(cx)}" '
                    f'y2="{_f(cy)}" stroke="{TAPE_COLOUR}" stroke-width="{_f(0.05 * size)}" '
                    f'stroke-dasharray="{_f(0.25 * size)} {_f(0.15 * size)}"/>'
                    f'<rect x="{_f(cx - 0.12 * size)}" y="{_f(cy - 0.12 * size)}" '
                    f'width="{_f(0.24 * size)}" height="{_f(0.24 * size)}" fill="none" '
                    f'stroke="{TAPE_COLOUR}" stroke-width="{_f(0.05 * size)}"/>'
                )
        arrow = 1.6 * size
        tip_x, tip_y = bx + arrow * math.cos(theta), by - arrow * math.sin(theta)
        head = 0.45 * size
        left = theta + math.radians(150)
        right = theta - math.radians(150)
        head_pts = (
            f"{_f(tip_x)},{_f(tip_y)} "
            f"{_f(tip_x + head * math.cos(left))},{_f(tip_y - head * math.sin(left))} "
            f"{_f(tip_x + head * math.cos(right))},{_f(tip_y - head * math.sin(right))}"
        )
        # The id goes on the side opposite the arrow so the two never overlap.
        label_x = bx - 1.0 * size * math.cos(theta)
        label_y = by + 1.0 * size * math.sin(theta) + 0.35 * size
        parts.append(
            f'<g class="beacon" data-beacon-id="{beacon.id}">'
            f'<line x1="{_f(bx)}" y1="{_f(by)}" x2="{_f(tip_x)}" y2="{_f(tip_y)}" '
            f'stroke="{BEACON_COLOUR}" stroke-width="{_f(0.12 * size)}"/>'
            f'<polygon points="{head_pts}" fill="{BEACON_COLOUR}"/>'
            f'<circle cx="{_f(bx)}" cy="{_f(by)}" r="{_f(0.35 * size)}" fill="{BEACON_COLOUR}" '
            f'stroke="white" stroke-width="{_f(0.06 * size)}"/>'
            + _label(label_x, label_y, str(beacon.id), size, BEACON_COLOUR, bold=True)
            + "</g>"
        )
    return "".join(beams + tapes + parts)


def _nice_length_m(target_m: float) -> float:
    for candidate in (0.5, 1, 2, 5, 10, 20, 50, 100):
        if candidate >= target_m:
            return float(candidate)
    return 100.0


def _legend_strip_svg(window: Window, size: float, strip_m: float, scale_text: str) -> str:
    """Scale bar (left) and axes arrow (right) below the map."""
    top = window.height_m
    bar_m = _nice_length_m(window.width_m / 6.0)
    divisions = 5 if bar_m in (0.5, 5.0, 50.0) else 4 if bar_m in (2.0, 20.0) else 5
    y = top + 0.4 * strip_m
    h = 0.18 * strip_m
    x0 = 0.5 * size
    parts = []
    for i in range(divisions):
        step = bar_m / divisions
        fill = "#222" if i % 2 == 0 else "white"
        parts.append(
            f'<rect x="{_f(x0 + i * step)}" y="{_f(y)}" width="{_f(step)}" height="{_f(h)}" '
            f'fill="{fill}" stroke="#222" stroke-width="{_f(0.03 * size)}"/>'
        )
    font = _f(0.7 * size)
    parts.append(
        f'<text x="{_f(x0)}" y="{_f(y - 0.25 * size)}" font-size="{font}">0</text>'
        f'<text x="{_f(x0 + bar_m)}" y="{_f(y - 0.25 * size)}" font-size="{font}" '
        f'text-anchor="middle">{bar_m:g} m</text>'
        f'<text x="{_f(x0 + bar_m + 0.6 * size)}" y="{_f(y + h)}" font-size="{font}">'
        f"{escape(scale_text)}</text>"
    )
    # Axes arrow: +x to the right, +y (map north) up.
    ax = window.width_m - 4.0 * size
    ay = top + 0.9 * strip_m
    length = 0.5 * strip_m
    stroke = _f(0.08 * size)
    parts.append(
        f'<g class="axes" stroke="#222" stroke-width="{stroke}" fill="#222">'
        f'<line x1="{_f(ax)}" y1="{_f(ay)}" x2="{_f(ax + length)}" y2="{_f(ay)}"/>'
        f'<line x1="{_f(ax)}" y1="{_f(ay)}" x2="{_f(ax)}" y2="{_f(ay - length)}"/>'
        f'<polygon points="{_f(ax + length + 0.3 * size)},{_f(ay)} {_f(ax + length)},'
        f'{_f(ay - 0.15 * size)} {_f(ax + length)},{_f(ay + 0.15 * size)}"/>'
        f'<polygon points="{_f(ax)},{_f(ay - length - 0.3 * size)} {_f(ax - 0.15 * size)},'
        f'{_f(ay - length)} {_f(ax + 0.15 * size)},{_f(ay - length)}"/></g>'
        f'<text x="{_f(ax + length + 0.4 * size)}" y="{_f(ay + 0.25 * size)}" '
        f'font-size="{font}">x</text>'
        f'<text x="{_f(ax - 0.3 * size)}" y="{_f(ay - length - 0.45 * size)}" '
        f'font-size="{font}" text-anchor="end">y = map north</text>'
    )
    return "".join(parts)


def plan_svg(
    sheet: Sheet,
    window: Window | None = None,
    *,
    grid_step_m: float | None = None,
    width: str = "100%",
    height: str | None = None,
    scale_text: str = "",
    element_id: str = "plan",
    mark_m: float | None = None,
) -> str:
    """An ``<svg>`` element of ``window`` (default: the whole map). ``mark_m``: text height on
    the plan (default :func:`mark_size_m`; print passes a fixed size on paper)."""
    plan = sheet.plan
    if window is None:
        window = Window(*plan.bounds)
    size = mark_m if mark_m is not None else mark_size_m(window)
    strip_m = STRIP_FACTOR * size
    total_h = window.height_m + strip_m
    body = [
        f'<rect x="0" y="0" width="{_f(window.width_m)}" height="{_f(window.height_m)}" '
        'fill="white"/>',
        _cells_svg(plan, window, UNKNOWN, "#e4e4e4"),
    ]
    if sheet.heat is not None:
        body.append(_heat_svg(sheet.heat, window))
    grid_lines, grid_labels = (
        _grid_svg(window, grid_step_m, size) if grid_step_m is not None else ("", "")
    )
    body += [  # grid lines under the walls, their labels over them
        grid_lines,
        _cells_svg(plan, window, OCCUPIED, "#3a3a3a"),
        _walls_svg(plan, window, 0.08 * size),
        grid_labels,
    ]
    if sheet.flip_risk is not None and bool(sheet.flip_risk.any()):
        body.append(
            _cells_svg(
                plan,
                window,
                None,
                FLIP_COLOUR,
                sheet.flip_risk,
                ' class="flip-risk" opacity="0.45"',
            )
        )
    if sheet.route is not None:
        body.append(_route_svg(sheet.route, window, size))
    body.append(_beacons_svg(sheet, window, size))
    clip_id = f"{element_id}-clip"
    size_attrs = f'width="{width}"' + (f' height="{height}"' if height else "")
    return (
        f'<svg id="{element_id}" class="plan" xmlns="http://www.w3.org/2000/svg" {size_attrs} '
        f'viewBox="0 0 {_f(window.width_m)} {_f(total_h)}" '
        f'font-family="DejaVu Sans, sans-serif" role="img" '
        f'aria-label="floor plan with {sheet.beacon_count} beacons">'
        f'<defs><clipPath id="{clip_id}"><rect x="0" y="0" width="{_f(window.width_m)}" '
        f'height="{_f(window.height_m)}"/></clipPath></defs>'
        f'<g clip-path="url(#{clip_id})">{"".join(body)}</g>'
        f'<rect x="0" y="0" width="{_f(window.width_m)}" height="{_f(window.height_m)}" '
        f'fill="none" stroke="#222" stroke-width="{_f(0.04 * size)}"/>'
        f"{_legend_strip_svg(window, size, strip_m, scale_text)}</svg>"
    )
