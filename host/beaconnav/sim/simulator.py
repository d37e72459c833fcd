"""The simulated world: a robot driving a route among the deployment's beacons.

One run (:func:`simulate`) draws everything once from ``numpy.random.default_rng(seed)``
(odometry and ranges from two independent child streams, so changing the odometry rate does
not change the range noise) and can then be read in three forms:

* :meth:`WorldRun.events`: the ``beaconnav.ingest`` events a source would yield (for tests and
  benchmarks; nothing is packed into bytes);
* :meth:`WorldRun.wire`: the raw host-link byte stream the robot board would send (for replay
  and the demo): STATUS once a second from t = 0, ODOMETRY at ``odometry_hz`` starting with a
  zero increment at t = 0, one RANGE or RANGE_TIMEOUT per ping;
* :meth:`WorldRun.truth_lines`: the true poses, waypoint markers, every ping (which beacon, when,
  what happened) and, first, the true noise parameters and schedule.

Both forms come from the same messages: the bytes encode them, the events are what the
decoder would return for them (:func:`beaconnav.protocol.as_received`: the decoded values
without packing) converted by the ingest's own ``FrameConverter``, so a seed gives the same
ranges, at the same wire resolution, in both forms.

Pieces: the route (:mod:`beaconnav.sim.world`), the robot's true motion
(:mod:`beaconnav.sim.trajectory`), the ping schedule as the firmware runs it
(:mod:`beaconnav.sim.schedule`), the range and odometry noise (:mod:`beaconnav.sim.noise`).
A ping's beacon is heard when the robot is inside its coverage shape (the deployment's model),
no wall is in between (with a map) and it is not dead. The range is taken at the ping's time:
the robot's motion during the few milliseconds of flight (< 5 mm at 0.5 m/s) is ignored. A
range beyond the spec's ``RANGE_CAPTURE_MAX_MM`` is reported as a TOO_FAR timeout, one at or below
zero as TOO_NEAR. Robot clock: starts at ``clock_start_us`` and wraps at 2^32; truth ``t`` is
seconds since the first stamped frame, the time base of the events' ``t_s``.

A kidnap (``SimConfig.kidnap``) carries the robot by ``offset_m`` at ``at_s`` without any
odometry: from then on the truth and the ranges are those of the displaced robot.
"""

from __future__ import annotations

import json
import logging
import math
from collections import Counter
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from beaconnav._types import BoolArray, FloatArray, IntArray
from beaconnav.deployment import Deployment
from beaconnav.errors import BeaconnavError
from beaconnav.geometry import beacon_covers, shape_for, wrap_angle
from beaconnav.ingest.convert import FrameConverter, SourceStats
from beaconnav.ingest.events import Event
from beaconnav.limits import check_size
from beaconnav.motion import OdometryNoise
from beaconnav.protocol import (
    FINGERPRINT,
    Frame,
    RangeFlags,
    StatusFlags,
    TimeoutReason,
    as_received,
    encode_frame,
)
from beaconnav.protocol.constants import RANGE_CAPTURE_MAX_MM, TIMING_DEFAULT_SLOT_US
from beaconnav.protocol.sound import speed_of_sound_mps
from beaconnav.sim.noise import (
    PingOutcome,
    RangeDraws,
    SimRangeNoise,
    odometry_readings,
    received_ranges,
)
from beaconnav.sim.schedule import (
    MAX_SCHEDULED_BEACONS,
    SEQ_MODULUS,
    board_cycle_us,
    check_schedule,
    default_schedule,
)
from beaconnav.sim.trajectory import Trajectory
from beaconnav.sim.world import World

log = logging.getLogger(__name__)

CLOCK_MODULUS_US = 1 << 32
SIM_FW_VERSION = 0x0100  # what the simulated board reports in STATUS (1.0)
#: ``Pings.reported`` value of a ping that produced a RANGE frame (timeouts: their reason).
REPORTED_RANGE = -1


@dataclass(frozen=True)
class Kidnap:
    at_s: float
    offset_m: tuple[float, float]


@dataclass(frozen=True)
class SimConfig:
    seed: int = 0
    speed_mps: float = 0.3
    turn_rate_dps: float = 90.0
    slot_us: int = TIMING_DEFAULT_SLOT_US
    odometry_hz: float = 50.0
    status_period_s: float = 1.0
    temperature_cC: int = 2150
    receiver_height_m: float | None = None
    clock_start_us: int = 0
    schedule: tuple[int, ...] | None = None  # beacon ids pinged in turn; None: first 8
    ranges: SimRangeNoise = field(default_factory=SimRangeNoise)
    odometry: OdometryNoise = field(default_factory=OdometryNoise)
    kidnap: Kidnap | None = None


@dataclass(frozen=True)
class Pings:
    """Every ping of a run, in order (arrays of one entry per ping)."""

    t_us: IntArray  # since the start of the run (robot clock minus clock_start_us, unwrapped)
    beacon_id: IntArray
    seq: IntArray
    outcome: IntArray  # PingOutcome
    reported: IntArray  # REPORTED_RANGE, or the RANGE_TIMEOUT reason
    true_range_m: FloatArray
    range_m: FloatArray  # the reported range (wire resolution); NaN for a timeout
    pose: FloatArray  # (n, 3) true x_m, y_m, theta_rad at the ping

    @property
    def t_s(self) -> FloatArray:
        return np.asarray(self.t_us / 1e6, dtype=np.float64)

    def clean(self) -> BoolArray:
        """Pings that gave a range with Gaussian noise only (what the PCRB counts)."""
        return np.asarray(
            (self.outcome == PingOutcome.CLEAN) & (self.reported == REPORTED_RANGE), dtype=bool
        )


@dataclass
class WorldRun:
    config: SimConfig
    schedule: tuple[int, ...]
    cycle_us: int
    duration_s: float
    trajectory: Trajectory
    #: Odometry ticks (us since the start), the true pose at each and the true robot-frame
    #: motion from the previous tick (row 0 is zero; a kidnap is not in it).
    odometry_t_us: IntArray
    true_poses: FloatArray
    true_increments: FloatArray
    pings: Pings
    #: The messages in stream order, as the board sends them (encode them for the bytes).
    messages: list[Frame]
    #: (t_s, waypoint index, x_m, y_m) when each waypoint is reached.
    markers: list[tuple[float, int, float, float]]
    frame_counts: Counter[str] = field(default_factory=Counter)
    ping_counts: Counter[str] = field(default_factory=Counter)

    def poses_at(self, times_s: npt.ArrayLike) -> FloatArray:
        """(n, 3) true poses at ``times_s`` (seconds since the start), kidnap included."""
        times = np.atleast_1d(np.asarray(times_s, dtype=np.float64))
        return _kidnapped(self.trajectory.poses_at(times), times, self.config.kidnap)

    def frames(self) -> list[Frame]:
        """The messages as a decoder returns them from :meth:`wire` (fixed point rounded)."""
        return [as_received(message.type, message.fields) for message in self.messages]

    def events(self) -> list[Event]:
        """The events a source yields for :meth:`wire`, without making the bytes."""
        converter = FrameConverter(SourceStats())
        events = [converter.convert(frame) for frame in self.frames()]
        return [event for event in events if event is not None]

    def wire(self) -> bytes:
        return b"".join(encode_frame(message.type, message.fields) for message in self.messages)

    def truth_lines(self) -> list[str]:
        entries: list[tuple[float, int, dict[str, Any]]] = []
        for t_us, pose in zip(self.odometry_t_us.tolist(), self.true_poses, strict=True):
            entries.append((t_us / 1e6, 0, _pose_entry(t_us / 1e6, pose)))
        for t_s, index, x, y in self.markers:
            entries.append(
                (
                    t_s,
                    1,
                    {"t": round(t_s, 6), "waypoint": index, "x": round(x, 6), "y": round(y, 6)},
                )
            )
        pings = self.pings
        for k in range(len(pings.t_us)):
            t_s = int(pings.t_us[k]) / 1e6
            reported = int(pings.reported[k])
            entry = {
                "t": round(t_s, 6),
                "ping": int(pings.beacon_id[k]),
                "seq": int(pings.seq[k]),
                "outcome": PingOutcome(int(pings.outcome[k])).name.lower(),
                "reported": "RANGE" if reported == REPORTED_RANGE else TimeoutReason(reported).name,
                "true_range_m": round(float(pings.true_range_m[k]), 6),
            }
            entries.append((t_s, 2, entry))
        entries.sort(key=lambda item: (item[0], item[1]))
        header = json.dumps({"world": self.parameters()})
        return [header] + [json.dumps(entry) for _, _, entry in entries]

    def truth_text(self) -> str:
        return "".join(line + "\n" for line in self.truth_lines())

    def parameters(self) -> dict[str, Any]:
        """The run's true parameters (the truth file's first line)."""
        config = self.config
        return {
            "seed": config.seed,
            "schedule": list(self.schedule),
            "slot_us": config.slot_us,
            "cycle_us": self.cycle_us,
            "odometry_hz": config.odometry_hz,
            "speed_mps": config.speed_mps,
            "turn_rate_dps": config.turn_rate_dps,
            "temperature_cC": config.temperature_cC,
            "receiver_height_m": config.receiver_height_m,
            "clock_start_us": config.clock_start_us,
            "range_noise": {**config.ranges.to_json_dict(), "outlier_max_m": _outlier_max_m()},
            "odometry_noise": asdict(config.odometry),
            "kidnap": None if config.kidnap is None else asdict(config.kidnap),
        }

    def summary(self) -> str:
        frames = ", ".join(f"{kind} {count}" for kind, count in sorted(self.frame_counts.items()))
        pings = ", ".join(f"{kind} {count}" for kind, count in sorted(self.ping_counts.items()))
        return f"{self.duration_s:.1f} s simulated; frames: {frames}; pings: {pings}"


def _outlier_max_m() -> float:
    # An outlier is an edge anywhere in the capture window, which spans max_range_mm.
    return RANGE_CAPTURE_MAX_MM / 1000.0


def _kidnapped(poses: FloatArray, times_s: FloatArray, kidnap: Kidnap | None) -> FloatArray:
    if kidnap is None:
        return poses
    moved = poses.copy()
    after = times_s >= kidnap.at_s
    moved[after, 0] += kidnap.offset_m[0]
    moved[after, 1] += kidnap.offset_m[1]
    return moved


def _visible(
    deployment: Deployment, world: World, beacon_index: int, points: FloatArray
) -> BoolArray:
    beacon = deployment.beacons[beacon_index]
    shape = shape_for(deployment.model)
    return beacon_covers(shape, (beacon.x, beacon.y), beacon.theta_deg, points, world.walls)


def _robot_frame_increments(poses: FloatArray) -> FloatArray:
    """(n, 3) true motion from pose k-1 to pose k in the robot frame at k-1 (row 0 zero)."""
    step = np.diff(poses[:, :2], axis=0)
    cos, sin = np.cos(poses[:-1, 2]), np.sin(poses[:-1, 2])
    increments = np.zeros_like(poses)
    increments[1:, 0] = cos * step[:, 0] + sin * step[:, 1]
    increments[1:, 1] = -sin * step[:, 0] + cos * step[:, 1]
    increments[1:, 2] = wrap_angle(np.diff(poses[:, 2]))
    return increments


def _quantise_carrying(values: FloatArray) -> IntArray:
    """Round increments so that their running sum stays within 0.5 of the exact sum."""
    cumulative = np.round(np.cumsum(values, axis=0)).astype(np.int64)
    return np.diff(np.vstack([np.zeros((1, values.shape[1]), np.int64), cumulative]), axis=0)


def _check(deployment: Deployment, config: SimConfig) -> tuple[tuple[int, ...], int]:
    config.ranges.check()
    try:
        config.odometry.check()
    except ValueError as error:
        raise BeaconnavError(str(error)) from None
    ids = deployment.beacon_ids()
    for dead in config.ranges.dead_beacons:
        if dead not in ids:
            raise BeaconnavError(f"dead beacon {dead} is not in the deployment (ids: {ids})")
    if config.odometry_hz <= 0 or config.status_period_s <= 0:
        raise BeaconnavError("odometry rate and status period must be > 0")
    if not 0 <= config.clock_start_us < CLOCK_MODULUS_US:
        raise BeaconnavError(f"clock_start_us must be in 0..2^32-1, not {config.clock_start_us}")
    cycle_us = board_cycle_us(config.slot_us)
    if cycle_us != config.slot_us:
        log.info(
            "slot %d us is shorter than the board's minimum cycle; stretched to %d us",
            config.slot_us,
            cycle_us,
        )
    schedule = config.schedule
    if schedule is None:
        schedule = default_schedule(ids)
        if len(ids) > MAX_SCHEDULED_BEACONS:
            log.warning(
                "a robot board pings at most %d beacons; scheduling %s, leaving out %s",
                MAX_SCHEDULED_BEACONS,
                list(schedule),
                ids[MAX_SCHEDULED_BEACONS:],
            )
    check_schedule(schedule, ids)
    return schedule, cycle_us


def simulate(deployment: Deployment, world: World, config: SimConfig) -> WorldRun:
    """Drive the route once; every random draw happens here."""
    schedule, cycle_us = _check(deployment, config)
    try:
        trajectory = Trajectory.along(world.polyline_xy, config.speed_mps, config.turn_rate_dps)
    except ValueError as error:
        raise BeaconnavError(f"cannot drive the path: {error}") from None
    odometry_rng, range_rng = (
        np.random.default_rng(child) for child in np.random.SeedSequence(config.seed).spawn(2)
    )
    check_size(trajectory.duration_s, "the simulated run, in seconds,", "max_duration_s")
    duration_us = math.ceil(trajectory.duration_s * 1e6)
    kidnap = config.kidnap

    # ---- odometry ticks (the first one at t = 0 anchors robot time)
    tick_us = round(1e6 / config.odometry_hz)
    odometry_t_us = np.arange(0, duration_us + tick_us, tick_us, dtype=np.int64)
    odometry_t_us[-1] = min(int(odometry_t_us[-1]), duration_us)
    driven = trajectory.poses_at(odometry_t_us / 1e6)
    true_increments = _robot_frame_increments(driven)
    readings = odometry_readings(true_increments[1:], config.odometry, odometry_rng)
    quantised = _quantise_carrying(readings * 1000.0)  # mm, mm, mrad
    true_poses = _kidnapped(driven, odometry_t_us / 1e6, kidnap)

    # ---- pings: round robin over the schedule, one per cycle
    ping_t_us = np.arange(0, duration_us + 1, cycle_us, dtype=np.int64)
    count = len(ping_t_us)
    ids = deployment.beacon_ids()
    scheduled_index = np.array([ids.index(beacon_id) for beacon_id in schedule], dtype=np.int64)
    beacon_index = scheduled_index[np.arange(count) % len(schedule)]
    ping_pose = _kidnapped(trajectory.poses_at(ping_t_us / 1e6), ping_t_us / 1e6, kidnap)
    visible = np.zeros(count, dtype=bool)
    dead = np.zeros(count, dtype=bool)
    true_range_m = np.zeros(count)
    for b, beacon in enumerate(deployment.beacons):
        chosen = beacon_index == b
        if not np.any(chosen):
            continue
        points = ping_pose[chosen, :2]
        visible[chosen] = _visible(deployment, world, b, points)
        planar = np.hypot(points[:, 0] - beacon.x, points[:, 1] - beacon.y)
        height = 0.0
        if beacon.height_m is not None and config.receiver_height_m is not None:
            height = beacon.height_m - config.receiver_height_m
        true_range_m[chosen] = np.sqrt(planar**2 + height**2)
        dead[chosen] = beacon.id in config.ranges.dead_beacons
    draws = RangeDraws.draw(count, config.ranges, range_rng)
    measured_m, outcome = received_ranges(
        true_range_m, visible & ~dead, config.ranges, draws, _outlier_max_m()
    )
    outcome[dead] = PingOutcome.DEAD

    # ---- messages, in stream order: (t_us since start, order at equal times, message)
    timeline: list[tuple[int, int, Frame]] = []
    frame_counts: Counter[str] = Counter()
    ping_counts: Counter[str] = Counter()
    clock_start = config.clock_start_us
    timeline.append((0, 1, _odometry_frame(clock_start, 0, (0, 0, 0))))
    for k in range(1, len(odometry_t_us)):
        t_us = int(odometry_t_us[k])
        timeline.append((t_us, 1, _odometry_frame(clock_start, t_us, quantised[k - 1])))
    frame_counts["ODOMETRY"] = len(odometry_t_us)

    max_range_mm = float(RANGE_CAPTURE_MAX_MM)
    c_mps = speed_of_sound_mps(config.temperature_cC / 100.0)
    flags = int(RangeFlags.TEMPERATURE_MEASURED)
    reported = np.full(count, REPORTED_RANGE, dtype=np.int64)
    range_m = np.full(count, math.nan)
    seq = np.arange(count, dtype=np.int64) % SEQ_MODULUS
    for k in range(count):
        t_us = int(ping_t_us[k])
        beacon_id = ids[int(beacon_index[k])]
        clock_us = (clock_start + t_us) % CLOCK_MODULUS_US
        z_mm = float(measured_m[k]) * 1000.0
        if math.isfinite(z_mm) and 0.0 < z_mm <= max_range_mm:
            # As received: the wire's 1/16 mm is the reported range (re-encodes unchanged).
            frame = as_received(
                "RANGE",
                {
                    "t_us": clock_us,
                    "beacon_id": beacon_id,
                    "seq": int(seq[k]),
                    "tof_us": z_mm / c_mps * 1000.0,
                    "range_mm": z_mm,
                    "temperature_cC": config.temperature_cC,
                    "flags": flags,
                },
            )
            range_m[k] = frame.fields["range_mm"] / 1000.0
            ping_counts["heard"] += 1
            frame_counts["RANGE"] += 1
        else:
            if not math.isfinite(z_mm):
                reason = TimeoutReason.NO_BURST
                ping_counts[PingOutcome(int(outcome[k])).name.lower()] += 1
            else:
                reason = TimeoutReason.TOO_FAR if z_mm > max_range_mm else TimeoutReason.TOO_NEAR
                ping_counts["out_of_window"] += 1
            reported[k] = int(reason)
            frame = Frame(
                "RANGE_TIMEOUT",
                {
                    "t_us": clock_us,
                    "beacon_id": beacon_id,
                    "seq": int(seq[k]),
                    "reason": int(reason),
                },
            )
            frame_counts["RANGE_TIMEOUT"] += 1
        timeline.append((t_us, 2, frame))

    # ---- STATUS once a second; it carries no robot timestamp, so it goes first at its time
    status_us = np.arange(0, duration_us + 1, round(config.status_period_s * 1e6), dtype=np.int64)
    is_timeout = reported != REPORTED_RANGE
    timeouts_before = np.concatenate([[0], np.cumsum(is_timeout)])[
        np.searchsorted(ping_t_us, status_us, side="left")
    ]
    for status_t_us, timeouts in zip(status_us.tolist(), timeouts_before.tolist(), strict=True):
        timeline.append((status_t_us, 0, _status_frame(status_t_us, timeouts)))
    frame_counts["STATUS"] = len(status_us)
    timeline.sort(key=lambda item: (item[0], item[1]))

    return WorldRun(
        config=config,
        schedule=schedule,
        cycle_us=cycle_us,
        duration_s=duration_us / 1e6,
        trajectory=trajectory,
        odometry_t_us=odometry_t_us,
        true_poses=true_poses,
        true_increments=true_increments,
        pings=Pings(
            t_us=ping_t_us,
            beacon_id=np.array([ids[int(b)] for b in beacon_index], dtype=np.int64),
            seq=seq,
            outcome=outcome,
            reported=reported,
            true_range_m=true_range_m,
            range_m=range_m,
            pose=ping_pose,
        ),
        messages=[frame for _, _, frame in timeline],
        markers=_waypoint_markers(world, trajectory, kidnap),
        frame_counts=frame_counts,
        ping_counts=ping_counts,
    )


def _odometry_frame(clock_start_us: int, t_us: int, quantised: npt.ArrayLike) -> Frame:
    dx_mm, dy_mm, dtheta_mrad = (int(v) for v in np.asarray(quantised).reshape(3))
    return Frame(
        "ODOMETRY",
        {
            "t_us": (clock_start_us + t_us) % CLOCK_MODULUS_US,
            "dx_mm": dx_mm,
            "dy_mm": dy_mm,
            "dtheta_mrad": dtheta_mrad,
        },
    )


def _status_frame(t_us: int, range_timeouts: int) -> Frame:
    return Frame(
        "STATUS",
        {
            "uptime_ms": t_us // 1000,
            "fw_version": SIM_FW_VERSION,
            "reset_cause": 1,
            "flags": int(StatusFlags.RUNNING | StatusFlags.TEMPERATURE_SENSOR_OK),
            "protocol_fingerprint": FINGERPRINT,
            "rx_crc_errors": 0,
            "rx_cobs_errors": 0,
            "rx_length_errors": 0,
            "rx_unknown_type": 0,
            "radio_tx_failures": 0,
            "range_timeouts": min(range_timeouts, 0xFFFF),  # saturating, as on the board
        },
    )


def _pose_entry(t_s: float, pose: FloatArray) -> dict[str, float]:
    return {
        "t": round(t_s, 6),
        "x": round(float(pose[0]), 6),
        "y": round(float(pose[1]), 6),
        "theta_deg": round(math.degrees(float(pose[2])), 4),
    }


def _waypoint_markers(
    world: World, trajectory: Trajectory, kidnap: Kidnap | None
) -> list[tuple[float, int, float, float]]:
    markers = []
    for index, vertex in enumerate(world.waypoint_vertex):
        t_s = float(trajectory.vertex_time_s[vertex])
        x, y = (float(v) for v in world.polyline_xy[vertex])
        if kidnap is not None and t_s >= kidnap.at_s:
            x, y = x + kidnap.offset_m[0], y + kidnap.offset_m[1]
        markers.append((t_s, index, x, y))
    return markers
