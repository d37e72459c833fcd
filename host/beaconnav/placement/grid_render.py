"""Pictures of a value per map cell: anchor-geometry layers, flip-risk zones, route heat maps.

The map underneath (walls black, unknown grey), the values as a colour image over the free
cells (NaN transparent), optional hatched zones and beacons. matplotlib Agg; written whole or
not at all (``write_bytes_atomic``).
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from beaconnav._types import BoolArray, FloatArray
from beaconnav.fileio import write_bytes_atomic
from beaconnav.maps.floorplan import FREE, OCCUPIED, FloorPlan


def write_grid_png(
    plan: FloorPlan,
    values: FloatArray,
    path_file: str | Path,
    *,
    title: str,
    label: str,
    beacon_xy: FloatArray | None = None,
    zones: BoolArray | None = None,
    colour_map: str = "viridis",
    clip_quantile: float | None = 0.95,
    log_scale: bool = False,
    values_bounds: tuple[float, float, float, float] | None = None,
    polylines: list[FloatArray] | None = None,
    points_xy: FloatArray | None = None,
) -> None:
    """Draw ``values`` and write ``path_file``. ``values`` is (rows, cols) over
    ``values_bounds`` (``x0, y0, x1, y1``; default: ``plan.cell_state``'s cells).

    ``clip_quantile`` caps the colour scale at that quantile of the finite values (CRB and
    GDOP blow up near degenerate geometry and would wash out the rest of the picture).
    """
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib import colors
    from matplotlib import pyplot as plt

    kx0, ky0, kx1, ky1 = plan.known_bounds()
    width_m, height_m = kx1 - kx0, ky1 - ky0
    figure_width = 8.0
    figure_height = max(3.0, figure_width * height_m / max(width_m, 1e-9) + 0.8)
    figure, axes = plt.subplots(figsize=(figure_width, figure_height), dpi=110)
    base = np.full(plan.cell_state.shape, 0.75)
    base[plan.cell_state == FREE] = 1.0
    base[plan.cell_state == OCCUPIED] = 0.0
    x0, y0, x1, y1 = plan.bounds
    extent = (x0, x1, y0, y1)
    axes.imshow(base, origin="lower", extent=extent, cmap="gray", vmin=0, vmax=1)
    vx0, vy0, vx1, vy1 = plan.bounds if values_bounds is None else values_bounds
    values_extent = (vx0, vx1, vy0, vy1)
    finite = values[np.isfinite(values)]
    if finite.size:
        top = float(np.quantile(finite, clip_quantile)) if clip_quantile else float(finite.max())
        bottom = float(finite.min())
        if log_scale:
            positive = finite[finite > 0]
            bottom = float(positive.min()) if positive.size else 1e-9
            norm: colors.Normalize = colors.LogNorm(vmin=bottom, vmax=max(top, bottom * 1.001))
        else:
            norm = colors.Normalize(vmin=bottom, vmax=max(top, bottom + 1e-12))
        shown = np.ma.masked_invalid(np.where(np.isfinite(values), values, np.nan))
        image = axes.imshow(
            shown, origin="lower", extent=values_extent, cmap=colour_map, norm=norm, alpha=0.9
        )
        figure.colorbar(image, ax=axes, label=label, shrink=0.8)
    if zones is not None and zones.any():
        hatch = np.ma.masked_where(~zones, np.ones(zones.shape))
        axes.imshow(hatch, origin="lower", extent=extent, cmap="autumn", alpha=0.45, vmin=0, vmax=1)
    for wall in plan.walls:
        axes.plot([wall[0], wall[2]], [wall[1], wall[3]], color="black", linewidth=1.0)
    for line in polylines or []:
        axes.fill(line[:, 0], line[:, 1], facecolor="none", edgecolor="#444444", hatch="//")
    if points_xy is not None and len(points_xy):
        axes.scatter(
            points_xy[:, 0],
            points_xy[:, 1],
            s=40,
            marker="*",
            c="white",
            edgecolors="black",
            zorder=6,
        )
    if beacon_xy is not None and len(beacon_xy):
        axes.scatter(beacon_xy[:, 0], beacon_xy[:, 1], s=28, c="red", edgecolors="black", zorder=5)
    axes.set_title(title)
    axes.set_xlabel("x (m)")
    axes.set_ylabel("y (m)")
    axes.set_aspect("equal")
    # Cropped to the known part of the map (a SLAM map is mostly unknown padding).
    axes.set_xlim(kx0, kx1)
    axes.set_ylim(ky0, ky1)
    buffer = io.BytesIO()
    figure.tight_layout()
    figure.savefig(buffer, format="png")
    plt.close(figure)
    write_bytes_atomic(path_file, buffer.getvalue())
