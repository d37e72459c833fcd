"""Pictures: the map, the route coloured by coverage class, beacons and their coverage shapes.

Like the paper's Fig. 1 / Fig. 3: free space white, walls black, unknown grey; every path
sample drawn in its class colour; beacons as dots with their heading and coverage outline.
Uses matplotlib's Agg backend (no display needed).
"""

from __future__ import annotations

import io
import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from beaconnav._types import FloatArray, IntArray
from beaconnav.deployment import CoverageClass
from beaconnav.fileio import write_bytes_atomic
from beaconnav.geometry import CoverageShape
from beaconnav.maps.floorplan import FREE, OCCUPIED, FloorPlan

#: Colour and legend label per coverage class (red to blue, colour-blind-safe-ish).
CLASS_STYLE: dict[CoverageClass, tuple[str, str]] = {
    CoverageClass.NONE: ("#d62728", "0 beacons"),
    CoverageClass.ONE: ("#ff7f0e", "1 beacon"),
    CoverageClass.TWO: ("#bcbd22", "2 beacons"),
    CoverageClass.WELL_HEARD: ("#2ca02c", "well-heard"),
    CoverageClass.WELL_SEEN: ("#1f77b4", "well-seen"),
}


def render_png(
    plan: FloorPlan,
    path_file: Path,
    *,
    sample_xy: FloatArray | None = None,
    sample_class: IntArray | None = None,
    polyline_xy: FloatArray | None = None,
    beacons: Sequence[tuple[float, float, float]] = (),
    shape: CoverageShape | None = None,
    candidate_xy: FloatArray | None = None,
    title: str | None = None,
) -> None:
    """Draw and write ``path_file`` atomically. ``beacons`` are ``(x, y, theta_deg)``."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib import pyplot as plt
    from matplotlib.lines import Line2D

    # Cropped to the known part of the map (and anything drawn outside it).
    x0, y0, x1, y1 = _view(plan, sample_xy, polyline_xy, beacons)
    width_m, height_m = x1 - x0, y1 - y0
    figure_width = 9.0
    figure_height = max(3.0, figure_width * height_m / max(width_m, 1e-9) + 1.0)
    figure, axes = plt.subplots(figsize=(figure_width, figure_height), dpi=110)
    image = np.full(plan.cell_state.shape, 0.75)
    image[plan.cell_state == FREE] = 1.0
    image[plan.cell_state == OCCUPIED] = 0.0
    gx0, gy0, gx1, gy1 = plan.bounds
    axes.imshow(
        image,
        cmap="gray",
        vmin=0,
        vmax=1,
        origin="lower",
        extent=(gx0, gx1, gy0, gy1),
        interpolation="nearest",
    )
    if polyline_xy is not None:
        axes.plot(polyline_xy[:, 0], polyline_xy[:, 1], color="0.6", linewidth=0.8, zorder=2)
    handles = []
    if sample_xy is not None:
        if sample_class is None:
            axes.scatter(sample_xy[:, 0], sample_xy[:, 1], s=4, color="black", zorder=3)
        else:
            for class_id, (colour, _) in CLASS_STYLE.items():
                mask = sample_class == class_id
                if np.any(mask):
                    axes.scatter(
                        sample_xy[mask, 0], sample_xy[mask, 1], s=9, color=colour, zorder=3
                    )
            handles = [
                Line2D([], [], marker="o", linestyle="", color=colour, label=label)
                for colour, label in CLASS_STYLE.values()
            ]
    if candidate_xy is not None and len(candidate_xy):
        axes.scatter(
            candidate_xy[:, 0],
            candidate_xy[:, 1],
            s=10,
            marker="s",
            facecolor="none",
            edgecolor="0.4",
            linewidth=0.6,
            zorder=2,
        )
    for number, (x, y, theta_deg) in enumerate(beacons, start=1):
        here = np.array([x, y])
        if shape is not None:
            corners = shape.outline_xy(here, theta_deg)
            axes.fill(corners[:, 0], corners[:, 1], color="#1f77b4", alpha=0.08, zorder=1)
            axes.plot(*np.vstack([corners, corners[:1]]).T, color="#1f77b4", lw=0.5, zorder=1)
        arrow = 0.4 * np.array(
            [math.cos(math.radians(theta_deg)), math.sin(math.radians(theta_deg))]
        )
        axes.annotate(
            "",
            xy=(x + arrow[0], y + arrow[1]),
            xytext=(x, y),
            arrowprops={"arrowstyle": "->", "color": "navy", "lw": 1.0},
            zorder=5,
        )
        axes.scatter([x], [y], s=40, color="navy", zorder=6)
        axes.annotate(
            str(number),
            (x, y),
            textcoords="offset points",
            xytext=(4, 4),
            fontsize=7,
            color="navy",
            zorder=6,
        )
    if handles:
        axes.legend(
            handles=handles,
            loc="upper center",
            bbox_to_anchor=(0.5, -0.06),
            ncol=5,
            fontsize=8,
            frameon=False,
        )
    axes.set_xlim(x0, x1)
    axes.set_ylim(y0, y1)
    axes.set_aspect("equal")
    axes.set_xlabel("x (m)")
    axes.set_ylabel("y (m)")
    if title:
        axes.set_title(title, fontsize=9)
    figure.tight_layout()
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png")
    plt.close(figure)
    write_bytes_atomic(path_file, buffer.getvalue())


def _view(
    plan: FloorPlan,
    sample_xy: FloatArray | None,
    polyline_xy: FloatArray | None,
    beacons: Sequence[tuple[float, float, float]],
    margin_m: float = 0.5,
) -> tuple[float, float, float, float]:
    """The known area of the map, grown to hold the route and the beacons, in the grid."""
    x0, y0, x1, y1 = plan.known_bounds(margin_m)
    drawn = [np.asarray(a, dtype=np.float64).reshape(-1, 2) for a in (sample_xy, polyline_xy)
             if a is not None]  # fmt: skip
    drawn.append(np.array([[b[0], b[1]] for b in beacons], dtype=np.float64).reshape(-1, 2))
    points = np.concatenate(drawn)
    gx0, gy0, gx1, gy1 = plan.bounds
    if points.size:
        x0 = max(gx0, min(x0, float(points[:, 0].min()) - margin_m))
        y0 = max(gy0, min(y0, float(points[:, 1].min()) - margin_m))
        x1 = min(gx1, max(x1, float(points[:, 0].max()) + margin_m))
        y1 = min(gy1, max(y1, float(points[:, 1].max()) + margin_m))
    return x0, y0, x1, y1


__all__ = ["CLASS_STYLE", "render_png"]
