"""The simulated robot's true motion: drive a polyline at constant speed, turn on the spot.

At every vertex the robot stops and turns (the shorter way) at ``turn_rate_dps`` to face the
next segment, then drives it at ``speed_mps``. It starts facing the first segment. Poses at any
times come from one vectorised lookup over the motion phases.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from beaconnav._types import FloatArray
from beaconnav.geometry import wrap_angle


@dataclass(frozen=True)
class Trajectory:
    """Motion phases: phase k starts at ``start_s[k]`` from pose ``start_pose[k]`` and either
    turns at ``turn_rate_rps[k]`` (rad/s, signed) or drives at ``speed_mps[k]``."""

    start_s: FloatArray  # (k,)
    start_pose: FloatArray  # (k, 3) x, y, theta
    speed_mps: FloatArray  # (k,)
    turn_rate_rps: FloatArray  # (k,)
    duration_s: float
    #: Time the robot reaches each polyline vertex (after driving to it, before turning).
    vertex_time_s: FloatArray

    @classmethod
    def along(cls, polyline_xy: FloatArray, speed_mps: float, turn_rate_dps: float) -> Trajectory:
        points = np.asarray(polyline_xy, dtype=np.float64)
        if speed_mps <= 0 or turn_rate_dps <= 0:
            raise ValueError("speed and turn rate must be > 0")
        steps = np.diff(points, axis=0)
        lengths = np.hypot(steps[:, 0], steps[:, 1])
        keep = lengths > 1e-12
        if not np.any(keep):
            raise ValueError("the path has zero length")
        turn_rate = math.radians(turn_rate_dps)
        headings = np.arctan2(steps[:, 1], steps[:, 0])
        start_s: list[float] = []
        poses: list[tuple[float, float, float]] = []
        speeds: list[float] = []
        turns: list[float] = []
        vertex_time = [0.0]
        now = 0.0
        heading = float(headings[keep][0])
        for i in range(len(steps)):
            if keep[i]:
                turn = float(wrap_angle(headings[i] - heading))
                if abs(turn) > 1e-12:
                    start_s.append(now)
                    poses.append((float(points[i, 0]), float(points[i, 1]), heading))
                    speeds.append(0.0)
                    turns.append(math.copysign(turn_rate, turn))
                    now += abs(turn) / turn_rate
                    heading = float(headings[i])
                start_s.append(now)
                poses.append((float(points[i, 0]), float(points[i, 1]), heading))
                speeds.append(speed_mps)
                turns.append(0.0)
                now += float(lengths[i]) / speed_mps
            vertex_time.append(now)
        # A final resting phase so that lookups at the very end stay on the last point.
        start_s.append(now)
        poses.append((float(points[-1, 0]), float(points[-1, 1]), heading))
        speeds.append(0.0)
        turns.append(0.0)
        return cls(
            start_s=np.asarray(start_s),
            start_pose=np.asarray(poses),
            speed_mps=np.asarray(speeds),
            turn_rate_rps=np.asarray(turns),
            duration_s=now,
            vertex_time_s=np.asarray(vertex_time),
        )

    def poses_at(self, times_s: FloatArray) -> FloatArray:
        """(n, 3) true poses at ``times_s`` (clamped to the trajectory's span)."""
        times = np.clip(np.asarray(times_s, dtype=np.float64), 0.0, self.duration_s)
        phase = np.searchsorted(self.start_s, times, side="right") - 1
        phase = np.clip(phase, 0, len(self.start_s) - 1)
        elapsed = times - self.start_s[phase]
        start = self.start_pose[phase]
        theta = start[:, 2] + self.turn_rate_rps[phase] * elapsed
        travelled = self.speed_mps[phase] * elapsed
        x = start[:, 0] + travelled * np.cos(start[:, 2])
        y = start[:, 1] + travelled * np.sin(start[:, 2])
        return np.stack([x, y, wrap_angle(theta)], axis=1)
