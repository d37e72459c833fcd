"""Geometry shared by placement, localiser, simulator, evaluation and pictures.

The bottom layer: depends on numpy and ``beaconnav.errors`` / ``beaconnav._types`` only, so
every package may use it. Public API (also in docs/DEVELOPING.md)::

    from beaconnav.geometry import (
        TriangleCoverage, DiscCoverage, CoverageShape, shape_for,   # coverage shapes
        COVERAGE_SHAPES, HALF_ANGLE_RANGE_DEG, EDGE_TOLERANCE_M,
        beacon_covers, beacon_sight_clear, line_of_sight, walls_near, # line of sight
        sight_line_origin, SIGHT_LINE_NUDGE_M, as_walls,
        wrap_angle,                                                   # angles
    )
    shape = shape_for(deployment.model)          # TriangleCoverage | DiscCoverage
    shape = TriangleCoverage(half_angle_deg=27.5, max_range_m=3.0)   # 0 < half < 90
    inside = shape.covers(beacon_xy, theta_deg, points_xy)       # (m,) bool, walls ignored
    shape.reach_m; shape.outline_xy(beacon_xy, theta_deg)        # bounding radius; polygon
    heard = beacon_covers(shape, beacon_xy, theta_deg, points_xy, walls)  # shape and sight
    clear = beacon_sight_clear(beacon_xy, theta_deg, points_xy, walls)    # sight only
    clear = line_of_sight(origin_xy, points_xy, walls)           # raw segment test, no nudge
    wrap_angle(angle_rad)                                        # into [-pi, pi)

Anchor geometry for range fixes (GDOP, CRB with sigma = sigma0 + k r, the flip and the
noise-resilience metric of Dulman et al.) lives in ``beaconnav.geometry.anchors``::

    from beaconnav.geometry.anchors import gdop, crb_m, reflect, flip_uncertainty
    from beaconnav.geometry.anchors import noise_resilience, point_resilience, mass_spring

``walls`` is ``(w, 4)`` segments ``x0, y0, x1, y1`` (metres; ``FloorPlan.walls``), points are
``(m, 2)`` metres in the map frame, ``theta_deg`` is the beam axis counter-clockwise from +x.
"""

from __future__ import annotations

from beaconnav.geometry.angles import wrap_angle
from beaconnav.geometry.coverage import (
    COVERAGE_SHAPES,
    EDGE_TOLERANCE_M,
    HALF_ANGLE_RANGE_DEG,
    CoverageParameters,
    CoverageShape,
    DiscCoverage,
    TriangleCoverage,
    shape_for,
)
from beaconnav.geometry.sight import (
    SIGHT_LINE_NUDGE_M,
    as_walls,
    beacon_covers,
    beacon_sight_clear,
    line_of_sight,
    sight_line_origin,
    walls_near,
)

__all__ = [
    "COVERAGE_SHAPES",
    "EDGE_TOLERANCE_M",
    "HALF_ANGLE_RANGE_DEG",
    "SIGHT_LINE_NUDGE_M",
    "CoverageParameters",
    "CoverageShape",
    "DiscCoverage",
    "TriangleCoverage",
    "as_walls",
    "beacon_covers",
    "beacon_sight_clear",
    "line_of_sight",
    "shape_for",
    "sight_line_origin",
    "walls_near",
    "wrap_angle",
]
