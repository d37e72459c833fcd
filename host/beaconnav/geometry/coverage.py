"""Coverage shapes: where, relative to its pose, a beacon can be heard (walls aside).

One model for placement, localiser, simulator, evaluation and pictures:

- ``triangle`` (the placement paper's model of an ultrasonic beam, section IV-B): apex at the
  beacon, symmetric about the heading ``theta``, two sides of length ``max_range_m`` at
  ``theta +/- half_angle_deg``, closed by the straight far edge joining their ends (so the far
  edge is ``max_range_m * cos(half_angle)`` ahead of the beacon). A point is covered iff it lies
  in that closed triangle. The half angle must satisfy ``0 < half_angle_deg < 90``
  (:data:`HALF_ANGLE_RANGE_DEG`, the same bounds as ``deployment.schema.json``): at 90 degrees
  or more the far edge would lie on or behind the beacon and the shape is no longer a beam.
  A transducer that hears all round is the ``disc``; there is no third "sector" model.
- ``disc``: every point within ``max_range_m`` (an omnidirectional transducer); the heading is
  ignored.

Boundaries are inclusive with a tolerance of :data:`EDGE_TOLERANCE_M` metres, so that points
exactly on an edge (grid points, raster cell centres, path samples on a wall line) do not flip
with floating-point rounding.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np
import numpy.typing as npt

from beaconnav._types import BoolArray, FloatArray
from beaconnav.errors import BeaconnavError

#: Points this close (metres) outside a shape's boundary still count as inside.
EDGE_TOLERANCE_M = 1e-9

#: Allowed triangle half angles, both ends exclusive (degrees).
HALF_ANGLE_RANGE_DEG: tuple[float, float] = (0.0, 90.0)

#: Names of the shapes a deployment's ``model.coverage`` may give.
COVERAGE_SHAPES: tuple[str, ...] = ("triangle", "disc")


class CoverageShape(Protocol):
    """What every shape offers; ``reach_m`` bounds it, ``covers`` decides, ``outline_xy``
    draws it."""

    @property
    def name(self) -> str: ...

    @property
    def reach_m(self) -> float:
        """Radius of a disc about the beacon that contains the whole shape."""
        ...

    def covers(
        self, beacon_xy: npt.ArrayLike, theta_deg: float, points_xy: npt.ArrayLike
    ) -> BoolArray:
        """Which of ``points_xy`` (m, 2) the shape of a beacon at ``beacon_xy`` heading
        ``theta_deg`` contains, ignoring walls; shape (m,)."""
        ...

    def outline_xy(self, beacon_xy: npt.ArrayLike, theta_deg: float) -> FloatArray:
        """The boundary as a closed polygon's vertices (n, 2), for drawing."""
        ...


class CoverageParameters(Protocol):
    """The three numbers of a deployment's ``model`` that define its shape
    (``beaconnav.deployment.CoverageModel`` has them)."""

    @property
    def coverage(self) -> str: ...

    @property
    def half_angle_deg(self) -> float: ...

    @property
    def max_range_m(self) -> float: ...


def _check_range(max_range_m: float) -> None:
    if not (math.isfinite(max_range_m) and max_range_m > 0.0):
        raise BeaconnavError(f"coverage max_range_m must be > 0, not {max_range_m}")


def _relative(beacon_xy: npt.ArrayLike, points_xy: npt.ArrayLike) -> FloatArray:
    points = np.asarray(points_xy, dtype=np.float64).reshape(-1, 2)
    relative: FloatArray = points - np.asarray(beacon_xy, dtype=np.float64).reshape(2)
    return relative


@dataclass(frozen=True)
class TriangleCoverage:
    half_angle_deg: float
    max_range_m: float

    def __post_init__(self) -> None:
        low, high = HALF_ANGLE_RANGE_DEG
        if not low < self.half_angle_deg < high:
            raise BeaconnavError(
                f"triangle coverage needs {low:g} < half_angle_deg < {high:g}, "
                f"not {self.half_angle_deg}"
            )
        _check_range(self.max_range_m)

    @property
    def name(self) -> str:
        return "triangle"

    @property
    def reach_m(self) -> float:
        return self.max_range_m

    def vertices(self, beacon_xy: npt.ArrayLike, theta_deg: float) -> FloatArray:
        """The triangle's corners (3, 2): apex, left end, right end."""
        theta = math.radians(theta_deg)
        half = math.radians(self.half_angle_deg)
        apex = np.asarray(beacon_xy, dtype=np.float64).reshape(2)
        left = apex + self.max_range_m * np.array([math.cos(theta + half), math.sin(theta + half)])
        right = apex + self.max_range_m * np.array([math.cos(theta - half), math.sin(theta - half)])
        return np.stack([apex, left, right])

    def outline_xy(self, beacon_xy: npt.ArrayLike, theta_deg: float) -> FloatArray:
        return self.vertices(beacon_xy, theta_deg)

    def covers(
        self, beacon_xy: npt.ArrayLike, theta_deg: float, points_xy: npt.ArrayLike
    ) -> BoolArray:
        theta = math.radians(theta_deg)
        half = math.radians(self.half_angle_deg)
        relative = _relative(beacon_xy, points_xy)
        # Beam frame: ``along`` on the heading, ``across`` to its left. Each test below is a
        # signed distance in metres (to a side, to the far edge, behind the apex).
        along = relative[:, 0] * math.cos(theta) + relative[:, 1] * math.sin(theta)
        across = -relative[:, 0] * math.sin(theta) + relative[:, 1] * math.cos(theta)
        inside_wedge = np.abs(across) * math.cos(half) - along * math.sin(half) <= EDGE_TOLERANCE_M
        before_far_edge = along <= self.max_range_m * math.cos(half) + EDGE_TOLERANCE_M
        return np.asarray(inside_wedge & before_far_edge & (along >= -EDGE_TOLERANCE_M))


@dataclass(frozen=True)
class DiscCoverage:
    max_range_m: float

    def __post_init__(self) -> None:
        _check_range(self.max_range_m)

    @property
    def name(self) -> str:
        return "disc"

    @property
    def reach_m(self) -> float:
        return self.max_range_m

    def outline_xy(
        self, beacon_xy: npt.ArrayLike, theta_deg: float, segments: int = 72
    ) -> FloatArray:
        angles = np.linspace(0.0, 2.0 * math.pi, segments, endpoint=False)
        centre = np.asarray(beacon_xy, dtype=np.float64).reshape(2)
        ring: FloatArray = centre + self.max_range_m * np.column_stack(
            (np.cos(angles), np.sin(angles))
        )
        return ring

    def covers(
        self, beacon_xy: npt.ArrayLike, theta_deg: float, points_xy: npt.ArrayLike
    ) -> BoolArray:
        relative = _relative(beacon_xy, points_xy)
        distance = np.hypot(relative[:, 0], relative[:, 1])
        return np.asarray(distance <= self.max_range_m + EDGE_TOLERANCE_M)


def shape_for(model: CoverageParameters) -> TriangleCoverage | DiscCoverage:
    """The coverage shape a deployment's ``model`` section describes (BeaconnavError if the
    name is unknown or the numbers are out of range)."""
    if model.coverage == "triangle":
        return TriangleCoverage(float(model.half_angle_deg), float(model.max_range_m))
    if model.coverage == "disc":
        return DiscCoverage(float(model.max_range_m))
    raise BeaconnavError(
        f"unknown coverage model {model.coverage!r} (known: {', '.join(COVERAGE_SHAPES)})"
    )
