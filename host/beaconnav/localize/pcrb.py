"""Posterior Cramer-Rao bound for range-beacon localisation along a path.

Tichavsky, Muravchik, Nehorai (1998), "Posterior Cramer-Rao bounds for discrete-time nonlinear
filtering", give the recursion for the information matrix J_k of x_k = f(x_{k-1}, u_k) + w_k,
z_k = h(x_k) + v_k. With additive Gaussian noise (w ~ N(0, Q_k), v ~ N(0, R_k)) it reads

    J_k = (Q_k + F_k J_{k-1}^{-1} F_k^T)^{-1} + E[H_k^T R_k^{-1} H_k]

(the form that stays valid when Q_k is singular, e.g. while the robot stands still). Here

* the motion is the odometry model: F_k = df/dx and Q_k = V_k M_k V_k^T with V_k = df/du and
  M_k = diag of the alpha-noise variances of (rot1, trans, rot2) (the model's noise is not
  additive; this is its linearisation, as in the EKF of *Probabilistic Robotics* 7.4);
* each range from beacon b contributes (1 + 2 k^2) / sigma(r)^2 * g g^T, with g = dr/dx the
  unit vector from the beacon and sigma(r) = sigma0 + k r: the Fisher information of a
  Gaussian whose standard deviation also depends on the position (the one term,
  :func:`beaconnav.geometry.anchors.range_information`);
* the expectations over the state are evaluated at the true trajectory (a deterministic-path
  PCRB: the usual simplification when the path is given, exact for linear-Gaussian models).

:func:`pcrb` is this recursion with one increment per step and Gaussian ranges (the benchmark's
form). :func:`pcrb_and_efficient_errors` is the bound of a recorded run, for the model the simulator
(``beaconnav.sim``) actually draws from: the odometry noise of each 50 Hz tick propagated tick
by tick (the alpha variances grow with the square of a step, so the noise of a composed
increment is not the model applied once to it), the Fisher information of the whole range
mixture (clean + NLOS + outliers, :func:`range_fisher_mixture`) for each ping that was heard and
none for one that was lost (dropout, out of coverage, dead beacon), and the prior the start was
really drawn from (a start known exactly is a zero covariance).

Left out, since no Fisher bound can hold it: information that is not smooth in the position.

* Which pings are heard. The simulator hears a ping where the robot is inside the beam's
  shape, no wall is in between and the beacon is alive, and then keeps it with probability
  1 - dropout: p(x) = (1 - dropout) * 1[x visible], a step. The Fisher information of the
  heard / not heard outcome, (dp/dx)(dp/dx)^T / (p (1 - p)), is zero on both sides of the edge
  and a Dirac on it: the regularity the Van Trees inequality needs (a likelihood
  differentiable in x) fails. Smoothing the step over a width w would give information of
  order 1/w at the edge, so w would choose the bound; the filter's own detection model (0.95
  where visible, 0.1 where not, on a 5 cm raster) is a step as well and not the truth's. A
  bound that holds such likelihoods (Weiss-Weinstein, Ziv-Zakai) is not implemented.
* Walls (particles inside them get no weight): inequality constraints. A constrained CRB is
  the unconstrained one wherever no constraint is active; what a wall adds is the truncation
  of a posterior whose spread reaches it. Along ``make demo``'s run 1 no wall comes closer
  than 9.6 of the bound's sigmas (the route's nearest wall is 0.275 m away, the bound at most
  6.6 cm), so that is nil there; ``score --map`` prints this for each run.

Measured on ``make demo``'s world (docs/localize.md, "What the bound leaves out"): with both
switched off in the filter the pooled RMSE / PCRB over 15 runs goes from 1.065 to 1.14, so they
are worth some 7 % of RMSE there, and the filter does not beat the bound with them.
:func:`pcrb_and_efficient_errors` also draws runs of an estimator that attains the bound, for
the spread RMSE / PCRB has over one run (0.65-1.40, 5-95 %, on that world).
The inverse ``P_k = J_k^{-1}`` bounds the error covariance of any estimator (Bayesian
sense: averaged over the prior and the noise); ``position_bound_m`` is sqrt(trace of its
x-y block).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, fields

import numpy as np

from beaconnav._types import FloatArray
from beaconnav.geometry.anchors import range_fisher_information
from beaconnav.geometry.anchors import range_information as anchor_range_information
from beaconnav.localize.coverage import BeaconTable
from beaconnav.localize.motion import OdometryNoise, decompose, jacobians, variances


def range_information(
    pose: FloatArray,
    beacon_indices: Sequence[int],
    beacons: BeaconTable,
    sigma0_m: float,
    sigma_per_m: float,
    height_m: FloatArray | None = None,
) -> FloatArray:
    """The (3, 3) information of one range to each beacon in ``beacon_indices`` at ``pose``:
    the one term of :func:`beaconnav.geometry.anchors.range_information` in the (x, y) block
    (a range says nothing about the heading)."""
    information = np.zeros((3, 3))
    index = np.asarray(beacon_indices, dtype=np.int64)
    if index.size == 0:
        return information
    anchors = np.stack([beacons.x_m[index], beacons.y_m[index]], axis=1)
    heights = None if height_m is None else np.asarray(height_m, dtype=np.float64)[index]
    information[:2, :2] = anchor_range_information(
        np.asarray(pose[:2], dtype=np.float64), anchors, sigma0_m, sigma_per_m, heights
    )[0]
    return information


def pcrb(
    poses: FloatArray,
    increments: FloatArray,
    measured: Sequence[Sequence[int]],
    beacons: BeaconTable,
    odometry: OdometryNoise,
    sigma0_m: float,
    sigma_per_m: float,
    initial_covariance: FloatArray,
    height_m: FloatArray | None = None,
) -> FloatArray:
    """Bound covariances ``(K, 3, 3)`` at each step ``k`` of the path.

    ``poses``: ``(K, 3)`` true poses; ``increments``: ``(K, 3)`` robot-frame motion from step
    k-1 to k (row 0 unused); ``measured[k]``: beacon indices ranged at step k.
    """
    count = len(poses)
    bounds = np.empty((count, 3, 3))
    information = np.linalg.inv(initial_covariance) + range_information(
        poses[0], measured[0], beacons, sigma0_m, sigma_per_m, height_m
    )
    bounds[0] = np.linalg.inv(information)
    for k in range(1, count):
        rot1, trans, rot2 = decompose(*increments[k])
        state_jacobian, control_jacobian = jacobians(float(poses[k - 1, 2]), rot1, trans)
        control_covariance = np.diag(variances(rot1, trans, rot2, odometry))
        process = control_jacobian @ control_covariance @ control_jacobian.T
        predicted = process + state_jacobian @ bounds[k - 1] @ state_jacobian.T
        information = np.linalg.inv(predicted) + range_information(
            poses[k], measured[k], beacons, sigma0_m, sigma_per_m, height_m
        )
        bounds[k] = np.linalg.inv(information)
    return bounds


def position_bound_m(bounds: FloatArray) -> FloatArray:
    """sqrt(P_xx + P_yy) per step: the bound on the rms position error."""
    root: FloatArray = np.sqrt(bounds[:, 0, 0] + bounds[:, 1, 1])
    return root


@dataclass(frozen=True)
class RangeNoiseModel:
    """The range noise a run's data were made with, as the bound needs it (the simulator's
    ``beaconnav.sim.noise`` model; a simulated truth's ``world.range_noise``): a heard range is
    clean ``N(r, sigma(r)^2)`` with probability ``1 - nlos_prob - outlier_prob``, NLOS (the
    same plus ``Exp(nlos_mean_m)``) or an outlier ``U(0, outlier_max_m)``; ``dropout`` loses a
    ping that would have been heard, independently of where the robot is."""

    sigma0_m: float = 0.01
    sigma_per_m: float = 0.002
    nlos_prob: float = 0.0
    nlos_mean_m: float = 0.3
    outlier_prob: float = 0.0
    outlier_max_m: float = 6.0
    dropout: float = 0.0

    @classmethod
    def from_json_dict(cls, entry: Mapping[str, object]) -> RangeNoiseModel:
        """From a truth file's ``range_noise`` (unknown keys are ignored)."""
        known = {f.name for f in fields(cls)}
        values: dict[str, float] = {}
        for key, value in entry.items():
            if key in known and isinstance(value, int | float) and not isinstance(value, bool):
                values[key] = float(value)
        return cls(**values)


def range_fisher_mixture(range_m: FloatArray, noise: RangeNoiseModel) -> FloatArray:
    """Fisher information about r of one heard range z ~ p(z | r), the mixture of
    :class:`RangeNoiseModel` (shaped like ``range_m``):

        J(r) = integral (dp/dr)^2 / p dz

    by quadrature on a grid fine enough for the Gaussian core (sigma / 40) and the NLOS tail,
    with dp/dr by central differences (it includes the information in sigma(r)'s dependence
    on r). Without NLOS and outliers it is the Gaussian's (1 + 2 k^2) / sigma(r)^2; an outlier
    carries nothing about r (its density does not depend on r) but it dilutes every range,
    since the estimator cannot tell which ranges are outliers.
    """
    ranges = np.asarray(range_m, dtype=np.float64)
    if noise.nlos_prob <= 0.0 and noise.outlier_prob <= 0.0:
        return range_fisher_information(ranges, noise.sigma0_m, noise.sigma_per_m)
    # J depends on r only through sigma(r) (and the outlier window's edges, ignored): tabulate.
    top = max(float(ranges.max(initial=0.0)), 1e-3)
    grid_r = np.linspace(0.0, top, 33) if noise.sigma_per_m > 0.0 else np.array([0.0])
    table = np.array([_mixture_information(float(r), noise) for r in grid_r])
    if len(grid_r) == 1:
        return np.full(ranges.shape, table[0])
    return np.asarray(np.interp(ranges, grid_r, table), dtype=np.float64)


def _mixture_density(z_m: FloatArray, r_m: float, noise: RangeNoiseModel) -> FloatArray:
    from scipy.special import log_ndtr

    sigma = max(noise.sigma0_m + noise.sigma_per_m * r_m, 1e-6)
    clean_w = 1.0 - noise.nlos_prob - noise.outlier_prob
    offset = z_m - r_m
    density = clean_w * np.exp(-0.5 * (offset / sigma) ** 2) / (sigma * math.sqrt(2.0 * math.pi))
    if noise.nlos_prob > 0.0:
        tau = noise.nlos_mean_m
        log_nlos = (
            -math.log(tau)
            + 0.5 * (sigma / tau) ** 2
            - offset / tau
            + log_ndtr(offset / sigma - sigma / tau)
        )
        density = density + noise.nlos_prob * np.exp(log_nlos)
    if noise.outlier_prob > 0.0:
        inside = (z_m >= 0.0) & (z_m <= noise.outlier_max_m)
        density = density + np.where(inside, noise.outlier_prob / noise.outlier_max_m, 0.0)
    return np.asarray(density, dtype=np.float64)


def _mixture_information(r_m: float, noise: RangeNoiseModel) -> float:
    sigma = max(noise.sigma0_m + noise.sigma_per_m * r_m, 1e-6)
    core = np.arange(-12.0 * sigma, 12.0 * sigma, sigma / 40.0)
    parts = [core]
    if noise.nlos_prob > 0.0:
        tau = noise.nlos_mean_m
        parts.append(np.arange(12.0 * sigma, 12.0 * sigma + 40.0 * tau, min(tau, sigma) / 10.0))
    z = r_m + np.concatenate(parts)
    step = 1e-3 * sigma
    slope = (_mixture_density(z, r_m + step, noise) - _mixture_density(z, r_m - step, noise)) / (
        2.0 * step
    )
    density = _mixture_density(z, r_m, noise)
    integrand = np.where(density > 1e-300, slope * slope / np.maximum(density, 1e-300), 0.0)
    return float(np.trapezoid(integrand, z))


@dataclass(frozen=True)
class RealisedNoise:
    """The noise one recorded run really had, for the efficient estimator's errors on it
    (``pcrb_and_efficient_errors(realised=)``): what the Kalman filter linearised along the
    truth makes of that run's own odometry and ranges, where its draws make up their own.

    ``tick_error`` is ``(K, 3)``: at each odometry tick (row 0 unused) the world-frame pose
    error that tick's reading adds (the reading applied at the true pose, less the true
    pose it moved to: x_m, y_m, theta_rad); ``range_error_m`` is ``(P,)``, each ping's
    measured range less the true distance. Meaningful for Gaussian range noise: the filter is
    linear, so one outlier moves it as far as its residual says (an efficient estimator of a
    mixture is not linear)."""

    tick_error: FloatArray
    range_error_m: FloatArray
    #: The run's start error (estimate less truth) for a filter told ``initial_covariance``;
    #: with ``draws_told_covariance`` the start is exact and this is ignored.
    start_error: tuple[float, float, float] = (0.0, 0.0, 0.0)


def pcrb_and_efficient_errors(
    truth: FloatArray,
    ping_t_s: FloatArray,
    ping_index: Sequence[int],
    ping_weight: Sequence[float],
    beacons: BeaconTable,
    odometry: OdometryNoise,
    noise: RangeNoiseModel,
    initial_covariance: FloatArray,
    height_m: FloatArray | None = None,
    draws: int = 0,
    rng: np.random.Generator | None = None,
    draws_told_covariance: FloatArray | None = None,
    realised: RealisedNoise | None = None,
) -> tuple[FloatArray, FloatArray]:
    """Bound covariances ``(P, 3, 3)`` at each ping of a run, from the noise it was made with.

    ``truth`` is ``(K, 4)`` rows ``t_s, x_m, y_m, theta_rad`` at the odometry ticks: each tick
    is one odometry reading with its own alpha-model noise (as the simulator draws it), so the
    covariance is propagated tick by tick, ``P <- F P F^T + V M V^T`` (a heading error swings
    every later step, also between two pings), and a ping between two ticks sees the state
    moved along the true path to its time. Ping ``k`` then adds ``ping_weight[k] * J(r) g g^T``
    (:func:`range_fisher_mixture`; ``g`` = dr/d(x, y)): weight 1 for a ping that was heard, 0
    for one that was not (out of coverage, dead, dropped: a lost ping says nothing about the
    position in the Fisher sense, since the loss does not depend smoothly on it), and the
    probability of being heard for a ping only modelled (``1 - dropout`` where covered).
    ``initial_covariance`` may be singular (a start known exactly): every update is done in
    covariance form (a rank-one update per range).

    Also ``(draws, P)`` squared position errors at each ping of ``draws`` runs of an
    estimator that attains the bound (``(0, P)`` for ``draws = 0``): the Kalman filter of the
    same problem linearised along the true path, with Gaussian noise of the same information
    (start error ~ N(0, initial covariance), tick noise ~ N(0, V M V^T), one unit-variance
    measurement ``sqrt(w J) g . e + v`` per ping). Each draw's errors have the bound's
    covariance at each ping, and the correlation in time an efficient estimator's errors
    have, so the spread of its RMSE over one run is the spread that RMSE / PCRB of a run has
    when the estimator is as good as the bound allows.

    ``draws_told_covariance``: the draws' Kalman filter is instead told that start covariance
    and starts exactly at the truth (start error zero), the information an estimator has
    that is given the true first pose with that uncertainty around it (as a localiser's
    ``--initial-pose`` is): the linearised optimal estimator of that information, whose
    first errors are larger than the bound's for an exactly known start (the bounds returned
    are still those of ``initial_covariance``).

    ``realised``: one more row of squared errors, the last (``(draws + 1, P)``), from the same
    filter fed that run's own noise (:class:`RealisedNoise`) instead of draws: the errors an
    efficient estimator makes on this very data, so that a method's largest error can be held
    against the one this run's odometry and ranges force, not only against the draws' spread.
    The draws are the same with or without it (it takes no random numbers)."""
    times = truth[:, 0]
    unwrapped = np.unwrap(truth[:, 3])
    poses = np.column_stack((truth[:, 1], truth[:, 2], unwrapped))
    tick_noise = _tick_process_noise(poses, odometry)
    count = len(ping_t_s)
    ping_poses = (
        np.column_stack([np.interp(ping_t_s, times, poses[:, j]) for j in range(3)])
        if count
        else np.zeros((0, 3))
    )
    information = np.zeros(count)
    weights = np.asarray(ping_weight, dtype=np.float64)
    index = np.asarray(ping_index, dtype=np.int64)
    if count:
        dx = ping_poses[:, 0] - beacons.x_m[index]
        dy = ping_poses[:, 1] - beacons.y_m[index]
        planar = np.hypot(dx, dy)
        slant = planar if height_m is None else np.hypot(planar, np.asarray(height_m)[index])
        slant = np.maximum(slant, 1e-9)
        information = weights * range_fisher_mixture(slant, noise)
        gradient = np.column_stack((dx / slant, dy / slant))
    bounds = np.empty((count, 3, 3))
    covariance = np.array(initial_covariance, dtype=np.float64)
    generator = rng if rng is not None else np.random.default_rng(0)
    errors = (
        generator.standard_normal((draws, 3)) @ _root(covariance).T if draws else np.zeros((0, 3))
    )
    # The draws' own covariance: the bound's, or the one their filter is told.
    told = covariance if draws_told_covariance is None else np.array(draws_told_covariance)
    if draws_told_covariance is not None:
        errors = np.zeros((draws, 3))
    rows = draws
    if realised is not None:
        rows += 1
        start = (0.0, 0.0, 0.0) if draws_told_covariance is not None else realised.start_error
        errors = np.vstack((errors, np.array(start, dtype=np.float64)))
    tick_roots = _root(tick_noise) if draws else tick_noise
    squared = np.empty((rows, count))
    current = poses[0].copy()
    # Ticks first at equal times (the board's ODOMETRY goes before a ping stamped alike).
    next_tick = 1
    for k in range(count):
        t = float(ping_t_s[k])
        while next_tick < len(times) and times[next_tick] <= t:
            state = _motion(current, poses[next_tick])
            covariance = state @ covariance @ state.T + tick_noise[next_tick]
            if draws_told_covariance is not None:
                told = state @ told @ state.T + tick_noise[next_tick]
            if rows:
                errors = errors @ state.T
                if draws:
                    errors[:draws] += (
                        generator.standard_normal((draws, 3)) @ tick_roots[next_tick].T
                    )
                if realised is not None:
                    errors[draws] += realised.tick_error[next_tick]
            current = poses[next_tick]
            next_tick += 1
        state = _motion(current, ping_poses[k])
        covariance = state @ covariance @ state.T
        if draws_told_covariance is not None:
            told = state @ told @ state.T
        if rows:
            errors = errors @ state.T
        current = ping_poses[k]
        if information[k] > 0.0:
            h = np.array([gradient[k, 0], gradient[k, 1], 0.0]) * math.sqrt(information[k])
            ph = covariance @ h
            gain = ph / (1.0 + float(h @ ph))
            covariance = covariance - np.outer(gain, ph)
            covariance = 0.5 * (covariance + covariance.T)
            if draws_told_covariance is not None:
                told_ph = told @ h
                told_gain = told_ph / (1.0 + float(h @ told_ph))
                told = told - np.outer(told_gain, told_ph)
                told = 0.5 * (told + told.T)
                gain = told_gain
            if rows:
                # The prediction's error less the measurement's, in units of its sigma.
                innovation = errors @ h
                if draws:
                    innovation[:draws] += generator.standard_normal(draws)
                if realised is not None:
                    innovation[draws] -= math.sqrt(information[k]) * realised.range_error_m[k]
                errors = errors - np.outer(innovation, gain)
        bounds[k] = covariance
        if rows:
            squared[:, k] = errors[:, 0] ** 2 + errors[:, 1] ** 2
    return bounds, squared


def _root(covariance: FloatArray) -> FloatArray:
    """A square root ``L`` (``L L^T = C``) of each symmetric positive semi-definite ``C``
    (``(3, 3)`` or stacked), singular ones included."""
    values, vectors = np.linalg.eigh(0.5 * (covariance + np.swapaxes(covariance, -1, -2)))
    root: FloatArray = vectors * np.sqrt(np.maximum(values, 0.0))[..., None, :]
    return root


def _motion(start: FloatArray, end: FloatArray) -> FloatArray:
    """The state Jacobian of moving along the true path from ``start`` to ``end``: a heading
    error at ``start`` displaces ``end`` by its rotation about ``start``."""
    dx = float(end[0] - start[0])
    dy = float(end[1] - start[1])
    return np.array([[1.0, 0.0, -dy], [0.0, 1.0, dx], [0.0, 0.0, 1.0]])


def _tick_process_noise(poses: FloatArray, odometry: OdometryNoise) -> FloatArray:
    """(K, 3, 3) world-frame noise each odometry tick adds (row 0: none), as the simulator
    draws it: the tick's true robot-frame increment split into (rot1, trans, rot2), each
    perturbed with the alpha model's variance."""
    noise = np.zeros((len(poses), 3, 3))
    for i in range(1, len(poses)):
        theta = float(poses[i - 1, 2])
        c, s = math.cos(theta), math.sin(theta)
        dx_w = float(poses[i, 0] - poses[i - 1, 0])
        dy_w = float(poses[i, 1] - poses[i - 1, 1])
        step = (c * dx_w + s * dy_w, -s * dx_w + c * dy_w, float(poses[i, 2]) - theta)
        rot1, trans, rot2 = decompose(*step)
        _state, control = jacobians(theta, rot1, trans)
        noise[i] = control @ np.diag(variances(rot1, trans, rot2, odometry)) @ control.T
    return noise
