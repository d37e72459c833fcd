"""Anchor geometry for range-only position fixes: GDOP, the CRB and the flip ("noise resilience").

Dulman, Baggio, Havinga, Langendoen, *A Geometrical Perspective on Localization* (MELT'08):

* ``gdop``: the 2-D geometric dilution of precision sqrt(trace((H^T H)^-1)), H the unit vectors
  from the anchors to the point. Equal range variances: angles only.
* ``crb_m``: sqrt(trace(J^-1)) with the Fisher information J = sum_i (1 + 2k^2)/sigma_i^2 u_i u_i^T
  of ranges with standard deviation sigma_i = sigma0 + k d_i (a Gaussian whose spread grows
  with the range; the 2k^2 term is the information in the spread itself).
  The paper's point: it is infinite for anchors in a line through the point, the one case
  where a fix is unique. ``range_information`` / ``range_fisher_information`` are the
  information term, the one the localiser's posterior CRB (``localize.pcrb``) and the
  placement's route model use too.
* ``reflect``: z' = z mirrored in the line through two anchors; ``flip_uncertainty`` = |z - z'|:
  with exact ranges to those two anchors the fix cannot tell z from z'.
* ``noise_resilience``: nr_i(z) = | |z - a_i| - |z' - a_i| |, the range difference the third
  anchor a_i sees between z and its mirror image z' in the line of the other two anchors. 0
  when a_i lies on that line (collinear anchors), largest (= |z - z'|) when a_i lies on the
  line (z, z') outside the segment [z, z']. Range noise of about nr_i can flip the fix to z'.
* ``point_resilience``: for more than three anchors, the worst mirror line (any pair) against
  the best third anchor: min over pairs (j, k) of max over the other anchors i of nr_i. For
  exactly three anchors it is min_i nr_i.

Everything is vectorised over points: ``points_xy`` (m, 2), ``anchors_xy`` (n, 2) or, for
per-point anchor sets, (m, n, 2).
"""

from __future__ import annotations

import itertools

import numpy as np
import numpy.typing as npt

from beaconnav._types import FloatArray

#: Below this |H^T H| determinant ratio the geometry counts as degenerate (GDOP, CRB = inf).
DEGENERATE_CONDITION = 1e12


def _anchors_per_point(
    points_xy: npt.ArrayLike, anchors_xy: npt.ArrayLike
) -> tuple[FloatArray, FloatArray]:
    points = np.asarray(points_xy, dtype=np.float64).reshape(-1, 2)
    anchors = np.asarray(anchors_xy, dtype=np.float64)
    if anchors.ndim == 2:
        anchors = np.broadcast_to(anchors, (points.shape[0], *anchors.shape))
    return points, anchors


def _inverse_trace(normal: FloatArray) -> FloatArray:
    """trace(N^-1) of (m, 2, 2) symmetric matrices; inf where N is (nearly) singular."""
    a = normal[:, 0, 0]
    b = normal[:, 0, 1]
    d = normal[:, 1, 1]
    det = a * d - b * b
    scale = np.maximum(a + d, 1e-300)
    singular = det <= (scale * scale) / DEGENERATE_CONDITION
    with np.errstate(divide="ignore", invalid="ignore"):
        trace = np.where(singular, np.inf, (a + d) / np.where(singular, 1.0, det))
    return np.asarray(trace, dtype=np.float64)


def _units(points: FloatArray, anchors: FloatArray) -> tuple[FloatArray, FloatArray]:
    delta = points[:, None, :] - anchors
    distance = np.hypot(delta[..., 0], delta[..., 1])
    unit = delta / np.maximum(distance, 1e-12)[..., None]
    return unit, distance


def gdop(points_xy: npt.ArrayLike, anchors_xy: npt.ArrayLike) -> FloatArray:
    """GDOP (m,) at each point (``inf`` where the geometry is degenerate)."""
    points, anchors = _anchors_per_point(points_xy, anchors_xy)
    unit, _ = _units(points, anchors)
    normal = np.einsum("mni,mnj->mij", unit, unit)
    return np.asarray(np.sqrt(_inverse_trace(normal)), dtype=np.float64)


def range_fisher_information(
    range_m: npt.ArrayLike, sigma0_m: float, sigma_per_m: float
) -> FloatArray:
    """(1 + 2k^2) / sigma(r)^2 with sigma(r) = sigma0 + k r: the Fisher information one
    Gaussian range of spread sigma(r) carries about its own length r (the 2k^2 is the
    information in the spread, which also depends on r). Shaped like ``range_m``."""
    sigma = np.maximum(sigma0_m + sigma_per_m * np.asarray(range_m, dtype=np.float64), 1e-9)
    scale = (1.0 + 2.0 * sigma_per_m * sigma_per_m) / (sigma * sigma)
    return np.asarray(scale, dtype=np.float64)


def range_information(
    points_xy: npt.ArrayLike,
    anchors_xy: npt.ArrayLike,
    sigma0_m: float,
    sigma_per_m: float,
    height_m: npt.ArrayLike | None = None,
) -> FloatArray:
    """Fisher information (m, 2, 2) about the point's (x, y) of one range to each anchor.

    ``height_m`` (n,): each anchor's height above the receiver. The range is then the 3-D
    distance r = sqrt(d^2 + h^2) and dr/d(x, y) = (x - a) / r: a high anchor tells less
    about the floor position than one at the receiver's height.
    """
    points, anchors = _anchors_per_point(points_xy, anchors_xy)
    delta = points[:, None, :] - anchors
    flat = np.hypot(delta[..., 0], delta[..., 1])
    if height_m is None:
        distance = flat
    else:
        heights = np.asarray(height_m, dtype=np.float64)
        distance = np.sqrt(flat * flat + heights * heights)
    gradient = delta / np.maximum(distance, 1e-12)[..., None]
    scale = range_fisher_information(distance, sigma0_m, sigma_per_m)
    return np.asarray(np.einsum("mn,mni,mnj->mij", scale, gradient, gradient), dtype=np.float64)


def crb_m(
    points_xy: npt.ArrayLike, anchors_xy: npt.ArrayLike, sigma0_m: float, sigma_per_m: float
) -> FloatArray:
    """sqrt(trace(J^-1)) (m,): the bound on the rms position error of an unbiased fix."""
    information = range_information(points_xy, anchors_xy, sigma0_m, sigma_per_m)
    return np.asarray(np.sqrt(_inverse_trace(information)), dtype=np.float64)


def lateration_residual(
    estimate_xy: npt.ArrayLike, anchors_xy: npt.ArrayLike, ranges_m: npt.ArrayLike
) -> FloatArray:
    """sum_i (d_i - |z~ - a_i|)^2 (m,): the value lateration minimises, at ``estimate_xy``."""
    points, anchors = _anchors_per_point(estimate_xy, anchors_xy)
    _, distance = _units(points, anchors)
    ranges = np.broadcast_to(np.asarray(ranges_m, dtype=np.float64), distance.shape)
    return np.asarray(np.sum((ranges - distance) ** 2, axis=-1), dtype=np.float64)


def reflect(
    points_xy: npt.ArrayLike, line_a_xy: npt.ArrayLike, line_b_xy: npt.ArrayLike
) -> FloatArray:
    """``points_xy`` (m, 2) mirrored in the line through ``line_a``, ``line_b`` ((2,) or (m, 2))."""
    points = np.asarray(points_xy, dtype=np.float64).reshape(-1, 2)
    a = np.broadcast_to(np.asarray(line_a_xy, dtype=np.float64), points.shape)
    b = np.broadcast_to(np.asarray(line_b_xy, dtype=np.float64), points.shape)
    direction = b - a
    length2 = np.maximum(np.sum(direction * direction, axis=1), 1e-300)
    t = np.sum((points - a) * direction, axis=1) / length2
    foot = a + t[:, None] * direction
    return np.asarray(2.0 * foot - points, dtype=np.float64)


def flip_uncertainty(
    points_xy: npt.ArrayLike, line_a_xy: npt.ArrayLike, line_b_xy: npt.ArrayLike
) -> FloatArray:
    """|z - z'| (m,): how far the fix jumps when it flips across the line of two anchors."""
    points = np.asarray(points_xy, dtype=np.float64).reshape(-1, 2)
    mirrored = reflect(points, line_a_xy, line_b_xy)
    return np.asarray(np.hypot(*(points - mirrored).T), dtype=np.float64)


def noise_resilience(
    points_xy: npt.ArrayLike,
    third_xy: npt.ArrayLike,
    line_a_xy: npt.ArrayLike,
    line_b_xy: npt.ArrayLike,
) -> FloatArray:
    """nr (m,) of anchor ``third`` for nodes at ``points_xy``, the other two anchors fixed."""
    points = np.asarray(points_xy, dtype=np.float64).reshape(-1, 2)
    third = np.broadcast_to(np.asarray(third_xy, dtype=np.float64), points.shape)
    mirrored = reflect(points, line_a_xy, line_b_xy)
    here = np.hypot(*(points - third).T)
    there = np.hypot(*(mirrored - third).T)
    return np.asarray(np.abs(here - there), dtype=np.float64)


def point_resilience(points_xy: npt.ArrayLike, anchors_xy: npt.ArrayLike) -> FloatArray:
    """min over anchor pairs of the best third anchor's nr (m,); 0 with fewer than 3 anchors."""
    points, anchors = _anchors_per_point(points_xy, anchors_xy)
    n = anchors.shape[1]
    if n < 3:
        return np.zeros(points.shape[0])
    worst = np.full(points.shape[0], np.inf)
    for j, k in itertools.combinations(range(n), 2):
        mirrored = reflect(points, anchors[:, j], anchors[:, k])
        best = np.zeros(points.shape[0])
        for i in range(n):
            if i in (j, k):
                continue
            here = np.hypot(*(points - anchors[:, i]).T)
            there = np.hypot(*(mirrored - anchors[:, i]).T)
            best = np.maximum(best, np.abs(here - there))
        worst = np.minimum(worst, best)
    return np.asarray(worst, dtype=np.float64)


def orthocenter(triangle_xy: npt.ArrayLike) -> FloatArray:
    """The intersection of the altitudes of a triangle (3, 2)."""
    a, b, c = np.asarray(triangle_xy, dtype=np.float64).reshape(3, 2)
    # (h - a) . (b - c) = 0 and (h - b) . (a - c) = 0
    matrix = np.array([b - c, a - c])
    rhs = np.array([np.dot(a, b - c), np.dot(b, a - c)])
    return np.asarray(np.linalg.solve(matrix, rhs), dtype=np.float64)


def resilience_target(
    node_xy: npt.ArrayLike,
    anchor_xy: npt.ArrayLike,
    line_a_xy: npt.ArrayLike,
    line_b_xy: npt.ArrayLike,
) -> FloatArray:
    """Where the paper's mass-spring pulls anchor ``anchor`` (the others fixed), per node (m, 2).

    nr is largest anywhere on the line (z, z') outside [z, z']: the target is the anchor's
    projection on that line, or z itself when the projection falls between z and z'.
    """
    nodes = np.asarray(node_xy, dtype=np.float64).reshape(-1, 2)
    anchor = np.asarray(anchor_xy, dtype=np.float64).reshape(2)
    mirrored = reflect(nodes, line_a_xy, line_b_xy)
    direction = mirrored - nodes
    length2 = np.sum(direction * direction, axis=1)
    on_line = length2 < 1e-18
    safe = np.where(on_line, 1.0, length2)
    t = np.sum((anchor - nodes) * direction, axis=1) / safe
    projection = nodes + t[:, None] * direction
    between = (t > 0.0) & (t < 1.0)
    target = np.where(between[:, None], nodes, projection)
    # z on the anchors' line: z' = z, nr is 0 everywhere and the anchor has nowhere to go.
    return np.asarray(np.where(on_line[:, None], anchor, target), dtype=np.float64)


def mass_spring(
    nodes_xy: npt.ArrayLike,
    anchors_xy: npt.ArrayLike,
    steps: int = 2000,
    gain: float = 0.05,
) -> tuple[FloatArray, FloatArray]:
    """The paper's anchor relaxation (section 5): each step moves every anchor a fraction
    ``gain`` towards the mean of its targets over all nodes (force k|a_i - a_im|).

    Returns the final anchors (3, 2) and the trajectory (steps + 1, 3, 2).
    """
    nodes = np.asarray(nodes_xy, dtype=np.float64).reshape(-1, 2)
    anchors = np.array(anchors_xy, dtype=np.float64).reshape(3, 2)
    trajectory = np.empty((steps + 1, 3, 2))
    trajectory[0] = anchors
    for step in range(steps):
        targets = np.empty_like(anchors)
        for i in range(3):
            j, k = [other for other in range(3) if other != i]
            targets[i] = resilience_target(nodes, anchors[i], anchors[j], anchors[k]).mean(axis=0)
        anchors = anchors + gain * (targets - anchors)
        trajectory[step + 1] = anchors
    return anchors, trajectory
