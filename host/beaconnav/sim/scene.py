"""The scene file for the firmware-in-the-loop simulator (hardware/sim, ``beaconnav-sim``),
written from the one simulated world.

The firmware simulator has no geometry of its own: it takes the robot's trajectory, the
beacons' positions and, per beacon, the time intervals in which its burst cannot reach the
robot. Those intervals come from here, from the same coverage model and line-of-sight test
(``beaconnav.geometry.beacon_covers``: the deployment's coverage shape, the map's walls) that
decide which pings :func:`beaconnav.sim.simulate` hears. hardware/sim/README.md has the format.

Time: the scene's t = 0 is when the beacons are powered. The robot board is powered
``ROBOT_POWER_ON_S`` later and the robot starts driving the route ``DRIVE_START_S`` after t = 0
(standing at its start pose until then), so its first pings happen at rest.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from beaconnav._types import BoolArray, FloatArray
from beaconnav.deployment import Deployment
from beaconnav.errors import BeaconnavError
from beaconnav.geometry import beacon_covers, shape_for
from beaconnav.protocol.sound import speed_of_sound_mps
from beaconnav.sim.simulator import SimConfig
from beaconnav.sim.trajectory import Trajectory
from beaconnav.sim.world import World

SCENE_FORMAT = "beaconnav-scene"
ROBOT_POWER_ON_S = 0.1
DRIVE_START_S = 0.5
#: Visibility is evaluated this often along the route; intervals are exact to half of it.
VISIBILITY_STEP_S = 0.01
#: Trajectory points in the scene (linear between them): this often, plus every vertex time.
POSE_STEP_S = 0.05
#: The end of a blocked interval that lasts after the route (the scene format's largest time).
HOLD_FOREVER_S = 1e6


def _intervals(times_s: FloatArray, flags: BoolArray, step_s: float) -> list[list[float]]:
    """[from, to) runs where ``flags`` is true, each sample standing for +- step / 2."""
    runs: list[list[float]] = []
    start: float | None = None
    for t, flag in zip(times_s.tolist(), flags.tolist(), strict=True):
        if flag and start is None:
            start = max(0.0, t - step_s / 2)
        elif not flag and start is not None:
            runs.append([round(start, 6), round(t - step_s / 2, 6)])
            start = None
    if start is not None:
        runs.append([round(start, 6), round(float(times_s[-1]) + step_s / 2, 6)])
    return runs


def firmware_scene(deployment: Deployment, world: World, config: SimConfig) -> dict[str, Any]:
    """The scene (a YAML-ready dict) for driving ``world``'s route once with ``config``."""
    try:
        trajectory = Trajectory.along(world.polyline_xy, config.speed_mps, config.turn_rate_dps)
    except ValueError as error:
        raise BeaconnavError(f"cannot drive the path: {error}") from None
    duration_s = trajectory.duration_s
    pose_times = np.union1d(
        np.arange(0.0, duration_s, POSE_STEP_S), np.append(trajectory.vertex_time_s, duration_s)
    )
    poses = trajectory.poses_at(pose_times)
    start = trajectory.poses_at(np.array([0.0]))[0]
    points = [
        {"t": 0.0, "x": float(start[0]), "y": float(start[1]), "theta_deg": 0.0},
    ]
    theta = np.degrees(np.unwrap(poses[:, 2]))
    for t, pose, theta_deg in zip(pose_times.tolist(), poses, theta.tolist(), strict=True):
        points.append(
            {
                "t": round(DRIVE_START_S + t, 6),
                "x": round(float(pose[0]), 6),
                "y": round(float(pose[1]), 6),
                "theta_deg": round(theta_deg, 4),
            }
        )
    points[0]["theta_deg"] = points[1]["theta_deg"]

    # Visibility at the robot's position along the route, in scene time.
    sample_times = np.arange(0.0, duration_s + VISIBILITY_STEP_S, VISIBILITY_STEP_S)
    sample_xy = trajectory.poses_at(sample_times)[:, :2]
    shape = shape_for(deployment.model)
    beacons = []
    for beacon in deployment.beacons:
        visible = beacon_covers(
            shape, (beacon.x, beacon.y), beacon.theta_deg, sample_xy, world.walls
        )
        blocked = _intervals(sample_times + DRIVE_START_S, ~np.asarray(visible), VISIBILITY_STEP_S)
        # Before the robot drives it stands at the start, after the route at the end: the first
        # and last samples hold.
        if not visible[0] and blocked:
            blocked[0][0] = 0.0
        if not visible[-1] and blocked:
            blocked[-1][1] = HOLD_FOREVER_S
        beacons.append(
            {
                "id": beacon.id,
                "x": float(beacon.x),
                "y": float(beacon.y),
                "theta_deg": float(beacon.theta_deg),
                "blocked": blocked,
            }
        )

    temperature_c = config.temperature_cC / 100.0
    c_mps = speed_of_sound_mps(temperature_c)
    noise = config.ranges
    schedule = [*config.schedule, *[0] * (8 - len(config.schedule))] if config.schedule else []
    scene: dict[str, Any] = {
        "format": SCENE_FORMAT,
        "temperature_c": temperature_c,
        "seed": int(config.seed) % 2147483648,
        "robot": {
            "power_on_s": ROBOT_POWER_ON_S,
            "slot_us": int(config.slot_us),
            **({"schedule": schedule} if schedule else {}),
        },
        "beacons": beacons,
        "trajectory": points,
        "walls": [[round(float(v), 6) for v in wall] for wall in np.asarray(world.walls)],
        "noise": {
            # The world's range noise at zero range, as arrival-time jitter.
            "jitter_us": round(noise.sigma0_m / c_mps * 1e6, 3),
            "nlos_extra_us": round(noise.nlos_mean_m / c_mps * 1e6, 3),
            "dropout": noise.dropout,
            "radio_loss": 0.0,
        },
        "events": [{"t": 0.0, "beacon": b, "action": "off"} for b in noise.dead_beacons],
    }
    return scene


def scene_duration_s(scene: dict[str, Any]) -> float:
    """Simulated seconds that cover the scene's whole route."""
    return float(math.ceil(scene["trajectory"][-1]["t"] * 10) / 10 + 0.5)


def scene_notes(config: SimConfig) -> list[str]:
    """What of ``config`` a scene cannot carry (said on stderr by the caller)."""
    notes = []
    noise = config.ranges
    if noise.sigma_per_m > 0:
        notes.append("jitter growing with range (--jitter-per-m) is not in the scene")
    if noise.nlos_prob > 0:
        notes.append(
            "random NLOS ranges (--nlos-prob) are not in the scene: it has NLOS only where its "
            "beacons' nlos intervals say so"
        )
    if noise.outlier_prob > 0:
        notes.append("outliers (--outlier-prob) are not in the scene")
    if config.kidnap is not None:
        notes.append("a kidnap is not in the scene")
    return notes
