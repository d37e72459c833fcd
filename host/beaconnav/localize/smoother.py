"""Smoothing a recorded run with GTSAM: batch (Levenberg-Marquardt), causal iSAM2 and
fixed-lag (iSAM2 marginalising poses older than the lag).

The factor graph:

* one Pose2 node per range arrival time (ranges with the same stamp share it), and one at
  the first odometry when the robot drives before its first range (the start pose's prior
  belongs there);
* between consecutive nodes a ``BetweenFactorPose2`` with the odometry composed in between
  and its covariance from the localiser's odometry model (the alpha variances of each step
  mapped to (dx, dy, dtheta), rotated into the first node's frame and summed, with a floor);
* per range a range factor with a robust kernel (Huber or Cauchy at ``robust_k`` sigmas,
  sigma = the range's own or the noise model's at the measured range): GTSAM's
  ``RangeFactor2D`` to a Point2 beacon, or, with slant ranges (beacon and receiver heights) or
  self-calibration, a factor ``z = scale * |pose - beacon|_3D + offset_b``;
* beacons are Point2 variables with a prior at their deployed position: tight (1e-4 m) when
  the deployment is trusted, ``beacon_prior_sigma_m`` for range-only SLAM (the as-built
  survey: where are the beacons really?);
* with ``calibrate``: a range scale (prior 1 +- ``scale_prior_sigma``) and one offset per
  beacon (prior 0 +- ``offset_prior_sigma_m``), estimated jointly with the path;
* a prior on the first pose (the given start, or the first estimate of the initial values).

Initial values come from the caller (the particle filter's poses, or dead reckoning from a
start pose). :func:`smooth_batch` optimises everything at once; :func:`smooth_isam2` adds
node by node and reports each pose as estimated when it was added (a causal baseline);
:func:`smooth_fixed_lag` reports each pose a lag after it and marginalises it then (bounded
memory: on-line smoothing with a delay).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import SupportsFloat, SupportsIndex, SupportsInt

import gtsam
import numpy as np

from beaconnav._types import FloatArray
from beaconnav.ingest.events import Event, OdometryEvent, RangeEvent
from beaconnav.localize.coverage import BeaconTable
from beaconnav.localize.motion import OdometryNoise, accumulate
from beaconnav.localize.sensor import RangeNoise

ROBUST_KERNELS = ("huber", "cauchy", "none")


@dataclass(frozen=True)
class SmootherOptions:
    robust: str = "huber"
    #: Kernel threshold in sigmas.
    robust_k: float = 1.345
    start_sigma_m: float = 0.05
    start_sigma_rad: float = math.radians(5.0)
    #: None: beacons where the deployment says (1e-4 m); a number: range-only SLAM.
    beacon_prior_sigma_m: float | None = None
    #: Range-only SLAM: after a first fit, beacons further than this from the deployment
    #: (once the fit's beacons are aligned rigidly to the deployment's consistent majority)
    #: lose their prior and the fit is repeated: the beacons that agree hold the frame, a
    #: moved one cannot drag it. None: one fit.
    survey_inlier_m: float | None = 0.15
    calibrate: bool = False
    scale_prior_sigma: float = 0.1
    offset_prior_sigma_m: float = 0.2
    #: Odometry between-factor floors (odometry never claims better than this per step).
    min_odometry_sigma_m: float = 0.001
    min_odometry_sigma_rad: float = 0.001
    max_iterations: int = 100

    def __post_init__(self) -> None:
        if self.robust not in ROBUST_KERNELS:
            raise ValueError(f"robust kernel {self.robust!r} is not one of {ROBUST_KERNELS}")


@dataclass(frozen=True)
class Node:
    t_s: float
    #: Robot-frame motion from the previous node (zero for the first).
    increment: tuple[float, float, float]
    covariance: FloatArray
    #: (beacon index, range_m, sigma_m)
    ranges: tuple[tuple[int, float, float], ...]


@dataclass
class SmoothResult:
    times_s: FloatArray
    poses: FloatArray  # (K, 3) x_m, y_m, theta_rad
    beacons_xy: FloatArray  # (B, 2)
    scale: float = 1.0
    offsets_m: FloatArray = field(default_factory=lambda: np.zeros(0))
    error_before: float = math.nan
    error_after: float = math.nan


def build_nodes(
    events: Iterable[Event],
    beacons: BeaconTable,
    noise: RangeNoise,
    odometry: OdometryNoise,
    calibrate: bool = False,
) -> tuple[list[Node], int]:
    """Nodes at range times with the odometry between them; returns (nodes, ranges skipped).

    With ``calibrate`` (the smoother estimates the scale) the ranges' sigma leaves the noise
    model's scale error out (:meth:`RangeNoise.hit_sigma_at`)."""
    sigma_at = noise.hit_sigma_at if calibrate else noise.sigma_at
    index = beacons.index_of()
    nodes: list[Node] = []
    pending: tuple[float, float, float] = (0.0, 0.0, 0.0)
    covariance = np.zeros((3, 3))
    current: list[tuple[int, float, float]] = []
    current_t: float | None = None
    skipped = 0

    def close() -> None:
        nonlocal pending, covariance, current, current_t
        if current_t is not None and current:
            nodes.append(Node(current_t, pending, covariance, tuple(current)))
            pending = (0.0, 0.0, 0.0)
            covariance = np.zeros((3, 3))
        current = []
        current_t = None

    for event in events:
        if isinstance(event, OdometryEvent):
            if not nodes and current_t is None and math.isfinite(event.t_s):
                # The robot drives before its first range: a node where it starts (no
                # ranges), so that the start pose's prior holds there and not at the first
                # range, metres further on.
                nodes.append(Node(event.t_s, (0.0, 0.0, 0.0), np.zeros((3, 3)), ()))
            if current_t is not None:
                close()
            step = (event.dx_m, event.dy_m, event.dtheta_rad)
            if not all(math.isfinite(v) for v in step):
                continue
            # Covariance of this step, rotated into the frame of the node it is counted from.
            pending, covariance = accumulate(pending, covariance, step, odometry)
        elif isinstance(event, RangeEvent):
            where = index.get(event.beacon_id)
            if where is None or not math.isfinite(event.range_m) or event.range_m < 0.0:
                skipped += 1
                continue
            if event.range_m > noise.z_max_m:
                skipped += 1
                continue
            if current_t is not None and event.t_s > current_t:
                close()
            sigma = event.sigma_m if event.sigma_m is not None else sigma_at(event.range_m)
            current.append((where, event.range_m, sigma))
            current_t = event.t_s
    close()
    return nodes, skipped


def dead_reckoning(start: tuple[float, float, float], nodes: Sequence[Node]) -> FloatArray:
    poses = np.zeros((len(nodes), 3))
    x, y, theta = start
    for k, node in enumerate(nodes):
        if k > 0:
            dx, dy, dtheta = node.increment
            x += math.cos(theta) * dx - math.sin(theta) * dy
            y += math.sin(theta) * dx + math.cos(theta) * dy
            theta += dtheta
        poses[k] = (x, y, theta)
    return poses


class _Graph:
    """Builds the factors; shared by the batch and the incremental smoother."""

    def __init__(
        self,
        beacons: BeaconTable,
        options: SmootherOptions,
        height_m: FloatArray | None,
        odometry_floor: tuple[float, float],
    ) -> None:
        self.beacons = beacons
        self.options = options
        self.height_m = height_m
        self.floor = odometry_floor
        self.X = gtsam.symbol_shorthand.X
        self.L = gtsam.symbol_shorthand.L
        self.S = gtsam.symbol_shorthand.S(0)
        self.O = gtsam.symbol_shorthand.O
        self.custom = options.calibrate or (height_m is not None and bool(np.any(height_m)))

    def _robust(self, sigma: float) -> gtsam.noiseModel.Base:
        base = gtsam.noiseModel.Isotropic.Sigma(1, sigma)
        if self.options.robust == "none":
            return base
        kernel = (
            gtsam.noiseModel.mEstimator.Huber.Create(self.options.robust_k)
            if self.options.robust == "huber"
            else gtsam.noiseModel.mEstimator.Cauchy.Create(self.options.robust_k)
        )
        return gtsam.noiseModel.Robust.Create(kernel, base)

    def beacon_factors(
        self,
        graph: gtsam.NonlinearFactorGraph,
        values: gtsam.Values,
        used: Iterable[int],
        moved: frozenset[int] = frozenset(),
    ) -> None:
        """Beacon variables and their priors; ``moved`` beacons (a survey's outliers) get a
        prior 100 times looser: it keeps them determined, not where the deployment says."""
        sigma = self.options.beacon_prior_sigma_m
        prior = gtsam.noiseModel.Isotropic.Sigma(2, 1e-4 if sigma is None else sigma)
        loose = gtsam.noiseModel.Isotropic.Sigma(2, 100.0 * (1e-4 if sigma is None else sigma))
        for b in used:
            point = np.array([float(self.beacons.x_m[b]), float(self.beacons.y_m[b])])
            graph.add(gtsam.PriorFactorPoint2(self.L(b), point, loose if b in moved else prior))
            values.insert(self.L(b), point)
            if self.options.calibrate:
                offset_prior = gtsam.noiseModel.Isotropic.Sigma(
                    1, self.options.offset_prior_sigma_m
                )
                graph.add(gtsam.PriorFactorVector(self.O(b), np.zeros(1), offset_prior))
                values.insert(self.O(b), np.zeros(1))

    def calibration_factors(self, graph: gtsam.NonlinearFactorGraph, values: gtsam.Values) -> None:
        if not self.options.calibrate:
            return
        prior = gtsam.noiseModel.Isotropic.Sigma(1, self.options.scale_prior_sigma)
        graph.add(gtsam.PriorFactorVector(self.S, np.ones(1), prior))
        values.insert(self.S, np.ones(1))

    def start_factor(self, graph: gtsam.NonlinearFactorGraph, pose: FloatArray) -> None:
        o = self.options
        noise = gtsam.noiseModel.Diagonal.Sigmas(
            np.array([o.start_sigma_m, o.start_sigma_m, o.start_sigma_rad])
        )
        graph.add(gtsam.PriorFactorPose2(self.X(0), gtsam.Pose2(*pose), noise))

    def node_factors(self, graph: gtsam.NonlinearFactorGraph, k: int, node: Node) -> None:
        if k > 0:
            floor = np.diag([self.floor[0] ** 2, self.floor[0] ** 2, self.floor[1] ** 2])
            noise = gtsam.noiseModel.Gaussian.Covariance(node.covariance + floor)
            graph.add(
                gtsam.BetweenFactorPose2(
                    self.X(k - 1), self.X(k), gtsam.Pose2(*node.increment), noise
                )
            )
        for b, range_m, sigma in node.ranges:
            model = self._robust(sigma)
            if self.custom:
                graph.add(self._range_custom(k, b, range_m, model))
            else:
                graph.add(gtsam.RangeFactor2D(self.X(k), self.L(b), range_m, model))

    def _range_custom(
        self, k: int, b: int, range_m: float, model: gtsam.noiseModel.Base
    ) -> gtsam.CustomFactor:
        height = 0.0 if self.height_m is None else float(self.height_m[b])
        calibrate = self.options.calibrate
        keys = [self.X(k), self.L(b)] + ([self.S, self.O(b)] if calibrate else [])

        def error(
            factor: gtsam.CustomFactor, values: gtsam.Values, jacobians: list[FloatArray] | None
        ) -> FloatArray:
            pose = values.atPose2(keys[0])
            beacon = values.atPoint2(keys[1])
            scale = float(values.atVector(keys[2])[0]) if calibrate else 1.0
            offset = float(values.atVector(keys[3])[0]) if calibrate else 0.0
            dx = pose.x() - beacon[0]
            dy = pose.y() - beacon[1]
            distance = max(math.sqrt(dx * dx + dy * dy + height * height), 1e-9)
            if jacobians is not None:
                ux, uy = dx / distance, dy / distance
                c, s = math.cos(pose.theta()), math.sin(pose.theta())
                # Pose2 perturbations are in the body frame: d(position) = R d(body).
                jacobians[0] = np.array(
                    [[scale * (ux * c + uy * s), scale * (-ux * s + uy * c), 0.0]]
                )
                jacobians[1] = np.array([[-scale * ux, -scale * uy]])
                if calibrate:
                    jacobians[2] = np.array([[distance]])
                    jacobians[3] = np.array([[1.0]])
            return np.array([scale * distance + offset - range_m])

        return gtsam.CustomFactor(model, keys, error)

    def used_beacons(self, nodes: Sequence[Node]) -> list[int]:
        return sorted({b for node in nodes for b, _r, _s in node.ranges})

    def result(
        self,
        times: FloatArray,
        poses: FloatArray,
        estimate: gtsam.Values,
        used: Sequence[int],
    ) -> SmoothResult:
        beacons_xy = self.beacons.positions().copy()
        offsets = np.zeros(len(self.beacons))
        for b in used:
            point = estimate.atPoint2(self.L(b))
            beacons_xy[b] = (point[0], point[1])
            if self.options.calibrate:
                offsets[b] = float(estimate.atVector(self.O(b))[0])
        scale = float(estimate.atVector(self.S)[0]) if self.options.calibrate else 1.0
        return SmoothResult(times, poses, beacons_xy, scale, offsets)


def rigid_fit(source: FloatArray, target: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Least-squares rotation R and translation t with ``R @ source_i + t ~ target_i``."""
    a_mean, b_mean = source.mean(axis=0), target.mean(axis=0)
    h = (source - a_mean).T @ (target - b_mean)
    angle = math.atan2(h[0, 1] - h[1, 0], h[0, 0] + h[1, 1])
    rotation = np.array([[math.cos(angle), -math.sin(angle)], [math.sin(angle), math.cos(angle)]])
    return rotation, b_mean - rotation @ a_mean


def consistent_beacons(
    estimated: FloatArray, deployed: FloatArray, inlier_m: float
) -> tuple[list[int], FloatArray, FloatArray]:
    """The largest set of beacons (rows) whose estimated positions, moved rigidly, lie within
    ``inlier_m`` of the deployed ones, and that motion (R, t): every pair's alignment is tried,
    the one that brings the most beacons within reach wins (ties: the smaller squared
    residual), refined on those. Without a consistent majority (at least half, two or more),
    all of them."""
    count = len(estimated)
    if count < 3:
        return (list(range(count)), *rigid_fit(estimated, deployed))
    best: tuple[int, float, list[int]] = (0, math.inf, list(range(count)))
    for i in range(count):
        for j in range(i + 1, count):
            if np.hypot(*(deployed[i] - deployed[j])) < 2.0 * inlier_m:
                continue
            rotation, shift = rigid_fit(estimated[[i, j]], deployed[[i, j]])
            residual = np.hypot(*(estimated @ rotation.T + shift - deployed).T)
            inliers = [b for b in range(count) if residual[b] <= inlier_m]
            if len(inliers) >= 2:
                rotation, shift = rigid_fit(estimated[inliers], deployed[inliers])
                residual = np.hypot(*(estimated @ rotation.T + shift - deployed).T)
                inliers = [b for b in range(count) if residual[b] <= inlier_m]
            key = (len(inliers), float(np.sum(residual[inliers] ** 2)))
            if key[0] > best[0] or (key[0] == best[0] and key[1] < best[1]):
                best = (key[0], key[1], inliers)
    keep = best[2]
    if 2 * len(keep) < count or len(keep) < 2:
        keep = list(range(count))  # no consistent majority: nothing to hold the frame with
    return (keep, *rigid_fit(estimated[keep], deployed[keep]))


def _moved_rigidly(
    values: gtsam.Values,
    rotation: FloatArray,
    shift: FloatArray,
    poses: Iterable[int],
    points: Iterable[int],
) -> gtsam.Values:
    """``values`` with the poses and points at those keys moved by (R, t); others as they are."""
    angle = math.atan2(rotation[1, 0], rotation[0, 0])
    moved = gtsam.Values(values)
    for key in poses:
        pose = values.atPose2(key)
        x, y = rotation @ np.array([pose.x(), pose.y()]) + shift
        moved.update(key, gtsam.Pose2(float(x), float(y), pose.theta() + angle))
    for key in points:
        moved.update(key, rotation @ values.atPoint2(key) + shift)
    return moved


def smooth_batch(
    nodes: Sequence[Node],
    beacons: BeaconTable,
    initial: FloatArray,
    options: SmootherOptions | None = None,
    height_m: FloatArray | None = None,
) -> SmoothResult:
    """All nodes at once; ``initial`` is ``(K, 3)`` start values (its first row the prior).

    A survey (``beacon_prior_sigma_m``) with ``survey_inlier_m`` is fitted twice when the
    first fit's beacons do not all agree with the deployment: the ranges and the odometry do
    not change under a rigid motion of the whole map, so the frame is held only by the
    beacons' priors, and with all of them one moved beacon drags the others (and the path) a
    share of its displacement. The second fit keeps the priors of the consistent majority
    (:func:`consistent_beacons`) and starts from the first."""
    opts = options if options is not None else SmootherOptions()
    graph_builder = _Graph(
        beacons, opts, height_m, (opts.min_odometry_sigma_m, opts.min_odometry_sigma_rad)
    )
    params = gtsam.LevenbergMarquardtParams()
    params.setMaxIterations(opts.max_iterations)
    used = graph_builder.used_beacons(nodes)

    def build(moved: frozenset[int]) -> tuple[gtsam.NonlinearFactorGraph, gtsam.Values]:
        graph = gtsam.NonlinearFactorGraph()
        values = gtsam.Values()
        graph_builder.beacon_factors(graph, values, used, moved)
        graph_builder.calibration_factors(graph, values)
        graph_builder.start_factor(graph, initial[0])
        for k, node in enumerate(nodes):
            graph_builder.node_factors(graph, k, node)
            values.insert(graph_builder.X(k), gtsam.Pose2(*initial[k]))
        return graph, values

    graph, values = build(frozenset())
    before = graph.error(values)
    estimate = gtsam.LevenbergMarquardtOptimizer(graph, values, params).optimize()
    if opts.beacon_prior_sigma_m is not None and opts.survey_inlier_m is not None:
        estimated = np.array([estimate.atPoint2(graph_builder.L(b)) for b in used]).reshape(-1, 2)
        deployed = beacons.positions()[used]
        keep, rotation, shift = consistent_beacons(estimated, deployed, opts.survey_inlier_m)
        moved = frozenset(used[i] for i in range(len(used)) if i not in keep)
        if moved:
            # Moved onto the majority's frame first: the optimiser alone would stop long
            # before it got there (the frame's cost is tiny beside the ranges').
            aligned = _moved_rigidly(
                estimate,
                rotation,
                shift,
                [graph_builder.X(k) for k in range(len(nodes))],
                [graph_builder.L(b) for b in used],
            )
            graph, _values = build(moved)
            estimate = gtsam.LevenbergMarquardtOptimizer(graph, aligned, params).optimize()
    poses = np.array(
        [
            (p.x(), p.y(), p.theta())
            for p in (estimate.atPose2(graph_builder.X(k)) for k in range(len(nodes)))
        ]
    ).reshape(-1, 3)
    times = np.array([node.t_s for node in nodes])
    result = graph_builder.result(times, poses, estimate, used)
    result.error_before = float(before)
    result.error_after = float(graph.error(estimate))
    return result


def smooth_isam2(
    nodes: Sequence[Node],
    beacons: BeaconTable,
    start: FloatArray,
    options: SmootherOptions | None = None,
    height_m: FloatArray | None = None,
    initial: FloatArray | None = None,
) -> SmoothResult:
    """Causal: node k's pose as iSAM2 estimates it right after node k is added.

    New poses start at the previous estimate composed with the odometry (or at ``initial``
    rows when given).
    """
    opts = options if options is not None else SmootherOptions()
    graph_builder = _Graph(
        beacons, opts, height_m, (opts.min_odometry_sigma_m, opts.min_odometry_sigma_rad)
    )
    params = gtsam.ISAM2Params()
    isam = gtsam.ISAM2(params)
    seen: set[int] = set()
    poses = np.zeros((len(nodes), 3))
    previous = gtsam.Pose2(*start)
    for k, node in enumerate(nodes):
        graph = gtsam.NonlinearFactorGraph()
        values = gtsam.Values()
        if k == 0:
            graph_builder.calibration_factors(graph, values)
            graph_builder.start_factor(graph, start)
        fresh = sorted({b for b, _r, _s in node.ranges} - seen)
        graph_builder.beacon_factors(graph, values, fresh)
        seen.update(fresh)
        graph_builder.node_factors(graph, k, node)
        guess = (
            gtsam.Pose2(*initial[k])
            if initial is not None
            else (previous if k == 0 else previous.compose(gtsam.Pose2(*node.increment)))
        )
        values.insert(graph_builder.X(k), guess)
        isam.update(graph, values)
        current = isam.calculateEstimatePose2(graph_builder.X(k))
        poses[k] = (current.x(), current.y(), current.theta())
        previous = current
    estimate = isam.calculateEstimate()
    times = np.array([node.t_s for node in nodes])
    return graph_builder.result(times, poses, estimate, sorted(seen))


def smooth_fixed_lag(
    nodes: Sequence[Node],
    beacons: BeaconTable,
    start: FloatArray,
    lag_s: float,
    options: SmootherOptions | None = None,
    height_m: FloatArray | None = None,
) -> SmoothResult:
    """Fixed-lag smoothing with GTSAM's ``IncrementalFixedLagSmoother`` (iSAM2 that
    marginalises poses older than ``lag_s``): node k's pose as estimated ``lag_s`` after it,
    when every range within the lag has been used and before it is marginalised. Memory and
    time per node stay bounded however long the run; the result lies between iSAM2's causal
    estimate (lag 0) and the batch smoother (lag longer than the run).

    Beacons, the range scale and the offsets never leave the window (their timestamps are
    renewed with every node), so a survey or a calibration keeps all the evidence.
    """
    if not lag_s > 0.0:
        raise ValueError("lag_s must be > 0")
    opts = options if options is not None else SmootherOptions()
    graph_builder = _Graph(
        beacons, opts, height_m, (opts.min_odometry_sigma_m, opts.min_odometry_sigma_rad)
    )
    smoother = gtsam.IncrementalFixedLagSmoother(lag_s)
    static: list[int] = []
    seen: set[int] = set()
    poses = np.zeros((len(nodes), 3))
    reported = 0
    previous = gtsam.Pose2(*start)
    for k, node in enumerate(nodes):
        # Poses about to leave the window: report them as they are now.
        while reported < k and nodes[reported].t_s < node.t_s - lag_s:
            pose = smoother.calculateEstimatePose2(graph_builder.X(reported))
            poses[reported] = (pose.x(), pose.y(), pose.theta())
            reported += 1
        graph = gtsam.NonlinearFactorGraph()
        values = gtsam.Values()
        if k == 0:
            graph_builder.calibration_factors(graph, values)
            graph_builder.start_factor(graph, start)
            if opts.calibrate:
                static.append(graph_builder.S)
        fresh = sorted({b for b, _r, _s in node.ranges} - seen)
        graph_builder.beacon_factors(graph, values, fresh)
        seen.update(fresh)
        for b in fresh:
            static.append(graph_builder.L(b))
            if opts.calibrate:
                static.append(graph_builder.O(b))
        graph_builder.node_factors(graph, k, node)
        guess = previous if k == 0 else previous.compose(gtsam.Pose2(*node.increment))
        values.insert(graph_builder.X(k), guess)
        stamps: dict[SupportsInt | SupportsIndex, SupportsFloat | SupportsIndex] = {
            key: node.t_s for key in static
        }
        stamps[graph_builder.X(k)] = node.t_s
        smoother.update(graph, values, stamps)
        previous = smoother.calculateEstimatePose2(graph_builder.X(k))
    for j in range(reported, len(nodes)):
        pose = smoother.calculateEstimatePose2(graph_builder.X(j))
        poses[j] = (pose.x(), pose.y(), pose.theta())
    estimate = smoother.calculateEstimate()
    times = np.array([node.t_s for node in nodes])
    return graph_builder.result(times, poses, estimate, sorted(seen))
