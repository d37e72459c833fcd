"""Ranges and odometry from a ROS 1 or ROS 2 bag (read with the ``rosbags`` library).

* ranges: ``sensor_msgs/Range`` on ``range_topic``; the beacon is named by the message's
  ``header.frame_id`` through ``beacon_pattern`` (a regular expression whose first group is
  the beacon id, searched in the frame id; default ``beacon_(\\d+)``: ``beacon_12`` is 12);
* odometry: ``nav_msgs/Odometry`` on ``odom_topic`` (optional), cumulative poses in its frame,
  turned into robot-frame increments between consecutive messages.

Times are the messages' ``header.stamp`` (the inputs' clock; poses come out in it), or the
bag's receive time when a stamp is zero. A Range outside its own ``[min_range, max_range]``
or not finite (REP 117: +inf "nothing detected", -inf "too close") is no measurement: counted,
not used. A bag without the named topics is an error that lists the topics it has; a range
whose frame id names no beacon is an error naming the message.
"""

from __future__ import annotations

import itertools
import math
import os
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from beaconnav.errors import BeaconnavError, InputFileError
from beaconnav.ingest.events import Event, OdometryEvent, RangeEvent
from beaconnav.ingest.odometry_file import increments_from_poses

DEFAULT_BEACON_PATTERN = r"beacon_(\d+)"
RANGE_TYPES = ("sensor_msgs/msg/Range",)
ODOMETRY_TYPES = ("nav_msgs/msg/Odometry",)


@dataclass
class BagData:
    path: Path
    events: list[Event] = field(default_factory=list)
    ranges: int = 0
    odometry: int = 0
    #: Range messages that carried no measurement (outside min/max range, or not finite).
    no_detection: int = 0
    out_of_order: int = 0

    def summary(self) -> str:
        parts = [f"{self.path}: {self.ranges} ranges", f"{self.odometry} odometry messages"]
        if self.no_detection:
            parts.append(f"{self.no_detection} range messages without a detection")
        if self.out_of_order:
            parts.append(f"{self.out_of_order} messages out of stamp order, sorted")
        return ", ".join(parts)


def _stamp_s(message: Any, receive_ns: int) -> float:
    stamp = message.header.stamp
    seconds = float(stamp.sec) + 1e-9 * float(stamp.nanosec)
    return seconds if seconds > 0.0 else receive_ns * 1e-9


def _yaw(q: Any) -> float:
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def _topics_text(topics: dict[str, str]) -> str:
    if not topics:
        return "the bag has no topics"
    return "the bag has " + ", ".join(f"{t} ({m})" for t, m in sorted(topics.items()))


def read_bag(
    path: str | os.PathLike[str],
    range_topic: str,
    odom_topic: str | None = None,
    beacon_pattern: str = DEFAULT_BEACON_PATTERN,
) -> BagData:
    """Every range and odometry message of the named topics, as events sorted by time."""
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    try:
        pattern = re.compile(beacon_pattern)
    except re.error as error:
        raise BeaconnavError(f"--beacon-frame-pattern {beacon_pattern!r}: {error}") from None
    if pattern.groups < 1:
        raise BeaconnavError(
            f"--beacon-frame-pattern {beacon_pattern!r} needs a group for the id, e.g. "
            r"beacon_(\d+)"
        )
    source = Path(path)
    if not source.exists():
        raise InputFileError(source, "bag does not exist")
    result = BagData(source)
    timed: list[tuple[float, int, Event]] = []
    try:
        # Bags without embedded definitions (older rosbag2) decode with the ROS 2 standard types.
        with AnyReader([source], default_typestore=get_typestore(Stores.ROS2_HUMBLE)) as reader:
            topics = {c.topic: c.msgtype for c in reader.connections}
            wanted = {range_topic: RANGE_TYPES}
            if odom_topic is not None:
                wanted[odom_topic] = ODOMETRY_TYPES
            for topic, types in wanted.items():
                if topic not in topics:
                    raise InputFileError(source, f"no topic {topic}; {_topics_text(topics)}")
                if topics[topic] not in types:
                    raise InputFileError(
                        source, f"topic {topic} is {topics[topic]}, not {' or '.join(types)}"
                    )
            connections = [c for c in reader.connections if c.topic in wanted]
            last_pose: tuple[float, float, float] | None = None
            order = 0
            for number, (connection, receive_ns, raw) in enumerate(
                reader.messages(connections=connections), start=1
            ):
                message: Any = reader.deserialize(raw, connection.msgtype)
                t_s = _stamp_s(message, receive_ns)
                order += 1
                if connection.topic == range_topic:
                    event = _range_event(source, number, connection.topic, message, t_s, pattern)
                    if event is None:
                        result.no_detection += 1
                        continue
                    result.ranges += 1
                    timed.append((t_s, order, event))
                else:
                    pose = message.pose.pose
                    current = (
                        float(pose.position.x),
                        float(pose.position.y),
                        _yaw(pose.orientation),
                    )
                    if last_pose is not None:
                        step = increments_from_poses(last_pose, current)
                        timed.append((t_s, order, OdometryEvent(t_s, *step)))
                    last_pose = current
                    result.odometry += 1
    except InputFileError:
        raise
    except Exception as error:  # rosbags raises its own error types for damaged bags
        raise InputFileError(source, f"cannot read bag: {error}") from None
    times = [t for t, _order, _event in timed]
    result.out_of_order = sum(1 for a, b in itertools.pairwise(times) if b < a)
    timed.sort(key=lambda item: (item[0], item[1]))
    result.events = [event for _t, _order, event in timed]
    return result


def _range_event(
    path: Path, number: int, topic: str, message: Any, t_s: float, pattern: re.Pattern[str]
) -> RangeEvent | None:
    frame_id = str(message.header.frame_id)
    match = pattern.search(frame_id)
    if match is None:
        raise InputFileError(
            path,
            f"message {number} on {topic}: header.frame_id {frame_id!r} names no beacon "
            f"(pattern {pattern.pattern!r})",
        )
    beacon_id = int(match.group(1))
    range_m = float(message.range)
    low, high = float(message.min_range), float(message.max_range)
    if not math.isfinite(range_m) or range_m < low or (high > 0.0 and range_m > high):
        return None
    return RangeEvent(
        t_s=t_s,
        beacon_id=beacon_id,
        seq=0,
        range_m=range_m,
        tof_us=math.nan,
        temperature_cC=0,
        flags=0,
    )
