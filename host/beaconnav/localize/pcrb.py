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

The bound covers the Gaussian part of the range model only: outliers and NLOS echoes are not
in it, so a run with outliers is compared with the clean run, not with this bound.
The inverse ``P_k = J_k^{-1}`` bounds the error covariance of any (unbiased) estimator;
``position_bound_m`` is sqrt(trace of its x-y block).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from beaconnav._types import FloatArray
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


def pcrb_along_pings(
    truth: FloatArray,
    ping_t_s: FloatArray,
    ping_index: Sequence[int],
    ping_clean: Sequence[bool],
    beacons: BeaconTable,
    odometry: OdometryNoise,
    sigma0_m: float,
    sigma_per_m: float,
    initial_covariance: FloatArray,
    height_m: FloatArray | None = None,
) -> FloatArray:
    """Bound covariances ``(P, 3, 3)`` at each ping of a run, from the noise it was made with.

    ``truth`` is ``(K, 4)`` rows ``t_s, x_m, y_m, theta_rad`` at the odometry ticks: each tick
    is one odometry reading, so the process noise between two pings is the sum of the ticks'
    alpha-model covariances (rotated into the world frame), not the model applied once to the
    whole gap (which would overstate it: the variances grow with the square of the step). A
    ping adds information only when it gave a clean (Gaussian) range (``ping_clean``).
    """
    times = truth[:, 0]
    unwrapped = np.unwrap(truth[:, 3])
    count = len(ping_t_s)
    bounds = np.empty((count, 3, 3))
    covariance = initial_covariance
    previous_tick = -1
    previous_pose: FloatArray | None = None
    for k in range(count):
        t = float(ping_t_s[k])
        pose = np.array(
            [
                np.interp(t, times, truth[:, 1]),
                np.interp(t, times, truth[:, 2]),
                np.interp(t, times, unwrapped),
            ]
        )
        tick = int(np.searchsorted(times, t, side="right")) - 1
        if previous_pose is not None:
            process = np.zeros((3, 3))
            for i in range(max(previous_tick, 0) + 1, tick + 1):
                theta = float(unwrapped[i - 1])
                c, s = math.cos(theta), math.sin(theta)
                dx_w = truth[i, 1] - truth[i - 1, 1]
                dy_w = truth[i, 2] - truth[i - 1, 2]
                step = (c * dx_w + s * dy_w, -s * dx_w + c * dy_w, unwrapped[i] - theta)
                rot1, trans, rot2 = decompose(*step)
                _state, control = jacobians(theta, rot1, trans)
                process += control @ np.diag(variances(rot1, trans, rot2, odometry)) @ control.T
            delta = pose - previous_pose
            state = np.array([[1.0, 0.0, -delta[1]], [0.0, 1.0, delta[0]], [0.0, 0.0, 1.0]])
            predicted = process + state @ covariance @ state.T
        else:
            predicted = covariance
        measured = [int(ping_index[k])] if ping_clean[k] else []
        information = np.linalg.inv(predicted) + range_information(
            pose, measured, beacons, sigma0_m, sigma_per_m, height_m
        )
        covariance = np.asarray(np.linalg.inv(information), dtype=np.float64)
        bounds[k] = covariance
        previous_pose = pose
        previous_tick = tick
    return bounds
