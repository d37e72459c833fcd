"""Baselines for the side-by-side benchmark: dead reckoning and an EKF with innovation gating.

Both take the events of a run (odometry increments, ranges), the beacons and a start pose, and
return one pose per range time, as the filter and the smoother do. The EKF is the textbook one
(*Probabilistic Robotics* 7.4 motion linearisation with the same alpha noise model; a range
update per range with H = unit vector from the beacon) with a chi-square gate: a range whose
squared innovation exceeds ``gate_sigmas^2`` times its variance is not used.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np

from beaconnav._types import FloatArray
from beaconnav.ingest.events import Event, OdometryEvent, RangeEvent
from beaconnav.localize.coverage import BeaconTable
from beaconnav.localize.motion import OdometryNoise, decompose, jacobians, variances
from beaconnav.localize.sensor import RangeNoise


def _advance(pose: FloatArray, step: tuple[float, float, float]) -> FloatArray:
    x, y, theta = pose
    dx, dy, dtheta = step
    return np.array(
        [
            x + math.cos(theta) * dx - math.sin(theta) * dy,
            y + math.sin(theta) * dx + math.cos(theta) * dy,
            theta + dtheta,
        ]
    )


def dead_reckoning(events: Iterable[Event], start: FloatArray) -> tuple[FloatArray, FloatArray]:
    """(times, poses) at every range time, from odometry alone."""
    pose = np.asarray(start, dtype=np.float64).copy()
    times: list[float] = []
    poses: list[FloatArray] = []
    for event in events:
        if isinstance(event, OdometryEvent):
            pose = _advance(pose, (event.dx_m, event.dy_m, event.dtheta_rad))
        elif isinstance(event, RangeEvent):
            times.append(event.t_s)
            poses.append(pose.copy())
    return np.array(times), np.array(poses).reshape(-1, 3)


def ekf(
    events: Iterable[Event],
    beacons: BeaconTable,
    start: FloatArray,
    start_covariance: FloatArray,
    noise: RangeNoise,
    odometry: OdometryNoise,
    gate_sigmas: float = 3.0,
) -> tuple[FloatArray, FloatArray, int]:
    """(times, poses, ranges gated out)."""
    index = beacons.index_of()
    state = np.asarray(start, dtype=np.float64).copy()
    covariance = np.asarray(start_covariance, dtype=np.float64).copy()
    times: list[float] = []
    poses: list[FloatArray] = []
    gated = 0
    for event in events:
        if isinstance(event, OdometryEvent):
            step = (event.dx_m, event.dy_m, event.dtheta_rad)
            rot1, trans, rot2 = decompose(*step)
            state_jacobian, control_jacobian = jacobians(float(state[2]), rot1, trans)
            control = np.diag(variances(rot1, trans, rot2, odometry))
            state = _advance(state, step)
            covariance = (
                state_jacobian @ covariance @ state_jacobian.T
                + control_jacobian @ control @ control_jacobian.T
            )
        elif isinstance(event, RangeEvent):
            where = index.get(event.beacon_id)
            if where is not None and event.range_m <= noise.z_max_m:
                dx = state[0] - beacons.x_m[where]
                dy = state[1] - beacons.y_m[where]
                predicted = max(math.hypot(dx, dy), 1e-6)
                h = np.array([dx / predicted, dy / predicted, 0.0])
                sigma = (
                    event.sigma_m if event.sigma_m is not None else noise.sigma_at(event.range_m)
                )
                innovation = event.range_m - predicted
                s = float(h @ covariance @ h) + sigma * sigma
                if innovation * innovation > gate_sigmas * gate_sigmas * s:
                    gated += 1
                else:
                    gain = covariance @ h / s
                    state = state + gain * innovation
                    covariance = (np.eye(3) - np.outer(gain, h)) @ covariance
            times.append(event.t_s)
            poses.append(state.copy())
    return np.array(times), np.array(poses).reshape(-1, 3), gated
