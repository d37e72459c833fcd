"""The localisation-aware objective: predicted position uncertainty along the ordered route.

The placement paper scores a placement by coverage classes at weighted samples; what the robot
experiences is different: between range fixes it dead-reckons, and its error grows with the
distance since the last good fix. This module predicts that error with an EKF covariance
recursion (the expected-information form of the posterior Cramér-Rao bound) along the route
*in the path file's order*:

* **State** ``(x, y, theta)``; starts with ``initial_sigma_m`` / ``initial_sigma_rad``
  (the robot is docked at the first waypoint, as in the demo).
* **Motion** between consecutive samples, with the odometry model of
  :mod:`beaconnav.motion` (the alphas the simulator draws from and the filter assumes):
  the robot turns in place to the new heading (``turn_rate_dps``), then drives the sample
  spacing straight at ``speed_mps``; odometry arrives at ``odometry_hz``, so a step is
  ``dt * odometry_hz`` increments, each with the model's variances
  (rot1, trans, rot2 -> world frame through the motion Jacobians).
* **Ranges**: the robot board pings the scheduled beacons in round robin, one per
  ``slot_s`` (the protocol's ``slot_us``), at most ``MAX_SCHEDULED_BEACONS`` per cycle
  (CONFIG ``beacon_ids``). A beacon is therefore pinged ``dt / (n_scheduled * slot_s)`` times
  during a step of ``dt`` seconds; where it is heard (the one coverage model and line of sight
  of :mod:`beaconnav.geometry`, through the problem's ``covers`` matrix) each ping adds the
  range information ``p_clean * (1 + 2 k^2) / sigma(r)^2 * u u^T`` with ``u`` the unit vector
  from the beacon and ``sigma(r) = range_sigma0_m + k r``, ``k = range_sigma_per_m`` (the
  localiser's form and SRF04 defaults; the one term,
  :func:`beaconnav.geometry.anchors.range_fisher_information`). ``p_clean`` is the share
  of heard pings that give a usable range (dropouts, outliers and NLOS echoes give none).
* **Score** of sample ``j``: ``e_j = w_j * sqrt(P_xx + P_yy)`` after the update, the predicted
  RMS position error times the path file's weight ``w(x)`` (a weight of 3 at a docking station
  asks for a third of the error there). The objective is the worst ``e_j`` along the route
  (``quantile`` 1.0; a lower quantile, by route length, ignores the worst few spots); ties are
  broken by the length-weighted mean of ``e_j``.

The number is a *prediction of the filter's achievable accuracy*, not of a particular run:
it assumes the filter tracks (no global ambiguity) and ignores outliers beyond ``p_clean``.

Blind stretches: a sample no chosen beacon covers is *blind*; the longest run of consecutive
blind samples (by route length) is the "longest stretch of route without a range". ``place
--max-blind-m`` makes it a constraint (the search treats a violation as worse than any
uncertainty; :mod:`beaconnav.placement.blind` decides feasibility exactly with a MILP).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from beaconnav._types import BoolArray, FloatArray, Int8Array, IntArray
from beaconnav.errors import BeaconnavError
from beaconnav.geometry import wrap_angle
from beaconnav.geometry.anchors import range_fisher_information
from beaconnav.motion import OdometryNoise
from beaconnav.protocol.constants import TIMING_DEFAULT_SLOT_US

#: CONFIG ``beacon_ids`` has 8 slots (protocol/spec.yaml): a board pings at most 8 beacons.
MAX_SCHEDULED_BEACONS = 8
#: Samples per chunk of a batch evaluation (bounds the working memory of a swap scan).
BATCH_CHUNK = 2048
#: Relative tolerance under which two objective values count as equal (ties -> the mean).
TIE_RTOL = 1e-9


@dataclass(frozen=True)
class RouteModel:
    """What the robot does along the route and what the filter makes of the ranges."""

    speed_mps: float = 0.3
    turn_rate_dps: float = 90.0
    odometry_hz: float = 50.0
    odometry: OdometryNoise = field(default_factory=OdometryNoise)
    slot_s: float = TIMING_DEFAULT_SLOT_US / 1e6
    range_sigma0_m: float = 0.01
    range_sigma_per_m: float = 0.002
    p_clean: float = 0.9
    initial_sigma_m: float = 0.05
    initial_sigma_rad: float = math.radians(5.0)  # the localiser's docked start: 5 cm, 5 deg
    quantile: float = 1.0

    def check(self) -> None:
        positive = ("speed_mps", "turn_rate_dps", "odometry_hz", "slot_s")
        for name in positive:
            value = float(getattr(self, name))
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"route model {name} must be a positive number, not {value}")
        for name in ("range_sigma0_m", "range_sigma_per_m", "initial_sigma_m", "initial_sigma_rad"):
            value = float(getattr(self, name))
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"route model {name} must be >= 0, not {value}")
        if self.range_sigma0_m <= 0 and self.range_sigma_per_m <= 0:
            raise ValueError("route model range sigma must be positive somewhere")
        if not 0 < self.p_clean <= 1:
            raise ValueError(f"route model p_clean must be in (0, 1], not {self.p_clean}")
        if not 0 < self.quantile <= 1:
            raise ValueError(f"route model quantile must be in (0, 1], not {self.quantile}")
        self.odometry.check()


@dataclass(frozen=True)
class RouteScore:
    """One placement's predicted accuracy along the route."""

    worst_m: float  # the objective: worst (or quantile of) weighted uncertainty e_j
    mean_m: float  # length-weighted mean of e_j (the tie-breaker)
    longest_blind_m: float  # longest run of route no chosen beacon hears
    blind_fraction: float  # share of the route length no chosen beacon hears
    sigma_m: FloatArray  # (s,) predicted RMS position error per sample (unweighted)


@dataclass(frozen=True)
class RouteProblem:
    """Everything the recursion needs, precomputed once per (problem, route model, n).

    ``info[i, j]`` is the range information (xx, xy, yy) one *step* at sample ``j`` gets
    from candidate ``i`` when ``n`` beacons are scheduled (zero where ``i`` is not heard).
    ``process[j]`` is the odometry noise (6 unique entries of the 3x3 covariance) and
    ``step_m[j]``, ``heading_rad[j]`` the straight motion into sample ``j``.
    """

    covers: BoolArray  # (k, s)
    info: FloatArray  # (k, s, 3)
    step_m: FloatArray  # (s,)
    heading_rad: FloatArray  # (s,)
    process: FloatArray  # (s, 6): xx, xy, xt, yy, yt, tt
    weight: FloatArray  # (s,) w(x_j), path weight without ds
    length_m: FloatArray  # (s,) ds_j
    initial: FloatArray  # (6,)
    quantile: float
    first_heard: IntArray  # (k,) first sample each candidate covers (s if none)
    #: The search's layouts: ``info`` by sample, (s, k + 1, 3), and ``covers`` as int8,
    #: (k + 1, s), each with a last all-zero row for "no beacon".
    info_by_sample: FloatArray
    covers_i8: Int8Array


def n_scheduled(n_beacons: int) -> int:
    return max(1, min(int(n_beacons), MAX_SCHEDULED_BEACONS))


def route_problem(
    covers: BoolArray,
    candidate_xy: FloatArray,
    sample_xy: FloatArray,
    sample_w: FloatArray,
    sample_length_m: FloatArray,
    n_beacons: int,
    model: RouteModel | None = None,
) -> RouteProblem:
    """Precompute the recursion's inputs for placements of ``n_beacons`` beacons."""
    model = model or RouteModel()
    model.check()
    covers = np.asarray(covers, dtype=bool)
    s = covers.shape[1]
    samples = np.asarray(sample_xy, dtype=np.float64).reshape(s, 2)
    delta = np.diff(samples, axis=0, prepend=samples[:1])
    step_m = np.hypot(delta[:, 0], delta[:, 1])
    heading = np.arctan2(delta[:, 1], delta[:, 0])
    if s > 1:
        heading[0] = heading[1]
    # A zero-length step keeps the previous heading.
    for j in range(1, s):
        if step_m[j] < 1e-12:
            heading[j] = heading[j - 1]
    turn = np.zeros(s)
    turn[1:] = np.abs(wrap_angle(np.diff(heading)))
    dt_s = step_m / model.speed_mps + turn / math.radians(model.turn_rate_dps)
    process = _process_noise(step_m, heading, turn, dt_s, model)
    # Pings of each scheduled beacon during the step into sample j.
    pings = dt_s / (n_scheduled(n_beacons) * model.slot_s)
    offsets = samples[None, :, :] - np.asarray(candidate_xy, dtype=np.float64)[:, None, :]
    range_m = np.hypot(offsets[..., 0], offsets[..., 1])
    safe = np.maximum(range_m, 1e-6)
    ux, uy = offsets[..., 0] / safe, offsets[..., 1] / safe
    per_range = range_fisher_information(range_m, model.range_sigma0_m, model.range_sigma_per_m)
    gain = np.where(covers, model.p_clean * pings[None, :] * per_range, 0.0)
    info = np.stack([gain * ux * ux, gain * ux * uy, gain * uy * uy], axis=-1)
    any_heard = covers.any(axis=1)
    first_heard = np.where(any_heard, np.argmax(covers, axis=1), s).astype(np.int64)
    var_xy, var_t = model.initial_sigma_m**2, model.initial_sigma_rad**2
    return RouteProblem(
        covers=covers,
        info=info,
        step_m=step_m,
        heading_rad=heading,
        process=process,
        weight=np.asarray(sample_w, dtype=np.float64).reshape(s),
        length_m=np.asarray(sample_length_m, dtype=np.float64).reshape(s),
        initial=np.array([var_xy, 0.0, 0.0, var_xy, 0.0, var_t]),
        quantile=float(model.quantile),
        first_heard=first_heard,
        info_by_sample=np.ascontiguousarray(
            np.concatenate([info, np.zeros((1, s, 3))]).transpose(1, 0, 2)
        ),
        covers_i8=np.concatenate([covers, np.zeros((1, s), dtype=bool)]).astype(np.int8),
    )


def _process_noise(
    step_m: FloatArray, heading: FloatArray, turn: FloatArray, dt_s: FloatArray, model: RouteModel
) -> FloatArray:
    """Odometry noise of each step (6 unique entries), summed over its increments.

    A turn in place of ``turn`` radians in ``n_turn`` increments adds ``alpha1 * rot^2`` to the
    heading and ``alpha4 * rot^2`` along it per increment; a straight run of ``step`` metres in
    ``n_move`` increments adds ``alpha3 * t^2`` along the heading and ``alpha2 * t^2`` to each
    rotation (rot1 moves the position sideways by ``t * rot1``).
    """
    a = model.odometry
    turn_s = turn / math.radians(model.turn_rate_dps)
    n_turn = np.maximum(1.0, np.round(turn_s * model.odometry_hz))
    n_move = np.maximum(1.0, np.round((dt_s - turn_s) * model.odometry_hz))
    rot = turn / n_turn
    t = step_m / n_move
    var_heading = n_turn * a.alpha1 * rot**2 + n_move * 2.0 * a.alpha2 * t**2
    var_along = n_turn * a.alpha4 * rot**2 + n_move * a.alpha3 * t**2
    var_side = n_move * a.alpha2 * t**4  # t * rot1, rot1 ~ alpha2 * t^2
    # rot1's heading noise and the sideways shift it causes are correlated: cov = t * var(rot1)
    cov_side_heading = n_move * a.alpha2 * t**3
    c, s = np.cos(heading), np.sin(heading)
    out = np.empty((step_m.size, 6))
    out[:, 0] = var_along * c * c + var_side * s * s
    out[:, 1] = (var_along - var_side) * c * s
    out[:, 2] = -cov_side_heading * s
    out[:, 3] = var_along * s * s + var_side * c * c
    out[:, 4] = cov_side_heading * c
    out[:, 5] = var_heading
    return out


def inverse_sym3(p: FloatArray) -> FloatArray:
    """Inverse of symmetric 3x3 matrices given as (..., 6) unique entries (xx xy xt yy yt tt)."""
    a, b, c, d, e, f = (p[..., i] for i in range(6))
    c00 = d * f - e * e
    c01 = c * e - b * f
    c02 = b * e - c * d
    c11 = a * f - c * c
    c12 = b * c - a * e
    c22 = a * d - b * b
    det = a * c00 + b * c01 + c * c02
    inv_det = 1.0 / det
    return np.stack([c00, c01, c02, c11, c12, c22], axis=-1) * inv_det[..., None]


def sigma_along_route(
    rp: RouteProblem, info: FloatArray, start: FloatArray | None = None
) -> FloatArray:
    """Predicted RMS position error per sample for a batch of placements.

    ``info`` is (b, s, 3): the summed range information of each placement at each sample.
    Returns (b, s).
    """
    b, s, _ = info.shape
    p = np.broadcast_to(rp.initial if start is None else start, (b, 6)).copy()
    out = np.empty((b, s))
    for j in range(s):
        if j > 0:
            p = predict(p, rp.step_m[j], rp.heading_rad[j], rp.process[j])
        if rp.covers.shape[0] and np.any(info[:, j]):
            y = inverse_sym3(p)
            y[:, 0] += info[:, j, 0]
            y[:, 1] += info[:, j, 1]
            y[:, 3] += info[:, j, 2]
            p = inverse_sym3(y)
        out[:, j] = np.sqrt(np.maximum(p[:, 0] + p[:, 3], 0.0))
    return out


def predict(p: FloatArray, step_m: float, heading: float, q: FloatArray) -> FloatArray:
    """F P F^T + Q with F = [[1, 0, -step sin], [0, 1, step cos], [0, 0, 1]]."""
    fx = -step_m * math.sin(heading)
    fy = step_m * math.cos(heading)
    xx, xy, xt, yy, yt, tt = (p[:, i] for i in range(6))
    new = np.empty_like(p)
    new[:, 0] = xx + 2 * fx * xt + fx * fx * tt + q[0]
    new[:, 1] = xy + fx * yt + fy * xt + fx * fy * tt + q[1]
    new[:, 2] = xt + fx * tt + q[2]
    new[:, 3] = yy + 2 * fy * yt + fy * fy * tt + q[3]
    new[:, 4] = yt + fy * tt + q[4]
    new[:, 5] = tt + q[5]
    return new


def longest_blind_m(heard: BoolArray, length_m: FloatArray) -> FloatArray:
    """Longest run of unheard samples (by length) for a batch ``heard`` (b, s).

    With ``end[j]`` the route position where sample j's piece ends, a blind run ending at j
    started where the last heard piece before it ended: the run is ``end[j]`` minus the
    running maximum of ``end`` over heard samples (0 before any).
    """
    end = np.cumsum(length_m)
    last_heard_end = np.maximum.accumulate(np.where(heard, end[None, :], 0.0), axis=1)
    result: FloatArray = (end[None, :] - last_heard_end).max(axis=1, initial=0.0)
    return result


def blind_stretches(heard: BoolArray, length_m: FloatArray) -> list[tuple[int, int, float]]:
    """Maximal runs of unheard samples: (first sample, last sample, length in m)."""
    blind = ~np.asarray(heard, dtype=bool).reshape(-1)
    edges = np.diff(np.concatenate([[0], blind.astype(np.int8), [0]]))
    starts = np.flatnonzero(edges == 1)
    ends = np.flatnonzero(edges == -1) - 1
    return [
        (int(a), int(b), float(length_m[a : b + 1].sum()))
        for a, b in zip(starts, ends, strict=True)
    ]


def route_scores(rp: RouteProblem, sigma: FloatArray) -> tuple[FloatArray, FloatArray]:
    """(worst or quantile, length-weighted mean) of e_j = w_j sigma_j per batch row."""
    e = sigma * rp.weight[None, :]
    total = float(rp.length_m.sum())
    mean = (e @ rp.length_m) / total if total > 0 else e.mean(axis=1)
    if rp.quantile >= 1.0:
        worst: FloatArray = e.max(axis=1)
        return worst, mean
    order = np.argsort(e, axis=1)
    lengths = rp.length_m[order]
    reached = np.cumsum(lengths, axis=1) >= rp.quantile * total - 1e-12
    pick = np.argmax(reached, axis=1)
    worst = np.take_along_axis(e, np.take_along_axis(order, pick[:, None], axis=1), axis=1)[:, 0]
    return worst, mean


def score_placement(rp: RouteProblem, chosen: IntArray | list[int]) -> RouteScore:
    index = np.asarray(chosen, dtype=np.int64).reshape(-1)
    info = rp.info[index].sum(axis=0)[None, :, :]
    sigma = sigma_along_route(rp, info)
    worst, mean = route_scores(rp, sigma)
    heard: BoolArray = np.asarray(rp.covers[index].any(axis=0), dtype=bool)
    total = float(rp.length_m.sum())
    blind = float(rp.length_m[~heard].sum()) / total if total > 0 else 0.0
    return RouteScore(
        worst_m=float(worst[0]),
        mean_m=float(mean[0]),
        longest_blind_m=float(longest_blind_m(heard[None, :], rp.length_m)[0]),
        blind_fraction=blind,
        sigma_m=sigma[0],
    )


def batch_keys(
    rp: RouteProblem, members: IntArray, max_blind_m: float | None
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """(blind violation in m, worst, mean) for a batch of placements ``members`` (b, n).

    Rows may contain -1 for "no beacon here" (a shorter placement). Evaluated in chunks.
    """
    b = members.shape[0]
    violation = np.zeros(b)
    worst = np.empty(b)
    mean = np.empty(b)
    for lo in range(0, b, BATCH_CHUNK):
        rows = members[lo : lo + BATCH_CHUNK]
        valid = rows >= 0
        safe = np.where(valid, rows, 0)
        info = (rp.info[safe] * valid[:, :, None, None]).sum(axis=1)
        sigma = sigma_along_route(rp, info)
        w, m = route_scores(rp, sigma)
        worst[lo : lo + rows.shape[0]] = w
        mean[lo : lo + rows.shape[0]] = m
        if max_blind_m is not None:
            heard = np.asarray((rp.covers[safe] & valid[:, :, None]).any(axis=1), dtype=bool)
            longest = longest_blind_m(heard, rp.length_m)
            violation[lo : lo + rows.shape[0]] = np.maximum(0.0, longest - max_blind_m)
    return violation, worst, mean


def best_of(violation: FloatArray, worst: FloatArray, mean: FloatArray) -> int:
    """Index of the lexicographically best (violation, worst, mean); worst compared with a
    relative tolerance so float noise does not hide a better mean."""
    v_best = violation.min()
    ok = violation <= v_best + 1e-9
    w_best = worst[ok].min()
    ok &= worst <= w_best * (1 + TIE_RTOL) + 1e-15
    candidates = np.flatnonzero(ok)
    return int(candidates[np.argmin(mean[candidates])])


def better(a: tuple[float, float, float], b: tuple[float, float, float]) -> bool:
    """Is key ``a`` strictly better than ``b`` (same order as :func:`best_of`)?"""
    if a[0] < b[0] - 1e-9:
        return True
    if a[0] > b[0] + 1e-9:
        return False
    if a[1] < b[1] * (1 - TIE_RTOL) - 1e-15:
        return True
    if a[1] > b[1] * (1 + TIE_RTOL) + 1e-15:
        return False
    return a[2] < b[2] * (1 - TIE_RTOL) - 1e-15


def check_max_blind(max_blind_m: float | None) -> None:
    if max_blind_m is not None and not (math.isfinite(max_blind_m) and max_blind_m > 0):
        raise BeaconnavError(
            f"--max-blind-m must be a positive number of metres, not {max_blind_m}"
        )
